/* light.c — the public light functions: dispatch to the light type's operations (with the
 * defaults of optional ones). */
#include "../scene_internal.h"

pm_light_type pm_light_get_type(const pm_light *l) { return l->type; }
bool pm_light_is_delta(const pm_light *l) { return l->ops->delta; }
bool pm_light_is_infinite(const pm_light *l) { return l->ops->infinite; }
rgb pm_light_power(const pm_light *l) { return l->power; }

bool pm_light_sample_li(const pm_light *l, float3 p, pm_float2 u, pm_light_li_sample *out)
{
    return l->ops->sample_li(l, p, u, out);
}
float pm_light_pdf_li(const pm_light *l, float3 p, float3 wi, float3 q, float3 nq)
{
    return l->ops->pdf_li ? l->ops->pdf_li(l, p, wi, q, nq) : 0.0f;
}
rgb pm_light_le(const pm_light *l, float3 q, float3 nq, float3 w)
{
    return l->ops->le ? l->ops->le(l, q, nq, w) : f3s(0.0f);
}
bool pm_light_sample_le(const pm_light *l, const pm_scene *s, pm_float2 u1, pm_float2 u2, pm_light_le_sample *out)
{
    return l->ops->sample_le(l, s, u1, u2, out);
}

pm_light_aim pm_light_aim_kind(const pm_light *l)
{
    return l->ops->le_origin && l->ops->le_toward && l->ops->pdf_le ? l->ops->aim : PM_LIGHT_AIM_NONE;
}
double pm_light_pdf_le(const pm_light *l, const pm_light_le_sample *smp)
{
    return l->ops->pdf_le ? l->ops->pdf_le(l, smp) : -1.0;
}
bool pm_light_le_origin(const pm_light *l, const pm_scene *s, pm_float2 u1, pm_light_le_sample *o)
{
    return pm_light_aim_kind(l) != PM_LIGHT_AIM_NONE && l->ops->le_origin(l, s, u1, o);
}
bool pm_light_le_toward(const pm_light *l, const pm_light_le_sample *o, float3 x, rgb *flux, double *k)
{
    return pm_light_aim_kind(l) != PM_LIGHT_AIM_NONE && l->ops->le_toward(l, o, x, flux, k);
}
