#include "ReferenceLBFluid.h"
#include "internal/D3Q15.h"
#include "openmm/OpenMMException.h"
#include <cmath>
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
static void rigidVelocity(const ReferenceLBFluid::Sphere& s, const double r[3], double u[3]) {
    cross(s.angularVelocity, r, u);
    for (int d = 0; d < 3; d++)
        u[d] += s.velocity[d];
}

ReferenceLBFluid::ReferenceLBFluid(int nx, int ny, int nz, const Parameters& parameters) : stepCount(0), params(parameters) {
    n[0] = nx;
    n[1] = ny;
    n[2] = nz;
    numNodes = (long long) nx*ny*nz;
    f.resize(lattice::Q*numNodes);
    fNext.resize(lattice::Q*numNodes);
    setEquilibrium(1.0, vector<double>(3*numNodes, 0.0));
}

void ReferenceLBFluid::setParameters(const Parameters& parameters) {
    params = parameters;
}

void ReferenceLBFluid::nodeCoordinates(long long node, int x[3]) const {
    x[2] = node % n[2];
    x[1] = (node/n[2]) % n[1];
    x[0] = node/((long long) n[1]*n[2]);
}

bool ReferenceLBFluid::neighbour(const int x[3], int q, int sign, long long& node) const {
    int y[3];
    for (int d = 0; d < 3; d++) {
        y[d] = x[d] + sign*lattice::c[q][d];
        if (y[d] < 0 || y[d] >= n[d]) {
            if (params.walls[d])
                return false;
            y[d] = (y[d] + n[d]) % n[d];
        }
    }
    node = nodeIndex(y[0], y[1], y[2]);
    return true;
}

double ReferenceLBFluid::nodeDensity(long long node) const {
    double rho = 0;
    for (int q = 0; q < lattice::Q; q++)
        rho += pop(f, q, node);
    return rho;
}

void ReferenceLBFluid::nodeMoments(long long node, double& rho, double u[3]) const {
    rho = 0;
    double momentum[3] = {0, 0, 0};
    for (int q = 0; q < lattice::Q; q++) {
        const double fq = pop(f, q, node);
        rho += fq;
        for (int d = 0; d < 3; d++)
            momentum[d] += fq*lattice::c[q][d];
    }
    // Half-force velocity of the Guo scheme: u = (sum f c + F/2)/rho, F = rho a.
    for (int d = 0; d < 3; d++)
        u[d] = momentum[d]/rho + 0.5*params.acceleration[d];
}

double ReferenceLBFluid::separation(int axis, double x, double R) const {
    double d = x - R;
    if (!params.walls[axis])
        d -= n[axis]*floor(d/n[axis] + 0.5);
    return d;
}

void ReferenceLBFluid::solidVelocity(long long node, double u[3]) const {
    int x[3];
    nodeCoordinates(node, x);
    const Sphere& s = spheres[owner[node]];
    double r[3];
    for (int d = 0; d < 3; d++)
        r[d] = separation(d, x[d], s.centre[d]);
    rigidVelocity(s, r, u);
}

void ReferenceLBFluid::setEquilibrium(double rho, const vector<double>& u) {
    for (long long node = 0; node < numNodes; node++) {
        double ueq[3];
        for (int d = 0; d < 3; d++)
            ueq[d] = u[3*node+d] - 0.5*params.acceleration[d];
        for (int q = 0; q < lattice::Q; q++)
            pop(f, q, node) = lattice::equilibrium(q, rho, ueq, params.quadratic);
    }
}

// ---- the solid map -----------------------------------------------------------------------

void ReferenceLBFluid::buildOwners(const vector<Sphere>& s, vector<int>& map) const {
    // A node is solid when its centre lies strictly inside a sphere; a node inside two spheres
    // belongs to the one it is deeper in (smaller |x - R| - a), the lower index on a tie.
    map.assign(numNodes, -1);
    vector<double> depth(numNodes, 0.0);
    for (int index = 0; index < (int) s.size(); index++) {
        const Sphere& sphere = s[index];
        int lo[3], hi[3];
        for (int d = 0; d < 3; d++) {
            lo[d] = (int) ceil(sphere.centre[d] - sphere.radius);
            hi[d] = (int) floor(sphere.centre[d] + sphere.radius);
        }
        for (int i = lo[0]; i <= hi[0]; i++)
            for (int j = lo[1]; j <= hi[1]; j++)
                for (int k = lo[2]; k <= hi[2]; k++) {
                    int x[3] = {i, j, k};
                    double r2 = 0;
                    bool outside = false;
                    for (int d = 0; d < 3; d++) {
                        const double dx = x[d] - sphere.centre[d];
                        r2 += dx*dx;
                        if (x[d] < 0 || x[d] >= n[d]) {
                            if (params.walls[d])
                                outside = true; // beyond a wall: no node there
                            else
                                x[d] = ((x[d] % n[d]) + n[d]) % n[d];
                        }
                    }
                    if (outside || !(r2 < sphere.radius*sphere.radius))
                        continue;
                    const long long node = nodeIndex(x[0], x[1], x[2]);
                    const double nodeDepth = sqrt(r2) - sphere.radius;
                    if (map[node] == -1 || nodeDepth < depth[node]) {
                        map[node] = index;
                        depth[node] = nodeDepth;
                    }
                }
    }
}

