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

/*
 * The formulas below are templates on the type T of the numbers they work on: a double (the
 * Reference platform, one node at a time) or a vector of doubles or floats (the CPU platform, a
 * row of nodes at a time); R is the scalar type of the constants. Both platforms call the same
 * functions, so each formula is written once. The components of c_q are 0 and +-1, so the sums
 * over them are written as signed additions: this is exact, and it makes the sums of opposite
 * velocities each other's negatives to the bit, which the CPU sweep uses to compute one per pair.
 */

/** c_q . (x, y, z): the non-zero terms with their signs, in the order x, y, z. */
template <class T>
inline T cdot(int q, const T& x, const T& y, const T& z) {
    const T* v[3] = {&x, &y, &z};
    T sum{};
    bool empty = true;
    for (int d = 0; d < 3; d++) {
        if (c[q][d] == 0)
            continue;
        sum = (empty ? (c[q][d] > 0 ? *v[d] : -*v[d]) : (c[q][d] > 0 ? sum + *v[d] : sum - *v[d]));
        empty = false;
    }
    return sum;
}

inline double cdot(int q, const double v[3]) {
    return cdot(q, v[0], v[1], v[2]);
}

/**
 * The moments of a node's zero-centred populations: drho = rho - 1 = sum g_q and j = sum g_q c_q,
 * summed in the order of q (each j_d: its axis pair, then the eight diagonals).
 */
template <class T>
inline void moments(const T g[Q], T& drho, T j[3]) {
    drho = g[0];
    for (int q = 1; q < Q; q++)
        drho += g[q];
    for (int d = 0; d < 3; d++) {
        j[d] = g[2*d+1] - g[2*d+2];
        for (int q = 7; q < Q; q++)
            j[d] = (c[q][d] > 0 ? j[d] + g[q] : j[d] - g[q]);
    }
}

/**
 * The same moments summed pairwise (a tree of additions instead of a chain): the CPU platform's
 * single-precision vectors use it, where it keeps the rounding error of the sums small.
 */
template <class T>
inline void momentsPairwise(const T g[Q], T& drho, T j[3]) {
    const T d7 = g[7] - g[8], d9 = g[9] - g[10], d11 = g[11] - g[12], d13 = g[13] - g[14];
    drho = g[0] + ((g[1] + g[2]) + (g[3] + g[4]) + (g[5] + g[6])) + (((g[7] + g[8]) + (g[9] + g[10])) + ((g[11] + g[12]) + (g[13] + g[14])));
    j[0] = (g[1] - g[2]) + ((d7 + d9) + (d11 - d13));
    j[1] = (g[3] - g[4]) + ((d7 + d9) + (d13 - d11));
    j[2] = (g[5] - g[6]) + ((d7 - d9) + (d11 + d13));
}

/**
 * Equilibrium, eq. 8, zero-centred, with drho = rho - 1, cu = c_q.u and uu = u.u:
 *   g_q^eq = f_q^eq - w_q = w_q [drho + rho (3 c.u + (9/2)(c.u)^2 - (3/2) u.u)].
 */
template <class R, class T>
inline T equilibriumQuadratic(R w, const T& drho, const T& rho, const T& cu, const T& uu) {
    return w*(drho + rho*((R(3)*cu + (R(4.5)*cu)*cu) - R(1.5)*uu));
}

/**
 * The part of eq. 8 linear in the moments, w_q [drho + 3 c.m] with the momentum m = rho u and
 * cm = c_q.m: the equilibrium of the Stokes (R = 0) runs.
 */
template <class R, class T>
inline T equilibriumLinear(R w, const T& drho, const T& cm) {
    return w*(drho + R(3)*cm);
}

/**
 * Guo, Zheng & Shi (2002) forcing term for a force density F (second order in time), with
 * prefactor = (1 - 1/(2 tau)) w_q, cu = c_q.u, cF = c_q.F and uF = u.F:
 *   S_q = (1 - 1/(2 tau)) w_q [3 (c_q - u) + 9 (c_q.u) c_q] . F
 */
template <class R, class T>
inline T guoForcingQuadratic(R prefactor, const T& cu, const T& cF, const T& uF) {
    return prefactor*(R(3)*(cF - uF) + (R(9)*cu)*cF);
}

/**
 * Guo's term for the linear equilibrium: the u-dependent part dropped, S_q = (1 - 1/(2 tau)) w_q 3 c_q.F,
 * consistent with an equilibrium stress that has no u u term.
 */
template <class R, class T>
inline T guoForcingLinear(R prefactor, const T& cF) {
    return prefactor*(R(3)*cF);
}

/** BGK collision, eq. 7 (right-hand side), omega = 1/tau: g* = g - omega (g - g^eq) (the shift w rho0 cancels). */
template <class R, class T>
inline T bgkCollision(const T& g, const T& geq, R omega) {
    return g - omega*(g - geq);
}

/** The constants of a collision, from tau and the body acceleration a, in the arithmetic type R. */
template <class R>
struct Collision {
    R omega;               // 1/tau
    R prefactor[3];        // Guo's (1 - 1/(2 tau)) w_q for the rest, axis and diagonal populations
    R halfA[3], a[3];      // a/2 and a
    Collision(double tau, const double acceleration[3]) {
        const double forcing = 1.0 - 0.5/tau;
        omega = R(1.0/tau);
        prefactor[0] = R(forcing*w[0]);
        prefactor[1] = R(forcing*w[1]);
        prefactor[2] = R(forcing*w[7]);
        for (int d = 0; d < 3; d++) {
            a[d] = R(acceleration[d]);
            halfA[d] = R(0.5*acceleration[d]);
        }
    }
};

