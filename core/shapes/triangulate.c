/* triangulate.c — turns scene-description shapes into pm_shape: analytic parameters for
 * spheres, disks and cylinders (CSG trees flattened by csg.c); triangles (with the shape's transform applied) for quads, boxes
 * and meshes. Degenerate triangles are dropped and counted. */
#include <stdlib.h>
#include <string.h>

#include "shapes.h"

static pm_xform desc_xform(const pm_shape_desc *d)
{
    if (!d->prm.has_transform) return pm_xform_identity();
    return pm_xform_trs(d->prm.translate, d->prm.rotate_deg, d->prm.scale);
}

static int alloc_tris(pm_shape *s, uint32_t nverts, uint32_t ntris, bool normals, bool uvs)
{
    s->nverts = nverts;
    s->ntris = ntris;
    s->p = malloc(sizeof(float3) * nverts);
    s->idx = malloc(sizeof(uint32_t) * 3 * (size_t)ntris);
    s->n = normals ? malloc(sizeof(float3) * nverts) : NULL;
    s->uv = uvs ? malloc(sizeof(pm_float2) * nverts) : NULL;
    if (!s->p || !s->idx || (normals && !s->n) || (uvs && !s->uv)) return -1;
    return 0;
}

static void put_quad(pm_shape *s, uint32_t *v, uint32_t *t, float3 o, float3 e1, float3 e2)
{
    uint32_t b = *v;
    s->p[b + 0] = o;
    s->p[b + 1] = f3_add(o, e1);
    s->p[b + 2] = f3_add(f3_add(o, e1), e2);
    s->p[b + 3] = f3_add(o, e2);
    if (s->uv) {
        s->uv[b + 0] = (pm_float2){0, 0};
        s->uv[b + 1] = (pm_float2){1, 0};
        s->uv[b + 2] = (pm_float2){1, 1};
        s->uv[b + 3] = (pm_float2){0, 1};
    }
    uint32_t *ix = s->idx + 3 * (size_t)*t;
    ix[0] = b; ix[1] = b + 1; ix[2] = b + 2;
    ix[3] = b; ix[4] = b + 2; ix[5] = b + 3;
    *v += 4;
    *t += 2;
}

/* Drop zero-area triangles (after the transform); returns how many were dropped. */
static int drop_degenerate(pm_shape *s)
{
    uint32_t w = 0;
    int dropped = 0;
    for (uint32_t i = 0; i < s->ntris; i++) {
        uint32_t *ix = s->idx + 3 * (size_t)i;
        float3 a = s->p[ix[0]], b = s->p[ix[1]], c = s->p[ix[2]];
        float3 cr = f3_cross(f3_sub(b, a), f3_sub(c, a));
        float l = f3_len(cr);
        float scale = fmaxf(f3_len2(f3_sub(b, a)), f3_len2(f3_sub(c, a)));
        if (!(l > 1e-12f * scale) || !isfinite(l)) {
            dropped++;
            continue;
        }
        if (w != i) memcpy(s->idx + 3 * (size_t)w, ix, 3 * sizeof(uint32_t));
        w++;
    }
    s->ntris = w;
    return dropped;
}

static void compute_area(pm_shape *s)
{
    double a = 0.0;
    for (uint32_t i = 0; i < s->ntris; i++) {
        uint32_t *ix = s->idx + 3 * (size_t)i;
        a += 0.5 * f3_len(f3_cross(f3_sub(s->p[ix[1]], s->p[ix[0]]), f3_sub(s->p[ix[2]], s->p[ix[0]])));
    }
    s->area = (float)a;
}

