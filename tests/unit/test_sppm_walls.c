/* test_sppm_walls.c — sppm's visible points and progressive photonmap's gather lookups beside walls (issue 16: sppm read dark on the
 * real-geometry rooms, gap -4.5% indirect), against brute force: a closed diffuse corridor
 * (1 x 1 x 4, every wall and the floor meeting at right angles) lit by a point light, seen
 * from inside, rendered by `sppm` and by `path` (unbiased) on the same tiny image. With a
 * gather radius of 0.15 (a sixth of the corridor's width), a visible point within R of a
 * corner once divided its photons by the whole disc, half of which lies in the wall: sppm's
 * indirect layer must have path's energy within 2% and its beauty within 1% (the region,
 * pm_photon_region.h, cuts the disc at the walls). Measured: before the region indirect 0.961,
 * beauty 0.973; with it 0.9987 and 0.9992 (path 256 spp). One pass with sppm.no_region
 * (auto's pilot: the whole disc) casts no region rays and reads lower than with the region. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "pm_render.h"
#include "render_fixture.h"
#include "test_scenes.h"

enum { W = 24, H = 24 };

static pm_scene *corridor(void)
{
    pm_scene_desc d;
    memset(&d, 0, sizeof d);
    int m = ts_add_lambert(&d, "white", 0.7f, 0.7f, 0.7f);
    ts_add_quad(&d, f3(0, 0, 0), f3(0, 0, 4), f3(1, 0, 0), m); /* floor */
    ts_add_quad(&d, f3(0, 1, 0), f3(1, 0, 0), f3(0, 0, 4), m); /* ceiling */
    ts_add_quad(&d, f3(0, 0, 0), f3(0, 1, 0), f3(0, 0, 4), m); /* x = 0 */
    ts_add_quad(&d, f3(1, 0, 0), f3(0, 0, 4), f3(0, 1, 0), m); /* x = 1 */
    ts_add_quad(&d, f3(0, 0, 0), f3(1, 0, 0), f3(0, 1, 0), m); /* z = 0 */
    ts_add_quad(&d, f3(0, 0, 4), f3(0, 1, 0), f3(1, 0, 0), m); /* z = 4 */
    ts_add_point_light(&d, f3(0.5f, 0.8f, 0.6f), f3s(2.0f));
    ts_set_camera(&d, f3(0.5f, 0.5f, 0.05f), f3(0.5f, 0.4f, 4.0f), f3(0, 1, 0), 70.0f, W, H);
    return rf_build(&d);
}

/* The corridor's path reference (256 spp, seed 7): beauty and indirect means, rendered once for
 * both tests; rs comes back as the defaults with that seed, for the photon method to set. */
static pm_scene *corridor_reference(pm_render_settings *rs, double *ref_b, double *ref_i)
{
    static double b = -1.0, i = -1.0;
    pm_scene *s = corridor();
    pm_render_settings_default(rs);
    rs->seed = 7;
    if (b < 0.0) {
        snprintf(rs->integrator, sizeof rs->integrator, "path");
        rs->spp = 256;
        pm_render_job ref;
        rf_render(&ref, s, rs, g_pool2);
        b = rf_layer_mean(&ref.film, 0), i = rf_layer_mean(&ref.film, 4);
        pm_film_free(&ref.film);
        pm_render_settings_default(rs);
        rs->seed = 7;
    }
    *ref_b = b, *ref_i = i;
    return s;
}

static void test_corridor_against_path(void **state)
{
    (void)state;
    pm_render_settings rs;
    double ref_b, ref_i;
    pm_scene *s = corridor_reference(&rs, &ref_b, &ref_i);
    pm_render_job sp;
    snprintf(rs.integrator, sizeof rs.integrator, "sppm");
    rs.spp = 32;
    rs.sppm.photons_per_pass = 20000;
    rs.sppm.initial_radius = 0.15f;
    rf_render(&sp, s, &rs, g_pool2);
    double rb = rf_layer_mean(&sp.film, 0) / ref_b, ri = rf_layer_mean(&sp.film, 4) / ref_i;
    print_message("path beauty %.5g, indirect %.5g; sppm beauty ratio %.4f, indirect ratio %.4f\n", ref_b, ref_i, rb, ri);
    assert_true(ref_i > 0.2 * ref_b); /* the case is about indirect light */
    assert_true(fabs(ri - 1.0) < 0.02);
    assert_true(fabs(rb - 1.0) < 0.01);
    pm_film_free(&sp.film);
    /* sppm.no_region (internal, auto's sppm pilot only: pm_render.h): one pass with and without
     * the region, the same photons and visible points (same seed): without it no region rays,
     * and the whole disc reads lower beside the walls (the pilot's pessimistic reading) */
    rs.spp = 1;
    rf_render(&sp, s, &rs, g_pool2);
    double ri1 = rf_layer_mean(&sp.film, 4) / ref_i;
    uint64_t region_rays = sp.stats.rays.visibility_rays;
    pm_film_free(&sp.film);
    rs.sppm.no_region = 1;
    rf_render(&sp, s, &rs, g_pool2);
    double ri0 = rf_layer_mean(&sp.film, 4) / ref_i;
    print_message("one pass: indirect ratio %.4f with the region (%llu region rays), %.4f with sppm.no_region (%llu)\n",
                  ri1, (unsigned long long)region_rays, ri0, (unsigned long long)sp.stats.rays.visibility_rays);
    assert_true(region_rays > 0);
    assert_int_equal(sp.stats.rays.visibility_rays, 0);
    assert_true(ri0 < ri1);
    pm_film_free(&sp.film);
    pm_scene_free(s);
}

/* Progressive photonmap in the same corridor: its per-pass global lookups at gather hits
 * beside the walls (photons.progressive on, 8 passes of 20000 photons, automatic radius 0.1)
 * must give path's indirect energy within 1.2% and beauty within 0.8%. Measured: with the
 * plain disc 0.981 and 0.987; with the region (pm_photon_shrunk.h) 0.995 and 0.997. */
static void test_progressive_corridor_against_path(void **state)
{
    (void)state;
    pm_render_settings rs;
    double ref_b, ref_i;
    pm_scene *s = corridor_reference(&rs, &ref_b, &ref_i);
    pm_render_job pm;
    snprintf(rs.integrator, sizeof rs.integrator, "photonmap");
    rs.spp = 8;
    rs.photons.progressive = PM_PROGRESSIVE_ON;
    rs.photons.global = 20000;
    rf_render(&pm, s, &rs, g_pool2);
    double rb = rf_layer_mean(&pm.film, 0) / ref_b, ri = rf_layer_mean(&pm.film, 4) / ref_i;
    print_message("progressive photonmap: beauty ratio %.4f, indirect ratio %.4f (global radius %.3g)\n", rb, ri,
                  pm.stats.global_radius);
    assert_true(fabs(ri - 1.0) < 0.012);
    assert_true(fabs(rb - 1.0) < 0.008);
    pm_film_free(&pm.film);
    pm_scene_free(s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_corridor_against_path),
        cmocka_unit_test(test_progressive_corridor_against_path),
    };
    return cmocka_run_group_tests(tests, rf_setup, rf_teardown);
}
