/*
 * The fluid's passes on a compute device (OpenCL C or CUDA C++, in dialect.cc's words): the AA in-place sweep of zero-centred D3Q15
 * populations (eqs. 7-8 with Guo's forcing) and the wall links' bounce-back. The formulas are
 * core/include/openmmlb/D3Q15.h's, operation for operation and in the same order (the same fused
 * multiply-adds, no contraction), so with double arithmetic a step gives the Reference platform's bits.
 *
 * Defined when compiling: STORE (float or double: the populations), CALC (the arithmetic),
 * QUADRATIC and FORCE (0 or 1: the scene's equilibrium and forcing), NX, NY, NZ (fewer than 2^31 nodes)
 * and STRIDE (64 bits: the populations' offsets can pass 2^31).
 */
typedef STORE store;
typedef CALC calc;

/* The collision's constants (D3Q15::Collision, computed on the host in the arithmetic's type). */
typedef struct {
    calc minusOmega, weight[3], three[3], prefactor[3], prefactor3[3], halfA[3], a[3];
} Collision;

/* c_q . (x, y, z) as D3Q15::cdot: the non-zero terms with their signs, in the order x, y, z. */
#define CDOT_PPP(x, y, z) (((x) + (y)) + (z))
#define CDOT_MMM(x, y, z) (((-(x)) - (y)) - (z))
#define CDOT_PPM(x, y, z) (((x) + (y)) - (z))
#define CDOT_MMP(x, y, z) (((-(x)) - (y)) + (z))
#define CDOT_PMP(x, y, z) (((x) - (y)) + (z))
#define CDOT_MPM(x, y, z) (((-(x)) + (y)) - (z))
#define CDOT_MPP(x, y, z) (((-(x)) + (y)) + (z))
#define CDOT_PMM(x, y, z) (((x) - (y)) - (z))

/* The relaxation of the opposite pair (plus, minus) of weight class c with c_q.m = cm, c_q.u = cu, c_q.F = cF
 * (D3Q15::relaxPair). */
#if QUADRATIC
#define EVEN_PART(c, cu) fma(wr[c], fma((calc) 4.5*(cu), (cu), isotropic), wd[c])
#else
#define EVEN_PART(c, cu) (wd[c])
#endif
#if FORCE && QUADRATIC
#define SOURCE(c, cu, cF, plus, minus) { \
        const calc sourceEven = k->prefactor[c]*fma((calc) 9*(cu), (cF), uF3); \
        plus = plus + fma(k->prefactor3[c], (cF), sourceEven); \
        minus = minus + fma(-k->prefactor3[c], (cF), sourceEven); }
#elif FORCE
#define SOURCE(c, cu, cF, plus, minus) { \
        plus = fma(k->prefactor3[c], (cF), plus); \
        minus = fma(-k->prefactor3[c], (cF), minus); }
#else
#define SOURCE(c, cu, cF, plus, minus)
#endif
#define RELAX_PAIR(c, cm, cu, cF, plus, minus) { \
        const calc even = EVEN_PART(c, cu); \
        const calc eqPlus = fma(k->three[c], (cm), even), eqMinus = fma(-k->three[c], (cm), even); \
        plus = fma(k->minusOmega, plus - eqPlus, plus); \
        minus = fma(k->minusOmega, minus - eqMinus, minus); \
        SOURCE(c, cu, cF, plus, minus) }

/* The opposite of q in our ordering (D3Q15.h): pairs side by side. */
LB_DEVICE int opposite(int q) {
    return q == 0 ? 0 : ((q & 1) ? q+1 : q-1);
}

LB_CONSTANT_ARRAY int cx[15] = {0, 1, -1, 0, 0, 0, 0, 1, -1, 1, -1, 1, -1, -1, 1};
LB_CONSTANT_ARRAY int cy[15] = {0, 0, 0, 1, -1, 0, 0, 1, -1, 1, -1, -1, 1, 1, -1};
LB_CONSTANT_ARRAY int cz[15] = {0, 0, 0, 0, 0, 1, -1, 1, -1, -1, 1, 1, -1, 1, -1};

