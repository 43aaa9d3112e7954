#include "openmmlb/LBFluid.h"
#include "openmm/OpenMMException.h"
#include "openmmlb/WorkerPool.h"
#include "openmmlb/CheckpointIO.h"
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <istream>
#include <ostream>
#include <sstream>

using namespace OpenMMLB;
using namespace std;
namespace lattice = OpenMMLB::D3Q15;

static void cross(const double a[3], const double b[3], double out[3]) {
    out[0] = a[1]*b[2] - a[2]*b[1];
    out[1] = a[2]*b[0] - a[0]*b[2];
    out[2] = a[0]*b[1] - a[1]*b[0];
}

/** Rigid-body velocity of a sphere at lever arm r: U + Omega x r. */
static void rigidVelocity(const LBFluid::Sphere& s, const double r[3], double u[3]) {
    cross(s.angularVelocity, r, u);
    for (int d = 0; d < 3; d++)
        u[d] += s.velocity[d];
}

LBFluid::LBFluid(const LBGrid& grid, const Parameters& parameters, WorkerPool* threads, int valueSize) :
        grid(grid), stride(PopulationLayout::strideFor(grid, valueSize)), params(parameters), stepCount(0), threads(threads) {
    buildWallLinks();
}

LBFluid::~LBFluid() {
}

int LBFluid::numThreads() const {
    return threads == NULL ? 1 : threads->getNumThreads();
}

void LBFluid::forRanges(long long count, const function<void(long long, long long)>& body, long long grain) const {
    // Every body here works element by element, so the result does not depend on the split. Waking
    // the threads costs more than a few thousand elements of work, so small passes run here.
    const int T = numThreads();
    if (T == 1 || count < T*grain) {
        body(0, count);
        return;
    }
    threads->run([&](int t) { body(count*t/T, count*(t+1)/T); });
}

void LBFluid::setParameters(const Parameters& parameters) {
    params = parameters;
    buildWallLinks(); // the wall velocities may have changed
}

string LBFluid::describe() const {
    stringstream s;
    s << "D3Q15 BGK, " << (params.quadratic ? "quadratic" : "linear") << " equilibrium, "
      << (params.hasForce() ? "body force" : "no body force") << ", " << (isSinglePrecision() ? "single" : "double")
      << "-precision populations, in-place (AA) streaming";
    const char* axes = "xyz";
    string wallAxes;
    for (int d = 0; d < 3; d++)
        if (grid.walls[d])
            wallAxes += axes[d];
    if (wallAxes.empty())
        s << ", fully periodic (no wall pass)";
    else
        s << ", walls on " << wallAxes << " (" << wallLinks.size() << " wall links)";
    if (spheres.empty())
        s << ", no solids";
    else
        s << ", " << spheres.size() << " spheres (" << numSphereLinks << " links, " << solidNodes.size() << " solid nodes)";
    return s.str();
}

double LBFluid::separation(int axis, double x, double R) const {
    double d = x - R;
    if (!grid.walls[axis])
        d -= grid.n[axis]*floor(d/grid.n[axis] + 0.5);
    return d;
}

void LBFluid::solidVelocity(long long node, double u[3]) const {
    int x[3];
    grid.coordinates(node, x);
    const Sphere& s = spheres[owner[node]];
    double r[3];
    for (int d = 0; d < 3; d++)
        r[d] = separation(d, x[d], s.centre[d]);
    rigidVelocity(s, r, u);
}

double LBFluid::nodeDensity(long long node) const {
    double rho, u[3];
    nodeMoments(node, rho, u);
    return rho;
}

void LBFluid::stopUnstable(long long node, double rho, double speed) const {
    int x[3];
    grid.coordinates(node, x);
    stringstream msg;
    msg << "LBFluidForce: the fluid went unstable in LB step " << stepCount << ": node (" << x[0] << ", " << x[1] << ", " << x[2]
        << ") has density " << rho << " and speed " << speed << " in lattice units (Mach " << speed/sqrt(lattice::cs2)
        << "; the lattice needs a positive density and Mach well below 1). The relaxation time is tau = " << params.tau
        << ". Lower the wall speeds, the body acceleration or the step size, or raise the viscosity.";
    throw OpenMM::OpenMMException(msg.str());
}

// ---- walls -------------------------------------------------------------------------------

