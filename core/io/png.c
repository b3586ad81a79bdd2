/* png.c — 8-bit output and generic image input. Converts a film layer to 8-bit sRGB (value *
 * 2^exposure, NaN -> 0, clamp to [0,1], the exact IEC 61966-2-1 sRGB curve, round to nearest)
 * and hands it to the OpenImageIO shim, either as a file written atomically (pm_atomic_file.h;
 * the temporary name ends in PATH's extension, which picks the format) or as PNG bytes in memory. pm_image_read
 * sends OpenEXR files (recognised by their magic number) to pm_exr_read and everything else
 * to OpenImageIO. Owns only the temporary buffers of one call. */
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "pm_atomic_file.h"
#include "pm_image_io.h"
#include "pm_oiio.h"

/* Linear [0,1] -> sRGB-encoded [0,1]. */
static double pm_srgb_oetf(double v)
{
    return v <= 0.0031308 ? 12.92 * v : 1.055 * pow(v, 1.0 / 2.4) - 0.055;
}

static pm_status pm_film_to_rgb8(const pm_film *f, int layer, float exposure, unsigned char **out, const char *what,
                                 pm_error *err)
{
    *out = NULL;
    if (!f || f->width <= 0 || f->height <= 0)
        return pm_error_set(err, PM_ERR_INVALID, "output", "%s: the film is empty", what);
    if (layer < 0 || layer >= f->nlayers || !f->layers[layer])
        return pm_error_set(err, PM_ERR_INVALID, "output", "%s: layer %d does not exist (the film has %d)", what,
                            layer, f->nlayers);
    if (!isfinite(exposure))
        return pm_error_set(err, PM_ERR_INVALID, "exposure", "%s: exposure must be a finite number of stops", what);

    size_t n, bytes;
    if (__builtin_mul_overflow((size_t)f->width, (size_t)f->height, &n) || __builtin_mul_overflow(n, (size_t)3, &bytes))
        return pm_error_set(err, PM_ERR_TOO_LARGE, "output", "%s: image too large", what);
    unsigned char *px = malloc(bytes);
    if (!px) return pm_error_set(err, PM_ERR_NOMEM, "output", "%s: out of memory for %zu bytes", what, bytes);

    const double scale = exp2((double)exposure);
    const float *src = f->layers[layer];
    for (size_t i = 0; i < bytes; i++) {
        double v = (double)src[i] * scale;
        if (!(v > 0.0)) v = 0.0; /* also NaN */
        if (v > 1.0) v = 1.0;
        px[i] = (unsigned char)floor(pm_srgb_oetf(v) * 255.0 + 0.5);
    }
    *out = px;
    return PM_OK;
}

pm_status pm_png_write(const char *path, const pm_film *f, int layer, float exposure, pm_error *err)
{
    if (!path || !path[0]) return pm_error_set(err, PM_ERR_INVALID, "output", "no output path given");
    char what[300];
    snprintf(what, sizeof what, "writing '%.250s'", path);
    unsigned char *px;
    pm_status st = pm_film_to_rgb8(f, layer, exposure, &px, what, err);
    if (st != PM_OK) return st;

    /* The temporary name keeps PATH's extension last so OpenImageIO picks the same format. */
    const char *slash = strrchr(path, '/');
    const char *dot = strrchr(path, '.');
    const char *ext = (dot && (!slash || dot > slash + 1)) ? dot : ".png";
    char tmp[4096];
    if ((st = pm_atomic_tmp_name(tmp, sizeof tmp, path, ext, "output", err)) != PM_OK) {
        free(px);
        return st;
    }
    char msg[256] = "";
    if (pm_oiio_write_rgb8(tmp, f->width, f->height, px, msg, sizeof msg) != 0) {
        free(px);
        unlink(tmp);
        return pm_error_set(err, PM_ERR_IO, "output", "%s: %s", what, msg);
    }
    free(px);
    /* Flushed and renamed, so a crash never leaves a partial file at PATH. */
    return pm_atomic_commit(tmp, path, "output", err);
}

pm_status pm_png_encode(const pm_film *f, int layer, float exposure, unsigned char **buf, size_t *len, pm_error *err)
{
    if (!buf || !len) return pm_error_set(err, PM_ERR_INVALID, "output", "encoding PNG: no output buffer");
    *buf = NULL;
    *len = 0;
    unsigned char *px;
    pm_status st = pm_film_to_rgb8(f, layer, exposure, &px, "encoding PNG", err);
    if (st != PM_OK) return st;
    char msg[256] = "";
    int rc = pm_oiio_encode_png(f->width, f->height, px, buf, len, msg, sizeof msg);
    free(px);
    if (rc != 0) return pm_error_set(err, PM_ERR_INTERNAL, "output", "encoding PNG: %s", msg);
    return PM_OK;
}

/* EXR header flag for single-part tiled files (version field bit 9). */
#define PM_EXR_FLAG_TILED 0x200u

static pm_status pm_read_via_oiio(const char *path, pm_film *f, pm_error *err)
{
    int w = 0, h = 0;
    float *px = NULL;
    char msg[256] = "";
    if (pm_oiio_read_rgbf(path, &w, &h, &px, msg, sizeof msg) != 0)
        return pm_error_set(err, PM_ERR_INVALID, "input", "cannot read image '%s': %s", path, msg);
    const char *names[1] = {"beauty"};
    pm_status st = pm_film_init(f, w, h, 0, 0, w, h, names, 1, err);
    if (st == PM_OK) memcpy(f->layers[0], px, (size_t)w * h * 3 * sizeof(float));
    free(px);
    return st;
}

pm_status pm_image_read(const char *path, pm_film *f, pm_error *err)
{
    if (f) memset(f, 0, sizeof *f);
    if (!path || !path[0]) return pm_error_set(err, PM_ERR_INVALID, "input", "no input path given");
    if (!f) return pm_error_set(err, PM_ERR_INVALID, "input", "reading '%s': no film to read into", path);

    int fd = open(path, O_RDONLY);
    if (fd < 0) return pm_error_set(err, PM_ERR_IO, "input", "cannot open '%s': %s", path, strerror(errno));
    unsigned char head[8] = {0};
    ssize_t got = read(fd, head, sizeof head);
    close(fd);
    if (got < 0) return pm_error_set(err, PM_ERR_IO, "input", "cannot read '%s': %s", path, strerror(errno));

    int is_exr = got >= 4 && head[0] == 0x76 && head[1] == 0x2f && head[2] == 0x31 && head[3] == 0x01;
    if (!is_exr) return pm_read_via_oiio(path, f, err);
    /* pm_exr_read takes scanline files; tiled ones go through OpenImageIO instead. */
    uint32_t flags = got == 8 ? ((uint32_t)head[4] | (uint32_t)head[5] << 8 | (uint32_t)head[6] << 16 |
                                 (uint32_t)head[7] << 24)
                              : 0;
    if (flags & PM_EXR_FLAG_TILED) return pm_read_via_oiio(path, f, err);
    return pm_exr_read(path, f, err);
}
