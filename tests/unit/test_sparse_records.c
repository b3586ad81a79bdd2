/* test_sparse_records.c — precomputed irradiance (core/photon/photon_irradiance.c) where fewer
 * than k photons lie within the lookup radius, against mathematics: under a uniform sky of
 * radiance L every point of a lone convex surface has irradiance πL, so the records' mean
 * irradiance must be πL (with photons.sparse_support on; off, the sphere reads -92%).
 *   - a small sphere (radius 0.2) inside a lookup radius of 0.3, a few thousand photons, k far
 *     above what any disc holds: its photons cover only part of the disc, and dividing by the
 *     disc read 8% of πL (issue 16: the environment scene's meshes read 4-16% of their
 *     radiance); with photons.sparse_support such records measure the surface that exists around them (pm_region_of_scene
 *     with support) and divide by its area;
 *   - a large open quad with the same sparse photons: its discs are filled (the surface goes on),
 *     the records stay at πL — with the record's own photon left out (counted, it read +3.2%).
 * Each is the mean over ~1000 records of one map (its photon noise ~2%). */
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
#include "sky_scene.h"

/* The records' mean irradiance (channel mean) for a lone sphere or quad under a uniform sky. */
static double records_mean(bool sphere, uint64_t photons, float radius, bool support, size_t *nrec)
{
    pm_scene *s = sky_scene(sphere);
    pm_render_settings rs;
    pm_render_settings_default(&rs);
    rs.photons.global = photons;
    rs.photons.irradiance_stride = 2;
    rs.photons.estimate = 5000; /* more than any disc holds: every record's estimate is sparse */
    rs.photons.max_radius = radius;
    rs.photons.sparse_support = support;
    pm_photon_needs needs = {true, false, false};
    struct pm_photon_maps *maps = NULL;
    pm_error err;
    memset(&err, 0, sizeof err);
    if (pm_photon_maps_build(s, &rs.photons, 7, needs, g_pool2, NULL, &maps, &err) != PM_OK) fail_msg("maps: %s", err.message);
    assert_non_null(maps->irradiance);
    assert_true(fabsf(maps->global_radius - radius) < 1e-6f * radius);
    const pm_photon *rec = pm_photon_map_photons(maps->irradiance);
    size_t n = pm_photon_map_count(maps->irradiance), used = 0;
    double sum = 0.0;
    for (size_t i = 0; i < n; i++) {
        float3 p = pm_photon_pos(&rec[i]);
        /* the quad: records whose disc lies on it (its edges are another matter) */
        if (!sphere && (fabsf(p.x) > 2.0f - radius || fabsf(p.z) > 2.0f - radius)) continue;
        sum += f3_avg(pm_photon_power(&rec[i]));
        used++;
    }
    *nrec = used;
    pm_photon_maps_free(maps);
    pm_scene_free(s);
    return sum / (double)used;
}

static void expect_pi(const char *what, double got, size_t n, double tol)
{
    print_message("%-40s %zu records, E = %.4f (pi L = %.4f, %+.2f%%)\n", what, n, got, M_PI, 100.0 * (got / M_PI - 1.0));
    if (!(fabs(got / M_PI - 1.0) < tol)) fail_msg("%s: irradiance %.4f, expected pi = %.4f", what, got, M_PI);
}

static void test_small_sphere(void **state)
{
    size_t n;
    double off = records_mean(true, 2000, 0.3f, false, &n);
    print_message("sphere r 0.2, photons.sparse_support off: E = %.4f (%+.1f%%)\n", off, 100.0 * (off / M_PI - 1.0));
    double e = records_mean(true, 2000, 0.3f, true, &n);
    expect_pi("sphere r 0.2, lookup radius 0.3", e, n, 0.05);
}

static void test_open_quad(void **state)
{
    size_t n;
    double e = records_mean(false, 4000, 0.3f, true, &n);
    expect_pi("open quad 4 x 4, lookup radius 0.3", e, n, 0.02);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_small_sphere),
        cmocka_unit_test(test_open_quad),
    };
    return cmocka_run_group_tests(tests, rf_setup, rf_teardown);
}
