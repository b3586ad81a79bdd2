/* fresnel.c — Fresnel equations and Snell refraction shared by the BSDFs. */
#include "pm_bsdf.h"

float pm_fresnel_dielectric(float cos_i, float eta)
{
    cos_i = pm_clampf(cos_i, -1.0f, 1.0f);
    if (cos_i < 0.0f) { /* arriving from inside: swap media */
        eta = 1.0f / eta;
        cos_i = -cos_i;
    }
    float sin2_t = (1.0f - cos_i * cos_i) / (eta * eta);
    if (sin2_t >= 1.0f) return 1.0f; /* total internal reflection */
    float cos_t = pm_safe_sqrt(1.0f - sin2_t);
    float r_par = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    float r_perp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    return 0.5f * (r_par * r_par + r_perp * r_perp);
}

/* Exact conductor Fresnel for unpolarised light (pbrt-v3 FrConductor), per channel. */
static float fresnel_conductor1(float cos_i, float eta, float k)
{
    cos_i = pm_clampf(cos_i, 0.0f, 1.0f);
    float c2 = cos_i * cos_i, s2 = 1.0f - c2;
    float e2 = eta * eta, k2 = k * k;
    float t0 = e2 - k2 - s2;
    float a2b2 = pm_safe_sqrt(t0 * t0 + 4.0f * e2 * k2);
    float t1 = a2b2 + c2;
    float a = pm_safe_sqrt(0.5f * (a2b2 + t0));
    float t2 = 2.0f * cos_i * a;
    float rs = (t1 - t2) / (t1 + t2);
    float t3 = c2 * a2b2 + s2 * s2;
    float t4 = t2 * s2;
    float rp = rs * (t3 - t4) / (t3 + t4);
    return 0.5f * (rp + rs);
}

rgb pm_fresnel_conductor(float cos_i, rgb eta, rgb k)
{
    return f3(fresnel_conductor1(cos_i, eta.x, k.x), fresnel_conductor1(cos_i, eta.y, k.y),
              fresnel_conductor1(cos_i, eta.z, k.z));
}

bool pm_refract(float3 wi, float3 n, float eta, float3 *wt)
{
    float cos_i = f3_dot(n, wi);
    float sin2_i = fmaxf(0.0f, 1.0f - cos_i * cos_i);
    float sin2_t = sin2_i / (eta * eta);
    if (sin2_t >= 1.0f) return false;
    float cos_t = pm_safe_sqrt(1.0f - sin2_t);
    *wt = f3_add(f3_scale(f3_neg(wi), 1.0f / eta), f3_scale(n, cos_i / eta - cos_t));
    return true;
}