void LBFluid::buildWallLinks() {
    // Every link that leaves the box through a wall bounces back from it (eq. 13). A link through an
    // edge or a corner crosses several walls; each component t of the velocity it sees is the mean,
    // over the walls it crosses that are not normal to t, of their t-components. That keeps the mass
    // at every node: the links of a node through one wall W are symmetric under the reflection
    // c_t -> -c_t along each axis t of W, so sum_q w_q c_q,t U_W,t vanishes over them, provided each
    // pair of mirror links sees U_W,t with the same weight; the reflection changes only whether a
    // link crosses a wall normal to t, which this rule ignores. Two walls sliding along their common
    // edge at U give its links U; walls on one axis only (Couette) have no edges: plain eq. 13.
    wallLinks.clear();
    if (!grid.walls[0] && !grid.walls[1] && !grid.walls[2])
        return;
    const PopulationLayout even = layout(0);
    for (int i = 0; i < grid.n[0]; i++)
        for (int j = 0; j < grid.n[1]; j++)
            for (int k = 0; k < grid.n[2]; k++) {
                const int x[3] = {i, j, k};
                const long long node = grid.index(i, j, k);
                for (int q = 1; q < lattice::Q; q++) {
                    double U[3] = {0, 0, 0};
                    int count[3] = {0, 0, 0}, crossed = 0;
                    for (int d = 0; d < 3; d++) {
                        const int y = x[d] + lattice::c[q][d];
                        if (grid.walls[d] && (y < 0 || y >= grid.n[d])) {
                            const int side = (y < 0 ? 0 : 1);
                            for (int t = 0; t < 3; t++)
                                if (t != d) {
                                    U[t] += params.wallVelocity[d][side][t];
                                    count[t]++;
                                }
                            crossed++;
                        }
                    }
                    if (crossed == 0)
                        continue;
                    for (int t = 0; t < 3; t++)
                        if (count[t] > 1)
                            U[t] /= count[t];
                    WallLink link;
                    link.node = node;
                    link.slot[0] = even.post(q, node, i, j, k);
                    link.slot[1] = even.bounced(q, node, i, j, k);
                    link.shift = 6.0*lattice::w[q]*lattice::cdot(q, U); // eq. 13: g_opp = g* - 6 w c.U
                    wallLinks.push_back(link);
                }
            }
    wallBuffer.resize(wallLinks.size());
}

// ---- the solid map ---------------------------------------------------------------------------

/** The node range a sphere can reach on one axis, at most the whole axis (lo..hi inclusive). */
static void axisRange(double centre, double reach, int n, bool wall, int& lo, int& hi) {
    lo = (int) ceil(centre - reach);
    hi = (int) floor(centre + reach);
    if (wall) {
        lo = max(lo, 0);
        hi = min(hi, n-1);
    }
    else if (hi - lo + 1 > n)
        hi = lo + n - 1;
}

void LBFluid::mapSpheres(const vector<Sphere>& s, vector<long long>& touched) {
    // A node is solid when its centre lies strictly inside a sphere; a node inside two spheres
    // belongs to the one it is deeper in (smaller |x - R| - a), the lower index on a tie.
    touched.clear();
    for (int index = 0; index < (int) s.size(); index++) {
        const Sphere& sphere = s[index];
        int lo[3], hi[3];
        double centre[3];
        for (int d = 0; d < 3; d++) {
            centre[d] = onGrid(sphere.centre[d], d);
            axisRange(centre[d], sphere.radius, grid.n[d], grid.walls[d], lo[d], hi[d]);
        }
        for (int i = lo[0]; i <= hi[0]; i++)
            for (int j = lo[1]; j <= hi[1]; j++)
                for (int k = lo[2]; k <= hi[2]; k++) {
                    const int x[3] = {i, j, k};
                    const int y[3] = {wrapInto(i, 0), wrapInto(j, 1), wrapInto(k, 2)};
                    double r2 = 0;
                    for (int d = 0; d < 3; d++) {
                        const double dx = x[d] - centre[d];
                        r2 += dx*dx;
                    }
                    if (!(r2 < sphere.radius*sphere.radius))
                        continue;
                    const long long node = grid.index(y[0], y[1], y[2]);
                    const int current = mapScratch[node];
                    if (current == -1) {
                        mapScratch[node] = index;
                        touched.push_back(node);
                        continue;
                    }
                    double other2 = 0;
                    for (int d = 0; d < 3; d++) {
                        const double dx = separation(d, y[d], s[current].centre[d]);
                        other2 += dx*dx;
                    }
                    if (sqrt(r2) - sphere.radius < sqrt(other2) - s[current].radius)
                        mapScratch[node] = index;
                }
    }
    sort(touched.begin(), touched.end());
}

