/* scene_desc.c — the scene description's parameter tables (shapes, camera; each light's is in
 * its file, core/lights/) and its destructor. The tables are the contract of the JSON scene format (see proto/scene.md). */
#include <stdlib.h>
#include <string.h>

#include "pm_csg.h"
#include "pm_scene.h"

#define SP(f) offsetof(pm_shape_params, f)
#define CP(f) offsetof(pm_camera_desc, f)
#define BIG 1e7
#define REQ PM_PF_REQUIRED

/* Keys every shape accepts besides its own (material, transform.*). */
#define SHAPE_COMMON                                                                                      \
    {"material", PM_P_STRING, SP(material), {0, 0, 0}, 0, 0, REQ, NULL, "name of an entry in \"materials\""}, \
    PM_TRANSFORM_PARAM_LINES(pm_shape_params, "scale (a number or [x, y, z]); applied first")

static const pm_param sphere_params[] = {
    {"center", PM_P_VEC3, SP(center), {0, 0, 0}, -BIG, BIG, REQ, NULL, "centre"},
    {"radius", PM_P_FLOAT, SP(radius), {1, 0, 0}, 0, BIG, REQ | PM_PF_MIN_EXCL, NULL, "radius"},
    SHAPE_COMMON, PM_PARAM_END};
static const pm_param quad_params[] = {
    {"origin", PM_P_VEC3, SP(origin), {0, 0, 0}, -BIG, BIG, REQ, NULL, "one corner"},
    {"edge1", PM_P_VEC3, SP(edge1), {1, 0, 0}, -BIG, BIG, REQ, NULL, "first edge; the normal is edge1 × edge2"},
    {"edge2", PM_P_VEC3, SP(edge2), {0, 1, 0}, -BIG, BIG, REQ, NULL, "second edge"},
    SHAPE_COMMON, PM_PARAM_END};
static const pm_param box_params[] = {
    {"min", PM_P_VEC3, SP(min), {0, 0, 0}, -BIG, BIG, REQ, NULL, "lower corner (before the transform)"},
    {"max", PM_P_VEC3, SP(max), {1, 1, 1}, -BIG, BIG, REQ, NULL, "upper corner; each component > min"},
    SHAPE_COMMON, PM_PARAM_END};
static const pm_param disk_params[] = {
    {"center", PM_P_VEC3, SP(center), {0, 0, 0}, -BIG, BIG, REQ, NULL, "centre"},
    {"normal", PM_P_DIR3, SP(normal), {0, 1, 0}, -BIG, BIG, REQ, NULL, "front-side normal"},
    {"radius", PM_P_FLOAT, SP(radius), {1, 0, 0}, 0, BIG, REQ | PM_PF_MIN_EXCL, NULL, "radius"},
    SHAPE_COMMON, PM_PARAM_END};
static const pm_param cylinder_params[] = {
    PM_AXIS_PARAM_LINES(pm_shape_params, "centre of the top (≠ p0)", "radius"),
    {"capped", PM_P_BOOL, SP(capped), {1, 0, 0}, 0, 1, 0, NULL, "close both ends with disks"},
    SHAPE_COMMON, PM_PARAM_END};
static const pm_param mesh_params[] = {
    {"file", PM_P_STRING, SP(file), {0, 0, 0}, 0, 0, REQ, NULL,
     "OBJ/PLY/glTF/... file relative to the scene file's directory (may not leave it)"},
    SHAPE_COMMON, PM_PARAM_END};

static const char *const csg_ops[] = {"union", "intersection", "difference", NULL};
static const pm_param csg_params[] = {
    {"op", PM_P_ENUM, SP(csg_op), {0, 0, 0}, 0, 0, REQ, csg_ops,
     "the operation on the solids \"a\" and \"b\" (difference: a minus b); a and b are CSG operands (see below)"},
    SHAPE_COMMON, PM_PARAM_END};

static const pm_shape_kind shape_kinds[] = {
    {"sphere", PM_SHAPE_SPHERE, sphere_params, "a sphere"},
    {"quad", PM_SHAPE_QUAD, quad_params, "a parallelogram origin + s·edge1 + t·edge2, s,t in [0,1]"},
    {"box", PM_SHAPE_BOX, box_params, "an axis-aligned box (then transformed)"},
    {"disk", PM_SHAPE_DISK, disk_params, "a flat disc"},
    {"cylinder", PM_SHAPE_CYLINDER, cylinder_params, "a cylinder between p0 and p1"},
    {"mesh", PM_SHAPE_MESH, mesh_params, "a triangle mesh loaded with assimp"},
    {"csg", PM_SHAPE_CSG, csg_params, "constructive solid geometry: union, intersection or difference of two solids"},
    {NULL, 0, NULL, NULL}};

static const pm_param camera_params[] = {
    {"position", PM_P_VEC3, CP(position), {0, 0, 0}, -BIG, BIG, REQ, NULL, "eye position"},
    {"look_at", PM_P_VEC3, CP(look_at), {0, 0, 1}, -BIG, BIG, REQ, NULL, "point looked at (≠ position)"},
    {"up", PM_P_VEC3, CP(up), {0, 1, 0}, -BIG, BIG, 0, NULL, "up vector (not parallel to the view)"},
    {"fov_y_deg", PM_P_FLOAT, CP(fov_y_deg), {40, 0, 0}, 0, 179, PM_PF_MIN_EXCL, NULL, "full vertical field of view"},
    {"aperture_radius", PM_P_FLOAT, CP(aperture_radius), {0, 0, 0}, 0, BIG, 0, NULL, "thin-lens radius (0 = pinhole)"},
    {"focus_distance", PM_P_FLOAT, CP(focus_distance), {1, 0, 0}, 0, BIG, PM_PF_MIN_EXCL, NULL,
     "distance of the plane in focus (default: |look_at - position|)"},
    PM_PARAM_END};

const pm_shape_kind *pm_shape_kinds(void) { return shape_kinds; }
const pm_param *pm_camera_params(void) { return camera_params; }

void pm_mesh_free(pm_mesh *m)
{
    if (!m) return;
    free(m->p);
    free(m->n);
    free(m->uv);
    free(m->idx);
    free(m);
}

void pm_scene_desc_free(pm_scene_desc *d)
{
    if (!d) return;
    for (int i = 0; i < d->nshapes; i++) {
        pm_mesh_free(d->shapes[i].mesh);
        pm_csg_free(d->shapes[i].csg);
    }
    free(d->shapes);
    free(d->materials);
    free(d->lights);
    pm_texture_table_free(&d->textures);
    memset(d, 0, sizeof *d);
}

int pm_scene_desc_find_material(const pm_scene_desc *d, const char *name)
{
    for (int i = 0; i < d->nmaterials; i++)
        if (strcmp(d->materials[i].name, name) == 0) return i;
    return -1;
}
