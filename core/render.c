/* render.c — the render driver: camera, film, the integrator's prepare step, then tiles of the
 * (region of the) image on the thread pool. Each pixel's samples use streams keyed by the
 * full-image pixel index, so the image is identical for any thread count, tile size or
 * region. Samples with a NaN/Inf or negative component are discarded and counted. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "pm_integrator.h"
#include "scene_internal.h"

static const char *const phase_names[] = {"queued", "photons", "preprocess", "rendering", "writing", "done"};
const char *pm_phase_name(pm_phase p) { return (unsigned)p < 6 ? phase_names[p] : "unknown"; }

void pm_stats_decide(pm_render_stats *st, const char *fmt, ...)
{
    if (st->ndecisions >= PM_MAX_DECISIONS) return;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(st->decisions[st->ndecisions++], sizeof st->decisions[0], fmt, ap);
    va_end(ap);
}

typedef struct {
    pm_render_ctx *rc;
    const pm_integrator_type *it;
    pm_render_job *job;
    int tile, tiles_x;
    int nlayers;
    pm_thread_ctx *threads;
    uint64_t *nan_counts;   /* per thread, padded */
    uint64_t *neg_counts;
} tile_work;

#define PAD 8 /* uint64 slots per thread counter: one cache line */

static void render_tile(void *ctx, int64_t item, int thread_index)
{
    tile_work *w = ctx;
    pm_render_job *job = w->job;
    pm_film *f = &job->film;
    const pm_render_settings *rs = &job->settings;
    int tx = (int)(item % w->tiles_x), ty = (int)(item / w->tiles_x);
    int x0 = tx * w->tile, y0 = ty * w->tile;
    int x1 = x0 + w->tile < f->width ? x0 + w->tile : f->width;
    int y1 = y0 + w->tile < f->height ? y0 + w->tile : f->height;
    pm_thread_ctx *tc = &w->threads[thread_index];
    bool lens = w->rc->camera->aperture > 0.0f;
    rgb out[PM_MAX_LAYERS];
    double acc[PM_MAX_LAYERS][3];
    for (int y = y0; y < y1; y++) {
        for (int x = x0; x < x1; x++) {
            int fx = f->x0 + x, fy = f->y0 + y; /* full-image pixel */
            uint64_t pixel = (uint64_t)fy * (uint64_t)f->full_width + (uint64_t)fx;
            memset(acc, 0, sizeof acc);
            for (int si = 0; si < rs->spp; si++) {
                pm_sampler s = pm_sampler_make(rs->seed, PM_DOMAIN_PIXEL, pixel, (uint32_t)si);
                pm_float2 pf = pm_next2(&s);
                pm_float2 pl = lens ? pm_next2(&s) : (pm_float2){0.5f, 0.5f};
                float3 o, d;
                pm_camera_ray(w->rc->camera, (float)fx + pf.u, (float)fy + pf.v, pl, &o, &d);
                for (int l = 0; l < w->nlayers; l++) out[l] = f3s(0.0f);
                w->it->li(w->rc, tc, &s, o, d, out);
                bool bad = false, neg = false;
                for (int l = 0; l < w->nlayers; l++) {
                    if (!f3_is_finite(out[l])) bad = true;
                    else if (out[l].x < 0.0f || out[l].y < 0.0f || out[l].z < 0.0f) neg = true;
                }
                if (bad) {
                    w->nan_counts[thread_index * PAD]++;
                    continue;
                }
                if (neg) {
                    w->neg_counts[thread_index * PAD]++;
                    continue;
                }
                for (int l = 0; l < w->nlayers; l++) {
                    acc[l][0] += out[l].x;
                    acc[l][1] += out[l].y;
                    acc[l][2] += out[l].z;
                }
            }
            /* Box filter: the mean over all samples (discarded samples count as zero, so a
             * discarded sample is visible in the count rather than biasing brighter). */
            size_t off = ((size_t)y * (size_t)f->width + (size_t)x) * 3;
            for (int l = 0; l < w->nlayers; l++)
                for (int c = 0; c < 3; c++) f->layers[l][off + c] = (float)(acc[l][c] / rs->spp);
        }
    }
    if (job->progress) {
        if (job->progress->tile_done_map) job->progress->tile_done_map[item] = 1;
        atomic_fetch_add(&job->progress->tiles_done, 1);
    }
}

static double secs_since(int64_t t0) { return (double)(pm_now_ns() - t0) * 1e-9; }

