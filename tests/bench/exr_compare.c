/* exr_compare.c — one render against its reference, layer by layer, with emitters left out:
 * the numbers of the real-geometry bench (tests/bench/bench.py, section `real`). For every
 * layer the two files share it prints, over the pixels kept,
 *   mean_a, mean_ref   mean of linear RGB over pixels and channels (the image's energy),
 *   ratio              mean_a / mean_ref,
 *   rmse, rel_mse      as `photon diff` (core/imgdiff.c): sqrt(mean (a-b)^2) and
 *                      mean (a-b)^2 / (b^2 + 0.01).
 * Pixels kept: those where both images are finite and the reference's beauty is at most
 * --mask-above X in every channel (default: keep all), grown by --dilate N pixels (default 1)
 * so that the anti-aliased rim of a light seen directly is left out as well. The real scenes
 * keep their lights out of the frame, so their masks are empty unless a light shows in a
 * mirror; the count of masked pixels is printed so that it is never silent.
 * usage: exr_compare A.exr REF.exr [--mask-above X] [--dilate N]   (JSON on stdout) */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "pm_image_io.h"
#include "pm_imgdiff.h"

/* A JSON number, or null for NaN/Inf (no energy to compare against, no pixel kept). */
static void num(const char *key, double v, const char *sep)
{
    if (isfinite(v)) printf("\"%s\": %.9g%s", key, v, sep);
    else printf("\"%s\": null%s", key, sep);
}

int main(int argc, char **argv)
{
    const char *a_path = NULL, *r_path = NULL;
    double mask_above = INFINITY;
    int dilate = 1;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--mask-above") == 0 && i + 1 < argc) {
            mask_above = atof(argv[++i]);
        } else if (strcmp(argv[i], "--dilate") == 0 && i + 1 < argc) {
            dilate = atoi(argv[++i]);
        } else if (!a_path) {
            a_path = argv[i];
        } else if (!r_path) {
            r_path = argv[i];
        } else {
            a_path = NULL;
            break;
        }
    }
    if (!a_path || !r_path || dilate < 0 || !(mask_above > 0)) {
        fprintf(stderr, "usage: exr_compare A.exr REF.exr [--mask-above X>0] [--dilate N>=0]\n");
        return 2;
    }
    pm_film a, r;
    pm_error err;
    if (pm_exr_read(a_path, &a, &err) != PM_OK || pm_exr_read(r_path, &r, &err) != PM_OK) {
        fprintf(stderr, "exr_compare: %s\n", err.message);
        return 1;
    }
    if (a.width != r.width || a.height != r.height) {
        fprintf(stderr, "exr_compare: %s is %dx%d, the reference %s is %dx%d\n", a_path, a.width, a.height, r_path,
                r.width, r.height);
        return 1;
    }
    int w = a.width, h = a.height;
    size_t npx = (size_t)w * h;
    unsigned char *bright = calloc(npx, 1), *keep = calloc(npx, 1);
    if (!bright || !keep) return 1;
    for (size_t p = 0; p < npx; p++) {
        const float *v = r.layers[0] + 3 * p;
        bright[p] = v[0] > mask_above || v[1] > mask_above || v[2] > mask_above;
    }
    long long masked = 0;
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            int hit = 0;
            for (int dy = -dilate; dy <= dilate && !hit; dy++)
                for (int dx = -dilate; dx <= dilate && !hit; dx++) {
                    int xx = x + dx, yy = y + dy;
                    if (xx >= 0 && yy >= 0 && xx < w && yy < h && bright[(size_t)yy * w + xx]) hit = 1;
                }
            keep[(size_t)y * w + x] = !hit;
            masked += hit;
        }
    printf("{\"width\": %d, \"height\": %d, \"masked_pixels\": %lld, \"layers\": {", w, h, masked);
    int first = 1;
    for (int la = 0; la < a.nlayers; la++) {
        int lr = pm_film_layer(&r, a.layer_names[la]);
        if (lr < 0) continue;
        double sa = 0, sr = 0, se = 0, srel = 0;
        long long n = 0, nonfinite = 0;
        for (size_t p = 0; p < npx; p++) {
            if (!keep[p]) continue;
            const float *va = a.layers[la] + 3 * p, *vr = r.layers[lr] + 3 * p;
            if (!isfinite(va[0]) || !isfinite(va[1]) || !isfinite(va[2]) || !isfinite(vr[0]) || !isfinite(vr[1]) ||
                !isfinite(vr[2])) {
                nonfinite++;
                continue;
            }
            for (int c = 0; c < 3; c++) {
                double d = (double)va[c] - vr[c];
                sa += va[c];
                sr += vr[c];
                se += d * d;
                srel += d * d / ((double)vr[c] * vr[c] + PM_IMGDIFF_REL_EPS);
            }
            n++;
        }
        double k = n > 0 ? 3.0 * n : NAN;
        double ma = sa / k, mr = sr / k;
        printf("%s\"%s\": {", first ? "" : ", ", a.layer_names[la]);
        num("mean_a", ma, ", ");
        num("mean_ref", mr, ", ");
        num("ratio", mr != 0 ? ma / mr : NAN, ", ");
        num("rmse", sqrt(se / k), ", ");
        num("rel_mse", srel / k, ", ");
        printf("\"pixels\": %lld, \"nonfinite\": %lld}", n, nonfinite);
        first = 0;
    }
    printf("}}\n");
    free(bright);
    free(keep);
    pm_film_free(&a);
    pm_film_free(&r);
    return 0;
}
