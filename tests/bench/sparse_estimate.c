/* sparse_estimate.c — a measurement, not in CI (docs/BENCHMARKS.md, "env: why photonmap's
 * indirect is dark"): the global map's irradiance estimate (core/photon/photon_estimate.c)
 * where fewer than k photons lie within the maximum radius, against mathematics: under a
 * uniform sky of radiance L every surface point that sees the whole sky has irradiance πL.
 * With the estimator as it is, the small sphere reads -92% and the quad's edges -29% (it exits
 * 1); letting the photons' hull through when fewer than k were found fixes both but brightened
 * the window and gap scenes' indirect by 2-4% (the table there), so it was not merged.
 * Build and run:
 *   cc -std=c11 -D_GNU_SOURCE -O2 -Icore -Iproto tests/bench/sparse_estimate.c build/libpmproto.a \
 *      build/libpmcore.a $(LIBS of the Makefile) -lcmocka -o /tmp/sparse_estimate && /tmp/sparse_estimate
 *   - a small sphere (radius 0.2) smaller than the lookup ball (0.3): its photons cover less
 *     than π r² of the tangent plane; dividing by π r² reads it 12x dark (issue 16: the
 *     environment scene's meshes read 4-16% of their radiance), the photons' hull must not;
 *   - a sparse open quad: inside (a filled disc) the estimate stays πL, and along its edges
 *     (half a disc) too;
 * each the mean of 400 queries over one map of a few thousand photons (its noise ~2%). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../../core/photon/pm_photon_map.h"
#include "../../core/photon/pm_photon_trace.h"
#include "pm_light.h"
#include "pm_render.h"
#include "../unit/sky_scene.h"

enum { NQ = 400, K = 8000 };

static struct pm_photon_maps *build_maps(const pm_scene *s, uint64_t photons)
{
    pm_render_settings rs;
    pm_render_settings_default(&rs);
    rs.photons.global = photons;
    rs.photons.irradiance_stride = 0;
    pm_photon_needs needs = {true, false, false};
    struct pm_photon_maps *maps = NULL;
    pm_error err;
    memset(&err, 0, sizeof err);
    if (pm_photon_maps_build(s, &rs.photons, 7, needs, g_pool2, NULL, &maps, &err) != PM_OK) fail_msg("maps: %s", err.message);
    return maps;
}

/* Mean irradiance (channel mean) over the query points, each with its normal. */
static double mean_irradiance(const struct pm_photon_maps *maps, const float3 *x, const float3 *n, int nq, float max_r,
                              int envelope)
{
    pm_knn_scratch sc;
    pm_error err;
    assert_int_equal(pm_knn_scratch_init(&sc, K, &err), PM_OK);
    double sum = 0.0;
    for (int i = 0; i < nq; i++)
        sum += f3_avg(pm_photon_irradiance(maps->global, x[i], n[i], K, max_r, envelope, PM_FILTER_NONE, 1.0f, &sc));
    pm_knn_scratch_release(&sc);
    return sum / nq;
}

static void expect_pi(const char *what, double got, double tol)
{
    print_message("%-34s E = %.4f (pi L = %.4f, %+.2f%%)\n", what, got, M_PI, 100.0 * (got / M_PI - 1.0));
    if (!(fabs(got / M_PI - 1.0) < tol)) fail_msg("%s: irradiance %.4f, expected pi = %.4f", what, got, M_PI);
}

static void test_small_sphere(void **state)
{
    pm_scene *s = sky_scene(true);
    struct pm_photon_maps *maps = build_maps(s, 3000);
    assert_true(pm_photon_map_count(maps->global) < K); /* every query finds fewer than k */
    float3 x[NQ], n[NQ];
    for (int i = 0; i < NQ; i++) { /* a Fibonacci sphere of query points */
        double z = 1.0 - (2.0 * i + 1.0) / NQ, r = sqrt(1.0 - z * z), ph = i * M_PI * (3.0 - sqrt(5.0));
        n[i] = f3((float)(r * cos(ph)), (float)z, (float)(r * sin(ph)));
        x[i] = f3_madd(f3(0, 0.5f, 0), n[i], 0.2f);
    }
    expect_pi("sphere r 0.2, lookup 0.3, disc", mean_irradiance(maps, x, n, NQ, 0.3f, PM_ENVELOPE_DISC), 0.06);
    pm_photon_maps_free(maps);
    pm_scene_free(s);
}

static void test_sparse_quad(void **state)
{
    pm_scene *s = sky_scene(false);
    struct pm_photon_maps *maps = build_maps(s, 4000); /* 250 per unit area: ~70 in a disc of 0.3 */
    float3 x[NQ], n[NQ];
    for (int i = 0; i < NQ; i++) { /* inside: the disc lies on the quad */
        x[i] = f3(-1.5f + 3.0f * (float)(i % 20) / 19.0f, 0.0f, -1.5f + 3.0f * (float)(i / 20) / 19.0f);
        n[i] = f3(0, 1, 0);
    }
    expect_pi("open quad, inside", mean_irradiance(maps, x, n, NQ, 0.3f, PM_ENVELOPE_DISC), 0.04);
    for (int i = 0; i < NQ; i++) { /* 0.1 inside the four edges: 29% of the disc is off the quad */
        float t = -1.8f + 3.6f * (float)(i / 4) / (NQ / 4 - 1);
        int e = i % 4;
        x[i] = e == 0 ? f3(-1.9f, 0, t) : e == 1 ? f3(1.9f, 0, t) : e == 2 ? f3(t, 0, -1.9f) : f3(t, 0, 1.9f);
    }
    expect_pi("open quad, edges", mean_irradiance(maps, x, n, NQ, 0.3f, PM_ENVELOPE_DISC), 0.08);
    pm_photon_maps_free(maps);
    pm_scene_free(s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_small_sphere),
        cmocka_unit_test(test_sparse_quad),
    };
    return cmocka_run_group_tests(tests, rf_setup, rf_teardown);
}
