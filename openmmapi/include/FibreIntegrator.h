#ifndef OPENMMLB_FIBREINTEGRATOR_H_
#define OPENMMLB_FIBREINTEGRATOR_H_

#include "openmm/Integrator.h"
#include "openmm/Kernel.h"
#include "openmm/State.h"
#include "openmm/Vec3.h"
#include <iosfwd>
#include <memory>
#include <mutex>
#include <vector>

namespace OpenMMLB {

class MemoryBuffer;

/**
 * The integrator of openmm-lb. Each step advances every LBFluidForce in the System by exactly one
 * lattice-Boltzmann step (the LB step is this integrator's step size) and moves the particles with
 * leap-frog (Qi 2007, eqs. 19-26): v(t+dt/2) = v(t-dt/2) + dt F(t)/m, x(t+dt) = x(t) + dt v(t+dt/2),
 * and likewise the angular velocity of every sphere, whose moment of inertia is (2/5) m a^2.
 * Massless particles do not move or turn. As with VerletIntegrator, velocities lag positions by dt/2.
 *
 * The hydrodynamic force on a sphere is linear in its own velocity (eq. 14); that linear part is
 * taken implicitly (at the new velocity), which keeps light spheres stable, and the fluid bounces
 * back from the surface moving at that same new velocity, so the momentum of fluid plus spheres is
 * conserved exactly.
 *
 * A fibre (addFibre) is a chain of touching spheres. Each step solves, exactly and in O(N), for the
 * contact impulses that keep every bond at the sum of the two radii (the radial constraint,
 * eqs. 23-28) and the contact points moving together (the tangential no-slip constraint,
 * eqs. 29-40), both with the bond direction at mid-step, iterated to the integrator's constraint
 * tolerance (default 1e-10 of the bond length). A fibre can carry a torsional stiffness (eq. 6) or be
 * made rigid (it then moves as one rigid body). Stiff flexible fibres take several substeps per LB
 * step (setFibreSubsteps; chosen automatically by default).
 *
 * Units are OpenMM's (nm, ps, amu, kJ/mol); in Python every argument with a unit also takes an
 * openmm.unit Quantity of a compatible unit.
 *
 * The fluid's state is part of the Context: createCheckpoint()/loadCheckpoint() continue a run
 * bit-identically. Changing the step size of a Context's integrator is an error, because the fluid's
 * relaxation time was derived from it; call Context::reinitialize(true) after changing it.
 *
 * A step that fails (a body reaching a wall, a fibre's motion running away, the fluid going unstable)
 * throws an OpenMMException and leaves the Context as it was before that step: the integrator keeps
 * a checkpoint of the Context in memory, taken every setRecoveryInterval() steps, and on a failure
 * loads it and repeats the steps up to the failed one (a run repeats to the bit).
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
    /**
     * Add a fibre: a chain of touching spheres, each the next's neighbour. Fibres are fixed once a
     * Context exists.
     *
     * @param particles  the particles of the chain, in order (at least 2, each with mass)
     * @param radii      the radius of each sphere, in nm; if empty, the radii of the particles'
     *                   spheres in the System's LBFluidForce are used
     * @return the index of the fibre
     */
    int addFibre(const std::vector<int>& particles, const std::vector<double>& radii = std::vector<double>());
    /** Get the number of fibres. */
    int getNumFibres() const;
    /** Get the particles of a fibre. */
    const std::vector<int>& getFibreParticles(int fibre) const;
    /** Get the radii given for a fibre (empty if they come from the LBFluidForce). */
    const std::vector<double>& getFibreRadii(int fibre) const;
    /**
     * Make a fibre move as one rigid body (total force and torque, no internal deformation), or
     * flexible again (the default).
     */
    void setFibreRigid(int fibre, bool rigid);
    /** Get whether a fibre moves as one rigid body. */
    bool getFibreRigid(int fibre) const;
    /**
     * Set the torsional stiffness k_t of every bond of a fibre (eq. 6: the torque -k_t (phi - phi0)
     * about the bond on the second sphere, and its opposite on the first), measured in kJ/mol/rad.
     * For a solid circular section k_t = G pi a^4/(2 D) = G pi a^3/4 with shear modulus G. Zero (the
     * default) means no torsion term. The rest twist phi0 is 0.
     */
    void setFibreTorsionalStiffness(int fibre, double stiffness);
    /** Get the torsional stiffness of a fibre's bonds, measured in kJ/mol/rad (0: no torsion). */
    double getFibreTorsionalStiffness(int fibre) const;
    /**
     * Set how many substeps a flexible fibre's internal dynamics takes per LB step: the elastic
     * forces (the substep force groups, see setSubstepForceGroups, and the torsion of eq. 6) and the
     * radial and tangential constraints are advanced with h = dt/k, while the hydrodynamic coupling
     * of the LB step is held (its part linear in the sphere's own velocity stays implicit in every
     * substep, so light spheres stay stable); the fluid takes one step and sees the mean surface
     * velocity of the substeps. 0 (the default) chooses k from the fibre's stiffest elastic mode
     * (getFibreModeFrequency) so that omega h <= 1, half of leap-frog's limit 2. All flexible fibres
     * of a Context take the largest k any of them needs (the System's forces are evaluated together).
     * With k > 1, velocities lag positions by h/2. Rigid fibres need no substeps.
     *
     * @param substeps  0 (automatic) or the number of substeps, 1 or more
     */
    void setFibreSubsteps(int fibre, int substeps);
    /** Get the substeps set for a fibre (0: chosen automatically). */
    int getFibreSubsteps(int fibre) const;
    /**
     * Get the substeps per LB step the Context takes: the largest of its flexible fibres' (1 without
     * any). Needs a Context.
     */
    int getSubsteps() const;
    /**
     * Get the estimated angular frequency (1/ps) of a fibre's stiffest elastic mode, from which the
     * automatic substep count is chosen (0 for a rigid fibre). Bending is known from forces made with
     * FibreForces::bendingEnergy (as FibreBuilder makes them), torsion from the torsional stiffness;
     * for other elastic forces set the substeps yourself. Needs a Context.
     */
    double getFibreModeFrequency(int fibre) const;
    /**
     * Set the force groups evaluated at every substep: the stiff forces that hold fibres together
     * (bending). The other integration force groups (repulsion, external forces) are evaluated once
     * per LB step and held over its substeps, like the hydrodynamic force. Default: all groups.
     *
     * @param groups  a bit mask, bit g for force group g
     */
    void setSubstepForceGroups(int groups);
    /** Get the force groups evaluated at every substep (a bit mask). */
    int getSubstepForceGroups() const;
    /**
     * Set how often (in steps) the integrator refreshes the checkpoint it keeps in memory to undo a
     * failed step. The copy costs about as much as one LB step and the memory of the Context's
     * checkpoint (the fluid's populations once more); undoing a failure repeats at most this many
     * steps. 0 keeps no copy: a failed step then leaves the Context as the step left it. Default 100.
     *
     * @param steps  0 (no recovery) or the interval, 1 or more
     */
    void setRecoveryInterval(int steps);
    /** Get the interval of the recovery checkpoint, in steps (0: none). */
    int getRecoveryInterval() const;
    /**
     * Get the angular velocity of every particle, measured in 1/ps (zero for particles that are not
     * spheres). Like velocities, they lag positions by half a step. Needs a Context.
     */
    void getAngularVelocities(std::vector<OpenMM::Vec3>& angularVelocities) const;
    /** Set the angular velocity of every particle, measured in 1/ps. Needs a Context. */
    void setAngularVelocities(const std::vector<OpenMM::Vec3>& angularVelocities);
    /**
     * Get the twist of every bond of a fibre (rad), integrated from the relative spin of its two
     * spheres about the bond. Needs a Context.
     */
    void getFibreTwists(int fibre, std::vector<double>& twists) const;
    /**
     * Wait for a step that another thread is taking in this integrator's Context, and hold off the
     * next until endQuery(): call them around Context::getState (or setPositions) in a thread that is
     * not stepping, since OpenMM's force evaluation for getState shares the Context's force array with
     * the step. In Python, Context.getState does this itself. Every beginQuery() needs its endQuery(),
     * in the same thread; they nest.
     */
    void beginQuery() const;
    /** End what beginQuery() began. */
    void endQuery() const;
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
    void stateChanged(OpenMM::State::DataType changed);
private:
    void checkFibre(const char* method, int fibre) const;
    void requireNoContext(const char* method) const;
    void requireContext(const char* method) const;
    /** Keep a checkpoint of the Context in memory, to undo a failed step. */
    void takeSnapshot();
    /**
     * After a failed step: load the snapshot and repeat the steps since it, checking that they lead to
     * the particles' state before the failed step. Returns what to add to the step's error message.
     */
    std::string recover();
    struct Fibre {
        std::vector<int> particles;
        std::vector<double> radii;
        bool rigid = false;
        double torsionalStiffness = 0;
        int substeps = 0;
    };
    int substepGroups = -1;
    std::vector<Fibre> fibres;
    OpenMM::Kernel kernel;
    // recovery: the snapshot, whether it holds the Context's past, the steps since, and the changes
    // made from outside (positions, velocities, parameters, the fluid) it was taken after
    int recoveryInterval = 100;
    std::shared_ptr<MemoryBuffer> snapshot;
    bool snapshotValid = false, inSnapshot = false; // inSnapshot: the Context's checkpoint calls are for the snapshot
    int stepsSinceSnapshot = 0;
    long long outsideChanges = 0, snapshotChanges = 0;
    std::vector<OpenMM::Vec3> beforePositions, beforeVelocities, beforeSpins;
    /** Held by every LB step and between beginQuery() and endQuery(). */
    std::shared_ptr<std::recursive_mutex> stepLock = std::make_shared<std::recursive_mutex>();
};

} // namespace OpenMMLB

#endif
