/* rough_dielectric.c — frosted glass: microfacet reflection and transmission (Walter, Marschner,
 * Li & Torrance 2007, "Microfacet models for refraction through rough surfaces"), GGX by
 * default. With η' = n(wi side)/n(wo side) and the generalised half vector h ∝ wo + η' wi:
 *     reflection:   f = kr · F(wo·h) D(h) G / (4 |cos θo| |cos θi|)
 *     transmission: f = kt · (1 - F(wo·h)) D(h) G |wi·h| |wo·h| / (|cos θo| |cos θi| (wi·h + wo·h/η')²) / η'²
 * The last 1/η'² is the radiance convention of `dielectric`: radiance is compressed entering a
 * denser medium. Photon tracing multiplies transmitted weights by bs.eta² = η'² to carry flux.
 * Sampling: a visible microfacet normal from wo, then reflect with probability F(wo·h), else
 * refract about it. */
#include "microfacet.h"
#include "pm_sampling.h"

typedef struct {
    float ior;
    rgb reflectance, transmittance;
    pm_mf_params mf;
} rd_params;
_Static_assert(sizeof(rd_params) <= PM_MATERIAL_PARAM_BYTES, "parameters must fit pm_material.params");

static const pm_param params[] = {
    {"ior", PM_P_FLOAT, offsetof(rd_params, ior), {1.5, 0, 0}, 1.0, 10.0, 0, NULL,
     "index of refraction of the inside relative to the outside (>= 1)"},
    {"reflectance", PM_P_RGB, offsetof(rd_params, reflectance), {1, 1, 1}, 0, 1, 0, NULL, "tint of the reflected part"},
    {"transmittance", PM_P_RGB, offsetof(rd_params, transmittance), {1, 1, 1}, 0, 1, 0, NULL,
     "tint of the refracted part"},
    PM_MF_PARAM_LINES(rd_params, mf, PM_MF_GGX, 0.1),
    PM_PARAM_END};

static int check(const void *p, const char **name, const char **msg)
{
    const rd_params *rp = p;
    return pm_mf_check(&rp->mf, name, msg);
}

static unsigned flags(const void *p)
{
    return PM_BSDF_GLOSSY | PM_BSDF_REFLECTION | PM_BSDF_TRANSMISSION;
}

/* The microfacet normal (z > 0) of the pair, the relative index η' = n_i/n_o, and whether the
 * pair is a valid reflection or transmission configuration. */
static bool half_vector(const rd_params *rp, float3 wo, float3 wi, float3 *wh, float *etap, bool *reflect)
{
    if (wo.z == 0.0f || wi.z == 0.0f) return false;
    *reflect = wo.z * wi.z > 0.0f;
    *etap = 1.0f;
    if (!*reflect) *etap = wo.z > 0.0f ? rp->ior : 1.0f / rp->ior;
    float3 h = f3_add(wo, f3_scale(wi, *etap));
    if (f3_len2(h) <= 0.0f) return false;
    h = f3_norm(h);
    if (h.z < 0.0f) h = f3_neg(h);
    if (!(h.z > 0.0f)) return false;
    /* Each direction must see the microfacet from its own side of the macro surface. */
    if (f3_dot(h, wi) * wi.z <= 0.0f || f3_dot(h, wo) * wo.z <= 0.0f) return false;
    *wh = h;
    return true;
}

static rgb eval(const void *p, const pm_shading_ctx *ctx, float3 wo, float3 wi)
{
    const rd_params *rp = p;
    float3 wh;
    float etap;
    bool reflect;
    if (!half_vector(rp, wo, wi, &wh, &etap, &reflect)) return f3s(0.0f);
    pm_microfacet m = pm_mf_from_params(&rp->mf);
    /* For reflection |wo·h| = |wi·h|: the mean keeps eval reciprocal bit for bit. */
    float odh = f3_dot(wo, wh), idh = f3_dot(wi, wh);
    float F = pm_fresnel_dielectric(reflect ? copysignf(0.5f * (fabsf(odh) + fabsf(idh)), odh) : odh, rp->ior);
    float D = pm_mf_D(&m, wh), G = pm_mf_G(&m, wo, wi, wh);
    if (reflect) return f3_scale(rp->reflectance, F * D * G / (4.0f * (fabsf(wo.z) * fabsf(wi.z))));
    float denom = pm_sqr(idh + odh / etap);
    float t = (1.0f - F) * D * G * fabsf(idh * odh / (wi.z * wo.z * denom)) / (etap * etap);
    return f3_scale(rp->transmittance, t);
}

static float pdf(const void *p, const pm_shading_ctx *ctx, float3 wo, float3 wi)
{
    const rd_params *rp = p;
    float3 wh;
    float etap;
    bool reflect;
    if (!half_vector(rp, wo, wi, &wh, &etap, &reflect)) return 0.0f;
    pm_microfacet m = pm_mf_from_params(&rp->mf);
    float F = pm_fresnel_dielectric(f3_dot(wo, wh), rp->ior);
    float pwh = pm_mf_pdf_wh(&m, wo, wh);
    if (reflect) return F * pwh / (4.0f * fabsf(f3_dot(wo, wh)));
    float idh = f3_dot(wi, wh), odh = f3_dot(wo, wh);
    float denom = pm_sqr(idh + odh / etap);
    return (1.0f - F) * pwh * fabsf(idh) / denom;
}

static bool sample(const void *p, const pm_shading_ctx *ctx, float3 wo, float u1, pm_float2 u2, pm_bsdf_sample *out)
{
    const rd_params *rp = p;
    if (wo.z == 0.0f) return false;
    pm_microfacet m = pm_mf_from_params(&rp->mf);
    float3 wh;
    if (!pm_mf_sample_wh(&m, wo, u2, &wh)) return false;
    float odh = f3_dot(wo, wh);
    if (odh * wo.z <= 0.0f) return false; /* all-normal sampling may pick a back-facing facet */
    float F = pm_fresnel_dielectric(odh, rp->ior);
    if (u1 < F) {
        out->wi = f3_reflect(wo, wh);
        if (out->wi.z * wo.z <= 0.0f) return false;
        out->lobe = PM_BSDF_GLOSSY | PM_BSDF_REFLECTION;
        out->eta = 1.0f;
    } else {
        /* Refract about the microfacet, from the side wo is on. */
        float etap = wo.z > 0.0f ? rp->ior : 1.0f / rp->ior;
        float3 n = odh > 0.0f ? wh : f3_neg(wh);
        if (!pm_refract(wo, n, etap, &out->wi)) return false;
        if (out->wi.z * wo.z >= 0.0f) return false;
        out->lobe = PM_BSDF_GLOSSY | PM_BSDF_TRANSMISSION;
        out->eta = etap;
    }
    out->pdf = pdf(p, ctx, wo, out->wi);
    if (!(out->pdf > 0.0f)) return false;
    out->weight = f3_scale(eval(p, ctx, wo, out->wi), fabsf(out->wi.z) / out->pdf);
    return true;
}

const pm_bsdf_type pm_bsdf_rough_dielectric = {
    "rough_dielectric", "rough (frosted) dielectric: microfacet reflection and refraction (Walter et al. 2007)", params,
    check, flags, eval, pdf, sample, 0,
};
