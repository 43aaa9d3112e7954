#ifndef OPENMMLB_TESTBOUNDARYLINKS_H_
#define OPENMMLB_TESTBOUNDARYLINKS_H_

/*
 * The sphere links as a move changes them node by node (BoundaryLinks::relinkSphere) against the
 * links built afresh from the solid map (buildSpheres): the same links, in the same order, with the
 * same boundary points, arms, drag sums and records for the passes, to the bit, over many random moves of overlapping
 * spheres through walls and periodic edges.
 */

#include "TestHarness.h"
#include "openmmlb/BoundaryLinks.h"
#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

inline void testRelinkingIsARebuild() {
    using namespace OpenMM;
    using namespace OpenMMLB;
    using namespace std;
    LBGrid grid;
    grid.n[0] = 15;
    grid.n[1] = 13;
    grid.n[2] = 11;
    grid.walls[0] = true; // walls on x, periodic in y and z
    const long long stride = PopulationLayout::strideFor(grid, sizeof(double));
    unsigned long long state = 11;
    auto uniform = [&]() {
        state = state*6364136223846793005ULL + 1442695040888963407ULL;
        return (state >> 11)*(1.0/9007199254740992.0);
    };
    // Spheres of several sizes, two of them overlapping (nodes pass from one to the other), moving
    // up to 0.4 nodes a step; the positions are not wrapped, so they leave the box's first image.
    vector<LBSphere> spheres(5);
    const double radii[5] = {1.4, 2.6, 2.2, 3.1, 1.0}, start[5][3] = {{3.5, 1.0, 5.0}, {7.0, 6.5, 10.2}, {7.4, 8.9, 10.6},
                                                                    {11.0, 12.5, 1.0}, {2.0, 7.0, 7.0}};
    double velocity[5][3];
    for (int s = 0; s < 5; s++) {
        spheres[s].radius = radii[s];
        for (int d = 0; d < 3; d++) {
            spheres[s].centre[d] = start[s][d];
            velocity[s][d] = 0.8*(uniform() - 0.5);
        }
    }
    SolidMap map(grid);
    map.propose(spheres);
    map.commit();
    BoundaryLinks moved;
    moved.buildSpheres(grid, map, spheres, stride);
    vector<vector<long long>> changed;
    long long relinked = 0;
    for (int step = 0; step < 400; step++) {
        for (int s = 0; s < 5; s++)
            for (int d = 0; d < 3; d++) {
                double& x = spheres[s].centre[d];
                x += velocity[s][d];
                if (d == 0 && (x < spheres[s].radius || x > grid.n[0] - 1 - spheres[s].radius))
                    velocity[s][d] = -velocity[s][d]; // turn back at the walls
            }
        const vector<long long>& candidates = map.propose(spheres);
        BoundaryLinks::changedNodes(grid, map, candidates, spheres.size(), changed);
        map.commit();
        for (int s = 0; s < 5; s++)
            if (!changed[s].empty()) {
                moved.relinkSphere(grid, map, spheres, s, stride, changed[s]);
                relinked++;
            }
        BoundaryLinks fresh;
        fresh.buildSpheres(grid, map, spheres, stride);
        for (int s = 0; s < 5; s++) {
            const vector<BoundaryLinks::SphereLink>& a = moved.sphere[s], &b = fresh.sphere[s];
            ASSERT_EQUAL(b.size(), a.size());
            for (size_t l = 0; l < a.size(); l++) {
                ASSERT(a[l].node == b[l].node && a[l].inside == b[l].inside && a[l].q == b[l].q);
                ASSERT(a[l].slot[0] == b[l].slot[0] && a[l].slot[1] == b[l].slot[1]);
                for (int d = 0; d < 3; d++)
                    ASSERT(a[l].point[d] == b[l].point[d] && a[l].arm[d] == b[l].arm[d]);
                double r[3];
                a[l].leverArm(spheres[s], r);
                const double r2 = r[0]*r[0] + r[1]*r[1] + r[2]*r[2];
                ASSERT(r2 < (radii[s] + 1.0)*(radii[s] + 1.0)); // the boundary point in the sphere's image
            }
            ASSERT(memcmp(&moved.moments[s], &fresh.moments[s], sizeof(BoundaryLinks::LinkMoments)) == 0);
            // and the records the passes read (relinking remakes only those from its first change on)
            const vector<BoundaryLinks::HotLink>& ha = moved.hot[s], &hb = fresh.hot[s];
            ASSERT_EQUAL(hb.size(), ha.size());
            ASSERT_EQUAL(hb.size(), moved.posts[s].size());
            for (size_t l = 0; l < ha.size(); l++)
                ASSERT(memcmp(&ha[l], &hb[l], sizeof(BoundaryLinks::HotLink)) == 0);
        }
    }
    ASSERT(relinked > 1000); // the moves did change the links
}

