#ifndef OPENMMLB_REFERENCELBKERNELS_H_
#define OPENMMLB_REFERENCELBKERNELS_H_

#include "OpenMMLBKernels.h"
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
    void advanceFluid(OpenMM::ContextImpl& context);
    double getStepSize() const {
        return units.step();
    }
    void getVelocityField(OpenMM::ContextImpl& context, std::vector<OpenMM::Vec3>& velocities);
    void getDensityField(OpenMM::ContextImpl& context, std::vector<double>& densities);
    void setVelocityField(OpenMM::ContextImpl& context, const std::vector<OpenMM::Vec3>& velocities);
    void getTotals(OpenMM::ContextImpl& context, double& mass, OpenMM::Vec3& momentum);
    void copyParametersToContext(OpenMM::ContextImpl& context, const LBFluidForce& force, double tau);
    void createCheckpoint(OpenMM::ContextImpl& context, std::ostream& stream);
    void loadCheckpoint(OpenMM::ContextImpl& context, std::istream& stream);
private:
    /** The fluid parameters of a force, converted to lattice units. */
    ReferenceLBFluid::Parameters latticeParameters(const LBFluidForce& force, double tau) const;
    LatticeUnits units;
    bool wallAxes[3];
    std::unique_ptr<ReferenceLBFluid> fluid;
};

class ReferenceIntegrateFibreStepKernel : public IntegrateFibreStepKernel {
public:
    ReferenceIntegrateFibreStepKernel(std::string name, const OpenMM::Platform& platform) : IntegrateFibreStepKernel(name, platform) {
    }
    void initialize(OpenMM::ContextImpl& context, const OpenMM::System& system, const FibreIntegrator& integrator);
    void execute(OpenMM::ContextImpl& context, const FibreIntegrator& integrator);
    double computeKineticEnergy(OpenMM::ContextImpl& context, const FibreIntegrator& integrator);
    void createCheckpoint(OpenMM::ContextImpl& context, std::ostream& stream);
    void loadCheckpoint(OpenMM::ContextImpl& context, std::istream& stream);
private:
    std::vector<double> inverseMasses;
    /** The fluid kernels of the Context (handles keep them alive). */
    std::vector<OpenMM::Kernel> fluids;
};

} // namespace OpenMMLB

#endif
