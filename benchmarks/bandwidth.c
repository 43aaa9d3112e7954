/*
 * The machine's memory bandwidth for an in-place update, a[i] = s a[i] + t, over an array far larger
 * than the caches: the same traffic pattern as an in-place lattice update (each byte read once and
 * written once). Compiled and loaded by fluid_throughput.py.
 */
#include <pthread.h>
#include <stdlib.h>
#include <time.h>

struct range {
    double* a;
    long begin, end;
    double s, t;
};

static void* update(void* argument) {
    struct range* r = (struct range*) argument;
    for (long i = r->begin; i < r->end; i++)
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

/** Bytes read plus written per second (GB/s) of the fastest of repeats passes over bytes of memory. */
double inPlaceBandwidth(long bytes, int threads, int repeats) {
    const long n = bytes/sizeof(double);
    double* a = (double*) aligned_alloc(64, n*sizeof(double));
    if (a == NULL || threads < 1 || threads > 64)
        return -1;
    run(touch, a, n, threads, 0, 0); /* first touch by the threads that update */
    double best = 0;
    for (int r = 0; r < repeats; r++) {
        struct timespec t0, t1;
        clock_gettime(CLOCK_MONOTONIC, &t0);
        run(update, a, n, threads, 0.999, 0.001);
        clock_gettime(CLOCK_MONOTONIC, &t1);
        const double seconds = (t1.tv_sec - t0.tv_sec) + 1e-9*(t1.tv_nsec - t0.tv_nsec);
        const double rate = 2.0*n*sizeof(double)/seconds/1e9;
        if (rate > best)
            best = rate;
    }
    free(a);
    return best;
}
