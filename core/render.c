/* render.c — the render driver: camera, film, the integrator's prepare step, then tiles of the
 * (region of the) image on the thread pool. Each pixel's samples use streams keyed by the
 * full-image pixel index, so the image is identical for any thread count, tile size or
 * region (render.region.*, or a band of render.split.*, resolved by pm_render_region). Samples with a NaN/Inf or negative component are discarded and counted. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "pm_integrator.h"
#include "pm_light.h"
#include "pm_sampling.h"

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

pm_status pm_render_region(const pm_render_settings *rs, int W, int H, int *x0, int *y0, int *x1, int *y1, pm_error *err)
{
    bool region = rs->region_x0 || rs->region_y0 || rs->region_x1 || rs->region_y1;
    *x0 = 0, *y0 = 0, *x1 = W, *y1 = H;
    if (region && rs->split_count > 0)
        return pm_error_set(err, PM_ERR_INVALID, "render.split", "render.split: give render.region or render.split, not both");
    if (region) {
        *x0 = rs->region_x0, *y0 = rs->region_y0;
        *x1 = rs->region_x1 > 0 ? rs->region_x1 : W;
        *y1 = rs->region_y1 > 0 ? rs->region_y1 : H;
        if (*x0 < 0 || *y0 < 0 || *x1 > W || *y1 > H || *x0 >= *x1 || *y0 >= *y1)
            return pm_error_set(err, PM_ERR_INVALID, "render.region",
                                "render.region: [%d,%d)-[%d,%d) is empty or outside the %dx%d image", *x0, *y0, *x1, *y1, W, H);
        return PM_OK;
    }
    if (rs->split_count <= 0) {
        if (rs->split_index != 0)
            return pm_error_set(err, PM_ERR_INVALID, "render.split.index", "render.split.index: needs render.split.count");
        return PM_OK;
    }
    /* Bands of whole tile rows keep every tile of the whole render whole; with more bands than
     * tile rows, bands of pixel rows. Pixels do not depend on either (full-image streams). */
    int n = rs->split_count, i = rs->split_index, tile = rs->tile_size > 0 ? rs->tile_size : 32;
    int unit = tile, rows = (H + tile - 1) / tile;
    if (n > rows) unit = 1, rows = H;
    if (n > rows)
        return pm_error_set(err, PM_ERR_INVALID, "render.split.count",
                            "render.split.count: %d bands do not fit the %d pixel rows of the image", n, H);
    if (i < 0 || i >= n)
        return pm_error_set(err, PM_ERR_INVALID, "render.split.index", "render.split.index: must be in [0, %d) (got %d)", n, i);
    int b0 = (int)((int64_t)i * rows / n), b1 = (int)((int64_t)(i + 1) * rows / n);
    *y0 = b0 * unit;
    *y1 = b1 * unit < H ? b1 * unit : H;
    return PM_OK;
}

/* Per-pixel accumulators of a render (owned by pm_render_run). */
typedef struct {
    float *sum[PM_MAX_LAYERS]; /* per layer: sum of samples, width * height * 3 */
    float *odd;                /* beauty: sum of the odd-numbered samples (the second half-buffer) */
    float *lumsq;              /* sum of squared beauty luminance (adaptive sampling) */
    uint32_t *n;               /* samples taken */
    uint8_t *done;             /* adaptive: pixel converged */
} accum;

typedef struct {
    pm_render_ctx *rc;
    const pm_integrator_type *it;
    pm_render_job *job;
    int tile, tiles_x;
    int nlayers;               /* integrator layers incl. beauty */
    int spp_layer;             /* index of the "spp" film layer, or -1 */
    pm_thread_ctx *threads;
    uint64_t *nan_counts;      /* per thread, padded */
    uint64_t *neg_counts;
    accum *acc;
    uint32_t s0, s1;           /* this pass renders sample indices [s0, s1) */
    int64_t deadline_ns;       /* 0, or the time after which this pass leaves its pixels as they are */
} tile_work;

#define PAD 8 /* uint64 slots per thread counter: one cache line */

/* Sample i of a pixel: even and odd samples come from two independent scrambled sequences,
 * so the two half-buffers are independent estimates (the error estimate relies on it). */
