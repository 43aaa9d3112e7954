#include "ReferenceLBKernels.h"
#include "internal/LBFluidForceImpl.h"
#include "openmm/OpenMMException.h"
#include "openmm/internal/ContextImpl.h"
#include "ReferencePlatform.h"
#include <cmath>
#include <istream>
#include <ostream>
#include <sstream>

using namespace OpenMMLB;
using namespace OpenMM;
using namespace std;

static ReferencePlatform::PlatformData& platformData(ContextImpl& context) {
    return *reinterpret_cast<ReferencePlatform::PlatformData*>(context.getPlatformData());
}

// ---- the fluid -------------------------------------------------------------------------------

ReferenceLBFluid::Parameters ReferenceCalcLBFluidForceKernel::latticeParameters(const LBFluidForce& force, double tau) const {
    ReferenceLBFluid::Parameters p;
    p.tau = tau;
    p.quadratic = (force.getEquilibrium() == LBFluidForce::Quadratic);
    for (int axis = 0; axis < 3; axis++) {
        p.walls[axis] = force.hasWalls(axis);
        Vec3 low, high;
        force.getWallVelocities(axis, low, high);
        for (int d = 0; d < 3; d++) {
            p.wallVelocity[axis][0][d] = low[d]/units.velocity();
            p.wallVelocity[axis][1][d] = high[d]/units.velocity();
        }
    }
    const Vec3 a = force.getBodyAcceleration();
    for (int d = 0; d < 3; d++)
        p.acceleration[d] = a[d]/units.acceleration();
    return p;
}

void ReferenceCalcLBFluidForceKernel::initialize(const System& system, const LBFluidForce& force, double stepSize, double tau) {
    units = LatticeUnits(force.getSpacing(), stepSize, force.getDensity());
    int nx, ny, nz;
    force.getGridSize(nx, ny, nz);
    for (int axis = 0; axis < 3; axis++)
        wallAxes[axis] = force.hasWalls(axis);
    fluid.reset(new ReferenceLBFluid(nx, ny, nz, latticeParameters(force, tau)));
}

double ReferenceCalcLBFluidForceKernel::execute(ContextImpl& context, bool includeForces, bool includeEnergy) {
    return 0.0; // no particles are coupled to the fluid yet, and the fluid has no potential energy
}

void ReferenceCalcLBFluidForceKernel::advanceFluid(ContextImpl& context) {
    fluid->step();
}

void ReferenceCalcLBFluidForceKernel::getVelocityField(ContextImpl& context, vector<Vec3>& velocities) {
    velocities.resize(fluid->getNumNodes());
    for (long long node = 0; node < fluid->getNumNodes(); node++) {
        double rho, u[3];
        fluid->nodeMoments(node, rho, u);
        velocities[node] = Vec3(u[0], u[1], u[2])*units.velocity();
    }
}

void ReferenceCalcLBFluidForceKernel::getDensityField(ContextImpl& context, vector<double>& densities) {
    densities.resize(fluid->getNumNodes());
    for (long long node = 0; node < fluid->getNumNodes(); node++) {
        double rho, u[3];
        fluid->nodeMoments(node, rho, u);
        densities[node] = rho*units.density();
    }
}

void ReferenceCalcLBFluidForceKernel::setVelocityField(ContextImpl& context, const vector<Vec3>& velocities) {
    vector<double> u(3*velocities.size());
    for (size_t node = 0; node < velocities.size(); node++)
        for (int d = 0; d < 3; d++)
            u[3*node+d] = velocities[node][d]/units.velocity();
    fluid->setEquilibrium(1.0, u);
}

void ReferenceCalcLBFluidForceKernel::getTotals(ContextImpl& context, double& mass, Vec3& momentum) {
    double totalRho = 0;
    Vec3 totalMomentum;
    for (long long node = 0; node < fluid->getNumNodes(); node++) {
        double rho, u[3];
        fluid->nodeMoments(node, rho, u);
        totalRho += rho;
        totalMomentum += Vec3(u[0], u[1], u[2])*rho;
    }
    mass = totalRho*units.mass();
    momentum = totalMomentum*units.momentum();
}