/* The node at (i, j, l) + sign c_q, periodic on every axis (LBGrid::neighbour); grids have fewer than 2^31 nodes. */
LB_DEVICE int neighbour(int i, int j, int l, int q, int sign) {
    int a = i + sign*cx[q], b = j + sign*cy[q], c = l + sign*cz[q];
    a = (a < 0 ? a + NX : (a >= NX ? a - NX : a));
    b = (b < 0 ? b + NY : (b >= NY ? b - NY : b));
    c = (c < 0 ? c + NZ : (c >= NZ ? c - NZ : c));
    return (a*NY + b)*NZ + c;
}

/* drho = sum g_q and j = sum g_q c_q, summed pairwise as D3Q15::moments. */
LB_DEVICE void moments(const calc* f, calc* drho, calc* jx, calc* jy, calc* jz) {
    const calc d7 = f[7] - f[8], d9 = f[9] - f[10], d11 = f[11] - f[12], d13 = f[13] - f[14];
    *drho = f[0] + ((f[1] + f[2]) + (f[3] + f[4]) + (f[5] + f[6])) + (((f[7] + f[8]) + (f[9] + f[10])) + ((f[11] + f[12]) + (f[13] + f[14])));
    *jx = (f[1] - f[2]) + ((d7 + d9) + (d11 - d13));
    *jy = (f[3] - f[4]) + ((d7 + d9) + (d13 - d11));
    *jz = (f[5] - f[6]) + ((d7 - d9) + (d11 + d13));
}

/*
 * One sweep of the given parity over every node, in place (AA pattern,
 * LBLattice.h): the even sweep reads [q][x] and writes [opp q][x]; the odd one reads [opp q][x - c_q]
 * and writes [q][x + c_q]. An unstable node (rho <= 0 or |rho u| >= c_s rho, or NaN) puts its index
 * into *trouble if smaller than what is there (the first in node order, as the CPU platform reports).
 */
LB_KERNEL void sweep(LB_GLOBAL store* LB_RESTRICT g, LB_CONSTANT_ARG Collision* k, int parity, LB_GLOBAL int* trouble,
                    LB_GLOBAL const int* LB_RESTRICT owner, int solids) {
    // each node once (one work item per node where the launch gives as many); no fluid inside spheres
    for (int x = LB_GLOBAL_ID; x < NX*NY*NZ; x += LB_GLOBAL_SIZE) {
        if (solids && owner[x] >= 0)
            continue;
        const int l = x % NZ, j = (x/NZ) % NY, i = x/(NY*NZ);
        calc f[15];
        for (int q = 0; q < 15; q++)
            f[q] = (calc) g[parity == 0 ? q*STRIDE + x : opposite(q)*STRIDE + neighbour(i, j, l, q, -1)];
        // D3Q15::prepare: the moments, summed pairwise, and Guo's half-force velocity
        calc drho, jx, jy, jz;
        moments(f, &drho, &jx, &jy, &jz);
        const calc rho = (calc) 1 + drho;
    #if FORCE
        const calc mx = fma(k->halfA[0], rho, jx), my = fma(k->halfA[1], rho, jy), mz = fma(k->halfA[2], rho, jz);
    #else
        const calc mx = jx, my = jy, mz = jz;
    #endif
        const calc mm = fma(mz, mz, fma(my, my, mx*mx));
        calc wd[3];
        for (int c = 0; c < 3; c++)
            wd[c] = k->weight[c]*drho;
    #if QUADRATIC
        const calc rhoInverse = (calc) 1/rho;
    #if FORCE
        const calc ux = fma(jx, rhoInverse, k->halfA[0]), uy = fma(jy, rhoInverse, k->halfA[1]), uz = fma(jz, rhoInverse, k->halfA[2]);
    #else
        const calc ux = jx*rhoInverse, uy = jy*rhoInverse, uz = jz*rhoInverse;
    #endif
        const calc isotropic = (calc) -1.5*fma(uz, uz, fma(uy, uy, ux*ux));
        calc wr[3];
        for (int c = 0; c < 3; c++)
            wr[c] = k->weight[c]*rho;
    #else
        const calc ux = 0, uy = 0, uz = 0;
    #endif
    #if FORCE
        const calc Fx = k->a[0]*rho, Fy = k->a[1]*rho, Fz = k->a[2]*rho;
    #if QUADRATIC
        const calc uF3 = (calc) -3*fma(uz, Fz, fma(uy, Fy, ux*Fx));
    #endif
    #else
        const calc Fx = 0, Fy = 0, Fz = 0;
    #endif
        // D3Q15::relaxRest
        {
    #if QUADRATIC
            const calc equilibrium = fma(wr[0], isotropic, wd[0]);
    #else
            const calc equilibrium = wd[0];
    #endif
            f[0] = fma(k->minusOmega, f[0] - equilibrium, f[0]);
    #if FORCE && QUADRATIC
            f[0] = fma(k->prefactor[0], uF3, f[0]);
    #endif
        }
        // D3Q15::relaxPair for the pairs (1,2) +-x, (3,4) +-y, (5,6) +-z, (7,8) +-(+++), (9,10) +-(++-),
        // (11,12) +-(+-+), (13,14) +-(-++)
        RELAX_PAIR(1, mx, ux, Fx, f[1], f[2]);
        RELAX_PAIR(1, my, uy, Fy, f[3], f[4]);
        RELAX_PAIR(1, mz, uz, Fz, f[5], f[6]);
        RELAX_PAIR(2, CDOT_PPP(mx, my, mz), CDOT_PPP(ux, uy, uz), CDOT_PPP(Fx, Fy, Fz), f[7], f[8]);
        RELAX_PAIR(2, CDOT_PPM(mx, my, mz), CDOT_PPM(ux, uy, uz), CDOT_PPM(Fx, Fy, Fz), f[9], f[10]);
        RELAX_PAIR(2, CDOT_PMP(mx, my, mz), CDOT_PMP(ux, uy, uz), CDOT_PMP(Fx, Fy, Fz), f[11], f[12]);
        RELAX_PAIR(2, CDOT_MPP(mx, my, mz), CDOT_MPP(ux, uy, uz), CDOT_MPP(Fx, Fy, Fz), f[13], f[14]);
        // D3Q15::stable: rho > 0 and |rho u|^2 < c_s^2 rho^2 (false for NaN)
        const calc cs2 = (calc) (1.0/3.0);
        if (!((rho > (calc) 0) && (mm < (cs2*rho)*rho)))
            LB_ATOMIC_MIN(trouble, x);
        for (int q = 0; q < 15; q++)
            g[parity == 0 ? opposite(q)*STRIDE + x : q*STRIDE + neighbour(i, j, l, q, +1)] = (store) f[q];
    }
}

