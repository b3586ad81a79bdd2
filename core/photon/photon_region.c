/* photon_region.c — the lookup region cut by what blocks the surface around the query
 * (pm_photon_region.h): sector radii from tangent-plane rays, and the region's exact
 * filter-weighted area. */
#include <pthread.h>
#include <string.h>

#include "photon_map_internal.h"
#include "pm_photon_region.h"
#include "pm_render.h"

#define SECTOR_ANGLE (2.0 * M_PI / PM_REGION_SECTORS)

void pm_region_disc(pm_region *g, float3 n, float rmax)
{
    pm_frame fr = pm_frame_from_normal(n);
    g->s = fr.s;
    g->t = fr.t;
    g->rmax = rmax;
    g->bounded = 0;
    g->lift = 0.0f;
    for (int j = 0; j < PM_REGION_SECTORS; j++) g->r2[j] = rmax * rmax, g->hit[j] = INFINITY;
}

/* The rays' cosines and sines (as floats), computed once: the same values every call computed
 * (a sin/cos pair per ray was ~5% of a progressive pass on the Cornell boxes). */
static float ray_cos[PM_REGION_SECTORS], ray_sin[PM_REGION_SECTORS], half_cos;
static pthread_once_t ray_once = PTHREAD_ONCE_INIT;
static void ray_init(void)
{
    for (int j = 0; j < PM_REGION_SECTORS; j++) {
        double a = SECTOR_ANGLE * j;
        ray_cos[j] = (float)cos(a);
        ray_sin[j] = (float)sin(a);
    }
    half_cos = (float)cos(0.5 * SECTOR_ANGLE);
}

float pm_region_ray_length(const pm_region *g)
{
    pthread_once(&ray_once, ray_init);
    return g->rmax / half_cos;
}

/* Ray j's direction, the table initialised (the callers below take pthread_once once per region,
 * not once per ray). */
static inline float3 ray_dir(const pm_region *g, int j)
{
    return f3_add(f3_scale(g->s, ray_cos[j]), f3_scale(g->t, ray_sin[j]));
}

float3 pm_region_ray(const pm_region *g, int j)
{
    pthread_once(&ray_once, ray_init);
    return ray_dir(g, j);
}

/* fminf inline (libm's is a call: 3 per sector were ~1% of a progressive Cornell pass): the
 * smaller, the other if one is NaN; for +0 and -0 either, whose square (all that is kept) is
 * the same */
static inline float min_num(float a, float b) { return b < a || a != a ? b : a; }

void pm_region_from_hits(pm_region *g, const float *t)
{
    pthread_once(&ray_once, ray_init);
    const float c = half_cos, rmax = g->rmax;
    const float len = rmax / half_cos; /* pm_region_ray_length */
    /* each ray's reach: its hit, or len where it has none (t < 0 or NaN); then no NaN is left
     * but len's own, which min_num passes over as fminf did */
    float m[PM_REGION_SECTORS + 1], r2[PM_REGION_SECTORS];
    for (int j = 0; j < PM_REGION_SECTORS; j++) m[j] = t[j] >= 0.0f ? t[j] : len;
    m[PM_REGION_SECTORS] = m[0];
    int bounded = 0;
    for (int j = 0; j < PM_REGION_SECTORS; j++) {
        float r = c * min_num(len, min_num(m[j], m[j + 1]));
        if (!(r < rmax)) r = rmax;
        else bounded++;
        r2[j] = r * r;
    }
    memcpy(g->r2, r2, sizeof r2);
    g->bounded = bounded;
}

/* F(u) = int_0^u W(s) s ds (2 F(1) = c_W). */
static double filter_moment(int filter, double u, double cone_k)
{
    double u2 = u * u;
    switch (filter) {
    case PM_FILTER_CONE:
        return 0.5 * u2 - u2 * u / (3.0 * (cone_k >= 1.0 ? cone_k : 1.0));
    case PM_FILTER_GAUSS: {
        double b = PM_GAUSS_BETA;
        return PM_GAUSS_ALPHA * (0.5 * u2 - (0.5 * u2 - (1.0 - exp(-0.5 * b * u2)) / b) / (1.0 - exp(-b)));
    }
    case PM_FILTER_SIMPSON:
        return 3.0 * (0.5 * u2 - 0.5 * u2 * u2 + u2 * u2 * u2 / 6.0);
    default:
        return 0.5 * u2;
    }
}

float pm_region_norm(const pm_region *g, float r2, int filter, float cone_k)
{
    double sum = 0.0, full = filter_moment(filter, 1.0, cone_k);
    for (int j = 0; j < PM_REGION_SECTORS; j++) {
        if (g->r2[j] >= r2) sum += full;
        else sum += filter_moment(filter, sqrt((double)g->r2[j] / r2), cone_k);
    }
    return (float)(SECTOR_ANGLE * r2 * sum);
}

float pm_region_area(const pm_region *g, float r2) { return pm_region_norm(g, r2, PM_FILTER_NONE, 1.0f); }

/* Is there a surface facing within 45 degrees of n under the lifted point at in-plane offset
 * rho along m, no deeper than PM_REGION_DEPTH rho below x? */
static bool supported_to(float3 o, float3 n, float3 m, float rho, float depth, pm_probe_fn probe, void *ctx)
{
    float3 ng;
    float t = probe(ctx, f3_madd(o, m, rho), f3_neg(n), depth, &ng);
    return t < depth && fabsf(f3_dot(ng, n)) >= PM_PHOTON_NORMAL_COS;
}
static bool supported(float3 o, float3 n, float3 m, float rho, float lift, pm_probe_fn probe, void *ctx)
{
    return supported_to(o, n, m, rho, lift + PM_REGION_DEPTH * rho, probe, ctx);
}

