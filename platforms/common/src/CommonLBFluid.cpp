#include "CommonLBFluid.h"
#include "LBKernelSources.h"
#include "openmm/OpenMMException.h"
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

/** A device array of the arithmetic's type (double or float), whole, as doubles (it may be longer than its use). */
static void downloadCalc(const ComputeArray& array, vector<double>& values, bool doubleArithmetic) {
    if (doubleArithmetic) {
        values.resize(array.getSize());
        array.download(values.data());
        return;
    }
    vector<float> single(array.getSize());
    array.download(single.data());
    values.assign(single.begin(), single.end());
}

/** Copy values into a device array of the arithmetic's type (double or float), from offset 0. */
static void uploadCalc(ComputeArray& array, const vector<double>& values, bool doubleArithmetic) {
    if (values.empty())
        return;
    if (doubleArithmetic) {
        array.uploadSubArray(values.data(), 0, values.size());
        return;
    }
    vector<float> single(values.begin(), values.end());
    array.uploadSubArray(single.data(), 0, single.size());
}

template <class Real>
CommonLBFluid<Real>::CommonLBFluid(const LBGrid& grid, const LBFluid::Parameters& parameters, const CommonLBBackend& backend, bool doubleArithmetic) :
        LBFluidT<Real>(grid, parameters, NULL), backend(backend), cc(backend.context()), doubleArithmetic(doubleArithmetic) {
    if (grid.numNodes() >= INT_MAX) {
        stringstream msg;
        msg << "LBFluidForce: the " << backend.platformName() << " platform takes grids of fewer than " << INT_MAX << " nodes; this one has " << grid.numNodes();
        throw OpenMMException(msg.str());
    }
    if ((doubleArithmetic || sizeof(Real) == sizeof(double)) && !cc.getSupportsDoublePrecision())
        throw OpenMMException("LBFluidForce: the " + backend.platformName() + " device " + backend.deviceName() +
                              " has no double precision; use the platform's Precision property 'single' and LBFluidForce.setPrecision(Single)");
    // the populations are one buffer: it must fit the device's largest allocation and its memory
    const long long bytes = (long long) lattice::Q*this->stride*sizeof(Real);
    const long long largest = backend.largestBuffer(), total = backend.totalMemory();
    if (bytes > largest || bytes > total) {
        stringstream msg;
        msg << "LBFluidForce: the " << grid.n[0] << " x " << grid.n[1] << " x " << grid.n[2] << " grid's populations take " << bytes/1e9
            << " GB in one buffer, but the " << backend.platformName() << " device " << backend.deviceName() << " allocates at most "
            << largest/1e9 << " GB at once (" << total/1e9 << " GB in all); use fewer nodes"
            << (sizeof(Real) == sizeof(double) ? ", or setPrecision(Single) to halve it" : "");
        throw OpenMMException(msg.str());
    }
    populations.initialize(cc, lattice::Q*this->stride, sizeof(Real), "lbPopulations");
    collision.initialize(cc, 19, doubleArithmetic ? sizeof(double) : sizeof(float), "lbCollision");
    trouble.initialize<int>(cc, 1, "lbTrouble");
    owners.initialize<int>(cc, 1, "lbOwners"); // the whole map once there are spheres
    const int none = INT_MAX;
    trouble.upload(&none);
    compile();
    uploadParameters();
}

template <class Real>
CommonLBFluid<Real>::~CommonLBFluid() {
}

template <class Real>
void CommonLBFluid<Real>::setParameters(const LBFluid::Parameters& parameters) {
    LBFluid::setParameters(parameters);
    if (this->params.quadratic != compiledQuadratic || this->params.hasForce() != compiledForce)
        compile();
    uploadParameters();
}

