/* test_environment.c — the environment light (core/lights/environment.c) against mathematics:
 *   - pm_distrib2d: chi-square of its samples against its own density, on cells and within
 *     them; zero-weight cells are never chosen;
 *   - the light's direction sampling (luminance × sin θ over a lat-long image): chi-square of
 *     pm_light_sample_li against pm_light_pdf_li integrated over solid-angle bins; under a
 *     rotation, each sample's pdf and radiance equal pm_light_pdf_li and the escaped radiance
 *     along its direction; the lat-long convention (+Y up, u from -Z toward +X) and the rotation;
 *   - power accounting: the power is πR²·∫L dω (computed here from the texels), the mean
 *     photon weight matches it, emitted rays start outside the bounding sphere, the flux the
 *     emitted rays bring into a receiver sphere equals the irradiance integrated over it from
 *     point samples, and in a photon pass on a lone sphere the first-hit photons carry the
 *     analytic incident flux 4π²r²L;
 *   - furnace: a lone diffuse sphere (ρ = 0.5, 0.8) under uniform radiance 1 shows radiance ρ
 *     in direct, path, photonmap and sppm (within 0.5%), and photonmap-direct (photon density
 *     estimate; 3%);
 *   - scene analysis: an environment-lit diffuse scene skips the caustic map; a closed room
 *     switches the environment off and says so, an open one (or one with a glass window) not;
 *   - input: the photon key covers the image's bytes; a negative pixel is refused naming the
 *     field (the other bad inputs are in tests/unit/bad_scenes/env_*.json). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "pm_image_io.h"
#include "pm_integrator.h"
#include "pm_light.h"
#include "../../core/photon/pm_photon_trace.h"
#include "pm_pool.h"
#include "pm_proto.h"
#include "pm_render.h"
#include "pm_sampling.h"
#include "render_fixture.h"
#include "test_scenes.h"

#define NSAMPLES 1000000
#define NCHI2_TESTS 3
static int g_chi2_run;
static double alpha(void) { return ts_sidak(0.01, NCHI2_TESTS); }

static pm_float2 hash_u2(uint64_t seed, uint64_t i)
{
    pm_float2 u = {pm_hash_unit(seed, i, 0), pm_hash_unit(seed, i, 1)};
    return u;
}

static void expect_fit(const char *what, const double *obs, const double *expct, int ncells, double n)
{
    double chi2;
    int dof;
    double p = ts_chi2_test(obs, expct, ncells, n, &chi2, &dof);
    g_chi2_run++;
    printf("  %-34s chi2 = %9.2f  dof = %4d  p = %.4f\n", what, chi2, dof, p);
    if (!(p >= alpha())) fail_msg("%s: chi-square rejects (chi2 %.2f, dof %d, p %.3g < %.3g)", what, chi2, dof, p, alpha());
}

/* ---- environments built in C ---- */

static pm_light_desc *add_env(pm_scene_desc *d)
{
    return ts_add_light(d, "environment");
}
static void add_env_uniform(pm_scene_desc *d, float L) { pm_light_set3(add_env(d), "radiance", f3s(L)); }

typedef rgb (*texel_fn)(int x, int y, int w, int h);

/* An image environment: texel (x, y) = fn(x, y), row 0 at the top. */
static pm_light_desc *add_env_image(pm_scene_desc *d, int w, int h, texel_fn fn, float3 rot)
{
    pm_texture t;
    memset(&t, 0, sizeof t);
    t.kind = PM_TEX_IMAGE;
    snprintf(t.file, sizeof t.file, "test-sky");
    t.width = w;
    t.height = h;
    t.px = malloc(sizeof(float) * 3 * (size_t)w * (size_t)h);
    assert_non_null(t.px);
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            rgb c = fn(x, y, w, h);
            float *p = t.px + 3 * ((size_t)y * w + x);
            p[0] = c.x;
            p[1] = c.y;
            p[2] = c.z;
        }
    int idx = pm_texture_table_add(&d->textures, &t);
    assert_true(idx >= 0);
    pm_light_desc *l = add_env(d);
    l->image = idx + 1; /* what parsing its "file" does */
    pm_light_set3(l, "transform.rotate_deg", rot);
    return l;
}

/* A sky: brighter toward the zenith, a dim ground, a small bright "sun" and a black texel. */
static rgb sky_texel(int x, int y, int w, int h)
{
    if (x == w * 3 / 10 && y == h * 3 / 10) return f3(60.0f, 50.0f, 40.0f);
    if (x == w / 2 && y == h / 4) return f3s(0.0f);
    if (y >= h / 2) return f3(0.08f, 0.06f, 0.05f);
    float v = (y + 0.5f) / h;
    return f3(0.3f + 0.4f * (0.5f - v), 0.4f + 0.5f * (0.5f - v), 0.8f + 0.4f * (float)x / w);
}

