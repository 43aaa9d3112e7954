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
    if (pending) {
        // the last proposal was never committed (an error in between): drop it, and scan all
        for (long long node : candidates)
            next[node] = owner[node];
        tracking = false;
        tracks.clear();
    }
    pending = true;
    candidates.clear();
    proposed.clear();
    numStaged = 0;
    proposedCount = s.size();
    if (owner.empty()) {
        if (s.empty())
            return candidates; // no map without spheres
        const long long N = grid.numNodes();
        owner.assign(N, -1);
        next.assign(N, -1);
        rowSolid.assign(grid.n[0]*grid.n[1], 0);
    }
    if (owned.size() < s.size())
        owned.resize(s.size());
    proposedAll = !(tracking && tracks.size() == s.size() && proposeMoves(s));
    if (proposedAll)
        proposeAll(s);
    return candidates;
}

void SolidMap::scan(const LBSphere& sphere, const double centre[3], vector<Inside>& inside, Track* track) const {
    // the box the sphere can reach (lo..hi), within the one its shell can (elo..ehi) when tracked
    int lo[3], hi[3], elo[3], ehi[3];
    for (int d = 0; d < 3; d++) {
        axisRange(centre[d], sphere.radius, grid.n[d], grid.walls[d], lo[d], hi[d]);
        if (track)
            axisRange(centre[d], sphere.radius + kShell, grid.n[d], grid.walls[d], elo[d], ehi[d]);
        else {
            elo[d] = lo[d];
            ehi[d] = hi[d];
        }
    }
    const double a2 = sphere.radius*sphere.radius;
    const double near2 = (sphere.radius + kShell)*(sphere.radius + kShell);
    const double deep = max(0.0, sphere.radius - kShell), deep2 = deep*deep;
    if (track) {
        track->shell.clear();
        track->radius = sphere.radius;
        track->reached = 0;
        for (int d = 0; d < 3; d++)
            track->centre[d] = centre[d];
    }
    for (int i = elo[0]; i <= ehi[0]; i++)
        for (int j = elo[1]; j <= ehi[1]; j++)
            for (int k = elo[2]; k <= ehi[2]; k++) {
                const int x[3] = {i, j, k};
                double r2 = 0;
                for (int d = 0; d < 3; d++) {
                    const double dx = x[d] - centre[d];
                    r2 += dx*dx;
                }
                const bool inBox = (i >= lo[0] && i <= hi[0] && j >= lo[1] && j <= hi[1] && k >= lo[2] && k <= hi[2]);
                const bool within = (inBox && r2 < a2), inShell = (track && r2 <= near2 && r2 >= deep2);
                if (!within && !inShell)
                    continue;
                const int y[3] = {wrapInto(i, 0), wrapInto(j, 1), wrapInto(k, 2)};
                const long long node = grid.index(y[0], y[1], y[2]);
                if (within) {
                    __builtin_prefetch(&next[node], 1);
                    __builtin_prefetch(&owner[node]); // read below and by the caller
                    inside.push_back(Inside{node, r2});
                }
                if (inShell)
                    track->shell.push_back(ShellNode{node, fabs(sqrt(r2) - sphere.radius), {y[0], y[1], y[2]}, within});
            }
    if (track)
        sort(track->shell.begin(), track->shell.end(), [](const ShellNode& a, const ShellNode& b) { return a.gap < b.gap; });
}

bool SolidMap::inside(const int g[3], const LBSphere& sphere, const double centre[3], const int lo[3], const int hi[3]) const {
    // the node's image in the box, as scan() meets it (the same arithmetic, so the same bits)
    double r2 = 0;
    for (int d = 0; d < 3; d++) {
        int x = g[d];
        if (!grid.walls[d])
            x += (x > hi[d] ? -grid.n[d] : (x < lo[d] ? grid.n[d] : 0));
        if (x < lo[d] || x > hi[d])
            return false;
        const double dx = x - centre[d];
        r2 += dx*dx;
    }
    return r2 < sphere.radius*sphere.radius;
}

