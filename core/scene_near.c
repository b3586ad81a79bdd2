/* scene_near.c — the primitives near a surface point (one Embree point query) and the ray
 * questions provable from them without tracing (pm_scene_near.h). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "pm_scene_near.h"
#include "scene_internal.h"
#include "shapes/shapes.h"

static inline double dmin(double a, double b) { return a < b ? a : b; }
static inline double dmax(double a, double b) { return a > b ? a : b; }
static double dot3(const double *a, const double *b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
static void sub3(double *r, const double *a, const double *b)
{
    for (int k = 0; k < 3; k++) r[k] = a[k] - b[k];
}
static void cross3(double *r, const double *a, const double *b)
{
    r[0] = a[1] * b[2] - a[2] * b[1];
    r[1] = a[2] * b[0] - a[0] * b[2];
    r[2] = a[0] * b[1] - a[1] * b[0];
}
static double box_dist(const double *x, const double *lo, const double *hi)
{
    double d2 = 0.0;
    for (int k = 0; k < 3; k++) {
        double e = x[k] < lo[k] ? lo[k] - x[k] : x[k] > hi[k] ? x[k] - hi[k] : 0.0;
        d2 += e * e;
    }
    return sqrt(d2);
}

static double sphere_dist(const double *x, const pm_near_prim *np)
{
    double d[3] = {x[0] - np->v[0][0], x[1] - np->v[0][1], x[2] - np->v[0][2]};
    return dmax(0.0, sqrt(dot3(d, d)) - np->radius);
}

/* The lower bound of primitive (geom, prim)'s distance to x, and its bounds (cheap: most of
 * what a query meets lies beyond its radius). */
static double prim_bounds(const pm_scene *s, unsigned geom, unsigned prim, const double *x, double *lo, double *hi)
{
    const pm_shape *sh = &s->shapes[geom];
    if (sh->p) {
        const uint32_t *ix = sh->idx + 3 * (size_t)prim;
        float3 a = sh->p[ix[0]], b = sh->p[ix[1]], c = sh->p[ix[2]];
        lo[0] = dmin(a.x, dmin(b.x, c.x)), hi[0] = dmax(a.x, dmax(b.x, c.x));
        lo[1] = dmin(a.y, dmin(b.y, c.y)), hi[1] = dmax(a.y, dmax(b.y, c.y));
        lo[2] = dmin(a.z, dmin(b.z, c.z)), hi[2] = dmax(a.z, dmax(b.z, c.z));
        return box_dist(x, lo, hi);
    }
    if (sh->type == PM_SHAPE_SPHERE) {
        double d[3];
        for (int k = 0; k < 3; k++) lo[k] = sh->center[k] - sh->radius, hi[k] = sh->center[k] + sh->radius;
        sub3(d, x, sh->center);
        return dmax(0.0, sqrt(dot3(d, d)) - sh->radius);
    }
    pm_shape_bounds(sh, lo, hi);
    return box_dist(x, lo, hi);
}

/* The rest of np (bounds and lb are set) from the scene's shape geom, primitive prim. */
static void near_prim(const pm_scene *s, unsigned geom, unsigned prim, pm_near_prim *np)
{
    const pm_shape *sh = &s->shapes[geom];
    np->geom = geom;
    np->prim = prim;
    if (sh->p) {
        const uint32_t *ix = sh->idx + 3 * (size_t)prim;
        for (int i = 0; i < 3; i++) {
            float3 p = sh->p[ix[i]];
            np->v[i][0] = p.x, np->v[i][1] = p.y, np->v[i][2] = p.z;
        }
        double e1[3], e2[3], c[3];
        sub3(e1, np->v[1], np->v[0]);
        sub3(e2, np->v[2], np->v[0]);
        cross3(c, e1, e2);
        double l = sqrt(dot3(c, c)), scale = dot3(e1, e1) + dot3(e2, e2);
        if (!(l > 1e-12 * scale) || !(l > 0.0)) {
            np->kind = 2; /* degenerate: its box only */
            return;
        }
        np->kind = 0;
        for (int k = 0; k < 3; k++) np->nrm[k] = c[k] / l;
        np->off = dot3(np->nrm, np->v[0]);
        for (int i = 0; i < 3; i++) {
            const double *a = np->v[i], *b = np->v[(i + 1) % 3], *o = np->v[(i + 2) % 3];
            double ab[3], e[3], ao[3];
            sub3(ab, b, a);
            cross3(e, ab, np->nrm);
            double el = sqrt(dot3(e, e));
            for (int k = 0; k < 3; k++) e[k] /= el;
            sub3(ao, o, a);
            if (dot3(e, ao) > 0.0)
                for (int k = 0; k < 3; k++) e[k] = -e[k];
            memcpy(np->edge[i], e, sizeof e);
            np->eoff[i] = dot3(e, a);
        }
    } else if (sh->type == PM_SHAPE_SPHERE) {
        np->kind = 1;
        np->radius = sh->radius;
        for (int k = 0; k < 3; k++) np->v[0][k] = sh->center[k];
    } else {
        np->kind = 2;
    }
}

