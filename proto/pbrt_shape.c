/* pbrt_shape.c — pbrt shapes to ours. Spheres, disks and cylinders under a similarity
 * transform (rotation, uniform scale, translation) stay analytic shapes; everything else —
 * trianglemesh, plymesh (ascii or binary, triangles or quads, read through assimp),
 * bilinearmesh, heightfield, partial or non-uniformly scaled quadrics — becomes a triangle mesh
 * in our world coordinates written as a binary PLY file. Orientation follows pbrt: the front
 * (the side an area light emits to, the outside of glass) is the counter-clockwise side of the
 * transformed triangle, flipped by ReverseOrientation and by a handedness-swapping transform,
 * or, for meshes with normals, the side the normals point to. */
#include <limits.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "pbrt_convert.h"
#include "pm_limits.h"
#include "pm_mesh_load.h"
#include "pm_proto.h"

enum { SPHERE_U = 64, SPHERE_V = 32, RING = 64, PATCH_N = 8 };

static int alloc_mesh(pm_tri_mesh *m, size_t nv, size_t nt, int normals, int uv)
{
    memset(m, 0, sizeof *m);
    if (nv > 3ull * PM_MAX_MESH_TRIANGLES || nt > PM_MAX_MESH_TRIANGLES) return -1;
    m->nverts = nv, m->ntris = nt;
    m->p = malloc((nv ? nv : 1) * 3 * sizeof *m->p);
    m->idx = malloc((nt ? nt : 1) * 3 * sizeof *m->idx);
    if (normals) m->n = malloc((nv ? nv : 1) * 3 * sizeof *m->n);
    if (uv) m->uv = malloc((nv ? nv : 1) * 2 * sizeof *m->uv);
    if (!m->p || !m->idx || (normals && !m->n) || (uv && !m->uv)) {
        pm_tri_mesh_free(m);
        return -1;
    }
    return 0;
}

/* Does the material contain a texture (then quadrics are tessellated for pbrt's uv)? */
static int textured(pbrt_conv *c, const char *mat)
{
    json_t *m = json_object_get(c->materials, mat);
    const char *k;
    json_t *v;
    json_object_foreach(m, k, v) if (json_is_object(v)) return 1;
    return 0;
}

