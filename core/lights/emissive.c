/* emissive.c — a shape whose material emits (pm_material.emission) as a light: uniform
 * radiance on the shape's front side (the side of hit.ng). Point sampling is uniform by area
 * (triangles chosen by a distribution over their areas; disks and cylinders sampled directly;
 * spheres by the cone they subtend, as the sphere light does) converted to solid angle;
 * emission is a uniform point and a cosine-weighted direction. The shape keeps its material,
 * so it still reflects. */
#include <stdlib.h>

#include "light_util.h"

extern const pm_light_ops pm_emissive_light_ops; /* lights.def */

int pm_emissive_light_init(pm_light *l, const pm_scene *s, int si, rgb em)
{
    const pm_shape *sh = &s->shapes[si];
    l->type = PM_LIGHT_EMISSIVE;
    l->ops = &pm_emissive_light_ops;
    l->shape = si;
    l->sh = sh;
    l->emission = em;
    l->area = sh->area;
    if (sh->p) {
        float *w = malloc(sizeof(float) * (sh->ntris ? sh->ntris : 1));
        if (!w) return -1;
        for (uint32_t i = 0; i < sh->ntris; i++) {
            const uint32_t *ix = sh->idx + 3 * (size_t)i;
            w[i] = 0.5f * f3_len(f3_cross(f3_sub(sh->p[ix[1]], sh->p[ix[0]]), f3_sub(sh->p[ix[2]], sh->p[ix[0]])));
        }
        int r = pm_distrib1d_init(&l->tris, w, (int)sh->ntris);
        free(w);
        if (r != 0) return -1;
        l->area = (float)l->tris.total; /* exactly the normaliser of the sampling pmf */
    }
    return 0;
}

static float3 d3f(const double v[3]) { return f3((float)v[0], (float)v[1], (float)v[2]); }

/* A uniform point q on the shape by area, with its front normal n. */
static bool sample_point(const pm_light *l, pm_float2 u, float3 *q, float3 *n)
{
    const pm_shape *sh = l->sh;
    if (sh->p) {
        float pmf, rem;
        int t = pm_distrib1d_sample(&l->tris, u.u, &pmf, &rem);
        if (t < 0) return false;
        const uint32_t *ix = sh->idx + 3 * (size_t)t;
        pm_float2 b = pm_sample_triangle((pm_float2){rem, u.v});
        float b2 = 1.0f - b.u - b.v;
        float3 a = sh->p[ix[0]], bb = sh->p[ix[1]], c = sh->p[ix[2]];
        *q = f3_add(f3_add(f3_scale(a, b.u), f3_scale(bb, b.v)), f3_scale(c, b2));
        *n = f3_norm(f3_cross(f3_sub(bb, a), f3_sub(c, a)));
        if (sh->n) { /* the front follows the shading normals, as in the hit record */
            float3 ns = f3_add(f3_add(f3_scale(sh->n[ix[0]], b.u), f3_scale(sh->n[ix[1]], b.v)), f3_scale(sh->n[ix[2]], b2));
            if (f3_dot(ns, *n) < 0.0f) *n = f3_neg(*n);
        }
        return true;
    }
    float3 c = d3f(sh->center), ax = d3f(sh->axis);
    float r = (float)sh->radius;
    switch (sh->type) {
    case PM_SHAPE_SPHERE:
        *n = pm_sample_uniform_sphere(u);
        *q = f3_madd(c, *n, r);
        return true;
    case PM_SHAPE_DISK: {
        pm_float2 d = pm_sample_concentric_disc(u);
        *q = f3_add(c, f3_add(f3_scale(sh->frame.s, d.u * r), f3_scale(sh->frame.t, d.v * r)));
        *n = ax;
        return true;
    }
    case PM_SHAPE_CYLINDER: {
        float h = (float)sh->height;
        float side = 2.0f * PM_PI * r * h, cap = sh->capped ? PM_PI * r * r : 0.0f;
        float x = u.u * (side + 2.0f * cap);
        if (x < side) {
            float z = (x / side) * h, phi = 2.0f * PM_PI * u.v;
            *n = f3_add(f3_scale(sh->frame.s, cosf(phi)), f3_scale(sh->frame.t, sinf(phi)));
            *q = f3_add(f3_madd(c, ax, z), f3_scale(*n, r));
            return true;
        }
        bool top = x >= side + cap;
        float v = (x - side - (top ? cap : 0.0f)) / cap;
        pm_float2 d = pm_sample_concentric_disc((pm_float2){pm_clampf(v, 0.0f, 0.99999994f), u.v});
        *q = f3_add(f3_madd(c, ax, top ? h : 0.0f), f3_add(f3_scale(sh->frame.s, d.u * r), f3_scale(sh->frame.t, d.v * r)));
        *n = top ? ax : f3_neg(ax);
        return true;
    }
    default: return false;
    }
}

static bool sample_li(const pm_light *l, float3 p, pm_float2 u, pm_light_li_sample *out)
{
    if (l->sh->type == PM_SHAPE_SPHERE) /* by the cone it subtends, as the sphere light does */
        return pm_sphere_light_sample_li(d3f(l->sh->center), (float)l->sh->radius, l->emission, p, u, out);
    float3 q, n;
    if (!sample_point(l, u, &q, &n)) return false;
    float3 d = f3_sub(q, p);
    float dist2 = f3_len2(d);
    if (!(dist2 > 0.0f)) return false;
    float dist = sqrtf(dist2);
    float3 wi = f3_scale(d, 1.0f / dist);
    float cos_l = -f3_dot(wi, n);
    if (cos_l <= 0.0f) return false; /* the back side does not emit */
    out->wi = wi;
    out->dist = dist;
    out->p = q;
    out->li = l->emission;
    out->pdf = dist2 / (cos_l * l->area);
    out->delta = false;
    return isfinite(out->pdf) && out->pdf > 0.0f;
}

static float pdf_li(const pm_light *l, float3 p, float3 wi, float3 q, float3 nq)
{
    if (l->sh->type == PM_SHAPE_SPHERE) return pm_sphere_light_pdf_li(d3f(l->sh->center), (float)l->sh->radius, p);
    float cos_l = -f3_dot(wi, nq);
    if (cos_l <= 0.0f) return 0.0f;
    return f3_len2(f3_sub(q, p)) / (cos_l * l->area);
}

static rgb le(const pm_light *l, float3 q, float3 nq, float3 w)
{
    return f3_dot(w, nq) > 0.0f ? l->emission : f3s(0.0f);
}

static bool sample_le(const pm_light *l, const pm_scene *s, pm_float2 u1, pm_float2 u2, pm_light_le_sample *out)
{
    float3 q, n;
    if (!sample_point(l, u1, &q, &n)) return false;
    out->p = q;
    return pm_light_emit_cosine(out, n, u2, l->emission, l->area);
}

static rgb power(const pm_light *l, const pm_scene *s) { return pm_light_diffuse_power(l->emission, l->area); }

/* Not described (no name): the build makes one for every shape whose material emits. */
const pm_light_ops pm_emissive_light_ops = {
    .sample_li = sample_li, .pdf_li = pdf_li, .le = le, .sample_le = sample_le, .power = power,
    PM_LIGHT_SHAPE_AIM,
};
