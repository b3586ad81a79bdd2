/* test_render.c — end-to-end correctness of the core renderer through pm_scene_build and
 * pm_render_run, on scenes built in C (test_scenes.h):
 *   - furnaces with exact answers: an inward-viewed diffuse sphere lit by a point light at its
 *     centre, and a closed inward-facing box whose walls emit (pm_material.emission);
 *   - analytic direct light on a diffuse floor from a point light and from a small rectangular
 *     area light (exact form factor), rendered with `direct`;
 *   - determinism: bit-identical films for 1 and 2 threads and different tile sizes;
 *   - the pass loop: adaptive sampling and target_error stops bit-identical for 1 and 2
 *     threads (sweep and estimate on the pool), settings untouched by the render, sppm's
 *     passes with their progress and curve;
 *   - scale robustness: a Cornell-like box with a mirror and a glass sphere at scales 1, 1e-3,
 *     1e4 and translated by 1e5;
 *   - convergence of the path tracer with spp;
 *   - no self-intersection of rays spawned with pm_scene_spawn from random triangles,
 *     spheres, disks and cylinders, near the origin and ~3e3 away, hit from near and far;
 *   - the daemon's hooks: on_pass once per pass, on_phase on every phase change, the shared
 *     copy of the film equal to it, and keep_film keeping a cancelled render's film. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "pm_camera.h"
#include "pm_render.h"
#include "pm_rng.h"
#include "pm_sampling.h"
#include "pm_scene.h"
#include "test_scenes.h"
#include "render_fixture.h"

typedef struct {
    const char *integrator;
    int spp;
    uint64_t seed;
    int max_depth, rr_depth, shadow_rays, tile;
    pm_pool *pool;
} render_opts;

static void render(const pm_scene *s, const render_opts *o, pm_render_job *job)
{
    pm_render_settings rs;
    pm_render_settings_default(&rs);
    snprintf(rs.integrator, sizeof rs.integrator, "%s", o->integrator);
    rs.spp = o->spp;
    rs.seed = o->seed;
    if (o->max_depth) rs.max_depth = o->max_depth;
    if (o->rr_depth) rs.rr_depth = o->rr_depth;
    if (o->shadow_rays) rs.shadow_rays = o->shadow_rays;
    if (o->tile) rs.tile_size = o->tile;
    rf_render(job, s, &rs, o->pool ? o->pool : g_pool2);
}

static double image_mean(const pm_film *f, int layer)
{
    double s = 0.0;
    size_t n = (size_t)f->width * f->height * 3;
    for (size_t i = 0; i < n; i++) s += f->layers[layer][i];
    return s / (double)n;
}

/* ---- furnaces ---- */

/* Inward-viewed sphere of radius r and albedo ρ with an isotropic point light of intensity I
 * at its centre. Every point receives E0 = I/r² directly (normal incidence). By symmetry the
 * exitant radiance L is the same everywhere; a point's hemisphere sees only the sphere, so its
 * indirect irradiance is πL and  L = ρ/π (E0 + πL)  ⇒  L = ρ I / (π r² (1 - ρ)).
 * With I = π r²: L = ρ/(1 - ρ) (1 for ρ = 0.5, 9 for ρ = 0.9), from every viewpoint inside.
 * The `direct` integrator sees only the first term, ρ/π · E0 = ρ, exactly, at every pixel.
 * (Emission on the sphere's material would not work here: pm_hit_emission honours
 * pm_material.emission on the front (outward) side only; see the box furnace below.) */
static void furnace_sphere(float rho)
{
    const float r = 2.0f, I = PM_PI * r * r;
    pm_scene_desc d;
    memset(&d, 0, sizeof d);
    int m = ts_add_lambert(&d, "wall", rho, rho, rho);
    ts_add_sphere(&d, f3(0, 0, 0), r, m);
    ts_add_point_light(&d, f3(0, 0, 0), f3s(I));
    ts_set_camera(&d, f3(0.3f, -0.2f, 0.5f), f3(1.0f, 0.3f, -0.4f), f3(0, 1, 0), 70.0f, 24, 24);
    pm_scene *s = rf_build(&d);

    pm_render_job job;
    render_opts dop = {"direct", 1, 1, 4, 0, 1, 0, NULL};
    render(s, &dop, &job);
    for (int i = 0; i < job.film.width * job.film.height * 3; i++)
        if (fabsf(job.film.layers[0][i] - rho) > 1e-4f * rho)
            fail_msg("direct furnace ρ=%g: pixel value %g, exact %g", rho, job.film.layers[0][i], rho);
    pm_film_free(&job.film);

    /* max_depth large enough that ρ^depth is negligible (0.9^1000 ~ 1e-46). */
    render_opts pop = {"path", 128, 7, 1000, 3, 1, 0, NULL};
    render(s, &pop, &job);
    double mean = image_mean(&job.film, 0), want = rho / (1.0 - rho);
    printf("  sphere furnace ρ=%.1f: path mean %.5f, exact %.5f (rel err %+.4f)\n", rho, mean, want, mean / want - 1.0);
    if (fabs(mean / want - 1.0) > 0.01) fail_msg("sphere furnace ρ=%g: mean %g, exact %g", rho, mean, want);
    pm_film_free(&job.film);
    pm_scene_free(s);
}
static void test_furnace_sphere_point_light(void **state)
{
    furnace_sphere(0.5f);
    furnace_sphere(0.9f);
}

/* A closed box whose six walls face inward, all lambert ρ with emitted radiance Le = 1. The
 * radiance is uniform and satisfies L = Le + ρ L  ⇒  L = Le/(1 - ρ) (2 for ρ = 0.5, 10 for
 * ρ = 0.9). The emitting walls are lights (issue 7), so `direct` returns Le plus their direct
 * light ρ·Le (a full hemisphere of radiance Le gives irradiance π·Le) and follows no bounce. */