/* Transform an object-space mesh into our world, orient it, write it and add the shape. */
static pm_status emit_mesh(pbrt_conv *c, pbrt_directive *d, const pbrt_gstate *gs, pm_tri_mesh *m, pm_error *err)
{
    if (m->ntris == 0 || m->nverts == 0) {
        pbrt_note(c, d, "Shape \"%s\" has no triangles: skipped", d->args[0]);
        return PM_OK;
    }
    if (c->ntriangles + m->ntris > PM_MAX_MESH_TRIANGLES)
        return pm_error_set(err, PM_ERR_TOO_LARGE, "", "%s:%d: the scene has more than %u triangles in all", d->file,
                            d->line, PM_MAX_MESH_TRIANGLES);
    if (json_array_size(c->shapes) >= PM_MAX_SHAPES)
        return pm_error_set(err, PM_ERR_TOO_LARGE, "", "%s:%d: more than %d shapes", d->file, d->line, PM_MAX_SHAPES);
    pbrt_mat4 w = pbrt_world_from(c, &gs->ctm), inv;
    if (pbrt_mat_inverse(&w, &inv) != 0)
        return pm_error_set(err, PM_ERR_INVALID, "", "%s:%d: Shape: the transform is singular", d->file, d->line);
    for (size_t i = 0; i < m->nverts; i++) {
        double q[3];
        pbrt_xform_point(&w, &m->p[3 * i], q);
        for (int k = 0; k < 3; k++) {
            if (!isfinite(q[k]) || fabs(q[k]) > 1e7)
                return pm_error_set(err, PM_ERR_INVALID, "", "%s:%d: Shape: a vertex is not finite or beyond 1e7", d->file, d->line);
            m->p[3 * i + k] = q[k];
        }
        if (m->n) {
            double *n = &m->n[3 * i], r[3];
            for (int k = 0; k < 3; k++) r[k] = inv.m[0][k] * n[0] + inv.m[1][k] * n[1] + inv.m[2][k] * n[2];
            double l = sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
            double s = (gs->reverse ? -1 : 1) / (l > 0 && isfinite(l) ? l : 1);
            for (int k = 0; k < 3; k++) n[k] = l > 0 && isfinite(l) ? r[k] * s : 0;
        }
    }
    int flip_all = (pbrt_mat_det3(&w) < 0) != (gs->reverse != 0);
    for (size_t t = 0; t < m->ntris; t++) {
        unsigned *ix = &m->idx[3 * t];
        int flip = flip_all;
        if (m->n) { /* face the side of the normals */
            const double *a = &m->p[3 * ix[0]], *b = &m->p[3 * ix[1]], *cc = &m->p[3 * ix[2]];
            double e1[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]}, e2[3] = {cc[0] - a[0], cc[1] - a[1], cc[2] - a[2]};
            double ng[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]};
            double dot = 0;
            for (int v = 0; v < 3; v++)
                for (int k = 0; k < 3; k++) dot += ng[k] * m->n[3 * ix[v] + k];
            flip = dot < 0;
        }
        if (flip) {
            unsigned tmp = ix[1];
            ix[1] = ix[2];
            ix[2] = tmp;
        }
    }
    char mat[64], file[300];
    pm_status st = pbrt_current_material(c, gs, mat, err);
    if (st != PM_OK) return st;
    snprintf(file, sizeof file, "%s-mesh%d.ply", c->prefix, c->nmeshes);
    if (c->out_dir) {
        char path[PATH_MAX + 310];
        snprintf(path, sizeof path, "%s/%s", c->out_dir, file);
        if ((st = pm_write_ply(path, m, err)) != PM_OK) return st;
    }
    c->nmeshes++;
    c->ntriangles += m->ntris;
    json_array_append_new(c->shapes, json_pack("{s:s,s:s,s:s}", "type", "mesh", "file", file, "material", mat));
    return PM_OK;
}

/* ---- pbrt parameter arrays ---- */

static const pbrt_param *num_param(pbrt_directive *d, const char *a, const char *b)
{
    pbrt_param *p = pbrt_find(d, a);
    if (!p && b) p = pbrt_find(d, b);
    return p && p->kind == PBRT_V_NUM ? p : NULL;
}

static pm_status mesh_from_params(pbrt_conv *c, pbrt_directive *d, pm_tri_mesh *m, pm_error *err)
{
    memset(m, 0, sizeof *m);
    const pbrt_param *P = num_param(d, "P", NULL), *I = num_param(d, "indices", NULL), *N = num_param(d, "N", NULL);
    const pbrt_param *UV = num_param(d, "uv", "st");
    pbrt_find(d, "S"), pbrt_find(d, "faceIndices");
    if (!P || P->n < 9 || P->n % 3)
        return pm_error_set(err, PM_ERR_INVALID, "", "%s:%d: Shape \"%s\": \"point3 P\" must hold whole points (at least 3)",
                            d->file, d->line, d->args[0]);
    size_t nv = P->n / 3;
    size_t ni = I ? I->n : (nv == 3 ? 3 : 0);
    if (!ni || ni % 3)
        return pm_error_set(err, PM_ERR_INVALID, "", "%s:%d: Shape \"%s\": \"integer indices\" must hold whole triangles",
                            d->file, d->line, d->args[0]);
    int hasN = N && N->n == P->n, hasUV = UV && UV->n == 2 * nv;
    if (N && !hasN) pbrt_note(c, d, "Shape \"%s\": N has %zu values for %zu points: normals ignored", d->args[0], N->n, nv);
    if (UV && !hasUV) pbrt_note(c, d, "Shape \"%s\": uv has %zu values for %zu points: ignored", d->args[0], UV->n, nv);
    if (alloc_mesh(m, nv, ni / 3, hasN, hasUV) != 0)
        return pm_error_set(err, PM_ERR_TOO_LARGE, "", "%s:%d: mesh too large (or out of memory)", d->file, d->line);
    memcpy(m->p, P->num, P->n * sizeof *m->p);
    if (hasN) memcpy(m->n, N->num, N->n * sizeof *m->n);
    if (hasUV) memcpy(m->uv, UV->num, UV->n * sizeof *m->uv);
    for (size_t i = 0; i < ni; i++) {
        double v = I ? I->num[i] : (double)i;
        if (!(v >= 0 && v < (double)nv) || v != floor(v)) {
            pm_tri_mesh_free(m);
            return pm_error_set(err, PM_ERR_INVALID, "", "%s:%d: Shape \"%s\": index %g is out of range (%zu points)",
                                d->file, d->line, d->args[0], v, nv);
        }
        m->idx[i] = (unsigned)v;
    }
    return PM_OK;
}