void LBFluid::placeSpheres(const vector<Sphere>& newSpheres) {
    pending.assign(newSpheres.size(), Wrench());
    applied.assign(newSpheres.size(), Wrench());
    updateSolidMap(newSpheres, false);
}

void LBFluid::moveSpheres(const vector<Sphere>& newSpheres) {
    updateSolidMap(newSpheres, true);
}

void LBFluid::setSphereVelocities(const vector<Sphere>& moving) {
    for (size_t s = 0; s < spheres.size(); s++)
        for (int d = 0; d < 3; d++) {
            spheres[s].velocity[d] = moving[s].velocity[d];
            spheres[s].angularVelocity[d] = moving[s].angularVelocity[d];
        }
}

void LBFluid::updateSolidMap(const vector<Sphere>& newSpheres, bool impulses) {
    // Eq. 15: a node swallowed by a sphere gives it its momentum rho u (lever arm x - R); a node
    // the sphere leaves is filled with f^eq(rho_new, U_b(x)) and the sphere pays rho_new U_b(x),
    // rho_new being the mean density of the neighbouring fluid nodes. couple() hands both to the
    // sphere. Without impulses (placement) a node the spheres leave gets the fluid at rest.
    const long long N = grid.numNodes();
    if (owner.empty()) {
        if (newSpheres.empty())
            return; // no solid map without spheres
        owner.assign(N, -1);
        mapScratch.assign(N, -1);
        rowSolid.assign(grid.n[0]*grid.n[1], 0);
    }
    vector<long long>& touched = touchedScratch;
    mapSpheres(newSpheres, touched);
    vector<long long>& candidates = candidateScratch;
    candidates.clear();
    set_union(solidNodes.begin(), solidNodes.end(), touched.begin(), touched.end(), back_inserter(candidates));
    vector<Wrench> impulse(newSpheres.size());
    // The spheres whose links change: those that gain or lose a node, and those next to a node that
    // turns from fluid to solid or back (its links into them appear or go).
    const bool resized = (newSpheres.size() != spheres.size());
    vector<char> relink(newSpheres.size(), resized);
    for (long long node : candidates) {
        const int before = owner[node], after = mapScratch[node];
        if (before == after)
            continue;
        if (before >= 0 && before < (int) relink.size())
            relink[before] = true;
        if (after >= 0)
            relink[after] = true;
        if ((before < 0) == (after < 0))
            continue;
        for (int q = 1; q < lattice::Q; q++) {
            const long long next = grid.neighbour(node, q, +1);
            const int nearBy = mapScratch[next]; // the new owner of a neighbour: x links into it
            if (nearBy >= 0)
                relink[nearBy] = true;
        }
        int x[3];
        grid.coordinates(node, x);
        if (after >= 0) {
            // covered
            if (!impulses)
                continue;
            double rho, u[3], r[3], momentum[3], torque[3];
            nodeMoments(node, rho, u);
            for (int d = 0; d < 3; d++) {
                momentum[d] = rho*u[d];
                r[d] = separation(d, x[d], newSpheres[after].centre[d]);
            }
            cross(r, momentum, torque);
            for (int d = 0; d < 3; d++) {
                impulse[after].w[d] += momentum[d];
                impulse[after].w[3+d] += torque[d];
            }
            continue;
        }
        // uncovered
        double rhoNew = 1.0, ub[3] = {0, 0, 0}, r[3];
        const Sphere& s = newSpheres[before];
        for (int d = 0; d < 3; d++)
            r[d] = separation(d, x[d], s.centre[d]);
        if (impulses) {
            double rhoSum = 0;
            int count = 0;
            for (int q = 1; q < lattice::Q; q++) {
                if (grid.crossesWall(node, q))
                    continue;
                const long long next = grid.neighbour(x[0], x[1], x[2], q, +1);
                if (owner[next] < 0 && mapScratch[next] < 0) {
                    rhoSum += nodeDensity(next);
                    count++;
                }
            }
            if (count > 0)
                rhoNew = rhoSum/count;
            rigidVelocity(s, r, ub);
        }
        double ueq[3];
        for (int d = 0; d < 3; d++)
            ueq[d] = ub[d] - 0.5*params.acceleration[d]; // so that the node's velocity u = j/rho + a/2 is U_b
        setNodeEquilibrium(node, rhoNew, ueq);
        if (impulses) {
            double momentum[3], torque[3];
            for (int d = 0; d < 3; d++)
                momentum[d] = rhoNew*ub[d];
            if (isSinglePrecision()) {
                // the sphere pays what the node holds after rounding
                double rho, u[3];
                nodeMoments(node, rho, u);
                for (int d = 0; d < 3; d++)
                    momentum[d] = rho*u[d];
            }
            cross(r, momentum, torque);
            for (int d = 0; d < 3; d++) {
                impulse[before].w[d] -= momentum[d];
                impulse[before].w[3+d] -= torque[d];
            }
        }
    }
    // Commit the new map.
    for (long long node : candidates) {
        const int before = owner[node], after = mapScratch[node];
        const long long row = node/grid.n[2];
        rowSolid[row] += (after >= 0) - (before >= 0);
        owner[node] = after;
        mapScratch[node] = -1;
    }
    solidNodes.swap(touchedScratch);
    spheres = newSpheres;
    pending.resize(spheres.size());
    applied.resize(spheres.size());
    for (size_t s = 0; s < spheres.size(); s++)
        for (int a = 0; a < 6; a++)
            pending[s].w[a] += impulse[s].w[a];
    // The links follow the map; a sphere whose part of it did not change keeps its links, with new lever arms.
    if (resized || sphereLinks.size() != spheres.size())
        buildSphereLinks();
    else {
        const long long grain = (numSphereLinks >= 2048 ? 1 : spheres.size()+1); // threads only for many links
        forRanges(spheres.size(), [&](long long begin, long long end) {
            for (long long s = begin; s < end; s++) {
                if (relink[s])
                    buildSphereLinks(s);
                else
                    updateLeverArms(s);
            }
        }, grain);
        numSphereLinks = 0;
        for (const vector<SphereLink>& links : sphereLinks)
            numSphereLinks += links.size();
    }
}

