#ifndef OPENMMLB_REFERENCELBKERNELS_H_
#define OPENMMLB_REFERENCELBKERNELS_H_

#include "OpenMMLBKernels.h"
#include "ReferenceFibreDynamics.h"
#include "ReferenceLBFluid.h"
#include "internal/LatticeUnits.h"
#include "openmm/Kernel.h"
#include <memory>
#include <vector>

namespace OpenMMLB {

class ReferenceCalcLBFluidForceKernel : public CalcLBFluidForceKernel {
public:
    ReferenceCalcLBFluidForceKernel(std::string name, const OpenMM::Platform& platform) : CalcLBFluidForceKernel(name, platform) {
    }
    void initialize(const OpenMM::System& system, const LBFluidForce& force, double stepSize, double tau);
    double execute(OpenMM::ContextImpl& context, bool includeForces, bool includeEnergy);
    void setForcesReported(bool reported) {
        forcesReported = reported;
    }
    void collide(OpenMM::ContextImpl& context, std::vector<SphereCoupling>& couplings);
    void streamAndMoveSpheres(OpenMM::ContextImpl& context, const std::vector<OpenMM::Vec3>& velocities,
                              const std::vector<OpenMM::Vec3>& angularVelocities);
    double getStepSize() const {
        return units.step();
    }
    void getVelocityField(OpenMM::ContextImpl& context, std::vector<OpenMM::Vec3>& velocities);
    void getDensityField(OpenMM::ContextImpl& context, std::vector<double>& densities);
    void setVelocityField(OpenMM::ContextImpl& context, const std::vector<OpenMM::Vec3>& velocities);
    void getSolidField(OpenMM::ContextImpl& context, std::vector<int>& owners);
    void getSphereTorques(OpenMM::ContextImpl& context, std::vector<OpenMM::Vec3>& torques);
    void getTotals(OpenMM::ContextImpl& context, double& mass, OpenMM::Vec3& momentum);
    void copyParametersToContext(OpenMM::ContextImpl& context, const LBFluidForce& force, double tau);
    void createCheckpoint(OpenMM::ContextImpl& context, std::ostream& stream);
    void loadCheckpoint(OpenMM::ContextImpl& context, std::istream& stream);
private:
    /** The fluid parameters of a force, converted to lattice units. */
    ReferenceLBFluid::Parameters latticeParameters(const LBFluidForce& force, double tau) const;
    /** The spheres at the Context's current positions, with the given velocities (lattice units). */
    std::vector<ReferenceLBFluid::Sphere> spheresAt(OpenMM::ContextImpl& context, const std::vector<OpenMM::Vec3>* velocities,
                                                     const std::vector<OpenMM::Vec3>* angularVelocities) const;
    /**
     * Bring the solid map to the particles' positions: after an integrator step, move the spheres
     * there (covering/uncovering, eq. 15); if anything else moved them, place them from scratch.
     * Queries leave a pending move alone (the map then shows where the spheres were at the step's start).
     */
    void synchronizeSpheres(OpenMM::ContextImpl& context, bool allowMove);
    LatticeUnits units;
    int gridSize[3];
    bool wallAxes[3];
    bool forcesReported = true;
    std::vector<int> sphereParticles;
    std::vector<double> sphereRadii;
    std::unique_ptr<ReferenceLBFluid> fluid;
    /** Where the last step moved the spheres to, with their velocities; applied at the next collide(). */
    std::vector<ReferenceLBFluid::Sphere> target;
};

class ReferenceIntegrateFibreStepKernel : public IntegrateFibreStepKernel {
public:
    ReferenceIntegrateFibreStepKernel(std::string name, const OpenMM::Platform& platform) : IntegrateFibreStepKernel(name, platform) {
    }
    void initialize(OpenMM::ContextImpl& context, const OpenMM::System& system, const FibreIntegrator& integrator);
    void execute(OpenMM::ContextImpl& context, const FibreIntegrator& integrator);
    double computeKineticEnergy(OpenMM::ContextImpl& context, const FibreIntegrator& integrator);
    void getAngularVelocities(OpenMM::ContextImpl& context, std::vector<OpenMM::Vec3>& angularVelocities);
    void setAngularVelocities(OpenMM::ContextImpl& context, const std::vector<OpenMM::Vec3>& angularVelocities);
    void getFibreTwists(OpenMM::ContextImpl& context, int fibre, std::vector<double>& twists);
    void createCheckpoint(OpenMM::ContextImpl& context, std::ostream& stream);
    void loadCheckpoint(OpenMM::ContextImpl& context, std::istream& stream);
    void stateChanged(OpenMM::ContextImpl& context);
private:
    struct Fibre {
        std::vector<int> particles;
        std::vector<double> radii;
        bool rigid;
        double torsionalStiffness;
        std::vector<double> twist; // per bond, rad
        OpenMM::Vec3 angularMomentum; // rigid fibres: L about the centre of mass
        bool angularMomentumKnown;    // false until derived from the particles' velocities
    };
    /** Forces of every Force but the fluids' hydrodynamic ones, at the current positions. */
    void computeForces(OpenMM::ContextImpl& context, const FibreIntegrator& integrator);
    /** Torsion torques of eq. 6 added to the explicit torques. */
    void addTorsionTorques(const std::vector<OpenMM::Vec3>& positions, std::vector<OpenMM::Vec3>& torques) const;
    std::vector<double> masses, radii;   // radius 0: not a sphere
    std::vector<int> particleFibre;      // -1: not in a fibre
    std::vector<Fibre> fibres;
    std::vector<OpenMM::Vec3> angularVelocities;
    std::vector<OpenMM::Kernel> fluids;  // the fluid kernels of the Context (handles keep them alive)
    double tolerance;
};

} // namespace OpenMMLB

#endif