/* How high np reaches above the plane through x with normal n (an upper bound). */
static double prim_top(const pm_near_prim *np, const double *x, const double *n)
{
    double top = -INFINITY, d[3];
    if (np->kind == 0) {
        for (int i = 0; i < 3; i++) {
            sub3(d, np->v[i], x);
            top = dmax(top, dot3(d, n));
        }
        return top;
    }
    if (np->kind == 1) {
        sub3(d, np->v[0], x);
        return dot3(d, n) + np->radius;
    }
    for (int c = 0; c < 8; c++) {
        double p[3] = {c & 1 ? np->hi[0] : np->lo[0], c & 2 ? np->hi[1] : np->lo[1], c & 4 ? np->hi[2] : np->lo[2]};
        sub3(d, p, x);
        top = dmax(top, dot3(d, n));
    }
    return top;
}

/* Lists (geom, prim) (from the table when tp, else built into the query's store) if it comes
 * within q->complete; returns whether q->complete shrank (the list was full). */
static bool near_add(const pm_scene *s, pm_scene_near *q, unsigned geom, unsigned prim, const pm_near_prim *tp)
{
    double lo[3], hi[3], lb;
    if (tp) {
        lb = tp->kind == 1 ? sphere_dist(q->x, tp) : box_dist(q->x, tp->lo, tp->hi);
    } else {
        lb = prim_bounds(s, geom, prim, q->x, lo, hi);
    }
    if (!(lb < q->complete)) return false;
    if (!tp)
        for (int i = 0; i < q->count; i++)
            if (q->prim[i]->geom == geom && q->prim[i]->prim == prim) return false;
    int slot = q->count;
    double dropped = INFINITY;
    if (q->count < PM_NEAR_MAX) {
        q->count++;
    } else {
        int far = 0;
        for (int i = 1; i < q->count; i++)
            if (q->lb[i] > q->lb[far]) far = i;
        if (lb < q->lb[far]) dropped = q->lb[far], slot = far;
        else dropped = lb, slot = -1;
    }
    if (slot >= 0) {
        q->lb[slot] = lb;
        if (tp) {
            q->prim[slot] = tp;
        } else {
            pm_near_prim *np = &q->store[slot];
            memcpy(np->lo, lo, sizeof lo);
            memcpy(np->hi, hi, sizeof hi);
            near_prim(s, geom, prim, np);
            q->prim[slot] = np;
        }
    }
    if (!(dropped < q->complete)) return false;
    /* the float radius Embree culls with, not above the distance of what was left out */
    float r = (float)dropped;
    if ((double)r > dropped) r = nextafterf(r, 0.0f);
    q->complete = r;
    if (q->complete < q->min_useful) q->complete = 0.0;
    return true;
}

/* The scene's small shapes' primitives prepared once, and the bounds of every shape. */
typedef struct {
    double lo[3], hi[3];
    int first, count;            /* its primitives in the table; count < 0: a large mesh, bounds only */
} near_shape;

struct pm_scene_near_table {
    int nshapes, n;
    near_shape *shape;
    pm_near_prim prim[];
};

