/* exr_average.c — average EXR renders of the same frame (e.g. independent seeds) into one
 * reference, layer by layer, and report the remaining noise of the average estimated from the
 * spread between the inputs: noise(mean) = sqrt(Σ_i (x_i - mean)² / (n (n - 1))), as an RMSE
 * over all pixels and channels of the beauty layer. Used by `make references`.
 * usage: exr_average [--half] OUT.exr IN1.exr [IN2.exr ...]   (--half: write half floats; with one
 * input it only converts, and the noise is reported as nan) */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "pm_image_io.h"

int main(int argc, char **argv)
{
    int half = 0;
    if (argc > 1 && strcmp(argv[1], "--half") == 0) {
        half = 1;
        argv++;
        argc--;
    }
    if (argc < 3) {
        fprintf(stderr, "usage: exr_average [--half] OUT.exr IN1.exr [IN2.exr ...]\n");
        return 2;
    }
    int n = argc - 2;
    pm_film *in = calloc((size_t)n, sizeof *in);
    pm_error err;
    for (int i = 0; i < n; i++) {
        if (pm_exr_read(argv[i + 2], &in[i], &err) != PM_OK) {
            fprintf(stderr, "exr_average: %s\n", err.message);
            return 1;
        }
        if (in[i].width != in[0].width || in[i].height != in[0].height || in[i].nlayers != in[0].nlayers) {
            fprintf(stderr, "exr_average: %s does not match %s\n", argv[i + 2], argv[2]);
            return 1;
        }
    }
    pm_film *out = &in[0];
    size_t npx = (size_t)out->width * out->height * 3;
    double var_sum = 0.0;
    for (int l = 0; l < out->nlayers; l++) {
        for (size_t k = 0; k < npx; k++) {
            double s = 0.0, s2 = 0.0;
            for (int i = 0; i < n; i++) {
                double v = in[i].layers[l][k];
                s += v;
                s2 += v * v;
            }
            double mean = s / n;
            if (l == 0 && n > 1) var_sum += fmax(0.0, (s2 - n * mean * mean)) / ((double)n * (n - 1));
            out->layers[l][k] = (float)mean;
        }
    }
    double noise = n > 1 ? sqrt(var_sum / (double)npx) : NAN; /* one input: no spread to estimate from */
    pm_film_set_meta(out, "reference_inputs", "%d", n);
    pm_film_set_meta(out, "reference_noise_rmse", "%.6g", noise);
    if (pm_exr_write(argv[1], out, half, &err) != PM_OK) {
        fprintf(stderr, "exr_average: %s\n", err.message);
        return 1;
    }
    printf("%s: %d inputs, estimated noise of the average (RMSE, beauty): %.6g\n", argv[1], n, noise);
    for (int i = 0; i < n; i++) pm_film_free(&in[i]);
    free(in);
    return 0;
}
