/*
 * The CPU platform's row sweep, compiled once per instruction set (CMakeLists.txt): OPENMMLB_VECTOR_BYTES
 * sets the vector width, OPENMMLB_SWEEP_TABLE names this build's table of variants (CpuSweep.h).
 */

#include "CpuSweep.h"
#include "openmmlb/D3Q15.h"
#include <cmath>
#include <cstring>
#include <type_traits>
#include <utility>
#if defined(__AVX2__) || defined(__AVX512F__)
#include <immintrin.h>
#endif

// The odd sweep's loads shifted by one node along z: from two aligned loads and one two-register
// permutation where that is one instruction (AVX-512's vpermt2), else as unaligned loads.
#if !defined(OPENMMLB_SHIFT_BY_PERMUTE)
#define OPENMMLB_SHIFT_BY_PERMUTE (OPENMMLB_VECTOR_BYTES == 64)
#endif
// The collision in two passes over the populations (moments, then the pairs reloaded from L1) where
// the registers cannot hold a node's 15 vectors and its moments at once (16 on AVX2 and SSE2).
#if !defined(OPENMMLB_TWO_PASS)
#define OPENMMLB_TWO_PASS (OPENMMLB_VECTOR_BYTES < 64)
#endif
// Software prefetch into L1, this many cache lines ahead in each of the 15 streams (0: none): one core's
// hardware prefetcher keeps too few lines of 15 streams in flight (measured on the development machine,
// 128^3, 1 thread, medians of 3 runs interleaved, none / 4 / 8 / 16 lines: AVX2 double linear 39 / 44 /
// 41 / 39 MLUPS, double quadratic 27 / 34 / 30 / 25; AVX-512 double quadratic 33 / 51 / 44 / 48).
#if !defined(OPENMMLB_PREFETCH_LINES)
#define OPENMMLB_PREFETCH_LINES 4
#endif
#if !defined(OPENMMLB_VECTOR_BYTES) || !defined(OPENMMLB_SWEEP_TABLE)
#error "CpuSweep.cpp is compiled with -DOPENMMLB_VECTOR_BYTES=... -DOPENMMLB_SWEEP_TABLE=... (see CMakeLists.txt)"
#endif

using namespace OpenMMLB;
using namespace std;
namespace lattice = OpenMMLB::D3Q15;

