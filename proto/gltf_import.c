/* gltf_import.c — glTF 2.0 (.gltf with its buffers, or .glb) to our scene JSON through the
 * assimp C API: every mesh under every node (node transforms baked in) becomes a binary PLY
 * file, each glTF material one of ours (pbrMetallicRoughness mapped as proto/scene.md says:
 * metallic >= 0.5 a conductor whose normal-incidence reflectance is the base colour, otherwise
 * plastic with the base colour (or its texture) as the diffuse layer and α = roughness²;
 * emissive materials emit), the chosen camera (the first, or a default framing of the whole
 * model), and KHR_lights_punctual lights (point, spot, directional; intensities in candela and
 * lux taken 1:1 as W/sr and W/m²). glTF is right-handed with +y up, as we are. */
#include <assimp/cimport.h>
#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <errno.h>
#include <libgen.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "pbrt_internal.h"
#include "pm_limits.h"
#include "pm_proto.h"

enum { MAX_DEPTH = 256 };

typedef struct {
    const struct aiScene *sc;
    const pm_import_options *opt;
    pm_import_report *rep;
    const char *prefix, *src_dir, *file;
    json_t *root, *materials, *shapes, *lights;
    double lo[3], hi[3];
    unsigned long long ntris;
    int nmeshes, ntex;
    char (*mat_names)[64];
    json_t *doc; /* the glTF JSON itself, for what assimp does not report (may be NULL) */
    pm_error *err;
} gltf_ctx;

static struct aiMatrix4x4 mul(const struct aiMatrix4x4 *a, const struct aiMatrix4x4 *b)
{
    const float *A = &a->a1, *B = &b->a1;
    struct aiMatrix4x4 r;
    float *R = &r.a1;
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++) {
            float s = 0;
            for (int k = 0; k < 4; k++) s += A[i * 4 + k] * B[k * 4 + j];
            R[i * 4 + j] = s;
        }
    return r;
}

static void xpoint(const struct aiMatrix4x4 *m, const struct aiVector3D *p, double o[3])
{
    const float *X = &m->a1;
    for (int i = 0; i < 3; i++) o[i] = X[i * 4] * p->x + X[i * 4 + 1] * p->y + X[i * 4 + 2] * p->z + X[i * 4 + 3];
}

static void xvec(const struct aiMatrix4x4 *m, const struct aiVector3D *p, double o[3])
{
    const float *X = &m->a1;
    for (int i = 0; i < 3; i++) o[i] = X[i * 4] * p->x + X[i * 4 + 1] * p->y + X[i * 4 + 2] * p->z;
}

static void norm3(double v[3])
{
    double l = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    if (l > 0 && isfinite(l))
        for (int i = 0; i < 3; i++) v[i] /= l;
}

/* The world transform of the node named name (cameras and lights refer to nodes by name). */
static int find_node(const struct aiNode *n, const struct aiString *name, const struct aiMatrix4x4 *parent,
                     struct aiMatrix4x4 *out, int depth)
{
    if (depth > MAX_DEPTH) return 0;
    struct aiMatrix4x4 x = mul(parent, &n->mTransformation);
    if (n->mName.length == name->length && !memcmp(n->mName.data, name->data, name->length)) {
        *out = x;
        return 1;
    }
    for (unsigned i = 0; i < n->mNumChildren; i++)
        if (find_node(n->mChildren[i], name, &x, out, depth + 1)) return 1;
    return 0;
}

