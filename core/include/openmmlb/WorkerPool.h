#ifndef OPENMMLB_WORKERPOOL_H_
#define OPENMMLB_WORKERPOOL_H_

/*
 * The threads of the CPU platform's LB step. A step runs several short parallel passes (the sweep, the
 * walls' and spheres' link passes, the solid map, the fibres) with serial work between them. OpenMM's
 * ThreadPool puts its workers to sleep after every pass, and waking a sleeping core costs 60-120 us on
 * the machines we measured (benchmarks/fluid_throughput.py), as much as a whole link pass. Here the
 * calling thread is thread 0, and the other workers wait for the next pass spinning for up to 2 ms
 * (yielding the core after the first 50 us, so that other threads still run), then sleep; a pass
 * that finds them awake starts within a microsecond. One pool per Context, sized by the platform's
 * "Threads" property, shared by its fluid and its integrator.
 */

#include <atomic>
#include <condition_variable>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace OpenMMLB {

class WorkerPool {
public:
    /** numThreads >= 1 threads in all: the caller and numThreads - 1 workers. */
    explicit WorkerPool(int numThreads);
    ~WorkerPool();
    WorkerPool(const WorkerPool&) = delete;
    WorkerPool& operator=(const WorkerPool&) = delete;
    int getNumThreads() const {
        return numThreads;
    }
    /**
     * Run task(t) for t = 0 .. numThreads-1, t = 0 on the calling thread, and return when every one
     * has finished; an exception thrown by a task is rethrown here (the lowest t's). Not reentrant.
     */
    void run(const std::function<void(int)>& task);
private:
    void work(int t);
    const int numThreads;
    std::vector<std::thread> workers;
    std::vector<std::exception_ptr> errors;
    const std::function<void(int)>* task = nullptr;
    std::atomic<unsigned> generation{0}; // one more per pass
    std::atomic<int> pending{0};         // workers still running the pass
    std::atomic<int> sleeping{0};
    std::atomic<bool> stopping{false};
    std::mutex mutex;
    std::condition_variable wake;
};

} // namespace OpenMMLB

#endif
