/* pm_scene_near.h — what lies near a surface point: the few primitives of the built scene
 * within a radius (one Embree point query), and ray questions answered from them without a
 * ray when the answer is provable (issue 16: progressive photonmap's lookup-region probes cost
 * most of a pass on the Cornell boxes, where nearly every probe provably finds nothing).
 *
 * pm_scene_near_collect lists every primitive whose bounds come within `radius` of x (a
 * triangle as its three vertices, a sphere as centre and radius, any other analytic shape as
 * its bounding box), keeping the PM_NEAR_MAX nearest by a lower bound of their distance; if
 * more were near, `complete` shrinks to the distance of the nearest one left out, so every
 * primitive that comes within `complete` of x is listed. A segment that stays inside that
 * ball is then decided exactly from the list (double precision, margins of a fraction of the
 * scene's ray epsilon, far above the rounding of the float rays Embree traces):
 *  - pm_scene_near_misses: the segment is separated from every listed primitive (both ends
 *    strictly on one side of a triangle's plane or beyond one of its edges, outside a sphere,
 *    or apart from a bounding box on some axis), so the ray hits nothing (INFINITY);
 *  - pm_scene_near_hits_facing: the segment crosses a listed triangle T nearly perpendicular
 *    to it (|N . d| >= PM_NEAR_FACING), at least PM_NEAR_INSIDE eps inside its edges, and every
 *    other listed primitive it is not separated from is such a triangle too, crossed within
 *    the segment: then the real ray's first hit lies inside (0, tmax) on a surface whose normal
 *    is within 1 degree of the ray, at most as far as the nearest such crossing inside its
 *    triangle, which is returned (the traced ray may stop at a nearer facing triangle: the
 *    answer is exact for the boolean questions, hit within tmax and normal facing the ray).
 * When neither is provable the caller traces the ray. Cost: one point query and a few dozen
 * flops a listed primitive per question; a mesh point lists its neighbours, `complete` shrinks
 * below any segment's reach, and the query gives up early (min_useful). */
#ifndef PM_SCENE_NEAR_H
#define PM_SCENE_NEAR_H

#include <stdbool.h>
#include <stddef.h>

#include "pm_math.h"
#include "pm_scene.h"

#define PM_NEAR_MAX 12
#define PM_NEAR_FACING 0.9999    /* |N . d| of the triangles a provable hit may land on */
#define PM_NEAR_INSIDE 4.0       /* how far inside its edges the crossing must be, in eps */
#define PM_NEAR_MARGIN 0.25      /* separation margin, in eps */
#define PM_NEAR_FLAT 0.5         /* "flat": nothing listed reaches higher over x's plane, in eps */

typedef struct {
    int kind;                    /* 0 triangle, 1 sphere, 2 bounding box only */
    unsigned geom, prim;
    double v[3][3];              /* triangle vertices; sphere: v[0] centre; box: v[0] lo, v[1] hi */
    double nrm[3], off;          /* triangle: unit normal, plane nrm . p = off */
    double edge[3][3], eoff[3];  /* triangle: in-plane outward edge normals, edge planes edge . p = eoff */
    double lo[3], hi[3];         /* bounds */
    double radius;               /* sphere */
} pm_near_prim;

typedef struct {
    double x[3], n[3];
    bool flat;                   /* nothing listed reaches PM_NEAR_FLAT eps above the plane of x, n */
    double eps;                  /* the scene's ray epsilon at x */
    double complete;             /* every primitive within this distance of x is listed (0: none is known) */
    double lim2;                 /* the squared radius a segment must stay inside */
    double min_useful;
    int count;
    const pm_near_prim *prim[PM_NEAR_MAX];
    double lb[PM_NEAR_MAX];      /* lower bounds of their distances to x */
    pm_near_prim store[PM_NEAR_MAX]; /* what the point query found */
} pm_scene_near;

/* The primitives of a scene's small shapes (at most PM_NEAR_SHAPE triangles: quads, boxes,
 * analytic shapes; at most PM_NEAR_SCAN in all) prepared once, and every shape's bounds: a
 * collect with the table scans the shapes whose bounds come near and their primitives, and a
 * large mesh that comes near only bounds `complete` at its box's distance (a floor beside the
 * bunny stays provable short of it). Cheaper than the point query and its callbacks, which on
 * the bench-real scenes cost more than the rays they saved (gap: +34% instructions in the
 * lookups). NULL when the small shapes hold too many primitives (or without memory). */
#define PM_NEAR_SHAPE 64
#define PM_NEAR_SCAN 4096
typedef struct pm_scene_near_table pm_scene_near_table;
pm_scene_near_table *pm_scene_near_table_build(const pm_scene *s);
void pm_scene_near_table_free(pm_scene_near_table *t);
/* Its memory (a cache's accounting: struct pm_photon_maps keeps one). */
size_t pm_scene_near_table_bytes(const pm_scene_near_table *t);
/* Is shape one of the table's small shapes (not a large mesh, where its own neighbouring
 * triangles leave next to nothing provable and the collect would only cost)? */
bool pm_scene_near_table_small(const pm_scene_near_table *t, int shape);

/* Provably no hit along o + t d, t in (0, tmax), from the table alone (no list, no ball): the
 * segment is apart from the bounds of every shape but the small ones, and separated (as in
 * pm_scene_near_misses, margin PM_NEAR_MARGIN eps) from every primitive of those whose bounds
 * it comes near. Cheaper than a collect for one segment (precomputed irradiance's occlusion
 * test, pm_region_near.h). False also for a table of another scene (shape count). */
bool pm_scene_near_table_misses(const pm_scene_near_table *t, const pm_scene *s, float3 o, float3 d, float tmax);

/* List the primitives within radius of x (n: the surface's normal there, for the quick test
 * of a segment above everything listed: the tangent and upward probes); min_useful: below this
 * `complete` nothing the caller asks can be proved, so the query stops (complete = 0). */
void pm_scene_near_collect(const pm_scene *s, const pm_scene_near_table *t, float3 x, float3 n, float radius,
                           float min_useful, pm_scene_near *q);
/* Provably no hit along o + t d, t in (0, tmax)? */
bool pm_scene_near_misses(const pm_scene_near *q, float3 o, float3 d, float tmax);
/* Provably a hit in (0, tmax) on a surface facing d within 1 degree? Then *t (the first hit is
 * no farther) and *ng (that surface's unit normal, either orientation). */
bool pm_scene_near_hits_facing(const pm_scene_near *q, float3 o, float3 d, float tmax, float *t, float3 *ng);

#endif
