#ifndef OPENMMLB_FIBREDYNAMICS_H_
#define OPENMMLB_FIBREDYNAMICS_H_

/*
 * The body updates of FibreIntegrator, one function per kind of body (Qi 2007, eqs. 19-40).
 * A twist is xi = (U, Omega) (nm/ps, 1/ps); a wrench W = (F, T) (kJ/mol/nm, kJ/mol).
 * Every update is leap-frog with the hydrodynamic drag taken at the new velocity:
 *   (M + dt Gamma) xi(t+dt/2) = M xi(t-dt/2) + dt W,
 * where W is the explicit wrench and Gamma the drag matrix of the sphere (zero without fluid).
 */

#include "openmmlb/SmallMatrix.h"
#include "openmm/Vec3.h"
#include <vector>

namespace OpenMMLB {

struct Twist {
    OpenMM::Vec3 U, Omega;
};

/** One sphere's inertia and coupling for this step. */
struct BodyTerms {
    double mass = 0;
    double inertia = 0;      // (2/5) m a^2
    Mat6 drag;               // Gamma
    double wrench[6] = {0, 0, 0, 0, 0, 0};
    /** M + dt Gamma */
    Mat6 effectiveMass(double dt) const;
    /** M xi_old + dt W */
    void momentumPlusImpulse(const Twist& old, double dt, double out[6]) const;
};

/** A free sphere: solve (M + dt Gamma) xi = M xi_old + dt W. */
Twist updateFreeSphere(const BodyTerms& body, const Twist& old, double dt);

/** The moment of inertia of a solid sphere of mass m and radius a, (2/5) m a^2 (eq. 20). */
inline double sphereInertia(double mass, double radius) {
    return 0.4*mass*radius*radius;
}

/** Result of the fibre constraint solve. */
struct FibreSolveResult {
    int iterations = 0;
    double bondError = 0;   // max | |d_new| - D |/D
    double slip = 0;        // max |V_j - V_j+1| at the mid-step bond directions
};

/**
 * A flexible fibre: free updates of every sphere, then the contact impulses Q_j (3 components per
 * contact) that make the contact points move together (eqs. 29-40) and keep every bond at
 * D_j = a_j + a_j+1 (eqs. 23-28), with the bond direction e_j taken at mid-step,
 * e_j = (d_j(t) + d_j(t+dt))/|...|. For a fixed e the map Q -> slip is block tridiagonal (3x3
 * blocks, symmetric positive definite), solved by block Thomas in O(N); e is iterated to tolerance.
 *
 * @param positions  centres R_j(t), nm
 * @param radii      a_j, nm
 * @param bodies     per-sphere terms
 * @param inverseMasses  (M + dt Gamma)^-1 per sphere, from inverseEffectiveMasses(bodies, dt)
 * @param old        per-sphere xi(t-dt/2)
 * @param dt         step, ps
 * @param tolerance  relative bond-length and slip tolerance
 * @param[out] next  per-sphere xi(t+dt/2)
 * @param[out] midBonds  e_j at mid-step
 */
FibreSolveResult updateFlexibleFibre(const std::vector<OpenMM::Vec3>& positions, const std::vector<double>& radii,
                                     const std::vector<BodyTerms>& bodies, const std::vector<Mat6>& inverseMasses,
                                     const std::vector<Twist>& old, double dt, double tolerance, std::vector<Twist>& next,
                                     std::vector<OpenMM::Vec3>& midBonds);
/**
 * (M + dt Gamma)^-1 of every sphere, the twist's response to an impulse in the implicit update. It
 * depends on the drag and the step only, so substeps of one LB step share it.
 */
void inverseEffectiveMasses(const std::vector<BodyTerms>& bodies, double dt, std::vector<Mat6>& inverseMasses);

/**
 * A rigid fibre: one rigid body with mass sum m_i, inertia sum [I_i 1 + m_i (r^2 1 - r r^T)] about
 * its centre of mass, wrench sum (F_i, T_i + r_i x F_i) and drag sum J_i^T Gamma_i J_i, J_i mapping
 * the body twist to sphere i's, (U + Omega x r_i, Omega). Its angular momentum L about the centre
 * of mass is state (re-deriving it from sphere velocities each step would drift). The spheres are
 * rotated rigidly about the centre of mass by the rotation vector Omega dt (implicit midpoint in
 * the orientation), so they keep their relative positions exactly.
 *
 * @param positions        R_i(t); replaced by R_i(t+dt)
 * @param angularMomentum  L(t-dt/2); replaced by L(t+dt/2)
 * @param velocities       the sphere velocities, in: U_i(t-dt/2) (only their mean is used);
 *                         out: U + Omega x r_i(t+dt)
 * @param[out] surface     the sphere twists U + Omega x r_i(t), Omega, seen by the fluid this step
 */
void updateRigidFibre(std::vector<OpenMM::Vec3>& positions, const std::vector<BodyTerms>& bodies, OpenMM::Vec3& angularMomentum,
                      double dt, std::vector<OpenMM::Vec3>& velocities, std::vector<Twist>& surface);

/** The angular momentum about the centre of mass of spheres with these velocities and spins. */
OpenMM::Vec3 rigidAngularMomentum(const std::vector<OpenMM::Vec3>& positions, const std::vector<OpenMM::Vec3>& velocities,
                                  const std::vector<OpenMM::Vec3>& spins, const std::vector<BodyTerms>& bodies);

} // namespace OpenMMLB

#endif
