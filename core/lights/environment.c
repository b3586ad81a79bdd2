/* environment.c — the environment light: radiance arriving from infinitely far away in every
 * direction, either uniform ("radiance") or from a lat-long image ("file", loaded through
 * OpenImageIO into the description's texture table, so the scene hash covers its pixels). It
 * owns its parameter struct and table, the "radiance or file" check, its image loading, its
 * built data (rotation, the importance distribution, the emission disc) and the "can it reach
 * the camera" analysis.
 *
 * Lat-long convention (light space, before "transform.rotate_deg", which rotates it like a
 * shape: about x, then y, then z): +Y is up; the image's top row looks at +Y, its bottom row
 * at -Y, row v ∈ [0,1] at θ = π·v from +Y; column u ∈ [0,1] at φ = 2π·u measured from -Z toward
 * +X (u = 0 and 1: -Z, 0.25: +X, 0.5: +Z, 0.75: -X), so seen from inside the image is not
 * mirrored. Each texel is constant over its cell (no filtering), so sampling and lookup agree.
 *
 * Sampling: a direction is drawn from a 2-D piecewise-constant distribution over the texels
 * weighted by luminance × the texel's solid angle (2π/W · (cos θ0 - cos θ1), i.e. luminance ×
 * sin θ); its density in solid angle is p(u, v) / (2π² sin θ). Uniform environments sample the
 * sphere uniformly. Shadow rays to it are rays to infinity.
 *
 * Photons: the direction by the same distribution, the origin uniform on a disc of the
 * geometry's bounding-sphere radius R perpendicular to it, 2R out from the sphere's centre;
 * each carries L(ω)·πR²/pdf(ω), so the emitted power is πR²·∫L dω (the flux through the disc).
 *
 * Closed rooms: when no random walk from the camera position (rays reflected back into the
 * side they came from, passing through dielectrics) escapes the geometry, the light cannot
 * reach what the camera sees: it is switched off (no power, no samples) and the render says so. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../pm_limits.h"
#include "../pm_oiio.h"
#include "light_util.h"

/* The parameters (the table below). The image "file" names is loaded by proto into the
 * description's texture table (PM_PF_IMAGE): the light gets it as l->image. */
typedef struct {
    rgb radiance;
    float scale;
    float3 rotate_deg;
    char file[PM_PARAM_STRLEN];
} env_params;
PM_LIGHT_PARAMS(env_params)
#define LP(f) offsetof(env_params, f)

static const pm_param params[] = {
    {"radiance", PM_P_RGB, LP(radiance), {0, 0, 0}, 0, 1e9, 0, NULL,
     "uniform radiance from every direction (W/(m²·sr)); give this or file"},
    {"file", PM_P_STRING, LP(file), {0, 0, 0}, 0, 0, PM_PF_IMAGE, NULL,
     "lat-long image (EXR, HDR, ...; linear) relative to the scene file's directory; give this or radiance"},
    {"scale", PM_P_FLOAT, LP(scale), {1, 0, 0}, 0, 1e9, 0, NULL, "multiplies the radiance or the image"},
    {"transform.rotate_deg", PM_P_VEC3, LP(rotate_deg), {0, 0, 0}, -3600, 3600, 0, NULL,
     "rotation of the environment about x, then y, then z (degrees)"},
    PM_PARAM_END};

/* Exactly one of radiance and file (bit i of given: params[i] was in the input). */
static int check(const void *prm, uint64_t given, const char **param, const char **message)
{
    bool rad = given >> (pm_params_find(params, "radiance") - params) & 1;
    bool file = given >> (pm_params_find(params, "file") - params) & 1;
    if (rad && file) {
        *param = "file";
        *message = "give either radiance or file, not both";
        return -1;
    }
    if (!rad && !file) {
        *param = NULL;
        *message = "an environment light needs radiance or file";
        return -1;
    }
    return 0;
}

enum { WALKS = 1024, WALK_DEPTH = 16 };

typedef struct {
    const pm_texture *tex;   /* the image, or NULL for a uniform environment */
    rgb L;                   /* uniform radiance (scaled) */
    float scale;
    float m[3][3];           /* light space to world (a rotation) */
    pm_distrib2d dist;       /* image: over texels by luminance × solid angle */
    bool have_dist;
    rgb integral;            /* ∫ L dω */
    float3 c;                /* emission disc: the geometry's bounding sphere */
    float R;
    bool blocked;            /* cannot reach the camera: emits nothing */
} env_data;

