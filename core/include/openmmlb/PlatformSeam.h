#ifndef OPENMMLB_PLATFORMSEAM_H_
#define OPENMMLB_PLATFORMSEAM_H_

/*
 * The seam between openmm-lb's core and a platform.
 *
 * The core (core/) holds every formula and the kernels' logic: units, the lattice (D3Q15.h,
 * LBLattice.h), the fluid with its walls, solid map and links (LBFluid), the fibre dynamics
 * (FibreDynamics), checkpoints, and the two kernels built on them (CoreKernels.h). A platform
 * supplies, through LBPlatform, only what depends on where the data live and how loops run:
 *
 *   particles()     the Context's positions, velocities, forces, time and step count, in the
 *                   platform's own storage (or copies of it, made by beginStep(), written back
 *                   by endStep());
 *   createFluid()   the fluid with the platform's passes: an LBFluid subclass overriding the sweep
 *                   (collision and streaming), the link bounce-back, the coupling sums, eq. 15 at
 *                   the nodes a move turns, the field access and the population I/O (LBFluid's
 *                   virtual functions; LBFluidT is the readable one, node by node);
 *   forEachFibre()  the fibre step over the fibres (serially here, on threads where it has them);
 *   directForces()  whether the core may call the ForceImpls it knows to add their forces straight
 *                   into particles().forces (see CoreIntegrateFibreStepKernel::computeForces).
 *
 * The core provides a platform's kernel factory with CoreCalcLBFluidForceKernel and
 * CoreIntegrateFibreStepKernel, each built on the platform's LBPlatform. The integrator's kernel
 * drives the fluid's through FluidCoupling, declared here, which the fluid kernel hands out
 * (CalcLBFluidForceKernel::getCoupling): one LB step is collide(), the bodies' update, bounceBack().
 */

#include "openmmlb/LBFluid.h"
#include "openmm/Vec3.h"
#include <functional>
#include <iosfwd>
#include <mutex>
#include <vector>

namespace OpenMM {
class ContextImpl;
}

namespace OpenMMLB {

/** A Context's particle data as the platform stores them (OpenMM units). */
struct ParticleArrays {
    std::vector<OpenMM::Vec3>* positions;
    std::vector<OpenMM::Vec3>* velocities;
    std::vector<OpenMM::Vec3>* forces;
    double* time;
    long long* stepCount;
};

/** What a platform provides to the core's kernels. */
class LBPlatform {
public:
    virtual ~LBPlatform() {
    }
    virtual ParticleArrays particles(OpenMM::ContextImpl& context) const = 0;
    /**
     * The fluid with this platform's passes.
     * @param single  whether the populations are stored in single precision
     */
    virtual LBFluid* createFluid(const LBGrid& grid, const LBFluid::Parameters& parameters, bool single) const = 0;
    /** Run task(f) for every fibre f; fibres are independent of each other. */
    virtual void forEachFibre(int count, const std::function<void(int)>& task) const {
        for (int f = 0; f < count; f++)
            task(f);
    }
    /**
     * An integrator step begins, ends after changing particles()' time and step count (and positions
     * and velocities), or stops with an error: a platform whose particles() are copies of its own
     * storage makes them for the step, writes them back at its end, or drops them.
     */
    virtual void beginStep(OpenMM::ContextImpl& context) const {
    }
    virtual void endStep(OpenMM::ContextImpl& context) const {
    }
    virtual void abortStep() const {
    }
    /**
     * Around OpenMM's force pass within a step: a platform whose particles() are copies sends the
     * step's positions before it and takes the forces after it.
     */
    virtual void beforeForcePass(OpenMM::ContextImpl& context) const {
    }
    virtual void afterForcePass(OpenMM::ContextImpl& context) const {
    }
    /** Add forces (kJ/mol/nm) to these particles in the force pass under way (the fluid's on its spheres). */
    virtual void addForces(OpenMM::ContextImpl& context, const std::vector<int>& indices, const std::vector<OpenMM::Vec3>& values) const {
        std::vector<OpenMM::Vec3>& forces = *particles(context).forces;
        for (size_t i = 0; i < indices.size(); i++)
            forces[indices[i]] += values[i];
    }
    /** Whether the platform's force kernels add into particles().forces, so that the core may call them itself. */
    virtual bool directForces() const {
        return false;
    }
};

/**
 * The hydrodynamic wrench on one sphere during an LB step, as a linear function of the sphere's
 * velocity (eq. 14 is linear in the boundary velocity): W = wrench - drag * (U, Omega).
 * Units: force kJ/mol/nm, torque kJ/mol, U nm/ps, Omega 1/ps.
 */
struct SphereCoupling {
    int particle;
    /** force (0-2) and torque about the centre (3-5) that do not depend on the new velocity,
     *  including the covering/uncovering impulses (eq. 15) of the previous step */
    double wrench[6];
    /** symmetric, positive semi-definite: sum over links of 6 w rho0 J^T J, J = (c, r x c) */
    double drag[6][6];
};

/** The fluid as the integrator's kernel drives it (OpenMM units). */
class FluidCoupling {
public:
    virtual ~FluidCoupling() {
    }
    /** The step size (ps) the relaxation time was derived from. */
    virtual double getStepSize() const = 0;
    /** The lattice spacing, nm. */
    virtual double getSpacing() const = 0;
    /** The grid and which axes have walls. */
    virtual const LBGrid& getGrid() const = 0;
    /** First half of an LB step: the move of the last step's spheres (eq. 15), the sweep, and the coupling of every sphere. */
    virtual void collide(OpenMM::ContextImpl& context, std::vector<SphereCoupling>& couplings) = 0;
    /**
     * Second half: bounce-back at walls and at spheres moving with the given velocities and spins
     * (indexed by particle; eq. 13); the spheres' new positions in the Context are noted, and the
     * next collide() covers and uncovers nodes for them (eq. 15).
     */
    virtual void bounceBack(OpenMM::ContextImpl& context, const std::vector<OpenMM::Vec3>& velocities,
                            const std::vector<OpenMM::Vec3>& spins) = 0;
    /** The spins of the spheres, indexed by particle (the integrator owns them; queries show them). */
    virtual void setSpins(const std::vector<OpenMM::Vec3>& spins) = 0;
    /** Whether the fluid's Force reports the hydrodynamic forces of the last step (not while the integrator evaluates the others). */
    virtual void setForcesReported(bool reported) = 0;
    /** How often the fluid was changed from outside a step (setVelocityField, parameters, checkpoints). */
    virtual long long getOutsideChanges() const = 0;
    /** The fluid's part of the integrator's checkpoint. */
    virtual void createCheckpoint(OpenMM::ContextImpl& context, std::ostream& stream) = 0;
    virtual void loadCheckpoint(OpenMM::ContextImpl& context, std::istream& stream) = 0;
    /** Held by every query and by the integrator's whole step: a query from another thread waits for the step. */
    virtual std::recursive_mutex& getLock() = 0;
};

} // namespace OpenMMLB

#endif
