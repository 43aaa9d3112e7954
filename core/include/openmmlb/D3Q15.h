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

#include <cmath>
#include <type_traits>

// The formulas are inlined into the sweeps' loops, whatever their size.
#define OPENMMLB_LATTICE_INLINE inline __attribute__((always_inline))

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

/** sum + sign v, or sign v for the first term (sign = c_q,d: 0 adds nothing). */
template <class T>
OPENMMLB_LATTICE_INLINE void addSigned(T& sum, bool& first, int sign, const T& v) {
    if (sign == 0)
        return;
    sum = (first ? (sign > 0 ? v : -v) : (sign > 0 ? sum + v : sum - v));
    first = false;
}

/** c_q . (x, y, z): the non-zero terms with their signs, in the order x, y, z. */
template <class T>
OPENMMLB_LATTICE_INLINE T cdot(int q, const T& x, const T& y, const T& z) {
    T sum{};
    bool first = true;
    addSigned(sum, first, c[q][0], x);
    addSigned(sum, first, c[q][1], y);
    addSigned(sum, first, c[q][2], z);
    return sum;
}

inline double cdot(int q, const double v[3]) {
    return cdot(q, v[0], v[1], v[2]);
}

/**
 * The moments of a node's zero-centred populations: drho = rho - 1 = sum g_q and j = sum g_q c_q,
 * summed pairwise (a tree of additions, not a chain): its depth is 4 additions instead of 14, so
 * the sweeps do not wait on a chain of dependent additions, and its rounding error is smaller.
 */