void LBFluid::buildSphereLinks() {
    sphereLinks.assign(spheres.size(), vector<SphereLink>());
    linkMoments.assign(spheres.size(), LinkMoments());
    numSphereLinks = 0;
    for (int s = 0; s < (int) spheres.size(); s++) {
        buildSphereLinks(s);
        numSphereLinks += sphereLinks[s].size();
    }
}

void LBFluid::buildSphereLinks(int s) {
    // Every link from a fluid node x into a solid node y = x + c_q (not through a wall) belongs to
    // the owner of y; the boundary point is half-way along it, lever arm r = x + c_q/2 - R. Found
    // from the sphere's solid nodes, each looking back along every c_q.
    vector<SphereLink>& links = sphereLinks[s];
    links.clear();
    const PopulationLayout even = layout(0);
    const Sphere& sphere = spheres[s];
    int lo[3], hi[3];
    double centre[3]; // on the grid
    for (int d = 0; d < 3; d++) {
        centre[d] = onGrid(sphere.centre[d], d);
        axisRange(centre[d], sphere.radius, grid.n[d], grid.walls[d], lo[d], hi[d]);
    }
    for (int iu = lo[0]; iu <= hi[0]; iu++)
        for (int ju = lo[1]; ju <= hi[1]; ju++)
            for (int ku = lo[2]; ku <= hi[2]; ku++) {
                const int y[3] = {wrapInto(iu, 0), wrapInto(ju, 1), wrapInto(ku, 2)};
                if (owner[grid.index(y[0], y[1], y[2])] != s)
                    continue;
                for (int q = 1; q < lattice::Q; q++) {
                    int x[3];
                    bool beyondWall = false;
                    for (int d = 0; d < 3; d++) {
                        x[d] = y[d] - lattice::c[q][d];
                        beyondWall = beyondWall || (grid.walls[d] && (x[d] < 0 || x[d] >= grid.n[d]));
                        x[d] = grid.wrap(x[d], d);
                    }
                    const long long node = grid.index(x[0], x[1], x[2]);
                    if (beyondWall || owner[node] >= 0)
                        continue;
                    SphereLink link;
                    link.node = node;
                    link.q = q;
                    link.slot[0] = even.post(q, node, x[0], x[1], x[2]);
                    link.slot[1] = even.bounced(q, node, x[0], x[1], x[2]);
                    for (int d = 0; d < 3; d++) {
                        // the boundary point in the sphere's periodic image, so that r = point - R
                        double r = (x[d] + 0.5*lattice::c[q][d]) - centre[d];
                        if (!grid.walls[d])
                            r = (2*r > grid.n[d] ? r - grid.n[d] : (2*r < -grid.n[d] ? r + grid.n[d] : r));
                        link.point[d] = sphere.centre[d] + r;
                        link.r[d] = link.point[d] - sphere.centre[d];
                    }
                    links.push_back(link);
                }
            }
    // The drag's link sums about the first link's boundary point (independent of when the links
    // were built, so a checkpoint restart gives the same bits).
    LinkMoments& m = linkMoments[s];
    m = LinkMoments();
    if (links.empty())
        return;
    for (int d = 0; d < 3; d++)
        m.anchor[d] = links[0].point[d];
    for (const SphereLink& link : links) {
        const double c[3] = {(double) lattice::c[link.q][0], (double) lattice::c[link.q][1], (double) lattice::c[link.q][2]};
        double r0[3], a[3];
        for (int d = 0; d < 3; d++)
            r0[d] = link.point[d] - m.anchor[d];
        cross(r0, c, a);
        const double k = 6.0*lattice::w[link.q];
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++) {
                m.M0.m[i][j] += k*c[i]*c[j];
                m.A1.m[i][j] += k*c[i]*a[j];
                m.A2.m[i][j] += k*a[i]*a[j];
            }
    }
}

