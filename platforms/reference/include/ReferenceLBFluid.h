#ifndef OPENMMLB_REFERENCELBFLUID_H_
#define OPENMMLB_REFERENCELBFLUID_H_

#include <iosfwd>
#include <vector>

namespace OpenMMLB {

/**
 * The D3Q15 BGK fluid in lattice units, written as the readable specification: double precision,
 * plain loops, one step = collide() then stream() (Qi 2007, eq. 7).
 *
 * Node (i, j, k) has index (i*ny + j)*nz + k; population q of a node is f[q*numNodes + node].
 * The populations stored between steps are the pre-collision ones, f(x, t).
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
    /** One LB step: collision (with forcing) at every node, then streaming with wall bounce-back. */
    void step();
    /** Density and velocity of a node, u = (sum f c + F/2)/rho with F = rho a. */
    void nodeMoments(long long node, double& rho, double u[3]) const;
    /**
     * Set every node to equilibrium at density rho with velocities u (3 per node, lattice units):
     * the populations get the moments rho and rho u - F/2, so that nodeMoments() returns u.
     */
    void setEquilibrium(double rho, const std::vector<double>& u);
    void writeState(std::ostream& stream) const;
    void readState(std::istream& stream);
private:
    long long nodeIndex(int i, int j, int k) const {
        return ((long long) i*n[1] + j)*n[2] + k;
    }
    double& pop(std::vector<double>& g, int q, long long node) const {
        return g[q*numNodes + node];
    }
    double pop(const std::vector<double>& g, int q, long long node) const {
        return g[q*numNodes + node];
    }
    void collide();
    void stream();
    void stopUnstable(long long node, double rho, const double u[3]) const;
    int n[3];
    long long numNodes;
    long long stepCount;
    Parameters params;
    std::vector<double> f, fNext;
};

} // namespace OpenMMLB

#endif
