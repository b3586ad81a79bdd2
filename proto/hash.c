/* hash.c — the two canonical keys of a job (SHA-256, nettle). They hash the validated C structs,
 * never the JSON text, so key order, whitespace and number spelling (1e5 vs 100000) do not
 * matter. Every value is written field by field through the parameter tables (name, then a
 * little-endian fixed-size value), so padding and stale bytes never enter, and a new table
 * parameter is covered without a change here.
 *   photon_key: materials, textures and environment images, shapes (incl. mesh arrays, CSG trees and transforms), lights, seed and
 *               (files by their contents as loaded — mesh arrays, pixels — never their paths)
 *               the photons.* settings that shape the maps — after pm_render_resolve, the
 *               resolved ones (counts, max_emitted, radii), so the key names exactly what
 *               the maps contain; before it, also the image size and time budget the
 *               automatic counts will come from.
 *   view_key:   camera, image size, every other render setting (incl. lookup-only photons.*). */
#include <nettle/sha2.h>
#include <stdio.h>
#include <stdint.h>
#include <string.h>

#include "pm_csg.h"
#include "pm_light.h"
#include "pm_proto.h"

typedef struct sha256_ctx hctx;

static void h_bytes(hctx *c, const void *p, size_t n) { sha256_update(c, n, p); }

static void h_u64(hctx *c, uint64_t v)
{
    uint8_t b[8];
    for (int i = 0; i < 8; i++) b[i] = (uint8_t)(v >> (8 * i));
    h_bytes(c, b, 8);
}

static void h_f32(hctx *c, float f)
{
    if (f == 0.0f) f = 0.0f; /* -0 == +0 */
    uint32_t u;
    memcpy(&u, &f, 4);
    h_u64(c, u);
}

static void h_str(hctx *c, const char *s, size_t cap)
{
    size_t n = strnlen(s, cap);
    h_u64(c, n);
    h_bytes(c, s, n);
}

static void h_f3(hctx *c, float3 v)
{
    h_f32(c, v.x);
    h_f32(c, v.y);
    h_f32(c, v.z);
}

static void h_param(hctx *c, const pm_param *table, const pm_param *p, const void *base, size_t size)
{
    if (pm_proto_param_is_selector(p)) return; /* not stored */
    const unsigned char *v = (const unsigned char *)base + p->offset;
    h_str(c, p->name, PM_PARAM_STRLEN);
    switch (p->kind) {
    case PM_P_FLOAT: h_f32(c, *(const float *)v); break;
    case PM_P_INT:
    case PM_P_BOOL:
    case PM_P_ENUM: h_u64(c, (uint64_t)(int64_t) * (const int *)v); break;
    case PM_P_U64: h_u64(c, *(const uint64_t *)v); break;
    case PM_P_RGB:
    case PM_P_VEC3:
    case PM_P_DIR3:
        for (int i = 0; i < 3; i++) h_f32(c, ((const float *)v)[i]);
        break;
    case PM_P_STRING: h_str(c, (const char *)v, pm_proto_string_capacity(table, p, size)); break;
    case PM_P_RGB_TEX: { /* the constant and the texture index; the textures are hashed as a table */
        const pm_rgb_tex *t = (const pm_rgb_tex *)v;
        for (int i = 0; i < 3; i++) h_f32(c, t->value[i]);
        h_u64(c, (uint64_t)(int64_t)t->tex);
        break;
    }
    }
}

static void h_table(hctx *c, const pm_param *t, const void *base, size_t size)
{
    for (const pm_param *p = t; p->name; p++) h_param(c, t, p, base, size);
}

/* A shape's or light's table without its "file" path: what a file holds enters the key as
 * loaded (mesh arrays, texture pixels), never by its name, so the same files under other names
 * or in another job's directory give the same key, and an edited file a different one. */
static void h_table_contents(hctx *c, const pm_param *t, const void *base, size_t size)
{
    for (const pm_param *p = t; p->name; p++)
        if (!(p->kind == PM_P_STRING && !strcmp(p->name, "file"))) h_param(c, t, p, base, size);
}

static const pm_shape_kind *shape_kind(pm_shape_type t)
{
    for (const pm_shape_kind *k = pm_shape_kinds(); k->name; k++)
        if (k->type == t) return k;
    return NULL;
}

static const pm_light_kind *light_kind(pm_light_type t)
{
    for (const pm_light_kind *k = pm_light_kinds(); k->name; k++)
        if (k->type == t) return k;
    return NULL;
}

