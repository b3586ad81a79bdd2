/* oren_nayar.c — rough diffuse reflection, the qualitative Oren-Nayar model (Oren & Nayar 1994,
 * as in pbrt): f = ρ/π (A + B max(0, cos(φi - φo)) sin α tan β), α = max(θi, θo),
 * β = min(θi, θo), A = 1 - σ²/(2(σ² + 0.33)), B = 0.45 σ²/(σ² + 0.09), σ the standard deviation
 * of the facet slope angle. σ = 0 is Lambert. Cosine-weighted sampling. Not LAMBERTIAN: the
 * value depends on the directions. */
#include "pm_bsdf.h"
#include "pm_sampling.h"
#include "pm_texture.h"

typedef struct {
    pm_rgb_tex albedo;
    float sigma_deg;
} oren_nayar_params;
_Static_assert(sizeof(oren_nayar_params) <= PM_MATERIAL_PARAM_BYTES, "parameters must fit pm_material.params");

static const pm_param params[] = {
    {"albedo", PM_P_RGB_TEX, offsetof(oren_nayar_params, albedo), {0.5, 0.5, 0.5}, 0, 1, 0, NULL,
     "diffuse reflectance per channel, in [0, 1] (or a texture)"},
    {"sigma_deg", PM_P_FLOAT, offsetof(oren_nayar_params, sigma_deg), {20, 0, 0}, 0, 90, 0, NULL,
     "roughness σ: standard deviation of the facet slope angle, in degrees (0 = Lambert)"},
    PM_PARAM_END};

static unsigned flags(const void *p)
{
    const oren_nayar_params *op = p;
    return pm_tex_maybe_nonzero(&op->albedo) ? (PM_BSDF_DIFFUSE | PM_BSDF_REFLECTION) : PM_BSDF_REFLECTION;
}

static float on_factor(const oren_nayar_params *op, float3 wo, float3 wi)
{
    float s = op->sigma_deg * (PM_PI / 180.0f), s2 = s * s;
    float A = 1.0f - s2 / (2.0f * (s2 + 0.33f)), B = 0.45f * s2 / (s2 + 0.09f);
    float sin_i = pm_safe_sqrt(1.0f - wi.z * wi.z), sin_o = pm_safe_sqrt(1.0f - wo.z * wo.z);
    float max_cos = 0.0f;
    if (sin_i > 1e-4f && sin_o > 1e-4f) /* cos(φi - φo) from the tangential components */
        max_cos = fmaxf(0.0f, (wi.x * wo.x + wi.y * wo.y) / (sin_i * sin_o));
    float sin_a, tan_b;
    if (wi.z > wo.z) { /* θi < θo: α = θo, β = θi */
        sin_a = sin_o;
        tan_b = sin_i / wi.z;
    } else {
        sin_a = sin_i;
        tan_b = sin_o / wo.z;
    }
    return A + B * max_cos * sin_a * tan_b;
}

static rgb eval(const void *p, const pm_shading_ctx *ctx, float3 wo, float3 wi)
{
    const oren_nayar_params *op = p;
    if (wo.z <= 0.0f || wi.z <= 0.0f) return f3s(0.0f);
    return f3_scale(pm_tex_rgb(ctx, &op->albedo), PM_INV_PI * on_factor(op, wo, wi));
}

static float pdf(const void *p, const pm_shading_ctx *ctx, float3 wo, float3 wi)
{
    if (wo.z <= 0.0f || wi.z <= 0.0f) return 0.0f;
    return wi.z * PM_INV_PI;
}

static bool sample(const void *p, const pm_shading_ctx *ctx, float3 wo, float u1, pm_float2 u2, pm_bsdf_sample *out)
{
    const oren_nayar_params *op = p;
    if (wo.z <= 0.0f) return false;
    out->wi = pm_sample_cosine_hemisphere(u2);
    out->pdf = out->wi.z * PM_INV_PI;
    if (out->pdf <= 0.0f) return false;
    /* f·cos/pdf = ρ · (A + B ...). */
    out->weight = f3_scale(pm_tex_rgb(ctx, &op->albedo), on_factor(op, wo, out->wi));
    out->lobe = PM_BSDF_DIFFUSE | PM_BSDF_REFLECTION;
    out->eta = 1.0f;
    return true;
}

const pm_bsdf_type pm_bsdf_oren_nayar = {
    "oren_nayar", "rough diffuse reflector (qualitative Oren-Nayar; roughness σ in degrees)", params, NULL, flags, eval,
    pdf, sample, 0,
};
