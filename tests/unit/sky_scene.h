/* sky_scene.h — the scene of the sparse-estimate checks (tests/unit/test_sparse_records.c and
 * the measurement tests/bench/sparse_estimate.c), in one place so both measure the same thing:
 * a lone grey Lambertian surface (albedo 0.5) under a uniform environment of radiance L = 1,
 * either a small sphere (centre (0, 0.5, 0), radius 0.2) or an open 4 x 4 quad in y = 0 facing
 * +y (corners (±2, 0, ±2)); the camera (8 x 8 pixels) only makes the scene valid. Every point
 * of either surface sees the whole sky over its hemisphere (the sphere is convex, the quad
 * flat and alone), so its irradiance is πL: the expected value of both checks. Header-only;
 * include it after <cmocka.h> (it builds with render_fixture.h's rf_build, whose pools the
 * includer then uses: rf_setup / rf_teardown, g_pool2). The caller frees the scene. */
#ifndef PM_SKY_SCENE_H
#define PM_SKY_SCENE_H

#include <stdbool.h>
#include <string.h>

#include "render_fixture.h"
#include "test_scenes.h"

static inline pm_scene *sky_scene(bool sphere)
{
    pm_scene_desc d;
    memset(&d, 0, sizeof d);
    int m = ts_add_lambert(&d, "m", 0.5f, 0.5f, 0.5f);
    if (sphere) ts_add_sphere(&d, f3(0, 0.5f, 0), 0.2f, m);
    else ts_add_quad(&d, f3(-2, 0, -2), f3(0, 0, 4), f3(4, 0, 0), m); /* faces +y */
    pm_light_set3(ts_add_light(&d, "environment"), "radiance", f3s(1.0f));
    ts_set_camera(&d, f3(0, 3, -6), f3(0, 0, 0), f3(0, 1, 0), 30.0f, 8, 8);
    return rf_build(&d);
}

#endif
