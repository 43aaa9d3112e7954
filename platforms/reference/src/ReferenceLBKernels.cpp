#include "ReferenceLBKernels.h"
#include "internal/LBFluidForceImpl.h"
#include "openmm/OpenMMException.h"
#include "openmm/internal/ContextImpl.h"
#include "ReferencePlatform.h"
#include <algorithm>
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
    force.getGridSize(gridSize[0], gridSize[1], gridSize[2]);
    for (int axis = 0; axis < 3; axis++)
        wallAxes[axis] = force.hasWalls(axis);
    sphereParticles.resize(force.getNumSpheres());
    sphereRadii.resize(force.getNumSpheres());
    for (int s = 0; s < force.getNumSpheres(); s++)
        force.getSphereParameters(s, sphereParticles[s], sphereRadii[s]);
    fluid.reset(new ReferenceLBFluid(gridSize[0], gridSize[1], gridSize[2], latticeParameters(force, tau)));
}

vector<ReferenceLBFluid::Sphere> ReferenceCalcLBFluidForceKernel::spheresAt(ContextImpl& context, const vector<Vec3>* velocities,
                                                                            const vector<Vec3>* angularVelocities) const {
    // Node i sits at (i + 1/2) dx: lattice coordinate = position/dx - 1/2.
    const vector<Vec3>& positions = *platformData(context).positions;
    vector<ReferenceLBFluid::Sphere> spheres(sphereParticles.size());
    for (size_t s = 0; s < spheres.size(); s++) {
        const int p = sphereParticles[s];
        spheres[s].radius = sphereRadii[s]/units.spacing();
        for (int d = 0; d < 3; d++) {
            spheres[s].centre[d] = positions[p][d]/units.spacing() - 0.5;
            if (velocities != NULL)
                spheres[s].velocity[d] = (*velocities)[p][d]/units.velocity();
            if (angularVelocities != NULL)
                spheres[s].angularVelocity[d] = (*angularVelocities)[p][d]*units.step();
        }
    }
    return spheres;
}

static bool sameCentres(const vector<ReferenceLBFluid::Sphere>& a, const vector<ReferenceLBFluid::Sphere>& b) {
    if (a.size() != b.size())
        return false;
    for (size_t s = 0; s < a.size(); s++)
        for (int d = 0; d < 3; d++)
            if (a[s].centre[d] != b[s].centre[d])
                return false;
    return true;
}

void ReferenceCalcLBFluidForceKernel::synchronizeSpheres(ContextImpl& context, bool allowMove) {
    if (sphereParticles.empty())
        return;
    const vector<ReferenceLBFluid::Sphere> current = spheresAt(context, NULL, NULL);
    if (sameCentres(current, target)) {
        if (allowMove) {
            fluid->moveSpheres(target);
            target.clear();
        }
        return;
    }
    if (!sameCentres(current, fluid->getSpheres())) {
        fluid->placeSpheres(current); // first step, or setPositions(): no covering impulses
        target.clear();
    }
}

double ReferenceCalcLBFluidForceKernel::execute(ContextImpl& context, bool includeForces, bool includeEnergy) {
    // Report the hydrodynamic force of the last step; the fluid itself never advances here.
    if (!includeForces || !forcesReported || fluid->getNumSpheres() != (int) sphereParticles.size())
        return 0.0;
    vector<Vec3>& forces = *platformData(context).forces;
    const vector<ReferenceLBFluid::Wrench>& applied = fluid->getAppliedWrenches();
    for (size_t s = 0; s < sphereParticles.size(); s++)
        forces[sphereParticles[s]] += Vec3(applied[s].w[0], applied[s].w[1], applied[s].w[2])*units.force();
    return 0.0;
}

