#ifndef OPENMMLB_CPULBKERNELS_H_
#define OPENMMLB_CPULBKERNELS_H_

#include "internal/CommonLBKernels.h"

namespace OpenMM {
class ThreadPool;
}

namespace OpenMMLB {

/** The fluid on the CPU platform: CpuLBFluid on the platform's threads (its "Threads" property). */
class CpuCalcLBFluidForceKernel : public CommonCalcLBFluidForceKernel {
public:
    CpuCalcLBFluidForceKernel(std::string name, const OpenMM::Platform& platform, OpenMM::ThreadPool& threads) :
            CommonCalcLBFluidForceKernel(name, platform), threads(threads) {
    }
protected:
    LBFluid* createFluid(const LBGrid& grid, const LBFluid::Parameters& parameters, bool single);
private:
    OpenMM::ThreadPool& threads;
};

/** The integrator on the CPU platform: fibres are updated in parallel on the platform's threads. */
class CpuIntegrateFibreStepKernel : public CommonIntegrateFibreStepKernel {
public:
    CpuIntegrateFibreStepKernel(std::string name, const OpenMM::Platform& platform, OpenMM::ThreadPool& threads) :
            CommonIntegrateFibreStepKernel(name, platform), threads(threads) {
    }
protected:
    void forEachFibre(int count, const std::function<void(int)>& task);
private:
    OpenMM::ThreadPool& threads;
};

} // namespace OpenMMLB

#endif
