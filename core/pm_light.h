/* pm_light.h — light sources as the integrators and the photon tracer see them. Each light can
 * be sampled from a shading point (next-event estimation), sampled for emission (photon and
 * light tracing), evaluated where a ray hits it, and reports its power. The built scene owns
 * the lights and a distribution over them by power. */
#ifndef PM_LIGHT_H
#define PM_LIGHT_H

#include <stdbool.h>

#include "pm_math.h"
#include "pm_rng.h"
#include "pm_scene.h"

typedef struct pm_light pm_light;

typedef struct {
    float3 wi;      /* unit direction from the shading point toward the light */
    float dist;     /* distance to the sampled point (INFINITY for directional) */
    float3 p;       /* sampled point on the light (for visibility) */
    rgb li;         /* radiance (or, for delta lights, irradiance-like term) arriving along -wi */
    float pdf;      /* solid-angle density; for delta lights 1 */
    bool delta;     /* point, spot, directional: cannot be hit by BSDF sampling */
} pm_light_li_sample;

typedef struct {
    float3 p;       /* emission origin */
    float3 n;       /* surface normal at origin (zero vector for point-like lights) */
    float3 dir;     /* emission direction */
    rgb weight;     /* Le · |cos| / (pdf_pos · pdf_dir): the flux carried per sample */
} pm_light_le_sample;

int pm_scene_nlights(const pm_scene *s);
const pm_light *pm_scene_light(const pm_scene *s, int i);
/* Choose a light in proportion to power; returns its index and probability. */
int pm_scene_sample_light(const pm_scene *s, float u, float *pmf);
float pm_scene_light_pmf(const pm_scene *s, int i);
/* Total emitted power (W, RGB). */
rgb pm_scene_total_power(const pm_scene *s);

pm_light_type pm_light_get_type(const pm_light *l);
bool pm_light_is_delta(const pm_light *l);
/* Seen by rays that escape the scene (the environment light). */
bool pm_light_is_infinite(const pm_light *l);
rgb pm_light_power(const pm_light *l);

/* Sample a direction toward the light from point p with normal n (n may be zero). */
bool pm_light_sample_li(const pm_light *l, float3 p, pm_float2 u, pm_light_li_sample *out);
/* Solid-angle density of pm_light_sample_li producing direction wi that hits the light at
 * point q with light normal nq (for MIS when a BSDF-sampled ray hits the light). */
float pm_light_pdf_li(const pm_light *l, float3 p, float3 wi, float3 q, float3 nq);
/* Radiance leaving the light at point q (normal nq) in direction w (pointing away). */
rgb pm_light_le(const pm_light *l, float3 q, float3 nq, float3 w);
/* Projection map of point and spot lights outside the scene's bounding sphere: true if
 * emission is aimed only at the cone subtending that sphere (photon weights scaled to match);
 * *fraction (optional) gets that cone's solid angle over the light's own emission cone. */
bool pm_light_projection(const pm_light *l, float *fraction);
/* Sample an emitted ray: u1 for the position, u2 for the direction. */
bool pm_light_sample_le(const pm_light *l, const pm_scene *s, pm_float2 u1, pm_float2 u2, pm_light_le_sample *out);

/* ---- emission densities and aimed emission (core/lights/ per type; core/photon/photon_aim.c) ----
 * How a light's emission can be aimed: NONE (photons only as sample_le draws them, e.g. the
 * environment; the default of a light type that says nothing); DIRECTION (an origin as
 * sample_le draws it, then any direction: point, spot, area, sphere, emissive); POSITION (one
 * direction, the origin any point of an emission plane: directional). */
typedef enum { PM_LIGHT_AIM_NONE, PM_LIGHT_AIM_DIRECTION, PM_LIGHT_AIM_POSITION } pm_light_aim;
pm_light_aim pm_light_aim_kind(const pm_light *l);
/* The density with which pm_light_sample_le produced smp: of smp->dir in solid angle given
 * smp->p and smp->n (DIRECTION; for NONE lights the marginal density of the direction), or of
 * smp->p per unit area of the emission plane (POSITION); 0 where the light never emits.
 * Negative when the light type has no such operation. smp->weight is not read. */
double pm_light_pdf_le(const pm_light *l, const pm_light_le_sample *smp);
/* Aimed emission, for DIRECTION and POSITION lights (false for NONE). le_origin: the origin
 * as sample_le draws it from u1 (p, n; for POSITION the emission plane: a point p of it and the
 * direction dir). le_toward: what a photon from o toward direction x (DIRECTION) or from point
 * x of the plane (POSITION) carries, as flux·k: its weight is flux · (float)(k / pdf) for the
 * density pdf x was drawn with (k: e.g. cos·A of a shape light, 1 for point-like ones); false
 * when the light emits nothing there. For every sample s of sample_le,
 * s.weight = le_toward(le_origin, s.dir or s.p) / pm_light_pdf_le(s). */
bool pm_light_le_origin(const pm_light *l, const pm_scene *s, pm_float2 u1, pm_light_le_sample *o);
bool pm_light_le_toward(const pm_light *l, const pm_light_le_sample *o, float3 x, rgb *flux, double *k);

/* The environment light (core/lights/environment.c): its index, or -1 when the scene has none. */
int pm_scene_env_light(const pm_scene *s);
/* True when the scene analysis found that the environment cannot reach the camera's
 * surroundings (a closed room): the light is off. */
bool pm_environment_blocked(const pm_light *l);
/* Size of the environment's image (0 x 0 for a uniform one). */
void pm_environment_info(const pm_light *l, int *width, int *height);

#endif