void ReferenceCalcLBFluidForceKernel::collide(ContextImpl& context, vector<SphereCoupling>& couplings) {
    synchronizeSpheres(context, true);
    fluid->collide();
    vector<ReferenceLBFluid::Coupling> lattice;
    fluid->couple(lattice);
    // Lattice wrench -> OpenMM units; W = -drag xi with xi_lattice = (U dt/dx, Omega dt).
    const double uf = units.force(), dx = units.spacing(), dt = units.step();
    const double wrenchScale[2] = {uf, uf*dx};
    const double dragScale[2][2] = {{uf*dt/dx, uf*dt}, {uf*dt, uf*dx*dt}};
    couplings.resize(lattice.size());
    for (size_t s = 0; s < lattice.size(); s++) {
        couplings[s].particle = sphereParticles[s];
        for (int a = 0; a < 6; a++) {
            couplings[s].wrench[a] = lattice[s].wrench[a]*wrenchScale[a/3];
            for (int b = 0; b < 6; b++)
                couplings[s].drag[a][b] = lattice[s].drag[a][b]*dragScale[a/3][b/3];
        }
    }
}

void ReferenceCalcLBFluidForceKernel::streamAndMoveSpheres(ContextImpl& context, const vector<Vec3>& velocities,
                                                           const vector<Vec3>& angularVelocities) {
    // Stream with the spheres where they were, moving at their new velocities ...
    vector<ReferenceLBFluid::Sphere> moving = fluid->getSpheres();
    for (size_t s = 0; s < moving.size(); s++)
        for (int d = 0; d < 3; d++) {
            moving[s].velocity[d] = velocities[sphereParticles[s]][d]/units.velocity();
            moving[s].angularVelocity[d] = angularVelocities[sphereParticles[s]][d]*units.step();
        }
    fluid->stream(moving);
    if (sphereParticles.empty())
        return;
    // ... then note where they moved to; the next step covers and uncovers nodes accordingly.
    const vector<ReferenceLBFluid::Sphere> moved = spheresAt(context, &velocities, &angularVelocities);
    for (size_t s = 0; s < moved.size(); s++) {
        double shift2 = 0;
        for (int d = 0; d < 3; d++) {
            double shift = moved[s].centre[d] - moving[s].centre[d];
            if (!wallAxes[d])
                shift -= gridSize[d]*floor(shift/gridSize[d] + 0.5);
            shift2 += shift*shift;
        }
        if (!(shift2 <= 1.0)) {
            stringstream msg;
            msg << "LBFluidForce: the sphere of particle " << sphereParticles[s] << " moved " << sqrt(shift2)*units.spacing()
                << " nm in one step, more than the lattice spacing " << units.spacing()
                << " nm; the method needs spheres to move less than one node per step. Lower the step size, or check the forces on it";
            throw OpenMMException(msg.str());
        }
    }
    target = moved;
}

void ReferenceCalcLBFluidForceKernel::getVelocityField(ContextImpl& context, vector<Vec3>& velocities) {
    synchronizeSpheres(context, false);
    velocities.resize(fluid->getNumNodes());
    for (long long node = 0; node < fluid->getNumNodes(); node++) {
        double rho, u[3];
        if (fluid->getOwner(node) >= 0)
            fluid->solidVelocity(node, u);
        else
            fluid->nodeMoments(node, rho, u);
        velocities[node] = Vec3(u[0], u[1], u[2])*units.velocity();
    }
}

void ReferenceCalcLBFluidForceKernel::getDensityField(ContextImpl& context, vector<double>& densities) {
    synchronizeSpheres(context, false);
    densities.resize(fluid->getNumNodes());
    for (long long node = 0; node < fluid->getNumNodes(); node++) {
        double rho = 0, u[3];
        if (fluid->getOwner(node) < 0)
            fluid->nodeMoments(node, rho, u);
        densities[node] = rho*units.density();
    }
}

void ReferenceCalcLBFluidForceKernel::getSolidField(ContextImpl& context, vector<int>& owners) {
    synchronizeSpheres(context, false);
    owners.resize(fluid->getNumNodes());
    for (long long node = 0; node < fluid->getNumNodes(); node++)
        owners[node] = fluid->getOwner(node);
}

void ReferenceCalcLBFluidForceKernel::getSphereTorques(ContextImpl& context, vector<Vec3>& torques) {
    torques.assign(sphereParticles.size(), Vec3());
    if (fluid->getNumSpheres() != (int) sphereParticles.size())
        return;
    const vector<ReferenceLBFluid::Wrench>& applied = fluid->getAppliedWrenches();
    for (size_t s = 0; s < sphereParticles.size(); s++)
        torques[s] = Vec3(applied[s].w[3], applied[s].w[4], applied[s].w[5])*(units.force()*units.spacing());
}

