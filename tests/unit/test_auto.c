/* test_auto.c — the `auto` integrator (core/integrators/auto*.c), the default when a job names
 * none. Choices where the answer follows from the scene's structure:
 *  - a diffuse plane under a point light: all its light is direct (a plane cannot light
 *    itself), which path's next-event estimation samples exactly; path, with or without a
 *    budget;
 *  - a diffuse Cornell box with its light in view: the light's rim (anti-aliasing noise that
 *    only camera samples reduce, outside the centred pilot window) makes path the better
 *    choice over the whole image; the rim probe finds it, and finds none where no light is
 *    in view (gap);
 *  - an open diffuse scene under a big light (no specular surface; almost all light and noise
 *    direct, which photon maps do not replace) gets path, with the photon pilots ruled out;
 *  - a closed room lit only through a door gap (bench-real/gap: the light is invisible from
 *    the room, so path tracing's next-event estimation never finds it from the room) gets a
 *    photon method; so does a caustic scene (cornell-refraction), and bench glass at 5 s
 *    photonmap (a gain the old, stricter rule did not accept);
 *  - lights with no power: path, no pilot;
 *  - under a budget photonmap is modelled as it will run, progressive (its prediction is in
 *    the decision as "photonmap (progressive)"), without one with one set of maps;
 * and the pilot's counted work stays under its cap (5% of the budget's nominal work at 2e6 rays/s, or of the
 * path job's work without a budget, at most 4e5 rays); a job too small for a pilot gets path at
 * zero cost; the choice and the numbers behind it do not depend on the thread count (nor on
 * the band of a farm split); progressive photonmap's eye chains are counted on their own
 * (against a closed form) for their price, and the rim probe's delta share is exact. Only
 * pm_render_resolve runs (it makes the choice); rendering the chosen integrator is tested
 * elsewhere. The choice rule's statistics: a candidate equal to path in truth, whose and
 * path's predictions scatter lognormally by their stated uncertainties, is picked at the
 * normal tail's rate of AUTO_Z sigma (2.3%), and a true 2.5x gain at the bench glass pilot's
 * uncertainties (39% and 20%) is picked most of the time; two halves of a window with the
 * same noise are called different at about the two-sided tail's rate, one with a few pixels
 * of 300x noise always. Run from the repository root (or set PM_SOURCE_DIR). */
#include <limits.h>
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#include "pm_proto.h"
#include "pm_render.h"
#include "pm_rng.h"
#include "integrators/auto_internal.h"
#include "render_fixture.h"

/* An open diffuse scene: a dark 40 x 40 floor and a box under a 6 x 6 light 2 units up. */
static const char OPEN_SCENE[] =
    "{\"camera\": {\"position\": [0, 3, -6], \"look_at\": [0, 0, 0], \"up\": [0, 1, 0], \"fov_y_deg\": 45},"
    " \"image\": {\"width\": 96, \"height\": 96},"
    " \"materials\": {\"grey\": {\"type\": \"lambert\", \"albedo\": [0.25, 0.25, 0.25]}},"
    " \"shapes\": [{\"type\": \"quad\", \"origin\": [-20, 0, -20], \"edge1\": [0, 0, 40], \"edge2\": [40, 0, 0], \"material\": \"grey\"},"
    "  {\"type\": \"sphere\", \"center\": [0, 0.5, 0], \"radius\": 0.5, \"material\": \"grey\"}],"
    " \"lights\": [{\"type\": \"area\", \"shape\": {\"type\": \"quad\", \"origin\": [-3, 2, -3], \"edge1\": [6, 0, 0], \"edge2\": [0, 0, 6]},"
    "  \"radiance\": [3, 3, 3]}],"
    " \"render\": {\"spp\": 16, \"seed\": 1}}";

/* A 20 x 20 diffuse plane under a point light 3 units above it, seen from above. */
static const char PLANE_POINT_SCENE[] =
    "{\"camera\": {\"position\": [0, 6, -6], \"look_at\": [0, 0, 0], \"up\": [0, 1, 0], \"fov_y_deg\": 40},"
    " \"image\": {\"width\": 96, \"height\": 96},"
    " \"materials\": {\"white\": {\"type\": \"lambert\", \"albedo\": [0.8, 0.8, 0.8]}},"
    " \"shapes\": [{\"type\": \"quad\", \"origin\": [-10, 0, -10], \"edge1\": [0, 0, 20], \"edge2\": [20, 0, 0], \"material\": \"white\"}],"
    " \"lights\": [{\"type\": \"point\", \"position\": [0, 3, 0], \"intensity\": [50, 50, 50]}],"
    " \"render\": {\"spp\": 16, \"seed\": 1}}";

