/*
 * The shared bodies of TestLBFluidForce.h on the CPU platform; and the CPU platform's own: the fluid
 * against the Reference platform (bit for bit after 200 steps, double precision), the same on 1
 * and 2 threads bit for bit, the kernel variant each scene gets, its worker pool, and the first
 * unstable node of a sweep whose rows come in any order.
 */
#include "TestLBFluidForce.h"
#include "PlatformComparison.h"
#include "openmmlb/WorkerPool.h"
#include "CpuSweep.h"
#include <chrono>
#include <thread>

using comparison::Outcome;

static string variant(scenes::Scene& scene) {
    return scene.fluid->getKernelVariant(*scene.context);
}

/**
 * The CPU platform's WorkerPool: every pass runs each thread index exactly once, thread 0 on the
 * caller, each index always on the same OS thread (which first-touch placement relies on), passes
 * that find the workers spinning and passes after they went to sleep (> 2 ms apart) alike; an
 * exception of a worker's task comes back from run(), and the pool works on afterwards.
 */
static void testWorkerPool() {
    for (int T : {1, 2, 3}) {
        WorkerPool pool(T);
        ASSERT_EQUAL(T, pool.getNumThreads());
        vector<int> counts(T, 0);
        vector<std::thread::id> ids(T);
        for (int pass = 0; pass < 300; pass++) {
            if (pass % 100 == 99)
                std::this_thread::sleep_for(std::chrono::milliseconds(5)); // the workers fall asleep
            pool.run([&](int t) {
                counts[t]++;
                if (pass == 0)
                    ids[t] = std::this_thread::get_id();
                else if (ids[t] != std::this_thread::get_id())
                    counts[t] = -1000000;
            });
        }
        for (int t = 0; t < T; t++)
            ASSERT_EQUAL(300, counts[t]);
        ASSERT(ids[0] == std::this_thread::get_id());
        bool threw = false;
        try {
            pool.run([&](int t) {
                if (t == T-1)
                    throw OpenMMException("from the last thread");
            });
        }
        catch (const OpenMMException& e) {
            threw = (string(e.what()) == "from the last thread");
        }
        ASSERT(threw);
        int after = 0;
        pool.run([&](int t) {
            if (t == 0)
                after = 1;
        });
        ASSERT_EQUAL(1, after);
    }
}

/**
 * A sweep's threads take rows in any order (their own first, then what is left of the others'), so
 * each build's row sweep must keep the first unstable node in node order across its calls: two
 * nodes of negative density, the later rows swept first and then the earlier, in one SweepTrouble.
 */
static void testFirstUnstableNodeAcrossCalls() {
    LBGrid grid;
    grid.n[0] = 6;
    grid.n[1] = 5;
    grid.n[2] = 16;
    const long long stride = PopulationLayout::strideFor(grid, sizeof(double)), rows = grid.n[0]*grid.n[1];
    const long long low = grid.index(1, 2, 9), high = grid.index(4, 3, 2); // rows 7 and 23
    void (*builds[3])(SweepKernels<double>&, SweepKernels<float>&) = {sweepKernelsBaseline, sweepKernelsAVX2, sweepKernelsAVX512};
    const bool runs[3] = {true, (bool) __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma"),
                          (bool) __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
                              __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512dq")};
    for (int b = 0; b < 3; b++) {
        if (!runs[b])
            continue;
        SweepKernels<double> doubles;
        SweepKernels<float> floats;
        builds[b](doubles, floats);
        for (int order = 0; order < 2; order++) {
            vector<double> g(15*stride, 0.0);
            g[low] = g[high] = -3.0; // the rest population: rho = -2 there
            SweepCall<double> call;
            call.g = g.data();
            call.stride = stride;
            call.grid = &grid;
            call.owner = NULL;
            call.solidRows = NULL;
            call.tau = 1.0;
            call.acceleration[0] = call.acceleration[1] = call.acceleration[2] = 0.0;
            call.parity = 0;
            vector<double> scratch;
            SweepTrouble trouble;
            const long long split = rows/2;
            if (order == 0) {
                doubles.variants[0][0][0](call, split, rows, scratch, trouble);
                doubles.variants[0][0][0](call, 0, split, scratch, trouble);
            }
            else {
                doubles.variants[0][0][0](call, 0, split, scratch, trouble);
                doubles.variants[0][0][0](call, split, rows, scratch, trouble);
            }
            ASSERT_EQUAL(low, trouble.node);
            ASSERT_EQUAL_TOL(-2.0, trouble.rho, 1e-15);
        }
    }
}

void runPlatformTests(Platform& platform) {
    testWorkerPool();
    testFirstUnstableNodeAcrossCalls();
    Platform& reference = Platform::getPlatformByName("Reference");
    const pair<const char*, void (*)(scenes::Scene&, Platform&)> cases[] = {
        {"quadratic, walls, body force", comparison::fluidScene<LBFluidForce::Quadratic, true, true>},
        {"linear, walls, body force", comparison::fluidScene<LBFluidForce::Linear, true, true>},
        {"quadratic, periodic", comparison::fluidScene<LBFluidForce::Quadratic, false, false>},
        {"linear, periodic", comparison::fluidScene<LBFluidForce::Linear, false, false>}};
    for (const auto& c : cases) {
        const Outcome expected = comparison::run(c.second, reference, 200);
        const Outcome found = comparison::run(c.second, platform, 200);
        comparison::assertSame(string("CPU against Reference, ") + c.first, found, expected, 0.0);
        const Outcome one = comparison::run(c.second, platform, 200, {{"Threads", "1"}});
        const Outcome two = comparison::run(c.second, platform, 200, {{"Threads", "2"}});
        comparison::assertSame(string("CPU on 1 and 2 threads, ") + c.first, two, one, 0.0);
    }
    // Each scene gets the leanest variant it needs.
    scenes::Scene lean, full;
    lean.properties["Threads"] = "2";
    comparison::fluidScene<LBFluidForce::Linear, false, false>(lean, platform);
    const string leanVariant = variant(lean);
    for (const char* part : {"CPU platform", "linear equilibrium", "no body force", "double-precision", "fully periodic (no wall pass)",
                             "no solids", "2 threads"})
        if (leanVariant.find(part) == string::npos)
            throwException(__FILE__, __LINE__, "the fluid-only periodic Stokes box runs '" + leanVariant + "', not " + part);
    comparison::fluidScene<LBFluidForce::Quadratic, true, true>(full, platform);
    const string fullVariant = variant(full);
    for (const char* part : {"quadratic equilibrium", "body force", "walls on x"})
        if (fullVariant.find(part) == string::npos)
            throwException(__FILE__, __LINE__, "a sheared, forced box runs '" + fullVariant + "', without " + part);
}
