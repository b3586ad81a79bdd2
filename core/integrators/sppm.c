/* sppm.c — stochastic progressive photon mapping (Hachisuka & Jensen 2009). Each pass:
 *   1. eye pass: one camera path per pixel through specular surfaces to its first
 *      non-specular hit, the pixel's visible point; emission seen and direct light (light
 *      sampling, shadow_rays per area light) are accumulated there;
 *   2. photon pass: sppm.photons_per_pass photons (a fresh, deterministic range of photon
 *      streams per pass), stored at their non-specular hits after the first one, in a photon
 *      map built for this pass only (memory stays bounded);
 *   3. gather: each visible point sums f·Φ of the photons within its radius R (tree order, so
 *      the sum is deterministic) inside the region of its surface there (pm_photon_region.h:
 *      the disc cut by PM_REGION_SECTORS tangent-plane rays at what stands on the surface and
 *      where the surface ends), scaled by π R² / A(R) for the region's area A(R), so that
 *      τ/(π R²) below divides this pass's flux by the area it was gathered over; then the
 *      pixel's statistics shrink the radius:
 *      N' = N + αM, R'² = R²·N'/(N + M), τ' = (τ + Φ)·R'²/R².
 *      Without the region, a visible point beside a wall or on a strip narrower than 2R (a door
 *      jamb) divided by the whole disc and read low by up to half, a bias that falls only as
 *      fast as R (issue 16, 16 passes, seed 1, indirect against the references: bench-real
 *      gap -4.5%, floor -3.6%, window -1.0%; cut at walls only -3.4%, window -0.2%; cut at
 *      walls and where the surface ends +0.7%, -0.2%, +1.2%, the window's change at its
 *      jambs and sill, the rest the run's noise). The region costs 17 rays per pixel and pass
 *      (up to PM_REGION_SECTORS (1 + PM_REGION_BISECT) more where the surface ends). A visible
 *      point on a glossy surface without a diffuse lobe (metal) keeps the whole disc: there the
 *      region's smaller area, fewer photons each weighted more, times a narrow lobe raised the
 *      error (bench-real metal, 8 passes: indirect -3.1% -> -0.7% but RMSE 0.057 -> 0.095;
 *      without the region on metal 0.057, -3.0%).
 * The pixel's radiance after k passes is Ld/k + τ/(π R² k). Caustic photons (paths L S+ D)
 * feed the caustic layer, the others the indirect layer; what is seen through specular
 * surfaces goes to the specular layer, as in the other integrators. render.spp is the number
 * of passes (stop.max_spp with a stop criterion); stop.max_seconds bounds the time. The
 * driver's pass loop runs the passes (begin, pass). */
#include <stdlib.h>
#include <string.h>

#include "../photon/pm_photon_trace.h"
#include "pm_chain.h"
#include "pm_light.h"
#include "pm_sampling.h"
#include "pm_integrator.h"
#include "photon/pm_photon_region.h"
#include "photon/pm_region_near.h"

typedef struct {
    /* this pass's visible point */
    float3 p, n, wo;     /* wo: world direction toward the eye */
    float3 ng;           /* geometric normal on the side of wo */
    const pm_material *mat;
    int shape;           /* the shape it lies on (pm_hit.shape) */
    pm_shade sh;
    rgb beta;
    bool valid, through_specular;
    /* per-pixel progressive statistics */
    float r2;
    double n_photons;
    rgb tau_c, tau_i;    /* caustic / other photon flux, radius-corrected */
    rgb ld, ld_spec;     /* accumulated emission + direct light (direct / specular layers) */
} sppm_pixel;

typedef struct {
    pm_render_ctx *rc;
    pm_film *film;
    sppm_pixel *px;
    int pass;
    const pm_photon_map *map;
    float alpha;
    bool black;          /* the lights emit no power: no photon passes */
    pm_scene_near_table *near; /* the small shapes for the regions' rays (pm_region_near.h), or NULL */
} sppm_ctx;

