/* csg_intersect.c — a ray against a flattened CSG tree (pm_csg_hit): intersected with every
 * leaf along the whole line (each closed convex primitive gives at most one interval [t0, t1]
 * with outward normals at both ends); the intervals are combined bottom-up by union /
 * intersection / difference (a sweep over the sorted boundaries; a subtracted solid's
 * boundaries get their normals flipped), and the first boundary after tmin is the hit, so rays
 * starting inside or outside work alike. The interval lists live on the stack (at most
 * PM_MAX_CSG_LEAVES intervals per level, depth at most PM_MAX_CSG_DEPTH): nothing is
 * allocated per ray. */
#include <float.h>
#include <math.h>
#include <string.h>

#include "csg_internal.h"
#include "pm_limits.h"
#include "shapes.h"

typedef struct {
    double t0, t1;
    float n0[3], n1[3];  /* outward (world) normals at entry and exit */
} csg_iv;

typedef struct {
    int n;
    csg_iv v[PM_MAX_CSG_LEAVES];
} csg_list;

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
