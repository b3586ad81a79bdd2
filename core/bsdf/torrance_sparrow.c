/* torrance_sparrow.c — glossy reflection from a microfacet surface (Torrance & Sparrow 1967,
 * with Blinn's distribution as in the thesis by default):
 *     f = ks · F(wo·h) · D(h) · G(wo, wi) / (4 cos θo cos θi),   h = (wo + wi)/|wo + wi|.
 * A pure specular-glossy lobe (no diffuse part; see cook_torrance for that). Samples wi by
 * reflecting wo about a sampled microfacet normal. Energy ≤ ks: the microfacet lobe only loses
 * energy (shadowing, Fresnel < 1). */
#include "fresnel_model.h"
#include "microfacet.h"
#include "pm_texture.h"

typedef struct {
    pm_rgb_tex specular;
    pm_mf_params mf;
    pm_fresnel_params fr;
} ts_params;
_Static_assert(sizeof(ts_params) <= PM_MATERIAL_PARAM_BYTES, "parameters must fit pm_material.params");

static const pm_param params[] = {
    {"specular", PM_P_RGB_TEX, offsetof(ts_params, specular), {1, 1, 1}, 0, 1, 0, NULL,
     "specular colour ks (multiplies the Fresnel term; or a texture)"},
    PM_MF_PARAM_LINES(ts_params, mf, PM_MF_BLINN, 0.2),
    PM_FRESNEL_PARAM_LINES(ts_params, fr),
    PM_PARAM_END};

static int check(const void *p, const char **name, const char **msg)
{
    const ts_params *tp = p;
    return pm_mf_fresnel_check(&tp->mf, &tp->fr, name, msg);
}

static unsigned flags(const void *p)
{
    const ts_params *tp = p;
    return pm_mf_mix_flags(NULL, &tp->specular);
}

static rgb eval(const void *p, const pm_shading_ctx *ctx, float3 wo, float3 wi)
{
    const ts_params *tp = p;
    if (wo.z <= 0.0f || wi.z <= 0.0f) return f3s(0.0f);
    pm_microfacet m = pm_mf_from_params(&tp->mf);
    float coh;
    float f = pm_mf_reflect_f(&m, wo, wi, &coh);
    if (f <= 0.0f) return f3s(0.0f);
    rgb F = pm_fresnel_model_eval(&tp->fr, coh);
    return f3_scale(f3_mul(pm_tex_rgb(ctx, &tp->specular), F), f);
}

static float pdf(const void *p, const pm_shading_ctx *ctx, float3 wo, float3 wi)
{
    const ts_params *tp = p;
    if (wo.z <= 0.0f || wi.z <= 0.0f) return 0.0f;
    pm_microfacet m = pm_mf_from_params(&tp->mf);
    return pm_mf_reflect_pdf(&m, wo, wi);
}

static bool sample(const void *p, const pm_shading_ctx *ctx, float3 wo, float u1, pm_float2 u2, pm_bsdf_sample *out)
{
    const ts_params *tp = p;
    if (wo.z <= 0.0f) return false;
    pm_microfacet m = pm_mf_from_params(&tp->mf);
    if (!pm_mf_sample_reflect(&m, wo, u2, &out->wi)) return false;
    out->pdf = pm_mf_reflect_pdf(&m, wo, out->wi);
    if (!(out->pdf > 0.0f)) return false;
    out->weight = f3_scale(eval(p, ctx, wo, out->wi), out->wi.z / out->pdf);
    out->lobe = PM_BSDF_GLOSSY | PM_BSDF_REFLECTION;
    out->eta = 1.0f;
    return true;
}

const pm_bsdf_type pm_bsdf_torrance_sparrow = {
    "torrance_sparrow", "glossy microfacet reflection F·D·G/(4 cos θo cos θi) (Torrance-Sparrow)", params, check, flags,
    eval, pdf, sample, 0,
};
