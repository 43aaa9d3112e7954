#ifndef OPENMMLB_CPULBKERNELS_H_
#define OPENMMLB_CPULBKERNELS_H_

#include "internal/CommonLBKernels.h"
#include "internal/WorkerPool.h"
#include <memory>

namespace OpenMMLB {

/** The fluid on the CPU platform: CpuLBFluid on the platform's threads (its "Threads" property). */
class CpuCalcLBFluidForceKernel : public CommonCalcLBFluidForceKernel {
public:
    CpuCalcLBFluidForceKernel(std::string name, const OpenMM::Platform& platform, std::shared_ptr<WorkerPool> threads) :
            CommonCalcLBFluidForceKernel(name, platform), threads(threads) {
    }
protected:
    LBFluid* createFluid(const LBGrid& grid, const LBFluid::Parameters& parameters, bool single);
private:
    std::shared_ptr<WorkerPool> threads; // the Context's, shared with its other kernel
};

/** The integrator on the CPU platform: fibres are updated in parallel on the platform's threads. */
class CpuIntegrateFibreStepKernel : public CommonIntegrateFibreStepKernel {
public:
    CpuIntegrateFibreStepKernel(std::string name, const OpenMM::Platform& platform, std::shared_ptr<WorkerPool> threads) :
            CommonIntegrateFibreStepKernel(name, platform), threads(threads) {
    }
protected:
    void forEachFibre(int count, const std::function<void(int)>& task);
private:
    std::shared_ptr<WorkerPool> threads; // the Context's, shared with its other kernel
};

} // namespace OpenMMLB

#endif
