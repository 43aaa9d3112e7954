/* The populations of one precision and the plain sweep, couple and bounce-back: the readable specification. */

#include "openmmlb/LBFluid.h"
#include "openmmlb/MemoryStream.h"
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
#include <sys/mman.h>

using namespace OpenMMLB;
using namespace std;
namespace lattice = OpenMMLB::D3Q15;

// ---- the populations ---------------------------------------------------------------------------

template <class Real>
LBFluidT<Real>::LBFluidT(const LBGrid& grid, const Parameters& parameters, WorkerPool* threads) :
        LBFluid(grid, parameters, threads, sizeof(Real)) {
    const long long N = grid.numNodes();
    // On 2 MB boundaries, and in huge pages where the kernel gives them on request: the links'
    // scattered reads and writes would otherwise each miss the TLB.
    const size_t huge = 2 << 20;
    size_t bytes = sizeof(Real)*lattice::Q*stride;
    bytes = (bytes + huge - 1)/huge*huge;
    g = static_cast<Real*>(aligned_alloc(huge, bytes));
    if (g == NULL) {
        stringstream msg;
        msg << "LBFluidForce: could not allocate " << bytes/1e9 << " GB for the populations of the " << grid.n[0] << " x "
            << grid.n[1] << " x " << grid.n[2] << " grid";
        throw OpenMM::OpenMMException(msg.str());
    }
#ifdef MADV_HUGEPAGE
    madvise(g, bytes, MADV_HUGEPAGE); // advice only: without huge pages it runs as before
#endif
    // The fluid at rest; each thread first touches the nodes its sweeps will work on.
    double u[3] = {-0.5*params.acceleration[0], -0.5*params.acceleration[1], -0.5*params.acceleration[2]};
    Real rest[lattice::Q];
    for (int q = 0; q < lattice::Q; q++)
        rest[q] = (Real) lattice::equilibrium(q, 1.0, u, params.quadratic);
    forRanges(N, [&](long long begin, long long end) {
        for (int q = 0; q < lattice::Q; q++)
            for (long long x = begin; x < end; x++)
                g[q*stride + x] = rest[q];
    }, 4096, true);
}

template <class Real>
LBFluidT<Real>::~LBFluidT() {
    free(g);
}

namespace {
/**
 * One node's collision (D3Q15::collide) for the flags of a scene, built twice and chosen when the library
 * loads: with the host's FMA instruction, and for any x86-64, where each fused multiply-add is glibc's
 * fma(). Both are correctly rounded, so both give the same bits; the first is the faster.
 */
__attribute__((target_clones("fma", "default")))
void collideNode(double f[lattice::Q], const lattice::Collision<double>& k, bool quadratic, bool force, double& rho, double& mm) {
    lattice::collide(f, k, quadratic, force, rho, mm); // eqs. 7-8 with Guo's forcing
}
}

template <class Real>
void LBFluidT<Real>::sweep() {
    // The readable sweep: one node at a time, every population where PopulationLayout says it is.
    const PopulationLayout layout = this->layout(parity());
    const lattice::Collision<double> k(params.tau, params.acceleration);
    const bool quadratic = params.quadratic, force = params.hasForce();
    for (int i = 0; i < grid.n[0]; i++)
        for (int j = 0; j < grid.n[1]; j++) {
            const PopulationLayout::Row row = layout.row(i, j); // layout.pre() and post() for this row
            for (int z = 0; z < grid.n[2]; z++) {
                const long long x = grid.index(i, j, z);
                if (getOwner(x) >= 0)
                    continue; // no fluid inside spheres
                double f[lattice::Q], rho, mm;
                for (int q = 0; q < lattice::Q; q++)
                    f[q] = g[row.pre(q, z)];
                collideNode(f, k, quadratic, force, rho, mm); // eqs. 7-8 with Guo's forcing
                if (!lattice::stable<double>(rho, mm))
                    stopUnstable(x, rho, sqrt(mm)/fabs(rho));
                for (int q = 0; q < lattice::Q; q++)
                    g[row.post(q, z)] = (Real) f[q];
            }
        }
}

