/* csg.c — constructive solid geometry for the scene build: flattens a pm_csg_node tree into
 * an array (each leaf with its world-to-canonical affine map in double precision, the
 * operations with their operand indices), with the world bounds and surface area. Rays are
 * intersected with it in csg_intersect.c. Owns struct pm_csg_built. */
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "csg_internal.h"
#include "pm_limits.h"
#include "shapes.h"

typedef struct { double m[3][4]; } daff; /* p' = M p + t, row-major, t in column 3 */

/* ---- double-precision affine maps ---- */

static daff aff_identity(void)
{
    daff a = {{{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}}};
    return a;
}

static daff aff_mul(const daff *a, const daff *b) /* apply b first */
{
    daff r;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 4; j++) {
            double v = a->m[i][0] * b->m[0][j] + a->m[i][1] * b->m[1][j] + a->m[i][2] * b->m[2][j];
            r.m[i][j] = v + (j == 3 ? a->m[i][3] : 0.0);
        }
    return r;
}

/* Scale, then rotate about x, y, z (degrees), then translate: the shapes' transform order. */
static daff aff_trs(const pm_csg_params *p)
{
    if (!p->has_transform) return aff_identity();
    double d2r = M_PI / 180.0;
    double cx = cos(p->rotate_deg.x * d2r), sx = sin(p->rotate_deg.x * d2r);
    double cy = cos(p->rotate_deg.y * d2r), sy = sin(p->rotate_deg.y * d2r);
    double cz = cos(p->rotate_deg.z * d2r), sz = sin(p->rotate_deg.z * d2r);
    daff S = {{{p->scale.x, 0, 0, 0}, {0, p->scale.y, 0, 0}, {0, 0, p->scale.z, 0}}};
    daff Rx = {{{1, 0, 0, 0}, {0, cx, -sx, 0}, {0, sx, cx, 0}}};
    daff Ry = {{{cy, 0, sy, 0}, {0, 1, 0, 0}, {-sy, 0, cy, 0}}};
    daff Rz = {{{cz, -sz, 0, 0}, {sz, cz, 0, 0}, {0, 0, 1, 0}}};
    daff T = {{{1, 0, 0, p->translate.x}, {0, 1, 0, p->translate.y}, {0, 0, 1, p->translate.z}}};
    daff r = aff_mul(&Rx, &S);
    r = aff_mul(&Ry, &r);
    r = aff_mul(&Rz, &r);
    return aff_mul(&T, &r);
}

static double aff_det(const daff *a)
{
    const double(*m)[4] = a->m;
    return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
           m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
}

static bool aff_inverse(const daff *a, daff *out)
{
    const double(*m)[4] = a->m;
    double det = aff_det(a);
    if (!(fabs(det) > 1e-300) || !isfinite(det)) return false;
    double id = 1.0 / det;
    double r[3][3];
    r[0][0] = (m[1][1] * m[2][2] - m[1][2] * m[2][1]) * id;
    r[0][1] = (m[0][2] * m[2][1] - m[0][1] * m[2][2]) * id;
    r[0][2] = (m[0][1] * m[1][2] - m[0][2] * m[1][1]) * id;
    r[1][0] = (m[1][2] * m[2][0] - m[1][0] * m[2][2]) * id;
    r[1][1] = (m[0][0] * m[2][2] - m[0][2] * m[2][0]) * id;
    r[1][2] = (m[0][2] * m[1][0] - m[0][0] * m[1][2]) * id;
    r[2][0] = (m[1][0] * m[2][1] - m[1][1] * m[2][0]) * id;
    r[2][1] = (m[0][1] * m[2][0] - m[0][0] * m[2][1]) * id;
    r[2][2] = (m[0][0] * m[1][1] - m[0][1] * m[1][0]) * id;
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 3; j++) out->m[i][j] = r[i][j];
        out->m[i][3] = -(r[i][0] * m[0][3] + r[i][1] * m[1][3] + r[i][2] * m[2][3]);
    }
    return true;
}

