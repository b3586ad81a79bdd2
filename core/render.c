/* render.c — the render driver (pm_render_run): resolves the job if the caller did not, sets
 * up the camera, the integrator's context and prepare step and the film of the (region of
 * the) image, runs the one pass loop (render_loop.c) over a per-sample tile renderer
 * (render_tiles.c) or the integrator's own whole-image passes, then sums the per-thread
 * counters and writes the metadata. The settings are read-only from here on: what the render
 * derives from them is its plan (pm_render_plan_make). Also the phase names and decisions. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "pm_light.h"
#include "pm_sampling.h"
#include "render_internal.h"

static const char *const phase_names[] = {"queued", "photons", "preprocess", "rendering", "writing", "done"};
const char *pm_phase_name(pm_phase p) { return (unsigned)p < 6 ? phase_names[p] : "unknown"; }

void pm_stats_decide(pm_render_stats *st, const char *fmt, ...)
{
    if (st->ndecisions >= PM_MAX_DECISIONS) {
        /* never silently: the last slot gives way to a note of how many were not kept */
        st->decisions_dropped++;
        snprintf(st->decisions[PM_MAX_DECISIONS - 1], sizeof st->decisions[0],
                 "(%d more decisions not kept: a job keeps at most %d)", st->decisions_dropped + 1, PM_MAX_DECISIONS);
        return;
    }
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(st->decisions[st->ndecisions++], sizeof st->decisions[0], fmt, ap);
    va_end(ap);
}

static double secs_since(int64_t t0) { return (double)(pm_now_ns() - t0) * 1e-9; }

/* A whole-image integrator's passes as a source for the pass loop. */
typedef struct {
    pm_render_ctx *rc;
    const pm_integrator_type *it;
} image_source;

static pm_status image_run(void *self, const pm_pass *p, pm_error *err)
{
    image_source *s = self;
    return s->it->passes->pass(s->rc, &s->rc->job->film, p->index, p->deadline_ns, err);
}

static bool image_estimate(void *self, double *rmse, double *relmse)
{
    image_source *s = self;
    return s->it->passes->estimate(s->rc, rmse, relmse);
}

static double image_next_cost(void *self, double last_pass_s)
{
    image_source *s = self;
    return s->it->passes->next_cost(s->rc, last_pass_s);
}

/* Whole-image integrators are checked per pixel value instead of per sample. */
static void zero_nonfinite(pm_render_job *job)
{
    size_t n = (size_t)job->film.width * (size_t)job->film.height * 3;
    for (int l = 0; l < job->film.nlayers; l++)
        for (size_t k = 0; k < n; k++)
            if (!isfinite(job->film.layers[l][k])) {
                float zero = 0.0f; /* previews may be reading the film */
                __atomic_store(&job->film.layers[l][k], &zero, __ATOMIC_RELAXED);
                if (l == 0) job->stats.nan_samples++;
            }
}

/* Runs the passes of the plan; fills the sample statistics. */
static pm_status render_passes(pm_render_ctx *rc, const pm_integrator_type *it, const pm_render_plan *plan, int it_layers,
                               int spp_layer, uint64_t *nan_counts, uint64_t *neg_counts, pm_error *err)
{
    pm_render_job *job = rc->job;
    size_t npx = (size_t)job->film.width * (size_t)job->film.height;
    int64_t t_render = pm_now_ns();
    pm_status st;
    if (plan->image) {
        const pm_image_passes *ip = it->passes;
        if (ip->begin && (st = ip->begin(rc, &job->film, err)) != PM_OK) return st;
        image_source is = {rc, it};
        pm_pass_source src = {&is, image_run, ip->estimate ? image_estimate : NULL, NULL, NULL,
                              ip->next_cost ? image_next_cost : NULL, 1, false};
        st = pm_render_passes(job, plan, &src, err);
        job->stats.render_s = secs_since(t_render);
        if (st != PM_OK) return st;
        zero_nonfinite(job);
        job->stats.spp_done = job->stats.passes;
        job->stats.mean_spp = job->stats.passes;
        job->stats.samples = (uint64_t)npx * (uint64_t)job->stats.passes;
        if (ip->end) ip->end(rc, &job->film);
        return PM_OK;
    }
    pm_tiles *tiles;
    if ((st = pm_tiles_new(rc, it, plan, it_layers, spp_layer, nan_counts, neg_counts, &tiles, err)) != PM_OK) return st;
    pm_pass_source src;
    pm_tiles_source(tiles, &src);
    st = pm_render_passes(job, plan, &src, err);
    job->stats.render_s = secs_since(t_render);
    uint64_t total;
    uint32_t maxn;
    pm_tiles_counts(tiles, &total, &maxn);
    job->stats.samples = total;
    job->stats.spp_done = (int)maxn;
    job->stats.mean_spp = npx ? (double)total / (double)npx : 0.0;
    pm_tiles_free(tiles);
    return st;
}