static float3 to_world(const env_data *e, float3 v)
{
    return f3(e->m[0][0] * v.x + e->m[0][1] * v.y + e->m[0][2] * v.z, e->m[1][0] * v.x + e->m[1][1] * v.y + e->m[1][2] * v.z,
              e->m[2][0] * v.x + e->m[2][1] * v.y + e->m[2][2] * v.z);
}
static float3 to_light(const env_data *e, float3 v)
{
    return f3(e->m[0][0] * v.x + e->m[1][0] * v.y + e->m[2][0] * v.z, e->m[0][1] * v.x + e->m[1][1] * v.y + e->m[2][1] * v.z,
              e->m[0][2] * v.x + e->m[1][2] * v.y + e->m[2][2] * v.z);
}

/* World direction (toward the sky) of image coordinates (u, v) ∈ [0,1]². */
static float3 dir_of_uv(const env_data *e, pm_float2 uv, float *sin_t)
{
    float th = PM_PI * uv.v, ph = 2.0f * PM_PI * uv.u;
    float st = sinf(th), ct = cosf(th);
    *sin_t = st;
    return f3_norm(to_world(e, f3(st * sinf(ph), ct, -st * cosf(ph))));
}

static pm_float2 uv_of_dir(const env_data *e, float3 w, float *sin_t)
{
    float3 l = to_light(e, w);
    float y = pm_clampf(l.y, -1.0f, 1.0f);
    float ph = atan2f(l.x, -l.z);
    if (ph < 0.0f) ph += 2.0f * PM_PI;
    *sin_t = sqrtf(fmaxf(0.0f, l.x * l.x + l.z * l.z));
    pm_float2 uv = {ph * PM_INV_2PI, acosf(y) * PM_INV_PI};
    if (uv.u >= 1.0f) uv.u = 0.0f;
    return uv;
}

static rgb texel_at(const env_data *e, pm_float2 uv)
{
    const pm_texture *t = e->tex;
    int x = (int)(uv.u * (float)t->width), y = (int)(uv.v * (float)t->height);
    x = x < 0 ? 0 : (x >= t->width ? t->width - 1 : x);
    y = y < 0 ? 0 : (y >= t->height ? t->height - 1 : y);
    const float *p = t->px + 3 * ((size_t)y * (size_t)t->width + (size_t)x);
    return f3_scale(f3(p[0], p[1], p[2]), e->scale);
}

/* Radiance arriving from world direction w (toward the sky). */
static rgb radiance_from(const env_data *e, float3 w)
{
    if (!e->tex) return e->L;
    float st;
    return texel_at(e, uv_of_dir(e, w, &st));
}

/* A direction toward the sky with its solid-angle density and radiance. */
static bool sample_dir(const env_data *e, pm_float2 u, float3 *w, float *pdf, rgb *L)
{
    if (!e->tex) {
        *w = pm_sample_uniform_sphere(u);
        *pdf = 1.0f / (4.0f * PM_PI);
        *L = e->L;
        return !f3_is_zero(e->L);
    }
    if (!e->have_dist) return false;
    float puv, st;
    pm_float2 uv = pm_distrib2d_sample(&e->dist, u, &puv);
    *w = dir_of_uv(e, uv, &st);
    if (!(puv > 0.0f) || !(st > 0.0f)) return false;
    *pdf = puv / (2.0f * PM_PI * PM_PI * st);
    *L = texel_at(e, uv);
    return isfinite(*pdf);
}

static float pdf_dir(const env_data *e, float3 w)
{
    if (!e->tex) return f3_is_zero(e->L) ? 0.0f : 1.0f / (4.0f * PM_PI);
    if (!e->have_dist) return 0.0f;
    float st;
    pm_float2 uv = uv_of_dir(e, w, &st);
    if (!(st > 0.0f)) return 0.0f;
    return pm_distrib2d_pdf(&e->dist, uv) / (2.0f * PM_PI * PM_PI * st);
}

static bool sample_li(const pm_light *l, float3 p, pm_float2 u, pm_light_li_sample *out)
{
    const env_data *e = l->priv;
    if (!e || e->blocked) return false;
    float3 w;
    float pdf;
    rgb L;
    if (!sample_dir(e, u, &w, &pdf, &L) || f3_is_zero(L)) return false;
    out->wi = w;
    out->dist = INFINITY; /* shadow rays go to infinity */
    out->p = f3_madd(p, w, f3_len(f3_sub(p, e->c)) + 4.0f * e->R);
    out->li = L;
    out->pdf = pdf;
    out->delta = false;
    return true;
}

