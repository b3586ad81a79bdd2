/* test_photon_curved.c — unit tests for progressive photon mapping's shrunk-radius estimate
 * (core/photon/pm_photon_shrunk.h) on a curved surface (issue 16: progressive photonmap's
 * indirect light read 15% dark on bench-real env, whose meshes are small against the lookup
 * radius). A sphere of radius 1 carries a uniform photon density rho = N / (4 pi) with unit
 * powers, each photon with its normal: the exact irradiance everywhere is rho. The estimate at
 * points of the sphere within the region cut, after the lookup, where the analytic sphere
 * leaves the disc's lens (pm_photon_estimate_shrunk_cut with pm_region_cut_support, as
 * progressive photonmap runs it), counting each photon by the cosine between its normal and
 * the query's (PM_SHRUNK_SURFACE_AREA), must read rho on average, for
 * lookup radii from a fifth of the sphere's radius to all of it and for the radius scales the
 * passes use. The estimate before the fix (the region cut at walls only, photons counted per
 * projected area) reads dark there: the disc hangs past the surface curving away. */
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

static float3 on_sphere(trng *r)
{
    float z = 1.0f - 2.0f * trng_f(r), phi = 2.0f * PM_PI * trng_f(r), s = sqrtf(fmaxf(0.0f, 1.0f - z * z));
    return f3(s * cosf(phi), s * sinf(phi), z);
}

/* The scene: the unit sphere at the origin (either side). */
static float probe(void *ctx, float3 o, float3 d, float tmax, float3 *ng)
{
    (void)ctx;
    float b = f3_dot(o, d), c = f3_dot(o, o) - 1.0f, disc = b * b - c;
    if (!(disc >= 0.0f)) return INFINITY;
    float sq = sqrtf(disc), t = -b - sq;
    if (!(t > 0.0f)) t = -b + sq;
    if (!(t > 0.0f) || !(t < tmax)) return INFINITY;
    *ng = f3_norm(f3_madd(o, d, t));
    return t;
}

/* The cut after the lookup (pm_photon_estimate_shrunk_cut), as progressive photonmap runs it. */
typedef struct {
    float3 x, n;
} cut_ctx;
static bool cut(void *ctx, pm_region *reg, float rho)
{
    const cut_ctx *c = ctx;
    return pm_region_cut_support(reg, c->x, c->n, rho, probe, NULL);
}

enum { K = 16, MAPS = 48, QUERIES = 100 };

static pm_photon_map *build(int n, uint64_t seed)
{
    pm_photon *ph = malloc((size_t)n * sizeof *ph);
    assert_non_null(ph);
    trng r = {seed};
    for (int i = 0; i < n; i++) {
        float3 p = on_sphere(&r);
        ph[i] = pm_photon_make(p, f3s(1.0f), p, 0);
        pm_photon_set_normal(&ph[i], p);
    }
    pm_photon_map *m = pm_photon_map_build(ph, (size_t)n);
    free(ph);
    assert_non_null(m);
    return m;
}

/* The mean estimate / rho over QUERIES points of the sphere in each of MAPS maps of n photons,
 * and its standard error (*se, from the per-map means, which are independent). */
static double mean_ratio(int n, float rmax, float s2, bool support, bool tilt, double *se)
{
    const double rho = n / (4.0 * M_PI);
    pm_knn_scratch ks;
    pm_error err;
    assert_int_equal(pm_knn_scratch_init(&ks, K, &err), PM_OK);
    double sum = 0.0, sum2 = 0.0;
    trng r = {99};
    for (int mi = 0; mi < MAPS; mi++) {
        pm_photon_map *m = build(n, 7 + 1000 * (uint64_t)mi);
        double ms = 0.0;
        for (int q = 0; q < QUERIES; q++) {
            float3 x = on_sphere(&r), nn = x;
            pm_region reg;
            pm_region_probe(&reg, x, nn, rmax, 1e-5f, false, probe, NULL);
            int env = PM_ENVELOPE_DISC | (tilt ? PM_SHRUNK_SURFACE_AREA : 0);
            cut_ctx cc = {x, nn};
            rgb e = support ? pm_photon_estimate_shrunk_cut(m, x, nn, K, rmax, s2, env, &reg, cut, &cc, NULL, NULL, &ks)
                            : pm_photon_estimate_shrunk(m, x, nn, K, rmax, s2, env, &reg, NULL, NULL, &ks);
            ms += e.x / rho;
        }
        ms /= QUERIES;
        sum += ms;
        sum2 += ms * ms;
        pm_photon_map_free(m);
    }
    pm_knn_scratch_release(&ks);
    double mean = sum / MAPS;
    *se = sqrt(fmax(0.0, sum2 / MAPS - mean * mean) / (MAPS - 1));
    return mean;
}

/* Photon counts and lookup bounds: the 16-NN radius sqrt(64 / n) is 0.25 and 0.5 of the
 * sphere's radius, and the bound 2.4 times that, as the maps' default radius relates to the
 * scenes' estimates (bench-real env: blob radius 0.3 m, bound 0.52 m, k-NN radius ~0.2 m). */
static void test_uniform_on_sphere(void **state)
{
    (void)state;
    const int ns[] = {1024, 256};
    const float rmaxs[] = {0.6f, 1.2f};
    const float s2s[] = {1.0f, 0.5f};
    for (int a = 0; a < 2; a++)
        for (int b = 0; b < 2; b++) {
            double se_new, se_old, se_sup;
            double fixed = mean_ratio(ns[a], rmaxs[a], s2s[b], true, true, &se_new);
            double old = mean_ratio(ns[a], rmaxs[a], s2s[b], false, false, &se_old);
            double sup = mean_ratio(ns[a], rmaxs[a], s2s[b], true, false, &se_sup);
            print_message("n %d rmax %.2f s^2 %.2f: support + surface area %.4f +- %.4f; walls only %.4f +- %.4f; "
                          "support, projected area %.4f +- %.4f\n",
                          ns[a], rmaxs[a], s2s[b], fixed, se_new, old, se_old, sup, se_sup);
            /* exact in expectation: within 3 standard errors and 1% (the region's sectors, the
             * lens and the quantised normals leave terms of second order in r / R) */
            assert_true(fabs(fixed - 1.0) < 3.0 * se_new + 0.01);
            if (a == 1) {
                /* sparse: the old estimate hangs its disc past the sphere curving away (0.57 at
                 * s^2 = 1), and the support alone, per projected area, reads bright (+3%) */
                assert_true(old < 0.95);
                assert_true(sup > 1.0 + 3.0 * se_sup);
            }
        }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_uniform_on_sphere),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
