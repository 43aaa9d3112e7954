#include "CpuLBKernelFactory.h"
#include "CpuLBKernels.h"
#include "CpuPlatform.h"
#include "openmm/OpenMMException.h"
#include "openmm/Platform.h"

using namespace OpenMMLB;
using namespace OpenMM;

// Our own (empty) registerPlatforms: without it the loader would find libOpenMMCPU's through our
// dependency on it and register the CPU platform a second time.
extern "C" OPENMM_EXPORT void registerPlatforms() {
}

/* The CPU platform's kernels, registered on the CPU platform only (found by name). */
extern "C" OPENMM_EXPORT void registerKernelFactories() {
    for (int i = 0; i < Platform::getNumPlatforms(); i++) {
        Platform& platform = Platform::getPlatform(i);
        if (platform.getName() == "CPU") {
            CpuLBKernelFactory* factory = new CpuLBKernelFactory();
            platform.registerKernelFactory(CalcLBFluidForceKernel::Name(), factory);
            platform.registerKernelFactory(IntegrateFibreStepKernel::Name(), factory);
        }
    }
}

KernelImpl* CpuLBKernelFactory::createKernelImpl(std::string name, const Platform& platform, ContextImpl& context) const {
    // The platform's own thread pool, sized by its "Threads" property.
    ThreadPool& threads = CpuPlatform::getPlatformData(context).threads;
    if (name == CalcLBFluidForceKernel::Name())
        return new CpuCalcLBFluidForceKernel(name, platform, threads);
    if (name == IntegrateFibreStepKernel::Name())
        return new CpuIntegrateFibreStepKernel(name, platform, threads);
    throw OpenMMException((std::string("openmm-lb: tried to create kernel with illegal kernel name '")+name+"'").c_str());
}