static float pdf_li(const pm_light *l, float3 p, float3 wi, float3 q, float3 nq)
{
    const env_data *e = l->priv;
    return e && !e->blocked ? pdf_dir(e, wi) : 0.0f;
}

/* w points away from the light, i.e. along the ray that escaped: the sky is at -w. */
static rgb le(const pm_light *l, float3 q, float3 nq, float3 w)
{
    const env_data *e = l->priv;
    return e && !e->blocked ? radiance_from(e, f3_neg(w)) : f3s(0.0f);
}

static bool sample_le(const pm_light *l, const pm_scene *s, pm_float2 u1, pm_float2 u2, pm_light_le_sample *out)
{
    const env_data *e = l->priv;
    if (!e || e->blocked) return false;
    float3 w;
    float pdf;
    rgb L;
    if (!sample_dir(e, u2, &w, &pdf, &L) || f3_is_zero(L)) return false;
    pm_frame f = pm_frame_from_normal(w);
    pm_float2 d = pm_sample_concentric_disc(u1);
    float3 centre = f3_madd(e->c, w, 2.0f * e->R);
    out->p = f3_add(centre, f3_add(f3_scale(f.s, d.u * e->R), f3_scale(f.t, d.v * e->R)));
    out->n = f3s(0.0f);
    out->dir = f3_neg(w);
    out->weight = f3_scale(L, PM_PI * e->R * e->R / pdf);
    return f3_is_finite(out->weight);
}

/* The density of sample_le's direction (the sky is at -dir): pdf_dir, whatever the origin. */
static double pdf_le(const pm_light *l, const pm_light_le_sample *smp)
{
    const env_data *e = l->priv;
    return e && !e->blocked ? (double)pdf_dir(e, f3_neg(smp->dir)) : 0.0;
}

static rgb power(const pm_light *l, const pm_scene *s)
{
    const env_data *e = l->priv;
    if (!e || e->blocked) return f3s(0.0f);
    return f3_scale(e->integral, PM_PI * e->R * e->R);
}

/* Does some random walk from `from` leave the geometry? Walks reflect back into the side they
 * arrived from (uniform hemisphere) and pass straight through dielectrics. Deterministic. */
static bool escapes(const pm_scene *s, float3 from)
{
    for (uint32_t i = 0; i < WALKS; i++) {
        pm_sampler sm = pm_sampler_make(0x656e76u, PM_DOMAIN_TEST, 0x656e76u, i);
        float3 o = from, d = pm_sample_uniform_sphere(pm_next2(&sm));
        for (int k = 0; k < WALK_DEPTH; k++) {
            pm_hit hit;
            if (!pm_scene_intersect(s, o, d, INFINITY, &hit)) return true;
            if (!(hit.mat && (pm_material_flags(hit.mat) & PM_BSDF_TRANSMISSION))) {
                float3 n = f3_dot(d, hit.ng) < 0.0f ? hit.ng : f3_neg(hit.ng);
                pm_frame fr = pm_frame_from_normal(n);
                d = pm_frame_to_world(&fr, pm_sample_uniform_hemisphere(pm_next2(&sm)));
            }
            o = pm_scene_spawn(s, &hit, d);
        }
    }
    return false;
}

