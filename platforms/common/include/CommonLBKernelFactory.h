#ifndef OPENMMLB_COMMONLBKERNELFACTORY_H_
#define OPENMMLB_COMMONLBKERNELFACTORY_H_

/*
 * What the OpenCL and CUDA kernel factories share: one device per Context, the seam (CommonLBPlatform)
 * made once per Context over the backend, the arithmetic from the platform's Precision, and the
 * integrator kernel that sets up OpenMM's device contexts first.
 */

#include "CommonLBPlatform.h"
#include "openmmlb/CoreKernels.h"
#include "openmmlb/PluginSupport.h"
#include "LBFluidForce.h"
#include "openmm/OpenMMException.h"
#include "openmm/internal/ContextImpl.h"
#include <memory>
#include <sstream>
#include <string>
#include <vector>

namespace OpenMMLB {

/**
 * The core's integrator kernel; as every integrator's kernel on OpenMM's GPU platforms, it sets up
 * the platform's device contexts (their particle arrays) when it is initialised.
 */
template <class DeviceContext>
class DeviceIntegrateFibreStepKernel : public CoreIntegrateFibreStepKernel {
public:
    DeviceIntegrateFibreStepKernel(std::string name, const OpenMM::Platform& platform, std::shared_ptr<const LBPlatform> seam, DeviceContext& device) :
            CoreIntegrateFibreStepKernel(name, platform, seam), device(device) {
    }
    void initialize(OpenMM::ContextImpl& context, const OpenMM::System& system, const FibreIntegrator& integrator, const LBFluidForce* fluid) {
        device.initializeContexts();
        CoreIntegrateFibreStepKernel::initialize(context, system, integrator, fluid);
    }
private:
    DeviceContext& device;
};

/** The kernel called name for a Context on the given device contexts (OpenMM's PlatformData's), over Backend. */
template <class Backend, class DeviceContext>
OpenMM::KernelImpl* createDeviceKernel(const std::string& name, const OpenMM::Platform& platform, OpenMM::ContextImpl& context,
                                       const std::vector<DeviceContext*>& contexts, const std::string& platformName) {
    if (contexts.size() != 1) {
        std::stringstream msg;
        msg << (name == IntegrateFibreStepKernel::Name() ? "FibreIntegrator" : "LBFluidForce") << ": this Context spans "
            << contexts.size() << " " << platformName << " devices (DeviceIndex lists several); openmm-lb runs on one: give one DeviceIndex";
        throw OpenMM::OpenMMException(msg.str());
    }
    DeviceContext& device = *contexts[0];
    // The arithmetic follows the platform's Precision: single in float, mixed and double in double.
    const bool doubleArithmetic = device.getUseDoublePrecision() || device.getUseMixedPrecision();
    // One seam per Context, shared by its fluid and its integrator (the particles' copies are the step's).
    const std::shared_ptr<const CommonLBPlatform> seam = sharedPerContext<const CommonLBPlatform>(context, [&]() {
        return std::make_shared<const CommonLBPlatform>(std::unique_ptr<const CommonLBBackend>(new Backend(device)), doubleArithmetic);
    });
    if (name == CalcLBFluidForceKernel::Name())
        return new CoreCalcLBFluidForceKernel(name, platform, seam);
    if (name == IntegrateFibreStepKernel::Name())
        return new DeviceIntegrateFibreStepKernel<DeviceContext>(name, platform, seam, device);
    throw OpenMM::OpenMMException("openmm-lb: tried to create kernel with illegal kernel name '" + name + "'");
}

} // namespace OpenMMLB

#endif
