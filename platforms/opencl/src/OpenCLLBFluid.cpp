#include "OpenCLLBFluid.h"
#include "LBKernelSources.h"
#include "OpenCLLBUtilities.h"
#include "openmm/OpenMMException.h"
#include "openmm/opencl/OpenCLContext.h"
#include <algorithm>
#include <climits>
#include <cmath>
#include <map>
#include <memory>
#include <sstream>

using namespace OpenMMLB;
using namespace OpenMM;
using namespace std;
namespace lattice = OpenMMLB::D3Q15;

template <class Real>
OpenCLLBFluid<Real>::OpenCLLBFluid(const LBGrid& grid, const LBFluid::Parameters& parameters, OpenCLContext& cl, bool doubleArithmetic) :
        LBFluidT<Real>(grid, parameters, NULL), cl(cl), doubleArithmetic(doubleArithmetic) {
    if (grid.numNodes() >= INT_MAX) {
        stringstream msg;
        msg << "LBFluidForce: the OpenCL platform takes grids of fewer than " << INT_MAX << " nodes; this one has " << grid.numNodes();
        throw OpenMMException(msg.str());
    }
    if ((doubleArithmetic || sizeof(Real) == sizeof(double)) && !cl.getSupportsDoublePrecision())
        throw OpenMMException("LBFluidForce: the OpenCL device " + cl.getDevice().getInfo<CL_DEVICE_NAME>() +
                              " has no double precision; use the platform's Precision property 'single' and LBFluidForce.setPrecision(Single)");
    // the populations are one buffer: it must fit the device's largest allocation and its memory
    const cl_ulong bytes = (cl_ulong) lattice::Q*this->stride*sizeof(Real);
    const cl_ulong largest = cl.getDevice().getInfo<CL_DEVICE_MAX_MEM_ALLOC_SIZE>(), total = cl.getDevice().getInfo<CL_DEVICE_GLOBAL_MEM_SIZE>();
    if (bytes > largest || bytes > total) {
        stringstream msg;
        msg << "LBFluidForce: the " << grid.n[0] << " x " << grid.n[1] << " x " << grid.n[2] << " grid's populations take " << bytes/1e9
            << " GB in one buffer, but the OpenCL device " << cl.getDevice().getInfo<CL_DEVICE_NAME>() << " allocates at most "
            << largest/1e9 << " GB at once (" << total/1e9 << " GB in all); use fewer nodes"
            << (sizeof(Real) == sizeof(double) ? ", or setPrecision(Single) to halve it" : "");
        throw OpenMMException(msg.str());
    }
    populations.initialize(cl, lattice::Q*this->stride, sizeof(Real), "lbPopulations");
    collision.initialize(cl, 19, doubleArithmetic ? sizeof(double) : sizeof(float), "lbCollision");
    trouble.initialize<int>(cl, 1, "lbTrouble");
    owners.initialize<int>(cl, 1, "lbOwners"); // the whole map once there are spheres
    const int none = INT_MAX;
    trouble.upload(&none);
    compile();
    uploadParameters();
}

template <class Real>
OpenCLLBFluid<Real>::~OpenCLLBFluid() {
}

template <class Real>
void OpenCLLBFluid<Real>::setParameters(const LBFluid::Parameters& parameters) {
    LBFluid::setParameters(parameters);
    if (this->params.quadratic != compiledQuadratic || this->params.hasForce() != compiledForce)
        compile();
    uploadParameters();
}

