/* point.c — the isotropic point light: a delta light, one shadow ray per shading point.
 * Emission is uniform on the sphere of directions, or, when the light is outside the scene's
 * bounding sphere (a projection map, set by prepare), uniform in the cone that sphere
 * subtends, each photon carrying I times the cone's solid angle: no photon is wasted on
 * directions that cannot hit anything, and the emitted power stays exact. Aimed emission
 * (pdf_le, le_origin, le_toward): any direction from the position, with the intensity. */
#include "light_util.h"

/* The parameters (its table below). */
typedef struct {
    float3 position;
    rgb intensity;
} point_params;
PM_LIGHT_PARAMS(point_params)
#define LP(f) offsetof(point_params, f)

static bool sample_li(const pm_light *l, float3 p, pm_float2 u, pm_light_li_sample *out)
{
    float3 d = f3_sub(prm_of(l)->position, p);
    float dist2 = f3_len2(d);
    if (!(dist2 > 0.0f)) return false;
    float dist = sqrtf(dist2);
    out->wi = f3_scale(d, 1.0f / dist);
    out->dist = dist;
    out->p = prm_of(l)->position;
    out->li = f3_scale(prm_of(l)->intensity, 1.0f / dist2);
    out->pdf = 1.0f;
    out->delta = true;
    return isfinite(out->li.x);
}

static bool sample_le(const pm_light *l, const pm_scene *s, pm_float2 u1, pm_float2 u2, pm_light_le_sample *out)
{
    out->p = prm_of(l)->position;
    out->n = f3s(0.0f);
    if (l->proj) {
        double omc = l->proj_omc;
        out->dir = pm_light_sample_cone(&l->proj_frame, omc, u2);
        out->weight = f3_scale(prm_of(l)->intensity, (float)(2.0 * M_PI * omc));
        return true;
    }
    out->dir = pm_sample_uniform_sphere(u2);
    out->weight = f3_scale(prm_of(l)->intensity, 4.0f * PM_PI);
    return true;
}

/* The density of sample_le's direction: uniform in the projection cone, else on the sphere. */
static double pdf_le(const pm_light *l, const pm_light_le_sample *smp)
{
    return l->proj ? pm_light_cone_pdf(l->proj_frame.n, l->proj_omc, smp->dir) : 1.0 / (4.0 * M_PI);
}

/* Aimed emission: from the position toward any direction x with the intensity there. */
static bool le_origin(const pm_light *l, const pm_scene *s, pm_float2 u1, pm_light_le_sample *o)
{
    return pm_light_point_le_origin(prm_of(l)->position, o);
}

static rgb power(const pm_light *l, const pm_scene *s) { return f3_scale(prm_of(l)->intensity, 4.0f * PM_PI); }

static pm_status prepare(pm_light *l, const pm_scene *s, int index, pm_error *err)
{
    pm_light_projection_prepare(l, s, prm_of(l)->position, 2.0);
    return PM_OK;
}

static bool bounds_point(const void *prm, float3 *p)
{
    *p = ((const point_params *)prm)->position;
    return true;
}

static const pm_param params[] = {
    {"position", PM_P_VEC3, LP(position), {0, 0, 0}, -LIGHT_BIG, LIGHT_BIG, LIGHT_REQ, NULL, "position"},
    {"intensity", PM_P_RGB, LP(intensity), {1, 1, 1}, 0, 1e15, LIGHT_REQ, NULL, "radiant intensity (W/sr)"},
    PM_PARAM_END};

const pm_light_ops pm_point_light_ops = {
    .name = "point", .params = params, .params_size = sizeof(point_params), .delta = true,
    .doc = "an isotropic point light",
    .sample_li = sample_li, .sample_le = sample_le, .power = power, .prepare = prepare,
    .bounds_point = bounds_point, .pdf_le = pdf_le, .aim = PM_LIGHT_AIM_DIRECTION, .le_origin = le_origin,
    .le_toward = pm_light_point_le_toward,
};
