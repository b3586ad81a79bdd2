/* point.c — the isotropic point light: a delta light, one shadow ray per shading point. */
#include "../scene_internal.h"

static bool sample_li(const pm_light *l, float3 p, pm_float2 u, pm_light_li_sample *out)
{
    float3 d = f3_sub(l->prm.position, p);
    float dist2 = f3_len2(d);
    if (!(dist2 > 0.0f)) return false;
    float dist = sqrtf(dist2);
    out->wi = f3_scale(d, 1.0f / dist);
    out->dist = dist;
    out->p = l->prm.position;
    out->li = f3_scale(l->prm.intensity, 1.0f / dist2);
    out->pdf = 1.0f;
    out->delta = true;
    return isfinite(out->li.x);
}

static bool sample_le(const pm_light *l, const pm_scene *s, pm_float2 u1, pm_float2 u2, pm_light_le_sample *out)
{
    out->p = l->prm.position;
    out->n = f3s(0.0f);
    out->dir = pm_sample_uniform_sphere(u2);
    out->weight = f3_scale(l->prm.intensity, 4.0f * PM_PI);
    return true;
}

static rgb power(const pm_light *l, const pm_scene *s) { return f3_scale(l->prm.intensity, 4.0f * PM_PI); }

const pm_light_ops pm_point_light_ops = {true, sample_li, NULL, NULL, sample_le, power};
