/* mirror.c — perfect specular reflection, either with a plain reflectance or with conductor
 * Fresnel (complex index η + ik per channel; then the reflectance scales the Fresnel term). */
#include "pm_bsdf.h"

typedef struct {
    rgb reflectance;
    rgb eta, k;
    int fresnel;
} mirror_params;

static const pm_param params[] = {
    {"reflectance", PM_P_RGB, offsetof(mirror_params, reflectance), {1, 1, 1}, 0, 1, 0, NULL,
     "reflectance per channel (multiplies the Fresnel term when eta/k are given)"},
    {"eta", PM_P_RGB, offsetof(mirror_params, eta), {0, 0, 0}, 0, 100, 0, NULL,
     "conductor index of refraction (real part) per channel; with k enables conductor Fresnel"},
    {"k", PM_P_RGB, offsetof(mirror_params, k), {0, 0, 0}, 0, 100, 0, NULL, "conductor absorption coefficient per channel"},
    PM_PARAM_END};

static rgb reflect_weight(const mirror_params *mp, float cos_i)
{
    if (mp->eta.x > 0.0f || mp->eta.y > 0.0f || mp->eta.z > 0.0f || mp->k.x > 0.0f)
        return f3_mul(mp->reflectance, pm_fresnel_conductor(cos_i, mp->eta, mp->k));
    return mp->reflectance;
}

static unsigned flags(const void *p)
{
    const mirror_params *mp = p;
    return f3_is_zero(mp->reflectance) ? PM_BSDF_REFLECTION : (PM_BSDF_SPECULAR | PM_BSDF_REFLECTION);
}
static rgb eval(const void *p, const pm_shading_ctx *ctx, float3 wo, float3 wi) { return f3s(0.0f); }
static float pdf(const void *p, const pm_shading_ctx *ctx, float3 wo, float3 wi) { return 0.0f; }

static bool sample(const void *p, const pm_shading_ctx *ctx, float3 wo, float u1, pm_float2 u2, pm_bsdf_sample *out)
{
    const mirror_params *mp = p;
    if (wo.z <= 0.0f) return false;
    out->wi = f3(-wo.x, -wo.y, wo.z);
    out->pdf = 1.0f;
    out->weight = reflect_weight(mp, wo.z);
    out->lobe = PM_BSDF_SPECULAR | PM_BSDF_REFLECTION;
    out->eta = 1.0f;
    return true;
}

const pm_bsdf_type pm_bsdf_mirror = {
    "mirror", "perfect specular reflector (plain reflectance or conductor Fresnel)", params, NULL, flags, eval, pdf, sample, 0,
};
