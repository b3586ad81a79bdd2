/* photonmap.c — Jensen's full two-pass method. Camera rays follow specular surfaces (that is
 * the "specular" layer); at the first non-specular hit x1:
 *   direct   light sampling with shadow_rays rays per area light (one for delta lights);
 *   caustic  the caustic map's estimate (paths L S+ D) with x1's BSDF;
 *   indirect final gathering: fg_rays stratified BSDF-sampled rays; each follows specular
 *            surfaces without counting emission (that is direct light or a caustic, both
 *            counted above) and, at the first non-specular hit y, takes the global map's
 *            estimate toward x1 — or, on purely diffuse surfaces, the nearest precomputed
 *            irradiance record with a matching normal (Christensen 1999), one lookup.
 * The layers direct, specular, caustic and indirect sum to beauty. */
#include "pm_light.h"
#include "pm_sampling.h"
#include "guided.h"
#include "pm_chain.h"
#include "photon_common.h"

/* A final-gather ray's chain: at its first gathering hit y, the global map's estimate toward
 * x1 (or y's precomputed irradiance record); emission along it is not counted (that is direct
 * light or a caustic, both counted at x1). */
typedef struct {
    const pm_render_ctx *rc;
    pm_thread_ctx *tc;
    float *dist;
    rgb l;
} gather_acc;

static void gather_surface(void *ctx, const pm_hit *hit, int k)
{
    gather_acc *g = ctx;
    if (k == 1) *g->dist = hit->t;
}

static pm_chain_next gather_at(void *ctx, pm_sampler *s, const pm_hit *hit, const pm_shade *sh, float3 wo, rgb beta, bool spec)
{
    gather_acc *g = ctx;
    const pm_render_ctx *rc = g->rc;
    const pm_pm_data *pd = rc->data;
    const pm_render_settings *rs = rc->settings;
    if (pd->maps->irradiance && rs->fg_precomputed && !(pm_material_flags(hit->mat) & PM_BSDF_GLOSSY)) {
        rgb l;
        if (pm_pm_precomputed(rc, g->tc, hit, sh, &l)) {
            g->l = f3_mul(beta, l);
            return PM_CHAIN_STOP;
        }
    }
    g->l = f3_mul(beta, pm_pm_estimate_gather(rc, g->tc, pd->maps->global, rs->photons.estimate, pd->maps->global_radius, hit,
                                              sh));
    return PM_CHAIN_STOP;
}

/* One final-gather ray from hit in world direction wi: radiance arriving from the global map;
 * *dist receives the distance to the first surface hit (INFINITY if none). */
static rgb gather_ray(const pm_render_ctx *rc, pm_thread_ctx *tc, pm_sampler *s, const pm_hit *from, float3 wi, float *dist)
{
    gather_acc g = {rc, tc, dist, f3s(0.0f)};
    pm_chain c = {rc->settings->max_depth, rc->settings, tc, false, &g, NULL, dist ? gather_surface : NULL, gather_at};
    pm_chain_trace(&c, rc->scene, s, pm_scene_spawn(rc->scene, from, wi), wi);
    return g.l;
}

static rgb ic_radiance(const pm_render_ctx *rc, pm_thread_ctx *tc, pm_sampler *s, const pm_hit *from, float3 wi, float *dist)
{
    return gather_ray(rc, tc, s, from, wi, dist);
}

static pm_status prepare(pm_render_ctx *rc, pm_error *err)
{
    pm_status st = pm_pm_prepare(rc, true, err);
    if (st != PM_OK) return st;
    pm_pm_data *d = rc->data;
    const pm_render_settings *rs = rc->settings;
    bool lambertian = false;
    for (int i = 0; i < pm_scene_nmaterials(rc->scene); i++)
        if (pm_ic_usable(pm_scene_material(rc->scene, i))) lambertian = true;
    if (!rs->ic.enabled || !d->use_global) return PM_OK;
    if (!lambertian) {
        pm_stats_decide(&rc->job->stats, "no irradiance cache: no Lambertian surface");
        return PM_OK;
    }
    d->ics = (pm_ic_settings){rs->ic.a, rs->ic.rays, rs->ic.min_px, rs->ic.max_px, rs->ic.stride, rs->ic.gradients != 0,
                              rc->job->prep_deadline_ns, rc->job->deadline_ns};
    float3 lo, hi;
    pm_scene_bounds(rc->scene, &lo, &hi);
    d->ic = pm_ic_new(lo, hi);
    if (!d->ic) return pm_error_set(err, PM_ERR_NOMEM, "", "out of memory");
    pm_progress *pg = rc->job->progress;
    if (pg) {
        atomic_store(&pg->phase_start_ns, pm_now_ns());
        pm_progress_set_phase(pg, PM_PHASE_PREPROCESS);
    }
    st = pm_ic_fill(d->ic, rc, &d->ics, ic_radiance, rc->threads, pg ? &pg->cancel : NULL, err);
    if (st != PM_OK) return st;
    pm_stats_decide(&rc->job->stats, "irradiance cache: %zu records (a = %.3g, %d rays each%s)", pm_ic_count(d->ic),
                    d->ics.a, d->ics.rays, d->ics.gradients ? ", gradients" : "");
    if (pm_ic_min_rays(d->ic) < d->ics.rays)
        pm_stats_decide(&rc->job->stats, "irradiance cache: the finer levels' records got down to %d rays, not %d, to end within "
                        "the preprocessing budget (%.2f s from the job's start)", pm_ic_min_rays(d->ic), d->ics.rays,
                        (double)(rc->job->prep_deadline_ns - rc->job->start_ns) * 1e-9);
    if (pm_ic_finest_stride(d->ic) > 1)
        pm_stats_decide(&rc->job->stats, "irradiance cache: refined to a %d-pixel stride, not 1, before the job's deadline "
                        "(%.2f s from its start); final gathering fills in", pm_ic_finest_stride(d->ic),
                        (double)(rc->job->deadline_ns - rc->job->start_ns) * 1e-9);
    return PM_OK;
}