namespace {


/** Vectors of this build's width (OPENMMLB_VECTOR_BYTES: 64 for AVX-512, 32 for AVX2, 16 for
 *  SSE2) in GCC's vector extension. */
template <class Real>
struct Vector {
    typedef Real type __attribute__((vector_size(OPENMMLB_VECTOR_BYTES)));
    static constexpr int width = OPENMMLB_VECTOR_BYTES/sizeof(Real);
};

template <class V>
inline V load(const void* p) {
    V v;
    memcpy(&v, p, sizeof(V));
    return v;
}

template <class V>
inline void store(void* p, const V& v) {
    memcpy(p, &v, sizeof(V));
}

/** Permutations of two vectors a, b: previous() = (a[W-1], b[0..W-2]), next() = (a[1..W-1], b[0]). */
template <class Index, int W, size_t... l>
constexpr Index lanesFrom(int first, std::index_sequence<l...>) {
    return Index{(first + (int) l)...};
}
template <class Real>
struct Lanes {
    typedef typename std::conditional<sizeof(Real) == 8, long long, int>::type index;
    static constexpr int W = Vector<Real>::width;
    typedef index mask __attribute__((vector_size(OPENMMLB_VECTOR_BYTES)));
    static constexpr mask previous() {
        return lanesFrom<mask, W>(W-1, std::make_index_sequence<W>());
    }
    static constexpr mask next() {
        return lanesFrom<mask, W>(1, std::make_index_sequence<W>());
    }
};

/**
 * The lanes of a vector whose bit is set in mask, loaded from p (the others are 0 and their memory is
 * not touched) and stored to p (the others left alone). With AVX-512 these are single instructions.
 */
#if defined(__AVX512F__)
inline Vector<double>::type loadMasked(const double* p, unsigned mask) {
    return (Vector<double>::type) _mm512_maskz_loadu_pd((__mmask8) mask, p);
}
inline Vector<float>::type loadMasked(const float* p, unsigned mask) {
    return (Vector<float>::type) _mm512_maskz_loadu_ps((__mmask16) mask, p);
}
inline void storeMasked(double* p, const Vector<double>::type& v, unsigned mask) {
    _mm512_mask_storeu_pd(p, (__mmask8) mask, (__m512d) v);
}
inline void storeMasked(float* p, const Vector<float>::type& v, unsigned mask) {
    _mm512_mask_storeu_ps(p, (__mmask16) mask, (__m512) v);
}
inline double firstLane(const Vector<double>::type& v) {
    return _mm512_cvtsd_f64((__m512d) v);
}
inline float firstLane(const Vector<float>::type& v) {
    return _mm512_cvtss_f32((__m512) v);
}
inline double lastLane(const Vector<double>::type& v) {
    const __m512i i = _mm512_castpd_si512((__m512d) v);
    return _mm512_cvtsd_f64(_mm512_castsi512_pd(_mm512_alignr_epi64(i, i, 7)));
}
inline float lastLane(const Vector<float>::type& v) {
    const __m512i i = _mm512_castps_si512((__m512) v);
    return _mm512_cvtss_f32(_mm512_castsi512_ps(_mm512_alignr_epi32(i, i, 15)));
}
#else
#if defined(__AVX2__)
// AVX2's masked loads and stores (vmaskmov): the lanes whose mask element has its sign bit set.
inline __m256i laneMask64(unsigned mask) {
    const __m256i bit = _mm256_set_epi64x(8, 4, 2, 1);
    return _mm256_cmpeq_epi64(_mm256_and_si256(_mm256_set1_epi64x(mask), bit), bit);
}
inline __m256i laneMask32(unsigned mask) {
    const __m256i bit = _mm256_set_epi32(128, 64, 32, 16, 8, 4, 2, 1);
    return _mm256_cmpeq_epi32(_mm256_and_si256(_mm256_set1_epi32(mask), bit), bit);
}
inline Vector<double>::type loadMasked(const double* p, unsigned mask) {
    return (Vector<double>::type) _mm256_maskload_pd(p, laneMask64(mask));
}
inline Vector<float>::type loadMasked(const float* p, unsigned mask) {
    return (Vector<float>::type) _mm256_maskload_ps(p, laneMask32(mask));
}
inline void storeMasked(double* p, const Vector<double>::type& v, unsigned mask) {
    _mm256_maskstore_pd(p, laneMask64(mask), (__m256d) v);
}
inline void storeMasked(float* p, const Vector<float>::type& v, unsigned mask) {
    _mm256_maskstore_ps(p, laneMask32(mask), (__m256) v);
}
#else
template <class Real>
inline typename Vector<Real>::type loadMasked(const Real* p, unsigned mask) {
    typename Vector<Real>::type v = {};
    for (int i = 0; i < Vector<Real>::width; i++)
        if ((mask >> i) & 1)
            v[i] = p[i];
    return v;
}
template <class Real>
inline void storeMasked(Real* p, const typename Vector<Real>::type& v, unsigned mask) {
    for (int i = 0; i < Vector<Real>::width; i++)
        if ((mask >> i) & 1)
            p[i] = v[i];
}
#endif
template <class V>
inline auto firstLane(const V& v) -> decltype(v[0]) {
    return v[0];
}
template <class V>
inline auto lastLane(const V& v) -> decltype(v[0]) {
    return v[sizeof(V)/sizeof(v[0])-1];
}
#endif

#if defined(__FMA__)
/** The vector FMA instruction on a native vector (AVX-512: 64 bytes, AVX2: 32). */
inline Vector<double>::type nativeMulAdd(const Vector<double>::type& a, const Vector<double>::type& b, const Vector<double>::type& c) {
#if defined(__AVX512F__)
    return (Vector<double>::type) _mm512_fmadd_pd((__m512d) a, (__m512d) b, (__m512d) c);
#else
    return (Vector<double>::type) _mm256_fmadd_pd((__m256d) a, (__m256d) b, (__m256d) c);
#endif
}
inline Vector<float>::type nativeMulAdd(const Vector<float>::type& a, const Vector<float>::type& b, const Vector<float>::type& c) {
#if defined(__AVX512F__)
    return (Vector<float>::type) _mm512_fmadd_ps((__m512) a, (__m512) b, (__m512) c);
#else
    return (Vector<float>::type) _mm256_fmadd_ps((__m256) a, (__m256) b, (__m256) c);
#endif
}
#endif


/** p, as a value the compiler cannot see through: a load from it is a new load, not the last one reused. */
template <class P>
inline P* reloaded(P* p) {
    asm("" : "+r"(p));
    return p;
}

/** The double-precision counterpart of a float or a vector of floats (of double and its vectors: themselves). */
template <class T>
struct Wide {
    typedef T type;
    static type of(const T& x) { return x; }
    static T back(const type& x) { return x; }
};
template <>
struct Wide<float> {
    typedef double type;
    static type of(float x) { return x; }
    static float back(type x) { return (float) x; }
};
template <>
struct Wide<Vector<float>::type> {
    typedef double type __attribute__((vector_size(2*sizeof(Vector<float>::type))));
    static type of(const Vector<float>::type& x) { return __builtin_convertvector(x, type); }
    static Vector<float>::type back(const type& x) { return __builtin_convertvector(x, Vector<float>::type); }
};

} // namespace