static pm_status mesh_from_ply(pbrt_conv *c, pbrt_directive *d, pm_tri_mesh *m, pm_error *err)
{
    memset(m, 0, sizeof *m);
    const char *fn = pbrt_string(d, "filename", NULL);
    if (!fn) return pm_error_set(err, PM_ERR_INVALID, "", "%s:%d: Shape \"plymesh\" needs \"string filename\"", d->file, d->line);
    char real[PATH_MAX], where[300];
    snprintf(where, sizeof where, "%s:%d: plymesh", d->file, d->line);
    pm_error e2;
    pm_error_clear(&e2);
    pm_status st = pm_proto_resolve_path(c->base_dir, fn, real, sizeof real, where, &e2);
    if (st != PM_OK) return pm_error_set(err, st, "", "%s", e2.message);
    pm_mesh *pm = NULL;
    if ((st = pm_mesh_load(real, &pm, &e2)) != PM_OK)
        return pm_error_set(err, st, "", "%s: cannot load \"%s\": %s", where, fn, e2.message);
    if (alloc_mesh(m, pm->nverts, pm->ntris, pm->n != NULL, pm->uv != NULL) != 0) {
        pm_mesh_free(pm);
        return pm_error_set(err, PM_ERR_NOMEM, "", "%s: out of memory", where);
    }
    for (uint32_t i = 0; i < pm->nverts; i++) {
        m->p[3 * i] = pm->p[i].x, m->p[3 * i + 1] = pm->p[i].y, m->p[3 * i + 2] = pm->p[i].z;
        if (pm->n) m->n[3 * i] = pm->n[i].x, m->n[3 * i + 1] = pm->n[i].y, m->n[3 * i + 2] = pm->n[i].z;
        if (pm->uv) m->uv[2 * i] = pm->uv[i].u, m->uv[2 * i + 1] = pm->uv[i].v;
    }
    for (size_t i = 0; i < 3 * (size_t)pm->ntris; i++) m->idx[i] = pm->idx[i];
    pm_mesh_free(pm);
    return PM_OK;
}

static void lerp3(const double *a, const double *b, double t, double *o)
{
    for (int k = 0; k < 3; k++) o[k] = a[k] + t * (b[k] - a[k]);
}

/* pbrt-v4's bilinear patches: p(u, v) = bilinear in p00, p10, p01, p11 (indices in that order);
 * planar patches become two triangles, curved ones an 8 x 8 grid. */
