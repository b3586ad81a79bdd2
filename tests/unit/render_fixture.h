/* render_fixture.h — the set-up the core rendering unit tests share (test_render.c,
 * test_photonmap.c, test_progressive.c, test_auto.c): a 1-thread and a 2-thread pool for the
 * whole group (rf_setup / rf_teardown as cmocka's group fixtures), building a scene from a
 * description (released on the way), and rendering it into a job's film with given settings,
 * failing the test on an error or a NaN/Inf sample; and the fixed settings and layer mean of
 * the tests that hold photonmap against path on a small scene (test_glossy_gather.c,
 * test_close_gather.c). Header-only like test_scenes.h; include it
 * after <cmocka.h>. The caller frees the film (pm_film_free) and the scene (pm_scene_free). */
#ifndef PM_RENDER_FIXTURE_H
#define PM_RENDER_FIXTURE_H

#include <stdio.h>
#include <string.h>

#include "pm_render.h"
#include "pm_scene.h"

static pm_pool *g_pool1, *g_pool2;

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

#endif