static void sanitize(const char *in, char *out, size_t cap)
{
    size_t k = 0;
    for (; *in && k + 1 < cap; in++) {
        char ch = *in;
        out[k++] = ((ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') || ch == '-' || ch == '_') ? ch : '_';
    }
    out[k] = '\0';
}

/* A texture named by a material: an embedded one ("*N" or by file name) is written out, an
 * external one (relative to the glTF file, which it may not leave) copied. */
static const struct aiTexture *embedded(const struct aiScene *sc, const char *path)
{
    if (path[0] == '*') {
        char *end;
        long i = strtol(path + 1, &end, 10);
        return !*end && i >= 0 && i < (long)sc->mNumTextures ? sc->mTextures[i] : NULL;
    }
    const char *base = strrchr(path, '/');
    base = base ? base + 1 : path;
    for (unsigned i = 0; i < sc->mNumTextures; i++) {
        const char *f = sc->mTextures[i]->mFilename.data, *fb = strrchr(f, '/');
        if (f[0] && !strcmp(fb ? fb + 1 : f, base)) return sc->mTextures[i];
    }
    return NULL;
}

static pm_status texture_file(gltf_ctx *g, const char *path, char *out, size_t cap)
{
    const struct aiTexture *t = embedded(g->sc, path);
    char dst[PATH_MAX + 300];
    if (t) {
        if (t->mHeight != 0) {
            pm_import_add_note(g->rep, g->file, 0, "texture \"%s\": uncompressed embedded textures are not supported: ignored", path);
            out[0] = '\0';
            return PM_OK;
        }
        char hint[8];
        sanitize(t->achFormatHint, hint, sizeof hint);
        snprintf(out, cap, "%s-tex%d.%s", g->prefix, g->ntex++, hint[0] ? hint : "png");
        if (!g->opt->out_dir) return PM_OK;
        snprintf(dst, sizeof dst, "%s/%s", g->opt->out_dir, out);
        FILE *f = fopen(dst, "wb");
        if (!f) return pm_error_set(g->err, PM_ERR_IO, "", "cannot write \"%s\": %s", dst, strerror(errno));
        size_t n = fwrite(t->pcData, 1, t->mWidth, f);
        if (fclose(f) != 0 || n != t->mWidth) return pm_error_set(g->err, PM_ERR_IO, "", "cannot write \"%s\"", dst);
        return PM_OK;
    }
    char real[PATH_MAX], where[300];
    snprintf(where, sizeof where, "%s: texture", g->file);
    pm_error e2;
    pm_error_clear(&e2);
    pm_status st = pm_proto_resolve_path(g->src_dir, path, real, sizeof real, where, &e2);
    if (st != PM_OK) return pm_error_set(g->err, st, "", "%s", e2.message);
    const char *base = strrchr(path, '/');
    char clean[100];
    sanitize(base ? base + 1 : path, clean, sizeof clean);
    const char *dot = strrchr(path, '.');
    char ext[12] = "";
    if (dot) sanitize(dot + 1, ext, sizeof ext);
    snprintf(out, cap, "%s-tex%d-%s.%s", g->prefix, g->ntex++, clean, ext);
    if (!g->opt->out_dir) return PM_OK;
    snprintf(dst, sizeof dst, "%s/%s", g->opt->out_dir, out);
    FILE *in = fopen(real, "rb"), *o = in ? fopen(dst, "wb") : NULL;
    if (!in || !o) {
        if (in) fclose(in);
        return pm_error_set(g->err, PM_ERR_IO, "", "cannot copy texture \"%s\" to \"%s\"", path, dst);
    }
    char buf[65536];
    size_t n;
    int bad = 0;
    while ((n = fread(buf, 1, sizeof buf, in)) > 0) bad |= fwrite(buf, 1, n, o) != n;
    fclose(in);
    if (fclose(o) != 0 || bad) return pm_error_set(g->err, PM_ERR_IO, "", "cannot write \"%s\"", dst);
    return PM_OK;
}

static double clampd(double v, double lo, double hi) { return !(v >= lo) ? lo : v > hi ? hi : v; }

static pm_status convert_material(gltf_ctx *g, unsigned i)
{
    const struct aiMaterial *am = g->sc->mMaterials[i];
    struct aiString nm;
    char clean[40] = "";
    if (aiGetMaterialString(am, AI_MATKEY_NAME, &nm) == AI_SUCCESS) sanitize(nm.data, clean, sizeof clean);
    snprintf(g->mat_names[i], 64, "g%u%s%s", i, clean[0] ? "-" : "", clean);
    struct aiColor4D base = {1, 1, 1, 1}, em = {0, 0, 0, 1};
    if (aiGetMaterialColor(am, AI_MATKEY_BASE_COLOR, &base) != AI_SUCCESS)
        aiGetMaterialColor(am, AI_MATKEY_COLOR_DIFFUSE, &base);
    ai_real metallic = 1, roughness = 1, strength = 1; /* glTF's defaults */
    int has_pbr = aiGetMaterialFloatArray(am, AI_MATKEY_METALLIC_FACTOR, &metallic, NULL) == AI_SUCCESS;
    aiGetMaterialFloatArray(am, AI_MATKEY_ROUGHNESS_FACTOR, &roughness, NULL);
    if (!has_pbr) metallic = 0; /* not a metallic-roughness material (e.g. KHR_materials_pbrSpecularGlossiness) */
    aiGetMaterialColor(am, AI_MATKEY_COLOR_EMISSIVE, &em);
    if (aiGetMaterialFloatArray(am, AI_MATKEY_EMISSIVE_INTENSITY, &strength, NULL) != AI_SUCCESS) {
        /* KHR_materials_emissive_strength, which older assimp versions do not read */
        const json_t *ext = json_object_get(json_object_get(json_array_get(json_object_get(g->doc, "materials"), i), "extensions"),
                                            "KHR_materials_emissive_strength");
        const json_t *es = json_object_get(ext, "emissiveStrength");
        if (json_is_number(es) && json_number_value(es) >= 0) strength = (ai_real)json_number_value(es);
    }
    char tex[300] = "";
    struct aiString tp;
    if (aiGetMaterialTexture(am, aiTextureType_BASE_COLOR, 0, &tp, NULL, NULL, NULL, NULL, NULL, NULL) == AI_SUCCESS ||
        aiGetMaterialTexture(am, aiTextureType_DIFFUSE, 0, &tp, NULL, NULL, NULL, NULL, NULL, NULL) == AI_SUCCESS) {
        pm_status st = texture_file(g, tp.data, tex, sizeof tex);
        if (st != PM_OK) return st;
    }
    double b[3] = {clampd(base.r, 0, 1), clampd(base.g, 0, 1), clampd(base.b, 0, 1)};
    if (tex[0] && (b[0] != 1 || b[1] != 1 || b[2] != 1))
        pm_import_add_note(g->rep, g->file, 0, "material \"%s\": the base colour factor times its texture is not supported: the texture alone is used", nm.data);
    if (base.a < 1) pm_import_add_note(g->rep, g->file, 0, "material \"%s\": transparency (alpha %g) is not supported: opaque", nm.data, base.a);
    struct aiString tmp;
    if (aiGetMaterialTexture(am, aiTextureType_NORMALS, 0, &tmp, NULL, NULL, NULL, NULL, NULL, NULL) == AI_SUCCESS)
        pm_import_add_note(g->rep, g->file, 0, "material \"%s\": normal maps are not supported: ignored", nm.data);
    if (aiGetMaterialTexture(am, aiTextureType_UNKNOWN, 0, &tmp, NULL, NULL, NULL, NULL, NULL, NULL) == AI_SUCCESS)
        pm_import_add_note(g->rep, g->file, 0, "material \"%s\": metallic-roughness textures are not supported: the factors are used", nm.data);
    double alpha = (double)roughness * roughness;
    json_t *m;
    json_t *col = tex[0] ? json_pack("{s:s}", "texture", tex) : json_pack("[f,f,f]", b[0], b[1], b[2]);
    if (metallic >= 0.5) {
        /* eta = 1 and k chosen so that the reflectance at normal incidence is the base colour */
        double k[3];
        for (int c = 0; c < 3; c++) {
            double r = clampd(b[c], 0, 0.9999);
            k[c] = clampd(2 * sqrt(r) / sqrt(1 - r), 0, 100);
        }
        m = json_pack("{s:s,s:[f,f,f],s:[f,f,f],s:f}", "type", "conductor", "eta", 1.0, 1.0, 1.0, "k", k[0], k[1], k[2],
                      "roughness", clampd(alpha, 0, 1));
        if (tex[0]) json_object_set(m, "reflectance", col);
    } else {
        m = json_pack("{s:s,s:O,s:[f,f,f],s:f,s:f}", "type", "plastic", "diffuse", col, "specular", 1.0, 1.0, 1.0, "ior", 1.5,
                      "roughness", clampd(alpha, 0.001, 1));
    }
    json_decref(col);
    if (metallic > 0 && metallic < 1)
        pm_import_add_note(g->rep, g->file, 0, "material \"%s\": metallic %g is treated as %s", nm.data, metallic, metallic >= 0.5 ? "a metal" : "a dielectric");
    double e[3] = {em.r * strength, em.g * strength, em.b * strength};
    if (e[0] > 0 || e[1] > 0 || e[2] > 0) json_object_set_new(m, "emission", json_pack("[f,f,f]", clampd(e[0], 0, 1e9), clampd(e[1], 0, 1e9), clampd(e[2], 0, 1e9)));
    json_object_set_new(g->materials, g->mat_names[i], m);
    return PM_OK;
}

static pm_status emit_mesh(gltf_ctx *g, const struct aiMesh *am, const struct aiMatrix4x4 *x)
{
    if (!(am->mPrimitiveTypes & aiPrimitiveType_TRIANGLE) || am->mNumVertices == 0) return PM_OK;
    size_t nt = 0;
    for (unsigned f = 0; f < am->mNumFaces; f++) nt += am->mFaces[f].mNumIndices == 3;
    if (!nt) return PM_OK;
    if (g->ntris + nt > PM_MAX_MESH_TRIANGLES)
        return pm_error_set(g->err, PM_ERR_TOO_LARGE, "", "%s: more than %u triangles", g->file, PM_MAX_MESH_TRIANGLES);
    if (json_array_size(g->shapes) >= PM_MAX_SHAPES)
        return pm_error_set(g->err, PM_ERR_TOO_LARGE, "", "%s: more than %d mesh instances", g->file, PM_MAX_SHAPES);
    pm_tri_mesh m = {0};
    m.nverts = am->mNumVertices, m.ntris = nt;
    m.p = malloc(3 * m.nverts * sizeof *m.p);
    m.idx = malloc(3 * nt * sizeof *m.idx);
    if (am->mNormals) m.n = malloc(3 * m.nverts * sizeof *m.n);
    if (am->mTextureCoords[0]) m.uv = malloc(2 * m.nverts * sizeof *m.uv);
    if (!m.p || !m.idx || (am->mNormals && !m.n) || (am->mTextureCoords[0] && !m.uv)) {
        pm_tri_mesh_free(&m);
        return pm_error_set(g->err, PM_ERR_NOMEM, "", "out of memory");
    }
    /* normals by the cofactor matrix; a mirroring node flips the winding */
    const float *X = &x->a1;
    double c[3][3];
    c[0][0] = X[5] * X[10] - X[6] * X[9], c[0][1] = X[6] * X[8] - X[4] * X[10], c[0][2] = X[4] * X[9] - X[5] * X[8];
    c[1][0] = X[2] * X[9] - X[1] * X[10], c[1][1] = X[0] * X[10] - X[2] * X[8], c[1][2] = X[1] * X[8] - X[0] * X[9];
    c[2][0] = X[1] * X[6] - X[2] * X[5], c[2][1] = X[2] * X[4] - X[0] * X[6], c[2][2] = X[0] * X[5] - X[1] * X[4];
    double det = X[0] * c[0][0] + X[1] * c[0][1] + X[2] * c[0][2];
    for (unsigned v = 0; v < am->mNumVertices; v++) {
        double *p = &m.p[3 * v];
        xpoint(x, &am->mVertices[v], p);
        for (int k = 0; k < 3; k++) {
            if (!isfinite(p[k]) || fabs(p[k]) > 1e7) {
                pm_tri_mesh_free(&m);
                return pm_error_set(g->err, PM_ERR_INVALID, "", "%s: a vertex is not finite or beyond 1e7", g->file);
            }
            g->lo[k] = fmin(g->lo[k], p[k]), g->hi[k] = fmax(g->hi[k], p[k]);
        }
        if (m.n) {
            const struct aiVector3D *n = &am->mNormals[v];
            for (int k = 0; k < 3; k++) m.n[3 * v + k] = (det < 0 ? -1 : 1) * (c[k][0] * n->x + c[k][1] * n->y + c[k][2] * n->z);
            norm3(&m.n[3 * v]);
        }
        if (m.uv) m.uv[2 * v] = am->mTextureCoords[0][v].x, m.uv[2 * v + 1] = am->mTextureCoords[0][v].y;
    }
    size_t t = 0;
    for (unsigned f = 0; f < am->mNumFaces; f++) {
        const struct aiFace *face = &am->mFaces[f];
        if (face->mNumIndices != 3) continue;
        for (int k = 0; k < 3; k++) {
            if (face->mIndices[k] >= am->mNumVertices) {
                pm_tri_mesh_free(&m);
                return pm_error_set(g->err, PM_ERR_INVALID, "", "%s: a vertex index is out of range", g->file);
            }
            m.idx[3 * t + k] = face->mIndices[det < 0 && k ? 3 - k : k];
        }
        t++;
    }
    char file[300];
    snprintf(file, sizeof file, "%s-mesh%d.ply", g->prefix, g->nmeshes);
    pm_status st = PM_OK;
    if (g->opt->out_dir) {
        char path[PATH_MAX + 310];
        snprintf(path, sizeof path, "%s/%s", g->opt->out_dir, file);
        st = pm_write_ply(path, &m, g->err);
    }
    pm_tri_mesh_free(&m);
    if (st != PM_OK) return st;
    g->nmeshes++;
    g->ntris += nt;
    const char *mat = am->mMaterialIndex < g->sc->mNumMaterials ? g->mat_names[am->mMaterialIndex] : "gltf-default";
    if (!json_object_get(g->materials, mat))
        json_object_set_new(g->materials, mat, json_pack("{s:s,s:[f,f,f]}", "type", "lambert", "albedo", 0.8, 0.8, 0.8));
    json_array_append_new(g->shapes, json_pack("{s:s,s:s,s:s}", "type", "mesh", "file", file, "material", mat));
    return PM_OK;
}

static pm_status walk(gltf_ctx *g, const struct aiNode *n, const struct aiMatrix4x4 *parent, int depth)
{
    if (depth > MAX_DEPTH) return pm_error_set(g->err, PM_ERR_INVALID, "", "%s: node tree deeper than %d", g->file, MAX_DEPTH);
    struct aiMatrix4x4 x = mul(parent, &n->mTransformation);
    for (unsigned i = 0; i < n->mNumMeshes; i++) {
        if (n->mMeshes[i] >= g->sc->mNumMeshes) return pm_error_set(g->err, PM_ERR_INVALID, "", "%s: a node names a missing mesh", g->file);
        pm_status st = emit_mesh(g, g->sc->mMeshes[n->mMeshes[i]], &x);
        if (st != PM_OK) return st;
    }
    for (unsigned i = 0; i < n->mNumChildren; i++) {
        pm_status st = walk(g, n->mChildren[i], &x, depth + 1);
        if (st != PM_OK) return st;
    }
    return PM_OK;
}

/* The glTF document itself (the JSON of a .gltf, or a .glb's JSON chunk), for what assimp
 * reports differently between versions (the camera's field of view). NULL if unreadable. */
static json_t *gltf_document(const char *path)
{
    char *text = NULL;
    size_t n = 0;
    pm_error e;
    if (pm_read_file(path, &text, &n, PM_MAX_MESH_BYTES, &e) != PM_OK) return NULL;
    json_t *doc = NULL;
    const unsigned char *u = (const unsigned char *)text;
    if (n >= 20 && !memcmp(text, "glTF", 4)) {
        size_t len = (size_t)u[12] | (size_t)u[13] << 8 | (size_t)u[14] << 16 | (size_t)u[15] << 24;
        if (!memcmp(text + 16, "JSON", 4) && len <= n - 20) doc = json_loadb(text + 20, len, 0, NULL);
    } else {
        doc = json_loadb(text, n, 0, NULL);
    }
    free(text);
    return doc;
}

/* glTF cameras and lights sit at their node's origin and look along its -z, up +y. */
static void node_frame(const struct aiMatrix4x4 *x, double pos[3], double dir[3], double up[3])
{
    struct aiVector3D o = {0, 0, 0}, z = {0, 0, -1}, y = {0, 1, 0};
    xpoint(x, &o, pos);
    xvec(x, &z, dir);
    norm3(dir);
    if (up) {
        xvec(x, &y, up);
        norm3(up);
    }
}

static void camera(gltf_ctx *g)
{
    const struct aiScene *sc = g->sc;
    int want = g->opt->camera;
    struct aiMatrix4x4 id, x;
    aiIdentityMatrix4(&id);
    int w = 512, h = 512;
    if (want >= (int)sc->mNumCameras) {
        pm_import_add_note(g->rep, g->file, 0, "--camera %d: the file has %u cameras: a default framing is used", want, sc->mNumCameras);
        want = -2;
    }
    if (sc->mNumCameras > 0 && want != -2) {
        int ci = want < 0 ? 0 : want;
        const struct aiCamera *cam = sc->mCameras[ci];
        if (!find_node(sc->mRootNode, &cam->mName, &id, &x, 0)) x = id;
        double pos[3], dir[3], up[3];
        node_frame(&x, pos, dir, up);
        double aspect = cam->mAspect > 0 ? cam->mAspect : 1, yfov = -1;
        const json_t *persp = json_object_get(json_array_get(json_object_get(g->doc, "cameras"), (size_t)ci), "perspective");
        if (json_is_number(json_object_get(persp, "yfov"))) yfov = json_number_value(json_object_get(persp, "yfov")) * 180 / M_PI;
        if (json_is_number(json_object_get(persp, "aspectRatio"))) aspect = json_number_value(json_object_get(persp, "aspectRatio"));
        if (yfov < 0) yfov = 2 * atan(tan(cam->mHorizontalFOV / 2) / aspect) * 180 / M_PI;
        if (!(yfov > 0 && yfov < 179)) yfov = 40;
        if (!(aspect > 0.01 && aspect < 100)) aspect = 1;
        if (aspect >= 1) h = (int)lround(w / aspect);
        else w = (int)lround(h * aspect);
        if (h < 1) h = 1;
        if (w < 1) w = 1;
        json_object_set_new(g->root, "camera", json_pack("{s:[f,f,f],s:[f,f,f],s:[f,f,f],s:f}", "position", pos[0], pos[1], pos[2],
                                                         "look_at", pos[0] + dir[0], pos[1] + dir[1], pos[2] + dir[2], "up",
                                                         up[0], up[1], up[2], "fov_y_deg", yfov));
        if (cam->mOrthographicWidth > 0)
            pm_import_add_note(g->rep, g->file, 0, "orthographic cameras are not supported: a perspective camera is used");
    } else {
        /* frame the bounding sphere with a 40 degree field of view, from the front (+z) and a little above */
        double ctr[3], r = 0;
        for (int k = 0; k < 3; k++) ctr[k] = 0.5 * (g->lo[k] + g->hi[k]), r += 0.25 * (g->hi[k] - g->lo[k]) * (g->hi[k] - g->lo[k]);
        r = sqrt(r);
        if (!(r > 0)) r = 1;
        double dist = 1.1 * r / sin(20 * M_PI / 180), d[3] = {0, 0.3, 1};
        norm3(d);
        json_object_set_new(g->root, "camera", json_pack("{s:[f,f,f],s:[f,f,f],s:[f,f,f],s:f}", "position", ctr[0] + dist * d[0],
                                                         ctr[1] + dist * d[1], ctr[2] + dist * d[2], "look_at", ctr[0], ctr[1],
                                                         ctr[2], "up", 0.0, 1.0, 0.0, "fov_y_deg", 40.0));
        if (sc->mNumCameras == 0) pm_import_add_note(g->rep, g->file, 0, "the file has no camera: a default framing of the whole model is used");
    }
    json_object_set_new(g->root, "image", json_pack("{s:i,s:i}", "width", w, "height", h));
}

static void lights(gltf_ctx *g)
{
    const struct aiScene *sc = g->sc;
    struct aiMatrix4x4 id, x;
    aiIdentityMatrix4(&id);
    for (unsigned i = 0; i < sc->mNumLights; i++) {
        const struct aiLight *l = sc->mLights[i];
        if (!find_node(sc->mRootNode, &l->mName, &id, &x, 0)) x = id;
        double pos[3], dir[3], col[3] = {fmax(l->mColorDiffuse.r, 0), fmax(l->mColorDiffuse.g, 0), fmax(l->mColorDiffuse.b, 0)};
        node_frame(&x, pos, dir, NULL);
        for (int k = 0; k < 3; k++) col[k] = fmin(col[k], 1e15);
        json_t *j = NULL;
        if (l->mType == aiLightSource_POINT) {
            j = json_pack("{s:s,s:[f,f,f],s:[f,f,f]}", "type", "point", "position", pos[0], pos[1], pos[2], "intensity", col[0], col[1], col[2]);
        } else if (l->mType == aiLightSource_SPOT) {
            double outer = clampd(l->mAngleOuterCone * 180 / M_PI, 0.01, 90), inner = clampd(l->mAngleInnerCone * 180 / M_PI, 0, outer);
            j = json_pack("{s:s,s:[f,f,f],s:[f,f,f],s:[f,f,f],s:f,s:f}", "type", "spot", "position", pos[0], pos[1], pos[2],
                          "direction", dir[0], dir[1], dir[2], "intensity", col[0], col[1], col[2], "inner_deg", inner, "outer_deg", outer);
        } else if (l->mType == aiLightSource_DIRECTIONAL) {
            j = json_pack("{s:s,s:[f,f,f],s:[f,f,f]}", "type", "directional", "direction", dir[0], dir[1], dir[2], "irradiance", col[0], col[1], col[2]);
        } else {
            pm_import_add_note(g->rep, g->file, 0, "light \"%s\": type %d is not supported: skipped", l->mName.data, (int)l->mType);
        }
        if (j) json_array_append_new(g->lights, j);
    }
    int emissive = 0;
    const char *k;
    json_t *v;
    json_object_foreach(g->materials, k, v) emissive |= json_object_get(v, "emission") != NULL;
    if (json_array_size(g->lights) == 0 && !emissive) {
        /* a light from over the camera's shoulder so the model is visible */
        const json_t *cam = json_object_get(g->root, "camera");
        double d[3];
        for (int i = 0; i < 3; i++)
            d[i] = json_number_value(json_array_get(json_object_get(cam, "look_at"), (size_t)i)) -
                   json_number_value(json_array_get(json_object_get(cam, "position"), (size_t)i));
        norm3(d);
        d[1] -= 0.7;
        norm3(d);
        json_array_append_new(g->lights, json_pack("{s:s,s:[f,f,f],s:[f,f,f]}", "type", "directional", "direction", d[0], d[1], d[2],
                                                   "irradiance", 3.0, 3.0, 3.0));
        pm_import_add_note(g->rep, g->file, 0, "the file has no lights: a directional light (irradiance 3) from above the camera is added");
    }
}

pm_status pm_import_gltf(const char *path, const pm_import_options *opt, json_t **scene, pm_import_report *rep,
                         pm_error *err)
{
    *scene = NULL;
    pm_error_clear(err);
    static const pm_import_options defaults = {.camera = -1};
    if (!opt) opt = &defaults;
    char real[PATH_MAX], dir[PATH_MAX];
    struct stat sb;
    if (!realpath(path, real) || stat(real, &sb) != 0 || !S_ISREG(sb.st_mode))
        return pm_error_set(err, PM_ERR_NOT_FOUND, "", "cannot open \"%s\"", path);
    if ((long long)sb.st_size > PM_MAX_MESH_BYTES)
        return pm_error_set(err, PM_ERR_TOO_LARGE, "", "\"%s\" is more than %lld bytes", path, (long long)PM_MAX_MESH_BYTES);
    snprintf(dir, sizeof dir, "%s", real);
    const struct aiScene *sc = aiImportFile(real, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_SortByPType);
    const char *base = strrchr(path, '/');
    base = base ? base + 1 : path;
    if (!sc) return pm_error_set(err, PM_ERR_INVALID, "", "%s: cannot be imported: %.200s", base, aiGetErrorString());
    if ((sc->mFlags & AI_SCENE_FLAGS_INCOMPLETE) || !sc->mRootNode) {
        aiReleaseImport(sc);
        return pm_error_set(err, PM_ERR_INVALID, "", "%s: incomplete (no geometry could be imported)", base);
    }
    gltf_ctx g = {.sc = sc, .opt = opt, .rep = rep, .prefix = opt->prefix ? opt->prefix : "scene", .src_dir = dirname(dir),
                  .file = base, .err = err};
    for (int k = 0; k < 3; k++) g.lo[k] = INFINITY, g.hi[k] = -INFINITY;
    g.doc = gltf_document(real);
    g.root = json_object();
    g.materials = json_object();
    g.shapes = json_array();
    g.lights = json_array();
    g.mat_names = calloc(sc->mNumMaterials ? sc->mNumMaterials : 1, sizeof *g.mat_names);
    pm_status st = PM_OK;
    if (!g.root || !g.materials || !g.shapes || !g.lights || !g.mat_names) {
        st = pm_error_set(err, PM_ERR_NOMEM, "", "out of memory");
        json_decref(g.materials), json_decref(g.shapes), json_decref(g.lights);
        goto done;
    }
    json_object_set_new(g.root, "materials", g.materials);
    json_object_set_new(g.root, "shapes", g.shapes);
    json_object_set_new(g.root, "lights", g.lights);
    if (sc->mNumMaterials > PM_MAX_MATERIALS) {
        st = pm_error_set(err, PM_ERR_TOO_LARGE, "", "%s: more than %d materials", base, PM_MAX_MATERIALS);
        goto done;
    }
    for (unsigned i = 0; i < sc->mNumMaterials && st == PM_OK; i++) st = convert_material(&g, i);
    struct aiMatrix4x4 id;
    aiIdentityMatrix4(&id);
    if (st == PM_OK) st = walk(&g, sc->mRootNode, &id, 0);
    if (st == PM_OK && g.nmeshes == 0) st = pm_error_set(err, PM_ERR_INVALID, "", "%s: contains no triangles", base);
    if (st == PM_OK) {
        /* only the materials the meshes use */
        const char *k;
        json_t *v;
        void *tmp;
        json_object_foreach_safe(g.materials, tmp, k, v) {
            int used = 0;
            for (size_t i = 0; i < json_array_size(g.shapes) && !used; i++)
                used = !strcmp(json_string_value(json_object_get(json_array_get(g.shapes, i), "material")), k);
            if (!used) json_object_del(g.materials, k);
        }
        camera(&g);
        lights(&g);
        if (sc->mNumAnimations) pm_import_add_note(g.rep, base, 0, "animations are not supported: the rest pose is rendered");
        json_object_set_new(g.root, "render", json_pack("{s:s,s:i}", "integrator", "path", "spp", 16));
        json_object_set_new(g.root, "description", json_string("imported from a glTF scene by photon import"));
        if (rep) rep->nmeshes = g.nmeshes, rep->ntriangles = g.ntris;
        pm_import_tidy_json(g.root);
        *scene = g.root;
        g.root = NULL;
    }
done:
    json_decref(g.root);
    json_decref(g.doc);
    free(g.mat_names);
    aiReleaseImport(sc);
    return st;
}