static void furnace_box(float rho)
{
    pm_scene_desc d;
    memset(&d, 0, sizeof d);
    int m = ts_add_lambert(&d, "wall", rho, rho, rho);
    d.materials[m].emission = f3s(1.0f);
    /* Inward normals (e1 × e2). */
    ts_add_quad(&d, f3(-1, -1, -1), f3(0, 0, 2), f3(2, 0, 0), m); /* y = -1, +y */
    ts_add_quad(&d, f3(-1, 1, -1), f3(2, 0, 0), f3(0, 0, 2), m);  /* y = +1, -y */
    ts_add_quad(&d, f3(-1, -1, -1), f3(2, 0, 0), f3(0, 2, 0), m); /* z = -1, +z */
    ts_add_quad(&d, f3(-1, -1, 1), f3(0, 2, 0), f3(2, 0, 0), m);  /* z = +1, -z */
    ts_add_quad(&d, f3(-1, -1, -1), f3(0, 2, 0), f3(0, 0, 2), m); /* x = -1, +x */
    ts_add_quad(&d, f3(1, -1, -1), f3(0, 0, 2), f3(0, 2, 0), m);  /* x = +1, -x */
    ts_set_camera(&d, f3(0.2f, 0.1f, 0.6f), f3(-0.5f, -0.2f, -1.0f), f3(0, 1, 0), 80.0f, 24, 24);
    pm_scene *s = rf_build(&d);

    pm_render_job job;
    render_opts dop = {"direct", 16, 1, 4, 0, 1, 0, NULL};
    render(s, &dop, &job);
    double dmean = image_mean(&job.film, 0);
    if (fabs(dmean / (1.0 + rho) - 1.0) > 0.01) fail_msg("direct box furnace ρ=%g: mean %g, exact %g", rho, dmean, 1.0 + rho);
    pm_film_free(&job.film);

    render_opts pop = {"path", 128, 3, 1000, 3, 1, 0, NULL};
    render(s, &pop, &job);
    double mean = image_mean(&job.film, 0), want = 1.0 / (1.0 - rho);
    printf("  box furnace ρ=%.1f: path mean %.5f, exact %.5f (rel err %+.4f)\n", rho, mean, want, mean / want - 1.0);
    if (fabs(mean / want - 1.0) > 0.01) fail_msg("box furnace ρ=%g: mean %g, exact %g", rho, mean, want);
    pm_film_free(&job.film);
    pm_scene_free(s);
}
static void test_furnace_box_emission(void **state)
{
    furnace_box(0.5f);
    furnace_box(0.9f);
}

/* ---- analytic direct light on a floor ---- */

#define FLOOR_RHO 0.5f

static pm_scene_desc floor_scene(int w, int h)
{
    pm_scene_desc d;
    memset(&d, 0, sizeof d);
    int m = ts_add_lambert(&d, "floor", FLOOR_RHO, FLOOR_RHO, FLOOR_RHO);
    ts_add_quad(&d, f3(-50, 0, -50), f3(0, 0, 100), f3(100, 0, 0), m); /* y = 0, normal +y */
    ts_set_camera(&d, f3(0, 1, 3), f3(0, 0, 0), f3(0, 1, 0), 50.0f, w, h);
    return d;
}

/* Irradiance at floor point p from a rectangle [x0,x1]×[z0,z1] at height y = hl facing down
 * with radiance le: E = π Le F, F the form factor from a differential area to a parallel
 * rectangle, by inclusion-exclusion over rectangles with a corner above p:
 * F_corner(a, b) = 1/(2π) [A/√(1+A²) atan(B/√(1+A²)) + B/√(1+B²) atan(A/√(1+B²))], A = a/c, B = b/c. */
static double f_corner(double a, double b, double c)
{
    double A = fabs(a) / c, B = fabs(b) / c;
    double sa = sqrt(1 + A * A), sb = sqrt(1 + B * B);
    double f = (A / sa * atan(B / sa) + B / sb * atan(A / sb)) / (2.0 * M_PI);
    return (a < 0) == (b < 0) ? f : -f;
}
typedef struct {
    int kind; /* 0 point, 1 rectangle */
    double pos[3], intensity;
    double x0, x1, z0, z1, hl, le;
} floor_light;
static double floor_radiance(const floor_light *L, double px, double pz)
{
    double E;
    if (L->kind == 0) {
        double dx = L->pos[0] - px, dy = L->pos[1], dz = L->pos[2] - pz, d2 = dx * dx + dy * dy + dz * dz;
        E = L->intensity * (dy / sqrt(d2)) / d2;
    } else {
        double c = L->hl;
        double F = f_corner(L->x1 - px, L->z1 - pz, c) - f_corner(L->x0 - px, L->z1 - pz, c) -
                   f_corner(L->x1 - px, L->z0 - pz, c) + f_corner(L->x0 - px, L->z0 - pz, c);
        E = M_PI * L->le * F;
    }
    return FLOOR_RHO / M_PI * E;
}
/* The expected pixel value: the analytic radiance averaged over the pixel (box filter), on a
 * 12 x 12 grid of camera rays through the pixel. Returns -1 if part of the pixel misses the
 * floor. */
static double floor_pixel(const pm_camera *cam, const floor_light *L, int x, int y)
{
    enum { G = 12 };
    double sum = 0.0;
    for (int j = 0; j < G; j++)
        for (int i = 0; i < G; i++) {
            float3 o, dir;
            pm_camera_ray(cam, x + (i + 0.5f) / G, y + (j + 0.5f) / G, (pm_float2){0.5f, 0.5f}, &o, &dir);
            if (!(dir.y < 0.0f)) return -1.0;
            double t = -o.y / dir.y, px = o.x + t * dir.x, pz = o.z + t * dir.z;
            if (fabs(px) > 49.0 || fabs(pz) > 49.0) return -1.0;
            sum += floor_radiance(L, px, pz);
        }
    return sum / (G * G);
}