static pm_status mesh_from_bilinear(pbrt_conv *c, pbrt_directive *d, pm_tri_mesh *m, pm_error *err)
{
    memset(m, 0, sizeof *m);
    const pbrt_param *P = num_param(d, "P", NULL), *I = num_param(d, "indices", NULL), *N = num_param(d, "N", NULL);
    const pbrt_param *UV = num_param(d, "uv", NULL);
    if (!P || P->n < 12 || P->n % 3)
        return pm_error_set(err, PM_ERR_INVALID, "", "%s:%d: Shape \"bilinearmesh\": \"point3 P\" must hold whole points (at least 4)", d->file, d->line);
    size_t nv = P->n / 3, ni = I ? I->n : (nv == 4 ? 4 : 0);
    if (!ni || ni % 4)
        return pm_error_set(err, PM_ERR_INVALID, "", "%s:%d: Shape \"bilinearmesh\": \"integer indices\" must hold whole patches (4 each)", d->file, d->line);
    int hasN = N && N->n == P->n, hasUV = UV && UV->n == 2 * nv;
    size_t np = ni / 4;
    const size_t g = PATCH_N + 1;
    if (np > PM_MAX_MESH_TRIANGLES / (2 * PATCH_N * PATCH_N))
        return pm_error_set(err, PM_ERR_TOO_LARGE, "", "%s:%d: too many bilinear patches", d->file, d->line);
    if (alloc_mesh(m, np * g * g, np * 2 * PATCH_N * PATCH_N, hasN, 1) != 0)
        return pm_error_set(err, PM_ERR_NOMEM, "", "%s:%d: out of memory", d->file, d->line);
    size_t vb = 0, tb = 0;
    for (size_t pi = 0; pi < np; pi++) {
        unsigned ix[4];
        for (int k = 0; k < 4; k++) {
            double v = I ? I->num[4 * pi + k] : (double)k;
            if (!(v >= 0 && v < (double)nv) || v != floor(v)) {
                pm_tri_mesh_free(m);
                return pm_error_set(err, PM_ERR_INVALID, "", "%s:%d: Shape \"bilinearmesh\": index %g is out of range", d->file, d->line, v);
            }
            ix[k] = (unsigned)v;
        }
        const double *p00 = &P->num[3 * ix[0]], *p10 = &P->num[3 * ix[1]], *p01 = &P->num[3 * ix[2]], *p11 = &P->num[3 * ix[3]];
        /* planar: p11 on the plane of the other three */
        double e1[3], e2[3], e3[3], nn[3];
        for (int k = 0; k < 3; k++) e1[k] = p10[k] - p00[k], e2[k] = p01[k] - p00[k], e3[k] = p11[k] - p00[k];
        nn[0] = e1[1] * e2[2] - e1[2] * e2[1], nn[1] = e1[2] * e2[0] - e1[0] * e2[2], nn[2] = e1[0] * e2[1] - e1[1] * e2[0];
        double nl = sqrt(nn[0] * nn[0] + nn[1] * nn[1] + nn[2] * nn[2]);
        double off = nl > 0 ? fabs(nn[0] * e3[0] + nn[1] * e3[1] + nn[2] * e3[2]) / nl : 0;
        double size = sqrt(e3[0] * e3[0] + e3[1] * e3[1] + e3[2] * e3[2]);
        int n = off <= 1e-6 * size ? 1 : PATCH_N;
        size_t v0 = vb;
        for (int j = 0; j <= n; j++)
            for (int i = 0; i <= n; i++) {
                double u = (double)i / n, v = (double)j / n, a[3], b[3];
                lerp3(p00, p10, u, a);
                lerp3(p01, p11, u, b);
                lerp3(a, b, v, &m->p[3 * vb]);
                if (hasN) {
                    lerp3(&N->num[3 * ix[0]], &N->num[3 * ix[1]], u, a);
                    lerp3(&N->num[3 * ix[2]], &N->num[3 * ix[3]], u, b);
                    lerp3(a, b, v, &m->n[3 * vb]);
                }
                if (hasUV) {
                    const double *t00 = &UV->num[2 * ix[0]], *t10 = &UV->num[2 * ix[1]], *t01 = &UV->num[2 * ix[2]],
                                 *t11 = &UV->num[2 * ix[3]];
                    for (int k = 0; k < 2; k++) {
                        double x = t00[k] + u * (t10[k] - t00[k]), y = t01[k] + u * (t11[k] - t01[k]);
                        m->uv[2 * vb + k] = x + v * (y - x);
                    }
                } else {
                    m->uv[2 * vb] = u, m->uv[2 * vb + 1] = v;
                }
                vb++;
            }
        for (int j = 0; j < n; j++)
            for (int i = 0; i < n; i++) {
                unsigned a = (unsigned)(v0 + (size_t)j * (n + 1) + i), b = a + 1, cc = a + (unsigned)(n + 1), dd = cc + 1;
                unsigned *t = &m->idx[3 * tb];
                t[0] = a, t[1] = b, t[2] = dd, t[3] = a, t[4] = dd, t[5] = cc;
                tb += 2;
            }
    }
    m->nverts = vb, m->ntris = tb;
    return PM_OK;
}