static void aff_point(const daff *a, const double p[3], double out[3])
{
    for (int i = 0; i < 3; i++) out[i] = a->m[i][0] * p[0] + a->m[i][1] * p[1] + a->m[i][2] * p[2] + a->m[i][3];
}

/* ---- building ---- */

typedef struct {
    csg_node *nodes;
    int n, cap;
    double area;
} build_ctx;

static void box_union(double lo[3], double hi[3], const double a[3], const double b[3])
{
    for (int k = 0; k < 3; k++) {
        lo[k] = fmin(lo[k], a[k]);
        hi[k] = fmax(hi[k], b[k]);
    }
}

/* The canonical frame of a leaf (world-from-canonical before the node transforms), its
 * canonical bounds, and its surface area there. */
static bool leaf_canonical(const pm_csg_node *n, csg_node *c, daff *C, double lo[3], double hi[3], double *area)
{
    const pm_csg_params *p = &n->prm;
    *C = aff_identity();
    switch (n->kind) {
    case PM_CSG_SPHERE:
        c->r0 = p->radius;
        C->m[0][3] = p->center.x;
        C->m[1][3] = p->center.y;
        C->m[2][3] = p->center.z;
        for (int k = 0; k < 3; k++) {
            lo[k] = -c->r0;
            hi[k] = c->r0;
        }
        *area = 4.0 * M_PI * c->r0 * c->r0;
        return c->r0 > 0.0;
    case PM_CSG_BOX: {
        double a[3] = {p->min.x, p->min.y, p->min.z}, b[3] = {p->max.x, p->max.y, p->max.z};
        for (int k = 0; k < 3; k++) {
            c->lo[k] = lo[k] = a[k];
            c->hi[k] = hi[k] = b[k];
            if (!(b[k] > a[k])) return false;
        }
        double e0 = b[0] - a[0], e1 = b[1] - a[1], e2 = b[2] - a[2];
        *area = 2.0 * (e0 * e1 + e1 * e2 + e0 * e2);
        return true;
    }
    case PM_CSG_CYLINDER:
    case PM_CSG_CONE: {
        double ax[3] = {(double)p->p1.x - p->p0.x, (double)p->p1.y - p->p0.y, (double)p->p1.z - p->p0.z};
        double h = sqrt(ax[0] * ax[0] + ax[1] * ax[1] + ax[2] * ax[2]);
        if (!(h > 0.0)) return false;
        for (int k = 0; k < 3; k++) ax[k] /= h;
        /* An orthonormal (s, t, axis) frame in double (Duff et al.). */
        double sign = copysign(1.0, ax[2]), aa = -1.0 / (sign + ax[2]), bb = ax[0] * ax[1] * aa;
        double s[3] = {1.0 + sign * ax[0] * ax[0] * aa, sign * bb, -sign * ax[0]};
        double t[3] = {bb, sign + ax[1] * ax[1] * aa, -ax[1]};
        double o[3] = {p->p0.x, p->p0.y, p->p0.z};
        for (int k = 0; k < 3; k++) {
            C->m[k][0] = s[k];
            C->m[k][1] = t[k];
            C->m[k][2] = ax[k];
            C->m[k][3] = o[k];
        }
        c->h = h;
        c->r0 = p->radius;
        c->r1 = n->kind == PM_CSG_CONE ? p->radius1 : p->radius;
        double rm = fmax(c->r0, c->r1);
        lo[0] = lo[1] = -rm;
        hi[0] = hi[1] = rm;
        lo[2] = 0.0;
        hi[2] = h;
        double slant = sqrt(h * h + (c->r1 - c->r0) * (c->r1 - c->r0));
        *area = M_PI * (c->r0 + c->r1) * slant + M_PI * (c->r0 * c->r0 + c->r1 * c->r1);
        return c->r0 > 0.0 && c->r1 >= 0.0;
    }
    default: return false;
    }
}

