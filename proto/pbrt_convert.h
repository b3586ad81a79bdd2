/* pbrt_convert.h — the state of a pbrt import shared by the converter's files (private to
 * proto/): the graphics-state stack (transform, material, area light, orientation), named
 * things (materials, textures, coordinate systems, object instances) and the JSON being built.
 * pbrt_convert.c owns the state and the directives of transforms, camera, film and lights;
 * pbrt_material.c materials, textures and colours; pbrt_shape.c shapes and meshes. */
#ifndef PM_PBRT_CONVERT_H
#define PM_PBRT_CONVERT_H

#include "pbrt_internal.h"

typedef struct {
    double m[4][4];
} pbrt_mat4;

typedef struct {
    pbrt_mat4 ctm;
    int reverse;
    char material[64];   /* our material's name ("" = pbrt's default diffuse) */
    int area;            /* an AreaLightSource is active */
    double area_L[3];
    int area_twosided;
    int area_line;
    const char *area_file;
} pbrt_gstate;

typedef struct {
    char pbrt_name[256];
    char name[64];   /* our JSON name */
} pbrt_named;

typedef struct {
    char name[256];
    json_t *value;   /* a colour: [r, g, b] or a texture object (owned) */
    double fvalue;   /* a float texture's constant value */
    int is_float;
    int float_const; /* the float texture is a constant */
} pbrt_texture;

typedef struct {
    pbrt_directive d; /* a deep copy */
    pbrt_gstate gs;
    char file[256];
} pbrt_shape_rec;

typedef struct {
    char name[256];
    pbrt_shape_rec *shapes;
    int nshapes;
} pbrt_object;

typedef struct {
    pm_import_report *rep;
    const char *out_dir, *prefix, *base_dir;
    json_t *root, *materials, *shapes, *lights;
    pbrt_gstate gs;
    pbrt_gstate *stack;
    int depth, stack_cap;
    pbrt_named *named_mats;
    int nnamed_mats;
    pbrt_texture *textures;
    int ntextures;
    struct {
        char name[256];
        pbrt_mat4 m;
    } *coordsys;
    int ncoordsys;
    pbrt_object *objects;
    int nobjects;
    int cur_object;      /* index into objects while inside ObjectBegin, else -1 */
    int active_end_only; /* ActiveTransform EndTime: transforms are skipped */
    /* camera and film */
    int has_camera;
    pbrt_mat4 cam_ctm;
    double fov, lensradius, focaldistance;
    int xres, yres;
    double crop[4];
    int has_crop;
    double mirror; /* -1: our x is pbrt's -x (the camera's handedness); +1: kept */
    int mirror_fixed;
    struct {
        char base[64], name[64];
        double L[3];
    } *emits; /* the emitting copies of materials made for area lights */
    int nemits;
    int nmaterials, nmeshes, ncopies;
    unsigned long long ntriangles;
    int default_material_made;
    int warned_motion, warned_media;
} pbrt_conv;

/* notes */
void pbrt_note(pbrt_conv *c, const pbrt_directive *d, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
/* every parameter of d nobody read becomes a note */
void pbrt_note_unused(pbrt_conv *c, pbrt_directive *d, const char *what);

/* matrices */
void pbrt_mat_identity(pbrt_mat4 *m);
pbrt_mat4 pbrt_mat_mul(const pbrt_mat4 *a, const pbrt_mat4 *b);
int pbrt_mat_inverse(const pbrt_mat4 *m, pbrt_mat4 *inv);
double pbrt_mat_det3(const pbrt_mat4 *m);
void pbrt_xform_point(const pbrt_mat4 *m, const double p[3], double out[3]);
void pbrt_xform_vector(const pbrt_mat4 *m, const double v[3], double out[3]);
/* world (ours) from object: the mirror times the CTM */
pbrt_mat4 pbrt_world_from(const pbrt_conv *c, const pbrt_mat4 *ctm);
/* uniform scale s if the 3x3 part is a rotation (or reflection) times s, else 0 */
double pbrt_similarity_scale(const pbrt_mat4 *m);

/* materials (pbrt_material.c) */
pm_status pbrt_material(pbrt_conv *c, pbrt_directive *d, const char *type, const char *json_name, pm_error *err);
pm_status pbrt_texture_directive(pbrt_conv *c, pbrt_directive *d, pm_error *err);
/* a colour parameter as JSON ([r,g,b], or a texture object when allow_tex) — new reference */
json_t *pbrt_color(pbrt_conv *c, pbrt_directive *d, const char *name, const double def[3], int allow_tex);
/* a colour parameter as rgb (spectra reduced, textures to their constant or def); 1 if given */
int pbrt_rgb(pbrt_conv *c, pbrt_directive *d, const char *name, const double def[3], double out[3]);
/* a float parameter that may name a float texture (constant only) */
double pbrt_float_tex(pbrt_conv *c, pbrt_directive *d, const char *name, double def);
/* the name of our material for the current state (the default diffuse made on demand), with
 * the area light's emission when one is active */
pm_status pbrt_current_material(pbrt_conv *c, const pbrt_gstate *gs, char out[64], pm_error *err);
/* copy a file named by the scene (relative to base_dir) into out_dir; out gets the new name */
pm_status pbrt_copy_file(pbrt_conv *c, const pbrt_directive *d, const char *rel, char *out, size_t cap, pm_error *err);
void pbrt_blackbody_rgb(double kelvin, double out[3]);

/* shapes (pbrt_shape.c) */
pm_status pbrt_shape(pbrt_conv *c, pbrt_directive *d, const pbrt_gstate *gs, pm_error *err);

#endif
