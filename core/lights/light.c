/* light.c — the public light functions: dispatch to the light type's operations. */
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