/* Light-space direction of lat-long coordinates (the documented convention). */
static float3 latlong_dir(double u, double v)
{
    double th = M_PI * v, ph = 2.0 * M_PI * u;
    return f3((float)(sin(th) * sin(ph)), (float)cos(th), (float)(-sin(th) * cos(ph)));
}

/* ∫ L dω of an image, in double, from the texels' solid angles. */
static rgb image_integral(int w, int h, texel_fn fn)
{
    double a[3] = {0, 0, 0};
    for (int y = 0; y < h; y++) {
        double dom = 2.0 * M_PI / w * (cos(M_PI * y / h) - cos(M_PI * (y + 1) / h));
        for (int x = 0; x < w; x++) {
            rgb c = fn(x, y, w, h);
            a[0] += c.x * dom;
            a[1] += c.y * dom;
            a[2] += c.z * dom;
        }
    }
    return f3((float)a[0], (float)a[1], (float)a[2]);
}

/* ---- pm_distrib2d ---- */

static void test_distrib2d_chi2(void **state)
{
    enum { NU = 7, NV = 5, SUB = 2 };
    float w[NU * NV];
    for (int i = 0; i < NU * NV; i++) w[i] = 0.1f + pm_hash_unit(3, (uint64_t)i, 0) * 4.0f;
    for (int i = 0; i < NU; i++) w[2 * NU + i] = 0.0f; /* a whole row of zeros */
    w[4] = 0.0f;                                          /* and a lone zero cell */
    pm_distrib2d d;
    assert_int_equal(pm_distrib2d_init(&d, w, NU, NV), 0);
    double total = 0.0;
    for (int i = 0; i < NU * NV; i++) total += w[i];
    /* Bins: each cell split SUB × SUB, so uniformity within cells is tested too. */
    int nb = NU * SUB * NV * SUB;
    double *obs = calloc((size_t)nb, sizeof(double)), *ex = calloc((size_t)nb, sizeof(double));
    for (int i = 0; i < NSAMPLES; i++) {
        float pdf;
        pm_float2 p = pm_distrib2d_sample(&d, hash_u2(11, (uint64_t)i), &pdf);
        assert_true(p.u >= 0.0f && p.u < 1.0f && p.v >= 0.0f && p.v < 1.0f);
        int cu = (int)(p.u * NU), cv = (int)(p.v * NV);
        assert_true(w[cv * NU + cu] > 0.0f);
        /* The density reported is the cell's weight over the mean weight, and pdf() agrees. */
        double want = w[cv * NU + cu] / total * NU * NV;
        if (!(fabs(pdf - want) <= 1e-4 * want)) fail_msg("sample pdf %g, expected %g", pdf, want);
        assert_true(fabsf(pm_distrib2d_pdf(&d, p) - pdf) <= 1e-6f * pdf);
        int bu = (int)(p.u * NU * SUB), bv = (int)(p.v * NV * SUB);
        obs[bv * NU * SUB + bu] += 1.0;
    }
    for (int bv = 0; bv < NV * SUB; bv++)
        for (int bu = 0; bu < NU * SUB; bu++) {
            pm_float2 c = {(bu + 0.5f) / (NU * SUB), (bv + 0.5f) / (NV * SUB)};
            ex[bv * NU * SUB + bu] = NSAMPLES * pm_distrib2d_pdf(&d, c) / nb;
        }
    expect_fit("distrib2d 7x5 (2x2 bins per cell)", obs, ex, nb, NSAMPLES);
    free(obs);
    free(ex);
    pm_distrib2d_free(&d);
    /* All zero: refused. */
    float z[4] = {0, 0, 0, 0};
    assert_int_equal(pm_distrib2d_init(&d, z, 2, 2), -1);
}

/* ---- direction sampling ---- */

typedef struct {
    const pm_light *l;
} pdf_ctx;

/* pm_light_pdf_li · sin θ in (φ, θ) of the light space (no rotation): solid-angle density. */
static double env_density(double phi, double theta, const void *c)
{
    const pdf_ctx *p = c;
    float3 w = latlong_dir(phi / (2.0 * M_PI), theta / M_PI);
    return pm_light_pdf_li(p->l, f3s(0.0f), w, f3s(0.0f), f3s(0.0f)) * sin(theta);
}

