#include "OpenCLLBKernelFactory.h"
#include "OpenCLLBPlatform.h"
#include "openmmlb/CoreKernels.h"
#include "openmmlb/PluginSupport.h"
#include "LBFluidForce.h"
#include "openmm/OpenMMException.h"
#include "openmm/Platform.h"
#include "openmm/System.h"
#include "openmm/internal/ContextImpl.h"
#include "openmm/opencl/OpenCLContext.h"
#include "openmm/opencl/OpenCLPlatform.h"
#include <memory>
#include <sstream>

using namespace OpenMMLB;
using namespace OpenMM;
using namespace std;

// Our own (empty) registerPlatforms: without it the loader would find libOpenMMOpenCL's through our
// dependency on it and register the OpenCL platform a second time.
extern "C" OPENMM_EXPORT void registerPlatforms() {
}

/* The OpenCL platform's kernels, registered on the OpenCL platform only (found by name). */
extern "C" OPENMM_EXPORT void registerKernelFactories() {
    registerKernelFactoryOn("OpenCL", new OpenCLLBKernelFactory());
}

namespace {


/**
 * The core's integrator kernel; as every integrator's kernel on OpenMM's GPU platforms, it sets up
 * the platform's device contexts (their particle arrays) when it is initialised.
 */
class OpenCLIntegrateFibreStepKernel : public CoreIntegrateFibreStepKernel {
public:
    OpenCLIntegrateFibreStepKernel(string name, const Platform& platform, shared_ptr<const LBPlatform> seam, OpenCLContext& cl) :
            CoreIntegrateFibreStepKernel(name, platform, seam), cl(cl) {
    }
    void initialize(ContextImpl& context, const System& system, const FibreIntegrator& integrator, const LBFluidForce* fluid) {
        cl.initializeContexts();
        CoreIntegrateFibreStepKernel::initialize(context, system, integrator, fluid);
    }
private:
    OpenCLContext& cl;
};

}

KernelImpl* OpenCLLBKernelFactory::createKernelImpl(std::string name, const Platform& platform, ContextImpl& context) const {
    OpenCLPlatform::PlatformData& data = *static_cast<OpenCLPlatform::PlatformData*>(context.getPlatformData());
    if (data.contexts.size() != 1) {
        stringstream msg;
        msg << (name == IntegrateFibreStepKernel::Name() ? "FibreIntegrator" : "LBFluidForce") << ": this Context spans "
            << data.contexts.size() << " OpenCL devices (DeviceIndex lists several); openmm-lb runs on one: give one DeviceIndex";
        throw OpenMMException(msg.str());
    }
    OpenCLContext& cl = *data.contexts[0];
    // The arithmetic follows the platform's Precision: single in float, mixed and double in double.
    const bool doubleArithmetic = cl.getUseDoublePrecision() || cl.getUseMixedPrecision();
    // One seam per Context, shared by its fluid and its integrator (the particles' copies are the step's).
    const shared_ptr<const OpenCLLBPlatform> seam = sharedPerContext<const OpenCLLBPlatform>(context, [&]() {
        return make_shared<const OpenCLLBPlatform>(cl, doubleArithmetic);
    });
    if (name == CalcLBFluidForceKernel::Name())
        return new CoreCalcLBFluidForceKernel(name, platform, seam);
    if (name == IntegrateFibreStepKernel::Name())
        return new OpenCLIntegrateFibreStepKernel(name, platform, seam, cl);
    throw OpenMMException((std::string("openmm-lb: tried to create kernel with illegal kernel name '")+name+"'").c_str());
}
