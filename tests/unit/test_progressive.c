/* test_progressive.c — progressive photonmap (photons.progressive, Knaus & Zwicker 2011),
 * against mathematics:
 *   - consistency: a diffuse floor under a point light, with a large mirror above both. The
 *     caustic layer (paths L S D seen directly) is exactly (ρ/π) E_c(x) with E_c the irradiance
 *     of the light's mirror image at height D = 2H - h: E_c(ρ) = I D / (D² + ρ²)^(3/2), averaged
 *     over each pixel's footprint (8x8 points through the same camera). With 4x more passes the
 *     progressive estimate's RMSE against it falls clearly (below 0.8x), while photonmap's with
 *     one fixed map and 4x more samples does not (above 0.85x: its error is the map's); the
 *     progressive mean is within 3% of the exact mean;
 *   - the radius schedule: s_(i+1)² = s_i² (i + 1 + α) / (i + 2) — s_i² i^(1-α) tends to a
 *     constant;
 *   - determinism: the same pixels with 1 and 2 threads, and in a region as in the whole image;
 *   - the mode: auto is on with a time budget or a target error and off otherwise, reported as
 *     a decision; a progressive job leaves no maps to cache. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../../core/integrators/photon_common.h"
#include "pm_camera.h"
#include "pm_render.h"
#include "test_scenes.h"
#include "render_fixture.h"

/* The mirror scene (y up): floor y = 0 and a mirror y = MIRROR_H, both [-4, 4]², a point light
 * of intensity I at height LIGHT_H, the camera between them looking straight down. */
#define MIRROR_H 0.6f
#define LIGHT_H 0.35f
#define CAM_H 0.5f
#define INTENSITY 1.0f
#define RHO 0.5f
#define RES 24

static pm_camera_desc g_cam;

static pm_scene *mirror_scene(void)
{
    pm_scene_desc d;
    memset(&d, 0, sizeof d);
    int floor = ts_add_lambert(&d, "floor", RHO, RHO, RHO);
    int mirror = ts_add_material(&d, "mirror", "mirror");
    ts_add_quad(&d, f3(-4, 0, -4), f3(0, 0, 8), f3(8, 0, 0), floor);          /* normal +y */
    ts_add_quad(&d, f3(-4, MIRROR_H, -4), f3(8, 0, 0), f3(0, 0, 8), mirror);  /* normal -y */
    ts_add_point_light(&d, f3(0, LIGHT_H, 0), f3s(INTENSITY));
    ts_set_camera(&d, f3(0, CAM_H, 0), f3(0, 0, 0), f3(0, 0, -1), 70.0f, RES, RES);
    g_cam = d.camera;
    return rf_build(&d);
}

/* Exact caustic radiance per pixel: (ρ/π) E_c at the floor, averaged over 8x8 points. */
static void exact_caustic(double *out)
{
    pm_camera cam;
    pm_error err;
    assert_int_equal(pm_camera_init(&cam, &g_cam, RES, RES, &err), PM_OK);
    double D = 2.0 * MIRROR_H - LIGHT_H;
    for (int y = 0; y < RES; y++)
        for (int x = 0; x < RES; x++) {
            double acc = 0.0;
            for (int j = 0; j < 8; j++)
                for (int i = 0; i < 8; i++) {
                    float3 o, dir;
                    pm_camera_ray(&cam, x + (i + 0.5f) / 8.0f, y + (j + 0.5f) / 8.0f, (pm_float2){0.5f, 0.5f}, &o, &dir);
                    double t = -o.y / dir.y;
                    double px = o.x + t * dir.x, pz = o.z + t * dir.z, r2 = px * px + pz * pz;
                    acc += RHO / PM_PI * INTENSITY * D / pow(D * D + r2, 1.5);
                }
            out[y * RES + x] = acc / 64.0;
        }
}

static void base_settings(pm_render_settings *rs, const char *integrator)
{
    pm_render_settings_default(rs);
    snprintf(rs->integrator, sizeof rs->integrator, "%s", integrator);
    rs->photons.global = 2000;
    rs->photons.caustic = 3000;
    rs->photons.caustic_estimate = 60;
    rs->photons.caustic_max_radius = 0.5f;
    rs->photons.max_radius = 0.5f;
    rs->photons.max_emitted = 200000;
    rs->photons.irradiance_stride = 0;
    rs->photons.progressive_gather_rays = 1;
    rs->fg_rays = 1;
    rs->ic.enabled = 0;
    rs->max_depth = 8;
}

