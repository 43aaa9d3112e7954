#ifndef OPENMMLB_KERNELS_H_
#define OPENMMLB_KERNELS_H_

#include "FibreIntegrator.h"
#include "LBFluidForce.h"
#include "openmm/KernelImpl.h"
#include "openmm/Platform.h"
#include "openmm/System.h"
#include "openmm/Vec3.h"
#include <iosfwd>
#include <string>
#include <vector>

namespace OpenMMLB {

class FluidCoupling;

/**
 * The fluid of an LBFluidForce. It owns the populations. execute() reports the hydrodynamic forces
 * of the last step and never advances the fluid: only the FibreIntegrator's kernel does.
 */
class CalcLBFluidForceKernel : public OpenMM::KernelImpl {
public:
    static std::string Name() {
        return "CalcLBFluidForce";
    }
    CalcLBFluidForceKernel(std::string name, const OpenMM::Platform& platform) : OpenMM::KernelImpl(name, platform) {
    }
    /**
     * @param system    the System
     * @param force     the LBFluidForce
     * @param stepSize  the LB step dt, in ps (the integrator's step size)
     * @param tau       the relaxation time derived from it
     */
    virtual void initialize(const OpenMM::System& system, const LBFluidForce& force, double stepSize, double tau) = 0;
    /** Add the fluid's forces on particles; returns the energy (always 0: the fluid has no potential). */
    virtual double execute(OpenMM::ContextImpl& context, bool includeForces, bool includeEnergy) = 0;
    virtual void getVelocityField(OpenMM::ContextImpl& context, std::vector<OpenMM::Vec3>& velocities) = 0;
    virtual void getDensityField(OpenMM::ContextImpl& context, std::vector<double>& densities) = 0;
    virtual void setVelocityField(OpenMM::ContextImpl& context, const std::vector<OpenMM::Vec3>& velocities) = 0;
    virtual void getSolidField(OpenMM::ContextImpl& context, std::vector<int>& owners) = 0;
    virtual void getSphereTorques(OpenMM::ContextImpl& context, std::vector<OpenMM::Vec3>& torques) = 0;
    /** The force of the last step on each wall, forces[2*axis + side]. */
    virtual void getWallForces(OpenMM::ContextImpl& context, std::vector<OpenMM::Vec3>& forces) = 0;
    /** Per sphere, the stresslet of its links in the last step (9 values, row-major) and their force. */
    virtual void getParticleStresslets(OpenMM::ContextImpl& context, std::vector<double>& stresslets, std::vector<OpenMM::Vec3>& forces) = 0;
    /** Total fluid mass (amu) and momentum (amu nm/ps). */
    virtual void getTotals(OpenMM::ContextImpl& context, double& mass, OpenMM::Vec3& momentum) = 0;
    /** Which kernel variant a step runs, in words. */
    virtual std::string getKernelVariant(OpenMM::ContextImpl& context) = 0;
    virtual void copyParametersToContext(OpenMM::ContextImpl& context, const LBFluidForce& force, double tau) = 0;
    virtual void createCheckpoint(OpenMM::ContextImpl& context, std::ostream& stream) = 0;
    virtual void loadCheckpoint(OpenMM::ContextImpl& context, std::istream& stream) = 0;
    /** The fluid's state as createCheckpoint writes it, readable by loadFluidState on any platform. */
    virtual void createFluidState(OpenMM::ContextImpl& context, std::ostream& stream) = 0;
    virtual void loadFluidState(OpenMM::ContextImpl& context, std::istream& stream) = 0;
    /** The fluid as the FibreIntegrator's kernel drives it through an LB step (PlatformSeam.h in the core). */
    virtual FluidCoupling* getCoupling() = 0;
};

/**
 * One step of FibreIntegrator: the particles and the fluid of the System's LBFluidForce.
 */
class IntegrateFibreStepKernel : public OpenMM::KernelImpl {
public:
    static std::string Name() {
        return "IntegrateFibreStep";
    }
    IntegrateFibreStepKernel(std::string name, const OpenMM::Platform& platform) : OpenMM::KernelImpl(name, platform) {
    }
    /**
     * @param context     the Context
     * @param system      the System
     * @param integrator  the FibreIntegrator
     * @param fluid       the System's LBFluidForce, or NULL if it has none
     */
    virtual void initialize(OpenMM::ContextImpl& context, const OpenMM::System& system, const FibreIntegrator& integrator,
                            const LBFluidForce* fluid) = 0;
    virtual void execute(OpenMM::ContextImpl& context, const FibreIntegrator& integrator) = 0;
    /** Particle kinetic energy at the full step, in kJ/mol (the fluid's is not included). */
    virtual double computeKineticEnergy(OpenMM::ContextImpl& context, const FibreIntegrator& integrator) = 0;
    virtual void getAngularVelocities(OpenMM::ContextImpl& context, std::vector<OpenMM::Vec3>& angularVelocities) = 0;
    virtual void setAngularVelocities(OpenMM::ContextImpl& context, const std::vector<OpenMM::Vec3>& angularVelocities) = 0;
    virtual void getFibreTwists(OpenMM::ContextImpl& context, int fibre, std::vector<double>& twists) = 0;
    /** The substeps per LB step in use (the largest of the flexible fibres'). */
    virtual int getSubsteps(OpenMM::ContextImpl& context) = 0;
    /** The estimated angular frequency (1/ps) of a fibre's stiffest elastic mode (0: rigid). */
    virtual double getFibreModeFrequency(OpenMM::ContextImpl& context, int fibre) = 0;
    /** Velocities or positions were set from outside: rigid bodies re-derive their angular momentum. */
    virtual void stateChanged(OpenMM::ContextImpl& context) = 0;
    /** A Force's parameters were updated in the Context (updateParametersInContext): drop what was read from the Forces. */
    virtual void forcesChanged(OpenMM::ContextImpl& context) {
    }
    virtual void createCheckpoint(OpenMM::ContextImpl& context, std::ostream& stream) = 0;
    virtual void loadCheckpoint(OpenMM::ContextImpl& context, std::istream& stream) = 0;
    /**
     * The same state as a checkpoint's, without the frame and checksum: the recovery copy that never
     * leaves memory, written and read at the speed of a copy.
     */
    virtual void createSnapshot(OpenMM::ContextImpl& context, std::ostream& stream) = 0;
    virtual void loadSnapshot(OpenMM::ContextImpl& context, std::istream& stream) = 0;
    /**
     * A count of the changes made to the fluid from outside a step (setVelocityField, new parameters,
     * a loaded checkpoint): the integrator's recovery snapshot is valid only while it stays the same.
     */
    virtual long long getFluidChanges(OpenMM::ContextImpl& context) = 0;
};

} // namespace OpenMMLB

#endif
