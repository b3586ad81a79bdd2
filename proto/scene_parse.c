/* scene_parse.c — the scene document: parse (jansson, duplicate keys rejected), check nesting
 * and counts against core/pm_limits.h, then turn each part (camera, image, materials, shapes,
 * lights, render) into pm_scene_desc / pm_render_settings through the parameter tables, plus
 * the cross-field rules no single table line can express (look_at ≠ position, quad area, ...).
 * Owns the top-level key list and the material ordering (sorted by name, so the material
 * indices, and therefore the hashes, do not depend on the order of keys in the file). */
#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "csg_parse.h"
#include "pm_mesh_load.h"
#include "pm_proto.h"

enum { PATH_LEN = 256 };

static const char *const top_keys[] = {"$schema", "description", "camera", "image", "materials",
                                       "shapes", "lights", "render", NULL};
static const char *const type_key[] = {"type", NULL};
static const char *const material_keys[] = {"type", "emission", NULL};

/* "emission" applies to every material, whatever its BSDF (pm_material.emission). */
static const pm_param emission_params[] = {
    {"emission", PM_P_RGB, offsetof(pm_material, emission), {0, 0, 0}, 0, 1e9, 0, NULL,
     "radiance emitted on the front side; the shape becomes a light"},
    PM_PARAM_END};

static const pm_param image_params[] = {
    {"width", PM_P_INT, offsetof(pm_scene_desc, width), {256, 0, 0}, 1, PM_MAX_IMAGE_SIDE, 0, NULL,
     "image width in pixels"},
    {"height", PM_P_INT, offsetof(pm_scene_desc, height), {256, 0, 0}, 1, PM_MAX_IMAGE_SIDE, 0, NULL,
     "image height in pixels (width × height ≤ 64 Mpixel)"},
    PM_PARAM_END};

const pm_param *pm_proto_image_params(void) { return image_params; }

/* ---- small helpers ---- */

/* out = base + suffix, truncated to PATH_LEN (paths only name places in errors). */
static void path_cat(char *out, const char *base, const char *suffix)
{
    size_t a = strnlen(base, PATH_LEN - 1), b = strnlen(suffix, PATH_LEN - 1 - a);
    memmove(out, base, a);
    memcpy(out + a, suffix, b);
    out[a + b] = '\0';
}

static double d3_len(float3 a) { return sqrt((double)a.x * a.x + (double)a.y * a.y + (double)a.z * a.z); }

/* |a × b| relative to |a||b| (0 when parallel or either is zero). */
static double sin_angle(float3 a, float3 b)
{
    double la = d3_len(a), lb = d3_len(b);
    if (!(la > 0) || !(lb > 0)) return 0;
    double cx = (double)a.y * b.z - (double)a.z * b.y, cy = (double)a.z * b.x - (double)a.x * b.z,
           cz = (double)a.x * b.y - (double)a.y * b.x;
    return sqrt(cx * cx + cy * cy + cz * cz) / (la * lb);
}

static pm_status check_depth(const json_t *v, int depth, char *path, size_t len, pm_error *err)
{
    if (depth > PM_MAX_JSON_DEPTH) {
        /* Name the place, shortened: the full path of a 65-level value is long. */
        char where[104];
        snprintf(where, sizeof where, "%.100s%s", path, strlen(path) > 100 ? "..." : "");
        return pm_error_set(err, PM_ERR_TOO_LARGE, where, "%s: nesting is deeper than %d levels", where,
                            PM_MAX_JSON_DEPTH);
    }
    size_t cap = PATH_LEN;
    if (json_is_object(v)) {
        const char *key;
        json_t *c;
        json_object_foreach((json_t *)v, key, c) {
            if (len < cap) snprintf(path + len, cap - len, "%s%s", len ? "." : "", key);
            pm_status st = check_depth(c, depth + 1, path, strlen(path), err);
            path[len < cap ? len : cap - 1] = '\0';
            if (st != PM_OK) return st;
        }
    } else if (json_is_array(v)) {
        size_t i;
        json_t *c;
        json_array_foreach(v, i, c) {
            if (len < cap) snprintf(path + len, cap - len, "[%zu]", i);
            pm_status st = check_depth(c, depth + 1, path, strlen(path), err);
            path[len < cap ? len : cap - 1] = '\0';
            if (st != PM_OK) return st;
        }
    }
    return PM_OK;
}