void LBFluid::updateLeverArms(int s) {
    const double* centre = spheres[s].centre;
    for (SphereLink& link : sphereLinks[s])
        for (int d = 0; d < 3; d++)
            link.r[d] = link.point[d] - centre[d];
}

// ---- checkpoints -------------------------------------------------------------------------------

template <class T>
static void writeVector(ostream& stream, const vector<T>& v) {
    const long long size = v.size();
    stream.write((const char*) &size, sizeof(size));
    stream.write((const char*) v.data(), sizeof(T)*v.size());
}

/** Read exactly `bytes` or throw (the framing checks the whole section first; this is the second line). */
static void readChecked(istream& stream, void* data, size_t bytes, const char* what) {
    readExactly(stream, data, bytes, "LBFluidForce", what);
}

/** A vector of 0 to `most` elements. */
template <class T>
static void readVector(istream& stream, vector<T>& v, long long most, const char* what) {
    long long size;
    readChecked(stream, &size, sizeof(size), what);
    if (size < 0 || size > most) {
        stringstream msg;
        msg << "LBFluidForce: the checkpoint gives " << what << " " << size << " elements, more than the " << most << " possible; it is corrupt";
        throw OpenMM::OpenMMException(msg.str());
    }
    v.resize(size);
    readChecked(stream, v.data(), sizeof(T)*v.size(), what);
}

void LBFluid::writeState(ostream& stream) const {
    const int single = isSinglePrecision();
    stream.write((const char*) grid.n, sizeof(grid.n));
    stream.write((const char*) &single, sizeof(single));
    stream.write((const char*) &stepCount, sizeof(stepCount));
    writePopulations(stream);
    writeVector(stream, owner);
    writeVector(stream, spheres);
    writeVector(stream, pending);
    writeVector(stream, applied);
}

