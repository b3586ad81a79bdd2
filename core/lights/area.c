/* area.c — the rectangular area light: a one-sided quad of uniform radiance, emitting on the
 * side of edge1 × edge2. Point sampling is uniform by area (converted to solid angle);
 * emission is a uniform point and a cosine-weighted direction. */
#include "light_util.h"

/* The parameters (its table below): the quad and its radiance. */
typedef struct {
    float3 origin, edge1, edge2;
    rgb radiance;
} area_params;
PM_LIGHT_PARAMS(area_params)
#define LP(f) offsetof(area_params, f)

static bool sample_li(const pm_light *l, float3 p, pm_float2 u, pm_light_li_sample *out)
{
    float3 q = pm_sample_rectangle(prm_of(l)->origin, prm_of(l)->edge1, prm_of(l)->edge2, u);
    float3 d = f3_sub(q, p);
    float dist2 = f3_len2(d);
    if (!(dist2 > 0.0f)) return false;
    float dist = sqrtf(dist2);
    float3 wi = f3_scale(d, 1.0f / dist);
    float cos_l = -f3_dot(wi, l->normal);
    if (cos_l <= 0.0f) return false; /* the back of the light */
    out->wi = wi;
    out->dist = dist;
    out->p = q;
    out->li = prm_of(l)->radiance;
    out->pdf = dist2 / (cos_l * l->area);
    out->delta = false;
    return isfinite(out->pdf) && out->pdf > 0.0f;
}

static float pdf_li(const pm_light *l, float3 p, float3 wi, float3 q, float3 nq)
{
    float cos_l = -f3_dot(wi, l->normal);
    if (cos_l <= 0.0f) return 0.0f;
    return f3_len2(f3_sub(q, p)) / (cos_l * l->area);
}

static rgb le(const pm_light *l, float3 q, float3 nq, float3 w)
{
    return f3_dot(w, l->normal) > 0.0f ? prm_of(l)->radiance : f3s(0.0f);
}

static bool sample_le(const pm_light *l, const pm_scene *s, pm_float2 u1, pm_float2 u2, pm_light_le_sample *out)
{
    out->p = pm_sample_rectangle(prm_of(l)->origin, prm_of(l)->edge1, prm_of(l)->edge2, u1);
    return pm_light_emit_cosine(out, l->normal, u2, prm_of(l)->radiance, l->area);
}

static rgb power(const pm_light *l, const pm_scene *s) { return pm_light_diffuse_power(prm_of(l)->radiance, l->area); }

static void shape(const void *params, pm_shape_desc *d)
{
    const area_params *prm = params;
    d->type = PM_SHAPE_QUAD;
    d->prm.origin = prm->origin;
    d->prm.edge1 = prm->edge1;
    d->prm.edge2 = prm->edge2;
}

static pm_status prepare(pm_light *l, const pm_scene *s, int index, pm_error *err)
{
    l->normal = f3_norm(f3_cross(prm_of(l)->edge1, prm_of(l)->edge2));
    return PM_OK;
}

#define RAD_MAX 1e9
static const pm_param params[] = {
    {"shape.type", PM_P_STRING, 0, {0, 0, 0}, 0, 0, LIGHT_REQ, NULL, "\"quad\" (the emitting shape)"},
    {"shape.origin", PM_P_VEC3, LP(origin), {0, 0, 0}, -LIGHT_BIG, LIGHT_BIG, LIGHT_REQ, NULL, "quad corner"},
    {"shape.edge1", PM_P_VEC3, LP(edge1), {1, 0, 0}, -LIGHT_BIG, LIGHT_BIG, LIGHT_REQ, NULL,
     "quad edge; emits toward edge1 × edge2"},
    {"shape.edge2", PM_P_VEC3, LP(edge2), {0, 0, 1}, -LIGHT_BIG, LIGHT_BIG, LIGHT_REQ, NULL, "quad edge"},
    {"radiance", PM_P_RGB, LP(radiance), {1, 1, 1}, 0, RAD_MAX, LIGHT_REQ, NULL, "emitted radiance (W/(m²·sr))"},
    PM_PARAM_END};

const pm_light_ops pm_area_light_ops = {
    .name = "area", .params = params, .params_size = sizeof(area_params),
    .doc = "a one-sided rectangular area light (visible to camera rays)",
    .sample_li = sample_li, .pdf_li = pdf_li, .le = le, .sample_le = sample_le, .power = power,
    .prepare = prepare, .shape = shape,
    PM_LIGHT_SHAPE_AIM,
};
