/* photon_estimate_shrunk.c — progressive photon mapping's shrunk-radius estimate within a
 * lookup region (pm_photon_shrunk.h). */
#include "pm_photon_shrunk.h"

#include "pm_render.h"

static rgb shrunk(const pm_photon_map *map, float3 x, float3 n, int k, float max_radius, float s2, int envelope,
                  const pm_region *reg, pm_region *cut_reg, pm_region_cut_fn cut, void *cut_ctx, pm_brdf_fn f, void *ctx,
                  pm_knn_scratch *ks)
{
    bool tilt = (envelope & PM_SHRUNK_SURFACE_AREA) != 0;
    bool edge = (envelope & PM_SHRUNK_NO_EDGE) == 0;
    envelope &= ~(PM_SHRUNK_SURFACE_AREA | PM_SHRUNK_NO_EDGE);
    if (envelope != PM_ENVELOPE_DISC) envelope = PM_ENVELOPE_SPHERE;
    tilt = tilt && envelope == PM_ENVELOPE_DISC;
    float3 nq = tilt ? pm_normal_decode(pm_normal_encode(n)) : n;
    if (reg && !reg->bounded) reg = NULL; /* nothing cut: the plain disc */
    float r2;
    int found = pm_photon_map_knn_region(map, x, n, k, max_radius, envelope, reg, ks, &r2);
    if (found == 0 || !(r2 > 0.0f) || isinf(r2)) return f3s(0.0f);
    /* the dark side of a hard light edge: the radius the lit side uses as deep (pm_photon_edge_radius2);
     * the photons within s times it are among the k found */
    if (found == k && edge) r2 = pm_photon_edge_radius2(map, x, n, k, max_radius, envelope, ks, r2);
    float rr2 = s2 * r2, inv = 1.0f / rr2;
    /* the region for the radius used; what it leaves out is counted on neither side */
    const pm_region *in = NULL;
    if (cut && cut_reg && cut(cut_ctx, cut_reg, sqrtf(rr2)) && cut_reg->bounded) reg = in = cut_reg;
    const pm_photon *ph = pm_photon_map_photons(map);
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
