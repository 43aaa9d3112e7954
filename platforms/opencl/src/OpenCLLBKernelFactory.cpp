#include "OpenCLLBKernelFactory.h"
#include "OpenCLLBBackend.h"
#include "CommonLBKernelFactory.h"
#include "openmm/opencl/OpenCLContext.h"
#include "openmm/opencl/OpenCLPlatform.h"

using namespace OpenMMLB;
using namespace OpenMM;

// Our own (empty) registerPlatforms: without it the loader would find libOpenMMOpenCL's through our
// dependency on it and register the OpenCL platform a second time.
extern "C" OPENMM_EXPORT void registerPlatforms() {
}

/* The OpenCL platform's kernels, registered on the OpenCL platform only (found by name). */
extern "C" OPENMM_EXPORT void registerKernelFactories() {
    registerKernelFactoryOn("OpenCL", new OpenCLLBKernelFactory());
}

KernelImpl* OpenCLLBKernelFactory::createKernelImpl(std::string name, const Platform& platform, ContextImpl& context) const {
    const OpenCLPlatform::PlatformData& data = *static_cast<OpenCLPlatform::PlatformData*>(context.getPlatformData());
    return createDeviceKernel<OpenCLLBBackend>(name, platform, context, data.contexts, "OpenCL");
}
