#include "internal/CommonLBKernels.h"
#include "internal/LBFluidForceImpl.h"
#include "FibreForces.h"
#include "openmm/CustomBondForce.h"
#include "openmm/CustomCompoundBondForce.h"
#include "openmm/CustomExternalForce.h"
#include "openmm/HarmonicBondForce.h"
#include "openmm/OpenMMException.h"
#include "openmm/internal/ContextImpl.h"
#include "ReferencePlatform.h"
#include "internal/CheckpointIO.h"
#include "internal/MemoryStream.h"
#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <istream>
#include <mutex>
#include <new>
#include <ostream>
#include <sstream>

using namespace OpenMMLB;
using namespace OpenMM;
using namespace std;

static ReferencePlatform::PlatformData& platformData(ContextImpl& context) {
    return *reinterpret_cast<ReferencePlatform::PlatformData*>(context.getPlatformData());
}

// ---- checkpoint framing --------------------------------------------------------------------------

static void writeString(ostream& stream, const string& text) {
    const int length = text.size();
    stream.write((const char*) &length, sizeof(length));
    stream.write(text.data(), length);
}

/** Read exactly `bytes` or throw: the integrator's part of a checkpoint (CheckpointIO.h). */
static void readChecked(istream& stream, void* data, size_t bytes, const string& what) {
    readExactly(stream, data, bytes, "FibreIntegrator", what);
}

static string readString(istream& stream) {
    int length = 0;
    readChecked(stream, &length, sizeof(length), "a section name");
    if (length < 0 || length > 1000)
        return "";
    string text(length, ' ');
    readChecked(stream, &text[0], length, "a section name");
    return text;
}

// The openmm-lb part of a checkpoint: a tag, the payload's length and its FNV-1a checksum, then the payload,
// so that a truncated or altered checkpoint is refused before any of it is used.
static const char checkpointTag[8] = {'O', 'p', 'e', 'n', 'M', 'M', 'L', 'B'};

static unsigned long long checksum(const string& data) {
    unsigned long long hash = 14695981039346656037ULL;
    for (unsigned char c : data)
        hash = (hash ^ c)*1099511628211ULL;
    return hash;
}

static void writeFramed(ostream& stream, const string& payload) {
    const unsigned long long length = payload.size(), sum = checksum(payload);
    stream.write(checkpointTag, sizeof(checkpointTag));
    stream.write((const char*) &length, sizeof(length));
    stream.write((const char*) &sum, sizeof(sum));
    stream.write(payload.data(), payload.size());
}

static string readFramed(istream& stream) {
    char tag[sizeof(checkpointTag)] = {};
    unsigned long long length = 0, sum = 0;
    stream.read(tag, sizeof(tag));
    if (!stream || memcmp(tag, checkpointTag, sizeof(tag)) != 0)
        throw OpenMMException("FibreIntegrator: the checkpoint holds no openmm-lb section where one should start; it is truncated, "
                              "corrupt, or was not written by a Context with a FibreIntegrator of this version of openmm-lb");
    readChecked(stream, &length, sizeof(length), "the length of the openmm-lb section");
    readChecked(stream, &sum, sizeof(sum), "the checksum of the openmm-lb section");
    // read in pieces, so that a wrong length never allocates more than the stream holds
    string payload;
    vector<char> piece(1 << 20);
    while (payload.size() < length) {
        const size_t want = (size_t) min<unsigned long long>(piece.size(), length - payload.size());
        stream.read(piece.data(), want);
        payload.append(piece.data(), stream.gcount());
        if ((size_t) stream.gcount() != want) {
            stringstream msg;
            msg << "FibreIntegrator: the checkpoint is truncated: its openmm-lb section should hold " << length << " bytes, but only "
                << payload.size() << " are left";
            throw OpenMMException(msg.str());
        }
    }
    if (checksum(payload) != sum)
        throw OpenMMException("FibreIntegrator: the checkpoint's openmm-lb section does not match its checksum; the checkpoint is corrupt");
    return payload;
}

/** Each section of a checkpoint starts with its name, its version and the platform that wrote it. */
static void writeSectionHeader(ostream& stream, const string& section, int version, const Platform& platform) {
    writeString(stream, section);
    stream.write((const char*) &version, sizeof(version));
    writeString(stream, platform.getName());
}

static void readSectionHeader(istream& stream, const string& section, int version, const Platform& platform) {
    const string name = readString(stream);
    int stored = 0;
    readChecked(stream, &stored, sizeof(stored), "a section version");
    const string from = readString(stream);
    if (name != section || stored != version) {
        stringstream msg;
        msg << section << ": the checkpoint does not hold a version " << version << " '" << section
            << "' section here (found '" << name << "', version " << stored << "); it was written by another version of openmm-lb";
        throw OpenMMException(msg.str());
    }
    if (from != platform.getName())
        throw OpenMMException(section + ": the checkpoint was written on the " + from + " platform; this Context runs on " +
                              platform.getName() + ". Load it into a Context on the same platform");
}

// ---- the fluid -------------------------------------------------------------------------------