static void compare_floor(const pm_scene *s, const pm_film *f, const floor_light *L, double tol_pixel, double tol_mean,
                          const char *what)
{
    pm_camera cam;
    pm_error err;
    assert_int_equal(pm_camera_init(&cam, pm_scene_camera(s), f->width, f->height, &err), PM_OK);
    double worst = 0.0, sum_r = 0.0, sum_e = 0.0;
    int n = 0;
    for (int y = 0; y < f->height; y++)
        for (int x = 0; x < f->width; x++) {
            double e = floor_pixel(&cam, L, x, y);
            if (e < 0.0) continue;
            const float *px = f->layers[0] + ((size_t)y * f->width + x) * 3;
            for (int c = 0; c < 3; c++) {
                double rel = fabs(px[c] - e) / e;
                if (rel > worst) worst = rel;
                if (rel > tol_pixel) fail_msg("%s: pixel (%d,%d) %.6g, analytic %.6g (rel %.4f)", what, x, y, px[c], e, rel);
                sum_r += px[c];
                sum_e += e;
            }
            n++;
        }
    printf("  %s: %d floor pixels, worst pixel rel err %.5f, mean rel err %+.5f\n", what, n, worst, sum_r / sum_e - 1.0);
    assert_true(n > f->width * f->height / 2);
    if (fabs(sum_r / sum_e - 1.0) > tol_mean) fail_msg("%s: image mean off by %.4f", what, sum_r / sum_e - 1.0);
}

/* Point light: E = I cos θ / d², L = ρ/π E. One exact shadow ray per sample: only the pixel
 * integration (64 stratified positions vs a 12 x 12 grid) differs. */
static void test_direct_point_light_floor(void **state)
{
    pm_scene_desc d = floor_scene(48, 48);
    floor_light L = {0, {0.3, 2.0, -0.2}, 10.0, 0, 0, 0, 0, 0, 0};
    ts_add_point_light(&d, f3(0.3f, 2.0f, -0.2f), f3s(10.0f));
    pm_scene *s = rf_build(&d);
    pm_render_job job;
    render_opts o = {"direct", 64, 1, 4, 0, 1, 0, NULL};
    render(s, &o, &job);
    compare_floor(s, &job.film, &L, 5e-3, 1e-3, "point light on floor");
    pm_film_free(&job.film);
    pm_scene_free(s);
}

/* Small rectangle light facing down (0.4 x 0.3 at height 1.5, radiance 5): exact form
 * factor, rendered with 64 spp x 4 shadow rays. Per-pixel error is light-sampling noise plus
 * pixel-integration noise, which is largest near the horizon where one pixel spans a long
 * stretch of floor (radiance ∝ 1/d⁴ there): a few percent; the image mean is tight. */
static void test_direct_area_light_floor(void **state)
{
    pm_scene_desc d = floor_scene(48, 48);
    floor_light L = {1, {0, 0, 0}, 0, -0.1, 0.3, -0.5, -0.2, 1.5, 5.0};
    /* Facing down: e1 × e2 = x̂ × ẑ = -ŷ. */
    ts_add_area_light(&d, f3(-0.1f, 1.5f, -0.5f), f3(0.4f, 0, 0), f3(0, 0, 0.3f), f3s(5.0f));
    pm_scene *s = rf_build(&d);
    pm_render_job job;
    render_opts o = {"direct", 64, 1, 4, 0, 4, 0, NULL};
    render(s, &o, &job);
    compare_floor(s, &job.film, &L, 0.05, 3e-3, "area light on floor");
    pm_film_free(&job.film);
    pm_scene_free(s);
}

/* ---- determinism ---- */

static void test_determinism_threads_tiles(void **state)
{
    const char *integrators[] = {"direct", "path"};
    pm_scene_desc d;
    ts_cornell_box(&d, 1.0f, f3s(0.0f), 32, 32, 10.0f, true);
    pm_scene *s = rf_build(&d);
    for (int k = 0; k < 2; k++) {
        pm_render_job a, b, c;
        render_opts oa = {integrators[k], 4, 42, 8, 3, 2, 32, g_pool1};
        render_opts ob = {integrators[k], 4, 42, 8, 3, 2, 8, g_pool2};
        render_opts oc = {integrators[k], 4, 42, 8, 3, 2, 5, g_pool2};
        render(s, &oa, &a);
        render(s, &ob, &b);
        render(s, &oc, &c);
        assert_int_equal(a.film.nlayers, b.film.nlayers);
        assert_int_equal(a.film.nlayers, c.film.nlayers);
        size_t bytes = (size_t)a.film.width * a.film.height * 3 * sizeof(float);
        for (int l = 0; l < a.film.nlayers; l++) {
            if (memcmp(a.film.layers[l], b.film.layers[l], bytes) != 0)
                fail_msg("%s: layer %s differs between 1 thread/tile 32 and 2 threads/tile 8", integrators[k], a.film.layer_names[l]);
            if (memcmp(a.film.layers[l], c.film.layers[l], bytes) != 0)
                fail_msg("%s: layer %s differs between tile 32 and tile 5", integrators[k], a.film.layer_names[l]);
        }
        assert_true(image_mean(&a.film, 0) > 0.0);
        printf("  %s: %d layers bit-identical across 1/2 threads and tiles 32/8/5\n", integrators[k], a.film.nlayers);
        pm_film_free(&a.film);
        pm_film_free(&b.film);
        pm_film_free(&c.film);
    }
    pm_scene_free(s);
}

