/* render_adaptive.c — adaptive sampling's sweep after a pass (pm_adaptive_sweep): marks the
 * pixels whose standard error is small enough. Absolute mode compares with threshold × the
 * image's mean luminance (an RMSE-balanced allocation that does not depend on the scene's
 * units); relative mode with threshold × sqrt(mean² + 0.01) per pixel (balances the relative
 * MSE). A pixel's error is the largest of its 3x3 neighbourhood's: a pixel whose few samples
 * all missed (or all hit) a small bright feature has zero sample variance, but its neighbours
 * do not. The per-pixel work runs on the pool by rows; the image mean is summed in pixel order
 * on the calling thread, so the result does not depend on the thread count. */
#include <math.h>
#include <stdlib.h>

#include "render_internal.h"

typedef struct {
    const pm_film *f;
    pm_accum *a;
    const pm_render_settings *rs;
    uint32_t spp_max;
    float *ratio;      /* per pixel: first its mean luminance, then its error relative to its limit */
    double image_mean;
    size_t *open;      /* per row */
} sweep_ctx;

static inline float pixel_mean(const pm_accum *a, size_t px)
{
    return rgb_luminance(f3(a->sum[0][px * 3], a->sum[0][px * 3 + 1], a->sum[0][px * 3 + 2])) / a->n[px];
}

static void mean_row(void *ctx, int64_t y, int thread_index)
{
    sweep_ctx *c = ctx;
    size_t W = (size_t)c->f->width;
    for (size_t px = (size_t)y * W; px < (size_t)(y + 1) * W; px++) c->ratio[px] = c->a->n[px] ? pixel_mean(c->a, px) : 0.0f;
}

/* Each pixel's error relative to its limit (≤ 1: converged on its own). */
static void ratio_row(void *ctx, int64_t y, int thread_index)
{
    sweep_ctx *c = ctx;
    const pm_accum *a = c->a;
    const pm_render_settings *rs = c->rs;
    size_t W = (size_t)c->f->width;
    for (size_t px = (size_t)y * W; px < (size_t)(y + 1) * W; px++) {
        uint32_t n = a->n[px];
        if (n < 2) {
            c->ratio[px] = INFINITY;
            continue;
        }
        double mean = c->ratio[px];
        double var = (a->lumsq[px] - (double)n * mean * mean) / (double)(n - 1);
        double se = sqrt(fmax(var, 0.0) / n);
        double limit = rs->adaptive.metric == PM_ADAPTIVE_RELATIVE ? rs->adaptive.threshold * sqrt(mean * mean + 0.01)
                                                                    : rs->adaptive.threshold * fmax(c->image_mean, 1e-12);
        c->ratio[px] = (float)(se / limit);
    }
}

static void done_row(void *ctx, int64_t row, int thread_index)
{
    sweep_ctx *c = ctx;
    pm_accum *a = c->a;
    int W = c->f->width, H = c->f->height, y = (int)row;
    size_t open = 0;
    for (int x = 0; x < W; x++) {
        size_t px = (size_t)y * W + x;
        if (a->done[px]) continue;
        if (a->n[px] >= c->spp_max) {
            a->done[px] = 1;
            continue;
        }
        if (a->n[px] < (uint32_t)c->rs->adaptive.min_spp) {
            open++;
            continue;
        }
        float worst = 0.0f;
        for (int dy = -1; dy <= 1; dy++)
            for (int dx = -1; dx <= 1; dx++) {
                int xx = x + dx, yy = y + dy;
                if (xx < 0 || yy < 0 || xx >= W || yy >= H) continue;
                float r = c->ratio[(size_t)yy * W + xx];
                /* A converged neighbour's ratio is stale but was ≤ 1. */
                if (r > worst) worst = r;
            }
        if (worst <= 1.0f) a->done[px] = 1;
        else open++;
    }
    c->open[y] = open;
}

size_t pm_adaptive_sweep(pm_pool *pool, const pm_film *f, pm_accum *a, const pm_render_settings *rs, uint32_t spp_max)
{
    int H = f->height;
    size_t npx = (size_t)f->width * (size_t)H;
    sweep_ctx c = {f, a, rs, spp_max, malloc(npx * sizeof(float)), 0.0, calloc((size_t)H, sizeof(size_t))};
    if (!c.ratio || !c.open) { /* no memory: keep sampling everything (still correct) */
        free(c.ratio);
        free(c.open);
        return npx;
    }
    pm_pool_run(pool, H, mean_row, &c, NULL);
    double image_mean = 0.0;
    for (size_t px = 0; px < npx; px++)
        if (a->n[px]) image_mean += c.ratio[px];
    c.image_mean = npx ? image_mean / (double)npx : 0.0;
    pm_pool_run(pool, H, ratio_row, &c, NULL);
    pm_pool_run(pool, H, done_row, &c, NULL);
    size_t open = 0;
    for (int y = 0; y < H; y++) open += c.open[y];
    free(c.ratio);
    free(c.open);
    return open;
}
