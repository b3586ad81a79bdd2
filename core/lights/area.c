/* area.c — the rectangular area light: a one-sided quad of uniform radiance, emitting on the
 * side of edge1 × edge2. Point sampling is uniform by area (converted to solid angle);
 * emission is a uniform point and a cosine-weighted direction. */
#include "../scene_internal.h"

static bool sample_li(const pm_light *l, float3 p, pm_float2 u, pm_light_li_sample *out)
{
    float3 q = pm_sample_rectangle(l->prm.origin, l->prm.edge1, l->prm.edge2, u);
    float3 d = f3_sub(q, p);
    float dist2 = f3_len2(d);
    if (!(dist2 > 0.0f)) return false;
    float dist = sqrtf(dist2);
    float3 wi = f3_scale(d, 1.0f / dist);
    float cos_l = -f3_dot(wi, l->normal);
    if (cos_l <= 0.0f) return false; /* the back of the light */
    out->wi = wi;
    out->dist = dist;
    out->p = q;
    out->li = l->prm.radiance;
    out->pdf = dist2 / (cos_l * l->area);
    out->delta = false;
    return isfinite(out->pdf) && out->pdf > 0.0f;
}

static float pdf_li(const pm_light *l, float3 p, float3 wi, float3 q, float3 nq)
{
    float cos_l = -f3_dot(wi, l->normal);
    if (cos_l <= 0.0f) return 0.0f;
    return f3_len2(f3_sub(q, p)) / (cos_l * l->area);
}

static rgb le(const pm_light *l, float3 q, float3 nq, float3 w)
{
    return f3_dot(w, l->normal) > 0.0f ? l->prm.radiance : f3s(0.0f);
}

static bool sample_le(const pm_light *l, const pm_scene *s, pm_float2 u1, pm_float2 u2, pm_light_le_sample *out)
{
    out->p = pm_sample_rectangle(l->prm.origin, l->prm.edge1, l->prm.edge2, u1);
    out->n = l->normal;
    pm_frame f = pm_frame_from_normal(l->normal);
    float3 local = pm_sample_cosine_hemisphere(u2);
    if (local.z <= 0.0f) return false;
    out->dir = pm_frame_to_world(&f, local);
    /* Le cos / (1/A · cos/π) = Le · A · π */
    out->weight = f3_scale(l->prm.radiance, l->area * PM_PI);
    return true;
}

static rgb power(const pm_light *l, const pm_scene *s) { return f3_scale(l->prm.radiance, l->area * PM_PI); }

const pm_light_ops pm_area_light_ops = {false, sample_li, pdf_li, le, sample_le, power, NULL, NULL, false};
