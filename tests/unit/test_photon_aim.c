/* test_photon_aim.c — caustic photons aimed at the specular shapes (core/photon/photon_aim.c,
 * photons.caustic_aim), against mathematics:
 *   - analytic: a point light of intensity I inside a closed diffuse sphere, a mirror sphere of
 *     reflectance R subtending the solid angle Ω = 2π(1 - cos θ): the caustic map's total
 *     power is exactly R·I·Ω (every reflected photon lands on the enclosure once). Aimed and
 *     unaimed maps must both match it within their noise (z-tests, the noise from the photons
 *     themselves), and the aimed one must be far less noisy;
 *   - the same with a glass sphere (no absorption: E[power] = I·Ω, refraction and Fresnel);
 *   - energy: for an area light, a sphere light, a spot light (falloff) and a directional light
 *     with several specular shapes (overlapping cones and discs, one-sided emitters), the
 *     aimed caustic map's total power equals the unaimed one's within the two noises;
 *   - more caustic photons are stored per emitted photon when aimed, and the decisions say so;
 *   - determinism: the aimed maps are identical for 1 and 2 threads;
 *   - global photons aimed at what is seen (photons.importons + importon_aim): the first-hit
 *     power kept near the importons equals the unaimed map's within the noises (point, area,
 *     directional, spot, sphere lights), with more photons kept per emitted one. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../../core/photon/pm_photon_trace.h"
#include "pm_light.h"
#include "pm_render.h"
#include "render_fixture.h"
#include "test_scenes.h"

/* The caustic map of n stored photons, aimed or not; its total power (mean of RGB) and the
 * variance of that total: each emitted path leaves at most one caustic photon in these scenes
 * (the specular shapes are convex and apart, and a path ends being caustic at its first
 * diffuse hit), so the total is a sum over independent emissions, var = Σx² - (Σx)²/E. */
typedef struct {
    double sum, var, per_emitted;
    uint64_t emitted;
    size_t n;
    bool aimed;
} caustic_total;

static caustic_total caustic_map(const pm_scene *s, bool aim, uint64_t n, pm_pool *pool, struct pm_photon_maps **keep)
{
    pm_render_settings rs;
    pm_render_settings_default(&rs);
    rs.photons.caustic = n;
    rs.photons.global = 0;
    rs.photons.irradiance_stride = 0;
    rs.photons.caustic_aim = aim;
    rs.photons.max_emitted = 400 * n;
    pm_photon_needs needs = {false, true, false};
    struct pm_photon_maps *m = NULL;
    pm_error err;
    memset(&err, 0, sizeof err);
    if (pm_photon_maps_build(s, &rs.photons, 7, needs, pool, NULL, &m, &err) != PM_OK) fail_msg("build: %s", err.message);
    caustic_total t = {0};
    t.aimed = m->caustic_aimed;
    t.emitted = m->emitted_caustic;
    t.n = pm_photon_map_count(m->caustic);
    const pm_photon *ph = pm_photon_map_photons(m->caustic);
    double s2 = 0.0;
    for (size_t i = 0; i < t.n; i++) {
        rgb p = pm_photon_power(&ph[i]);
        double v = (p.x + p.y + p.z) / 3.0;
        t.sum += v;
        s2 += v * v;
    }
    t.var = fmax(0.0, s2 - t.sum * t.sum / (double)(t.emitted ? t.emitted : 1));
    t.per_emitted = t.emitted ? (double)t.n / (double)t.emitted : 0.0;
    if (keep) *keep = m;
    else pm_photon_maps_free(m);
    return t;
}

/* A diffuse enclosure (radius 10, two-sided lambert) around the origin. */
static void enclosure(pm_scene_desc *d)
{
    memset(d, 0, sizeof *d);
    int wall = ts_add_lambert(d, "wall", 0.5f, 0.5f, 0.5f);
    ts_add_sphere(d, f3s(0.0f), 10.0f, wall);
    ts_set_camera(d, f3(0, 0, 5), f3(0, 0, 0), f3(0, 1, 0), 60.0f, 16, 16);
}

