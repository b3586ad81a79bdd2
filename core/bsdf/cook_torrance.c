/* cook_torrance.c — the Cook-Torrance model (Cook & Torrance 1982): a Lambertian base plus a
 * microfacet specular lobe (Beckmann distribution by default, as in the paper), with the
 * normalisation of Walter et al. 2007 (4 instead of π in the denominator):
 *     f = kd (1 - ks)/π + ks · F(wo·h) · D(h) · G / (4 cos θo cos θi).
 * The diffuse part is weighted by (1 - ks) per channel, so the reflected energy stays ≤ 1 for
 * any kd, ks in [0, 1]. Samples one lobe, chosen by the lobes' approximate albedos, and reports
 * the mixture density. */
#include "fresnel_model.h"
#include "microfacet.h"
#include "pm_sampling.h"
#include "pm_texture.h"

typedef struct {
    pm_rgb_tex diffuse, specular;
    pm_mf_params mf;
    pm_fresnel_params fr;
} ct_params;
_Static_assert(sizeof(ct_params) <= PM_MATERIAL_PARAM_BYTES, "parameters must fit pm_material.params");

static const pm_param params[] = {
    {"diffuse", PM_P_RGB_TEX, offsetof(ct_params, diffuse), {0.5, 0.5, 0.5}, 0, 1, 0, NULL,
     "diffuse reflectance kd (weighted by 1 - specular; or a texture)"},
    {"specular", PM_P_RGB_TEX, offsetof(ct_params, specular), {0.3, 0.3, 0.3}, 0, 1, 0, NULL,
     "specular colour ks (multiplies the Fresnel term; or a texture)"},
    PM_MF_PARAM_LINES(ct_params, mf, PM_MF_BECKMANN, 0.2),
    PM_FRESNEL_PARAM_LINES(ct_params, fr),
    PM_PARAM_END};

static int check(const void *p, const char **name, const char **msg)
{
    const ct_params *cp = p;
    return pm_mf_fresnel_check(&cp->mf, &cp->fr, name, msg);
}

static unsigned flags(const void *p)
{
    const ct_params *cp = p;
    return pm_mf_mix_flags(&cp->diffuse, &cp->specular);
}

typedef struct {
    rgb kd, ks; /* kd already multiplied by (1 - ks) */
    float p_spec;
} ct_lobes;

static ct_lobes lobes(const ct_params *cp, const pm_shading_ctx *ctx)
{
    ct_lobes l;
    l.ks = pm_tex_rgb(ctx, &cp->specular);
    l.kd = f3_mul(pm_tex_rgb(ctx, &cp->diffuse), f3_sub(f3s(1.0f), l.ks));
    float ws = f3_avg(l.ks), wd = f3_avg(l.kd);
    l.p_spec = ws + wd > 0.0f ? ws / (ws + wd) : 0.0f;
    /* Neither lobe is starved when both are present. */
    if (ws > 0.0f && wd > 0.0f) l.p_spec = pm_clampf(l.p_spec, 0.1f, 0.9f);
    return l;
}

static rgb eval_l(const ct_params *cp, const ct_lobes *l, float3 wo, float3 wi)
{
    if (wo.z <= 0.0f || wi.z <= 0.0f) return f3s(0.0f);
    rgb f = f3_scale(l->kd, PM_INV_PI);
    pm_microfacet m = pm_mf_from_params(&cp->mf);
    float coh;
    float s = pm_mf_reflect_f(&m, wo, wi, &coh);
    if (s > 0.0f) f = f3_add(f, f3_scale(f3_mul(l->ks, pm_fresnel_model_eval(&cp->fr, coh)), s));
    return f;
}

static float pdf_l(const ct_params *cp, const ct_lobes *l, float3 wo, float3 wi)
{
    if (wo.z <= 0.0f || wi.z <= 0.0f) return 0.0f;
    pm_microfacet m = pm_mf_from_params(&cp->mf);
    float ps = l->p_spec > 0.0f ? pm_mf_reflect_pdf(&m, wo, wi) : 0.0f;
    return l->p_spec * ps + (1.0f - l->p_spec) * wi.z * PM_INV_PI;
}

static rgb eval(const void *p, const pm_shading_ctx *ctx, float3 wo, float3 wi)
{
    ct_lobes l = lobes(p, ctx);
    return eval_l(p, &l, wo, wi);
}

static float pdf(const void *p, const pm_shading_ctx *ctx, float3 wo, float3 wi)
{
    ct_lobes l = lobes(p, ctx);
    return pdf_l(p, &l, wo, wi);
}

static bool sample(const void *p, const pm_shading_ctx *ctx, float3 wo, float u1, pm_float2 u2, pm_bsdf_sample *out)
{
    const ct_params *cp = p;
    if (wo.z <= 0.0f) return false;
    ct_lobes l = lobes(cp, ctx);
    if (l.p_spec <= 0.0f && f3_is_zero(l.kd)) return false;
    bool spec;
    if (!pm_mf_sample_mix(&cp->mf, l.p_spec, wo, u1, u2, &out->wi, &spec)) return false;
    out->pdf = pdf_l(cp, &l, wo, out->wi);
    if (!(out->pdf > 0.0f) || out->wi.z <= 0.0f) return false;
    out->weight = f3_scale(eval_l(cp, &l, wo, out->wi), out->wi.z / out->pdf);
    out->lobe = (spec ? PM_BSDF_GLOSSY : PM_BSDF_DIFFUSE) | PM_BSDF_REFLECTION;
    out->eta = 1.0f;
    return true;
}

const pm_bsdf_type pm_bsdf_cook_torrance = {
    "cook_torrance", "diffuse base plus microfacet specular (Cook-Torrance)", params, check, flags, eval, pdf, sample, 0,
};
