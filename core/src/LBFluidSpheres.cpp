/* The fluid's spheres: moving them over the lattice, with covering and uncovering (eq. 15). */

#include "openmmlb/LBFluid.h"
#include "openmmlb/D3Q15.h"
#include "RigidMotion.h"
#include <algorithm>

using namespace OpenMMLB;
using namespace std;
namespace lattice = OpenMMLB::D3Q15;

void LBFluid::placeSpheres(const vector<Sphere>& newSpheres) {
    bouncedInPlace = false; // the links are rebuilt and nodes refilled: the last step's exchange is gone
    pending.assign(newSpheres.size(), Wrench());
    applied.assign(newSpheres.size(), Wrench());
    updateSpheres(newSpheres, false);
}

void LBFluid::moveSpheres(const vector<Sphere>& newSpheres) {
    updateSpheres(newSpheres, true);
}

void LBFluid::setSphereVelocities(const vector<Sphere>& moving) {
    for (size_t s = 0; s < spheres.size(); s++)
        for (int d = 0; d < 3; d++) {
            spheres[s].velocity[d] = moving[s].velocity[d];
            spheres[s].angularVelocity[d] = moving[s].angularVelocity[d];
        }
}

void LBFluid::startCoupling(vector<Coupling>& couplings) {
    couplings.resize(spheres.size());
    atRest.resize(spheres.size());
}

void LBFluid::aboutCentre(int s, const double F[3], const double T[3], double wrench[6]) const {
    // r x c = arm - (R - A) x c, so sum e r x c = T_A - (R - A) x F = T_A + (A - R) x F
    double toAnchor[3], torque[3];
    centreToAnchor(s, toAnchor);
    cross(toAnchor, F, torque);
    for (int d = 0; d < 3; d++) {
        wrench[d] = F[d];
        wrench[3+d] = T[d] + torque[d];
    }
}

void LBFluid::centreToAnchor(int s, double r[3]) const {
    for (int d = 0; d < 3; d++)
        r[d] = links.moments[s].anchor[d] - spheres[s].centre[d];
}

void LBFluid::finishCoupling(int s, const double F[3], const double T[3], Coupling& coupling) {
    // Eq. 14 per link, with U_b = U + Omega x r = J (U, Omega), J = (c, r x c):
    //   dP = 2 c (g* - 3 w c.U_b) = 2 g* c - 6 w c (J . (U, Omega)),
    // so the wrench is sum 2 g* J^T - sum 6 w J^T J (U, Omega): at rest, and the drag.
    Coupling& rest = atRest[s];
    aboutCentre(s, F, T, rest.wrench);
    BoundaryLinks::drag(links.moments[s], spheres[s].centre, rest.drag);
    // with the covering/uncovering impulses of the last move (eq. 15)
    for (int a = 0; a < 6; a++) {
        coupling.wrench[a] = pending[s].w[a] + rest.wrench[a];
        for (int b = 0; b < 6; b++)
            coupling.drag[a][b] = rest.drag[a][b];
    }
}

void LBFluid::consumePending() {
    applied = pending;
    pending.assign(spheres.size(), Wrench());
}

void LBFluid::setBounceVelocities(const vector<Sphere>& movingSpheres) {
    setSphereVelocities(movingSpheres);
    bounceVelocities = spheres; // what sphereLinkMoments recomputes the exchange with
}

void LBFluid::anchorVelocity(int s, double V[3]) const {
    // U_b = V + Omega x (b - A) with V = U + Omega x (A - R)
    double toAnchor[3];
    centreToAnchor(s, toAnchor);
    rigidVelocity(spheres[s], toAnchor, V);
}

void LBFluid::finishBounce(int s, const double roundF[3], const double roundT[3]) {
    // sum 2 c (g* - 3 w c.U_b) over the links = the wrench at rest - drag (U, Omega), U_b = U + Omega x r
    const Sphere& sphere = spheres[s];
    const double twist[6] = {sphere.velocity[0], sphere.velocity[1], sphere.velocity[2],
                             sphere.angularVelocity[0], sphere.angularVelocity[1], sphere.angularVelocity[2]};
    const Coupling& rest = atRest[s];
    for (int a = 0; a < 6; a++) {
        double dragged = 0;
        for (int b = 0; b < 6; b++)
            dragged += rest.drag[a][b]*twist[b];
        applied[s].w[a] += rest.wrench[a] - dragged;
    }
    // the rounding of single-precision storage goes to the sphere with the next step's impulses (zero in double)
    double rounding[6];
    aboutCentre(s, roundF, roundT, rounding);
    for (int a = 0; a < 6; a++)
        pending[s].w[a] += rounding[a];
}

void LBFluid::solidVelocity(long long node, double u[3]) const {
    int x[3];
    grid.coordinates(node, x);
    const Sphere& s = spheres[solid.ownerOf(node)];
    double r[3];
    for (int d = 0; d < 3; d++)
        r[d] = solid.separation(d, x[d], s.centre[d]);
    rigidVelocity(s, r, u);
}

double LBFluid::nodeDensity(long long node) const {
    double rho, u[3];
    nodeMoments(node, rho, u);
    return rho;
}

