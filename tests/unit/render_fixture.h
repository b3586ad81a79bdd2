/* render_fixture.h — the set-up the unit tests that build scenes share (test_render.c,
 * test_photonmap.c, test_progressive.c, test_auto.c, test_photon_aim.c, test_environment.c,
 * test_lights.c, test_glossy_gather.c, test_close_gather.c): a 1-thread and a 2-thread pool
 * for the whole group (g_pool1, g_pool2: rf_setup / rf_teardown as cmocka's group fixtures;
 * a test that needs no pool just leaves them unset), building a scene from a description
 * (released on the way), and rendering it into a job's film with given settings, failing the
 * test on an error or a NaN/Inf sample; and the fixed settings, layer mean and checks of the
 * tests that hold photonmap against path on a small scene (test_glossy_gather.c,
 * test_close_gather.c). Header-only like test_scenes.h; include it after <cmocka.h> and
 * define no pools or builder of your own. The caller frees the film (pm_film_free) and the
 * scene (pm_scene_free). */
#ifndef PM_RENDER_FIXTURE_H
#define PM_RENDER_FIXTURE_H

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "pm_render.h"
#include "pm_scene.h"

/* The group's pools (unused in a test without renders or photon passes). */
static pm_pool *g_pool1 __attribute__((unused)), *g_pool2 __attribute__((unused));

static inline int rf_setup(void **state)
{
    (void)state;
    g_pool1 = pm_pool_new(1);
    g_pool2 = pm_pool_new(2);
    return g_pool1 && g_pool2 ? 0 : -1;
}

static inline int rf_teardown(void **state)
{
    (void)state;
    pm_pool_free(g_pool1);
    pm_pool_free(g_pool2);
    return 0;
}

/* The scene of description d (which is freed). */
static inline pm_scene *rf_build(pm_scene_desc *d)
{
    pm_scene *s = NULL;
    pm_error err;
    memset(&err, 0, sizeof err);
    if (pm_scene_build(d, &s, &err) != PM_OK) fail_msg("pm_scene_build: %s (%s)", err.message, err.field);
    pm_scene_desc_free(d);
    return s;
}

/* Renders scene s with settings rs on pool into job (cleared first); the test fails on an
 * error or on any NaN/Inf sample. */
static inline void rf_render(pm_render_job *job, const pm_scene *s, const pm_render_settings *rs, pm_pool *pool)
{
    memset(job, 0, sizeof *job);
    job->scene = s;
    job->settings = *rs;
    job->pool = pool;
    pm_error err;
    memset(&err, 0, sizeof err);
    if (pm_render_run(job, &err) != PM_OK) fail_msg("pm_render_run(%s): %s (%s)", rs->integrator, err.message, err.field);
    if (job->stats.nan_samples != 0)
        fail_msg("%s: %llu NaN/Inf samples", rs->integrator, (unsigned long long)job->stats.nan_samples);
}

/* Renders s with `integrator` at spp into job with the settings the photonmap-against-path
 * tests share: seed 7, 40000 global photons, 32 final-gather rays, the irradiance cache on/off. */
static inline void rf_render_against_path(pm_scene *s, pm_pool *pool, const char *integrator, int spp, int ic,
                                          pm_render_job *job)
{
    pm_render_settings rs;
    pm_render_settings_default(&rs);
    snprintf(rs.integrator, sizeof rs.integrator, "%s", integrator);
    rs.spp = spp;
    rs.seed = 7;
    rs.photons.global = 40000;
    rs.fg_rays = 32;
    rs.ic.enabled = ic;
    rf_render(job, s, &rs, pool);
}

/* Mean of a film layer over its pixels and channels. */
static inline double rf_layer_mean(const pm_film *f, int layer)
{
    double sum = 0.0;
    size_t n = (size_t)f->width * (size_t)f->height * 3;
    for (size_t i = 0; i < n; i++) sum += f->layers[layer][i];
    return sum / (double)n;
}

/* The path reference of the photonmap-against-path tests: s rendered by path at 1024 spp
 * (irradiance cache off), the means of its beauty and indirect layers. Fails unless the film
 * has the five layers and the indirect layer carries more than min_indirect of the beauty
 * (the cases are about indirect light). */
typedef struct {
    double beauty, indirect;
} rf_means;

static inline rf_means rf_path_reference(pm_scene *s, pm_pool *pool, double min_indirect)
{
    pm_render_job ref;
    rf_render_against_path(s, pool, "path", 1024, 0, &ref);
    assert_int_equal(ref.film.nlayers, 5);
    rf_means m = {rf_layer_mean(&ref.film, 0), rf_layer_mean(&ref.film, 4)};
    print_message("path beauty %.5g, indirect %.5g (%.1f%% of beauty)\n", m.beauty, m.indirect,
                  100.0 * m.indirect / m.beauty);
    assert_true(m.indirect > min_indirect * m.beauty);
    pm_film_free(&ref.film);
    return m;
}

/* photonmap at 16 spp (irradiance cache ic) against the path reference ref: fails unless its
 * indirect and beauty layer means are within indirect_tol and beauty_tol of ref's (relative);
 * frees the render and returns its global lookup radius. */
static inline float rf_photonmap_against_path(pm_scene *s, pm_pool *pool, int ic, rf_means ref, double indirect_tol,
                                              double beauty_tol)
{
    pm_render_job pm;
    rf_render_against_path(s, pool, "photonmap", 16, ic, &pm);
    double rb = rf_layer_mean(&pm.film, 0) / ref.beauty, ri = rf_layer_mean(&pm.film, 4) / ref.indirect;
    float radius = pm.stats.global_radius;
    print_message("  photonmap (cache %d): beauty ratio %.4f, indirect ratio %.4f (global radius %.3g)\n", ic, rb, ri,
                  radius);
    assert_true(fabs(ri - 1.0) < indirect_tol);
    assert_true(fabs(rb - 1.0) < beauty_tol);
    pm_film_free(&pm.film);
    pm_photon_maps_free(pm.maps);
    return radius;
}

#endif
