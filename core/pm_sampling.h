/* pm_sampling.h — warping of uniform samples in [0,1)^2 to the distributions the renderer draws
 * from, each with its density. Every routine here is checked by a chi-square test in
 * tests/unit/test_sampling.c. */
#ifndef PM_SAMPLING_H
#define PM_SAMPLING_H

#include "pm_math.h"
#include "pm_rng.h"

/* Concentric (Shirley-Chiu) map of the unit square to the unit disc; density 1/π. */
static inline pm_float2 pm_sample_concentric_disc(pm_float2 u)
{
    float a = 2.0f * u.u - 1.0f, b = 2.0f * u.v - 1.0f;
    pm_float2 r = {0.0f, 0.0f};
    if (a == 0.0f && b == 0.0f) return r;
    float radius, theta;
    if (fabsf(a) > fabsf(b)) {
        radius = a;
        theta = (PM_PI / 4.0f) * (b / a);
    } else {
        radius = b;
        theta = (PM_PI / 2.0f) - (PM_PI / 4.0f) * (a / b);
    }
    r.u = radius * cosf(theta);
    r.v = radius * sinf(theta);
    return r;
}
/* Cosine-weighted hemisphere about +z; density cos θ / π. */
static inline float3 pm_sample_cosine_hemisphere(pm_float2 u)
{
    pm_float2 d = pm_sample_concentric_disc(u);
    float z = pm_safe_sqrt(1.0f - d.u * d.u - d.v * d.v);
    return f3(d.u, d.v, z);
}
static inline float pm_pdf_cosine_hemisphere(float cos_theta) { return cos_theta > 0.0f ? cos_theta * PM_INV_PI : 0.0f; }
/* Uniform hemisphere about +z; density 1/(2π). */
static inline float3 pm_sample_uniform_hemisphere(pm_float2 u)
{
    float z = u.u, r = pm_safe_sqrt(1.0f - z * z), phi = 2.0f * PM_PI * u.v;
    return f3(r * cosf(phi), r * sinf(phi), z);
}
/* Uniform sphere; density 1/(4π). */
static inline float3 pm_sample_uniform_sphere(pm_float2 u)
{
    float z = 1.0f - 2.0f * u.u, r = pm_safe_sqrt(1.0f - z * z), phi = 2.0f * PM_PI * u.v;
    return f3(r * cosf(phi), r * sinf(phi), z);
}
/* Uniform in the cone of directions within θmax of +z; density 1/(2π(1 - cos θmax)). */
static inline float3 pm_sample_uniform_cone(pm_float2 u, float cos_theta_max)
{
    float z = 1.0f - u.u * (1.0f - cos_theta_max);
    float r = pm_safe_sqrt(1.0f - z * z), phi = 2.0f * PM_PI * u.v;
    return f3(r * cosf(phi), r * sinf(phi), z);
}
static inline float pm_pdf_uniform_cone(float cos_theta_max) { return 1.0f / (2.0f * PM_PI * (1.0f - cos_theta_max)); }
/* Uniform barycentrics (b0, b1) on a triangle; b2 = 1 - b0 - b1; density 1/area. */
static inline pm_float2 pm_sample_triangle(pm_float2 u)
{
    /* Heitz 2019 low-distortion map keeps stratification. */
    pm_float2 b;
    if (u.v > u.u) {
        b.u = u.u * 0.5f;
        b.v = u.v - b.u;
    } else {
        b.v = u.v * 0.5f;
        b.u = u.u - b.v;
    }
    return b;
}
/* Uniform point on the parallelogram origin + s·edge1 + t·edge2; density 1/area. */
static inline float3 pm_sample_rectangle(float3 origin, float3 edge1, float3 edge2, pm_float2 u)
{
    return f3_add(origin, f3_add(f3_scale(edge1, u.u), f3_scale(edge2, u.v)));
}
/* Power heuristic (β = 2) for multiple importance sampling. */
static inline float pm_power_heuristic(float pdf_a, float pdf_b)
{
    float a = pdf_a * pdf_a, b = pdf_b * pdf_b;
    return a + b > 0.0f ? a / (a + b) : 0.0f;
}

/* A discrete distribution over n items by weight, sampled in O(log n). Owned arrays. */
typedef struct {
    int n;
    float *cdf;   /* n + 1 entries, cdf[0] = 0, cdf[n] = 1 */
    float *pmf;   /* n entries */
    double total; /* sum of the weights */
} pm_distrib1d;

/* Returns 0 on success, -1 on allocation failure or when all weights are zero. */
int pm_distrib1d_init(pm_distrib1d *d, const float *weights, int n);
void pm_distrib1d_free(pm_distrib1d *d);
/* Sample an index; *pmf receives its probability; *remapped (optional) the reused uniform. */
int pm_distrib1d_sample(const pm_distrib1d *d, float u, float *pmf, float *remapped);

/* A piecewise-constant density on [0,1)² over an nu × nv grid of cells (weights[v·nu + u] ≥ 0):
 * a marginal over rows and one conditional over columns per row (pbrt's Distribution2D).
 * Rows whose weights are all zero get a uniform conditional (never chosen by the marginal). */
typedef struct {
    int nu, nv;
    pm_distrib1d marginal;  /* nv rows by their total weight */
    pm_distrib1d *cond;     /* nv conditionals over the nu cells of a row */
} pm_distrib2d;

/* 0 on success, -1 on allocation failure or when every weight is zero. */
int pm_distrib2d_init(pm_distrib2d *d, const float *weights, int nu, int nv);
void pm_distrib2d_free(pm_distrib2d *d);
/* Sample a point of [0,1)²; *pdf gets the density there (with respect to area in [0,1)²). */
pm_float2 pm_distrib2d_sample(const pm_distrib2d *d, pm_float2 u, float *pdf);
/* Density at a point of [0,1)² (clamped into the grid). */
float pm_distrib2d_pdf(const pm_distrib2d *d, pm_float2 p);

#endif
