/* shapes.h — shape construction for the scene build: triangulation of quads and boxes,
 * transforms of meshes, and Embree user geometry for the analytic shapes. */
#ifndef PM_SHAPES_H
#define PM_SHAPES_H

#include "../scene_internal.h"

/* Analytic shapes: attach Embree user geometry; returns the geometry id. */
unsigned pm_shape_attach_analytic(RTCDevice dev, RTCScene scene, pm_shape *s);
void pm_shape_bounds(const pm_shape *s, double lo[3], double hi[3]);
/* Fill s from a description (analytic parameters or triangles). Returns the number of
 * degenerate triangles dropped, or -1 on allocation failure. */
int pm_shape_from_desc(pm_shape *s, const pm_shape_desc *d);
void pm_shape_release(pm_shape *s);

#endif