void LBFluid::updateSpheres(const vector<Sphere>& newSpheres, bool impulses) {
    if (!solid.isKept() && newSpheres.empty())
        return; // no solid map without spheres
    // The nodes whose owner changes, ascending: the impulses add up in the same order however the
    // map was reached (a checkpoint's map is rebuilt, a running one moved).
    changes.clear();
    for (long long node : solid.propose(newSpheres))
        if (solid.ownerOf(node) != solid.proposedOwner(node))
            changes.push_back(node);
    sort(changes.begin(), changes.end());
    vector<Wrench> impulse(newSpheres.size());
    const bool resized = (newSpheres.size() != spheres.size());
    if (!resized && relinksOnHost())
        BoundaryLinks::changedNodes(grid, solid, changes, newSpheres.size(), changedNodes);
    else if (!resized)
        BoundaryLinks::changedSpheres(grid, solid, changes, newSpheres.size(), linksChanged);
    // Eq. 15 at each node that turns from fluid to solid or back. Each reads only nodes that are
    // fluid before and after and writes only its own populations, so they run on threads; their
    // impulses add up in node order.
    turned.clear();
    for (long long node : changes)
        if ((solid.ownerOf(node) < 0) != (solid.proposedOwner(node) < 0))
            turned.push_back(node);
    coverAndUncover(turned, newSpheres, impulses, turnedImpulse);
    for (size_t i = 0; i < turned.size(); i++) {
        const int payer = max(solid.ownerOf(turned[i]), solid.proposedOwner(turned[i]));
        for (int a = 0; a < 6; a++)
            impulse[payer].w[a] += turnedImpulse[i].w[a];
    }
    solid.commit();
    spheres = newSpheres;
    pending.resize(spheres.size());
    applied.resize(spheres.size());
    for (size_t s = 0; s < spheres.size(); s++)
        for (int a = 0; a < 6; a++)
            pending[s].w[a] += impulse[s].w[a];
    linkSpheres(resized || (relinksOnHost() && links.sphere.size() != spheres.size()), changes);
}

void LBFluid::linkSpheres(bool all, const vector<long long>& changed) {
    // The links follow the map: a sphere changes only those at its changed nodes.
    if (all) {
        links.buildSpheres(grid, solid, spheres, stride);
        return;
    }
    const long long grain = (links.numSphereLinks >= 2048 ? 1 : spheres.size()+1); // threads only for many links
    forRanges(spheres.size(), [&](long long begin, long long end) {
        for (long long s = begin; s < end; s++) {
            if (!changedNodes[s].empty())
                links.relinkSphere(grid, solid, spheres, s, stride, changedNodes[s]);
        }
    }, grain);
    links.countSphereLinks();
}

void LBFluid::coverAndUncover(const vector<long long>& nodes, const vector<Sphere>& newSpheres, bool impulses, vector<Wrench>& impulse) {
    impulse.assign(nodes.size(), Wrench());
    forRanges(nodes.size(), [&](long long begin, long long end) {
        for (long long i = begin; i < end; i++)
            coverOrUncover(nodes[i], solid.ownerOf(nodes[i]), solid.proposedOwner(nodes[i]), newSpheres, impulses, impulse[i]);
    }, 8); // a node reads 14 neighbours: worth the threads from a few nodes on
}

void LBFluid::coverOrUncover(long long node, int before, int after, const vector<Sphere>& newSpheres, bool impulses,
                             Wrench& impulse) {
    // Eq. 15: a node swallowed by a sphere gives it its momentum rho u (lever arm x - R); a node
    // the sphere leaves is filled with f^eq(rho_new, U_b(x)) and the sphere pays rho_new U_b(x),
    // rho_new being the mean density of the neighbouring fluid nodes. couple() hands both to the
    // sphere. Without impulses (placement) a node the spheres leave gets the fluid at rest.
    int x[3];
    grid.coordinates(node, x);
    if (after >= 0) {
        // covered
        if (!impulses)
            return;
        double rho, u[3], r[3], momentum[3], torque[3];
        nodeMoments(node, rho, u);
        for (int d = 0; d < 3; d++) {
            momentum[d] = rho*u[d];
            r[d] = solid.separation(d, x[d], newSpheres[after].centre[d]);
        }
        cross(r, momentum, torque);
        for (int d = 0; d < 3; d++) {
            impulse.w[d] += momentum[d];
            impulse.w[3+d] += torque[d];
        }
        return;
    }
    // uncovered
    double rhoNew = 1.0, ub[3] = {0, 0, 0}, r[3];
    const Sphere& s = newSpheres[before];
    for (int d = 0; d < 3; d++)
        r[d] = solid.separation(d, x[d], s.centre[d]);
    if (impulses) {
        double rhoSum = 0;
        int count = 0;
        for (int q = 1; q < lattice::Q; q++) {
            if (grid.crossesWall(node, q))
                continue;
            const long long next = grid.neighbour(x[0], x[1], x[2], q, +1);
            if (solid.ownerOf(next) < 0 && solid.proposedOwner(next) < 0) {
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
    if (!impulses)
        return;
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
        impulse.w[d] -= momentum[d];
        impulse.w[3+d] -= torque[d];
    }
}
