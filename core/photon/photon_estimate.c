/* photon_estimate.c — radiance and irradiance estimates from a photon map: k-NN gather at a
 * surface point (back-face test, sphere or disc envelope), a filter kernel, and the kernel's
 * exact normalisation, so that a uniform photon density gives the exact irradiance with every
 * filter (the thesis's cone brightened and its Gaussian darkened: both were unnormalised), and
 * the area the photons cover where they do not fill the disc (convex hull, issue 16), within a
 * region cut by walls when the caller gives one (pm_photon_region.h: its photons and its area). */
#include <stdlib.h>

#include "photon_map_internal.h"
#include "pm_render.h"

/* Jensen's Gaussian (after Pavicic 1990): photon_map_internal.h. */
#define GAUSS_ALPHA PM_GAUSS_ALPHA
#define GAUSS_BETA PM_GAUSS_BETA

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

static int cmp_xy(const void *a, const void *b)
{
    const float *p = a, *q = b;
    if (p[0] != q[0]) return p[0] < q[0] ? -1 : 1;
    return (p[1] > q[1]) - (p[1] < q[1]);
}

static inline float cross2(const float *o, const float *a, const float *b)
{
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
}

/* Andrew's monotone chain: the lower chain left to right, then the upper chain right to left;
 * each is kept on the work stack (<= n points) and its signed area (shoelace) accumulated. */
static float hull_area(float *p, int n, float *work, int *vertices, bool *has_origin, float *centroid)
{
    *vertices = n;
    *has_origin = false;
    centroid[0] = centroid[1] = 0.0f;
    if (n < 3) return 0.0f;
    double cx = 0.0, cy = 0.0;
    bool inside = true;
    const float o[2] = {0.0f, 0.0f};
    qsort(p, (size_t)n, 2 * sizeof *p, cmp_xy);
    double area = 0.0;
    int verts = 0;
    for (int pass = 0; pass < 2; pass++) {
        int top = 0;
        for (int j = 0; j < n; j++) {
            const float *q = p + 2 * (pass ? n - 1 - j : j);
            while (top >= 2 && cross2(work + 2 * (top - 2), work + 2 * (top - 1), q) <= 0.0f) top--;
            work[2 * top] = q[0];
            work[2 * top + 1] = q[1];
            top++;
        }
        for (int j = 0; j + 1 < top; j++) {
            double cr = (double)work[2 * j] * work[2 * j + 3] - (double)work[2 * j + 2] * work[2 * j + 1];
            area += cr;
            cx += ((double)work[2 * j] + work[2 * j + 2]) * cr;
            cy += ((double)work[2 * j + 1] + work[2 * j + 3]) * cr;
            if (cross2(work + 2 * j, work + 2 * j + 2, o) < 0.0f) inside = false; /* origin right of a ccw edge */
        }
        verts += top - 1; /* each chain's last point is the other's first */
    }
    *vertices = verts;
    *has_origin = inside;
    if (area > 0.0) centroid[0] = (float)(cx / (3.0 * area)), centroid[1] = (float)(cy / (3.0 * area));
    return (float)(0.5 * area);
}

float pm_hull_area(float *p, int n, float *work, int *vertices)
{
    bool in;
    float c[2];
    return hull_area(p, n, work, vertices, &in, c);
}

/* A lower bound on the convex hull's area of n points without sorting them: the polygon through
 * the extreme points in PM_HULL_PROBE_DIRS directions (in angular order) is the hull of a subset
 * of the points, so it lies inside the hull. Cost O(n * directions) instead of a sort. */
