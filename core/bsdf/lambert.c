/* lambert.c — the ideal diffuse reflector: f = albedo / π, cosine-weighted sampling. The albedo
 * may be a texture. */
#include "pm_bsdf.h"
#include "pm_sampling.h"
#include "pm_texture.h"

typedef struct { pm_rgb_tex albedo; } lambert_params;

static const pm_param params[] = {
    {"albedo", PM_P_RGB_TEX, offsetof(lambert_params, albedo), {0.5, 0.5, 0.5}, 0, 1, 0, NULL,
     "diffuse reflectance per channel, in [0, 1] (or a texture)"},
    PM_PARAM_END};

static unsigned flags(const void *p)
{
    const lambert_params *lp = p;
    return !pm_tex_maybe_nonzero(&lp->albedo) ? PM_BSDF_REFLECTION : (PM_BSDF_DIFFUSE | PM_BSDF_REFLECTION);
}

static rgb eval(const void *p, const pm_shading_ctx *ctx, float3 wo, float3 wi)
{
    const lambert_params *lp = p;
    if (wo.z <= 0.0f || wi.z <= 0.0f) return f3s(0.0f);
    return f3_scale(pm_tex_rgb(ctx, &lp->albedo), PM_INV_PI);
}

static float pdf(const void *p, const pm_shading_ctx *ctx, float3 wo, float3 wi)
{
    if (wo.z <= 0.0f || wi.z <= 0.0f) return 0.0f;
    return wi.z * PM_INV_PI;
}

static bool sample(const void *p, const pm_shading_ctx *ctx, float3 wo, float u1, pm_float2 u2, pm_bsdf_sample *out)
{
    const lambert_params *lp = p;
    if (wo.z <= 0.0f) return false;
    out->wi = pm_sample_cosine_hemisphere(u2);
    out->pdf = out->wi.z * PM_INV_PI;
    if (out->pdf <= 0.0f) return false;
    out->weight = pm_tex_rgb(ctx, &lp->albedo);
    out->lobe = PM_BSDF_DIFFUSE | PM_BSDF_REFLECTION;
    out->eta = 1.0f;
    return true;
}

const pm_bsdf_type pm_bsdf_lambert = {
    "lambert", "ideal diffuse (Lambertian) reflector", params, NULL, flags, eval, pdf, sample, PM_BSDF_TRAIT_LAMBERTIAN,
};
