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

/* A final-gather ray's chain: at its first diffuse hit y, the global map's estimate toward x1
 * (or y's precomputed irradiance record); emission along it is not counted (that is direct
 * light or a caustic, both counted at x1).
 *
 * A glossy hit g (a material with a glossy lobe and no diffuse one: metal) is not estimated
 * from the map: the photons around g arrived with g's neighbours' normals and from all over
 * the lobe, so f(wi_p, wo) evaluated in g's frame blurs a narrow lobe over the surface's
 * curvature and reads low (metal bench scene: indirect -15%; tests/unit/test_glossy_gather.c).
 * The chain goes on through g as a path tracer would: light sampled at g (paths L G x1, which
 * no map term covers: the caustic map holds L S+ D only), then g's BSDF sampled to the next
 * gathering hit, which takes the estimate (or is glossy again). Emission seen after g through
 * delta scattering only (L S+ G x1, which light sampling at g cannot find) is counted;
 * emission seen straight from g is g's light sample.
 *
 * A diffuse hit y nearer the ray's last diffuse vertex x than twice the lookup radius r (path
 * length through glossy or delta vertices between) is passed the same way, up to
 * PM_FG_CLOSE_DEPTH times per gather ray (Jensen, "Realistic Image Synthesis Using Photon
 * Mapping", 2001: the map's estimate is used in final gathering only where its blur is not
 * seen; near x, one more bounce is traced instead). t < 2 r is where the discs of radius r
 * the estimates at x and y read overlap (or, through a mirror, would): the geometry around y
 * is x's own — the foot of a wall x stands beside, a mesh thinner than the disc next to the
 * floor it lights (the bench's bunny and blob under their 0.65 m radius: photons only on the
 * part of the disc that has surface; floor's indirect -2.7%) — and what the estimate gets
 * wrong there (surface ending inside the disc, the region cut by x's own surface) is exactly
 * where the gather concentrates its rays (near hits span large solid angles), so it does not
 * average out. Beyond 2 r the two neighbourhoods are disjoint. The test is the geometry's,
 * relative to the radius, no constant of a scene; passing is path tracing, so a hit passed
 * needlessly costs rays, never bias. Light is sampled at y, its BSDF sampled on, and the next
 * hit takes the estimate (or is passed again). */
/* PM_FG_PASS_RADII, PM_FG_CLOSE_DEPTH: photon_common.h (progressive photonmap passes the same). */
typedef enum {
    GATHER_ALL,          /* the whole gather ray */
    GATHER_SMOOTH,       /* all but the light sampled at a glossy first hit (irradiance cache records) */
    GATHER_GLOSSY_FIRST, /* only that term (per pixel where the cache serves the rest) */
} gather_part;

typedef struct {
    const pm_render_ctx *rc;
    pm_thread_ctx *tc;
    float *dist;
    gather_part part;
    rgb l;
    int k;          /* the chain's current vertex */
    bool glossy;    /* light was sampled at a passed vertex (glossy, or diffuse and close) and the chain went on */
    int passed;     /* vertices passed through without gathering (delta) since that vertex */
    float len;      /* path length since the last diffuse vertex (the gather ray's origin or a passed one) */
    int close;      /* diffuse hits passed for being close */
    int hits;       /* diffuse hits (close or not) */
} gather_acc;

/* A material the photon-map estimate is not used at (see above): a glossy lobe, no diffuse. */
static bool passes_glossy(const pm_material *m) { return pm_pm_passes_glossy(m); }

static void gather_surface(void *ctx, const pm_hit *hit, int k)
{
    gather_acc *g = ctx;
    g->k = k;
    g->len += hit->t;
    if (k == 1 && g->dist) *g->dist = hit->t;
    if (g->glossy && hit->light < 0 && hit->mat && !pm_material_gathers(hit->mat)) g->passed++;
}

/* Emission reached by the chain (beta applied): counted only after a glossy vertex and at least
 * one delta scattering since (see above). */
static void gather_emitted(void *ctx, rgb le, bool through_specular)
{
    gather_acc *g = ctx;
    if (g->part != GATHER_GLOSSY_FIRST && g->glossy && g->passed > 0) g->l = f3_add(g->l, le);
}

