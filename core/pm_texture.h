/* pm_texture.h — textures for colour parameters (PM_P_RGB_TEX): image textures (any format
 * OpenImageIO reads; 8/16-bit data sRGB-decoded to linear, values clamped to [0, 1]; bilinear
 * filtering, wrapping in u and v) and procedural checkerboards, looked up at the surface's (u, v).
 *
 * UV convention: u runs left to right and v bottom to top of the image (OBJ/OpenGL), so (0, 0)
 * is the image's lower-left corner; integer u or v wrap around (repeat).
 *
 * Ownership: a pm_texture_table owns its textures and their pixels. The scene description holds
 * one (filled by proto/ from "albedo": {"texture": ...} or {"checker": ...}); pm_scene_build
 * copies it into the built scene, whose materials point at that copy (pm_material.textures), and
 * pm_shade_init passes it to the BSDFs in pm_shading_ctx. */
#ifndef PM_TEXTURE_H
#define PM_TEXTURE_H

#include "pm_bsdf.h"
#include "pm_error.h"

typedef enum { PM_TEX_IMAGE, PM_TEX_CHECKER } pm_texture_kind;

typedef struct pm_texture {
    pm_texture_kind kind;
    char file[PM_PARAM_STRLEN]; /* image: the path as the scene names it (relative) */
    int width, height;          /* image */
    float *px;                  /* image: width·height linear RGB triples, row 0 at the top (v = 1) */
    rgb a, b;                   /* checker: colour of the (even, odd) squares */
    float scale;                /* checker: squares per unit of u and of v */
} pm_texture;

typedef struct pm_texture_table {
    pm_texture *tex;
    int n;
} pm_texture_table;

/* The texture's colour at (u, v). */
rgb pm_texture_eval(const pm_texture *t, pm_float2 uv);

/* Load an image file into t (kind IMAGE); name is the scene-relative name kept in t->file.
 * Errors (unreadable file, too many pixels) are returned as values. */
pm_status pm_texture_load_image(pm_texture *t, const char *path, const char *name, pm_error *err);
/* A checkerboard (kind CHECKER). */
void pm_texture_checker(pm_texture *t, rgb a, rgb b, float scale);

/* Append a texture to a table (taking over its pixels) and return its index, or -1 when out of
 * memory or the table already holds PM_MAX_TEXTURES (t is then released). */
int pm_texture_table_add(pm_texture_table *tt, pm_texture *t);
/* Deep copy (dst is overwritten); -1 on out of memory (dst is then empty). */
int pm_texture_table_copy(pm_texture_table *dst, const pm_texture_table *src);
void pm_texture_table_free(pm_texture_table *tt);
void pm_texture_release(pm_texture *t);

/* A PM_P_RGB_TEX parameter's colour at the shading point: the texture when one is referenced
 * and the context carries the scene's table, else the constant. */
static inline rgb pm_tex_rgb(const pm_shading_ctx *ctx, const pm_rgb_tex *c)
{
    if (c->tex >= 0 && ctx && ctx->textures && c->tex < ctx->textures->n)
        return pm_texture_eval(&ctx->textures->tex[c->tex], ctx->uv);
    return f3(c->value[0], c->value[1], c->value[2]);
}
/* True when the parameter can be non-zero somewhere (a texture counts as non-zero). */
static inline bool pm_tex_maybe_nonzero(const pm_rgb_tex *c)
{
    return c->tex >= 0 || c->value[0] != 0.0f || c->value[1] != 0.0f || c->value[2] != 0.0f;
}
/* The constant colour (for lobe-selection heuristics that need no texture lookup). */
static inline rgb pm_tex_const(const pm_rgb_tex *c) { return f3(c->value[0], c->value[1], c->value[2]); }

#endif
