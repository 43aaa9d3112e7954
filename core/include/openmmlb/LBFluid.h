#ifndef OPENMMLB_LBFLUID_H_
#define OPENMMLB_LBFLUID_H_

/*
 * The D3Q15 BGK fluid with walls and resolved moving spheres, in lattice units: everything but
 * the platform's sweep. Both platforms run this code; the Reference platform also uses its plain
 * sweep (the readable specification), the CPU platform replaces the sweep with vectorised,
 * threaded variants.
 *
 * One LB step (Qi 2007, eq. 7, with eqs. 13-15 at solids) is
 *   moveSpheres()  the solid map at the spheres' positions after the last step: covered nodes give
 *                  their momentum to the sphere, uncovered nodes are filled with equilibrium at the
 *                  surface velocity and charge it (eq. 15);
 *   sweep()        collision with forcing at every fluid node and periodic streaming, in place;
 *   couple()       the linear response of each sphere's wrench to its velocity (eq. 14), with the
 *                  impulses of the move;
 *   (the integrator moves the bodies)
 *   bounceBack()   every link that ends in a wall or a sphere bounces back from the moving
 *                  surface (eq. 13), and the spheres take the momentum (eqs. 14, 16-17).
 * Every population is read and written through PopulationLayout (LBLattice.h).
 */

#include "openmmlb/BoundaryLinks.h"
#include "openmmlb/LBLattice.h"
#include "openmmlb/SolidMap.h"
#include <cmath>
#include <functional>
#include <iosfwd>
#include <string>
#include <vector>

namespace OpenMMLB {

class WorkerPool;

class LBFluid {
public:
    struct Parameters {
        double tau = 1.0;
        bool quadratic = true;
        /** wall velocities, lattice units: wallVelocity[axis][0 low / 1 high][component] */
        double wallVelocity[3][2][3] = {};
        /** body acceleration, lattice units */
        double acceleration[3] = {0, 0, 0};
        bool hasForce() const {
            return acceleration[0] != 0 || acceleration[1] != 0 || acceleration[2] != 0;
        }
    };
    typedef LBSphere Sphere;
    /** Force (0-2) and torque about the centre (3-5) on a sphere during one LB step, lattice units. */
    struct Wrench {
        double w[6] = {0, 0, 0, 0, 0, 0};
    };
    /** The wrench of the coming bounce-back as a linear function of the sphere's twist xi = (U, Omega):
     *  W = wrench - drag xi. */
    struct Coupling {
        double wrench[6];
        double drag[6][6];
    };
    /**
     * @param grid        the grid and which axes have walls
     * @param parameters  the fluid parameters
     * @param threads     threads for the passes over nodes and links (null: run them serially)
     * @param valueSize   bytes per stored population (sets the layout's stride)
     */
    LBFluid(const LBGrid& grid, const Parameters& parameters, WorkerPool* threads, int valueSize);
    virtual ~LBFluid();
    const LBGrid& getGrid() const {
        return grid;
    }
    const Parameters& getParameters() const {
        return params;
    }
    /** Change tau, the equilibrium, the wall velocities or the body force (not which axes have walls). */
    virtual void setParameters(const Parameters& parameters);
    long long getStepCount() const {
        return stepCount;
    }
    virtual bool isSinglePrecision() const = 0;
    /** Which sweep variant and passes a step runs, in words. */
    virtual std::string describe() const;

    // ---- spheres ----
    int getNumSpheres() const {
        return spheres.size();
    }
    const std::vector<Sphere>& getSpheres() const {
        return spheres;
    }
    /** Put the spheres where they are without covering impulses (start of a run, or moved from outside);
     *  nodes they leave get the fluid at rest. */
    void placeSpheres(const std::vector<Sphere>& newSpheres);
    /** Move the spheres to new centres (with their velocities), covering and uncovering nodes (eq. 15);
     *  the impulses are handed to the spheres by the next couple(). */
    void moveSpheres(const std::vector<Sphere>& newSpheres);
    /** Change only the velocities the fluid sees for the spheres (state set from outside). */
    void setSphereVelocities(const std::vector<Sphere>& moving);
    /** Index of the sphere a node lies in, or -1. */
    int getOwner(long long node) const {
        return solid.ownerOf(node);
    }
    /** How many nodes each sphere covers. */
    std::vector<int> solidNodeCounts() const {
        return solid.nodeCounts(spheres.size());
    }
    /** The wrench the fluid exerted on each sphere in the last step (links plus impulses). */
    const std::vector<Wrench>& getAppliedWrenches() const {
        return applied;
    }
    /** The velocity of the solid at a node inside a sphere, U + Omega x (x - R). */
    void solidVelocity(long long node, double u[3]) const;