void LBFluid::readState(istream& stream) {
    int stored[3], single;
    readChecked(stream, stored, sizeof(stored), "the grid size");
    readChecked(stream, &single, sizeof(single), "the precision");
    if (stored[0] != grid.n[0] || stored[1] != grid.n[1] || stored[2] != grid.n[2] || single != (int) isSinglePrecision()) {
        stringstream msg;
        msg << "LBFluidForce: the checkpoint holds a " << stored[0] << " x " << stored[1] << " x " << stored[2] << " fluid grid in "
            << (single ? "single" : "double") << " precision, but this Context's fluid is " << grid.n[0] << " x " << grid.n[1]
            << " x " << grid.n[2] << " in " << (isSinglePrecision() ? "single" : "double") << " precision";
        throw OpenMM::OpenMMException(msg.str());
    }
    readChecked(stream, &stepCount, sizeof(stepCount), "the step count");
    readPopulations(stream);
    const long long N = grid.numNodes();
    readVector(stream, owner, N, "the solid map");
    if (!owner.empty() && (long long) owner.size() != N)
        throw OpenMM::OpenMMException("LBFluidForce: the checkpoint's solid map does not cover the grid; it is corrupt");
    readVector(stream, spheres, N, "the spheres");
    readVector(stream, pending, spheres.size(), "the pending impulses");
    readVector(stream, applied, spheres.size(), "the applied wrenches");
    for (int o : owner)
        if (o < -1 || o >= (int) spheres.size())
            throw OpenMM::OpenMMException("LBFluidForce: the checkpoint's solid map names a sphere it does not hold; it is corrupt");
    solidNodes.clear();
    mapScratch.clear();
    rowSolid.clear();
    if (!owner.empty()) {
        mapScratch.assign(owner.size(), -1);
        rowSolid.assign(grid.n[0]*grid.n[1], 0);
        for (long long node = 0; node < (long long) owner.size(); node++)
            if (owner[node] >= 0) {
                solidNodes.push_back(node);
                rowSolid[node/grid.n[2]]++;
            }
    }
    buildSphereLinks();
}

// ---- the populations ---------------------------------------------------------------------------

template <class Real>
LBFluidT<Real>::LBFluidT(const LBGrid& grid, const Parameters& parameters, WorkerPool* threads) :
        LBFluid(grid, parameters, threads, sizeof(Real)) {
    const long long N = grid.numNodes();
    size_t bytes = sizeof(Real)*lattice::Q*stride;
    bytes = (bytes + 63)/64*64;
    g = static_cast<Real*>(aligned_alloc(64, bytes));
    if (g == NULL) {
        stringstream msg;
        msg << "LBFluidForce: could not allocate " << bytes/1e9 << " GB for the populations of the " << grid.n[0] << " x "
            << grid.n[1] << " x " << grid.n[2] << " grid";
        throw OpenMM::OpenMMException(msg.str());
    }
    // The fluid at rest; each thread first touches the nodes its sweeps will work on.
    double u[3] = {-0.5*params.acceleration[0], -0.5*params.acceleration[1], -0.5*params.acceleration[2]};
    Real rest[lattice::Q];
    for (int q = 0; q < lattice::Q; q++)
        rest[q] = (Real) lattice::equilibrium(q, 1.0, u, params.quadratic);
    forRanges(N, [&](long long begin, long long end) {
        for (int q = 0; q < lattice::Q; q++)
            for (long long x = begin; x < end; x++)
                g[q*stride + x] = rest[q];
    });
}

template <class Real>
LBFluidT<Real>::~LBFluidT() {
    free(g);
}

template <class Real>
void LBFluidT<Real>::sweep() {
    // The readable sweep: one node at a time, every population where PopulationLayout says it is.
    const PopulationLayout layout = this->layout(parity());
    const double omega = 1.0/params.tau, forcing = 1.0 - 0.5/params.tau;
    const double* a = params.acceleration;
    const double halfA[3] = {0.5*a[0], 0.5*a[1], 0.5*a[2]};
    const bool force = params.hasForce();
    for (int i = 0; i < grid.n[0]; i++)
        for (int j = 0; j < grid.n[1]; j++)
            for (int k = 0; k < grid.n[2]; k++) {
                const long long x = grid.index(i, j, k);
                if (getOwner(x) >= 0)
                    continue; // no fluid inside spheres
                double f[lattice::Q], drho, J[3];
                for (int q = 0; q < lattice::Q; q++)
                    f[q] = g[layout.pre(q, x, i, j, k)];
                lattice::moments(f, drho, J);
                const double rho = 1.0 + drho;
                // Guo's half-force velocity: m = rho u = j + rho a/2, u = j/rho + a/2
                const double m[3] = {J[0] + rho*halfA[0], J[1] + rho*halfA[1], J[2] + rho*halfA[2]};
                const double mm = m[0]*m[0] + m[1]*m[1] + m[2]*m[2];
                if (!(rho > 0.0) || !(mm < lattice::cs2*rho*rho))
                    stopUnstable(x, rho, sqrt(mm)/fabs(rho));
                const double u[3] = {J[0]/rho + halfA[0], J[1]/rho + halfA[1], J[2]/rho + halfA[2]};
                const double F[3] = {rho*a[0], rho*a[1], rho*a[2]};
                for (int q = 0; q < lattice::Q; q++) {
                    const double geq = lattice::equilibrium(q, drho, rho, m, u, params.quadratic);
                    const double source = (force ? lattice::guoForcing(q, u, F, forcing, params.quadratic) : 0.0);
                    f[q] = lattice::bgkCollision(f[q], geq, omega, source);
                }
                for (int q = 0; q < lattice::Q; q++)
                    g[layout.post(q, x, i, j, k)] = (Real) f[q];
            }
}

