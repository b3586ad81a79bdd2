/* imgdiff.c — image comparison (pm_imgdiff.h): error statistics of a test image against a
 * reference over linear RGB, with NaN/Inf pixels counted and kept out of the sums, and a
 * false-colour error map written through pm_png_write. Sums run in double so large images
 * do not lose the small errors. Owns only the temporary film of one map. */
#include "pm_imgdiff.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "pm_image_io.h"

static int pm_px_finite(const float *p)
{
    return isfinite(p[0]) && isfinite(p[1]) && isfinite(p[2]);
}

pm_status pm_imgdiff_compare_rgb(const float *a, const float *b, int w, int h, double tolerance,
                                 pm_imgdiff_result *out, pm_error *err)
{
    if (!out) return pm_error_set(err, PM_ERR_INVALID, "diff", "no result to fill");
    memset(out, 0, sizeof *out);
    if (!a || !b || w <= 0 || h <= 0)
        return pm_error_set(err, PM_ERR_INVALID, "diff", "cannot compare empty images (%dx%d)", w, h);
    if (!(tolerance >= 0.0))
        return pm_error_set(err, PM_ERR_INVALID, "tolerance", "tolerance must be a number >= 0");

    out->width = w;
    out->height = h;
    out->pixels = (long long)w * h;
    out->tolerance = tolerance;

    double sq = 0.0, rel = 0.0, maxe = 0.0;
    long long valid = 0, over = 0;
    for (long long i = 0; i < out->pixels; i++) {
        const float *pa = a + 3 * i, *pb = b + 3 * i;
        int fa = pm_px_finite(pa), fb = pm_px_finite(pb);
        out->nonfinite_a += !fa;
        out->nonfinite_b += !fb;
        if (!fa || !fb) continue;
        valid++;
        double pmax = 0.0;
        for (int c = 0; c < 3; c++) {
            double d = (double)pa[c] - (double)pb[c];
            double ad = fabs(d);
            sq += d * d;
            rel += d * d / ((double)pb[c] * pb[c] + PM_IMGDIFF_REL_EPS);
            if (ad > pmax) pmax = ad;
        }
        if (pmax > maxe) maxe = pmax;
        if (pmax > tolerance) over++;
    }
    out->valid_pixels = valid;
    out->over_tolerance = over;
    if (valid == 0) {
        out->rmse = out->rel_mse = out->psnr = out->max_abs_err = out->frac_over_tolerance = NAN;
        return PM_OK;
    }
    double n = 3.0 * (double)valid;
    out->rmse = sqrt(sq / n);
    out->rel_mse = rel / n;
    out->psnr = out->rmse > 0.0 ? 20.0 * log10(PM_IMGDIFF_PSNR_PEAK / out->rmse) : INFINITY;
    out->max_abs_err = maxe;
    out->frac_over_tolerance = (double)over / (double)valid;
    return PM_OK;
}

static pm_status pm_imgdiff_check(const pm_film *a, int la, const pm_film *b, int lb, pm_error *err)
{
    if (!a || !b) return pm_error_set(err, PM_ERR_INVALID, "diff", "two images are needed");
    if (la < 0 || la >= a->nlayers || !a->layers[la])
        return pm_error_set(err, PM_ERR_INVALID, "diff", "the test image has no layer %d (it has %d)", la, a->nlayers);
    if (lb < 0 || lb >= b->nlayers || !b->layers[lb])
        return pm_error_set(err, PM_ERR_INVALID, "diff", "the reference image has no layer %d (it has %d)", lb,
                            b->nlayers);
    if (a->width != b->width || a->height != b->height)
        return pm_error_set(err, PM_ERR_INVALID, "diff", "image sizes differ: %dx%d (test) vs %dx%d (reference)",
                            a->width, a->height, b->width, b->height);
    return PM_OK;
}

pm_status pm_imgdiff_compare(const pm_film *a, int la, const pm_film *b, int lb, double tolerance,
                             pm_imgdiff_result *out, pm_error *err)
{
    if (out) memset(out, 0, sizeof *out);
    pm_status st = pm_imgdiff_check(a, la, b, lb, err);
    if (st != PM_OK) return st;
    return pm_imgdiff_compare_rgb(a->layers[la], b->layers[lb], a->width, a->height, tolerance, out, err);
}