static void h_mesh(hctx *c, const pm_mesh *m)
{
    if (!m) {
        h_u64(c, 0);
        return;
    }
    /* Bulk arrays as stored: IEEE floats and u32 in host order (little-endian on every
     * platform we build for). */
    h_u64(c, 1);
    h_u64(c, m->nverts);
    h_u64(c, m->ntris);
    h_bytes(c, m->p, (size_t)m->nverts * sizeof *m->p);
    h_u64(c, m->n != NULL);
    if (m->n) h_bytes(c, m->n, (size_t)m->nverts * sizeof *m->n);
    h_u64(c, m->uv != NULL);
    if (m->uv) h_bytes(c, m->uv, (size_t)m->nverts * sizeof *m->uv);
    h_bytes(c, m->idx, (size_t)m->ntris * 3 * sizeof *m->idx);
}

/* A CSG tree in pre-order: kind, the node's table, then its operands. */
static void h_csg(hctx *c, const pm_csg_node *n)
{
    if (!n) {
        h_u64(c, 0);
        return;
    }
    h_u64(c, 1 + (uint64_t)n->kind);
    const pm_csg_kind_desc *k = pm_csg_kinds();
    if (!pm_csg_is_op(n->kind))
        for (; k->name && k->kind != n->kind; k++) {}
    if (k->name) h_table(c, k->params, &n->prm, sizeof n->prm);
    h_u64(c, (uint64_t)(int64_t)n->prm.has_transform);
    h_csg(c, n->a);
    h_csg(c, n->b);
}

/* Textures as loaded (kind, name, pixels or checker colours), in table order. Nothing for a
 * scene without textures, so its keys are those of earlier versions. */
static void h_textures(hctx *c, const pm_texture_table *tt)
{
    if (tt->n == 0) return;
    h_u64(c, (uint64_t)tt->n);
    for (int i = 0; i < tt->n; i++) {
        const pm_texture *t = &tt->tex[i];
        h_u64(c, (uint64_t)t->kind);
        if (t->kind == PM_TEX_IMAGE) { /* by its pixels, not its file name */
            h_u64(c, (uint64_t)t->width);
            h_u64(c, (uint64_t)t->height);
            if (t->px) h_bytes(c, t->px, (size_t)t->width * (size_t)t->height * 3 * sizeof(float));
        } else {
            h_f3(c, t->a);
            h_f3(c, t->b);
            h_f32(c, t->scale);
        }
    }
}

static int is_photon_setting(const pm_param *p)
{
    return strncmp(p->name, "photons.", 8) == 0 || strcmp(p->name, "seed") == 0;
}

/* Does this photon setting shape the maps (what is traced, stored, precomputed), given the
 * others? The rest of photons.* only steers lookups at render time and belongs to the view
 * key, so jobs that would build the same maps share them. */
static int shapes_maps(const pm_param *p, const pm_render_settings *rs)
{
    if (!is_photon_setting(p)) return 0;
    const pm_photon_settings *ps = &rs->photons;
    const char *n = p->name;
    bool irradiance = ps->irradiance_stride > 0; /* precomputed with estimate, envelope, filter, cone_k */
    if (!strcmp(n, "photons.shadow_estimate")) return 0;
    /* Progressive photonmap traces its own maps every pass and never caches them. */
    if (!strncmp(n, "photons.progressive", 19)) return 0;
    if (!strcmp(n, "photons.importon_depth") || !strcmp(n, "photons.importon_aim")) return ps->importons > 0;
    if (!strcmp(n, "photons.estimate")) /* also an automatic radius (with importons: at build) */
        return irradiance || ps->max_radius <= 0.0f || ps->importons > 0;
    if (!strcmp(n, "photons.caustic_estimate")) return ps->caustic_max_radius <= 0.0f;
    if (!strcmp(n, "photons.envelope") || !strcmp(n, "photons.filter") || !strcmp(n, "photons.cone_k")) return irradiance;
    /* only when on, so keys of maps built without it stay as they were */
    if (!strcmp(n, "photons.sparse_support")) return irradiance && ps->sparse_support;
    return 1;
}

static void finish(hctx *c, char out[65])
{
    uint8_t d[SHA256_DIGEST_SIZE];
    sha256_digest(c, sizeof d, d);
    static const char hex[] = "0123456789abcdef";
    for (int i = 0; i < SHA256_DIGEST_SIZE; i++) {
        out[2 * i] = hex[d[i] >> 4];
        out[2 * i + 1] = hex[d[i] & 15];
    }
    out[64] = '\0';
}