void LBFluid::linkDrag(const LinkMoments& m, const double centre[3], double drag[6][6]) {
    // sum k J J^T with J = (c, r x c), r = b - R = r0 - delta, delta = R - anchor, X = [delta]x,
    // so r x c = a - X c:  tt = M0,  tr = A1 + M0 X,  rt = tr^T,  rr = A2 + A1^T X - X A1 - X M0 X.
    const Mat3 X = Mat3::cross(OpenMM::Vec3(centre[0], centre[1], centre[2]) - m.anchor);
    const Mat3 tr = m.A1 + m.M0*X, rr = m.A2 + m.A1.transpose()*X - X*m.A1 - X*(m.M0*X);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
            drag[i][j] = m.M0.m[i][j];
            drag[i][3+j] = drag[3+j][i] = tr.m[i][j];
            // exactly symmetric, as the sum it replaces
            drag[3+i][3+j] = (i == j ? rr.m[i][j] : 0.5*(rr.m[i][j] + rr.m[j][i]));
        }
}

template <class Real>
void LBFluidT<Real>::couple(vector<Coupling>& couplings) {
    // Eq. 14 per link, with U_b = U + Omega x r = J (U, Omega), J = (c, r x c):
    //   dP = 2 c (g* - 3 w c.U_b) = 2 g* c - 6 w c (J . (U, Omega)),
    // so the wrench is sum 2 g* J^T - sum 6 w J^T J (U, Omega).
    const int P = parity();
    couplings.resize(spheres.size());
    const long long grain = (numSphereLinks >= 2048 ? 1 : spheres.size()+1); // threads only for many links
    forRanges(spheres.size(), [&](long long begin, long long end) {
        for (long long s = begin; s < end; s++) {
            Coupling& coupling = couplings[s];
            for (int a = 0; a < 6; a++)
                coupling.wrench[a] = pending[s].w[a]; // covering/uncovering impulses of the last move (eq. 15)
            for (SphereLink& link : sphereLinks[s]) {
                const double c[3] = {(double) lattice::c[link.q][0], (double) lattice::c[link.q][1], (double) lattice::c[link.q][2]};
                double rxc[3];
                cross(link.r, c, rxc);
                const double J[6] = {c[0], c[1], c[2], rxc[0], rxc[1], rxc[2]};
                link.post = g[link.slot[P]]; // for bounceBack(), which comes before any change to it
                const double exchanged = lattice::exchangedMomentum(link.q, link.post, 0.0);
                for (int a = 0; a < 6; a++)
                    coupling.wrench[a] += exchanged*J[a];
            }
            linkDrag(linkMoments[s], spheres[s].centre, coupling.drag);
        }
    }, grain);
    applied = pending;
    pending.assign(spheres.size(), Wrench());
}