template <class T>
OPENMMLB_LATTICE_INLINE void moments(const T g[Q], T& drho, T j[3]) {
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
OPENMMLB_LATTICE_INLINE T equilibriumQuadratic(R w, const T& drho, const T& rho, const T& cu, const T& uu) {
    return w*(drho + rho*((R(3)*cu + (R(4.5)*cu)*cu) - R(1.5)*uu));
}

/**
 * The part of eq. 8 linear in the moments, w_q [drho + 3 c.m] with the momentum m = rho u and
 * cm = c_q.m: the equilibrium of the Stokes (R = 0) runs.
 */
template <class R, class T>
OPENMMLB_LATTICE_INLINE T equilibriumLinear(R w, const T& drho, const T& cm) {
    return w*(drho + R(3)*cm);
}

/**
 * a b + c rounded once (IEEE 754 fused multiply-add), on numbers or lane by lane on vectors (a may be
 * a number, broadcast). Correctly rounded wherever it runs, so every platform and instruction set
 * gets the same bits: one instruction on FMA hardware, glibc's fma elsewhere (the Reference
 * platform and the portable CPU build call it; glibc picks the FMA instruction where the host has one).
 */
template <class T>
struct FusedMultiplyAdd {
    // lane by lane; a build with vector FMA instructions specialises this for its vectors (CpuSweep.cpp)
    static OPENMMLB_LATTICE_INLINE T apply(const T& a, const T& b, const T& c) {
        T r;
#pragma GCC unroll 16
        for (int l = 0; l < (int) (sizeof(T)/sizeof(r[0])); l++)
            r[l] = std::fma(a[l], b[l], c[l]);
        return r;
    }
};
/** a as a T: itself if it is one, else a number in every lane (no arithmetic, so -0 stays -0). */
template <class T, class A>
OPENMMLB_LATTICE_INLINE T splat(const A& a) {
    if constexpr (std::is_same<A, T>::value)
        return a;
    else {
        T v;
#pragma GCC unroll 16
        for (int l = 0; l < (int) (sizeof(T)/sizeof(v[0])); l++)
            v[l] = a;
        return v;
    }
}
template <class A, class T>
OPENMMLB_LATTICE_INLINE T mulAdd(const A& a, const T& b, const T& c) {
    if constexpr (std::is_floating_point<T>::value)
        return std::fma(a, b, c);
    else
        return FusedMultiplyAdd<T>::apply(splat<T>(a), b, c);
}

/** The class of population q: 0 rest, 1 axis, 2 body diagonal (its weight, Guo's prefactor). */
constexpr int weightClass(int q) {
    return q == 0 ? 0 : (q < 7 ? 1 : 2);
}

/**
 * The constants of a collision, from tau and the body acceleration a, in the arithmetic type R.
 *
 * The collision is eq. 7 with eq. 8 and Guo, Zheng & Shi's (2002) forcing, written with fused
 * multiply-adds (D3Q15::mulAdd):
 *   g*_q = g_q - omega (g_q - g_q^eq) + S_q,   omega = 1/tau,
 *   g_q^eq = w_q drho + w_q rho ((9/2)(c_q.u)^2 - (3/2) u.u) + 3 w_q c_q.m     (m = rho u),
 *   S_q = (1 - 1/(2 tau)) w_q [3 (c_q - u) + 9 (c_q.u) c_q] . F                 (F = rho a),
 * the rho-terms of g^eq only with the quadratic equilibrium, and S_q = (1 - 1/(2 tau)) w_q 3 c_q.F with
 * the linear one (its u-dependent part dropped, consistent with an equilibrium stress without u u).
 * The factors 3 w_q of c_q.m are taken as t1 = fl(1/3) on the axes and t2 = (1 - 2 t1)/8 (exact) on the
 * diagonals, so that the equilibrium's momentum sum_q c_q 3 w_q c_q.m = (2 t1 + 8 t2) m is m with no
 * bias from the rounded constants (with fl(1/9) and fl(1/72) in single precision it was (1 + 7.5e-9) m,
 * a drift of a periodic flow's momentum step after step).
 */
template <class R>
struct Collision {
    R minusOmega;          // -1/tau
    R weight[3];           // w_q of the rest, axis and diagonal populations
    R three[3];            // 3 w_q (the factor of c_q.m), as above; three[0] is unused (c_0 = 0)
    R prefactor[3];        // Guo's (1 - 1/(2 tau)) w_q
    R prefactor3[3];       // 3 (1 - 1/(2 tau)) w_q
    R halfA[3], a[3];      // a/2 and a
    Collision() = default;
    Collision(double tau, const double acceleration[3]) {
        const double forcing = 1.0 - 0.5/tau;
        minusOmega = R(-1.0/tau);
        const double weights[3] = {w[0], w[1], w[7]};
        for (int c = 0; c < 3; c++) {
            weight[c] = R(weights[c]);
            prefactor[c] = R(forcing*weights[c]);
            prefactor3[c] = R(3.0*forcing*weights[c]);
        }
        three[0] = R(0);
        three[1] = R(1)/R(3);
        three[2] = (R(1) - R(2)*three[1])/R(8); // exact: Sterbenz, then a power of 2
        for (int d = 0; d < 3; d++) {
            a[d] = R(acceleration[d]);
            halfA[d] = R(0.5*acceleration[d]);
        }
    }
    /** The same constants in every lane of a vector type V (the CPU sweep makes this once a row). */
    template <class V>
    Collision<V> splatted() const {
        Collision<V> v;
        v.minusOmega = splat<V>(minusOmega);
        for (int c = 0; c < 3; c++) {
            v.weight[c] = splat<V>(weight[c]);
            v.three[c] = splat<V>(three[c]);
            v.prefactor[c] = splat<V>(prefactor[c]);
            v.prefactor3[c] = splat<V>(prefactor3[c]);
            v.halfA[c] = splat<V>(halfA[c]);
            v.a[c] = splat<V>(a[c]);
        }
        return v;
    }
};

/** What the collision of a node needs besides its populations: its moments and velocity terms. */
template <class T>
struct NodeMoments {
    T drho;        // rho - 1
    T rho;
    T m[3];        // rho u = j + rho a/2 (Guo's half-force momentum)
    T wd[3];       // w_q drho per class
    T u[3];        // u = j/rho + a/2 (quadratic equilibrium)
    T wr[3];       // w_q rho per class (quadratic equilibrium)
    T isotropic;   // -(3/2) u.u (quadratic equilibrium)
    T F[3];        // the force density rho a (with a force)
    T uF3;         // -3 u.F (quadratic equilibrium with a force)
};

/**
 * The first half of the collision: the moments of a node's populations and Guo's half-force
 * velocity u = j/rho + a/2 (one reciprocal of rho); returns |rho u|^2 for the stability check.
 */
template <class R, class T, bool Quadratic, bool Force, class C = R>
OPENMMLB_LATTICE_INLINE void prepare(const T g[Q], const Collision<C>& k, NodeMoments<T>& s, T& mm) {
    T j[3];
    moments(g, s.drho, j);
    s.rho = R(1) + s.drho;
    for (int d = 0; d < 3; d++)
        s.m[d] = (Force ? mulAdd(k.halfA[d], s.rho, j[d]) : j[d]);
    mm = mulAdd(s.m[2], s.m[2], mulAdd(s.m[1], s.m[1], s.m[0]*s.m[0]));
    for (int c = 0; c < 3; c++)
        s.wd[c] = k.weight[c]*s.drho;
    if (Quadratic) {
        const T rhoInverse = R(1)/s.rho;
        for (int d = 0; d < 3; d++)
            s.u[d] = (Force ? mulAdd(j[d], rhoInverse, splat<T>(k.halfA[d])) : j[d]*rhoInverse);
        s.isotropic = R(-1.5)*mulAdd(s.u[2], s.u[2], mulAdd(s.u[1], s.u[1], s.u[0]*s.u[0]));
        for (int c = 0; c < 3; c++)
            s.wr[c] = k.weight[c]*s.rho;
    }
    if (Force) {
        for (int d = 0; d < 3; d++)
            s.F[d] = k.a[d]*s.rho;
        if (Quadratic)
            s.uF3 = R(-3)*mulAdd(s.u[2], s.F[2], mulAdd(s.u[1], s.F[1], s.u[0]*s.F[0]));
    }
}

/** The second half for the rest population (c_0 = 0): eq. 7 with eq. 8 and Guo's term. */
template <class R, class T, bool Quadratic, bool Force, class C = R>
OPENMMLB_LATTICE_INLINE T relaxRest(const T& g0, const NodeMoments<T>& s, const Collision<C>& k) {
    const T equilibrium = (Quadratic ? mulAdd(s.wr[0], s.isotropic, s.wd[0]) : s.wd[0]);
    const T post = mulAdd(k.minusOmega, g0 - equilibrium, g0);
    if (Force && Quadratic)
        return mulAdd(k.prefactor[0], s.uF3, post); // (1 - 1/(2 tau)) w_0 (-3 u.F)
    return post;
}

/**
 * The second half for an opposite pair q, q+1 (odd q): both from one c_q.m (and c_q.u), since
 * c_{q+1} = -c_q and the signed sums of cdot make c_{q+1}.v = -(c_q.v) to the bit.
 */
template <class R, class T, bool Quadratic, bool Force, class C = R>
OPENMMLB_LATTICE_INLINE void relaxPair(int q, T& plus, T& minus, const NodeMoments<T>& s, const Collision<C>& k) {
    const int c = weightClass(q);
    const T cm = cdot(q, s.m[0], s.m[1], s.m[2]);
    T even = s.wd[c]; // the part of g^eq even in c_q
    T cu;
    if (Quadratic) {
        cu = cdot(q, s.u[0], s.u[1], s.u[2]);
        even = mulAdd(s.wr[c], mulAdd(R(4.5)*cu, cu, s.isotropic), even);
    }
    const T eqPlus = mulAdd(k.three[c], cm, even), eqMinus = mulAdd(-k.three[c], cm, even);
    plus = mulAdd(k.minusOmega, plus - eqPlus, plus);
    minus = mulAdd(k.minusOmega, minus - eqMinus, minus);
    if (Force) {
        const T cF = cdot(q, s.F[0], s.F[1], s.F[2]);
        if (Quadratic) {
            // Guo's term, even part (1 - 1/(2 tau)) w_q (9 (c.u)(c.F) - 3 u.F), odd part 3 (1 - 1/(2 tau)) w_q c.F
            const T sourceEven = k.prefactor[c]*mulAdd(R(9)*cu, cF, s.uF3);
            plus = plus + mulAdd(k.prefactor3[c], cF, sourceEven);
            minus = minus + mulAdd(-k.prefactor3[c], cF, sourceEven);
        }
        else {
            plus = mulAdd(k.prefactor3[c], cF, plus);
            minus = mulAdd(-k.prefactor3[c], cF, minus);
        }
    }
}

/**
 * The lattice BGK step at one node (T = R) or a vector of nodes, in place on its 15 zero-centred
 * populations (eqs. 7-8 with Guo's forcing): prepare(), then the rest population and each
 * opposite pair. Returns rho and |rho u|^2 for the stability check.
 */
template <class R, class T, bool Quadratic, bool Force, class C = R>
OPENMMLB_LATTICE_INLINE void collide(T g[Q], const Collision<C>& k, T& rho, T& mm) {
    NodeMoments<T> s;
    prepare<R, T, Quadratic, Force>(g, k, s, mm);
    rho = s.rho;
    g[0] = relaxRest<R, T, Quadratic, Force>(g[0], s, k);
#pragma GCC unroll 7
    for (int q = 1; q < Q; q += 2)
        relaxPair<R, T, Quadratic, Force>(q, g[q], g[q+1], s, k);
}

/** The same for the flags of a scene given at run time (the Reference platform). */
template <class R, class T>
OPENMMLB_LATTICE_INLINE void collide(T g[Q], const Collision<R>& k, bool quadratic, bool force, T& rho, T& mm) {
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
OPENMMLB_LATTICE_INLINE auto stable(const T& rho, const T& mm) {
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

/**
 * The same from the population the link bounced back, g_opp = g*_q - s with the shift
 * s = movingWallShift (eq. 13): 2 (g*_q - s/2) = 2 g_opp + s (for the forces of a step already taken).
 */
inline double exchangedMomentumFromBounced(double gBounced, double shift) {
    return 2.0*gBounced + shift;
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
