/* test_lights.c — every light type's point sampling (pm_light_sample_li, used for shadow rays)
 * and emission sampling (pm_light_sample_le, used for photons) describe the same light:
 *   - power: the mean flux per emission sample equals the analytic power (or, under a
 *     projection map, the power into the cone the scene subtends);
 *   - flux into a receiver sphere: the emitted rays that hit it carry the same flux as the
 *     irradiance integrated over its surface from point samples (4πρ² · E[Li cos / pdf]) —
 *     this ties the falloff of spots, the disc of directional lights, projection maps and the
 *     area/solid-angle conversions of area, sphere and emissive lights together;
 *   - radiance: for lights with a surface, a ray along a point sample's direction hits the
 *     light at the sampled point, pm_light_le there equals the sample's radiance, and
 *     pm_light_pdf_li gives the sample's density (what MIS relies on).
 * Lights: area, sphere, point (inside the scene and outside it, with a projection map), spot
 * (the same two cases), directional, and emissive quads, meshes, spheres, disks and
 * cylinders (shapes whose material emits); and light_cases[], one row per type of the
 * registry (core/lights/lights.def), which fails for a type without a row. Lights are built
 * by parameter name through each type's table (pm_light_set); test_registry_tables checks the
 * tables against their structs (inside, no overlaps, defaults read back). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "pm_integrator.h"
#include "pm_light.h"
#include "pm_rng.h"
#include "pm_sampling.h"
#include "pm_scene.h"
#include "render_fixture.h"
#include "test_scenes.h"

#ifndef N_SAMPLES
#define N_SAMPLES 400000
#endif
enum { N = N_SAMPLES };

/* Does the ray o + t d (t > 0) hit the sphere (c, r)? */
static bool hits_sphere(float3 o, float3 d, float3 c, float r)
{
    double oc[3] = {(double)o.x - c.x, (double)o.y - c.y, (double)o.z - c.z}, dd[3] = {d.x, d.y, d.z};
    double a = dd[0] * dd[0] + dd[1] * dd[1] + dd[2] * dd[2];
    double b = oc[0] * dd[0] + oc[1] * dd[1] + oc[2] * dd[2];
    double cc = oc[0] * oc[0] + oc[1] * oc[1] + oc[2] * oc[2] - (double)r * r;
    double disc = b * b - a * cc;
    if (disc <= 0.0) return false;
    double t1 = (-b + sqrt(disc)) / a;
    return t1 > 0.0 && cc > 0.0 ? (-b - sqrt(disc)) / a > 0.0 : t1 > 0.0;
}

static void expect_close(const char *what, rgb got, rgb want, double rel)
{
    double g = f3_avg(got), w = f3_avg(want);
    if (!(fabs(g - w) <= rel * fabs(w)))
        fail_msg("%s: got %.6g, expected %.6g (relative error %.4f > %.4f)", what, g, w, fabs(g - w) / fabs(w), rel);
}

static void acc3(double a[3], rgb v, double w)
{
    a[0] += w * v.x;
    a[1] += w * v.y;
    a[2] += w * v.z;
}

/* Mean emitted flux per sample and the flux into the receiver sphere (c, rho) both ways. The
 * two flux estimates must agree within 4 standard errors (estimated from the samples) plus
 * 0.5%, and each standard error must be below 2.5% so the comparison means something. */
