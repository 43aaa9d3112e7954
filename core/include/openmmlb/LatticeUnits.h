#ifndef OPENMMLB_LATTICEUNITS_H_
#define OPENMMLB_LATTICEUNITS_H_

/*
 * Conversion between OpenMM units (nm, ps, amu; forces in kJ/mol/nm = amu nm/ps^2) and lattice
 * units (spacing dx = 1, step dt = 1, reference density rho0 = 1). The one place where scales live.
 */

namespace OpenMMLB {

class LatticeUnits {
public:
    LatticeUnits() : dx(1), dt(1), rho0(1) {}
    /**
     * @param spacing  lattice spacing dx, in nm
     * @param step     LB step dt, in ps
     * @param density  reference fluid density rho0, in amu/nm^3
     */
    LatticeUnits(double spacing, double step, double density) : dx(spacing), dt(step), rho0(density) {}
    double spacing() const {return dx;}
    double step() const {return dt;}
    double density() const {return rho0;}
    /** velocity: nm/ps per lattice unit */
    double velocity() const {return dx/dt;}
    /** acceleration: nm/ps^2 per lattice unit */
    double acceleration() const {return dx/(dt*dt);}
    /** kinematic viscosity: nm^2/ps per lattice unit */
    double viscosity() const {return dx*dx/dt;}
    /** mass: amu per lattice unit (one node at reference density) */
    double mass() const {return rho0*dx*dx*dx;}
    /** momentum: amu nm/ps per lattice unit */
    double momentum() const {return mass()*velocity();}
    /** force: kJ/mol/nm per lattice unit */
    double force() const {return momentum()/dt;}
private:
    double dx, dt, rho0;
};

} // namespace OpenMMLB

#endif