pm_scene_near_table *pm_scene_near_table_build(const pm_scene *s)
{
    int total = 0;
    for (int i = 0; i < s->nshapes; i++) {
        int np = s->shapes[i].p ? (int)s->shapes[i].ntris : 1;
        if (np <= PM_NEAR_SHAPE) total += np;
    }
    if (total > PM_NEAR_SCAN) return NULL;
    pm_scene_near_table *t = calloc(1, sizeof *t + (size_t)(total > 0 ? total : 1) * sizeof(pm_near_prim));
    if (!t) return NULL;
    t->shape = calloc((size_t)(s->nshapes > 0 ? s->nshapes : 1), sizeof *t->shape);
    if (!t->shape) {
        free(t);
        return NULL;
    }
    t->nshapes = s->nshapes;
    double x[3] = {0, 0, 0};
    for (int i = 0; i < s->nshapes; i++) {
        const pm_shape *sh = &s->shapes[i];
        near_shape *ns = &t->shape[i];
        int np = sh->p ? (int)sh->ntris : 1;
        for (int k = 0; k < 3; k++) ns->lo[k] = INFINITY, ns->hi[k] = -INFINITY;
        if (np > PM_NEAR_SHAPE) {
            ns->count = -1;
            for (uint32_t v = 0; v < sh->nverts; v++) {
                double c[3] = {sh->p[v].x, sh->p[v].y, sh->p[v].z};
                for (int k = 0; k < 3; k++) ns->lo[k] = dmin(ns->lo[k], c[k]), ns->hi[k] = dmax(ns->hi[k], c[k]);
            }
            continue;
        }
        ns->first = t->n;
        ns->count = np;
        for (int j = 0; j < np; j++) {
            pm_near_prim *p = &t->prim[t->n++];
            prim_bounds(s, (unsigned)i, (unsigned)j, x, p->lo, p->hi);
            near_prim(s, (unsigned)i, (unsigned)j, p);
            for (int k = 0; k < 3; k++) ns->lo[k] = dmin(ns->lo[k], p->lo[k]), ns->hi[k] = dmax(ns->hi[k], p->hi[k]);
        }
    }
    return t;
}

bool pm_scene_near_table_small(const pm_scene_near_table *t, int shape)
{
    return t && shape >= 0 && shape < t->nshapes && t->shape[shape].count >= 0;
}

size_t pm_scene_near_table_bytes(const pm_scene_near_table *t)
{
    if (!t) return 0;
    return sizeof *t + (size_t)(t->n > 0 ? t->n : 1) * sizeof(pm_near_prim) + (size_t)(t->nshapes > 0 ? t->nshapes : 1) * sizeof(near_shape);
}

void pm_scene_near_table_free(pm_scene_near_table *t)
{
    if (t) free(t->shape);
    free(t);
}

typedef struct {
    const pm_scene *s;
    pm_scene_near *q;
} collect_ctx;

static bool collect_cb(struct RTCPointQueryFunctionArguments *a)
{
    collect_ctx *c = a->userPtr;
    pm_scene_near *q = c->q;
    if (!(q->complete > 0.0)) return false;
    if (a->geomID >= (unsigned)c->s->nshapes) { /* unknown geometry: nothing provable */
        q->complete = 0.0;
        a->query->radius = 0.0f;
        return true;
    }
    if (!near_add(c->s, q, a->geomID, a->primID, NULL)) return false;
    a->query->radius = (float)q->complete;
    return true;
}

