#ifndef OPENMMLB_LBFLUIDFORCE_H_
#define OPENMMLB_LBFLUIDFORCE_H_

#include "openmm/Context.h"
#include "openmm/Force.h"
#include "openmm/Vec3.h"
#include <iosfwd>
#include <string>
#include <vector>

namespace OpenMMLB {

class CalcLBFluidForceKernel;

/**
 * A lattice-Boltzmann fluid (D3Q15, single-relaxation-time BGK; Qi 2007, eqs. 7-12) that fills the
 * periodic box of the System.
 *
 * The fluid lives on a grid of nx*ny*nz nodes with spacing dx. Node (i, j, k) sits at
 * ((i+1/2)dx, (j+1/2)dx, (k+1/2)dx), so the fluid box is [0, n dx) on each axis. Every axis is
 * periodic unless walls are set on it with setWalls(). The System's default periodic box must equal
 * the fluid box.
 *
 * The fluid advances by exactly one LB step per step of a FibreIntegrator, whose step size is the LB
 * step dt. The relaxation time follows at Context creation from tau = 1/2 + 3 nu dt/dx^2.
 * Computing forces outside of stepping (State queries, reporters) never advances the fluid.
 *
 * Units at this interface are OpenMM's: nm, ps, amu (forces in kJ/mol/nm). In Python every argument
 * with a unit also takes an openmm.unit Quantity of a compatible unit (1 g/cm^3 becomes 602.2
 * amu/nm^3), and one of another dimension is a TypeError. The fluid's populations are part of the
 * Context's state and are kept by Context::createCheckpoint() and loadCheckpoint().
 *
 * What updateParametersInContext() copies into an existing Context: the viscosity, the equilibrium
 * form, the wall velocities and the body acceleration. The grid, the spacing, the density, which
 * axes have walls and the spheres are fixed when the Context is created.
 */
class LBFluidForce : public OpenMM::Force {
public:
    /** The form of the equilibrium distribution. */
    enum EquilibriumType {
        /** eq. 8 with its quadratic terms: Navier-Stokes (finite Reynolds number) */
        Quadratic = 0,
        /** only the part linear in u: unsteady Stokes flow (Reynolds number R = 0) */
        Linear = 1
    };
    /** The precision in which the populations are stored. */
    enum Precision {
        /** double precision (the default): 120 bytes per node */
        Double = 0,
        /** single precision: 60 bytes per node, half the memory traffic; the populations are stored
         *  relative to the fluid at rest (f - w rho0), which keeps their significant digits */
        Single = 1
    };
    /**
     * Create a fluid grid.
     *
     * @param nx       number of nodes along x (at least 1)
     * @param ny       number of nodes along y (at least 1)
     * @param nz       number of nodes along z (at least 1)
     * @param spacing  the lattice spacing dx, measured in nm
     */
    LBFluidForce(int nx, int ny, int nz, double spacing);
    /**
     * Get the number of nodes along each axis.
     *
     * @param[out] nx  number of nodes along x
     * @param[out] ny  number of nodes along y
     * @param[out] nz  number of nodes along z
     */
    void getGridSize(int& nx, int& ny, int& nz) const;
    /** Get the total number of nodes nx*ny*nz. */
    long long getNumNodes() const;
    /** Get the lattice spacing dx, measured in nm. */
    double getSpacing() const;
    /** Get the kinematic viscosity, measured in nm^2/ps. */
    double getViscosity() const;
    /**
     * Set the kinematic viscosity nu (default 0.893 nm^2/ps, water at 25 C).
     *
     * @param viscosity  the kinematic viscosity, measured in nm^2/ps (positive)
     */
    void setViscosity(double viscosity);
    /**
     * Get the relaxation time tau = 1/2 + 3 nu dt/dx^2 (eq. 12) the fluid would have with an LB step
     * dt (the FibreIntegrator's step size); an error if it is below the smallest allowed, 0.51.
     *
     * @param stepSize  the LB step dt, measured in ps
     */
    double getRelaxationTime(double stepSize) const;
    /** Get the fluid density, measured in amu/nm^3. */
    double getDensity() const;
    /**
     * Set the fluid density rho (default 602.2 amu/nm^3, water). It is the density the fluid starts
     * with and the density unit of the lattice.
     *
     * @param density  the density, measured in amu/nm^3 (positive)
     */
    void setDensity(double density);
    /** Get the form of the equilibrium distribution. */
    EquilibriumType getEquilibrium() const;
    /**
     * Choose the equilibrium distribution: Quadratic (default; eq. 8) or Linear (Stokes runs, R = 0).
     */
    void setEquilibrium(EquilibriumType type);
    /** Get the precision in which the populations are stored. */
    Precision getPrecision() const;
    /**
     * Choose the precision in which the populations are stored: Double (default) or Single. Single
     * halves the memory and the memory traffic of a step; its errors are those of float storage of
     * the deviation from rest (about 1e-7 relative to the flow), e.g. a Couette profile to 1e-5 of
     * the wall speed. On the CPU platform the arithmetic is done in the storage precision, on the
     * Reference platform always in double.
     */
    void setPrecision(Precision precision);
    /**
     * Put no-slip planar walls at 0 and n dx on an axis (half-way bounce-back), each moving
     * tangentially with its own velocity (e.g. opposite velocities give Couette flow).
     *
     * @param axis          0 (x), 1 (y) or 2 (z)
     * @param lowVelocity   velocity of the wall at 0, measured in nm/ps; its component along axis must be 0
     * @param highVelocity  velocity of the wall at n dx, measured in nm/ps; its component along axis must be 0
     */
    void setWalls(int axis, const OpenMM::Vec3& lowVelocity, const OpenMM::Vec3& highVelocity);
    /**
     * Make an axis periodic again (remove its walls).
     *
     * @param axis  0 (x), 1 (y) or 2 (z)
     */
    void removeWalls(int axis);
    /**
     * Get whether an axis has walls.
     *
     * @param axis  0 (x), 1 (y) or 2 (z)
     */
    bool hasWalls(int axis) const;
    /**
     * Get the wall velocities on an axis (zero if it has no walls).
     *
     * @param axis               0 (x), 1 (y) or 2 (z)
     * @param[out] lowVelocity   velocity of the wall at 0, measured in nm/ps
     * @param[out] highVelocity  velocity of the wall at n dx, measured in nm/ps
     */
    void getWallVelocities(int axis, OpenMM::Vec3& lowVelocity, OpenMM::Vec3& highVelocity) const;
    /** Get the uniform acceleration of the fluid, measured in nm/ps^2. */
    OpenMM::Vec3 getBodyAcceleration() const;
    /**
     * Set a uniform acceleration of the fluid (a pressure gradient, grad p = -rho a). It enters with
     * Guo's second-order forcing scheme, and the fluid velocity is defined to match,
     * u = (sum_q f_q c_q + rho a dt/2)/rho.
     *
     * @param acceleration  the acceleration, measured in nm/ps^2
     */
    void setBodyAcceleration(const OpenMM::Vec3& acceleration);
    /**
     * Make a particle a solid sphere in the fluid (Qi 2007, section 2.2). Nodes whose centres lie
     * strictly inside it carry no fluid; each link from a fluid node into it bounces back with the
     * moving-boundary term (eq. 13), and the momentum exchanged (eqs. 14-17, with the covering and
     * uncovering terms of eq. 15) is the hydrodynamic force and torque on it. The force appears in the
     * State's forces; the torque goes to the FibreIntegrator, which also turns the sphere. A massless
     * particle made a sphere is a fixed obstacle.
     *
     * @param particle  the index of the particle in the System
     * @param radius    the sphere radius, measured in nm (positive)
     * @return the index of the sphere
     */
    int addSphere(int particle, double radius);
    /** Get the number of spheres. */
    int getNumSpheres() const;
    /**
     * Get the parameters of a sphere.
     *
     * @param index          the index of the sphere
     * @param[out] particle  the particle it belongs to
     * @param[out] radius    its radius, measured in nm
     */
    void getSphereParameters(int index, int& particle, double& radius) const;
    /**
     * Get the hydrodynamic torque of the last step on every sphere, measured in kJ/mol, in the
     * order the spheres were added.
     */
    void getSphereTorques(OpenMM::Context& context, std::vector<OpenMM::Vec3>& torques) const;
    /**
     * Get the force the fluid exerted on each wall in the last step, measured in kJ/mol/nm, from the
     * momentum exchanged through the wall's links: forces[2*axis + side], side 0 the wall at the low
     * end of the axis, 1 the one at the high end; zero on periodic axes, and before the first step
     * and after the fluid or the spheres were set from outside (setVelocityField, setPositions) until
     * the next step.
     * The normal component is the part beyond the fluid's reference pressure rho c_s^2 (the pressure of
     * the fluid at rest), which pushes on both walls alike. A link through an edge or a corner of the
     * box gives each wall it crosses an equal share.
     */
    void getWallForces(OpenMM::Context& context, std::vector<OpenMM::Vec3>& forces) const;
    /**
     * Get the stresslet of every sphere in the last step, measured in kJ/mol: the symmetric, traceless
     * first moment of the forces of its links about its centre (Batchelor 1970),
     * S_ij = sum over links of (r_i F_j + r_j F_i)/2 - (1/3) delta_ij r.F, r the lever arm of a link's
     * boundary point; 9 values per sphere, row-major, in the order the spheres were added. linkForces
     * gets the sum of each sphere's link forces (kJ/mol/nm), the force the stresslet goes with (the
     * sphere's whole hydrodynamic force less the impulses of covering and uncovering nodes).
     */
    void getParticleStresslets(OpenMM::Context& context, std::vector<double>& stresslets, std::vector<OpenMM::Vec3>& linkForces) const;
    /**
     * Get the fluid velocity at every node, measured in nm/ps. Node (i, j, k) is element
     * (i*ny + j)*nz + k. A node inside a sphere reports the sphere's velocity there.
     */
    void getVelocityField(OpenMM::Context& context, std::vector<OpenMM::Vec3>& velocities) const;
    /**
     * Get the fluid density at every node, measured in amu/nm^3, ordered as in getVelocityField().
     * Nodes inside spheres carry no fluid and report 0.
     */
    void getDensityField(OpenMM::Context& context, std::vector<double>& densities) const;
    /**
     * Get, for every node, the index of the sphere it lies in, or -1 for a fluid node
     * (ordered as in getVelocityField()).
     */
    void getSolidField(OpenMM::Context& context, std::vector<int>& owners) const;
    /**
     * Set every node to the equilibrium populations at the fluid's density and the given velocities,
     * measured in nm/ps and ordered as in getVelocityField() (for example, a Couette cell on its
     * linear profile).
     */
    void setVelocityField(OpenMM::Context& context, const std::vector<OpenMM::Vec3>& velocities);
    /**
     * Write the fluid's state in a Context (populations, step count, the spheres' solid map, spins and
     * pending impulses) in a form loadFluidState() reads on any platform. Context::createCheckpoint()
     * holds the same, but OpenMM loads a checkpoint only on the platform that wrote it: to move a run
     * to another platform, take this with the State's positions and velocities (and the
     * FibreIntegrator's angular velocities).
     */
    void createFluidState(OpenMM::Context& context, std::ostream& stream) const;
    /**
     * Set the fluid's state in a Context from createFluidState(), written on any platform for a fluid
     * of the same grid, precision and spheres.
     */
    void loadFluidState(OpenMM::Context& context, std::istream& stream);
    /**
     * Describe the kernel variant a step of this Context runs: the platform, the equilibrium, the
     * forcing, the precision, the walls and the solids (each scene gets the leanest variant it needs).
     */
    std::string getKernelVariant(OpenMM::Context& context) const;
    /** Get the total mass of the fluid (fluid nodes only), measured in amu. */
    double getTotalMass(OpenMM::Context& context) const;
    /** Get the total momentum of the fluid, measured in amu nm/ps. */
    OpenMM::Vec3 getTotalMomentum(OpenMM::Context& context) const;
    /**
     * Copy the viscosity, equilibrium form, wall velocities and body acceleration into a Context.
     * Changing the grid, the spacing, the density or which axes have walls needs a new Context.
     */
    void updateParametersInContext(OpenMM::Context& context);
    /** The fluid is periodic on every axis without walls. */
    bool usesPeriodicBoundaryConditions() const {
        return true;
    }
protected:
    OpenMM::ForceImpl* createImpl() const;
private:
    static void checkAxis(const char* method, int axis);
    CalcLBFluidForceKernel& fluidKernel(OpenMM::Context& context) const;
    int nx, ny, nz;
    double spacing, viscosity, density;
    EquilibriumType equilibrium;
    Precision precision;
    bool walls[3];
    OpenMM::Vec3 wallLow[3], wallHigh[3];
    OpenMM::Vec3 bodyAcceleration;
    std::vector<int> sphereParticles;
    std::vector<double> sphereRadii;
};

} // namespace OpenMMLB

#endif
