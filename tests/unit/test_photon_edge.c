/* test_photon_edge.c — unit test for progressive photon mapping's shrunk-radius estimate
 * (pm_photon_shrunk.h) at a hard light edge (issue 16: progressive photonmap's indirect light on
 * bench-real window read +1.4% bright at 5 s, a sunlit patch with hard edges on the floor).
 * A plane z = 0 lit with a uniform photon density rho for x < 0 and dark for x > 0 (unit
 * powers): the exact irradiance is rho on one side, 0 on the other, so the integral of the
 * estimate across the edge, over x in [-W, W] (W past the lookup bound, so nothing beyond W
 * reads the other side), must be rho W per unit length of edge. A blur with one radius keeps
 * that (what the lit side near the edge loses, the dark side gains); the k-NN radius is larger
 * on the dark side (there the k nearest lie all across the edge) than at the same distance on
 * the lit side, so the dark side gains more than the lit side loses: the edge reads bright. The
 * excess is reported as a width in units of the k-NN radius r_k (excess / (rho r_k)): the
 * relative brightening of a lit patch of width P with two such edges is 2 excess r_k / P.
 * With the dark side's radius taken at its mirror point on the lit side
 * (pm_photon_edge_radius2) the excess must stay within 3 standard errors + 0.05 s^2 r_k, black or
 * dim (1/25 of the light) dark side, while the k-NN radius (PM_SHRUNK_NO_EDGE, the estimate
 * before) reads 0.22-0.24 r_k at s^2 = 1, above that bound; and on a uniform plane (no edge) the
 * rule must leave the estimate as it was (paired difference within 3 standard errors + 0.005). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>

#include <cmocka.h>

#include "photon/pm_photon_shrunk.h"
#include "pm_render.h"
#include "pm_rng.h"

typedef struct {
    uint64_t s;
} trng;
static float trng_f(trng *r) /* splitmix64 on core's finaliser */
{
    return (float)(pm_mix64(r->s += 0x9e3779b97f4a7c15ULL) >> 40) * (1.0f / 16777216.0f);
}

enum { NLIT = 20000, K = 16, ROWS = 96, COLS = 40, MAPS = 16 };
/* lit: a long strip [-LX, 0] x [-LY/2, LY/2], density rho = 5000 (r_k = 0.032); its far edge at
 * -LX is farther from every query than the lookup bound */
static const float LX = 0.25f, LY = 16.0f;

/* ndark photons on the dark side [0, LX] too (its own dimmer light, density rho ndark / NLIT) */
static pm_photon_map *build(uint64_t seed, int ndark)
{
    pm_photon *ph = malloc((NLIT + ndark) * sizeof *ph);
    assert_non_null(ph);
    trng r = {seed};
    for (int i = 0; i < NLIT + ndark; i++) {
        float px = i < NLIT ? -LX * trng_f(&r) : LX * trng_f(&r);
        ph[i] = pm_photon_make(f3(px, LY * (trng_f(&r) - 0.5f), 0.0f), f3s(1.0f), f3(0.3f, 0.2f, 1.0f), 0);
        pm_photon_set_normal(&ph[i], f3(0.0f, 0.0f, 1.0f));
    }
    pm_photon_map *m = pm_photon_map_build(ph, NLIT + ndark);
    free(ph);
    assert_non_null(m);
    return m;
}

/* One map's excess (integral of estimate - exact over [-W, W], per unit edge length) / (rho r_k),
 * with the edge rule (ex[0]) and without it (ex[1], PM_SHRUNK_NO_EDGE) at the same points:
 * ROWS rows along the edge (apart by more than twice the lookup bound: independent), COLS
 * stratified points across it in each. */
static void excess(const pm_photon_map *m, pm_knn_scratch *ks, float rmax, float w, float rk, float s2, int ndark,
                   uint64_t seed, double ex[2])
{
    const double rho = NLIT / (double)(LX * LY), dark = rho * ndark / NLIT;
    trng r = {seed};
    double sum[2] = {0.0, 0.0};
    for (int row = 0; row < ROWS; row++) {
        float y = 0.95f * LY * ((row + 0.5f) / ROWS - 0.5f);
        for (int c = 0; c < COLS; c++) {
            float xq = -w + 2.0f * w * (c + trng_f(&r)) / COLS;
            for (int v = 0; v < 2; v++) {
                /* a flat plane: the disc envelope's lens and the sphere find the same photons */
                int env = PM_ENVELOPE_DISC | (v ? PM_SHRUNK_NO_EDGE : 0);
                rgb e = pm_photon_estimate_shrunk(m, f3(xq, y, 0.0f), f3(0.0f, 0.0f, 1.0f), K, rmax, s2, env, NULL,
                                                  NULL, NULL, ks);
                sum[v] += e.x - (xq < 0.0f ? rho : dark);
            }
        }
    }
    for (int v = 0; v < 2; v++) ex[v] = sum[v] / (ROWS * COLS) * (2.0 * w) / (rho * rk);
}