template <class Real>
void LBFluidT<Real>::couple(vector<Coupling>& couplings) {
    // Eq. 14 per link at rest (the part linear in the sphere's twist is its drag): e = 2 g*, summed
    // as F = sum e c and T_A = sum e arm about the anchor (LBFluid::finishCoupling).
    const int P = parity();
    startCoupling(couplings);
    const long long grain = (links.numSphereLinks >= 2048 ? 1 : spheres.size()+1); // threads only for many links
    forRanges(spheres.size(), [&](long long begin, long long end) {
        for (long long s = begin; s < end; s++) {
            Coupling& coupling = couplings[s];
            double F[3] = {0, 0, 0}, T[3] = {0, 0, 0};
            const vector<BoundaryLinks::HotLink>& list = links.hot[s];
            double* post = links.posts[s].data();
            const size_t count = list.size();
            for (size_t l = 0; l < count; l++) {
                const BoundaryLinks::HotLink& link = list[l];
                if (l + 16 < count)
                    __builtin_prefetch(&g[list[l+16].slot[P]]); // the scattered reads overlap (no effect on the numbers)
                post[l] = g[link.slot[P]]; // for bounceBack(), which comes before any change to it
                const double exchanged = lattice::exchangedMomentum(link.q, post[l], 0.0);
                for (int d = 0; d < 3; d++) {
                    F[d] += exchanged*lattice::c[link.q][d];
                    T[d] += exchanged*(double) link.arm[d];
                }
            }
            finishCoupling(s, F, T, coupling);
        }
    }, grain);
    consumePending();
}

template <class Real>
void LBFluidT<Real>::bounceBack(const vector<Sphere>& movingSpheres) {
    bounceWalls();
    bounceSpheres(movingSpheres);
    stepCount++;
    bouncedInPlace = true;
}

template <class Real>
void LBFluidT<Real>::bounceWalls() {
    const int P = parity();
    // Walls: a link and its partner through the periodic storage swap places, so read all, then write.
    forRanges(links.wall.size(), [&](long long begin, long long end) {
        for (long long l = begin; l < end; l++)
            links.wallBuffer[l] = g[links.wall[l].slot[P]] - links.wall[l].shift;
    });
    forRanges(links.wall.size(), [&](long long begin, long long end) {
        for (long long l = begin; l < end; l++)
            if (getOwner(links.wall[l].node) < 0)
                g[links.wall[l].slot[1-P]] = (Real) links.wallBuffer[l];
    });
}