/* ---- the pass loop: adaptive sampling, stop criteria and whole-image passes ---- */

/* A render of `s` with the settings `rs` on `pool`, tile `tile`; the settings must be exactly
 * what they were once the render has resolved them (the render only reads them). */
static void render_passes(const pm_scene *s, const pm_render_settings *rs, pm_pool *pool, int tile, pm_progress *pg,
                          pm_render_job *job)
{
    memset(job, 0, sizeof *job);
    job->scene = s;
    job->settings = *rs;
    job->settings.tile_size = tile;
    job->pool = pool;
    job->progress = pg;
    pm_error err;
    memset(&err, 0, sizeof err);
    if (pm_render_resolve(job, &err) != PM_OK) fail_msg("pm_render_resolve: %s", err.message);
    pm_render_settings resolved = job->settings;
    if (pm_render_run(job, &err) != PM_OK) fail_msg("pm_render_run(%s): %s (%s)", rs->integrator, err.message, err.field);
    if (memcmp(&resolved, &job->settings, sizeof resolved) != 0)
        fail_msg("%s: pm_render_run changed the job's settings (spp %d -> %d)", rs->integrator, resolved.spp, job->settings.spp);
}

static void assert_same_films(const pm_film *a, const pm_film *b, const char *what)
{
    assert_int_equal(a->nlayers, b->nlayers);
    size_t bytes = (size_t)a->width * a->height * 3 * sizeof(float);
    for (int l = 0; l < a->nlayers; l++)
        if (memcmp(a->layers[l], b->layers[l], bytes) != 0)
            fail_msg("%s: layer %s differs between 1 thread/tile 32 and 2 threads/tile 5", what, a->layer_names[l]);
}

/* The adaptive sweep and the error estimate run on the pool: the sample counts, the films and
 * the estimates (hence when target_error stops) are identical for 1 and 2 threads and any
 * tile size; the settings are read-only during the render (stop.max_spp is the cap, not a
 * rewritten render.spp); sppm's passes run in the same loop, with its progress and curve. */
static void test_pass_loop(void **state)
{
    pm_scene_desc d;
    ts_cornell_box(&d, 1.0f, f3s(0.0f), 24, 20, 10.0f, true);
    pm_scene *s = rf_build(&d);
    pm_render_settings rs;
    pm_render_settings_default(&rs);
    snprintf(rs.integrator, sizeof rs.integrator, "path");
    rs.seed = 9;
    rs.spp = 64;
    rs.adaptive.enabled = 1;
    rs.adaptive.min_spp = 4;
    rs.adaptive.step = 4;
    rs.adaptive.threshold = 0.1f;
    for (int metric = 0; metric < 2; metric++) {
        rs.adaptive.metric = metric;
        pm_render_job a, b;
        render_passes(s, &rs, g_pool1, 32, NULL, &a);
        render_passes(s, &rs, g_pool2, 5, NULL, &b);
        assert_same_films(&a.film, &b.film, "adaptive");
        assert_string_equal(a.stats.stop_reason, "adaptive");
        assert_int_equal(a.stats.passes, b.stats.passes);
        assert_true(a.stats.passes > 2);
        assert_true(a.stats.mean_spp < 64.0 && a.stats.spp_done <= 64);
        assert_true(a.stats.est_relmse >= 0.0 && a.stats.est_relmse == b.stats.est_relmse);
        printf("  adaptive (%s): %d passes, mean spp %.1f, identical for 1/2 threads\n", metric ? "relative" : "absolute",
               a.stats.passes, a.stats.mean_spp);
        pm_film_free(&a.film);
        pm_film_free(&b.film);
    }
    rs.adaptive.enabled = 0;
    rs.stop.target_error = 0.15f;
    rs.stop.max_spp = 512;
    rs.stop.pass_spp = 2;
    rs.spp = 3; /* not the cap in stop mode */
    pm_render_job a, b;
    render_passes(s, &rs, g_pool1, 32, NULL, &a);
    render_passes(s, &rs, g_pool2, 5, NULL, &b);
    assert_same_films(&a.film, &b.film, "target_error");
    assert_string_equal(a.stats.stop_reason, "target_error");
    assert_int_equal(a.stats.passes, b.stats.passes);
    assert_true(a.stats.est_rmse == b.stats.est_rmse && a.stats.est_relmse == b.stats.est_relmse);
    assert_true(sqrt(a.stats.est_relmse) <= 0.15 && a.stats.spp_done > 3 && a.stats.spp_done == 2 * a.stats.passes);
    printf("  target_error 0.15: %d passes of 2 spp, identical for 1/2 threads\n", a.stats.passes);
    pm_film_free(&a.film);
    pm_film_free(&b.film);

    memset(&rs.stop, 0, sizeof rs.stop);
    snprintf(rs.integrator, sizeof rs.integrator, "sppm");
    rs.spp = 5;
    rs.sppm.photons_per_pass = 4000;
    pm_progress pa, pb;
    memset(&pa, 0, sizeof pa);
    memset(&pb, 0, sizeof pb);
    render_passes(s, &rs, g_pool1, 32, &pa, &a);
    render_passes(s, &rs, g_pool2, 5, &pb, &b);
    assert_same_films(&a.film, &b.film, "sppm");
    assert_int_equal(a.stats.passes, 5);
    assert_int_equal(a.stats.spp_done, 5);
    assert_int_equal(a.stats.ncurve, 5);
    assert_int_equal(a.stats.curve[4].spp, 5);
    assert_string_equal(a.stats.stop_reason, "spp");
    assert_int_equal(atomic_load(&pa.passes_done), 5);
    assert_int_equal(atomic_load(&pa.passes_total), 5);
    assert_int_equal(atomic_load(&pa.tiles_done), atomic_load(&pa.tiles_total));
    assert_true(a.stats.photons_emitted == 5 * 4000 && image_mean(&a.film, 0) > 0.0);
    printf("  sppm: 5 passes in the pass loop, identical for 1/2 threads\n");
    pm_film_free(&a.film);
    pm_film_free(&b.film);
    pm_scene_free(s);
}