static void check_light(const pm_scene *s, int li, float3 c, float rho, rgb power)
{
    const pm_light *l = pm_scene_light(s, li);
    double sum_w[3] = {0, 0, 0}; /* float sums would round */
    double le1 = 0, le2 = 0, li1 = 0, li2 = 0;
    double area = 4.0 * M_PI * (double)rho * rho;
    for (uint32_t i = 0; i < N; i++) {
        pm_sampler sm = pm_sampler_make(7, PM_DOMAIN_TEST, 1, i);
        pm_float2 u1 = pm_next2(&sm), u2 = pm_next2(&sm);
        pm_light_le_sample le;
        if (pm_light_sample_le(l, s, u1, u2, &le)) {
            assert_true(f3_is_finite(le.weight));
            acc3(sum_w, le.weight, 1.0);
            if (hits_sphere(le.p, le.dir, c, rho)) {
                double w = f3_avg(le.weight);
                le1 += w;
                le2 += w * w;
            }
        }
        /* A uniform point on the receiver and one point sample of the light from it. */
        pm_sampler sp = pm_sampler_make(7, PM_DOMAIN_TEST, 2, i);
        float3 n = pm_sample_uniform_sphere(pm_next2(&sp));
        float3 y = f3_madd(c, n, rho);
        pm_light_li_sample ls;
        if (!pm_light_sample_li(l, y, pm_next2(&sp), &ls)) continue;
        float cosn = f3_dot(ls.wi, n);
        if (cosn <= 0.0f) continue;
        assert_true(ls.pdf > 0.0f && f3_is_finite(ls.li));
        double e = area * f3_avg(ls.li) * cosn / ls.pdf;
        li1 += e;
        li2 += e * e;
    }
    rgb mean_w = f3((float)(sum_w[0] / N), (float)(sum_w[1] / N), (float)(sum_w[2] / N));
    char what[96];
    snprintf(what, sizeof what, "light %d (type %d): mean emission weight vs power", li, (int)pm_light_get_type(l));
    expect_close(what, mean_w, power, 0.01);
    double fle = le1 / N, fli = li1 / N;
    double se_le = sqrt(fmax(0.0, le2 / N - fle * fle) / N), se_li = sqrt(fmax(0.0, li2 / N - fli * fli) / N);
    if (!(fli > 0.0) || se_le > 0.025 * fli || se_li > 0.025 * fli)
        fail_msg("light %d: receiver flux %g too noisy (standard errors %g, %g)", li, fli, se_le, se_li);
    double tol = 4.0 * sqrt(se_le * se_le + se_li * se_li) + 0.005 * fli;
    if (!(fabs(fle - fli) <= tol))
        fail_msg("light %d (type %d): receiver flux from emission %.6g, from point sampling %.6g (|diff| > %.3g)", li,
                 (int)pm_light_get_type(l), fle, fli, tol);
}

/* Lights with a surface: rays along point samples hit the light where sampled, with the same
 * radiance and density. */
static void check_surface(const pm_scene *s, int li, float3 x)
{
    const pm_light *l = pm_scene_light(s, li);
    int checked = 0;
    for (uint32_t i = 0; i < 2000; i++) {
        pm_sampler sm = pm_sampler_make(9, PM_DOMAIN_TEST, 3, i);
        pm_light_li_sample ls;
        if (!pm_light_sample_li(l, x, pm_next2(&sm), &ls)) continue;
        assert_false(ls.delta);
        pm_hit hit;
        if (!pm_scene_intersect(s, x, ls.wi, INFINITY, &hit)) fail_msg("light %d: the sampled direction misses", li);
        /* Something in front (another shape, or another face of the same mesh): not this test. */
        if (hit.light != li || hit.t < ls.dist * (1.0f - 1e-3f)) continue;
        float d = f3_len(f3_sub(hit.p, ls.p));
        if (d > 1e-3f * (1.0f + ls.dist)) fail_msg("light %d: hit %g away from the sampled point", li, d);
        if (-f3_dot(ls.wi, hit.ng) < 0.05f) continue; /* grazing: the density is ill-conditioned */
        rgb le = pm_light_le(l, hit.p, hit.ng, f3_neg(ls.wi));
        if (f3_is_zero(le))
            fail_msg("light %d: no radiance at the hit (shape %d prim %d, t %g vs %g, ng·wi %g)", li, hit.shape, hit.prim,
                     hit.t, ls.dist, f3_dot(hit.ng, ls.wi));
        expect_close("radiance at the hit vs sampled radiance", le, ls.li, 1e-5);
        float pdf = pm_light_pdf_li(l, x, ls.wi, hit.p, hit.ng);
        if (!(fabsf(pdf - ls.pdf) <= 2e-3f * ls.pdf)) fail_msg("light %d: pdf_li %g, sample pdf %g", li, pdf, ls.pdf);
        /* What the integrators see (counted once, not twice, for emissive shapes). */
        rgb he = pm_hit_emission(s, &hit, ls.wi);
        expect_close("pm_hit_emission vs sampled radiance", he, ls.li, 1e-5);
        checked++;
    }
    if (checked < 400) fail_msg("light %d: only %d of 2000 samples checked", li, checked);
}