/* Flatten node n under the world map W; returns its index or -1. lo/hi get its world bounds. */
static int flatten(build_ctx *b, const pm_csg_node *n, const daff *W, int depth, double lo[3], double hi[3])
{
    if (!n || depth > PM_MAX_CSG_DEPTH || b->n >= b->cap) return -1;
    int idx = b->n++;
    csg_node *c = &b->nodes[idx];
    memset(c, 0, sizeof *c);
    c->kind = n->kind;
    c->a = c->b = -1;
    daff T = aff_trs(&n->prm);
    daff M = aff_mul(W, &T);
    if (pm_csg_is_op(n->kind)) {
        double alo[3], ahi[3], blo[3], bhi[3];
        int ia = flatten(b, n->a, &M, depth + 1, alo, ahi);
        if (ia < 0) return -1;
        int ib = flatten(b, n->b, &M, depth + 1, blo, bhi);
        if (ib < 0) return -1;
        c = &b->nodes[idx];
        c->a = ia;
        c->b = ib;
        for (int k = 0; k < 3; k++) {
            if (n->kind == PM_CSG_UNION) {
                lo[k] = fmin(alo[k], blo[k]);
                hi[k] = fmax(ahi[k], bhi[k]);
            } else if (n->kind == PM_CSG_INTERSECTION) {
                lo[k] = fmax(alo[k], blo[k]);
                hi[k] = fmin(ahi[k], bhi[k]);
            } else {
                lo[k] = alo[k];
                hi[k] = ahi[k];
            }
        }
        return idx;
    }
    daff C, inv;
    double clo[3], chi[3], area = 0.0;
    if (!leaf_canonical(n, c, &C, clo, chi, &area)) return -1;
    daff L = aff_mul(&M, &C);
    if (!aff_inverse(&L, &inv)) return -1;
    memcpy(c->inv, inv.m, sizeof c->inv);
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) c->nrm[i][j] = inv.m[j][i];
    /* Area scales by |det|^(2/3) under a uniform scale; an estimate otherwise. */
    b->area += area * pow(fabs(aff_det(&L)), 2.0 / 3.0);
    for (int k = 0; k < 3; k++) {
        lo[k] = DBL_MAX;
        hi[k] = -DBL_MAX;
    }
    for (int corner = 0; corner < 8; corner++) {
        double q[3] = {corner & 1 ? chi[0] : clo[0], corner & 2 ? chi[1] : clo[1], corner & 4 ? chi[2] : clo[2]}, w[3];
        aff_point(&L, q, w);
        box_union(lo, hi, w, w);
    }
    return idx;
}

int pm_csg_build(pm_shape *s, const pm_csg_node *root)
{
    int leaves = pm_csg_leaves(root);
    if (!root || leaves > PM_MAX_CSG_LEAVES || pm_csg_depth(root) > PM_MAX_CSG_DEPTH) return -1;
    struct pm_csg_built *c = calloc(1, sizeof *c);
    build_ctx b = {calloc((size_t)(2 * leaves), sizeof(csg_node)), 0, 2 * leaves, 0.0};
    if (!c || !b.nodes) {
        free(c);
        free(b.nodes);
        return -1;
    }
    daff I = aff_identity();
    c->root = flatten(&b, root, &I, 1, c->lo, c->hi);
    c->nodes = b.nodes;
    c->n = b.n;
    if (c->root < 0) {
        pm_csg_release(c);
        return -1;
    }
    /* An empty intersection of bounds: a degenerate box at its centre (no hits anyway). */
    for (int k = 0; k < 3; k++)
        if (c->lo[k] > c->hi[k]) c->lo[k] = c->hi[k] = 0.5 * (c->lo[k] + c->hi[k]);
    s->csg = c;
    s->area = (float)b.area;
    for (int k = 0; k < 3; k++) s->center[k] = 0.5 * (c->lo[k] + c->hi[k]);
    return 0;
}

void pm_csg_release(struct pm_csg_built *c)
{
    if (!c) return;
    free(c->nodes);
    free(c);
}

void pm_csg_bounds(const struct pm_csg_built *c, double lo[3], double hi[3])
{
    memcpy(lo, c->lo, sizeof c->lo);
    memcpy(hi, c->hi, sizeof c->hi);
}
