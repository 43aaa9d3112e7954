/* The fluid: parameters, threads and its checkpoint (spheres in LBFluidSpheres.cpp, links in BoundaryLinks.cpp, populations in LBFluidT.cpp). */

#include "openmmlb/LBFluid.h"
#include "openmm/OpenMMException.h"
#include "openmmlb/WorkerPool.h"
#include "openmmlb/CheckpointIO.h"
#include "RigidMotion.h"
#include <algorithm>
#include <atomic>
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
        grid(grid), stride(PopulationLayout::strideFor(grid, valueSize)), params(parameters), stepCount(0), threads(threads),
        solid(grid) {
    links.buildWalls(grid, params.wallVelocity, stride);
}

LBFluid::~LBFluid() {
}

int LBFluid::numThreads() const {
    return threads == NULL ? 1 : threads->getNumThreads();
}

void LBFluid::forRanges(long long count, const function<void(long long, long long)>& body, long long grain, bool fixedSplit) const {
    // Every body here works element by element, so the result does not depend on the split. Waking
    // the threads costs more than a few thousand elements of work, so small passes run here.
    const int T = numThreads();
    if (T == 1 || count < T*grain) {
        body(0, count);
        return;
    }
    if (fixedSplit) {
        threads->run([&](int t) { body(count*t/T, count*(t+1)/T); });
        return;
    }
    // In chunks taken in turn, so that a thread done early takes more (the spheres' passes vary sphere
    // by sphere, and another tenant may hold a core); any split gives the same numbers.
    const long long chunk = max(grain, count/(8*T));
    atomic<long long> next(0);
    threads->run([&](int) {
        for (long long begin; (begin = next.fetch_add(chunk)) < count; )
            body(begin, min(count, begin + chunk));
    });
}

void LBFluid::setParameters(const Parameters& parameters) {
    params = parameters;
    links.buildWalls(grid, params.wallVelocity, stride); // the wall velocities may have changed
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
        s << ", walls on " << wallAxes << " (" << links.wall.size() << " wall links)";
    if (spheres.empty())
        s << ", no solids";
    else
        s << ", " << spheres.size() << " spheres (" << links.numSphereLinks << " links, " << solid.numSolidNodes() << " solid nodes)";
    return s.str();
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
    writeVector(stream, solid.ownerVector());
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
    bouncedInPlace = (stepCount > 0); // checkpoints are written between steps
    readPopulations(stream);
    const long long N = grid.numNodes();
    vector<int> owners;
    readVector(stream, owners, N, "the solid map");
    readVector(stream, spheres, N, "the spheres");
    readVector(stream, pending, spheres.size(), "the pending impulses");
    readVector(stream, applied, spheres.size(), "the applied wrenches");
    solid.assign(owners, spheres.size());
    bounceVelocities = spheres; // as the fluid holds them: the last bounce-back's unless changed since
    linkSpheres(true, vector<long long>());
}

