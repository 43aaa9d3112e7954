#ifndef OPENMMLB_D3Q15_H_
#define OPENMMLB_D3Q15_H_

/*
 * The D3Q15 lattice and the per-node formulas of lattice BGK (Qi 2007, eqs. 7-12),
 * in lattice units (spacing 1, step 1, reference density 1). Shared by every platform.
 *
 * Velocity ordering (ours): 0 is the rest velocity; then opposite pairs sit side by side,
 *   1,2 = +x,-x   3,4 = +y,-y   5,6 = +z,-z
 *   7,8 = (+++),(---)   9,10 = (++-),(--+)   11,12 = (+-+),(-+-)   13,14 = (-++),(+--)
 * so opposite(q) = q+1 for odd q and q-1 for even q > 0.
 * Weights: 2/9 (rest), 1/9 (axes), 1/72 (body diagonals); c_s^2 = 1/3.
 */

namespace OpenMMLB {
namespace D3Q15 {

constexpr int Q = 15;
constexpr double cs2 = 1.0/3.0;

constexpr int c[Q][3] = {
    { 0, 0, 0},
    { 1, 0, 0}, {-1, 0, 0}, { 0, 1, 0}, { 0,-1, 0}, { 0, 0, 1}, { 0, 0,-1},
    { 1, 1, 1}, {-1,-1,-1}, { 1, 1,-1}, {-1,-1, 1}, { 1,-1, 1}, {-1, 1,-1}, {-1, 1, 1}, { 1,-1,-1}
};

constexpr double w[Q] = {
    2.0/9.0,
    1.0/9.0, 1.0/9.0, 1.0/9.0, 1.0/9.0, 1.0/9.0, 1.0/9.0,
    1.0/72.0, 1.0/72.0, 1.0/72.0, 1.0/72.0, 1.0/72.0, 1.0/72.0, 1.0/72.0, 1.0/72.0
};

constexpr int opposite(int q) {
    return q == 0 ? 0 : (q % 2 == 1 ? q+1 : q-1);
}

/** c_q . v */
inline double cdot(int q, const double v[3]) {
    return c[q][0]*v[0] + c[q][1]*v[1] + c[q][2]*v[2];
}

/**
 * Equilibrium population, eq. 8:
 *   f_q^eq = w_q rho [1 + 3 c.u + (9/2)(c.u)^2 - (3/2) u.u]
 * With quadratic = false only the linear part w_q rho (1 + 3 c.u) is kept: the Stokes (R = 0) runs.
 */
inline double equilibrium(int q, double rho, const double u[3], bool quadratic) {
    const double cu = cdot(q, u);
    if (!quadratic)
        return w[q]*rho*(1.0 + 3.0*cu);
    const double uu = u[0]*u[0] + u[1]*u[1] + u[2]*u[2];
    return w[q]*rho*(1.0 + 3.0*cu + 4.5*cu*cu - 1.5*uu);
}

/**
 * Guo, Zheng & Shi (2002) forcing term for a force density F (second order in time):
 *   S_q = (1 - 1/(2 tau)) w_q [3 (c_q - u) + 9 (c_q.u) c_q] . F
 * For the linear equilibrium the u-dependent part is dropped, S_q = (1 - 1/(2 tau)) 3 w_q c_q.F,
 * consistent with an equilibrium stress that has no u u term.
 * The matching velocity is u = (sum_q f_q c_q + F/2)/rho.
 */
inline double guoForcing(int q, const double u[3], const double F[3], double tau, bool quadratic) {
    const double prefactor = (1.0 - 0.5/tau)*w[q];
    const double cF = cdot(q, F);
    if (!quadratic)
        return prefactor*3.0*cF;
    const double uF = u[0]*F[0] + u[1]*F[1] + u[2]*F[2];
    return prefactor*(3.0*(cF - uF) + 9.0*cdot(q, u)*cF);
}

/**
 * BGK collision, eq. 7 (right-hand side): f* = f - (f - f^eq)/tau + S.
 */
inline double bgkCollision(double f, double feq, double tau, double source) {
    return f - (f - feq)/tau + source;
}

/**
 * Half-way bounce-back from a moving wall, eq. 13 (Ladd 1994): a population f*_q leaving a fluid node
 * towards a wall that moves with velocity U returns to the same node as
 *   f_opp(q) = f*_q - 2 w_q rho (c_q.U)/c_s^2 = f*_q - 6 w_q rho c_q.U.
 */
inline double movingWallBounceBack(int q, double fPost, double rho, const double U[3]) {
    return fPost - 6.0*w[q]*rho*cdot(q, U);
}

/** Relaxation time from the kinematic viscosity, eq. 12: nu = (tau - 1/2)/3. */
inline double tauFromViscosity(double nu) {
    return 0.5 + 3.0*nu;
}

inline double viscosityFromTau(double tau) {
    return (tau - 0.5)/3.0;
}

} // namespace D3Q15
} // namespace OpenMMLB

#endif
