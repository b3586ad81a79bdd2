/* microfacet.c — the microfacet distributions of microfacet.h: D, Smith / V-cavity G, normal
 * sampling and its density, and the reflection lobe built from them. */
#include "microfacet.h"

#include "pm_sampling.h"
#include "pm_texture.h"

const char *const pm_mf_names[] = {"blinn", "beckmann", "ggx", NULL};

pm_microfacet pm_mf_from_params(const pm_mf_params *p)
{
    pm_microfacet m;
    m.kind = p->distribution;
    m.ax = p->roughness;
    m.ay = (p->distribution == PM_MF_GGX && p->roughness_t > 0.0f) ? p->roughness_t : p->roughness;
    m.e = p->exponent;
    return m;
}

int pm_mf_check(const pm_mf_params *p, const char **param_name, const char **message)
{
    if (p->roughness_t >= 0.0f && p->distribution != PM_MF_GGX) {
        *param_name = "roughness_t";
        *message = "only the ggx distribution is anisotropic (roughness_t needs \"distribution\": \"ggx\")";
        return -1;
    }
    return 0;
}

float pm_mf_D(const pm_microfacet *m, float3 wh)
{
    float c = wh.z;
    if (c <= 0.0f) return 0.0f;
    float c2 = c * c;
    switch (m->kind) {
    case PM_MF_BLINN: return (m->e + 2.0f) * PM_INV_2PI * powf(c, m->e);
    case PM_MF_BECKMANN: {
        float a2 = m->ax * m->ax, tan2 = (1.0f - c2) / c2;
        return expf(-tan2 / a2) / (PM_PI * a2 * c2 * c2);
    }
    default: { /* GGX, anisotropic form */
        float x = wh.x / m->ax, y = wh.y / m->ay, d = x * x + y * y + c2;
        return 1.0f / (PM_PI * m->ax * m->ay * d * d);
    }
    }
}

/* Smith Λ(w) (beckmann, ggx). */
static float lambda(const pm_microfacet *m, float3 w)
{
    float z2 = w.z * w.z;
    if (z2 <= 0.0f) return INFINITY;
    if (m->kind == PM_MF_BECKMANN) {
        float tan_t = sqrtf(fmaxf(0.0f, 1.0f - z2)) / fabsf(w.z);
        if (tan_t == 0.0f) return 0.0f;
        float a = 1.0f / (m->ax * tan_t);
        if (a >= 1.6f) { /* rational approximation (Walter et al. 2007), exact enough and stable */
            return 0.0f;
        }
        return (1.0f - 1.259f * a + 0.396f * a * a) / (3.535f * a + 2.181f * a * a);
    }
    float a2t2 = (w.x * w.x * m->ax * m->ax + w.y * w.y * m->ay * m->ay) / z2;
    return 0.5f * (-1.0f + sqrtf(1.0f + a2t2));
}

/* V-cavity masking of w on wh (Torrance-Sparrow, Cook-Torrance). */
static float vcavity_g1(float3 w, float3 wh)
{
    float wdh = fabsf(f3_dot(w, wh));
    if (wdh <= 0.0f) return 0.0f;
    return fminf(1.0f, 2.0f * wh.z * fabsf(w.z) / wdh);
}

float pm_mf_G(const pm_microfacet *m, float3 wo, float3 wi, float3 wh)
{
    /* Each direction must see the front of the microfacet from its own side. */
    if (f3_dot(wo, wh) * wo.z <= 0.0f || f3_dot(wi, wh) * wi.z <= 0.0f) return 0.0f;
    if (m->kind == PM_MF_BLINN) return fminf(vcavity_g1(wo, wh), vcavity_g1(wi, wh));
    return 1.0f / (1.0f + (lambda(m, wo) + lambda(m, wi))); /* bracketed: symmetric in float too */
}

static float3 flip_up(float3 w) { return w.z < 0.0f ? f3_neg(w) : w; }