static pm_scene *parse(const char *text, const char *dir, pm_render_settings *rs)
{
    pm_error err = {0};
    pm_scene_desc d;
    if (pm_proto_parse_scene(text, strlen(text), dir, &d, rs, &err) != PM_OK) fail_msg("parse: %s (%s)", err.message, err.field);
    pm_scene *s = NULL;
    if (pm_scene_build(&d, &s, &err) != PM_OK) fail_msg("build: %s", err.message);
    pm_scene_desc_free(&d);
    return s;
}

static pm_scene *load(const char *rel, pm_render_settings *rs)
{
    const char *root = getenv("PM_SOURCE_DIR") ? getenv("PM_SOURCE_DIR") : ".";
    char path[PATH_MAX], dir[PATH_MAX];
    snprintf(path, sizeof path, "%s/%s", root, rel);
    snprintf(dir, sizeof dir, "%s", path);
    char *slash = strrchr(dir, '/');
    if (slash) *slash = '\0';
    char *text = NULL;
    pm_error err = {0};
    if (pm_read_file(path, &text, NULL, 64 << 20, &err) != PM_OK) fail_msg("cannot read %s: %s", path, err.message);
    pm_scene *s = parse(text, dir, rs);
    free(text);
    return s;
}

static const char *decision(const pm_render_job *job, const char *prefix)
{
    for (int i = 0; i < job->stats.ndecisions; i++)
        if (strncmp(job->stats.decisions[i], prefix, strlen(prefix)) == 0) return job->stats.decisions[i];
    return NULL;
}

typedef struct {
    char integrator[32];
    char chose[200];  /* the "auto: chose" decision */
    char work[200];   /* the "auto: pilot work" decision */
    double spent, cap;
    long rim_cand, rim_px; /* the emitter-rim probe's candidate and rim pixels (-1: no probe) */
} choice;

/* a farm band for choose() (render.split.index/count; count 0: the whole image) */
static int g_split_index, g_split_count;

/* Resolve the scene's job (a file, or inline text if rel starts with '{') with the default
 * integrator; budget 0 = none; spp, w > 0 override the scene's. */
static void choose(const char *rel, pm_pool *pool, float budget, int spp, int w, choice *out)
{
    pm_render_job job;
    memset(&job, 0, sizeof job);
    if (rel[0] == '{') {
        char text[4096];
        snprintf(text, sizeof text, "%s", rel);
        if (w > 0) { /* the image object of the inline scene */
            char *p = strstr(text, "\"width\": 96, \"height\": 96");
            if (p) {
                char tail[4096];
                snprintf(tail, sizeof tail, "%s", p + strlen("\"width\": 96, \"height\": 96"));
                snprintf(p, sizeof text - (size_t)(p - text), "\"width\": %d, \"height\": %d%s", w, w, tail);
            }
        }
        job.scene = parse(text, ".", &job.settings);
    } else {
        job.scene = load(rel, &job.settings);
        /* the bench scenes name path: the job asks for the default instead */
        pm_render_settings def;
        pm_render_settings_default(&def);
        snprintf(job.settings.integrator, sizeof job.settings.integrator, "%s", def.integrator);
    }
    assert_string_equal(job.settings.integrator, "auto");
    job.settings.stop.max_seconds = budget;
    if (spp > 0) job.settings.spp = spp;
    job.settings.split_index = g_split_index, job.settings.split_count = g_split_count;
    job.pool = pool;
    job.reserve_s = -1.0;
    pm_error err = {0};
    if (pm_render_resolve(&job, &err) != PM_OK) fail_msg("resolve %s: %s", rel, err.message);
    const char *d = decision(&job, "auto: chose ");
    const char *wk = decision(&job, "auto: pilot work ");
    if (!d || !wk) fail_msg("%.40s: no \"auto: chose\" / \"auto: pilot work\" decision", rel);
    snprintf(out->integrator, sizeof out->integrator, "%s", job.settings.integrator);
    snprintf(out->chose, sizeof out->chose, "%s", d);
    snprintf(out->work, sizeof out->work, "%s", wk);
    if (sscanf(wk, "auto: pilot work %lf rays of a cap of %lf", &out->spent, &out->cap) != 2) fail_msg("unparsable: %s", wk);
    const char *rim = decision(&job, "auto: emitter rim probe (grid ");
    out->rim_cand = out->rim_px = -1;
    if (rim && sscanf(rim, "auto: emitter rim probe (grid %*d px): %ld candidate pixels, %ld rim pixels", &out->rim_cand, &out->rim_px) != 2)
        fail_msg("unparsable: %s", rim);
    print_message("%.40s (budget %g): %s\n    %s\n", rel, budget, d, wk);
    if (getenv("AUTO_VERBOSE")) /* every decision of the pilot */
        for (int i = 0; i < job.stats.ndecisions; i++)
            if (strncmp(job.stats.decisions[i], "auto: ", 6) == 0) print_message("      %s\n", job.stats.decisions[i]);
    /* the choice names an integrator that renders, never auto itself */
    assert_true(strcmp(out->integrator, "path") == 0 || strcmp(out->integrator, "photonmap") == 0 ||
                strcmp(out->integrator, "sppm") == 0);
    assert_non_null(strstr(d, out->integrator));
    assert_true(out->spent <= out->cap);
    pm_scene_free((pm_scene *)job.scene);
}