void ReferenceCalcLBFluidForceKernel::copyParametersToContext(ContextImpl& context, const LBFluidForce& force, double tau) {
    int nx, ny, nz;
    force.getGridSize(nx, ny, nz);
    if ((long long) nx*ny*nz != fluid->getNumNodes() || force.getSpacing() != units.spacing() || force.getDensity() != units.density())
        throw OpenMMException("LBFluidForce::updateParametersInContext: the grid, the spacing or the density has changed; "
                              "these are fixed when the Context is created (create a new Context, or call reinitialize())");
    for (int axis = 0; axis < 3; axis++)
        if (force.hasWalls(axis) != wallAxes[axis]) {
            stringstream msg;
            msg << "LBFluidForce::updateParametersInContext: walls were " << (wallAxes[axis] ? "removed from" : "added to")
                << " axis " << axis << "; which axes have walls is fixed when the Context is created (call reinitialize())";
            throw OpenMMException(msg.str());
        }
    fluid->setParameters(latticeParameters(force, tau));
}

void ReferenceCalcLBFluidForceKernel::createCheckpoint(ContextImpl& context, ostream& stream) {
    fluid->writeState(stream);
}

void ReferenceCalcLBFluidForceKernel::loadCheckpoint(ContextImpl& context, istream& stream) {
    fluid->readState(stream);
}

// ---- the integrator --------------------------------------------------------------------------

void ReferenceIntegrateFibreStepKernel::initialize(ContextImpl& context, const System& system, const FibreIntegrator& integrator) {
    inverseMasses.resize(system.getNumParticles());
    for (int i = 0; i < system.getNumParticles(); i++) {
        const double mass = system.getParticleMass(i);
        inverseMasses[i] = (mass == 0.0 ? 0.0 : 1.0/mass);
    }
    fluids.clear();
    for (ForceImpl* impl : context.getForceImpls()) {
        LBFluidForceImpl* fluidImpl = dynamic_cast<LBFluidForceImpl*>(impl);
        if (fluidImpl != NULL)
            fluids.push_back(fluidImpl->getKernel());
    }
}

void ReferenceIntegrateFibreStepKernel::execute(ContextImpl& context, const FibreIntegrator& integrator) {
    const double dt = integrator.getStepSize();
    for (Kernel& fluid : fluids) {
        const double fluidStep = fluid.getAs<CalcLBFluidForceKernel>().getStepSize();
        if (dt != fluidStep) {
            stringstream msg;
            msg << "FibreIntegrator: the step size was changed from " << fluidStep << " ps to " << dt
                << " ps after the Context was created, but the fluid's relaxation time was derived from the old step; "
                << "call context.reinitialize(True) after changing the step size";
            throw OpenMMException(msg.str());
        }
    }
    ReferencePlatform::PlatformData& data = platformData(context);
    vector<Vec3>& positions = *data.positions;
    vector<Vec3>& velocities = *data.velocities;
    const vector<Vec3>& forces = *data.forces;

    // Leap-frog, eqs. 25-26: v(t+dt/2) = v(t-dt/2) + dt F(t)/m; x(t+dt) = x(t) + dt v(t+dt/2).
    for (size_t i = 0; i < positions.size(); i++) {
        if (inverseMasses[i] == 0.0)
            continue;
        velocities[i] += forces[i]*(dt*inverseMasses[i]);
        positions[i] += velocities[i]*dt;
    }
    for (Kernel& fluid : fluids)
        fluid.getAs<CalcLBFluidForceKernel>().advanceFluid(context);
    data.time += dt;
    data.stepCount++;
}

double ReferenceIntegrateFibreStepKernel::computeKineticEnergy(ContextImpl& context, const FibreIntegrator& integrator) {
    // Velocities lag by dt/2: v(t) = v(t-dt/2) + (dt/2) F(t)/m.
    ReferencePlatform::PlatformData& data = platformData(context);
    const vector<Vec3>& velocities = *data.velocities;
    const vector<Vec3>& forces = *data.forces;
    const double dt = integrator.getStepSize();
    double energy = 0.0;
    for (size_t i = 0; i < velocities.size(); i++)
        if (inverseMasses[i] != 0.0) {
            const Vec3 v = velocities[i] + forces[i]*(0.5*dt*inverseMasses[i]);
            energy += 0.5*v.dot(v)/inverseMasses[i];
        }
    return energy;
}

void ReferenceIntegrateFibreStepKernel::createCheckpoint(ContextImpl& context, ostream& stream) {
    for (Kernel& fluid : fluids)
        fluid.getAs<CalcLBFluidForceKernel>().createCheckpoint(context, stream);
}

void ReferenceIntegrateFibreStepKernel::loadCheckpoint(ContextImpl& context, istream& stream) {
    for (Kernel& fluid : fluids)
        fluid.getAs<CalcLBFluidForceKernel>().loadCheckpoint(context, stream);
}