/* ---- scale and translation robustness ---- */

/* relMSE = mean over pixels and channels of (a - b)² / (b² + 0.01). */
static double rel_mse(const pm_film *a, const pm_film *b)
{
    double s = 0.0;
    size_t n = (size_t)a->width * a->height * 3;
    for (size_t i = 0; i < n; i++) {
        double x = a->layers[0][i], y = b->layers[0][i];
        s += (x - y) * (x - y) / (y * y + 0.01);
    }
    return s / (double)n;
}

static void render_cornell(float scale, float3 offset, const char *integrator, pm_render_job *job)
{
    pm_scene_desc d;
    ts_cornell_box(&d, scale, offset, 32, 32, 10.0f, true);
    pm_scene *s = rf_build(&d);
    render_opts o = {integrator, 16, 5, 16, 3, 1, 0, NULL};
    render(s, &o, job); /* fails on any NaN/Inf sample */
    pm_scene_free(s);
}

/* The same box at scales 1e-3 and 1e4 (coordinates and radii multiplied, radiance unchanged)
 * must render the same image at equal spp and seed: relMSE < 1e-3 against scale 1, for both
 * integrators (in practice ~1e-7: the sample paths are the same).
 *
 * Translated by 1e5 the float coordinates themselves lose about 17 bits (ulp(1e5) ≈ 0.008
 * against a 2-unit room), so vertices, hit points and camera rays are quantised and sample
 * paths diverge; the image can then only agree up to noise. For `path` at 16 spp that noise
 * alone is relMSE ≈ 0.3 (two seeds at scale 1; the glass caustics are fireflies), so the bound
 * is applied to `direct`, whose two-seed noise is ≈ 0.04 at 16 spp but whose paths barely
 * diverge: relMSE < 1e-2 (a correct offset gives ~2e-3; an offset that is large against the
 * room shows as a darker image and relMSE ≈ 0.07). The path tracer's figure is reported. */
static void test_scale_robustness(void **state)
{
    const char *integrators[2] = {"path", "direct"};
    const float scales[] = {1e-3f, 1e4f};
    for (int k = 0; k < 2; k++) {
        pm_render_job ref, job;
        render_cornell(1.0f, f3s(0.0f), integrators[k], &ref);
        double mean = image_mean(&ref.film, 0);
        assert_true(mean > 0.01);
        for (int i = 0; i < 2; i++) {
            render_cornell(scales[i], f3s(0.0f), integrators[k], &job);
            double e = rel_mse(&job.film, &ref.film);
            printf("  %s scale %g: relMSE %.3g (mean %.5f vs %.5f)\n", integrators[k], scales[i], e, image_mean(&job.film, 0), mean);
            if (!(e < 1e-3)) fail_msg("%s scale %g: relMSE %.3g >= 1e-3 against scale 1", integrators[k], scales[i], e);
            pm_film_free(&job.film);
        }
        render_cornell(1.0f, f3(1e5f, 1e5f, 1e5f), integrators[k], &job);
        double e = rel_mse(&job.film, &ref.film);
        printf("  %s translated by 1e5: relMSE %.3g (mean %.5f vs %.5f)%s\n", integrators[k], e, image_mean(&job.film, 0), mean,
               k == 0 ? " [reported only: path noise dominates]" : "");
        if (k == 1 && !(e < 1e-2)) fail_msg("direct, translated by 1e5: relMSE %.3g >= 1e-2 (mean %.5f vs %.5f)", e, image_mean(&job.film, 0), mean);
        pm_film_free(&job.film);
        pm_film_free(&ref.film);
    }
}

/* ---- convergence ---- */

static void test_path_convergence(void **state)
{
    pm_scene_desc d;
    /* Diffuse spheres: the glass sphere's caustics are rare fireflies that a 4-64 spp image
     * mostly misses, which would make the error against the reference noise-dominated. */
    ts_cornell_box(&d, 1.0f, f3s(0.0f), 16, 16, 10.0f, false);
    pm_scene *s = rf_build(&d);
    pm_render_job ref;
    render_opts o = {"path", 2048, 999, 16, 3, 1, 0, NULL};
    render(s, &o, &ref);
    const int spps[] = {4, 16, 64};
    double prev = INFINITY, first = 0.0;
    for (int k = 0; k < 3; k++) {
        pm_render_job job;
        render_opts oj = {"path", spps[k], 1, 16, 3, 1, 0, NULL};
        render(s, &oj, &job);
        double se = 0.0;
        size_t n = (size_t)job.film.width * job.film.height * 3;
        for (size_t i = 0; i < n; i++) se += pow(job.film.layers[0][i] - ref.film.layers[0][i], 2.0);
        double rmse = sqrt(se / n);
        printf("  path %3d spp: per-pixel RMSE vs 2048 spp = %.5f\n", spps[k], rmse);
        if (!(rmse < prev)) fail_msg("RMSE at %d spp (%g) not below the previous (%g)", spps[k], rmse, prev);
        if (k == 0) first = rmse;
        prev = rmse;
        pm_film_free(&job.film);
    }
    /* 16x the samples: ideally 4x less error (more with stratification); the reference's own
     * noise (~1/6 of the 64-spp error) still leaves well over 2x. */
    if (!(first / prev > 2.0)) fail_msg("RMSE fell only %.2fx from 4 to 64 spp", first / prev);
    pm_film_free(&ref.film);
    pm_scene_free(s);
}