template <class Real>
void OpenCLLBFluid<Real>::compile() {
    // The scene's equilibrium and forcing are compiled in (as the CPU platform's sweep variants).
    map<string, string> defines;
    defines["STORE"] = (sizeof(Real) == sizeof(double) ? "double" : "float");
    defines["STORE_IS_DOUBLE"] = (sizeof(Real) == sizeof(double) ? "1" : "0");
    defines["CALC"] = (doubleArithmetic ? "double" : "float");
    defines["CALC_IS_DOUBLE"] = (doubleArithmetic ? "1" : "0");
    defines["QUADRATIC"] = (this->params.quadratic ? "1" : "0");
    defines["FORCE"] = (this->params.hasForce() ? "1" : "0");
    defines["NX"] = to_string(this->grid.n[0]);
    defines["NY"] = to_string(this->grid.n[1]);
    defines["NZ"] = to_string(this->grid.n[2]);
    defines["STRIDE"] = "((int64) " + to_string(this->stride) + ")";
    // No optimisation flags: OpenMM's defaults include -cl-fast-relaxed-math, which may reorder the
    // sums and assume there is no NaN (the stability check must see one).
    cl::Program program = cl.createProgram(lbKernelSources::dialect + lbKernelSources::lbfluid, defines, "");
    sweepKernel = cl::Kernel(program, "sweep");
    wallReadKernel = cl::Kernel(program, "wallRead");
    wallWriteKernel = cl::Kernel(program, "wallWrite");
    gatherKernel = cl::Kernel(program, "gather");
    scatterKernel = cl::Kernel(program, "scatter");
    setOwnersKernel = cl::Kernel(program, "setOwners");
    sweepKernel.setArg<cl::Buffer>(0, populations.getDeviceBuffer());
    sweepKernel.setArg<cl::Buffer>(1, collision.getDeviceBuffer());
    sweepKernel.setArg<cl_int>(2, 0);
    sweepKernel.setArg<cl::Buffer>(3, trouble.getDeviceBuffer());
    compiledQuadratic = this->params.quadratic;
    compiledForce = this->params.hasForce();
}

template <class Real>
void OpenCLLBFluid<Real>::uploadParameters() {
    // D3Q15::Collision in the arithmetic's type, in the order of the kernel's struct
    auto pack = [&](auto k, auto& values) {
        values.push_back(k.minusOmega);
        for (auto* field : {k.weight, k.three, k.prefactor, k.prefactor3, k.halfA, k.a})
            for (int c = 0; c < 3; c++)
                values.push_back(field[c]);
    };
    if (doubleArithmetic) {
        vector<double> values;
        pack(lattice::Collision<double>(this->params.tau, this->params.acceleration), values);
        collision.upload(values);
    }
    else {
        vector<float> values;
        pack(lattice::Collision<float>(this->params.tau, this->params.acceleration), values);
        collision.upload(values);
    }
    // the wall links (their shifts hold the wall velocities)
    const vector<BoundaryLinks::WallLink>& wall = this->links.wall;
    numWallLinks = wall.size();
    if (numWallLinks == 0)
        return;
    vector<int> nodes(numWallLinks);
    for (int l = 0; l < numWallLinks; l++)
        nodes[l] = (int) wall[l].node;
    if (!wallNodes.isInitialized())
        wallNodes.initialize<int>(cl, numWallLinks, "lbWallNodes");
    wallNodes.upload(nodes);
    vector<long long> slots[2];
    for (int p = 0; p < 2; p++) {
        slots[p].resize(numWallLinks);
        for (int l = 0; l < numWallLinks; l++)
            slots[p][l] = wall[l].slot[p];
        if (!wallSlots[p].isInitialized())
            wallSlots[p].initialize<long long>(cl, numWallLinks, "lbWallSlots");
        wallSlots[p].upload(slots[p]);
    }
    const int calcSize = (doubleArithmetic ? sizeof(double) : sizeof(float));
    if (!wallShifts.isInitialized()) {
        wallShifts.initialize(cl, numWallLinks, calcSize, "lbWallShifts");
        wallBuffer.initialize(cl, numWallLinks, calcSize, "lbWallBuffer");
    }
    vector<double> shifts(numWallLinks);
    for (int l = 0; l < numWallLinks; l++)
        shifts[l] = wall[l].shift;
    wallShifts.upload(shifts, true); // converted to the arithmetic's type
}