/*
 * The wall links in pairs that swap places through the periodic storage (BoundaryLinks::WallPair): a
 * reads its place of this parity and writes the other, b the other way round, each less its shift;
 * both read before either writes: the same numbers as LBFluidT::bounceWalls, which reads every link
 * and then writes.
 */
LB_KERNEL void wallPairs(LB_GLOBAL store* LB_RESTRICT g, LB_GLOBAL const lb_int64* LB_RESTRICT places0, LB_GLOBAL const lb_int64* LB_RESTRICT places1,
                         LB_GLOBAL const calc* LB_RESTRICT shiftA, LB_GLOBAL const calc* LB_RESTRICT shiftB,
                         LB_GLOBAL const int* LB_RESTRICT nodeA, LB_GLOBAL const int* LB_RESTRICT nodeB, int count, int parity,
                         LB_GLOBAL const int* LB_RESTRICT owner, int solids) {
    for (int i = LB_GLOBAL_ID; i < count; i += LB_GLOBAL_SIZE) {
        const lb_int64 from = (parity == 0 ? places0[i] : places1[i]), to = (parity == 0 ? places1[i] : places0[i]);
        const calc a = (calc) g[from] - shiftA[i], b = (calc) g[to] - shiftB[i];
        if (!(solids && owner[nodeA[i]] >= 0)) // a link from a node inside a sphere carries no fluid
            g[to] = (store) a;
        if (!(solids && owner[nodeB[i]] >= 0))
            g[from] = (store) b;
    }
}

/*
 * The sphere links (LBFluidT::couple and bounceSpheres), one work item per sphere walking its links in
 * their order, so each sum is the host's, term for term: sphere s has the links [start[s], start[s+1]),
 * each with its direction q, its two places (post-collision population, where it bounces to) and its
 * arm about the sphere's anchor (half-integers). sums holds 12 numbers per sphere: F and T_A of
 * eq. 14 at rest from the coupling, and from the bounce-back in single-precision storage those of the
 * stored values' rounding (6-11).
 */
