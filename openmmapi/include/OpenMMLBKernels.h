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

/**
 * The hydrodynamic wrench on one sphere during an LB step, as a linear function of the sphere's
 * velocity (eq. 14 is linear in the boundary velocity): W = wrench - drag * (U, Omega).
 * Units: force kJ/mol/nm, torque kJ/mol, U nm/ps, Omega 1/ps.
 */
struct SphereCoupling {
    int particle;
    /** force (0-2) and torque about the centre (3-5) that do not depend on the new velocity,
     *  including the covering/uncovering impulses (eq. 15) of the previous geometry update */
    double wrench[6];
    /** symmetric, positive semi-definite: sum over links of 6 w rho J^T J, J = (c, r x c) */
    double drag[6][6];
};

/**
 * The fluid of one LBFluidForce. It owns the populations. execute() reports forces and never
 * advances the fluid. One LB step is collide() followed by streamAndMoveSpheres(), called only by
 * the integrator kernel, which updates the particles in between.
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
    /** Whether execute() adds the hydrodynamic forces of the last step (off while integrating). */
    virtual void setForcesReported(bool reported) = 0;
    /**
     * First half of an LB step: collision at every fluid node, then the coupling of every sphere
     * (positions as they are now) to the post-collision populations.
     */
    virtual void collide(OpenMM::ContextImpl& context, std::vector<SphereCoupling>& couplings) = 0;
    /**
     * Second half: streaming with bounce-back at walls and at spheres moving with the given
     * velocities (indexed by particle; eq. 13), then the move of the spheres to their new positions
     * in the Context (covering and uncovering nodes, eq. 15).
     */
    virtual void streamAndMoveSpheres(OpenMM::ContextImpl& context, const std::vector<OpenMM::Vec3>& velocities,
                                      const std::vector<OpenMM::Vec3>& angularVelocities) = 0;
    /** The step size (ps) the relaxation time was derived from. */
    virtual double getStepSize() const = 0;
    virtual void getVelocityField(OpenMM::ContextImpl& context, std::vector<OpenMM::Vec3>& velocities) = 0;
    virtual void getDensityField(OpenMM::ContextImpl& context, std::vector<double>& densities) = 0;
    virtual void setVelocityField(OpenMM::ContextImpl& context, const std::vector<OpenMM::Vec3>& velocities) = 0;
    virtual void getSolidField(OpenMM::ContextImpl& context, std::vector<int>& owners) = 0;
    virtual void getSphereTorques(OpenMM::ContextImpl& context, std::vector<OpenMM::Vec3>& torques) = 0;
    /** Total fluid mass (amu) and momentum (amu nm/ps). */
    virtual void getTotals(OpenMM::ContextImpl& context, double& mass, OpenMM::Vec3& momentum) = 0;
    virtual void copyParametersToContext(OpenMM::ContextImpl& context, const LBFluidForce& force, double tau) = 0;
    virtual void createCheckpoint(OpenMM::ContextImpl& context, std::ostream& stream) = 0;
    virtual void loadCheckpoint(OpenMM::ContextImpl& context, std::istream& stream) = 0;
};

/**
 * One step of FibreIntegrator: particles, then every fluid.
 */
class IntegrateFibreStepKernel : public OpenMM::KernelImpl {
public:
    static std::string Name() {
        return "IntegrateFibreStep";
    }
    IntegrateFibreStepKernel(std::string name, const OpenMM::Platform& platform) : OpenMM::KernelImpl(name, platform) {
    }
    virtual void initialize(OpenMM::ContextImpl& context, const OpenMM::System& system, const FibreIntegrator& integrator) = 0;
    virtual void execute(OpenMM::ContextImpl& context, const FibreIntegrator& integrator) = 0;
    /** Particle kinetic energy at the full step, in kJ/mol (the fluid's is not included). */
    virtual double computeKineticEnergy(OpenMM::ContextImpl& context, const FibreIntegrator& integrator) = 0;
    virtual void getAngularVelocities(OpenMM::ContextImpl& context, std::vector<OpenMM::Vec3>& angularVelocities) = 0;
    virtual void setAngularVelocities(OpenMM::ContextImpl& context, const std::vector<OpenMM::Vec3>& angularVelocities) = 0;
    virtual void getFibreTwists(OpenMM::ContextImpl& context, int fibre, std::vector<double>& twists) = 0;
    /** Velocities or positions were set from outside: rigid bodies re-derive their angular momentum. */
    virtual void stateChanged(OpenMM::ContextImpl& context) = 0;
    virtual void createCheckpoint(OpenMM::ContextImpl& context, std::ostream& stream) = 0;
    virtual void loadCheckpoint(OpenMM::ContextImpl& context, std::istream& stream) = 0;
};

} // namespace OpenMMLB

#endif
