#ifndef OPENMMLB_FIBREFORCES_H_
#define OPENMMLB_FIBREFORCES_H_

#include <string>

namespace OpenMMLB {

/**
 * The energies of the forces that hold a fibre together and keep bodies apart, as expressions of
 * OpenMM's custom forces. FibreBuilder (Python) builds its forces from them; C++ programs can too.
 * Energies are in kJ/mol, lengths in nm.
 */
class FibreForces {
public:
    /**
     * Bending at a joint of three consecutive spheres (Qi 2007, eqs. 2-5, the exact gradient):
     * (kb/2)(theta - theta0)^2 with kb = EI/D (kJ/mol) and theta the angle between the two bonds, for a
     * CustomCompoundBondForce of 3 particles with the per-bond parameter kb, and theta0 (rad) if
     * withRestAngle. It is smooth and free of NaN at an exactly straight joint.
     */
    static std::string bendingEnergy(bool withRestAngle);
    /**
     * The short-range repulsion of eq. 18 between two spheres, K exp[-H (r - D)/D] for r >= D and K
     * inside, D the sum of the radii, for a CustomNonbondedForce with the per-particle parameters
     * radius (nm) and on (1 for a sphere, 0 for any other particle) and the global parameters
     * lb_repulsion_K (kJ/mol/nm) and lb_repulsion_H.
     */
    static std::string repulsionEnergy();
    /**
     * The same law against the two walls of an axis at 0 and length, with D = 2 radius, for a
     * CustomExternalForce with the per-particle parameters radius and on.
     *
     * @param axis    0 (x), 1 (y) or 2 (z)
     * @param length  the box length along the axis, nm
     */
    static std::string wallEnergy(int axis, double length);
    /** The gap, in units of D, at which the repulsion has fallen to K e^-14 (about 1e-6 K). */
    static double repulsionRange() {
        return 1.4;
    }
};

} // namespace OpenMMLB

#endif