template <class Real>
string OpenCLLBFluid<Real>::describe() const {
    stringstream s;
    s << LBFluid::describe() << "; OpenCL on " << cl.getDevice().getInfo<CL_DEVICE_NAME>() << ", "
      << (doubleArithmetic ? "double" : "single") << "-precision arithmetic";
    return s.str();
}

template <class Real>
void OpenCLLBFluid<Real>::toHost() const {
    if (hostCurrent)
        return;
    populations.download(this->g);
    hostCurrent = true;
}

template <class Real>
void OpenCLLBFluid<Real>::toDevice() {
    if (deviceCurrent)
        return;
    populations.upload(this->g);
    deviceCurrent = true;
}

template <class Real>
void OpenCLLBFluid<Real>::sweep() {
    toDevice();
    uploadOwners();
    sweepKernel.setArg<cl_int>(2, this->parity());
    sweepKernel.setArg<cl::Buffer>(4, owners.getDeviceBuffer());
    sweepKernel.setArg<cl_int>(5, this->solid.isKept() ? 1 : 0);
    launchKernel(cl, sweepKernel, this->grid.numNodes());
    hostCurrent = false;
    // one number back per step: the first unstable node, if any (the flag is reset only after one)
    int first;
    trouble.download(&first);
    if (first != INT_MAX) {
        const int none = INT_MAX;
        trouble.upload(&none);
        reportUnstable(first);
    }
}

template <class Real>
void OpenCLLBFluid<Real>::reportUnstable(long long node) {
    // The sweep overwrote the node's populations with post-collision ones, which keep its density
    // and momentum (but for the body force's impulse rho a): the message's rho and speed from them.
    toHost();
    const PopulationLayout layout = this->layout(this->parity());
    double f[lattice::Q], drho, j[3];
    for (int q = 0; q < lattice::Q; q++)
        f[q] = this->g[layout.post(q, node)];
    lattice::moments(f, drho, j);
    const double rho = 1.0 + drho;
    double mm = 0;
    for (int d = 0; d < 3; d++) {
        const double m = j[d] - 0.5*rho*this->params.acceleration[d];
        mm += m*m;
    }
    this->stopUnstable(node, rho, sqrt(mm)/fabs(rho));
}

template <class Real>
void OpenCLLBFluid<Real>::couple(vector<LBFluid::Coupling>& couplings) {
    // the links' places, both sides, once for the step (the links change only when the spheres move)
    for (int side = 0; side < 2; side++)
        sphereLinkSlots(side, linkSlots[side]);
    if (!hostCurrent)
        gatherToHost(linkSlots[this->parity()]); // the post-collision populations the coupling reads
    LBFluidT<Real>::couple(couplings);
}

template <class Real>
void OpenCLLBFluid<Real>::bounceBack(const vector<LBFluid::Sphere>& movingSpheres) {
    toDevice();
    if (numWallLinks > 0) {
        const int P = this->parity();
        wallReadKernel.setArg<cl::Buffer>(0, populations.getDeviceBuffer());
        wallReadKernel.setArg<cl::Buffer>(1, wallSlots[P].getDeviceBuffer());
        wallReadKernel.setArg<cl::Buffer>(2, wallShifts.getDeviceBuffer());
        wallReadKernel.setArg<cl::Buffer>(3, wallBuffer.getDeviceBuffer());
        wallReadKernel.setArg<cl_int>(4, numWallLinks);
        launchKernel(cl, wallReadKernel, numWallLinks);
        wallWriteKernel.setArg<cl::Buffer>(0, populations.getDeviceBuffer());
        wallWriteKernel.setArg<cl::Buffer>(1, wallSlots[1-P].getDeviceBuffer());
        wallWriteKernel.setArg<cl::Buffer>(2, wallBuffer.getDeviceBuffer());
        wallWriteKernel.setArg<cl_int>(3, numWallLinks);
        wallWriteKernel.setArg<cl::Buffer>(4, wallNodes.getDeviceBuffer());
        wallWriteKernel.setArg<cl::Buffer>(5, owners.getDeviceBuffer());
        wallWriteKernel.setArg<cl_int>(6, this->solid.isKept() ? 1 : 0);
        launchKernel(cl, wallWriteKernel, numWallLinks);
        hostCurrent = false;
    }
    // the spheres' links on the host (from the populations couple() kept in the links), written back here
    this->bounceSpheres(movingSpheres);
    scatterFromHost(linkSlots[1 - this->parity()]); // (couple() listed them)
    this->stepCount++;
    this->bouncedInPlace = true;
}