/* ---- no self-intersection ---- */

static float rnd(uint64_t *ctr) { return pm_hash_unit(0x5e1f, (*ctr)++, 0); }
static float3 rnd_dir(uint64_t *ctr)
{
    pm_float2 u = {rnd(ctr), rnd(ctr)};
    return pm_sample_uniform_sphere(u);
}
static float log_uniform(uint64_t *ctr, float lo, float hi) { return lo * powf(hi / lo, rnd(ctr)); }

enum { NTRIS = 2000, NSPHERES = 150, NDISKS = 100, NCYLS = 100 };
enum { KIND_TRI, KIND_SPHERE, KIND_DISK, KIND_CYL };

typedef struct {
    int kind;
    float3 c, a; /* centre (cylinder: base centre), normal or unit axis */
    float r, h;
} test_prim;

/* Random triangles, spheres, disks and capped cylinders (sizes log-uniform over 3 decades,
 * centres in a 200-unit cube around `offset`); rays aimed at random points on random
 * primitives from origins 0.1 to 10^4 units away (far origins, like a distant camera, stress hit
 * points computed as o + t·d); from each hit, rays spawned with pm_scene_spawn in random directions on both sides
 * (a third of them within ~0.5° of the tangent plane). A ray leaving a flat primitive
 * (triangle, disk, cap) can never hit it again; one leaving a sphere or cylinder side outward
 * can never hit that surface again, and inward it must reach the far side (t ≈ chord), not
 * the start point. */
