/* csg_internal.h — the flattened CSG tree both halves of core/shapes/csg*.c use: csg.c
 * builds it, csg_intersect.c intersects rays with it. Private to core/shapes/. */
#ifndef PM_CSG_INTERNAL_H
#define PM_CSG_INTERNAL_H

#include "pm_csg.h"

typedef struct {
    int kind, a, b;      /* pm_csg_kind; operand indices for operations */
    double inv[3][4];    /* leaves: canonical from world */
    double nrm[3][3];    /* leaves: world normal from canonical normal (inverse transpose) */
    double r0, r1, h;    /* sphere: r0; cylinder: r0, h; cone: r0 at z = 0, r1 at z = h */
    double lo[3], hi[3]; /* box, in canonical space */
} csg_node;

struct pm_csg_built {
    int n, root;
    csg_node *nodes;
    double lo[3], hi[3]; /* world bounds */
};

#endif