/**
 * The lattice BGK step at one node (T = R) or a vector of nodes, in place on its 15 zero-centred
 * populations (eqs. 7-8 with Guo's forcing): the moments, Guo's half-force velocity
 * u = j/rho + a/2 (one reciprocal of rho), then each opposite pair q, q+1 from one c.u (c_{q+1} = -c_q,
 * exact, see cdot). Pairwise chooses the summation of the moments. Returns rho and |rho u|^2 for
 * the stability check.
 */
template <class R, class T, bool Quadratic, bool Force, bool Pairwise = false>
inline __attribute__((always_inline)) void collide(T g[Q], const Collision<R>& k, T& rho, T& mm) {
    T drho, j[3];
    if (Pairwise)
        momentsPairwise(g, drho, j);
    else
        moments(g, drho, j);
    rho = R(1) + drho;
    // m = rho u = j + rho a/2
    T m[3] = {j[0], j[1], j[2]};
    if (Force)
        for (int d = 0; d < 3; d++)
            m[d] = j[d] + rho*k.halfA[d];
    mm = m[0]*m[0] + m[1]*m[1] + m[2]*m[2];
    T u[3], uu, F[3], uF;
    if (Quadratic) {
        const T rhoInverse = R(1)/rho;
        for (int d = 0; d < 3; d++)
            u[d] = (Force ? j[d]*rhoInverse + k.halfA[d] : j[d]*rhoInverse);
        uu = u[0]*u[0] + u[1]*u[1] + u[2]*u[2];
    }
    if (Force) {
        for (int d = 0; d < 3; d++)
            F[d] = rho*k.a[d];
        if (Quadratic)
            uF = u[0]*F[0] + u[1]*F[1] + u[2]*F[2];
    }
    // the rest population (c_0 = 0)
    const T zero{};
    g[0] = bgkCollision(g[0], (Quadratic ? equilibriumQuadratic(R(w[0]), drho, rho, zero, uu) : equilibriumLinear(R(w[0]), drho, zero)), k.omega);
    if (Force && Quadratic)
        g[0] = g[0] + guoForcingQuadratic(k.prefactor[0], zero, zero, uF);
#pragma GCC unroll 7
    for (int q = 1; q < Q; q += 2) {
        const int p = q + 1; // opposite(q)
        const R weight = R(w[q]), prefactor = k.prefactor[q < 7 ? 1 : 2];
        T plus, minus;
        if (Quadratic) {
            const T cu = cdot(q, u[0], u[1], u[2]);
            plus = bgkCollision(g[q], equilibriumQuadratic(weight, drho, rho, cu, uu), k.omega);
            minus = bgkCollision(g[p], equilibriumQuadratic(weight, drho, rho, -cu, uu), k.omega);
            if (Force) {
                const T cF = cdot(q, F[0], F[1], F[2]);
                plus = plus + guoForcingQuadratic(prefactor, cu, cF, uF);
                minus = minus + guoForcingQuadratic(prefactor, -cu, -cF, uF);
            }
        }
        else {
            const T cm = cdot(q, m[0], m[1], m[2]);
            plus = bgkCollision(g[q], equilibriumLinear(weight, drho, cm), k.omega);
            minus = bgkCollision(g[p], equilibriumLinear(weight, drho, -cm), k.omega);
            if (Force) {
                const T cF = cdot(q, F[0], F[1], F[2]);
                plus = plus + guoForcingLinear(prefactor, cF);
                minus = minus + guoForcingLinear(prefactor, -cF);
            }
        }
        g[q] = plus;
        g[p] = minus;
    }
}

/** The same for the flags of a scene given at run time (the Reference platform). */
template <class R, class T>
inline void collide(T g[Q], const Collision<R>& k, bool quadratic, bool force, T& rho, T& mm) {
    if (quadratic && force)
        collide<R, T, true, true>(g, k, rho, mm);
    else if (quadratic)
        collide<R, T, true, false>(g, k, rho, mm);
    else if (force)
        collide<R, T, false, true>(g, k, rho, mm);
    else
        collide<R, T, false, false>(g, k, rho, mm);
}

/** Whether a node's moments are inside the lattice's range: rho > 0 and |rho u| < c_s rho (false for NaN). */
template <class R, class T>
inline auto stable(const T& rho, const T& mm) {
    return (rho > R(0)) & (mm < (R(cs2)*rho)*rho);
}

/** Density and velocity of a node with Guo's half-force velocity for a body acceleration a: u = j/rho + a/2. */
inline void moments(const double g[Q], const double a[3], double& rho, double u[3]) {
    double drho, j[3];
    moments(g, drho, j);
    rho = 1.0 + drho;
    const double rhoInverse = 1.0/rho; // one division, as the sweeps
    for (int d = 0; d < 3; d++)
        u[d] = j[d]*rhoInverse + 0.5*a[d];
}

/** The equilibrium of population q at density rho and velocity u (for setting populations). */
inline double equilibrium(int q, double rho, const double u[3], bool quadratic) {
    const double drho = rho - 1.0;
    if (!quadratic)
        return equilibriumLinear(w[q], drho, cdot(q, rho*u[0], rho*u[1], rho*u[2]));
    return equilibriumQuadratic(w[q], drho, rho, cdot(q, u), u[0]*u[0] + u[1]*u[1] + u[2]*u[2]);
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
