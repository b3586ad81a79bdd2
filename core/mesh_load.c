/* mesh_load.c — triangle meshes from files through the assimp C API. Owns the conversion from
 * assimp's node tree (many meshes, each under one or more transformed nodes) to one flat
 * pm_mesh in world-of-the-file coordinates; the shape's own transform is applied later by the
 * scene build. Two passes over the tree: count (and check limits), then fill. */
#include <assimp/cimport.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

#include "pm_limits.h"
#include "pm_mesh_load.h"

/* Deeper node trees than this are rejected (our walk is recursive). */
enum { MAX_NODE_DEPTH = 256 };

typedef struct {
    const struct aiScene *sc;
    uint64_t nverts, ntris;
    int all_normals, any_uv;
    pm_mesh *m;            /* NULL in the counting pass */
    uint32_t vbase, tbase; /* fill cursors */
    pm_error *err;
} walk_ctx;

static int mesh_has_triangles(const struct aiMesh *am)
{
    return (am->mPrimitiveTypes & aiPrimitiveType_TRIANGLE) != 0 && am->mNumFaces > 0 && am->mNumVertices > 0;
}

static struct aiMatrix4x4 mat_mul(const struct aiMatrix4x4 *a, const struct aiMatrix4x4 *b)
{
    const float *A = &a->a1, *B = &b->a1;
    struct aiMatrix4x4 r;
    float *R = &r.a1;
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++)
            R[i * 4 + j] = A[i * 4 + 0] * B[0 * 4 + j] + A[i * 4 + 1] * B[1 * 4 + j] + A[i * 4 + 2] * B[2 * 4 + j] +
                           A[i * 4 + 3] * B[3 * 4 + j];
    return r;
}

static pm_status fill_mesh(walk_ctx *w, const struct aiMesh *am, const struct aiMatrix4x4 *x)
{
    pm_mesh *m = w->m;
    const float *X = &x->a1;
    /* Normals go through the cofactor matrix (det · inverse transpose); a mirroring transform
     * (det < 0) also flips the winding so the front side stays the front side. */
    double c[3][3], det;
    c[0][0] = X[5] * X[10] - X[6] * X[9];
    c[0][1] = X[6] * X[8] - X[4] * X[10];
    c[0][2] = X[4] * X[9] - X[5] * X[8];
    c[1][0] = X[2] * X[9] - X[1] * X[10];
    c[1][1] = X[0] * X[10] - X[2] * X[8];
    c[1][2] = X[1] * X[8] - X[0] * X[9];
    c[2][0] = X[1] * X[6] - X[2] * X[5];
    c[2][1] = X[2] * X[4] - X[0] * X[6];
    c[2][2] = X[0] * X[5] - X[1] * X[4];
    det = X[0] * c[0][0] + X[1] * c[0][1] + X[2] * c[0][2];
    double sgn = det < 0 ? -1.0 : 1.0;

    for (unsigned v = 0; v < am->mNumVertices; v++) {
        const struct aiVector3D *p = &am->mVertices[v];
        float3 q = f3(X[0] * p->x + X[1] * p->y + X[2] * p->z + X[3], X[4] * p->x + X[5] * p->y + X[6] * p->z + X[7],
                      X[8] * p->x + X[9] * p->y + X[10] * p->z + X[11]);
        if (!f3_is_finite(q)) return pm_error_set(w->err, PM_ERR_INVALID, "", "mesh has a non-finite vertex position");
        m->p[w->vbase + v] = q;
        if (m->n) {
            const struct aiVector3D *n = &am->mNormals[v];
            double nx = sgn * (c[0][0] * n->x + c[0][1] * n->y + c[0][2] * n->z);
            double ny = sgn * (c[1][0] * n->x + c[1][1] * n->y + c[1][2] * n->z);
            double nz = sgn * (c[2][0] * n->x + c[2][1] * n->y + c[2][2] * n->z);
            double len = sqrt(nx * nx + ny * ny + nz * nz);
            /* A broken normal: fall back to +z; the build keeps ns on the side of ng anyway. */
            m->n[w->vbase + v] = (len > 0 && isfinite(len)) ? f3((float)(nx / len), (float)(ny / len), (float)(nz / len))
                                                            : f3(0, 0, 1);
        }
        if (m->uv) {
            const struct aiVector3D *t = am->mTextureCoords[0] ? &am->mTextureCoords[0][v] : NULL;
            m->uv[w->vbase + v] = t ? (pm_float2){t->x, t->y} : (pm_float2){0, 0};
        }
    }
    for (unsigned f = 0; f < am->mNumFaces; f++) {
        const struct aiFace *face = &am->mFaces[f];
        if (face->mNumIndices != 3) continue;
        uint32_t *t = &m->idx[3 * (size_t)w->tbase];
        for (int k = 0; k < 3; k++) {
            if (face->mIndices[k] >= am->mNumVertices)
                return pm_error_set(w->err, PM_ERR_INVALID, "", "mesh has a vertex index out of range");
            t[k] = w->vbase + face->mIndices[k];
        }
        if (det < 0) {
            uint32_t tmp = t[1];
            t[1] = t[2];
            t[2] = tmp;
        }
        w->tbase++;
    }
    w->vbase += am->mNumVertices;
    return PM_OK;
}

