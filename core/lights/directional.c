/* directional.c — the distant light: irradiance E from one direction. A delta light; shadow
 * rays go to a point past the whole scene. Photons start on a disc perpendicular to the
 * direction, covering the geometry's bounding sphere and placed outside it (prepare),
 * so the emitted power is E times the disc's area. Aimed emission (pdf_le, le_origin, le_toward):
 * any point of the emission plane, with E. */
#include "light_util.h"

/* The parameters (its table below). */
typedef struct {
    float3 direction;
    rgb irradiance;
} directional_params;
PM_LIGHT_PARAMS(directional_params)
#define LP(f) offsetof(directional_params, f)

static bool sample_li(const pm_light *l, float3 p, pm_float2 u, pm_light_li_sample *out)
{
    out->wi = f3_neg(prm_of(l)->direction);
    /* Far enough to leave the bounding sphere from anywhere inside it, finite for Embree. */
    float reach = f3_len(f3_sub(p, l->disc_center)) + l->far_dist;
    out->dist = INFINITY;
    out->p = f3_madd(p, out->wi, reach);
    out->li = prm_of(l)->irradiance;
    out->pdf = 1.0f;
    out->delta = true;
    return isfinite(reach);
}

static bool sample_le(const pm_light *l, const pm_scene *s, pm_float2 u1, pm_float2 u2, pm_light_le_sample *out)
{
    pm_float2 d = pm_sample_concentric_disc(u1);
    float r = l->disc_radius;
    out->p = f3_add(l->disc_center, f3_add(f3_scale(l->frame.s, d.u * r), f3_scale(l->frame.t, d.v * r)));
    out->n = f3s(0.0f);
    out->dir = prm_of(l)->direction;
    out->weight = f3_scale(prm_of(l)->irradiance, PM_PI * r * r);
    return true;
}

/* The density of sample_le's origin per unit area of the emission plane: uniform on the disc
 * (a little slack for rounding at its rim). */
static double pdf_le(const pm_light *l, const pm_light_le_sample *smp)
{
    float3 off = f3_sub(smp->p, l->disc_center);
    bool on_disc = f3_len2(off) <= l->disc_radius * l->disc_radius * 1.0001f;
    return on_disc ? 1.0 / (M_PI * (double)l->disc_radius * l->disc_radius) : 0.0;
}

/* Aimed emission (PM_LIGHT_AIM_POSITION): the emission plane (through the disc's centre, normal
 * the direction), from any point of it with the irradiance. */
static bool le_origin(const pm_light *l, const pm_scene *s, pm_float2 u1, pm_light_le_sample *o)
{
    o->p = l->disc_center;
    o->n = f3s(0.0f);
    o->dir = prm_of(l)->direction;
    return true;
}
static bool le_toward(const pm_light *l, const pm_light_le_sample *o, float3 x, rgb *flux, double *k)
{
    *flux = prm_of(l)->irradiance;
    *k = 1.0;
    return true;
}

static rgb power(const pm_light *l, const pm_scene *s)
{
    return f3_scale(prm_of(l)->irradiance, PM_PI * l->disc_radius * l->disc_radius);
}

/* The disc: radius R, centred 2R up-light from the geometry's bounding sphere (outside it). */
static pm_status prepare(pm_light *l, const pm_scene *s, int index, pm_error *err)
{
    float3 c;
    float R;
    pm_light_geometry_sphere(s, &c, &R);
    l->frame = pm_frame_from_normal(f3_norm(prm_of(l)->direction));
    l->disc_radius = R;
    l->disc_center = f3_madd(c, l->frame.n, -2.0f * R);
    l->far_dist = 4.0f * R;
    return PM_OK;
}

static const pm_param params[] = {
    {"direction", PM_P_DIR3, LP(direction), {0, -1, 0}, -LIGHT_BIG, LIGHT_BIG, LIGHT_REQ, NULL, "the direction light travels"},
    {"irradiance", PM_P_RGB, LP(irradiance), {1, 1, 1}, 0, 1e15, LIGHT_REQ, NULL,
     "irradiance on a surface perpendicular to the direction (W/m²)"},
    PM_PARAM_END};

const pm_light_ops pm_directional_light_ops = {
    .name = "directional", .params = params, .params_size = sizeof(directional_params), .delta = true,
    .doc = "a distant light: parallel rays from one direction",
    .sample_li = sample_li, .sample_le = sample_le, .power = power, .prepare = prepare,
    .pdf_le = pdf_le, .aim = PM_LIGHT_AIM_POSITION, .le_origin = le_origin, .le_toward = le_toward,
};