static pm_chain_next gather_at(void *ctx, pm_sampler *s, const pm_hit *hit, const pm_shade *sh, float3 wo, rgb beta, bool spec)
{
    gather_acc *g = ctx;
    const pm_render_ctx *rc = g->rc;
    const pm_pm_data *pd = rc->data;
    const pm_render_settings *rs = rc->settings;
    if (g->part == GATHER_GLOSSY_FIRST) {
        if (g->k == 1 && passes_glossy(hit->mat))
            g->l = f3_mul(beta, pm_estimate_direct(rc, g->tc, s, hit, sh, 1, false));
        return PM_CHAIN_STOP;
    }
    if (passes_glossy(hit->mat)) {
        rgb ld = pm_estimate_direct(rc, g->tc, s, hit, sh, 1, false);
        if (g->part == GATHER_ALL || g->k > 1) g->l = f3_add(g->l, f3_mul(beta, ld));
        g->glossy = true;
        g->passed = 0;
        return PM_CHAIN_ANY;
    }
    g->hits++;
    if (g->close < PM_FG_CLOSE_DEPTH && g->len < PM_FG_PASS_RADII * pd->maps->global_radius &&
        !(pm_material_flags(hit->mat) & PM_BSDF_SPECULAR)) {
        /* too close for the map's estimate (see above): light sampled here, on by the BSDF */
        g->l = f3_add(g->l, f3_mul(beta, pm_estimate_direct(rc, g->tc, s, hit, sh, 1, false)));
        g->glossy = true;
        g->passed = 0;
        g->close++;
        g->len = 0.0f;
        return PM_CHAIN_ANY;
    }
    g->glossy = false;
    if (pd->maps->irradiance && rs->fg_precomputed && !(pm_material_flags(hit->mat) & PM_BSDF_GLOSSY)) {
        rgb l;
        if (pm_pm_precomputed(rc, g->tc, hit, sh, &l)) {
            g->l = f3_add(g->l, f3_mul(beta, l));
            return PM_CHAIN_STOP;
        }
    }
    g->l = f3_add(g->l, f3_mul(beta, pm_pm_estimate_gather(rc, g->tc, pd->maps->global, rs->photons.estimate,
                                                           pd->maps->global_radius, hit, sh)));
    return PM_CHAIN_STOP;
}

/* One final-gather ray from hit in world direction wi: radiance arriving from the global map
 * (the part `part` of it); *dist receives the distance to the first surface hit (INFINITY if
 * none). */
static rgb gather_ray(const pm_render_ctx *rc, pm_thread_ctx *tc, pm_sampler *s, const pm_hit *from, float3 wi, float *dist,
                      gather_part part)
{
    gather_acc g = {rc, tc, dist, part, f3s(0.0f), 0, false, 0, 0.0f, 0, 0};
    pm_chain c = {part == GATHER_GLOSSY_FIRST ? 1 : rc->settings->max_depth, rc->settings, tc, false, &g,
                  part == GATHER_GLOSSY_FIRST ? NULL : gather_emitted, gather_surface, gather_at};
    pm_chain_trace(&c, rc->scene, s, pm_scene_spawn(rc->scene, from, wi), wi);
    if (g.hits) {
        pm_pm_data *pd = rc->data;
        atomic_fetch_add_explicit(&pd->fg_hits, (uint64_t)g.hits, memory_order_relaxed);
        if (g.close) atomic_fetch_add_explicit(&pd->fg_close, (uint64_t)g.close, memory_order_relaxed);
    }
    return g.l;
}

/* The cache's records hold the smooth part: the light sampled at a glossy first hit is a
 * glossy caustic (sharp, beside the metal that casts it), which Ward's interpolation and its
 * gradients smear or miss; it is gathered per pixel instead (glossy_first below). */
static rgb ic_radiance(const pm_render_ctx *rc, pm_thread_ctx *tc, pm_sampler *s, const pm_hit *from, float3 wi, float *dist)
{
    return gather_ray(rc, tc, s, from, wi, dist, GATHER_SMOOTH);
}