static void test_open_diffuse_big_light_picks_path(void **state)
{
    choice c;
    choose(OPEN_SCENE, g_pool2, 5.0f, 0, 0, &c);
    assert_string_equal(c.integrator, "path");
    /* by the structural rule, without paying for photon pilots */
    assert_non_null(strstr(c.chose, "direct light dominates"));
}

static void test_plane_point_light_picks_path(void **state)
{
    static const float budgets[] = {5.0f, 20.0f, 0.0f};
    for (int i = 0; i < 3; i++) {
        choice c;
        choose(PLANE_POINT_SCENE, g_pool2, budgets[i], 0, 0, &c);
        assert_string_equal(c.integrator, "path");
        assert_true(c.spent <= c.cap);
    }
}

/* Under a budget the photonmap candidate is progressive photonmap (what photonmap runs as
 * there) and gets a prediction, not a bias rule's veto; without one it has one set of maps. */
static void test_progressive_is_modelled_under_budget(void **state)
{
    choice c;
    choose("scenes/bench-real/gap.json", g_pool2, 20.0f, 0, 0, &c);
    const char *p = strstr(c.chose, "photonmap (progressive) ");
    assert_non_null(p);
    double pred = -1.0;
    if (sscanf(p, "photonmap (progressive) %lf", &pred) != 1) fail_msg("no progressive prediction: %s", c.chose);
    assert_true(pred > 0.0 && pred < 1e3);
    choose("scenes/bench-real/gap.json", g_pool2, 0.0f, 64, 0, &c);
    assert_null(strstr(c.chose, "photonmap (progressive)"));
}

static void test_gap_picks_photon_method(void **state)
{
    choice c;
    choose("scenes/bench-real/gap.json", g_pool2, 5.0f, 0, 0, &c);
    if (strcmp(c.integrator, "sppm") != 0 && strcmp(c.integrator, "photonmap") != 0) fail_msg("chose %s: %s", c.integrator, c.chose);
    /* the prediction says why: path's error is the largest */
    assert_non_null(strstr(c.chose, "predicted rel. error"));
}

/* At 20 s: at 5 s (4 nominal path samples against 2 sppm passes) the anti-aliasing noise of
 * the visible light's rim, which only camera samples reduce, is most of both methods' error. */
static void test_caustic_picks_photon_method(void **state)
{
    choice c;
    choose("scenes/cornell-refraction.json", g_pool2, 20.0f, 0, 0, &c);
    if (strcmp(c.integrator, "photonmap") != 0 && strcmp(c.integrator, "sppm") != 0) fail_msg("chose %s: %s", c.integrator, c.chose);
}

/* Bench glass at 5 s (seed 1): progressive photonmap is predicted 2.5x below path (0.40 ±39%
 * against 1.02 ±20%) and measured 1.9-2.1x below it on the idle bench; the old rule, two 2-sigma
 * bounds that must not overlap, kept path (0.814 against 0.761). The significance test of the
 * gain takes photonmap. */
