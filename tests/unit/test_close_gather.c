/* test_close_gather.c — photonmap's final gathering beside geometry thinner than the lookup
 * disc (issue 16: the floor bench scene's indirect layer read -2.7%, the floor lit by the
 * bunny and blob), against brute force: a diffuse floor with diffuse rods (radius 0.12) and
 * spheres (radius 0.25) standing and lying on it, narrower than the automatic lookup disc
 * (radius 0.47), under a point light, rendered by `photonmap` and by `path` (unbiased, 1024
 * spp) on the same tiny image. The only indirect light is the floor lit by the rods and
 * spheres and they by the floor (L D D E and longer), so it is exactly what a final-gather
 * ray near the rods finds: a hit nearer than the lookup radius on a surface smaller than the
 * disc, where the global map's estimate (photons on the part of the disc that has surface,
 * divided by more) reads low. photonmap's indirect layer (irradiance cache off: every pixel
 * gathers) must have path's energy within 5% and its beauty within 1%. Before such hits were
 * passed by one more bounce (photonmap.c, PM_FG_PASS_RADII): indirect 0.794, beauty 0.978;
 * passing hits nearer than r: 0.937 and 0.994; nearer than 2 r (as now): 0.968 and 0.997.
 * (With the irradiance cache on, this 32x32 image reads 0.61 before and after — a separate
 * problem of the cache at a tiny image, left.) */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "photon/pm_photon_map.h"
#include "pm_render.h"
#include "render_fixture.h"
#include "test_scenes.h"

enum { W = 32, H = 32 };

static pm_scene *thin_scene(void)
{
    pm_scene_desc d;
    memset(&d, 0, sizeof d);
    int floor_m = ts_add_lambert(&d, "floor", 0.6f, 0.6f, 0.6f);
    int white = ts_add_lambert(&d, "white", 0.85f, 0.85f, 0.85f);
    ts_add_quad(&d, f3(-4, 0, -4), f3(0, 0, 8), f3(8, 0, 0), floor_m);
    /* rods lying on the floor and standing at an angle, and spheres, all narrower than the
     * lookup disc (radius ~0.46) and near the floor they light */
    for (int i = 0; i < 3; i++) {
        float x = -1.0f + 0.9f * (float)i;
        ts_add_cylinder(&d, f3(x, 0.12f, -0.6f), f3(x + 0.2f, 0.12f + 0.6f * (float)(i % 2), 0.9f), 0.12f, 1, white);
    }
    for (int i = 0; i < 2; i++) ts_add_sphere(&d, f3(-0.55f + 0.9f * (float)i, 0.25f, -0.9f), 0.25f, white);
    ts_add_point_light(&d, f3(0.3f, 1.8f, -0.4f), f3s(4.0f));
    ts_set_camera(&d, f3(0.0f, 1.4f, -2.6f), f3(0.0f, 0.1f, 0.0f), f3(0, 1, 0), 45.0f, W, H);
    return rf_build(&d);
}

static void check(int ic)
{
    pm_scene *s = thin_scene();
    pm_pool *pool = pm_pool_new(2);
    assert_non_null(pool);
    rf_means ref = rf_path_reference(s, pool, 0.05); /* the case is about indirect light */
    float radius = rf_photonmap_against_path(s, pool, ic, ref, 0.05, 0.01);
    assert_true(radius > 2.0f * 0.1f); /* the disc is wider than the rods and spheres */
    pm_pool_free(pool);
    pm_scene_free(s);
}

static void test_cache_off(void **state)
{
    (void)state;
    check(0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_cache_off),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