pm_status pm_render_run(pm_render_job *job, pm_error *err)
{
    int64_t t_start = pm_now_ns();
    pm_render_settings *rs = &job->settings;
    memset(&job->stats, 0, sizeof job->stats);
    memset(&job->film, 0, sizeof job->film);
    const pm_integrator_type *it = pm_integrator_find(rs->integrator);
    if (!it) return pm_error_set(err, PM_ERR_INVALID, "render.integrator", "unknown integrator \"%s\"", rs->integrator);
    if (rs->spp < 1) return pm_error_set(err, PM_ERR_INVALID, "render.spp", "must be >= 1");
    const pm_scene *scene = job->scene;
    int W = scene->width, H = scene->height;
    int rx0 = rs->region_x0, ry0 = rs->region_y0, rx1 = rs->region_x1 > 0 ? rs->region_x1 : W,
        ry1 = rs->region_y1 > 0 ? rs->region_y1 : H;
    if (rx0 < 0 || ry0 < 0 || rx1 > W || ry1 > H || rx0 >= rx1 || ry0 >= ry1)
        return pm_error_set(err, PM_ERR_INVALID, "render.region", "region [%d,%d)-[%d,%d) is empty or outside the %dx%d image",
                            rx0, ry0, rx1, ry1, W, H);
    pm_camera cam;
    pm_status st = pm_camera_init(&cam, &scene->camera, W, H, err);
    if (st != PM_OK) return st;

    const char *names[PM_MAX_LAYERS];
    int nlayers = 0;
    names[nlayers++] = "beauty";
    for (int i = 0; it->layers && it->layers[i] && nlayers < PM_MAX_LAYERS; i++) names[nlayers++] = it->layers[i];

    pm_render_ctx rc;
    memset(&rc, 0, sizeof rc);
    rc.scene = scene;
    rc.camera = &cam;
    rc.settings = rs;
    rc.job = job;
    rc.pool = job->pool;
    for (int i = 0; i < scene->nmaterials; i++) rc.scene_flags |= pm_material_flags(&scene->materials[i]);

    int nthreads = pm_pool_size(job->pool);
    pm_thread_ctx *threads = calloc((size_t)nthreads, sizeof *threads);
    uint64_t *nan_counts = calloc((size_t)nthreads * PAD, sizeof(uint64_t));
    uint64_t *neg_counts = calloc((size_t)nthreads * PAD, sizeof(uint64_t));
    if (!threads || !nan_counts || !neg_counts) {
        st = pm_error_set(err, PM_ERR_NOMEM, "", "out of memory");
        goto done;
    }

    for (int t = 0; t < nthreads; t++) threads[t].index = t;
    rc.threads = threads;
    if (it->prepare) {
        int64_t t0 = pm_now_ns();
        st = it->prepare(&rc, err);
        job->stats.preprocess_s = secs_since(t0) - job->stats.photons_s;
        if (st != PM_OK) goto done;
    }
    if (job->progress && atomic_load(&job->progress->cancel)) {
        st = pm_error_set(err, PM_ERR_CANCELLED, "", "cancelled");
        goto done;
    }

    st = pm_film_init(&job->film, W, H, rx0, ry0, rx1 - rx0, ry1 - ry0, names, nlayers, err);
    if (st != PM_OK) goto done;

    int tile = rs->tile_size > 0 ? rs->tile_size : 32;
    int tiles_x = (job->film.width + tile - 1) / tile, tiles_y = (job->film.height + tile - 1) / tile;
    int64_t ntiles = (int64_t)tiles_x * tiles_y;
    if (job->progress) {
        atomic_store(&job->progress->tiles_total, ntiles);
        atomic_store(&job->progress->tiles_done, 0);
        atomic_store(&job->progress->phase_start_ns, pm_now_ns());
        atomic_store(&job->progress->phase, PM_PHASE_RENDERING);
    }
    tile_work w = {&rc, it, job, tile, tiles_x, nlayers, threads, nan_counts, neg_counts};
    int64_t t_render = pm_now_ns();
    pm_pool_run(job->pool, ntiles, render_tile, &w, job->progress ? (const volatile int *)&job->progress->cancel : NULL);
    job->stats.render_s = secs_since(t_render);
    if (job->progress && atomic_load(&job->progress->cancel)) {
        st = pm_error_set(err, PM_ERR_CANCELLED, "", "cancelled");
        goto done;
    }

    for (int t = 0; t < nthreads; t++) {
        job->stats.nan_samples += nan_counts[t * PAD];
        job->stats.negative_samples += neg_counts[t * PAD];
        job->stats.rays.primary_rays += threads[t].rays.primary_rays;
        job->stats.rays.shadow_rays += threads[t].rays.shadow_rays;
        job->stats.rays.bounce_rays += threads[t].rays.bounce_rays;
    }
    job->stats.samples = (uint64_t)job->film.width * job->film.height * (uint64_t)rs->spp;
    job->stats.total_s = secs_since(t_start);

    pm_film *f = &job->film;
    pm_film_set_meta(f, "integrator", "%s", rs->integrator);
    pm_film_set_meta(f, "spp", "%d", rs->spp);
    pm_film_set_meta(f, "seed", "%llu", (unsigned long long)rs->seed);
    pm_film_set_meta(f, "max_depth", "%d", rs->max_depth);
    pm_film_set_meta(f, "render_seconds", "%.3f", job->stats.render_s);
    pm_film_set_meta(f, "total_seconds", "%.3f", job->stats.total_s);
    pm_film_set_meta(f, "nan_samples", "%llu", (unsigned long long)job->stats.nan_samples);
    if (job->stats.photons_global || job->stats.photons_caustic)
        pm_film_set_meta(f, "photons", "emitted=%llu global=%llu caustic=%llu", (unsigned long long)job->stats.photons_emitted,
                         (unsigned long long)job->stats.photons_global, (unsigned long long)job->stats.photons_caustic);
    if (scene->skipped) pm_film_set_meta(f, "skipped_primitives", "%d", scene->skipped);
    {
        char buf[2048] = "";
        size_t used = 0;
        for (int i = 0; i < job->stats.ndecisions && used < sizeof buf - 200; i++)
            used += (size_t)snprintf(buf + used, sizeof buf - used, "%s%s", i ? "; " : "", job->stats.decisions[i]);
        if (used) pm_film_set_meta(f, "decisions", "%s", buf);
    }
    st = PM_OK;
done:
    if (it->cleanup) it->cleanup(&rc);
    free(threads);
    free(nan_counts);
    free(neg_counts);
    if (st != PM_OK) pm_film_free(&job->film);
    else if (job->progress) atomic_store(&job->progress->phase, PM_PHASE_DONE);
    return st;
}
