/* film.c — the film's lifetime and its small helpers: allocation of the per-layer float RGB
 * buffers (sizes checked against pm_limits.h before any multiplication reaches malloc), layer
 * lookup by name, and the key/value metadata table written into output files. Owns the
 * layer buffers of every film it initialises. */
#include "pm_film.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "pm_limits.h"

enum { PM_FILM_MAX_META = (int)(sizeof(((pm_film *)0)->meta_keys) / sizeof(((pm_film *)0)->meta_keys[0])) };

pm_status pm_film_init(pm_film *f, int full_w, int full_h, int x0, int y0, int w, int h,
                       const char *const *layer_names, int nlayers, pm_error *err)
{
    if (!f) return pm_error_set(err, PM_ERR_INVALID, "film", "no film to initialise");
    memset(f, 0, sizeof *f);

    if (full_w <= 0 || full_h <= 0)
        return pm_error_set(err, PM_ERR_INVALID, "image", "image size %dx%d must be positive", full_w, full_h);
    if (full_w > PM_MAX_IMAGE_SIDE || full_h > PM_MAX_IMAGE_SIDE)
        return pm_error_set(err, PM_ERR_TOO_LARGE, "image", "image size %dx%d exceeds the limit of %d pixels per side",
                            full_w, full_h, PM_MAX_IMAGE_SIDE);
    if (w <= 0 || h <= 0 || x0 < 0 || y0 < 0 || x0 > full_w - w || y0 > full_h - h)
        return pm_error_set(err, PM_ERR_INVALID, "region",
                            "region %dx%d at (%d,%d) does not lie inside the %dx%d image", w, h, x0, y0, full_w, full_h);
    if ((long long)w * h > PM_MAX_PIXELS)
        return pm_error_set(err, PM_ERR_TOO_LARGE, "region", "region of %lld pixels exceeds the limit of %lld",
                            (long long)w * h, (long long)PM_MAX_PIXELS);
    if (nlayers < 1 || nlayers > PM_MAX_LAYERS)
        return pm_error_set(err, PM_ERR_INVALID, "layers", "%d layers requested, must be 1 to %d", nlayers, PM_MAX_LAYERS);

    /* Names first, so a bad name costs no allocation. NULL names mean "beauty", "layer1"... */
    for (int i = 0; i < nlayers; i++) {
        char name[PM_LAYER_NAME_LEN];
        const char *src = layer_names ? layer_names[i] : NULL;
        if (!src) {
            if (i == 0) snprintf(name, sizeof name, "beauty");
            else snprintf(name, sizeof name, "layer%d", i);
            src = name;
        }
        size_t len = strlen(src);
        if (len == 0 || len >= PM_LAYER_NAME_LEN) {
            memset(f, 0, sizeof *f);
            return pm_error_set(err, PM_ERR_INVALID, "layers", "layer name '%.40s' must be 1 to %d characters",
                                src, PM_LAYER_NAME_LEN - 1);
        }
        for (int j = 0; j < i; j++)
            if (strcmp(f->layer_names[j], src) == 0) {
                memset(f, 0, sizeof *f);
                return pm_error_set(err, PM_ERR_INVALID, "layers", "layer name '%s' appears twice", src);
            }
        memcpy(f->layer_names[i], src, len + 1);
    }

    /* Checked multiplication: width * height * 3 floats. The limits above already bound it,
     * but the allocation size must never depend on that reasoning alone. */
    size_t count, bytes;
    if (__builtin_mul_overflow((size_t)w, (size_t)h, &count) || __builtin_mul_overflow(count, (size_t)3, &count) ||
        __builtin_mul_overflow(count, sizeof(float), &bytes)) {
        memset(f, 0, sizeof *f);
        return pm_error_set(err, PM_ERR_TOO_LARGE, "region", "region %dx%d is too large to allocate", w, h);
    }

    f->full_width = full_w;
    f->full_height = full_h;
    f->x0 = x0;
    f->y0 = y0;
    f->width = w;
    f->height = h;
    for (int i = 0; i < nlayers; i++) {
        f->layers[i] = calloc(count, sizeof(float));
        if (!f->layers[i]) {
            f->nlayers = i;
            pm_film_free(f);
            return pm_error_set(err, PM_ERR_NOMEM, "film", "out of memory allocating %zu bytes for layer %d of a %dx%d film",
                                bytes, i, w, h);
        }
        f->nlayers = i + 1;
    }
    return PM_OK;
}

void pm_film_free(pm_film *f)
{
    if (!f) return;
    for (int i = 0; i < PM_MAX_LAYERS; i++) free(f->layers[i]);
    memset(f, 0, sizeof *f);
}

int pm_film_layer(const pm_film *f, const char *name)
{
    if (!f || !name) return -1;
    for (int i = 0; i < f->nlayers && i < PM_MAX_LAYERS; i++)
        if (strcmp(f->layer_names[i], name) == 0) return i;
    return -1;
}

/* Set or replace a value. Keys longer than 63 characters and values longer than 2047 are
 * truncated; when the table (32 entries) is full a new key is dropped. */
void pm_film_set_meta(pm_film *f, const char *key, const char *fmt, ...)
{
    if (!f || !key || !key[0] || !fmt) return;
    char k[sizeof f->meta_keys[0]];
    snprintf(k, sizeof k, "%s", key);
    int slot = -1;
    for (int i = 0; i < f->nmeta; i++)
        if (strcmp(f->meta_keys[i], k) == 0) {
            slot = i;
            break;
        }
    if (slot < 0) {
        if (f->nmeta >= PM_FILM_MAX_META) return;
        slot = f->nmeta++;
        memcpy(f->meta_keys[slot], k, sizeof k);
    }
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(f->meta_values[slot], sizeof f->meta_values[slot], fmt, ap);
    va_end(ap);
}

const char *pm_film_get_meta(const pm_film *f, const char *key)
{
    if (!f || !key) return NULL;
    for (int i = 0; i < f->nmeta; i++)
        if (strcmp(f->meta_keys[i], key) == 0) return f->meta_values[i];
    return NULL;
}

void pm_film_copy_layer_shared(const pm_film *src, int layer, float *dst)
{
    const float *p = src->layers[layer];
    size_t n = (size_t)src->width * (size_t)src->height * 3;
    for (size_t i = 0; i < n; i++) __atomic_load(&p[i], &dst[i], __ATOMIC_RELAXED);
}
