/* csg.c — constructive solid geometry for the scene build: flattens a pm_csg_node tree into
 * an array (each leaf with its world-to-canonical affine map in double precision), and
 * intersects a ray with it. A ray is intersected with every leaf along the whole line (each
 * closed convex primitive gives at most one interval [t0, t1] with outward normals at both
 * ends); the intervals are combined bottom-up by union / intersection / difference (a sweep
 * over the sorted boundaries; a subtracted solid's boundaries get their normals flipped), and
 * the first boundary after tmin is the hit, so rays starting inside or outside work alike.
 * The interval lists live on the stack (at most PM_MAX_CSG_LEAVES intervals per level, depth at
 * most PM_MAX_CSG_DEPTH): nothing is allocated per ray. Owns struct pm_csg_built. */
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "pm_csg.h"
#include "pm_limits.h"
#include "shapes.h"

typedef struct { double m[3][4]; } daff; /* p' = M p + t, row-major, t in column 3 */

typedef struct {
    int kind, a, b;      /* pm_csg_kind; operand indices for operations */
    double inv[3][4];    /* leaves: canonical from world */
    double nrm[3][3];    /* leaves: world normal from canonical normal (inverse transpose) */
    double r0, r1, h;    /* sphere: r0; cylinder: r0, h; cone: r0 at z = 0, r1 at z = h */
    double lo[3], hi[3]; /* box, in canonical space */
} csg_node;

struct pm_csg_built {
    int n, root;
    csg_node *nodes;
    double lo[3], hi[3]; /* world bounds */
};

typedef struct {
    double t0, t1;
    float n0[3], n1[3];  /* outward (world) normals at entry and exit */
} csg_iv;

typedef struct {
    int n;
    csg_iv v[PM_MAX_CSG_LEAVES];
} csg_list;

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

/* ---- intersection ---- */

/* A working interval in canonical space (normals not yet mapped to world). */
typedef struct {
    double t0, t1;
    double n0[3], n1[3];
} civ;

static void set3(double d[3], double x, double y, double z)
{
    d[0] = x;
    d[1] = y;
    d[2] = z;
}

/* acc ∩= [x.t0, x.t1], keeping the normals of the boundaries that survive. */
static bool civ_and(civ *acc, const civ *x)
{
    if (x->t0 > acc->t0) {
        acc->t0 = x->t0;
        memcpy(acc->n0, x->n0, sizeof acc->n0);
    }
    if (x->t1 < acc->t1) {
        acc->t1 = x->t1;
        memcpy(acc->n1, x->n1, sizeof acc->n1);
    }
    return acc->t0 < acc->t1;
}

/* The slab lo <= o_k + t d_k <= hi on axis k, with outward normals ±e_k. */
static bool slab(const double o[3], const double d[3], int k, double lo, double hi, civ *out)
{
    out->t0 = -INFINITY;
    out->t1 = INFINITY;
    set3(out->n0, 0, 0, 0);
    set3(out->n1, 0, 0, 0);
    if (d[k] == 0.0) return o[k] >= lo && o[k] <= hi;
    double ta = (lo - o[k]) / d[k], tb = (hi - o[k]) / d[k];
    if (d[k] > 0.0) {
        out->t0 = ta;
        out->t1 = tb;
        out->n0[k] = -1.0;
        out->n1[k] = 1.0;
    } else {
        out->t0 = tb;
        out->t1 = ta;
        out->n0[k] = 1.0;
        out->n1[k] = -1.0;
    }
    return true;
}

/* Roots of A t² + 2B t + C = 0 (disc = B² - AC > 0, A ≠ 0), sorted, numerically stable. */
static void roots(double A, double B, double C, double disc, double *t0, double *t1)
{
    double q = -(B + copysign(sqrt(disc), B));
    double a = q / A, b = q != 0.0 ? C / q : a;
    *t0 = fmin(a, b);
    *t1 = fmax(a, b);
}

/* Side normal of the (truncated) cone / cylinder at parameter t (outward: the gradient). */
static void side_normal(const double o[3], const double d[3], double t, double k, double e, double f, double n[3])
{
    double x = o[0] + t * d[0], y = o[1] + t * d[1], rz = e + f * t;
    set3(n, x, y, -k * rz);
    if (n[0] == 0.0 && n[1] == 0.0 && n[2] == 0.0) set3(n, 0, 0, 1);
}