static void test_area_and_sphere(void **state)
{
    pm_scene_desc d;
    memset(&d, 0, sizeof d);
    ts_add_area_light(&d, f3(-0.5f, 1.0f, -0.25f), f3(1.0f, 0, 0), f3(0, 0, 0.5f), f3(2.0f, 3.0f, 4.0f)); /* faces -y */
    pm_light_desc *sl = ts_add_light(&d, "sphere");
    pm_light_set3(sl, "center", f3(1.2f, 0.0f, 0.0f));
    pm_light_setf(sl, "radius", 0.3f);
    pm_light_set3(sl, "radiance", f3s(5.0f));
    pm_scene *s = rf_build(&d);
    check_light(s, 0, f3(0, -0.5f, 0), 0.4f, f3_scale(f3(2, 3, 4), 0.5f * PM_PI));
    check_light(s, 1, f3(0, -0.5f, 0), 0.4f, f3s(5.0f * 4.0f * PM_PI * 0.09f * PM_PI));
    check_surface(s, 0, f3(0.1f, -0.5f, 0.2f));
    check_surface(s, 1, f3(0.1f, -0.5f, 0.2f));
    pm_scene_free(s);
}

/* Point and spot lights inside the scene's bounding sphere (no projection) and a directional
 * light: a large sphere only sets the bounds. */
static void test_delta_lights(void **state)
{
    pm_scene_desc d;
    memset(&d, 0, sizeof d);
    int m = ts_add_lambert(&d, "white", 0.5f, 0.5f, 0.5f);
    ts_add_sphere(&d, f3(0, 0, 0), 6.0f, m);
    ts_add_point_light(&d, f3(0.3f, 2.0f, 0.1f), f3(1.0f, 2.0f, 3.0f));
    pm_light_desc *sp = ts_add_light(&d, "spot");
    pm_light_set3(sp, "position", f3(0.2f, 2.0f, -0.1f));
    pm_light_set3(sp, "direction", f3(0.1f, -1.0f, 0.05f)); /* stored normalised */
    pm_light_set3(sp, "intensity", f3s(4.0f));
    pm_light_setf(sp, "inner_deg", 8.0f);
    pm_light_setf(sp, "outer_deg", 20.0f);
    pm_light_desc *dl = ts_add_light(&d, "directional");
    pm_light_set3(dl, "direction", f3(0.3f, -1.0f, 0.2f));
    pm_light_set3(dl, "irradiance", f3s(1.5f));
    pm_scene *s = rf_build(&d);
    for (int i = 0; i < 3; i++) {
        assert_true(pm_light_is_delta(pm_scene_light(s, i)));
        assert_false(pm_light_projection(pm_scene_light(s, i), NULL));
    }
    check_light(s, 0, f3(0, 0, 0), 0.5f, f3_scale(f3(1, 2, 3), 4.0f * PM_PI));
    /* Spot power: 2π[(1 - cos inner) + (cos inner - cos outer)/2]. */
    double ci = cos(8.0 * M_PI / 180), co = cos(20.0 * M_PI / 180);
    check_light(s, 1, f3(0, 0, 0), 0.5f, f3s((float)(4.0 * 2.0 * M_PI * ((1 - ci) + 0.5 * (ci - co)))));
    /* The receiver is inside the disc (bounding sphere radius √3·6). */
    float R = pm_scene_radius(s);
    check_light(s, 2, f3(1, 0, 0), 0.8f, f3s(1.5f * PM_PI * R * R));
    /* A spot that misses the receiver delivers nothing either way. */
    pm_light_li_sample ls;
    assert_false(pm_light_sample_li(pm_scene_light(s, 1), f3(3, 0, 0), (pm_float2){0.5f, 0.5f}, &ls));
    /* Directional shadow rays reach past the scene. */
    assert_true(pm_light_sample_li(pm_scene_light(s, 2), f3(1, 0, 0), (pm_float2){0.5f, 0.5f}, &ls));
    assert_true(f3_len(f3_sub(ls.p, pm_scene_center(s))) > 2.0f * R);
    pm_scene_free(s);
}