static void test_env_sampling_chi2(void **state)
{
    enum { W = 32, H = 16, BX = 64, BY = 32 };
    pm_scene_desc d;
    memset(&d, 0, sizeof d);
    add_env_image(&d, W, H, sky_texel, f3s(0.0f));
    pm_scene *s = rf_build(&d);
    const pm_light *l = pm_scene_light(s, 0);
    assert_int_equal(pm_light_get_type(l), PM_LIGHT_ENVIRONMENT);
    assert_false(pm_light_is_delta(l));
    double *obs = calloc(BX * BY, sizeof(double)), *ex = calloc(BX * BY, sizeof(double));
    int black = 0;
    for (int i = 0; i < NSAMPLES; i++) {
        pm_light_li_sample ls;
        if (!pm_light_sample_li(l, f3(0.3f, -0.2f, 0.1f), hash_u2(21, (uint64_t)i), &ls)) continue;
        assert_true(isinf(ls.dist) && ls.pdf > 0.0f && !ls.delta);
        float3 w = ls.wi;
        double th = acos(fmax(-1.0, fmin(1.0, w.y))), ph = atan2(w.x, -w.z);
        if (ph < 0) ph += 2.0 * M_PI;
        int bx = (int)(ph / (2.0 * M_PI) * BX), by = (int)(th / M_PI * BY);
        bx = bx >= BX ? BX - 1 : bx;
        by = by >= BY ? BY - 1 : by;
        if (bx / 2 == W / 2 && by / 2 == H / 4) black++;
        obs[by * BX + bx] += 1.0;
    }
    assert_int_equal(black, 0); /* the black texel is never sampled */
    pdf_ctx c = {l};
    /* Midpoint rule on a 4x4 grid per bin: the bins are aligned with the texels, where the
     * density jumps, and no node comes near an edge (float directions there may round into the
     * neighbouring texel). */
    for (int by = 0; by < BY; by++)
        for (int bx = 0; bx < BX; bx++) {
            double acc = 0.0, dx = 2.0 * M_PI / BX, dy = M_PI / BY;
            for (int j = 0; j < 4; j++)
                for (int i = 0; i < 4; i++) acc += env_density(dx * (bx + (i + 0.5) / 4), dy * (by + (j + 0.5) / 4), &c);
            ex[by * BX + bx] = NSAMPLES * acc / 16.0 * dx * dy;
        }
    double sum = 0.0;
    for (int i = 0; i < BX * BY; i++) sum += ex[i];
    /* The density integrates to 1 over the sphere. */
    if (!(fabs(sum / NSAMPLES - 1.0) < 1e-3)) fail_msg("pdf_li integrates to %g over the sphere", sum / NSAMPLES);
    expect_fit("environment 32x16, 2x2 bins per texel", obs, ex, BX * BY, NSAMPLES);
    /* Negative control: a sampler that forgot the sin θ Jacobian (its p(u,v) taken as a density
     * per solid angle: counts ∝ p(u,v) · ΔΩ, renormalised) must be rejected by the same counts. */
    double norm = 0.0;
    for (int by = 0; by < BY; by++)
        for (int bx = 0; bx < BX; bx++) {
            double e = ex[by * BX + bx] * sin(M_PI * (by + 0.5) / BY);
            ex[by * BX + bx] = e;
            norm += e;
        }
    for (int i = 0; i < BX * BY; i++) ex[i] *= NSAMPLES / norm;
    double chi2c;
    int dofc;
    double pc = ts_chi2_test(obs, ex, BX * BY, NSAMPLES, &chi2c, &dofc);
    printf("  %-34s chi2 = %9.2f  dof = %4d  p = %.3g (control: must reject)\n", "environment without sin θ", chi2c, dofc, pc);
    assert_true(pc < 1e-6);
    free(obs);
    free(ex);
    pm_scene_free(s);

    /* Uniform: uniform over the sphere (bins of equal solid angle in cos θ × φ). */
    memset(&d, 0, sizeof d);
    add_env_uniform(&d, 2.0f);
    s = rf_build(&d);
    l = pm_scene_light(s, 0);
    enum { UZ = 20, UP = 40 };
    double uo[UZ * UP] = {0}, ue[UZ * UP];
    for (int i = 0; i < NSAMPLES; i++) {
        pm_light_li_sample ls;
        assert_true(pm_light_sample_li(l, f3s(0.0f), hash_u2(22, (uint64_t)i), &ls));
        assert_true(fabsf(ls.pdf - 1.0f / (4.0f * PM_PI)) < 1e-6f && fabsf(ls.li.x - 2.0f) < 1e-6f);
        double ph = atan2(ls.wi.y, ls.wi.x); /* any frame will do for a uniform density */
        if (ph < 0) ph += 2.0 * M_PI;
        int bz = (int)((ls.wi.z + 1.0) * 0.5 * UZ), bp = (int)(ph / (2.0 * M_PI) * UP);
        bz = bz >= UZ ? UZ - 1 : bz;
        bp = bp >= UP ? UP - 1 : bp;
        uo[bz * UP + bp] += 1.0;
    }
    for (int i = 0; i < UZ * UP; i++) ue[i] = (double)NSAMPLES / (UZ * UP);
    expect_fit("environment uniform", uo, ue, UZ * UP, NSAMPLES);
    pm_scene_free(s);
}