static pm_status prepare(pm_render_ctx *rc, pm_error *err)
{
    pm_status st = pm_pm_prepare(rc, true, err);
    if (st != PM_OK) return st;
    pm_pm_data *d = rc->data;
    const pm_render_settings *rs = rc->settings;
    for (int si = 0; si < pm_scene_nshapes(rc->scene); si++) {
        int i = pm_scene_shape_material(rc->scene, si);
        if (i >= 0 && i < pm_scene_nmaterials(rc->scene) && passes_glossy(pm_scene_material(rc->scene, i))) d->glossy = true;
    }
    if (d->glossy && d->use_global)
        pm_stats_decide(&rc->job->stats, "glossy surfaces (no diffuse lobe) are path traced through, not read from the "
                        "global map; the light they reflect straight onto a cached diffuse point is gathered per pixel");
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

/* Stratified final gathering at hit: fg_rays rays (a child stream), the part `part` of what
 * each brings. */
static rgb final_gather(const pm_render_ctx *rc, pm_thread_ctx *tc, pm_sampler *s, const pm_hit *hit, const pm_shade *sh,
                        gather_part part)
{
    const pm_pm_data *pd = rc->data;
    const pm_render_settings *rs = rc->settings;
    unsigned flags = pm_material_flags(hit->mat);
    pm_sampler gs = pm_sampler_child(s, PM_DOMAIN_GATHER, 0);
    rgb acc = f3s(0.0f);
    /* Photon-guided gathering for reflection-only materials (Jensen 1995). */
    bool guided = rs->fg_guided && part != GATHER_GLOSSY_FIRST && !(flags & (PM_BSDF_TRANSMISSION | PM_BSDF_SPECULAR));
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
        acc = f3_add(acc, f3_mul(weight, gather_ray(rc, tc, &gs, hit, wi, NULL, part)));
    }
    return f3_scale(acc, 1.0f / (float)rs->fg_rays);
}

/* The camera path's state. A glossy surface (passes_glossy) is passed as in a gather ray: light
 * sampled there, the path goes on by its BSDF, and the next diffuse hit takes the full
 * computation (direct, caustic, indirect) — Jensen's Monte Carlo ray tracing of the glossy
 * part, so a mirror-like metal reflects the floor's accurate radiance, not its global map's
 * blur. Layers follow path's split by the eye path's vertices: light sampled at a glossy x1 is
 * direct; what arrives through it, indirect (emission through it and delta scattering only:
 * caustic); everything after a delta x1 stays specular. */
typedef struct {
    pm_chain_eye e;
    bool glossy_x1; /* x1 was a glossy surface the path went on from */
    int nglossy;    /* glossy surfaces passed */
    int passed;     /* delta or non-gathering vertices since the last glossy one */
} eye_state;

static void eye_surface(void *ctx, const pm_hit *hit, int k)
{
    eye_state *st = ctx;
    if (st->nglossy > 0 && hit->light < 0 && hit->mat && !pm_material_gathers(hit->mat)) st->passed++;
}

static void eye_emitted(void *ctx, rgb le, bool through_specular)
{
    eye_state *st = ctx;
    if (st->nglossy == 0) {
        pm_chain_eye_emitted(&st->e, le, through_specular);
        return;
    }
    if (st->passed == 0) return; /* straight from a glossy surface: its light sample counted it */
    int layer = !st->glossy_x1 ? PM_LAYER_SPECULAR : st->nglossy == 1 ? PM_LAYER_CAUSTIC : PM_LAYER_INDIRECT;
    st->e.out[0] = f3_add(st->e.out[0], le);
    st->e.out[layer] = f3_add(st->e.out[layer], le);
}

/* The camera path's chain: emission seen (direct, or specular through delta scattering), and
 * at each gathering hit x1 direct light, the caustic estimate and the indirect term. */