/* Lights outside the scene's bounding sphere: photons only go into the cone the scene
 * subtends and carry I times its solid angle; the receiver is the whole scene. */
static void test_projection_maps(void **state)
{
    pm_scene_desc d;
    memset(&d, 0, sizeof d);
    int m = ts_add_lambert(&d, "white", 0.5f, 0.5f, 0.5f);
    float rho = 0.5f;
    ts_add_sphere(&d, f3(0, 0, 0), rho, m);
    float3 pos = f3(0.4f, 3.0f, 0.2f);
    ts_add_point_light(&d, pos, f3s(2.0f));
    pm_light_desc *sp = ts_add_light(&d, "spot");
    pm_light_set3(sp, "position", pos);
    pm_light_set3(sp, "direction", f3(0, -1, 0));
    pm_light_set3(sp, "intensity", f3s(3.0f));
    pm_light_setf(sp, "inner_deg", 10.0f);
    pm_light_setf(sp, "outer_deg", 45.0f);
    pm_scene *s = rf_build(&d);
    float R = sqrtf(3.0f) * rho, dist = f3_len(pos); /* the bounding sphere of the sphere's box */
    double sin2 = (double)R * R / ((double)dist * dist), omc = sin2 / (1.0 + sqrt(1.0 - sin2));
    float frac;
    assert_true(pm_light_projection(pm_scene_light(s, 0), &frac));
    assert_true(fabs(frac - omc / 2.0) < 1e-4);
    check_light(s, 0, f3(0, 0, 0), rho, f3s((float)(2.0 * 2.0 * M_PI * omc)));
    assert_true(pm_light_projection(pm_scene_light(s, 1), &frac));
    assert_true(frac < 1.0f);
    /* The spot's mean weight is the falloff-weighted cone: check it by quadrature. */
    const pm_light *l = pm_scene_light(s, 1);
    double acc = 0.0;
    enum { Q = 4000 };
    pm_frame f = pm_frame_from_normal(f3_norm(f3_neg(pos)));
    for (int i = 0; i < Q; i++)
        for (int j = 0; j < 64; j++) {
            double omc_t = (i + 0.5) / Q * omc, phi = 2 * M_PI * (j + 0.5) / 64;
            double st = sqrt(omc_t * (2 - omc_t));
            float3 w = pm_frame_to_world(&f, f3((float)(st * cos(phi)), (float)(st * sin(phi)), (float)(1 - omc_t)));
            double c = -w.y, ci = cos(10 * M_PI / 180), co = cos(45 * M_PI / 180);
            double t = c >= ci ? 1 : c <= co ? 0 : (c - co) / (ci - co);
            acc += t * t * (3 - 2 * t);
        }
    double spot_cone = 3.0 * 2.0 * M_PI * omc * acc / (Q * 64.0);
    (void)l;
    check_light(s, 1, f3(0, 0, 0), rho, f3s((float)spot_cone));
    pm_scene_free(s);
}