#define PM_HULL_PROBE_DIRS 16
static float hull_area_lower_bound(const float *p, int n)
{
    static const float dir[PM_HULL_PROBE_DIRS][2] = {
        {1.0f, 0.0f},           {0.92387953f, 0.38268343f},   {0.70710678f, 0.70710678f},
        {0.38268343f, 0.92387953f}, {0.0f, 1.0f},           {-0.38268343f, 0.92387953f},
        {-0.70710678f, 0.70710678f}, {-0.92387953f, 0.38268343f}, {-1.0f, 0.0f},
        {-0.92387953f, -0.38268343f}, {-0.70710678f, -0.70710678f}, {-0.38268343f, -0.92387953f},
        {0.0f, -1.0f},          {0.38268343f, -0.92387953f}, {0.70710678f, -0.70710678f},
        {0.92387953f, -0.38268343f}};
    if (n < 3) return 0.0f;
    /* direction k + H is -direction k: its extreme point is where direction k's projection is
     * least, so half the dot products give all of them */
    enum { H = PM_HULL_PROBE_DIRS / 2 };
    int best[PM_HULL_PROBE_DIRS];
    float hi[H], lo[H];
    for (int k = 0; k < H; k++) best[k] = best[k + H] = 0, hi[k] = lo[k] = dir[k][0] * p[0] + dir[k][1] * p[1];
    for (int i = 1; i < n; i++) {
        float x = p[2 * i], y = p[2 * i + 1];
        for (int k = 0; k < H; k++) {
            float d = dir[k][0] * x + dir[k][1] * y;
            if (d > hi[k]) hi[k] = d, best[k] = i;
            if (d < lo[k]) lo[k] = d, best[k + H] = i;
        }
    }
    /* extreme points of directions in ccw order are hull vertices in ccw order (repeats add 0) */
    double area = 0.0;
    for (int k = 0; k < PM_HULL_PROBE_DIRS; k++) {
        const float *a = p + 2 * best[k], *b = p + 2 * best[(k + 1) % PM_HULL_PROBE_DIRS];
        area += (double)a[0] * b[1] - (double)b[0] * a[1];
    }
    return area > 0.0 ? (float)(0.5 * area) : 0.0f;
}

float pm_hull_area_lower_bound(const float *p, int n) { return hull_area_lower_bound(p, n); }

/* The area the m photons that pass the lens cover on the surface (see PM_HULL_FRACTION):
 * *hull_area the Efron-corrected hull area when it is clearly smaller than pi r^2 (else -1),
 * *wmean their mean filter weight, and the return value their mean cos(n_p, n) (1 without
 * normals), which turns a projected area into the area of the surface there. */