LB_CONSTANT_ARRAY calc weight[15] = {(calc) 2/(calc) 9, (calc) 1/(calc) 9, (calc) 1/(calc) 9, (calc) 1/(calc) 9, (calc) 1/(calc) 9,
                                     (calc) 1/(calc) 9, (calc) 1/(calc) 9, (calc) 1/(calc) 72, (calc) 1/(calc) 72, (calc) 1/(calc) 72,
                                     (calc) 1/(calc) 72, (calc) 1/(calc) 72, (calc) 1/(calc) 72, (calc) 1/(calc) 72, (calc) 1/(calc) 72};

/* c_q . (x, y, z) as D3Q15::cdot: the non-zero terms with their signs, in the order x, y, z. */
LB_DEVICE calc cdotq(int q, calc x, calc y, calc z) {
    const int sign[3] = {cx[q], cy[q], cz[q]};
    const calc v[3] = {x, y, z};
    calc sum = 0;
    int first = 1;
    for (int d = 0; d < 3; d++)
        if (sign[d] != 0) {
            sum = (first ? (sign[d] > 0 ? v[d] : -v[d]) : (sign[d] > 0 ? sum + v[d] : sum - v[d]));
            first = 0;
        }
    return sum;
}

/* Eq. 14 at rest: e = exchangedMomentum(q, g*, 0) = 2 (g* - 3 w 0) per link; keeps g* for the bounce-back. */
LB_KERNEL void sphereCouple(LB_GLOBAL const store* LB_RESTRICT g, LB_GLOBAL const int* LB_RESTRICT start, LB_GLOBAL const int* LB_RESTRICT end,
                            LB_GLOBAL const int* LB_RESTRICT dir,
                            LB_GLOBAL const lb_int64* LB_RESTRICT from, LB_GLOBAL const calc* LB_RESTRICT arm,
                            LB_GLOBAL calc* LB_RESTRICT post, LB_GLOBAL calc* LB_RESTRICT sums, int numSpheres) {
    for (int s = LB_GLOBAL_ID; s < numSpheres; s += LB_GLOBAL_SIZE) {
        calc F[3] = {0, 0, 0}, T[3] = {0, 0, 0};
        for (int l = start[s]; l < end[s]; l++) {
            const int q = dir[l];
            const calc gPost = (calc) g[from[l]];
            post[l] = gPost;
            const calc e = (calc) 2*(gPost - (calc) 3*weight[q]*(calc) 0);
            F[0] += e*(calc) cx[q];
            F[1] += e*(calc) cy[q];
            F[2] += e*(calc) cz[q];
            for (int d = 0; d < 3; d++)
                T[d] += e*arm[3*l+d];
        }
        for (int d = 0; d < 3; d++) {
            sums[12*s+d] = F[d];
            sums[12*s+3+d] = T[d];
        }
    }
}

/*
 * Eq. 13 from the moving surface, c.U_b = c.V + Omega.arm (motion: V at the anchor and Omega, 6 per
 * sphere); eq. 14's exchange at U_b is the wrench at rest less the drag times the twist (the host's
 * LBFluid::finishBounce); in single-precision storage the sphere also gets the difference between the
 * stored value and the exact one, summed here.
 */
LB_KERNEL void sphereBounce(LB_GLOBAL store* LB_RESTRICT g, LB_GLOBAL const int* LB_RESTRICT start, LB_GLOBAL const int* LB_RESTRICT end,
                            LB_GLOBAL const int* LB_RESTRICT dir,
                            LB_GLOBAL const lb_int64* LB_RESTRICT to, LB_GLOBAL const calc* LB_RESTRICT arm,
                            LB_GLOBAL const calc* LB_RESTRICT post, LB_GLOBAL const calc* LB_RESTRICT motion,
                            LB_GLOBAL calc* LB_RESTRICT sums, int numSpheres) {
    for (int s = LB_GLOBAL_ID; s < numSpheres; s += LB_GLOBAL_SIZE) {
        const calc V0 = motion[6*s], V1 = motion[6*s+1], V2 = motion[6*s+2];
        const calc W0 = motion[6*s+3], W1 = motion[6*s+4], W2 = motion[6*s+5];
        calc roundF[3] = {0, 0, 0}, roundT[3] = {0, 0, 0};
        for (int l = start[s]; l < end[s]; l++) {
            const int q = dir[l];
            const calc a0 = arm[3*l], a1 = arm[3*l+1], a2 = arm[3*l+2];
            const calc cu = cdotq(q, V0, V1, V2) + (W0*a0 + W1*a1 + W2*a2);
            const calc bounced = post[l] - (calc) 6*weight[q]*cu;
            const store stored = (store) bounced;
            g[to[l]] = stored;
#if !STORE_IS_DOUBLE && CALC_IS_DOUBLE
            const calc rounding = (calc) stored - bounced;
            if (rounding != 0) {
                roundF[0] += rounding*(calc) cx[q];
                roundF[1] += rounding*(calc) cy[q];
                roundF[2] += rounding*(calc) cz[q];
                roundT[0] += rounding*a0;
                roundT[1] += rounding*a1;
                roundT[2] += rounding*a2;
            }
#endif
        }
        for (int d = 0; d < 3; d++) {
            sums[12*s+6+d] = roundF[d];
            sums[12*s+9+d] = roundT[d];
        }
    }
}

