/* test_scenes.h — header-only helpers for the core unit tests, built directly in C (no JSON
 * parser involved): growing a pm_scene_desc, materials whose private parameter structs are
 * written by walking their pm_param tables, shapes, lights, camera, a Cornell-like box that can
 * be scaled and translated; and the chi-square machinery (bin integration, pooling, p-value,
 * Šidák correction) shared by test_sampling.c and test_bsdf.c. Everything here is static
 * inline; a description built with these helpers is released with pm_scene_desc_free. */
#ifndef PM_TEST_SCENES_H
#define PM_TEST_SCENES_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "pm_bsdf.h"
#include "pm_params.h"
#include "pm_scene.h"

/* Write n floats (1 for PM_P_FLOAT, 3 for PM_P_RGB/VEC3/DIR3/RGB_TEX) or an int into the parameter
 * named `name` of a component's parameter struct. Returns 0, or -1 if there is no such
 * parameter or the kind does not take floats. */
static inline int ts_param_setf(const pm_param *table, void *params, const char *name, const float *v, int n)
{
    const pm_param *p = pm_params_find(table, name);
    if (!p) return -1;
    unsigned char *dst = (unsigned char *)params + p->offset;
    switch (p->kind) {
    case PM_P_FLOAT:
        if (n != 1) return -1;
        memcpy(dst, v, sizeof(float));
        return 0;
    case PM_P_RGB:
    case PM_P_VEC3:
    case PM_P_DIR3:
    case PM_P_RGB_TEX: /* the constant colour (pm_rgb_tex.value); its texture index stays */
        if (n != 3) return -1;
        memcpy(dst, v, 3 * sizeof(float));
        return 0;
    case PM_P_INT:
    case PM_P_BOOL:
    case PM_P_ENUM: {
        if (n != 1) return -1;
        int iv = (int)v[0];
        memcpy(dst, &iv, sizeof iv);
        return 0;
    }
    default: return -1;
    }
}

/* A material of a registered BSDF type with its defaults. NULL type name -> zeroed. */
static inline int ts_material_init(pm_material *m, const char *name, const char *type)
{
    memset(m, 0, sizeof *m);
    snprintf(m->name, sizeof m->name, "%s", name);
    m->type = pm_bsdf_find(type);
    if (!m->type) return -1;
    pm_params_set_defaults(m->type->params, m->params);
    return 0;
}
static inline int ts_mat_rgb(pm_material *m, const char *param, float r, float g, float b)
{
    float v[3] = {r, g, b};
    return ts_param_setf(m->type->params, m->params, param, v, 3);
}
static inline int ts_mat_float(pm_material *m, const char *param, float x)
{
    return ts_param_setf(m->type->params, m->params, param, &x, 1);
}

/* Append to the description's arrays (realloc growth; abort only on our own OOM). */
static inline void *ts_grow(void *arr, int n, size_t elem)
{
    void *p = realloc(arr, (size_t)(n + 1) * elem);
    if (!p) {
        fprintf(stderr, "test_scenes.h: out of memory\n");
        abort();
    }
    memset((unsigned char *)p + (size_t)n * elem, 0, elem);
    return p;
}

/* Adds a material and returns its index; the pointer for parameter setting is &d->materials[i]. */
static inline int ts_add_material(pm_scene_desc *d, const char *name, const char *type)
{
    d->materials = ts_grow(d->materials, d->nmaterials, sizeof(pm_material));
    if (ts_material_init(&d->materials[d->nmaterials], name, type) != 0) {
        fprintf(stderr, "test_scenes.h: unknown bsdf %s\n", type);
        abort();
    }
    return d->nmaterials++;
}
static inline int ts_add_lambert(pm_scene_desc *d, const char *name, float r, float g, float b)
{
    int i = ts_add_material(d, name, "lambert");
    ts_mat_rgb(&d->materials[i], "albedo", r, g, b);
    return i;
}