/* The "type" string of a component, looked up by the caller. */
static pm_status get_type(const json_t *obj, const char *path, const char **type, pm_error *err)
{
    char tpath[PATH_LEN];
    path_cat(tpath, path, ".type");
    if (!json_is_object(obj)) return pm_error_set(err, PM_ERR_INVALID, path, "%s: must be an object", path);
    const json_t *t = json_object_get(obj, "type");
    if (!t) return pm_error_set(err, PM_ERR_INVALID, tpath, "%s: missing required key \"type\"", tpath);
    if (!json_is_string(t)) return pm_error_set(err, PM_ERR_INVALID, tpath, "%s: must be a string", tpath);
    *type = json_string_value(t);
    return PM_OK;
}

static pm_status unknown_type(const char *path, const char *type, const char *expected, pm_error *err)
{
    char tpath[PATH_LEN];
    path_cat(tpath, path, ".type");
    return pm_error_set(err, PM_ERR_INVALID, tpath, "%s: unknown type \"%.64s\" (expected %s)", tpath, type, expected);
}

/* ---- camera and image ---- */

static pm_status parse_camera(const json_t *root, pm_scene_desc *d, pm_error *err)
{
    pm_params_set_defaults(pm_camera_params(), &d->camera);
    const json_t *cam = json_object_get(root, "camera");
    if (!cam) return pm_error_set(err, PM_ERR_INVALID, "camera", "camera: missing required key \"camera\"");
    pm_status st = pm_proto_apply_params(cam, pm_camera_params(), &d->camera, sizeof d->camera, "camera", NULL, err);
    if (st != PM_OK) return st;
    pm_camera_desc *c = &d->camera;
    float3 view = f3_sub(c->look_at, c->position);
    double dist = d3_len(view);
    if (!(dist > 0))
        return pm_error_set(err, PM_ERR_INVALID, "camera.look_at", "camera.look_at: must differ from camera.position");
    if (sin_angle(view, c->up) < 1e-6)
        return pm_error_set(err, PM_ERR_INVALID, "camera.up",
                            "camera.up: must be non-zero and not parallel to the view direction (look_at - position)");
    if (!json_object_get(cam, "focus_distance")) c->focus_distance = (float)dist;
    return PM_OK;
}

static pm_status parse_image(const json_t *root, pm_scene_desc *d, pm_error *err)
{
    pm_params_set_defaults(image_params, d);
    const json_t *img = json_object_get(root, "image");
    if (img) {
        pm_status st = pm_proto_apply_params(img, image_params, d, sizeof *d, "image", NULL, err);
        if (st != PM_OK) return st;
    }
    if ((long long)d->width * d->height > PM_MAX_PIXELS)
        return pm_error_set(err, PM_ERR_TOO_LARGE, "image", "image: %d x %d is more than %lld pixels", d->width,
                            d->height, (long long)PM_MAX_PIXELS);
    return PM_OK;
}

/* ---- materials ---- */

static int cmp_str(const void *a, const void *b) { return strcmp(*(const char *const *)a, *(const char *const *)b); }

static int valid_name(const char *s)
{
    if (!s[0] || strlen(s) >= PM_NAME_LEN) return 0;
    for (; *s; s++)
        if (!((*s >= 'a' && *s <= 'z') || (*s >= 'A' && *s <= 'Z') || (*s >= '0' && *s <= '9') || *s == '_' || *s == '-'))
            return 0;
    return 1;
}