/* The work group of sphereLinks (the host launches groups of 64) and its exact sums per sphere. */
#define LINK_GROUP 64
#define LINK_SUMS 42
#define LINK_RESULT 46

/* The fluid node x = y - c_q a link into the solid node y comes from, or -1 (beyond a wall, or not fluid). */
LB_DEVICE int linkSource(const int* y, int q, int walls, LB_GLOBAL const int* owner, int* x) {
    const int n[3] = {NX, NY, NZ}, c[3] = {cx[q], cy[q], cz[q]};
    for (int d = 0; d < 3; d++) {
        int v = y[d] - c[d];
        if (v < 0 || v >= n[d]) {
            if ((walls >> d) & 1)
                return -1;
            v += (v < 0 ? n[d] : -n[d]);
        }
        x[d] = v;
    }
    const int node = (x[0]*NY + x[1])*NZ + x[2];
    return owner[node] < 0 ? node : -1;
}

/*
 * The links of the spheres listed in which from the solid map, afresh (BoundaryLinks::buildSphere: a link
 * from each fluid node x = y - c_q, not beyond a wall, into each node y of the sphere, ordered by (y, q)),
 * one work group per sphere. box, 20 ints per sphere (from the host's SolidMap::reach): lo[3] and length[3] of the box of
 * nodes the sphere can reach, rotation[3] (where along each axis the wrapped coordinates begin to ascend,
 * so that the box is walked in node order), above[3] and below[3] (on a periodic axis a link whose
 * 2b = 2x + c_q lies above 'above' is taken one box down, below 'below' one up: the image nearest the
 * centre, as BoundaryLinks::makeLink has it), the first place of its links, 3 unused, and its capacity
 * (the image's whole boxes, which BoundaryLinks adds to b, cancel in the arms; the host adds them to A). The group walks the box in chunks of LINK_GROUP nodes, each
 * item a node, and places each node's links after those of the nodes before it (an ordered prefix sum).
 * Then the links' arms about the anchor A (the first link's boundary point), (b - A) x c_q, and the
 * exact sums of BoundaryLinks::LinkMoments in integers (half-integer arms doubled): per speed cc (6),
 * 2 ca (9), 4 aa (6). result, 46 per sphere: the number of links (more than the capacity: none were
 * kept, the host makes room), 2A on the grid, the 42 sums; end: where its links end. The numBuilt spheres to build
 * follow the boxes in box.
 */