/* The eye pass's chain: emission seen and direct light at the visible point go to the
 * pixel's direct (or, through specular surfaces, specular) sums; the chain ends at the first
 * gathering hit, this pass's visible point. */
typedef struct {
    const pm_render_ctx *rc;
    pm_thread_ctx *tc;
    sppm_pixel *sp;
} eye_acc;

static void eye_emitted(void *ctx, rgb le, bool spec)
{
    sppm_pixel *sp = ((eye_acc *)ctx)->sp;
    if (spec) sp->ld_spec = f3_add(sp->ld_spec, le);
    else sp->ld = f3_add(sp->ld, le);
}

static pm_chain_next eye_visible(void *ctx, pm_sampler *s, const pm_hit *hit, const pm_shade *sh, float3 wo, rgb beta, bool spec)
{
    eye_acc *e = ctx;
    sppm_pixel *sp = e->sp;
    rgb ld = f3_mul(beta, pm_estimate_direct(e->rc, e->tc, s, hit, sh, e->rc->settings->shadow_rays, false));
    if (spec) sp->ld_spec = f3_add(sp->ld_spec, ld);
    else sp->ld = f3_add(sp->ld, ld);
    sp->p = hit->p;
    sp->n = sh->frame.n;
    sp->wo = wo;
    sp->ng = f3_dot(hit->ng, wo) >= 0.0f ? hit->ng : f3_neg(hit->ng);
    sp->mat = hit->mat;
    sp->shape = hit->shape;
    sp->sh = *sh;
    sp->beta = beta;
    sp->through_specular = spec;
    sp->valid = true;
    return PM_CHAIN_STOP;
}

static void eye_row(void *ctx, int64_t row, int thread_index)
{
    sppm_ctx *c = ctx;
    const pm_render_ctx *rc = c->rc;
    const pm_scene *scene = rc->scene;
    const pm_render_settings *rs = rc->settings;
    pm_thread_ctx *tc = &rc->threads[thread_index];
    pm_film *f = c->film;
    int y = (int)row;
    for (int x = 0; x < f->width; x++) {
        sppm_pixel *sp = &c->px[(size_t)y * f->width + x];
        int fx = f->x0 + x, fy = f->y0 + y;
        uint64_t pixel = (uint64_t)fy * (uint64_t)f->full_width + (uint64_t)fx;
        pm_sampler s = pm_sampler_make(rs->seed, PM_DOMAIN_PIXEL, pixel, (uint32_t)c->pass);
        pm_float2 pf = pm_next2(&s);
        pm_float2 pl = rc->camera->aperture > 0.0f ? pm_next2(&s) : (pm_float2){0.5f, 0.5f};
        float3 o, d;
        pm_camera_ray(rc->camera, (float)fx + pf.u, (float)fy + pf.v, pl, &o, &d);
        sp->valid = false;
        eye_acc e = {rc, tc, sp};
        pm_chain chain = {rs->max_depth, rs, tc, true, &e, eye_emitted, NULL, eye_visible};
        pm_chain_trace(&chain, scene, &s, o, d);
    }
}

typedef struct {
    const sppm_pixel *sp;
    const pm_region *reg;
    rgb phi_c, phi_i;
    double m;
} gather_acc;

static void visit_photon(void *ctx, const pm_photon *p, uint32_t index, float d2)
{
    gather_acc *g = ctx;
    float3 wi = pm_photon_dir(p);
    if (f3_dot(wi, g->sp->n) <= 0.0f) return; /* arrived from behind */
    if (!pm_photon_on_surface(p, g->sp->p, g->sp->n)) return; /* another surface (e.g. a thin wall's far side) */
    if (g->reg && !pm_region_contains(g->reg, p->pos[0] - g->sp->p.x, p->pos[1] - g->sp->p.y, p->pos[2] - g->sp->p.z)) return;
    float3 wl = pm_frame_to_local(&g->sp->sh.frame, wi);
    rgb f = g->sp->mat->type->eval(g->sp->mat->params, &g->sp->sh.sctx, g->sp->sh.wo_local, wl);
    rgb c = f3_mul(f, pm_photon_power(p));
    if (p->flags & PM_PHOTON_CAUSTIC) g->phi_c = f3_add(g->phi_c, c);
    else g->phi_i = f3_add(g->phi_i, c);
    g->m += 1.0;
}