static float covered_area(const pm_photon *ph, pm_knn_scratch *s, float3 x, float3 n, float r2, float area,
                          int disc, int filter, float inv_cone_k, bool want_hull, float *hull_out, float *wmean)
{
    *hull_out = -1.0f;
    *wmean = 1.0f;
    if (!s->pts) return 1.0f;
    pm_frame fr = pm_frame_from_normal(n);
    float3 nq = pm_normal_decode(pm_normal_encode(n));
    float *pts = s->pts, *work = s->pts + 2 * (s->kmax + 1);
    const float ga = (float)GAUSS_ALPHA, gb2 = (float)(-0.5 * GAUSS_BETA);
    const float ginv = (float)(1.0 / (1.0 - exp(-GAUSS_BETA)));
    float inv_r2 = 1.0f / r2;
    int m = 0, withn = 0;
    double cs = 0.0, ws = 0.0;
    for (int i = 1; i <= s->count; i++) {
        const pm_photon *p = ph + s->heap[i].index;
        float3 d = f3(p->pos[0] - x.x, p->pos[1] - x.y, p->pos[2] - x.z);
        float h = f3_dot(d, n);
        float u2 = pm_clampf((f3_dot(d, d) - h * h) * inv_r2, 0.0f, 1.0f);
        if (disc) {
            float lim = PM_DISC_SLACK + PM_DISC_CURVATURE * u2;
            if (h * h * inv_r2 > lim * lim) continue;
        } else {
            u2 = pm_clampf(s->heap[i].d2 * inv_r2, 0.0f, 1.0f);
        }
        float w;
        switch (filter) {
        case PM_FILTER_CONE: w = 1.0f - sqrtf(u2) * inv_cone_k; break;
        case PM_FILTER_GAUSS: w = ga * (1.0f - (1.0f - expf(gb2 * u2)) * ginv); break;
        case PM_FILTER_SIMPSON: w = 3.0f * (1.0f - u2) * (1.0f - u2); break;
        default: w = 1.0f; break;
        }
        ws += w;
        pts[2 * m] = f3_dot(d, fr.s);
        pts[2 * m + 1] = f3_dot(d, fr.t);
        m++;
        if (p->flags & PM_PHOTON_NORMAL) {
            cs += f3_dot(pm_normal_decode(pm_photon_normal_code(p)), nq);
            withn++;
        }
    }
    if (m == 0) return 1.0f;
    /* mean cos over the photons with a normal; those without count as facing n */
    double mc = fmin((cs + (double)(m - withn)) / (double)m, 1.0);
    if (!(mc > 0.25)) mc = 1.0;
    *wmean = (float)(ws / m);
    if (m < PM_HULL_MIN || !want_hull) return (float)mc;
    /* The hull is used only when its Efron-corrected area, which is >= its area, is below
     * PM_HULL_FRACTION of the disc's: a lower bound at or above that settles it without the sort
     * (most lookups, inside filled discs). The output is the same as with the sort. */
    if (hull_area_lower_bound(pts, m) >= PM_HULL_FRACTION * area) return (float)mc;
    /* the photons' mean and covariance in the tangent plane (before the hull sorts them) */
    double mx = 0.0, my = 0.0, sxx = 0.0, syy = 0.0, sxy = 0.0;
    for (int i = 0; i < m; i++) mx += pts[2 * i], my += pts[2 * i + 1];
    mx /= m;
    my /= m;
    for (int i = 0; i < m; i++) {
        double dx = pts[2 * i] - mx, dy = pts[2 * i + 1] - my;
        sxx += dx * dx, syy += dy * dy, sxy += dx * dy;
    }
    sxx /= m, syy /= m, sxy /= m;
    int v;
    bool has_x;
    float hc[2];
    float a = hull_area(pts, m, work, &v, &has_x, hc);
    /* x outside its photons' hull: they are not the density around x (photons across a wall on
     * the same plane, a lit patch beside a dark one), so the hull is not x's area */
    if (!has_x || !(a > 0.0f) || v >= m + 1) return (float)mc;
    /* Uniform density over the region: the photons' mean is the hull's centroid up to its noise,
     * m (c - mean)^T Cov^-1 (c - mean) ~ chi^2(2). A lit patch on one side of a dark region pulls
     * the mean away; then the photons are not uniform over their hull and the hull would carry
     * the patch's density over all of it (measured on the real-geometry gap scene: +40%). */
    double det = sxx * syy - sxy * sxy;
    if (!(det > 0.0)) return (float)mc;
    double ex = hc[0] - mx, ey = hc[1] - my;
    double q = m * (syy * ex * ex - 2.0 * sxy * ex * ey + sxx * ey * ey) / det;
    if (q > PM_HULL_UNIFORM_CHI2) return (float)mc;
    a *= (float)(m + 1) / (float)(m + 1 - v);
    if (a < PM_HULL_FRACTION * area) *hull_out = a;
    return (float)mc;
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
                    float cone_k, pm_brdf_fn f, void *ctx, const pm_region *reg, pm_knn_scratch *s)
{
    bool k_minus_1 = (envelope & PM_ESTIMATE_K_MINUS_1) != 0;
    envelope &= ~PM_ESTIMATE_K_MINUS_1;
    if (reg && !reg->bounded) reg = NULL; /* nothing cut: the plain disc */
    bool no_hull = (envelope & PM_ESTIMATE_NO_HULL) != 0;
    envelope &= ~PM_ESTIMATE_NO_HULL;
    if (envelope != PM_ENVELOPE_DISC) envelope = PM_ENVELOPE_SPHERE;
    if (filter < PM_FILTER_NONE || filter > PM_FILTER_SIMPSON) filter = PM_FILTER_NONE;
    float r2;
    int cnt = pm_photon_map_knn_region(m, x, n, k, max_radius, envelope, reg, s, &r2);
    if (cnt == 0 || !(r2 > 0.0f) || isinf(r2)) return f3s(0.0f);
    const pm_photon *ph = m->ph;
    float inv_r2 = 1.0f / r2;
    float ick = 1.0f / cone_constant(cone_k);
    /* Jensen's k / (pi r^2) counts the farthest photon, which only defines r: for a uniform
     * density it is bright by k / (k - 1) (+0.5% at k = 200; the furnace tests measure it). Left
     * so on purpose: leaving that photon out makes flat regions exact but, in the Cornell boxes,
     * raised the indirect error against the path-traced references by ~15% (the brightening
     * offsets part of the k-NN estimate's darkening along walls and corners), issue 15. */
    /* PM_ESTIMATE_K_MINUS_1 leaves the farthest photon out: the (k - 1) others, uniform inside
     * the radius the k-th defines, are exact for a uniform density (E[(k - 1) / A(r_k)] = rho)
     * with every filter. heap[1] is the farthest once k were found (a max-heap). */
    const int first = k_minus_1 && cnt == k && k > 1 ? 2 : 1;
    rgb sum;
    if (envelope == PM_ENVELOPE_DISC) {
        GATHER_FILTERS(1)
    } else {
        GATHER_FILTERS(0)
    }
    /* the area of the region the photons were counted in (pm_photon_region.h) */
    float norm = reg ? pm_region_norm(reg, r2, filter, cone_k) : pm_filter_normalisation(filter, cone_k) * PM_PI * r2;
    float area = reg ? pm_region_area(reg, r2) : PM_PI * r2;
    if (!(norm > 0.0f)) return f3s(0.0f);
    /* fewer than k within the maximum radius: the region is the whole ball and the photons are
     * too sparse for their hull to tell its shape */
    if (cnt < k && cnt < s->kmax) no_hull = true;
    float hull, wmean;
    float mc = covered_area(ph, s, x, n, r2, area, envelope == PM_ENVELOPE_DISC, filter, ick, !no_hull, &hull, &wmean);
    if (hull > 0.0f && wmean > 0.0f && !no_hull) norm = wmean * hull;
    norm /= mc;
    return f3_scale(sum, 1.0f / norm);
}