template <class Real>
void OpenCLLBFluid<Real>::sphereLinkSlots(int side, vector<long long>& slots) const {
    slots.clear();
    slots.reserve(this->links.numSphereLinks);
    for (const auto& sphere : this->links.sphere)
        for (const BoundaryLinks::SphereLink& link : sphere)
            slots.push_back(link.slot[side]);
}

template <class Real>
void OpenCLLBFluid<Real>::nodeSlots(const vector<long long>& nodes, bool neighbours, vector<long long>& slots) const {
    const PopulationLayout layout = this->layout(this->parity());
    slots.clear();
    for (long long node : nodes)
        for (int n = 0; n < (neighbours ? lattice::Q : 1); n++) {
            const long long at = (n == 0 ? node : this->grid.neighbour(node, n, +1));
            for (int q = 0; q < lattice::Q; q++)
                slots.push_back(layout.pre(q, at));
        }
}

template <class Real>
void OpenCLLBFluid<Real>::beginNodeAccess(const vector<long long>& nodes) {
    if (!hostCurrent && !nodes.empty()) {
        vector<long long> slots;
        nodeSlots(nodes, true, slots);
        gatherToHost(slots);
    }
    nodeAccess = true;
}

template <class Real>
void OpenCLLBFluid<Real>::endNodeAccess(const vector<long long>& nodes) {
    nodeAccess = false;
    if (deviceCurrent && !nodes.empty()) {
        vector<long long> slots;
        nodeSlots(nodes, false, slots);
        scatterFromHost(slots);
    }
    // the map: these nodes turned (the map commits their new owners next; other changes of owner,
    // from one sphere to another, leave a node solid, which is all the device's passes ask)
    if (ownersStale || nodes.empty())
        return;
    const int count = nodes.size();
    vector<int> at(count), owner(count);
    for (int i = 0; i < count; i++) {
        at[i] = (int) nodes[i];
        owner[i] = this->solid.proposedOwner(nodes[i]);
    }
    reserveArray(cl, turnedNodes, count, sizeof(int), "lbTurnedNodes");
    reserveArray(cl, turnedOwners, count, sizeof(int), "lbTurnedOwners");
    turnedNodes.uploadSubArray(at.data(), 0, count);
    turnedOwners.uploadSubArray(owner.data(), 0, count);
    setOwnersKernel.setArg<cl::Buffer>(0, owners.getDeviceBuffer());
    setOwnersKernel.setArg<cl::Buffer>(1, turnedNodes.getDeviceBuffer());
    setOwnersKernel.setArg<cl::Buffer>(2, turnedOwners.getDeviceBuffer());
    setOwnersKernel.setArg<cl_int>(3, count);
    launchKernel(cl, setOwnersKernel, count);
}

template <class Real>
void OpenCLLBFluid<Real>::gatherToHost(const vector<long long>& slots) {
    const int count = slots.size();
    if (count == 0)
        return;
    reserveArray(cl, exchangeSlots, count, sizeof(long long), "lbExchangeSlots");
    reserveArray(cl, exchangeValues, count, sizeof(Real), "lbExchangeValues");
    exchangeSlots.uploadSubArray(slots.data(), 0, count);
    gatherKernel.setArg<cl::Buffer>(0, populations.getDeviceBuffer());
    gatherKernel.setArg<cl::Buffer>(1, exchangeSlots.getDeviceBuffer());
    gatherKernel.setArg<cl::Buffer>(2, exchangeValues.getDeviceBuffer());
    gatherKernel.setArg<cl_int>(3, count);
    launchKernel(cl, gatherKernel, count);
    vector<Real> values(count);
    cl.getQueue().enqueueReadBuffer(exchangeValues.getDeviceBuffer(), CL_TRUE, 0, count*sizeof(Real), values.data());
    for (int i = 0; i < count; i++)
        this->g[slots[i]] = values[i];
}

