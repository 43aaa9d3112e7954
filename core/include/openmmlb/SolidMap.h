#ifndef OPENMMLB_SOLIDMAP_H_
#define OPENMMLB_SOLIDMAP_H_

/*
 * Which lattice nodes lie inside which sphere (Qi 2007: nodes inside a sphere carry no fluid), and
 * how that map changes when the spheres move. Geometry only: the populations of the nodes that are
 * covered or uncovered (eq. 15) are the fluid's business (LBFluid::coverAndUncover).
 */

#include "openmmlb/LBLattice.h"
#include <cmath>
#include <vector>

namespace OpenMMLB {

/** A sphere in lattice units: centre in lattice coordinates (node i sits at i). */
struct LBSphere {
    double centre[3] = {0, 0, 0};
    double radius = 0;
    double velocity[3] = {0, 0, 0};
    double angularVelocity[3] = {0, 0, 0};
};

class SolidMap {
public:
    explicit SolidMap(const LBGrid& grid) : grid(grid) {
    }
    /** Whether the map is kept at all: a scene that never had a sphere has none (every node fluid). */
    bool isKept() const {
        return !owner.empty();
    }
    /** Index of the sphere a node lies in, or -1. */
    int ownerOf(long long node) const {
        return owner.empty() ? -1 : owner[node];
    }
    /** The owner of every node (NULL when no map is kept). */
    const int* owners() const {
        return owner.empty() ? NULL : owner.data();
    }
    /** The number of solid nodes in each row (i, j) of the grid (NULL when no map is kept). */
    const int* rows() const {
        return owner.empty() ? NULL : rowSolid.data();
    }
    /** The number of solid nodes. */
    long long numSolidNodes() const;
    /** How many nodes each of the first count spheres covers. */
    std::vector<int> nodeCounts(int count) const;
    const std::vector<int>& ownerVector() const {
        return owner;
    }
    /**
     * The map of the spheres at their new positions, kept beside the current one until commit():
     * returns the nodes whose owner may change (in no particular order; it holds every node whose
     * owner does). A node is solid when its centre lies strictly inside a sphere; a node inside two
     * belongs to the one it is deeper in (smaller |x - R| - a), the lower index on a tie.
     *
     * Where no node lies in two spheres, a proposal follows each sphere's surface: it tests only the
     * nodes whose distance from the surface at the sphere's last full scan is within the distance
     * the sphere has been from that scan's centre (plus a margin far above the rounding), which are the
     * only ones that can have crossed it, either way, and scans a sphere's box afresh once it has been
     * kShell from that centre. The
     * map is the one a scan of every sphere gives, to the bit (a node may pass from one sphere
     * straight to another, as at the contacts of a fibre's spheres); any node two spheres reach at
     * once makes the proposal scan every sphere, as do the first one, a change in the number of
     * spheres or a radius, and boxes that reach round a periodic axis.
     */
    const std::vector<long long>& propose(const std::vector<LBSphere>& spheres);
    /** The owner of a node in the proposed map (the current owner outside a proposal). */
    int proposedOwner(long long node) const {
        return next.empty() ? -1 : next[node];
    }
    /** Make the proposed map the current one. (A proposal not committed is dropped by the next.) */
    void commit();
    /** How many proposals scanned every sphere's box (for the tests). */
    long long numFullScans() const {
        return fullScans;
    }
    /** How far from its surface a sphere's nodes are followed, in lattice units. */
    static constexpr double kShell = 0.5;
    /**
     * A map from a checkpoint (empty: none kept): the owners named must be below numSpheres
     * (else OpenMMException); the solid nodes and rows are rebuilt from it.
     */
    void assign(const std::vector<int>& owners, int numSpheres);
    /** Displacement x - R along one axis, by minimum image on periodic axes. */
    double separation(int axis, double x, double R) const {
        double d = x - R;
        if (!grid.walls[axis])
            d -= grid.n[axis]*std::floor(d/grid.n[axis] + 0.5);
        return d;
    }
    /** A centre coordinate brought into [0, n) on a periodic axis (the particles' positions are not wrapped). */
    double onGrid(double x, int axis) const {
        return grid.walls[axis] ? x : x - grid.n[axis]*std::floor(x/grid.n[axis]);
    }
    /** A coordinate of a box around a sphere (within one box length of the grid) on the grid. */
    int wrapInto(int x, int axis) const {
        return x < 0 ? x + grid.n[axis] : (x >= grid.n[axis] ? x - grid.n[axis] : x);
    }
    /** The box of nodes lo..hi (inclusive, before wrapping) a sphere can reach, and its centre on the grid. */
    void reach(const LBSphere& sphere, double centre[3], int lo[3], int hi[3]) const;
private:
    struct Inside {
        long long node;
        double r2;
    };
    /** A node near a sphere's surface: its distance from it, | |x - R0| - a |, at the centre R0 of
     *  the last scan, its coordinates, and whether it is the sphere's. */
    struct ShellNode {
        long long node;
        double gap;
        int x[3];
        bool in;
    };
    /** What a proposal follows a sphere by: the centre (on the grid) and radius of its last scan, the
     *  farthest it has been from that centre since (a node it crossed on the way may need to flip back
     *  when it returns), and the nodes within kShell of that surface, nearest first. */
    struct Track {
        double centre[3];
        double radius;
        double reached;
        std::vector<ShellNode> shell;
    };
    /** Scan every sphere's box (the lower index claims first, a deeper one takes a node over). */
    void proposeAll(const std::vector<LBSphere>& spheres);
    /** Follow the spheres' surfaces; false (and nothing proposed) where a scan of all is needed. */
    bool proposeMoves(const std::vector<LBSphere>& spheres);
    /** The nodes strictly inside a sphere (centre on the grid); with track, its shell as well. */
    void scan(const LBSphere& sphere, const double centre[3], std::vector<Inside>& found, Track* track) const;
    /** Whether a node lies strictly inside a sphere whose box is lo..hi, as scan() finds it. */
    bool inside(const int x[3], const LBSphere& sphere, const double centre[3], const int lo[3], const int hi[3]) const;
    /** Claim a node for sphere s in proposeMoves(): false where another sphere claimed it in this
     *  proposal; a node another holds is taken at the end if that one left it. */
    bool claim(long long node, int s);
    /** Whether a sphere's tracked surface stays within kShell of its box without reaching round a periodic axis. */
    bool trackable(const LBSphere& sphere, const double centre[3]) const;
    LBGrid grid;
    std::vector<int> owner;            // per node; empty (all fluid) when no map is kept
    std::vector<int> next;             // per node: the proposed owner while a move is on, else the owner
    std::vector<std::vector<long long>> owned; // per sphere, its nodes (in no particular order)
    std::vector<long long> proposed;   // a full scan's proposed solid nodes
    std::vector<long long> candidates; // the nodes whose owner may change
    std::vector<int> rowSolid;
    std::vector<Inside> inside2[2];    // proposeAll()'s nodes inside two successive spheres
    std::vector<Inside> found;         // proposeMoves()'s nodes inside a sphere it scans again
    struct Claim {
        long long node;
        int sphere;
    };
    std::vector<Claim> deferred;       // and its claims on nodes of spheres yet to come
    std::vector<Track> tracks;         // per sphere, while the map follows the surfaces
    std::vector<Track> staged;         // the tracks a proposal made, for commit()
    std::vector<int> stagedIndex;      // and their spheres
    int numStaged = 0;
    int proposedCount = 0;             // the proposal's number of spheres
    bool tracking = false;             // the current map may be followed (no node in two spheres)
    bool proposedTracking = false;     // and the proposed one
    bool proposedAll = false;          // the proposal scanned every sphere
    bool pending = false;              // a proposal not yet committed
    long long fullScans = 0;
};

} // namespace OpenMMLB

#endif
