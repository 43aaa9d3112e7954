#ifndef OPENMMLB_REFERENCELBFLUID_H_
#define OPENMMLB_REFERENCELBFLUID_H_

#include <iosfwd>
#include <vector>

namespace OpenMMLB {

/**
 * The D3Q15 BGK fluid with resolved moving spheres, in lattice units, written as the readable
 * specification: double precision, plain loops, one function per step of the scheme.
 *
 * Node (i, j, k) has index (i*ny + j)*nz + k and lattice coordinates (i, j, k); population q of a
 * node is f[q*numNodes + node]. The populations stored between steps are the pre-collision ones.
 * One LB step (Qi 2007, eq. 7, with eqs. 13-15 at spheres) is
 *   moveSpheres()  the solid map at the spheres' new positions: covered nodes give their momentum
 *                  to the sphere, uncovered nodes are filled with equilibrium at the surface velocity
 *                  and charge it (eq. 15),
 *   collide()      BGK with forcing at every fluid node,
 *   couple()       the linear response of each sphere's wrench to its velocity (eq. 14), including
 *                  the impulses of moveSpheres(),
 *   stream()       propagation, half-way bounce-back at walls and at spheres (eq. 13).
 */
class ReferenceLBFluid {
public:
    struct Parameters {
        double tau = 1.0;
        bool quadratic = true;
        bool walls[3] = {false, false, false};
        /** wall velocities, lattice units: wallVelocity[axis][0 low / 1 high][component] */
        double wallVelocity[3][2][3] = {};
        /** body acceleration, lattice units */
        double acceleration[3] = {0, 0, 0};
    };
    /** A sphere in lattice units: centre in lattice coordinates (node i sits at i). */
    struct Sphere {
        double centre[3] = {0, 0, 0};
        double radius = 0;
        double velocity[3] = {0, 0, 0};
        double angularVelocity[3] = {0, 0, 0};
    };
    /** Wrench on a sphere in lattice units: force (0-2) and torque about its centre (3-5), per LB step. */
    struct Wrench {
        double w[6] = {0, 0, 0, 0, 0, 0};
    };
    /** W = wrench - drag (U, Omega) for the coming stream() (lattice units). */
    struct Coupling {
        double wrench[6];
        double drag[6][6];
    };
    ReferenceLBFluid(int nx, int ny, int nz, const Parameters& parameters);
    void setParameters(const Parameters& parameters);
    const Parameters& getParameters() const {
        return params;
    }
    long long getNumNodes() const {
        return numNodes;
    }
    long long getStepCount() const {
        return stepCount;
    }
    int getNumSpheres() const {
        return spheres.size();
    }
    /** Set the spheres and build the solid map from scratch, without impulses (start of a run). */
    void placeSpheres(const std::vector<Sphere>& spheres);
    const std::vector<Sphere>& getSpheres() const {
        return spheres;
    }
    /** Index of the sphere a node lies in, or -1. */
    int getOwner(long long node) const {
        return owner.empty() ? -1 : owner[node];
    }
    void collide();
    /** The coupling of each sphere to the post-collision populations; consumes the pending impulses. */
    void couple(std::vector<Coupling>& couplings);
    /** Stream with bounce-back; spheres move with the given velocities (lattice units). */
    void stream(const std::vector<Sphere>& movingSpheres);
    /** Move the spheres to new centres (velocities as given), covering and uncovering nodes; the impulses wait for couple(). */
    void moveSpheres(const std::vector<Sphere>& newSpheres);
    /** The wrench the fluid exerted on each sphere in the last step (links plus impulses). */
    const std::vector<Wrench>& getAppliedWrenches() const {
        return applied;
    }
    /** Density and velocity of a fluid node, u = (sum f c + F/2)/rho with F = rho a. */
    void nodeMoments(long long node, double& rho, double u[3]) const;
    /** The velocity of the solid at a node inside a sphere, U + Omega x (x - R). */
    void solidVelocity(long long node, double u[3]) const;
    /**
     * Set every node to equilibrium at density rho with velocities u (3 per node, lattice units):
     * the populations get the moments rho and rho u - F/2, so that nodeMoments() returns u.
     */
    void setEquilibrium(double rho, const std::vector<double>& u);
    void writeState(std::ostream& stream) const;
    void readState(std::istream& stream);
private:
    /** A link from a fluid node into a sphere, with its lever arm r = (x + c/2) - R. */
    struct Link {
        long long node;
        int q;
        int sphere;
        double r[3];
    };
    long long nodeIndex(int i, int j, int k) const {
        return ((long long) i*n[1] + j)*n[2] + k;
    }
    void nodeCoordinates(long long node, int x[3]) const;
    /** The node at x + sign c_q (periodic wrap); false if that lies beyond a wall. */
    bool neighbour(const int x[3], int q, int sign, long long& node) const;
    double& pop(std::vector<double>& g, int q, long long node) const {
        return g[q*numNodes + node];
    }
    double pop(const std::vector<double>& g, int q, long long node) const {
        return g[q*numNodes + node];
    }
    double nodeDensity(long long node) const;
    /** Displacement x - R along one axis, by minimum image on periodic axes. */
    double separation(int axis, double x, double R) const;
    /** The solid map of a set of spheres (owner per node, -1 for fluid). */
    void buildOwners(const std::vector<Sphere>& s, std::vector<int>& map) const;
    void buildLinks();
    void stopUnstable(long long node, double rho, const double u[3]) const;
    int n[3];
    long long numNodes;
    long long stepCount;
    Parameters params;
    std::vector<double> f, fNext;
    std::vector<Sphere> spheres;
    std::vector<int> owner; // per node; empty (all fluid) when there are no spheres
    std::vector<Link> links;
    std::vector<Wrench> pending, applied;
};

} // namespace OpenMMLB

#endif
