#ifndef OPENMMLB_COREKERNELS_H_
#define OPENMMLB_COREKERNELS_H_

/*
 * The kernels of openmm-lb, written once for every platform on the seam of PlatformSeam.h: unit
 * conversion, the bookkeeping of spheres between force and integrator, field queries, checkpoints
 * and the integrator's step. A platform's kernel factory makes them with its LBPlatform.
 */

#include "OpenMMLBKernels.h"
#include "openmmlb/FibreDynamics.h"
#include "openmmlb/LBFluid.h"
#include "openmmlb/LatticeUnits.h"
#include "openmmlb/PairRepulsion.h"
#include "openmmlb/PlatformSeam.h"
#include "openmm/Kernel.h"
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <vector>

namespace OpenMMLB {

class CoreCalcLBFluidForceKernel : public CalcLBFluidForceKernel, public FluidCoupling {
public:
    CoreCalcLBFluidForceKernel(std::string name, const OpenMM::Platform& platform, std::shared_ptr<const LBPlatform> seam) :
            CalcLBFluidForceKernel(name, platform), seam(seam) {
    }
    void initialize(const OpenMM::System& system, const LBFluidForce& force, double stepSize, double tau);
    double execute(OpenMM::ContextImpl& context, bool includeForces, bool includeEnergy);
    void getVelocityField(OpenMM::ContextImpl& context, std::vector<OpenMM::Vec3>& velocities);
    void getDensityField(OpenMM::ContextImpl& context, std::vector<double>& densities);
    void setVelocityField(OpenMM::ContextImpl& context, const std::vector<OpenMM::Vec3>& velocities);
    void getSolidField(OpenMM::ContextImpl& context, std::vector<int>& owners);
    void getSphereTorques(OpenMM::ContextImpl& context, std::vector<OpenMM::Vec3>& torques);
    void getWallForces(OpenMM::ContextImpl& context, std::vector<OpenMM::Vec3>& forces);
    void getParticleStresslets(OpenMM::ContextImpl& context, std::vector<double>& stresslets, std::vector<OpenMM::Vec3>& forces);
    void getTotals(OpenMM::ContextImpl& context, double& mass, OpenMM::Vec3& momentum);
    std::string getKernelVariant(OpenMM::ContextImpl& context);
    void copyParametersToContext(OpenMM::ContextImpl& context, const LBFluidForce& force, double tau);
    void createCheckpoint(OpenMM::ContextImpl& context, std::ostream& stream);
    void loadCheckpoint(OpenMM::ContextImpl& context, std::istream& stream);
    void createFluidState(OpenMM::ContextImpl& context, std::ostream& stream);
    void loadFluidState(OpenMM::ContextImpl& context, std::istream& stream);
    FluidCoupling* getCoupling() {
        return this;
    }