/* RMSE of the caustic layer (layer 3, channel 0: the scene is grey) and its mean ratio. */
static double caustic_rmse(const pm_film *f, const double *exact, double *mean_ratio)
{
    double se = 0.0, m = 0.0, me = 0.0;
    for (int i = 0; i < RES * RES; i++) {
        double v = f->layers[3][i * 3];
        se += (v - exact[i]) * (v - exact[i]);
        m += v;
        me += exact[i];
    }
    if (mean_ratio) *mean_ratio = m / me;
    return sqrt(se / (RES * RES));
}

static double render_error(const pm_scene *s, const char *integrator, int progressive, int spp, uint64_t seed,
                           const double *exact, double *ratio)
{
    pm_render_settings rs;
    base_settings(&rs, integrator);
    rs.photons.progressive = progressive;
    rs.spp = spp;
    rs.seed = seed;
    pm_render_job job;
    rf_render(&job, s, &rs, g_pool2);
    assert_int_equal(job.film.nlayers, 5);
    double e = caustic_rmse(&job.film, exact, ratio);
    if (progressive == PM_PROGRESSIVE_ON) {
        assert_int_equal(job.stats.passes, spp);
        assert_null(job.maps); /* per-pass maps are never handed out for a cache */
    }
    pm_film_free(&job.film);
    pm_photon_maps_free(job.maps);
    return e;
}

static void test_consistent_against_analytic(void **state)
{
    pm_scene *s = mirror_scene();
    double exact[RES * RES];
    exact_caustic(exact);
    double emean = 0.0;
    for (int i = 0; i < RES * RES; i++) emean += exact[i];
    emean /= RES * RES;
    /* Medians of three seeds keep the ratios honest without making them slow. */
    double p4[3], p16[3], f4[3], f16[3], ratio16[3];
    for (int k = 0; k < 3; k++) {
        double r;
        p4[k] = render_error(s, "photonmap", PM_PROGRESSIVE_ON, 4, 11 + k, exact, &r);
        p16[k] = render_error(s, "photonmap", PM_PROGRESSIVE_ON, 16, 11 + k, exact, &ratio16[k]);
        f4[k] = render_error(s, "photonmap", PM_PROGRESSIVE_OFF, 4, 11 + k, exact, &r);
        f16[k] = render_error(s, "photonmap", PM_PROGRESSIVE_OFF, 16, 11 + k, exact, &r);
    }
#define MED3(a) (a[0] > a[1] ? (a[1] > a[2] ? a[1] : (a[0] > a[2] ? a[2] : a[0])) : (a[0] > a[2] ? a[0] : (a[1] > a[2] ? a[2] : a[1])))
    double mp4 = MED3(p4), mp16 = MED3(p16), mf4 = MED3(f4), mf16 = MED3(f16), mr = MED3(ratio16);
    print_message("caustic RMSE (exact mean %.4g): progressive 4 passes %.4g, 16 passes %.4g (x%.3f, mean ratio %.4f); "
                  "fixed map 4 spp %.4g, 16 spp %.4g (x%.3f)\n",
                  emean, mp4, mp16, mp16 / mp4, mr, mf4, mf16, mf16 / mf4);
    assert_true(mp16 < 0.8 * mp4);   /* keeps falling */
    assert_true(mf16 > 0.85 * mf4);  /* a fixed map's error stays */
    assert_true(mp16 < mf16);        /* at equal samples, below the fixed map's */
    assert_true(fabs(mr - 1.0) < 0.03);
    pm_scene_free(s);
}