static inline pm_sampler pixel_sampler(uint64_t seed, uint64_t pixel, uint32_t i)
{
    return pm_sampler_make(seed, PM_DOMAIN_PIXEL, pixel * 2 + (i & 1), i >> 1);
}

static void render_pixel(tile_work *w, pm_thread_ctx *tc, int thread_index, int x, int y)
{
    pm_film *f = &w->job->film;
    const pm_render_settings *rs = &w->job->settings;
    accum *a = w->acc;
    size_t px = (size_t)y * (size_t)f->width + (size_t)x;
    if (a->done && a->done[px]) return;
    int fx = f->x0 + x, fy = f->y0 + y; /* full-image pixel */
    uint64_t pixel = (uint64_t)fy * (uint64_t)f->full_width + (uint64_t)fx;
    bool lens = w->rc->camera->aperture > 0.0f;
    rgb out[PM_MAX_LAYERS];
    double sum[PM_MAX_LAYERS][3], odd[3] = {0, 0, 0}, lumsq = 0.0;
    memset(sum, 0, sizeof sum);
    uint32_t s1 = w->s1;
    if (a->done) { /* adaptive: a pixel's pass may be its first (min_spp) or a step */
        uint32_t have = a->n[px];
        uint32_t want = have == 0 ? (uint32_t)rs->adaptive.min_spp : have + (uint32_t)rs->adaptive.step;
        s1 = want < (uint32_t)rs->spp ? want : (uint32_t)rs->spp;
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
            w->nan_counts[thread_index * PAD]++;
            continue;
        }
        if (neg) {
            w->neg_counts[thread_index * PAD]++;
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

/* Adaptive sampling: after a pass, mark the pixels whose standard error is small enough.
 * Absolute mode compares with threshold × the image's mean luminance (an RMSE-balanced
 * allocation that does not depend on the scene's units); relative mode with threshold ×
 * sqrt(mean² + 0.01) per pixel (balances the relative MSE). A pixel's error is the largest of
 * its 3x3 neighbourhood's: a pixel whose few samples all missed (or all hit) a small bright
 * feature has zero sample variance, but its neighbours do not. Serial and deterministic. */
static size_t adaptive_sweep(const pm_film *f, accum *a, const pm_render_settings *rs)
{
    int W = f->width, H = f->height;
    size_t npx = (size_t)W * (size_t)H, open = 0;
    double image_mean = 0.0;
    for (size_t px = 0; px < npx; px++)
        if (a->n[px]) image_mean += rgb_luminance(f3(a->sum[0][px * 3], a->sum[0][px * 3 + 1], a->sum[0][px * 3 + 2])) / a->n[px];
    image_mean = npx ? image_mean / (double)npx : 0.0;
    /* Each pixel's error relative to its limit (≤ 1: converged on its own). */
    float *ratio = malloc(npx * sizeof *ratio);
    if (!ratio) return npx; /* no memory: keep sampling everything (still correct) */
    for (size_t px = 0; px < npx; px++) {
        uint32_t n = a->n[px];
        if (n < 2) {
            ratio[px] = INFINITY;
            continue;
        }
        double mean = rgb_luminance(f3(a->sum[0][px * 3], a->sum[0][px * 3 + 1], a->sum[0][px * 3 + 2])) / n;
        double var = (a->lumsq[px] - (double)n * mean * mean) / (double)(n - 1);
        double se = sqrt(fmax(var, 0.0) / n);
        double limit = rs->adaptive.metric == PM_ADAPTIVE_RELATIVE ? rs->adaptive.threshold * sqrt(mean * mean + 0.01)
                                                                    : rs->adaptive.threshold * fmax(image_mean, 1e-12);
        ratio[px] = (float)(se / limit);
    }
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            size_t px = (size_t)y * W + x;
            if (a->done[px]) continue;
            if (a->n[px] >= (uint32_t)rs->spp) {
                a->done[px] = 1;
                continue;
            }
            if (a->n[px] < (uint32_t)rs->adaptive.min_spp) {
                open++;
                continue;
            }
            float worst = 0.0f;
            for (int dy = -1; dy <= 1; dy++)
                for (int dx = -1; dx <= 1; dx++) {
                    int xx = x + dx, yy = y + dy;
                    if (xx < 0 || yy < 0 || xx >= W || yy >= H) continue;
                    float r = ratio[(size_t)yy * W + xx];
                    /* A converged neighbour's ratio is stale but was ≤ 1. */
                    if (r > worst) worst = r;
                }
            if (worst <= 1.0f) a->done[px] = 1;
            else open++;
        }
    free(ratio);
    return open;
}

static void render_tile(void *ctx, int64_t item, int thread_index)
{
    tile_work *w = ctx;
    pm_render_job *job = w->job;
    pm_film *f = &job->film;
    int tx = (int)(item % w->tiles_x), ty = (int)(item / w->tiles_x);
    int x0 = tx * w->tile, y0 = ty * w->tile;
    int x1 = x0 + w->tile < f->width ? x0 + w->tile : f->width;
    int y1 = y0 + w->tile < f->height ? y0 + w->tile : f->height;
    pm_thread_ctx *tc = &w->threads[thread_index];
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

/* The brightest of a pixel's 8 neighbours in the mean image (fewer at the border), one
 * channel. */
static double neighbourhood_max(const float *mean, int w, int h, int x, int y, int c)
{
    double m = 0.0;
    for (int dy = -1; dy <= 1; dy++)
        for (int dx = -1; dx <= 1; dx++) {
            int xx = x + dx, yy = y + dy;
            if ((dx == 0 && dy == 0) || xx < 0 || yy < 0 || xx >= w || yy >= h) continue;
            m = fmax(m, mean[((size_t)yy * w + xx) * 3 + c]);
        }
    return m;
}

/* Error of the current image estimated from its two independent half-buffers: per pixel the
 * mean M = (A + B)/2 has error ≈ (A - B)/2. The relative MSE divides by the pixel's value
 * squared (+ 0.01, as photon diff does); that value is M, but no brighter than the pixel's
 * brightest neighbour. An isolated firefly would otherwise inflate its own denominator and
 * hide (on cornell-specular's caustics the estimate was 0.29x the true relative error), while
 * a pixel on a sharp edge or on the light keeps its M: some neighbour is as bright. Returns
 * false with fewer than 2 samples. */
static bool estimate_error(const pm_film *f, const accum *a, double *rmse, double *relmse)
{
    double se = 0.0, re = 0.0;
    int w = f->width, h = f->height;
    size_t npx = (size_t)w * (size_t)h, counted = 0;
    float *mean = malloc(npx * 3 * sizeof *mean);
    if (!mean) return false;
    for (size_t px = 0; px < npx; px++)
        for (int c = 0; c < 3; c++)
            mean[px * 3 + c] = a->n[px] ? (float)(a->sum[0][px * 3 + c] / a->n[px]) : 0.0f;
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            size_t px = (size_t)y * w + x;
            uint32_t n = a->n[px], nodd = n / 2, neven = n - nodd;
            if (nodd == 0) continue;
            for (int c = 0; c < 3; c++) {
                double odd = a->odd[px * 3 + c], all = a->sum[0][px * 3 + c];
                double A = (all - odd) / neven, B = odd / nodd;
                double e2 = 0.25 * (A - B) * (A - B);
                double v = fmin(all / n, neighbourhood_max(mean, w, h, x, y, c));
                se += e2;
                re += e2 / (v * v + 0.01);
            }
            counted++;
        }
    free(mean);
    if (!counted) return false;
    *rmse = sqrt(se / (3.0 * counted));
    *relmse = re / (3.0 * counted);
    return true;
}

static void accum_free(accum *a)
{
    for (int l = 0; l < PM_MAX_LAYERS; l++) free(a->sum[l]);
    free(a->odd);
    free(a->lumsq);
    free(a->n);
    free(a->done);
}

static int accum_init(accum *a, size_t npx, int nlayers, bool adaptive)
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

static double secs_since(int64_t t0) { return (double)(pm_now_ns() - t0) * 1e-9; }

void pm_render_record_pass(pm_render_job *job, double t, int spp, double est_rmse, double est_relmse)
{
    pm_render_stats *st = &job->stats;
    if (st->ncurve >= PM_MAX_CURVE) {
        /* Full: keep every second of the points so far, so the curve still spans the whole run
         * (the past at half the time resolution, the newest pass always present). Only the
         * render thread touches the curve; others see the copies made by job->on_pass. */
        int half = PM_MAX_CURVE / 2;
        st->ncurve = half;
        for (int i = 1; i < half; i++) st->curve[i] = st->curve[2 * i];
    }
    pm_curve_point cp = {t, spp, est_rmse, est_relmse, -1.0, -1.0};
    const pm_film *f = &job->film, *r = job->reference;
    if (r && r->full_width == f->full_width && r->full_height == f->full_height) {
        /* The rendered region against the same region of the reference. */
        double se = 0, re = 0;
        size_t cnt = 0;
        for (int y = 0; y < f->height; y++)
            for (int x = 0; x < f->width; x++) {
                int rx = f->x0 + x - r->x0, ry = f->y0 + y - r->y0;
                if (rx < 0 || ry < 0 || rx >= r->width || ry >= r->height) continue;
                for (int c = 0; c < 3; c++) {
                    double a = f->layers[0][((size_t)y * f->width + x) * 3 + c];
                    double b = r->layers[0][((size_t)ry * r->width + rx) * 3 + c];
                    if (!isfinite(b)) continue;
                    se += (a - b) * (a - b);
                    re += (a - b) * (a - b) / (b * b + 0.01);
                    cnt++;
                }
            }
        if (cnt) {
            cp.rmse = sqrt(se / cnt);
            cp.relmse = re / cnt;
        }
    }
    st->curve[st->ncurve] = cp;
    st->ncurve++;
    if (job->on_pass) job->on_pass(job->on_pass_ctx, job);
}

pm_status pm_render_run(pm_render_job *job, pm_error *err)
{
    pm_render_settings *rs = &job->settings;
    memset(&job->film, 0, sizeof job->film);
    pm_status st;
    if (!job->resolved && (st = pm_render_resolve(job, err)) != PM_OK) return st;
    /* The statistics start afresh, keeping the decisions pm_render_resolve made. */
    {
        int nd = job->stats.ndecisions;
        char kept[PM_MAX_DECISIONS][sizeof job->stats.decisions[0]];
        memcpy(kept, job->stats.decisions, sizeof kept);
        memset(&job->stats, 0, sizeof job->stats);
        memcpy(job->stats.decisions, kept, sizeof kept);
        job->stats.ndecisions = nd;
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

    const char *names[PM_MAX_LAYERS];
    int nlayers = 0;
    names[nlayers++] = "beauty";
    for (int i = 0; it->layers && it->layers[i] && nlayers < PM_MAX_LAYERS - 1; i++) names[nlayers++] = it->layers[i];
    int it_layers = nlayers, spp_layer = -1;
    if (rs->adaptive.enabled) {
        spp_layer = nlayers;
        names[nlayers++] = "spp"; /* the sample count map */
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
    size_t npx = (size_t)job->film.width * (size_t)job->film.height;
    bool stop_mode = rs->stop.max_seconds > 0.0f || rs->stop.target_error > 0.0f;
    bool adaptive = rs->adaptive.enabled != 0;
    /* Passes: one pass of spp samples, or (with a stop criterion or adaptive sampling)
     * several, each adding samples to every pixel still being refined. */
    int spp_max = stop_mode ? rs->stop.max_spp : rs->spp;
    job->settings.spp = spp_max; /* adaptive pixels read their cap from here */
    int pass_spp = spp_max;
    if (stop_mode) pass_spp = rs->stop.pass_spp > 0 ? rs->stop.pass_spp : 4;
    /* Under a time budget with automatic passes the first pass is 1 spp (the least work that
     * gives every pixel a value); later ones are sized to the time left. */
    bool budget = rs->stop.max_seconds > 0.0f && job->deadline_ns;
    int first_pass_spp = budget && rs->stop.pass_spp <= 0 && !adaptive ? 1 : pass_spp;
    int planned = adaptive ? 0 : (spp_max + pass_spp - 1) / pass_spp;
    if (stop_mode && rs->stop.max_seconds > 0.0f) planned = 0;
    accum acc;
    if (accum_init(&acc, npx, nlayers, adaptive)) {
        accum_free(&acc);
        st = pm_error_set(err, PM_ERR_NOMEM, "render", "out of memory for %zu pixels of accumulators", npx);
        goto done;
    }
    if (job->progress) {
        atomic_store(&job->progress->tiles_total, planned ? ntiles * planned : ntiles);
        atomic_store(&job->progress->tiles_done, 0);
        atomic_store(&job->progress->passes_total, planned);
        atomic_store(&job->progress->passes_done, 0);
        atomic_store(&job->progress->est_error, -1.0);
        /* the render's part of a time budget (from now to the job's deadline), for progress */
        atomic_store(&job->progress->budget_s, job->deadline_ns ? fmax((double)(job->deadline_ns - pm_now_ns()) * 1e-9, 1e-3)
                                                                : (double)rs->stop.max_seconds);
        atomic_store(&job->progress->phase_start_ns, pm_now_ns());
        pm_progress_set_phase(job->progress, PM_PHASE_RENDERING);
    }
    tile_work w = {&rc, it, job, tile, tiles_x, it_layers, spp_layer, threads, nan_counts, neg_counts, &acc, 0, 0, 0};
    int64_t t_render = pm_now_ns();
    const atomic_int *cancel = job->progress ? &job->progress->cancel : NULL;
    job->stats.stop_reason = "spp";
    job->stats.est_rmse = job->stats.est_relmse = -1.0;
    uint32_t done_spp = 0;
    double last_pass_s = 0.0;
    if (it->kind == PM_INTEGRATOR_WHOLE_IMAGE) {
        st = it->run(&rc, &job->film, err);
        job->stats.render_s = secs_since(t_render);
        accum_free(&acc);
        if (st != PM_OK) goto done;
        /* Whole-image integrators are checked per pixel value instead of per sample. */
        for (int l = 0; l < job->film.nlayers; l++)
            for (size_t k = 0; k < npx * 3; k++)
                if (!isfinite(job->film.layers[l][k])) {
                    float zero = 0.0f; /* previews may be reading the film */
                    __atomic_store(&job->film.layers[l][k], &zero, __ATOMIC_RELAXED);
                    if (l == 0) job->stats.nan_samples++;
                }
        goto finished;
    }
    for (int pass = 0;; pass++) {
        if (adaptive && pass > 0) {
            size_t open = adaptive_sweep(&job->film, &acc, &job->settings);
            if (!open) {
                job->stats.stop_reason = "adaptive";
                break;
            }
        } else if (done_spp >= (uint32_t)spp_max) {
            break;
        }
        /* A time budget (from the job's start, ending where the outputs must be written)
         * stops before a pass that would overrun it, after at least one; a pass of whole
         * samples is shrunk to what the time left holds at the rate measured so far. */
        int this_spp = pass == 0 ? first_pass_spp : pass_spp;
        if (budget && pass > 0) {
            double left = (double)(job->deadline_ns - pm_now_ns()) * 1e-9;
            if (!adaptive && done_spp > 0) {
                double per_spp = secs_since(t_render) / (double)done_spp;
                int fit = per_spp > 0.0 ? (int)fmin(left / per_spp, (double)this_spp) : this_spp;
                if (fit < this_spp) this_spp = fit;
            } else if (left < last_pass_s) {
                this_spp = 0;
            }
            if (this_spp < 1) {
                job->stats.stop_reason = "max_seconds";
                break;
            }
        }
        w.deadline_ns = budget && pass > 0 ? job->deadline_ns : 0;
        w.s0 = done_spp;
        w.s1 = done_spp + (uint32_t)this_spp < (uint32_t)spp_max ? done_spp + (uint32_t)this_spp : (uint32_t)spp_max;
        if (job->progress && planned == 0) {
            atomic_store(&job->progress->tiles_done, 0);
            atomic_store(&job->progress->tiles_total, ntiles);
        }
        int64_t tp = pm_now_ns();
        pm_pool_run(job->pool, ntiles, render_tile, &w, cancel);
        last_pass_s = secs_since(tp);
        if (cancel && *cancel) break;
        bool cut = w.deadline_ns && pm_now_ns() > w.deadline_ns; /* the deadline ended this pass */
        done_spp = w.s1;
        job->stats.passes = pass + 1;
        double ermse = -1, erel = -1;
        if (estimate_error(&job->film, &acc, &ermse, &erel)) {
            job->stats.est_rmse = ermse;
            job->stats.est_relmse = erel;
        }
        if (job->progress) {
            atomic_store(&job->progress->passes_done, pass + 1);
            atomic_store(&job->progress->est_error, erel >= 0 ? sqrt(erel) : -1.0);
        }
        {
            uint32_t maxn = 0;
            for (size_t px = 0; px < npx; px++) maxn = acc.n[px] > maxn ? acc.n[px] : maxn;
            pm_render_record_pass(job, secs_since(t_start), (int)maxn, ermse, erel);
        }
        if (rs->stop.target_error > 0.0f && erel >= 0.0 && sqrt(erel) <= rs->stop.target_error) {
            job->stats.stop_reason = "target_error";
            break;
        }
        if (cut) {
            job->stats.stop_reason = "max_seconds";
            break;
        }
        if (adaptive) pass_spp = rs->adaptive.step;
    }
    job->stats.render_s = secs_since(t_render);
    {
        uint64_t total = 0;
        uint32_t maxn = 0;
        for (size_t px = 0; px < npx; px++) {
            total += acc.n[px];
            if (acc.n[px] > maxn) maxn = acc.n[px];
        }
        job->stats.samples = total;
        job->stats.spp_done = (int)maxn;
        job->stats.mean_spp = npx ? (double)total / (double)npx : 0.0;
    }
    accum_free(&acc);
    if (job->progress && atomic_load(&job->progress->cancel)) {
        st = pm_error_set(err, PM_ERR_CANCELLED, "", "cancelled");
        goto done;
    }

finished:
    if (job->deadline_ns && pm_now_ns() > job->deadline_ns + 100000000LL)
        pm_stats_decide(&job->stats, "time budget overrun: the render ended %.2f s after its deadline (%.3g s budget)%s",
                        (double)(pm_now_ns() - job->deadline_ns) * 1e-9, (double)rs->stop.max_seconds,
                        job->stats.passes <= 1 ? "; the least work (loading, photons, preprocessing, one pass) did not fit" : "");
    for (int t = 0; t < nthreads; t++) {
        job->stats.nan_samples += nan_counts[t * PAD];
        job->stats.negative_samples += neg_counts[t * PAD];
        job->stats.rays.primary_rays += threads[t].rays.primary_rays;
        job->stats.rays.shadow_rays += threads[t].rays.shadow_rays;
        job->stats.rays.bounce_rays += threads[t].rays.bounce_rays;
        job->stats.rays.visibility_rays += threads[t].rays.visibility_rays;
        job->stats.rays.shadow_skipped += threads[t].rays.shadow_skipped;
    }
    job->stats.total_s = secs_since(t_start);

    pm_film *f = &job->film;
    pm_film_set_meta(f, "integrator", "%s", rs->integrator);
    pm_film_set_meta(f, "spp", "%d", job->stats.spp_done);
    pm_film_set_meta(f, "mean_spp", "%.2f", job->stats.mean_spp);
    pm_film_set_meta(f, "passes", "%d", job->stats.passes);
    pm_film_set_meta(f, "stop_reason", "%s", job->stats.stop_reason);
    if (job->stats.est_relmse >= 0)
        pm_film_set_meta(f, "estimated_error", "rmse=%.6g relmse=%.6g", job->stats.est_rmse, job->stats.est_relmse);
    pm_film_set_meta(f, "seed", "%llu", (unsigned long long)rs->seed);
    pm_film_set_meta(f, "max_depth", "%d", rs->max_depth);
    pm_film_set_meta(f, "render_seconds", "%.3f", job->stats.render_s);
    pm_film_set_meta(f, "total_seconds", "%.3f", job->stats.total_s);
    pm_film_set_meta(f, "nan_samples", "%llu", (unsigned long long)job->stats.nan_samples);
    if (job->stats.photons_global || job->stats.photons_caustic)
        pm_film_set_meta(f, "photons", "emitted=%llu global=%llu caustic=%llu", (unsigned long long)job->stats.photons_emitted,
                         (unsigned long long)job->stats.photons_global, (unsigned long long)job->stats.photons_caustic);
    if (pm_scene_skipped_primitives(scene)) pm_film_set_meta(f, "skipped_primitives", "%d", pm_scene_skipped_primitives(scene));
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
    if (st != PM_OK && !job->keep_film) pm_film_free(&job->film);
    else if (st == PM_OK && job->progress) pm_progress_set_phase(job->progress, PM_PHASE_DONE);
    return st;
}