template <class Real>
void LBFluidT<Real>::bounceBack(const vector<Sphere>& movingSpheres) {
    const int P = parity();
    // Walls: a link and its partner through the periodic storage swap places, so read all, then write.
    forRanges(wallLinks.size(), [&](long long begin, long long end) {
        for (long long l = begin; l < end; l++)
            wallBuffer[l] = g[wallLinks[l].slot[P]] - wallLinks[l].shift;
    });
    forRanges(wallLinks.size(), [&](long long begin, long long end) {
        for (long long l = begin; l < end; l++)
            if (getOwner(wallLinks[l].node) < 0)
                g[wallLinks[l].slot[1-P]] = (Real) wallBuffer[l];
    });
    // Spheres: bounce back from the moving surface (eq. 13); the momentum given to the sphere
    // (eq. 14) and its torque r x dP (eqs. 16-17).
    setSphereVelocities(movingSpheres);
    const long long grain = (numSphereLinks >= 2048 ? 1 : spheres.size()+1); // threads only for many links
    forRanges(spheres.size(), [&](long long begin, long long end) {
        for (long long s = begin; s < end; s++) {
            Wrench& w = applied[s];
            for (const SphereLink& link : sphereLinks[s]) {
                double ub[3];
                rigidVelocity(spheres[s], link.r, ub);
                const double cu = lattice::cdot(link.q, ub);
                const double gPost = link.post, bounced = lattice::movingWallBounceBack(link.q, gPost, cu);
                const Real stored = (Real) bounced;
                g[link.slot[1-P]] = stored;
                const double exchanged = lattice::exchangedMomentum(link.q, gPost, cu);
                const double dP[3] = {exchanged*lattice::c[link.q][0], exchanged*lattice::c[link.q][1], exchanged*lattice::c[link.q][2]};
                double torque[3];
                cross(link.r, dP, torque);
                for (int d = 0; d < 3; d++) {
                    w.w[d] += dP[d];
                    w.w[3+d] += torque[d];
                }
                // Single precision: the fluid got the rounded value, the sphere the exact one; the
                // difference goes to the sphere with the next step's impulses, so the sum is kept.
                const double rounding = (double) stored - bounced;
                if (sizeof(Real) < sizeof(double) && rounding != 0.0) {
                    const double dR[3] = {rounding*lattice::c[link.q][0], rounding*lattice::c[link.q][1], rounding*lattice::c[link.q][2]};
                    cross(link.r, dR, torque);
                    for (int d = 0; d < 3; d++) {
                        pending[s].w[d] += dR[d];
                        pending[s].w[3+d] += torque[d];
                    }
                }
            }
        }
    }, grain);
    stepCount++;
}

template <class Real>
void LBFluidT<Real>::nodeMoments(long long node, double& rho, double u[3]) const {
    const PopulationLayout layout = this->layout(parity());
    int x[3];
    grid.coordinates(node, x);
    double f[lattice::Q];
    for (int q = 0; q < lattice::Q; q++)
        f[q] = g[layout.pre(q, node, x[0], x[1], x[2])];
    lattice::moments(f, params.acceleration, rho, u);
}

template <class Real>
void LBFluidT<Real>::setNodeEquilibrium(long long node, double rho, const double u[3]) {
    const PopulationLayout layout = this->layout(parity());
    int x[3];
    grid.coordinates(node, x);
    for (int q = 0; q < lattice::Q; q++)
        g[layout.pre(q, node, x[0], x[1], x[2])] = (Real) lattice::equilibrium(q, rho, u, params.quadratic);
}

template <class Real>
void LBFluidT<Real>::setVelocities(const vector<double>& u) {
    // The populations get the moments rho = 1 and j = u - F/2, so that nodeMoments() returns u.
    forRanges(grid.numNodes(), [&](long long begin, long long end) {
        for (long long node = begin; node < end; node++) {
            double ueq[3];
            for (int d = 0; d < 3; d++)
                ueq[d] = u[3*node+d] - 0.5*params.acceleration[d];
            setNodeEquilibrium(node, 1.0, ueq);
        }
    });
}

template <class Real>
void LBFluidT<Real>::totals(double& mass, double momentum[3]) const {
    // Sums per row, then over the rows in order: the same for any number of threads.
    const int rows = grid.n[0]*grid.n[1];
    vector<double> partial(4*rows, 0.0);
    forRanges(rows, [&](long long begin, long long end) {
        for (long long row = begin; row < end; row++)
            for (int k = 0; k < grid.n[2]; k++) {
                const long long node = row*grid.n[2] + k;
                if (getOwner(node) >= 0)
                    continue;
                double rho, u[3];
                nodeMoments(node, rho, u);
                partial[4*row] += rho;
                for (int d = 0; d < 3; d++)
                    partial[4*row+1+d] += rho*u[d];
            }
    });
    mass = 0;
    momentum[0] = momentum[1] = momentum[2] = 0;
    for (int row = 0; row < rows; row++) {
        mass += partial[4*row];
        for (int d = 0; d < 3; d++)
            momentum[d] += partial[4*row+1+d];
    }
}

template <class Real>
void LBFluidT<Real>::writePopulations(ostream& stream) const {
    stream.write((const char*) g, sizeof(Real)*lattice::Q*stride);
}

template <class Real>
void LBFluidT<Real>::readPopulations(istream& stream) {
    readChecked(stream, g, sizeof(Real)*lattice::Q*stride, "the populations");
}

template class OpenMMLB::LBFluidT<double>;
template class OpenMMLB::LBFluidT<float>;
