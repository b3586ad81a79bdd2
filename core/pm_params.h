/* pm_params.h — parameter tables. Each component (a BSDF, a light, a shape, the render
 * settings) describes its parameters once: name, kind, where it is stored, default, range and a
 * one-line doc. proto/ drives JSON validation, defaults, the JSON Schema and the format docs from
 * these tables, so adding a parameter is one table line. core/ never sees JSON. */
#ifndef PM_PARAMS_H
#define PM_PARAMS_H

#include <stddef.h>

typedef enum {
    PM_P_FLOAT,   /* float, checked against [min, max] */
    PM_P_INT,     /* int, checked against [min, max] */
    PM_P_RGB,     /* three floats, each in [min, max] */
    PM_P_VEC3,    /* three floats (a position or direction), each finite and |v| <= max */
    PM_P_DIR3,    /* three floats, a non-zero direction (stored normalised) */
    PM_P_BOOL,    /* bool (stored as int) */
    PM_P_ENUM,    /* one of the strings in enum_values (stored as int index) */
    PM_P_STRING,  /* string (stored as char[PM_PARAM_STRLEN]) */
    PM_P_U64,     /* non-negative integer up to 2^53 (stored as uint64_t) */
    PM_P_RGB_TEX  /* a colour or a texture reference (stored as pm_rgb_tex; each channel in
                   * [min, max]); in JSON [r, g, b], {"texture": FILE} or {"checker": {...}} */
} pm_param_kind;

/* Storage of a PM_P_RGB_TEX parameter: the constant colour, and the index of a texture in the
 * scene's texture table (pm_scene_desc.textures), or -1 for the constant. Looked up at shading
 * time with pm_tex_rgb() (core/pm_texture.h). */
typedef struct {
    float value[3];
    int tex;
} pm_rgb_tex;

enum { PM_PARAM_STRLEN = 256 };

/* Flags. */
enum {
    PM_PF_REQUIRED = 1,     /* must be given */
    PM_PF_MIN_EXCL = 2,     /* value must be > min instead of >= min */
    PM_PF_AUTO = 4,         /* absent means "choose from the scene"; stored as default < 0 */
    PM_PF_MAX_EXCL = 8,     /* value must be < max instead of <= max */
    PM_PF_IMAGE = 16        /* a light's PM_P_STRING naming an image file relative to the scene
                             * (at most one per table): proto resolves and loads it into the
                             * texture table and sets pm_light_desc.image */
};

typedef struct {
    const char *name;
    pm_param_kind kind;
    size_t offset;                   /* byte offset in the component's parameter struct */
    double def[3];                   /* default value(s) */
    double min, max;                 /* range (for RGB: each channel) */
    unsigned flags;
    const char *const *enum_values;  /* NULL-terminated, for PM_P_ENUM */
    const char *doc;
} pm_param;

/* A table ends with an entry whose name is NULL. */
#define PM_PARAM_END {NULL, PM_P_FLOAT, 0, {0, 0, 0}, 0, 0, 0, NULL, NULL}

/* Table lines of an object's transform: keys transform.translate, .rotate_deg and .scale, at
 * the float3 fields translate, rotate_deg and scale of struct T (shapes, CSG operands); the
 * scale's doc is given. */
#define PM_TRANSFORM_PARAM_LINES(T, scale_doc)                                                              \
    {"transform.translate", PM_P_VEC3, offsetof(T, translate), {0, 0, 0}, -1e7, 1e7, 0, NULL, "translation"}, \
    {"transform.rotate_deg", PM_P_VEC3, offsetof(T, rotate_deg), {0, 0, 0}, -3600, 3600, 0, NULL,           \
     "rotation about x, then y, then z (degrees)"},                                                          \
    {"transform.scale", PM_P_VEC3, offsetof(T, scale), {1, 1, 1}, -1e7, 1e7, 0, NULL, scale_doc}

/* Table lines of a solid around an axis (cylinder, cone): required float3 fields p0, p1 and a
 * positive float radius of struct T, with the docs of p1 and radius given. */
#define PM_AXIS_PARAM_LINES(T, p1_doc, radius_doc)                                                         \
    {"p0", PM_P_VEC3, offsetof(T, p0), {0, 0, 0}, -1e7, 1e7, PM_PF_REQUIRED, NULL, "centre of the base"},   \
    {"p1", PM_P_VEC3, offsetof(T, p1), {0, 1, 0}, -1e7, 1e7, PM_PF_REQUIRED, NULL, p1_doc},                 \
    {"radius", PM_P_FLOAT, offsetof(T, radius), {1, 0, 0}, 0, 1e7, PM_PF_REQUIRED | PM_PF_MIN_EXCL, NULL, radius_doc}

/* Write every default of a table into dst (the component's parameter struct). */
void pm_params_set_defaults(const pm_param *table, void *dst);
const pm_param *pm_params_find(const pm_param *table, const char *name);
/* Set parameter `name` of a table's struct from n floats: 1 for FLOAT, INT, BOOL and ENUM
 * (converted), 3 for RGB, VEC3, DIR3 (normalised, as parsing does) and RGB_TEX (its constant).
 * No range check (that is validation's job). 0, or -1: no such parameter, wrong n or kind. */
int pm_params_set(const pm_param *table, void *dst, const char *name, const float *v, int n);
/* Read it back the same way (0, or -1). */
int pm_params_get(const pm_param *table, const void *src, const char *name, float *v, int n);

#endif