static void test_radius_schedule(void **state)
{
    double a = 2.0 / 3.0;
    assert_true(pm_pm_progressive_scale2(0, a) == 1.0);
    assert_true(fabs(pm_pm_progressive_scale2(1, a) - (1.0 + a) / 2.0) < 1e-12);
    /* s_i² = Γ(i + 1 + α) / (Γ(1 + α) Γ(i + 2)) ~ i^(α - 1) / Γ(1 + α) */
    double c1 = pm_pm_progressive_scale2(1000, a) * pow(1000.0, 1.0 - a);
    double c2 = pm_pm_progressive_scale2(8000, a) * pow(8000.0, 1.0 - a);
    assert_true(fabs(c2 / c1 - 1.0) < 0.01);
    assert_true(fabs(c2 * tgamma(1.0 + a) - 1.0) < 0.01);
}

static void test_deterministic_threads(void **state)
{
    pm_scene *s = mirror_scene();
    pm_render_settings rs;
    base_settings(&rs, "photonmap");
    rs.photons.progressive = PM_PROGRESSIVE_ON;
    rs.spp = 3;
    pm_render_job a, b;
    rf_render(&a, s, &rs, g_pool1);
    rf_render(&b, s, &rs, g_pool2);
    size_t n = (size_t)RES * RES * 3;
    for (int l = 0; l < 5; l++) assert_memory_equal(a.film.layers[l], b.film.layers[l], n * sizeof(float));
    /* a region (a farm's band) is the same pixels as the whole image's */
    pm_render_job r;
    pm_render_settings rr = rs;
    rr.region_y0 = 8;
    rr.region_y1 = 20;
    rf_render(&r, s, &rr, g_pool2);
    assert_int_equal(r.film.height, 12);
    for (int l = 0; l < 5; l++)
        assert_memory_equal(r.film.layers[l], a.film.layers[l] + (size_t)8 * RES * 3, (size_t)12 * RES * 3 * sizeof(float));
    pm_film_free(&r.film);
    /* a different seed is a different image */
    pm_render_job c;
    rs.seed = 99;
    rf_render(&c, s, &rs, g_pool2);
    assert_memory_not_equal(a.film.layers[3], c.film.layers[3], n * sizeof(float));
    pm_film_free(&a.film);
    pm_film_free(&b.film);
    pm_film_free(&c.film);
    pm_scene_free(s);
}

static bool has_decision(const pm_render_stats *st, const char *needle)
{
    for (int i = 0; i < st->ndecisions; i++)
        if (strstr(st->decisions[i], needle)) return true;
    return false;
}

static void test_mode_decision(void **state)
{
    pm_scene *s = mirror_scene();
    struct {
        const char *integ;
        int mode;
        float max_s, target;
        int on;
    } cases[] = {
        {"photonmap", PM_PROGRESSIVE_AUTO, 0.0f, 0.0f, 0},  {"photonmap", PM_PROGRESSIVE_AUTO, 30.0f, 0.0f, 1},
        {"photonmap", PM_PROGRESSIVE_AUTO, 0.0f, 0.05f, 1}, {"photonmap", PM_PROGRESSIVE_OFF, 30.0f, 0.0f, 0},
        {"photonmap", PM_PROGRESSIVE_ON, 0.0f, 0.0f, 1},    {"photonmap-direct", PM_PROGRESSIVE_ON, 0.0f, 0.0f, 0},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        pm_render_job job;
        memset(&job, 0, sizeof job);
        job.scene = s;
        base_settings(&job.settings, cases[i].integ);
        job.settings.photons.progressive = cases[i].mode;
        job.settings.stop.max_seconds = cases[i].max_s;
        job.settings.stop.target_error = cases[i].target;
        job.pool = g_pool1;
        pm_error err;
        assert_int_equal(pm_render_resolve(&job, &err), PM_OK);
        assert_int_equal(job.settings.photons.progressive, cases[i].on ? PM_PROGRESSIVE_ON : PM_PROGRESSIVE_OFF);
        assert_int_equal(pm_render_uses_cached_maps(&job.settings), !cases[i].on);
        if (cases[i].mode == PM_PROGRESSIVE_AUTO)
            assert_true(has_decision(&job.stats, cases[i].on ? "progressive photon mapping on" : "progressive photon mapping off"));
        if (!strcmp(cases[i].integ, "photonmap-direct")) assert_true(has_decision(&job.stats, "photons.progressive on ignored"));
    }
    /* With a target error the passes stop on the even/odd estimate, once it is reached. */
    pm_render_job job;
    pm_render_settings rs;
    base_settings(&rs, "photonmap");
    rs.stop.target_error = 0.5f;
    rs.stop.max_spp = 64;
    rf_render(&job, s, &rs, g_pool2);
    assert_string_equal(job.stats.stop_reason, "target_error");
    assert_true(job.stats.passes >= 2 && job.stats.passes < 64);
    assert_null(job.maps);
    pm_film_free(&job.film);
    pm_scene_free(s);
}

