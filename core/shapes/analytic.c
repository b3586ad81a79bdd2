/* analytic.c — Embree user geometry for the analytic shapes (sphere, disk, cylinder with
 * optional caps, and CSG solids through csg.c). Intersections are solved in double precision relative to the shape's own
 * centre so they stay accurate far from the origin and at any scale. Only single rays are
 * traced (rtcIntersect1/rtcOccluded1), so callbacks handle N == 1. */
#include <float.h>
#include <math.h>

#include "shapes.h"

static void d3_sub(double r[3], const float o[3], const double c[3])
{
    for (int i = 0; i < 3; i++) r[i] = (double)o[i] - c[i];
}
static double d3_dot(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

/* Smallest root of t² + 2bt + c = 0 within (tmin, tmax), numerically stable. */
static bool solve_quadratic(double a, double b, double c, double tmin, double tmax, double *t)
{
    double disc = b * b - a * c;
    if (disc < 0.0 || a == 0.0) return false;
    double sq = sqrt(disc);
    double q = -(b + copysign(sq, b));
    double t0 = q / a, t1 = q != 0.0 ? c / q : t0;
    if (t0 > t1) {
        double tt = t0;
        t0 = t1;
        t1 = tt;
    }
    if (t0 > tmin && t0 < tmax) {
        *t = t0;
        return true;
    }
    if (t1 > tmin && t1 < tmax) {
        *t = t1;
        return true;
    }
    return false;
}

/* Nearest hit of a shape's primitive prim; returns false if none. ng receives the outward normal. */
static bool hit_prim(const pm_shape *s, unsigned prim, const float org[3], const float dir[3], double tmin, double tmax,
                     double *t_out, double ng[3])
{
    double oc[3], d[3] = {dir[0], dir[1], dir[2]};
    switch (s->type) {
    case PM_SHAPE_SPHERE: {
        d3_sub(oc, org, s->center);
        double a = d3_dot(d, d), b = d3_dot(oc, d), c = d3_dot(oc, oc) - s->radius * s->radius;
        double t;
        if (!solve_quadratic(a, b, c, tmin, tmax, &t)) return false;
        for (int i = 0; i < 3; i++) ng[i] = (oc[i] + t * d[i]) / s->radius;
        *t_out = t;
        return true;
    }
    case PM_SHAPE_DISK:
    case PM_SHAPE_CYLINDER: {
        const double *ax = s->axis;
        if (s->type == PM_SHAPE_DISK || prim > 0) {
            /* A disc: the disk shape itself, or a cylinder cap (prim 1 bottom, 2 top). */
            double c[3] = {s->center[0], s->center[1], s->center[2]};
            double sign = 1.0;
            if (s->type == PM_SHAPE_CYLINDER) {
                sign = prim == 1 ? -1.0 : 1.0;
                if (prim == 2)
                    for (int i = 0; i < 3; i++) c[i] += ax[i] * s->height;
            }
            d3_sub(oc, org, c);
            double dn = d3_dot(d, ax);
            if (dn == 0.0) return false;
            double t = -d3_dot(oc, ax) / dn;
            if (!(t > tmin && t < tmax)) return false;
            double q[3], r2 = 0.0;
            for (int i = 0; i < 3; i++) q[i] = oc[i] + t * d[i];
            r2 = d3_dot(q, q);
            if (r2 > s->radius * s->radius) return false;
            for (int i = 0; i < 3; i++) ng[i] = sign * ax[i];
            *t_out = t;
            return true;
        }
        /* Cylinder side: remove the axial component and solve the 2D circle. */
        d3_sub(oc, org, s->center);
        double oa = d3_dot(oc, ax), da = d3_dot(d, ax);
        double op[3], dp[3];
        for (int i = 0; i < 3; i++) {
            op[i] = oc[i] - oa * ax[i];
            dp[i] = d[i] - da * ax[i];
        }
        double a = d3_dot(dp, dp), b = d3_dot(op, dp), c = d3_dot(op, op) - s->radius * s->radius;
        double disc = b * b - a * c;
        if (disc < 0.0 || a == 0.0) return false;
        double sq = sqrt(disc), q = -(b + copysign(sq, b));
        double roots[2] = {q / a, q != 0.0 ? c / q : q / a};
        if (roots[0] > roots[1]) {
            double tt = roots[0];
            roots[0] = roots[1];
            roots[1] = tt;
        }
        for (int k = 0; k < 2; k++) {
            double t = roots[k];
            if (!(t > tmin && t < tmax)) continue;
            double h = oa + t * da;
            if (h < 0.0 || h > s->height) continue;
            for (int i = 0; i < 3; i++) ng[i] = (op[i] + t * dp[i]) / s->radius;
            *t_out = t;
            return true;
        }
        return false;
    }
    case PM_SHAPE_CSG: return pm_csg_hit(s->csg, org, dir, tmin, tmax, t_out, ng);
    default: return false;
    }
}

static void bounds_fn(const struct RTCBoundsFunctionArguments *args)
{
    const pm_shape *s = args->geometryUserPtr;
    struct RTCBounds *b = args->bounds_o;
    double lo[3], hi[3];
    pm_shape_bounds(s, lo, hi);
    /* Pad by a few ulps so the float box contains the double shape. */
    double pad = 1e-6 * (fabs(lo[0]) + fabs(lo[1]) + fabs(lo[2]) + fabs(hi[0]) + fabs(hi[1]) + fabs(hi[2])) + 1e-30;
    b->lower_x = (float)(lo[0] - pad);
    b->lower_y = (float)(lo[1] - pad);
    b->lower_z = (float)(lo[2] - pad);
    b->upper_x = (float)(hi[0] + pad);
    b->upper_y = (float)(hi[1] + pad);
    b->upper_z = (float)(hi[2] + pad);
}

static void intersect_fn(const struct RTCIntersectFunctionNArguments *args)
{
    if (args->N != 1 || !args->valid[0]) return;
    const pm_shape *s = args->geometryUserPtr;
    struct RTCRayHit *rh = (struct RTCRayHit *)args->rayhit;
    struct RTCRay *r = &rh->ray;
    float org[3] = {r->org_x, r->org_y, r->org_z}, dir[3] = {r->dir_x, r->dir_y, r->dir_z};
    double t, ng[3];
    if (!hit_prim(s, args->primID, org, dir, r->tnear, r->tfar, &t, ng)) return;
    r->tfar = (float)t;
    rh->hit.Ng_x = (float)ng[0];
    rh->hit.Ng_y = (float)ng[1];
    rh->hit.Ng_z = (float)ng[2];
    rh->hit.u = 0.0f;
    rh->hit.v = 0.0f;
    rh->hit.primID = args->primID;
    rh->hit.geomID = args->geomID;
    rh->hit.instID[0] = args->context->instID[0];
}

static void occluded_fn(const struct RTCOccludedFunctionNArguments *args)
{
    if (args->N != 1 || !args->valid[0]) return;
    const pm_shape *s = args->geometryUserPtr;
    struct RTCRay *r = (struct RTCRay *)args->ray;
    float org[3] = {r->org_x, r->org_y, r->org_z}, dir[3] = {r->dir_x, r->dir_y, r->dir_z};
    double t, ng[3];
    if (hit_prim(s, args->primID, org, dir, r->tnear, r->tfar, &t, ng)) r->tfar = -INFINITY;
}

void pm_shape_bounds(const pm_shape *s, double lo[3], double hi[3])
{
    if (s->type == PM_SHAPE_CSG) {
        pm_csg_bounds(s->csg, lo, hi);
        return;
    }
    double r = s->radius;
    for (int i = 0; i < 3; i++) {
        lo[i] = s->center[i] - r;
        hi[i] = s->center[i] + r;
    }
    if (s->type == PM_SHAPE_CYLINDER) {
        for (int i = 0; i < 3; i++) {
            double top = s->center[i] + s->axis[i] * s->height;
            lo[i] = fmin(lo[i], top - r);
            hi[i] = fmax(hi[i], top + r);
        }
    }
}

unsigned pm_shape_attach_analytic(RTCDevice dev, RTCScene scene, pm_shape *s)
{
    RTCGeometry g = rtcNewGeometry(dev, RTC_GEOMETRY_TYPE_USER);
    unsigned nprims = (s->type == PM_SHAPE_CYLINDER && s->capped) ? 3 : 1;
    rtcSetGeometryUserPrimitiveCount(g, nprims);
    rtcSetGeometryUserData(g, s);
    rtcSetGeometryBoundsFunction(g, bounds_fn, NULL);
    rtcSetGeometryIntersectFunction(g, intersect_fn);
    rtcSetGeometryOccludedFunction(g, occluded_fn);
    rtcCommitGeometry(g);
    unsigned id = rtcAttachGeometry(scene, g);
    rtcReleaseGeometry(g);
    return id;
}
