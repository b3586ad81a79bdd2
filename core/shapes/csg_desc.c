/* csg_desc.c — the parameter tables of CSG operands (the JSON contract read by
 * proto/csg_parse.c and documented in proto/scene.md) and the tree's destructor and counts. */
#include <stdlib.h>

#include "pm_csg.h"

#define CP(f) offsetof(pm_csg_params, f)
#define BIG 1e7
#define REQ PM_PF_REQUIRED

static const char *const op_names[] = {"union", "intersection", "difference", NULL};

#define CSG_TRANSFORM \
    PM_TRANSFORM_PARAM_LINES(pm_csg_params, "scale (a number or [x, y, z], non-uniform allowed); applied first")

static const pm_param op_params[] = {
    {"op", PM_P_ENUM, CP(op), {0, 0, 0}, 0, 0, REQ, op_names, "the operation on the operands \"a\" and \"b\" (difference: a minus b)"},
    CSG_TRANSFORM, PM_PARAM_END};
static const pm_param sphere_params[] = {
    {"center", PM_P_VEC3, CP(center), {0, 0, 0}, -BIG, BIG, 0, NULL, "centre"},
    {"radius", PM_P_FLOAT, CP(radius), {1, 0, 0}, 0, BIG, REQ | PM_PF_MIN_EXCL, NULL, "radius"},
    CSG_TRANSFORM, PM_PARAM_END};
static const pm_param box_params[] = {
    {"min", PM_P_VEC3, CP(min), {0, 0, 0}, -BIG, BIG, REQ, NULL, "lower corner"},
    {"max", PM_P_VEC3, CP(max), {1, 1, 1}, -BIG, BIG, REQ, NULL, "upper corner; each component > min"},
    CSG_TRANSFORM, PM_PARAM_END};
static const pm_param cylinder_params[] = {
    PM_AXIS_PARAM_LINES(pm_csg_params, "centre of the top (≠ p0)", "radius"),
    CSG_TRANSFORM, PM_PARAM_END};
static const pm_param cone_params[] = {
    PM_AXIS_PARAM_LINES(pm_csg_params, "centre of the top or the apex (≠ p0)", "radius at p0"),
    {"radius1", PM_P_FLOAT, CP(radius1), {0, 0, 0}, 0, BIG, 0, NULL, "radius at p1 (0: a pointed cone)"},
    CSG_TRANSFORM, PM_PARAM_END};

static const pm_csg_kind_desc kinds[] = {
    {"csg", PM_CSG_UNION, op_params, "a nested operation with operands \"a\" and \"b\""},
    {"sphere", PM_CSG_SPHERE, sphere_params, "a solid sphere"},
    {"box", PM_CSG_BOX, box_params, "a solid axis-aligned box (then transformed)"},
    {"cylinder", PM_CSG_CYLINDER, cylinder_params, "a solid cylinder closed at both ends"},
    {"cone", PM_CSG_CONE, cone_params, "a solid (truncated) cone closed at both ends"},
    {NULL, 0, NULL, NULL}};

const pm_csg_kind_desc *pm_csg_kinds(void) { return kinds; }
const char *const *pm_csg_op_names(void) { return op_names; }

void pm_csg_free(pm_csg_node *n)
{
    if (!n) return;
    pm_csg_free(n->a);
    pm_csg_free(n->b);
    free(n);
}

int pm_csg_leaves(const pm_csg_node *n)
{
    if (!n) return 0;
    if (!pm_csg_is_op(n->kind)) return 1;
    return pm_csg_leaves(n->a) + pm_csg_leaves(n->b);
}

int pm_csg_depth(const pm_csg_node *n)
{
    if (!n) return 0;
    if (!pm_csg_is_op(n->kind)) return 1;
    int a = pm_csg_depth(n->a), b = pm_csg_depth(n->b);
    return 1 + (a > b ? a : b);
}