bool SolidMap::trackable(const LBSphere& sphere, const double centre[3]) const {
    for (int d = 0; d < 3; d++)
        if (!grid.walls[d]) {
            int lo, hi;
            axisRange(centre[d], sphere.radius + kShell + 1, grid.n[d], false, lo, hi);
            if (hi - lo + 1 >= grid.n[d])
                return false; // the box would meet its own image
        }
    return true;
}

void SolidMap::proposeAll(const vector<LBSphere>& s) {
    fullScans++;
    // every solid node is fluid unless claimed again
    for (const vector<long long>& nodes : owned)
        for (long long node : nodes) {
            next[node] = -1;
            candidates.push_back(node);
        }
    // Two stages a sphere apart: the nodes inside sphere index are found (and their map entries
    // fetched) while those of sphere index - 1 are claimed, in sphere order.
    const int count = s.size();
    bool shared = false;
    for (int index = 0; index <= count; index++) {
        vector<Inside>& found = inside2[index & 1];
        found.clear();
        if (index < count) {
            int lo[3], hi[3];
            double centre[3];
            reach(s[index], centre, lo, hi);
            scan(s[index], centre, found, NULL);
        }
        if (index == 0)
            continue;
        const int claimer = index - 1;
        const LBSphere& sphere = s[claimer];
        for (const Inside& n : inside2[claimer & 1]) {
            const int current = next[n.node];
            if (current == -1) {
                next[n.node] = claimer;
                proposed.push_back(n.node);
                if (owner[n.node] < 0)
                    candidates.push_back(n.node);
                continue;
            }
            shared = true;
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
    // followed from here on only where no node lies in two spheres
    proposedTracking = !shared;
    if (proposedTracking) {
        if ((int) staged.size() < count)
            staged.resize(count);
        stagedIndex.resize(count);
        for (int index = 0; index < count && proposedTracking; index++) {
            double centre[3];
            int lo[3], hi[3];
            reach(s[index], centre, lo, hi);
            proposedTracking = trackable(s[index], centre);
            if (!proposedTracking)
                break;
            found.clear();
            scan(s[index], centre, found, &staged[index]);
            stagedIndex[index] = index;
        }
        numStaged = (proposedTracking ? count : 0);
    }
}

bool SolidMap::claim(long long node, int s) {
    const int was = owner[node], now = next[node];
    if (was == s) {
        next[node] = s; // kept
        return true;
    }
    if (now == -1) {
        // fluid, or left by its sphere in this proposal (and named then)
        next[node] = s;
        if (was == -1)
            candidates.push_back(node);
        return true;
    }
    if (now == was) {
        deferred.push_back(Claim{node, s}); // another sphere's, which may still leave it
        return true;
    }
    return false; // claimed by another sphere in this proposal
}

bool SolidMap::proposeMoves(const vector<LBSphere>& s) {
    // A node's distance from a sphere's surface changes by at most the distance the sphere moved, so
    // since its last scan only the nodes of its shell within the farthest it has been from that
    // centre (and a margin above the rounding of the tests) can have crossed it, either way; their
    // inside test is scan()'s, so the map is a full scan's.
    const double margin = 1e-8;
    const int count = s.size();
    bool ok = true;
    for (int index = 0; index < count && ok; index++) {
        const LBSphere& sphere = s[index];
        Track& track = tracks[index];
        double centre[3];
        int lo[3], hi[3];
        reach(sphere, centre, lo, hi);
        if (sphere.radius != track.radius || !trackable(sphere, centre)) {
            ok = false;
            break;
        }
        double moved2 = 0;
        for (int d = 0; d < 3; d++) {
            const double dx = separation(d, centre[d], track.centre[d]);
            moved2 += dx*dx;
        }
        // every node it crossed since the scan is within the farthest it has been (it may come back)
        track.reached = max(track.reached, sqrt(moved2) + margin);
        if (track.reached < kShell) {
            for (ShellNode& n : track.shell) {
                if (n.gap > track.reached)
                    break;
                const bool in = inside(n.x, sphere, centre, lo, hi);
                if (in == n.in)
                    continue;
                n.in = in; // (a proposal that fails scans all and makes new tracks)
                if (in)
                    ok = claim(n.node, index);
                else {
                    next[n.node] = -1; // uncovered (no other sphere can have claimed it: it is this one's)
                    candidates.push_back(n.node);
                }
                if (!ok)
                    break;
            }
            continue;
        }
        // moved a shell's width: scan its box afresh, and follow it from there
        if ((int) staged.size() <= numStaged) {
            staged.resize(numStaged + 1);
            stagedIndex.resize(numStaged + 1);
        }
        found.clear();
        scan(sphere, centre, found, &staged[numStaged]);
        stagedIndex[numStaged++] = index;
        for (long long node : owned[index])
            if (next[node] == index) {
                next[node] = -1; // uncovered unless found again
                candidates.push_back(node);
            }
        for (const Inside& n : found)
            if (!(ok = claim(n.node, index)))
                break;
    }
    // the nodes claimed from a sphere that came later: taken if it left them, else they lie in two
    for (size_t i = 0; i < deferred.size() && ok; i++) {
        const long long node = deferred[i].node;
        ok = (next[node] == -1);
        if (ok)
            next[node] = deferred[i].sphere;
    }
    deferred.clear();
    if (ok) {
        proposedTracking = true;
        return true;
    }
    // a node two spheres reach or one passing between them: undo, for a full scan
    for (long long node : candidates)
        next[node] = owner[node];
    candidates.clear();
    numStaged = 0;
    return false;
}

void SolidMap::commit() {
    if (!pending)
        return; // nothing proposed since the last commit (or since the map was assigned)
    pending = false;
    if (owner.empty())
        return;
    for (long long node : candidates) {
        const int before = owner[node], after = next[node];
        if (before == after)
            continue;
        rowSolid[node/grid.n[2]] += (after >= 0) - (before >= 0);
        owner[node] = after;
        if (!proposedAll) {
            // a followed move: the few nodes that changed hands
            if (before >= 0) {
                vector<long long>& nodes = owned[before];
                const auto at = find(nodes.begin(), nodes.end(), node);
                *at = nodes.back(); // (the node is there: its owner is before)
                nodes.pop_back();
            }
            if (after >= 0)
                owned[after].push_back(node);
        }
    }
    if (proposedAll) {
        owned.resize(proposedCount);
        for (vector<long long>& nodes : owned)
            nodes.clear();
        for (long long node : proposed)
            owned[next[node]].push_back(node);
    }
    tracking = proposedTracking;
    if (!tracking)
        tracks.clear();
    else {
        if (proposedAll)
            tracks.resize(numStaged);
        for (int k = 0; k < numStaged; k++)
            swap(tracks[stagedIndex[k]], staged[k]);
    }
    numStaged = 0;
    proposed.clear();
    candidates.clear();
}

long long SolidMap::numSolidNodes() const {
    long long count = 0;
    for (const vector<long long>& nodes : owned)
        count += nodes.size();
    return count;
}

vector<int> SolidMap::nodeCounts(int count) const {
    vector<int> counts(count, 0);
    for (int s = 0; s < count && s < (int) owned.size(); s++)
        counts[s] = owned[s].size();
    return counts;
}

void SolidMap::assign(const vector<int>& owners, int numSpheres) {
    if (!owners.empty() && (long long) owners.size() != grid.numNodes())
        throw OpenMM::OpenMMException("LBFluidForce: the checkpoint's solid map does not cover the grid; it is corrupt");
    for (int o : owners)
        if (o < -1 || o >= numSpheres)
            throw OpenMM::OpenMMException("LBFluidForce: the checkpoint's solid map names a sphere it does not hold; it is corrupt");
    owner = owners;
    next = owners;
    owned.assign(numSpheres, vector<long long>());
    proposed.clear();
    candidates.clear();
    rowSolid.clear();
    tracks.clear();
    tracking = false; // the next proposal scans every sphere
    pending = false;
    numStaged = 0;
    if (owner.empty())
        return;
    rowSolid.assign(grid.n[0]*grid.n[1], 0);
    for (long long node = 0; node < (long long) owner.size(); node++)
        if (owner[node] >= 0) {
            owned[owner[node]].push_back(node);
            rowSolid[node/grid.n[2]]++;
        }
}