static pm_chain_next eye_gather(void *ctx, pm_sampler *s, const pm_hit *hit, const pm_shade *sh, float3 wo, rgb beta,
                                bool through_specular)
{
    eye_state *st = ctx;
    pm_chain_eye *e = &st->e;
    const pm_render_ctx *rc = e->rc;
    pm_thread_ctx *tc = e->tc;
    const pm_pm_data *pd = rc->data;
    const pm_render_settings *rs = rc->settings;
    bool after_glossy = st->glossy_x1;
    if (pd->glossy && pd->use_global && passes_glossy(hit->mat)) {
        rgb ld = f3_mul(beta, pm_estimate_direct(rc, tc, s, hit, sh, rs->shadow_rays, false));
        int layer = after_glossy ? PM_LAYER_INDIRECT : through_specular ? PM_LAYER_SPECULAR : PM_LAYER_DIRECT;
        e->out[0] = f3_add(e->out[0], ld);
        e->out[layer] = f3_add(e->out[layer], ld);
        if (!through_specular) st->glossy_x1 = true;
        st->nglossy++;
        st->passed = 0;
        return PM_CHAIN_ANY;
    }
    rgb ld = pm_estimate_direct(rc, tc, s, hit, sh, rs->shadow_rays, false);
    rgb lc = f3s(0.0f), lg = f3s(0.0f);
    if (pd->use_caustic)
        lc = pm_pm_estimate(rc, tc, pd->maps->caustic, rs->photons.caustic_estimate, pd->maps->caustic_radius, hit, sh);
    rgb e_ic;
    if (pd->use_global && pd->ic && pm_ic_usable(hit->mat) && pm_ic_lookup(pd->ic, pd->ics.a, hit->p, sh->frame.n, &e_ic)) {
        /* Cached indirect irradiance: a Lambertian BRDF turns it into radiance; the records
         * leave out the light glossy surfaces reflect straight here, gathered per pixel. */
        rgb f = hit->mat->type->eval(hit->mat->params, &sh->sctx, sh->wo_local, f3(0.0f, 0.0f, 1.0f));
        lg = f3_mul(f, e_ic);
        if (pd->glossy) lg = f3_add(lg, final_gather(rc, tc, s, hit, sh, GATHER_GLOSSY_FIRST));
    } else if (pd->use_global) {
        lg = final_gather(rc, tc, s, hit, sh, GATHER_ALL);
    }
    ld = f3_mul(beta, ld);
    lc = f3_mul(beta, lc);
    lg = f3_mul(beta, lg);
    e->out[0] = f3_add(e->out[0], f3_add(ld, f3_add(lc, lg)));
    if (after_glossy) {
        e->out[PM_LAYER_INDIRECT] = f3_add(e->out[PM_LAYER_INDIRECT], f3_add(ld, f3_add(lc, lg)));
    } else if (through_specular) {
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
    eye_state st = {{rc, tc, out, true}, false, 0, 0};
    pm_chain c = {rc->settings->max_depth, rc->settings, tc, true, &st, eye_emitted, eye_surface, eye_gather};
    pm_chain_trace(&c, rc->scene, s, o, d);
}

static void cleanup(pm_render_ctx *rc)
{
    pm_pm_data *d = rc->data;
    uint64_t hits = d ? atomic_load(&d->fg_hits) : 0, close = d ? atomic_load(&d->fg_close) : 0;
    if (hits > 0)
        /* at most 159 characters with a 10-digit count (a decision's room) */
        pm_stats_decide(&rc->job->stats, "final gathering: %.2f%% of %llu diffuse gather hits within %.3g (%gx the lookup "
                        "radius) passed by a bounce (at most %d a ray), not read from the map",
                        100.0 * (double)close / (double)hits, (unsigned long long)hits,
                        (double)(PM_FG_PASS_RADII * d->maps->global_radius), (double)PM_FG_PASS_RADII, PM_FG_CLOSE_DEPTH);
    pm_pm_cleanup(rc);
}

const pm_integrator_type pm_integrator_photonmap = {
    .name = "photonmap", .prepare = prepare, .li = li, .cleanup = cleanup,
    .doc = "photon mapping: direct by shadow rays, caustic map, final gathering on the global map",
    .layers = pm_component_layers, .kind = PM_INTEGRATOR_PER_SAMPLE, .uses_photon_maps = true,
};