void ReferenceLBFluid::buildLinks() {
    // Every link from a fluid node x into a solid node y = x + c_q belongs to the owner of y.
    links.clear();
    if (owner.empty())
        return;
    for (long long solid = 0; solid < numNodes; solid++) {
        if (owner[solid] < 0)
            continue;
        int y[3];
        nodeCoordinates(solid, y);
        const Sphere& s = spheres[owner[solid]];
        for (int q = 1; q < lattice::Q; q++) {
            long long node;
            if (!neighbour(y, q, -1, node) || owner[node] >= 0)
                continue; // beyond a wall, or solid
            Link link;
            link.node = node;
            link.q = q;
            link.sphere = owner[solid];
            // the boundary point, half-way along the link: y - c_q/2
            for (int d = 0; d < 3; d++)
                link.r[d] = separation(d, y[d] - 0.5*lattice::c[q][d], s.centre[d]);
            links.push_back(link);
        }
    }
}

void ReferenceLBFluid::placeSpheres(const vector<Sphere>& newSpheres) {
    vector<int> oldOwner = owner;
    if (oldOwner.empty())
        oldOwner.assign(numNodes, -1);
    spheres = newSpheres;
    buildOwners(spheres, owner);
    // Nodes that were solid and are fluid now (a sphere was put elsewhere) get equilibrium at rest, rho = 1.
    for (long long node = 0; node < numNodes; node++)
        if (oldOwner[node] >= 0 && owner[node] < 0) {
            double ueq[3] = {-0.5*params.acceleration[0], -0.5*params.acceleration[1], -0.5*params.acceleration[2]};
            for (int q = 0; q < lattice::Q; q++)
                pop(f, q, node) = lattice::equilibrium(q, 1.0, ueq, params.quadratic);
        }
    pending.assign(spheres.size(), Wrench());
    applied.assign(spheres.size(), Wrench());
    buildLinks();
}

// ---- one LB step ------------------------------------------------------------------------

void ReferenceLBFluid::collide() {
    const double tau = params.tau;
    for (long long node = 0; node < numNodes; node++) {
        if (getOwner(node) >= 0)
            continue; // no fluid inside spheres
        double rho, u[3];
        nodeMoments(node, rho, u);
        if (!(rho > 0.0) || !(u[0]*u[0] + u[1]*u[1] + u[2]*u[2] < lattice::cs2))
            stopUnstable(node, rho, u);
        const double F[3] = {rho*params.acceleration[0], rho*params.acceleration[1], rho*params.acceleration[2]};
        for (int q = 0; q < lattice::Q; q++) {
            const double feq = lattice::equilibrium(q, rho, u, params.quadratic);
            const double source = lattice::guoForcing(q, u, F, tau, params.quadratic);
            pop(f, q, node) = lattice::bgkCollision(pop(f, q, node), feq, tau, source);
        }
    }
}

/*
 * The momentum a sphere receives through one link, eq. 14 with the rest populations w_q rho0
 * taken out: dP = 2 c (f* - w rho0 - 3 w rho c.U_b). The term 2 c w rho0 is the reference pressure;
 * summed over the links of any closed solid (a free sphere, a whole fibre) it gives exactly zero
 * force and torque, so nothing changes there, but on the spheres of a fibre, whose contact faces
 * have no links, it would leave a spurious torque of order rho0 c_s^2 times the staircase asymmetry
 * of the contact (about ten times the viscous torque at D = 4), which drives counter-rotation.
 */
static double exchangedPerLink(int q, double fPost, double rho, double cu) {
    return 2.0*(fPost - lattice::w[q] - 3.0*lattice::w[q]*rho*cu);
}