/* Means over the maps (independent) and their standard errors: [0] with the edge rule, [1]
 * without, [2] the difference (paired: the same photons and points). */
static void excess_stats(pm_photon_map *const *m, pm_knn_scratch *ks, float rmax, float w, float rk, float s2,
                         int ndark, double mean[3], double se[3])
{
    double s[3] = {0}, ss[3] = {0};
    for (int j = 0; j < MAPS; j++) {
        double x[3];
        excess(m[j], ks, rmax, w, rk, s2, ndark, 5 + (uint64_t)j, x);
        x[2] = x[0] - x[1];
        for (int v = 0; v < 3; v++) s[v] += x[v], ss[v] += x[v] * x[v];
    }
    for (int v = 0; v < 3; v++) {
        mean[v] = s[v] / MAPS;
        se[v] = sqrt(fmax(ss[v] / MAPS - mean[v] * mean[v], 0.0) / (MAPS - 1));
    }
}

/* dark: the dark side's own light in photons (0: black; NLIT / 25: as on window beside the
 * sunlit patch; NLIT: no edge at all, a uniform plane) */
static void run(int ndark)
{
    pm_photon_map *m[MAPS];
    for (int i = 0; i < MAPS; i++) m[i] = build(11 + 7919 * (uint64_t)i, ndark);
    pm_knn_scratch ks;
    pm_error err;
    assert_int_equal(pm_knn_scratch_init(&ks, K, &err), PM_OK);
    const float rk = sqrtf((float)K * LX * LY / (PM_PI * NLIT)); /* 0.032 on the lit side */
    const float rmax = 2.5f * rk, w = 1.2f * rmax;
    const float s2s[] = {1.0f, 0.5f}; /* pass 0, ~pass 6 at alpha 2/3 */
    for (int i = 0; i < 2; i++) {
        double mean[3], se[3];
        excess_stats(m, &ks, rmax, w, rk, s2s[i], ndark, mean, se);
        print_message("dark side %d photons, s^2 %.2f: edge excess %.4f r_k (+- %.4f); with the k-NN radius %.4f "
                      "(+- %.4f); difference %.4f (+- %.4f)\n",
                      ndark, s2s[i], mean[0], se[0], mean[1], se[1], mean[2], se[2]);
        if (ndark < NLIT) {
            /* 3 standard errors of the mean (~0.015-0.02 r_k) plus what a finite k leaves of the
             * blur's asymmetry at a straight edge (the mirror point's radius is correlated with
             * the photons x counts, and the dark side's own photons hide the edge from some
             * lookups: measured 0.046 r_k at s^2 = 1 on a black dark side, 0.073 on a dim one,
             * -0.007 and 0.009 at s^2 = 0.5) */
            double bound = 3.0 * se[0] + 0.05 * s2s[i];
            assert_true(mean[0] < bound);
            assert_true(mean[0] > -3.0 * se[0] - 0.02); /* no overcorrection */
            /* the test can fail: the k-NN radius on the dark side reads 0.21-0.24 r_k bright */
            if (s2s[i] == 1.0f) assert_true(mean[1] > bound && mean[2] < -0.4 * mean[1]);
        } else {
            /* no edge: the rule must leave a uniform density as it was (exact: test_photon_shrunk);
             * paired, the difference's noise is small */
            assert_true(fabs(mean[2]) < 3.0 * se[2] + 0.005);
            assert_true(fabs(mean[0]) < 3.0 * se[0] + 0.01);
        }
    }
    pm_knn_scratch_release(&ks);
    for (int i = 0; i < MAPS; i++) pm_photon_map_free(m[i]);
}

static void test_black_dark_side(void **state)
{
    (void)state;
    run(0);
}

static void test_dim_dark_side(void **state)
{
    (void)state;
    run(NLIT / 25);
}

static void test_uniform_plane_unchanged(void **state)
{
    (void)state;
    run(NLIT);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_black_dark_side),
        cmocka_unit_test(test_dim_dark_side),
        cmocka_unit_test(test_uniform_plane_unchanged),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
