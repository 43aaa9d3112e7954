#include "CpuLBFluid.h"
#include <atomic>
#include "openmm/OpenMMException.h"
#include "openmmlb/WorkerPool.h"
#include <cstdlib>
#include <sstream>

using namespace OpenMMLB;
using namespace std;

// ---- the sweep's builds, and which one a fluid runs ----------------------------------------------

static SweepISA makeISA(const char* name, const char* description, void (*table)(SweepKernels<double>&, SweepKernels<float>&)) {
    SweepISA isa;
    isa.name = name;
    isa.description = description;
    table(isa.doubles, isa.floats);
    return isa;
}

const vector<const SweepISA*>& OpenMMLB::sweepISAs() {
    static const SweepISA avx512 = makeISA("avx512", "AVX-512", sweepKernelsAVX512);
    static const SweepISA avx2 = makeISA("avx2", "AVX2", sweepKernelsAVX2);
    static const SweepISA baseline = makeISA("x86-64", "x86-64 SSE2", sweepKernelsBaseline);
    static const vector<const SweepISA*> all = {&avx512, &avx2, &baseline};
    return all;
}

bool OpenMMLB::hostSupports(const SweepISA& isa) {
    const string name = isa.name;
    if (name == "avx512")
        return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") && __builtin_cpu_supports("avx512bw") &&
               __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
    if (name == "avx2")
        return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
    return true;
}

const SweepISA& OpenMMLB::chooseSweepISA() {
    const char* asked = getenv("OPENMMLB_CPU_ISA");
    string names, supported;
    for (const SweepISA* isa : sweepISAs()) {
        names += string(names.empty() ? "" : ", ") + isa->name;
        if (hostSupports(*isa))
            supported += string(supported.empty() ? "" : ", ") + isa->name;
    }
    for (const SweepISA* isa : sweepISAs()) {
        if (asked == NULL || asked[0] == '\0') {
            if (hostSupports(*isa))
                return *isa;
        }
        else if (string(asked) == isa->name) {
            if (!hostSupports(*isa)) {
                stringstream msg;
                msg << "LBFluidForce: OPENMMLB_CPU_ISA = " << asked << ", but this CPU does not have it; it runs " << supported;
                throw OpenMM::OpenMMException(msg.str());
            }
            return *isa;
        }
    }
    stringstream msg;
    msg << "LBFluidForce: OPENMMLB_CPU_ISA = '" << asked << "' is not an instruction set the CPU sweep is built for; use one of "
        << names << " (this CPU runs " << supported << "), or unset it for the widest";
    throw OpenMM::OpenMMException(msg.str());
}

// ---- the fluid ------------------------------------------------------------------------------------

template <class Real>
static const SweepKernels<Real>& kernelsOf(const SweepISA& isa);
template <>
const SweepKernels<double>& kernelsOf<double>(const SweepISA& isa) {
    return isa.doubles;
}
template <>
const SweepKernels<float>& kernelsOf<float>(const SweepISA& isa) {
    return isa.floats;
}

template <class Real>
CpuLBFluid<Real>::CpuLBFluid(const LBGrid& grid, const LBFluid::Parameters& parameters, WorkerPool& threads) :
        LBFluidT<Real>(grid, parameters, &threads), isa(chooseSweepISA()) {
}

template <class Real>
string CpuLBFluid<Real>::describe() const {
    stringstream s;
    s << LBFluid::describe() << "; vectorised row sweep (" << isa.description << ", " << kernelsOf<Real>(isa).width << " lanes)";
    if (sizeof(Real) == sizeof(float) && this->solid.isKept())
        s << ", collisions in double (spheres present)";
    s << " on " << this->numThreads() << (this->numThreads() == 1 ? " thread" : " threads");
    return s.str();
}

template <class Real>
void CpuLBFluid<Real>::sweep() {
    const long long rows = (long long) this->grid.n[0]*this->grid.n[1];
    const int T = this->numThreads();
    vector<SweepTrouble> trouble(T);
    const bool quadratic = this->params.quadratic, force = this->params.hasForce();
    // Single precision with spheres collides in double (see Row::collide in CpuSweep.cpp), as the
    // Reference platform does, to the bit: the float collision's momentum error (from its rounded
    // weights 3 w_q until they were chosen to sum exactly, D3Q15::Collision) added up when fluid and
    // spheres held a net momentum (a drift of 1e-4 of it per 1e4 steps). A fluid without spheres keeps
    // the float collision and its speed.
    const bool wider = (sizeof(Real) == sizeof(float) && this->solid.isKept());
    const typename SweepKernels<Real>::Rows sweepRows = kernelsOf<Real>(isa).variants[wider][quadratic][force];
    SweepCall<Real> call;
    call.g = this->g;
    call.stride = this->stride;
    call.grid = &this->grid;
    call.owner = this->solid.owners();
    call.solidRows = this->solid.rows();
    call.tau = this->params.tau;
    for (int d = 0; d < 3; d++)
        call.acceleration[d] = this->params.acceleration[d];
    call.parity = this->parity();
    if (this->threadedSweep()) {
        // Each thread sweeps its own share of the rows (the pages it touched first) in chunks, then
        // takes what is left of the others': a thread that another tenant slows down holds no one up.
        const long long chunk = max(16LL, rows/(32*T));
        vector<atomic<long long>> cursor(T);
        for (int t = 0; t < T; t++)
            cursor[t] = rows*t/T;
        this->threads->run([&](int t) {
            vector<Real> scratch;
            for (int k = 0; k < T; k++) {
                const int share = (t + k) % T;
                const long long end = rows*(share+1)/T;
                for (long long begin; (begin = cursor[share].fetch_add(chunk)) < end; )
                    sweepRows(call, begin, min(end, begin + chunk), scratch, trouble[t]);
            }
        });
    }
    else {
        vector<Real> scratch;
        sweepRows(call, 0, rows, scratch, trouble[0]); // a small grid: waking the threads would cost more than the sweep
    }
    // The first unstable node in node order, whatever the number of threads and however they shared the rows.
    int first = -1;
    for (int t = 0; t < T; t++)
        if (trouble[t].node >= 0 && (first < 0 || trouble[t].node < trouble[first].node))
            first = t;
    if (first >= 0)
        this->stopUnstable(trouble[first].node, trouble[first].rho, trouble[first].speed);
}

template <class Real>
void CpuLBFluid<Real>::bounceWalls() {
    // The same reads, shifts and writes as LBFluidT::bounceWalls, a pair at a time (BoundaryLinks::WallPair).
    const int P = this->parity();
    Real* g = this->g;
    const bool solids = this->solid.isKept();
    const vector<BoundaryLinks::WallPair>& pairs = this->links.wallPairs;
    this->forRanges(pairs.size(), [&](long long begin, long long end) {
        for (long long i = begin; i < end; i++) {
            const BoundaryLinks::WallPair& pair = pairs[i];
            // a reads slot[P] and writes slot[1-P]; b the other way round
            const double a = g[pair.slot[P]] - pair.shift[0], b = g[pair.slot[1-P]] - pair.shift[1];
            if (!solids || this->getOwner(pair.node[0]) < 0)
                g[pair.slot[1-P]] = (Real) a;
            if (!solids || this->getOwner(pair.node[1]) < 0)
                g[pair.slot[P]] = (Real) b;
        }
    });
}

template class OpenMMLB::CpuLBFluid<double>;
template class OpenMMLB::CpuLBFluid<float>;