void ReferenceLBFluid::couple(vector<Coupling>& couplings) {
    // Eq. 14 per link, with U_b = U + Omega x r = J (U, Omega), J = (c, r x c):
    //   dP = 2 c (f* - w rho0) - 6 w rho c (J . (U, Omega)),
    // so the wrench is sum 2 (f* - w rho0) J^T - sum 6 w rho J^T J (U, Omega).
    couplings.assign(spheres.size(), Coupling());
    for (int s = 0; s < (int) spheres.size(); s++) {
        for (int a = 0; a < 6; a++) {
            couplings[s].wrench[a] = pending[s].w[a]; // covering/uncovering impulses of the last move (eq. 15)
            for (int b = 0; b < 6; b++)
                couplings[s].drag[a][b] = 0;
        }
    }
    for (const Link& link : links) {
        const double c[3] = {(double) lattice::c[link.q][0], (double) lattice::c[link.q][1], (double) lattice::c[link.q][2]};
        double rxc[3];
        cross(link.r, c, rxc);
        const double J[6] = {c[0], c[1], c[2], rxc[0], rxc[1], rxc[2]};
        const double fPost = pop(f, link.q, link.node);
        const double rho = nodeDensity(link.node);
        const double k = 6.0*lattice::w[link.q]*rho;
        const double exchanged = exchangedPerLink(link.q, fPost, rho, 0.0);
        Coupling& coupling = couplings[link.sphere];
        for (int a = 0; a < 6; a++) {
            coupling.wrench[a] += exchanged*J[a];
            for (int b = 0; b < 6; b++)
                coupling.drag[a][b] += k*J[a]*J[b];
        }
    }
    applied = pending;
    pending.assign(spheres.size(), Wrench());
}

void ReferenceLBFluid::stream(const vector<Sphere>& movingSpheres) {
    for (int s = 0; s < (int) spheres.size(); s++)
        for (int d = 0; d < 3; d++) {
            spheres[s].velocity[d] = movingSpheres[s].velocity[d];
            spheres[s].angularVelocity[d] = movingSpheres[s].angularVelocity[d];
        }
    for (int i = 0; i < n[0]; i++)
        for (int j = 0; j < n[1]; j++)
            for (int k = 0; k < n[2]; k++) {
                const long long node = nodeIndex(i, j, k);
                if (getOwner(node) >= 0)
                    continue;
                const int x[3] = {i, j, k};
                double rho = -1.0; // post-collision density, computed when a wall needs it
                for (int q = 0; q < lattice::Q; q++) {
                    int target[3];
                    int wallsCrossed = 0;
                    double wallVelocity[3] = {0, 0, 0};
                    for (int d = 0; d < 3; d++) {
                        target[d] = x[d] + lattice::c[q][d];
                        const bool outside = (target[d] < 0 || target[d] >= n[d]);
                        if (outside && params.walls[d]) {
                            const int side = (target[d] < 0 ? 0 : 1);
                            for (int e = 0; e < 3; e++)
                                wallVelocity[e] += params.wallVelocity[d][side][e];
                            wallsCrossed++;
                        }
                        else if (outside)
                            target[d] = (target[d] + n[d]) % n[d]; // periodic axis
                    }
                    const double fPost = pop(f, q, node);
                    if (wallsCrossed == 0) {
                        const long long targetNode = nodeIndex(target[0], target[1], target[2]);
                        if (getOwner(targetNode) < 0)
                            pop(fNext, q, targetNode) = fPost;
                        continue; // links into spheres bounce back below
                    }
                    // The link ends on a wall (on an edge of two walls it sees their mean velocity).
                    if (rho < 0)
                        rho = nodeDensity(node);
                    for (int e = 0; e < 3; e++)
                        wallVelocity[e] /= wallsCrossed;
                    pop(fNext, lattice::opposite(q), node) = lattice::movingWallBounceBack(q, fPost, rho, wallVelocity);
                }
            }
    // Links into spheres: bounce back from the moving surface (eq. 13); the momentum given to the
    // sphere (eq. 14, see exchangedPerLink) and its torque r x dP (eqs. 16-17).
    for (const Link& link : links) {
        const Sphere& s = spheres[link.sphere];
        double ub[3];
        rigidVelocity(s, link.r, ub);
        const double fPost = pop(f, link.q, link.node);
        const double rho = nodeDensity(link.node);
        pop(fNext, lattice::opposite(link.q), link.node) = lattice::movingWallBounceBack(link.q, fPost, rho, ub);
        const double dPscale = exchangedPerLink(link.q, fPost, rho, lattice::cdot(link.q, ub));
        const double dP[3] = {dPscale*lattice::c[link.q][0], dPscale*lattice::c[link.q][1], dPscale*lattice::c[link.q][2]};
        double torque[3];
        cross(link.r, dP, torque);
        Wrench& w = applied[link.sphere];
        for (int d = 0; d < 3; d++) {
            w.w[d] += dP[d];
            w.w[3+d] += torque[d];
        }
    }
    f.swap(fNext);
    stepCount++;
}

