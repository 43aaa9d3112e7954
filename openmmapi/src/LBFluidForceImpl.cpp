#include "internal/LBFluidForceImpl.h"
#include "FibreIntegrator.h"
#include "OpenMMLBKernels.h"
#include "openmmlb/D3Q15.h"
#include "openmm/OpenMMException.h"
#include "openmm/internal/ContextImpl.h"
#include <cmath>
#include <sstream>

using namespace OpenMMLB;
using namespace OpenMM;
using namespace std;

LBFluidForceImpl::LBFluidForceImpl(const LBFluidForce& owner) : owner(owner) {
}

double LBFluidForceImpl::computeTau(const LBFluidForce& force, double stepSize) {
    const double dx = force.getSpacing();
    const double nuLattice = force.getViscosity()*stepSize/(dx*dx);
    const double tau = D3Q15::tauFromViscosity(nuLattice);
    if (!(tau >= minimumTau)) {
        // nu dt/dx^2 must reach (minimumTau - 1/2)/3.
        const double nuLatticeMin = D3Q15::viscosityFromTau(minimumTau);
        stringstream msg;
        msg << "LBFluidForce: the relaxation time tau = 1/2 + 3 nu dt/dx^2 = " << tau << " (viscosity nu = "
            << force.getViscosity() << " nm^2/ps, spacing dx = " << dx << " nm, step dt = " << stepSize
            << " ps) is too close to 1/2 for a stable fluid; it must be at least " << minimumTau
            << ". Raise the viscosity to at least " << nuLatticeMin*dx*dx/stepSize << " nm^2/ps, or the step to at least "
            << nuLatticeMin*dx*dx/force.getViscosity() << " ps, or lower the spacing to at most "
            << sqrt(force.getViscosity()*stepSize/nuLatticeMin) << " nm";
        throw OpenMMException(msg.str());
    }
    return tau;
}

void LBFluidForceImpl::checkWallSpeeds(const LBFluidForce& force, double stepSize) {
    const double latticeSpeed = force.getSpacing()/stepSize;
    for (int axis = 0; axis < 3; axis++) {
        if (!force.hasWalls(axis))
            continue;
        Vec3 low, high;
        force.getWallVelocities(axis, low, high);
        for (const Vec3& v : {low, high}) {
            const double speed = sqrt(v.dot(v))/latticeSpeed;
            if (speed > maximumWallSpeed) {
                stringstream msg;
                msg << "LBFluidForce: a wall on axis " << axis << " moves at " << sqrt(v.dot(v)) << " nm/ps = "
                    << speed << " lattice units (dx/dt = " << latticeSpeed << " nm/ps); the lattice allows at most "
                    << maximumWallSpeed << " (Mach " << maximumWallSpeed/sqrt(D3Q15::cs2)
                    << "), and accurate runs stay below about 0.06. Lower the wall speed or the step, or raise the spacing";
                throw OpenMMException(msg.str());
            }
        }
    }
}

void LBFluidForceImpl::initialize(ContextImpl& context) {
    const System& system = context.getSystem();
    const FibreIntegrator* integrator = dynamic_cast<const FibreIntegrator*>(&context.getIntegrator());
    if (integrator == NULL)
        throw OpenMMException("LBFluidForce: this Context's integrator is not a FibreIntegrator. An LBFluidForce "
                              "needs FibreIntegrator, which advances the fluid one LB step per step: use openmmlb.FibreIntegrator(dt)");
    int numFluids = 0;
    for (int i = 0; i < system.getNumForces(); i++)
        if (dynamic_cast<const LBFluidForce*>(&system.getForce(i)) != NULL)
            numFluids++;
    if (numFluids > 1) {
        stringstream msg;
        msg << "LBFluidForce: the System has " << numFluids << " LBFluidForces; at most 1 is allowed";
        throw OpenMMException(msg.str());
    }

    // The System's periodic box must be the fluid box [0, n dx) on each axis.
    int n[3];
    owner.getGridSize(n[0], n[1], n[2]);
    Vec3 box[3];
    system.getDefaultPeriodicBoxVectors(box[0], box[1], box[2]);
    const double dx = owner.getSpacing();
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            const double expected = (i == j ? n[i]*dx : 0.0);
            if (fabs(box[i][j] - expected) > 1e-6*n[i]*dx) {
                stringstream msg;
                msg << "LBFluidForce: the System's default periodic box is " << box[0][0] << " x " << box[1][1] << " x " << box[2][2]
                    << " nm (vectors " << box[0] << ", " << box[1] << ", " << box[2] << "), but the fluid box is "
                    << n[0] << "*" << dx << " x " << n[1] << "*" << dx << " x " << n[2] << "*" << dx << " = "
                    << n[0]*dx << " x " << n[1]*dx << " x " << n[2]*dx << " nm; they must be equal and rectangular";
                throw OpenMMException(msg.str());
            }
        }
    for (int i = 0; i < owner.getNumSpheres(); i++) {
        int particle;
        double radius;
        owner.getSphereParameters(i, particle, radius);
        if (particle >= system.getNumParticles()) {
            stringstream msg;
            msg << "LBFluidForce: sphere " << i << " is particle " << particle << ", but the System has "
                << system.getNumParticles() << " particles";
            throw OpenMMException(msg.str());
        }
        // Every point lies within sqrt(3)/2 dx of a node, so a larger sphere covers a node wherever it goes.
        if (!(radius > 0.5*sqrt(3.0)*dx)) {
            stringstream msg;
            msg << "LBFluidForce: sphere " << i << " (particle " << particle << ") has radius " << radius << " nm = "
                << radius/dx << " lattice spacings; a sphere must be larger than sqrt(3)/2 dx = " << 0.5*sqrt(3.0)*dx
                << " nm to cover a node wherever it is (resolved spheres want a radius of 2 dx or more)";
            throw OpenMMException(msg.str());
        }
        for (int axis = 0; axis < 3; axis++)
            if (2*radius > (n[axis]-2)*dx) {
                stringstream msg;
                msg << "LBFluidForce: sphere " << i << " has diameter " << 2*radius << " nm, but the fluid box is only "
                    << n[axis] << " nodes (" << n[axis]*dx << " nm) along axis " << axis
                    << "; a sphere must leave at least 2 nodes of fluid across the box";
                throw OpenMMException(msg.str());
            }
    }
    stepSize = integrator->getStepSize();
    const double tau = computeTau(owner, stepSize);
    checkWallSpeeds(owner, stepSize);
    kernel = context.getPlatform().createKernel(CalcLBFluidForceKernel::Name(), context);
    kernel.getAs<CalcLBFluidForceKernel>().initialize(system, owner, stepSize, tau);
}

double LBFluidForceImpl::calcForcesAndEnergy(ContextImpl& context, bool includeForces, bool includeEnergy, int groups) {
    if ((groups&(1<<owner.getForceGroup())) != 0)
        return kernel.getAs<CalcLBFluidForceKernel>().execute(context, includeForces, includeEnergy);
    return 0.0;
}

vector<string> LBFluidForceImpl::getKernelNames() {
    vector<string> names;
    names.push_back(CalcLBFluidForceKernel::Name());
    return names;
}

void LBFluidForceImpl::updateParametersInContext(ContextImpl& context) {
    CalcLBFluidForceKernel& fluid = kernel.getAs<CalcLBFluidForceKernel>();
    const double tau = computeTau(owner, stepSize);
    checkWallSpeeds(owner, stepSize);
    fluid.copyParametersToContext(context, owner, tau);
    context.systemChanged();
}