template <class Real>
void CommonLBFluid<Real>::compile() {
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
    defines["STRIDE"] = "((lb_int64) " + to_string(this->stride) + ")";
    ComputeProgram program = backend.compile(lbKernelSources::lbfluid, defines);
    // each kernel with its arguments' places, all set before each launch (some arrays are made later)
    auto kernel = [&](const char* name, int arguments) {
        ComputeKernel k = program->createKernel(name);
        for (int i = 0; i < arguments; i++)
            k->addArg();
        return k;
    };
    sweepKernel = kernel("sweep", 6);
    wallPairKernel = kernel("wallPairs", 11);
    sphereCoupleKernel = kernel("sphereCouple", 9);
    sphereBounceKernel = kernel("sphereBounce", 10);
    sphereLinksKernel = kernel("sphereLinks", 11);
    coverKernel = kernel("coverUncover", 10);
    setOwnersKernel = kernel("setOwners", 5);
    compiledQuadratic = this->params.quadratic;
    compiledForce = this->params.hasForce();
}

template <class Real>
void CommonLBFluid<Real>::uploadParameters() {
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
    // the wall links in the pairs that swap places (their shifts hold the wall velocities)
    const vector<BoundaryLinks::WallPair>& pairs = this->links.wallPairs;
    const int calcSize = (doubleArithmetic ? sizeof(double) : sizeof(float));
    numWallPairs = pairs.size();
    if (numWallPairs == 0)
        return;
    vector<long long> slots[2] = {vector<long long>(numWallPairs), vector<long long>(numWallPairs)};
    vector<double> shifts[2] = {vector<double>(numWallPairs), vector<double>(numWallPairs)};
    vector<int> nodes[2] = {vector<int>(numWallPairs), vector<int>(numWallPairs)};
    for (int i = 0; i < numWallPairs; i++)
        for (int k = 0; k < 2; k++) {
            slots[k][i] = pairs[i].slot[k];
            shifts[k][i] = pairs[i].shift[k];
            nodes[k][i] = (int) pairs[i].node[k];
        }
    for (int k = 0; k < 2; k++) {
        reserveArray(backend, pairSlots[k], numWallPairs, sizeof(long long), "lbWallPairSlots");
        reserveArray(backend, pairShifts[k], numWallPairs, calcSize, "lbWallPairShifts");
        reserveArray(backend, pairNodes[k], numWallPairs, sizeof(int), "lbWallPairNodes");
        pairSlots[k].uploadSubArray(slots[k].data(), 0, numWallPairs);
        pairNodes[k].uploadSubArray(nodes[k].data(), 0, numWallPairs);
        uploadCalc(pairShifts[k], shifts[k], doubleArithmetic);
    }
}

template <class Real>
string CommonLBFluid<Real>::describe() const {
    stringstream s;
    s << LBFluid::describe() << "; " << backend.platformName() << " on " << backend.deviceName() << ", "
      << (doubleArithmetic ? "double" : "single") << "-precision arithmetic";
    return s.str();
}

template <class Real>
void CommonLBFluid<Real>::toHost() const {
    if (hostCurrent)
        return;
    populations.download(this->g);
    hostCurrent = true;
}

template <class Real>
void CommonLBFluid<Real>::toDevice() {
    if (deviceCurrent)
        return;
    populations.upload(this->g);
    deviceCurrent = true;
}

