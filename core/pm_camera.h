/* pm_camera.h — pinhole and thin-lens cameras. Conventions: right-handed, the camera's right
 * vector is forward × up, image row 0 is the top, fov_y_deg is the full vertical angle. */
#ifndef PM_CAMERA_H
#define PM_CAMERA_H

#include "pm_math.h"
#include "pm_rng.h"
#include "pm_scene.h"

typedef struct {
    float3 pos, forward, right, up; /* unit basis */
    float tan_half_y, aspect;
    float aperture, focus;
    int width, height;
} pm_camera;

/* Returns PM_OK or PM_ERR_INVALID (look_at == position, up parallel to the view...). */
pm_status pm_camera_init(pm_camera *c, const pm_camera_desc *d, int width, int height, pm_error *err);
/* Primary ray through film position (px, py) in pixels (continuous, row 0 at the top);
 * lens sample u for the thin lens. */
void pm_camera_ray(const pm_camera *c, float px, float py, pm_float2 lens, float3 *o, float3 *d);

#endif