/* The passes run in the driver's one pass loop: with a progress and a pass hook, render.spp
 * passes are planned and counted, each appends one curve point with its error estimate, the
 * samples are the pixels times the passes; a cancel from the hook after pass 2 ends the render
 * there with PM_ERR_CANCELLED. */
typedef struct {
    pm_progress *pg;
    int calls, cancel_after;
    double est[8];
} pass_log;

static void on_pass(void *ctx, const pm_render_job *job)
{
    pass_log *h = ctx;
    if (h->calls < 8) h->est[h->calls] = atomic_load(&h->pg->est_error);
    h->calls++;
    if (h->calls != atomic_load(&h->pg->passes_done)) fail_msg("pass hook %d sees %d passes done", h->calls, atomic_load(&h->pg->passes_done));
    if (h->cancel_after && h->calls == h->cancel_after) atomic_store(&h->pg->cancel, 1);
}

static pm_status hooked(const pm_scene *s, int cancel_after, pm_progress *pg, pass_log *h, pm_render_job *job)
{
    memset(job, 0, sizeof *job);
    memset(pg, 0, sizeof *pg);
    memset(h, 0, sizeof *h);
    h->pg = pg;
    h->cancel_after = cancel_after;
    job->scene = s;
    base_settings(&job->settings, "photonmap");
    job->settings.photons.progressive = PM_PROGRESSIVE_ON;
    job->settings.spp = 4;
    job->pool = g_pool2;
    job->progress = pg;
    job->on_pass = on_pass;
    job->on_pass_ctx = h;
    pm_error err;
    memset(&err, 0, sizeof err);
    return pm_render_run(job, &err);
}

static void test_shared_pass_loop(void **state)
{
    pm_scene *s = mirror_scene();
    pm_render_job job;
    pm_progress pg;
    pass_log h;
    assert_int_equal(hooked(s, 0, &pg, &h, &job), PM_OK);
    assert_int_equal(h.calls, 4);
    assert_int_equal(job.stats.passes, 4);
    assert_int_equal(job.stats.spp_done, 4);
    assert_string_equal(job.stats.stop_reason, "spp");
    assert_int_equal(job.stats.ncurve, 4);
    assert_int_equal(job.stats.samples, (uint64_t)RES * RES * 4);
    assert_int_equal(atomic_load(&pg.passes_total), 4);
    assert_int_equal(atomic_load(&pg.passes_done), 4);
    assert_int_equal(atomic_load(&pg.tiles_done), atomic_load(&pg.tiles_total));
    /* no estimate after one pass (one half is empty), one after each later pass */
    assert_true(h.est[0] < 0.0);
    for (int i = 1; i < 4; i++) assert_true(h.est[i] > 0.0);
    assert_true(job.stats.est_relmse > 0.0);
    assert_true(has_decision(&job.stats, "progressive: 4 passes"));
    pm_film_free(&job.film);
    assert_int_equal(hooked(s, 2, &pg, &h, &job), PM_ERR_CANCELLED);
    assert_int_equal(h.calls, 2);
    assert_int_equal(job.stats.passes, 2);
    pm_film_free(&job.film);
    pm_scene_free(s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_radius_schedule),
        cmocka_unit_test(test_deterministic_threads),
        cmocka_unit_test(test_mode_decision),
        cmocka_unit_test(test_consistent_against_analytic),
        cmocka_unit_test(test_shared_pass_loop),
    };
    const char *filter = getenv("PM_TEST_FILTER");
    if (filter) cmocka_set_test_filter(filter);
    return cmocka_run_group_tests(tests, rf_setup, rf_teardown);
}