static pm_status parse_material(const json_t *obj, const char *name, pm_material *m, pm_proto_tex_sink *sink,
                                pm_error *err)
{
    char path[PATH_LEN], expected[200] = "";
    snprintf(path, sizeof path, "materials.%s", name);
    const char *type;
    pm_status st = get_type(obj, path, &type, err);
    if (st != PM_OK) return st;
    const pm_bsdf_type *bt = pm_bsdf_find(type);
    if (!bt) {
        const pm_bsdf_type *const *all = pm_bsdf_all();
        size_t len = 0;
        for (int i = 0; all[i] && len < sizeof expected; i++)
            len += (size_t)snprintf(expected + len, sizeof expected - len, "%s%s", i ? ", " : "", all[i]->name);
        return unknown_type(path, type, expected, err);
    }
    memset(m, 0, sizeof *m);
    snprintf(m->name, sizeof m->name, "%s", name);
    m->type = bt;
    pm_params_set_defaults(bt->params, m->params);
    st = pm_proto_apply_params_tex(obj, bt->params, m->params, sizeof m->params, path, material_keys, sink, err);
    if (st != PM_OK) return st;
    const json_t *em = json_object_get(obj, "emission");
    if (em) {
        json_t *only = json_pack("{s:O}", "emission", em);
        if (!only) return pm_error_set(err, PM_ERR_NOMEM, path, "%s: out of memory", path);
        st = pm_proto_apply_params(only, emission_params, m, sizeof *m, path, NULL, err);
        json_decref(only);
        if (st != PM_OK) return st;
    }
    const char *pname = NULL, *msg = NULL;
    if (bt->check && bt->check(m->params, &pname, &msg) != 0) {
        char ppath[PATH_LEN];
        path_cat(ppath, path, pname ? "." : "");
        path_cat(ppath, ppath, pname ? pname : "");
        return pm_error_set(err, PM_ERR_INVALID, ppath, "%s: %s", ppath, msg ? msg : "invalid");
    }
    return PM_OK;
}

static pm_status parse_materials(const json_t *root, pm_scene_desc *d, const char *base_dir, pm_error *err)
{
    const json_t *mats = json_object_get(root, "materials");
    if (!mats) return PM_OK;
    if (!json_is_object(mats)) return pm_error_set(err, PM_ERR_INVALID, "materials", "materials: must be an object");
    size_t n = json_object_size(mats);
    if (n > PM_MAX_MATERIALS)
        return pm_error_set(err, PM_ERR_TOO_LARGE, "materials", "materials: more than %d materials", PM_MAX_MATERIALS);
    if (n == 0) return PM_OK;
    const char **names = malloc(n * sizeof *names);
    d->materials = calloc(n, sizeof *d->materials);
    if (!names || !d->materials) {
        free(names);
        return pm_error_set(err, PM_ERR_NOMEM, "materials", "materials: out of memory");
    }
    size_t i = 0;
    const char *key;
    json_t *v;
    json_object_foreach((json_t *)mats, key, v) names[i++] = key;
    qsort(names, n, sizeof *names, cmp_str);
    /* Textures go into the scene's table in material (name) order: deterministic indices. */
    pm_proto_tex_sink sink = {&d->textures, base_dir};
    pm_status st = PM_OK;
    for (i = 0; i < n && st == PM_OK; i++) {
        if (!valid_name(names[i])) {
            char path[PATH_LEN];
            snprintf(path, sizeof path, "materials.%.100s", names[i]);
            st = pm_error_set(err, PM_ERR_INVALID, path,
                              "%s: material names must be 1-%d characters from A-Z, a-z, 0-9, '_' and '-'", path,
                              PM_NAME_LEN - 1);
            break;
        }
        st = parse_material(json_object_get(mats, names[i]), names[i], &d->materials[i], &sink, err);
        if (st == PM_OK) d->nmaterials = (int)i + 1;
    }
    free(names);
    return st;
}

/* ---- shapes ---- */

static pm_status check_quad(float3 e1, float3 e2, const char *path, pm_error *err)
{
    if (sin_angle(e1, e2) < 1e-7)
        return pm_error_set(err, PM_ERR_INVALID, path, "%s: the quad has zero area (edge1 and edge2 are zero or parallel)",
                            path);
    return PM_OK;
}

static pm_status check_shape(const json_t *obj, pm_shape_desc *s, const char *path, const char *base_dir, pm_error *err)
{
    pm_shape_params *p = &s->prm;
    char fpath[PATH_LEN];
    if (s->prm.has_transform && (p->scale.x == 0 || p->scale.y == 0 || p->scale.z == 0)) {
        path_cat(fpath, path, ".transform.scale");
        return pm_error_set(err, PM_ERR_INVALID, fpath,
                            "%s: must not have a zero component (the transform would be singular)", fpath);
    }
    switch (s->type) {
    case PM_SHAPE_QUAD: return check_quad(p->edge1, p->edge2, path, err);
    case PM_SHAPE_BOX:
        if (!(p->max.x > p->min.x && p->max.y > p->min.y && p->max.z > p->min.z)) {
            path_cat(fpath, path, ".max");
            return pm_error_set(err, PM_ERR_INVALID, fpath, "%s: must be greater than min in every component", fpath);
        }
        return PM_OK;
    case PM_SHAPE_CYLINDER:
        if (f3_len2(f3_sub(p->p1, p->p0)) == 0) {
            path_cat(fpath, path, ".p1");
            return pm_error_set(err, PM_ERR_INVALID, fpath, "%s: must differ from p0", fpath);
        }
        return PM_OK;
    case PM_SHAPE_CSG: return pm_proto_parse_csg(obj, path, s, err);
    case PM_SHAPE_MESH: {
        char real[PATH_MAX];
        path_cat(fpath, path, ".file");
        pm_status st = pm_proto_resolve_path(base_dir, p->file, real, sizeof real, fpath, err);
        if (st != PM_OK) return st;
        pm_error merr = {0};
        if ((st = pm_mesh_load(real, &s->mesh, &merr)) != PM_OK)
            return pm_error_set(err, st, fpath, "%s: cannot load \"%.100s\": %s", fpath, p->file, merr.message);
        return PM_OK;
    }
    default: return PM_OK;
    }
}

