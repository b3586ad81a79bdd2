/* pm_region_scene.h — lookup regions and photon visibility from the built scene (issue 16:
 * light leaking through walls). Owns: casting a region's rays into the scene, and the
 * occlusion test between a query point and a precomputed-irradiance record, and a ray probe
 * that counts what it casts. */
#ifndef PM_REGION_SCENE_H
#define PM_REGION_SCENE_H

#include "pm_photon_map.h"
#include "pm_scene.h"
#include "pm_scene_near.h"

/* The region (pm_photon_region.h) around surface point x, n its geometric normal on the side
 * the estimate gathers from, for lookup radius rmax: PM_REGION_SECTORS + 1 rays into scene,
 * and with support, up to PM_REGION_SECTORS (1 + PM_REGION_BISECT) more where the surface
 * ends. */
void pm_region_of_scene(pm_region *g, const pm_scene *scene, float3 x, float3 n, float rmax, bool support);
/* A pm_probe_fn (pm_photon_region.h) into the scene that counts its rays: its ctx is a
 * pm_scene_probe (or a struct starting with one). The integrators add .rays to their threads'
 * visibility rays. */
typedef struct {
    const pm_scene *scene;
    uint64_t rays;
} pm_scene_probe;
float pm_scene_probe_cast(void *ctx, float3 o, float3 d, float tmax, float3 *ng);
/* A pm_scene_probe that answers from the primitives near the lookup point (pm_scene_near.h)
 * where the answer is provable and traces the ray otherwise (issue 16: the region probes were
 * most of a progressive pass on the Cornell boxes, and there nearly all of them find nothing).
 * A tangent or upward ray that provably misses returns INFINITY, exactly what the traced ray
 * returns; a ray along -n (pm_region_cut_support's and pm_region_probe's support probes) that
 * provably lands on a surface facing it returns that surface's normal and its distance (the
 * traced ray stops there or at a nearer surface facing it too): both callers only ask whether
 * it is within tmax and faces n, which the proof decides alike. So the regions, and the images, are the same bit for bit.
 * .cast.rays counts every probe asked, proved or traced (the per-pixel cost the eye chains
 * are sized by reads it, so that stays the same too); .traced counts the rays traced. */
typedef struct {
    pm_scene_probe cast; /* first: it is a pm_scene_probe */
    pm_scene_near near;
    float3 n;            /* hits are proved only for rays along -n */
    uint64_t traced;
} pm_scene_probe_near;
/* List what lies within the reach of pm_region_probe(x, n, rmax, eps) and of
 * pm_region_cut_support up to rho_max afterwards (table: pm_scene_near_table_build's, or NULL). */
void pm_scene_probe_near_init(pm_scene_probe_near *p, const pm_scene *scene, const pm_scene_near_table *table, float3 x,
                              float3 n, float rmax, float eps, float rho_max);
/* The same for a reach the caller computed: every ray cast from within reach of x (up to `up`
 * above its plane for the quick test), its counters zeroed. */
void pm_scene_probe_near_init_reach(pm_scene_probe_near *p, const pm_scene *scene, const pm_scene_near_table *table, float3 x,
                                    float3 n, float eps, float up, float reach);
float pm_scene_probe_near_cast(void *ctx, float3 o, float3 d, float tmax, float3 *ng);

/* Is surface point p (normal np, on the side it was lit from) in view of surface point x
 * (normal nx)? The segment between the two points, each lifted off its surface, is tested for
 * occlusion, both lifted along their normals by PM_VISIBLE_LIFT times their distance: two
 * points of one floor are joined by a segment above it, which a wall standing on the floor
 * between them blocks. */
#define PM_VISIBLE_LIFT 0.1f
bool pm_surface_points_visible(const pm_scene *scene, float3 x, float3 nx, float3 p, float3 np);
/* The occlusion segment pm_surface_points_visible tests (both ends lifted off their surfaces):
 * false when the points are visible without a test (too close, or a zero segment); else its
 * origin, unit direction and length. */
bool pm_surface_points_segment(const pm_scene *scene, float3 x, float3 nx, float3 p, float3 np, float3 *o, float3 *dir, float *tmax);

#endif