static pm_status prepare(pm_light *l, const pm_scene *s, int index, pm_error *err)
{
    char field[64];
    snprintf(field, sizeof field, "lights[%d]", index);
    env_data *e = calloc(1, sizeof *e);
    if (!e) return pm_error_set(err, PM_ERR_NOMEM, field, "%s: out of memory", field);
    l->priv = e;
    const env_params *prm = prm_of(l);
    pm_xform x = pm_xform_trs(f3s(0.0f), prm->rotate_deg, f3s(1.0f));
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) e->m[i][j] = x.m[i][j];
    e->scale = prm->scale;
    e->c = s->has_geometry ? s->geo_center : f3s(0.0f);
    e->R = s->has_geometry && s->geo_radius > 0.0f ? s->geo_radius : 1.0f;
    int ti = l->image - 1;
    if (ti >= 0) {
        if (ti >= s->textures.n || !s->textures.tex[ti].px)
            return pm_error_set(err, PM_ERR_INVALID, field, "%s: the environment image (texture %d) is missing", field, ti);
        e->tex = &s->textures.tex[ti];
        int W = e->tex->width, H = e->tex->height;
        float *w = malloc(sizeof(float) * (size_t)W * (size_t)H);
        if (!w) return pm_error_set(err, PM_ERR_NOMEM, field, "%s: out of memory", field);
        double acc[3] = {0, 0, 0};
        for (int y = 0; y < H; y++) {
            /* The row's solid angle per texel: 2π/W · (cos θ0 - cos θ1). */
            double dom = 2.0 * M_PI / W * (cos(M_PI * y / H) - cos(M_PI * (y + 1) / H));
            for (int xx = 0; xx < W; xx++) {
                const float *p = e->tex->px + 3 * ((size_t)y * (size_t)W + (size_t)xx);
                rgb c = f3_scale(f3(p[0], p[1], p[2]), e->scale);
                for (int k = 0; k < 3; k++) acc[k] += dom * (double)(k == 0 ? c.x : k == 1 ? c.y : c.z);
                /* Luminance, or the mean for colours luminance misses (never negative here). */
                float lum = fmaxf(rgb_luminance(c), 1e-3f * f3_avg(c));
                w[(size_t)y * W + xx] = (float)(lum * dom);
            }
        }
        e->integral = f3((float)acc[0], (float)acc[1], (float)acc[2]);
        e->have_dist = pm_distrib2d_init(&e->dist, w, W, H) == 0;
        free(w);
        if (!e->have_dist) e->integral = f3s(0.0f); /* all black (or out of memory: nothing sampled) */
    } else {
        e->L = f3_scale(prm->radiance, e->scale);
        e->integral = f3_scale(e->L, 4.0f * PM_PI);
    }
    if (s->has_geometry && !escapes(s, s->camera.position)) e->blocked = true;
    return PM_OK;
}

static void release(pm_light *l)
{
    env_data *e = l->priv;
    if (!e) return;
    if (e->have_dist) pm_distrib2d_free(&e->dist);
    free(e);
    l->priv = NULL;
}

const pm_light_ops pm_environment_light_ops = {
    .name = "environment", .params = params, .params_size = sizeof(env_params), .check = check,
    .delta = false, .infinite = true,
    .doc = "light from infinitely far away in every direction: uniform radiance or a lat-long image",
    .sample_li = sample_li, .pdf_li = pdf_li, .le = le, .sample_le = sample_le, .power = power,
    .prepare = prepare, .release = release, .pdf_le = pdf_le, /* not aimed (PM_LIGHT_AIM_NONE) */
};

/* ---- public ---- */

int pm_scene_env_light(const pm_scene *s) { return s->env_light; }

bool pm_environment_blocked(const pm_light *l)
{
    const env_data *e = l->type == PM_LIGHT_ENVIRONMENT ? l->priv : NULL;
    return e && e->blocked;
}

void pm_environment_info(const pm_light *l, int *width, int *height)
{
    const env_data *e = l->type == PM_LIGHT_ENVIRONMENT ? l->priv : NULL;
    *width = e && e->tex ? e->tex->width : 0;
    *height = e && e->tex ? e->tex->height : 0;
}

pm_status pm_environment_load(pm_texture_table *tt, const char *path, const char *name, int *index, pm_error *err)
{
    *index = -1;
    char msg[200];
    int w = 0, h = 0;
    float *px = NULL;
    if (pm_oiio_read_rgbf(path, &w, &h, &px, msg, sizeof msg) != 0)
        return pm_error_set(err, PM_ERR_NOT_FOUND, "", "cannot read image \"%.100s\": %s", name, msg);
    if ((long long)w * h > PM_MAX_TEXTURE_PIXELS) {
        free(px);
        return pm_error_set(err, PM_ERR_TOO_LARGE, "", "image \"%.100s\" is %d x %d, more than %lld pixels", name, w, h,
                            (long long)PM_MAX_TEXTURE_PIXELS);
    }
    size_t n = (size_t)w * (size_t)h;
    for (size_t i = 0; i < 3 * n; i++)
        if (!(px[i] >= 0.0f) || !isfinite(px[i])) {
            size_t t = i / 3;
            free(px);
            return pm_error_set(err, PM_ERR_INVALID, "",
                                "image \"%.100s\": pixel (%zu, %zu) is negative or not finite (radiance must be >= 0)",
                                name, t % (size_t)w, t / (size_t)w);
        }
    pm_texture t;
    memset(&t, 0, sizeof t);
    t.kind = PM_TEX_IMAGE;
    snprintf(t.file, sizeof t.file, "%s", name);
    t.width = w;
    t.height = h;
    t.px = px;
    int i = pm_texture_table_add(tt, &t); /* takes the pixels (frees them on failure) */
    if (i < 0) return pm_error_set(err, PM_ERR_TOO_LARGE, "", "too many images (at most %d textures)", PM_MAX_TEXTURES);
    *index = i;
    return PM_OK;
}