static void test_glass_gain_picks_photonmap(void **state)
{
    choice c;
    choose("scenes/bench-real/glass.json", g_pool2, 5.0f, 0, 0, &c);
    if (strcmp(c.integrator, "photonmap") != 0) fail_msg("chose %s: %s", c.integrator, c.chose);
}

static void test_black_lights_path(void **state)
{
    char text[4096];
    snprintf(text, sizeof text, "%s", OPEN_SCENE);
    char *p = strstr(text, "\"radiance\": [3, 3, 3]");
    assert_non_null(p);
    memcpy(p, "\"radiance\": [0, 0, 0]", strlen("\"radiance\": [0, 0, 0]"));
    choice c;
    choose(text, g_pool2, 5.0f, 0, 0, &c);
    assert_string_equal(c.integrator, "path");
    assert_non_null(strstr(c.chose, "no power"));
    assert_true(c.spent == 0.0);
}

/* A diffuse Cornell box whose ceiling light is in the frame, outside the centred pilot window:
 * on the window sppm is the quieter method (its 2 or 9 passes against path's 4 or 16 samples,
 * measured at fixed work: 0.69x path's RMSE without the light's pixels), but the light's rim
 * pixels have anti-aliasing noise that falls only with camera samples (stratified: faster than
 * 1/N), and with them the whole image's RMSE is 1.54x path's (docs/BENCHMARKS.md, auto). The
 * rim probe must find the rim, predict sppm above path, and choose path; the old model, which
 * saw only the window, chose sppm at both budgets. The gap scene's light is not in view: no rim. */
static void test_visible_light_rim_counts(void **state)
{
    static const float budgets[] = {5.0f, 20.0f};
    for (int i = 0; i < 2; i++) {
        choice c;
        choose("scenes/cornell-diffuse.json", g_pool2, budgets[i], 0, 0, &c);
        assert_string_equal(c.integrator, "path");
        const char *p = strstr(c.chose, ": path "), *q = strstr(c.chose, ", sppm ");
        double pp = 0.0, ps = 0.0;
        if (!p || !q || sscanf(p, ": path %lf", &pp) != 1 || sscanf(q, ", sppm %lf", &ps) != 1) fail_msg("no predictions: %s", c.chose);
        assert_true(ps > pp);
        assert_true(c.rim_px > 0);
    }
    choice g;
    choose("scenes/bench-real/gap.json", g_pool2, 5.0f, 0, 0, &g);
    assert_int_equal(g.rim_px, 0);
    assert_true(g.rim_cand == 0);
}

/* The rim probe against its closed form: a light of radiance 4 fills the view right of an edge
 * through the middle of pixel column 33 (64x64, nothing else in view). Every pixel of that column
 * is half covered: one sample sees 4 or 0, so its squared error against the pixel's value 2 is
 * exactly 4 per channel, and the image's rim MSE at 1 sample is 64 * 4 / 64² = 1/16, with both
 * samplers. Two samples of an aligned (0,2)-sequence block fall one in each half of the pixel:
 * no error left but the leave-out reference's (the per-pass sampler at 2, path's, which
 * interleaves two streams, at 4; at 2 its samples are independent: half). No other pixel is
 * part of the rim; the probe casts only the rays it counts, within its share. */