static inline pm_shape_desc *ts_add_shape(pm_scene_desc *d, pm_shape_type type, int material)
{
    d->shapes = ts_grow(d->shapes, d->nshapes, sizeof(pm_shape_desc));
    pm_shape_desc *s = &d->shapes[d->nshapes++];
    s->type = type;
    s->material = material;
    s->light = -1;
    s->mesh = NULL;
    s->prm.scale = f3s(1.0f);
    s->prm.has_transform = 0;
    if (material >= 0) snprintf(s->prm.material, sizeof s->prm.material, "%s", d->materials[material].name);
    return s;
}
/* An axis-aligned box [lo, hi] (analytic). */
static inline void ts_add_box(pm_scene_desc *d, float3 lo, float3 hi, int material)
{
    pm_shape_desc *s = ts_add_shape(d, PM_SHAPE_BOX, material);
    s->prm.min = lo;
    s->prm.max = hi;
}
/* A closed room [0, X] x [0, Y] x [0, Z] (floor at y = 0): six boxes of thickness w, the floor
 * and ceiling overlapping the walls at the edges so no crack lets light through. */
static inline void ts_box_room(pm_scene_desc *d, float X, float Y, float Z, float w, int material)
{
    ts_add_box(d, f3(-w, -w, -w), f3(X + w, 0, Z + w), material);
    ts_add_box(d, f3(-w, Y, -w), f3(X + w, Y + w, Z + w), material);
    ts_add_box(d, f3(-w, 0, -w), f3(0, Y, Z + w), material);
    ts_add_box(d, f3(X, 0, -w), f3(X + w, Y, Z + w), material);
    ts_add_box(d, f3(0, 0, -w), f3(X, Y, 0), material);
    ts_add_box(d, f3(0, 0, Z), f3(X, Y, Z + w), material);
}
static inline void ts_add_sphere(pm_scene_desc *d, float3 c, float r, int material)
{
    pm_shape_desc *s = ts_add_shape(d, PM_SHAPE_SPHERE, material);
    s->prm.center = c;
    s->prm.radius = r;
}
static inline void ts_add_disk(pm_scene_desc *d, float3 c, float3 n, float r, int material)
{
    pm_shape_desc *s = ts_add_shape(d, PM_SHAPE_DISK, material);
    s->prm.center = c;
    s->prm.normal = f3_norm(n);
    s->prm.radius = r;
}
static inline void ts_add_cylinder(pm_scene_desc *d, float3 p0, float3 p1, float r, int capped, int material)
{
    pm_shape_desc *s = ts_add_shape(d, PM_SHAPE_CYLINDER, material);
    s->prm.p0 = p0;
    s->prm.p1 = p1;
    s->prm.radius = r;
    s->prm.capped = capped;
}
/* Quad origin + s·e1 + t·e2; its front (normal) is e1 × e2. */
static inline void ts_add_quad(pm_scene_desc *d, float3 o, float3 e1, float3 e2, int material)
{
    pm_shape_desc *s = ts_add_shape(d, PM_SHAPE_QUAD, material);
    s->prm.origin = o;
    s->prm.edge1 = e1;
    s->prm.edge2 = e2;
}
/* Takes ownership of mesh. */
static inline void ts_add_mesh(pm_scene_desc *d, pm_mesh *mesh, int material)
{
    pm_shape_desc *s = ts_add_shape(d, PM_SHAPE_MESH, material);
    s->mesh = mesh;
}

/* Adds a light of the named type (a name of pm_light_kinds) with its table's defaults; set its
 * parameters by name with pm_light_set3 / pm_light_setf (pm_scene.h). */
static inline pm_light_desc *ts_add_light(pm_scene_desc *d, const char *type)
{
    d->lights = ts_grow(d->lights, d->nlights, sizeof(pm_light_desc));
    pm_light_desc *l = &d->lights[d->nlights++];
    if (!pm_light_desc_init(l, type)) {
        fprintf(stderr, "test_scenes.h: unknown light type %s\n", type);
        abort();
    }
    return l;
}
static inline void ts_add_point_light(pm_scene_desc *d, float3 p, float3 intensity)
{
    pm_light_desc *l = ts_add_light(d, "point");
    pm_light_set3(l, "position", p);
    pm_light_set3(l, "intensity", intensity);
}
/* One-sided rectangle light, emitting toward e1 × e2. */
static inline void ts_add_area_light(pm_scene_desc *d, float3 o, float3 e1, float3 e2, float3 radiance)
{
    pm_light_desc *l = ts_add_light(d, "area");
    pm_light_set3(l, "shape.origin", o);
    pm_light_set3(l, "shape.edge1", e1);
    pm_light_set3(l, "shape.edge2", e2);
    pm_light_set3(l, "radiance", radiance);
}
static inline void ts_set_camera(pm_scene_desc *d, float3 pos, float3 look_at, float3 up, float fov_y_deg, int w, int h)
{
    d->camera.position = pos;
    d->camera.look_at = look_at;
    d->camera.up = up;
    d->camera.fov_y_deg = fov_y_deg;
    d->camera.aperture_radius = 0.0f;
    d->camera.focus_distance = 0.0f;
    d->width = w;
    d->height = h;
}

