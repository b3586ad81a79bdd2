/* pm_scene.h — the scene: a plain description (filled by proto/ from JSON, or by tests in C)
 * and the built form used by rendering (Embree scene, materials, lights with a power CDF).
 *
 * Ownership: pm_scene_desc owns its arrays (free with pm_scene_desc_free). pm_scene_build copies
 * what it needs, so the description can be freed afterwards. The built scene is immutable and
 * shared by all render threads. */
#ifndef PM_SCENE_H
#define PM_SCENE_H

#include <stdbool.h>
#include <stdint.h>

#include "pm_bsdf.h"
#include "pm_error.h"
#include "pm_limits.h"
#include "pm_math.h"
#include "pm_params.h"
#include "pm_texture.h"

typedef enum {
    PM_SHAPE_SPHERE,
    PM_SHAPE_QUAD,
    PM_SHAPE_BOX,
    PM_SHAPE_DISK,
    PM_SHAPE_CYLINDER,
    PM_SHAPE_MESH,
    PM_SHAPE_CSG,        /* constructive solid geometry (pm_csg.h) */
    PM_SHAPE_TYPE_COUNT
} pm_shape_type;

/* Triangle mesh data (owned). */
typedef struct {
    uint32_t nverts, ntris;
    float3 *p;       /* nverts positions */
    float3 *n;       /* nverts shading normals, or NULL */
    pm_float2 *uv;   /* nverts texture coordinates, or NULL */
    uint32_t *idx;   /* 3 * ntris vertex indices */
} pm_mesh;

/* Parameters of every shape kind (one struct; each kind's table names the fields it uses). */
typedef struct {
    float3 center;              /* sphere, disk */
    float radius;               /* sphere, disk, cylinder */
    float3 origin, edge1, edge2;/* quad */
    float3 min, max;            /* box */
    float3 normal;              /* disk */
    float3 p0, p1;              /* cylinder axis end points */
    int capped;                 /* cylinder: closed by two disks */
    char file[PM_PARAM_STRLEN]; /* mesh: path relative to the scene file */
    char material[PM_NAME_LEN];
    /* transform (applied to the shape) */
    float3 translate, rotate_deg, scale;
    int has_transform;
    int csg_op;                 /* csg: the root operation (pm_csg_kind: union, intersection, difference) */
} pm_shape_params;

struct pm_csg_node;             /* pm_csg.h */

typedef struct {
    pm_shape_type type;
    pm_shape_params prm;
    int material;        /* index into materials, or -1 for the black back of a light */
    int light;           /* index of the area light this shape is, or -1 */
    pm_mesh *mesh;       /* meshes (owned), and the triangulation of quads/boxes is built later */
    struct pm_csg_node *csg; /* csg: the tree (owned; its root carries csg_op and the transform) */
} pm_shape_desc;

/* One constant per line of core/lights/lights.def (the light registry). */
typedef enum {
#define PM_LIGHT_TYPE(name, ops) PM_LIGHT_##name,
#include "lights/lights.def"
#undef PM_LIGHT_TYPE
    PM_LIGHT_TYPE_COUNT
} pm_light_type;

/* A described light: its type and the type's own parameter struct (defined in its file
 * under core/lights/, laid out by nothing outside it) in a fixed block that generic code
 * fills, checks and hashes through the type's table (pm_light_kind.params). Build one with
 * pm_light_desc_init and pm_light_set (or parse it from JSON, proto/). */
typedef struct {
    pm_light_type type;
    _Alignas(16) unsigned char prm[PM_LIGHT_PARAM_BYTES];
    int image;            /* 1 + index in pm_scene_desc.textures of the image its PM_PF_IMAGE
                           * parameter names (loaded by proto); 0: none */
    int shape;            /* for area/sphere lights: index of the emitting shape, set by build */
} pm_light_desc;

typedef struct {
    float3 position, look_at, up;
    float fov_y_deg;
    float aperture_radius, focus_distance;
} pm_camera_desc;

typedef struct {
    pm_material *materials;
    int nmaterials;
    pm_shape_desc *shapes;
    int nshapes;
    pm_light_desc *lights;
    int nlights;
    pm_camera_desc camera;
    int width, height;
    pm_texture_table textures; /* referenced by PM_P_RGB_TEX material parameters (owned) */
} pm_scene_desc;

void pm_scene_desc_free(pm_scene_desc *d);
void pm_mesh_free(pm_mesh *m);
/* Index of a material by name, or -1. */
int pm_scene_desc_find_material(const pm_scene_desc *d, const char *name);

/* Parameter tables per shape and light type (used by proto for validation and docs). */
typedef struct {
    const char *name;        /* JSON "type" */
    pm_shape_type type;
    const pm_param *params;
    const char *doc;
} pm_shape_kind;
typedef struct {
    const char *name;        /* JSON "type" */
    pm_light_type type;
    const pm_param *params;  /* offsets into the type's own struct in pm_light_desc.prm */
    size_t params_size;      /* sizeof that struct (<= PM_LIGHT_PARAM_BYTES) */
    const char *doc;
    bool infinite;           /* seen by escaping rays: at most one such light per scene */
    /* Optional cross-parameter check after the table's own checks. given has bit i set when
     * params[i] was in the input. Non-zero: invalid; *param (NULL: the light itself) and
     * *message say why. */
    int (*check)(const void *prm, uint64_t given, const char **param, const char **message);
} pm_light_kind;
const pm_shape_kind *pm_shape_kinds(void);   /* terminated by name == NULL */
/* The describable lights of core/lights/lights.def, in its order (terminated by name == NULL). */
const pm_light_kind *pm_light_kinds(void);
const pm_light_kind *pm_light_kind_find(const char *name); /* NULL if unknown */
/* A description of the named light type holding its table's defaults (image 0, shape -1);
 * false for a name pm_light_kinds does not list. */