static void test_rim_probe_half_covered_column(void **state)
{
    /* film x = 33.5 is world x = -5 tan(22.5°) (2·33.5/64 − 1) on the plane z = 0 */
    const double edge = -5.0 * 0.41421356237 * (67.0 / 64.0 - 1.0);
    char text[2048];
    snprintf(text, sizeof text,
             "{\"camera\": {\"position\": [0, 0, -5], \"look_at\": [0, 0, 0], \"up\": [0, 1, 0], \"fov_y_deg\": 45},"
             " \"image\": {\"width\": 64, \"height\": 64},"
             " \"materials\": {\"grey\": {\"type\": \"lambert\", \"albedo\": [0.5, 0.5, 0.5]}},"
             " \"shapes\": [{\"type\": \"sphere\", \"center\": [0, 0, -50], \"radius\": 0.1, \"material\": \"grey\"}],"
             " \"lights\": [{\"type\": \"area\", \"shape\": {\"type\": \"quad\", \"origin\": [-100, -100, 0], \"edge1\": [0, 200, 0],"
             " \"edge2\": [%.9g, 0, 0]}, \"radiance\": [4, 4, 4]}],"
             " \"render\": {\"spp\": 16, \"seed\": 1}}",
             100.0 + edge);
    pm_render_job job;
    memset(&job, 0, sizeof job);
    job.scene = parse(text, ".", &job.settings);
    job.pool = g_pool1;
    pm_error err = {0};
    auto_rim r;
    if (auto_rim_probe(&job, 1.0, 1e5, &r, &err) != PM_OK) fail_msg("rim probe: %s", err.message);
    assert_true(r.ran);
    assert_int_equal((int)r.n, 64);
    for (size_t i = 0; i < r.n; i++) assert_int_equal(r.px[i].x, 33);
    assert_true(r.work > 0.0 && r.work <= 1e5);
    for (int kind = 0; kind < 2; kind++) {
        double m1 = auto_rim_mse(&r, kind, 0, 0, 64, 64, 1.0), m2 = auto_rim_mse(&r, kind, 0, 0, 64, 64, 2.0),
               m4 = auto_rim_mse(&r, kind, 0, 0, 64, 64, 4.0);
        print_message("rim kind %d: MSE at 1 sample %.5g (1/16 = 0.0625), at 2 %.3g, at 4 %.3g\n", kind, m1, m2, m4);
        /* the leave-out reference (the pixel's other samples, of the same stratified streams, so
         * anti-correlated with the one left out) adds a little: at most 10% */
        assert_true(m1 > 0.0625 * 0.99 && m1 < 0.0625 * 1.10);
        if (kind == AUTO_RIM_PATH) {
            /* path's sampler interleaves two streams: its 2 samples are independent (half the
             * error), its 4 are 2 + 2 stratified */
            assert_true(m2 > 0.4 * m1 && m2 < 0.7 * m1);
            assert_true(m4 < 0.1 * m1);
        } else {
            assert_true(m2 < 0.1 * m1);
        }
        assert_true(auto_rim_mse(&r, kind, 34, 0, 64, 64, 1.0) == 0.0);
        /* the column's own MSE, over a region of it alone: 4 */
        double col = auto_rim_mse(&r, kind, 33, 0, 34, 64, 1.0);
        assert_true(col > 4.0 * 0.99 && col < 4.0 * 1.10);
    }
    auto_rim_free(&r);
    pm_scene_free((pm_scene *)job.scene);
}

/* The cap: 5% of the budget at the nominal AUTO_RAYS_PER_S (2e6 rays/s); without a budget 5% of the path job's
 * work and at most 4e5 rays; a 16x16 1-spp job is too small for any pilot. */
static void test_pilot_cost_under_cap(void **state)
{
    /* every photon candidate's pilot on scenes with and without specular surfaces */
    static const char *const scenes[] = {"scenes/cornell-specular.json", "scenes/bench-real/glass.json", "scenes/bench-real/floor.json",
                                         "scenes/cornell-diffuse.json"};
    for (int s = 0; s < 4; s++)
        for (int i = 0; i < 2; i++) {
            static const float bb[] = {5.0f, 20.0f};
            choice c;
            choose(scenes[s], g_pool2, bb[i], 0, 0, &c);
            assert_float_equal(c.cap, 0.05 * AUTO_RAYS_PER_S * bb[i], 1.0);
            assert_true(c.spent > 0.0 && c.spent <= c.cap);
        }
    static const float budgets[] = {5.0f, 20.0f};
    for (int i = 0; i < 2; i++) {
        choice c;
        choose("scenes/bench-real/gap.json", g_pool2, budgets[i], 0, 0, &c);
        assert_float_equal(c.cap, 0.05 * AUTO_RAYS_PER_S * budgets[i], 1.0);
        assert_true(c.spent > 0.0 && c.spent <= c.cap);
    }
    choice c;
    choose("scenes/bench-real/gap.json", g_pool2, 0.0f, 64, 0, &c);
    assert_true(c.cap <= 4e5 && c.spent <= c.cap);
    /* 128x128 at 64 spp is ~1e6 path samples; 5% of it at >= 1 ray each bounds the cap below */
    assert_true(c.cap >= 0.05 * 128 * 128 * 64 * 1.0 || c.cap == 4e5);
    choose(OPEN_SCENE, g_pool2, 0.0f, 1, 16, &c);
    assert_string_equal(c.integrator, "path");
    assert_non_null(strstr(c.chose, "too small"));
    assert_true(c.spent == 0.0);
}

