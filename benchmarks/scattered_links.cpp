// The floor of the sphere links' scattered accesses on a CPU: what the coupling's read of each link's
// post-collision population and the bounce-back's write cost when nothing else is done, against the
// same read through 96-byte link records with eq. 14's sums (the layout of BoundaryLinks::SphereLink),
// with and without a software prefetch 16 links ahead. The scene is the suspension benchmark's in
// size: a 128^3 lattice of 15 double arrays (240 MB, in 2 MB pages as LBFluidT allocates them) and
// the links of 500 spheres of radius 2 at random centres, each sphere's links in (node, q) order.
// Before each timed pass every cache line of the lattice is read and written once, as a sweep does.
// Medians of the rounds, one thread. Prints one JSON line.
//   g++ -O2 -o scattered_links scattered_links.cpp && ./scattered_links [rounds]
#include <sys/mman.h>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <vector>

namespace {

const int c[15][3] = {{0, 0, 0}, {1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}, {1, 1, 1},
                      {-1, -1, -1}, {1, 1, -1}, {-1, -1, 1}, {1, -1, 1}, {-1, 1, -1}, {-1, 1, 1}, {1, -1, -1}};

struct Link { // as BoundaryLinks::SphereLink: 96 bytes
    long long node, inside, slot[2];
    int q;
    double point[3], arm[3], post;
};

double seconds(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
    return std::chrono::duration<double>(b - a).count();
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size()/2];
}

} // namespace

int main(int argc, char* argv[]) {
    const int rounds = argc > 1 ? atoi(argv[1]) : 7;
    const int n = 128;
    const long long stride = (long long) n*n*n, total = 15*stride;
    double* g = (double*) aligned_alloc(1 << 21, total*sizeof(double));
    madvise(g, total*sizeof(double), MADV_HUGEPAGE);
    for (long long i = 0; i < total; i++)
        g[i] = 1e-3*(i % 97);
    // the links: from fluid node x into solid node x + c_q of a sphere of radius 2; the place is (opposite q, x)
    std::mt19937 rng(1);
    std::vector<Link> links;
    for (int s = 0; s < 500; s++) {
        double R[3];
        for (int d = 0; d < 3; d++)
            R[d] = 4 + (n - 8)*(rng()/(double) rng.max());
        auto inside = [&](int a, int b, int e) {
            return (a - R[0])*(a - R[0]) + (b - R[1])*(b - R[1]) + (e - R[2])*(e - R[2]) <= 4.0;
        };
        for (int i = -3; i <= 3; i++)
            for (int j = -3; j <= 3; j++)
                for (int k = -3; k <= 3; k++) {
                    const int x[3] = {(int) R[0] + i, (int) R[1] + j, (int) R[2] + k};
                    if (inside(x[0], x[1], x[2]))
                        continue;
                    for (int q = 1; q < 15; q++)
                        if (inside(x[0] + c[q][0], x[1] + c[q][1], x[2] + c[q][2])) {
                            Link link = {};
                            link.node = ((long long) x[0]*n + x[1])*n + x[2];
                            link.q = q;
                            const int opposite = (q % 2 == 1 ? q + 1 : q - 1);
                            link.slot[0] = opposite*stride + link.node;
                            link.slot[1] = q*stride + link.node; // (a place of the same kind for the write)
                            for (int d = 0; d < 3; d++)
                                link.arm[d] = 0.5*(d + 1);
                            links.push_back(link);
                        }
                }
    }
    const long long L = links.size();
    std::vector<long long> slots(L);
    std::vector<double> posts(L);
    for (long long l = 0; l < L; l++)
        slots[l] = links[l].slot[0];
    auto sweepLike = [&]() {
        for (long long i = 0; i < total; i += 8)
            g[i] += 1e-12;
    };
    std::vector<double> gather, scatter, records, prefetched;
    double check = 0;
    for (int r = 0; r < rounds; r++) {
        sweepLike();
        auto t0 = std::chrono::steady_clock::now();
        for (long long l = 0; l < L; l++)
            posts[l] = g[slots[l]];
        auto t1 = std::chrono::steady_clock::now();
        sweepLike();
        auto t2 = std::chrono::steady_clock::now();
        for (long long l = 0; l < L; l++)
            g[links[l].slot[1]] = posts[l];
        auto t3 = std::chrono::steady_clock::now();
        // the coupling's loop: the record, its population, the sums F = sum e c, T = sum e arm (with a
        // prefetch this many links ahead, or none)
        double F[3] = {0, 0, 0}, T[3] = {0, 0, 0};
        auto couple = [&](int ahead) {
            sweepLike();
            const auto start = std::chrono::steady_clock::now();
            for (long long l = 0; l < L; l++) {
                if (ahead > 0 && l + ahead < L)
                    __builtin_prefetch(&g[links[l + ahead].slot[0]]);
                Link& link = links[l];
                link.post = g[link.slot[0]];
                const double e = 2.0*link.post;
                for (int d = 0; d < 3; d++) {
                    F[d] += e*c[link.q][d];
                    T[d] += e*link.arm[d];
                }
            }
            return seconds(start, std::chrono::steady_clock::now());
        };
        records.push_back(couple(0));
        prefetched.push_back(couple(16));
        gather.push_back(seconds(t0, t1));
        scatter.push_back(seconds(t2, t3));
        check += F[0] + T[1] + posts[L/2];
    }
    printf("{\"links\": %lld, \"rounds\": %d, \"ns_per_link\": {\"gather\": %.1f, \"scatter\": %.1f, \"records_with_sums\": %.1f, "
           "\"records_with_sums_prefetch16\": %.1f}, \"check\": %g}\n", L, rounds, 1e9*median(gather)/L, 1e9*median(scatter)/L,
           1e9*median(records)/L, 1e9*median(prefetched)/L, check);
    free(g);
}
