/* texture.c — image and checkerboard textures (see pm_texture.h): lookup (bilinear with
 * wrapping for images), loading through the OpenImageIO shim, and the texture table's
 * append / deep copy / free. Owns the pixel arrays of the textures it loads. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "pm_limits.h"
#include "pm_oiio.h"
#include "pm_texture.h"

/* Wrap an integer texel index into [0, n). */
static int wrap(long i, int n)
{
    long r = i % n;
    return (int)(r < 0 ? r + n : r);
}

static rgb texel(const pm_texture *t, int x, int y)
{
    const float *p = t->px + 3 * ((size_t)y * (size_t)t->width + (size_t)x);
    return f3(p[0], p[1], p[2]);
}

/* Fractional part in [0, 1) that is safe for huge and non-finite inputs. */
static float frac01(float x)
{
    if (!isfinite(x)) return 0.0f;
    float f = x - floorf(x);
    return f >= 1.0f ? 0.0f : f;
}

static rgb eval_image(const pm_texture *t, pm_float2 uv)
{
    /* Texel centres sit at half-integers; v = 0 is the bottom row (the last in memory). */
    float x = frac01(uv.u) * (float)t->width - 0.5f;
    float y = (1.0f - frac01(uv.v)) * (float)t->height - 0.5f;
    float fx0 = floorf(x), fy0 = floorf(y);
    float fx = x - fx0, fy = y - fy0;
    int x0 = wrap((long)fx0, t->width), x1 = wrap((long)fx0 + 1, t->width);
    int y0 = wrap((long)fy0, t->height), y1 = wrap((long)fy0 + 1, t->height);
    rgb a = f3_add(f3_scale(texel(t, x0, y0), 1.0f - fx), f3_scale(texel(t, x1, y0), fx));
    rgb b = f3_add(f3_scale(texel(t, x0, y1), 1.0f - fx), f3_scale(texel(t, x1, y1), fx));
    return f3_add(f3_scale(a, 1.0f - fy), f3_scale(b, fy));
}

rgb pm_texture_eval(const pm_texture *t, pm_float2 uv)
{
    if (t->kind == PM_TEX_CHECKER) {
        float su = uv.u * t->scale, sv = uv.v * t->scale;
        if (!isfinite(su) || !isfinite(sv)) return t->a;
        /* Parity of floor(su) + floor(sv), computed in float so huge values stay defined. */
        float s = floorf(su) + floorf(sv);
        return fmodf(s, 2.0f) != 0.0f ? t->b : t->a;
    }
    if (!t->px || t->width <= 0 || t->height <= 0) return f3s(0.0f);
    return eval_image(t, uv);
}

void pm_texture_checker(pm_texture *t, rgb a, rgb b, float scale)
{
    memset(t, 0, sizeof *t);
    t->kind = PM_TEX_CHECKER;
    t->a = a;
    t->b = b;
    t->scale = scale;
}

pm_status pm_texture_load_image(pm_texture *t, const char *path, const char *name, pm_error *err)
{
    memset(t, 0, sizeof *t);
    t->kind = PM_TEX_IMAGE;
    snprintf(t->file, sizeof t->file, "%s", name);
    char msg[200];
    int w = 0, h = 0;
    float *px = NULL;
    if (pm_oiio_read_rgbf(path, &w, &h, &px, msg, sizeof msg) != 0)
        return pm_error_set(err, PM_ERR_INVALID, "", "cannot read image \"%.100s\": %s", name, msg);
    if ((long long)w * h > PM_MAX_TEXTURE_PIXELS) {
        free(px);
        return pm_error_set(err, PM_ERR_TOO_LARGE, "", "image \"%.100s\" is %d x %d, more than %lld pixels", name, w, h,
                            (long long)PM_MAX_TEXTURE_PIXELS);
    }
    /* Colour parameters are reflectances: keep them in [0, 1] (NaN becomes 0). */
    size_t n = (size_t)w * (size_t)h * 3;
    for (size_t i = 0; i < n; i++) px[i] = px[i] > 0.0f ? (px[i] < 1.0f ? px[i] : 1.0f) : 0.0f;
    t->width = w;
    t->height = h;
    t->px = px;
    return PM_OK;
}

void pm_texture_release(pm_texture *t)
{
    if (!t) return;
    free(t->px);
    t->px = NULL;
}

int pm_texture_table_add(pm_texture_table *tt, pm_texture *t)
{
    if (tt->n >= PM_MAX_TEXTURES) {
        pm_texture_release(t);
        return -1;
    }
    pm_texture *g = realloc(tt->tex, (size_t)(tt->n + 1) * sizeof *g);
    if (!g) {
        pm_texture_release(t);
        return -1;
    }
    tt->tex = g;
    tt->tex[tt->n] = *t;
    t->px = NULL; /* taken over */
    return tt->n++;
}

int pm_texture_table_copy(pm_texture_table *dst, const pm_texture_table *src)
{
    dst->tex = NULL;
    dst->n = 0;
    if (!src || src->n <= 0) return 0;
    dst->tex = calloc((size_t)src->n, sizeof *dst->tex);
    if (!dst->tex) return -1;
    for (int i = 0; i < src->n; i++) {
        dst->tex[i] = src->tex[i];
        dst->tex[i].px = NULL;
        dst->n = i + 1;
        if (src->tex[i].px) {
            size_t bytes = (size_t)src->tex[i].width * (size_t)src->tex[i].height * 3 * sizeof(float);
            if (!(dst->tex[i].px = malloc(bytes))) {
                pm_texture_table_free(dst);
                return -1;
            }
            memcpy(dst->tex[i].px, src->tex[i].px, bytes);
        }
    }
    return 0;
}

void pm_texture_table_free(pm_texture_table *tt)
{
    if (!tt) return;
    for (int i = 0; i < tt->n; i++) pm_texture_release(&tt->tex[i]);
    free(tt->tex);
    tt->tex = NULL;
    tt->n = 0;
}