/* Counted work, not wall time: the same decisions with 1 and 2 threads, budget or not, and for
 * a band of a farm split. */
static void test_choice_independent_of_threads(void **state)
{
    static const float budgets[] = {5.0f, 0.0f};
    for (int i = 0; i < 2; i++) {
        choice a, b;
        choose("scenes/cornell-refraction.json", g_pool1, budgets[i], 0, 0, &a);
        choose("scenes/cornell-refraction.json", g_pool2, budgets[i], 0, 0, &b);
        assert_string_equal(a.integrator, b.integrator);
        assert_string_equal(a.chose, b.chose);
        assert_string_equal(a.work, b.work);
    }
    /* every band of a farm split resolves auto alike (the pilot is of the whole image, and the
     * nominal rate is a constant, never measured): bands of one frame render one method */
    choice w, band;
    choose("scenes/cornell-refraction.json", g_pool2, 5.0f, 0, 0, &w);
    g_split_index = 1, g_split_count = 3;
    choose("scenes/cornell-refraction.json", g_pool1, 5.0f, 0, 0, &band);
    g_split_index = g_split_count = 0;
    assert_string_equal(w.chose, band.chose);
    assert_string_equal(w.work, band.work);
}

/* Progressive photonmap's extra eye chains (eye_split.c) are counted on their own
 * (pm_ray_counts.chain_rays), so auto prices them as plain rays (AUTO_CHAIN_RAY), not at the
 * progressive overhead, and scales them to the image by the rim probe's delta first hits.
 * Closed form: a 64x64 view, its left or right 32 columns a mirror facing the camera (the
 * reflection leaves the scene: a chain is exactly 2 rays, camera to mirror and out), the other
 * 32 a diffuse wall. In the first pass a pixel whose sample 0 met a delta vertex takes
 * PM_MAX_EYE_SPLIT chains, every other pixel one (1 ray, ending on the wall): one pass casts
 * 2048 x 64 x 2 + 2048 x 1 chain rays. The probe's grid sees half the image as delta, all of
 * the mirror's half, none of the wall's. */
static void test_eye_chain_rays_counted(void **state)
{
    static const char scene[] =
        "{\"camera\": {\"position\": [0, 0, -5], \"look_at\": [0, 0, 0], \"up\": [0, 1, 0], \"fov_y_deg\": 45},"
        " \"image\": {\"width\": 64, \"height\": 64},"
        " \"materials\": {\"grey\": {\"type\": \"lambert\", \"albedo\": [0.5, 0.5, 0.5]},"
        "  \"mirror\": {\"type\": \"mirror\", \"reflectance\": [0.9, 0.9, 0.9]}},"
        " \"shapes\": [{\"type\": \"quad\", \"origin\": [-100, -100, 0], \"edge1\": [0, 200, 0], \"edge2\": [100, 0, 0], \"material\": \"mirror\"},"
        "  {\"type\": \"quad\", \"origin\": [0, -100, 0], \"edge1\": [0, 200, 0], \"edge2\": [100, 0, 0], \"material\": \"grey\"}],"
        " \"lights\": [{\"type\": \"point\", \"position\": [1, 0, -3], \"intensity\": [20, 20, 20]}],"
        " \"render\": {\"spp\": 4, \"seed\": 1}}";
    pm_render_job job;
    memset(&job, 0, sizeof job);
    job.scene = parse(scene, ".", &job.settings);
    job.pool = g_pool2;
    pm_error err = {0};
    auto_window win = {0, 0, 64, 64, (size_t)64 * 64 * 3};
    auto_opts o = {0};
    o.progressive = true, o.prog_global = 512, o.prog_caustic = 256, o.photon_rays = 1.0, o.max_emitted = 20000;
    auto_img a = {0}, path = {0};
    if (auto_pilot(&job, &win, "photonmap", 1, 7, &o, &a, &err) != PM_OK) fail_msg("pilot: %s", err.message);
    const double want = 2048.0 * PM_MAX_EYE_SPLIT * 2.0 + 2048.0;
    print_message("eye chains: %.0f chain rays of %.0f (closed form %.0f), work %.0f\n", a.chain_rays, a.rays, want, a.work);
    assert_true(a.chain_rays == want);
    assert_true(a.rays > a.chain_rays);
    /* priced as AUTO_CHAIN_RAY path rays each, within the pilot's work */
    assert_true(a.work >= AUTO_CHAIN_RAY * a.chain_rays);
    /* path casts no chains */
    if (auto_pilot(&job, &win, "path", 1, 7, &o, &path, &err) != PM_OK) fail_msg("pilot: %s", err.message);
    assert_true(path.chain_rays == 0.0 && path.rays > 0.0);
    auto_img_free(&a), auto_img_free(&path);
    auto_rim r;
    if (auto_rim_probe(&job, 1.0, 1e5, &r, &err) != PM_OK) fail_msg("rim probe: %s", err.message);
    double all = auto_rim_chain_share(&r, 0, 0, 64, 64), left = auto_rim_chain_share(&r, 0, 0, 32, 64),
           right = auto_rim_chain_share(&r, 32, 0, 64, 64);
    print_message("delta first hits: %.3f of the image, %.3f / %.3f of its halves\n", all, left, right);
    assert_true(all == 0.5);
    assert_true((left == 1.0 && right == 0.0) || (left == 0.0 && right == 1.0));
    auto_rim_free(&r);
    pm_scene_free((pm_scene *)job.scene);
}