static pm_status parse_shape(const json_t *obj, int i, const pm_scene_desc *d, pm_shape_desc *s, const char *base_dir,
                             pm_error *err)
{
    char path[PATH_LEN], expected[200] = "";
    snprintf(path, sizeof path, "shapes[%d]", i);
    const char *type;
    pm_status st = get_type(obj, path, &type, err);
    if (st != PM_OK) return st;
    const pm_shape_kind *k = pm_shape_kinds();
    size_t len = 0;
    for (; k->name && strcmp(k->name, type) != 0; k++)
        if (len < sizeof expected)
            len += (size_t)snprintf(expected + len, sizeof expected - len, "%s%s", len ? ", " : "", k->name);
    if (!k->name) return unknown_type(path, type, expected, err);
    s->type = k->type;
    pm_params_set_defaults(k->params, &s->prm);
    const char *const *extra = k->type == PM_SHAPE_CSG ? pm_proto_csg_keys : type_key;
    if ((st = pm_proto_apply_params(obj, k->params, &s->prm, sizeof s->prm, path, extra, err)) != PM_OK) return st;
    s->prm.has_transform = json_object_get(obj, "transform") != NULL;
    s->material = pm_scene_desc_find_material(d, s->prm.material);
    if (s->material < 0) {
        char mpath[PATH_LEN];
        path_cat(mpath, path, ".material");
        return pm_error_set(err, PM_ERR_NOT_FOUND, mpath, "%s: unknown material \"%.64s\"", mpath, s->prm.material);
    }
    return check_shape(obj, s, path, base_dir, err);
}

static pm_status parse_shapes(const json_t *root, pm_scene_desc *d, const char *base_dir, pm_error *err)
{
    const json_t *arr = json_object_get(root, "shapes");
    if (!arr) return PM_OK;
    if (!json_is_array(arr)) return pm_error_set(err, PM_ERR_INVALID, "shapes", "shapes: must be an array");
    size_t n = json_array_size(arr);
    if (n > PM_MAX_SHAPES)
        return pm_error_set(err, PM_ERR_TOO_LARGE, "shapes", "shapes: more than %d shapes", PM_MAX_SHAPES);
    if (n == 0) return PM_OK;
    if (!(d->shapes = calloc(n, sizeof *d->shapes)))
        return pm_error_set(err, PM_ERR_NOMEM, "shapes", "shapes: out of memory");
    d->nshapes = (int)n; /* zeroed entries are safe to free */
    for (size_t i = 0; i < n; i++) {
        d->shapes[i].light = -1;
        pm_status st = parse_shape(json_array_get(arr, i), (int)i, d, &d->shapes[i], base_dir, err);
        if (st != PM_OK) return st;
    }
    return PM_OK;
}

/* ---- lights ---- */

/* A light's image (its PM_PF_IMAGE parameter, e.g. the environment's "file"), when given
 * (bit i of given: params[i]): resolved against the scene directory and loaded into the
 * scene's texture table. */