template <class Real>
void OpenCLLBFluid<Real>::scatterFromHost(const vector<long long>& slots) {
    const int count = slots.size();
    if (count == 0)
        return;
    reserveArray(cl, exchangeSlots, count, sizeof(long long), "lbExchangeSlots");
    reserveArray(cl, exchangeValues, count, sizeof(Real), "lbExchangeValues");
    vector<Real> values(count);
    for (int i = 0; i < count; i++)
        values[i] = this->g[slots[i]];
    exchangeSlots.uploadSubArray(slots.data(), 0, count);
    exchangeValues.uploadSubArray(values.data(), 0, count);
    scatterKernel.setArg<cl::Buffer>(0, populations.getDeviceBuffer());
    scatterKernel.setArg<cl::Buffer>(1, exchangeSlots.getDeviceBuffer());
    scatterKernel.setArg<cl::Buffer>(2, exchangeValues.getDeviceBuffer());
    scatterKernel.setArg<cl_int>(3, count);
    launchKernel(cl, scatterKernel, count);
}

template <class Real>
void OpenCLLBFluid<Real>::uploadOwners() {
    if (!this->solid.isKept() || !ownersStale)
        return;
    const long long N = this->grid.numNodes();
    if ((long long) owners.getSize() != N)
        owners.resize(N);
    owners.upload(this->solid.owners());
    ownersStale = false;
}

template <class Real>
void OpenCLLBFluid<Real>::nodeMoments(long long node, double& rho, double u[3]) const {
    if (!nodeAccess)
        toHost();
    LBFluidT<Real>::nodeMoments(node, rho, u);
}

template <class Real>
void OpenCLLBFluid<Real>::setVelocities(const vector<double>& u) {
    toHost();
    LBFluidT<Real>::setVelocities(u);
    deviceCurrent = false;
}

template <class Real>
void OpenCLLBFluid<Real>::totals(double& mass, double momentum[3]) const {
    toHost();
    LBFluidT<Real>::totals(mass, momentum);
}

template <class Real>
void OpenCLLBFluid<Real>::wallForces(double forces[3][2][3]) const {
    toHost();
    LBFluidT<Real>::wallForces(forces);
}

template <class Real>
void OpenCLLBFluid<Real>::sphereLinkMoments(vector<double>& forces, vector<double>& stresslets) const {
    toHost();
    LBFluidT<Real>::sphereLinkMoments(forces, stresslets);
}

template <class Real>
void OpenCLLBFluid<Real>::setNodeEquilibrium(long long node, double rho, const double u[3]) {
    if (nodeAccess) {
        LBFluidT<Real>::setNodeEquilibrium(node, rho, u); // endNodeAccess sends it
        return;
    }
    toHost();
    LBFluidT<Real>::setNodeEquilibrium(node, rho, u);
    deviceCurrent = false;
}

template <class Real>
void OpenCLLBFluid<Real>::writePopulations(ostream& stream) const {
    toHost();
    LBFluidT<Real>::writePopulations(stream);
}

template <class Real>
void OpenCLLBFluid<Real>::readPopulations(istream& stream) {
    toHost(); // a read that fails part-way leaves the rest of the host copy as it was
    LBFluidT<Real>::readPopulations(stream);
    deviceCurrent = false;
    ownersStale = true; // the map is read next
}

template class OpenMMLB::OpenCLLBFluid<double>;
template class OpenMMLB::OpenCLLBFluid<float>;
