/* plastic.c — a diffuse base under a glossy dielectric coat (varnished wood, plastics):
 *     f = ks · F(wo·h) · D(h) · G / (4 cos θo cos θi)  +  kd/π · (1 - F(cos θo)) (1 - F(cos θi)),
 * F the dielectric Fresnel of the coat (ior). Light the coat reflects does not reach the base,
 * on the way in and out, so the two lobes together reflect ≤ 1 (checked numerically in
 * test_bsdf.c) and the BRDF stays reciprocal. Samples one lobe, chosen by its approximate
 * albedo (ks·F(cos θo) against kd·(1 - F(cos θo)), each at least 25 % when present), and
 * reports the mixture density. */
#include "microfacet.h"
#include "pm_sampling.h"
#include "pm_texture.h"

typedef struct {
    pm_rgb_tex diffuse, specular;
    float ior;
    pm_mf_params mf;
} plastic_params;
_Static_assert(sizeof(plastic_params) <= PM_MATERIAL_PARAM_BYTES, "parameters must fit pm_material.params");

static const pm_param params[] = {
    {"diffuse", PM_P_RGB_TEX, offsetof(plastic_params, diffuse), {0.5, 0.5, 0.5}, 0, 1, 0, NULL,
     "reflectance kd of the base under the coat (or a texture)"},
    {"specular", PM_P_RGB_TEX, offsetof(plastic_params, specular), {1, 1, 1}, 0, 1, 0, NULL,
     "tint ks of the coat's reflection (or a texture)"},
    {"ior", PM_P_FLOAT, offsetof(plastic_params, ior), {1.5, 0, 0}, 1.0, 10.0, 0, NULL,
     "index of refraction of the coat relative to the outside"},
    PM_MF_PARAM_LINES(plastic_params, mf, PM_MF_GGX, 0.1),
    PM_PARAM_END};

static int check(const void *p, const char **name, const char **msg)
{
    const plastic_params *pp = p;
    return pm_mf_check(&pp->mf, name, msg);
}

static unsigned flags(const void *p)
{
    const plastic_params *pp = p;
    return pm_mf_mix_flags(&pp->diffuse, &pp->specular);
}

typedef struct {
    rgb kd, ks;
    float Fo, p_spec;
} plastic_lobes;

static plastic_lobes lobes(const plastic_params *pp, const pm_shading_ctx *ctx, float3 wo)
{
    plastic_lobes l;
    l.kd = pm_tex_rgb(ctx, &pp->diffuse);
    l.ks = pm_tex_rgb(ctx, &pp->specular);
    l.Fo = pm_fresnel_dielectric(fabsf(wo.z), pp->ior);
    float ws = f3_avg(l.ks) * l.Fo, wd = f3_avg(l.kd) * (1.0f - l.Fo);
    l.p_spec = ws + wd > 0.0f ? ws / (ws + wd) : 0.0f;
    if (ws > 0.0f && wd > 0.0f) l.p_spec = pm_clampf(l.p_spec, 0.25f, 0.75f);
    else if (f3_avg(l.ks) > 0.0f && wd > 0.0f) l.p_spec = 0.25f; /* F = 0 (ior 1): keep a lobe for grazing */
    return l;
}

static rgb eval_l(const plastic_params *pp, const plastic_lobes *l, float3 wo, float3 wi)
{
    if (wo.z <= 0.0f || wi.z <= 0.0f) return f3s(0.0f);
    float Fi = pm_fresnel_dielectric(wi.z, pp->ior);
    rgb f = f3_scale(l->kd, PM_INV_PI * ((1.0f - l->Fo) * (1.0f - Fi)));
    pm_microfacet m = pm_mf_from_params(&pp->mf);
    float coh;
    float s = pm_mf_reflect_f(&m, wo, wi, &coh);
    if (s > 0.0f) f = f3_add(f, f3_scale(l->ks, s * pm_fresnel_dielectric(coh, pp->ior)));
    return f;
}

static float pdf_l(const plastic_params *pp, const plastic_lobes *l, float3 wo, float3 wi)
{
    if (wo.z <= 0.0f || wi.z <= 0.0f) return 0.0f;
    pm_microfacet m = pm_mf_from_params(&pp->mf);
    float ps = l->p_spec > 0.0f ? pm_mf_reflect_pdf(&m, wo, wi) : 0.0f;
    return l->p_spec * ps + (1.0f - l->p_spec) * wi.z * PM_INV_PI;
}

static rgb eval(const void *p, const pm_shading_ctx *ctx, float3 wo, float3 wi)
{
    plastic_lobes l = lobes(p, ctx, wo);
    return eval_l(p, &l, wo, wi);
}

static float pdf(const void *p, const pm_shading_ctx *ctx, float3 wo, float3 wi)
{
    plastic_lobes l = lobes(p, ctx, wo);
    return pdf_l(p, &l, wo, wi);
}

static bool sample(const void *p, const pm_shading_ctx *ctx, float3 wo, float u1, pm_float2 u2, pm_bsdf_sample *out)
{
    const plastic_params *pp = p;
    if (wo.z <= 0.0f) return false;
    plastic_lobes l = lobes(pp, ctx, wo);
    bool spec;
    if (!pm_mf_sample_mix(&pp->mf, l.p_spec, wo, u1, u2, &out->wi, &spec)) return false;
    out->pdf = pdf_l(pp, &l, wo, out->wi);
    if (!(out->pdf > 0.0f) || out->wi.z <= 0.0f) return false;
    out->weight = f3_scale(eval_l(pp, &l, wo, out->wi), out->wi.z / out->pdf);
    out->lobe = (spec ? PM_BSDF_GLOSSY : PM_BSDF_DIFFUSE) | PM_BSDF_REFLECTION;
    out->eta = 1.0f;
    return true;
}

const pm_bsdf_type pm_bsdf_plastic = {
    "plastic", "diffuse base under a glossy dielectric coat (energy ≤ 1)", params, check, flags, eval, pdf, sample, 0,
};