/* The camera path's chain: emission seen (direct, or specular through delta scattering), and
 * at each gathering hit x1 direct light, the caustic estimate and the indirect term. */
static pm_chain_next eye_gather(void *ctx, pm_sampler *s, const pm_hit *hit, const pm_shade *sh, float3 wo, rgb beta,
                                bool through_specular)
{
    pm_chain_eye *e = ctx;
    const pm_render_ctx *rc = e->rc;
    pm_thread_ctx *tc = e->tc;
    const pm_pm_data *pd = rc->data;
    const pm_render_settings *rs = rc->settings;
    unsigned flags = pm_material_flags(hit->mat);
    rgb ld = pm_estimate_direct(rc, tc, s, hit, sh, rs->shadow_rays, false);
    rgb lc = f3s(0.0f), lg = f3s(0.0f);
    if (pd->use_caustic)
        lc = pm_pm_estimate(rc, tc, pd->maps->caustic, rs->photons.caustic_estimate, pd->maps->caustic_radius, hit, sh);
    rgb e_ic;
    if (pd->use_global && pd->ic && pm_ic_usable(hit->mat) && pm_ic_lookup(pd->ic, pd->ics.a, hit->p, sh->frame.n, &e_ic)) {
        /* Cached indirect irradiance: a Lambertian BRDF turns it into radiance. */
        rgb f = hit->mat->type->eval(hit->mat->params, &sh->sctx, sh->wo_local, f3(0.0f, 0.0f, 1.0f));
        lg = f3_mul(f, e_ic);
    } else if (pd->use_global) {
        /* Stratified final gathering: a child stream over the gather rays. */
        pm_sampler gs = pm_sampler_child(s, PM_DOMAIN_GATHER, 0);
        rgb acc = f3s(0.0f);
        /* Photon-guided gathering for reflection-only materials (Jensen 1995). */
        bool guided = rs->fg_guided && !(flags & (PM_BSDF_TRANSMISSION | PM_BSDF_SPECULAR));
        pm_guide guide;
        if (guided)
            pm_guide_build(&guide, pd->maps->global, &pd->scratch[tc->index], hit->p, &sh->frame, rs->fg_guide_photons,
                           pd->maps->global_radius, rs->fg_guide_mix);
        for (int j = 0; j < rs->fg_rays; j++) {
            gs.index = (uint32_t)j;
            gs.dim = 0;
            float u1 = pm_next1(&gs);
            pm_float2 u2 = pm_next2(&gs);
            rgb weight;
            float3 wl;
            if (guided) {
                float pdf;
                wl = pm_guide_sample(&guide, u1, u2, &pdf);
                if (!(pdf > 0.0f)) continue;
                rgb f = hit->mat->type->eval(hit->mat->params, &sh->sctx, sh->wo_local, wl);
                weight = f3_scale(f, wl.z / pdf);
            } else {
                pm_bsdf_sample bs;
                if (!hit->mat->type->sample(hit->mat->params, &sh->sctx, sh->wo_local, u1, u2, &bs)) continue;
                if (bs.lobe & PM_BSDF_SPECULAR) continue; /* delta lobes are traced as "specular" below */
                wl = bs.wi;
                weight = bs.weight;
            }
            if (f3_is_zero(weight)) continue;
            float3 wi = pm_frame_to_world(&sh->frame, wl);
            acc = f3_add(acc, f3_mul(weight, gather_ray(rc, tc, &gs, hit, wi, NULL)));
        }
        lg = f3_scale(acc, 1.0f / (float)rs->fg_rays);
    }
    ld = f3_mul(beta, ld);
    lc = f3_mul(beta, lc);
    lg = f3_mul(beta, lg);
    e->out[0] = f3_add(e->out[0], f3_add(ld, f3_add(lc, lg)));
    if (through_specular) {
        e->out[PM_LAYER_SPECULAR] = f3_add(e->out[PM_LAYER_SPECULAR], f3_add(ld, f3_add(lc, lg)));
    } else {
        e->out[PM_LAYER_DIRECT] = f3_add(e->out[PM_LAYER_DIRECT], ld);
        e->out[PM_LAYER_CAUSTIC] = f3_add(e->out[PM_LAYER_CAUSTIC], lc);
        e->out[PM_LAYER_INDIRECT] = f3_add(e->out[PM_LAYER_INDIRECT], lg);
    }
    return PM_CHAIN_DELTA; /* on through a mixed material's delta lobe */
}

static void li(const pm_render_ctx *rc, pm_thread_ctx *tc, pm_sampler *s, float3 o, float3 d, rgb *out)
{
    pm_chain_eye e = {rc, tc, out, true};
    pm_chain c = {rc->settings->max_depth, rc->settings, tc, true, &e, pm_chain_eye_emitted, NULL, eye_gather};
    pm_chain_trace(&c, rc->scene, s, o, d);
}

const pm_integrator_type pm_integrator_photonmap = {
    .name = "photonmap", .prepare = prepare, .li = li, .cleanup = pm_pm_cleanup,
    .doc = "photon mapping: direct by shadow rays, caustic map, final gathering on the global map",
    .layers = pm_component_layers, .kind = PM_INTEGRATOR_PER_SAMPLE, .uses_photon_maps = true,
};