/* pbrt-v3's heightfield: nu x nv heights Pz over [0, 1]^2. */
static pm_status mesh_from_heightfield(pbrt_conv *c, pbrt_directive *d, pm_tri_mesh *m, pm_error *err)
{
    memset(m, 0, sizeof *m);
    int nu = pbrt_int(d, "nu", 0), nv = pbrt_int(d, "nv", 0);
    const pbrt_param *Pz = num_param(d, "Pz", NULL);
    if (nu < 2 || nv < 2 || !Pz || Pz->n != (size_t)nu * (size_t)nv)
        return pm_error_set(err, PM_ERR_INVALID, "", "%s:%d: Shape \"heightfield\" needs nu, nv >= 2 and nu*nv values of Pz", d->file, d->line);
    if (alloc_mesh(m, (size_t)nu * nv, 2 * (size_t)(nu - 1) * (nv - 1), 0, 1) != 0)
        return pm_error_set(err, PM_ERR_TOO_LARGE, "", "%s:%d: heightfield too large", d->file, d->line);
    for (int j = 0; j < nv; j++)
        for (int i = 0; i < nu; i++) {
            size_t k = (size_t)j * nu + i;
            m->p[3 * k] = (double)i / (nu - 1), m->p[3 * k + 1] = (double)j / (nv - 1), m->p[3 * k + 2] = Pz->num[k];
            m->uv[2 * k] = m->p[3 * k], m->uv[2 * k + 1] = m->p[3 * k + 1];
        }
    size_t t = 0;
    for (int j = 0; j + 1 < nv; j++)
        for (int i = 0; i + 1 < nu; i++) {
            unsigned a = (unsigned)(j * nu + i), b = a + 1, cc = a + (unsigned)nu, dd = cc + 1;
            unsigned *x = &m->idx[3 * t];
            x[0] = a, x[1] = b, x[2] = dd, x[3] = a, x[4] = dd, x[5] = cc;
            t += 2;
        }
    return PM_OK;
}

/* A surface of revolution around z: profile point (r, z) at s in [0, 1]; phi in [0, phimax]. */
typedef void (*profile_fn)(const double *prm, double s, double *r, double *z, double *nr, double *nz);

static void sphere_profile(const double *prm, double s, double *r, double *z, double *nr, double *nz)
{
    double th = prm[1] + s * (prm[2] - prm[1]); /* theta from zmax (s = 0)... to zmin */
    *r = prm[0] * sin(th), *z = prm[0] * cos(th), *nr = sin(th), *nz = cos(th);
}

static void disk_profile(const double *prm, double s, double *r, double *z, double *nr, double *nz)
{
    *r = prm[0] + s * (prm[1] - prm[0]), *z = prm[2], *nr = 0, *nz = 1; /* radius .. inner radius */
}

static void cylinder_profile(const double *prm, double s, double *r, double *z, double *nr, double *nz)
{
    *r = prm[0], *z = prm[1] + s * (prm[2] - prm[1]), *nr = 1, *nz = 0;
}

