/* photon_region_near.c — lookup regions cast through the primitives near the lookup
 * (pm_region_near.h). */
#include "pm_photon_region.h"
#include "pm_region_near.h"

uint64_t pm_region_of_scene_near(pm_region *g, const pm_scene *scene, const pm_scene_near_table *table, bool use_near,
                                 float3 x, float3 n, float rmax, bool support, uint64_t *traced)
{
    float eps = pm_scene_eps(scene, x);
    pm_scene_probe_near p;
    if (!table || !use_near || !(rmax > 0.0f) || isinf(rmax)) {
        pm_scene_probe pc = {scene, 0};
        pm_region_probe(g, x, n, rmax, eps, support, pm_scene_probe_cast, &pc);
        if (traced) *traced = pc.rays;
        return pc.rays;
    }
    if (!support) {
        pm_scene_probe_near_init(&p, scene, table, x, n, rmax, eps, 0.0f);
    } else {
        /* pm_region_probe's reach (pm_scene_probe_near_init's for the up and tangent rays): the
         * up ray to eps + 2 PM_REGION_LIFT rmax; the tangent rays at a lift h of at most
         * max(PM_REGION_LIFT rmax, 2 eps) to len = rmax / cos(pi / M); its support probes from
         * h above x at rho < len down to PM_REGION_DEPTH rho below x */
        float lift = fmaxf(PM_REGION_LIFT * rmax, 2.0f * eps), up = eps + 2.0f * PM_REGION_LIFT * rmax;
        float len = rmax / (float)cos(M_PI / PM_REGION_SECTORS);
        float h = fmaxf(lift, PM_REGION_DEPTH * len);
        float reach = fmaxf(up, sqrtf(len * len + h * h));
        pm_scene_probe_near_init_reach(&p, scene, table, x, n, eps, up, reach);
    }
    pm_region_probe(g, x, n, rmax, eps, support, pm_scene_probe_near_cast, &p);
    if (traced) *traced = p.traced;
    return p.cast.rays;
}

bool pm_surface_points_visible_near(const pm_scene *scene, const pm_scene_near_table *table, float3 x, float3 nx, float3 p,
                                    float3 np, uint64_t *traced)
{
    float3 a, dir;
    float tmax;
    if (!pm_surface_points_segment(scene, x, nx, p, np, &a, &dir, &tmax)) return true; /* pm_surface_points_visible's segment */
    if (table && pm_scene_near_table_misses(table, scene, a, dir, tmax)) return true;
    if (traced) (*traced)++;
    return !pm_scene_occluded(scene, a, dir, tmax);
}
