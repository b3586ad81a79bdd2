/* photon_aim.c — caustic photons aimed at the specular objects (Jensen 2001, ch. 9:
 * projection maps): the bounding spheres of the shapes whose surfaces keep a path specular
 * (mirrors, smooth or rough glass), and emission from a light into the union of the cones
 * those spheres subtend from the emission point (point-like and shape lights) or onto the
 * union of the discs they cast on the emission plane (directional lights). A caustic path
 * L S+ D starts with a segment that hits a specular surface first, so it leaves the light
 * inside that union: sampling only there, with each photon's power divided by the density it
 * was actually emitted with (the mixture of the cones or discs), keeps the caustic map an
 * unbiased estimate while no photon is spent on directions that cannot make a caustic.
 * Environment lights emit as usual (their photons still count as aimed emissions). */
#include <math.h>
#include <string.h>

#include "../lights/light_util.h"
#include "photon_trace_internal.h"

static float3 d3f(const double v[3]) { return f3((float)v[0], (float)v[1], (float)v[2]); }

/* Bounding sphere of shape sh; false when none is cheap (CSG: the caller uses the scene's). */
static bool shape_sphere(const pm_shape *sh, float3 *c, float *r)
{
    if (sh->p && sh->nverts) {
        float3 lo = sh->p[0], hi = sh->p[0];
        for (uint32_t i = 1; i < sh->nverts; i++) {
            lo = f3(fminf(lo.x, sh->p[i].x), fminf(lo.y, sh->p[i].y), fminf(lo.z, sh->p[i].z));
            hi = f3(fmaxf(hi.x, sh->p[i].x), fmaxf(hi.y, sh->p[i].y), fmaxf(hi.z, sh->p[i].z));
        }
        *c = f3_scale(f3_add(lo, hi), 0.5f);
        float r2 = 0.0f;
        for (uint32_t i = 0; i < sh->nverts; i++) r2 = fmaxf(r2, f3_len2(f3_sub(sh->p[i], *c)));
        *r = sqrtf(r2);
        return true;
    }
    float3 ctr = d3f(sh->center);
    switch (sh->type) {
    case PM_SHAPE_SPHERE:
    case PM_SHAPE_DISK:
        *c = ctr;
        *r = (float)sh->radius;
        return true;
    case PM_SHAPE_CYLINDER: {
        float h = (float)sh->height;
        *c = f3_madd(ctr, d3f(sh->axis), 0.5f * h);
        *r = sqrtf((float)(sh->radius * sh->radius) + 0.25f * h * h);
        return true;
    }
    default: return false;
    }
}

/* A surface that can keep a photon path specular (photon_trace.c: a delta lobe, or a surface
 * that stores nothing, e.g. rough glass). */
static bool keeps_specular(const pm_material *m)
{
    return !pm_material_gathers(m) || (pm_material_flags(m) & PM_BSDF_SPECULAR);
}

void pm_aim_init(const pm_scene *s, pm_aim *a)
{
    memset(a, 0, sizeof *a);
    bool whole = false;
    for (int i = 0; i < s->nshapes; i++) {
        const pm_shape *sh = &s->shapes[i];
        if (sh->material < 0 || !keeps_specular(&s->materials[sh->material])) continue;
        a->nshapes++;
        float3 c;
        float r;
        if (!shape_sphere(sh, &c, &r) || a->n == PM_AIM_MAX_SPHERES) {
            whole = true;
            continue;
        }
        /* A little margin against rounding in the bounds and the cone test. */
        r = r * 1.001f + pm_scene_eps(s, c);
        a->c[a->n] = c;
        a->r[a->n] = r;
        a->n++;
    }
    if (whole) { /* too many or unbounded specular shapes: the union of the geometry */
        pm_light_geometry_sphere(s, &a->c[0], &a->r[0]);
        a->r[0] *= 1.001f;
        a->n = 1;
    }
}

/* Emission into the union of cones subtending the spheres from q (n: the one-sided emitter's
 * normal, or zero). Writes the chosen direction and its density (solid angle); false when no
 * cone can receive light from q. */
static bool sample_cones(const pm_aim *a, float3 q, float3 n, float uc, pm_float2 u, float3 *dir, double *pdf)
{
    double omc[PM_AIM_MAX_SPHERES], w[PM_AIM_MAX_SPHERES], total = 0.0;
    float3 axis[PM_AIM_MAX_SPHERES];
    bool one_sided = !f3_is_zero(n);
    for (int j = 0; j < a->n; j++) {
        w[j] = 0.0;
        if (!pm_light_sphere_cone(q, a->c[j], a->r[j], &omc[j], &axis[j])) {
            omc[j] = 2.0; /* inside the sphere: every direction */
            axis[j] = one_sided ? n : f3(0, 0, 1);
        } else if (one_sided) {
            /* The whole cone behind the emitting side: cos(axis, n) < -sin θmax. */
            double sin2 = omc[j] * (2.0 - omc[j]);
            double ca = f3_dot(axis[j], n);
            if (ca < 0.0 && ca * ca > sin2) continue;
        }
        w[j] = omc[j];
        total += w[j];
    }
    if (!(total > 0.0)) return false;
    /* Choose a cone by solid angle. */
    double x = (double)uc * total;
    int k = 0;
    while (k < a->n - 1 && (x >= w[k] || w[k] == 0.0)) {
        x -= w[k];
        k++;
    }
    if (w[k] == 0.0) return false;
    pm_frame f = pm_frame_from_normal(axis[k]);
    float3 d = pm_light_sample_cone(&f, omc[k], u);
    /* The mixture's density at d: every cone holding d (the chosen one always does). */
    double p = 0.0;
    for (int j = 0; j < a->n; j++) {
        if (w[j] == 0.0) continue;
        float3 e = f3_sub(d, axis[j]);
        bool in = j == k || omc[j] >= 2.0 || 0.5 * (double)f3_len2(e) <= omc[j];
        if (in) p += (w[j] / total) / (2.0 * M_PI * omc[j]);
    }
    *dir = d;
    *pdf = p;
    return p > 0.0;
}

