/*
 * The machine's memory bandwidth for an in-place update, a[i] = s a[i] + t, over an array far larger
 * than the caches: the same traffic as an in-place lattice update (each byte read once and written
 * once), in three access patterns, of which fluid_throughput.py takes the fastest as the roofline.
 * Compiled and loaded by fluid_throughput.py.
 */
#include <pthread.h>
#include <stdlib.h>
#include <time.h>

struct range {
    double* a;
    long begin, end;
    double s, t;
};

/* One stream, as the hardware prefetcher sees it. */
static void* update(void* argument) {
    struct range* r = (struct range*) argument;
    for (long i = r->begin; i < r->end; i++)
        r->a[i] = r->s*r->a[i] + r->t;
    return NULL;
}

/* One stream with a software prefetch 32 cache lines ahead (on some hosts one core's hardware
 * prefetcher alone keeps too few lines in flight to reach the memory's bandwidth). */
static void* updatePrefetched(void* argument) {
    struct range* r = (struct range*) argument;
    long i = r->begin;
    for (; i + 8 <= r->end; i += 8) {
        __builtin_prefetch(r->a + i + 8*32, 1, 3);
        for (int k = 0; k < 8; k++)
            r->a[i+k] = r->s*r->a[i+k] + r->t;
    }
    for (; i < r->end; i++)
        r->a[i] = r->s*r->a[i] + r->t;
    return NULL;
}

/* The pattern of the lattice's in-place sweep: 15 streams side by side (the range cut in 15
 * parts, one line of each in turn), each prefetched 4 lines ahead. */
static void* updateStreams(void* argument) {
    struct range* r = (struct range*) argument;
    enum {streams = 15};
    const long part = ((r->end - r->begin)/streams) & ~7L;
    double* base = r->a + r->begin;
    for (long i = 0; i < part; i += 8)
        for (int q = 0; q < streams; q++) {
            double* p = base + q*part + i;
            __builtin_prefetch(p + 8*4, 1, 3);
            for (int k = 0; k < 8; k++)
                p[k] = r->s*p[k] + r->t;
        }
    for (long i = r->begin + streams*part; i < r->end; i++)
        r->a[i] = r->s*r->a[i] + r->t;
    return NULL;
}

static void* touch(void* argument) {
    struct range* r = (struct range*) argument;
    for (long i = r->begin; i < r->end; i++)
        r->a[i] = 1.0;
    return NULL;
}

static void run(void* (*body)(void*), double* a, long n, int threads, double s, double t) {
    pthread_t ids[64];
    struct range ranges[64];
    for (int k = 0; k < threads; k++) {
        ranges[k].a = a;
        ranges[k].begin = n*k/threads;
        ranges[k].end = n*(k+1)/threads;
        ranges[k].s = s;
        ranges[k].t = t;
        pthread_create(&ids[k], NULL, body, &ranges[k]);
    }
    for (int k = 0; k < threads; k++)
        pthread_join(ids[k], NULL);
}

/**
 * Bytes read plus written per second (GB/s) of the fastest of repeats passes over bytes of memory,
 * with access pattern 0 (one stream), 1 (one stream, prefetched) or 2 (15 streams, prefetched).
 */
double inPlaceBandwidthOf(int pattern, long bytes, int threads, int repeats) {
    void* (*bodies[3])(void*) = {update, updatePrefetched, updateStreams};
    const long n = bytes/sizeof(double);
    double* a = (double*) aligned_alloc(64, n*sizeof(double));
    if (a == NULL || threads < 1 || threads > 64 || pattern < 0 || pattern > 2)
        return -1;
    run(touch, a, n, threads, 0, 0); /* first touch by the threads that update */
    double best = 0;
    for (int r = 0; r < repeats; r++) {
        struct timespec t0, t1;
        clock_gettime(CLOCK_MONOTONIC, &t0);
        run(bodies[pattern], a, n, threads, 0.999, 0.001);
        clock_gettime(CLOCK_MONOTONIC, &t1);
        const double seconds = (t1.tv_sec - t0.tv_sec) + 1e-9*(t1.tv_nsec - t0.tv_nsec);
        const double rate = 2.0*n*sizeof(double)/seconds/1e9;
        if (rate > best)
            best = rate;
    }
    free(a);
    return best;
}

/** The one-stream pattern (what this probe measured before it had the others). */
double inPlaceBandwidth(long bytes, int threads, int repeats) {
    return inPlaceBandwidthOf(0, bytes, threads, repeats);
}
