/* pm_region_near.h — a lookup region (pm_region_probe) cast through the primitives near the
 * lookup (pm_scene_probe_near, pm_region_scene.h) for the one-map photon-map integrators and
 * sppm (issue 16: the region rays of precomputed-irradiance records, of the final-gather and
 * direct estimates and of sppm's visible points were most of their cost on the Cornell boxes,
 * where nearly every such ray provably finds nothing). The rays the near primitives decide are
 * not traced; the region is the same bit for bit (pm_region_scene.h says why), so the images
 * are too. */
#ifndef PM_REGION_NEAR_H
#define PM_REGION_NEAR_H

#include "pm_region_scene.h"

/* pm_region_probe(g, x, n, rmax, pm_scene_eps(scene, x), support) into scene. With a table
 * (pm_scene_near_table_build's) and use_near, the primitives within the reach of every ray it
 * may cast (the up ray, the tangent rays and, with support, the support probes down to
 * PM_REGION_DEPTH rmax below x) are listed first and the rays they decide are answered from
 * them; else every ray is traced. use_near: the caller's guess that listing pays (the lookup
 * is on one of the table's small shapes: pm_scene_near_table_small); it never changes the
 * region. Returns the rays pm_region_probe asked, proved or traced (what the integrators
 * count as visibility rays, and auto's pilot reads, stays the same); *traced (may be NULL)
 * receives those traced. */
uint64_t pm_region_of_scene_near(pm_region *g, const pm_scene *scene, const pm_scene_near_table *table, bool use_near,
                                 float3 x, float3 n, float rmax, bool support, uint64_t *traced);

/* pm_surface_points_visible (pm_region_scene.h) with its segment first tested against the
 * table (pm_scene_near_table_misses; table may be NULL): provably clear -> visible without a
 * ray, else the ray is traced. The same answer. *traced (may be NULL) counts the rays traced. */
bool pm_surface_points_visible_near(const pm_scene *scene, const pm_scene_near_table *table, float3 x, float3 nx, float3 p,
                                    float3 np, uint64_t *traced);

#endif
