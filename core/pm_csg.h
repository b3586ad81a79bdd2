/* pm_csg.h — constructive solid geometry in the scene description: a binary tree whose
 * inner nodes are union, intersection or difference and whose leaves are closed primitives
 * (sphere, box, capped cylinder, capped cone), each node with its own affine transform. A
 * `csg` shape (pm_shape_desc.csg) owns its tree; the scene build flattens it and intersects it
 * as Embree user geometry (core/shapes/csg.c). The parameter tables here are the JSON contract
 * of the operands (proto/csg_parse.c reads them; proto/scene.md documents them). */
#ifndef PM_CSG_H
#define PM_CSG_H

#include "pm_math.h"
#include "pm_params.h"

typedef enum {
    PM_CSG_UNION = 0,        /* operations: values are the indices of "op" */
    PM_CSG_INTERSECTION = 1,
    PM_CSG_DIFFERENCE = 2,   /* a minus b */
    PM_CSG_SPHERE,
    PM_CSG_BOX,
    PM_CSG_CYLINDER,
    PM_CSG_CONE
} pm_csg_kind;

static inline int pm_csg_is_op(pm_csg_kind k) { return k <= PM_CSG_DIFFERENCE; }

/* Parameters of every node kind (each kind's table names the fields it uses). */
typedef struct {
    float3 center;             /* sphere */
    float radius;              /* sphere; cylinder; cone: radius at p0 */
    float radius1;             /* cone: radius at p1 (0: pointed) */
    float3 min, max;           /* box */
    float3 p0, p1;             /* cylinder, cone: axis end points */
    int op;                    /* operation nodes: pm_csg_kind (union, intersection, difference) */
    float3 translate, rotate_deg, scale;
    int has_transform;
} pm_csg_params;

typedef struct pm_csg_node {
    pm_csg_kind kind;
    pm_csg_params prm;
    struct pm_csg_node *a, *b; /* operations: both operands (owned); leaves: NULL */
} pm_csg_node;

typedef struct {
    const char *name;          /* JSON "type" of an operand: "csg", "sphere", "box", "cylinder", "cone" */
    pm_csg_kind kind;          /* for "csg": PM_CSG_UNION (the real operation comes from "op") */
    const pm_param *params;
    const char *doc;
} pm_csg_kind_desc;

/* Operand kinds, terminated by name == NULL. */
const pm_csg_kind_desc *pm_csg_kinds(void);
/* The names of "op", NULL-terminated, indexed by pm_csg_kind. */
const char *const *pm_csg_op_names(void);
/* Free a tree (NULL is fine). */
void pm_csg_free(pm_csg_node *n);
/* Number of leaves and depth (a single leaf has depth 1). */
int pm_csg_leaves(const pm_csg_node *n);
int pm_csg_depth(const pm_csg_node *n);

#endif
