#include "OpenCLLBKernelFactory.h"
#include "OpenCLLBPlatform.h"
#include "openmmlb/CoreKernels.h"
#include "LBFluidForce.h"
#include "openmm/OpenMMException.h"
#include "openmm/Platform.h"
#include "openmm/System.h"
#include "openmm/internal/ContextImpl.h"
#include "openmm/opencl/OpenCLContext.h"
#include "openmm/opencl/OpenCLPlatform.h"
#include <map>
#include <memory>
#include <mutex>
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
    for (int i = 0; i < Platform::getNumPlatforms(); i++) {
        Platform& platform = Platform::getPlatform(i);
        if (platform.getName() == "OpenCL") {
            OpenCLLBKernelFactory* factory = new OpenCLLBKernelFactory();
            platform.registerKernelFactory(CalcLBFluidForceKernel::Name(), factory);
            platform.registerKernelFactory(IntegrateFibreStepKernel::Name(), factory);
        }
    }
}

namespace {


/**
 * The core's integrator kernel, with the particles' copies of OpenCLLBPlatform made for each step.
 * As every integrator's kernel on OpenMM's GPU platforms, it sets up the platform's device contexts
 * (their particle arrays) when it is initialised.
 */
class OpenCLIntegrateFibreStepKernel : public CoreIntegrateFibreStepKernel {
public:
    OpenCLIntegrateFibreStepKernel(string name, const Platform& platform, shared_ptr<const OpenCLLBPlatform> seam, OpenCLContext& cl) :
            CoreIntegrateFibreStepKernel(name, platform, seam), particles(seam), cl(cl) {
    }
    void execute(ContextImpl& context, const FibreIntegrator& integrator) {
        particles->beginStep(context);
        try {
            CoreIntegrateFibreStepKernel::execute(context, integrator); // ends with endStep()
        }
        catch (...) {
            particles->abortStep();
            throw;
        }
    }
    void initialize(ContextImpl& context, const System& system, const FibreIntegrator& integrator, const LBFluidForce* fluid) {
        cl.initializeContexts();
        CoreIntegrateFibreStepKernel::initialize(context, system, integrator, fluid);
    }
private:
    shared_ptr<const OpenCLLBPlatform> particles;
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
    shared_ptr<const OpenCLLBPlatform> seam;
    {
        static mutex seamsMutex;
        static map<ContextImpl*, weak_ptr<const OpenCLLBPlatform> > seams;
        lock_guard<mutex> lock(seamsMutex);
        for (auto entry = seams.begin(); entry != seams.end(); )
            entry = (entry->second.expired() ? seams.erase(entry) : next(entry));
        seam = seams[&context].lock();
        if (!seam) {
            seam = make_shared<const OpenCLLBPlatform>(cl, doubleArithmetic);
            seams[&context] = seam;
        }
    }
    if (name == CalcLBFluidForceKernel::Name())
        return new CoreCalcLBFluidForceKernel(name, platform, seam);
    if (name == IntegrateFibreStepKernel::Name())
        return new OpenCLIntegrateFibreStepKernel(name, platform, seam, cl);
    throw OpenMMException((std::string("openmm-lb: tried to create kernel with illegal kernel name '")+name+"'").c_str());
}
