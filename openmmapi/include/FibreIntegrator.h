#ifndef OPENMMLB_FIBREINTEGRATOR_H_
#define OPENMMLB_FIBREINTEGRATOR_H_

#include "openmm/Integrator.h"
#include "openmm/Kernel.h"
#include <iosfwd>

namespace OpenMMLB {

/**
 * The integrator of openmm-lb. Each step advances every LBFluidForce in the System by exactly one
 * lattice-Boltzmann step (the LB step is this integrator's step size) and moves the particles with
 * leap-frog (Qi 2007, eqs. 25-26): v(t+dt/2) = v(t-dt/2) + dt F(t)/m, x(t+dt) = x(t) + dt v(t+dt/2).
 * Massless particles do not move. As with VerletIntegrator, velocities lag positions by dt/2.
 *
 * The fluid's state is part of the Context: createCheckpoint()/loadCheckpoint() continue a run
 * bit-identically. Changing the step size of a Context's integrator is an error, because the fluid's
 * relaxation time was derived from it; call Context::reinitialize(true) after changing it.
 */
class FibreIntegrator : public OpenMM::Integrator {
public:
    /**
     * @param stepSize  the step size, measured in ps (positive)
     */
    explicit FibreIntegrator(double stepSize);
    /**
     * Advance the simulation.
     *
     * @param steps  the number of steps to take
     */
    void step(int steps);
protected:
    void initialize(OpenMM::ContextImpl& context);
    void cleanup();
    std::vector<std::string> getKernelNames();
    double computeKineticEnergy();
    bool kineticEnergyRequiresForce() const {
        return true;
    }
    double getVelocityTimeOffset() const {
        return getStepSize()/2;
    }
    void createCheckpoint(std::ostream& stream) const;
    void loadCheckpoint(std::istream& stream);
private:
    OpenMM::Kernel kernel;
};

} // namespace OpenMMLB

#endif