LB_KERNEL void sphereLinks(LB_GLOBAL const int* LB_RESTRICT owner, LB_GLOBAL const int* LB_RESTRICT box, int walls,
                           LB_GLOBAL int* LB_RESTRICT dir, LB_GLOBAL lb_int64* LB_RESTRICT slot0, LB_GLOBAL lb_int64* LB_RESTRICT slot1,
                           LB_GLOBAL calc* LB_RESTRICT arm, LB_GLOBAL int* LB_RESTRICT end, LB_GLOBAL lb_int64* LB_RESTRICT result,
                           int numSpheres, int numBuilt) {
    LB_LOCAL int offset[LINK_GROUP];
    LB_LOCAL int total[1];
    LB_LOCAL lb_int64 partial[LINK_SUMS*LINK_GROUP];
    const int item = LB_LOCAL_ID;
    const int n[3] = {NX, NY, NZ};
    LB_GLOBAL const int* which = box + 20*numSpheres; // the spheres to build, after the boxes
    for (int built = LB_GROUP_ID; built < numBuilt; built += LB_NUM_GROUPS) {
        const int s = which[built];
        LB_GLOBAL const int* b = box + 20*s;
        const int places = b[3]*b[4]*b[5], start = b[15], capacity = b[19];
        int count = 0;
        for (int first = 0; first < places; first += LINK_GROUP) {
            const int u = first + item;
            int y[3] = {0, 0, 0}, x[3], inside = 0, links = 0;
            if (u < places) {
                const int t[3] = {u/(b[4]*b[5]), (u/b[5]) % b[4], u % b[5]};
                for (int d = 0; d < 3; d++) {
                    const int v = b[d] + (t[d] + b[6+d]) % b[3+d];
                    y[d] = (v < 0 ? v + n[d] : (v >= n[d] ? v - n[d] : v));
                }
                inside = (y[0]*NY + y[1])*NZ + y[2];
                if (owner[inside] == s)
                    for (int q = 1; q < 15; q++)
                        links += (linkSource(y, q, walls, owner, x) >= 0);
            }
            offset[item] = links;
            LB_BARRIER;
            if (item == 0) {
                int sum = 0;
                for (int i = 0; i < LINK_GROUP; i++) {
                    const int here = offset[i];
                    offset[i] = sum;
                    sum += here;
                }
                total[0] = sum;
            }
            LB_BARRIER;
            if (links > 0) {
                int l = count + offset[item];
                for (int q = 1; q < 15; q++) {
                    const int from = linkSource(y, q, walls, owner, x);
                    if (from < 0)
                        continue;
                    if (l < capacity) {
                        const int at = start + l;
                        dir[at] = q;
                        slot0[at] = opposite(q)*STRIDE + from;   // PopulationLayout(even).post(q, x)
                        slot1[at] = q*STRIDE + inside;           // PopulationLayout(even).bounced(q, x)
                        const int c[3] = {cx[q], cy[q], cz[q]};
                        for (int d = 0; d < 3; d++) {
                            int twice = 2*x[d] + c[d]; // 2b, b = x + c/2
                            if (!((walls >> d) & 1))
                                twice += (twice > b[9+d] ? -2*n[d] : (twice < b[12+d] ? 2*n[d] : 0));
                            arm[3*at+d] = (calc) twice; // 2b, until the arms below (the image's whole boxes cancel in b - A)
                        }
                    }
                    l++;
                }
            }
            count += total[0];
            LB_BARRIER;
        }
        if (count > capacity) {
            if (item == 0) {
                result[LINK_RESULT*s] = count;
                end[s] = start;
            }
            continue;
        }
        int A[3] = {0, 0, 0};
        if (count > 0)
            for (int d = 0; d < 3; d++)
                A[d] = (int) arm[3*start+d];
        LB_BARRIER;
        lb_int64 p[LINK_SUMS]; // 4 a a grows as the radius^4: 32 bits would overflow from a radius of about 140
        for (int k = 0; k < LINK_SUMS; k++)
            p[k] = 0;
        for (int l = item; l < count; l += LINK_GROUP) {
            const int at = start + l, q = dir[at];
            const int c[3] = {cx[q], cy[q], cz[q]};
            int r[3], a[3];
            for (int d = 0; d < 3; d++)
                r[d] = (int) arm[3*at+d] - A[d]; // 2 (b - A)
            a[0] = r[1]*c[2] - r[2]*c[1];           // 2 (b - A) x c
            a[1] = r[2]*c[0] - r[0]*c[2];
            a[2] = r[0]*c[1] - r[1]*c[0];
            for (int d = 0; d < 3; d++)
                arm[3*at+d] = (calc) a[d]*(calc) 0.5;
            const int base = (c[0]*c[0] + c[1]*c[1] + c[2]*c[2] == 1 ? 0 : 21);
            int k = base;
            for (int i = 0; i < 3; i++)
                for (int j = i; j < 3; j++) {
                    p[k] += c[i]*c[j];
                    p[k+15] += (lb_int64) a[i]*a[j];
                    k++;
                }
            for (int i = 0; i < 3; i++)
                for (int j = 0; j < 3; j++)
                    p[base+6+3*i+j] += c[i]*a[j];
        }
        for (int k = 0; k < LINK_SUMS; k++)
            partial[k*LINK_GROUP+item] = p[k];
        LB_BARRIER;
        if (item < LINK_SUMS) {
            lb_int64 sum = 0;
            for (int i = 0; i < LINK_GROUP; i++)
                sum += partial[item*LINK_GROUP+i];
            result[LINK_RESULT*s+4+item] = sum;
        }
        if (item == 0) {
            result[LINK_RESULT*s] = count;
            for (int d = 0; d < 3; d++)
                result[LINK_RESULT*s+1+d] = A[d];
            end[s] = start + count;
        }
        LB_BARRIER;
    }
}