/* The interval of a leaf along the line o + t d (canonical space). */
static bool leaf_interval(const csg_node *c, const double o[3], const double d[3], civ *out)
{
    switch (c->kind) {
    case PM_CSG_SPHERE: {
        double A = d[0] * d[0] + d[1] * d[1] + d[2] * d[2], B = o[0] * d[0] + o[1] * d[1] + o[2] * d[2];
        double C = o[0] * o[0] + o[1] * o[1] + o[2] * o[2] - c->r0 * c->r0;
        double disc = B * B - A * C;
        if (!(disc > 0.0) || A == 0.0) return false;
        roots(A, B, C, disc, &out->t0, &out->t1);
        for (int k = 0; k < 3; k++) {
            out->n0[k] = o[k] + out->t0 * d[k];
            out->n1[k] = o[k] + out->t1 * d[k];
        }
        return true;
    }
    case PM_CSG_BOX: {
        civ s;
        out->t0 = -INFINITY;
        out->t1 = INFINITY;
        for (int k = 0; k < 3; k++) {
            if (!slab(o, d, k, c->lo[k], c->hi[k], &s) || !civ_and(out, &s)) return false;
        }
        return isfinite(out->t0) && isfinite(out->t1);
    }
    case PM_CSG_CYLINDER:
    case PM_CSG_CONE: {
        /* Side: x² + y² <= (r0 + k z)², as A t² + 2B t + C <= 0 with rz(t) = e + f t. */
        double k = (c->r1 - c->r0) / c->h, e = c->r0 + k * o[2], f = k * d[2];
        double A = d[0] * d[0] + d[1] * d[1] - f * f, B = o[0] * d[0] + o[1] * d[1] - e * f;
        double C = o[0] * o[0] + o[1] * o[1] - e * e;
        civ z;
        if (!slab(o, d, 2, 0.0, c->h, &z)) return false;
        civ pieces[2];
        int np = 0;
        double scale = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        if (fabs(A) <= 1e-12 * scale) {
            /* Linear (parallel to the axis of a cylinder, or to a cone's slant line). */
            civ p = {-INFINITY, INFINITY, {0, 0, 0}, {0, 0, 0}};
            if (B == 0.0) {
                if (C > 0.0) return false;
            } else {
                double ts = -C / (2.0 * B);
                if (B > 0.0) {
                    p.t1 = ts;
                    side_normal(o, d, ts, k, e, f, p.n1);
                } else {
                    p.t0 = ts;
                    side_normal(o, d, ts, k, e, f, p.n0);
                }
            }
            pieces[np++] = p;
        } else {
            double disc = B * B - A * C, t0, t1;
            if (A > 0.0) {
                if (!(disc > 0.0)) return false;
                roots(A, B, C, disc, &t0, &t1);
                civ p = {t0, t1, {0}, {0}};
                side_normal(o, d, t0, k, e, f, p.n0);
                side_normal(o, d, t1, k, e, f, p.n1);
                pieces[np++] = p;
            } else if (!(disc > 0.0)) {
                pieces[np++] = (civ){-INFINITY, INFINITY, {0, 0, 0}, {0, 0, 0}};
            } else {
                /* Both nappes of the double cone: only one lies inside the slab. */
                roots(A, B, C, disc, &t0, &t1);
                civ p = {-INFINITY, t0, {0, 0, 0}, {0}}, q = {t1, INFINITY, {0}, {0, 0, 0}};
                side_normal(o, d, t0, k, e, f, p.n1);
                side_normal(o, d, t1, k, e, f, q.n0);
                pieces[np++] = p;
                pieces[np++] = q;
            }
        }
        bool found = false;
        for (int i = 0; i < np; i++) {
            civ acc = z;
            if (!civ_and(&acc, &pieces[i])) continue;
            if (!found || acc.t1 - acc.t0 > out->t1 - out->t0) *out = acc;
            found = true;
        }
        return found;
    }
    default: return false;
    }
}

static void to_world_normal(const csg_node *c, const double n[3], bool flip, float out[3])
{
    double w[3], l = 0.0;
    for (int i = 0; i < 3; i++) {
        w[i] = c->nrm[i][0] * n[0] + c->nrm[i][1] * n[1] + c->nrm[i][2] * n[2];
        l += w[i] * w[i];
    }
    l = l > 0.0 ? (flip ? -1.0 : 1.0) / sqrt(l) : 0.0;
    for (int i = 0; i < 3; i++) out[i] = (float)(w[i] * l);
}

