/* The fluid: parameters, threads, walls and its checkpoint (the solid map is in SolidMap.cpp, the populations in LBFluidT.cpp). */

#include "openmmlb/LBFluid.h"
#include "openmm/OpenMMException.h"
#include "openmmlb/WorkerPool.h"
#include "openmmlb/CheckpointIO.h"
#include "RigidMotion.h"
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
                    link.shift = lattice::movingWallShift(q, lattice::cdot(q, U)); // eq. 13: g_opp = g* - 6 w c.U
                    wallLinks.push_back(link);
                }
            }
    wallBuffer.resize(wallLinks.size());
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