/* Tessellated so that counter-clockwise is the outward side; uv as pbrt's (u = phi/phimax). */
static int revolve(pm_tri_mesh *m, profile_fn f, const double *prm, double phimax, int nu, int nv, int v_flip)
{
    if (alloc_mesh(m, (size_t)(nu + 1) * (nv + 1), 2 * (size_t)nu * nv, 1, 1) != 0) return -1;
    for (int j = 0; j <= nv; j++)
        for (int i = 0; i <= nu; i++) {
            double u = (double)i / nu, s = (double)j / nv, r, z, nr, nz, phi = u * phimax;
            f(prm, s, &r, &z, &nr, &nz);
            size_t k = (size_t)j * (nu + 1) + i;
            m->p[3 * k] = r * cos(phi), m->p[3 * k + 1] = r * sin(phi), m->p[3 * k + 2] = z;
            m->n[3 * k] = nr * cos(phi), m->n[3 * k + 1] = nr * sin(phi), m->n[3 * k + 2] = nz;
            m->uv[2 * k] = u, m->uv[2 * k + 1] = v_flip ? 1 - s : s;
        }
    size_t t = 0;
    for (int j = 0; j < nv; j++)
        for (int i = 0; i < nu; i++) {
            unsigned a = (unsigned)(j * (nu + 1) + i), b = a + 1, cc = a + (unsigned)(nu + 1), dd = cc + 1;
            unsigned *x = &m->idx[3 * t];
            x[0] = a, x[1] = b, x[2] = dd, x[3] = a, x[4] = dd, x[5] = cc;
            t += 2;
        }
    return 0; /* emit_mesh orients the triangles by the normals */
}

static double clampd(double v, double lo, double hi) { return !(v >= lo) ? lo : v > hi ? hi : v; }