pm_status pm_render_run(pm_render_job *job, pm_error *err)
{
    memset(&job->film, 0, sizeof job->film);
    pm_status st;
    if (!job->resolved && (st = pm_render_resolve(job, err)) != PM_OK) return st;
    const pm_render_settings *rs = &job->settings; /* read-only from here on */
    /* The statistics start afresh, keeping the decisions pm_render_resolve made. */
    {
        int nd = job->stats.ndecisions, dropped = job->stats.decisions_dropped;
        char kept[PM_MAX_DECISIONS][sizeof job->stats.decisions[0]];
        memcpy(kept, job->stats.decisions, sizeof kept);
        memset(&job->stats, 0, sizeof job->stats);
        memcpy(job->stats.decisions, kept, sizeof kept);
        job->stats.ndecisions = nd, job->stats.decisions_dropped = dropped;
    }
    int64_t t_start = job->start_ns; /* the job's clock (its budget counts from here) */
    const pm_integrator_type *it = pm_integrator_variant(pm_integrator_find(rs->integrator), rs);
    if (!it) return pm_error_set(err, PM_ERR_INVALID, "render.integrator", "unknown integrator \"%s\"", rs->integrator);
    if (rs->spp < 1) return pm_error_set(err, PM_ERR_INVALID, "render.spp", "must be >= 1");
    const pm_scene *scene = job->scene;
    int W, H;
    pm_scene_image_size(scene, &W, &H);
    int rx0, ry0, rx1, ry1;
    st = pm_render_region(rs, W, H, &rx0, &ry0, &rx1, &ry1, err);
    if (st != PM_OK) return st;
    pm_camera cam;
    st = pm_camera_init(&cam, pm_scene_camera(scene), W, H, err);
    if (st != PM_OK) return st;
    pm_render_plan plan;
    pm_render_plan_make(job, it, &plan);

    const char *names[PM_MAX_LAYERS];
    int nlayers = 0;
    names[nlayers++] = "beauty";
    for (int i = 0; it->layers && it->layers[i] && nlayers < PM_MAX_LAYERS - 1; i++) names[nlayers++] = it->layers[i];
    int it_layers = nlayers, spp_layer = -1;
    /* the sample count map: adaptive sampling's, or the passes of each pixel of cut passes */
    if (plan.adaptive || (plan.image && plan.cut && rs->adaptive.enabled)) {
        spp_layer = nlayers;
        names[nlayers++] = "spp";
    }

    pm_render_ctx rc;
    memset(&rc, 0, sizeof rc);
    rc.scene = scene;
    rc.camera = &cam;
    rc.settings = rs;
    rc.job = job;
    rc.pool = job->pool;
    for (int i = 0; i < pm_scene_nmaterials(scene); i++) rc.scene_flags |= pm_material_flags(pm_scene_material(scene, i));

    int nthreads = pm_pool_size(job->pool);
    pm_thread_ctx *threads = pm_alloc_lines((size_t)nthreads, sizeof *threads);
    uint64_t *nan_counts = calloc((size_t)nthreads * PM_COUNTER_PAD, sizeof(uint64_t));
    uint64_t *neg_counts = calloc((size_t)nthreads * PM_COUNTER_PAD, sizeof(uint64_t));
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
    st = render_passes(&rc, it, &plan, it_layers, spp_layer, nan_counts, neg_counts, err);
    if (st != PM_OK) goto done;
    if (job->progress && atomic_load(&job->progress->cancel)) {
        st = pm_error_set(err, PM_ERR_CANCELLED, "", "cancelled");
        goto done;
    }

    if (job->deadline_ns && pm_now_ns() > job->deadline_ns + 100000000LL)
        pm_stats_decide(&job->stats, "time budget overrun: the render ended %.2f s after its deadline (%.3g s budget)%s",
                        (double)(pm_now_ns() - job->deadline_ns) * 1e-9, (double)rs->stop.max_seconds,
                        job->stats.passes <= 1 ? "; the least work (loading, photons, preprocessing, one pass) did not fit" : "");
    for (int t = 0; t < nthreads; t++) {
        job->stats.nan_samples += nan_counts[t * PM_COUNTER_PAD];
        job->stats.negative_samples += neg_counts[t * PM_COUNTER_PAD];
        job->stats.rays.primary_rays += threads[t].rays.primary_rays;
        job->stats.rays.shadow_rays += threads[t].rays.shadow_rays;
        job->stats.rays.bounce_rays += threads[t].rays.bounce_rays;
        job->stats.rays.visibility_rays += threads[t].rays.visibility_rays;
        job->stats.rays.shadow_skipped += threads[t].rays.shadow_skipped;
        job->stats.rays.chain_rays += threads[t].rays.chain_rays;
    }
    job->stats.total_s = secs_since(t_start);
    st = PM_OK;
done:
    if (it->cleanup) it->cleanup(&rc);
    /* The metadata after the integrator's cleanup: the decisions it makes there from counters
     * summed over the whole render (photonmap's near gather hits) reach the file too. */
    if (st == PM_OK) pm_render_set_meta(job);
    free(threads);
    free(nan_counts);
    free(neg_counts);
    if (st != PM_OK && !job->keep_film) pm_film_free(&job->film);
    else if (st == PM_OK && job->progress) pm_progress_set_phase(job->progress, PM_PHASE_DONE);
    return st;
}
