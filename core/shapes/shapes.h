/* shapes.h — shape construction for the scene build: triangulation of quads and boxes,
 * transforms of meshes, Embree user geometry for the analytic shapes, and CSG solids. */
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

/* CSG (csg.c): flatten a tree into s->csg (bounds, area); 0, or -1 on OOM / an invalid tree. */
struct pm_csg_node;
int pm_csg_build(pm_shape *s, const struct pm_csg_node *root);
void pm_csg_release(struct pm_csg_built *c);
void pm_csg_bounds(const struct pm_csg_built *c, double lo[3], double hi[3]);
/* First boundary of the solid along org + t·dir with tmin < t < tmax, and its outward normal. */
bool pm_csg_hit(const struct pm_csg_built *c, const float org[3], const float dir[3], double tmin, double tmax,
                double *t, double ng[3]);

#endif
