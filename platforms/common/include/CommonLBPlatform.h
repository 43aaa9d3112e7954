#ifndef OPENMMLB_COMMONLBPLATFORM_H_
#define OPENMMLB_COMMONLBPLATFORM_H_

#include "openmmlb/PlatformSeam.h"
#include "openmm/Vec3.h"
#include "openmm/Kernel.h"
#include "openmm/kernels.h"
#include "CommonLBBackend.h"
#include "openmm/common/ComputeArray.h"
#include <memory>
#include <vector>

namespace OpenMMLB {

/**
 * A compute device's side of the seam (OpenCL or CUDA, written once; one per Context, shared by its
 * two kernels). The fluid lives on the device (CommonLBFluid); the particles stay in OpenMM's arrays, and particles()
 * gives copies of them (downloaded, in the System's order): within a step the copies made by
 * beginStep(), which the core's fibre and particle update changes on the host; the positions go to
 * the device before each of the step's force passes and the forces come back after it, and
 * endStep() writes positions, velocities, time and step count back. Outside a step particles()
 * gives fresh copies. OpenMM may store the particles rounded (the Precision single or mixed): where its
 * arrays still hold what the last step left there, the copies keep that step's exact values. The fluid's forces on its spheres go into OpenMM's force accumulation on the
 * device (addForces).
 */
class CommonLBPlatform : public LBPlatform {
public:
    /** The backend (kept alive with the seam) and the arithmetic (the platform's Precision). */
    CommonLBPlatform(std::unique_ptr<const CommonLBBackend> backend, bool doubleArithmetic) :
            backend(std::move(backend)), doubleArithmetic(doubleArithmetic) {
    }
    ParticleArrays particles(OpenMM::ContextImpl& context) const;
    /** Copy the particles once for the step that begins. */
    void beginStep(OpenMM::ContextImpl& context) const;
    void endStep(OpenMM::ContextImpl& context) const;
    /** A step that stopped with an error: the copies are no longer the step's. */
    void abortStep() const {
        stepping = false;
        kept = false;
    }
    void beforeForcePass(OpenMM::ContextImpl& context) const;
    void afterForcePass(OpenMM::ContextImpl& context) const;
    LBFluid* createFluid(const LBGrid& grid, const LBFluid::Parameters& parameters, bool single) const;
    /** Into OpenMM's 64-bit fixed-point force accumulation on the device (the fluid's forces on its spheres). */
    void addForces(OpenMM::ContextImpl& context, const std::vector<int>& indices, const std::vector<OpenMM::Vec3>& values) const;
private:
    mutable OpenMM::ComputeKernel addForcesKernel;
    mutable OpenMM::ComputeArray forceIndices, forceValues;
    const std::unique_ptr<const CommonLBBackend> backend;
    const bool doubleArithmetic;
    mutable std::vector<OpenMM::Vec3> positions, velocities, forces;
    // OpenMM's particles as the last step left them (kept: the copies are that step's, exact), and a fresh download
    mutable std::vector<OpenMM::Vec3> keptPositions, keptVelocities, freshPositions, freshVelocities;
    mutable bool kept = false;
    mutable double time = 0;
    mutable long long stepCount = 0;
    mutable bool stepping = false;
    mutable int moving = -1; // whether any particle has mass (-1: not known yet)
    void copy(OpenMM::ContextImpl& context, bool withForces) const;
    /** OpenMM's own kernel for the particle arrays (ContextImpl's setters would also tell the integrator
     *  that the state changed from outside, which a step's own update is not). */
    OpenMM::UpdateStateDataKernel& stateData(OpenMM::ContextImpl& context) const;
    /** The copies' positions (and velocities) into OpenMM's arrays. */
    void sendParticles(OpenMM::ContextImpl& context, bool withVelocities) const;
    mutable OpenMM::Kernel stateKernel;
    mutable bool haveStateKernel = false;
};

} // namespace OpenMMLB

#endif