/* Cornell-like box: the room [-1,1]³ (open at +z, where the camera is) with a white floor,
 * ceiling and back wall, a red left and a green right wall, a square area light just below the
 * ceiling (radiance `le`, unchanged by scaling), a mirror and a glass sphere (white diffuse
 * ones when `specular` is false, e.g. to avoid caustic fireflies), all with
 * positions and radii multiplied by `scale` and then shifted by `offset`. Camera at z = 3.9
 * looking at the room, fov 40°. */
static inline float3 ts_xf(float3 p, float scale, float3 offset) { return f3_add(f3_scale(p, scale), offset); }
static inline void ts_cornell_box(pm_scene_desc *d, float scale, float3 offset, int w, int h, float le, bool specular)
{
    memset(d, 0, sizeof *d);
    int white = ts_add_lambert(d, "white", 0.73f, 0.73f, 0.73f);
    int red = ts_add_lambert(d, "red", 0.63f, 0.065f, 0.05f);
    int green = ts_add_lambert(d, "green", 0.14f, 0.45f, 0.091f);
    int mirror = ts_add_material(d, "mirror", "mirror");
    int glass = ts_add_material(d, "glass", "dielectric");
    ts_mat_float(&d->materials[glass], "ior", 1.5f);
    float s = scale;
#define P(x, y, z) ts_xf(f3(x, y, z), s, offset)
#define E(x, y, z) f3_scale(f3(x, y, z), s)
    /* Normals point into the room (e1 × e2); the lambert material is two-sided anyway. */
    ts_add_quad(d, P(-1, -1, -1), E(0, 0, 2), E(2, 0, 0), white);  /* floor, normal +y */
    ts_add_quad(d, P(-1, 1, -1), E(2, 0, 0), E(0, 0, 2), white);   /* ceiling, normal -y */
    ts_add_quad(d, P(-1, -1, -1), E(2, 0, 0), E(0, 2, 0), white);  /* back wall, normal +z */
    ts_add_quad(d, P(-1, -1, -1), E(0, 2, 0), E(0, 0, 2), red);    /* left wall, normal +x */
    ts_add_quad(d, P(1, -1, -1), E(0, 0, 2), E(0, 2, 0), green);   /* right wall, normal -x */
    ts_add_sphere(d, P(-0.45f, -0.6f, -0.35f), 0.4f * s, specular ? mirror : white);
    ts_add_sphere(d, P(0.45f, -0.6f, 0.25f), 0.4f * s, specular ? glass : white);
    /* Light: 0.5 x 0.5 square 0.01 below the ceiling, emitting downward (e1 × e2 = -y). */
    ts_add_area_light(d, P(-0.25f, 0.99f, -0.25f), E(0.5f, 0, 0), E(0, 0, 0.5f), f3s(le));
    ts_set_camera(d, P(0, 0, 3.9f), P(0, 0, 0), f3(0, 1, 0), 40.0f, w, h);
#undef P
#undef E
}

/* ---- chi-square goodness of fit (pbrt-v3 style) ---- */

/* Regularised upper incomplete gamma function Q(a, x) (series / Lentz continued fraction). */
static inline double ts_gamma_q(double a, double x)
{
    if (x <= 0.0) return 1.0;
    double gln = lgamma(a);
    if (x < a + 1.0) {
        double ap = a, sum = 1.0 / a, del = sum;
        for (int n = 0; n < 10000; n++) {
            ap += 1.0;
            del *= x / ap;
            sum += del;
            if (fabs(del) < fabs(sum) * 1e-15) break;
        }
        return 1.0 - sum * exp(-x + a * log(x) - gln);
    }
    double b = x + 1.0 - a, c = 1.0 / 1e-300, dd = 1.0 / b, h = dd;
    for (int i = 1; i < 10000; i++) {
        double an = -i * (i - a);
        b += 2.0;
        dd = an * dd + b;
        if (fabs(dd) < 1e-300) dd = 1e-300;
        c = b + an / c;
        if (fabs(c) < 1e-300) c = 1e-300;
        dd = 1.0 / dd;
        double del = dd * c;
        h *= del;
        if (fabs(del - 1.0) < 1e-15) break;
    }
    return exp(-x + a * log(x) - gln) * h;
}

