#ifndef OPENMMLB_LBLATTICE_H_
#define OPENMMLB_LBLATTICE_H_

/*
 * The grid and the one place that knows where a population is stored.
 *
 * Storage is structure-of-arrays, population q of node x at q*S + x, with node (i, j, k) at
 * x = (i*ny + j)*nz + k (z innermost, contiguous), and it is periodic on every axis: walls are
 * link lists handled after the sweep, like spheres. The stride S is the number of nodes rounded up
 * to 4 KiB plus 256 bytes, so that the 15 arrays start at different offsets modulo 4 KiB (equal
 * offsets make a sweep's 30 streams fight over the same cache sets).
 *
 * Streaming is in place on one lattice with the AA pattern (Bailey et al. 2009), whose layout
 * alternates with the parity of the step:
 *   even sweep: reads f_q(x) at [q][x], collides, writes f*_q(x) to [opp q][x] (purely local);
 *   odd sweep:  reads f_q(x) at [opp q][x - c_q], collides, writes f*_q(x) to [q][x + c_q].
 * After an odd sweep every population sits where an even sweep reads it. Each node reads and
 * writes one and the same set of locations, so a sweep needs no second lattice and no ordering.
 */

#include "openmmlb/D3Q15.h"

namespace OpenMMLB {

/** A grid of nx*ny*nz nodes, periodic for storage, with walls on some axes. */
struct LBGrid {
    int n[3] = {1, 1, 1};
    bool walls[3] = {false, false, false};
    long long numNodes() const {
        return (long long) n[0]*n[1]*n[2];
    }
    long long index(int i, int j, int k) const {
        return ((long long) i*n[1] + j)*n[2] + k;
    }
    void coordinates(long long node, int x[3]) const {
        x[2] = (int) (node % n[2]);
        x[1] = (int) ((node/n[2]) % n[1]);
        x[0] = (int) (node/((long long) n[1]*n[2]));
    }
    /** The node at (i, j, k) + sign c_q, wrapped periodically on every axis. */
    long long neighbour(int i, int j, int k, int q, int sign) const {
        return index(wrap(i + sign*D3Q15::c[q][0], 0), wrap(j + sign*D3Q15::c[q][1], 1), wrap(k + sign*D3Q15::c[q][2], 2));
    }
    long long neighbour(long long node, int q, int sign) const {
        int x[3];
        coordinates(node, x);
        return neighbour(x[0], x[1], x[2], q, sign);
    }
    /** A coordinate at most one node outside [0, n) brought back into it. */
    int wrap(int x, int axis) const {
        return x < 0 ? x + n[axis] : (x >= n[axis] ? x - n[axis] : x);
    }
    /** Whether the link from node along c_q leaves the box through a wall. */
    bool crossesWall(long long node, int q) const {
        int x[3];
        coordinates(node, x);
        return crossesWall(x, q);
    }
    bool crossesWall(const int x[3], int q) const {
        for (int d = 0; d < 3; d++) {
            const int y = x[d] + D3Q15::c[q][d];
            if (walls[d] && (y < 0 || y >= n[d]))
                return true;
        }
        return false;
    }
};

/**
 * Where the populations of a node are, for the AA pattern. parity is that of the sweep the
 * layout refers to: the coming one for pre(), the one just done for post() and bounced().
 */
struct PopulationLayout {
    const LBGrid* grid;
    long long N;   // the stride between the arrays of two populations
    int parity;
    PopulationLayout(const LBGrid& grid, int parity, long long stride) : grid(&grid), N(stride), parity(parity) {
    }
    /** The stride for values of valueSize bytes. */
    static long long strideFor(const LBGrid& grid, int valueSize) {
        const long long page = 4096/valueSize;
        return (grid.numNodes() + page - 1)/page*page + 256/valueSize;
    }
    /**
     * Where the sweep of this parity reads population q for the row (i, j), at z = 0: the node's own
     * place in an even sweep; in an odd one the row (i, j) - c_q, the place along z then shifted by
     * -c_z (zShift), wrapped.
     */
    long long preRow(int q, int i, int j) const {
        return parity == 0 ? q*N + grid->index(i, j, 0)
                           : D3Q15::opposite(q)*N + grid->index(grid->wrap(i - D3Q15::c[q][0], 0), grid->wrap(j - D3Q15::c[q][1], 1), 0);
    }
    int zShift(int q) const {
        return parity == 0 ? 0 : D3Q15::c[q][2];
    }
    /** The pre-collision population q of node x = (i, j, k), as the sweep of this parity reads it. */
    long long pre(int q, long long x, int i, int j, int k) const {
        return preRow(q, i, j) + grid->wrap(k - zShift(q), 2);
    }
    /**
     * Where the sweep of this parity put the post-collision population q of node x = (i, j, k): where
     * it read population opposite(q) (the AA layout; even, [opp q][x]; odd, [q][x + c_q]).
     */
    long long post(int q, long long x, int i, int j, int k) const {
        return pre(D3Q15::opposite(q), x, i, j, k);
    }
    /**
     * Where a population that bounces back at the far end of the link from x along c_q must go,
     * so that the next sweep reads it as f_opp(q)(x).
     */
    long long bounced(int q, long long x, int i, int j, int k) const {
        return parity == 0 ? q*N + grid->neighbour(i, j, k, q, +1) : D3Q15::opposite(q)*N + x;
    }
    /** pre() and post() for the nodes (i, j, 0 .. nz-1) of one row, with the row's part done once
     *  (nz kept here: the Reference sweep reads every population through it). */
    struct Row {
        long long preBase[D3Q15::Q];
        int shift[D3Q15::Q], nz;
        long long pre(int q, int z) const {
            return preBase[q] + wrapZ(z - shift[q]);
        }
        long long post(int q, int z) const {
            return pre(D3Q15::opposite(q), z); // as PopulationLayout::post
        }
        int wrapZ(int z) const {
            return z < 0 ? z + nz : (z >= nz ? z - nz : z);
        }
    };
    Row row(int i, int j) const {
        Row r;
        r.nz = grid->n[2];
        for (int q = 0; q < D3Q15::Q; q++) {
            r.preBase[q] = preRow(q, i, j);
            r.shift[q] = zShift(q);
        }
        return r;
    }
    long long pre(int q, long long x) const {
        int c[3];
        grid->coordinates(x, c);
        return pre(q, x, c[0], c[1], c[2]);
    }
    long long post(int q, long long x) const {
        int c[3];
        grid->coordinates(x, c);
        return post(q, x, c[0], c[1], c[2]);
    }
    long long bounced(int q, long long x) const {
        int c[3];
        grid->coordinates(x, c);
        return bounced(q, x, c[0], c[1], c[2]);
    }
};

} // namespace OpenMMLB

#endif
