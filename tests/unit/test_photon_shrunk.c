/* test_photon_shrunk.c — unit tests for core/photon/pm_photon_shrunk.h, progressive photon
 * mapping's shrunk-radius estimate (issue 16: progressive photonmap read dark beside walls).
 * A uniform photon density rho on a floor that ends at a wall standing on it (photons on the
 * wall too, rejected by their normals): the exact irradiance everywhere on the floor is rho
 * (unit powers). The estimate within the region the wall leaves (pm_region_probe with the
 * analytic wall) must read rho on average beside the wall for every radius scale s^2 the
 * passes use, with both envelopes; the plain disc (the estimate before the fix) reads low
 * there (0.77 at s^2 = 1 over the strip within the 16-NN radius of the wall), and both read
 * rho far from the wall. */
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

/* The scene: the floor z = 0 for x < 0, the wall x = 0 (facing -x). */
static float probe(void *ctx, float3 o, float3 d, float tmax, float3 *ng)
{
    float best = INFINITY;
    if (d.x > 0.0f && o.x < 0.0f) {
        float t = -o.x / d.x;
        if (t < tmax && t < best) best = t, *ng = f3(-1.0f, 0.0f, 0.0f);
    }
    if (d.z < 0.0f && o.z > 0.0f && o.x < 0.0f) {
        float t = -o.z / d.z;
        if (t < tmax && t < best && o.x + t * d.x < 0.0f) best = t, *ng = f3(0.0f, 0.0f, 1.0f);
    }
    return best;
}

enum { NFLOOR = 40000, NWALL = 10000, K = 16, QUERIES = 200, MAPS = 24 };
static const float L = 4.0f;          /* the floor: [-L, 0] x [-L/2, L/2] */
static const float RMAX = 0.25f;      /* lookup bound, ~2.5 times the 16-NN radius */

static pm_photon_map *build(uint64_t seed)
{
    pm_photon *ph = malloc((NFLOOR + NWALL) * sizeof *ph);
    assert_non_null(ph);
    trng r = {seed};
    for (int i = 0; i < NFLOOR; i++) {
        ph[i] = pm_photon_make(f3(-L * trng_f(&r), L * (trng_f(&r) - 0.5f), 0.0f), f3s(1.0f), f3(0.3f, 0.2f, 1.0f), 0);
        pm_photon_set_normal(&ph[i], f3(0.0f, 0.0f, 1.0f));
    }
    for (int i = NFLOOR; i < NFLOOR + NWALL; i++) { /* the wall, 1 high, as dense */
        ph[i] = pm_photon_make(f3(0.0f, L * (trng_f(&r) - 0.5f), trng_f(&r)), f3s(1.0f), f3(-1.0f, 0.1f, 0.2f), 0);
        pm_photon_set_normal(&ph[i], f3(-1.0f, 0.0f, 0.0f));
    }
    pm_photon_map *m = pm_photon_map_build(ph, NFLOOR + NWALL);
    free(ph);
    assert_non_null(m);
    return m;
}

/* The mean estimate / rho over QUERIES points at distance [d0, d1) from the wall, spread
 * along it (irradiance: f = NULL, unit powers). */
static double mean_ratio(pm_photon_map *const *maps, pm_knn_scratch *ks, float d0, float d1, float s2, int envelope,
                         bool region)
{
    const double rho = NFLOOR / (double)(L * L);
    double sum = 0.0;
    trng r = {99};
    for (int q = 0; q < QUERIES * MAPS; q++) {
        const pm_photon_map *m = maps[q % MAPS];
        float3 x = f3(-(d0 + (d1 - d0) * trng_f(&r)), 0.9f * L * (trng_f(&r) - 0.5f), 0.0f), n = f3(0.0f, 0.0f, 1.0f);
        pm_region reg;
        pm_region_probe(&reg, x, n, RMAX, 1e-5f, false, probe, NULL);
        rgb e = pm_photon_estimate_shrunk(m, x, n, K, RMAX, s2, envelope, region ? &reg : NULL, NULL, NULL, ks);
        sum += e.x;
    }
    return sum / (QUERIES * MAPS) / rho;
}

static void test_uniform_beside_wall(void **state)
{
    (void)state;
    pm_photon_map *m[MAPS];
    for (int i = 0; i < MAPS; i++) m[i] = build(7 + 1000 * (uint64_t)i);
    pm_knn_scratch ks;
    pm_error err;
    assert_int_equal(pm_knn_scratch_init(&ks, K, &err), PM_OK);
    /* the 16-NN radius for this density: sqrt(16 / (pi rho)) = 0.064 */
    const float rk = sqrtf((float)K * L * L / (PM_PI * NFLOOR));
    const float s2s[] = {1.0f, 0.5f, 0.25f}; /* pass 0, ~pass 6, ~pass 60 at alpha 2/3 */
    const int envs[] = {PM_ENVELOPE_DISC, PM_ENVELOPE_SPHERE};
    for (int e = 0; e < 2; e++)
        for (int i = 0; i < 3; i++) {
            double near_reg = mean_ratio(m, &ks, 0.0f, rk, s2s[i], envs[e], true);
            double near_disc = mean_ratio(m, &ks, 0.0f, rk, s2s[i], envs[e], false);
            double far_disc = mean_ratio(m, &ks, 3.0f * RMAX, 6.0f * RMAX, s2s[i], envs[e], false);
            double far_reg = mean_ratio(m, &ks, 3.0f * RMAX, 6.0f * RMAX, s2s[i], envs[e], true);
            print_message("envelope %d s^2 %.2f: within r_k of the wall region %.4f, disc %.4f; far region %.4f, disc %.4f\n",
                          envs[e], s2s[i], near_reg, near_disc, far_reg, far_disc);
            /* statistical bound: ~16 s^2 photons per estimate, 200 estimates in each of 24
             * independent maps; within a map the estimates near the wall share photons (the
             * strip within r_k holds ~2300), so the mean's noise is ~0.6% per map set */
            double tol = 0.01 / sqrt(s2s[i]) + 0.01;
            assert_true(fabs(near_reg - 1.0) < tol);
            assert_true(fabs(far_reg - 1.0) < tol);
            assert_true(fabs(far_disc - 1.0) < tol);
            /* the plain disc overstates the area beside the wall: 1/2 at its foot */
            assert_true(near_disc < 0.92);
        }
    pm_knn_scratch_release(&ks);
    for (int i = 0; i < MAPS; i++) pm_photon_map_free(m[i]);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_uniform_beside_wall),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