    // ---- FluidCoupling: for the integrator's kernel ----
    void setForcesReported(bool reported) {
        forcesReported = reported;
    }
    double getStepSize() const {
        return units.step();
    }
    double getSpacing() const {
        return units.spacing();
    }
    const LBGrid& getGrid() const {
        return grid;
    }
    void collide(OpenMM::ContextImpl& context, std::vector<SphereCoupling>& couplings);
    void bounceBack(OpenMM::ContextImpl& context, const std::vector<OpenMM::Vec3>& velocities, const std::vector<OpenMM::Vec3>& spins);
    void setSpins(const std::vector<OpenMM::Vec3>& spins);
    long long getOutsideChanges() const {
        return outsideChanges;
    }
    std::recursive_mutex& getLock() {
        return lock;
    }
private:
    /** What a checkpoint and a fluid state hold after their section header (the core's layout, the same on every platform). */
    void writeStateBody(std::ostream& stream);
    void readStateBody(std::istream& stream);
    /** The fluid parameters of a force, converted to lattice units. */
    LBFluid::Parameters latticeParameters(const LBFluidForce& force, double tau) const;
    /** The spheres at the Context's current positions and velocities (lattice units). */
    std::vector<LBFluid::Sphere> spheresNow(OpenMM::ContextImpl& context) const;
    /**
     * Bring the solid map to the particles: after a step, move the spheres there with covering and
     * uncovering (only at the start of the next step: allowMove); if anything else moved them, place
     * them from scratch. Queries leave a pending move alone: between steps the map shows where the
     * spheres were at the start of the last step.
     */
    void synchronizeSpheres(OpenMM::ContextImpl& context, bool allowMove);
    std::shared_ptr<const LBPlatform> seam;
    LatticeUnits units;
    LBGrid grid;
    bool forcesReported = true;
    std::vector<int> sphereParticles;
    std::vector<double> sphereRadii;
    std::vector<OpenMM::Vec3> sphereSpins; // per sphere, 1/ps
    std::unique_ptr<LBFluid> fluid;
    /**
     * Spheres placed from outside (the first step, or setPositions): free spheres must lie inside the
     * walls and overlap no other sphere, and every sphere must cover a node.
     */
    void checkPlacement(OpenMM::ContextImpl& context, const std::vector<LBFluid::Sphere>& spheres) const;
    void checkCoverage() const;
    /** Refuse a grid larger than the memory available, before allocating it. */
    void checkMemory(bool single, bool solids) const;
    /** The periodic box must still be the grid's. */
    void checkBox(OpenMM::ContextImpl& context) const;
    /** Where the last step moved the spheres to, with their velocities; the next step's collide() moves the map there. */
    std::vector<LBFluid::Sphere> target;
    long long outsideChanges = 0;
    std::recursive_mutex lock;
};

class CoreIntegrateFibreStepKernel : public IntegrateFibreStepKernel {
public:
    CoreIntegrateFibreStepKernel(std::string name, const OpenMM::Platform& platform, std::shared_ptr<const LBPlatform> seam) :
            IntegrateFibreStepKernel(name, platform), seam(seam) {
    }
    void initialize(OpenMM::ContextImpl& context, const OpenMM::System& system, const FibreIntegrator& integrator,
                    const LBFluidForce* fluid);
    void execute(OpenMM::ContextImpl& context, const FibreIntegrator& integrator);
    double computeKineticEnergy(OpenMM::ContextImpl& context, const FibreIntegrator& integrator);
    void getAngularVelocities(OpenMM::ContextImpl& context, std::vector<OpenMM::Vec3>& angularVelocities);
    void setAngularVelocities(OpenMM::ContextImpl& context, const std::vector<OpenMM::Vec3>& angularVelocities);
    void getFibreTwists(OpenMM::ContextImpl& context, int fibre, std::vector<double>& twists);
    int getSubsteps(OpenMM::ContextImpl& context) {
        return substeps;
    }
    double getFibreModeFrequency(OpenMM::ContextImpl& context, int fibre) {
        return fibres[fibre].modeFrequency;
    }
    void createCheckpoint(OpenMM::ContextImpl& context, std::ostream& stream);
    void loadCheckpoint(OpenMM::ContextImpl& context, std::istream& stream);
    void createSnapshot(OpenMM::ContextImpl& context, std::ostream& stream);
    void loadSnapshot(OpenMM::ContextImpl& context, std::istream& stream);
    void stateChanged(OpenMM::ContextImpl& context);
    void forcesChanged(OpenMM::ContextImpl& context);
    long long getFluidChanges(OpenMM::ContextImpl& context) {
        return fluid == NULL ? 0 : fluid->getOutsideChanges();
    }
private:
    struct Fibre {
        std::vector<int> particles;
        std::vector<double> radii;
        bool rigid;
        double torsionalStiffness;
        std::vector<double> twist;    // per bond, rad
        OpenMM::Vec3 angularMomentum; // rigid fibres: L about the centre of mass
        bool angularMomentumKnown;    // false until derived from the particles' velocities
        // rigid fibres after a checkpoint was loaded: its particles' positions and velocities as loaded,
        // so that the Context's notices that follow a load (OpenMM's stateChanged) keep the loaded L
        std::vector<OpenMM::Vec3> loadedPositions, loadedVelocities;
        double bendingConstant = 0;   // the largest kb = EI/D of its joints (kJ/mol), from FibreForces' bending
        double modeFrequency = 0;     // estimated omega of the stiffest elastic mode, 1/ps
        int substeps = 1;             // what this fibre needs (set or automatic)
        // the runaway check: the neighbours' relative spins of the last substep, and for how many
        // substeps in a row they flipped sign and grew, by what factor
        std::vector<OpenMM::Vec3> lastSpins;
        double lastSpinSize = 0, growth = 1;
        int flips = 0;
        // flexible fibres: (M + h Gamma)^-1 of its spheres, computed at the first substep of an LB
        // step (the drag is held over the step), and the substep's work arrays
        std::vector<Mat6> inverseMasses;
        std::vector<OpenMM::Vec3> R, spins, midBonds;
        std::vector<BodyTerms> bodies;
        std::vector<Twist> old, next;
    };
    /**
     * Forces of the Forces in these groups, but for the fluid's hydrodynamic ones, at the current
     * positions, into the platform's force array (zero if no Force is in the groups).
     */
    void computeForces(OpenMM::ContextImpl& context, int groups);
    /** What computeForces evaluates itself: the bond kernels it calls and the repulsions it computes. */
    struct DirectForces {
        std::vector<OpenMM::ForceImpl*> impls;
        std::vector<std::shared_ptr<PairRepulsion> > repulsions;
    };
    /**
     * The Forces of these groups but the fluid's (none if it is alone) if each is a custom bond or
     * compound bond force without energy-parameter derivatives, a CustomExternalForce, a
     * HarmonicBondForce or the repulsion of eq. 18 (PairRepulsion), and (when there are any) the
     * System has no virtual sites: on the Reference and CPU platforms the bond kernels add straight
     * into the platform's force array, so computeForces calls them itself and skips the platform's
     * force-pass set-up (on the CPU platform two wake-ups of its thread pool, which cost more than a
     * fibre's bending forces), and evaluates the repulsion itself, in a fixed order.
     * NULL otherwise: the whole pass. Cached per group mask.
     */
    const DirectForces* directForces(OpenMM::ContextImpl& context, int groups);
    /** The largest bending constant kb of each fibre's joints, from the System's FibreForces bending forces. */
    void findBendingConstants(const OpenMM::System& system, int groups);
    /**
     * One fibre's (sub)step of length h with the hydrodynamic terms `bodies` and the explicit forces
     * `forces` (the fibre's torsion is added here); adds weight times the new surface twists to what
     * the fluid sees. firstSubstep: the first (or only) substep of this LB step.
     */
    void updateFibre(int index, double h, const std::vector<BodyTerms>& bodies, const std::vector<OpenMM::Vec3>& forces,
                     std::vector<OpenMM::Vec3>& positions, std::vector<OpenMM::Vec3>& velocities, double weight,
                     std::vector<OpenMM::Vec3>& surfaceVelocities, std::vector<OpenMM::Vec3>& surfaceSpins, bool firstSubstep);
    /**
     * Stop the step if a free sphere reached a wall (its surface beyond it), naming the sphere, the wall and
     * the forces of this step on it: the System's (systemForces) and the fluid's explicit part (bodies).
     */
    void checkWalls(const std::vector<OpenMM::Vec3>& positions, const std::vector<OpenMM::Vec3>& velocities,
                    const std::vector<OpenMM::Vec3>& systemForces,
                    const std::vector<BodyTerms>& bodies) const;
    /** The error for a fibre whose internal motion ran away, naming its stiffness and omega h. */
    std::string unstableFibreMessage(int index, double h, const std::string& what) const;
    std::vector<double> masses, radii;   // radius 0: not a sphere
    std::vector<int> particleFibre;      // -1: not in a fibre
    std::vector<Fibre> fibres;
    std::vector<OpenMM::Vec3> angularVelocities;
    std::shared_ptr<const LBPlatform> seam;
    OpenMM::Kernel fluidKernel;          // the LBFluidForce's kernel (the handle keeps it alive)
    FluidCoupling* fluid = NULL;         // NULL without an LBFluidForce
    double tolerance;
    const LBFluidForce* fluidForce = NULL;
    int substeps = 1;                    // per LB step, the largest of the flexible fibres'
    std::map<int, std::pair<bool, DirectForces> > direct; // see directForces
    std::vector<OpenMM::Vec3> firstForces, heldForces, meanForces; // with substeps: the forces at x(t) (all, held groups), their mean
    std::recursive_mutex lock;            // held by the step and by every query (see the fluid's)
};

} // namespace OpenMMLB

#endif
