/* photon_aim.c — caustic photons aimed at the specular objects (Jensen 2001, ch. 9:
 * projection maps): the bounding spheres of the shapes whose surfaces keep a path specular
 * (mirrors, smooth or rough glass), and emission from a light into the union of the cones
 * those spheres subtend from the emission point (point-like and shape lights) or onto the
 * union of the discs they cast on the emission plane (directional lights). A caustic path
 * L S+ D starts with a segment that hits a specular surface first, so it leaves the light
 * inside that union: sampling only there, with each photon's power divided by the density it
 * was actually emitted with (the mixture of the cones or discs), keeps the caustic map an
 * unbiased estimate while no photon is spent on directions that cannot make a caustic.
 * What a light can do is its own (pm_light_aim_kind, pm_light_le_origin, pm_light_le_toward,
 * pm_light_pdf_le: core/lights/); lights that cannot aim (the environment) emit as usual
 * (their photons still count as aimed emissions). */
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

/* The light's aimed emission through its own operations (pm_light.h, core/lights/): an origin,
 * then a direction in the cones (DIRECTION) or a point of the discs on the emission plane
 * (POSITION), weight flux·k / pdf. Lights that cannot aim (NONE: the environment, a light type
 * without the operations) emit as usual; their photons still count as aimed emissions. */
bool pm_aim_sample_le(const pm_aim *a, const pm_light *l, const pm_scene *s, float uc, pm_float2 u1, pm_float2 u2,
                      pm_light_le_sample *out)
{
    pm_light_aim kind = pm_light_aim_kind(l);
    if (kind == PM_LIGHT_AIM_NONE) return pm_light_sample_le(l, s, u1, u2, out);
    pm_light_le_sample c;
    if (!pm_light_le_origin(l, s, u1, &c)) return false;
    double pdf, k;
    rgb flux;
    if (kind == PM_LIGHT_AIM_POSITION) {
        if (!sample_discs(a, c.p, c.dir, uc, u1, &out->p, &pdf)) return false;
        if (!pm_light_le_toward(l, &c, out->p, &flux, &k)) return false;
        out->n = f3s(0.0f);
        out->dir = c.dir;
        out->weight = f3_scale(flux, (float)(k / pdf));
        return true;
    }
    float3 d;
    if (!sample_cones(a, c.p, c.n, uc, u2, &d, &pdf)) return false;
    if (!pm_light_le_toward(l, &c, d, &flux, &k)) return false;
    out->p = c.p;
    out->n = c.n;
    out->dir = d;
    out->weight = f3_scale(flux, (float)(k / pdf));
    return !f3_is_zero(out->weight);
}

/* ---- global photons toward what the camera sees (with importons) ----
 * A defensive mixture per light: with probability alpha the light's own emission, else the
 * aimed emission above into the importons' bounding sphere; the photon's weight is the
 * emitted Le·cos / (pdf_pos · (alpha · p_own + (1 - alpha) · p_aim)) at the direction (or,
 * for directional lights, the point) it took, so every direction the light emits into keeps
 * a positive density and the global map stays unbiased. */

/* The aimed density at d from q: the mixture of the cones (0 outside every cone). */
static double cones_pdf(const pm_aim *a, float3 q, float3 n, float3 d)
{
    double omc[PM_AIM_MAX_SPHERES], total = 0.0;
    float3 axis[PM_AIM_MAX_SPHERES];
    bool one_sided = !f3_is_zero(n);
    for (int j = 0; j < a->n; j++) {
        if (!pm_light_sphere_cone(q, a->c[j], a->r[j], &omc[j], &axis[j])) {
            omc[j] = 2.0;
            axis[j] = one_sided ? n : f3(0, 0, 1);
        } else if (one_sided) {
            double sin2 = omc[j] * (2.0 - omc[j]), ca = f3_dot(axis[j], n);
            if (ca < 0.0 && ca * ca > sin2) {
                omc[j] = 0.0;
                continue;
            }
        }
        total += omc[j];
    }
    if (!(total > 0.0)) return 0.0;
    double p = 0.0;
    for (int j = 0; j < a->n; j++) {
        if (omc[j] == 0.0) continue;
        if (omc[j] >= 2.0 || 0.5 * (double)f3_len2(f3_sub(d, axis[j])) <= omc[j]) p += (omc[j] / total) / (2.0 * M_PI * omc[j]);
    }
    return p;
}

/* The aimed density of point p on a directional light's emission plane (o, normal d). */
static double discs_pdf(const pm_aim *a, float3 o, float3 d, float3 p)
{
    double total = 0.0, dens = 0.0;
    for (int j = 0; j < a->n; j++) total += (double)a->r[j] * a->r[j];
    for (int j = 0; j < a->n; j++) {
        float3 cp = f3_madd(a->c[j], d, f3_dot(f3_sub(o, a->c[j]), d));
        double r2 = (double)a->r[j] * a->r[j];
        if (f3_len2(f3_sub(p, cp)) <= r2) dens += (r2 / total) / (M_PI * r2);
    }
    return dens;
}

