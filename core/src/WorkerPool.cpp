#include "openmmlb/WorkerPool.h"
#include <chrono>
#if defined(__x86_64__) || defined(_M_X64)
#include <immintrin.h>
#define OPENMMLB_PAUSE() _mm_pause()
#else
#define OPENMMLB_PAUSE() std::this_thread::yield()
#endif

using namespace OpenMMLB;
using namespace std;

namespace {
// How long a worker waits awake for the next pass: spinning, then yielding its core, then asleep.
const chrono::microseconds spinFor(50), awakeFor(2000);
}

WorkerPool::WorkerPool(int numThreads) : numThreads(max(1, numThreads)), errors(max(1, numThreads)) {
    for (int t = 1; t < this->numThreads; t++)
        workers.emplace_back(&WorkerPool::work, this, t);
}

WorkerPool::~WorkerPool() {
    {
        lock_guard<std::mutex> lock(mutex);
        stopping = true;
    }
    wake.notify_all();
    for (thread& worker : workers)
        worker.join();
}

void WorkerPool::run(const function<void(int)>& task) {
    if (numThreads == 1) {
        task(0);
        return;
    }
    for (exception_ptr& error : errors)
        error = nullptr;
    this->task = &task;
    pending = numThreads - 1;
    generation++; // publishes the task (seq_cst, as the workers' sleeping++ below)
    if (sleeping > 0) {
        lock_guard<std::mutex> lock(mutex);
        wake.notify_all();
    }
    try {
        task(0);
    }
    catch (...) {
        errors[0] = current_exception();
    }
    for (int spins = 0; pending > 0; spins++) {
        if (spins < 4096)
            OPENMMLB_PAUSE();
        else
            this_thread::yield();
    }
    for (const exception_ptr& error : errors)
        if (error)
            rethrow_exception(error);
}

void WorkerPool::work(int t) {
    unsigned seen = 0;
    while (true) {
        // Wait for the next pass: spin, yield, then sleep until run() or the destructor wakes us.
        const auto start = chrono::steady_clock::now();
        bool ready = false;
        for (int spins = 0; !ready; spins++) {
            ready = (generation != seen || stopping);
            if (ready || (spins & 63) != 0) {
                OPENMMLB_PAUSE();
                continue;
            }
            const auto waited = chrono::steady_clock::now() - start;
            if (waited > awakeFor)
                break;
            if (waited > spinFor)
                this_thread::yield();
        }
        if (!ready) {
            unique_lock<std::mutex> lock(mutex);
            sleeping++;
            // A run() that published its pass before our sleeping++ is seen here; one after it notifies.
            wake.wait(lock, [&] { return generation != seen || stopping; });
            sleeping--;
        }
        if (stopping)
            return;
        seen = generation;
        try {
            (*task)(t);
        }
        catch (...) {
            errors[t] = current_exception();
        }
        pending--;
    }
}
