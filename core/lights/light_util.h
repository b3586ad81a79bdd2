/* light_util.h — helpers shared by the light types in this folder: the declaration of a light's
 * own parameter struct (PM_LIGHT_PARAMS), uniform sampling of a cone of directions given
 * 1 - cos θmax (kept in that form so tiny cones keep their solid angle), the sphere light's
 * point sampling, the cosine emission of shape lights and the spot light's smooth falloff.
 * Private to core/lights/. */
#ifndef PM_LIGHT_UTIL_H
#define PM_LIGHT_UTIL_H

#include "../scene_internal.h"

/* A light file's own parameter struct T (its table's offsets point into it): check that it
 * fits the fixed block of pm_light_desc.prm and pm_light.prm, and define prm_of(l), the
 * parameters of a built light of that type. Each file then has `#define LP(f) offsetof(T, f)`
 * for its table. */
#define PM_LIGHT_PARAMS(T)                                                                                    \
    _Static_assert(sizeof(T) <= PM_LIGHT_PARAM_BYTES, #T " must fit pm_light_desc.prm (PM_LIGHT_PARAM_BYTES)"); \
    _Static_assert(_Alignof(T) <= 16, #T " must fit the alignment of pm_light_desc.prm");                    \
    static inline const T *prm_of(const pm_light *l) { return (const T *)(const void *)l->prm; }

/* For the light types' parameter tables. */
#define LIGHT_BIG 1e7
#define LIGHT_REQ PM_PF_REQUIRED

/* A direction uniform in the cone around f->n with 1 - cos θmax = omc; density 1/(2π·omc). */
static inline float3 pm_light_sample_cone(const pm_frame *f, double omc, pm_float2 u)
{
    double omc_t = u.u * omc;                    /* 1 - cos θ, uniform in [0, omc] */
    double sin_t = sqrt(fmax(0.0, omc_t * (2.0 - omc_t)));
    double cos_t = 1.0 - omc_t, phi = 2.0 * M_PI * u.v;
    float3 local = f3((float)(sin_t * cos(phi)), (float)(sin_t * sin(phi)), (float)cos_t);
    return f3_norm(pm_frame_to_world(f, local));
}

/* A shape light's emission from point out->p with normal n: a cosine-distributed direction
 * around n and the weight Le cos / (1/A · cos/π) = Le · A · π; false for a degenerate sample. */
static inline bool pm_light_emit_cosine(pm_light_le_sample *out, float3 n, pm_float2 u, rgb radiance, float area)
{
    out->n = n;
    pm_frame f = pm_frame_from_normal(n);
    float3 local = pm_sample_cosine_hemisphere(u);
    if (local.z <= 0.0f) return false;
    out->dir = pm_frame_to_world(&f, local);
    out->weight = f3_scale(radiance, area * PM_PI);
    return true;
}

/* Aimed emission of shape lights (area, sphere, emissive; pm_light_ops.le_origin/le_toward/
 * pdf_le): the origin as sample_le draws it (uniform by area), the cosine density of its
 * direction, and Le·cos toward d with k = cos·A (the weight Le·cos / (1/A · pdf)). */
static inline bool pm_light_shape_le_origin(const pm_light *l, const pm_scene *s, pm_float2 u1, pm_light_le_sample *o)
{
    const pm_float2 mid = {0.5f, 0.5f};
    return l->area > 0.0f && l->ops->sample_le(l, s, u1, mid, o);
}
static inline double pm_light_cosine_pdf_le(const pm_light *l, const pm_light_le_sample *smp)
{
    double c = f3_dot(smp->dir, smp->n);
    return c > 0.0 ? c / M_PI : 0.0;
}
static inline bool pm_light_shape_le_toward(const pm_light *l, const pm_light_le_sample *o, float3 d, rgb *flux, double *k)
{
    float cos_l = f3_dot(d, o->n);
    if (cos_l <= 0.0f) return false;
    *flux = l->ops->le(l, o->p, o->n, d);
    *k = (double)cos_l * l->area;
    return true;
}
#define PM_LIGHT_SHAPE_AIM                                                                                    \
    .pdf_le = pm_light_cosine_pdf_le, .aim = PM_LIGHT_AIM_DIRECTION, .le_origin = pm_light_shape_le_origin, \
    .le_toward = pm_light_shape_le_toward

/* Aimed emission of positional lights (point, spot): from the position p toward any x, with
 * the intensity there (sample_li's irradiance at unit distance along x) and k = 1. */
static inline bool pm_light_point_le_origin(float3 p, pm_light_le_sample *o)
{
    o->p = p;
    o->n = f3s(0.0f);
    o->dir = f3s(0.0f);
    return true;
}
static inline bool pm_light_point_le_toward(const pm_light *l, const pm_light_le_sample *o, float3 x, rgb *flux, double *k)
{
    pm_light_li_sample li;
    if (!l->ops->sample_li(l, f3_add(o->p, x), (pm_float2){0.5f, 0.5f}, &li)) return false;
    *flux = li.li;
    *k = 1.0;
    return true;
}

/* Density of a direction d uniform in the cone around axis with 1 - cos θmax = omc. */
static inline double pm_light_cone_pdf(float3 axis, double omc, float3 d)
{
    float3 e = f3_sub(d, axis);
    return 0.5 * (double)f3_len2(e) <= omc ? 1.0 / (2.0 * M_PI * omc) : 0.0;
}

/* The power of a surface emitting radiance Le uniformly on one side: Le · A · π. */
static inline rgb pm_light_diffuse_power(rgb radiance, float area) { return f3_scale(radiance, area * PM_PI); }

/* 1 - cos θ of the cone a sphere (centre c, radius r) subtends from p; false if p is inside. */
static inline bool pm_light_sphere_cone(float3 p, float3 c, float r, double *omc, float3 *axis)
{
    double dx = (double)c.x - p.x, dy = (double)c.y - p.y, dz = (double)c.z - p.z;
    double d2 = dx * dx + dy * dy + dz * dz, r2 = (double)r * r;
    if (!(d2 > r2)) return false;
    double sin2 = r2 / d2;
    *omc = sin2 / (1.0 + sqrt(1.0 - sin2));
    double d = sqrt(d2);
    *axis = f3((float)(dx / d), (float)(dy / d), (float)(dz / d));
    return true;
}

/* The sphere light's point sampling (sphere.c), for emissive spheres too: a direction
 * uniform in the cone the sphere (c, r) of radiance L subtends from p; false inside it. */
bool pm_sphere_light_sample_li(float3 c, float r, rgb L, float3 p, pm_float2 u, pm_light_li_sample *out);
float pm_sphere_light_pdf_li(float3 c, float r, float3 p);

/* pbrt's spot falloff: smoothstep from cos_outer (0) to cos_inner (1) in cos θ. */
static inline float pm_spot_falloff(const pm_light *l, float cos_t)
{
    if (cos_t >= l->cos_inner) return 1.0f;
    if (cos_t <= l->cos_outer) return 0.0f;
    float t = (cos_t - l->cos_outer) / (l->cos_inner - l->cos_outer);
    return t * t * (3.0f - 2.0f * t);
}

#endif