/* Under a rotation, a sample's density and radiance are what pdf_li and the escaped radiance
 * give for its direction (up to texel-edge rounding on a few samples). */
static void test_env_rotation_consistent(void **state)
{
    pm_scene_desc d;
    memset(&d, 0, sizeof d);
    add_env_image(&d, 32, 16, sky_texel, f3(30.0f, 60.0f, -15.0f));
    pm_scene *s = rf_build(&d);
    const pm_light *l = pm_scene_light(s, 0);
    int n = 100000, bad = 0;
    for (int i = 0; i < n; i++) {
        pm_light_li_sample ls;
        if (!pm_light_sample_li(l, f3s(0.0f), hash_u2(31, (uint64_t)i), &ls)) continue;
        float pdf = pm_light_pdf_li(l, f3s(0.0f), ls.wi, f3s(0.0f), f3s(0.0f));
        rgb le = pm_escaped_radiance(s, ls.wi);
        if (fabsf(pdf - ls.pdf) > 1e-3f * ls.pdf || fabsf(le.x - ls.li.x) > 1e-5f + 1e-5f * ls.li.x) bad++;
    }
    if (bad > n / 1000) fail_msg("%d of %d samples disagree with pdf_li / the escaped radiance", bad, n);
    pm_scene_free(s);
}

/* One bright texel just above the horizon at u in [0.25, 0.375) (the +X side), one bright
 * top row: the convention, and a 90° turn about y moving +X to -Z. */
static rgb marker_texel(int x, int y, int w, int h)
{
    if (y == 0) return f3(0.0f, 5.0f, 0.0f);
    return x == 2 && y == 1 ? f3(7.0f, 0.0f, 0.0f) : f3s(0.0f);
}
static void test_env_convention(void **state)
{
    float3 up = f3(0, 1, 0), down = f3(0, -1, 0);
    float3 px = f3_norm(f3(sinf(80 * PM_PI / 180) * sinf(95 * PM_PI / 180), cosf(80 * PM_PI / 180),
                           -sinf(80 * PM_PI / 180) * cosf(95 * PM_PI / 180))); /* θ 80°, φ 95°: near +X */
    for (int rot = 0; rot < 2; rot++) {
        pm_scene_desc d;
        memset(&d, 0, sizeof d);
        add_env_image(&d, 8, 4, marker_texel, f3(0.0f, rot ? 90.0f : 0.0f, 0.0f));
        pm_scene *s = rf_build(&d);
        assert_true(pm_escaped_radiance(s, up).y == 5.0f);       /* the top row is +Y */
        assert_true(f3_is_zero(pm_escaped_radiance(s, down)));  /* the bottom row -Y */
        /* Ry(90°) maps +X to -Z: (x, y, z) -> (z, y, -x). */
        float3 want = rot ? f3(px.z, px.y, -px.x) : px;
        float3 other = rot ? px : f3(-px.x, px.y, -px.z);
        assert_true(pm_escaped_radiance(s, want).x == 7.0f);
        assert_true(f3_is_zero(pm_escaped_radiance(s, other)));
        pm_scene_free(s);
    }
}

/* ---- power accounting ---- */

static bool hits_sphere(float3 o, float3 d, float3 c, float r)
{
    double oc[3] = {(double)o.x - c.x, (double)o.y - c.y, (double)o.z - c.z};
    double b = oc[0] * d.x + oc[1] * d.y + oc[2] * d.z;
    double cc = oc[0] * oc[0] + oc[1] * oc[1] + oc[2] * oc[2] - (double)r * r;
    double disc = b * b - cc;
    return disc > 0.0 && -b - sqrt(disc) > 0.0;
}

