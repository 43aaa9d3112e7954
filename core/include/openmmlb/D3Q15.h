#ifndef OPENMMLB_D3Q15_H_
#define OPENMMLB_D3Q15_H_

/*
 * The D3Q15 lattice and the per-node formulas of lattice BGK (Qi 2007, eqs. 7-12), in lattice
 * units (spacing 1, step 1, reference density rho0 = 1). Shared by every platform.
 *
 * Velocity ordering (ours): 0 is the rest velocity; then opposite pairs sit side by side,
 *   1,2 = +x,-x   3,4 = +y,-y   5,6 = +z,-z
 *   7,8 = (+++),(---)   9,10 = (++-),(--+)   11,12 = (+-+),(-+-)   13,14 = (-++),(+--)
 * so opposite(q) = q+1 for odd q and q-1 for even q > 0.
 * Weights: 2/9 (rest), 1/9 (axes), 1/72 (body diagonals); c_s^2 = 1/3.
 *
 * Populations are stored zero-centred, g_q = f_q - w_q rho0: the fluid at rest is g = 0, and the
 * density and momentum are rho = rho0 + sum g_q and j = sum g_q c_q (sum w_q = 1, sum w_q c_q = 0).
 * This keeps the significant digits where the flow is, which single-precision storage needs.
 * Every formula below is the textbook one with f = w rho0 + g substituted.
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
 * The moments of a node's zero-centred populations: drho = rho - 1 = sum g_q and j = sum g_q c_q
 * (summed in the order of q, which the CPU platform's sweep follows to the last bit).
 */
inline void moments(const double g[Q], double& drho, double j[3]) {
    drho = 0;
    j[0] = j[1] = j[2] = 0;
    for (int q = 0; q < Q; q++) {
        drho += g[q];
        for (int d = 0; d < 3; d++)
            j[d] += g[q]*c[q][d];
    }
}

/**
 * Density and velocity of a node, with the half-force velocity of Guo's scheme for a body
 * acceleration a: rho = 1 + sum g, u = (sum g c + rho a/2)/rho = j/rho + a/2.
 */
inline void moments(const double g[Q], const double a[3], double& rho, double u[3]) {
    double drho, j[3];
    moments(g, drho, j);
    rho = 1.0 + drho;
    const double rhoInverse = 1.0/rho; // one division, as the sweeps
    for (int d = 0; d < 3; d++)
        u[d] = j[d]*rhoInverse + 0.5*a[d];
}

/**
 * Equilibrium, eq. 8, zero-centred, with drho = rho - 1:
 *   g_q^eq = f_q^eq - w_q = w_q [drho + rho (3 c.u + (9/2)(c.u)^2 - (3/2) u.u)].
 * With quadratic = false only the part linear in the moments is kept, w_q [drho + 3 c.m] with the
 * momentum m = rho u: the Stokes (R = 0) runs. The linear form takes m, the quadratic one u.
 */
inline double equilibrium(int q, double drho, double rho, const double m[3], const double u[3], bool quadratic) {
    if (!quadratic)
        return w[q]*(drho + 3.0*cdot(q, m));
    const double cu = cdot(q, u);
    const double uu = u[0]*u[0] + u[1]*u[1] + u[2]*u[2];
    return w[q]*(drho + rho*(3.0*cu + 4.5*cu*cu - 1.5*uu));
}

/** The equilibrium at density rho and velocity u (for setting populations). */
inline double equilibrium(int q, double rho, const double u[3], bool quadratic) {
    const double m[3] = {rho*u[0], rho*u[1], rho*u[2]};
    return equilibrium(q, rho - 1.0, rho, m, u, quadratic);
}

/**
 * Guo, Zheng & Shi (2002) forcing term for a force density F (second order in time):
 *   S_q = (1 - 1/(2 tau)) w_q [3 (c_q - u) + 9 (c_q.u) c_q] . F
 * For the linear equilibrium the u-dependent part is dropped, S_q = (1 - 1/(2 tau)) w_q 3 c_q.F,
 * consistent with an equilibrium stress that has no u u term. forcing is 1 - 1/(2 tau).
 */
inline double guoForcing(int q, const double u[3], const double F[3], double forcing, bool quadratic) {
    const double prefactor = forcing*w[q];
    const double cF = cdot(q, F);
    if (!quadratic)
        return prefactor*(3.0*cF);
    const double uF = u[0]*F[0] + u[1]*F[1] + u[2]*F[2];
    return prefactor*(3.0*(cF - uF) + 9.0*cdot(q, u)*cF);
}

/** BGK collision, eq. 7 (right-hand side), omega = 1/tau: g* = g - omega (g - g^eq) + S (the shift w rho0 cancels). */
inline double bgkCollision(double g, double geq, double omega, double source) {
    return g - omega*(g - geq) + source;
}

/**
 * Half-way bounce-back from a moving surface, eq. 13 (Ladd 1994): a population g*_q leaving a fluid
 * node towards a surface that moves with velocity U returns to the same node as
 *   g_opp(q) = g*_q - 2 w_q rho0 (c_q.U)/c_s^2 = g*_q - 6 w_q c_q.U,
 * with the reference density rho0 = 1 (as Ladd; the local density differs from it by O(Ma^2)).
 */
inline double movingWallShift(int q, double cU) {
    return 6.0*w[q]*cU;
}
inline double movingWallBounceBack(int q, double gPost, double cU) {
    return gPost - movingWallShift(q, cU);
}

/**
 * The momentum one link gives the solid, eq. 14 without the reference pressure: the fluid's
 * momentum flux through the link, 2 c_q (f*_q - w_q rho0 - 3 w_q rho0 c_q.U_b) = 2 c_q (g*_q - 3 w_q c_q.U_b),
 * returned as the factor of c_q. The reference-pressure part 2 w_q rho0 c_q sums to zero over any
 * closed surface; left in, it would push the spheres of a fibre through their link-less contact faces.
 */
inline double exchangedMomentum(int q, double gPost, double cU) {
    return 2.0*(gPost - 3.0*w[q]*cU);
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
