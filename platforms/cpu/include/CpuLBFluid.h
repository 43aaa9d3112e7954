#ifndef OPENMMLB_CPULBFLUID_H_
#define OPENMMLB_CPULBFLUID_H_

#include "CpuSweep.h"
#include "openmmlb/LBFluid.h"
#include <string>
#include <vector>

namespace OpenMMLB {

/**
 * The fluid on the CPU platform: LBFluidT with its sweep replaced by row kernels that the compiler
 * vectorises along z (the contiguous axis), threaded over rows, and specialised at compile time for
 * the equilibrium (linear or quadratic), the forcing (with or without a body force) and solids
 * (rows that hold solid nodes mask them; other rows do not look), in the build for the widest
 * instruction set the host runs (CpuSweep.h). Everything else (links, coupling, covering, fields,
 * checkpoints) is LBFluidT's, run on the same threads.
 */
template <class Real>
class CpuLBFluid : public LBFluidT<Real> {
public:
    CpuLBFluid(const LBGrid& grid, const LBFluid::Parameters& parameters, WorkerPool& threads);
    void sweep();
    std::string describe() const;
protected:
    void bounceWalls();
private:
    const SweepISA& isa;
};

} // namespace OpenMMLB

#endif