/* out = a op b, a sweep over both lists' boundaries in order. */
static void combine(int op, const csg_list *A, const csg_list *B, csg_list *out)
{
    int ea = 0, eb = 0, na = 2 * A->n, nb = 2 * B->n;
    bool in_a = false, in_b = false, in = false;
    out->n = 0;
    while (ea < na || eb < nb) {
        double ta = ea < na ? ((ea & 1) ? A->v[ea >> 1].t1 : A->v[ea >> 1].t0) : INFINITY;
        double tb = eb < nb ? ((eb & 1) ? B->v[eb >> 1].t1 : B->v[eb >> 1].t0) : INFINITY;
        const float *n;
        double t;
        bool flip = false;
        if (eb >= nb || (ea < na && ta <= tb)) {
            const csg_iv *v = &A->v[ea >> 1];
            t = ta;
            n = (ea & 1) ? v->n1 : v->n0;
            in_a = !(ea & 1);
            ea++;
        } else {
            const csg_iv *v = &B->v[eb >> 1];
            t = tb;
            n = (eb & 1) ? v->n1 : v->n0;
            in_b = !(eb & 1);
            flip = op == PM_CSG_DIFFERENCE; /* the subtracted solid's surface faces into it */
            eb++;
        }
        bool now = op == PM_CSG_UNION ? (in_a || in_b) : op == PM_CSG_INTERSECTION ? (in_a && in_b) : (in_a && !in_b);
        if (now == in) continue;
        in = now;
        float s = flip ? -1.0f : 1.0f;
        if (now) {
            if (out->n >= PM_MAX_CSG_LEAVES) return; /* cannot happen: intervals <= leaves */
            csg_iv *o = &out->v[out->n];
            o->t0 = t;
            for (int k = 0; k < 3; k++) o->n0[k] = s * n[k];
        } else {
            csg_iv *o = &out->v[out->n];
            o->t1 = t;
            for (int k = 0; k < 3; k++) o->n1[k] = s * n[k];
            if (o->t1 > o->t0) out->n++; /* drop empty intervals (tangent, coincident faces) */
        }
    }
}

static void eval(const struct pm_csg_built *cb, int idx, const double o[3], const double d[3], csg_list *out)
{
    const csg_node *c = &cb->nodes[idx];
    out->n = 0;
    if (!pm_csg_is_op((pm_csg_kind)c->kind)) {
        double oc[3], dc[3];
        for (int i = 0; i < 3; i++) {
            oc[i] = c->inv[i][0] * o[0] + c->inv[i][1] * o[1] + c->inv[i][2] * o[2] + c->inv[i][3];
            dc[i] = c->inv[i][0] * d[0] + c->inv[i][1] * d[1] + c->inv[i][2] * d[2];
        }
        civ iv;
        if (!leaf_interval(c, oc, dc, &iv) || !(iv.t1 > iv.t0)) return;
        out->v[0].t0 = iv.t0;
        out->v[0].t1 = iv.t1;
        to_world_normal(c, iv.n0, false, out->v[0].n0);
        to_world_normal(c, iv.n1, false, out->v[0].n1);
        out->n = 1;
        return;
    }
    eval(cb, c->a, o, d, out);
    if (out->n == 0 && c->kind != PM_CSG_UNION) return; /* ∅ ∩ b = ∅ - b = ∅ */
    csg_list b, r;
    eval(cb, c->b, o, d, &b);
    if (b.n == 0) {
        if (c->kind == PM_CSG_INTERSECTION) out->n = 0;
        return;
    }
    combine(c->kind, out, &b, &r);
    out->n = r.n;
    memcpy(out->v, r.v, sizeof(csg_iv) * (size_t)r.n);
}

bool pm_csg_hit(const struct pm_csg_built *cb, const float org[3], const float dir[3], double tmin, double tmax,
                double *t_out, double ng[3])
{
    double o[3] = {org[0], org[1], org[2]}, d[3] = {dir[0], dir[1], dir[2]};
    csg_list l;
    eval(cb, cb->root, o, d, &l);
    for (int i = 0; i < l.n; i++) {
        const csg_iv *v = &l.v[i];
        double t;
        const float *n;
        if (v->t0 > tmin) {
            t = v->t0;
            n = v->n0;
        } else if (v->t1 > tmin) {
            t = v->t1;
            n = v->n1;
        } else {
            continue;
        }
        if (!(t < tmax)) return false;
        *t_out = t;
        for (int k = 0; k < 3; k++) ng[k] = n[k];
        return true;
    }
    return false;
}
