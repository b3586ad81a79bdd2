/* render_tiles.c — the per-sample renderer: one pass renders sample indices [s0, s1) of every
 * open pixel, tile by tile on the thread pool, into per-pixel accumulators, and keeps the film
 * at the current mean. Each pixel's samples use streams keyed by the full-image pixel index,
 * so the image is identical for any thread count, tile size or region. Samples with a NaN/Inf
 * or negative component are discarded and counted. Owns the accumulators (pm_tiles). */
#include <stdlib.h>
#include <string.h>

#include "render_internal.h"

struct pm_tiles {
    pm_render_ctx *rc;
    const pm_integrator_type *it;
    pm_render_job *job;
    const pm_render_plan *plan;
    int tile, tiles_x;
    int64_t ntiles;
    int nlayers;               /* integrator layers incl. beauty */
    int spp_layer;             /* index of the "spp" film layer, or -1 */
    uint64_t *nan_counts;      /* per thread, padded */
    uint64_t *neg_counts;
    pm_accum acc;
    size_t npx;
    uint32_t s0, s1;           /* this pass renders sample indices [s0, s1) */
    int64_t deadline_ns;       /* 0, or the time after which this pass leaves its pixels as they are */
};

void pm_accum_free(pm_accum *a)
{
    for (int l = 0; l < PM_MAX_LAYERS; l++) free(a->sum[l]);
    free(a->odd);
    free(a->lumsq);
    free(a->n);
    free(a->done);
}

int pm_accum_init(pm_accum *a, size_t npx, int nlayers, bool adaptive)
{
    memset(a, 0, sizeof *a);
    for (int l = 0; l < nlayers; l++)
        if (!(a->sum[l] = calloc(npx * 3, sizeof(float)))) return -1;
    a->odd = calloc(npx * 3, sizeof(float));
    a->lumsq = calloc(npx, sizeof(float));
    a->n = calloc(npx, sizeof(uint32_t));
    if (adaptive) a->done = calloc(npx, 1);
    if (!a->odd || !a->lumsq || !a->n || (adaptive && !a->done)) return -1;
    return 0;
}

/* Sample i of a pixel: even and odd samples come from two independent scrambled sequences,
 * so the two half-buffers are independent estimates (the error estimate relies on it). */
static inline pm_sampler pixel_sampler(uint64_t seed, uint64_t pixel, uint32_t i)
{
    return pm_sampler_make(seed, PM_DOMAIN_PIXEL, pixel * 2 + (i & 1), i >> 1);
}

static void render_pixel(pm_tiles *w, pm_thread_ctx *tc, int thread_index, int x, int y)
{
    pm_film *f = &w->job->film;
    const pm_render_settings *rs = &w->job->settings;
    pm_accum *a = &w->acc;
    size_t px = (size_t)y * (size_t)f->width + (size_t)x;
    if (a->done && a->done[px]) return;
    int fx = f->x0 + x, fy = f->y0 + y; /* full-image pixel */
    uint64_t pixel = (uint64_t)fy * (uint64_t)f->full_width + (uint64_t)fx;
    bool lens = w->rc->camera->aperture > 0.0f;
    rgb out[PM_MAX_LAYERS];
    double sum[PM_MAX_LAYERS][3], odd[3] = {0, 0, 0}, lumsq = 0.0;
    memset(sum, 0, sizeof sum);
    uint32_t s1 = w->s1, spp_max = w->plan->spp_max;
    if (a->done) { /* adaptive: a pixel's pass may be its first (min_spp) or a step */
        uint32_t have = a->n[px];
        uint32_t want = have == 0 ? (uint32_t)rs->adaptive.min_spp : have + (uint32_t)rs->adaptive.step;
        s1 = want < spp_max ? want : spp_max;
    }
    uint32_t s0 = a->n[px];
    for (uint32_t si = s0; si < s1; si++) {
        pm_sampler s = pixel_sampler(rs->seed, pixel, si);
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
        /* Discarded samples count as zero: visible in the counters, never brightening. */
        if (bad) {
            w->nan_counts[thread_index * PM_COUNTER_PAD]++;
            continue;
        }
        if (neg) {
            w->neg_counts[thread_index * PM_COUNTER_PAD]++;
            continue;
        }
        for (int l = 0; l < w->nlayers; l++) {
            sum[l][0] += out[l].x;
            sum[l][1] += out[l].y;
            sum[l][2] += out[l].z;
        }
        if (si & 1) {
            odd[0] += out[0].x;
            odd[1] += out[0].y;
            odd[2] += out[0].z;
        }
        double lum = rgb_luminance(out[0]);
        lumsq += lum * lum;
    }
    uint32_t n = s1 > s0 ? s1 : s0;
    a->n[px] = n;
    size_t off = px * 3;
    for (int c = 0; c < 3; c++) {
        for (int l = 0; l < w->nlayers; l++) a->sum[l][off + c] += (float)sum[l][c];
        a->odd[off + c] += (float)odd[c];
    }
    a->lumsq[px] += (float)lumsq;
    /* The film always holds the current mean (box filter), so previews are progressive. */
    float inv = n ? 1.0f / (float)n : 0.0f;
    for (int l = 0; l < w->nlayers; l++)
        pm_film_store3(&f->layers[l][off], a->sum[l][off] * inv, a->sum[l][off + 1] * inv, a->sum[l][off + 2] * inv);
    if (w->spp_layer >= 0) pm_film_store3(&f->layers[w->spp_layer][off], (float)n, (float)n, (float)n);
}