bool pm_mf_sample_wh(const pm_microfacet *m, float3 wo, pm_float2 u, float3 *wh)
{
    if (wo.z == 0.0f) return false;
    float phi = 2.0f * PM_PI * u.v;
    switch (m->kind) {
    case PM_MF_BLINN: {
        float c = powf(u.u, 1.0f / (m->e + 2.0f)), s = pm_safe_sqrt(1.0f - c * c);
        *wh = f3(s * cosf(phi), s * sinf(phi), c);
        break;
    }
    case PM_MF_BECKMANN: {
        float tan2 = -m->ax * m->ax * logf(1.0f - u.u);
        float c = 1.0f / sqrtf(1.0f + tan2), s = pm_safe_sqrt(1.0f - c * c);
        *wh = f3(s * cosf(phi), s * sinf(phi), c);
        break;
    }
    default: { /* GGX visible normals (Heitz 2018, "Sampling the GGX distribution of visible normals") */
        float3 v = flip_up(wo);
        float3 vh = f3_norm(f3(m->ax * v.x, m->ay * v.y, v.z));
        float len2 = vh.x * vh.x + vh.y * vh.y;
        float3 t1 = len2 > 0.0f ? f3_scale(f3(-vh.y, vh.x, 0.0f), 1.0f / sqrtf(len2)) : f3(1.0f, 0.0f, 0.0f);
        float3 t2 = f3_cross(vh, t1);
        float r = sqrtf(u.u), p1 = r * cosf(phi), p2 = r * sinf(phi);
        float s = 0.5f * (1.0f + vh.z);
        p2 = (1.0f - s) * pm_safe_sqrt(1.0f - p1 * p1) + s * p2;
        float3 nh = f3_add(f3_add(f3_scale(t1, p1), f3_scale(t2, p2)), f3_scale(vh, pm_safe_sqrt(1.0f - p1 * p1 - p2 * p2)));
        *wh = f3_norm(f3(m->ax * nh.x, m->ay * nh.y, fmaxf(1e-7f, nh.z)));
        break;
    }
    }
    return wh->z > 0.0f;
}

float pm_mf_pdf_wh(const pm_microfacet *m, float3 wo, float3 wh)
{
    if (wh.z <= 0.0f || wo.z == 0.0f) return 0.0f;
    if (m->kind != PM_MF_GGX) return pm_mf_D(m, wh) * wh.z;
    float3 v = flip_up(wo);
    float vdh = f3_dot(v, wh);
    if (vdh <= 0.0f) return 0.0f;
    float g1 = 1.0f / (1.0f + lambda(m, v));
    return g1 * vdh * pm_mf_D(m, wh) / v.z;
}

float pm_mf_reflect_f(const pm_microfacet *m, float3 wo, float3 wi, float *cos_oh)
{
    if (wo.z * wi.z <= 0.0f) return 0.0f;
    float3 wh = f3_norm(f3_add(wo, wi));
    if (wh.z < 0.0f) wh = f3_neg(wh);
    if (!(wh.z > 0.0f)) return 0.0f;
    /* |wo·h| = |wi·h| in exact arithmetic; the mean keeps f(wo, wi) = f(wi, wo) bit for bit. */
    if (cos_oh) *cos_oh = 0.5f * (fabsf(f3_dot(wo, wh)) + fabsf(f3_dot(wi, wh)));
    float g = pm_mf_G(m, wo, wi, wh);
    if (g <= 0.0f) return 0.0f;
    return pm_mf_D(m, wh) * g / (4.0f * (fabsf(wo.z) * fabsf(wi.z)));
}

float pm_mf_reflect_pdf(const pm_microfacet *m, float3 wo, float3 wi)
{
    if (wo.z * wi.z <= 0.0f) return 0.0f;
    float3 wh = f3_norm(f3_add(wo, wi));
    if (wh.z < 0.0f) wh = f3_neg(wh);
    float odh = fabsf(f3_dot(wo, wh));
    if (!(wh.z > 0.0f) || odh <= 0.0f) return 0.0f;
    /* Reflection about a microfacet seen from its back never happens in sampling. */
    if (f3_dot(wo, wh) * wo.z <= 0.0f) return 0.0f;
    return pm_mf_pdf_wh(m, wo, wh) / (4.0f * odh);
}

bool pm_mf_sample_reflect(const pm_microfacet *m, float3 wo, pm_float2 u, float3 *wi)
{
    float3 wh;
    if (!pm_mf_sample_wh(m, wo, u, &wh)) return false;
    if (f3_dot(wo, wh) * wo.z <= 0.0f) return false; /* all-normal sampling may face away */
    *wi = f3_reflect(wo, wh);
    return wi->z * wo.z > 0.0f;
}

bool pm_mf_sample_mix(const pm_mf_params *p, float p_spec, float3 wo, float u1, pm_float2 u2, float3 *wi, bool *spec)
{
    *spec = u1 < p_spec;
    if (!*spec) {
        *wi = pm_sample_cosine_hemisphere(u2);
        return true;
    }
    pm_microfacet m = pm_mf_from_params(p);
    return pm_mf_sample_reflect(&m, wo, u2, wi);
}

unsigned pm_mf_mix_flags(const pm_rgb_tex *diffuse, const pm_rgb_tex *specular)
{
    unsigned f = PM_BSDF_REFLECTION;
    if (diffuse && pm_tex_maybe_nonzero(diffuse)) f |= PM_BSDF_DIFFUSE;
    if (pm_tex_maybe_nonzero(specular)) f |= PM_BSDF_GLOSSY;
    return f;
}