/* Shapes whose material emits become lights of type PM_LIGHT_EMISSIVE and keep reflecting. */
static void test_emissive_shapes(void **state)
{
    pm_scene_desc d;
    memset(&d, 0, sizeof d);
    int m = ts_add_lambert(&d, "glow", 0.5f, 0.5f, 0.5f);
    rgb em = f3(1.0f, 2.0f, 0.5f);
    d.materials[m].emission = em;
    int plain = ts_add_lambert(&d, "plain", 0.5f, 0.5f, 0.5f);
    ts_add_quad(&d, f3(-0.5f, 1.0f, -0.5f), f3(1.0f, 0, 0), f3(0, 0, 1.0f), m); /* faces -y */
    /* A tetrahedron mesh with outward winding, away from the receiver. */
    pm_mesh *mesh = calloc(1, sizeof *mesh);
    mesh->nverts = 4;
    mesh->ntris = 4;
    mesh->p = malloc(4 * sizeof(float3));
    mesh->idx = malloc(12 * sizeof(uint32_t));
    float3 v[4] = {f3(2, -1, 0), f3(3, -1, 0), f3(2.3f, -1, 1), f3(2.4f, 0, 0.3f)};
    uint32_t ix[12] = {0, 1, 2, 0, 3, 1, 1, 3, 2, 2, 3, 0}; /* outward */
    memcpy(mesh->p, v, sizeof v);
    memcpy(mesh->idx, ix, sizeof ix);
    ts_add_mesh(&d, mesh, m);
    ts_add_sphere(&d, f3(-2.0f, 0.0f, 0.0f), 0.3f, m);
    ts_add_disk(&d, f3(0, -1.5f, 0), f3(0, 1, 0), 0.4f, m);
    ts_add_cylinder(&d, f3(0, 0.2f, 2.0f), f3(0, 0.8f, 2.2f), 0.2f, 1, m);
    ts_add_sphere(&d, f3(0, 0, -3.0f), 0.3f, plain); /* does not emit: not a light */
    pm_scene *s = rf_build(&d);
    assert_int_equal(pm_scene_nlights(s), 5);
    float3 c = f3(0, -0.3f, 0.3f);
    float rho = 0.35f;
    /* Tetrahedron faces are checked against its area; the others have known areas. */
    float areas[5] = {1.0f, 0.0f, 4 * PM_PI * 0.09f, PM_PI * 0.16f, 0.0f};
    for (int i = 0; i < 5; i++) {
        const pm_light *l = pm_scene_light(s, i);
        assert_int_equal(pm_light_get_type(l), PM_LIGHT_EMISSIVE);
        float area = areas[i];
        if (i == 1) {
            for (int t = 0; t < 4; t++)
                area += 0.5f * f3_len(f3_cross(f3_sub(v[ix[3 * t + 1]], v[ix[3 * t]]), f3_sub(v[ix[3 * t + 2]], v[ix[3 * t]])));
        }
        if (i == 4) area = 2 * PM_PI * 0.2f * f3_len(f3(0, 0.6f, 0.2f)) + 2 * PM_PI * 0.04f;
        rgb power = f3_scale(em, PM_PI * area);
        expect_close("emissive light power", pm_light_power(l), power, 1e-4);
        check_light(s, i, c, rho, power);
        check_surface(s, i, c);
    }
    /* The emitting shape still reflects with its own material. */
    pm_hit hit;
    assert_true(pm_scene_intersect(s, f3(0, 0, 0), f3(0, 1, 0), INFINITY, &hit));
    assert_non_null(hit.mat);
    assert_int_equal(hit.light, 0);
    pm_scene_free(s);
}

/* ---- the registry's table: one row per described light type (docs/EXTENDING.md) ----
 * Each row builds its light through the type's own parameter table (by JSON name), inside an
 * optional enclosing sphere of radius 6 (so point-like lights are inside the bounds: no
 * projection map), and checks emission against point sampling on a receiver sphere and the
 * mean emission weight against the analytic power (a number, or a function for the lights
 * whose power is not one line). A described type without a row fails. */
typedef struct {
    const char *type;
    struct { const char *name; int n; float v[3]; } p[5];
    bool enclosure;
    float3 c;
    float rho;
    double power;          /* analytic power (mean over channels), or 0 and power_fn */
    double (*power_fn)(void);
} light_case;

/* The spot row: I · 2π[(1 - cos inner) + (cos inner - cos outer)/2] (the smoothstep averages 1/2). */
static double spot_power(void)
{
    double ci = cos(8.0 * M_PI / 180), co = cos(20.0 * M_PI / 180);
    return 4.0 * 2.0 * M_PI * ((1 - ci) + 0.5 * (ci - co));
}

