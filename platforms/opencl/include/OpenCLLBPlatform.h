#ifndef OPENMMLB_OPENCLLBPLATFORM_H_
#define OPENMMLB_OPENCLLBPLATFORM_H_

#include "openmmlb/PlatformSeam.h"
#include "openmm/Vec3.h"
#include <vector>

namespace OpenMM {
class OpenCLContext;
}

namespace OpenMMLB {

/**
 * The OpenCL platform's side of the seam. The fluid lives on the device (OpenCLLBFluid); the
 * particles stay in OpenMM's OpenCL arrays, and particles() gives copies of them (downloaded, in
 * the System's order), whose time and step count endStep() writes back. So far the kernels take
 * only fixed (massless) particles, which a step does not move: fibres, free particles and spheres
 * are refused when the Context is made (OpenCLLBKernelFactory.cpp).
 */
class OpenCLLBPlatform : public LBPlatform {
public:
    OpenCLLBPlatform(OpenMM::OpenCLContext& cl, bool doubleArithmetic) : cl(cl), doubleArithmetic(doubleArithmetic) {
    }
    ParticleArrays particles(OpenMM::ContextImpl& context) const;
    void endStep(OpenMM::ContextImpl& context) const;
    LBFluid* createFluid(const LBGrid& grid, const LBFluid::Parameters& parameters, bool single) const;
private:
    OpenMM::OpenCLContext& cl;
    const bool doubleArithmetic;
    mutable std::vector<OpenMM::Vec3> positions, velocities, forces;
    mutable double time = 0;
    mutable long long stepCount = 0;
};

} // namespace OpenMMLB

#endif
