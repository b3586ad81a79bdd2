/* conductor.c — metals: conductor Fresnel (complex index η + ik per channel, from a measured
 * preset or given explicitly) on a microfacet surface,
 *     f = reflectance · F_conductor(wo·h) · D(h) · G / (4 cos θo cos θi),
 * GGX by default (anisotropic with roughness_t; the tangent is the shading frame's s axis).
 * roughness 0 (beckmann or ggx) is a smooth metal: a delta reflection weighted by F(cos θo). */
#include "fresnel_model.h"
#include "microfacet.h"
#include "pm_texture.h"

typedef struct {
    int preset;
    rgb eta, k;
    pm_rgb_tex reflectance;
    pm_mf_params mf;
} conductor_params;
_Static_assert(sizeof(conductor_params) <= PM_MATERIAL_PARAM_BYTES, "parameters must fit pm_material.params");

static const pm_param params[] = {
    PM_METAL_PARAM_LINES(conductor_params, preset, eta, k),
    {"reflectance", PM_P_RGB_TEX, offsetof(conductor_params, reflectance), {1, 1, 1}, 0, 1, 0, NULL,
     "tint multiplying the Fresnel term (or a texture)"},
    {"distribution", PM_P_ENUM, offsetof(conductor_params, mf.distribution), {PM_MF_GGX, 0, 0}, 0, 0, 0, pm_mf_names,
     "microfacet distribution: blinn (exponent), beckmann or ggx (roughness)"},
    {"exponent", PM_P_FLOAT, offsetof(conductor_params, mf.exponent), {100, 0, 0}, 0, 1e5, 0, NULL,
     "Blinn exponent e of D ∝ cos^e θh (blinn only; larger is smoother)"},
    {"roughness", PM_P_FLOAT, offsetof(conductor_params, mf.roughness), {0.1, 0, 0}, 0, 1, 0, NULL,
     "roughness α (beckmann, ggx; α along the tangent s for anisotropic ggx); 0 = polished (a mirror)"},
    {"roughness_t", PM_P_FLOAT, offsetof(conductor_params, mf.roughness_t), {-1, 0, 0}, 1e-3, 1, PM_PF_AUTO, NULL,
     "ggx only: α along the bitangent t (default: same as roughness, isotropic)"},
    PM_PARAM_END};

static bool smooth(const conductor_params *cp) { return cp->mf.distribution != PM_MF_BLINN && cp->mf.roughness <= 0.0f; }

static int check(const void *p, const char **name, const char **msg)
{
    const conductor_params *cp = p;
    if (pm_metal_check(cp->preset, cp->eta, cp->k, name, msg)) return -1;
    if (pm_mf_check(&cp->mf, name, msg)) return -1;
    if (smooth(cp) && cp->mf.roughness_t >= 0.0f) {
        *name = "roughness_t";
        *msg = "a polished conductor (roughness 0) cannot be anisotropic";
        return -1;
    }
    return 0;
}

static rgb fresnel(const conductor_params *cp, float cos_i)
{
    rgb eta = cp->eta, k = cp->k;
    pm_metal_preset(cp->preset, &eta, &k);
    return pm_fresnel_conductor(cos_i, eta, k);
}

static unsigned flags(const void *p)
{
    const conductor_params *cp = p;
    if (!pm_tex_maybe_nonzero(&cp->reflectance)) return PM_BSDF_REFLECTION;
    return (smooth(cp) ? PM_BSDF_SPECULAR : PM_BSDF_GLOSSY) | PM_BSDF_REFLECTION;
}

static rgb eval(const void *p, const pm_shading_ctx *ctx, float3 wo, float3 wi)
{
    const conductor_params *cp = p;
    if (smooth(cp) || wo.z <= 0.0f || wi.z <= 0.0f) return f3s(0.0f);
    pm_microfacet m = pm_mf_from_params(&cp->mf);
    float coh;
    float f = pm_mf_reflect_f(&m, wo, wi, &coh);
    if (f <= 0.0f) return f3s(0.0f);
    return f3_scale(f3_mul(pm_tex_rgb(ctx, &cp->reflectance), fresnel(cp, coh)), f);
}

static float pdf(const void *p, const pm_shading_ctx *ctx, float3 wo, float3 wi)
{
    const conductor_params *cp = p;
    if (smooth(cp) || wo.z <= 0.0f || wi.z <= 0.0f) return 0.0f;
    pm_microfacet m = pm_mf_from_params(&cp->mf);
    return pm_mf_reflect_pdf(&m, wo, wi);
}

static bool sample(const void *p, const pm_shading_ctx *ctx, float3 wo, float u1, pm_float2 u2, pm_bsdf_sample *out)
{
    const conductor_params *cp = p;
    if (wo.z <= 0.0f) return false;
    out->eta = 1.0f;
    if (smooth(cp)) {
        out->wi = f3(-wo.x, -wo.y, wo.z);
        out->pdf = 1.0f;
        out->weight = f3_mul(pm_tex_rgb(ctx, &cp->reflectance), fresnel(cp, wo.z));
        out->lobe = PM_BSDF_SPECULAR | PM_BSDF_REFLECTION;
        return true;
    }
    pm_microfacet m = pm_mf_from_params(&cp->mf);
    if (!pm_mf_sample_reflect(&m, wo, u2, &out->wi)) return false;
    out->pdf = pm_mf_reflect_pdf(&m, wo, out->wi);
    if (!(out->pdf > 0.0f)) return false;
    out->weight = f3_scale(eval(p, ctx, wo, out->wi), out->wi.z / out->pdf);
    out->lobe = PM_BSDF_GLOSSY | PM_BSDF_REFLECTION;
    return true;
}

const pm_bsdf_type pm_bsdf_conductor = {
    "conductor", "metal: conductor Fresnel (preset or eta/k) on a microfacet surface; roughness 0 is polished", params,
    check, flags, eval, pdf, sample, 0,
};
