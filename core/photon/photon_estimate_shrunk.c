/* photon_estimate_shrunk.c — progressive photon mapping's shrunk-radius estimate within a
 * lookup region (pm_photon_shrunk.h). */
#include "pm_photon_shrunk.h"

#include "pm_render.h"

/* Do the photons found already show surface all around x out past rho, so that the support cut
 * (pm_region_cut_support) has nothing to cut within rho? A photon is a point of surface, as a
 * support probe's hit is, when it passes the probe's test: within 45 degrees of the region's
 * normal, no higher than the lift and no deeper than PM_REGION_DEPTH rho below x. Of those at
 * in-plane distance q >= rho, the farthest in each of SUPPORT_BINS angular bins are taken in
 * angular order; two consecutive ones, alpha apart (< pi), at q_a and q_b, show that a
 * straight edge crossing between them lies beyond cos(alpha / 2) min(q_a, q_b) (the wedge rule
 * of pm_photon_region.h); if that is at least rho for every consecutive pair around the circle,
 * a straight edge can cut nothing within rho and the probes are skipped. Only the photons
 * decide whether to look (the cut itself, where cast, is the geometry's): where they show
 * surface all around, the probes would have found it there too. Needs photons beyond rho, so
 * it skips only from the second pass on (s < 1), more often as s shrinks. */
#define SUPPORT_BINS 32
static bool photons_show_support(const pm_region *g, const pm_photon *ph, const pm_knn_scratch *ks, int found,
                                 float3 x, float rho)
{
    float q2[SUPPORT_BINS], pa[SUPPORT_BINS], pb[SUPPORT_BINS];
    for (int i = 0; i < SUPPORT_BINS; i++) q2[i] = 0.0f;
    const float3 nn = f3_cross(g->s, g->t); /* the region's normal (a right-handed frame) */
    const float rho2 = rho * rho, hlo = -PM_REGION_DEPTH * rho, hhi = g->lift;
    const float c2 = PM_PHOTON_NORMAL_COS * PM_PHOTON_NORMAL_COS;
    for (int i = 1; i <= found; i++) {
        if (ks->heap[i].d2 < rho2) continue;
        const pm_photon *p = &ph[ks->heap[i].index];
        if (!(p->flags & PM_PHOTON_NORMAL)) continue;
        float dx = p->pos[0] - x.x, dy = p->pos[1] - x.y, dz = p->pos[2] - x.z;
        float h = dx * nn.x + dy * nn.y + dz * nn.z;
        if (!(h >= hlo && h <= hhi)) continue;
        float a = dx * g->s.x + dy * g->s.y + dz * g->s.z, b = dx * g->t.x + dy * g->t.y + dz * g->t.z;
        float d2 = a * a + b * b;
        if (!(d2 >= rho2)) continue;
        float3 m = pm_normal_decode_raw(pm_photon_normal_code(p));
        float c = f3_dot(m, nn);
        if (c * c < c2 * f3_dot(m, m)) continue;
        float ang = atan2f(b, a);
        if (ang < 0.0f) ang += 2.0f * (float)M_PI;
        int k = (int)(ang * (float)(SUPPORT_BINS / (2.0 * M_PI)));
        k = k < 0 ? 0 : k >= SUPPORT_BINS ? SUPPORT_BINS - 1 : k;
        if (d2 > q2[k]) q2[k] = d2, pa[k] = a, pb[k] = b;
    }
    /* consecutive pairs: cos(alpha) = (a1 a2 + b1 b2) / (q1 q2), need alpha < pi and
     * cos^2(alpha / 2) min(q1^2, q2^2) = (1 + cos alpha) / 2 min(..) >= rho^2 */
    int occ[SUPPORT_BINS], n = 0;
    for (int k = 0; k < SUPPORT_BINS; k++)
        if (q2[k] > 0.0f) occ[n++] = k;
    if (n < 3) return false; /* no three points of surface around x: some gap is >= pi */
    for (int k = 0; k < n; k++) {
        int u = occ[k], v = occ[(k + 1) % n];
        float cr = pa[u] * pb[v] - pb[u] * pa[v]; /* q_u q_v sin alpha: alpha < pi */
        float ca = (pa[u] * pa[v] + pb[u] * pb[v]) / sqrtf(q2[u] * q2[v]);
        if (!(cr > 0.0f) || !(0.5f * (1.0f + ca) * fminf(q2[u], q2[v]) >= rho2)) return false;
    }
    return true;
}

