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
     * A link from a fluid node x into a sphere, with its boundary point b = x + c/2 (in the sphere's
     * periodic image) and lever arm r = b - R; post keeps the post-collision population between
     * couple() and bounceBack().
     */
    struct SphereLink {
        long long node;
        long long slot[2];
        int q;
        double point[3];
        double r[3];
        double post;
    };
    /**
     * Per sphere, the sums over its links that give the drag of eq. 14 for any centre R in O(1):
     * with weights k = 6 w_q, r0 = b - A about the anchor A (the first link's boundary point) and
     * a = r0 x c: M0 = sum k c c^T, A1 = sum k c a^T, A2 = sum k a a^T (built with the links).
     */
    struct LinkMoments {
        OpenMM::Vec3 anchor;
        Mat3 M0, A1, A2;
    };
    /** The links through the walls, with the walls' velocities (lattice units, [axis][low/high][component]). */
    void buildWalls(const LBGrid& grid, const double wallVelocity[3][2][3], long long stride);
    /** The links of every sphere, from the solid map. */
    void buildSpheres(const LBGrid& grid, const SolidMap& map, const std::vector<LBSphere>& spheres, long long stride);
    /** The links of one sphere, from the solid map. */
    void buildSphere(const LBGrid& grid, const SolidMap& map, const std::vector<LBSphere>& spheres, int sphere, long long stride);
    /** The lever arms of a sphere's links (it moved without changing its part of the map). */
    void updateLeverArms(int sphere, const LBSphere& at);
    /** Recount the sphere links (after building some of them). */
    void countSphereLinks();
    /** The drag sum k J J^T over a sphere's links (eq. 14's part linear in its twist) at centre R. */
    static void drag(const LinkMoments& moments, const double centre[3], double drag[6][6]);

    std::vector<WallLink> wall;
    std::vector<double> wallBuffer;       // the bounced values, between the read and the write pass
    std::vector<std::vector<SphereLink>> sphere; // per sphere
    std::vector<LinkMoments> moments;     // per sphere
    long long numSphereLinks = 0;
};

} // namespace OpenMMLB

#endif