static void self_intersection(float3 offset, const char *what)
{
    uint64_t ctr = 1;
    pm_scene_desc d;
    memset(&d, 0, sizeof d);
    int m = ts_add_lambert(&d, "grey", 0.5f, 0.5f, 0.5f);
    pm_mesh *mesh = calloc(1, sizeof *mesh);
    assert_non_null(mesh);
    mesh->nverts = 3 * NTRIS;
    mesh->ntris = NTRIS;
    mesh->p = malloc(sizeof(float3) * 3 * NTRIS);
    mesh->idx = malloc(sizeof(uint32_t) * 3 * NTRIS);
    assert_true(mesh->p && mesh->idx);
    for (int t = 0; t < NTRIS; t++) {
        float3 c = f3_add(offset, f3((rnd(&ctr) - 0.5f) * 200, (rnd(&ctr) - 0.5f) * 200, (rnd(&ctr) - 0.5f) * 200));
        float size = log_uniform(&ctr, 0.01f, 10.0f);
        for (int v = 0; v < 3; v++) {
            mesh->p[3 * t + v] = f3_add(c, f3_scale(rnd_dir(&ctr), size));
            mesh->idx[3 * t + v] = (uint32_t)(3 * t + v);
        }
    }
    float3 *tri = malloc(sizeof(float3) * 3 * NTRIS); /* to aim at */
    assert_non_null(tri);
    memcpy(tri, mesh->p, sizeof(float3) * 3 * NTRIS);
    ts_add_mesh(&d, mesh, m);
    /* Analytic shapes: shape index 1 + i. */
    enum { NANA = NSPHERES + NDISKS + NCYLS };
    static test_prim prim[NANA];
    for (int i = 0; i < NANA; i++) {
        test_prim *q = &prim[i];
        q->kind = i < NSPHERES ? KIND_SPHERE : (i < NSPHERES + NDISKS ? KIND_DISK : KIND_CYL);
        q->c = f3_add(offset, f3((rnd(&ctr) - 0.5f) * 200, (rnd(&ctr) - 0.5f) * 200, (rnd(&ctr) - 0.5f) * 200));
        q->a = rnd_dir(&ctr);
        q->r = log_uniform(&ctr, 0.01f, 10.0f);
        q->h = q->r * log_uniform(&ctr, 0.2f, 5.0f);
        if (q->kind == KIND_SPHERE) ts_add_sphere(&d, q->c, q->r, m);
        else if (q->kind == KIND_DISK) ts_add_disk(&d, q->c, q->a, q->r, m);
        else ts_add_cylinder(&d, q->c, f3_madd(q->c, q->a, q->h), q->r, 1, m);
    }
    ts_set_camera(&d, f3_add(offset, f3(0, 0, 300)), offset, f3(0, 1, 0), 40.0f, 8, 8);
    pm_scene *s = rf_build(&d);
    assert_int_equal(pm_scene_nshapes(s), 1 + NANA);

    int hits = 0, spawned = 0, self_hits[4] = {0, 0, 0, 0}, tested[4] = {0, 0, 0, 0};
    for (int trial = 0; trial < 12000; trial++) {
        float3 target;
        int pick = trial % 4;
        if (pick == KIND_TRI) {
            int t = (int)(rnd(&ctr) * NTRIS) % NTRIS;
            pm_float2 b = pm_sample_triangle((pm_float2){rnd(&ctr), rnd(&ctr)});
            float3 a = tri[3 * t], bb = tri[3 * t + 1], cc = tri[3 * t + 2];
            target = f3_add(f3_add(f3_scale(a, b.u), f3_scale(bb, b.v)), f3_scale(cc, 1.0f - b.u - b.v));
        } else {
            int lo = pick == KIND_SPHERE ? 0 : (pick == KIND_DISK ? NSPHERES : NSPHERES + NDISKS);
            int n = pick == KIND_SPHERE ? NSPHERES : (pick == KIND_DISK ? NDISKS : NCYLS);
            const test_prim *q = &prim[lo + (int)(rnd(&ctr) * n) % n];
            pm_frame f = pm_frame_from_normal(q->a);
            if (q->kind == KIND_SPHERE) target = f3_madd(q->c, rnd_dir(&ctr), q->r);
            else {
                float phi = 2.0f * PM_PI * rnd(&ctr), rr = q->r;
                float h = 0.0f;
                if (q->kind == KIND_DISK) rr *= sqrtf(rnd(&ctr));
                else h = q->h * rnd(&ctr);
                target = f3_add(f3_madd(q->c, q->a, h), pm_frame_to_world(&f, f3(rr * cosf(phi), rr * sinf(phi), 0.0f)));
            }
        }
        float3 o = f3_madd(target, rnd_dir(&ctr), log_uniform(&ctr, 0.1f, 10000.0f));
        float3 dir = f3_norm(f3_sub(target, o));
        pm_hit hit;
        if (!pm_scene_intersect(s, o, dir, INFINITY, &hit)) continue;
        hits++;
        const test_prim *q = hit.shape >= 1 ? &prim[hit.shape - 1] : NULL;
        int kind = q ? q->kind : KIND_TRI;
        for (int k = 0; k < 6; k++) {
            float3 w = rnd_dir(&ctr);
            if (k % 3 == 2) { /* near-grazing: tilt a tangent direction by < 0.5° */
                pm_frame f = pm_frame_from_normal(hit.ng);
                float phi = 2.0f * PM_PI * rnd(&ctr), z = (rnd(&ctr) - 0.5f) * 0.017f;
                float r = sqrtf(1.0f - z * z);
                w = pm_frame_to_world(&f, f3(r * cosf(phi), r * sinf(phi), z));
            }
            float cosw = f3_dot(w, hit.ng);
            if (cosw == 0.0f) continue;
            float3 so = pm_scene_spawn(s, &hit, w);
            pm_hit h2;
            spawned++;
            tested[kind]++;
            if (!pm_scene_intersect(s, so, w, INFINITY, &h2)) continue;
            if (h2.shape != hit.shape || h2.prim != hit.prim) continue;
            /* Flat primitives and caps: any re-hit is a self-hit. Curved: outward any re-hit;
             * inward a hit short of half the chord. */
            bool curved = kind == KIND_SPHERE || (kind == KIND_CYL && hit.prim == 0);
            bool self = !curved || cosw > 0.0f;
            if (curved && cosw < 0.0f) {
                float chord;
                if (kind == KIND_SPHERE) chord = 2.0f * q->r * fabsf(cosw);
                else {
                    float wa = f3_dot(w, q->a);
                    chord = 2.0f * q->r * fabsf(cosw) / fmaxf(1e-12f, 1.0f - wa * wa);
                }
                self = h2.t < 0.5f * chord;
            }
            if (self) {
                if (self_hits[0] + self_hits[1] + self_hits[2] + self_hits[3] < 5)
                    printf("    self-hit: kind %d shape %d prim %d |p| %.4g r %.3g cos %.3g t %.3g eps %.3g\n", kind, hit.shape,
                           hit.prim, f3_maxc(f3_abs(hit.p)), q ? q->r : 0.0f, cosw, h2.t, pm_scene_eps(s, hit.p));
                self_hits[kind]++;
            }
        }
    }
    int total = self_hits[0] + self_hits[1] + self_hits[2] + self_hits[3];
    printf("  %s: %d hits, %d spawned rays (tri %d, sphere %d, disk %d, cylinder %d), self-intersections: "
           "tri %d, sphere %d, disk %d, cylinder %d\n",
           what, hits, spawned, tested[0], tested[1], tested[2], tested[3], self_hits[0], self_hits[1], self_hits[2],
           self_hits[3]);
    assert_true(hits > 6000);
    if (total) fail_msg("%s: %d of %d spawned rays re-hit their own primitive", what, total, spawned);
    free(tri);
    pm_scene_free(s);
}
static void test_no_self_intersection(void **state)
{
    self_intersection(f3s(0.0f), "around the origin");
    self_intersection(f3(3000.0f, -1500.0f, 800.0f), "offset by ~3e3");
}

/* Camera conventions the analytic tests rely on. */
static void test_camera_conventions(void **state)
{
    pm_camera_desc cd = {f3(0, 1, 3), f3(0, 0, 0), f3(0, 1, 0), 50.0f, 0.0f, 0.0f};
    pm_camera cam;
    pm_error err;
    assert_int_equal(pm_camera_init(&cam, &cd, 48, 32, &err), PM_OK);
    float3 o, dir, fwd = f3_norm(f3(0, -1, -3));
    pm_camera_ray(&cam, 24.0f, 16.0f, (pm_float2){0.5f, 0.5f}, &o, &dir);
    assert_true(f3_len(f3_sub(dir, fwd)) < 1e-5f);
    assert_true(f3_len(f3_sub(o, cd.position)) < 1e-6f);
    pm_camera_ray(&cam, 24.0f, 0.0f, (pm_float2){0.5f, 0.5f}, &o, &dir); /* top edge: 25° up */
    assert_true(fabsf(acosf(f3_dot(dir, fwd)) - 25.0f * PM_PI / 180.0f) < 1e-4f);
    assert_true(dir.y > fwd.y);
    pm_camera_ray(&cam, 48.0f, 16.0f, (pm_float2){0.5f, 0.5f}, &o, &dir); /* right edge: +x */
    assert_true(dir.x > 0.0f);
    cd.look_at = cd.position;
    assert_int_equal(pm_camera_init(&cam, &cd, 48, 32, &err), PM_ERR_INVALID);
}

/* ---- hooks for the daemon: curve publication, phase notification, shared film ---- */

