#ifndef OPENMMLB_CPULBFLUID_H_
#define OPENMMLB_CPULBFLUID_H_

#include "openmmlb/LBFluid.h"
#include <string>
#include <vector>

namespace OpenMMLB {

/**
 * The fluid on the CPU platform: LBFluidT with its sweep replaced by row kernels that the compiler
 * vectorises along z (the contiguous axis), threaded over rows, and specialised at compile time for
 * the equilibrium (linear or quadratic), the forcing (with or without a body force) and solids
 * (rows that hold solid nodes mask them; other rows do not look). Everything else (links, coupling,
 * covering, fields, checkpoints) is LBFluidT's, run on the same threads.
 */
template <class Real>
class CpuLBFluid : public LBFluidT<Real> {
public:
    CpuLBFluid(const LBGrid& grid, const LBFluid::Parameters& parameters, WorkerPool& threads);
    void sweep();
    std::string describe() const;
private:
    template <bool Quadratic, bool Force, bool Wider>
    void sweepRows(long long begin, long long end, std::vector<Real>& scratch, long long& badNode, double& badRho,
                   double& badSpeed);
};

} // namespace OpenMMLB

#endif
