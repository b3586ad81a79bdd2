/* test_light_emit_pdf.c — every light type's emission density (pm_light_pdf_le, the light op
 * core/photon/photon_aim.c builds its aimed and mixed emission on) against the distribution
 * of the light's own emission samples (pm_light_sample_le), one table row per case and at least
 * one row per type of core/lights/lights.def (a type without a row, or without the op, fails):
 *   - chi-square: a histogram of the sampled directions (DIRECTION and NONE lights: 1 - cos θ
 *     and φ about the sample's normal for shape lights, else about the mean direction) or of
 *     the sampled origins on the emission plane (POSITION lights: ρ²/ρmax² and φ) against the
 *     op's density integrated over each cell; the expected counts must also add up to the
 *     samples (the density integrates to 1 where the samples fall), no sample may have
 *     density 0, and the same statistic must reject a perturbed density (the test can fail);
 *   - consistency: for lights that aim, every sample's weight equals
 *     pm_light_le_toward(pm_light_le_origin(), its direction or origin) · k / its density,
 *     what the aimed emission relies on to stay unbiased (pm_light.h). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "pm_light.h"
#include "pm_rng.h"
#include "pm_sampling.h"
#include "pm_scene.h"
#include "test_scenes.h"

enum { NS = 100000, NX = 16, NPHI = 16 };

/* ---- the table: a scene holding the light (the first light of the row's type is tested) ---- */
typedef struct {
    const char *what;
    pm_light_type type;
    void (*make)(pm_scene_desc *d);
} emit_case;

static int white(pm_scene_desc *d) { return ts_add_lambert(d, "white", 0.5f, 0.5f, 0.5f); }

static void mk_area(pm_scene_desc *d) { ts_add_area_light(d, f3(-0.5f, 1, -0.25f), f3(1, 0, 0), f3(0, 0, 0.5f), f3(2, 3, 4)); }
static void mk_sphere(pm_scene_desc *d)
{
    pm_light_desc *l = ts_add_light(d, "sphere");
    pm_light_set3(l, "center", f3(1.2f, 0, 0));
    pm_light_setf(l, "radius", 0.3f);
    pm_light_set3(l, "radiance", f3s(5));
}
static void mk_point_inside(pm_scene_desc *d)
{
    ts_add_sphere(d, f3s(0), 6.0f, white(d));
    ts_add_point_light(d, f3(0.3f, 2, 0.1f), f3(1, 2, 3));
}
static void mk_point_outside(pm_scene_desc *d) /* a projection map: the cone the unit sphere subtends */
{
    ts_add_sphere(d, f3s(0), 1.0f, white(d));
    ts_add_point_light(d, f3(0.4f, 2.5f, -0.3f), f3(1, 2, 3));
}
static void spot(pm_scene_desc *d, float3 p, float3 dir, float inner, float outer)
{
    pm_light_desc *l = ts_add_light(d, "spot");
    pm_light_set3(l, "position", p);
    pm_light_set3(l, "direction", dir);
    pm_light_set3(l, "intensity", f3s(4));
    pm_light_setf(l, "inner_deg", inner);
    pm_light_setf(l, "outer_deg", outer);
}
static void mk_spot_inside(pm_scene_desc *d)
{
    ts_add_sphere(d, f3s(0), 6.0f, white(d));
    spot(d, f3(0.2f, 2, -0.1f), f3(0.1f, -1, 0.2f), 10, 35);
}
static void mk_spot_outside(pm_scene_desc *d) /* the projection cone is narrower than the spot's */
{
    ts_add_sphere(d, f3s(0), 1.0f, white(d));
    spot(d, f3(0, 3, 0), f3(0, -1, 0), 20, 60);
}
static void mk_directional(pm_scene_desc *d)
{
    ts_add_sphere(d, f3(0.5f, 0, 0), 1.0f, white(d));
    pm_light_desc *l = ts_add_light(d, "directional");
    pm_light_set3(l, "direction", f3(0.3f, -1, 0.2f));
    pm_light_set3(l, "irradiance", f3s(1.5f));
}
static void mk_emissive(pm_scene_desc *d) /* an emitting sphere: the normal varies over the samples */
{
    int m = ts_add_lambert(d, "glow", 0.5f, 0.5f, 0.5f);
    d->materials[m].emission = f3(1, 2, 0.5f);
    ts_add_sphere(d, f3(0, 0.5f, 0), 0.4f, m);
}
static void mk_environment(pm_scene_desc *d)
{
    ts_add_sphere(d, f3(0, 0, 2), 0.5f, white(d));
    pm_light_desc *l = ts_add_light(d, "environment");
    pm_light_set3(l, "radiance", f3s(0.7f));
}

