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
    /** The solid nodes (in no particular order). */
    const std::vector<long long>& nodes() const {
        return solidNodes;
    }
    const std::vector<int>& ownerVector() const {
        return owner;
    }
    /**
     * The map of the spheres at their new positions, kept beside the current one until commit():
     * returns the nodes whose owner may change (the current solid nodes, then the proposed ones
     * that are fluid now; in no particular order). A node is solid when its centre lies
     * strictly inside a sphere; a node inside two belongs to the one it is deeper in (smaller
     * |x - R| - a), the lower index on a tie.
     */
    const std::vector<long long>& propose(const std::vector<LBSphere>& spheres);
    /** The owner of a node in the proposed map. */
    int proposedOwner(long long node) const {
        return next[node];
    }
    /** Make the proposed map the current one. */
    void commit();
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
    LBGrid grid;
    std::vector<int> owner;            // per node; empty (all fluid) when no map is kept
    std::vector<int> next;             // per node: the proposed owner while a move is on, else -1
    std::vector<long long> solidNodes;
    std::vector<long long> proposed;   // the proposed solid nodes
    std::vector<long long> candidates; // the current and proposed solid nodes
    std::vector<int> rowSolid;
    struct Inside {
        long long node;
        double r2;
    };
    std::vector<Inside> inside[2];     // propose()'s nodes inside two successive spheres
};

} // namespace OpenMMLB

#endif