static void gather_row(void *ctx, int64_t row, int thread_index)
{
    sppm_ctx *c = ctx;
    pm_film *f = c->film;
    int y = (int)row;
    for (int x = 0; x < f->width; x++) {
        size_t i = (size_t)y * f->width + x;
        sppm_pixel *sp = &c->px[i];
        if (sp->valid && c->map) {
            /* the region of surface around the visible point within R (see the top; not on
             * glossy-only surfaces, nor in auto's pilot: sppm.no_region, pm_render.h) */
            pm_region reg;
            float R = sqrtf(sp->r2), wreg = 1.0f;
            gather_acc g = {sp, NULL, f3s(0), f3s(0), 0.0};
            unsigned fl = pm_material_flags(sp->mat);
            bool glossy_only = ((fl & PM_BSDF_GLOSSY) && !(fl & PM_BSDF_DIFFUSE)) || c->rc->settings->sppm.no_region;
            if (!glossy_only) {
                /* the rays the primitives near the point decide are not traced (the same region:
                 * pm_region_near.h); every ray asked is counted, as before */
                c->rc->threads[thread_index].rays.visibility_rays +=
                    pm_region_of_scene_near(&reg, c->rc->scene, c->near, pm_scene_near_table_small(c->near, sp->shape), sp->p,
                                            sp->ng, R, true, NULL);
            }
            if (!glossy_only && reg.bounded) {
                g.reg = &reg;
                float a = pm_region_area(&reg, sp->r2);
                wreg = a > 0.0f ? PM_PI * sp->r2 / a : 0.0f;
            }
            pm_photon_map_range(c->map, sp->p, R, visit_photon, &g);
            g.phi_c = f3_scale(g.phi_c, wreg);
            g.phi_i = f3_scale(g.phi_i, wreg);
            if (g.m > 0.0) {
                double n_new = sp->n_photons + c->alpha * g.m;
                float ratio = (float)(n_new / (sp->n_photons + g.m));
                sp->tau_c = f3_scale(f3_add(sp->tau_c, f3_mul(sp->beta, g.phi_c)), ratio);
                sp->tau_i = f3_scale(f3_add(sp->tau_i, f3_mul(sp->beta, g.phi_i)), ratio);
                sp->r2 *= ratio;
                sp->n_photons = n_new;
            }
        }
        /* The film holds the current estimate: Ld/k + τ/(π R² k). */
        float k = (float)(c->pass + 1);
        float area = PM_PI * sp->r2;
        rgb lc = f3_scale(sp->tau_c, 1.0f / (area * k)), li = f3_scale(sp->tau_i, 1.0f / (area * k));
        rgb ld = f3_scale(sp->ld, 1.0f / k), ls = f3_scale(sp->ld_spec, 1.0f / k);
        float *L[5];
        for (int l = 0; l < 5; l++) L[l] = f->layers[l] + i * 3;
        rgb direct = ld, specular = ls, caustic = lc, indirect = li;
        /* A pixel's visible point can be direct in one pass and behind glass in another; the
         * photon terms are attributed by where this pass's point lies (an approximation only
         * for the split, never for the beauty sum). */
        if (sp->valid && sp->through_specular) {
            specular = f3_add(specular, f3_add(lc, li));
            caustic = indirect = f3s(0.0f);
        }
        rgb beauty = f3_add(f3_add(direct, specular), f3_add(caustic, indirect));
        rgb v[5] = {beauty, direct, specular, caustic, indirect};
        for (int l = 0; l < 5; l++) pm_film_store3(L[l], v[l].x, v[l].y, v[l].z); /* previews read it */
    }
}