static void check_analytic(const char *what, pm_scene *s, double exact)
{
    caustic_total u = caustic_map(s, false, 20000, g_pool2, NULL);
    caustic_total a = caustic_map(s, true, 20000, g_pool2, NULL);
    assert_false(u.aimed);
    assert_true(a.aimed);
    double zu = (u.sum - exact) / sqrt(u.var), za = (a.sum - exact) / sqrt(a.var);
    print_message("%s: exact %.6g; unaimed %.6g (z %+.2f, %.4g per emitted), aimed %.6g (z %+.2f, %.4g per emitted); "
                  "sd unaimed/aimed %.3g\n",
                  what, exact, u.sum, zu, u.per_emitted, a.sum, za, a.per_emitted, sqrt(u.var / a.var));
    /* z-tests at 4.5 sd (the Sobol emission is stratified, so the iid noise is an upper bound)
     * plus 0.2% for the RGBE records (unbiased dither, but an estimate of the power). */
    double slack = 0.002 * exact;
    if (!(fabs(u.sum - exact) < 4.5 * sqrt(u.var) + slack)) fail_msg("%s unaimed: %g vs exact %g", what, u.sum, exact);
    if (!(fabs(a.sum - exact) < 4.5 * sqrt(a.var) + slack)) fail_msg("%s aimed: %g vs exact %g", what, a.sum, exact);
    /* Aiming spends every photon on the specular shape: many more caustic photons per
     * emitted one, and a total far less noisy. */
    assert_true(a.per_emitted > 5.0 * u.per_emitted);
    assert_true(a.var < 0.25 * u.var);
}

static void test_mirror_sphere_analytic(void **state)
{
    /* Point light at the origin, I = 100; mirror sphere r = 1 at distance 4, R = 0.8. */
    pm_scene_desc d;
    enclosure(&d);
    int mir = ts_add_material(&d, "mirror", "mirror");
    ts_mat_rgb(&d.materials[mir], "reflectance", 0.8f, 0.8f, 0.8f);
    ts_add_sphere(&d, f3(0, 0, -4), 1.0f, mir);
    ts_add_point_light(&d, f3s(0.0f), f3s(100.0f));
    pm_scene *s = rf_build(&d);
    double sin2 = 1.0 / 16.0, omega = 2.0 * M_PI * (1.0 - sqrt(1.0 - sin2));
    check_analytic("mirror sphere, point light", s, 0.8 * 100.0 * omega);
    pm_scene_free(s);
}

static void test_glass_sphere_analytic(void **state)
{
    /* No absorption in glass and every exit lands on the enclosure: E[power] = I·Ω. */
    pm_scene_desc d;
    enclosure(&d);
    int glass = ts_add_material(&d, "glass", "dielectric");
    ts_mat_float(&d.materials[glass], "ior", 1.5f);
    ts_add_sphere(&d, f3(1, 2, -5), 1.5f, glass);
    ts_add_point_light(&d, f3s(0.0f), f3s(50.0f));
    pm_scene *s = rf_build(&d);
    double dist2 = 1.0 + 4.0 + 25.0, sin2 = 2.25 / dist2, omega = 2.0 * M_PI * (1.0 - sqrt(1.0 - sin2));
    check_analytic("glass sphere, point light", s, 50.0 * omega);
    pm_scene_free(s);
}

/* Aimed vs unaimed: equal total caustic power within the two noises, and at least min_gain
 * times the caustic photons per emitted photon when aimed. */
