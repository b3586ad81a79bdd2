/* directional.c — the distant light: irradiance E from one direction. A delta light; shadow
 * rays go to a point past the whole scene. Photons start on a disc perpendicular to the
 * direction, covering the geometry's bounding sphere and placed outside it (pm_light_prepare),
 * so the emitted power is E times the disc's area. */
#include "light_util.h"

static bool sample_li(const pm_light *l, float3 p, pm_float2 u, pm_light_li_sample *out)
{
    out->wi = f3_neg(l->prm.direction);
    /* Far enough to leave the bounding sphere from anywhere inside it, finite for Embree. */
    float reach = f3_len(f3_sub(p, l->disc_center)) + l->far_dist;
    out->dist = INFINITY;
    out->p = f3_madd(p, out->wi, reach);
    out->li = l->prm.irradiance;
    out->pdf = 1.0f;
    out->delta = true;
    return isfinite(reach);
}

static bool sample_le(const pm_light *l, const pm_scene *s, pm_float2 u1, pm_float2 u2, pm_light_le_sample *out)
{
    pm_float2 d = pm_sample_concentric_disc(u1);
    float r = l->disc_radius;
    out->p = f3_add(l->disc_center, f3_add(f3_scale(l->frame.s, d.u * r), f3_scale(l->frame.t, d.v * r)));
    out->n = f3s(0.0f);
    out->dir = l->prm.direction;
    out->weight = f3_scale(l->prm.irradiance, PM_PI * r * r);
    return true;
}

static rgb power(const pm_light *l, const pm_scene *s)
{
    return f3_scale(l->prm.irradiance, PM_PI * l->disc_radius * l->disc_radius);
}

const pm_light_ops pm_directional_light_ops = {true, sample_li, NULL, NULL, sample_le, power, NULL, NULL, false};