static void check_power(const pm_scene *s, int li, rgb integral, float3 c, float R)
{
    const pm_light *l = pm_scene_light(s, li);
    double want = f3_avg(integral) * M_PI * R * R;
    double got = f3_avg(pm_light_power(l));
    if (!(fabs(got / want - 1.0) < 1e-4)) fail_msg("power %.6g, expected πR²∫L = %.6g", got, want);
    /* Photons: mean weight = power; they start outside the sphere (c, R) and head into it; the
     * flux they bring into a receiver sphere (c, ρ) equals that from point sampling. */
    enum { N = 400000 };
    double rho = 0.6 * R, area = 4.0 * M_PI * rho * rho;
    double w1 = 0, w2 = 0, e1 = 0, e2 = 0, p1 = 0, p2 = 0;
    for (uint32_t i = 0; i < N; i++) {
        pm_light_le_sample le;
        if (pm_light_sample_le(l, s, hash_u2(41, i), hash_u2(42, i), &le)) {
            double w = f3_avg(le.weight);
            w1 += w;
            w2 += w * w;
            assert_true(f3_len(f3_sub(le.p, c)) >= R * 0.999f);
            assert_true(hits_sphere(le.p, le.dir, c, R * 1.0001f));
            if (hits_sphere(le.p, le.dir, c, (float)rho)) {
                e1 += w;
                e2 += w * w;
            }
        }
        float3 n = pm_sample_uniform_sphere(hash_u2(43, i));
        float3 y = f3_madd(c, n, (float)rho);
        pm_light_li_sample ls;
        if (!pm_light_sample_li(l, y, hash_u2(44, i), &ls)) continue;
        float cosn = f3_dot(ls.wi, n);
        if (cosn <= 0.0f) continue;
        double e = area * f3_avg(ls.li) * cosn / ls.pdf;
        p1 += e;
        p2 += e * e;
    }
    double mw = w1 / N, sw = sqrt(fmax(0.0, w2 / N - mw * mw) / N);
    printf("  light %d: mean photon weight %.6g ± %.2g, power %.6g\n", li, mw, sw, want);
    if (!(fabs(mw - want) <= 4.0 * sw + 1e-3 * want)) fail_msg("mean photon weight %.6g, power %.6g", mw, want);
    double fe = e1 / N, fp = p1 / N;
    double se = sqrt(fmax(0.0, e2 / N - fe * fe) / N), sp = sqrt(fmax(0.0, p2 / N - fp * fp) / N);
    printf("  receiver flux: from photons %.6g ± %.2g, from point samples %.6g ± %.2g\n", fe, se, fp, sp);
    assert_true(se < 0.02 * fp && sp < 0.02 * fp);
    if (!(fabs(fe - fp) <= 4.0 * sqrt(se * se + sp * sp) + 2e-3 * fp))
        fail_msg("receiver flux from photons %.6g, from point samples %.6g", fe, fp);
}

static void test_env_power_accounting(void **state)
{
    /* With geometry: the disc covers the geometry's bounding sphere (of its bounding box). */
    pm_scene_desc d;
    memset(&d, 0, sizeof d);
    int m = ts_add_lambert(&d, "m", 0.5f, 0.5f, 0.5f);
    ts_add_sphere(&d, f3(1.0f, 2.0f, 3.0f), 2.0f, m);
    add_env_uniform(&d, 1.5f);
    ts_set_camera(&d, f3(1, 2, -10), f3(1, 2, 3), f3(0, 1, 0), 30.0f, 8, 8);
    pm_scene *s = rf_build(&d);
    float R = 2.0f * sqrtf(3.0f); /* half the diagonal of the box [-1,3]x[0,4]x[1,5] */
    check_power(s, 0, f3s(1.5f * 4.0f * PM_PI), f3(1, 2, 3), R);
    pm_scene_free(s);

    memset(&d, 0, sizeof d);
    add_env_image(&d, 32, 16, sky_texel, f3(10.0f, 20.0f, 30.0f));
    s = rf_build(&d); /* no geometry: the unit sphere at the origin */
    check_power(s, 0, image_integral(32, 16, sky_texel), f3s(0.0f), 1.0f);
    pm_scene_free(s);
}

/* A photon pass on a lone diffuse sphere of radius r under uniform L: the photons' first hits
 * carry the flux falling on the sphere, 4πr² · πL (each point has irradiance πL). */
static void test_env_photon_flux(void **state)
{
    for (int img = 0; img < 2; img++) {
        pm_scene_desc d;
        memset(&d, 0, sizeof d);
        int m = ts_add_lambert(&d, "m", 0.5f, 0.5f, 0.5f);
        float r = 1.5f;
        ts_add_sphere(&d, f3(0.0f, 1.0f, 0.0f), r, m);
        ts_set_camera(&d, f3(0, 1, -10), f3(0, 1, 0), f3(0, 1, 0), 30.0f, 8, 8);
        if (img) add_env_image(&d, 32, 16, sky_texel, f3s(0.0f));
        else add_env_uniform(&d, 1.0f);
        pm_scene *s = rf_build(&d);
        pm_render_settings rs;
        pm_render_settings_default(&rs);
        rs.photons.global = 200000;
        rs.photons.irradiance_stride = 0;
        pm_photon_needs needs = {true, false, false};
        struct pm_photon_maps *maps = NULL;
        pm_error err;
        assert_int_equal(pm_photon_maps_build(s, &rs.photons, 5, needs, g_pool2, NULL, &maps, &err), PM_OK);
        const pm_photon *ph = pm_photon_map_photons(maps->global);
        double direct = 0.0;
        for (size_t i = 0; i < pm_photon_map_count(maps->global); i++)
            if (ph[i].flags & PM_PHOTON_DIRECT) direct += f3_avg(pm_photon_power(&ph[i]));
        /* Image: the flux onto a sphere is ∫ L(ω) πr² dω (each direction lights a disc πr²). */
        double want = img ? f3_avg(image_integral(32, 16, sky_texel)) * M_PI * r * r : 4.0 * M_PI * M_PI * r * r;
        printf("  %s: first-hit photon power %.6g, incident flux %.6g (%+.2f%%)\n", img ? "image" : "uniform", direct, want,
               100.0 * (direct / want - 1.0));
        assert_true(fabs(direct / want - 1.0) < (img ? 0.02 : 0.01));
        pm_photon_maps_free(maps);
        pm_scene_free(s);
    }
}

