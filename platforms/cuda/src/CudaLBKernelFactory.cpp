#include "CudaLBKernelFactory.h"
#include "CudaLBBackend.h"
#include "CommonLBKernelFactory.h"
#include "openmm/cuda/CudaContext.h"
#include "openmm/cuda/CudaPlatform.h"

using namespace OpenMMLB;
using namespace OpenMM;

// Our own (empty) registerPlatforms: without it the loader would find libOpenMMCUDA's through our
// dependency on it and register the CUDA platform a second time.
extern "C" OPENMM_EXPORT void registerPlatforms() {
}

/* The CUDA platform's kernels, registered on the CUDA platform only (found by name). */
extern "C" OPENMM_EXPORT void registerKernelFactories() {
    registerKernelFactoryOn("CUDA", new CudaLBKernelFactory());
}

KernelImpl* CudaLBKernelFactory::createKernelImpl(std::string name, const Platform& platform, ContextImpl& context) const {
    const CudaPlatform::PlatformData& data = *static_cast<CudaPlatform::PlatformData*>(context.getPlatformData());
    return createDeviceKernel<CudaLBBackend>(name, platform, context, data.contexts, "CUDA");
}