void ReferenceLBFluid::moveSpheres(const vector<Sphere>& newSpheres) {
    // Eq. 15: a node swallowed by a sphere gives it its momentum rho u (lever arm x - R); a node
    // the sphere leaves is filled with f^eq(rho_new, U_b(x)) and the sphere pays rho_new U_b(x),
    // rho_new being the mean density of the neighbouring fluid nodes. couple() hands both to the sphere.
    vector<int> newOwner;
    buildOwners(newSpheres, newOwner);
    vector<Wrench> impulses(newSpheres.size());
    for (long long node = 0; node < numNodes; node++) {
        const int before = owner[node], after = newOwner[node];
        if ((before < 0) == (after < 0))
            continue;
        int x[3];
        nodeCoordinates(node, x);
        if (after >= 0) {
            // covered
            double rho, u[3], r[3], momentum[3], torque[3];
            nodeMoments(node, rho, u);
            for (int d = 0; d < 3; d++) {
                momentum[d] = rho*u[d];
                r[d] = separation(d, x[d], newSpheres[after].centre[d]);
            }
            cross(r, momentum, torque);
            for (int d = 0; d < 3; d++) {
                impulses[after].w[d] += momentum[d];
                impulses[after].w[3+d] += torque[d];
            }
        }
        else {
            // uncovered: density from the neighbours that are fluid before and after the move
            double rhoSum = 0;
            int count = 0;
            for (int q = 1; q < lattice::Q; q++) {
                long long next;
                if (neighbour(x, q, 1, next) && owner[next] < 0 && newOwner[next] < 0) {
                    rhoSum += nodeDensity(next);
                    count++;
                }
            }
            const double rhoNew = (count > 0 ? rhoSum/count : 1.0);
            const Sphere& s = newSpheres[before];
            double r[3], ub[3], ueq[3], momentum[3], torque[3];
            for (int d = 0; d < 3; d++)
                r[d] = separation(d, x[d], s.centre[d]);
            rigidVelocity(s, r, ub);
            for (int d = 0; d < 3; d++) {
                ueq[d] = ub[d] - 0.5*params.acceleration[d];
                momentum[d] = rhoNew*ub[d];
            }
            for (int q = 0; q < lattice::Q; q++)
                pop(f, q, node) = lattice::equilibrium(q, rhoNew, ueq, params.quadratic);
            cross(r, momentum, torque);
            for (int d = 0; d < 3; d++) {
                impulses[before].w[d] -= momentum[d];
                impulses[before].w[3+d] -= torque[d];
            }
        }
    }
    spheres = newSpheres;
    owner.swap(newOwner);
    for (size_t s = 0; s < spheres.size(); s++)
        for (int a = 0; a < 6; a++)
            pending[s].w[a] += impulses[s].w[a];
    buildLinks();
}

void ReferenceLBFluid::stopUnstable(long long node, double rho, const double u[3]) const {
    int x[3];
    nodeCoordinates(node, x);
    const double speed = sqrt(u[0]*u[0] + u[1]*u[1] + u[2]*u[2]);
    stringstream msg;
    msg << "LBFluidForce: the fluid went unstable in LB step " << stepCount << ": node (" << x[0] << ", " << x[1] << ", " << x[2]
        << ") has density " << rho << " and speed " << speed << " in lattice units (Mach " << speed/sqrt(lattice::cs2)
        << "; the lattice needs a positive density and Mach well below 1). The relaxation time is tau = " << params.tau
        << ". Lower the wall speeds, the body acceleration or the step size, or raise the viscosity.";
    throw OpenMM::OpenMMException(msg.str());
}

// ---- checkpoints --------------------------------------------------------------------------

template <class T>
static void writeVector(ostream& stream, const vector<T>& v) {
    const long long size = v.size();
    stream.write((const char*) &size, sizeof(size));
    stream.write((const char*) v.data(), sizeof(T)*v.size());
}

template <class T>
static void readVector(istream& stream, vector<T>& v) {
    long long size;
    stream.read((char*) &size, sizeof(size));
    v.resize(size);
    stream.read((char*) v.data(), sizeof(T)*v.size());
}

void ReferenceLBFluid::writeState(ostream& stream) const {
    stream.write((const char*) n, sizeof(n));
    stream.write((const char*) &stepCount, sizeof(stepCount));
    writeVector(stream, f);
    writeVector(stream, owner);
    writeVector(stream, spheres);
    writeVector(stream, pending);
    writeVector(stream, applied);
}

void ReferenceLBFluid::readState(istream& stream) {
    int stored[3];
    stream.read((char*) stored, sizeof(stored));
    if (stored[0] != n[0] || stored[1] != n[1] || stored[2] != n[2]) {
        stringstream msg;
        msg << "LBFluidForce: the checkpoint holds a " << stored[0] << " x " << stored[1] << " x " << stored[2]
            << " fluid grid, but this Context's grid is " << n[0] << " x " << n[1] << " x " << n[2];
        throw OpenMM::OpenMMException(msg.str());
    }
    stream.read((char*) &stepCount, sizeof(stepCount));
    readVector(stream, f);
    readVector(stream, owner);
    readVector(stream, spheres);
    readVector(stream, pending);
    readVector(stream, applied);
    buildLinks();
}
