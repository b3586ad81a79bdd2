/* bench_knn.c — k-nearest-neighbour search of our photon map (core/photon/) against brute force
 * and against nanoflann (tests/bench/knn_nanoflann.cpp), at equal k and maximum radius, on the
 * same points and queries: build time, single-thread queries per second, memory per point, and
 * a check that the three agree (same count and same k-th distance). Two point sets: uniform in
 * the unit cube, and on the cube's six faces (like photons on the walls of a room). Radius 0.2
 * leaves every query k-bound; radius 0.03 bounds k = 500 by the radius.
 * usage: bench_knn [--quick]   (quick: 1e5 points instead of 1e6). CSV on stdout:
 *   metric,points,n,k,radius,impl,value,unit */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "photon/pm_photon_map.h"
#include "pm_render.h"

void *pm_bench_nanoflann_build(const float *xyz, size_t n, int leaf_size);
int pm_bench_nanoflann_knn(void *h, const float q[3], int k, float max_radius, float *d2, uint32_t *idx, float *worst_d2);
size_t pm_bench_nanoflann_bytes(void *h);
void pm_bench_nanoflann_free(void *h);

static uint64_t rng_state = 777;
static float rnd(void)
{
    uint64_t z = (rng_state += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return (float)((z ^ (z >> 31)) >> 40) * (1.0f / 16777216.0f);
}
static double secs(void) { return (double)pm_now_ns() * 1e-9; }

/* Brute force: a linear scan keeping the k nearest within the radius (max-heap). */
static int brute_knn(const float *xyz, size_t n, const float q[3], int k, float r, float *heap, float *worst)
{
    int cnt = 0;
    float r2 = r * r;
    for (size_t i = 0; i < n; i++) {
        float dx = xyz[3 * i] - q[0], dy = xyz[3 * i + 1] - q[1], dz = xyz[3 * i + 2] - q[2];
        float d = dx * dx + dy * dy + dz * dz;
        float w = cnt == k ? heap[0] : r2;
        if (d >= w) continue;
        int c;
        if (cnt < k) {
            c = cnt++;
            while (c > 0 && heap[(c - 1) / 2] < d) {
                heap[c] = heap[(c - 1) / 2];
                c = (c - 1) / 2;
            }
        } else {
            c = 0;
            for (;;) {
                int l = 2 * c + 1, rr = l + 1, m = c;
                float dm = d;
                if (l < cnt && heap[l] > dm) { m = l; dm = heap[l]; }
                if (rr < cnt && heap[rr] > dm) m = rr;
                if (m == c) break;
                heap[c] = heap[m];
                c = m;
            }
        }
        heap[c] = d;
    }
    *worst = cnt == k ? heap[0] : r2;
    return cnt;
}

static void point(int surface, float *p)
{
    p[0] = rnd();
    p[1] = rnd();
    p[2] = rnd();
    if (surface) {
        int face = (int)(rnd() * 6.0f) % 6;
        p[face % 3] = face < 3 ? 0.0f : 1.0f;
    }
}

static volatile float sink;

int main(int argc, char **argv)
{
    int quick = argc > 1 && strcmp(argv[1], "--quick") == 0;
    size_t n = quick ? 100000 : 1000000;
    enum { NQ = 20000 };
    int nbrute = quick ? 200 : 100;
    printf("metric,points,n,k,radius,impl,value,unit\n");
    float *heap = malloc(500 * sizeof *heap), *nd2 = malloc(500 * sizeof *nd2);
    uint32_t *nidx = malloc(500 * sizeof *nidx);
    for (int surface = 0; surface <= 1; surface++) {
        const char *pts = surface ? "surface" : "volume";
        float *xyz = malloc(n * 3 * sizeof *xyz);
        pm_photon *ph = malloc(n * sizeof *ph);
        float (*q)[3] = malloc(NQ * sizeof *q);
        if (!xyz || !ph || !q || !heap || !nd2 || !nidx) return 1;
        for (size_t i = 0; i < n; i++) {
            point(surface, &xyz[3 * i]);
            ph[i] = pm_photon_make(f3(xyz[3 * i], xyz[3 * i + 1], xyz[3 * i + 2]), f3s(1e-6f), f3(0, 0, 1), 0);
        }
        for (int i = 0; i < NQ; i++) point(surface, q[i]); /* queries where the points are */

        double t0 = secs();
        pm_photon_map *m = pm_photon_map_build(ph, n);
        double t_ours = secs() - t0;
        t0 = secs();
        void *nf = pm_bench_nanoflann_build(xyz, n, 10);
        double t_nf = secs() - t0;
        if (!m || !nf) return 1;
        printf("build_s,%s,%zu,,,photond,%.4f,s\n", pts, n, t_ours);
        printf("build_s,%s,%zu,,,nanoflann,%.4f,s\n", pts, n, t_nf);
        printf("bytes_per_point,%s,%zu,,,photond,%.2f,B\n", pts, n, (double)pm_photon_map_bytes(m) / (double)n);
        printf("bytes_per_point,%s,%zu,,,nanoflann,%.2f,B\n", pts, n,
               (double)(pm_bench_nanoflann_bytes(nf) + n * 12) / (double)n);
        pm_knn_scratch s;
        if (pm_knn_scratch_init(&s, 500, NULL) != PM_OK) return 1;

        const int ks[] = {50, 500};
        const float radii[] = {0.2f, 0.03f};
        for (int ki = 0; ki < 2; ki++)
            for (int ri = 0; ri < 2; ri++) {
                int k = ks[ki];
                float r = radii[ri];
                int nq = k == 50 ? NQ : NQ / 4;
                /* agreement on the first nbrute queries */
                int agree_ours = 0, agree_nf = 0;
                double tb = 0.0;
                for (int i = 0; i < nbrute; i++) {
                    float wb, wo, wn;
                    double tq = secs();
                    int cb = brute_knn(xyz, n, q[i], k, r, heap, &wb);
                    tb += secs() - tq;
                    int co = pm_photon_map_knn(m, f3(q[i][0], q[i][1], q[i][2]), k, r, &s, &wo);
                    int cn = pm_bench_nanoflann_knn(nf, q[i], k, r, nd2, nidx, &wn);
                    agree_ours += co == cb && fabsf(wo - wb) <= 1e-6f * wb;
                    agree_nf += cn == cb && fabsf(wn - wb) <= 1e-6f * wb;
                }
                printf("queries_per_s,%s,%zu,%d,%.2f,brute,%.1f,1/s\n", pts, n, k, r, nbrute / tb);
                double acc = 0.0, mean_count = 0.0;
                t0 = secs();
                for (int i = 0; i < nq; i++) {
                    float r2;
                    mean_count += pm_photon_map_knn(m, f3(q[i][0], q[i][1], q[i][2]), k, r, &s, &r2);
                    acc += r2;
                }
                double to = secs() - t0;
                t0 = secs();
                for (int i = 0; i < nq; i++) {
                    float w;
                    pm_bench_nanoflann_knn(nf, q[i], k, r, nd2, nidx, &w);
                    acc += w;
                }
                double tn = secs() - t0;
                sink = (float)acc;
                printf("queries_per_s,%s,%zu,%d,%.2f,photond,%.0f,1/s\n", pts, n, k, r, nq / to);
                printf("queries_per_s,%s,%zu,%d,%.2f,nanoflann,%.0f,1/s\n", pts, n, k, r, nq / tn);
                printf("mean_found,%s,%zu,%d,%.2f,photond,%.1f,photons\n", pts, n, k, r, mean_count / nq);
                printf("agree_with_brute,%s,%zu,%d,%.2f,photond,%.3f,fraction\n", pts, n, k, r, (double)agree_ours / nbrute);
                printf("agree_with_brute,%s,%zu,%d,%.2f,nanoflann,%.3f,fraction\n", pts, n, k, r, (double)agree_nf / nbrute);
                fflush(stdout);
            }
        pm_knn_scratch_release(&s);
        pm_photon_map_free(m);
        pm_bench_nanoflann_free(nf);
        free(xyz);
        free(ph);
        free(q);
    }
    free(heap);
    free(nd2);
    free(nidx);
    return 0;
}