void pm_region_probe(pm_region *g, float3 x, float3 n, float rmax, float eps, bool support, pm_probe_fn probe, void *ctx)
{
    pm_region_disc(g, n, rmax);
    if (!(rmax > 0.0f) || isinf(rmax) || !probe) return;
    /* the lift: below whatever hangs over x, never into the surface's own tessellation noise */
    float lift = PM_REGION_LIFT * rmax;
    float3 ng;
    float up = probe(ctx, f3_madd(x, n, eps), n, 2.0f * lift, &ng);
    if (up < 2.0f * lift) lift = 0.5f * (up + eps);
    if (lift < 2.0f * eps) lift = 2.0f * eps;
    float3 o = f3_madd(x, n, lift);
    float len = pm_region_ray_length(g), t[PM_REGION_SECTORS];
    g->lift = lift;
    for (int j = 0; j < PM_REGION_SECTORS; j++) {
        float3 m = ray_dir(g, j); /* pm_region_ray_length initialised the table */
        t[j] = g->hit[j] = probe(ctx, o, m, len, &ng);
        /* where the surface ends along ray j, short of what it hit: the sectors are cut at the
         * nearer of their two rays' ends (times cos(pi/M)), as for a wall, so a straight edge
         * never leaves uncovered area inside a sector */
        float hi = fminf(t[j], len) * 0.999f, lo = 0.0f;
        if (!support || supported(o, n, m, hi, lift, probe, ctx)) continue;
        for (int b = 0; b < PM_REGION_BISECT; b++) {
            float mid = 0.5f * (lo + hi);
            if (supported(o, n, m, mid, lift, probe, ctx)) lo = mid;
            else hi = mid;
        }
        t[j] = lo;
    }
    pm_region_from_hits(g, t);
}

#define SUPPORT_ANGLE (2.0 * M_PI / PM_REGION_SUPPORT)
#define SUPPORT_STEP (PM_REGION_SECTORS / PM_REGION_SUPPORT)

bool pm_region_cut_support(pm_region *g, float3 x, float3 n, float rho, pm_probe_fn probe, void *ctx)
{
    if (!(g->rmax > 0.0f) || isinf(g->rmax) || !probe || !(rho > 0.0f)) return false;
    pthread_once(&ray_once, ray_init); /* for ray_dir */
    const float3 o = f3_madd(x, n, g->lift);
    const float cw = (float)cos(0.5 * SUPPORT_ANGLE), reach = rho / cw;
    /* e[w]: where the surface ends along support ray w (tangent ray SUPPORT_STEP w), INFINITY
     * where it was found at rho / cos(pi / P) (nothing to cut within rho), or the wall's foot
     * where a wall stands nearer and the surface reaches it */
    float e[PM_REGION_SUPPORT];
    bool done[PM_REGION_SUPPORT], cut = false;
    /* first every other support ray at rho / cos(2 pi / P) (P / 2 wedges of 4 pi / P): where
     * all of them find surface and no wall nearer, a straight edge lies beyond rho everywhere
     * and nothing is cut; a ray that finds it there has no end within rho / cos(pi / P) either
     * (the surface between x and a point of it, for a straight edge); tested no deeper than the
     * probes at rho / cos(pi / P) are, so that a surface curving away or stepping down passes
     * no more often than there */
    const float reach2 = rho / (float)cos(SUPPORT_ANGLE);
    int screened = 0;
    for (int w = 0; w < PM_REGION_SUPPORT; w++) {
        done[w] = false;
        if (w % 2 || !(g->hit[SUPPORT_STEP * w] * 0.999f >= reach2)) continue;
        if (supported_to(o, n, ray_dir(g, SUPPORT_STEP * w), reach2, g->lift + PM_REGION_DEPTH * reach, probe, ctx))
            done[w] = true, e[w] = INFINITY, screened++;
    }
    if (screened == PM_REGION_SUPPORT / 2) return false;
    for (int w = 0; w < PM_REGION_SUPPORT; w++) {
        if (done[w]) continue;
        int j = SUPPORT_STEP * w;
        float3 m = ray_dir(g, j);
        float wall = g->hit[j] * 0.999f, hi = fminf(wall, reach), lo = 0.0f;
        if (supported(o, n, m, hi, g->lift, probe, ctx)) {
            e[w] = wall < reach ? hi : INFINITY;
            continue;
        }
        for (int b = 0; b < PM_REGION_BISECT; b++) {
            float mid = 0.5f * (lo + hi);
            if (supported(o, n, m, mid, g->lift, probe, ctx)) lo = mid;
            else hi = mid;
        }
        e[w] = lo;
        cut = true;
    }
    if (!cut) return false;
    /* wedge w (between support rays w and w + 1, sectors SUPPORT_STEP w ...) keeps
     * cos(pi / P) min(e_w, e_(w+1)): a straight edge crossing the wedge beyond both ends is no
     * nearer to x than that anywhere in it (pm_photon_region.h) */
    g->bounded = 0;
    for (int w = 0; w < PM_REGION_SUPPORT; w++) {
        float r = cw * fminf(e[w], e[(w + 1) % PM_REGION_SUPPORT]);
        for (int i = 0; i < SUPPORT_STEP; i++) {
            int j = SUPPORT_STEP * w + i;
            if (r * r < g->r2[j]) g->r2[j] = r * r;
            if (g->r2[j] < g->rmax * g->rmax) g->bounded++;
        }
    }
    return true;
}