int pm_shape_from_desc(pm_shape *s, const pm_shape_desc *d)
{
    memset(s, 0, sizeof *s);
    s->type = d->type;
    s->material = d->material;
    s->light = d->light;
    pm_xform x = desc_xform(d);
    const pm_shape_params *p = &d->prm;
    switch (d->type) {
    case PM_SHAPE_SPHERE: {
        float3 c = pm_xform_point(&x, p->center);
        float sc = d->prm.has_transform ? fabsf(p->scale.x) : 1.0f; /* proto requires uniform scale */
        s->center[0] = c.x; s->center[1] = c.y; s->center[2] = c.z;
        s->radius = (double)p->radius * sc;
        s->area = (float)(4.0 * M_PI * s->radius * s->radius);
        return 0;
    }
    case PM_SHAPE_DISK: {
        float3 c = pm_xform_point(&x, p->center);
        float3 n = pm_xform_normal(&x, f3_norm(p->normal));
        float sc = d->prm.has_transform ? fabsf(p->scale.x) : 1.0f;
        s->center[0] = c.x; s->center[1] = c.y; s->center[2] = c.z;
        s->axis[0] = n.x; s->axis[1] = n.y; s->axis[2] = n.z;
        s->radius = (double)p->radius * sc;
        s->frame = pm_frame_from_normal(n);
        s->area = (float)(M_PI * s->radius * s->radius);
        return 0;
    }
    case PM_SHAPE_CYLINDER: {
        float3 a = pm_xform_point(&x, p->p0), b = pm_xform_point(&x, p->p1);
        float3 ax = f3_sub(b, a);
        double h = f3_len(ax);
        ax = f3_norm(ax);
        float sc = d->prm.has_transform ? fabsf(p->scale.x) : 1.0f;
        s->center[0] = a.x; s->center[1] = a.y; s->center[2] = a.z;
        s->axis[0] = ax.x; s->axis[1] = ax.y; s->axis[2] = ax.z;
        s->height = h;
        s->radius = (double)p->radius * sc;
        s->capped = p->capped;
        s->frame = pm_frame_from_normal(ax);
        s->area = (float)(2.0 * M_PI * s->radius * h + (p->capped ? 2.0 * M_PI * s->radius * s->radius : 0.0));
        return 0;
    }
    case PM_SHAPE_CSG: return pm_csg_build(s, d->csg); /* the tree's root carries the transform */
    case PM_SHAPE_QUAD: {
        if (alloc_tris(s, 4, 2, false, true)) return -1;
        uint32_t v = 0, t = 0;
        put_quad(s, &v, &t, p->origin, p->edge1, p->edge2);
        break;
    }
    case PM_SHAPE_BOX: {
        if (alloc_tris(s, 24, 12, false, true)) return -1;
        uint32_t v = 0, t = 0;
        float3 lo = p->min, hi = p->max, e = f3_sub(hi, lo);
        float3 ex = f3(e.x, 0, 0), ey = f3(0, e.y, 0), ez = f3(0, 0, e.z);
        put_quad(s, &v, &t, lo, ez, ey);                   /* -x */
        put_quad(s, &v, &t, f3(hi.x, lo.y, lo.z), ey, ez); /* +x */
        put_quad(s, &v, &t, lo, ex, ez);                   /* -y */
        put_quad(s, &v, &t, f3(lo.x, hi.y, lo.z), ez, ex); /* +y */
        put_quad(s, &v, &t, lo, ey, ex);                   /* -z */
        put_quad(s, &v, &t, f3(lo.x, lo.y, hi.z), ex, ey); /* +z */
        break;
    }
    case PM_SHAPE_MESH: {
        const pm_mesh *m = d->mesh;
        if (!m || alloc_tris(s, m->nverts, m->ntris, m->n != NULL, m->uv != NULL)) return -1;
        memcpy(s->idx, m->idx, sizeof(uint32_t) * 3 * (size_t)m->ntris);
        memcpy(s->p, m->p, sizeof(float3) * m->nverts);
        if (m->n) memcpy(s->n, m->n, sizeof(float3) * m->nverts);
        if (m->uv) memcpy(s->uv, m->uv, sizeof(pm_float2) * m->nverts);
        break;
    }
    default: return -1;
    }
    /* Triangle shapes: apply the transform, keeping the front side under mirroring. */
    for (uint32_t i = 0; i < s->nverts; i++) {
        s->p[i] = pm_xform_point(&x, s->p[i]);
        if (s->n) s->n[i] = pm_xform_normal(&x, s->n[i]);
    }
    if (pm_xform_det3(&x) < 0.0f) {
        for (uint32_t i = 0; i < s->ntris; i++) {
            uint32_t tmp = s->idx[3 * i + 1];
            s->idx[3 * i + 1] = s->idx[3 * i + 2];
            s->idx[3 * i + 2] = tmp;
        }
    }
    for (uint32_t i = 0; i < 3 * s->ntris; i++)
        if (s->idx[i] >= s->nverts) return -1;
    int dropped = drop_degenerate(s);
    compute_area(s);
    return dropped;
}

void pm_shape_release(pm_shape *s)
{
    free(s->p);
    free(s->n);
    free(s->uv);
    free(s->idx);
    pm_csg_release(s->csg);
    memset(s, 0, sizeof *s);
}
