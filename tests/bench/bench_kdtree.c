/* bench_kdtree.c — benchmark of the photon map (core/photon/): build time for 1e5, 1e6, 1e7
 * photons (uniform in a box; time / (n log2 n) should stay roughly constant), single-thread
 * k-NN and radiance-estimate queries per second for k = 50 and 500 on 1e6 photons, and bytes
 * per photon. Prints CSV on stdout. Not a cmocka test: a main() run by the bench target.
 *
 * Standalone build and run, from the repository root:
 *   cc -std=c11 -D_GNU_SOURCE -O2 -pthread -Icore -o build/bench_kdtree tests/bench/bench_kdtree.c core/photon/photon_record.c core/photon/photon_dir_table.c core/photon/photon_kdtree_build.c core/photon/photon_kdtree_query.c core/photon/photon_estimate.c core/pm_error.c -lm && ./build/bench_kdtree
 * Or link with build/libpmcore.a instead of the .c files. Option --quick skips n = 1e7; --smoke
 * (make bench-quick) builds only 1e5 and queries 1e5 photons with a tenth of the queries. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "photon/pm_photon_map.h"
#include "pm_render.h"

static uint64_t rng_state = 12345;
static float rnd(void)
{
    uint64_t z = (rng_state += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return (float)((z ^ (z >> 31)) >> 40) * (1.0f / 16777216.0f);
}

static pm_photon *random_photons(size_t n)
{
    pm_photon *ph = malloc(n * sizeof *ph);
    if (!ph) return NULL;
    for (size_t i = 0; i < n; i++) {
        float z = rnd(), a = 6.2831853f * rnd(), s = sqrtf(1.0f - z * z);
        ph[i] = pm_photon_make(f3(rnd(), rnd(), rnd()), f3(1e-6f, 1e-6f, 1e-6f), f3(s * cosf(a), s * sinf(a), z), 0);
    }
    return ph;
}

static double secs(void) { return (double)pm_now_ns() * 1e-9; }

static volatile float sink;

int main(int argc, char **argv)
{
    int smoke = argc > 1 && strcmp(argv[1], "--smoke") == 0;
    int quick = smoke || (argc > 1 && strcmp(argv[1], "--quick") == 0);
    printf("metric,n,k,threads,value,unit\n");
    printf("photon_record_bytes,,,,%zu,B\n", sizeof(pm_photon));

    const size_t sizes[] = {100000, 1000000, 10000000};
    for (int si = 0; si < (smoke ? 1 : quick ? 2 : 3); si++) {
        size_t n = sizes[si];
        pm_photon *ph = random_photons(n);
        if (!ph) return 1;
        for (int threads = 1; threads <= 2; threads++) {
            double best = 1e30;
            int reps = n <= 1000000 ? 3 : 1;
            for (int r = 0; r < reps; r++) {
                double t0 = secs();
                pm_photon_map *m = pm_photon_map_build_threads(ph, n, threads);
                double t = secs() - t0;
                if (!m) return 1;
                if (t < best) best = t;
                if (r == reps - 1 && threads == 1)
                    printf("bytes_per_photon,%zu,,,%.2f,B\n", n, (double)pm_photon_map_bytes(m) / (double)n);
                pm_photon_map_free(m);
            }
            printf("build_time,%zu,,%d,%.4f,s\n", n, threads, best);
            printf("build_time_per_nlog2n,%zu,,%d,%.3f,ns\n", n, threads, best * 1e9 / ((double)n * log2((double)n)));
        }
        free(ph);
    }

    /* Queries on 1e6 photons in the unit cube: random points (cache-unfriendly, like scattered
     * final-gather rays) and a coherent walk (neighbouring queries, like one pixel's gathers). */
    size_t n = smoke ? 100000 : 1000000;
    pm_photon *ph = random_photons(n);
    pm_photon_map *m = pm_photon_map_build(ph, n);
    free(ph);
    if (!m) return 1;
    pm_knn_scratch s;
    if (pm_knn_scratch_init(&s, 500, NULL) != PM_OK) return 1;
    enum { NQ = 200000 };
    float3 *qr = malloc(NQ * sizeof *qr), *qc = malloc(NQ * sizeof *qc);
    float3 walk = f3(0.5f, 0.5f, 0.5f);
    for (int i = 0; i < NQ; i++) {
        qr[i] = f3(rnd(), rnd(), rnd());
        walk = f3(fmodf(walk.x + 0.001f * rnd() + 1.0f, 1.0f), fmodf(walk.y + 0.001f * rnd() + 1.0f, 1.0f),
                  fmodf(walk.z + 0.0005f * rnd() + 1.0f, 1.0f));
        qc[i] = walk;
    }
    const int ks[] = {50, 500};
    for (int ki = 0; ki < 2; ki++) {
        int k = ks[ki];
        int nq = (k == 50 ? NQ : NQ / 5) / (smoke ? 10 : 1);
        for (int coherent = 0; coherent <= 1; coherent++) {
            const float3 *q = coherent ? qc : qr;
            double t0 = secs();
            float acc = 0.0f;
            for (int i = 0; i < nq; i++) {
                float r2;
                pm_photon_map_knn(m, q[i], k, 0.2f, &s, &r2);
                acc += r2;
            }
            double t = secs() - t0;
            sink = acc;
            printf("knn_queries_per_s_%s,%zu,%d,1,%.0f,1/s\n", coherent ? "coherent" : "random", n, k, nq / t);
        }
        /* radiance estimate (irradiance, disc envelope, cone filter) at random points */
        for (int env = PM_ENVELOPE_SPHERE; env <= PM_ENVELOPE_DISC; env++) {
            double t0 = secs();
            float acc = 0.0f;
            for (int i = 0; i < nq; i++) {
                rgb e = pm_photon_irradiance(m, qr[i], f3(0.0f, 0.0f, 1.0f), k, 0.2f, env, PM_FILTER_CONE, 1.0f, &s);
                acc += e.x;
            }
            double t = secs() - t0;
            sink = acc;
            printf("irradiance_estimates_per_s_%s,%zu,%d,1,%.0f,1/s\n", env == PM_ENVELOPE_DISC ? "disc" : "sphere", n, k,
                   nq / t);
        }
    }
    pm_knn_scratch_release(&s);
    pm_photon_map_free(m);
    free(qr);
    free(qc);
    return 0;
}