static pm_status walk(walk_ctx *w, const struct aiNode *node, const struct aiMatrix4x4 *parent, int depth)
{
    if (depth > MAX_NODE_DEPTH)
        return pm_error_set(w->err, PM_ERR_INVALID, "", "mesh node tree is deeper than %d levels", MAX_NODE_DEPTH);
    struct aiMatrix4x4 x = mat_mul(parent, &node->mTransformation);
    for (unsigned i = 0; i < node->mNumMeshes; i++) {
        if (node->mMeshes[i] >= w->sc->mNumMeshes)
            return pm_error_set(w->err, PM_ERR_INVALID, "", "mesh node refers to a missing mesh");
        const struct aiMesh *am = w->sc->mMeshes[node->mMeshes[i]];
        if (!mesh_has_triangles(am)) continue;
        if (!w->m) { /* counting pass */
            uint64_t tris = 0;
            for (unsigned f = 0; f < am->mNumFaces; f++) tris += am->mFaces[f].mNumIndices == 3;
            w->nverts += am->mNumVertices;
            w->ntris += tris;
            if (!am->mNormals) w->all_normals = 0;
            if (am->mTextureCoords[0]) w->any_uv = 1;
            if (w->ntris > PM_MAX_MESH_TRIANGLES || w->nverts > 3ull * PM_MAX_MESH_TRIANGLES)
                return pm_error_set(w->err, PM_ERR_TOO_LARGE, "",
                                    "mesh has more than %u triangles (or 3x as many vertices)", PM_MAX_MESH_TRIANGLES);
        } else {
            pm_status st = fill_mesh(w, am, &x);
            if (st != PM_OK) return st;
        }
    }
    for (unsigned i = 0; i < node->mNumChildren; i++) {
        pm_status st = walk(w, node->mChildren[i], &x, depth + 1);
        if (st != PM_OK) return st;
    }
    return PM_OK;
}


/* Headers that lie: a PLY header or a binary STL triangle count can announce far more data than
 * the file holds, and assimp then reserves (and touches) memory for the announced size before
 * it notices (a 300-byte PLY claiming 2e9 vertices took minutes and gigabytes). Every declared
 * element needs at least one byte (ASCII: two per property, binary: its fixed-size properties),
 * so a count the remaining bytes cannot hold is refused here, before assimp sees the file. */
static int ply_type_size(const char *t)
{
    static const char *const names[] = {"char", "uchar", "int8", "uint8", "short", "ushort", "int16", "uint16",
                                        "int", "uint", "int32", "uint32", "float", "float32", "double", "float64"};
    static const int sizes[] = {1, 1, 1, 1, 2, 2, 2, 2, 4, 4, 4, 4, 4, 4, 8, 8};
    for (size_t i = 0; i < sizeof sizes / sizeof sizes[0]; i++)
        if (!strcmp(t, names[i])) return sizes[i];
    return 1;
}

/* Adds count elements of at least per bytes each to *need; false when they cannot fit in body. */
static int ply_add(unsigned long long count, long long per, long long body, long long *need)
{
    if (per < 1) per = 1;
    if (body < 0) body = 0;
    if (count > (unsigned long long)body / (unsigned long long)per) return 0;
    *need += (long long)count * per;
    return *need <= body;
}

static pm_status check_ply_header(const char *buf, size_t n, long long fsize, pm_error *err)
{
    const char *end = memmem(buf, n, "end_header", 10);
    if (!end) return PM_OK; /* header longer than we looked at, or not one: assimp decides */
    int binary = memmem(buf, (size_t)(end - buf), "format binary", 13) != NULL;
    long long body = fsize - (long long)(end - buf) - 10;
    long long need = 0, per = 0; /* per: minimum bytes of one element of the current kind */
    unsigned long long count = 0;
    char name[64] = "";
    for (const char *p = buf; p < end;) {
        const char *eol = memchr(p, '\n', (size_t)(end - p));
        if (!eol) eol = end;
        char line[256], a[64], b[64], c[64];
        size_t len = (size_t)(eol - p) < sizeof line - 1 ? (size_t)(eol - p) : sizeof line - 1;
        memcpy(line, p, len);
        line[len] = 0;
        unsigned long long cnt;
        char nm[64];
        if (sscanf(line, "element %63s %llu", nm, &cnt) == 2) {
            if (!ply_add(count, per, body, &need)) goto lie;
            memcpy(name, nm, sizeof name);
            count = cnt;
            per = 0;
        } else if (sscanf(line, "property list %63s %63s %63s", a, b, c) == 3) {
            per += binary ? ply_type_size(a) : 2; /* the list's length; its items may be none */
        } else if (sscanf(line, "property %63s %63s", a, b) == 2) {
            per += binary ? ply_type_size(a) : 2;
        }
        p = eol + 1;
    }
    if (!ply_add(count, per, body, &need)) goto lie;
    return PM_OK;
lie:
    return pm_error_set(err, PM_ERR_INVALID, "",
                        "mesh file's PLY header declares more data than its %lld bytes hold (element \"%s\": %llu)",
                        fsize, name, count);
}

