/* spot.c — the spot light: a point light whose intensity is I inside the inner cone, zero
 * outside the outer cone, and a smoothstep in cos θ between (as pbrt does). A delta light.
 * Emission samples directions uniformly in the outer cone, or in the cone subtending the scene's
 * bounding sphere when that is narrower (projection map, see prepare); the falloff
 * is the photon's weight. Aimed emission (pdf_le, le_origin, le_toward): any direction from the
 * position, with the intensity and falloff there. */
#include "light_util.h"

/* The parameters (its table below). */
typedef struct {
    float3 position, direction;
    rgb intensity;
    float inner_deg, outer_deg;
} spot_params;
PM_LIGHT_PARAMS(spot_params)
#define LP(f) offsetof(spot_params, f)

static bool sample_li(const pm_light *l, float3 p, pm_float2 u, pm_light_li_sample *out)
{
    float3 d = f3_sub(prm_of(l)->position, p);
    float dist2 = f3_len2(d);
    if (!(dist2 > 0.0f)) return false;
    float dist = sqrtf(dist2);
    out->wi = f3_scale(d, 1.0f / dist);
    float fall = pm_spot_falloff(l, -f3_dot(out->wi, l->frame.n));
    if (fall <= 0.0f) return false;
    out->dist = dist;
    out->p = prm_of(l)->position;
    out->li = f3_scale(prm_of(l)->intensity, fall / dist2);
    out->pdf = 1.0f;
    out->delta = true;
    return isfinite(out->li.x);
}

static double outer_omc(const pm_light *l)
{
    double s = sin((double)prm_of(l)->outer_deg * (M_PI / 180.0)), c = cos((double)prm_of(l)->outer_deg * (M_PI / 180.0));
    return s * s / (1.0 + c);
}

static bool sample_le(const pm_light *l, const pm_scene *s, pm_float2 u1, pm_float2 u2, pm_light_le_sample *out)
{
    out->p = prm_of(l)->position;
    out->n = f3s(0.0f);
    double omc = l->proj ? l->proj_omc : outer_omc(l);
    out->dir = pm_light_sample_cone(l->proj ? &l->proj_frame : &l->frame, omc, u2);
    float fall = pm_spot_falloff(l, f3_dot(out->dir, l->frame.n));
    if (fall <= 0.0f) return false;
    out->weight = f3_scale(prm_of(l)->intensity, (float)(fall * 2.0 * M_PI * omc));
    return true;
}

/* The density of sample_le's direction: uniform in the projection cone, else in the outer cone
 * (1 - cos θ as prepare recorded it). */
static double pdf_le(const pm_light *l, const pm_light_le_sample *smp)
{
    return l->proj ? pm_light_cone_pdf(l->proj_frame.n, l->proj_omc, smp->dir)
                   : pm_light_cone_pdf(l->frame.n, l->proj_full_omc, smp->dir);
}

/* Aimed emission: from the position toward any direction x with the intensity (falloff) there. */
static bool le_origin(const pm_light *l, const pm_scene *s, pm_float2 u1, pm_light_le_sample *o)
{
    return pm_light_point_le_origin(prm_of(l)->position, o);
}

/* ∫ falloff dω = 2π [(1 - cos_inner) + (cos_inner - cos_outer)/2]: the smoothstep averages 1/2. */
static rgb power(const pm_light *l, const pm_scene *s)
{
    double ci = cos((double)prm_of(l)->inner_deg * (M_PI / 180.0));
    double omc = outer_omc(l), omi = 1.0 - ci;
    return f3_scale(prm_of(l)->intensity, (float)(2.0 * M_PI * (omi + 0.5 * (omc - omi))));
}

static pm_status prepare(pm_light *l, const pm_scene *s, int index, pm_error *err)
{
    l->frame = pm_frame_from_normal(f3_norm(prm_of(l)->direction));
    float outer = prm_of(l)->outer_deg, inner = fminf(prm_of(l)->inner_deg, outer);
    l->cos_outer = cosf(outer * (PM_PI / 180.0f));
    l->cos_inner = cosf(inner * (PM_PI / 180.0f));
    pm_light_projection_prepare(l, s, prm_of(l)->position, 1.0 - cos((double)prm_of(l)->outer_deg * (M_PI / 180.0)));
    return PM_OK;
}

static bool bounds_point(const void *prm, float3 *p)
{
    *p = ((const spot_params *)prm)->position;
    return true;
}

static const pm_param params[] = {
    {"position", PM_P_VEC3, LP(position), {0, 0, 0}, -LIGHT_BIG, LIGHT_BIG, LIGHT_REQ, NULL, "position"},
    {"direction", PM_P_DIR3, LP(direction), {0, -1, 0}, -LIGHT_BIG, LIGHT_BIG, LIGHT_REQ, NULL,
     "axis of the cone (the direction light travels)"},
    {"intensity", PM_P_RGB, LP(intensity), {1, 1, 1}, 0, 1e15, LIGHT_REQ, NULL, "radiant intensity on the axis (W/sr)"},
    {"inner_deg", PM_P_FLOAT, LP(inner_deg), {20, 0, 0}, 0, 90, 0, NULL, "half-angle of full intensity (≤ outer_deg)"},
    {"outer_deg", PM_P_FLOAT, LP(outer_deg), {30, 0, 0}, 0, 90, PM_PF_MIN_EXCL, NULL,
     "half-angle where the intensity reaches 0 (smoothstep in cos θ between)"},
    PM_PARAM_END};

const pm_light_ops pm_spot_light_ops = {
    .name = "spot", .params = params, .params_size = sizeof(spot_params), .delta = true,
    .doc = "a spot light: a point light limited to a cone with a smooth edge",
    .sample_li = sample_li, .sample_le = sample_le, .power = power, .prepare = prepare,
    .bounds_point = bounds_point, .pdf_le = pdf_le, .aim = PM_LIGHT_AIM_DIRECTION, .le_origin = le_origin,
    .le_toward = pm_light_point_le_toward,
};
