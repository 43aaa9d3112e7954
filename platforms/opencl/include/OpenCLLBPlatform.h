#ifndef OPENMMLB_OPENCLLBPLATFORM_H_
#define OPENMMLB_OPENCLLBPLATFORM_H_

#include "openmmlb/PlatformSeam.h"
#include "openmm/Vec3.h"
#include "openmm/opencl/OpenCLArray.h"
#include <vector>

namespace OpenMM {
class OpenCLContext;
}

namespace OpenMMLB {

/**
 * The OpenCL platform's side of the seam (one per Context, shared by its two kernels). The fluid
 * lives on the device (OpenCLLBFluid); the particles stay in OpenMM's OpenCL arrays, and particles()
 * gives copies of them (downloaded, in the System's order): within a step the copies made by
 * beginStep(), whose time and step count endStep() writes back; outside a step fresh ones. So far
 * the kernels take only fixed (massless) particles, spheres among them, which a step neither moves
 * nor needs the forces of (the copies of the forces are not renewed after the step's force passes):
 * fibres and particles with mass are refused when the Context is made (OpenCLLBKernelFactory.cpp).
 * The fluid's forces on its spheres go into OpenMM's force accumulation on the device (addForces).
 */
class OpenCLLBPlatform : public LBPlatform {
public:
    OpenCLLBPlatform(OpenMM::OpenCLContext& cl, bool doubleArithmetic) : cl(cl), doubleArithmetic(doubleArithmetic) {
    }
    ParticleArrays particles(OpenMM::ContextImpl& context) const;
    /** Copy the particles once for the step that begins. */
    void beginStep(OpenMM::ContextImpl& context) const;
    void endStep(OpenMM::ContextImpl& context) const;
    /** A step that stopped with an error: the copies are no longer the step's. */
    void abortStep() const {
        stepping = false;
    }
    LBFluid* createFluid(const LBGrid& grid, const LBFluid::Parameters& parameters, bool single) const;
    /** Into OpenMM's 64-bit fixed-point force accumulation on the device (the fluid's forces on its spheres). */
    void addForces(OpenMM::ContextImpl& context, const std::vector<int>& indices, const std::vector<OpenMM::Vec3>& values) const;
private:
    mutable cl::Kernel addForcesKernel;
    mutable OpenMM::OpenCLArray forceIndices, forceValues;
    OpenMM::OpenCLContext& cl;
    const bool doubleArithmetic;
    mutable std::vector<OpenMM::Vec3> positions, velocities, forces;
    mutable double time = 0;
    mutable long long stepCount = 0;
    mutable bool stepping = false;
    void copy(OpenMM::ContextImpl& context) const;
};

} // namespace OpenMMLB

#endif
