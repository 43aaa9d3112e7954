/* The fluid's kernel: an LBFluidForce in a Context, on the platform's fluid (PlatformSeam.h). */

#include "openmmlb/CoreKernels.h"
#include "openmmlb/CheckpointIO.h"
#include "openmm/OpenMMException.h"
#include "openmm/internal/ContextImpl.h"
#include "openmmlb/MemoryStream.h"
#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>

using namespace OpenMMLB;
using namespace OpenMM;
using namespace std;

LBFluid::Parameters CoreCalcLBFluidForceKernel::latticeParameters(const LBFluidForce& force, double tau) const {
    LBFluid::Parameters p;
    p.tau = tau;
    p.quadratic = (force.getEquilibrium() == LBFluidForce::Quadratic);
    for (int axis = 0; axis < 3; axis++) {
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

void CoreCalcLBFluidForceKernel::initialize(const System& system, const LBFluidForce& force, double stepSize, double tau) {
    units = LatticeUnits(force.getSpacing(), stepSize, force.getDensity());
    force.getGridSize(grid.n[0], grid.n[1], grid.n[2]);
    for (int axis = 0; axis < 3; axis++)
        grid.walls[axis] = force.hasWalls(axis);
    sphereParticles.resize(force.getNumSpheres());
    sphereRadii.resize(force.getNumSpheres());
    for (int s = 0; s < force.getNumSpheres(); s++)
        force.getSphereParameters(s, sphereParticles[s], sphereRadii[s]);
    sphereSpins.assign(sphereParticles.size(), Vec3());
    const bool single = (force.getPrecision() == LBFluidForce::Single);
    checkMemory(single, !sphereParticles.empty());
    try {
        fluid.reset(seam->createFluid(grid, latticeParameters(force, tau), single));
    }
    catch (const bad_alloc&) {
        stringstream msg;
        msg << "LBFluidForce: out of memory while allocating the " << grid.n[0] << " x " << grid.n[1] << " x " << grid.n[2] << " grid";
        throw OpenMMException(msg.str());
    }
}

void CoreCalcLBFluidForceKernel::checkMemory(bool single, bool solids) const {
    // 15 populations per node, and with spheres a solid map and its scratch copy (two ints per node).
    const double nodes = (double) grid.n[0]*grid.n[1]*grid.n[2];
    const double perNode = 15.0*(single ? 4 : 8) + (solids ? 8 : 0), needed = nodes*perNode, available = availableMemory();
    if (available > 0 && needed > available) {
        stringstream msg;
        msg << "LBFluidForce: the " << grid.n[0] << " x " << grid.n[1] << " x " << grid.n[2] << " grid needs " << needed/1e9 << " GB ("
            << perNode << " bytes per node: 15 " << (single ? "single" : "double") << "-precision populations"
            << (solids ? " and the solid map" : "") << "), but this machine has " << available/1e9 << " GB available; "
            << "use fewer nodes (a coarser spacing or a smaller box)" << (single ? "" : ", or setPrecision(Single) to halve it");
        throw OpenMMException(msg.str());
    }
}

vector<LBFluid::Sphere> CoreCalcLBFluidForceKernel::spheresNow(ContextImpl& context) const {
    // Node i sits at (i + 1/2) dx: lattice coordinate = position/dx - 1/2.
    const ParticleArrays particles = seam->particles(context);
    const vector<Vec3>& positions = *particles.positions;
    const vector<Vec3>& velocities = *particles.velocities;
    vector<LBFluid::Sphere> spheres(sphereParticles.size());
    for (size_t s = 0; s < spheres.size(); s++) {
        const int p = sphereParticles[s];
        // a NaN or infinite centre would index the solid map anywhere
        for (int k = 0; k < 2; k++) {
            const Vec3& v = (k == 0 ? positions[p] : velocities[p]);
            if (!isfinite(v[0]) || !isfinite(v[1]) || !isfinite(v[2])) {
                stringstream msg;
                msg << "LBFluidForce: sphere " << s << " (particle " << p << ") has " << (k == 0 ? "position" : "velocity") << " ("
                    << v[0] << ", " << v[1] << ", " << v[2] << ") " << (k == 0 ? "nm" : "nm/ps") << ", which is not finite; "
                    << "every sphere needs a finite position and velocity (check what set them, or the forces of the last step)";
                throw OpenMMException(msg.str());
            }
        }
        spheres[s].radius = sphereRadii[s]/units.spacing();
        for (int d = 0; d < 3; d++) {
            spheres[s].centre[d] = positions[p][d]/units.spacing() - 0.5;
            spheres[s].velocity[d] = velocities[p][d]/units.velocity();
            spheres[s].angularVelocity[d] = sphereSpins[s][d]*units.step();
        }
    }
    return spheres;
}

static bool sameCentres(const vector<LBFluid::Sphere>& a, const vector<LBFluid::Sphere>& b) {
    if (a.size() != b.size())
        return false;
    for (size_t s = 0; s < a.size(); s++)
        for (int d = 0; d < 3; d++)
            if (a[s].centre[d] != b[s].centre[d])
                return false;
    return true;
}

void CoreCalcLBFluidForceKernel::synchronizeSpheres(ContextImpl& context, bool allowMove) {
    if (sphereParticles.empty())
        return;
    const vector<LBFluid::Sphere> now = spheresNow(context);
    if (sameCentres(now, target)) {
        // The last step moved the spheres here; the move of the solid map (with its covering
        // impulses, eq. 15) is the first thing of the next step, so that fluid plus spheres hold
        // their momentum at every step's end.
        if (allowMove) {
            fluid->moveSpheres(target);
            target.clear();
        }
        else
            fluid->setSphereVelocities(now);
        return;
    }
    target.clear();
    if (!sameCentres(now, fluid->getSpheres())) {
        // first step, or setPositions(): no covering impulses
        checkPlacement(context, now);
        fluid->placeSpheres(now);
        checkCoverage();
    }
    else
        fluid->setSphereVelocities(now);
}

void CoreCalcLBFluidForceKernel::checkPlacement(ContextImpl& context, const vector<LBFluid::Sphere>& spheres) const {
    const System& system = context.getSystem();
    const vector<Vec3>& x = *seam->particles(context).positions;
    const double dx = units.spacing();
    const char* axes = "xyz";
    // A Context starts with every particle at the origin: two or more spheres all there mean the
    // positions were never set, not that the user placed them so.
    if (spheres.size() > 1 && all_of(x.begin(), x.end(), [](const Vec3& r) {return r == Vec3();}))
        throw OpenMMException("LBFluidForce: every particle is at (0, 0, 0): the positions were not set; call "
                              "context.setPositions() (e.g. with FibreBuilder's getPositions()) before stepping or querying the fluid");
    for (size_t s = 0; s < spheres.size(); s++) {
        const int p = sphereParticles[s];
        const double a = sphereRadii[s];
        const bool fixed = (system.getParticleMass(p) == 0.0);
        for (int d = 0; d < 3; d++) {
            if (!grid.walls[d])
                continue;
            const double L = grid.n[d]*dx;
            // A fixed sphere may be cut by a wall (a bump on it); a free one must stay inside.
            const bool beyond = (x[p][d] + a <= 0 || x[p][d] - a >= L), crossing = (x[p][d] - a < 0 || x[p][d] + a > L);
            if (beyond || (crossing && !fixed)) {
                stringstream msg;
                msg << "LBFluidForce: sphere " << s << " (particle " << p << ", radius " << a << " nm) at " << axes[d] << " = "
                    << x[p][d] << " nm " << (beyond ? "lies beyond" : "crosses") << " the walls at " << axes[d] << " = 0 and "
                    << L << " nm; a free sphere's centre must lie in [" << a << ", " << L - a << "] nm"
                    << (beyond ? ", and a fixed one must reach into the box" : " (only fixed spheres may be cut by a wall)");
                throw OpenMMException(msg.str());
            }
        }
    }
    // Overlaps at the start: any pair with a free sphere closer than the sum of the radii (fibre
    // neighbours touch, at exactly that distance).
    for (size_t s = 0; s < spheres.size(); s++)
        for (size_t t = s+1; t < spheres.size(); t++) {
            const int p = sphereParticles[s], q = sphereParticles[t];
            if (system.getParticleMass(p) == 0.0 && system.getParticleMass(q) == 0.0)
                continue;
            Vec3 r = x[q] - x[p];
            for (int d = 0; d < 3; d++)
                if (!grid.walls[d]) {
                    const double L = grid.n[d]*dx;
                    r[d] -= L*round(r[d]/L);
                }
            const double distance = sqrt(r.dot(r)), contact = sphereRadii[s] + sphereRadii[t];
            if (distance < contact*(1 - 1e-6)) {
                stringstream msg;
                msg << "LBFluidForce: spheres " << s << " and " << t << " (particles " << p << " and " << q << ") overlap at the start: "
                    << "their centres are " << distance << " nm apart, less than the sum of their radii " << contact
                    << " nm; place them at least that far apart (touching is allowed)";
                throw OpenMMException(msg.str());
            }
        }
}

void CoreCalcLBFluidForceKernel::checkCoverage() const {
    const vector<int> counts = fluid->solidNodeCounts();
    for (size_t s = 0; s < counts.size(); s++)
        if (counts[s] == 0) {
            stringstream msg;
            msg << "LBFluidForce: sphere " << s << " (particle " << sphereParticles[s] << ", radius " << sphereRadii[s]
                << " nm) covers no node of the lattice (spacing " << units.spacing() << " nm) where it is; it would not "
                << "interact with the fluid. Move it into the fluid or make it larger";
            throw OpenMMException(msg.str());
        }
}

void CoreCalcLBFluidForceKernel::checkBox(ContextImpl& context) const {
    Vec3 box[3];
    context.getPeriodicBoxVectors(box[0], box[1], box[2]);
    for (int d = 0; d < 3; d++) {
        const double L = grid.n[d]*units.spacing();
        for (int e = 0; e < 3; e++)
            if (fabs(box[d][e] - (d == e ? L : 0.0)) > 1e-9*L) {
                stringstream msg;
                msg << "LBFluidForce: the periodic box is now (" << box[0][0] << ", " << box[1][1] << ", " << box[2][2] << ") nm"
                    << (box[1][0] != 0 || box[2][0] != 0 || box[2][1] != 0 ? " and triclinic" : "") << ", but the fluid's grid is "
                    << grid.n[0] << " x " << grid.n[1] << " x " << grid.n[2] << " nodes of " << units.spacing() << " nm = ("
                    << grid.n[0]*units.spacing() << ", " << grid.n[1]*units.spacing() << ", " << grid.n[2]*units.spacing()
                    << ") nm; the lattice cannot follow a box changed after the Context was created (set the box before it, "
                    << "or make a new LBFluidForce and Context)";
                throw OpenMMException(msg.str());
            }
    }
}

double CoreCalcLBFluidForceKernel::execute(ContextImpl& context, bool includeForces, bool includeEnergy) {
    lock_guard<recursive_mutex> guard(lock);
    // Report the hydrodynamic force of the last step; the fluid itself never advances here.
    if (!includeForces || !forcesReported || sphereParticles.empty() || fluid->getNumSpheres() != (int) sphereParticles.size())
        return 0.0;
    const vector<LBFluid::Wrench>& applied = fluid->getAppliedWrenches();
    vector<Vec3> forces(sphereParticles.size());
    for (size_t s = 0; s < sphereParticles.size(); s++)
        forces[s] = Vec3(applied[s].w[0], applied[s].w[1], applied[s].w[2])*units.force();
    seam->addForces(context, sphereParticles, forces);
    return 0.0;
}

void CoreCalcLBFluidForceKernel::collide(ContextImpl& context, vector<SphereCoupling>& couplings) {
    checkBox(context);
    synchronizeSpheres(context, true);
    fluid->sweep();
    vector<LBFluid::Coupling> lattice;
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

void CoreCalcLBFluidForceKernel::bounceBack(ContextImpl& context, const vector<Vec3>& velocities, const vector<Vec3>& spins) {
    // Bounce back with the spheres where they were, moving at their new velocities ...
    vector<LBFluid::Sphere> moving = fluid->getSpheres();
    for (size_t s = 0; s < moving.size(); s++) {
        sphereSpins[s] = spins[sphereParticles[s]];
        for (int d = 0; d < 3; d++) {
            moving[s].velocity[d] = velocities[sphereParticles[s]][d]/units.velocity();
            moving[s].angularVelocity[d] = spins[sphereParticles[s]][d]*units.step();
        }
    }
    fluid->bounceBack(moving);
    if (sphereParticles.empty())
        return;
    // ... then note where the integrator put them: the next step covers and uncovers nodes accordingly.
    vector<LBFluid::Sphere> moved = spheresNow(context);
    for (size_t s = 0; s < moved.size(); s++) {
        double shift2 = 0;
        for (int d = 0; d < 3; d++) {
            moved[s].velocity[d] = moving[s].velocity[d];
            double shift = moved[s].centre[d] - moving[s].centre[d];
            if (!grid.walls[d])
                shift -= grid.n[d]*floor(shift/grid.n[d] + 0.5);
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

void CoreCalcLBFluidForceKernel::setSpins(const vector<Vec3>& spins) {
    lock_guard<recursive_mutex> guard(lock);
    for (size_t s = 0; s < sphereParticles.size(); s++)
        sphereSpins[s] = spins[sphereParticles[s]];
}

void CoreCalcLBFluidForceKernel::getVelocityField(ContextImpl& context, vector<Vec3>& velocities) {
    lock_guard<recursive_mutex> guard(lock);
    synchronizeSpheres(context, false);
    velocities.resize(grid.numNodes());
    for (long long node = 0; node < grid.numNodes(); node++) {
        double rho, u[3];
        if (fluid->getOwner(node) >= 0)
            fluid->solidVelocity(node, u);
        else
            fluid->nodeMoments(node, rho, u);
        velocities[node] = Vec3(u[0], u[1], u[2])*units.velocity();
    }
}

void CoreCalcLBFluidForceKernel::getDensityField(ContextImpl& context, vector<double>& densities) {
    lock_guard<recursive_mutex> guard(lock);
    synchronizeSpheres(context, false);
    densities.resize(grid.numNodes());
    for (long long node = 0; node < grid.numNodes(); node++) {
        double rho = 0, u[3];
        if (fluid->getOwner(node) < 0)
            fluid->nodeMoments(node, rho, u);
        densities[node] = rho*units.density();
    }
}

void CoreCalcLBFluidForceKernel::getSolidField(ContextImpl& context, vector<int>& owners) {
    lock_guard<recursive_mutex> guard(lock);
    synchronizeSpheres(context, false);
    owners.resize(grid.numNodes());
    for (long long node = 0; node < grid.numNodes(); node++)
        owners[node] = fluid->getOwner(node);
}

void CoreCalcLBFluidForceKernel::getSphereTorques(ContextImpl& context, vector<Vec3>& torques) {
    lock_guard<recursive_mutex> guard(lock);
    torques.assign(sphereParticles.size(), Vec3());
    if (fluid->getNumSpheres() != (int) sphereParticles.size())
        return;
    const vector<LBFluid::Wrench>& applied = fluid->getAppliedWrenches();
    for (size_t s = 0; s < sphereParticles.size(); s++)
        torques[s] = Vec3(applied[s].w[3], applied[s].w[4], applied[s].w[5])*(units.force()*units.spacing());
}

void CoreCalcLBFluidForceKernel::getWallForces(ContextImpl& context, vector<Vec3>& forces) {
    lock_guard<recursive_mutex> guard(lock);
    double f[3][2][3];
    fluid->wallForces(f);
    forces.resize(6);
    for (int axis = 0; axis < 3; axis++)
        for (int side = 0; side < 2; side++)
            forces[2*axis+side] = Vec3(f[axis][side][0], f[axis][side][1], f[axis][side][2])*units.force();
}

void CoreCalcLBFluidForceKernel::getParticleStresslets(ContextImpl& context, vector<double>& stresslets, vector<Vec3>& forces) {
    lock_guard<recursive_mutex> guard(lock);
    stresslets.assign(9*sphereParticles.size(), 0.0);
    forces.assign(sphereParticles.size(), Vec3());
    if (fluid->getNumSpheres() != (int) sphereParticles.size())
        return;
    vector<double> f, S;
    fluid->sphereLinkMoments(f, S);
    const double uf = units.force(), dx = units.spacing();
    for (size_t s = 0; s < sphereParticles.size(); s++) {
        forces[s] = Vec3(f[3*s], f[3*s+1], f[3*s+2])*uf;
        for (int k = 0; k < 9; k++)
            stresslets[9*s+k] = S[9*s+k]*uf*dx;
    }
}

void CoreCalcLBFluidForceKernel::setVelocityField(ContextImpl& context, const vector<Vec3>& velocities) {
    lock_guard<recursive_mutex> guard(lock);
    vector<double> u(3*velocities.size());
    for (size_t node = 0; node < velocities.size(); node++)
        for (int d = 0; d < 3; d++)
            u[3*node+d] = velocities[node][d]/units.velocity();
    fluid->setVelocities(u);
    outsideChanges++;
}

void CoreCalcLBFluidForceKernel::getTotals(ContextImpl& context, double& mass, Vec3& momentum) {
    lock_guard<recursive_mutex> guard(lock);
    synchronizeSpheres(context, false);
    double m, p[3];
    fluid->totals(m, p);
    mass = m*units.mass();
    momentum = Vec3(p[0], p[1], p[2])*units.momentum();
}

string CoreCalcLBFluidForceKernel::getKernelVariant(ContextImpl& context) {
    lock_guard<recursive_mutex> guard(lock);
    synchronizeSpheres(context, false);
    return getPlatform().getName() + " platform: " + fluid->describe();
}

void CoreCalcLBFluidForceKernel::copyParametersToContext(ContextImpl& context, const LBFluidForce& force, double tau) {
    lock_guard<recursive_mutex> guard(lock);
    outsideChanges++;
    int n[3];
    force.getGridSize(n[0], n[1], n[2]);
    if (n[0] != grid.n[0] || n[1] != grid.n[1] || n[2] != grid.n[2] || force.getSpacing() != units.spacing() ||
            force.getDensity() != units.density())
        throw OpenMMException("LBFluidForce::updateParametersInContext: the grid, the spacing or the density has changed; "
                              "these are fixed when the Context is created (create a new Context, or call reinitialize())");
    if ((force.getPrecision() == LBFluidForce::Single) != fluid->isSinglePrecision())
        throw OpenMMException("LBFluidForce::updateParametersInContext: the precision has changed; it is fixed when the Context "
                              "is created (call reinitialize())");
    for (int axis = 0; axis < 3; axis++)
        if (force.hasWalls(axis) != grid.walls[axis]) {
            stringstream msg;
            msg << "LBFluidForce::updateParametersInContext: walls were " << (grid.walls[axis] ? "removed from" : "added to")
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

void CoreCalcLBFluidForceKernel::createCheckpoint(ContextImpl& context, ostream& stream) {
    lock_guard<recursive_mutex> guard(lock);
    writeSectionHeader(stream, "LBFluidForce", 3, getPlatform());
    writeStateBody(stream);
}

void CoreCalcLBFluidForceKernel::loadCheckpoint(ContextImpl& context, istream& stream) {
    lock_guard<recursive_mutex> guard(lock);
    readSectionHeader(stream, "LBFluidForce", 3, getPlatform());
    readStateBody(stream);
}

void CoreCalcLBFluidForceKernel::createFluidState(ContextImpl& context, ostream& stream) {
    lock_guard<recursive_mutex> guard(lock);
    stringstream payload;
    writeSectionHeader(payload, "LBFluidState", 1, getPlatform());
    writeStateBody(payload);
    writeFramed(stream, payload.str()); // with its length and checksum, as the integrator's checkpoints
}

void CoreCalcLBFluidForceKernel::loadFluidState(ContextImpl& context, istream& stream) {
    lock_guard<recursive_mutex> guard(lock);
    try {
        stringstream payload(readFramed(stream));
        readPortableSectionHeader(payload, "LBFluidState", 1);
        readStateBody(payload);
    }
    catch (const OpenMMException& error) {
        // the framing's and the sections' messages name the checkpoint's owner; here it is a fluid state
        string what = error.what();
        for (const char* owner : {"FibreIntegrator: ", "LBFluidState: ", "LBFluidForce: "})
            if (what.compare(0, strlen(owner), owner) == 0)
                what = what.substr(strlen(owner));
        throw OpenMMException("LBFluidForce.loadFluidState: " + what + " (a fluid state comes from createFluidState)");
    }
}

void CoreCalcLBFluidForceKernel::writeStateBody(ostream& stream) {
    const long long spheres = sphereParticles.size();
    stream.write((const char*) &spheres, sizeof(spheres));
    fluid->writeState(stream);
    stream.write((const char*) sphereSpins.data(), sizeof(Vec3)*sphereSpins.size());
    const long long size = target.size();
    stream.write((const char*) &size, sizeof(size));
    stream.write((const char*) target.data(), sizeof(LBFluid::Sphere)*target.size());
}

void CoreCalcLBFluidForceKernel::readStateBody(istream& stream) {
    outsideChanges++;
    long long spheres = 0;
    readChecked(stream, &spheres, sizeof(spheres), "the fluid's number of spheres");
    if (spheres != (long long) sphereParticles.size()) {
        stringstream msg;
        msg << "LBFluidForce: the checkpoint holds a fluid with " << spheres << " spheres, but this Context's has "
            << sphereParticles.size() << "; load it into a Context made from the same System";
        throw OpenMMException(msg.str());
    }
    fluid->readState(stream);
    if (fluid->getNumSpheres() != 0 && fluid->getNumSpheres() != (int) sphereParticles.size())
        throw OpenMMException("LBFluidForce: the checkpoint's spheres do not match this Context's; it is corrupt");
    readChecked(stream, sphereSpins.data(), sizeof(Vec3)*sphereSpins.size(), "the spheres' spins");
    long long size = 0;
    readChecked(stream, &size, sizeof(size), "the spheres' pending move");
    if (size != 0 && size != (long long) sphereParticles.size())
        throw OpenMMException("LBFluidForce: the checkpoint's pending move of the spheres does not match this Context's spheres; it is corrupt");
    target.resize(size);
    readChecked(stream, target.data(), sizeof(LBFluid::Sphere)*target.size(), "the spheres' pending move");
}