pm_status pbrt_shape(pbrt_conv *c, pbrt_directive *d, const pbrt_gstate *gs, pm_error *err)
{
    const char *type = d->args[0];
    pm_tri_mesh m;
    memset(&m, 0, sizeof m);
    pm_status st = PM_OK;
    char mat[64];
    pbrt_mat4 w = pbrt_world_from(c, &gs->ctm);
    double s = pbrt_similarity_scale(&w);
    double o[3] = {0, 0, 0};
    if (!strcmp(type, "trianglemesh") || !strcmp(type, "loopsubdiv")) {
        if (type[0] == 'l') {
            pbrt_find(d, "levels");
            pbrt_note(c, d, "Shape \"loopsubdiv\": subdivision is not supported: the control mesh is rendered");
        }
        st = mesh_from_params(c, d, &m, err);
    } else if (!strcmp(type, "plymesh")) {
        st = mesh_from_ply(c, d, &m, err);
    } else if (!strcmp(type, "bilinearmesh")) {
        st = mesh_from_bilinear(c, d, &m, err);
    } else if (!strcmp(type, "heightfield")) {
        st = mesh_from_heightfield(c, d, &m, err);
    } else if (!strcmp(type, "sphere")) {
        double r = pbrt_float(d, "radius", 1), zmin = pbrt_float(d, "zmin", -r), zmax = pbrt_float(d, "zmax", r);
        double phimax = clampd(pbrt_float(d, "phimax", 360), 0, 360);
        if (!(r > 0 && r < 1e7))
            return pm_error_set(err, PM_ERR_INVALID, "", "%s:%d: Shape \"sphere\": radius must be in (0, 1e7)", d->file, d->line);
        zmin = clampd(zmin, -r, r), zmax = clampd(zmax, -r, r);
        int full = zmin <= -r && zmax >= r && phimax >= 360;
        if ((st = pbrt_current_material(c, gs, mat, err)) != PM_OK) return st;
        if (full && s > 0 && !gs->reverse && !textured(c, mat)) {
            double ctr[3];
            pbrt_xform_point(&w, o, ctr);
            json_array_append_new(c->shapes, json_pack("{s:s,s:[f,f,f],s:f,s:s}", "type", "sphere", "center", ctr[0],
                                                       ctr[1], ctr[2], "radius", r * s, "material", mat));
            goto analytic;
        }
        double prm[3] = {r, acos(clampd(zmax / r, -1, 1)), acos(clampd(zmin / r, -1, 1))};
        if (revolve(&m, sphere_profile, prm, phimax * M_PI / 180, SPHERE_U, SPHERE_V, 1) != 0)
            return pm_error_set(err, PM_ERR_NOMEM, "", "out of memory");
    } else if (!strcmp(type, "disk")) {
        double h = pbrt_float(d, "height", 0), r = pbrt_float(d, "radius", 1), ri = pbrt_float(d, "innerradius", 0);
        double phimax = clampd(pbrt_float(d, "phimax", 360), 0, 360);
        if (!(r > 0 && r < 1e7) || !(ri >= 0 && ri < r))
            return pm_error_set(err, PM_ERR_INVALID, "", "%s:%d: Shape \"disk\": need 0 <= innerradius < radius < 1e7", d->file, d->line);
        if ((st = pbrt_current_material(c, gs, mat, err)) != PM_OK) return st;
        if (ri == 0 && phimax >= 360 && s > 0 && !textured(c, mat)) {
            double p[3] = {0, 0, h}, ctr[3], nz[3] = {0, 0, 1}, n[3];
            pbrt_mat4 inv;
            pbrt_xform_point(&w, p, ctr);
            pbrt_mat_inverse(&w, &inv);
            for (int k = 0; k < 3; k++) n[k] = (gs->reverse ? -1 : 1) * (inv.m[0][k] * nz[0] + inv.m[1][k] * nz[1] + inv.m[2][k] * nz[2]);
            json_array_append_new(c->shapes, json_pack("{s:s,s:[f,f,f],s:[f,f,f],s:f,s:s}", "type", "disk", "center", ctr[0],
                                                       ctr[1], ctr[2], "normal", n[0], n[1], n[2], "radius", r * s, "material", mat));
            goto analytic;
        }
        double prm[3] = {r, ri, h};
        if (revolve(&m, disk_profile, prm, phimax * M_PI / 180, RING, 1, 1) != 0)
            return pm_error_set(err, PM_ERR_NOMEM, "", "out of memory");
    } else if (!strcmp(type, "cylinder")) {
        double r = pbrt_float(d, "radius", 1), z0 = pbrt_float(d, "zmin", -1), z1 = pbrt_float(d, "zmax", 1);
        double phimax = clampd(pbrt_float(d, "phimax", 360), 0, 360);
        if (!(r > 0 && r < 1e7) || !(fabs(z1 - z0) > 0) || !(fabs(z0) < 1e7 && fabs(z1) < 1e7))
            return pm_error_set(err, PM_ERR_INVALID, "", "%s:%d: Shape \"cylinder\": need radius in (0, 1e7) and zmin != zmax", d->file, d->line);
        if ((st = pbrt_current_material(c, gs, mat, err)) != PM_OK) return st;
        if (phimax >= 360 && s > 0 && !gs->reverse && !textured(c, mat)) {
            double a[3] = {0, 0, z0}, b[3] = {0, 0, z1}, p0[3], p1[3];
            pbrt_xform_point(&w, a, p0);
            pbrt_xform_point(&w, b, p1);
            json_array_append_new(c->shapes, json_pack("{s:s,s:[f,f,f],s:[f,f,f],s:f,s:b,s:s}", "type", "cylinder", "p0", p0[0],
                                                       p0[1], p0[2], "p1", p1[0], p1[1], p1[2], "radius", r * s, "capped", 0,
                                                       "material", mat));
            goto analytic;
        }
        double prm[3] = {r, z0, z1};
        if (revolve(&m, cylinder_profile, prm, phimax * M_PI / 180, RING, 1, 0) != 0)
            return pm_error_set(err, PM_ERR_NOMEM, "", "out of memory");
    } else {
        pbrt_note(c, d, "Shape \"%s\" is not supported: skipped", type);
        for (int i = 0; i < d->nparams; i++) d->params[i].used = 1;
        return PM_OK;
    }
    if (st == PM_OK) st = emit_mesh(c, d, gs, &m, err);
    pm_tri_mesh_free(&m);
    if (st == PM_OK) pbrt_note_unused(c, d, "Shape");
    return st;
analytic:
    pbrt_note_unused(c, d, "Shape");
    return PM_OK;
}