static pm_status load_light_image(const pm_light_kind *k, uint64_t given, pm_light_desc *l, const char *path,
                                  pm_scene_desc *d, const char *base_dir, pm_error *err)
{
    for (int i = 0; k->params[i].name && i < 64; i++) {
        const pm_param *p = &k->params[i];
        if (!(p->flags & PM_PF_IMAGE) || p->kind != PM_P_STRING || !(given >> i & 1)) continue;
        const char *rel = (const char *)l->prm + p->offset;
        char fpath[PATH_LEN], real[PATH_MAX];
        path_cat(fpath, path, ".");
        path_cat(fpath, fpath, p->name);
        pm_status st = pm_proto_resolve_path(base_dir, rel, real, sizeof real, fpath, err);
        if (st != PM_OK) return st;
        pm_error e = {0};
        int idx;
        if ((st = pm_environment_load(&d->textures, real, rel, &idx, &e)) != PM_OK)
            return pm_error_set(err, st, fpath, "%s: %s", fpath, e.message);
        l->image = idx + 1;
        return PM_OK; /* one image per light */
    }
    return PM_OK;
}

/* Every light through its type's table: defaults, the JSON values, the type's own check, its
 * image, and the checks of the shape a light that is a shape is. Nothing here knows a type. */
static pm_status parse_light(const json_t *obj, int i, pm_light_desc *l, pm_scene_desc *d, const char *base_dir,
                             pm_error *err)
{
    char path[PATH_LEN], expected[200] = "";
    snprintf(path, sizeof path, "lights[%d]", i);
    const char *type;
    pm_status st = get_type(obj, path, &type, err);
    if (st != PM_OK) return st;
    const pm_light_kind *k = pm_light_kinds();
    size_t len = 0;
    for (; k->name && strcmp(k->name, type) != 0; k++)
        if (len < sizeof expected)
            len += (size_t)snprintf(expected + len, sizeof expected - len, "%s%s", len ? ", " : "", k->name);
    if (!k->name) return unknown_type(path, type, expected, err);
    pm_light_desc_init(l, k->name);
    if ((st = pm_proto_apply_params(obj, k->params, l->prm, k->params_size, path, type_key, err)) != PM_OK) return st;
    /* Selector parameters ("shape.type"): only quads can be area lights for now. */
    for (const pm_param *p = k->params; p->name; p++) {
        if (!pm_proto_param_is_selector(p)) continue;
        const json_t *g = json_object_get(obj, "shape");
        const json_t *t = g ? json_object_get(g, "type") : NULL;
        if (t && strcmp(json_string_value(t), "quad") != 0) {
            char tpath[PATH_LEN];
            path_cat(tpath, path, ".");
            path_cat(tpath, tpath, p->name);
            return pm_error_set(err, PM_ERR_INVALID, tpath,
                                "%s: unknown shape type \"%.64s\" (expected quad; use a \"sphere\" light for spheres)",
                                tpath, json_string_value(t));
        }
    }
    uint64_t given = pm_proto_params_given(obj, k->params);
    const char *pname = NULL, *msg = NULL;
    if (k->check && k->check(l->prm, given, &pname, &msg) != 0) {
        char ppath[PATH_LEN];
        path_cat(ppath, path, pname ? "." : "");
        path_cat(ppath, ppath, pname ? pname : "");
        return pm_error_set(err, PM_ERR_INVALID, ppath, "%s: %s", ppath, msg ? msg : "invalid");
    }
    if ((st = load_light_image(k, given, l, path, d, base_dir, err)) != PM_OK) return st;
    pm_shape_desc sd;
    if (pm_light_desc_shape(l, &sd)) { /* a light that is a shape gets the shape's checks */
        char spath[PATH_LEN];
        path_cat(spath, path, ".shape");
        return check_shape(obj, &sd, spath, base_dir, err);
    }
    return PM_OK;
}

static bool infinite(pm_light_type t)
{
    for (const pm_light_kind *k = pm_light_kinds(); k->name; k++)
        if (k->type == t) return k->infinite;
    return false;
}

