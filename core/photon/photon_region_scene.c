/* photon_region_scene.c — lookup regions cut by the scene's geometry and point-to-point
 * visibility for precomputed irradiance (pm_region_scene.h). */
#include "pm_photon_region.h"
#include "pm_region_scene.h"

static float probe(void *ctx, float3 o, float3 d, float tmax, float3 *ng)
{
    pm_hit hit;
    if (!pm_scene_intersect(ctx, o, d, tmax, &hit)) return INFINITY;
    *ng = hit.ng;
    return hit.t;
}

float pm_scene_probe_cast(void *ctx, float3 o, float3 d, float tmax, float3 *ng)
{
    pm_scene_probe *p = ctx;
    p->rays++;
    return probe((void *)p->scene, o, d, tmax, ng);
}

void pm_region_of_scene(pm_region *g, const pm_scene *scene, float3 x, float3 n, float rmax, bool support)
{
    pm_region_probe(g, x, n, rmax, pm_scene_eps(scene, x), support, probe, (void *)scene);
}

bool pm_surface_points_segment(const pm_scene *scene, float3 x, float3 nx, float3 p, float3 np, float3 *o, float3 *dir, float *tmax)
{
    float3 d = f3_sub(p, x);
    float dist = f3_len(d);
    float ex = pm_scene_eps(scene, x), ep = pm_scene_eps(scene, p);
    if (!(dist > 4.0f * (ex + ep))) return false;
    /* lift both ends by a tenth of their distance (at least the scene's epsilon): the chord
     * between two points of a curved surface whose normals agree within 25 degrees sags below
     * it by at most d theta / 8 < 0.06 d, so the lifted segment clears the surface itself but
     * not a wall between them that is taller than a tenth of their distance */
    float lift = fmaxf(PM_VISIBLE_LIFT * dist, 2.0f * fmaxf(ex, ep));
    float3 a = f3_madd(x, nx, lift), b = f3_madd(p, np, lift);
    float3 ab = f3_sub(b, a);
    float len = f3_len(ab);
    if (!(len > 0.0f)) return false;
    *o = a, *dir = f3_scale(ab, 1.0f / len), *tmax = len * (1.0f - 1e-4f);
    return true;
}

bool pm_surface_points_visible(const pm_scene *scene, float3 x, float3 nx, float3 p, float3 np)
{
    float3 a, dir;
    float tmax;
    if (!pm_surface_points_segment(scene, x, nx, p, np, &a, &dir, &tmax)) return true;
    return !pm_scene_occluded(scene, a, dir, tmax);
}

void pm_scene_probe_near_init(pm_scene_probe_near *p, const pm_scene *scene, const pm_scene_near_table *table, float3 x,
                              float3 n, float rmax, float eps, float rho_max)
{
    /* pm_region_probe: the up ray to eps + 2 PM_REGION_LIFT rmax, the tangent rays at the lift
     * to rmax / cos(pi / M); pm_region_cut_support: probes from rho / cos(2 pi / P) along a
     * tangent ray at the lift down to PM_REGION_DEPTH rho / cos(pi / P) below x */
    float lift = fmaxf(PM_REGION_LIFT * rmax, 2.0f * eps), up = eps + 2.0f * PM_REGION_LIFT * rmax;
    float len = rmax / (float)cos(M_PI / PM_REGION_SECTORS);
    float rs = rho_max > 0.0f ? rho_max / (float)cos(2.0 * M_PI / PM_REGION_SUPPORT) : 0.0f;
    float ds = rho_max > 0.0f ? PM_REGION_DEPTH * rho_max / (float)cos(M_PI / PM_REGION_SUPPORT) : 0.0f;
    float reach = fmaxf(up, fmaxf(sqrtf(len * len + lift * lift), sqrtf(rs * rs + fmaxf(lift, ds) * fmaxf(lift, ds))));
    pm_scene_probe_near_init_reach(p, scene, table, x, n, eps, up, reach);
}

void pm_scene_probe_near_init_reach(pm_scene_probe_near *p, const pm_scene *scene, const pm_scene_near_table *table, float3 x,
                                    float3 n, float eps, float up, float reach)
{
    p->cast.scene = scene;
    p->cast.rays = 0;
    p->traced = 0;
    p->n = n;
    pm_scene_near_collect(scene, table, x, n, 1.01f * reach + 4.0f * eps, up + eps, &p->near);
}

float pm_scene_probe_near_cast(void *ctx, float3 o, float3 d, float tmax, float3 *ng)
{
    pm_scene_probe_near *p = ctx;
    p->cast.rays++;
    float t;
    if (f3_dot(d, p->n) <= -(float)PM_NEAR_FACING) { /* a support probe: mostly lands on the surface */
        if (pm_scene_near_hits_facing(&p->near, o, d, tmax, &t, ng)) return t;
    } else if (pm_scene_near_misses(&p->near, o, d, tmax)) {
        return INFINITY;
    }
    p->traced++;
    return probe((void *)p->cast.scene, o, d, tmax, ng);
}
