/* pm_region_scene.h — lookup regions and photon visibility from the built scene (issue 16:
 * light leaking through walls). Owns: casting a region's rays into the scene, and the
 * occlusion test between a query point and a precomputed-irradiance record. */
#ifndef PM_REGION_SCENE_H
#define PM_REGION_SCENE_H

#include "pm_photon_map.h"
#include "pm_scene.h"

/* The region (pm_photon_region.h) around surface point x, n its geometric normal on the side
 * the estimate gathers from, for lookup radius rmax: PM_REGION_SECTORS + 1 rays into scene,
 * and with support, up to PM_REGION_SECTORS (1 + PM_REGION_BISECT) more where the surface
 * ends. */
void pm_region_of_scene(pm_region *g, const pm_scene *scene, float3 x, float3 n, float rmax, bool support);
/* Is surface point p (normal np, on the side it was lit from) in view of surface point x
 * (normal nx)? The segment between the two points, each lifted off its surface, is tested for
 * occlusion, both lifted along their normals by PM_VISIBLE_LIFT times their distance: two
 * points of one floor are joined by a segment above it, which a wall standing on the floor
 * between them blocks. */
#define PM_VISIBLE_LIFT 0.1f
bool pm_surface_points_visible(const pm_scene *scene, float3 x, float3 nx, float3 p, float3 np);

#endif