void ReferenceCalcLBFluidForceKernel::setVelocityField(ContextImpl& context, const vector<Vec3>& velocities) {
    vector<double> u(3*velocities.size());
    for (size_t node = 0; node < velocities.size(); node++)
        for (int d = 0; d < 3; d++)
            u[3*node+d] = velocities[node][d]/units.velocity();
    fluid->setEquilibrium(1.0, u);
}

void ReferenceCalcLBFluidForceKernel::getTotals(ContextImpl& context, double& mass, Vec3& momentum) {
    synchronizeSpheres(context, false);
    double totalRho = 0;
    Vec3 totalMomentum;
    for (long long node = 0; node < fluid->getNumNodes(); node++) {
        if (fluid->getOwner(node) >= 0)
            continue;
        double rho, u[3];
        fluid->nodeMoments(node, rho, u);
        totalRho += rho;
        totalMomentum += Vec3(u[0], u[1], u[2])*rho;
    }
    mass = totalRho*units.mass();
    momentum = totalMomentum*units.momentum();
}

void ReferenceCalcLBFluidForceKernel::copyParametersToContext(ContextImpl& context, const LBFluidForce& force, double tau) {
    int n[3];
    force.getGridSize(n[0], n[1], n[2]);
    if (n[0] != gridSize[0] || n[1] != gridSize[1] || n[2] != gridSize[2] || force.getSpacing() != units.spacing() ||
            force.getDensity() != units.density())
        throw OpenMMException("LBFluidForce::updateParametersInContext: the grid, the spacing or the density has changed; "
                              "these are fixed when the Context is created (create a new Context, or call reinitialize())");
    for (int axis = 0; axis < 3; axis++)
        if (force.hasWalls(axis) != wallAxes[axis]) {
            stringstream msg;
            msg << "LBFluidForce::updateParametersInContext: walls were " << (wallAxes[axis] ? "removed from" : "added to")
                << " axis " << axis << "; which axes have walls is fixed when the Context is created (call reinitialize())";
            throw OpenMMException(msg.str());
        }
    if (force.getNumSpheres() != (int) sphereParticles.size())
        throw OpenMMException("LBFluidForce::updateParametersInContext: the number of spheres has changed; spheres are fixed when the Context is created");
    for (int s = 0; s < force.getNumSpheres(); s++) {
        int particle;
        double radius;
        force.getSphereParameters(s, particle, radius);
        if (particle != sphereParticles[s] || radius != sphereRadii[s])
            throw OpenMMException("LBFluidForce::updateParametersInContext: a sphere's particle or radius has changed; spheres are fixed when the Context is created");
    }
    fluid->setParameters(latticeParameters(force, tau));
}

void ReferenceCalcLBFluidForceKernel::createCheckpoint(ContextImpl& context, ostream& stream) {
    fluid->writeState(stream);
    const long long size = target.size();
    stream.write((const char*) &size, sizeof(size));
    stream.write((const char*) target.data(), sizeof(ReferenceLBFluid::Sphere)*target.size());
}

void ReferenceCalcLBFluidForceKernel::loadCheckpoint(ContextImpl& context, istream& stream) {
    fluid->readState(stream);
    long long size;
    stream.read((char*) &size, sizeof(size));
    target.resize(size);
    stream.read((char*) target.data(), sizeof(ReferenceLBFluid::Sphere)*target.size());
}

// ---- the integrator --------------------------------------------------------------------------