static uint64_t next64(uint64_t *st)
{
    *st += 0x9e3779b97f4a7c15ULL;
    return pm_mix64(*st);
}

static double gauss(uint64_t *st)
{
    double u1 = ((double)(next64(st) >> 11) + 0.5) / 9007199254740992.0, u2 = (double)(next64(st) >> 11) / 9007199254740992.0;
    return sqrt(-2.0 * log(u1)) * cos(6.283185307179586 * u2);
}

static void test_gain_rule_rates(void **state)
{
    /* closed form: ln 2 over sqrt(0.3² + 0.4²) */
    assert_float_equal(auto_gain_sigmas(0.5, 0.3, 1.0, 0.4), log(2.0) / 0.5, 1e-12);
    assert_true(auto_gain_sigmas(0.0, 0.3, 1.0, 0.4) == INFINITY && auto_gain_sigmas(1.0, 0.3, 0.0, 0.4) == -INFINITY);
    uint64_t st = 12345;
    enum { T = 40000 };
    int false_picks = 0, true_picks = 0;
    for (int t = 0; t < T; t++) {
        double sc = 0.39, sp = 0.20;
        double path = exp(sp * gauss(&st)), cand = exp(sc * gauss(&st)); /* both 1 in truth */
        false_picks += auto_gain_sigmas(cand, sc, path, sp) >= AUTO_Z;
        double gain = 0.4 * exp(sc * gauss(&st)); /* 2.5x below path in truth */
        true_picks += auto_gain_sigmas(gain, sc, path, sp) >= AUTO_Z;
    }
    double fr = (double)false_picks / T, tr = (double)true_picks / T;
    print_message("gain rule: false picks %.4f (normal tail 0.0228), a true 2.5x gain picked %.3f\n", fr, tr);
    /* binomial sd at 0.0228 over 40000: 0.00075; 4 sd either side */
    assert_true(fr > 0.0228 - 0.003 && fr < 0.0228 + 0.003);
    /* P(ln 2.5 + N(0, 0.438) > 2 x 0.438) = Phi((0.916 - 0.876) / 0.438) = 0.536 */
    assert_true(tr > 0.536 - 0.01 && tr < 0.536 + 0.01);
}

static void test_halves_rule_rates(void **state)
{
    enum { W = 48, H = 48, N = W * H * 3, T = 600 };
    float *a = malloc(N * sizeof *a), *b = malloc(N * sizeof *b);
    assert_non_null(a), assert_non_null(b);
    uint64_t st = 777;
    int flagged = 0;
    for (int t = 0; t < T; t++) {
        for (int i = 0; i < N; i++) a[i] = (float)(1.0 + 0.3 * gauss(&st)), b[i] = (float)(1.0 + 0.3 * gauss(&st));
        double u;
        (void)auto_msd(a, b, N, &u);
        size_t half = N / 2;
        flagged += auto_halves_disagree(auto_msd(a, b, half, NULL), auto_msd(a + half, b + half, half, NULL), u);
    }
    double fr = (double)flagged / T;
    print_message("halves rule: same noise flagged %.4f (two-sided tail 0.0455)\n", fr);
    assert_true(fr < 0.0455 + 0.035); /* binomial sd 0.0085 over 600: 4 sd */
    /* a few pixels in one half with 300x the noise's variance: always flagged */
    for (int t = 0; t < 20; t++) {
        for (int i = 0; i < N; i++) a[i] = (float)(1.0 + 0.3 * gauss(&st)), b[i] = (float)(1.0 + 0.3 * gauss(&st));
        for (int k = 0; k < 30; k++) {
            int i = (int)(next64(&st) % (N / 2));
            a[i] = (float)(1.0 + 0.3 * sqrt(300.0) * gauss(&st));
        }
        double u;
        (void)auto_msd(a, b, N, &u);
        size_t half = N / 2;
        assert_true(auto_halves_disagree(auto_msd(a, b, half, NULL), auto_msd(a + half, b + half, half, NULL), u));
    }
    free(a), free(b);
}