char *pm_imgdiff_format(const pm_imgdiff_result *r, char *buf, size_t len)
{
    if (!buf || !len) return buf;
    if (!r) {
        snprintf(buf, len, "(no result)");
        return buf;
    }
    int n = snprintf(buf, len,
                     "%dx%d: rmse %.6g  relmse %.6g  psnr %.2f dB  max %.6g  over %.6g: %lld px (%.4f%%)",
                     r->width, r->height, r->rmse, r->rel_mse, r->psnr, r->max_abs_err, r->tolerance,
                     r->over_tolerance, 100.0 * r->frac_over_tolerance);
    if ((r->nonfinite_a || r->nonfinite_b) && n >= 0 && (size_t)n < len)
        snprintf(buf + n, len - (size_t)n,
                 "\nWARNING: NON-FINITE pixels (NaN/Inf): %lld in the test image, %lld in the reference; "
                 "left out of the statistics (%lld of %lld pixels compared)",
                 r->nonfinite_a, r->nonfinite_b, r->valid_pixels, r->pixels);
    return buf;
}

/* sRGB-encoded -> linear, so the ramp's display colours survive pm_png_write's encoding. */
static float pm_srgb_eotf(float c)
{
    return c <= 0.04045f ? c / 12.92f : powf((c + 0.055f) / 1.055f, 2.4f);
}

/* t in [0,1] -> blue, cyan, green, yellow, red (display colours). */
static void pm_ramp(double t, float rgb[3])
{
    static const float stops[5][3] = {{0, 0, 1}, {0, 1, 1}, {0, 1, 0}, {1, 1, 0}, {1, 0, 0}};
    if (!(t > 0.0)) t = 0.0;
    if (t > 1.0) t = 1.0;
    double s = t * 4.0;
    int i = (int)s;
    if (i > 3) i = 3;
    float u = (float)(s - i);
    for (int c = 0; c < 3; c++) rgb[c] = pm_srgb_eotf(stops[i][c] + (stops[i + 1][c] - stops[i][c]) * u);
}

pm_status pm_imgdiff_write_map(const char *path, const pm_film *a, int la, const pm_film *b, int lb, double scale,
                               pm_error *err)
{
    pm_status st = pm_imgdiff_check(a, la, b, lb, err);
    if (st != PM_OK) return st;
    if (!isfinite(scale)) return pm_error_set(err, PM_ERR_INVALID, "scale", "error map scale must be finite");
    const float *pa = a->layers[la], *pb = b->layers[lb];
    size_t n = (size_t)a->width * a->height;

    if (scale <= 0.0) {
        scale = 0.0;
        for (size_t i = 0; i < n; i++) {
            if (!pm_px_finite(pa + 3 * i) || !pm_px_finite(pb + 3 * i)) continue;
            for (int c = 0; c < 3; c++) {
                double d = fabs((double)pa[3 * i + c] - pb[3 * i + c]);
                if (d > scale) scale = d;
            }
        }
    }

    pm_film map;
    const char *names[1] = {"error"};
    st = pm_film_init(&map, a->width, a->height, 0, 0, a->width, a->height, names, 1, err);
    if (st != PM_OK) return st;
    for (size_t i = 0; i < n; i++) {
        float *o = map.layers[0] + 3 * i;
        if (!pm_px_finite(pa + 3 * i) || !pm_px_finite(pb + 3 * i)) {
            o[0] = 1.0f, o[1] = 0.0f, o[2] = 1.0f; /* magenta: NaN/Inf */
            continue;
        }
        double e = 0.0;
        for (int c = 0; c < 3; c++) {
            double d = fabs((double)pa[3 * i + c] - pb[3 * i + c]);
            if (d > e) e = d;
        }
        pm_ramp(scale > 0.0 ? e / scale : 0.0, o);
    }
    st = pm_png_write(path, &map, 0, 0.0f, err);
    pm_film_free(&map);
    return st;
}
