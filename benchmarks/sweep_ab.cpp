/*
 * The CPU sweep alone, two builds of it side by side in one process (benchmarks/sweep_ab.sh builds
 * this): each round times `steps` sweeps (even, odd, ...) of a periodic n^3 box with build A, then B,
 * so that the host's changing load falls on both alike. Prints the medians
 * of MLUPS and of the per-round ratio B/A; a ratio is what an A/B change is judged by.
 *
 *   sweep_ab N QUADRATIC SINGLE ROUNDS      (e.g. sweep_ab 128 1 0 7)
 */
#include "CpuSweep.h"
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>
#include <sys/mman.h>

using namespace OpenMMLB;

namespace OpenMMLB {
// the builds under comparison (sweep_ab.sh compiles each with its own table name)
void sweepKernelsA(SweepKernels<double>& doubles, SweepKernels<float>& floats);
void sweepKernelsB(SweepKernels<double>& doubles, SweepKernels<float>& floats);
}

template <class Real>
double mlups(const SweepKernels<Real>& table, int quadratic, int n, int steps, Real* g, long long stride, const LBGrid& grid) {
    SweepCall<Real> call{};
    call.g = g;
    call.stride = stride;
    call.grid = &grid;
    call.tau = 0.8;
    std::vector<Real> scratch;
    SweepTrouble trouble;
    const auto start = std::chrono::steady_clock::now();
    for (int s = 0; s < steps; s++) {
        call.parity = s & 1;
        table.variants[0][quadratic][0](call, 0, (long long) n*n, scratch, trouble);
    }
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (trouble.node >= 0)
        printf("unstable at node %lld\n", trouble.node);
    return (double) n*n*n*steps/seconds/1e6;
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size()/2];
}

template <class Real>
void compare(const SweepKernels<Real>& a, const SweepKernels<Real>& b, int n, int quadratic, int rounds) {
    LBGrid grid;
    grid.n[0] = grid.n[1] = grid.n[2] = n;
    const long long N = (long long) n*n*n, stride = (N + 511)/512*512 + 32;
    size_t bytes = 15*stride*sizeof(Real);
    bytes = (bytes + (2 << 20) - 1)/(2 << 20)*(2 << 20);
    Real* g = static_cast<Real*>(aligned_alloc(2 << 20, bytes));
    madvise(g, bytes, MADV_HUGEPAGE);
    for (long long i = 0; i < 15*stride; i++)
        g[i] = Real(1e-4*((i*2654435761ull) % 1000)/1000.0); // a small disturbance of the fluid at rest
    std::vector<double> ma, mb, ratio;
    for (int r = 0; r < rounds; r++) {
        ma.push_back(mlups(a, quadratic, n, 10, g, stride, grid));
        mb.push_back(mlups(b, quadratic, n, 10, g, stride, grid));
        ratio.push_back(mb.back()/ma.back());
    }
    printf("%d^3 %s %s, %d rounds: A %.1f MLUPS, B %.1f MLUPS, B/A %.3f (median of the rounds' ratios)\n", n,
           sizeof(Real) == 8 ? "double" : "single", quadratic ? "quadratic" : "linear", rounds, median(ma), median(mb), median(ratio));
    free(g);
}

int main(int argc, char** argv) {
    if (argc != 5) {
        fprintf(stderr, "usage: %s N QUADRATIC(0/1) SINGLE(0/1) ROUNDS\n", argv[0]);
        return 2;
    }
    const int n = atoi(argv[1]), quadratic = atoi(argv[2]), single = atoi(argv[3]), rounds = atoi(argv[4]);
    SweepKernels<double> da, db;
    SweepKernels<float> fa, fb;
    sweepKernelsA(da, fa);
    sweepKernelsB(db, fb);
    if (single)
        compare(fa, fb, n, quadratic, rounds);
    else
        compare(da, db, n, quadratic, rounds);
    return 0;
}