#define SQ(x) ((x) * (x))
static const light_case light_cases[] = {
    {"area", {{"shape.origin", 3, {-0.5f, 1.0f, -0.25f}}, {"shape.edge1", 3, {1, 0, 0}}, {"shape.edge2", 3, {0, 0, 0.5f}},
              {"radiance", 3, {2, 3, 4}}}, false, {0, -0.5f, 0}, 0.4f, 3.0 * 0.5 * M_PI, NULL},
    {"sphere", {{"center", 3, {1.2f, 0, 0}}, {"radius", 1, {0.3f}}, {"radiance", 3, {5, 5, 5}}}, false, {0, -0.5f, 0},
     0.4f, 5.0 * 4.0 * M_PI * 0.09 * M_PI, NULL},
    {"point", {{"position", 3, {0.3f, 2.0f, 0.1f}}, {"intensity", 3, {1, 2, 3}}}, true, {0, 0, 0}, 0.5f, 2.0 * 4.0 * M_PI, NULL},
    {"spot", {{"position", 3, {0.2f, 2.0f, -0.1f}}, {"direction", 3, {0, -1, 0}}, {"intensity", 3, {4, 4, 4}},
              {"inner_deg", 1, {8}}, {"outer_deg", 1, {20}}}, true, {0, 0, 0}, 0.5f, 0, spot_power},
    {"directional", {{"direction", 3, {0, -1, 0}}, {"irradiance", 3, {1.5f, 1.5f, 1.5f}}}, true, {1, 0, 0}, 0.8f,
     1.5 * M_PI * 3.0 * SQ(6.0) /* E π R², R = √3·6 (the enclosure's box) */, NULL},
    /* no geometry: the environment's disc has radius 1 at the origin; power π R² · 4π L */
    {"environment", {{"radiance", 3, {0.7f, 0.7f, 0.7f}}}, false, {0, 0, 0}, 0.5f, M_PI * 4.0 * M_PI * 0.7, NULL},
};
#undef SQ

static size_t stored_size(pm_param_kind k)
{
    switch (k) {
    case PM_P_FLOAT: return sizeof(float);
    case PM_P_INT:
    case PM_P_BOOL:
    case PM_P_ENUM: return sizeof(int);
    case PM_P_U64: return sizeof(uint64_t);
    case PM_P_RGB:
    case PM_P_VEC3:
    case PM_P_DIR3: return 3 * sizeof(float);
    case PM_P_STRING: return 1; /* at least its terminator; the next field bounds the rest */
    case PM_P_RGB_TEX: return sizeof(pm_rgb_tex);
    }
    return 0;
}

/* A selector ("shape.type") is read by the parser, not stored. */
static bool is_selector(const pm_param *p)
{
    size_t n = strlen(p->name);
    return p->kind == PM_P_STRING && (!strcmp(p->name, "type") || (n > 5 && !strcmp(p->name + n - 5, ".type")));
}

/* Every described type's table lies inside its own struct, which fits the fixed block, and its
 * fields do not overlap (a mistyped offset in a light file is caught here, not by a render). */