static pm_status check_declared_sizes(const char *path, long long fsize, pm_error *err)
{
    FILE *f = fopen(path, "rb");
    if (!f) return PM_OK; /* assimp reports it */
    char buf[8192];
    size_t n = fread(buf, 1, sizeof buf, f);
    fclose(f);
    if (n >= 4 && !memcmp(buf, "ply", 3) && (buf[3] == '\n' || buf[3] == '\r'))
        return check_ply_header(buf, n, fsize, err);
    /* binary STL: 80-byte header, uint32 count, 50 bytes per triangle (ASCII STL starts with
     * "solid" and has no count; a binary one may too, so decide by the size) */
    if (n >= 84) {
        const char *dot = strrchr(path, '.');
        if (dot && !strcasecmp(dot, ".stl")) {
            uint32_t cnt = (uint32_t)(unsigned char)buf[80] | (uint32_t)(unsigned char)buf[81] << 8 |
                           (uint32_t)(unsigned char)buf[82] << 16 | (uint32_t)(unsigned char)buf[83] << 24;
            int ascii = !memcmp(buf, "solid", 5) && 84 + 50ll * cnt != fsize;
            if (!ascii && 84 + 50ll * cnt > fsize)
                return pm_error_set(err, PM_ERR_INVALID, "",
                                    "mesh file's STL header declares %u triangles (%lld bytes) but the file has %lld",
                                    cnt, 84 + 50ll * cnt, fsize);
        }
    }
    return PM_OK;
}

pm_status pm_mesh_load(const char *path, pm_mesh **out, pm_error *err)
{
    *out = NULL;
    struct stat sb;
    if (stat(path, &sb) != 0)
        return pm_error_set(err, errno == ENOENT ? PM_ERR_NOT_FOUND : PM_ERR_IO, "", "mesh file cannot be read: %s",
                            strerror(errno));
    if (!S_ISREG(sb.st_mode)) return pm_error_set(err, PM_ERR_INVALID, "", "mesh file is not a regular file");
    if ((long long)sb.st_size > PM_MAX_MESH_BYTES)
        return pm_error_set(err, PM_ERR_TOO_LARGE, "", "mesh file is %lld bytes, more than the limit of %lld",
                            (long long)sb.st_size, (long long)PM_MAX_MESH_BYTES);
    pm_status hs = check_declared_sizes(path, (long long)sb.st_size, err);
    if (hs != PM_OK) return hs;

    const struct aiScene *sc =
        aiImportFile(path, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_SortByPType);
    if (!sc) {
        /* assimp's message names the full path; keep only the file name (the daemon's
         * directory layout is nobody's business). */
        char msg[256];
        const char *e = aiGetErrorString(), *base = strrchr(path, '/');
        base = base ? base + 1 : path;
        size_t plen = strlen(path), k = 0;
        while (*e && k + 1 < sizeof msg) {
            if (plen && strncmp(e, path, plen) == 0) {
                for (const char *b = base; *b && k + 1 < sizeof msg; b++) msg[k++] = *b;
                e += plen;
            } else {
                msg[k++] = *e++;
            }
        }
        msg[k] = '\0';
        return pm_error_set(err, PM_ERR_INVALID, "", "mesh file cannot be imported: %s", msg);
    }
    pm_status st = PM_OK;
    pm_mesh *m = NULL;
    if ((sc->mFlags & AI_SCENE_FLAGS_INCOMPLETE) || !sc->mRootNode) {
        st = pm_error_set(err, PM_ERR_INVALID, "", "mesh file is incomplete (no geometry could be imported)");
        goto done;
    }

    struct aiMatrix4x4 id;
    aiIdentityMatrix4(&id);
    walk_ctx w = {.sc = sc, .all_normals = 1, .err = err};
    if ((st = walk(&w, sc->mRootNode, &id, 0)) != PM_OK) goto done;
    if (w.ntris == 0) {
        st = pm_error_set(err, PM_ERR_INVALID, "", "mesh file contains no triangles");
        goto done;
    }

    /* Sizes are bounded by the limits checked above, so these products cannot overflow. */
    m = calloc(1, sizeof *m);
    if (!m) goto nomem;
    m->nverts = (uint32_t)w.nverts;
    m->ntris = (uint32_t)w.ntris;
    m->p = malloc(w.nverts * sizeof *m->p);
    m->idx = malloc(3 * w.ntris * sizeof *m->idx);
    if (!m->p || !m->idx) goto nomem;
    if (w.all_normals && !(m->n = malloc(w.nverts * sizeof *m->n))) goto nomem;
    if (w.any_uv && !(m->uv = malloc(w.nverts * sizeof *m->uv))) goto nomem;
    w.m = m;
    if ((st = walk(&w, sc->mRootNode, &id, 0)) != PM_OK) goto done;
    *out = m;
    m = NULL;
    goto done;
nomem:
    st = pm_error_set(err, PM_ERR_NOMEM, "", "out of memory loading a mesh");
done:
    pm_mesh_free(m);
    aiReleaseImport(sc);
    return st;
}