static void check_equal(const char *what, pm_scene *s, uint64_t n, double min_gain)
{
    caustic_total u = caustic_map(s, false, n, g_pool2, NULL);
    caustic_total a = caustic_map(s, true, n, g_pool2, NULL);
    assert_true(a.aimed);
    double sd = sqrt(u.var + a.var), z = (a.sum - u.sum) / sd;
    print_message("%s: unaimed %.6g (%.4g per emitted), aimed %.6g (%.4g per emitted), z %+.2f, sd unaimed/aimed %.3g\n", what,
                  u.sum, u.per_emitted, a.sum, a.per_emitted, z, sqrt(u.var / a.var));
    if (!(fabs(a.sum - u.sum) < 4.5 * sd + 0.003 * u.sum)) fail_msg("%s: aimed %g vs unaimed %g (sd %g)", what, a.sum, u.sum, sd);
    assert_true(a.per_emitted > min_gain * u.per_emitted);
}

/* A floor, a mirror sphere, a glass sphere and a glass box (triangles), lit from above. */
static void specular_objects(pm_scene_desc *d)
{
    memset(d, 0, sizeof *d);
    int floor_m = ts_add_lambert(d, "floor", 0.6f, 0.6f, 0.6f);
    int mir = ts_add_material(d, "mirror", "mirror");
    int glass = ts_add_material(d, "glass", "dielectric");
    ts_mat_float(&d->materials[glass], "ior", 1.5f);
    ts_add_quad(d, f3(-20, 0, -20), f3(0, 0, 40), f3(40, 0, 0), floor_m); /* normal +y */
    ts_add_sphere(d, f3(-1.5f, 1, 0), 1.0f, mir);
    ts_add_sphere(d, f3(1.0f, 0.8f, 0.5f), 0.8f, glass);
    pm_shape_desc *b = ts_add_shape(d, PM_SHAPE_BOX, glass);
    b->prm.min = f3(0.0f, 0.01f, -2.5f);
    b->prm.max = f3(1.0f, 1.5f, -1.5f);
    ts_set_camera(d, f3(0, 4, 8), f3(0, 0, 0), f3(0, 1, 0), 50.0f, 16, 16);
}

static void test_area_light_equal(void **state)
{
    pm_scene_desc d;
    specular_objects(&d);
    ts_add_area_light(&d, f3(-3, 6, -3), f3(6, 0, 0), f3(0, 0, 6), f3s(5.0f)); /* emits -y */
    pm_scene *s = rf_build(&d);
    check_equal("area light (one-sided, large)", s, 20000, 5.0);
    pm_scene_free(s);
}

static void test_sphere_light_equal(void **state)
{
    pm_scene_desc d;
    specular_objects(&d);
    pm_light_desc *l = ts_add_light(&d, "sphere");
    pm_light_set3(l, "center", f3(2, 5, 1));
    pm_light_setf(l, "radius", 0.7f);
    pm_light_set3(l, "radiance", f3s(20.0f));
    pm_scene *s = rf_build(&d);
    check_equal("sphere light", s, 20000, 5.0);
    pm_scene_free(s);
}

static void test_spot_light_equal(void **state)
{
    /* The spot's edge crosses the objects, so the falloff weights the aimed photons. */
    pm_scene_desc d;
    specular_objects(&d);
    pm_light_desc *l = ts_add_light(&d, "spot");
    pm_light_set3(l, "position", f3(0, 6, 0));
    pm_light_set3(l, "direction", f3_norm(f3(-0.2f, -1, 0)));
    pm_light_set3(l, "intensity", f3s(200.0f));
    pm_light_setf(l, "inner_deg", 5.0f);
    pm_light_setf(l, "outer_deg", 20.0f);
    pm_scene *s = rf_build(&d);
    /* the spot's cone is already narrow: aiming gains less */
    check_equal("spot light (falloff across the objects)", s, 20000, 1.15);
    pm_scene_free(s);
}

static void test_directional_light_equal(void **state)
{
    pm_scene_desc d;
    specular_objects(&d);
    pm_light_desc *l = ts_add_light(&d, "directional");
    pm_light_set3(l, "direction", f3_norm(f3(0.3f, -1, 0.2f)));
    pm_light_set3(l, "irradiance", f3s(3.0f));
    pm_scene *s = rf_build(&d);
    check_equal("directional light (discs)", s, 20000, 50.0);
    pm_scene_free(s);
}