/* ---- furnace ---- */

static bool has_decision(const pm_render_stats *st, const char *needle)
{
    for (int i = 0; i < st->ndecisions; i++)
        if (strstr(st->decisions[i], needle)) return true;
    return false;
}

/* Every pixel sees the sphere (its silhouette is 19.5° from the axis, the image's corners 14°). */
static pm_scene *furnace_scene(float rho)
{
    pm_scene_desc d;
    memset(&d, 0, sizeof d);
    int m = ts_add_lambert(&d, "m", rho, rho, rho);
    ts_add_sphere(&d, f3s(0.0f), 1.0f, m);
    add_env_uniform(&d, 1.0f);
    ts_set_camera(&d, f3(0, 0, -3), f3(0, 0, 0), f3(0, 1, 0), 20.0f, 16, 16);
    return rf_build(&d);
}

static void furnace(const char *integrator, float rho, double tol)
{
    pm_scene *s = furnace_scene(rho);
    pm_render_settings rs;
    pm_render_settings_default(&rs);
    snprintf(rs.integrator, sizeof rs.integrator, "%s", integrator);
    rs.seed = 3;
    rs.spp = strcmp(integrator, "sppm") == 0 ? 256 : 64;
    rs.shadow_rays = 16;
    rs.photons.global = 100000;
    rs.photons.estimate = 200;
    rs.sppm.photons_per_pass = 2000;
    pm_render_job job;
    rf_render(&job, s, &rs, g_pool2);
    double got = rf_layer_mean(&job.film, 0);
    print_message("furnace %-16s rho %.1f: %.5f (exact %.5f, %+.3f%%)\n", integrator, rho, got, rho,
                  100.0 * (got / rho - 1.0));
    if (!(fabs(got / rho - 1.0) < tol)) fail_msg("%s: radiance %.5f, expected %.5f", integrator, got, rho);
    assert_true(has_decision(&job.stats, "environment light: uniform"));
    if (strcmp(integrator, "photonmap") == 0) {
        assert_true(has_decision(&job.stats, "skipped caustic map: no specular surface"));
        assert_non_null(job.maps);
        assert_null(job.maps->caustic);
    }
    pm_film_free(&job.film);
    pm_photon_maps_free(job.maps);
    pm_scene_free(s);
}

static void test_furnace(void **state)
{
    const char *exact[] = {"direct", "path", "photonmap", "sppm"};
    for (int r = 0; r < 2; r++) {
        float rho = r ? 0.8f : 0.5f;
        for (int i = 0; i < 4; i++) furnace(exact[i], rho, 0.005);
        furnace("photonmap-direct", rho, 0.03);
    }
}

/* Under the image sky (sun included), every integrator estimates the same radiance of a lone
 * convex diffuse sphere: direct (light sampling only) is the reference; path weights its
 * BSDF-sampled rays that escape by MIS (a wrong weight would count the sky twice or not at all). */