static const emit_case cases[] = {
    {"area", PM_LIGHT_AREA, mk_area},
    {"sphere", PM_LIGHT_SPHERE, mk_sphere},
    {"point inside", PM_LIGHT_POINT, mk_point_inside},
    {"point outside (projection)", PM_LIGHT_POINT, mk_point_outside},
    {"spot inside", PM_LIGHT_SPOT, mk_spot_inside},
    {"spot outside (projection)", PM_LIGHT_SPOT, mk_spot_outside},
    {"directional", PM_LIGHT_DIRECTIONAL, mk_directional},
    {"emissive sphere", PM_LIGHT_EMISSIVE, mk_emissive},
    {"environment", PM_LIGHT_ENVIRONMENT, mk_environment},
};
enum { NCASES = sizeof cases / sizeof *cases };

/* ---- the histogram's coordinates: (x, φ) with x = 1 - cos θ about an axis (directions) or
 * x = ρ²/ρmax² on the emission plane (origins); the density in (x, φ) includes the Jacobian ---- */
typedef struct {
    const pm_light *l;
    pm_light_le_sample ref; /* the origin (and normal) the density is evaluated at */
    pm_frame f;
    bool position;
    double xmax, rho_max;
    double tilt; /* a perturbation of the density (0: the op's own) */
} hist_ctx;

static double ctx_density(double x, double phi, const void *vc)
{
    const hist_ctx *c = vc;
    pm_light_le_sample smp = c->ref;
    double p, jac;
    if (c->position) {
        double rho = c->rho_max * sqrt(x);
        smp.p = f3_add(c->ref.p, f3_add(f3_scale(c->f.s, (float)(rho * cos(phi))), f3_scale(c->f.t, (float)(rho * sin(phi)))));
        jac = 0.5 * c->rho_max * c->rho_max; /* dA = ρ dρ dφ = ρmax²/2 dx dφ */
    } else {
        double st = sqrt(fmax(0.0, x * (2.0 - x)));
        smp.dir = f3_norm(pm_frame_to_world(&c->f, f3((float)(st * cos(phi)), (float)(st * sin(phi)), (float)(1.0 - x))));
        jac = 1.0; /* dω = dx dφ */
    }
    p = pm_light_pdf_le(c->l, &smp);
    return p * jac * (1.0 + c->tilt * (x / c->xmax - 0.5));
}

/* The cell of a sample in (x, φ) coordinates. */
static int cell_of(const hist_ctx *c, const pm_light_le_sample *s)
{
    double x, phi;
    if (c->position) {
        float3 off = f3_sub(s->p, c->ref.p);
        double u = f3_dot(off, c->f.s), v = f3_dot(off, c->f.t);
        x = (u * u + v * v) / (c->rho_max * c->rho_max);
        phi = atan2(v, u);
    } else {
        pm_frame f = c->f;
        if (!f3_is_zero(s->n)) f = pm_frame_from_normal(s->n);
        x = 1.0 - f3_dot(s->dir, f.n);
        phi = atan2(f3_dot(s->dir, f.t), f3_dot(s->dir, f.s));
    }
    if (phi < 0) phi += 2.0 * M_PI;
    int ix = (int)(x / c->xmax * NX), ip = (int)(phi / (2.0 * M_PI) * NPHI);
    ix = ix < 0 ? 0 : ix >= NX ? NX - 1 : ix;
    ip = ip < 0 ? 0 : ip >= NPHI ? NPHI - 1 : ip;
    return ip * NX + ix;
}