static void test_aimed_deterministic(void **state)
{
    pm_scene_desc d;
    specular_objects(&d);
    ts_add_point_light(&d, f3(0, 5, 0), f3s(30.0f));
    pm_scene *s = rf_build(&d);
    struct pm_photon_maps *m1 = NULL, *m2 = NULL;
    caustic_total a1 = caustic_map(s, true, 10000, g_pool1, &m1);
    caustic_total a2 = caustic_map(s, true, 10000, g_pool2, &m2);
    assert_true(a1.aimed && a2.aimed);
    assert_int_equal(a1.n, a2.n);
    assert_int_equal(m1->emitted, m2->emitted);
    assert_memory_equal(pm_photon_map_photons(m1->caustic), pm_photon_map_photons(m2->caustic), a1.n * sizeof(pm_photon));
    pm_photon_maps_free(m1);
    pm_photon_maps_free(m2);
    pm_scene_free(s);
}

/* Global photons toward what is seen (photons.importons with photons.importon_aim): the power
 * of the first-hit photons kept near the importons must not change (z-test against the unaimed
 * map), and more of them are kept per emitted photon. Each emitted path leaves at most one
 * first-hit photon, so their total is a sum over independent emissions. */
typedef struct {
    double sum, var, per_emitted;
    int spheres;
} direct_total;

static direct_total seen_map(const pm_scene *s, bool aim, uint64_t n)
{
    pm_render_settings rs;
    pm_render_settings_default(&rs);
    rs.photons.global = n;
    rs.photons.caustic = 0;
    rs.photons.irradiance_stride = 0;
    rs.photons.importons = 20000;
    rs.photons.importon_aim = aim;
    rs.photons.max_radius = 0.5f; /* a fixed keep radius: equal for both maps */
    rs.photons.max_emitted = 400 * n;
    pm_photon_needs needs = {true, false, false};
    struct pm_photon_maps *m = NULL;
    pm_error err;
    memset(&err, 0, sizeof err);
    if (pm_photon_maps_build(s, &rs.photons, 5, needs, g_pool2, NULL, &m, &err) != PM_OK) fail_msg("build: %s", err.message);
    direct_total t = {0};
    const pm_photon *ph = pm_photon_map_photons(m->global);
    size_t cnt = pm_photon_map_count(m->global), nd = 0;
    double s2 = 0.0;
    for (size_t i = 0; i < cnt; i++) {
        if (!(ph[i].flags & PM_PHOTON_DIRECT)) continue;
        rgb p = pm_photon_power(&ph[i]);
        double v = (p.x + p.y + p.z) / 3.0;
        t.sum += v;
        s2 += v * v;
        nd++;
    }
    t.var = fmax(0.0, s2 - t.sum * t.sum / (double)m->emitted_global);
    t.per_emitted = (double)nd / (double)m->emitted_global;
    t.spheres = m->seen_spheres;
    pm_photon_maps_free(m);
    return t;
}

static void check_seen(const char *what, pm_scene *s)
{
    direct_total u = seen_map(s, false, 20000), a = seen_map(s, true, 20000);
    assert_int_equal(u.spheres, 0);
    assert_true(a.spheres > 0);
    double sd = sqrt(u.var + a.var), z = (a.sum - u.sum) / sd;
    print_message("%s: first-hit power near the importons: unaimed %.6g (%.4g kept per emitted), aimed at %d spheres %.6g "
                  "(%.4g per emitted), z %+.2f\n",
                  what, u.sum, u.per_emitted, a.spheres, a.sum, a.per_emitted, z);
    if (!(fabs(a.sum - u.sum) < 4.5 * sd + 0.003 * u.sum)) fail_msg("%s: aimed %g vs unaimed %g (sd %g)", what, a.sum, u.sum, sd);
    assert_true(a.per_emitted > 1.5 * u.per_emitted);
}

