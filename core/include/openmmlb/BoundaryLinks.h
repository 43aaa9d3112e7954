#ifndef OPENMMLB_BOUNDARYLINKS_H_
#define OPENMMLB_BOUNDARYLINKS_H_

/*
 * The links of the fluid's boundaries: every lattice link from a fluid node into a wall or into a
 * sphere, where a population bounces back from the moving surface (eq. 13) and gives the solid
 * its momentum (eq. 14), with each sphere's link sums for the drag linear in its twist.
 */

#include "openmmlb/SolidMap.h"
#include "openmmlb/SmallMatrix.h"
#include <vector>

namespace OpenMMLB {

class BoundaryLinks {
public:
    /** A link from a fluid node into a wall: bounces with the constant shift 6 w c.U_wall. */
    struct WallLink {
        long long node;
        long long slot[2];   // where the post-collision population is after an even sweep, and where it goes
        double shift;
        int q;
        unsigned char walls; // the walls it crosses: bit 2 axis + side (side 0 low, 1 high)
    };
    /**
     * A link from a fluid node x into a solid node y = x + c_q of a sphere, with its boundary point
     * b = x + c/2 in the periodic image of the lattice nearest the sphere's centre R (half-integers,
     * exact; the lever arm is r = b - R); arm = (b - A) x c_q about the anchor A of the sphere's
     * LinkMoments (half-integers, exact), from which the passes get r x c_q = arm - (R - A) x c_q
     * (the passes read them as HotLink records). A sphere's links
     * are ordered by (y, q), whichever way they were built.
     */
    struct SphereLink {
        long long node;      // x
        long long inside;    // y
        long long slot[2];
        int q;
        double point[3];
        double arm[3];
        bool operator<(const SphereLink& other) const {
            return inside < other.inside || (inside == other.inside && q < other.q);
        }
        /** The lever arm r = b - R about a sphere's centre. */
        void leverArm(const LBSphere& at, double r[3]) const {
            for (int d = 0; d < 3; d++)
                r[d] = point[d] - at.centre[d];
        }
    };
    /**
     * What the coupling and the bounce-back read of a sphere link, 32 bytes (the passes stream them while
     * each waits on a scattered population): its two places, its arm (half-integers, exact in float) and q.
     */
    struct HotLink {
        long long slot[2];
        float arm[3];
        int q;
    };
    /**
     * Per sphere, the sums over its links that give the drag of eq. 14 for any centre R in O(1):
     * with weights k = 6 w_q, r0 = b - A about the anchor A (the first link's boundary point) and
     * a = r0 x c (the link's arm): M0 = sum k c c^T, A1 = sum k c a^T, A2 = sum k a a^T. The sums
     * without k are kept per speed |c|^2 = 1, 3 (cc, ca, aa): their terms are multiples of 1/4, so
     * they are exact, links can be added and taken away in any order, and the moments depend on
     * the set of links only.
     */
    struct LinkMoments {
        OpenMM::Vec3 anchor;
        Mat3 M0, A1, A2;
        Mat3 cc[2], ca[2], aa[2];
    };
    /**
     * Two wall links that swap places through the periodic storage: b's places are a's the other way
     * round, so in either parity each reads where the other writes and nothing else touches the two
     * places; one pass can read both populations and write both (the same numbers as reading every
     * link, then writing).
     */
    struct WallPair {
        long long slot[2];    // a's places after an even sweep: where its population is, where it goes
        double shift[2];      // a's and b's wall shifts
        long long node[2];    // a's and b's fluid nodes
    };
    /** The links through the walls, with the walls' velocities (lattice units, [axis][low/high][component]). */
    void buildWalls(const LBGrid& grid, const double wallVelocity[3][2][3], long long stride);
    /** The links of every sphere, from the solid map. */
    void buildSpheres(const LBGrid& grid, const SolidMap& map, const std::vector<LBSphere>& spheres, long long stride);
    /** The links of one sphere, from the solid map. */
    void buildSphere(const LBGrid& grid, const SolidMap& map, const std::vector<LBSphere>& spheres, int sphere, long long stride);
    /**
     * Per sphere, the nodes among the candidates of a move (SolidMap::propose, before commit; any
     * order) whose change of owner can change its links: its own, gained or lost, and those next to
     * it that turn from fluid to solid or back (their links into it go or come); each list
     * ascending, no repeats.
     */
    static void changedNodes(const LBGrid& grid, const SolidMap& map, const std::vector<long long>& candidates, int numSpheres,
                             std::vector<std::vector<long long>>& changed);
    /** Per sphere, whether a move's changes of owner (before commit, any order) can change its links (changedNodes, as flags). */
    static void changedSpheres(const LBGrid& grid, const SolidMap& map, const std::vector<long long>& candidates, int numSpheres,
                               std::vector<char>& changed);
    /**
     * The links of one sphere after the owners of some nodes changed (changed: ascending, no
     * repeats; every node whose owner changed and that is or was in this sphere or next to it):
     * the links at those nodes go, the links the map now has there come; the same links, in the
     * same order, as buildSphere() gives.
     */
    void relinkSphere(const LBGrid& grid, const SolidMap& map, const std::vector<LBSphere>& spheres, int sphere, long long stride,
                      const std::vector<long long>& changed);
    /** Recount the sphere links (after building some of them). */
    void countSphereLinks();
    /** The drag sum k J J^T over a sphere's links (eq. 14's part linear in its twist) at centre R. */
    static void drag(const LinkMoments& moments, const double centre[3], double drag[6][6]);
    /** The periodic image of the lattice nearest a sphere: its centre on the grid, and grid -> image shift. */
    struct Image {
        double centre[3], shift[3];
    };
    static Image imageOf(const LBGrid& grid, const SolidMap& map, const LBSphere& sphere);
private:
    /** wallPairs from wall (every wall link has a partner). */
    void pairWalls();
    /** The link from fluid node x (coordinates) into inside along c_q. */
    static SphereLink makeLink(const LBGrid& grid, const PopulationLayout& even, const Image& image, const int x[3], long long node,
                               long long inside, int q);
    /** The links into the solid node inside (coordinates y) from its fluid neighbours. */
    static void addLinksInto(const LBGrid& grid, const SolidMap& map, const PopulationLayout& even, const Image& image, const int y[3],
                             long long inside, std::vector<SphereLink>& links);
    /** A link's arm (b - A) x c about the anchor A. */
    static void setArm(SphereLink& link, const OpenMM::Vec3& anchor);
    /** Every link's arm and the sums, afresh (anchor: the first link). */
    void sumMoments(int sphere);
    /** Add (sign 1) or take away (-1) a link's terms of the exact sums. */
    static void addTerms(LinkMoments& m, const SphereLink& link, double sign);
public:
    /** The moments M0, A1, A2 from the exact sums (cc, ca, aa). */
    static void weigh(LinkMoments& m);

    std::vector<WallLink> wall;
    std::vector<double> wallBuffer;       // the bounced values, between the read and the write pass
    std::vector<WallPair> wallPairs;      // the wall links in pairs, in the order of their places (for the fast passes)
    std::vector<std::vector<SphereLink>> sphere; // per sphere
    std::vector<LinkMoments> moments;     // per sphere
    std::vector<std::vector<HotLink>> hot;  // per sphere, its links as HotLink records, in their order (made with them)
    // per sphere, its links' post-collision populations, written by couple() and read by the bounce-back
    // that follows it (no move comes between them; a relink leaves stale values until the next couple())
    std::vector<std::vector<double>> posts;
private:
    /** A sphere's HotLink records from its links (while they are in the cache), and room for its posts. */
    void makeHot(int s);
public:
    long long numSphereLinks = 0;
};

} // namespace OpenMMLB

#endif