static const pm_light *light_of(const pm_scene *s, pm_light_type t)
{
    for (int i = 0; i < pm_scene_nlights(s); i++)
        if (pm_light_get_type(pm_scene_light(s, i)) == t) return pm_scene_light(s, i);
    return NULL;
}

/* Equal up to float rounding (relative), or, where the falloff of a spot makes tiny weights
 * from differently rounded cosines, up to 1e-5 of the largest weight. */
static bool close_rel(float a, float b, float big) { return fabsf(a - b) <= 1e-3f * fmaxf(fabsf(a), fabsf(b)) + 1e-5f * big; }

static void check_case(const emit_case *ec, double alpha)
{
    pm_scene_desc d;
    memset(&d, 0, sizeof d);
    ts_set_camera(&d, f3(0, 0, 0.05f), f3(0, 0, 1), f3(0, 1, 0), 40.0f, 8, 8);
    ec->make(&d);
    pm_scene *s = NULL;
    pm_error err;
    memset(&err, 0, sizeof err);
    if (pm_scene_build(&d, &s, &err) != PM_OK) fail_msg("%s: pm_scene_build: %s (%s)", ec->what, err.message, err.field);
    pm_scene_desc_free(&d);
    const pm_light *l = light_of(s, ec->type);
    if (!l) fail_msg("%s: the scene has no light of its type", ec->what);
    pm_light_aim kind = pm_light_aim_kind(l);

    pm_light_le_sample *smp = malloc(sizeof *smp * NS);
    assert_non_null(smp);
    pm_sampler sm = pm_sampler_make(0x6c65u, PM_DOMAIN_TEST, 0x6c65u, (uint32_t)ec->type);
    int n = 0;
    float3 mean = f3s(0);
    float big = 0.0f;
    for (int i = 0; i < NS; i++) {
        pm_float2 u1 = pm_next2(&sm), u2 = pm_next2(&sm);
        if (!pm_light_sample_le(l, s, u1, u2, &smp[n])) continue;
        mean = f3_add(mean, smp[n].dir);
        big = fmaxf(big, f3_maxc(smp[n].weight));
        n++;
    }
    if (n < NS / 2) fail_msg("%s: only %d of %d emission samples", ec->what, n, NS);

    hist_ctx c = {.l = l, .ref = smp[0], .position = kind == PM_LIGHT_AIM_POSITION};
    if (c.position) {
        if (!pm_light_le_origin(l, s, (pm_float2){0.5f, 0.5f}, &c.ref)) fail_msg("%s: no emission plane", ec->what);
        c.f = pm_frame_from_normal(c.ref.dir);
    } else if (!f3_is_zero(smp[0].n)) {
        c.f = pm_frame_from_normal(smp[0].n); /* shape lights: about the normal, the same at every origin */
    } else {
        float m = f3_len(mean) / (float)n;
        c.f = pm_frame_from_normal(m > 0.2f ? f3_norm(mean) : f3(0, 0, 1));
    }
    /* The coordinates' range: as far as the samples go. */
    double xmax = 0.0, rmax = 0.0;
    int zero = 0;
    for (int i = 0; i < n; i++) {
        if (c.position) {
            float3 off = f3_sub(smp[i].p, c.ref.p);
            double u = f3_dot(off, c.f.s), v = f3_dot(off, c.f.t);
            rmax = fmax(rmax, sqrt(u * u + v * v));
        } else {
            pm_frame f = f3_is_zero(smp[i].n) ? c.f : pm_frame_from_normal(smp[i].n);
            xmax = fmax(xmax, 1.0 - f3_dot(smp[i].dir, f.n));
        }
        double p = pm_light_pdf_le(l, &smp[i]);
        if (p < 0.0) fail_msg("%s: light type %d has no pdf_le operation (core/lights/, docs/EXTENDING.md)", ec->what, ec->type);
        zero += !(p > 0.0);
        if (kind != PM_LIGHT_AIM_NONE) {
            /* The aimed emission's contract: weight = le_toward · k / pdf_le. */
            pm_light_le_sample o;
            rgb flux;
            double k;
            if (!pm_light_le_origin(l, s, (pm_float2){0.5f, 0.5f}, &o)) fail_msg("%s: le_origin failed", ec->what);
            if (kind == PM_LIGHT_AIM_DIRECTION) o = smp[i]; /* the sample's own origin (shape lights: by area) */
            bool ok = pm_light_le_toward(l, &o, kind == PM_LIGHT_AIM_POSITION ? smp[i].p : smp[i].dir, &flux, &k);
            rgb w = ok ? f3_scale(flux, (float)(k / p)) : f3s(0);
            if (!close_rel(w.x, smp[i].weight.x, big) || !close_rel(w.y, smp[i].weight.y, big) ||
                !close_rel(w.z, smp[i].weight.z, big))
                fail_msg("%s: sample %d: weight (%g %g %g) but le_toward·k/pdf_le = (%g %g %g)", ec->what, i, smp[i].weight.x,
                         smp[i].weight.y, smp[i].weight.z, w.x, w.y, w.z);
        }
    }
    if (zero) fail_msg("%s: %d of %d samples have emission density 0", ec->what, zero, n);
    c.xmax = c.position ? 1.0 : xmax;
    c.rho_max = rmax;

    static double obs[NX * NPHI], expct[NX * NPHI];
    memset(obs, 0, sizeof obs);
    for (int i = 0; i < n; i++) obs[cell_of(&c, &smp[i])] += 1.0;
    double chi2, p_own = 0.0, p_bad = 1.0;
    int dof;
    for (int pass = 0; pass < 2; pass++) {
        c.tilt = pass ? 0.3 : 0.0;
        ts_expected_grid(ctx_density, &c, 0.0, c.xmax, NX, 0.0, 2.0 * M_PI, NPHI, (double)n, expct);
        double mass = 0.0;
        for (int i = 0; i < NX * NPHI; i++) mass += expct[i];
        double p = ts_chi2_test(obs, expct, NX * NPHI, n, &chi2, &dof);
        print_message("%-28s %s density: mass %.5f chi2 %.1f dof %d p %.3g\n", ec->what, pass ? "tilted" : "its own",
                      mass / n, chi2, dof, p);
        if (!pass) {
            if (fabs(mass / n - 1.0) > 0.01)
                fail_msg("%s: the density integrates to %.4f where the samples fall (not 1)", ec->what, mass / n);
            p_own = p;
        } else {
            p_bad = p;
        }
    }
    if (p_own < alpha) fail_msg("%s: the emission density does not match sample_le (p = %.3g)", ec->what, p_own);
    if (p_bad > 1e-6) fail_msg("%s: the histogram cannot tell a perturbed density (p = %.3g)", ec->what, p_bad);
    free(smp);
    pm_scene_free(s);
}

static void test_emission_densities(void **state)
{
    for (int t = 0; t < PM_LIGHT_TYPE_COUNT; t++) {
        bool found = false;
        for (int i = 0; i < NCASES; i++) found |= cases[i].type == (pm_light_type)t;
        if (!found) fail_msg("light type %d (core/lights/lights.def) has no row in cases[]", t);
    }
    double alpha = ts_sidak(0.01, NCASES);
    for (int i = 0; i < NCASES; i++) check_case(&cases[i], alpha);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_emission_densities),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