/* A 200 x 200 floor with a few boxes; the camera sees a small part of it. */
static void seen_scene(pm_scene_desc *d)
{
    memset(d, 0, sizeof *d);
    int floor_m = ts_add_lambert(d, "floor", 0.6f, 0.6f, 0.6f);
    ts_add_quad(d, f3(-100, 0, -100), f3(0, 0, 200), f3(200, 0, 0), floor_m);
    for (int i = 0; i < 4; i++) {
        pm_shape_desc *b = ts_add_shape(d, PM_SHAPE_BOX, floor_m);
        b->prm.min = f3(-60.0f + 40.0f * i, 0.0f, 10.0f);
        b->prm.max = f3(-58.0f + 40.0f * i, 3.0f, 12.0f);
    }
    ts_set_camera(d, f3(0, 4, -10), f3(0, 0, 0), f3(0, 1, 0), 30.0f, 32, 32);
}

static void test_seen_point_light(void **state)
{
    pm_scene_desc d;
    seen_scene(&d);
    ts_add_point_light(&d, f3(5, 30, 5), f3s(1000.0f));
    pm_scene *s = rf_build(&d);
    check_seen("point light", s);
    pm_scene_free(s);
}

static void test_seen_area_light(void **state)
{
    pm_scene_desc d;
    seen_scene(&d);
    ts_add_area_light(&d, f3(-20, 40, -20), f3(40, 0, 0), f3(0, 0, 40), f3s(2.0f));
    pm_scene *s = rf_build(&d);
    check_seen("area light", s);
    pm_scene_free(s);
}

static void test_seen_directional_light(void **state)
{
    pm_scene_desc d;
    seen_scene(&d);
    pm_light_desc *l = ts_add_light(&d, "directional");
    pm_light_set3(l, "direction", f3_norm(f3(0.2f, -1, 0.3f)));
    pm_light_set3(l, "irradiance", f3s(3.0f));
    pm_scene *s = rf_build(&d);
    check_seen("directional light", s);
    pm_scene_free(s);
}

static void test_seen_spot_and_sphere_lights(void **state)
{
    pm_scene_desc d;
    seen_scene(&d);
    pm_light_desc *l = ts_add_light(&d, "spot");
    pm_light_set3(l, "position", f3(0, 40, 0));
    pm_light_set3(l, "direction", f3_norm(f3(0.1f, -1, 0.1f)));
    pm_light_set3(l, "intensity", f3s(800.0f));
    pm_light_setf(l, "inner_deg", 30.0f);
    pm_light_setf(l, "outer_deg", 60.0f);
    pm_scene *s = rf_build(&d);
    check_seen("spot light", s);
    pm_scene_free(s);
    seen_scene(&d);
    l = ts_add_light(&d, "sphere");
    pm_light_set3(l, "center", f3(-10, 25, 10));
    pm_light_setf(l, "radius", 3.0f);
    pm_light_set3(l, "radiance", f3s(5.0f));
    s = rf_build(&d);
    check_seen("sphere light", s);
    pm_scene_free(s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_mirror_sphere_analytic), cmocka_unit_test(test_glass_sphere_analytic),
        cmocka_unit_test(test_area_light_equal),       cmocka_unit_test(test_sphere_light_equal),
        cmocka_unit_test(test_spot_light_equal),       cmocka_unit_test(test_directional_light_equal),
        cmocka_unit_test(test_aimed_deterministic),
        cmocka_unit_test(test_seen_point_light),       cmocka_unit_test(test_seen_area_light),
        cmocka_unit_test(test_seen_directional_light), cmocka_unit_test(test_seen_spot_and_sphere_lights),
    };
    return cmocka_run_group_tests(tests, rf_setup, rf_teardown);
}