bool pm_aim_mix_sample_le(const pm_aim *a, float alpha, const pm_light *l, const pm_scene *s, float usel, float uc,
                          pm_float2 u1, pm_float2 u2, pm_light_le_sample *out)
{
    pm_light_aim kind = pm_light_aim_kind(l);
    if (kind == PM_LIGHT_AIM_NONE || a->n == 0) return pm_light_sample_le(l, s, u1, u2, out);
    bool own = usel < alpha;
    if (kind == PM_LIGHT_AIM_POSITION) {
        /* p_own: the light's density of the origin on its emission plane (o: a point of it). */
        pm_light_le_sample c, o;
        if (!pm_light_le_origin(l, s, u1, &o)) return false;
        if (own) {
            if (!pm_light_sample_le(l, s, u1, u2, &c)) return false;
        } else if (!pm_aim_sample_le(a, l, s, uc, u1, u2, &c)) {
            return false;
        }
        double p_own = pm_light_pdf_le(l, &c), p_aim = discs_pdf(a, o.p, c.dir, c.p);
        double mix = alpha * p_own + (1.0 - alpha) * p_aim;
        if (!(mix > 0.0)) return false;
        /* The flux density from the sample: own weight = it / p_own, aimed weight = it / p_aim. */
        rgb E = f3_scale(c.weight, (float)(own ? p_own : p_aim));
        *out = c;
        out->weight = f3_scale(E, (float)(1.0 / mix));
        return true;
    }
    pm_light_le_sample c;
    if (own) {
        if (!pm_light_sample_le(l, s, u1, u2, &c)) return false;
        double p_own = pm_light_pdf_le(l, &c);
        if (!(p_own > 0.0)) return false;
        double mix = alpha * p_own + (1.0 - alpha) * cones_pdf(a, c.p, c.n, c.dir);
        *out = c;
        out->weight = f3_scale(c.weight, (float)(p_own / mix));
        return true;
    }
    if (!pm_aim_sample_le(a, l, s, uc, u1, u2, &c)) return false;
    double p_aim = cones_pdf(a, c.p, c.n, c.dir);
    if (!(p_aim > 0.0)) return false;
    double mix = alpha * pm_light_pdf_le(l, &c) + (1.0 - alpha) * p_aim;
    *out = c;
    out->weight = f3_scale(c.weight, (float)(p_aim / mix));
    return true;
}

/* Spheres around where points lie: the occupied cells of the coarsest grid over their bounds
 * (4³, else 3³, else 2³ cells) that leaves at most PM_AIM_MAX_SPHERES occupied, each cell's
 * sphere around the points in it, grown by margin. */
void pm_aim_from_points(const float3 *p, size_t n, size_t stride, float margin, pm_aim *a)
{
    memset(a, 0, sizeof *a);
    if (!n) return;
    float3 lo = p[0], hi = p[0];
#define PT(i) (*(const float3 *)((const char *)p + (i) * stride))
    for (size_t i = 0; i < n; i++) {
        float3 q = PT(i);
        lo = f3(fminf(lo.x, q.x), fminf(lo.y, q.y), fminf(lo.z, q.z));
        hi = f3(fmaxf(hi.x, q.x), fmaxf(hi.y, q.y), fmaxf(hi.z, q.z));
    }
    float3 ext = f3_sub(hi, lo);
    for (int g = 4; g >= 1; g--) {
        float3 clo[64], chi[64];
        int used[64] = {0}, nused = 0;
        for (size_t i = 0; i < n; i++) {
            float3 q = PT(i);
            int ix = ext.x > 0 ? (int)((q.x - lo.x) / ext.x * g) : 0, iy = ext.y > 0 ? (int)((q.y - lo.y) / ext.y * g) : 0,
                iz = ext.z > 0 ? (int)((q.z - lo.z) / ext.z * g) : 0;
            ix = ix >= g ? g - 1 : ix < 0 ? 0 : ix;
            iy = iy >= g ? g - 1 : iy < 0 ? 0 : iy;
            iz = iz >= g ? g - 1 : iz < 0 ? 0 : iz;
            int c = (ix * g + iy) * g + iz;
            if (!used[c]) {
                used[c] = 1;
                nused++;
                clo[c] = chi[c] = q;
            } else {
                clo[c] = f3(fminf(clo[c].x, q.x), fminf(clo[c].y, q.y), fminf(clo[c].z, q.z));
                chi[c] = f3(fmaxf(chi[c].x, q.x), fmaxf(chi[c].y, q.y), fmaxf(chi[c].z, q.z));
            }
        }
        if (nused > PM_AIM_MAX_SPHERES && g > 1) continue;
        for (int c = 0; c < g * g * g; c++) {
            if (!used[c]) continue;
            a->c[a->n] = f3_scale(f3_add(clo[c], chi[c]), 0.5f);
            a->r[a->n] = 0.5f * f3_len(f3_sub(chi[c], clo[c])) + margin;
            a->n++;
        }
        break;
    }
#undef PT
    a->nshapes = a->n;
}