bool pm_light_desc_init(pm_light_desc *l, const char *type);
/* Set or read a parameter of l's type by its table name (pm_params_set: n = 1 or 3 floats;
 * DIR3 stored normalised). 0, or -1: the type has no such parameter, or n does not fit. */
int pm_light_set(pm_light_desc *l, const char *name, const float *v, int n);
int pm_light_get(const pm_light_desc *l, const char *name, float *v, int n);
static inline int pm_light_setf(pm_light_desc *l, const char *name, float v) { return pm_light_set(l, name, &v, 1); }
static inline int pm_light_set3(pm_light_desc *l, const char *name, float3 v)
{
    float a[3] = {v.x, v.y, v.z};
    return pm_light_set(l, name, a, 3);
}
/* A light that is a shape (area: a quad, sphere: a sphere): that shape's description (no
 * material, no mesh), for the shape's own checks; false for other lights. */
bool pm_light_desc_shape(const pm_light_desc *l, pm_shape_desc *out);
const pm_param *pm_camera_params(void);
/* Load a light's image (the file of a PM_PF_IMAGE parameter, e.g. the environment's lat-long
 * map; EXR, HDR, ... through OpenImageIO; linear values, not clamped) into the table and give
 * its index. name is the scene-relative name kept with it.
 * Errors (unreadable, too large, negative or non-finite pixels) come back with an empty field. */
pm_status pm_environment_load(pm_texture_table *tt, const char *path, const char *name, int *index, pm_error *err);

/* ---- The built scene ---- */

typedef struct pm_scene pm_scene;

typedef struct {
    float3 p;        /* hit point */
    float3 ng;       /* geometric normal (unit, the shape's outward/front side) */
    float3 ns;       /* shading normal (unit, same hemisphere as ng) */
    pm_float2 uv;
    float t;
    int shape;       /* index into the built scene's shapes */
    int prim;        /* primitive (triangle) index */
    const pm_material *mat;  /* NULL for the black back of a light */
    int light;       /* light index if the shape emits, else -1 */
} pm_hit;

typedef struct {
    uint64_t primary_rays, shadow_rays, bounce_rays; /* incremented per thread, summed by render */
    uint64_t visibility_rays; /* density estimates' wall tests (estimate regions, irradiance-record checks) */
    uint64_t shadow_skipped;  /* shadow rays not cast because shadow photons decided visibility */
    uint64_t chain_rays;      /* of primary + bounce: progressive photonmap's extra eye chains (eye_split.c),
                               * plain ray casts without estimates (auto prices them apart) */
} pm_ray_counts;

/* Build: Embree geometry, triangulated quads/boxes, light tables. */
pm_status pm_scene_build(const pm_scene_desc *d, pm_scene **out, pm_error *err);
void pm_scene_free(pm_scene *s);

bool pm_scene_intersect(const pm_scene *s, float3 o, float3 dir, float tmax, pm_hit *hit);
bool pm_scene_occluded(const pm_scene *s, float3 o, float3 dir, float tmax);
/* A ray origin just off the surface at hit, on the side that dir points to. */
float3 pm_scene_spawn(const pm_scene *s, const pm_hit *hit, float3 dir);
/* True if the segment from hit (spawned toward target) to target is unblocked. target_eps is how
 * much to stop short of the target (use pm_scene_eps at the target). */
bool pm_scene_visible(const pm_scene *s, const pm_hit *hit, float3 target, bool target_on_surface);
/* Absolute offset used at a point p (scale aware). */
float pm_scene_eps(const pm_scene *s, float3 p);

/* Scene facts. */
void pm_scene_bounds(const pm_scene *s, float3 *lo, float3 *hi);
float pm_scene_radius(const pm_scene *s);   /* bounding-sphere radius */
float3 pm_scene_center(const pm_scene *s);
int pm_scene_nshapes(const pm_scene *s);
int pm_scene_nmaterials(const pm_scene *s);
const pm_material *pm_scene_material(const pm_scene *s, int i);
const pm_camera_desc *pm_scene_camera(const pm_scene *s);
void pm_scene_image_size(const pm_scene *s, int *w, int *h);
/* Number of degenerate primitives skipped at build (zero-area triangles, etc.). */
int pm_scene_skipped_primitives(const pm_scene *s);
/* Material index of shape i (0 .. pm_scene_nshapes - 1), or -1 (the black back of a light). */
int pm_scene_shape_material(const pm_scene *s, int i);
/* Total surface area of the shapes that have a material (for default photon lookup radii). */
float pm_scene_surface_area(const pm_scene *s);

#endif