#if defined(__FMA__)
/** D3Q15::mulAdd on this build's vectors and on the double vectors twice their size (Wider): native FMA instructions. */
template <class V>
struct FusedMultiplyAddByParts {
    typedef typename std::remove_reference<decltype(V{}[0])>::type Real;
    typedef typename Vector<Real>::type Native;
    static constexpr int parts = sizeof(V)/sizeof(Native);
    static inline __attribute__((always_inline)) V apply(const V& a, const V& b, const V& c) {
        Native pa[parts], pb[parts], pc[parts];
        memcpy(pa, &a, sizeof(V));
        memcpy(pb, &b, sizeof(V));
        memcpy(pc, &c, sizeof(V));
        for (int p = 0; p < parts; p++)
            pa[p] = nativeMulAdd(pa[p], pb[p], pc[p]);
        V r;
        memcpy(&r, pa, sizeof(V));
        return r;
    }
};
template <>
struct OpenMMLB::D3Q15::FusedMultiplyAdd<Vector<double>::type> : FusedMultiplyAddByParts<Vector<double>::type> {};
template <>
struct OpenMMLB::D3Q15::FusedMultiplyAdd<Vector<float>::type> : FusedMultiplyAddByParts<Vector<float>::type> {};
template <>
struct OpenMMLB::D3Q15::FusedMultiplyAdd<Wide<Vector<float>::type>::type> : FusedMultiplyAddByParts<Wide<Vector<float>::type>::type> {};
#endif

namespace {

using lattice::Collision;


/**
 * One row of the grid (fixed i, j; z = 0 .. nz-1) for one parity: the row's 15 input and output
 * streams, in[q][z] holding f_q of node z and out[q][z] receiving f*_q, before the shift along z by
 * -c_z (input) and +c_z (output) of an odd sweep, which wraps around the row's ends.
 */
template <class Real, bool Quadratic, bool Force, int Parity, bool Wider>
struct Row {
    typedef typename Vector<Real>::type V;
    static constexpr int W = Vector<Real>::width;
    static constexpr unsigned all = (1u << W) - 1;
    // In both parities the row's output stream q is its input stream opposite(q) (the AA layout: even,
    // g_q read and f*_q written at the node's opposite place; odd, the same rows and arrays with c
    // reversed), so 15 pointers serve both, which the registers of AVX2 and SSE2 nearly hold.
    Real* in[lattice::Q];
    Real* out(int q) const {
        return in[lattice::opposite(q)];
    }
    int nz;
    const int* owner;   // of this row's nodes, or NULL if the row has no solid node
    Real* rhoRow;
    Real* mmRow;
    const Collision<Real>* k;
    const Collision<double>* kDouble; // for Wider
    typedef typename Lanes<Real>::mask Mask;
    Mask bad;           // lanes that met an unstable node (all bits set)
    bool aligned;       // whether the rows start on 64-byte boundaries