static void render_tile(void *ctx, int64_t item, int thread_index)
{
    pm_tiles *w = ctx;
    pm_render_job *job = w->job;
    pm_film *f = &job->film;
    int tx = (int)(item % w->tiles_x), ty = (int)(item / w->tiles_x);
    int x0 = tx * w->tile, y0 = ty * w->tile;
    int x1 = x0 + w->tile < f->width ? x0 + w->tile : f->width;
    int y1 = y0 + w->tile < f->height ? y0 + w->tile : f->height;
    pm_thread_ctx *tc = &w->rc->threads[thread_index];
    /* Cancellation is checked per pixel, so a cancelled job stops within one pixel's work. */
    const atomic_int *cancel = job->progress ? &job->progress->cancel : NULL;
    for (int y = y0; y < y1; y++)
        for (int x = x0; x < x1; x++) {
            if (cancel && atomic_load_explicit(cancel, memory_order_relaxed)) return;
            /* A pass after the first stops at the budget's deadline: every pixel keeps the
             * samples it has (the image is the per-pixel mean, so still unbiased). */
            if (w->deadline_ns && pm_now_ns() > w->deadline_ns) return;
            render_pixel(w, tc, thread_index, x, y);
        }
    if (job->progress) {
        if (job->progress->tile_done_map) job->progress->tile_done_map[item] = 1;
        atomic_fetch_add(&job->progress->tiles_done, 1);
    }
}

pm_status pm_tiles_new(pm_render_ctx *rc, const pm_integrator_type *it, const pm_render_plan *plan, int it_layers,
                       int spp_layer, uint64_t *nan_counts, uint64_t *neg_counts, pm_tiles **out, pm_error *err)
{
    pm_render_job *job = rc->job;
    pm_tiles *w = calloc(1, sizeof *w);
    if (!w) return pm_error_set(err, PM_ERR_NOMEM, "", "out of memory");
    int tile = job->settings.tile_size > 0 ? job->settings.tile_size : 32;
    *w = (pm_tiles){.rc = rc, .it = it, .job = job, .plan = plan, .tile = tile, .nlayers = it_layers, .spp_layer = spp_layer,
                    .nan_counts = nan_counts, .neg_counts = neg_counts};
    w->tiles_x = (job->film.width + tile - 1) / tile;
    w->ntiles = (int64_t)w->tiles_x * ((job->film.height + tile - 1) / tile);
    w->npx = (size_t)job->film.width * (size_t)job->film.height;
    if (pm_accum_init(&w->acc, w->npx, it_layers, plan->adaptive)) {
        size_t npx = w->npx;
        pm_tiles_free(w);
        return pm_error_set(err, PM_ERR_NOMEM, "render", "out of memory for %zu pixels of accumulators", npx);
    }
    *out = w;
    return PM_OK;
}

void pm_tiles_free(pm_tiles *t)
{
    if (!t) return;
    pm_accum_free(&t->acc);
    free(t);
}

void pm_tiles_counts(const pm_tiles *t, uint64_t *total, uint32_t *max)
{
    uint64_t sum = 0;
    uint32_t m = 0;
    for (size_t px = 0; px < t->npx; px++) {
        sum += t->acc.n[px];
        if (t->acc.n[px] > m) m = t->acc.n[px];
    }
    if (total) *total = sum;
    if (max) *max = m;
}

static pm_status tiles_run(void *self, const pm_pass *p, pm_error *err)
{
    pm_tiles *t = self;
    t->s0 = p->s0;
    t->s1 = p->s1;
    t->deadline_ns = p->deadline_ns;
    pm_pool_run(t->job->pool, t->ntiles, render_tile, t, t->job->progress ? &t->job->progress->cancel : NULL);
    return PM_OK;
}

static bool tiles_estimate(void *self, double *rmse, double *relmse)
{
    pm_tiles *t = self;
    return pm_estimate_error(t->job->pool, &t->job->film, &t->acc, rmse, relmse);
}

static size_t tiles_sweep(void *self)
{
    pm_tiles *t = self;
    return pm_adaptive_sweep(t->job->pool, &t->job->film, &t->acc, &t->job->settings, t->plan->spp_max);
}

static uint32_t tiles_max_spp(void *self)
{
    uint32_t m;
    pm_tiles_counts(self, NULL, &m);
    return m;
}

void pm_tiles_source(pm_tiles *t, pm_pass_source *src)
{
    *src = (pm_pass_source){t, tiles_run, tiles_estimate, t->plan->adaptive ? tiles_sweep : NULL, tiles_max_spp, NULL, t->ntiles, true};
}