static void test_registry_tables(void **state)
{
    for (const pm_light_kind *k = pm_light_kinds(); k->name; k++) {
        if (!(k->params_size > 0 && k->params_size <= PM_LIGHT_PARAM_BYTES))
            fail_msg("light \"%s\": parameter struct of %zu bytes (block %d)", k->name, k->params_size, PM_LIGHT_PARAM_BYTES);
        int images = 0;
        for (const pm_param *p = k->params; p->name; p++) {
            if (is_selector(p)) continue;
            size_t n = stored_size(p->kind);
            if (p->offset + n > k->params_size)
                fail_msg("light \"%s\": parameter %s at %zu (+%zu) past its struct (%zu)", k->name, p->name, p->offset, n,
                         k->params_size);
            for (const pm_param *q = k->params; q < p; q++) {
                if (is_selector(q)) continue;
                size_t m = stored_size(q->kind);
                if (p->offset < q->offset + m && q->offset < p->offset + n)
                    fail_msg("light \"%s\": parameters %s and %s overlap", k->name, q->name, p->name);
            }
            images += (p->flags & PM_PF_IMAGE) != 0;
            if ((p->flags & PM_PF_IMAGE) && p->kind != PM_P_STRING) fail_msg("light \"%s\": %s: an image is a file name", k->name, p->name);
        }
        if (images > 1) fail_msg("light \"%s\": %d image parameters (at most one)", k->name, images);
        /* check hooks learn which parameters were given as the bits of a uint64_t */
        size_t count = 0;
        while (k->params[count].name) count++;
        if (count > 64) fail_msg("light \"%s\": %zu parameters (check's given mask holds 64)", k->name, count);

        /* Defaults land in the block and read back through the table. */
        pm_light_desc l;
        assert_true(pm_light_desc_init(&l, k->name));
        assert_int_equal(l.type, k->type);
        assert_int_equal(l.shape, -1);
        for (const pm_param *p = k->params; p->name; p++) {
            float v[3];
            if (p->kind == PM_P_FLOAT) {
                assert_int_equal(pm_light_get(&l, p->name, v, 1), 0);
                assert_true(v[0] == (float)p->def[0]);
            } else if (p->kind == PM_P_RGB || p->kind == PM_P_VEC3 || p->kind == PM_P_DIR3) {
                assert_int_equal(pm_light_get(&l, p->name, v, 3), 0);
                for (int i = 0; i < 3; i++) assert_true(v[i] == (float)p->def[i]);
                assert_int_equal(pm_light_get(&l, p->name, v, 1), -1); /* wrong arity */
            }
        }
        assert_int_equal(pm_light_set(&l, "no-such-parameter", (float[3]){0, 0, 0}, 3), -1);
    }
    assert_false(pm_light_desc_init(&(pm_light_desc){0}, "no-such-light"));
    /* DIR3 parameters are stored normalised, as parsing does. */
    pm_light_desc l;
    assert_true(pm_light_desc_init(&l, "directional"));
    assert_int_equal(pm_light_set3(&l, "direction", f3(0, -3, 4)), 0);
    float v[3];
    assert_int_equal(pm_light_get(&l, "direction", v, 3), 0);
    assert_true(fabsf(v[0]) < 1e-7f && fabsf(v[1] + 0.6f) < 1e-6f && fabsf(v[2] - 0.8f) < 1e-6f);
    assert_int_equal(pm_light_set3(&l, "direction", f3s(0.0f)), -1); /* no direction */
}

static void test_registry_cases(void **state)
{
    for (const pm_light_kind *k = pm_light_kinds(); k->name; k++) {
        bool found = false;
        for (size_t i = 0; i < sizeof light_cases / sizeof *light_cases; i++) found |= !strcmp(light_cases[i].type, k->name);
        if (!found) fail_msg("light type \"%s\" has no row in light_cases[]", k->name);
    }
    for (size_t i = 0; i < sizeof light_cases / sizeof *light_cases; i++) {
        const light_case *c = &light_cases[i];
        if (!pm_light_kind_find(c->type)) fail_msg("light_cases[%zu]: no light type \"%s\"", i, c->type);
        pm_scene_desc d;
        memset(&d, 0, sizeof d);
        ts_set_camera(&d, f3(0, 0, 0), f3(0, 0, 1), f3(0, 1, 0), 40.0f, 8, 8);
        if (c->enclosure) ts_add_sphere(&d, f3(0, 0, 0), 6.0f, ts_add_lambert(&d, "white", 0.5f, 0.5f, 0.5f));
        pm_light_desc *l = ts_add_light(&d, c->type);
        for (int j = 0; j < 5 && c->p[j].name; j++)
            if (pm_light_set(l, c->p[j].name, c->p[j].v, c->p[j].n) != 0)
                fail_msg("light_cases[%zu] (%s): no parameter \"%s\" of %d values", i, c->type, c->p[j].name, c->p[j].n);
        pm_scene *s = rf_build(&d);
        double power = c->power_fn ? c->power_fn() : c->power;
        int li = pm_scene_nlights(s) - 1;
        check_light(s, li, c->c, c->rho, f3s((float)power));
        pm_scene_free(s);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_area_and_sphere),
        cmocka_unit_test(test_delta_lights),
        cmocka_unit_test(test_projection_maps),
        cmocka_unit_test(test_emissive_shapes),
        cmocka_unit_test(test_registry_tables),
        cmocka_unit_test(test_registry_cases),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
