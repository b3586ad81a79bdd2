/* pm_imgdiff.h — comparing two rendered images (used by `photon diff`, the golden-image tests
 * and the benchmarks). Compares one layer of each of two films of the same region size over
 * linear RGB, with the second film as the reference. Pixels holding a NaN or Inf in either
 * image are left out of every sum but counted per image: a result with a non-zero count must
 * be reported (pm_imgdiff_format does), never hidden. Also writes a false-colour map of the
 * per-pixel error. */
#ifndef PM_IMGDIFF_H
#define PM_IMGDIFF_H

#include <stddef.h>

#include "pm_error.h"
#include "pm_film.h"

/* Added to the squared reference value in the relative MSE so black pixels do not divide by
 * zero (the usual convention of denoising and rendering papers). */
#define PM_IMGDIFF_REL_EPS 0.01
/* Peak signal for the PSNR: 1.0, i.e. linear values are compared as if [0,1] were the range. */
#define PM_IMGDIFF_PSNR_PEAK 1.0

typedef struct {
    int width, height;
    long long pixels;         /* width * height */
    long long valid_pixels;   /* pixels finite in both images: the ones in the sums below */
    long long nonfinite_a;    /* pixels of the test image with a NaN or Inf in any channel */
    long long nonfinite_b;    /* the same for the reference image */
    double rmse;              /* sqrt(mean over valid pixels and channels of (a-b)^2) */
    double rel_mse;           /* mean over valid pixels and channels of (a-b)^2 / (b^2 + 0.01) */
    double psnr;              /* 20 log10(PEAK / rmse) in dB; +INFINITY when rmse == 0 */
    double max_abs_err;       /* largest |a-b| over valid pixels and channels */
    double tolerance;         /* the tolerance asked for */
    long long over_tolerance; /* valid pixels whose largest channel |a-b| exceeds tolerance */
    double frac_over_tolerance; /* over_tolerance / valid_pixels */
} pm_imgdiff_result;
/* With no valid pixel at all, rmse, rel_mse, psnr, max_abs_err and frac_over_tolerance are NaN. */

/* Compare layer la of a (the image tested) with layer lb of b (the reference). The regions
 * must have the same width and height, else PM_ERR_INVALID naming both sizes. */
pm_status pm_imgdiff_compare(const pm_film *a, int la, const pm_film *b, int lb, double tolerance,
                             pm_imgdiff_result *out, pm_error *err);

/* The same over raw interleaved RGB float buffers of w*h pixels. */
pm_status pm_imgdiff_compare_rgb(const float *a, const float *b, int w, int h, double tolerance,
                                 pm_imgdiff_result *out, pm_error *err);

/* A human summary in one or two lines, including a NON-FINITE warning when either count is
 * non-zero. Returns buf. */
char *pm_imgdiff_format(const pm_imgdiff_result *r, char *buf, size_t len);

/* Write a false-colour map of the per-pixel error (largest channel |a-b|) as an 8-bit image
 * (PNG, or by extension) through pm_png_write: 0 is blue, then cyan, green, yellow, and red at
 * scale and above. scale <= 0 means the largest error of the pair. Pixels with a NaN or Inf
 * in either image are magenta. */
pm_status pm_imgdiff_write_map(const char *path, const pm_film *a, int la, const pm_film *b, int lb, double scale,
                               pm_error *err);

#endif