static inline int ts_cmp_idx_by(const void *a, const void *b, const double *key)
{
    double x = key[*(const int *)a], y = key[*(const int *)b];
    return x < y ? -1 : (x > y ? 1 : 0);
}
static const double *ts_sort_key;
static inline int ts_cmp_idx(const void *a, const void *b) { return ts_cmp_idx_by(a, b, ts_sort_key); }

/* Pearson chi-square test of observed against expected counts. Cells with expected count < 5
 * are pooled (smallest first); cells with zero expectation may hold at most 1e-5 of the samples
 * (float round-off at bin edges), else the test fails outright. Returns the p-value; *chi2 and
 * *dof receive the statistic and degrees of freedom. */
static inline double ts_chi2_test(const double *obs, const double *expct, int ncells, double nsamples, double *chi2,
                                  int *dof)
{
    int *order = malloc(sizeof(int) * (size_t)ncells);
    if (!order) abort();
    for (int i = 0; i < ncells; i++) order[i] = i;
    ts_sort_key = expct;
    qsort(order, (size_t)ncells, sizeof(int), ts_cmp_idx);
    double stat = 0.0, pool_obs = 0.0, pool_exp = 0.0;
    int df = 0;
    bool bad_zero = false;
    for (int k = 0; k < ncells; k++) {
        int i = order[k];
        if (expct[i] <= 0.0) {
            if (obs[i] > nsamples * 1e-5) bad_zero = true;
        } else if (expct[i] < 5.0 || (pool_exp > 0.0 && pool_exp < 5.0)) {
            pool_obs += obs[i];
            pool_exp += expct[i];
        } else {
            stat += (obs[i] - expct[i]) * (obs[i] - expct[i]) / expct[i];
            df++;
        }
    }
    if (pool_exp > 0.0) {
        stat += (pool_obs - pool_exp) * (pool_obs - pool_exp) / pool_exp;
        df++;
    }
    df -= 1;
    free(order);
    if (chi2) *chi2 = stat;
    if (dof) *dof = df;
    if (bad_zero) return 0.0;
    if (df < 1) return 1.0;
    return ts_gamma_q(0.5 * df, 0.5 * stat);
}

/* Per-test significance for an overall level alpha over ntests tests (Šidák correction). */
static inline double ts_sidak(double alpha, int ntests) { return 1.0 - pow(1.0 - alpha, 1.0 / ntests); }

/* Density in bin coordinates (x, y), already including any Jacobian (e.g. sin θ). */
typedef double (*ts_density2)(double x, double y, const void *ctx);

/* Expected counts n·∫∫ f over each cell of an nx × ny grid on [x0,x1]×[y0,y1] (cell index
 * iy * nx + ix), by composite Simpson's rule with 8 intervals per cell and axis. The outer
 * nodes sit 1e-7 of a cell inside it, so a density that jumps exactly on a cell edge (the rim
 * of a hemisphere or cone) is integrated with its one-sided value from inside the cell. */
static inline void ts_expected_grid(ts_density2 f, const void *ctx, double x0, double x1, int nx, double y0, double y1,
                                    int ny, double n, double *out)
{
    enum { S = 8 };
    double dx = (x1 - x0) / nx, dy = (y1 - y0) / ny;
    for (int iy = 0; iy < ny; iy++)
        for (int ix = 0; ix < nx; ix++) {
            double sum = 0.0;
            for (int j = 0; j <= S; j++) {
                double wy = (j == 0 || j == S) ? 1.0 : ((j & 1) ? 4.0 : 2.0);
                double fy = j == 0 ? 1e-7 : (j == S ? 1.0 - 1e-7 : (double)j / S);
                double y = y0 + dy * (iy + fy);
                for (int i = 0; i <= S; i++) {
                    double wx = (i == 0 || i == S) ? 1.0 : ((i & 1) ? 4.0 : 2.0);
                    double fx = i == 0 ? 1e-7 : (i == S ? 1.0 - 1e-7 : (double)i / S);
                    double x = x0 + dx * (ix + fx);
                    sum += wx * wy * f(x, y, ctx);
                }
            }
            out[iy * nx + ix] = n * sum * (dx / (3.0 * S)) * (dy / (3.0 * S));
        }
}

#endif