void ReferenceIntegrateFibreStepKernel::initialize(ContextImpl& context, const System& system, const FibreIntegrator& integrator) {
    const int numParticles = system.getNumParticles();
    masses.resize(numParticles);
    radii.assign(numParticles, 0.0);
    particleFibre.assign(numParticles, -1);
    angularVelocities.assign(numParticles, Vec3());
    tolerance = integrator.getConstraintTolerance();
    for (int i = 0; i < numParticles; i++)
        masses[i] = system.getParticleMass(i);
    fluids.clear();
    for (ForceImpl* impl : context.getForceImpls()) {
        LBFluidForceImpl* fluidImpl = dynamic_cast<LBFluidForceImpl*>(impl);
        if (fluidImpl == NULL)
            continue;
        fluids.push_back(fluidImpl->getKernel());
        const LBFluidForce& force = fluidImpl->getOwner();
        for (int s = 0; s < force.getNumSpheres(); s++) {
            int particle;
            double radius;
            force.getSphereParameters(s, particle, radius);
            radii[particle] = radius;
        }
    }
    fibres.clear();
    for (int f = 0; f < integrator.getNumFibres(); f++) {
        Fibre fibre;
        fibre.particles = integrator.getFibreParticles(f);
        fibre.rigid = integrator.getFibreRigid(f);
        fibre.torsionalStiffness = integrator.getFibreTorsionalStiffness(f);
        fibre.twist.assign(fibre.particles.size()-1, 0.0);
        fibre.angularMomentumKnown = false;
        const vector<double>& given = integrator.getFibreRadii(f);
        for (size_t i = 0; i < fibre.particles.size(); i++) {
            const int p = fibre.particles[i];
            if (p >= numParticles) {
                stringstream msg;
                msg << "FibreIntegrator: fibre " << f << " names particle " << p << ", but the System has " << numParticles << " particles";
                throw OpenMMException(msg.str());
            }
            if (masses[p] == 0.0) {
                stringstream msg;
                msg << "FibreIntegrator: particle " << p << " of fibre " << f << " is massless; fibre spheres need a mass";
                throw OpenMMException(msg.str());
            }
            if (!given.empty()) {
                if (radii[p] != 0.0 && fabs(radii[p] - given[i]) > 1e-12*given[i]) {
                    stringstream msg;
                    msg << "FibreIntegrator: fibre " << f << " gives particle " << p << " radius " << given[i]
                        << " nm, but its sphere in the LBFluidForce has radius " << radii[p] << " nm";
                    throw OpenMMException(msg.str());
                }
                radii[p] = given[i];
            }
            if (radii[p] == 0.0) {
                stringstream msg;
                msg << "FibreIntegrator: particle " << p << " of fibre " << f
                    << " has no radius: make it a sphere with LBFluidForce.addSphere, or give radii to addFibre";
                throw OpenMMException(msg.str());
            }
            fibre.radii.push_back(radii[p]);
            particleFibre[p] = f;
        }
        fibres.push_back(fibre);
    }
}

void ReferenceIntegrateFibreStepKernel::computeForces(ContextImpl& context, const FibreIntegrator& integrator) {
    for (Kernel& fluid : fluids)
        fluid.getAs<CalcLBFluidForceKernel>().setForcesReported(false);
    try {
        context.updateContextState();
        context.calcForcesAndEnergy(true, false, integrator.getIntegrationForceGroups());
    }
    catch (...) {
        for (Kernel& fluid : fluids)
            fluid.getAs<CalcLBFluidForceKernel>().setForcesReported(true);
        throw;
    }
    for (Kernel& fluid : fluids)
        fluid.getAs<CalcLBFluidForceKernel>().setForcesReported(true);
}

