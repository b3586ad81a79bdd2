/* scene_internal.h — the built scene's private layout, shared by scene.c, shapes/ and lights/.
 * Not part of the public interface. */
#ifndef PM_SCENE_INTERNAL_H
#define PM_SCENE_INTERNAL_H

#include <embree3/rtcore.h>

#include "pm_light.h"
#include "pm_sampling.h"
#include "pm_scene.h"

struct pm_csg_built;        /* core/shapes/csg.c: the flattened tree of a CSG shape */

typedef struct {
    pm_shape_type type;     /* SPHERE, DISK, CYLINDER, CSG analytic; everything else is triangles */
    int material;           /* index, or -1: black (back of a light) */
    int light;              /* area light index, or -1 */
    /* analytic shapes (double precision for robust intersection) */
    double center[3];
    double radius;
    double axis[3];         /* disk normal / cylinder unit axis */
    double height;          /* cylinder */
    int capped;
    pm_frame frame;         /* disk/cylinder local frame (n = axis) */
    /* triangles (quads, boxes, meshes after the transform) */
    uint32_t ntris, nverts;
    float3 *p;
    float3 *n;              /* optional shading normals */
    pm_float2 *uv;          /* optional */
    uint32_t *idx;
    float area;             /* total surface area (CSG: the sum of its leaves', an upper bound) */
    struct pm_csg_built *csg; /* CSG shapes (owned) */
} pm_shape;

typedef struct pm_light_ops pm_light_ops;

struct pm_light {
    pm_light_type type;
    const pm_light_ops *ops;
    _Alignas(16) unsigned char prm[PM_LIGHT_PARAM_BYTES]; /* the type's own parameters (pm_light_desc.prm) */
    int image;              /* pm_light_desc.image: 1 + texture index, 0: none */
    int shape;              /* emitting shape for area/sphere/emissive lights, else -1 */
    const pm_shape *sh;     /* emissive lights: that shape (the scene's shape array never moves) */
    float3 normal;          /* area: unit normal */
    float area;
    rgb power;
    /* spot: precomputed cosines and frame */
    float cos_inner, cos_outer;
    pm_frame frame;
    /* emissive shapes: the material's emission and the area distribution over triangles
     * (triangle shapes; analytic ones sample their surface directly) */
    rgb emission;
    pm_distrib1d tris;
    /* point/spot projection map: emit only into the cone (axis proj_frame.n, 1 - cos θ = proj_omc)
     * that the scene's bounding sphere subtends; set by prepare when the light is outside it */
    bool proj;
    double proj_omc;        /* 1 - cos θ of that cone */
    double proj_full_omc;   /* 1 - cos θ of the light's whole emission (2: the sphere) */
    pm_frame proj_frame;
    /* directional: the emission disc (centre, radius) covering the geometry's bounding sphere */
    float3 disc_center;
    float disc_radius;
    float far_dist;         /* a distance past the whole scene, for shadow rays to infinity */
    void *priv;             /* a light type's own built data (ops->prepare makes it, ops->release frees it) */
};

/* A light type: one file in core/lights/ defines one of these (its description and its
 * operations) and one line of core/lights/lights.def registers it. */
struct pm_light_ops {
    /* the description: JSON "type" (NULL: never described, e.g. emissive shapes), doc, and the
     * parameter table with the size of the light's own struct its offsets point into (kept in
     * pm_light.prm; drives parsing, validation, hashing, docs) and an optional cross-parameter
     * check (pm_light_kind.check) */
    const char *name;
    const char *doc;
    const pm_param *params;
    size_t params_size;
    int (*check)(const void *prm, uint64_t given, const char **param, const char **message);
    bool delta;
    bool (*sample_li)(const pm_light *l, float3 p, pm_float2 u, pm_light_li_sample *out);
    float (*pdf_li)(const pm_light *l, float3 p, float3 wi, float3 q, float3 nq);
    rgb (*le)(const pm_light *l, float3 q, float3 nq, float3 w);
    bool (*sample_le)(const pm_light *l, const pm_scene *s, pm_float2 u1, pm_float2 u2, pm_light_le_sample *out);
    rgb (*power)(const pm_light *l, const pm_scene *s);
    /* Optional: build the light's own data once the scene is complete (geometry committed,
     * bounds and textures known), before powers. */
    pm_status (*prepare)(pm_light *l, const pm_scene *s, int index, pm_error *err);
    void (*release)(pm_light *l);  /* optional: free what prepare made */
    bool infinite;                 /* seen by rays that escape the scene (pm_light_le with w = -d) */
    /* Optional: the light is a shape (area, sphere): from its parameters (prm: its own struct)
     * fill d->type and d->prm; the build adds it as geometry (material -1, the light's index)
     * and sets l->shape and l->area. */
    void (*shape)(const void *prm, pm_shape_desc *d);
    /* Optional: a point of the light the scene's bounds must contain (point, spot: open scenes). */
    bool (*bounds_point)(const void *prm, float3 *p);
    /* Emission densities and aimed emission (core/photon/photon_aim.c: caustic photons aimed at
     * the specular shapes, global photons at what the camera sees; pm_light.h tells the contract).
     * pdf_le: the density with which sample_le produced a sample (of its direction in solid angle
     * given its origin, or, for PM_LIGHT_AIM_POSITION, of its origin on the emission plane);
     * every light has one (tests/unit/test_light_emit_pdf.c checks it against a histogram).
     * aim (PM_LIGHT_AIM_NONE by default: photons are emitted as sample_le draws them) with
     * le_origin and le_toward for lights that can aim. */
    double (*pdf_le)(const pm_light *l, const pm_light_le_sample *smp);
    pm_light_aim aim;
    bool (*le_origin)(const pm_light *l, const pm_scene *s, pm_float2 u1, pm_light_le_sample *o);
    bool (*le_toward)(const pm_light *l, const pm_light_le_sample *o, float3 x, rgb *flux, double *k);
};

/* The registered type (core/lights/lights.def), or NULL. */
const pm_light_ops *pm_light_ops_of(pm_light_type t);
/* Projection map of a point-like light at p emitting into a cone with 1 - cos θ = full_omc
 * (2: every direction): aim photons at the cone the geometry's bounding sphere subtends when
 * that is narrower (core/lights/prepare.c). For prepare hooks. */
void pm_light_projection_prepare(pm_light *l, const pm_scene *s, float3 p, double full_omc);
/* The bounding sphere of the geometry alone (a unit sphere at the origin without geometry). */
void pm_light_geometry_sphere(const pm_scene *s, float3 *c, float *R);
/* Make light l the emission of shape si of s (material emission em); 0, or -1 on OOM. */
int pm_emissive_light_init(pm_light *l, const struct pm_scene *s, int si, rgb em);

struct pm_scene {
    RTCDevice device;
    RTCScene rtc;
    pm_shape *shapes;
    int nshapes;
    pm_material *materials;
    int nmaterials;
    pm_texture_table textures; /* copy of the description's; materials[i].textures points here */
    pm_light *lights;
    int nlights;
    pm_distrib1d light_distrib;
    float *light_pmf;
    float3 lo, hi, center;
    float radius;
    float3 geo_center;      /* bounding sphere of the geometry alone (no point lights) */
    float geo_radius;
    bool has_geometry;
    float eps_rel;          /* relative ray offset */
    float extent;           /* max(|lo|,|hi|) scale for offsets */
    pm_camera_desc camera;
    int width, height;
    int skipped;
    int env_light;          /* the infinite light (at most one), or -1 */
};

#endif