/*
 * The solid map as proposals follow the spheres' surfaces (SolidMap::propose) against its
 * definition evaluated at every node (a node belongs to the sphere it lies strictly inside, the one
 * it is deeper in, smaller |x - R| - a, where it lies in two) and against a full scan, to the bit.
 * Over many moves: drifting, jittering (spheres come back over nodes they crossed), oscillating,
 * jumping (a box scanned again), meeting (every box scanned); through walls and periodic edges, with
 * centres many boxes away; with a sphere taken away and back, a radius changed, the map assigned from
 * itself (as from a checkpoint) and a proposal never committed. The proposal must name every node whose
 * owner changes, once.
 */
inline void testMapFollowsTheSpheres() {
    using namespace OpenMM;
    using namespace OpenMMLB;
    using namespace std;
    for (int layout = 0; layout < 2; layout++) {
        LBGrid grid;
        grid.n[0] = 26;
        grid.n[1] = 23;
        grid.n[2] = 21;
        for (int d = 0; d < 3; d++)
            grid.walls[d] = (layout == 0 ? d == 0 : d != 0);
        unsigned long long state = 5 + layout;
        auto uniform = [&]() {
            state = state*6364136223846793005ULL + 1442695040888963407ULL;
            return (state >> 11)*(1.0/9007199254740992.0);
        };
        const int count = 6;
        const double radii[count] = {1.4, 2.2, 1.9, 2.4, 1.0, 1.7};
        vector<LBSphere> spheres(count);
        double velocity[count][3];
        for (int s = 0; s < count; s++) {
            spheres[s].radius = radii[s];
            for (int d = 0; d < 3; d++) {
                spheres[s].centre[d] = radii[s] + 1.0 + (grid.n[d] - 2*radii[s] - 2)*uniform();
                velocity[s][d] = 0.08*(uniform() - 0.5);
            }
        }
        // the definition, node by node (minimum images; the centres are never wrapped): the owner,
        // and how many spheres the node lies in
        auto define = [&](const vector<LBSphere>& at, long long node, int& inside) {
            int x[3];
            grid.coordinates(node, x);
            int best = -1;
            double bestDepth = 0;
            inside = 0;
            for (int s = 0; s < (int) at.size(); s++) {
                double r2 = 0;
                for (int d = 0; d < 3; d++) {
                    double dx = x[d] - at[s].centre[d];
                    if (!grid.walls[d])
                        dx -= grid.n[d]*floor(dx/grid.n[d] + 0.5);
                    r2 += dx*dx;
                }
                if (!(r2 < at[s].radius*at[s].radius))
                    continue;
                inside++;
                const double depth = sqrt(r2) - at[s].radius;
                if (best < 0 || depth < bestDepth) {
                    best = s;
                    bestDepth = depth;
                }
            }
            return best;
        };
        SolidMap map(grid);
        const long long N = grid.numNodes();
        long long changes = 0, followed = 0, met = 0;
        vector<char> named(N);
        vector<int> expected(N);
        for (int step = 0; step < 1000; step++) {
            for (int s = 0; s < count; s++) {
                if (uniform() < 0.3)
                    for (int d = 0; d < 3; d++)
                        velocity[s][d] = 0.08*(uniform() - 0.5); // jitter: back over nodes just crossed
                for (int d = 0; d < 3; d++) {
                    double& x = spheres[s].centre[d];
                    x += velocity[s][d];
                    if (grid.walls[d] && (x < spheres[s].radius + 0.5 || x > grid.n[d] - 1.5 - spheres[s].radius)) {
                        velocity[s][d] = -velocity[s][d]; // turn back at the walls
                        x += 2*velocity[s][d];
                    }
                }
            }
            // sphere 0 swings to and fro along z by up to 0.45 nodes (within its shell: followed throughout)
            const double swing = 0.45*sin(0.9*step) - 0.45*sin(0.9*(step - 1));
            spheres[0].centre[2] += (grid.walls[2] ? 0.0 : swing);
            if (step % 97 == 50) {
                // a jump of a few nodes: the sphere's box is scanned again
                const int s = step % count;
                for (int d = 0; d < 3; d++)
                    if (!grid.walls[d])
                        spheres[s].centre[d] += 3.0*uniform();
            }
            if (step == 300 || step == 700)
                for (int s = 0; s < count; s++)
                    for (int d = 0; d < 3; d++)
                        if (!grid.walls[d])
                            spheres[s].centre[d] += (step == 300 ? 2 : -5)*grid.n[d]; // other images
            if (step == 600)
                spheres[4].radius = 1.3; // a radius changed
            // a sphere taken away for a while, and a proposal never committed
            const vector<LBSphere> at = (step >= 400 && step < 430 ? vector<LBSphere>(spheres.begin(), spheres.end() - 1) : spheres);
            if (step == 500) {
                vector<LBSphere> elsewhere = at;
                for (LBSphere& sphere : elsewhere)
                    sphere.centre[1] += 0.3;
                map.propose(elsewhere);
            }
            const long long before = map.numFullScans();
            const vector<long long>& candidates = map.propose(at);
            followed += (map.numFullScans() == before);
            SolidMap fresh(grid);
            fresh.propose(at);
            fill(named.begin(), named.end(), 0);
            for (long long node : candidates) {
                ASSERT(!named[node]); // each node once
                named[node] = 1;
            }
            bool inTwo = false;
            for (long long node = 0; node < N; node++) {
                int inside;
                expected[node] = define(at, node, inside);
                inTwo = inTwo || inside > 1;
                ASSERT_EQUAL(expected[node], map.proposedOwner(node));
                ASSERT_EQUAL(fresh.proposedOwner(node), map.proposedOwner(node));
                if (map.ownerOf(node) != expected[node]) {
                    ASSERT(named[node]);
                    changes++;
                }
            }
            met += inTwo;
            map.commit();
            if (step % 113 == 7)
                map.commit(); // a commit with nothing proposed changes nothing
            if (step % 211 == 100)
                map.assign(vector<int>(map.ownerVector()), at.size()); // as from a checkpoint
            vector<int> counts(at.size(), 0), rows(grid.n[0]*grid.n[1], 0);
            long long solid = 0;
            for (long long node = 0; node < N; node++) {
                ASSERT_EQUAL(expected[node], map.ownerOf(node));
                ASSERT_EQUAL(expected[node], map.proposedOwner(node));
                if (expected[node] >= 0) {
                    counts[expected[node]]++;
                    rows[node/grid.n[2]]++;
                    solid++;
                }
            }
            ASSERT(map.nodeCounts(at.size()) == counts);
            ASSERT_EQUAL(solid, map.numSolidNodes());
            for (int r = 0; r < grid.n[0]*grid.n[1]; r++)
                ASSERT_EQUAL(rows[r], map.rows()[r]);
        }
        // the moves changed the map, most proposals followed the surfaces, and spheres did meet
        ASSERT(changes > 3000);
        ASSERT(followed > 400);
        ASSERT(met > 20);
    }
}

#endif