LBFluid::Parameters CommonCalcLBFluidForceKernel::latticeParameters(const LBFluidForce& force, double tau) const {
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

void CommonCalcLBFluidForceKernel::initialize(const System& system, const LBFluidForce& force, double stepSize, double tau) {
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
        fluid.reset(createFluid(grid, latticeParameters(force, tau), single));
    }
    catch (const bad_alloc&) {
        stringstream msg;
        msg << "LBFluidForce: out of memory while allocating the " << grid.n[0] << " x " << grid.n[1] << " x " << grid.n[2] << " grid";
        throw OpenMMException(msg.str());
    }
}

void CommonCalcLBFluidForceKernel::checkMemory(bool single, bool solids) const {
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

vector<LBFluid::Sphere> CommonCalcLBFluidForceKernel::spheresNow(ContextImpl& context) const {
    // Node i sits at (i + 1/2) dx: lattice coordinate = position/dx - 1/2.
    const vector<Vec3>& positions = *platformData(context).positions;
    const vector<Vec3>& velocities = *platformData(context).velocities;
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

void CommonCalcLBFluidForceKernel::synchronizeSpheres(ContextImpl& context, bool allowMove) {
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

void CommonCalcLBFluidForceKernel::checkPlacement(ContextImpl& context, const vector<LBFluid::Sphere>& spheres) const {
    const System& system = context.getSystem();
    const vector<Vec3>& x = *platformData(context).positions;
    const double dx = units.spacing();
    const char* axes = "xyz";
    // A Context starts with every particle at the origin: two or more spheres all there mean the
    // positions were never set, not that the user placed them so.
    if (spheres.size() > 1 && all_of(x.begin(), x.end(), [](const Vec3& r) {return r == Vec3();}))
        throw OpenMMException("LBFluidForce: every particle is at (0, 0, 0): the positions were not set; call "
                              "context.setPositions() (e.g. with FibreBuilder's get_positions()) before stepping or querying the fluid");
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

void CommonCalcLBFluidForceKernel::checkCoverage() const {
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

void CommonCalcLBFluidForceKernel::checkBox(ContextImpl& context) const {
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

double CommonCalcLBFluidForceKernel::execute(ContextImpl& context, bool includeForces, bool includeEnergy) {
    lock_guard<recursive_mutex> guard(lock);
    // Report the hydrodynamic force of the last step; the fluid itself never advances here.
    if (!includeForces || !forcesReported || fluid->getNumSpheres() != (int) sphereParticles.size())
        return 0.0;
    vector<Vec3>& forces = *platformData(context).forces;
    const vector<LBFluid::Wrench>& applied = fluid->getAppliedWrenches();
    for (size_t s = 0; s < sphereParticles.size(); s++)
        forces[sphereParticles[s]] += Vec3(applied[s].w[0], applied[s].w[1], applied[s].w[2])*units.force();
    return 0.0;
}

void CommonCalcLBFluidForceKernel::collide(ContextImpl& context, vector<SphereCoupling>& couplings) {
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

void CommonCalcLBFluidForceKernel::streamAndMoveSpheres(ContextImpl& context, const vector<Vec3>& velocities, const vector<Vec3>& spins) {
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

void CommonCalcLBFluidForceKernel::setSpins(const vector<Vec3>& spins) {
    lock_guard<recursive_mutex> guard(lock);
    for (size_t s = 0; s < sphereParticles.size(); s++)
        sphereSpins[s] = spins[sphereParticles[s]];
}

void CommonCalcLBFluidForceKernel::getVelocityField(ContextImpl& context, vector<Vec3>& velocities) {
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

void CommonCalcLBFluidForceKernel::getDensityField(ContextImpl& context, vector<double>& densities) {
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

void CommonCalcLBFluidForceKernel::getSolidField(ContextImpl& context, vector<int>& owners) {
    lock_guard<recursive_mutex> guard(lock);
    synchronizeSpheres(context, false);
    owners.resize(grid.numNodes());
    for (long long node = 0; node < grid.numNodes(); node++)
        owners[node] = fluid->getOwner(node);
}

void CommonCalcLBFluidForceKernel::getSphereTorques(ContextImpl& context, vector<Vec3>& torques) {
    lock_guard<recursive_mutex> guard(lock);
    torques.assign(sphereParticles.size(), Vec3());
    if (fluid->getNumSpheres() != (int) sphereParticles.size())
        return;
    const vector<LBFluid::Wrench>& applied = fluid->getAppliedWrenches();
    for (size_t s = 0; s < sphereParticles.size(); s++)
        torques[s] = Vec3(applied[s].w[3], applied[s].w[4], applied[s].w[5])*(units.force()*units.spacing());
}

void CommonCalcLBFluidForceKernel::setVelocityField(ContextImpl& context, const vector<Vec3>& velocities) {
    lock_guard<recursive_mutex> guard(lock);
    vector<double> u(3*velocities.size());
    for (size_t node = 0; node < velocities.size(); node++)
        for (int d = 0; d < 3; d++)
            u[3*node+d] = velocities[node][d]/units.velocity();
    fluid->setVelocities(u);
    outsideChanges++;
}

void CommonCalcLBFluidForceKernel::getTotals(ContextImpl& context, double& mass, Vec3& momentum) {
    lock_guard<recursive_mutex> guard(lock);
    synchronizeSpheres(context, false);
    double m, p[3];
    fluid->totals(m, p);
    mass = m*units.mass();
    momentum = Vec3(p[0], p[1], p[2])*units.momentum();
}

string CommonCalcLBFluidForceKernel::getKernelVariant(ContextImpl& context) {
    lock_guard<recursive_mutex> guard(lock);
    synchronizeSpheres(context, false);
    return getPlatform().getName() + " platform: " + fluid->describe();
}

void CommonCalcLBFluidForceKernel::copyParametersToContext(ContextImpl& context, const LBFluidForce& force, double tau) {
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

void CommonCalcLBFluidForceKernel::createCheckpoint(ContextImpl& context, ostream& stream) {
    lock_guard<recursive_mutex> guard(lock);
    writeSectionHeader(stream, "LBFluidForce", 3, getPlatform());
    const long long spheres = sphereParticles.size();
    stream.write((const char*) &spheres, sizeof(spheres));
    fluid->writeState(stream);
    stream.write((const char*) sphereSpins.data(), sizeof(Vec3)*sphereSpins.size());
    const long long size = target.size();
    stream.write((const char*) &size, sizeof(size));
    stream.write((const char*) target.data(), sizeof(LBFluid::Sphere)*target.size());
}

void CommonCalcLBFluidForceKernel::loadCheckpoint(ContextImpl& context, istream& stream) {
    lock_guard<recursive_mutex> guard(lock);
    outsideChanges++;
    readSectionHeader(stream, "LBFluidForce", 3, getPlatform());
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

// ---- the integrator --------------------------------------------------------------------------

void CommonIntegrateFibreStepKernel::initialize(ContextImpl& context, const System& system, const FibreIntegrator& integrator,
                                                const LBFluidForce* fluidForce) {
    const int numParticles = system.getNumParticles();
    masses.resize(numParticles);
    radii.assign(numParticles, 0.0);
    particleFibre.assign(numParticles, -1);
    angularVelocities.assign(numParticles, Vec3());
    tolerance = integrator.getConstraintTolerance();
    for (int i = 0; i < numParticles; i++) {
        masses[i] = system.getParticleMass(i);
        if (!(masses[i] >= 0) || !isfinite(masses[i])) {
            stringstream msg;
            msg << "FibreIntegrator: particle " << i << " has mass " << masses[i] << " amu; a mass must be finite and 0 (fixed) or more";
            throw OpenMMException(msg.str());
        }
    }
    fluid = NULL;
    if (fluidForce != NULL) {
        for (ForceImpl* impl : context.getForceImpls()) {
            LBFluidForceImpl* fluidImpl = dynamic_cast<LBFluidForceImpl*>(impl);
            if (fluidImpl != NULL && &fluidImpl->getOwner() == fluidForce) {
                fluidKernel = fluidImpl->getKernel();
                fluid = &fluidKernel.getAs<CommonCalcLBFluidForceKernel>();
            }
        }
        if (fluid == NULL)
            throw OpenMMException("FibreIntegrator: the LBFluidForce of the System has no kernel in this Context");
        for (int s = 0; s < fluidForce->getNumSpheres(); s++) {
            int particle;
            double radius;
            fluidForce->getSphereParameters(s, particle, radius);
            radii[particle] = radius;
            // a free sphere far lighter than the fluid it displaces has a meaningless (or infinite) inverse mass
            const double displaced = fluidForce->getDensity()*4.0/3.0*M_PI*radius*radius*radius, lightest = 1e-6*displaced;
            if (masses[particle] != 0.0 && masses[particle] < lightest) {
                stringstream msg;
                msg << "FibreIntegrator: sphere " << s << " (particle " << particle << ", radius " << radius << " nm) has mass "
                    << masses[particle] << " amu, less than 1e-6 of the " << displaced << " amu of fluid it displaces; give it a mass "
                    << "of at least " << lightest << " amu (or 0 for a fixed sphere)";
                throw OpenMMException(msg.str());
            }
        }
    }
    vector<char> coupled(numParticles, 0);
    for (int i = 0; i < numParticles; i++)
        coupled[i] = (radii[i] != 0.0);
    this->fluidForce = fluidForce;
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
            if (fluid != NULL && coupled[p] != coupled[fibre.particles[0]]) {
                stringstream msg;
                msg << "FibreIntegrator: fibre " << f << " has particle " << fibre.particles[0] << (coupled[fibre.particles[0]] ? "" : " not")
                    << " in the LBFluidForce but particle " << p << (coupled[p] ? "" : " not") << "; a fibre's spheres must all be "
                    << "coupled to the fluid (LBFluidForce.addSphere) or all dry";
                throw OpenMMException(msg.str());
            }
        }
        fibres.push_back(fibre);
    }
    // Substeps: each flexible fibre's stiffest elastic mode, estimated for a chain of spheres of mass m,
    // moment of inertia I = (2/5) m a^2 and bond length D (docs/method.md, "Stiff fibres"):
    //   zig-zag bending  omega_b^2 = 16 kb/(D^2 m)  (kb = EI/D of eqs. 2-5),
    //   alternating twist omega_t^2 = 4 k_t/I      (k_t of eq. 6).
    // Automatic k makes omega h <= 1 with h = dt/k (leap-frog is stable below 2).
    const int groups = integrator.getIntegrationForceGroups();
    findBendingConstants(system, groups);
    const double dt = integrator.getStepSize();
    substeps = 1;
    direct.clear();
    for (int f = 0; f < (int) fibres.size(); f++) {
        Fibre& fibre = fibres[f];
        fibre.modeFrequency = 0;
        fibre.substeps = 1;
        if (fibre.rigid)
            continue;
        double mass = masses[fibre.particles[0]], inertia = 0.4*mass*fibre.radii[0]*fibre.radii[0], bond = 1e300;
        for (size_t i = 0; i < fibre.particles.size(); i++) {
            const double m = masses[fibre.particles[i]];
            mass = min(mass, m);
            inertia = min(inertia, 0.4*m*fibre.radii[i]*fibre.radii[i]);
            if (i > 0)
                bond = min(bond, fibre.radii[i-1] + fibre.radii[i]);
        }
        const double bending = 16*fibre.bendingConstant/(bond*bond*mass);
        const double torsion = 4*fibre.torsionalStiffness/inertia;
        fibre.modeFrequency = sqrt(max(bending, torsion));
        const int requested = integrator.getFibreSubsteps(f);
        fibre.substeps = (requested > 0 ? requested : max(1, (int) ceil(fibre.modeFrequency*dt*(1 - 1e-12))));
        substeps = max(substeps, fibre.substeps);
    }
    if (substeps > 1) {
        // A bending force evaluated once per LB step would not be sub-cycled: refuse it.
        const int inner = groups & integrator.getSubstepForceGroups();
        for (int i = 0; i < system.getNumForces(); i++) {
            const CustomCompoundBondForce* force = dynamic_cast<const CustomCompoundBondForce*>(&system.getForce(i));
            const int bit = 1 << system.getForce(i).getForceGroup();
            if (force != NULL && (groups & bit) != 0 && (inner & bit) == 0 && force->getNumParticlesPerBond() == 3 &&
                    (force->getEnergyFunction() == FibreForces::bendingEnergy(false) || force->getEnergyFunction() == FibreForces::bendingEnergy(true))) {
                stringstream msg;
                msg << "FibreIntegrator: the fibres take " << substeps << " substeps per LB step, but the bending force '" << force->getName()
                    << "' is in force group " << force->getForceGroup() << ", which setSubstepForceGroups (" << integrator.getSubstepForceGroups()
                    << ") does not evaluate at every substep; include its group";
                throw OpenMMException(msg.str());
            }
        }
    }
}

const vector<ForceImpl*>* CommonIntegrateFibreStepKernel::directForces(ContextImpl& context, int groups) {
    auto known = direct.find(groups);
    if (known != direct.end())
        return known->second.first ? &known->second.second : NULL;
    pair<bool, vector<ForceImpl*> >& entry = direct[groups];
    entry.first = false;
    for (ForceImpl* impl : context.getForceImpls()) {
        const Force& force = impl->getOwner();
        if (&force == fluidForce || (groups & (1 << force.getForceGroup())) == 0)
            continue;
        const CustomCompoundBondForce* compound = dynamic_cast<const CustomCompoundBondForce*>(&force);
        const CustomBondForce* bond = dynamic_cast<const CustomBondForce*>(&force);
        const CustomExternalForce* external = dynamic_cast<const CustomExternalForce*>(&force);
        if ((compound != NULL && compound->getNumEnergyParameterDerivatives() == 0) ||
                (bond != NULL && bond->getNumEnergyParameterDerivatives() == 0) ||
                external != NULL || dynamic_cast<const HarmonicBondForce*>(&force) != NULL)
            entry.second.push_back(impl);
        else {
            entry.second.clear();
            return NULL;
        }
    }
    // virtual sites would need the platform's force distribution
    const System& system = context.getSystem();
    for (int i = 0; i < system.getNumParticles() && !entry.second.empty(); i++)
        if (system.isVirtualSite(i)) {
            entry.second.clear();
            return NULL;
        }
    entry.first = true;
    return &entry.second;
}

void CommonIntegrateFibreStepKernel::findBendingConstants(const System& system, int groups) {
    const string straight = FibreForces::bendingEnergy(false), curved = FibreForces::bendingEnergy(true);
    for (int i = 0; i < system.getNumForces(); i++) {
        const CustomCompoundBondForce* force = dynamic_cast<const CustomCompoundBondForce*>(&system.getForce(i));
        if (force == NULL || force->getNumParticlesPerBond() != 3 || (groups & (1 << force->getForceGroup())) == 0)
            continue;
        if (force->getEnergyFunction() != straight && force->getEnergyFunction() != curved)
            continue;
        int kb = -1;
        for (int k = 0; k < force->getNumPerBondParameters(); k++)
            if (force->getPerBondParameterName(k) == "kb")
                kb = k;
        if (kb < 0)
            continue;
        vector<int> particles;
        vector<double> parameters;
        for (int b = 0; b < force->getNumBonds(); b++) {
            force->getBondParameters(b, particles, parameters);
            const int f = particleFibre[particles[0]];
            if (f >= 0 && particleFibre[particles[1]] == f && particleFibre[particles[2]] == f)
                fibres[f].bendingConstant = max(fibres[f].bendingConstant, fabs(parameters[kb]));
        }
    }
}

void CommonIntegrateFibreStepKernel::computeForces(ContextImpl& context, int groups) {
    const vector<ForceImpl*>* inPlace = directForces(context, groups);
    if (inPlace != NULL) {
        // What ContextImpl::calcForcesAndEnergy does for these forces on the Reference platform: clear
        // the forces, let each add its own. With none (only the fluid acts: its forces come from
        // collide()) there is nothing more to do.
        vector<Vec3>& forces = *platformData(context).forces;
        fill(forces.begin(), forces.end(), Vec3());
        if (!inPlace->empty())
            context.updateContextState();
        for (ForceImpl* impl : *inPlace)
            impl->calcForcesAndEnergy(context, true, false, groups);
        return;
    }
    context.updateContextState();
    if (fluid != NULL)
        fluid->setForcesReported(false);
    try {
        context.calcForcesAndEnergy(true, false, groups);
    }
    catch (...) {
        if (fluid != NULL)
            fluid->setForcesReported(true);
        throw;
    }
    if (fluid != NULL)
        fluid->setForcesReported(true);
}

string CommonIntegrateFibreStepKernel::unstableFibreMessage(int index, double h, const string& what) const {
    const Fibre& fibre = fibres[index];
    const double omegaH = fibre.modeFrequency*h;
    stringstream msg;
    msg << "FibreIntegrator: fibre " << index << " (particles " << fibre.particles.front() << ".." << fibre.particles.back()
        << ") went unstable: " << what << ". Its stiffest elastic mode (bending constant kb = " << fibre.bendingConstant
        << " kJ/mol, torsional stiffness k_t = " << fibre.torsionalStiffness << " kJ/mol/rad) has omega h = " << omegaH
        << " with " << substeps << " substep(s) per LB step, h = " << h << " ps";
    if (omegaH > 1)
        msg << "; leap-frog needs omega h < 2 (the bending estimate errs on the safe side by up to 2). Take more substeps "
            << "(setFibreSubsteps(" << index << ", 0) chooses them from omega, or give at least " << (int) ceil(fibre.modeFrequency*h*substeps)
            << "), make the fibre rigid, or lower its moduli";
    else
        msg << ", within leap-frog's limit, so something else drives it: check the forces on it (e.g. overlapping spheres), "
            << "elastic forces the estimate does not know (set the substeps yourself), and the flow speed";
    return msg.str();
}

void CommonIntegrateFibreStepKernel::forEachFibre(int count, const function<void(int)>& task) {
    for (int f = 0; f < count; f++)
        task(f);
}

void CommonIntegrateFibreStepKernel::updateFibre(int index, double h, const vector<BodyTerms>& bodies, const vector<Vec3>& forces,
                                                 vector<Vec3>& positions, vector<Vec3>& velocities, double weight,
                                                 vector<Vec3>& surfaceVelocities, vector<Vec3>& surfaceSpins, bool firstSubstep) {
    Fibre& fibre = fibres[index];
    const int N = fibre.particles.size();
    vector<Vec3>& R = fibre.R;
    vector<BodyTerms>& fb = fibre.bodies;
    vector<Twist>& old = fibre.old;
    vector<Twist>& next = fibre.next;
    R.resize(N);
    fb.resize(N);
    old.resize(N);
    for (int k = 0; k < N; k++) {
        const int p = fibre.particles[k];
        R[k] = positions[p];
        fb[k] = bodies[p];
        for (int d = 0; d < 3; d++)
            fb[k].wrench[d] += forces[p][d];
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
        updateRigidFibre(R, fb, fibre.angularMomentum, h, v, next);
        for (int k = 0; k < N; k++) {
            const int p = fibre.particles[k];
            positions[p] = R[k];
            velocities[p] = v[k];
            angularVelocities[p] = next[k].Omega;
            surfaceVelocities[p] += next[k].U*weight;
            surfaceSpins[p] += next[k].Omega*weight;
        }
        return;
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
        // Eq. 6: sphere j+1 gets -k_t (phi_j - phi0) e_j, sphere j the opposite (phi0 = 0).
        if (fibre.torsionalStiffness != 0.0) {
            const Vec3 torque = d*(fibre.torsionalStiffness*fibre.twist[j]/length);
            for (int e = 0; e < 3; e++) {
                fb[j+1].wrench[3+e] -= torque[e];
                fb[j].wrench[3+e] += torque[e];
            }
        }
    }
    vector<Vec3>& midBonds = fibre.midBonds;
    if (firstSubstep)
        inverseEffectiveMasses(fb, h, fibre.inverseMasses);
    try {
        updateFlexibleFibre(R, fibre.radii, fb, fibre.inverseMasses, old, h, tolerance, next, midBonds);
    }
    catch (const OpenMMException& e) {
        throw OpenMMException(unstableFibreMessage(index, h, e.what()));
    }
    // A runaway elastic mode shows as neighbours spinning apart (a rigid motion has equal spins), and
    // leap-frog's instability (omega h > 2) has an amplification below -1: the relative spins flip
    // sign at every substep and grow. Stop when they have done so 20-fold over at least 4 substeps, or
    // for 30 substeps in a row (a stable mode near omega h = 2 flips too, but its envelope beats
    // within a few substeps), or when they pass 1 rad per substep or a surface speed of 0.5 dx/dt
    // whatever the cause; before the fluid next to the fibre goes unstable.
    const double dxPerDt = (fluid != NULL ? fluid->getSpacing()/fluid->getStepSize() : 0.0);
    vector<Vec3>& spins = fibre.spins;
    spins.resize(N-1);
    double norm2 = 0, dot = 0, worstRate = 0, worstSpeed = 0;
    int worst = 0;
    for (int j = 0; j+1 < N; j++) {
        spins[j] = next[j+1].Omega - next[j].Omega;
        norm2 += spins[j].dot(spins[j]);
        if (fibre.lastSpins.size() == spins.size())
            dot += spins[j].dot(fibre.lastSpins[j]);
        const double rate = sqrt(spins[j].dot(spins[j])), speed = rate*0.5*(fibre.radii[j] + fibre.radii[j+1]);
        if (rate > worstRate) {
            worstRate = rate;
            worstSpeed = speed;
            worst = j;
        }
    }
    const double size = sqrt(norm2);
    if (dot < 0 && size > fibre.lastSpinSize && size*h > 1e-9) {
        fibre.flips++;
        fibre.growth *= size/fibre.lastSpinSize;
    }
    else {
        fibre.flips = 0;
        fibre.growth = 1;
    }
    fibre.lastSpins.swap(spins);
    fibre.lastSpinSize = size;
    const bool flipping = (fibre.flips >= 4 && fibre.growth >= 20) || fibre.flips >= 30;
    if (flipping || worstRate*h > 1.0 || (fluid != NULL && worstSpeed > 0.5*dxPerDt)) {
        stringstream what;
        what << "spheres " << worst << " and " << worst+1 << " spin apart at " << worstRate << " rad/ps (" << worstRate*h << " rad per substep";
        if (fluid != NULL)
            what << ", surface speed " << worstSpeed/dxPerDt << " dx/dt";
        what << ")";
        if (flipping)
            what << ", the spins flipping sign at every substep for " << fibre.flips << " substeps and growing " << fibre.growth << "-fold";
        throw OpenMMException(unstableFibreMessage(index, h, what.str()));
    }
    for (int k = 0; k < N; k++) {
        const int p = fibre.particles[k];
        velocities[p] = next[k].U;
        angularVelocities[p] = next[k].Omega;
        positions[p] += velocities[p]*h;
        surfaceVelocities[p] += next[k].U*weight;
        surfaceSpins[p] += next[k].Omega*weight;
    }
    // The twist of each bond grows with the relative spin about its mid-step direction (eq. 6).
    if (fibre.torsionalStiffness != 0.0)
        for (int j = 0; j+1 < N; j++)
            fibre.twist[j] += h*(next[j+1].Omega - next[j].Omega).dot(midBonds[j]);
}

void CommonIntegrateFibreStepKernel::execute(ContextImpl& context, const FibreIntegrator& integrator) {
    // the whole step holds both locks (always in this order), so queries from other threads wait for it
    lock_guard<recursive_mutex> guard(lock);
    unique_lock<recursive_mutex> fluidGuard;
    if (fluid != NULL)
        fluidGuard = unique_lock<recursive_mutex>(fluid->getLock());
    const double dt = integrator.getStepSize();
    if (fluid != NULL && dt != fluid->getStepSize()) {
        stringstream msg;
        msg << "FibreIntegrator: the step size was changed from " << fluid->getStepSize() << " ps to " << dt
            << " ps after the Context was created, but the fluid's relaxation time was derived from the old step; "
            << "call context.reinitialize(True) after changing the step size";
        throw OpenMMException(msg.str());
    }
    ReferencePlatform::PlatformData& data = platformData(context);
    vector<Vec3>& positions = *data.positions;
    vector<Vec3>& velocities = *data.velocities;
    vector<Vec3>& forces = *data.forces;
    const int numParticles = positions.size();
    const int groups = integrator.getIntegrationForceGroups(), inner = groups & integrator.getSubstepForceGroups();
    const bool sub = (substeps > 1);
    // The explicit forces at x(t); with substeps split into the groups held over the LB step and
    // those evaluated at every substep.
    if (sub) {
        computeForces(context, groups & ~inner);
        heldForces = forces;
        computeForces(context, inner);
        firstForces = forces;
        for (int i = 0; i < numParticles; i++)
            firstForces[i] += heldForces[i];
    }
    else
        computeForces(context, groups);

    // The hydrodynamic terms of this LB step: explicit wrench and implicit drag of every sphere.
    vector<BodyTerms> bodies(numParticles);
    for (int i = 0; i < numParticles; i++) {
        bodies[i].mass = masses[i];
        bodies[i].inertia = 0.4*masses[i]*radii[i]*radii[i];
    }
    if (fluid != NULL) {
        vector<SphereCoupling> couplings;
        fluid->collide(context, couplings);
        for (const SphereCoupling& c : couplings) {
            BodyTerms& b = bodies[c.particle];
            for (int a = 0; a < 6; a++) {
                b.wrench[a] += c.wrench[a];
                for (int k = 0; k < 6; k++)
                    b.drag.m[a][k] += c.drag[a][k];
            }
        }
    }
    // What the fluid sees: the surface twist of every sphere over the step (zero for fixed ones).
    vector<Vec3> surfaceVelocities(numParticles), surfaceSpins(numParticles);

    // Flexible fibres with substeps go first, while every other particle stays at x(t); the fluid
    // sees their mean surface twist, which is also what the implicit drag acted on, so the momentum
    // of fluid plus fibres is kept.
    if (sub) {
        const double h = dt/substeps;
        for (int s = 0; s < substeps; s++) {
            if (s > 0) {
                computeForces(context, inner);
                for (int i = 0; i < numParticles; i++)
                    forces[i] += heldForces[i];
            }
            const vector<Vec3>& now = (s == 0 ? firstForces : forces);
            if (s == 0)
                meanForces.assign(numParticles, Vec3());
            for (int i = 0; i < numParticles; i++)
                meanForces[i] += now[i]*(1.0/substeps);
            forEachFibre(fibres.size(), [&](int f) {
                if (!fibres[f].rigid)
                    updateFibre(f, h, bodies, now, positions, velocities, 1.0/substeps, surfaceVelocities, surfaceSpins, s == 0);
            });
        }
    }
    // The others feel the mean force of the substeps: a pair force between a sub-cycled particle and
    // another then gives both the same impulse, and the momentum is kept.
    const vector<Vec3>& start = (sub ? meanForces : forces);

    // Particles outside fibres: leap-frog (eqs. 25-26), spheres also turn (eq. 20).
    for (int i = 0; i < numParticles; i++) {
        if (particleFibre[i] >= 0)
            continue;
        if (masses[i] == 0.0) {
            angularVelocities[i] = Vec3();
            continue; // fixed
        }
        BodyTerms b = bodies[i];
        for (int d = 0; d < 3; d++)
            b.wrench[d] += start[i][d];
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

    // Rigid fibres (and flexible ones without substeps): one step. Fibres are independent of each
    // other: each updates only its own particles.
    forEachFibre(fibres.size(), [&](int f) {
        if (!sub || fibres[f].rigid)
            updateFibre(f, dt, bodies, start, positions, velocities, 1.0, surfaceVelocities, surfaceSpins, true);
    });
    if (fluid != NULL) {
        checkWalls(positions, velocities, start, bodies);
        fluid->streamAndMoveSpheres(context, surfaceVelocities, surfaceSpins);
    }
    data.time += dt;
    data.stepCount++;
}

void CommonIntegrateFibreStepKernel::checkWalls(const vector<Vec3>& positions, const vector<Vec3>& velocities, const vector<Vec3>& systemForces,
                                                const vector<BodyTerms>& bodies) const {
    const LBGrid& grid = fluid->getGrid();
    const char* axes = "xyz";
    for (int d = 0; d < 3; d++) {
        if (!grid.walls[d])
            continue;
        const double L = grid.n[d]*fluid->getSpacing();
        for (size_t i = 0; i < positions.size(); i++) {
            if (masses[i] == 0.0 || radii[i] == 0.0)
                continue;
            const double x = positions[i][d], a = radii[i];
            if (x - a >= 0 && x + a <= L)
                continue;
            const bool low = (x - a < 0);
            // the fluid's force at the new twist: W - drag xi
            Vec3 fluidForce(bodies[i].wrench[0], bodies[i].wrench[1], bodies[i].wrench[2]);
            for (int e = 0; e < 3; e++)
                for (int k = 0; k < 3; k++)
                    fluidForce[e] -= bodies[i].drag.m[e][k]*velocities[i][k] + bodies[i].drag.m[e][3+k]*angularVelocities[i][k];
            stringstream msg;
            msg << "FibreIntegrator: the sphere of particle " << i;
            if (particleFibre[i] >= 0)
                msg << " (fibre " << particleFibre[i] << ")";
            msg << " reached the no-slip wall at " << axes[d] << " = " << (low ? 0.0 : L) << " nm: after this step its centre is at "
                << axes[d] << " = " << x << " nm, its surface " << (low ? -(x - a) : x + a - L) << " nm beyond the wall (radius " << a
                << " nm). The forces on it this step: " << systemForces[i][d] << " kJ/mol/nm along " << axes[d]
                << " from the System's forces (" << systemForces[i][0] << ", " << systemForces[i][1] << ", " << systemForces[i][2]
                << "), " << fluidForce[d] << " from the fluid. A wall repulsion must be stronger than what pushes the sphere: "
                << "lower that force, or raise the repulsion's strength";
            throw OpenMMException(msg.str());
        }
    }
}

double CommonIntegrateFibreStepKernel::computeKineticEnergy(ContextImpl& context, const FibreIntegrator& integrator) {
    lock_guard<recursive_mutex> guard(lock);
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

void CommonIntegrateFibreStepKernel::getAngularVelocities(ContextImpl& context, vector<Vec3>& result) {
    lock_guard<recursive_mutex> guard(lock);
    result = angularVelocities;
}

void CommonIntegrateFibreStepKernel::setAngularVelocities(ContextImpl& context, const vector<Vec3>& values) {
    lock_guard<recursive_mutex> guard(lock);
    for (size_t i = 0; i < values.size(); i++)
        angularVelocities[i] = (masses[i] == 0.0 || radii[i] == 0.0 ? Vec3() : values[i]);
    if (fluid != NULL)
        fluid->setSpins(angularVelocities);
}

void CommonIntegrateFibreStepKernel::stateChanged(ContextImpl& context) {
    lock_guard<recursive_mutex> guard(lock);
    for (Fibre& fibre : fibres) {
        fibre.angularMomentumKnown = false;
        fibre.lastSpins.clear();
        fibre.flips = 0;
        fibre.growth = 1;
    }
}

void CommonIntegrateFibreStepKernel::getFibreTwists(ContextImpl& context, int fibre, vector<double>& twists) {
    lock_guard<recursive_mutex> guard(lock);
    twists = fibres[fibre].twist;
}

void CommonIntegrateFibreStepKernel::createCheckpoint(ContextImpl& context, ostream& out) {
    stringstream stream;
    createSnapshot(context, stream);
    writeFramed(out, stream.str());
}

void CommonIntegrateFibreStepKernel::createSnapshot(ContextImpl& context, ostream& stream) {
    lock_guard<recursive_mutex> guard(lock);
    writeSectionHeader(stream, "FibreIntegrator", 3, getPlatform());
    // the layout it needs: particles, fibres and their sizes, whether there is a fluid
    const int layout[3] = {(int) angularVelocities.size(), (int) fibres.size(), fluid != NULL};
    stream.write((const char*) layout, sizeof(layout));
    for (const Fibre& fibre : fibres) {
        const int size = fibre.particles.size();
        stream.write((const char*) &size, sizeof(size));
    }
    stream.write((const char*) angularVelocities.data(), sizeof(Vec3)*angularVelocities.size());
    for (const Fibre& fibre : fibres) {
        stream.write((const char*) fibre.twist.data(), sizeof(double)*fibre.twist.size());
        stream.write((const char*) &fibre.angularMomentum, sizeof(Vec3));
        stream.write((const char*) &fibre.angularMomentumKnown, sizeof(bool));
    }
    if (fluid != NULL)
        fluid->createCheckpoint(context, stream);
}

void CommonIntegrateFibreStepKernel::loadCheckpoint(ContextImpl& context, istream& in) {
    istringstream stream(readFramed(in));
    loadSnapshot(context, stream);
}

void CommonIntegrateFibreStepKernel::loadSnapshot(ContextImpl& context, istream& stream) {
    lock_guard<recursive_mutex> guard(lock);
    readSectionHeader(stream, "FibreIntegrator", 3, getPlatform());
    int layout[3];
    readChecked(stream, layout, sizeof(layout), "the integrator's layout");
    vector<int> sizes(max(0, min(layout[1], 1 << 24)));
    readChecked(stream, sizes.data(), sizeof(int)*sizes.size(), "the fibres' sizes");
    vector<int> here;
    for (const Fibre& fibre : fibres)
        here.push_back(fibre.particles.size());
    if (layout[2] != (fluid != NULL)) {
        stringstream msg;
        msg << "FibreIntegrator: the checkpoint was written by a Context " << (layout[2] ? "with" : "without") << " an LBFluidForce, "
            << "but this Context has " << (fluid != NULL ? "one" : "none") << "; load it into a Context made from the same System";
        throw OpenMMException(msg.str());
    }
    if (layout[0] != (int) angularVelocities.size() || layout[1] != (int) fibres.size() || sizes != here) {
        const auto describe = [](const vector<int>& v) {
            stringstream text;
            for (size_t i = 0; i < v.size(); i++)
                text << (i > 0 ? " + " : "") << v[i];
            return v.empty() ? string("none") : text.str();
        };
        stringstream msg;
        msg << "FibreIntegrator: the checkpoint holds " << layout[0] << " particles and fibres of " << describe(sizes)
            << " spheres, but this Context has " << angularVelocities.size() << " particles and fibres of " << describe(here)
            << " spheres; load it into a Context made from the same System";
        throw OpenMMException(msg.str());
    }
    readChecked(stream, angularVelocities.data(), sizeof(Vec3)*angularVelocities.size(), "the angular velocities");
    for (Fibre& fibre : fibres) {
        readChecked(stream, fibre.twist.data(), sizeof(double)*fibre.twist.size(), "a fibre's twists");
        readChecked(stream, &fibre.angularMomentum, sizeof(Vec3), "a fibre's angular momentum");
        readChecked(stream, &fibre.angularMomentumKnown, sizeof(bool), "a fibre's angular momentum");
    }
    if (fluid != NULL) {
        fluid->loadCheckpoint(context, stream);
        fluid->setSpins(angularVelocities);
    }
}