template <class Real>
void CommonLBFluid<Real>::sweep() {
    toDevice();
    uploadOwners();
    sweepKernel->setArg(0, populations);
    sweepKernel->setArg(1, collision);
    sweepKernel->setArg(2, (int) this->parity());
    sweepKernel->setArg(3, trouble);
    sweepKernel->setArg(4, owners);
    sweepKernel->setArg(5, (int) this->solid.isKept() ? 1 : 0);
    launch(sweepKernel, this->grid.numNodes());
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
void CommonLBFluid<Real>::reportUnstable(long long node) {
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
void CommonLBFluid<Real>::linkSpheres(bool all, const vector<long long>& changed) {
    // The links of every sphere the move can have changed (linksChanged), afresh on the device from its
    // map (sphereLinks: the same links in the same order as BoundaryLinks::buildSphere, with the exact
    // sums of its LinkMoments), the sums read back into links.moments for the drag; the host builds its
    // own links only when a query needs them.
    const int numSpheres = this->spheres.size();
    // the map on the device: whole when stale, then at the nodes whose owner changed
    uploadOwners();
    if (this->solid.isKept() && !changed.empty()) {
        const int count = changed.size();
        vector<int> records(2*count); // (node, owner)
        for (int i = 0; i < count; i++) {
            records[2*i] = (int) changed[i];
            records[2*i+1] = this->solid.ownerOf(changed[i]);
        }
        reserveArray(backend, changedNodes, 2*count, sizeof(int), "lbChangedNodes");
        changedNodes.uploadSubArray(records.data(), 0, 2*count);
        setOwners(changedNodes, 2, 1, count);
    }
    if (numSpheres == 0 || !this->solid.isKept()) {
        // no spheres, or no map (every node fluid): no links, as the host's BoundaryLinks finds
        this->links.sphere.clear();
        hostLinksStale = true;
        this->links.moments.assign(numSpheres, BoundaryLinks::LinkMoments());
        this->links.numSphereLinks = 0;
        linkCapacity.clear();
        return;
    }
    // all afresh after a placement or a checkpoint and whenever the room per sphere changes
    bool everything = all || linkCapacity.size() != (size_t) numSpheres || this->links.moments.size() != (size_t) numSpheres ||
                      this->linksChanged.size() != (size_t) numSpheres;
    // each sphere's box of nodes, walked in node order, and its image (sphereLinks' comment)
    const LBGrid& grid = this->grid;
    vector<int> boxes(20*numSpheres);
    for (int s = 0; s < numSpheres; s++) {
        const LBFluid::Sphere& sphere = this->spheres[s];
        int* b = &boxes[20*s];
        double centre[3];
        int lo[3], hi[3];
        this->solid.reach(sphere, centre, lo, hi);
        const bool empty = (hi[0] < lo[0] || hi[1] < lo[1] || hi[2] < lo[2]);
        for (int d = 0; d < 3; d++) {
            const int n = grid.n[d];
            b[d] = lo[d];
            b[3+d] = (empty ? 0 : hi[d] - lo[d] + 1);
            b[6+d] = (grid.walls[d] ? 0 : (lo[d] < 0 ? -lo[d] : (hi[d] >= n ? n - lo[d] : 0)));
            // BoundaryLinks::makeLink takes b one box down where 2 (b - centre) > n, up where < -n
            // (b = v/2 exact): the largest 2b it leaves, and the smallest
            auto down = [&](int v) { const double r = 0.5*v - centre[d]; return 2*r > n; };
            auto up = [&](int v) { const double r = 0.5*v - centre[d]; return 2*r < -n; };
            int above = (int) floor(n + 2*centre[d]), below = (int) ceil(2*centre[d] - n);
            while (down(above))
                above--;
            while (!down(above+1))
                above++;
            while (up(below))
                below++;
            while (!up(below-1))
                below--;
            b[9+d] = above;
            b[12+d] = below;
            b[16+d] = 0; // (the image's whole boxes are added to the anchor below)
        }
    }
    if (linkCapacity.size() != (size_t) numSpheres) {
        // a small first room, so that a placement always takes the path that makes room (its counts then
        // give each sphere a quarter more than it has)
        linkCapacity.assign(numSpheres, 32);
        linkCount.assign(numSpheres, 0);
    }
    const int calcSize = (doubleArithmetic ? sizeof(double) : sizeof(float));
    const int walls = wallBits();
    const int resultSize = 46;
    vector<long long> results;
    vector<int> which;
    while (true) {
        which.clear();
        for (int s = 0; s < numSpheres; s++)
            if (everything || this->linksChanged[s])
                which.push_back(s);
        if (which.empty())
            break;
        this->links.sphere.clear(); // the host's links, built again when a query needs them
        hostLinksStale = true;
        vector<int> first(numSpheres);
        long long room = 0;
        for (int s = 0; s < numSpheres; s++) {
            first[s] = (int) room;
            boxes[20*s+15] = (int) room;
            boxes[20*s+19] = linkCapacity[s];
            room += linkCapacity[s];
            if (room >= INT_MAX/3) {
                stringstream msg;
                msg << "LBFluidForce: the " << backend.platformName() << " platform takes fewer than " << INT_MAX/3
                    << " sphere links; the spheres need room for " << room;
                throw OpenMMException(msg.str());
            }
        }
        reserveArray(backend, linkStart, numSpheres, sizeof(int), "lbSphereLinkStart");
        reserveArray(backend, linkEnd, numSpheres, sizeof(int), "lbSphereLinkEnd");
        reserveArray(backend, linkBoxes, 21*numSpheres, sizeof(int), "lbSphereBoxes"); // the boxes, then which spheres to build
        reserveArray(backend, linkResults, resultSize*numSpheres, sizeof(long long), "lbSphereLinkSums");
        reserveArray(backend, linkDirections, room, sizeof(int), "lbSphereLinkDirections");
        reserveArray(backend, linkSlots[0], room, sizeof(long long), "lbSphereLinkSlots");
        reserveArray(backend, linkSlots[1], room, sizeof(long long), "lbSphereLinkSlots");
        reserveArray(backend, linkArms, 3*room, calcSize, "lbSphereLinkArms");
        reserveArray(backend, linkPosts, room, calcSize, "lbSphereLinkPosts");
        reserveArray(backend, sphereSums, 12*numSpheres, calcSize, "lbSphereSums");
        reserveArray(backend, sphereMotion, 6*numSpheres, calcSize, "lbSphereMotion");
        if (everything)
            linkStart.uploadSubArray(first.data(), 0, numSpheres);
        vector<int> upload(boxes);
        upload.insert(upload.end(), which.begin(), which.end());
        linkBoxes.uploadSubArray(upload.data(), 0, upload.size());
        sphereLinksKernel->setArg(0, owners);
        sphereLinksKernel->setArg(1, linkBoxes);
        sphereLinksKernel->setArg(2, walls);
        sphereLinksKernel->setArg(3, linkDirections);
        sphereLinksKernel->setArg(4, linkSlots[0]);
        sphereLinksKernel->setArg(5, linkSlots[1]);
        sphereLinksKernel->setArg(6, linkArms);
        sphereLinksKernel->setArg(7, linkEnd);
        sphereLinksKernel->setArg(8, linkResults);
        sphereLinksKernel->setArg(9, numSpheres);
        sphereLinksKernel->setArg(10, (int) which.size());
        if (sphereLinksKernel->getMaxBlockSize() < 64) {
            stringstream msg;
            msg << "LBFluidForce: the " << backend.platformName() << " device " << backend.deviceName() << " runs work groups of at most "
                << sphereLinksKernel->getMaxBlockSize() << " items for the sphere links' kernel, which needs 64";
            throw OpenMMException(msg.str());
        }
        launch(sphereLinksKernel, 64*which.size()); // a work group of 64 (LINK_GROUP) per sphere
        results.resize(linkResults.getSize());
        linkResults.download(results.data());
        bool fits = true;
        for (int s : which) {
            const long long count = results[resultSize*s];
            if (count > linkCapacity[s]) {
                fits = false;
                linkCapacity[s] = (int) (count + count/4 + 32);
            }
        }
        if (fits)
            break;
        everything = true; // the new room moves the others' links
    }
    if (everything)
        this->links.moments.assign(numSpheres, BoundaryLinks::LinkMoments());
    // the exact sums (integers: c c, 2 c a, 4 a a per speed; 2A) into the core's moments
    for (int s : which) {
        const long long* r = &results[resultSize*s];
        BoundaryLinks::LinkMoments& m = this->links.moments[s];
        m = BoundaryLinks::LinkMoments();
        linkCount[s] = r[0];
        if (r[0] == 0)
            continue;
        // the first link's b in the image nearest the centre: on the grid plus whole boxes
        const BoundaryLinks::Image image = BoundaryLinks::imageOf(grid, this->solid, this->spheres[s]);
        for (int d = 0; d < 3; d++)
            m.anchor[d] = 0.5*r[1+d] + image.shift[d];
        for (int speed = 0; speed < 2; speed++) {
            const long long* sums = r + 4 + 21*speed;
            int k = 0;
            for (int i = 0; i < 3; i++)
                for (int j = i; j < 3; j++) {
                    m.cc[speed].m[i][j] = m.cc[speed].m[j][i] = (double) sums[k];
                    m.aa[speed].m[i][j] = m.aa[speed].m[j][i] = 0.25*sums[15+k];
                    k++;
                }
            for (int i = 0; i < 3; i++)
                for (int j = 0; j < 3; j++)
                    m.ca[speed].m[i][j] = 0.5*sums[6+3*i+j];
        }
        BoundaryLinks::weigh(m);
    }
    this->links.numSphereLinks = 0;
    for (long long count : linkCount)
        this->links.numSphereLinks += count;
}

template <class Real>
void CommonLBFluid<Real>::hostLinks() const {
    if (!hostLinksStale)
        return;
    BoundaryLinks& links = const_cast<BoundaryLinks&>(this->links);
    const vector<BoundaryLinks::LinkMoments> moments = links.moments; // the device's (buildSpheres gives the same)
    links.buildSpheres(this->grid, this->solid, this->spheres, this->stride);
    links.moments = moments;
    hostLinksStale = false;
}

template <class Real>
void CommonLBFluid<Real>::couple(vector<LBFluid::Coupling>& couplings) {
    // The links' sums of eq. 14 on the device (one work item per sphere, in the links' order), the rest
    // as the core's couple() does it (LBFluid::finishCoupling).
    const int numSpheres = this->spheres.size();
    this->startCoupling(couplings);
    if (numSpheres > 0) {
        toDevice();
        if (this->links.moments.size() != (size_t) numSpheres)
            throw OpenMMException("LBFluidForce: internal error: the spheres have no links on the device");
        sphereCoupleKernel->setArg(0, populations);
        sphereCoupleKernel->setArg(1, linkStart);
        sphereCoupleKernel->setArg(2, linkEnd);
        sphereCoupleKernel->setArg(3, linkDirections);
        sphereCoupleKernel->setArg(4, linkSlots[this->parity()]);
        sphereCoupleKernel->setArg(5, linkArms);
        sphereCoupleKernel->setArg(6, linkPosts);
        sphereCoupleKernel->setArg(7, sphereSums);
        sphereCoupleKernel->setArg(8, numSpheres);
        launch(sphereCoupleKernel, numSpheres);
        vector<double> sums;
        downloadCalc(sphereSums, sums, doubleArithmetic);
        for (int s = 0; s < numSpheres; s++)
            this->finishCoupling(s, &sums[12*s], &sums[12*s+3], couplings[s]);
    }
    this->consumePending();
}

template <class Real>
void CommonLBFluid<Real>::bounceBack(const vector<LBFluid::Sphere>& movingSpheres) {
    toDevice();
    if (numWallPairs > 0) {
        // each pair's two places swapped with their shifts, in one pass (BoundaryLinks::WallPair)
        wallPairKernel->setArg(0, populations);
        for (int k = 0; k < 2; k++) {
            wallPairKernel->setArg(1+k, pairSlots[k]);
            wallPairKernel->setArg(3+k, pairShifts[k]);
            wallPairKernel->setArg(5+k, pairNodes[k]);
        }
        wallPairKernel->setArg(7, numWallPairs);
        wallPairKernel->setArg(8, (int) this->parity());
        wallPairKernel->setArg(9, owners);
        wallPairKernel->setArg(10, this->solid.isKept() ? 1 : 0);
        launch(wallPairKernel, numWallPairs);
        hostCurrent = false;
    }
    // the spheres' links on the device, from the populations sphereCouple kept (the links are couple()'s)
    const int numSpheres = this->spheres.size();
    this->setBounceVelocities(movingSpheres);
    if (numSpheres > 0) {
        if (this->links.moments.size() != (size_t) numSpheres)
            throw OpenMMException("LBFluidForce: internal error: the spheres have no links on the device");
        vector<double> motion(6*numSpheres);
        for (int s = 0; s < numSpheres; s++) {
            this->anchorVelocity(s, &motion[6*s]);
            for (int d = 0; d < 3; d++)
                motion[6*s+3+d] = this->spheres[s].angularVelocity[d];
        }
        uploadCalc(sphereMotion, motion, doubleArithmetic);
        sphereBounceKernel->setArg(0, populations);
        sphereBounceKernel->setArg(1, linkStart);
        sphereBounceKernel->setArg(2, linkEnd);
        sphereBounceKernel->setArg(3, linkDirections);
        sphereBounceKernel->setArg(4, linkSlots[1 - this->parity()]);
        sphereBounceKernel->setArg(5, linkArms);
        sphereBounceKernel->setArg(6, linkPosts);
        sphereBounceKernel->setArg(7, sphereMotion);
        sphereBounceKernel->setArg(8, sphereSums);
        sphereBounceKernel->setArg(9, numSpheres);
        launch(sphereBounceKernel, numSpheres);
        hostCurrent = false;
        // the rounding sums only where the kernel makes them (single-precision storage, double arithmetic)
        vector<double> sums;
        if (sizeof(Real) < sizeof(double) && doubleArithmetic)
            downloadCalc(sphereSums, sums, doubleArithmetic);
        else
            sums.assign(12*numSpheres, 0.0);
        for (int s = 0; s < numSpheres; s++)
            this->finishBounce(s, &sums[12*s+6], &sums[12*s+9]);
    }
    this->stepCount++;
    this->bouncedInPlace = true;
}

template <class Real>
void CommonLBFluid<Real>::coverAndUncover(const vector<long long>& nodes, const vector<LBFluid::Sphere>& newSpheres, bool impulses,
                                          vector<LBFluid::Wrench>& impulse) {
    // Eq. 15 on the device, one work item per node (coverUncover); the impulses come back per node
    // and the core adds them up in node order. The map after the move goes to the device with the
    // links (linkSpheres), which the core's move does next.
    impulse.assign(nodes.size(), LBFluid::Wrench());
    if (nodes.empty())
        return;
    toDevice();
    uploadOwners(); // the map before the move, where the device has none yet
    const int count = nodes.size();
    // per node: its index, its owner before and its mark (solid after the move: the new owner; else -2)
    vector<int> records(3*count);
    for (int i = 0; i < count; i++) {
        const int after = this->solid.proposedOwner(nodes[i]);
        records[3*i] = (int) nodes[i];
        records[3*i+1] = this->solid.ownerOf(nodes[i]);
        records[3*i+2] = (after >= 0 ? after : -2);
    }
    const int calcSize = (doubleArithmetic ? sizeof(double) : sizeof(float));
    reserveArray(backend, turnedNodes, 3*count, sizeof(int), "lbTurnedNodes");
    reserveArray(backend, turnedImpulses, 6*count, calcSize, "lbTurnedImpulses");
    reserveArray(backend, movedSpheres, 9*newSpheres.size(), calcSize, "lbMovedSpheres");
    turnedNodes.uploadSubArray(records.data(), 0, 3*count);
    vector<double> spheres(9*newSpheres.size());
    for (size_t s = 0; s < newSpheres.size(); s++)
        for (int d = 0; d < 3; d++) {
            spheres[9*s+d] = newSpheres[s].centre[d];
            spheres[9*s+3+d] = newSpheres[s].velocity[d];
            spheres[9*s+6+d] = newSpheres[s].angularVelocity[d];
        }
    uploadCalc(movedSpheres, spheres, doubleArithmetic);
    // the turned nodes marked in the map, so that the neighbours fluid before and after read -1
    setOwners(turnedNodes, 3, 2, count);
    const int walls = wallBits();
    coverKernel->setArg(0, populations);
    coverKernel->setArg(1, collision);
    coverKernel->setArg(2, (int) this->parity());
    coverKernel->setArg(3, this->owners);
    coverKernel->setArg(4, turnedNodes);
    coverKernel->setArg(5, movedSpheres);
    coverKernel->setArg(6, walls);
    coverKernel->setArg(7, impulses ? 1 : 0);
    coverKernel->setArg(8, turnedImpulses);
    coverKernel->setArg(9, count);
    launch(coverKernel, count);
    hostCurrent = false;
    if (!impulses)
        return;
    vector<double> values;
    downloadCalc(turnedImpulses, values, doubleArithmetic);
    for (int i = 0; i < count; i++)
        for (int a = 0; a < 6; a++)
            impulse[i].w[a] = values[6*i+a];
}

template <class Real>
void CommonLBFluid<Real>::setOwners(ComputeArray& records, int stride, int field, int count) {
    setOwnersKernel->setArg(0, owners);
    setOwnersKernel->setArg(1, records);
    setOwnersKernel->setArg(2, stride);
    setOwnersKernel->setArg(3, field);
    setOwnersKernel->setArg(4, count);
    launch(setOwnersKernel, count);
}

template <class Real>
int CommonLBFluid<Real>::wallBits() const {
    int walls = 0;
    for (int d = 0; d < 3; d++)
        walls |= (this->grid.walls[d] ? 1 << d : 0);
    return walls;
}

template <class Real>
void CommonLBFluid<Real>::uploadOwners() {
    if (!this->solid.isKept() || !ownersStale)
        return;
    const long long N = this->grid.numNodes();
    if ((long long) owners.getSize() != N)
        owners.resize(N);
    owners.upload(this->solid.owners());
    ownersStale = false;
}

template <class Real>
void CommonLBFluid<Real>::nodeMoments(long long node, double& rho, double u[3]) const {
    toHost();
    LBFluidT<Real>::nodeMoments(node, rho, u);
}

template <class Real>
void CommonLBFluid<Real>::setVelocities(const vector<double>& u) {
    toHost();
    LBFluidT<Real>::setVelocities(u);
    deviceCurrent = false;
}

template <class Real>
void CommonLBFluid<Real>::totals(double& mass, double momentum[3]) const {
    toHost();
    LBFluidT<Real>::totals(mass, momentum);
}

template <class Real>
void CommonLBFluid<Real>::wallForces(double forces[3][2][3]) const {
    toHost();
    LBFluidT<Real>::wallForces(forces);
}

template <class Real>
void CommonLBFluid<Real>::sphereLinkMoments(vector<double>& forces, vector<double>& stresslets) const {
    toHost();
    hostLinks();
    LBFluidT<Real>::sphereLinkMoments(forces, stresslets);
}

template <class Real>
void CommonLBFluid<Real>::setNodeEquilibrium(long long node, double rho, const double u[3]) {
    toHost();
    LBFluidT<Real>::setNodeEquilibrium(node, rho, u);
    deviceCurrent = false;
}

template <class Real>
void CommonLBFluid<Real>::writePopulations(ostream& stream) const {
    toHost();
    LBFluidT<Real>::writePopulations(stream);
}

template <class Real>
void CommonLBFluid<Real>::readPopulations(istream& stream) {
    toHost(); // a read that fails part-way leaves the rest of the host copy as it was
    LBFluidT<Real>::readPopulations(stream);
    deviceCurrent = false;
    ownersStale = true; // the map is read next
}

template class OpenMMLB::CommonLBFluid<double>;
template class OpenMMLB::CommonLBFluid<float>;