    // ---- one LB step ----
    /** Collision and streaming of every fluid node, in place; stops if the fluid went unstable. */
    virtual void sweep() = 0;
    /** The coupling of each sphere to the post-collision populations; consumes the pending impulses. */
    virtual void couple(std::vector<Coupling>& couplings) = 0;
    /** Bounce back every wall and sphere link, the spheres moving with the given velocities; ends the step. */
    virtual void bounceBack(const std::vector<Sphere>& movingSpheres) = 0;

    // ---- state ----
    /** Density and velocity of a fluid node, u = (sum f c + F/2)/rho with F = rho a. */
    virtual void nodeMoments(long long node, double& rho, double u[3]) const = 0;
    /** Set every node to equilibrium at density 1 with velocities u (3 per node): nodeMoments() then returns u. */
    virtual void setVelocities(const std::vector<double>& u) = 0;
    /** Mass and momentum of the fluid nodes. */
    virtual void totals(double& mass, double momentum[3]) const = 0;
    /**
     * The momentum the fluid gave each wall in the last step (lattice units), forces[axis][side][component]
     * (side 0 the low wall, 1 the high one; zero on periodic axes, and until a step has bounced back
     * since the populations or spheres were last set from outside).
     */
    virtual void wallForces(double forces[3][2][3]) const = 0;
    /**
     * Per sphere, the force of its links in the last step (3 values) and their stresslet (9, row-major):
     * the symmetric, traceless first moment of the link forces about its centre (Batchelor 1970),
     * lattice units; zero when wallForces is.
     */
    virtual void sphereLinkMoments(std::vector<double>& forces, std::vector<double>& stresslets) const = 0;
    void writeState(std::ostream& stream) const;
    void readState(std::istream& stream);
protected:
    /**
     * Run body(begin, end) over contiguous ranges covering [0, count) on the threads, which take chunks
     * in turn (each body works element by element, so any split gives the same numbers); with fewer
     * than grain elements per thread, run it here on the whole range. fixedSplit: one range per thread,
     * the sweep's first share of the rows (for the first touch of the populations, which places their pages).
     */
    void forRanges(long long count, const std::function<void(long long begin, long long end)>& body,
                   long long grain = 4096, bool fixedSplit = false) const;
    /** Whether a sweep over the whole grid is worth the threads. */
    bool threadedSweep() const {
        return numThreads() > 1 && grid.numNodes() >= 16384;
    }
    int numThreads() const;
    /** Set a node to equilibrium at density rho and equilibrium velocity u (pre-collision layout). */
    virtual void setNodeEquilibrium(long long node, double rho, const double u[3]) = 0;
    virtual void writePopulations(std::ostream& stream) const = 0;
    virtual void readPopulations(std::istream& stream) = 0;
    /**
     * Eq. 15 at the nodes a move turns from fluid to solid or back (ascending; their owners before
     * and after are the solid map's ownerOf and proposedOwner, not yet committed), the spheres going
     * to newSpheres: each node's impulse on the sphere that pays it (with impulses; without, a
     * placement, uncovered nodes get the fluid at rest). Each reads only its own populations and those
     * of neighbours fluid before and after, and writes only its own, so they run in any order. Here on
     * the host's populations; a platform whose populations live elsewhere does it there.
     */
    virtual void coverAndUncover(const std::vector<long long>& nodes, const std::vector<Sphere>& newSpheres, bool impulses,
                                 std::vector<Wrench>& impulse);
    /**
     * The sphere links after the map changed (committed): at the changed nodes (ascending: every node
     * whose owner changed), or all afresh (all: placement, a checkpoint). Here the core's BoundaryLinks
     * on the host; a platform that keeps the links elsewhere builds them there (those of the spheres
     * in linksChanged, unless all) and sets links.moments.
     */
    virtual void linkSpheres(bool all, const std::vector<long long>& changed);
    /** Whether linkSpheres() needs the per-sphere changed nodes (found before the commit, on the host). */
    virtual bool relinksOnHost() const {
        return true;
    }
    /**
     * The per-sphere parts of couple() and bounceBack() around their sums over the links, which a
     * platform computes where its populations are. couple(): startCoupling(), then with F = sum e c
     * and T_A = sum e arm over a sphere's links (e = exchangedMomentum at rest, arms about the anchor
     * A), finishCoupling gives its wrench about the centre, with the pending impulses of the last
     * move, and its drag; then consumePending(). bounceBack(): setBounceVelocities(), then per sphere
     * the surface velocity V at its anchor (c.U_b = c.V + Omega.arm) for the links' eq. 13, and
     * finishBounce adds the exchange of eq. 14 at U_b to the sphere's wrench: the wrench at rest less
     * the drag times the sphere's twist, which equals the links' sum of 2 c (g* - 3 w c.U_b) (the same terms, grouped)
     * (and in single precision the stored values' rounding, the sums roundF and roundT over the links).
     */
    void startCoupling(std::vector<Coupling>& couplings);
    void finishCoupling(int sphere, const double F[3], const double T[3], Coupling& coupling);
    void consumePending();
    void setBounceVelocities(const std::vector<Sphere>& movingSpheres);
    void anchorVelocity(int sphere, double V[3]) const;
    void finishBounce(int sphere, const double roundF[3], const double roundT[3]);
    /** From sums over a sphere's links about its anchor A (F, T_A) the wrench about its centre R. */
    void aboutCentre(int sphere, const double F[3], const double T[3], double wrench[6]) const;
    /** A - R. */
    void centreToAnchor(int sphere, double r[3]) const;
    /** Throw the error of an unstable fluid at a node. */
    void stopUnstable(long long node, double rho, double speed) const;
    int parity() const {
        return (int) (stepCount & 1);
    }
    /** The layout of the populations for a parity (that of the coming sweep, unless stated). */
    PopulationLayout layout(int parity) const {
        return PopulationLayout(grid, parity, stride);
    }
    LBGrid grid;
    long long stride;
    Parameters params;
    long long stepCount;
    WorkerPool* threads;
    std::vector<Sphere> spheres;
    SolidMap solid;                       // which nodes the spheres cover
    BoundaryLinks links;                  // the wall and sphere links
    std::vector<Wrench> pending, applied;
    /** Whether every link's bounced population of the last step is still in place (wallForces and
     *  sphereLinkMoments read them): set by bounceBack, cleared by anything that rewrites populations
     *  or links from outside (setVelocities, placeSpheres). */
    bool bouncedInPlace = false;
    std::vector<Sphere> bounceVelocities; // the spheres as the last bounce-back saw them
    std::vector<Coupling> atRest;         // per sphere, the last couple()'s wrench at rest (no impulses) and drag
    std::vector<char> linksChanged;       // per sphere, whether the last move can have changed its links (where !relinksOnHost())
private:
    std::vector<long long> changes;                   // the nodes whose owner a move changes
    std::vector<long long> turned;                    // those that turn from fluid to solid or back
    std::vector<Wrench> turnedImpulse;                // and their impulses (eq. 15)
    std::vector<std::vector<long long>> changedNodes; // per sphere, those that change its links
    /** The spheres at new positions: the solid map, eq. 15 at the nodes that change (with impulses
     *  unless placing) and the links. */
    void updateSpheres(const std::vector<Sphere>& newSpheres, bool impulses);
    /** Eq. 15 at one node whose owner changes from before to after (-1: fluid): its impulse on the sphere. */
    void coverOrUncover(long long node, int before, int after, const std::vector<Sphere>& newSpheres, bool impulses,
                        Wrench& impulse);
    double nodeDensity(long long node) const;
};

/**
 * The populations of one precision, with the plain sweep that is the readable specification of
 * the scheme: one node at a time, D3Q15.h's formulas, every location from PopulationLayout.
 */
template <class Real>
class LBFluidT : public LBFluid {
public:
    LBFluidT(const LBGrid& grid, const Parameters& parameters, WorkerPool* threads);
    ~LBFluidT();
    bool isSinglePrecision() const {
        return sizeof(Real) == sizeof(float);
    }
    void sweep();
    void couple(std::vector<Coupling>& couplings);
    void bounceBack(const std::vector<Sphere>& movingSpheres);
    void nodeMoments(long long node, double& rho, double u[3]) const;
    void setVelocities(const std::vector<double>& u);
    void totals(double& mass, double momentum[3]) const;
    void wallForces(double forces[3][2][3]) const;
    void sphereLinkMoments(std::vector<double>& forces, std::vector<double>& stresslets) const;
protected:
    void setNodeEquilibrium(long long node, double rho, const double u[3]);
    void writePopulations(std::ostream& stream) const;
    void readPopulations(std::istream& stream);
    /** The two parts of bounceBack(): the wall links, then the sphere links (eqs. 13-14, 16-17). */
    virtual void bounceWalls();
    void bounceSpheres(const std::vector<Sphere>& movingSpheres);
    /** 15 arrays of zero-centred populations, g[q*stride + node] (64-byte aligned). */
    Real* g;
};

} // namespace OpenMMLB

#endif
