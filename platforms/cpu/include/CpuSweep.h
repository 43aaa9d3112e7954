#ifndef OPENMMLB_CPUSWEEP_H_
#define OPENMMLB_CPUSWEEP_H_

/*
 * The CPU platform's sweep, built once per instruction set (platforms/cpu/sweep/CpuSweep.cpp compiled
 * for AVX-512, for AVX2 and for any x86-64) and chosen when the fluid is made: the widest the host
 * supports, or a narrower one named by the environment variable OPENMMLB_CPU_ISA. Each build has
 * vectors of its own width and does the same operations in the same order, so every one matches the
 * Reference platform to the last bit in double precision.
 */

#include "openmmlb/LBLattice.h"
#include <string>
#include <vector>

namespace OpenMMLB {

/** What one sweep of a row range needs from the fluid. */
template <class Real>
struct SweepCall {
    Real* g;                 // the populations, g[q*stride + node]
    long long stride;
    const LBGrid* grid;
    const int* owner;        // the solid map (NULL without spheres)
    const int* solidRows;    // solid nodes per row (NULL without spheres)
    double tau;
    double acceleration[3];
    int parity;              // of this sweep
};

/** The first unstable node a sweep met (node -1: none), with its density and speed. */
struct SweepTrouble {
    long long node = -1;
    double rho = 0, speed = 0;
};

template <class Real>
struct SweepKernels {
    /** Rows [begin, end) of the grid; scratch is the caller's, reused. */
    typedef void (*Rows)(const SweepCall<Real>& call, long long begin, long long end, std::vector<Real>& scratch,
                         SweepTrouble& trouble);
    Rows variants[2][2][2]; // [wider][quadratic][force]
    int width;              // lanes per vector
};

/** An instruction set the sweep is built for. */
struct SweepISA {
    const char* name;        // "avx512", "avx2", "x86-64"
    const char* description; // for getKernelVariant
    SweepKernels<double> doubles;
    SweepKernels<float> floats;
};

/** The builds, widest first, and whether this CPU runs each. */
const std::vector<const SweepISA*>& sweepISAs();
bool hostSupports(const SweepISA& isa);
/** The build a new fluid uses: the widest the host runs, or OPENMMLB_CPU_ISA's (an error names a bad one). */
const SweepISA& chooseSweepISA();

// Each build's table (CpuSweep.cpp, compiled per instruction set).
void sweepKernelsAVX512(SweepKernels<double>& doubles, SweepKernels<float>& floats);
void sweepKernelsAVX2(SweepKernels<double>& doubles, SweepKernels<float>& floats);
void sweepKernelsBaseline(SweepKernels<double>& doubles, SweepKernels<float>& floats);

} // namespace OpenMMLB

#endif