/* Where the coming sweep (of this parity) reads population q of node x (PopulationLayout::pre). */
LB_DEVICE lb_int64 preSlot(int q, int x, int parity) {
    const int l = x % NZ, j = (x/NZ) % NY, i = x/(NY*NZ);
    return parity == 0 ? q*STRIDE + x : opposite(q)*STRIDE + neighbour(i, j, l, q, -1);
}

/* Density and velocity of a node, D3Q15::moments(g, a, rho, u): u = j/rho + a/2, one division. */
LB_DEVICE void nodeMoments(LB_GLOBAL const store* g, LB_CONSTANT_ARG Collision* k, int parity, int x, calc* rho, calc* u) {
    calc f[15];
    for (int q = 0; q < 15; q++)
        f[q] = (calc) g[preSlot(q, x, parity)];
    calc drho, jx, jy, jz;
    moments(f, &drho, &jx, &jy, &jz);
    *rho = (calc) 1 + drho;
    const calc rhoInverse = (calc) 1 / *rho;
    u[0] = jx*rhoInverse + k->halfA[0];
    u[1] = jy*rhoInverse + k->halfA[1];
    u[2] = jz*rhoInverse + k->halfA[2];
}

/* The zero-centred equilibrium of population q (D3Q15::equilibrium, eq. 8; linear for Stokes runs). */
LB_DEVICE calc equilibrium(int q, calc rho, calc u0, calc u1, calc u2) {
    const calc drho = rho - (calc) 1;
#if QUADRATIC
    const calc cu = cdotq(q, u0, u1, u2), uu = u0*u0 + u1*u1 + u2*u2;
    return weight[q]*(drho + rho*(((calc) 3*cu + ((calc) 4.5*cu)*cu) - (calc) 1.5*uu));
#else
    return weight[q]*(drho + (calc) 3*cdotq(q, rho*u0, rho*u1, rho*u2));
#endif
}

/* x - R along an axis, the nearest periodic image unless the axis has walls (SolidMap::separation). */
LB_DEVICE calc separation(int axis, int x, calc R, int walls) {
    calc d = (calc) x - R;
    const int n = (axis == 0 ? NX : (axis == 1 ? NY : NZ));
    if (!((walls >> axis) & 1))
        d -= (calc) n*floor(d/(calc) n + (calc) 0.5);
    return d;
}

/* a x b (the core's cross). */
LB_DEVICE void crossProduct(const calc* a, const calc* b, calc* out) {
    out[0] = a[1]*b[2] - a[2]*b[1];
    out[1] = a[2]*b[0] - a[0]*b[2];
    out[2] = a[0]*b[1] - a[1]*b[0];
}

/*
 * Eq. 15 at the nodes a move turns from fluid to solid or back (LBFluid::coverOrUncover), one work item
 * per node; each reads its own populations and those of neighbours fluid before and after, and writes its
 * own. owner: the map with the turned nodes marked (solid after the move: its new owner; solid only before:
 * -2), so that exactly the nodes fluid before and after read -1. turned: 3 ints per node, its index, its
 * owner before (-1: fluid) and its mark. spheres: 9 numbers per sphere after the move (centre, velocity, spin). walls: bit d for walls on
 * axis d. impulse: 6 per node, its impulse on the sphere (none without impulses, a placement).
 */