/* auto_bias_vs's standard error against the spread of its estimate over independent trials:
 * a candidate pair with a 2% bias and its own noise against path's pair whose noise has rare
 * bright samples (fireflies: light seen through glass) in 1 pixel of 200. The stated sd (its
 * rms over the trials: with heavy tails most trials see none of the rare pairs of fireflies
 * that make the spread) must be the estimate's real spread within 30%, and the estimates'
 * mean the squared bias; the old sd (the three terms' standard errors in quadrature) was
 * 5.1x the spread here (1.01x now). */
static void test_bias_sd_calibrated(void **state)
{
    enum { W = 24, H = 24, N = W * H * 3, T = 400 };
    float *a = malloc(N * sizeof *a), *b = malloc(N * sizeof *b), *pa = malloc(N * sizeof *pa), *pb = malloc(N * sizeof *pb);
    assert_true(a && b && pa && pb);
    uint64_t st = 4242;
    double s = 0.0, s2 = 0.0, sds = 0.0, sd2s = 0.0;
    for (int t = 0; t < T; t++) {
        for (int i = 0; i < N; i++) {
            a[i] = (float)(1.02 + 0.05 * gauss(&st)), b[i] = (float)(1.02 + 0.05 * gauss(&st));
            for (int k = 0; k < 2; k++) {
                double v = 1.0 + 0.1 * gauss(&st);
                if (next64(&st) % 200 == 0) v += 20.0 * (double)(next64(&st) >> 11) / 9007199254740992.0; /* a firefly, mean 10 */
                (k ? pb : pa)[i] = (float)v;
            }
        }
        /* the fireflies' mean (0.05) is part of path's mean: the bias is against it */
        auto_bias bs;
        auto_bias_vs(a, b, pa, pb, W, H, AUTO_BIAS_BLOCK, 1.0, &bs);
        s += bs.sys, s2 += bs.sys * bs.sys, sds += bs.sd, sd2s += bs.sd * bs.sd;
    }
    double mean = s / T, spread = sqrt(fmax(s2 / T - mean * mean, 0.0)), sd = sqrt(sd2s / T);
    double truth = (1.02 - 1.05) * (1.02 - 1.05); /* path's mean 1 + 0.005 x 10 */
    print_message("bias: mean %.3g (truth %.3g), spread %.3g, stated sd rms %.3g (ratio %.2f), mean %.3g\n", mean, truth, spread, sd, sd / spread, sds / T);
    assert_true(sd > 0.7 * spread && sd < 1.3 * spread);
    assert_true(fabs(mean - truth) < 4.0 * spread / sqrt((double)T) + 1e-5);
    free(a), free(b), free(pa), free(pb);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_plane_point_light_picks_path),
        cmocka_unit_test(test_open_diffuse_big_light_picks_path),
        cmocka_unit_test(test_progressive_is_modelled_under_budget),
        cmocka_unit_test(test_gap_picks_photon_method),
        cmocka_unit_test(test_caustic_picks_photon_method),
        cmocka_unit_test(test_glass_gain_picks_photonmap),
        cmocka_unit_test(test_visible_light_rim_counts),
        cmocka_unit_test(test_rim_probe_half_covered_column),
        cmocka_unit_test(test_black_lights_path),
        cmocka_unit_test(test_pilot_cost_under_cap),
        cmocka_unit_test(test_choice_independent_of_threads),
        cmocka_unit_test(test_eye_chain_rays_counted),
        cmocka_unit_test(test_gain_rule_rates),
        cmocka_unit_test(test_halves_rule_rates),
        cmocka_unit_test(test_bias_sd_calibrated),
    };
    return cmocka_run_group_tests(tests, rf_setup, rf_teardown);
}