void pm_scene_near_collect(const pm_scene *s, const pm_scene_near_table *t, float3 x, float3 n, float radius,
                           float min_useful, pm_scene_near *q)
{
    q->x[0] = x.x, q->x[1] = x.y, q->x[2] = x.z;
    q->n[0] = n.x, q->n[1] = n.y, q->n[2] = n.z;
    q->eps = pm_scene_eps(s, x);
    q->count = 0;
    q->min_useful = min_useful;
    q->flat = false;
    q->complete = radius > 0.0f && isfinite(radius) && radius >= min_useful ? radius : 0.0;
    if (!(q->complete > 0.0)) return;
    if (t) {
        for (int i = 0; i < t->nshapes && q->complete > 0.0; i++) {
            const near_shape *ns = &t->shape[i];
            double lb = box_dist(q->x, ns->lo, ns->hi);
            if (!(lb < q->complete)) continue;
            if (ns->count < 0) { /* a large mesh comes this near: the list is complete only short of it */
                q->complete = lb;
                if (q->complete < q->min_useful) q->complete = 0.0;
                continue;
            }
            for (int j = 0; j < ns->count && q->complete > 0.0; j++) near_add(s, q, 0, 0, &t->prim[ns->first + j]);
        }
    } else {
        struct RTCPointQuery pq;
        pq.x = x.x, pq.y = x.y, pq.z = x.z;
        pq.time = 0.0f;
        pq.radius = radius;
        struct RTCPointQueryContext pc;
        rtcInitPointQueryContext(&pc);
        collect_ctx c = {s, q};
        rtcPointQuery(s->rtc, &pq, &pc, collect_cb, &c);
    }
    if (!(q->complete > 0.0)) return;
    double lim = q->complete * (1.0 - 1e-6) - PM_NEAR_MARGIN * q->eps;
    q->lim2 = lim > 0.0 ? lim * lim : 0.0;
    /* nothing listed reaches PM_NEAR_FLAT eps above the plane of x and n: a segment higher than
     * that all along, inside the ball, misses (the tangent and upward probes on a large flat
     * surface) */
    q->flat = true;
    for (int i = 0; i < q->count && q->flat; i++) q->flat = prim_top(q->prim[i], q->x, q->n) <= PM_NEAR_FLAT * q->eps;
}

/* Is segment p0 p1 apart from np by more than m? */
static bool separated(const pm_near_prim *np, const double *p0, const double *p1, double m)
{
    for (int k = 0; k < 3; k++)
        if (dmax(p0[k], p1[k]) < np->lo[k] - m || dmin(p0[k], p1[k]) > np->hi[k] + m) return true;
    if (np->kind == 0) {
        double s0 = dot3(np->nrm, p0) - np->off, s1 = dot3(np->nrm, p1) - np->off;
        if ((s0 > m && s1 > m) || (s0 < -m && s1 < -m)) return true;
        for (int i = 0; i < 3; i++)
            if (dot3(np->edge[i], p0) - np->eoff[i] > m && dot3(np->edge[i], p1) - np->eoff[i] > m) return true;
        return false;
    }
    if (np->kind == 1) {
        double d[3], w[3];
        sub3(d, p1, p0);
        sub3(w, np->v[0], p0);
        double dd = dot3(d, d), u = dd > 0.0 ? dot3(w, d) / dd : 0.0;
        u = u < 0.0 ? 0.0 : u > 1.0 ? 1.0 : u;
        double c[3];
        for (int k = 0; k < 3; k++) c[k] = p0[k] + u * d[k] - np->v[0][k];
        return sqrt(dot3(c, c)) > np->radius + m;
    }
    return false;
}

/* The segment's ends in double, if both lie inside the ball where the list is complete. */
static inline bool segment(const pm_scene_near *q, float3 o, float3 d, float tmax, double *p0, double *p1, double *dd)
{
    if (!(q->complete > 0.0) || !(tmax > 0.0f) || !(tmax < INFINITY)) return false;
    double t = tmax;
    p0[0] = o.x, p0[1] = o.y, p0[2] = o.z;
    dd[0] = d.x, dd[1] = d.y, dd[2] = d.z;
    p1[0] = p0[0] + t * dd[0], p1[1] = p0[1] + t * dd[1], p1[2] = p0[2] + t * dd[2];
    double a0 = p0[0] - q->x[0], a1 = p0[1] - q->x[1], a2 = p0[2] - q->x[2];
    double b0 = p1[0] - q->x[0], b1 = p1[1] - q->x[1], b2 = p1[2] - q->x[2];
    return a0 * a0 + a1 * a1 + a2 * a2 < q->lim2 && b0 * b0 + b1 * b1 + b2 * b2 < q->lim2;
}

