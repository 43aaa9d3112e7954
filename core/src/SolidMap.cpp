/* The fluid's spheres: the solid map, covering and uncovering (eq. 15), and the sphere links with their drag moments. */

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

