/* sphere.c — the spherical area light: uniform radiance leaving a sphere. From outside, point
 * sampling picks a direction uniformly in the cone the sphere subtends (lower variance than
 * area sampling); emission is a uniform surface point and a cosine-weighted direction. */
#include "light_util.h"

/* The parameters (its table below). */
typedef struct {
    float3 center;
    float radius;
    rgb radiance;
} sphere_params;
PM_LIGHT_PARAMS(sphere_params)
#define LP(f) offsetof(sphere_params, f)

/* 1 - cos θmax and sin² θmax of the cone the sphere subtends from p, in double precision so
 * tiny or distant lights keep their solid angle. Returns false if p is inside the sphere. */
static bool cone(float3 center, float radius, float3 p, double *one_minus_cos, double *sin2, double *dist_c)
{
    double dx = (double)center.x - p.x, dy = (double)center.y - p.y, dz = (double)center.z - p.z;
    double d2 = dx * dx + dy * dy + dz * dz, r = radius;
    if (d2 <= r * r) return false;
    *sin2 = r * r / d2;
    double cos_max = sqrt(1.0 - *sin2);
    *one_minus_cos = *sin2 / (1.0 + cos_max);
    *dist_c = sqrt(d2);
    return true;
}

bool pm_sphere_light_sample_li(float3 center, float radius, rgb L, float3 p, pm_float2 u, pm_light_li_sample *out)
{
    double omc, sin2, dc;
    if (!cone(center, radius, p, &omc, &sin2, &dc)) return false; /* inside the light: nothing sampled */
    float3 wc = f3_scale(f3_sub(center, p), (float)(1.0 / dc));
    pm_frame f = pm_frame_from_normal(wc);
    /* cos θ = 1 - u·(1 - cos θmax), computed through sin² θ to keep precision. */
    double one_minus_cos_t = u.u * omc;
    double sin2_t = one_minus_cos_t * (2.0 - one_minus_cos_t);
    double sin_t = sqrt(fmax(0.0, sin2_t)), cos_t = 1.0 - one_minus_cos_t;
    double phi = 2.0 * M_PI * u.v;
    float3 local = f3((float)(sin_t * cos(phi)), (float)(sin_t * sin(phi)), (float)cos_t);
    float3 wi = f3_norm(pm_frame_to_world(&f, local));
    /* Distance to the near intersection with the sphere along wi. */
    double r = radius;
    double b = dc * cos_t;
    double disc = r * r - dc * dc * sin2_t;
    double t = b - sqrt(fmax(0.0, disc));
    out->wi = wi;
    out->dist = (float)t;
    out->p = f3_madd(p, wi, (float)t);
    out->li = L;
    out->pdf = (float)(1.0 / (2.0 * M_PI * omc));
    out->delta = false;
    return isfinite(out->pdf) && out->pdf > 0.0f && t > 0.0;
}

float pm_sphere_light_pdf_li(float3 center, float radius, float3 p)
{
    double omc, sin2, dc;
    if (!cone(center, radius, p, &omc, &sin2, &dc)) return 0.0f;
    return (float)(1.0 / (2.0 * M_PI * omc));
}

static bool sample_li(const pm_light *l, float3 p, pm_float2 u, pm_light_li_sample *out)
{
    const sphere_params *prm = prm_of(l);
    return pm_sphere_light_sample_li(prm->center, prm->radius, prm->radiance, p, u, out);
}

static float pdf_li(const pm_light *l, float3 p, float3 wi, float3 q, float3 nq)
{
    return pm_sphere_light_pdf_li(prm_of(l)->center, prm_of(l)->radius, p);
}

static rgb le(const pm_light *l, float3 q, float3 nq, float3 w)
{
    return f3_dot(w, nq) > 0.0f ? prm_of(l)->radiance : f3s(0.0f);
}

static bool sample_le(const pm_light *l, const pm_scene *s, pm_float2 u1, pm_float2 u2, pm_light_le_sample *out)
{
    float3 n = pm_sample_uniform_sphere(u1);
    out->p = f3_madd(prm_of(l)->center, n, prm_of(l)->radius);
    return pm_light_emit_cosine(out, n, u2, prm_of(l)->radiance, l->area);
}

static rgb power(const pm_light *l, const pm_scene *s) { return pm_light_diffuse_power(prm_of(l)->radiance, l->area); }

static void shape(const void *params, pm_shape_desc *d)
{
    const sphere_params *prm = params;
    d->type = PM_SHAPE_SPHERE;
    d->prm.center = prm->center;
    d->prm.radius = prm->radius;
}

static const pm_param params[] = {
    {"center", PM_P_VEC3, LP(center), {0, 0, 0}, -LIGHT_BIG, LIGHT_BIG, LIGHT_REQ, NULL, "centre"},
    {"radius", PM_P_FLOAT, LP(radius), {1, 0, 0}, 0, LIGHT_BIG, LIGHT_REQ | PM_PF_MIN_EXCL, NULL, "radius"},
    {"radiance", PM_P_RGB, LP(radiance), {1, 1, 1}, 0, 1e9, LIGHT_REQ, NULL, "emitted radiance"},
    PM_PARAM_END};

const pm_light_ops pm_sphere_light_ops = {
    .name = "sphere", .params = params, .params_size = sizeof(sphere_params),
    .doc = "a spherical area light",
    .sample_li = sample_li, .pdf_li = pdf_li, .le = le, .sample_le = sample_le, .power = power,
    .shape = shape,
    PM_LIGHT_SHAPE_AIM,
};