bool pm_scene_near_misses(const pm_scene_near *q, float3 o, float3 d, float tmax)
{
    double p0[3], p1[3], dd[3];
    if (!segment(q, o, d, tmax, p0, p1, dd)) return false;
    double m = PM_NEAR_MARGIN * q->eps;
    if (q->flat) {
        double h0 = (p0[0] - q->x[0]) * q->n[0] + (p0[1] - q->x[1]) * q->n[1] + (p0[2] - q->x[2]) * q->n[2];
        double h1 = (p1[0] - q->x[0]) * q->n[0] + (p1[1] - q->x[1]) * q->n[1] + (p1[2] - q->x[2]) * q->n[2];
        if (dmin(h0, h1) > (PM_NEAR_FLAT + PM_NEAR_MARGIN) * q->eps) return true;
    }
    for (int i = 0; i < q->count; i++)
        if (!separated(q->prim[i], p0, p1, m)) return false;
    return true;
}

/* Where the line p0 + t d crosses triangle np's plane, if np faces d. */
static bool facing_crossing(const pm_near_prim *np, const double *p0, const double *dd, double dl, double *t)
{
    if (np->kind != 0) return false;
    double c = dot3(np->nrm, dd);
    if (!(fabs(c) >= PM_NEAR_FACING * dl)) return false;
    *t = (np->off - dot3(np->nrm, p0)) / c;
    return true;
}

bool pm_scene_near_hits_facing(const pm_scene_near *q, float3 o, float3 d, float tmax, float *t, float3 *ng)
{
    double p0[3], p1[3], dd[3];
    if (!segment(q, o, d, tmax, p0, p1, dd)) return false;
    double m = PM_NEAR_MARGIN * q->eps, dl = sqrt(dot3(dd, dd)), mt = m / dl, inside = PM_NEAR_INSIDE * q->eps;
    int hit = -1;
    double th = 0.0;
    /* the nearest crossing inside its triangle; whatever else the segment may meet must be a
     * facing triangle crossed inside (0, tmax) too */
    for (int i = 0; i < q->count; i++) {
        const pm_near_prim *np = q->prim[i];
        bool apart = false;
        for (int k = 0; k < 3 && !apart; k++)
            apart = dmax(p0[k], p1[k]) < np->lo[k] - m || dmin(p0[k], p1[k]) > np->hi[k] + m;
        if (apart) continue;
        double tc;
        if (facing_crossing(np, p0, dd, dl, &tc) && tc > mt && tc < (double)tmax - mt) {
            if (hit >= 0 && tc >= th) continue;
            double c[3];
            for (int k = 0; k < 3; k++) c[k] = p0[k] + tc * dd[k];
            bool in = true;
            for (int e = 0; e < 3 && in; e++) in = dot3(np->edge[e], c) - np->eoff[e] <= -inside;
            if (in) hit = i, th = tc;
            continue;
        }
        if (!separated(np, p0, p1, m)) return false;
    }
    if (hit < 0) return false;
    const pm_near_prim *np = q->prim[hit];
    *t = (float)th;
    *ng = f3((float)np->nrm[0], (float)np->nrm[1], (float)np->nrm[2]);
    return true;
}

bool pm_scene_near_table_misses(const pm_scene_near_table *t, const pm_scene *s, float3 o, float3 d, float tmax)
{
    if (!t || t->nshapes != s->nshapes || !(tmax > 0.0f) || !(tmax < INFINITY)) return false;
    double p0[3] = {o.x, o.y, o.z}, p1[3], lo[3], hi[3], tt = tmax;
    p1[0] = p0[0] + tt * d.x, p1[1] = p0[1] + tt * d.y, p1[2] = p0[2] + tt * d.z;
    float3 e = f3((float)p1[0], (float)p1[1], (float)p1[2]);
    double m = PM_NEAR_MARGIN * dmax(pm_scene_eps(s, o), pm_scene_eps(s, e));
    for (int k = 0; k < 3; k++) lo[k] = dmin(p0[k], p1[k]) - m, hi[k] = dmax(p0[k], p1[k]) + m;
    for (int i = 0; i < t->nshapes; i++) {
        const near_shape *ns = &t->shape[i];
        bool apart = false;
        for (int k = 0; k < 3 && !apart; k++) apart = hi[k] < ns->lo[k] || lo[k] > ns->hi[k];
        if (apart) continue;
        if (ns->count < 0) return false; /* a large mesh's box: not decided here */
        for (int j = 0; j < ns->count; j++)
            if (!separated(&t->prim[ns->first + j], p0, p1, m)) return false;
    }
    return true;
}