void pm_proto_photon_key(const pm_scene_desc *desc, const pm_render_settings *rs, char out[65])
{
    hctx c;
    sha256_init(&c);
    /* v3: precomputed irradiance within wall-cut regions, k - 1 (issue 16): maps cached before differ.
     * v4: caustic photons aimed at the specular shapes (photons.caustic_aim, issue 16). */
    h_str(&c, "photond photon_key v4", 64);

    h_u64(&c, (uint64_t)desc->nmaterials);
    for (int i = 0; i < desc->nmaterials; i++) {
        const pm_material *m = &desc->materials[i];
        h_str(&c, m->name, sizeof m->name);
        h_str(&c, m->type ? m->type->name : "", 64);
        if (m->type) h_table(&c, m->type->params, m->params, sizeof m->params);
        h_f3(&c, m->emission);
    }
    h_textures(&c, &desc->textures);

    h_u64(&c, (uint64_t)desc->nshapes);
    for (int i = 0; i < desc->nshapes; i++) {
        const pm_shape_desc *s = &desc->shapes[i];
        const pm_shape_kind *k = shape_kind(s->type);
        h_str(&c, k ? k->name : "", 64);
        if (k) h_table_contents(&c, k->params, &s->prm, sizeof s->prm);
        h_u64(&c, (uint64_t)(int64_t)s->prm.has_transform);
        h_u64(&c, (uint64_t)(int64_t)s->material);
        h_u64(&c, (uint64_t)(int64_t)s->light);
        h_mesh(&c, s->mesh);
        if (s->csg) h_csg(&c, s->csg); /* only csg shapes: other shapes' keys stay as they were */
    }

    h_u64(&c, (uint64_t)desc->nlights);
    for (int i = 0; i < desc->nlights; i++) {
        const pm_light_desc *l = &desc->lights[i];
        const pm_light_kind *k = light_kind(l->type);
        h_str(&c, k ? k->name : "", 64);
        if (k) h_table_contents(&c, k->params, l->prm, k->params_size);
    }

    const pm_param *rt = pm_render_params();
    for (const pm_param *p = rt; p->name; p++)
        if (shapes_maps(p, rs)) h_param(&c, rt, p, rs, sizeof *rs);
    /* Settings not yet resolved (pm_render_resolve): the automatic counts will come from the
     * image size and the time budget, so both are in the key (which then never joins jobs
     * whose maps would differ, but may separate some whose maps would not). */
    bool unresolved = rs->photons_auto != 0;
    h_u64(&c, unresolved);
    if (unresolved) {
        h_u64(&c, (uint64_t)rs->photons_given);
        h_u64(&c, (uint64_t)(int64_t)desc->width);
        h_u64(&c, (uint64_t)(int64_t)desc->height);
        h_f32(&c, rs->stop.max_seconds);
    }
    /* Importons (visual importance) make the maps depend on what the camera sees. */
    if (rs->photons.importons > 0) {
        h_table(&c, pm_camera_params(), &desc->camera, sizeof desc->camera);
        h_u64(&c, (uint64_t)(int64_t)desc->width);
        h_u64(&c, (uint64_t)(int64_t)desc->height);
    }
    finish(&c, out);
}

void pm_proto_view_key(const pm_scene_desc *desc, const pm_render_settings *rs, char out[65])
{
    hctx c;
    sha256_init(&c);
    h_str(&c, "photond view_key v1", 64);
    h_table(&c, pm_camera_params(), &desc->camera, sizeof desc->camera);
    h_u64(&c, (uint64_t)(int64_t)desc->width);
    h_u64(&c, (uint64_t)(int64_t)desc->height);
    const pm_param *rt = pm_render_params();
    for (const pm_param *p = rt; p->name; p++)
        if (!shapes_maps(p, rs)) h_param(&c, rt, p, rs, sizeof *rs);
    finish(&c, out);
}

void pm_proto_maps_key(const pm_scene_desc *desc, const pm_render_settings *rs, const pm_scene *scene,
                       char out[PM_PROTO_MAPS_KEY_LEN])
{
    char pk[65];
    pm_proto_photon_key(desc, rs, pk);
    int env = pm_scene_env_light(scene);
    bool blocked = env >= 0 && pm_environment_blocked(pm_scene_light(scene, env));
    snprintf(out, PM_PROTO_MAPS_KEY_LEN, "%s%s", pk, blocked ? "/env-blocked" : "");
}
