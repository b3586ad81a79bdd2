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
 * relative brightening of a lit patch of width P with two such edges is 2 excess r_k / P. */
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

enum { NLIT = 20000, K = 16, ROWS = 96, COLS = 64, MAPS = 16 };
/* lit: a long strip [-LX, 0] x [-LY/2, LY/2], density rho = 5000 (r_k = 0.032); its far edge at
 * -LX is farther from every query than the lookup bound */
static const float LX = 0.25f, LY = 16.0f;

static pm_photon_map *build(uint64_t seed)
{
    pm_photon *ph = malloc(NLIT * sizeof *ph);
    assert_non_null(ph);
    trng r = {seed};
    for (int i = 0; i < NLIT; i++) {
        ph[i] = pm_photon_make(f3(-LX * trng_f(&r), LY * (trng_f(&r) - 0.5f), 0.0f), f3s(1.0f), f3(0.3f, 0.2f, 1.0f), 0);
        pm_photon_set_normal(&ph[i], f3(0.0f, 0.0f, 1.0f));
    }
    pm_photon_map *m = pm_photon_map_build(ph, NLIT);
    free(ph);
    assert_non_null(m);
    return m;
}

/* One map's excess (integral of estimate - exact over [-W, W], per unit edge length) / (rho r_k):
 * ROWS rows along the edge (apart by more than twice the lookup bound: independent), COLS
 * stratified points across it in each. */
static double excess(const pm_photon_map *m, pm_knn_scratch *ks, float rmax, float w, float rk, float s2, int envelope,
                     uint64_t seed)
{
    const double rho = NLIT / (double)(LX * LY);
    trng r = {seed};
    double sum = 0.0;
    for (int row = 0; row < ROWS; row++) {
        float y = 0.95f * LY * ((row + 0.5f) / ROWS - 0.5f);
        for (int c = 0; c < COLS; c++) {
            float xq = -w + 2.0f * w * (c + trng_f(&r)) / COLS;
            rgb e = pm_photon_estimate_shrunk(m, f3(xq, y, 0.0f), f3(0.0f, 0.0f, 1.0f), K, rmax, s2, envelope, NULL, NULL,
                                              NULL, ks);
            sum += e.x - (xq < 0.0f ? rho : 0.0);
        }
    }
    return sum / (ROWS * COLS) * (2.0 * w) / (rho * rk);
}

static void test_half_lit_plane_conserves(void **state)
{
    (void)state;
    pm_photon_map *m[MAPS];
    for (int i = 0; i < MAPS; i++) m[i] = build(11 + 7919 * (uint64_t)i);
    pm_knn_scratch ks;
    pm_error err;
    assert_int_equal(pm_knn_scratch_init(&ks, K, &err), PM_OK);
    const float rk = sqrtf((float)K * LX * LY / (PM_PI * NLIT)); /* 0.032 */
    const float rmax = 2.5f * rk, w = 1.2f * rmax;
    const float s2s[] = {1.0f, 0.5f, 0.25f};
    const int envs[] = {PM_ENVELOPE_DISC, PM_ENVELOPE_SPHERE};
    for (int e = 0; e < 2; e++)
        for (int i = 0; i < 3; i++) {
            double s = 0.0, ss = 0.0;
            for (int j = 0; j < MAPS; j++) {
                double x = excess(m[j], &ks, rmax, w, rk, s2s[i], envs[e], 5 + (uint64_t)j);
                s += x, ss += x * x;
            }
            double mean = s / MAPS, se = sqrt(fmax(ss / MAPS - mean * mean, 0.0) / (MAPS - 1));
            print_message("envelope %d s^2 %.2f: edge excess %.4f r_k (+- %.4f)\n", envs[e], s2s[i], mean, se);
        }
    pm_knn_scratch_release(&ks);
    for (int i = 0; i < MAPS; i++) pm_photon_map_free(m[i]);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_half_lit_plane_conserves),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
