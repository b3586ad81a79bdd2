/* prepare.c — what the point-like lights share once the scene's bounds are known: the
 * projection map (pm_light_projection_prepare, from the prepare hooks of point.c and spot.c)
 * and the public pm_light_projection query for the render's decisions. */
#include "light_util.h"

void pm_light_projection_prepare(pm_light *l, const pm_scene *s, float3 p, double full_omc)
{
    l->proj = false;
    l->proj_full_omc = full_omc;
    if (!s->has_geometry) return;
    float3 c = s->geo_center;
    float R = s->geo_radius > 0.0f ? s->geo_radius : 1.0f;
    /* Outside the bounding sphere every direction that can hit geometry lies in the cone
     * the sphere subtends: aim photons there only (Jensen's projection map, as a cone). */
    double omc;
    float3 axis;
    if (pm_light_sphere_cone(p, c, R, &omc, &axis) && omc < full_omc) {
        l->proj = true;
        l->proj_omc = omc;
        l->proj_frame = pm_frame_from_normal(axis);
    }
}

bool pm_light_projection(const pm_light *l, float *fraction)
{
    if (!l->proj) {
        if (fraction) *fraction = 1.0f;
        return false;
    }
    if (fraction) *fraction = (float)(l->proj_omc / l->proj_full_omc);
    return true;
}

/* The bounding sphere of the geometry alone (unit sphere at the origin without geometry). */
void pm_light_geometry_sphere(const pm_scene *s, float3 *c, float *R)
{
    *c = s->has_geometry ? s->geo_center : f3s(0.0f);
    *R = s->has_geometry && s->geo_radius > 0.0f ? s->geo_radius : 1.0f;
}