    /**
     * Where a vector of nodes sits in its row, which decides how its shifted streams are loaded and
     * stored: Inside (nothing wraps; unaligned loads), RowStart (an odd sweep's first vector: reads
     * and writes at z - 1 wrap to the row's end), RowEnd (its last: z + 1 wraps to the start),
     * AlignedInside (inside, rows 64-byte aligned: shifted loads from two aligned ones and a permutation).
     */
    enum Edge {Inside = 0, RowStart = 1, RowEnd = 2, AlignedInside = 3};
    static constexpr int shift(int q) {
        return Parity == 0 ? 0 : lattice::c[q][2];
    }
    /** The lanes of a vector at z0 whose node is fluid (a solid node computes the fluid at rest). */
    unsigned fluidLanes(int z0, unsigned lanes) const {
        if (owner == NULL)
            return lanes;
#if defined(__AVX512F__)
        if (lanes == all) {
            if (W == 8)
                return _mm256_cmplt_epi32_mask(_mm256_loadu_si256((const __m256i*) (owner + z0)), _mm256_setzero_si256());
            return _mm512_cmplt_epi32_mask(_mm512_loadu_si512(owner + z0), _mm512_setzero_si512());
        }
#elif defined(__AVX2__)
        if (lanes == all) {
            // the sign bits of the owners: set for fluid (-1)
            if (W == 4)
                return _mm_movemask_ps(_mm_castsi128_ps(_mm_loadu_si128((const __m128i*) (owner + z0))));
            return _mm256_movemask_ps(_mm256_castsi256_ps(_mm256_loadu_si256((const __m256i*) (owner + z0))));
        }
#endif
        unsigned fluid = lanes;
        for (int l = 0; l < W; l++)
            if (((lanes >> l) & 1) && owner[z0+l] >= 0)
                fluid &= ~(1u << l);
        return fluid;
    }
    /**
     * Collide the nodes z0 .. z0+W-1 in the lanes given, at the place Edge in the row. Full: all
     * lanes, all fluid (plain loads and stores).
     */
    template <int Edge, bool Full>
    inline __attribute__((always_inline)) void collideVector(int z0, unsigned lanes, const Collision<V>& kv) {
        if (OPENMMLB_TWO_PASS && Full && Edge == Inside && !Wider) {
            twoPass(z0, kv);
            return;
        }
        const unsigned fluid = (Full ? all : fluidLanes(z0, lanes));
        V f[lattice::Q];
#pragma GCC unroll 15
        for (int q = 0; q < lattice::Q; q++) {
            const Real* p = in[q] + z0 - shift(q);
            if (Edge == AlignedInside && shift(q) != 0) {
                // aligned loads of the two vectors the shifted one straddles, then one permutation
                f[q] = shifted(in[q] + z0, shift(q));
            }
            else if (Full && Edge == RowStart && shift(q) == 1)
                f[q] = __builtin_shuffle(load<V>(in[q] + nz - W), load<V>(in[q]), Lanes<Real>::previous()); // (z = nz-1, 0, .. W-2)
            else if (Full && Edge == RowEnd && shift(q) == -1)
                f[q] = __builtin_shuffle(load<V>(in[q] + nz - W), load<V>(in[q]), Lanes<Real>::next());     // (nz-W+1, .. nz-1, 0)
            else if (Edge == RowStart && shift(q) == 1) {
                f[q] = loadMasked(p, fluid & ~1u);
                if (fluid & 1)
                    f[q][0] = in[q][nz-1];
            }
            else if (Edge == RowEnd && shift(q) == -1) {
                f[q] = loadMasked(p, fluid & ~(1u << (W-1)));
                if ((fluid >> (W-1)) & 1)
                    f[q][W-1] = in[q][0];
            }
            else if (Full)
                f[q] = load<V>(p);
            else
                f[q] = loadMasked(p, fluid);
        }
        V rho, mm;
        collide(f, rho, mm, kv);
        // NaN included (inactive lanes hold the fluid at rest)
        bad |= (Mask) ~lattice::stable<Real>(rho, mm);
        if (Full && Edge == Inside) {
            store(rhoRow + z0, rho);
            store(mmRow + z0, mm);
        }
        else {
            storeMasked(rhoRow + z0, rho, lanes);
            storeMasked(mmRow + z0, mm, lanes);
        }
#pragma GCC unroll 15
        for (int q = 0; q < lattice::Q; q++) {
            Real* p = out(q) + z0 + shift(q);
            if (Edge == RowStart && shift(q) == -1) {
                storeMasked(p, f[q], lanes & ~1u);
                out(q)[nz-1] = firstLane(f[q]);
            }
            else if (Edge == RowEnd && shift(q) == 1) {
                storeMasked(p, f[q], lanes & ~(1u << (W-1)));
                out(q)[0] = lastLane(f[q]);
            }
            else if (Full)
                store(p, f[q]);
            else
                storeMasked(p, f[q], lanes);
        }
    }
    /**
     * A full vector of fluid nodes with nothing wrapping, in two passes: the moments from the 15
     * populations, then each pair loaded again (from L1) and collided. The same functions as
     * collide() in the same order, so the same bits; only fewer registers live at once.
     */
    inline __attribute__((always_inline)) void twoPass(int z0, const Collision<V>& kv) {
        V f[lattice::Q], mm;
#pragma GCC unroll 15
        for (int q = 0; q < lattice::Q; q++)
            f[q] = load<V>(in[q] + z0 - shift(q));
        lattice::NodeMoments<V> s;
        lattice::prepare<Real, V, Quadratic, Force>(f, kv, s, mm);
        bad |= (Mask) ~lattice::stable<Real>(s.rho, mm);
        store(rhoRow + z0, s.rho);
        store(mmRow + z0, mm);
        // a pair's two outputs go where its two inputs were read (the AA layout), so each pair is
        // read again before it is written and after the pairs before it are
        store(out(0) + z0, lattice::relaxRest<Real, V, Quadratic, Force>(load<V>(reloaded(in[0] + z0)), s, kv));
#pragma GCC unroll 7
        for (int q = 1; q < lattice::Q; q += 2) {
            V plus = load<V>(reloaded(in[q] + z0 - shift(q))), minus = load<V>(reloaded(in[q+1] + z0 - shift(q+1)));
            lattice::relaxPair<Real, V, Quadratic, Force>(q, plus, minus, s, kv);
            store(out(q) + z0 + shift(q), plus);
            store(out(q+1) + z0 + shift(q+1), minus);
        }
    }
    /**
     * The collision of one node or vector. Wider (single precision with spheres): in double from the
     * stored floats, rounded once, as LBFluidT::sweep does; so the fluid's momentum changes only by the
     * unbiased rounding of its stored populations, bit for bit as on the Reference platform.
     */
    template <class T, class K>
    inline __attribute__((always_inline)) void collide(T f[lattice::Q], T& rho, T& mm, const K& kv) {
        if (!Wider) {
            lattice::collide<Real, T, Quadratic, Force>(f, kv, rho, mm); // the Reference platform's function
            return;
        }
        typedef Wide<T> W;
        typename W::type wide[lattice::Q], rhoWide, mmWide;
        for (int q = 0; q < lattice::Q; q++)
            wide[q] = W::of(f[q]);
        lattice::collide<double, typename W::type, Quadratic, Force>(wide, *kDouble, rhoWide, mmWide);
        for (int q = 0; q < lattice::Q; q++)
            f[q] = W::back(wide[q]);
        rho = W::back(rhoWide);
        mm = W::back(mmWide);
    }
    /** The vector at p - s (s = +-1) from the aligned vectors at p - W, p and p + W. */
    static inline V shifted(const Real* p, int s) {
        const V a = load<V>(p);
        if (s == 1)
            return __builtin_shuffle(load<V>(p - W), a, Lanes<Real>::previous());
        return __builtin_shuffle(a, load<V>(p + W), Lanes<Real>::next());
    }
    /** Where the vector at z0 starts a cache line: the line OPENMMLB_PREFETCH_LINES on in each stream, into L1. */
    inline __attribute__((always_inline)) void prefetchAhead(int z0) const {
        constexpr int perLine = 64/sizeof(Real);
        if (OPENMMLB_PREFETCH_LINES == 0 || (W < perLine && z0 % perLine != 0))
            return;
#pragma GCC unroll 15
        for (int q = 0; q < lattice::Q; q++)
            __builtin_prefetch(in[q] + z0 + OPENMMLB_PREFETCH_LINES*perLine, 0, 3);
    }
    /** The nodes zBegin .. zEnd-1, where nothing wraps. */
    void inside(int zBegin, int zEnd, const Collision<V>& kv) {
        int z = zBegin;
        // (shifted loads only in an odd sweep, by permutation only where the build does so: the aligned
        // loops are not compiled where they cannot run, which keeps the build's time down)
        constexpr bool permute = (OPENMMLB_SHIFT_BY_PERMUTE && Parity == 1);
        if (permute && owner == NULL && aligned)
            for (; z+W <= zEnd; z += W) {
                prefetchAhead(z);
                collideVector<AlignedInside, true>(z, all, kv);
            }
        if (permute && owner != NULL && aligned)
            for (; z+W <= zEnd; z += W) {
                prefetchAhead(z);
                // a row with solid nodes: most of its vectors are still all fluid
                if (fluidLanes(z, all) == all)
                    collideVector<AlignedInside, true>(z, all, kv);
                else
                    collideVector<Inside, false>(z, all, kv);
            }
        if (owner == NULL)
            for (; z+W <= zEnd; z += W) {
                prefetchAhead(z);
                collideVector<Inside, true>(z, all, kv);
            }
        for (; z+W <= zEnd; z += W) {
            prefetchAhead(z);
            // a row with solid nodes: most of its vectors are still all fluid
            if (fluidLanes(z, all) == all)
                collideVector<Inside, true>(z, all, kv);
            else
                collideVector<Inside, false>(z, all, kv);
        }
        if (z < zEnd)
            collideVector<Inside, false>(z, (1u << (zEnd-z)) - 1, kv);
    }
    /** One node (rows too short for vectors). */
    void node(int z) {
        const bool fluid = (owner == NULL || owner[z] < 0);
        Real f[lattice::Q];
        for (int q = 0; q < lattice::Q; q++)
            f[q] = fluid ? in[q][((z - shift(q)) % nz + nz) % nz] : Real(0);
        Real rho, mm;
        collide(f, rho, mm, *k);
        rhoRow[z] = rho;
        mmRow[z] = mm;
        if (!lattice::stable<Real>(rho, mm))
            bad[0] = -1;
        for (int q = 0; q < lattice::Q; q++)
            out(q)[((z + shift(q)) % nz + nz) % nz] = f[q];
    }
    /** Run the row; returns whether it met an unstable node. */
    bool run() {
        bad = Mask{};
        const Collision<V> kv = k->template splatted<V>(); // once a row: the loop reads them, not re-broadcasts
        if (Parity == 0)
            inside(0, nz, kv);
        else if (nz >= 2*W) {
            if (fluidLanes(0, all) == all)
                collideVector<RowStart, true>(0, all, kv);
            else
                collideVector<RowStart, false>(0, all, kv);
            inside(W, nz-W, kv);
            if (fluidLanes(nz-W, all) == all)
                collideVector<RowEnd, true>(nz-W, all, kv);
            else
                collideVector<RowEnd, false>(nz-W, all, kv);
        }
        else
            for (int z = 0; z < nz; z++)
                node(z);
        for (int l = 0; l < W; l++)
            if (bad[l] != 0)
                return true;
        return false;
    }
};


/** Rows [begin, end) of the grid in one sweep (the variant of a scene: Quadratic, Force, Wider). */
template <class Real, bool Quadratic, bool Force, bool Wider>
void sweepRows(const SweepCall<Real>& call, long long begin, long long end, vector<Real>& scratch, SweepTrouble& trouble) {
    const LBGrid& grid = *call.grid;
    const int ny = grid.n[1], nz = grid.n[2];
    const long long N = call.stride;
    Real* const g = call.g;
    const int* rows = call.solidRows;
    const int* owner = call.owner;
    // the constants in the arithmetic type, and in double for Wider
    const Collision<Real> k(call.tau, call.acceleration);
    const Collision<double> kDouble(call.tau, call.acceleration);
    const int parity = call.parity;
    const PopulationLayout layout(grid, parity, N);
    scratch.resize(2*nz);
    Row<Real, Quadratic, Force, 0, Wider> even;
    Row<Real, Quadratic, Force, 1, Wider> odd;
    // what every row shares; each row sets its streams and solid map below
    auto share = [&](auto& r) {
        r.nz = nz;
        r.rhoRow = scratch.data();
        r.mmRow = scratch.data() + nz;
        r.k = &k;
        r.kDouble = &kDouble;
    };
    share(even);
    share(odd);
    even.aligned = false;
    odd.aligned = OPENMMLB_SHIFT_BY_PERMUTE && (nz % Vector<Real>::width == 0);
    for (long long row = begin; row < end; row++) {
        const int i = (int) (row/ny), j = (int) (row%ny);
        const long long base = row*nz;
        const int* solid = (owner != NULL && rows[row] > 0 ? owner + base : NULL);
        // the row's streams where PopulationLayout puts them (its output stream q is input stream opposite(q))
        auto runRow = [&](auto& r) {
            for (int q = 0; q < lattice::Q; q++)
                r.in[q] = g + layout.preRow(q, i, j);
            r.owner = solid;
            return r.run();
        };
        const bool unstableRow = (parity == 0 ? runRow(even) : runRow(odd));
        const Real* rhoRow = scratch.data();
        const Real* mmRow = scratch.data() + nz;
        if (unstableRow && (trouble.node < 0 || base < trouble.node)) // the first in node order
            for (int z = 0; z < nz; z++)
                if (!lattice::stable<Real>(rhoRow[z], mmRow[z])) {
                    trouble.node = base + z;
                    trouble.rho = rhoRow[z];
                    trouble.speed = sqrt(mmRow[z])/fabs(rhoRow[z]);
                    break;
                }
    }
}


/** The variants in double arithmetic from stored floats (CpuLBFluid takes them for floats with spheres). */
void fillWider(SweepKernels<float>& table) {
    table.variants[1][0][0] = &sweepRows<float, false, false, true>;
    table.variants[1][0][1] = &sweepRows<float, false, true, true>;
    table.variants[1][1][0] = &sweepRows<float, true, false, true>;
    table.variants[1][1][1] = &sweepRows<float, true, true, true>;
}
void fillWider(SweepKernels<double>&) {
}

template <class Real>
void fill(SweepKernels<Real>& table) {
    table.variants[0][0][0] = &sweepRows<Real, false, false, false>;
    table.variants[0][0][1] = &sweepRows<Real, false, true, false>;
    table.variants[0][1][0] = &sweepRows<Real, true, false, false>;
    table.variants[0][1][1] = &sweepRows<Real, true, true, false>;
    if (sizeof(Real) == sizeof(double)) {
        // double is its own wider type: the same variants (not built twice, which cost a quarter of
        // the build's time)
        for (int quadratic = 0; quadratic < 2; quadratic++)
            for (int force = 0; force < 2; force++)
                table.variants[1][quadratic][force] = table.variants[0][quadratic][force];
    }
    else
        fillWider(table);
    table.width = Vector<Real>::width;
}

} // namespace

void OpenMMLB::OPENMMLB_SWEEP_TABLE(SweepKernels<double>& doubles, SweepKernels<float>& floats) {
    fill(doubles);
    fill(floats);
}
