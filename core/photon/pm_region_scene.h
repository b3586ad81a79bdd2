/* pm_region_scene.h — lookup regions and photon visibility from the built scene (issue 16:
 * light leaking through walls). Owns: casting a region's rays into the scene, and the
 * occlusion test between a query point and a precomputed-irradiance record, and a ray probe
 * that counts what it casts. */
#ifndef PM_REGION_SCENE_H
#define PM_REGION_SCENE_H

#include "pm_photon_map.h"
#include "pm_scene.h"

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
/* Is surface point p (normal np, on the side it was lit from) in view of surface point x
 * (normal nx)? The segment between the two points, each lifted off its surface, is tested for
 * occlusion, both lifted along their normals by PM_VISIBLE_LIFT times their distance: two
 * points of one floor are joined by a segment above it, which a wall standing on the floor
 * between them blocks. */
#define PM_VISIBLE_LIFT 0.1f
bool pm_surface_points_visible(const pm_scene *scene, float3 x, float3 nx, float3 p, float3 np);

#endif
