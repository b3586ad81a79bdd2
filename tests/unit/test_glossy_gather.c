/* test_glossy_gather.c — photonmap next to glossy metal (issue 16: the metal bench scene's
 * indirect layer read -15%), against brute force: a diffuse floor and wall with thin glossy
 * metal rods (radius 0.05, far below the automatic lookup radius) and a small metal sphere on
 * the floor, under an area light, rendered by `photonmap` and by `path` (unbiased, 1024 spp)
 * on the same tiny image, for a sharp (roughness 0.1) and a rough (0.3) silver. The light that
 * reaches the floor by way of the metal (L G D E), the floor seen in the metal (L D G E) and
 * the metal seen in the metal are indirect in path's decomposition; photonmap's indirect layer
 * must have path's energy within 5% and its beauty within 1.5%, with the irradiance cache on
 * and off. The global map's estimate at a glossy gather hit (photons on a rod thinner than the
 * lookup disc, f of a narrow lobe evaluated in the query's frame for photons with other
 * normals) read the indirect layer 16-17% dark here. */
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

static pm_scene *metal_scene(float roughness)
{
    pm_scene_desc d;
    memset(&d, 0, sizeof d);
    int floor_m = ts_add_lambert(&d, "floor", 0.6f, 0.6f, 0.6f);
    int metal = ts_add_material(&d, "metal", "conductor");
    ts_mat_float(&d.materials[metal], "preset", 2.0f); /* silver (pm_metal_names) */
    ts_mat_float(&d.materials[metal], "roughness", roughness);
    ts_add_quad(&d, f3(-3, 0, -3), f3(0, 0, 6), f3(6, 0, 0), floor_m);
    ts_add_quad(&d, f3(-3, 0, 1.6f), f3(6, 0, 0), f3(0, 3, 0), floor_m); /* a diffuse wall behind */
    /* thin metal rods (radius 0.05, far below the automatic lookup radius ~0.4: the bench's
     * torus knot against its 26 cm), lying on the floor and leaning, and a small sphere */
    for (int i = 0; i < 5; i++) {
        float x = -1.2f + 0.6f * (float)i;
        ts_add_cylinder(&d, f3(x, 0.05f, -0.8f), f3(x + 0.3f, 0.05f + 0.6f * (float)(i % 2), 1.2f), 0.05f, 1, metal);
    }
    ts_add_sphere(&d, f3(0.2f, 0.25f, -0.2f), 0.25f, metal);
    ts_add_area_light(&d, f3(-1.0f, 3.0f, -1.0f), f3(2.0f, 0, 0), f3(0, 0, 2.0f), f3s(2.0f));
    ts_set_camera(&d, f3(0.0f, 1.6f, -3.2f), f3(0.0f, 0.4f, 0.4f), f3(0, 1, 0), 50.0f, W, H);
    return rf_build(&d);
}

static void check_scene(float roughness)
{
    pm_scene *s = metal_scene(roughness);
    pm_pool *pool = pm_pool_new(2);
    assert_non_null(pool);
    print_message("roughness %.2f:\n", roughness);
    rf_means ref = rf_path_reference(s, pool, 0.1); /* the case is about indirect light */
    /* path's reference is within 0.1% (seeds 1-3 agree to that); photonmap's indirect
     * with seeds 1-3 read 0.97-1.03 (light sampled at glossy gather hits is noisy), and
     * at 4x the photons and spp 1.005-1.017 (the floor's own blur at the lookup radius).
     * Before glossy surfaces were passed: indirect 0.83-0.84, beauty 0.966-0.973. */
    for (int ic = 0; ic <= 1; ic++) rf_photonmap_against_path(s, pool, ic, ref, 0.05, 0.015);
    pm_pool_free(pool);
    pm_scene_free(s);
}

static void test_sharp_metal(void **state)
{
    (void)state;
    check_scene(0.1f); /* sharp */
}

static void test_rough_metal(void **state)
{
    (void)state;
    check_scene(0.3f); /* rough */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sharp_metal),
        cmocka_unit_test(test_rough_metal),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