static void sky_agreement(bool glossy)
{
    pm_scene_desc d;
    memset(&d, 0, sizeof d);
    int m = glossy ? ts_add_material(&d, "m", "torrance_sparrow") : ts_add_lambert(&d, "m", 0.6f, 0.5f, 0.4f);
    if (glossy) ts_mat_float(&d.materials[m], "exponent", 100.0f);
    ts_add_sphere(&d, f3s(0.0f), 1.0f, m);
    add_env_image(&d, 32, 16, sky_texel, f3(0.0f, 40.0f, 0.0f));
    ts_set_camera(&d, f3(0, 0.5f, -3), f3(0, 0, 0), f3(0, 1, 0), 20.0f, 16, 16);
    pm_scene *s = rf_build(&d);
    const char *integrators[] = {"direct", "path", "photonmap", "sppm"};
    double ref = 0.0;
    for (int i = 0; i < 4; i++) {
        pm_render_settings rs;
        pm_render_settings_default(&rs);
        snprintf(rs.integrator, sizeof rs.integrator, "%s", integrators[i]);
        rs.seed = 9;
        rs.spp = i == 0 ? 128 : (glossy && i == 1 ? 1024 : 256); /* path is the noisiest on the glossy lobe */
        rs.shadow_rays = 16;
        rs.photons.global = 20000;
        rs.sppm.photons_per_pass = 500;
        pm_render_job job;
        rf_render(&job, s, &rs, g_pool2);
        double got = rf_layer_mean(&job.film, 0);
        if (i == 0) ref = got;
        print_message("image sky, %s sphere: %-10s %.5f (%+.3f%% from direct)\n", glossy ? "glossy" : "diffuse",
                      integrators[i], got, 100.0 * (got / ref - 1.0));
        if (!(fabs(got / ref - 1.0) < (glossy ? 0.015 : 0.01))) fail_msg("%s: %.5f, direct %.5f", integrators[i], got, ref);
        assert_true(has_decision(&job.stats, "environment light: 32 x 16 image"));
        pm_film_free(&job.film);
        pm_photon_maps_free(job.maps);
    }
    pm_scene_free(s);
}
static void test_image_sky_agreement(void **state)
{
    sky_agreement(false);
    sky_agreement(true); /* direct, photonmap and sppm join light and BSDF samples by MIS there */
}

/* ---- closed rooms ---- */

/* The box [-1,1]³ with inward-facing walls; `open` leaves out the +z wall, `glass` makes it a
 * dielectric. A point light and the camera inside. */
static pm_scene *room(bool open, bool glass)
{
    pm_scene_desc d;
    memset(&d, 0, sizeof d);
    int w = ts_add_lambert(&d, "w", 0.6f, 0.6f, 0.6f);
    int g = ts_add_material(&d, "g", "dielectric");
    ts_add_quad(&d, f3(-1, -1, -1), f3(2, 0, 0), f3(0, 0, 2), w);  /* floor, normal +y */
    ts_add_quad(&d, f3(-1, 1, -1), f3(0, 0, 2), f3(2, 0, 0), w);   /* ceiling, -y */
    ts_add_quad(&d, f3(-1, -1, -1), f3(0, 0, 2), f3(0, 2, 0), w);  /* x = -1, normal +x */
    ts_add_quad(&d, f3(1, -1, -1), f3(0, 2, 0), f3(0, 0, 2), w);   /* x = 1, -x */
    ts_add_quad(&d, f3(-1, -1, -1), f3(0, 2, 0), f3(2, 0, 0), w);  /* z = -1, +z */
    if (!open) ts_add_quad(&d, f3(-1, -1, 1), f3(2, 0, 0), f3(0, 2, 0), glass ? g : w); /* z = 1, -z */
    ts_add_point_light(&d, f3(0, 0.5f, 0), f3s(1.0f));
    add_env_uniform(&d, 1.0f);
    ts_set_camera(&d, f3(0, 0, 0.8f), f3(0, 0, -1), f3(0, 1, 0), 60.0f, 8, 8);
    return rf_build(&d);
}

static void test_closed_room(void **state)
{
    const char *integrators[] = {"direct", "path", "photonmap", "sppm"};
    for (int c = 0; c < 3; c++) {
        bool open = c == 1, glass = c == 2;
        pm_scene *s = room(open, glass);
        int env = pm_scene_env_light(s);
        assert_int_equal(env, 1);
        const pm_light *l = pm_scene_light(s, env);
        bool closed = !open && !glass;
        assert_int_equal(pm_environment_blocked(l), closed);
        assert_int_equal(f3_is_zero(pm_light_power(l)), closed);
        for (int i = 0; i < 4; i++) {
            pm_render_settings rs;
            pm_render_settings_default(&rs);
            snprintf(rs.integrator, sizeof rs.integrator, "%s", integrators[i]);
            rs.spp = 1;
            rs.photons.global = 2000;
            rs.sppm.photons_per_pass = 500;
            pm_render_job job;
            rf_render(&job, s, &rs, g_pool2);
            if (has_decision(&job.stats, "environment light cannot reach the inside") != closed)
                fail_msg("%s, %s room: decision %s", integrators[i], open ? "open" : glass ? "glass" : "closed",
                         closed ? "missing" : "wrongly made");
            pm_film_free(&job.film);
            pm_photon_maps_free(job.maps);
        }
        /* Closed: nothing of the environment is sampled. */
        pm_light_li_sample ls;
        pm_light_le_sample le;
        assert_int_equal(pm_light_sample_li(l, f3s(0.0f), (pm_float2){0.3f, 0.6f}, &ls), !closed);
        assert_int_equal(pm_light_sample_le(l, s, (pm_float2){0.3f, 0.6f}, (pm_float2){0.2f, 0.1f}, &le), !closed);
        pm_scene_free(s);
    }
}