void ReferenceIntegrateFibreStepKernel::addTorsionTorques(const vector<Vec3>& positions, vector<Vec3>& torques) const {
    // Eq. 6: sphere j+1 gets -k_t (phi_j - phi0) e_j, sphere j the opposite (phi0 = 0).
    for (const Fibre& fibre : fibres) {
        if (fibre.rigid || fibre.torsionalStiffness == 0.0)
            continue;
        for (size_t j = 0; j+1 < fibre.particles.size(); j++) {
            const int a = fibre.particles[j], b = fibre.particles[j+1];
            Vec3 e = positions[b] - positions[a];
            e /= sqrt(e.dot(e));
            const Vec3 torque = e*(fibre.torsionalStiffness*fibre.twist[j]);
            torques[b] -= torque;
            torques[a] += torque;
        }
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
    computeForces(context, integrator);
    ReferencePlatform::PlatformData& data = platformData(context);
    vector<Vec3>& positions = *data.positions;
    vector<Vec3>& velocities = *data.velocities;
    const vector<Vec3>& forces = *data.forces;
    const int numParticles = positions.size();

    // Explicit wrench and implicit drag of every particle.
    vector<BodyTerms> bodies(numParticles);
    vector<Vec3> torques(numParticles);
    addTorsionTorques(positions, torques);
    for (int i = 0; i < numParticles; i++) {
        bodies[i].mass = masses[i];
        bodies[i].inertia = 0.4*masses[i]*radii[i]*radii[i];
        for (int d = 0; d < 3; d++) {
            bodies[i].wrench[d] = forces[i][d];
            bodies[i].wrench[3+d] = torques[i][d];
        }
    }
    for (Kernel& fluid : fluids) {
        vector<SphereCoupling> couplings;
        fluid.getAs<CalcLBFluidForceKernel>().collide(context, couplings);
        for (const SphereCoupling& c : couplings) {
            BodyTerms& b = bodies[c.particle];
            for (int a = 0; a < 6; a++) {
                b.wrench[a] += c.wrench[a];
                for (int k = 0; k < 6; k++)
                    b.drag.m[a][k] += c.drag[a][k];
            }
        }
    }
    // What the fluid sees: the new surface twist of every sphere (zero for fixed ones).
    vector<Vec3> surfaceVelocities(numParticles), surfaceSpins(numParticles);

    // Particles outside fibres: leap-frog (eqs. 25-26), spheres also turn (eq. 20).
    for (int i = 0; i < numParticles; i++) {
        if (particleFibre[i] >= 0)
            continue;
        if (masses[i] == 0.0) {
            angularVelocities[i] = Vec3();
            continue; // fixed
        }
        const BodyTerms& b = bodies[i];
        if (radii[i] > 0.0) {
            const Twist next = updateFreeSphere(b, Twist{velocities[i], angularVelocities[i]}, dt);
            velocities[i] = next.U;
            angularVelocities[i] = next.Omega;
        }
        else
            velocities[i] += Vec3(b.wrench[0], b.wrench[1], b.wrench[2])*(dt/masses[i]);
        positions[i] += velocities[i]*dt;
        surfaceVelocities[i] = velocities[i];
        surfaceSpins[i] = angularVelocities[i];
    }

    // Fibres.
    for (Fibre& fibre : fibres) {
        const int N = fibre.particles.size();
        vector<Vec3> R(N);
        vector<BodyTerms> fb(N);
        vector<Twist> old(N), next;
        for (int k = 0; k < N; k++) {
            const int p = fibre.particles[k];
            R[k] = positions[p];
            fb[k] = bodies[p];
            old[k] = Twist{velocities[p], angularVelocities[p]};
        }
        if (fibre.rigid) {
            vector<Vec3> v(N), spins(N);
            for (int k = 0; k < N; k++) {
                v[k] = old[k].U;
                spins[k] = old[k].Omega;
            }
            if (!fibre.angularMomentumKnown) {
                fibre.angularMomentum = rigidAngularMomentum(R, v, spins, fb);
                fibre.angularMomentumKnown = true;
            }
            updateRigidFibre(R, fb, fibre.angularMomentum, dt, v, next);
            for (int k = 0; k < N; k++) {
                const int p = fibre.particles[k];
                positions[p] = R[k];
                velocities[p] = v[k];
                angularVelocities[p] = next[k].Omega;
                surfaceVelocities[p] = next[k].U;
                surfaceSpins[p] = next[k].Omega;
            }
            continue;
        }
        for (int j = 0; j+1 < N; j++) {
            const Vec3 d = R[j+1] - R[j];
            const double D = fibre.radii[j] + fibre.radii[j+1], length = sqrt(d.dot(d));
            if (fabs(length - D) > 1e-6*D) {
                stringstream msg;
                msg << "FibreIntegrator: bond " << j << " (particles " << fibre.particles[j] << ", " << fibre.particles[j+1]
                    << ") is " << length << " nm long, but the spheres' radii add up to " << D
                    << " nm; fibre spheres must touch (place them at distance a_i + a_j)";
                throw OpenMMException(msg.str());
            }
        }
        vector<Vec3> midBonds;
        updateFlexibleFibre(R, fibre.radii, fb, old, dt, tolerance, next, midBonds);
        for (int k = 0; k < N; k++) {
            const int p = fibre.particles[k];
            velocities[p] = next[k].U;
            angularVelocities[p] = next[k].Omega;
            positions[p] += velocities[p]*dt;
            surfaceVelocities[p] = next[k].U;
            surfaceSpins[p] = next[k].Omega;
        }
        // Twist of each bond from the relative spin about it (physics.md 1.3).
        if (fibre.torsionalStiffness != 0.0)
            for (int j = 0; j+1 < N; j++)
                fibre.twist[j] += dt*(next[j+1].Omega - next[j].Omega).dot(midBonds[j]);
    }
    for (Kernel& fluid : fluids)
        fluid.getAs<CalcLBFluidForceKernel>().streamAndMoveSpheres(context, surfaceVelocities, surfaceSpins);
    data.time += dt;
    data.stepCount++;
}

double ReferenceIntegrateFibreStepKernel::computeKineticEnergy(ContextImpl& context, const FibreIntegrator& integrator) {
    // Translation at the full step, v(t) = v(t-dt/2) + (dt/2) F(t)/m (exact for free particles),
    // plus the spin energy (1/2) I omega^2 of every sphere at the half step.
    ReferencePlatform::PlatformData& data = platformData(context);
    const vector<Vec3>& velocities = *data.velocities;
    const vector<Vec3>& forces = *data.forces;
    const double dt = integrator.getStepSize();
    double energy = 0.0;
    for (size_t i = 0; i < velocities.size(); i++)
        if (masses[i] != 0.0) {
            const Vec3 v = velocities[i] + forces[i]*(0.5*dt/masses[i]);
            energy += 0.5*masses[i]*v.dot(v) + 0.5*0.4*masses[i]*radii[i]*radii[i]*angularVelocities[i].dot(angularVelocities[i]);
        }
    return energy;
}

void ReferenceIntegrateFibreStepKernel::getAngularVelocities(ContextImpl& context, vector<Vec3>& result) {
    result = angularVelocities;
}

void ReferenceIntegrateFibreStepKernel::setAngularVelocities(ContextImpl& context, const vector<Vec3>& values) {
    for (size_t i = 0; i < values.size(); i++)
        angularVelocities[i] = (masses[i] == 0.0 || radii[i] == 0.0 ? Vec3() : values[i]);
}

void ReferenceIntegrateFibreStepKernel::stateChanged(ContextImpl& context) {
    for (Fibre& fibre : fibres)
        fibre.angularMomentumKnown = false;
}

void ReferenceIntegrateFibreStepKernel::getFibreTwists(ContextImpl& context, int fibre, vector<double>& twists) {
    twists = fibres[fibre].twist;
}

void ReferenceIntegrateFibreStepKernel::createCheckpoint(ContextImpl& context, ostream& stream) {
    stream.write((const char*) angularVelocities.data(), sizeof(Vec3)*angularVelocities.size());
    for (const Fibre& fibre : fibres) {
        stream.write((const char*) fibre.twist.data(), sizeof(double)*fibre.twist.size());
        stream.write((const char*) &fibre.angularMomentum, sizeof(Vec3));
        stream.write((const char*) &fibre.angularMomentumKnown, sizeof(bool));
    }
    for (Kernel& fluid : fluids)
        fluid.getAs<CalcLBFluidForceKernel>().createCheckpoint(context, stream);
}

void ReferenceIntegrateFibreStepKernel::loadCheckpoint(ContextImpl& context, istream& stream) {
    stream.read((char*) angularVelocities.data(), sizeof(Vec3)*angularVelocities.size());
    for (Fibre& fibre : fibres) {
        stream.read((char*) fibre.twist.data(), sizeof(double)*fibre.twist.size());
        stream.read((char*) &fibre.angularMomentum, sizeof(Vec3));
        stream.read((char*) &fibre.angularMomentumKnown, sizeof(bool));
    }
    for (Kernel& fluid : fluids)
        fluid.getAs<CalcLBFluidForceKernel>().loadCheckpoint(context, stream);
}
