/* The solid map: which nodes lie inside which sphere, and its change when the spheres move. */

#include "openmmlb/SolidMap.h"
#include "openmm/OpenMMException.h"
#include <algorithm>
#include <cmath>

using namespace OpenMMLB;
using namespace std;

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

void SolidMap::reach(const LBSphere& sphere, double centre[3], int lo[3], int hi[3]) const {
    for (int d = 0; d < 3; d++) {
        centre[d] = onGrid(sphere.centre[d], d);
        axisRange(centre[d], sphere.radius, grid.n[d], grid.walls[d], lo[d], hi[d]);
    }
}

const vector<long long>& SolidMap::propose(const vector<LBSphere>& s) {
    candidates.clear();
    proposed.clear();
    if (owner.empty()) {
        if (s.empty())
            return candidates; // no map without spheres
        const long long N = grid.numNodes();
        owner.assign(N, -1);
        next.assign(N, -1);
        rowSolid.assign(grid.n[0]*grid.n[1], 0);
    }
    // Two stages a sphere apart: the nodes inside sphere index are found (and their map entries
    // fetched) while those of sphere index - 1 are claimed, in sphere order.
    const int count = s.size();
    for (int index = 0; index <= count; index++) {
        vector<Inside>& found = inside[index & 1];
        found.clear();
        if (index < count) {
            const LBSphere& sphere = s[index];
            int lo[3], hi[3];
            double centre[3];
            reach(sphere, centre, lo, hi);
            for (int i = lo[0]; i <= hi[0]; i++)
                for (int j = lo[1]; j <= hi[1]; j++)
                    for (int k = lo[2]; k <= hi[2]; k++) {
                        const int x[3] = {i, j, k};
                        double r2 = 0;
                        for (int d = 0; d < 3; d++) {
                            const double dx = x[d] - centre[d];
                            r2 += dx*dx;
                        }
                        if (!(r2 < sphere.radius*sphere.radius))
                            continue;
                        const long long node = grid.index(wrapInto(i, 0), wrapInto(j, 1), wrapInto(k, 2));
                        __builtin_prefetch(&next[node], 1);
                        __builtin_prefetch(&owner[node]); // read below and by the caller
                        found.push_back(Inside{node, r2});
                    }
        }
        if (index == 0)
            continue;
        const int claimer = index - 1;
        const LBSphere& sphere = s[claimer];
        for (const Inside& n : inside[claimer & 1]) {
            const int current = next[n.node];
            if (current == -1) {
                next[n.node] = claimer;
                proposed.push_back(n.node);
                continue;
            }
            int y[3];
            grid.coordinates(n.node, y);
            double other2 = 0;
            for (int d = 0; d < 3; d++) {
                const double dx = separation(d, y[d], s[current].centre[d]);
                other2 += dx*dx;
            }
            if (sqrt(n.r2) - sphere.radius < sqrt(other2) - s[current].radius)
                next[n.node] = claimer;
        }
    }
    candidates = solidNodes;
    for (long long node : proposed)
        if (owner[node] < 0)
            candidates.push_back(node);
    return candidates;
}

void SolidMap::commit() {
    if (owner.empty())
        return;
    for (long long node : candidates) {
        const int before = owner[node], after = next[node];
        rowSolid[node/grid.n[2]] += (after >= 0) - (before >= 0);
        owner[node] = after;
        next[node] = -1;
    }
    solidNodes.swap(proposed);
    proposed.clear();
    candidates.clear();
}

void SolidMap::assign(const vector<int>& owners, int numSpheres) {
    if (!owners.empty() && (long long) owners.size() != grid.numNodes())
        throw OpenMM::OpenMMException("LBFluidForce: the checkpoint's solid map does not cover the grid; it is corrupt");
    for (int o : owners)
        if (o < -1 || o >= numSpheres)
            throw OpenMM::OpenMMException("LBFluidForce: the checkpoint's solid map names a sphere it does not hold; it is corrupt");
    owner = owners;
    solidNodes.clear();
    proposed.clear();
    candidates.clear();
    next.clear();
    rowSolid.clear();
    if (owner.empty())
        return;
    next.assign(owner.size(), -1);
    rowSolid.assign(grid.n[0]*grid.n[1], 0);
    for (long long node = 0; node < (long long) owner.size(); node++)
        if (owner[node] >= 0) {
            solidNodes.push_back(node);
            rowSolid[node/grid.n[2]]++;
        }
}