/* ---- input: the photon key covers the image; bad pixels are refused ---- */

static void write_exr(const char *path, int w, int h, float v)
{
    pm_film f;
    pm_error err;
    const char *names[] = {"beauty"};
    assert_int_equal(pm_film_init(&f, w, h, 0, 0, w, h, names, 1, &err), PM_OK);
    for (size_t i = 0; i < (size_t)w * h * 3; i++) f.layers[0][i] = (i == 7) ? v : 0.5f;
    assert_int_equal(pm_exr_write(path, &f, 0, &err), PM_OK);
    pm_film_free(&f);
}

static pm_status parse_key_at(const char *dir, float cam_z, char key[65], pm_error *err)
{
    char text[1024];
    snprintf(text, sizeof text, "{\"camera\": {\"position\": [0, 0, %g], \"look_at\": [0, 0, 0]},"
                       " \"image\": {\"width\": 8, \"height\": 8},"
                       " \"materials\": {\"m\": {\"type\": \"lambert\", \"albedo\": [0.5, 0.5, 0.5]}},"
                       " \"shapes\": [{\"type\": \"sphere\", \"center\": [0, 0, 0], \"radius\": 1, \"material\": \"m\"}],"
                       " \"lights\": [{\"type\": \"environment\", \"file\": \"sky.exr\", \"scale\": 2}]}", cam_z);
    pm_scene_desc d;
    pm_render_settings rs;
    pm_status st = pm_proto_parse_scene(text, strlen(text), dir, &d, &rs, err);
    if (st != PM_OK) return st;
    pm_proto_photon_key(&d, &rs, key);
    /* And it builds and renders light. */
    pm_scene *s = NULL;
    assert_int_equal(pm_scene_build(&d, &s, err), PM_OK);
    assert_true(f3_avg(pm_light_power(pm_scene_light(s, pm_scene_env_light(s)))) > 0.0f);
    pm_scene_free(s);
    pm_scene_desc_free(&d);
    return PM_OK;
}
static pm_status parse_key(const char *dir, char key[65], pm_error *err) { return parse_key_at(dir, -4.0f, key, err); }

static void test_env_file_hash_and_errors(void **state)
{
    char dir[] = "/tmp/pm-test-env-XXXXXX";
    assert_non_null(mkdtemp(dir));
    char path[128];
    snprintf(path, sizeof path, "%s/sky.exr", dir);
    char k1[65], k2[65], k3[65];
    pm_error err = {0};
    write_exr(path, 16, 8, 0.5f);
    assert_int_equal(parse_key(dir, k1, &err), PM_OK);
    write_exr(path, 16, 8, 0.75f); /* one value differs, same name */
    assert_int_equal(parse_key(dir, k2, &err), PM_OK);
    write_exr(path, 16, 8, 0.5f);
    assert_int_equal(parse_key(dir, k3, &err), PM_OK);
    assert_string_not_equal(k1, k2);
    assert_string_equal(k1, k3);
    /* The camera never enters the photon key (the daemon's cache key adds only the closed-room
     * verdict, which is the same for both cameras here). */
    assert_int_equal(parse_key_at(dir, -5.0f, k2, &err), PM_OK);
    assert_string_equal(k1, k2);
    /* A negative pixel: refused, naming the field and the pixel. */
    write_exr(path, 16, 8, -1.0f);
    assert_int_equal(parse_key(dir, k1, &err), PM_ERR_INVALID);
    assert_string_equal(err.field, "lights[0].file");
    assert_non_null(strstr(err.message, "negative or not finite"));
    unlink(path);
    assert_int_equal(parse_key(dir, k1, &err), PM_ERR_NOT_FOUND);
    assert_string_equal(err.field, "lights[0].file");
    rmdir(dir);
}

static void test_chi2_count(void **state)
{
    if (g_chi2_run != NCHI2_TESTS) fail_msg("ran %d chi-square tests, NCHI2_TESTS says %d", g_chi2_run, NCHI2_TESTS);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_distrib2d_chi2),
        cmocka_unit_test(test_env_sampling_chi2),
        cmocka_unit_test(test_env_rotation_consistent),
        cmocka_unit_test(test_env_convention),
        cmocka_unit_test(test_env_power_accounting),
        cmocka_unit_test(test_env_photon_flux),
        cmocka_unit_test(test_furnace),
        cmocka_unit_test(test_image_sky_agreement),
        cmocka_unit_test(test_closed_room),
        cmocka_unit_test(test_env_file_hash_and_errors),
        cmocka_unit_test(test_chi2_count),
    };
    return cmocka_run_group_tests(tests, rf_setup, rf_teardown);
}