rgb pm_photon_estimate(const pm_photon_map *m, float3 x, float3 n, float3 wo, int k, float max_radius, int envelope,
                       int filter, float cone_k, pm_brdf_fn f, void *ctx, pm_knn_scratch *s)
{
    if (f3_dot(wo, n) < 0.0f) n = f3_neg(n); /* gather on the side the viewer is on */
    return estimate(m, x, n, k, max_radius, envelope, filter, cone_k, f, ctx, NULL, s);
}

rgb pm_photon_irradiance(const pm_photon_map *m, float3 x, float3 n, int k, float max_radius, int envelope,
                         int filter, float cone_k, pm_knn_scratch *s)
{
    return estimate(m, x, n, k, max_radius, envelope, filter, cone_k, NULL, NULL, NULL, s);
}

rgb pm_photon_estimate_region(const pm_photon_map *m, float3 x, float3 n, float3 wo, int k, float max_radius,
                              int envelope, int filter, float cone_k, pm_brdf_fn f, void *ctx, const pm_region *reg,
                              pm_knn_scratch *s)
{
    if (f3_dot(wo, n) < 0.0f) n = f3_neg(n);
    return estimate(m, x, n, k, max_radius, envelope, filter, cone_k, f, ctx, reg, s);
}

rgb pm_photon_irradiance_region(const pm_photon_map *m, float3 x, float3 n, int k, float max_radius, int envelope,
                                int filter, float cone_k, const pm_region *reg, pm_knn_scratch *s)
{
    return estimate(m, x, n, k, max_radius, envelope, filter, cone_k, NULL, NULL, reg, s);
}
