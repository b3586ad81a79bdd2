/* photon_estimate.c — radiance and irradiance estimates from a photon map: k-NN gather at a
 * surface point (back-face test, sphere or disc envelope), a filter kernel, and the kernel's
 * exact normalisation, so that a uniform photon density gives the exact irradiance with every
 * filter (the thesis's cone brightened and its Gaussian darkened: both were unnormalised). */
#include "photon_map_internal.h"
#include "pm_render.h"

/* Jensen's Gaussian (after Pavicic 1990). */
#define GAUSS_ALPHA 0.918
#define GAUSS_BETA 1.953

static float cone_constant(float cone_k) { return cone_k >= 1.0f ? cone_k : 1.0f; /* also NaN */ }

/* c_W = (1 / pi) * integral of W(|y|) over the unit disc. With u = t^2 that is the integral of
 * W(sqrt(u)) du over [0, 1]. */
float pm_filter_normalisation(int filter, float cone_k)
{
    switch (filter) {
    case PM_FILTER_CONE:
        return 1.0f - 2.0f / (3.0f * cone_constant(cone_k));
    case PM_FILTER_GAUSS: {
        /* integral of 1 - e^(-b u / 2) over [0, 1] is 1 - 2 (1 - e^(-b/2)) / b */
        double b = GAUSS_BETA;
        double i1 = 1.0 - 2.0 * (1.0 - exp(-0.5 * b)) / b;
        return (float)(GAUSS_ALPHA * (1.0 - i1 / (1.0 - exp(-b))));
    }
    case PM_FILTER_SIMPSON: /* 3 (1 - u)^2 integrates to 1 */
    case PM_FILTER_NONE:
    default:
        return 1.0f;
    }
}

/* Sum of f * power * W over the found photons, specialised per filter and envelope so the
 * loop carries no switch. u2 = (d / r)^2 with d the 3D (sphere) or in-plane (disc) distance. */
static inline __attribute__((always_inline)) rgb gather(const pm_photon *ph, const pm_knn_scratch *s, int first,
                                                        float3 x, float3 n, float inv_r2, const int filter,
                                                        const int disc, float inv_cone_k, pm_brdf_fn f, void *ctx)
{
    const float ga = (float)GAUSS_ALPHA, gb2 = (float)(-0.5 * GAUSS_BETA);
    const float ginv = (float)(1.0 / (1.0 - exp(-GAUSS_BETA)));
    float sr = 0.0f, sg = 0.0f, sb = 0.0f;
    for (int i = first; i <= s->count; i++) {
        const pm_photon *p = ph + s->heap[i].index;
        float u2;
        if (disc) {
            float dx = p->pos[0] - x.x, dy = p->pos[1] - x.y, dz = p->pos[2] - x.z;
            float h = dx * n.x + dy * n.y + dz * n.z;
            u2 = pm_clampf((dx * dx + dy * dy + dz * dz - h * h) * inv_r2, 0.0f, 1.0f);
            /* the lens: |h| <= r (PM_DISC_SLACK + PM_DISC_CURVATURE (t / r)^2) */
            float lim = PM_DISC_SLACK + PM_DISC_CURVATURE * u2;
            if (h * h * inv_r2 > lim * lim) continue;
        } else {
            u2 = s->heap[i].d2 * inv_r2;
        }
        u2 = pm_clampf(u2, 0.0f, 1.0f);
        float w;
        switch (filter) {
        case PM_FILTER_CONE: w = 1.0f - sqrtf(u2) * inv_cone_k; break;
        case PM_FILTER_GAUSS: w = ga * (1.0f - (1.0f - expf(gb2 * u2)) * ginv); break;
        case PM_FILTER_SIMPSON: w = 3.0f * (1.0f - u2) * (1.0f - u2); break;
        default: w = 1.0f; break;
        }
        rgb c = pm_rgbe_decode(p->rgbe);
        if (f) c = f3_mul(c, f(ctx, pm_dir_decode(p->theta, p->phi)));
        sr += c.x * w;
        sg += c.y * w;
        sb += c.z * w;
    }
    return f3(sr, sg, sb);
}

#define GATHER_FILTERS(disc)                                                                              \
    switch (filter) {                                                                                     \
    case PM_FILTER_CONE: sum = gather(ph, s, first, x, n, inv_r2, PM_FILTER_CONE, disc, ick, f, ctx); break; \
    case PM_FILTER_GAUSS: sum = gather(ph, s, first, x, n, inv_r2, PM_FILTER_GAUSS, disc, ick, f, ctx); break; \
    case PM_FILTER_SIMPSON:                                                                               \
        sum = gather(ph, s, first, x, n, inv_r2, PM_FILTER_SIMPSON, disc, ick, f, ctx);                   \
        break;                                                                                            \
    default: sum = gather(ph, s, first, x, n, inv_r2, PM_FILTER_NONE, disc, ick, f, ctx); break;          \
    }

static rgb estimate(const pm_photon_map *m, float3 x, float3 n, int k, float max_radius, int envelope, int filter,
                    float cone_k, pm_brdf_fn f, void *ctx, pm_knn_scratch *s)
{
    if (envelope != PM_ENVELOPE_DISC) envelope = PM_ENVELOPE_SPHERE;
    if (filter < PM_FILTER_NONE || filter > PM_FILTER_SIMPSON) filter = PM_FILTER_NONE;
    float r2;
    int cnt = pm_photon_map_knn_surface(m, x, n, k, max_radius, envelope, s, &r2);
    if (cnt == 0 || !(r2 > 0.0f) || isinf(r2)) return f3s(0.0f);
    const pm_photon *ph = m->ph;
    float inv_r2 = 1.0f / r2;
    float ick = 1.0f / cone_constant(cone_k);
    /* Jensen's k / (pi r^2) counts the farthest photon, which only defines r: for a uniform
     * density it is bright by k / (k - 1) (+0.5% at k = 200; the furnace tests measure it). Left
     * so on purpose: leaving that photon out makes flat regions exact but, in the Cornell boxes,
     * raised the indirect error against the path-traced references by ~15% (the brightening
     * offsets part of the k-NN estimate's darkening along walls and corners), issue 15. */
    const int first = 1;
    rgb sum;
    if (envelope == PM_ENVELOPE_DISC) {
        GATHER_FILTERS(1)
    } else {
        GATHER_FILTERS(0)
    }
    float norm = pm_filter_normalisation(filter, cone_k) * PM_PI * r2;
    return f3_scale(sum, 1.0f / norm);
}

rgb pm_photon_estimate(const pm_photon_map *m, float3 x, float3 n, float3 wo, int k, float max_radius, int envelope,
                       int filter, float cone_k, pm_brdf_fn f, void *ctx, pm_knn_scratch *s)
{
    if (f3_dot(wo, n) < 0.0f) n = f3_neg(n); /* gather on the side the viewer is on */
    return estimate(m, x, n, k, max_radius, envelope, filter, cone_k, f, ctx, s);
}

rgb pm_photon_irradiance(const pm_photon_map *m, float3 x, float3 n, int k, float max_radius, int envelope,
                         int filter, float cone_k, pm_knn_scratch *s)
{
    return estimate(m, x, n, k, max_radius, envelope, filter, cone_k, NULL, NULL, s);
}