/* Once per render: the pixels' statistics at the initial radius, and the decisions. */
static pm_status begin(pm_render_ctx *rc, pm_film *film, pm_error *err)
{
    pm_render_job *job = rc->job;
    const pm_render_settings *rs = rc->settings;
    const pm_scene *scene = rc->scene;
    size_t npx = (size_t)film->width * film->height;
    if (film->nlayers < 5) return pm_error_set(err, PM_ERR_INTERNAL, "", "sppm needs 5 layers");
    sppm_ctx *c = calloc(1, sizeof *c);
    sppm_pixel *px = calloc(npx, sizeof *px);
    if (!c || !px) {
        free(c);
        free(px);
        return pm_error_set(err, PM_ERR_NOMEM, "render", "out of memory for %zu pixels", npx);
    }
    *c = (sppm_ctx){rc, film, px, 0, NULL, rs->sppm.alpha, false, NULL};
    rc->data = c;
    c->near = pm_scene_near_table_build(scene); /* once per render; NULL: every region ray traced */
    uint64_t per_pass = rs->sppm.photons_per_pass;
    float r0 = rs->sppm.initial_radius;
    if (!(r0 > 0.0f)) {
        /* Radius that would hold 20 photons of one pass spread evenly over all surfaces:
         * small enough to keep caustics sharp, and the progressive statistics average the
         * noise out over passes. */
        float A = pm_scene_surface_area(scene);
        r0 = sqrtf(20.0f * A / (PM_PI * (float)per_pass));
        if (!(r0 > 0.0f) || !isfinite(r0)) r0 = pm_scene_radius(scene) * 0.05f;
        pm_stats_decide(&job->stats, "sppm initial radius %.4g (from scene area and photons per pass)", r0);
    }
    for (size_t i = 0; i < npx; i++) px[i].r2 = r0 * r0;
    c->black = f3_is_zero(pm_scene_total_power(scene));
    if (c->black) pm_stats_decide(&job->stats, "skipped photon passes: the lights emit no power");
    pm_note_env_decisions(rc);
    if (rs->stop.target_error > 0.0f)
        pm_stats_decide(&job->stats, "sppm has no error estimate: stop.target_error is ignored (use max_seconds or spp)");
    return PM_OK;
}

/* One pass: the eye pass, this pass's photons, the gather. */
static pm_status pass(pm_render_ctx *rc, pm_film *film, int pass, int64_t deadline_ns, pm_error *err)
{
    sppm_ctx *c = rc->data;
    const pm_render_settings *rs = rc->settings;
    const atomic_int *cancel = rc->job->progress ? &rc->job->progress->cancel : NULL;
    uint64_t per_pass = rs->sppm.photons_per_pass;
    c->pass = pass;
    pm_pool_run(rc->pool, film->height, eye_row, c, cancel);
    pm_photon_map *map = NULL;
    if (!c->black) {
        pm_status st = pm_photon_pass(rc->scene, &rs->photons, rs->seed, (uint64_t)pass * per_pass, per_pass, rc->pool, cancel,
                                      &map, err);
        if (st != PM_OK) return st;
        rc->job->stats.photons_emitted += per_pass;
    }
    c->map = map;
    pm_pool_run(rc->pool, film->height, gather_row, c, cancel);
    c->map = NULL;
    pm_photon_map_free(map);
    return PM_OK;
}

static void cleanup(pm_render_ctx *rc)
{
    sppm_ctx *c = rc->data;
    if (c) {
        free(c->px);
        pm_scene_near_table_free(c->near);
    }
    free(c);
    rc->data = NULL;
}

static const pm_image_passes sppm_passes = {.begin = begin, .pass = pass};

const pm_integrator_type pm_integrator_sppm = {
    .name = "sppm", .cleanup = cleanup, .passes = &sppm_passes,
    .doc = "stochastic progressive photon mapping: eye and photon passes with shrinking radii (consistent)",
    .layers = pm_component_layers, .kind = PM_INTEGRATOR_WHOLE_IMAGE,
};
