/* camera.c — pinhole and thin-lens camera ray generation. */
#include "pm_camera.h"
#include "pm_sampling.h"

pm_status pm_camera_init(pm_camera *c, const pm_camera_desc *d, int width, int height, pm_error *err)
{
    float3 fwd = f3_sub(d->look_at, d->position);
    if (!(f3_len(fwd) > 0.0f)) return pm_error_set(err, PM_ERR_INVALID, "camera.look_at", "must differ from camera.position");
    fwd = f3_norm(fwd);
    float3 right = f3_cross(fwd, d->up);
    if (!(f3_len(right) > 1e-6f * f3_len(d->up)) || f3_len(d->up) == 0.0f)
        return pm_error_set(err, PM_ERR_INVALID, "camera.up", "must not be zero or parallel to the view direction");
    right = f3_norm(right);
    c->pos = d->position;
    c->forward = fwd;
    c->right = right;
    c->up = f3_cross(right, fwd);
    c->tan_half_y = tanf(0.5f * d->fov_y_deg * PM_PI / 180.0f);
    c->aspect = (float)width / (float)height;
    c->aperture = d->aperture_radius;
    c->focus = d->focus_distance > 0.0f ? d->focus_distance : f3_len(f3_sub(d->look_at, d->position));
    c->width = width;
    c->height = height;
    return PM_OK;
}

void pm_camera_ray(const pm_camera *c, float px, float py, pm_float2 lens, float3 *o, float3 *d)
{
    /* NDC: x in [-1, 1] left to right, y in [-1, 1] bottom to top (row 0 is the top). */
    float sx = (2.0f * px / (float)c->width - 1.0f) * c->tan_half_y * c->aspect;
    float sy = (1.0f - 2.0f * py / (float)c->height) * c->tan_half_y;
    float3 dir = f3_norm(f3_add(c->forward, f3_add(f3_scale(c->right, sx), f3_scale(c->up, sy))));
    if (c->aperture <= 0.0f) {
        *o = c->pos;
        *d = dir;
        return;
    }
    /* Thin lens: the point on the focal plane stays fixed; the origin moves on the lens. */
    float ft = c->focus / f3_dot(dir, c->forward);
    float3 focus_p = f3_madd(c->pos, dir, ft);
    pm_float2 l = pm_sample_concentric_disc(lens);
    float3 origin = f3_add(c->pos, f3_add(f3_scale(c->right, l.u * c->aperture), f3_scale(c->up, l.v * c->aperture)));
    *o = origin;
    *d = f3_norm(f3_sub(focus_p, origin));
}