static rgb shrunk(const pm_photon_map *map, float3 x, float3 n, int k, float max_radius, float s2, int envelope,
                  const pm_region *reg, pm_region *cut_reg, pm_region_cut_fn cut, void *cut_ctx, pm_brdf_fn f, void *ctx,
                  pm_knn_scratch *ks)
{
    bool tilt = (envelope & PM_SHRUNK_SURFACE_AREA) != 0;
    envelope &= ~PM_SHRUNK_SURFACE_AREA;
    if (envelope != PM_ENVELOPE_DISC) envelope = PM_ENVELOPE_SPHERE;
    tilt = tilt && envelope == PM_ENVELOPE_DISC;
    float3 nq = tilt ? pm_normal_decode(pm_normal_encode(n)) : n;
    if (reg && !reg->bounded) reg = NULL; /* nothing cut: the plain disc */
    float r2;
    int found = pm_photon_map_knn_region(map, x, n, k, max_radius, envelope, reg, ks, &r2);
    if (found == 0 || !(r2 > 0.0f) || isinf(r2)) return f3s(0.0f);
    float rr2 = s2 * r2, inv = 1.0f / rr2;
    /* the region for the radius used; what it leaves out is counted on neither side */
    const pm_region *in = NULL;
    const pm_photon *ph = pm_photon_map_photons(map);
    if (cut && cut_reg && !photons_show_support(cut_reg, ph, ks, found, x, sqrtf(rr2)) &&
        cut(cut_ctx, cut_reg, sqrtf(rr2)) && cut_reg->bounded)
        reg = in = cut_reg;
    rgb sum = f3s(0.0f);
    for (int i = 1; i <= found; i++) {
        /* strictly inside: the k-th photon (at r0 exactly) only defines the radius */
        if (!(ks->heap[i].d2 < rr2)) continue;
        const pm_photon *p = &ph[ks->heap[i].index];
        if (in && !pm_region_contains(in, p->pos[0] - x.x, p->pos[1] - x.y, p->pos[2] - x.z)) continue;
        if (envelope == PM_ENVELOPE_DISC) { /* the lens of the shrunk disc (pm_photon_map.h) */
            float dx = p->pos[0] - x.x, dy = p->pos[1] - x.y, dz = p->pos[2] - x.z;
            float h = dx * n.x + dy * n.y + dz * n.z;
            float u2 = pm_clampf((dx * dx + dy * dy + dz * dz - h * h) * inv, 0.0f, 1.0f);
            float lim = PM_DISC_SLACK + PM_DISC_CURVATURE * u2;
            if (h * h * inv > lim * lim) continue;
        }
        rgb c = pm_photon_power(p);
        if (tilt && (p->flags & PM_PHOTON_NORMAL)) {
            float cs = f3_dot(pm_normal_decode(pm_photon_normal_code(p)), nq);
            c = f3_scale(c, pm_clampf(cs, 0.0f, 1.0f));
        }
        if (f) c = f3_mul(c, f(ctx, pm_photon_dir(p)));
        sum = f3_add(sum, c);
    }
    /* the area the photons were counted in: the region's within s r0 (pm_photon_region.h) */
    float area = reg ? pm_region_area(reg, rr2) : PM_PI * rr2;
    if (!(area > 0.0f)) return f3s(0.0f);
    return f3_scale(sum, 1.0f / area);
}

rgb pm_photon_estimate_shrunk(const pm_photon_map *map, float3 x, float3 n, int k, float max_radius, float s2,
                              int envelope, const pm_region *reg, pm_brdf_fn f, void *ctx, pm_knn_scratch *ks)
{
    return shrunk(map, x, n, k, max_radius, s2, envelope, reg, NULL, NULL, NULL, f, ctx, ks);
}

rgb pm_photon_estimate_shrunk_cut(const pm_photon_map *map, float3 x, float3 n, int k, float max_radius, float s2,
                                  int envelope, pm_region *reg, pm_region_cut_fn cut, void *cut_ctx, pm_brdf_fn f,
                                  void *ctx, pm_knn_scratch *ks)
{
    return shrunk(map, x, n, k, max_radius, s2, envelope, reg, reg, cut, cut_ctx, f, ctx, ks);
}
