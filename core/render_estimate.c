/* render_estimate.c — the error of the current image estimated from its two independent
 * half-buffers (pm_estimate_error): per pixel the mean M = (A + B)/2 has error ≈ (A - B)/2.
 * The relative MSE divides by the pixel's value squared (+ 0.01, as photon diff does); that
 * value is M, but no brighter than the pixel's brightest neighbour. An isolated firefly would
 * otherwise inflate its own denominator and hide (on cornell-specular's caustics the estimate
 * was 0.29x the true relative error), while a pixel on a sharp edge or on the light keeps its
 * M: some neighbour is as bright. The per-pixel work runs on the pool by rows; the rows' sums
 * are added in row order, so the estimate does not depend on the thread count. */
#include <math.h>
#include <stdlib.h>

#include "render_internal.h"

typedef struct {
    const pm_film *f;
    const pm_accum *a;
    float *mean;                 /* the mean image, 3 floats per pixel */
    double *se, *re;             /* per row */
    size_t *counted;             /* per row */
} estimate_ctx;

static void mean_row(void *ctx, int64_t y, int thread_index)
{
    estimate_ctx *c = ctx;
    const pm_accum *a = c->a;
    size_t W = (size_t)c->f->width;
    for (size_t px = (size_t)y * W; px < (size_t)(y + 1) * W; px++)
        for (int k = 0; k < 3; k++) c->mean[px * 3 + k] = a->n[px] ? (float)(a->sum[0][px * 3 + k] / a->n[px]) : 0.0f;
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

static void error_row(void *ctx, int64_t row, int thread_index)
{
    estimate_ctx *c = ctx;
    const pm_accum *a = c->a;
    int w = c->f->width, h = c->f->height, y = (int)row;
    double se = 0.0, re = 0.0;
    size_t counted = 0;
    for (int x = 0; x < w; x++) {
        size_t px = (size_t)y * w + x;
        uint32_t n = a->n[px], nodd = n / 2, neven = n - nodd;
        if (nodd == 0) continue;
        for (int k = 0; k < 3; k++) {
            double odd = a->odd[px * 3 + k], all = a->sum[0][px * 3 + k];
            double A = (all - odd) / neven, B = odd / nodd;
            double e2 = 0.25 * (A - B) * (A - B);
            double v = fmin(all / n, neighbourhood_max(c->mean, w, h, x, y, k));
            se += e2;
            re += e2 / (v * v + 0.01);
        }
        counted++;
    }
    c->se[y] = se;
    c->re[y] = re;
    c->counted[y] = counted;
}

bool pm_estimate_error(pm_pool *pool, const pm_film *f, const pm_accum *a, double *rmse, double *relmse)
{
    int h = f->height;
    size_t npx = (size_t)f->width * (size_t)h;
    estimate_ctx c = {f, a, malloc(npx * 3 * sizeof(float)), calloc((size_t)h, sizeof(double)), calloc((size_t)h, sizeof(double)),
                      calloc((size_t)h, sizeof(size_t))};
    bool ok = false;
    if (c.mean && c.se && c.re && c.counted) {
        pm_pool_run(pool, h, mean_row, &c, NULL);
        pm_pool_run(pool, h, error_row, &c, NULL);
        double se = 0.0, re = 0.0;
        size_t counted = 0;
        for (int y = 0; y < h; y++) {
            se += c.se[y];
            re += c.re[y];
            counted += c.counted[y];
        }
        if (counted) {
            *rmse = sqrt(se / (3.0 * counted));
            *relmse = re / (3.0 * counted);
            ok = true;
        }
    }
    free(c.mean);
    free(c.se);
    free(c.re);
    free(c.counted);
    return ok;
}
