#include "ReferenceLBKernelFactory.h"
#include "ReferenceLBPlatform.h"
#include "openmmlb/CoreKernels.h"
#include "openmmlb/PluginSupport.h"
#include <memory>
#include "openmm/OpenMMException.h"
#include "openmm/Platform.h"

using namespace OpenMMLB;
using namespace OpenMM;

extern "C" OPENMM_EXPORT void registerPlatforms() {
}

/*
 * Register the Reference kernels on the Reference platform only, found by name: CpuPlatform derives
 * from ReferencePlatform, and the CPU platform has kernels of its own (libOpenMMLBCPU).
 */
extern "C" OPENMM_EXPORT void registerKernelFactories() {
    registerKernelFactoryOn("Reference", new ReferenceLBKernelFactory());
}

KernelImpl* ReferenceLBKernelFactory::createKernelImpl(std::string name, const Platform& platform, ContextImpl& context) const {
    const std::shared_ptr<const LBPlatform> seam = std::make_shared<ReferenceLBPlatform>();
    if (name == CalcLBFluidForceKernel::Name())
        return new CoreCalcLBFluidForceKernel(name, platform, seam);
    if (name == IntegrateFibreStepKernel::Name())
        return new CoreIntegrateFibreStepKernel(name, platform, seam);
    throw OpenMMException((std::string("openmm-lb: tried to create kernel with illegal kernel name '")+name+"'").c_str());
}
