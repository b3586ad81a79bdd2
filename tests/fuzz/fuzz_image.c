/* fuzz_image.c — libFuzzer target: pm_image_read, the reader `photon diff` uses (EXR through
 * OpenEXR Core in core/io/exr.c, anything else through OpenImageIO). The input is written to a
 * temporary file (the reader takes a path) and read into a film; on success every layer's
 * pixels are touched, so a wrong size is caught by ASan. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "pm_image_io.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > (8u << 20)) return 0;
    char path[64];
    int is_exr = size >= 4 && data[0] == 0x76 && data[1] == 0x2f && data[2] == 0x31 && data[3] == 0x01;
    snprintf(path, sizeof path, "/tmp/pm-fuzz-image-%d.%s", (int)getpid(), is_exr ? "exr" : "png");
    FILE *f = fopen(path, "wb");
    if (!f) return 0;
    fwrite(data, 1, size, f);
    fclose(f);
    pm_film film;
    pm_error err;
    pm_error_clear(&err);
    if (pm_image_read(path, &film, &err) == PM_OK) {
        volatile float sum = 0;
        size_t n = (size_t)film.width * (size_t)film.height * 3;
        for (int l = 0; l < film.nlayers; l++)
            for (size_t i = 0; i < n; i++) sum += film.layers[l][i];
        (void)sum;
    }
    pm_film_free(&film);
    unlink(path);
    return 0;
}