template <class Real>
void LBFluidT<Real>::bounceSpheres(const vector<Sphere>& movingSpheres) {
    const int P = parity();
    // Spheres: bounce back from the moving surface (eq. 13) at U_b = V + Omega x (b - A) about the
    // anchor A of the links' arms, V = U + Omega x (A - R), so c.U_b = c.V + Omega.arm; the momentum
    // the sphere receives (eq. 14) and its torque (eqs. 16-17) are the wrench at rest less its drag
    // times its twist (LBFluid::finishBounce).
    setBounceVelocities(movingSpheres);
    const long long grain = (links.numSphereLinks >= 2048 ? 1 : spheres.size()+1); // threads only for many links
    forRanges(spheres.size(), [&](long long begin, long long end) {
        for (long long s = begin; s < end; s++) {
            const Sphere& sphere = spheres[s];
            double V[3];
            anchorVelocity(s, V);
            double roundF[3] = {0, 0, 0}, roundT[3] = {0, 0, 0};
            const vector<BoundaryLinks::HotLink>& list = links.hot[s];
            const double* post = links.posts[s].data();
            for (size_t l = 0; l < list.size(); l++) {
                const BoundaryLinks::HotLink& link = list[l];
                const double arm[3] = {link.arm[0], link.arm[1], link.arm[2]};
                const double cu = lattice::cdot(link.q, V) + (sphere.angularVelocity[0]*arm[0] + sphere.angularVelocity[1]*arm[1] +
                                                              sphere.angularVelocity[2]*arm[2]);
                const double bounced = lattice::movingWallBounceBack(link.q, post[l], cu);
                const Real stored = (Real) bounced;
                g[link.slot[1-P]] = stored;
                // Single precision: the fluid got the rounded value, the sphere the exact one; the
                // difference goes to the sphere with the next step's impulses, so the sum is kept.
                if (sizeof(Real) < sizeof(double)) {
                    const double rounding = (double) stored - bounced;
                    if (rounding != 0.0)
                        for (int d = 0; d < 3; d++) {
                            roundF[d] += rounding*lattice::c[link.q][d];
                            roundT[d] += rounding*arm[d];
                        }
                }
            }
            finishBounce(s, roundF, roundT);
        }
    }, grain);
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
    bouncedInPlace = false;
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
void LBFluidT<Real>::wallForces(double forces[3][2][3]) const {
    // Each wall link's momentum exchange in the last step (eq. 14), from the population it bounced
    // back (eq. 13), which stays in place until the next sweep. A link through an edge or a corner
    // gives each wall it crosses an equal share.
    for (int a = 0; a < 3; a++)
        for (int side = 0; side < 2; side++)
            for (int d = 0; d < 3; d++)
                forces[a][side][d] = 0.0;
    if (!bouncedInPlace)
        return;
    const int P = (int) ((stepCount - 1) & 1); // the parity of the last step
    for (const BoundaryLinks::WallLink& link : links.wall) {
        if (getOwner(link.node) >= 0)
            continue; // a node inside a sphere has no fluid
        const double exchanged = lattice::exchangedMomentumFromBounced(g[link.slot[1-P]], link.shift);
        const int shares = __builtin_popcount(link.walls);
        for (int bit = 0; bit < 6; bit++)
            if ((link.walls >> bit) & 1)
                for (int d = 0; d < 3; d++)
                    forces[bit/2][bit%2][d] += exchanged*lattice::c[link.q][d]/shares;
    }
}

template <class Real>
void LBFluidT<Real>::sphereLinkMoments(vector<double>& forces, vector<double>& stresslets) const {
    // Each link's momentum exchange in the last step, as wallForces, with the surface velocity
    // U_b = U + Omega x r it bounced from; the stresslet is S = sum sym(r dP) - (1/3) tr(...) I over
    // the links, r the lever arm from the centre.
    forces.assign(3*spheres.size(), 0.0);
    stresslets.assign(9*spheres.size(), 0.0);
    if (!bouncedInPlace)
        return;
    const int P = (int) ((stepCount - 1) & 1);
    for (size_t s = 0; s < spheres.size() && s < links.sphere.size() && s < bounceVelocities.size(); s++) {
        double* F = &forces[3*s];
        double S[3][3] = {};
        for (const BoundaryLinks::SphereLink& link : links.sphere[s]) {
            double r[3], ub[3];
            link.leverArm(bounceVelocities[s], r);
            rigidVelocity(bounceVelocities[s], r, ub);
            const double shift = lattice::movingWallShift(link.q, lattice::cdot(link.q, ub));
            const double exchanged = lattice::exchangedMomentumFromBounced(g[link.slot[1-P]], shift);
            double dP[3];
            for (int d = 0; d < 3; d++) {
                dP[d] = exchanged*lattice::c[link.q][d];
                F[d] += dP[d];
            }
            for (int i = 0; i < 3; i++)
                for (int j = 0; j < 3; j++)
                    S[i][j] += 0.5*(r[i]*dP[j] + r[j]*dP[i]);
        }
        const double trace = (S[0][0] + S[1][1] + S[2][2])/3.0;
        for (int i = 0; i < 3; i++)
            for (int j = 0; j < 3; j++)
                stresslets[9*s + 3*i + j] = S[i][j] - (i == j ? trace : 0.0);
    }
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
    const char* data = (const char*) g;
    const size_t bytes = sizeof(Real)*lattice::Q*stride;
    MemoryBuffer* memory = dynamic_cast<MemoryBuffer*>(stream.rdbuf());
    if (memory == NULL) {
        stream.write(data, bytes);
        return;
    }
    // the integrator's recovery copy in memory: on the threads, a block each
    const vector<pair<char*, size_t>> pieces = memory->reserve(bytes);
    vector<size_t> offsets(pieces.size() + 1, 0);
    for (size_t p = 0; p < pieces.size(); p++)
        offsets[p+1] = offsets[p] + pieces[p].second;
    forRanges(pieces.size(), [&](long long begin, long long end) {
        for (long long p = begin; p < end; p++)
            memcpy(pieces[p].first, data + offsets[p], pieces[p].second);
    }, 1);
}

template <class Real>
void LBFluidT<Real>::readPopulations(istream& stream) {
    readExactly(stream, g, sizeof(Real)*lattice::Q*stride, "LBFluidForce", "the populations");
}

template class OpenMMLB::LBFluidT<double>;
template class OpenMMLB::LBFluidT<float>;