typedef struct {
    int calls, last_ncurve, cancel_after;
    pm_progress *progress;
    int phases[8], nphases;
} hook_log;

static void on_pass_hook(void *ctx, const pm_render_job *job)
{
    hook_log *h = ctx;
    h->calls++;
    h->last_ncurve = job->stats.ncurve;
    if (job->stats.ncurve != h->calls) fail_msg("on_pass call %d sees %d curve points", h->calls, job->stats.ncurve);
    if (h->cancel_after && h->calls == h->cancel_after) atomic_store(&h->progress->cancel, 1);
}

static void on_phase_hook(void *ctx)
{
    hook_log *h = ctx;
    if (h->nphases < 8) h->phases[h->nphases++] = atomic_load(&h->progress->phase);
}

static pm_status hooked_render(const pm_scene *s, hook_log *h, int keep_film, int cancel_after, pm_render_job *job,
                               pm_progress *pg)
{
    memset(job, 0, sizeof *job);
    memset(pg, 0, sizeof *pg);
    memset(h, 0, sizeof *h);
    h->progress = pg;
    h->cancel_after = cancel_after;
    pg->on_phase = on_phase_hook;
    pg->on_phase_ctx = h;
    job->scene = s;
    pm_render_settings_default(&job->settings);
    snprintf(job->settings.integrator, sizeof job->settings.integrator, "direct");
    job->settings.seed = 3;
    /* four passes of one sample: a target error that is never reached, capped at 4 spp */
    job->settings.stop.target_error = 1e-12f;
    job->settings.stop.pass_spp = 1;
    job->settings.stop.max_spp = 4;
    job->pool = g_pool2;
    job->progress = pg;
    job->on_pass = on_pass_hook;
    job->on_pass_ctx = h;
    job->keep_film = keep_film;
    pm_error err;
    memset(&err, 0, sizeof err);
    return pm_render_run(job, &err);
}

/* A job keeps PM_MAX_DECISIONS decisions; past that the last one kept says how many were not,
 * (render_meta.c asserts at compile time that the metadata has room for all of them). */
static void test_decisions_overflow_said(void **state)
{
    (void)state;
    pm_render_stats st;
    memset(&st, 0, sizeof st);
    for (int i = 0; i < PM_MAX_DECISIONS - 1; i++) pm_stats_decide(&st, "decision %d", i);
    assert_int_equal(st.ndecisions, PM_MAX_DECISIONS - 1);
    pm_stats_decide(&st, "the last that fits");
    assert_string_equal(st.decisions[PM_MAX_DECISIONS - 1], "the last that fits");
    for (int i = 0; i < 3; i++) pm_stats_decide(&st, "late %d", i);
    assert_int_equal(st.ndecisions, PM_MAX_DECISIONS);
    assert_int_equal(st.decisions_dropped, 3);
    char want[160];
    snprintf(want, sizeof want, "(4 more decisions not kept: a job keeps at most %d)", PM_MAX_DECISIONS);
    assert_string_equal(st.decisions[PM_MAX_DECISIONS - 1], want);
    snprintf(want, sizeof want, "decision %d", PM_MAX_DECISIONS - 2);
    assert_string_equal(st.decisions[PM_MAX_DECISIONS - 2], want);
}

static void test_render_hooks(void **state)
{
    pm_scene_desc d;
    ts_cornell_box(&d, 1.0f, f3s(0.0f), 24, 24, 10.0f, true);
    pm_scene *s = rf_build(&d);
    pm_render_job job;
    pm_progress pg;
    hook_log h;
    assert_int_equal(hooked_render(s, &h, 0, 0, &job, &pg), PM_OK);
    /* one call per pass, each after its point was appended */
    assert_int_equal(h.calls, 4);
    assert_int_equal(job.stats.passes, 4);
    assert_int_equal(h.last_ncurve, 4);
    /* every phase change was announced, in order, ending with done */
    assert_true(h.nphases >= 2);
    assert_int_equal(h.phases[h.nphases - 2], PM_PHASE_RENDERING);
    assert_int_equal(h.phases[h.nphases - 1], PM_PHASE_DONE);
    /* the shared copy is the film, bit for bit */
    size_t n = (size_t)job.film.width * job.film.height * 3;
    float *copy = malloc(n * sizeof *copy);
    assert_non_null(copy);
    pm_film_copy_layer_shared(&job.film, 0, copy);
    assert_memory_equal(copy, job.film.layers[0], n * sizeof *copy);
    free(copy);
    pm_film_free(&job.film);

    /* cancelled (by the hook) after the first pass: the film survives with keep_film and is
     * freed by the run without it */
    for (int keep = 0; keep <= 1; keep++) {
        assert_int_equal(hooked_render(s, &h, keep, 1, &job, &pg), PM_ERR_CANCELLED);
        assert_int_equal(h.calls, 1);
        if (keep) assert_non_null(job.film.layers[0]);
        else assert_null(job.film.layers[0]);
        pm_film_free(&job.film);
    }
    pm_scene_free(s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_camera_conventions),
        cmocka_unit_test(test_furnace_sphere_point_light),
        cmocka_unit_test(test_furnace_box_emission),
        cmocka_unit_test(test_direct_point_light_floor),
        cmocka_unit_test(test_direct_area_light_floor),
        cmocka_unit_test(test_determinism_threads_tiles),
        cmocka_unit_test(test_pass_loop),
        cmocka_unit_test(test_scale_robustness),
        cmocka_unit_test(test_path_convergence),
        cmocka_unit_test(test_no_self_intersection),
        cmocka_unit_test(test_render_hooks),
        cmocka_unit_test(test_decisions_overflow_said),
    };
    return cmocka_run_group_tests(tests, rf_setup, rf_teardown);
}
