/* prepare.c — light data that depends on the built scene's bounds (pm_light_prepare): the
 * spot's cosines and frame, the projection maps of point and spot lights, and the directional
 * light's emission disc. Also the public pm_light_projection query for the render's decisions. */
#include "light_util.h"

void pm_light_prepare(pm_light *l, const pm_scene *s)
{
    float3 c = s->has_geometry ? s->geo_center : f3s(0.0f);
    float R = s->has_geometry && s->geo_radius > 0.0f ? s->geo_radius : 1.0f;
    l->proj = false;
    if (l->type == PM_LIGHT_SPOT || l->type == PM_LIGHT_DIRECTIONAL) l->frame = pm_frame_from_normal(f3_norm(l->prm.direction));
    if (l->type == PM_LIGHT_SPOT) {
        float outer = l->prm.outer_deg, inner = fminf(l->prm.inner_deg, outer);
        l->cos_outer = cosf(outer * (PM_PI / 180.0f));
        l->cos_inner = cosf(inner * (PM_PI / 180.0f));
    }
    if (l->type == PM_LIGHT_DIRECTIONAL) {
        /* The disc: radius R, centred 2R up-light from the sphere's centre (outside it). */
        l->disc_radius = R;
        l->disc_center = f3_madd(c, l->frame.n, -2.0f * R);
        l->far_dist = 4.0f * R;
    }
    if ((l->type == PM_LIGHT_POINT || l->type == PM_LIGHT_SPOT) && s->has_geometry) {
        /* Outside the bounding sphere every direction that can hit geometry lies in the cone
         * the sphere subtends: aim photons there only (Jensen's projection map, as a cone). */
        double omc;
        float3 axis;
        if (pm_light_sphere_cone(l->prm.position, c, R, &omc, &axis)) {
            double spot_omc = 2.0;
            if (l->type == PM_LIGHT_SPOT) spot_omc = 1.0 - cos((double)l->prm.outer_deg * (M_PI / 180.0));
            if (omc < spot_omc) {
                l->proj = true;
                l->proj_omc = omc;
                l->proj_frame = pm_frame_from_normal(axis);
            }
        }
    }
}

bool pm_light_projection(const pm_light *l, float *fraction)
{
    if (!l->proj) {
        if (fraction) *fraction = 1.0f;
        return false;
    }
    double full = 2.0;
    if (l->type == PM_LIGHT_SPOT) full = 1.0 - cos((double)l->prm.outer_deg * (M_PI / 180.0));
    if (fraction) *fraction = (float)(l->proj_omc / full);
    return true;
}
