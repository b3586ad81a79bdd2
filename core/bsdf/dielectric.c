/* dielectric.c — smooth dielectric interface (glass, water): Fresnel-weighted choice between
 * specular reflection and refraction (Snell), total internal reflection. Radiance crossing the
 * interface is scaled by 1/η² (non-symmetric BSDF for radiance; photons use the adjoint, see
 * the `adjoint` convention in pm_bsdf_sample: callers that trace importance-carrying photons
 * undo the scaling with eta²). */
#include "pm_bsdf.h"

typedef struct {
    float ior;
    rgb reflectance, transmittance;
} dielectric_params;

static const pm_param params[] = {
    {"ior", PM_P_FLOAT, offsetof(dielectric_params, ior), {1.5, 0, 0}, 1.0, 10.0, 0, NULL,
     "index of refraction of the inside relative to the outside (>= 1)"},
    {"reflectance", PM_P_RGB, offsetof(dielectric_params, reflectance), {1, 1, 1}, 0, 1, 0, NULL,
     "tint of the reflected part"},
    {"transmittance", PM_P_RGB, offsetof(dielectric_params, transmittance), {1, 1, 1}, 0, 1, 0, NULL,
     "tint of the refracted part"},
    PM_PARAM_END};

static unsigned flags(const void *p)
{
    return PM_BSDF_SPECULAR | PM_BSDF_REFLECTION | PM_BSDF_TRANSMISSION;
}
static rgb eval(const void *p, const pm_shading_ctx *ctx, float3 wo, float3 wi) { return f3s(0.0f); }
static float pdf(const void *p, const pm_shading_ctx *ctx, float3 wo, float3 wi) { return 0.0f; }

static bool sample(const void *p, const pm_shading_ctx *ctx, float3 wo, float u1, pm_float2 u2, pm_bsdf_sample *out)
{
    const dielectric_params *dp = p;
    float eta = dp->ior;
    float F = pm_fresnel_dielectric(wo.z, eta);
    if (u1 < F) {
        out->wi = f3(-wo.x, -wo.y, wo.z);
        out->pdf = F;
        out->weight = dp->reflectance;
        out->lobe = PM_BSDF_SPECULAR | PM_BSDF_REFLECTION;
        out->eta = 1.0f;
        return true;
    }
    bool entering = wo.z > 0.0f;
    float eta_rel = entering ? eta : 1.0f / eta; /* n_t / n_i */
    float3 n = entering ? f3(0, 0, 1) : f3(0, 0, -1);
    float3 wt;
    if (!pm_refract(wo, n, eta_rel, &wt)) return false; /* cannot happen when F < 1 */
    out->wi = wt;
    out->pdf = 1.0f - F;
    /* Radiance is compressed by (n_i/n_t)^2 when entering a denser medium. */
    out->weight = f3_scale(dp->transmittance, 1.0f / (eta_rel * eta_rel));
    out->lobe = PM_BSDF_SPECULAR | PM_BSDF_TRANSMISSION;
    out->eta = eta_rel;
    return true;
}

const pm_bsdf_type pm_bsdf_dielectric = {
    "dielectric", "smooth dielectric: Fresnel reflection and refraction", params, NULL, flags, eval, pdf, sample, 0,
};
