/* pm_bsdf.h — the material interface. A material is a BSDF type (a table of functions plus its
 * parameter table) and a parameter blob. All directions are in the local shading frame: +z is
 * the shading normal on the side the surface was defined (outside); wo and wi point away from
 * the surface. Values returned by eval() do not include the cosine term.
 *
 * Adding a material is one file in core/bsdf/ that defines a pm_bsdf_type, one line in
 * core/bsdf/registry.c, and one entry in the tests' material list. */
#ifndef PM_BSDF_H
#define PM_BSDF_H

#include <stdbool.h>

#include "pm_math.h"
#include "pm_params.h"
#include "pm_rng.h"

enum {
    PM_BSDF_DIFFUSE = 1,
    PM_BSDF_GLOSSY = 2,
    PM_BSDF_SPECULAR = 4,      /* delta distribution: eval() and pdf() are zero */
    PM_BSDF_REFLECTION = 8,
    PM_BSDF_TRANSMISSION = 16
};

enum { PM_MATERIAL_PARAM_BYTES = 192, PM_NAME_LEN = 64 };

struct pm_texture_table;

/* What a BSDF may look at besides the directions: the surface's texture coordinates and the
 * scene's texture table (NULL: every textured parameter reads as its constant value). Colour
 * parameters of kind PM_P_RGB_TEX are read with pm_tex_rgb() (core/pm_texture.h).
 *
 * The local frame's s axis (x) is the tangent of anisotropic materials: it is the first axis of
 * pm_frame_from_normal(shading normal) (Duff et al. 2017), so it depends only on the normal. */
typedef struct {
    pm_float2 uv;
    const struct pm_texture_table *textures;
} pm_shading_ctx;

typedef struct {
    float3 wi;     /* sampled incident direction (local frame) */
    rgb weight;    /* f · |cos θi| / pdf (for specular lobes: the lobe's reflectance) */
    float pdf;     /* solid-angle density (for specular lobes: the discrete lobe probability) */
    unsigned lobe; /* flags of the sampled lobe */
    float eta;     /* relative index of refraction crossed (1 for reflection) */
} pm_bsdf_sample;

struct pm_material;

typedef struct pm_bsdf_type {
    const char *name;
    const char *doc;
    const pm_param *params;
    /* Optional extra validation after the table checks (e.g. cross-parameter rules).
     * Returns 0 if fine, else writes the offending parameter name and message. */
    int (*check)(const void *params, const char **param_name, const char **message);
    /* Lobe flags this material can produce. */
    unsigned (*flags)(const void *params);
    rgb (*eval)(const void *params, const pm_shading_ctx *ctx, float3 wo, float3 wi);
    float (*pdf)(const void *params, const pm_shading_ctx *ctx, float3 wo, float3 wi);
    /* u1 picks a lobe, u2 the direction. Returns false if no direction was produced. */
    bool (*sample)(const void *params, const pm_shading_ctx *ctx, float3 wo, float u1, pm_float2 u2,
                   pm_bsdf_sample *out);
    unsigned traits;  /* PM_BSDF_TRAIT_* */
} pm_bsdf_type;

/* Traits integrators may rely on. */
enum {
    PM_BSDF_TRAIT_LAMBERTIAN = 1 /* eval() is a constant albedo/π: irradiance determines radiance */
};

typedef struct pm_material {
    char name[PM_NAME_LEN];
    const pm_bsdf_type *type;
    rgb emission;   /* radiance emitted on the front side (issue 7: emissive surfaces) */
    /* The built scene's texture table (set by pm_scene_build; NULL in a description). */
    const struct pm_texture_table *textures;
    _Alignas(16) unsigned char params[PM_MATERIAL_PARAM_BYTES];
} pm_material;

/* The registry (core/bsdf/registry.c). */
const pm_bsdf_type *pm_bsdf_find(const char *name);
const pm_bsdf_type *const *pm_bsdf_all(void); /* NULL-terminated */

/* Convenience wrappers. */
static inline unsigned pm_material_flags(const pm_material *m) { return m->type->flags(m->params); }
static inline bool pm_material_is_specular_only(const pm_material *m)
{
    return (pm_material_flags(m) & (PM_BSDF_DIFFUSE | PM_BSDF_GLOSSY)) == 0;
}

/* Surfaces where photon maps are stored and read: some non-delta scattering and no
 * transmission. Photons and eye rays pass through everything else (smooth or rough glass)
 * by sampling the BSDF, since a density estimate on a refracting surface is meaningless. */
static inline bool pm_material_gathers(const pm_material *m)
{
    unsigned f = pm_material_flags(m);
    return (f & (PM_BSDF_DIFFUSE | PM_BSDF_GLOSSY)) && !(f & PM_BSDF_TRANSMISSION);
}

/* Fresnel reflectance of a dielectric interface; cos_i may be negative (inside). eta = n_t/n_i
 * for a ray arriving from the outside. */
float pm_fresnel_dielectric(float cos_i, float eta);
/* Fresnel reflectance of a conductor (complex index eta + i k) per channel. */
rgb pm_fresnel_conductor(float cos_i, rgb eta, rgb k);
/* Refract w about +z normal; eta = n_t / n_i (from the side w is on). false on total internal reflection. */
bool pm_refract(float3 wi, float3 n, float eta, float3 *wt);

#endif