/* Directional light: onto the union of the discs the spheres cast on the emission plane
 * (through o, normal d). */
static bool sample_discs(const pm_aim *a, float3 o, float3 d, float uc, pm_float2 u, float3 *p_out, double *pdf)
{
    float3 cp[PM_AIM_MAX_SPHERES];
    double w[PM_AIM_MAX_SPHERES], total = 0.0;
    for (int j = 0; j < a->n; j++) {
        cp[j] = f3_madd(a->c[j], d, f3_dot(f3_sub(o, a->c[j]), d));
        w[j] = (double)a->r[j] * a->r[j];
        total += w[j];
    }
    if (!(total > 0.0)) return false;
    double x = (double)uc * total;
    int k = 0;
    while (k < a->n - 1 && x >= w[k]) {
        x -= w[k];
        k++;
    }
    pm_frame f = pm_frame_from_normal(d);
    pm_float2 dd = pm_sample_concentric_disc(u);
    float r = a->r[k];
    float3 p = f3_add(cp[k], f3_add(f3_scale(f.s, dd.u * r), f3_scale(f.t, dd.v * r)));
    double dens = 0.0;
    for (int j = 0; j < a->n; j++) {
        bool in = j == k || f3_len2(f3_sub(p, cp[j])) <= a->r[j] * a->r[j];
        if (in) dens += (w[j] / total) / (M_PI * w[j]);
    }
    *p_out = p;
    *pdf = dens;
    return dens > 0.0;
}

bool pm_aim_sample_le(const pm_aim *a, const pm_light *l, const pm_scene *s, float uc, pm_float2 u1, pm_float2 u2,
                      pm_light_le_sample *out)
{
    const pm_float2 mid = {0.5f, 0.5f};
    switch (l->type) {
    case PM_LIGHT_ENVIRONMENT: return pm_light_sample_le(l, s, u1, u2, out);
    case PM_LIGHT_DIRECTIONAL: {
        /* E and the direction from the light's own queries: sample_li gives -direction and E;
         * sample_le at the disc's middle gives a point of the emission plane. */
        pm_light_le_sample c;
        pm_light_li_sample li;
        if (!pm_light_sample_le(l, s, mid, mid, &c)) return false;
        if (!pm_light_sample_li(l, c.p, mid, &li)) return false;
        double pdf;
        if (!sample_discs(a, c.p, c.dir, uc, u1, &out->p, &pdf)) return false;
        out->n = f3s(0.0f);
        out->dir = c.dir;
        out->weight = f3_scale(li.li, (float)(1.0 / pdf));
        return true;
    }
    case PM_LIGHT_POINT:
    case PM_LIGHT_SPOT: {
        pm_light_le_sample c;
        if (!pm_light_sample_le(l, s, u1, mid, &c)) return false;
        double pdf;
        float3 d;
        if (!sample_cones(a, c.p, f3s(0.0f), uc, u2, &d, &pdf)) return false;
        /* The intensity toward d: the light's irradiance at unit distance along d. */
        pm_light_li_sample li;
        if (!pm_light_sample_li(l, f3_add(c.p, d), mid, &li)) return false;
        out->p = c.p;
        out->n = c.n;
        out->dir = d;
        out->weight = f3_scale(li.li, (float)(1.0 / pdf));
        return !f3_is_zero(out->weight);
    }
    default: { /* area, sphere, emissive: a uniform point by area (pdf 1/A), aimed direction */
        pm_light_le_sample c;
        if (!(l->area > 0.0f) || !pm_light_sample_le(l, s, u1, mid, &c)) return false;
        double pdf;
        float3 d;
        if (!sample_cones(a, c.p, c.n, uc, u2, &d, &pdf)) return false;
        float cos_l = f3_dot(d, c.n);
        if (cos_l <= 0.0f) return false;
        rgb le = pm_light_le(l, c.p, c.n, d);
        out->p = c.p;
        out->n = c.n;
        out->dir = d;
        out->weight = f3_scale(le, (float)((double)cos_l * l->area / pdf));
        return !f3_is_zero(out->weight);
    }
    }
}