LB_KERNEL void coverUncover(LB_GLOBAL store* LB_RESTRICT g, LB_CONSTANT_ARG Collision* k, int parity, LB_GLOBAL const int* LB_RESTRICT owner,
                            LB_GLOBAL const int* LB_RESTRICT turned, LB_GLOBAL const calc* LB_RESTRICT spheres, int walls, int impulses,
                            LB_GLOBAL calc* LB_RESTRICT impulse, int count) {
    for (int n = LB_GLOBAL_ID; n < count; n += LB_GLOBAL_SIZE) {
        LB_GLOBAL const int* before = turned + 3*n + 1;
        LB_GLOBAL const int* after = turned + 3*n + 2; // the mark: the owner after, or -2 if fluid after
        const int x = turned[3*n];
        const int at[3] = {x/(NY*NZ), (x/NZ) % NY, x % NZ};
        calc w[6] = {0, 0, 0, 0, 0, 0};
        if (after[0] >= 0) {
            // covered: the node's momentum rho u goes to the sphere, with its torque about the centre
            if (impulses) {
                LB_GLOBAL const calc* S = spheres + 9*after[0];
                calc rho, u[3], m[3], r[3], t[3];
                nodeMoments(g, k, parity, x, &rho, u);
                for (int d = 0; d < 3; d++) {
                    m[d] = rho*u[d];
                    r[d] = separation(d, at[d], S[d], walls);
                }
                crossProduct(r, m, t);
                for (int d = 0; d < 3; d++) {
                    w[d] = (calc) 0 + m[d];
                    w[3+d] = (calc) 0 + t[d];
                }
            }
        }
        else {
            // uncovered: f^eq(rho_new, U_b(x)), rho_new the mean density of the neighbours fluid before and after
            LB_GLOBAL const calc* S = spheres + 9*before[0];
            calc rhoNew = 1, ub[3] = {0, 0, 0}, r[3];
            for (int d = 0; d < 3; d++)
                r[d] = separation(d, at[d], S[d], walls);
            if (impulses) {
                calc rhoSum = 0;
                int neighbours = 0;
                for (int q = 1; q < 15; q++) {
                    const int step[3] = {cx[q], cy[q], cz[q]};
                    const int size[3] = {NX, NY, NZ};
                    int crosses = 0;
                    for (int d = 0; d < 3; d++)
                        crosses |= (((walls >> d) & 1) && (at[d] + step[d] < 0 || at[d] + step[d] >= size[d]));
                    if (crosses)
                        continue;
                    const int next = neighbour(at[0], at[1], at[2], q, 1);
                    if (owner[next] == -1) {
                        calc rho, u[3];
                        nodeMoments(g, k, parity, next, &rho, u);
                        rhoSum += rho;
                        neighbours++;
                    }
                }
                if (neighbours > 0)
                    rhoNew = rhoSum/(calc) neighbours;
                const calc spin[3] = {S[6], S[7], S[8]};
                crossProduct(spin, r, ub);
                for (int d = 0; d < 3; d++)
                    ub[d] += S[3+d];
            }
            // so that the node's velocity u = j/rho + a/2 is U_b
            const calc u0 = ub[0] - k->halfA[0], u1 = ub[1] - k->halfA[1], u2 = ub[2] - k->halfA[2];
            for (int q = 0; q < 15; q++)
                g[preSlot(q, x, parity)] = (store) equilibrium(q, rhoNew, u0, u1, u2);
            if (impulses) {
                calc m[3], t[3];
                for (int d = 0; d < 3; d++)
                    m[d] = rhoNew*ub[d];
#if !STORE_IS_DOUBLE
                // the sphere pays what the node holds after rounding
                calc rho, u[3];
                nodeMoments(g, k, parity, x, &rho, u);
                for (int d = 0; d < 3; d++)
                    m[d] = rho*u[d];
#endif
                crossProduct(r, m, t);
                for (int d = 0; d < 3; d++) {
                    w[d] = (calc) 0 - m[d];
                    w[3+d] = (calc) 0 - t[d];
                }
            }
        }
        for (int a = 0; a < 6; a++)
            impulse[6*n+a] = w[a];
    }
}

/* The solid map at the nodes a move changed, or marked for eq. 15: records of stride ints, the node first, its owner at field. */
LB_KERNEL void setOwners(LB_GLOBAL int* LB_RESTRICT owner, LB_GLOBAL const int* LB_RESTRICT records, int stride, int field, int count) {
    for (int i = LB_GLOBAL_ID; i < count; i += LB_GLOBAL_SIZE)
        owner[records[stride*i]] = records[stride*i + field]; // (node, ..., owner at field, ...)
}