static pm_status parse_lights(const json_t *root, pm_scene_desc *d, const char *base_dir, pm_error *err)
{
    const json_t *arr = json_object_get(root, "lights");
    if (arr && !json_is_array(arr)) return pm_error_set(err, PM_ERR_INVALID, "lights", "lights: must be an array");
    size_t n = arr ? json_array_size(arr) : 0;
    /* a shape whose material emits is a light too (imported pbrt and glTF scenes often have only those) */
    int emitters = 0;
    for (int i = 0; i < d->nshapes && !emitters; i++) {
        const pm_shape_desc *s = &d->shapes[i];
        emitters = s->type != PM_SHAPE_CSG && s->material >= 0 && !f3_is_zero(d->materials[s->material].emission);
    }
    if (n == 0 && emitters) return PM_OK;
    if (n == 0)
        return pm_error_set(err, PM_ERR_INVALID, "lights",
                            "lights: at least one light is required (or a shape whose material has an emission)");
    if (n > PM_MAX_LIGHTS)
        return pm_error_set(err, PM_ERR_TOO_LARGE, "lights", "lights: more than %d lights", PM_MAX_LIGHTS);
    if (!(d->lights = calloc(n, sizeof *d->lights)))
        return pm_error_set(err, PM_ERR_NOMEM, "lights", "lights: out of memory");
    d->nlights = (int)n;
    for (size_t i = 0; i < n; i++) {
        pm_status st = parse_light(json_array_get(arr, i), (int)i, &d->lights[i], d, base_dir, err);
        if (st != PM_OK) return st;
        if (infinite(d->lights[i].type))
            for (size_t j = 0; j < i; j++)
                if (infinite(d->lights[j].type)) {
                    char path[PATH_LEN];
                    snprintf(path, sizeof path, "lights[%zu].type", i);
                    return pm_error_set(err, PM_ERR_INVALID, path,
                                        "%s: only one environment light per scene (lights[%zu] is one)", path, j);
                }
    }
    return PM_OK;
}

/* ---- the document ---- */

static pm_status scene_from_json(const json_t *root, const char *base_dir, pm_scene_desc *d, pm_render_settings *rs,
                                 pm_error *err)
{
    if (!json_is_object(root)) return pm_error_set(err, PM_ERR_INVALID, "", "the scene must be a JSON object");
    char path[PATH_LEN] = "";
    pm_status st = check_depth(root, 1, path, 0, err);
    if (st != PM_OK) return st;
    const char *key;
    json_t *v;
    json_object_foreach((json_t *)root, key, v) {
        int known = 0;
        for (int i = 0; top_keys[i] && !known; i++) known = strcmp(top_keys[i], key) == 0;
        if (!known)
            return pm_error_set(err, PM_ERR_INVALID, key,
                                "%.100s: unknown key \"%.100s\" (expected camera, image, materials, shapes, lights, "
                                "render, description, $schema)",
                                key, key);
        if ((strcmp(key, "$schema") == 0 || strcmp(key, "description") == 0) && !json_is_string(v))
            return pm_error_set(err, PM_ERR_INVALID, key, "%s: must be a string", key);
    }
    if ((st = parse_camera(root, d, err)) != PM_OK) return st;
    if ((st = parse_image(root, d, err)) != PM_OK) return st;
    if ((st = parse_materials(root, d, base_dir, err)) != PM_OK) return st;
    if ((st = parse_shapes(root, d, base_dir, err)) != PM_OK) return st;
    if ((st = parse_lights(root, d, base_dir, err)) != PM_OK) return st;
    pm_render_settings_default(rs);
    const json_t *render = json_object_get(root, "render");
    if ((st = pm_proto_apply_render(render, "render", rs, err)) != PM_OK) return st;
    return pm_proto_check_render(rs, d, err);
}

pm_status pm_proto_scene_from_json(const json_t *root, const char *base_dir, pm_scene_desc *desc,
                                   pm_render_settings *rs, pm_error *err)
{
    memset(desc, 0, sizeof *desc);
    pm_error_clear(err);
    pm_status st = scene_from_json(root, base_dir, desc, rs, err);
    if (st != PM_OK) pm_scene_desc_free(desc);
    return st;
}

pm_status pm_proto_parse_scene(const char *text, size_t len, const char *base_dir, pm_scene_desc *desc,
                               pm_render_settings *rs, pm_error *err)
{
    memset(desc, 0, sizeof *desc);
    if (len > PM_MAX_SCENE_BYTES)
        return pm_error_set(err, PM_ERR_TOO_LARGE, "", "the scene is %zu bytes, more than the limit of %d", len,
                            PM_MAX_SCENE_BYTES);
    json_error_t je;
    json_t *root = json_loadb(text, len, JSON_REJECT_DUPLICATES, &je);
    if (!root)
        return pm_error_set(err, PM_ERR_INVALID, "", "invalid JSON at line %d, column %d: %s", je.line, je.column,
                            je.text);
    pm_status st = pm_proto_scene_from_json(root, base_dir, desc, rs, err);
    json_decref(root);
    return st;
}
