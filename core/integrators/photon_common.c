/* photon_common.c — scene analysis, map building/reuse and the BSDF-weighted estimate for
 * the photon-map integrators. */
#include <stdio.h>
#include <stdlib.h>

#include "pm_light.h"
#include "pm_sampling.h"
#include "photon_common.h"
#include "photon/pm_region_near.h"
#include "photon/pm_region_scene.h"

/* precomputed-irradiance records tried, nearest first, for one in view of the hit */
#define PM_PRECOMPUTED_CANDIDATES 4

typedef struct {
    const pm_material *mat;
    const pm_shade *sh;
} brdf_ctx;

static rgb brdf(void *ctx, float3 wi_world)
{
    const brdf_ctx *b = ctx;
    float3 wi = pm_frame_to_local(&b->sh->frame, wi_world);
    return b->mat->type->eval(b->mat->params, &b->sh->sctx, b->sh->wo_local, wi);
}

static rgb estimate_in(const pm_render_ctx *rc, pm_thread_ctx *tc, const pm_photon_map *map, int k, float radius,
                       const pm_hit *hit, const pm_shade *sh, const pm_region *reg)
{
    const pm_pm_data *d = rc->data;
    const pm_photon_settings *ps = &rc->settings->photons;
    brdf_ctx b = {hit->mat, sh};
    float3 n = sh->frame.n;
    float3 wo = pm_frame_to_world(&sh->frame, sh->wo_local);
    /* k - 1 photons over the region's area (exact for a uniform density). The caustic map keeps
     * the plain disc (its density has edges of its own: never the photons' hull there): with the
     * region and k - 1 its error against the reference stopped falling between 100k and 200k
     * photons in test_photonmap's consistency check (cornell-specular 0.000765 -> 0.000772) */
    bool caustic = d->maps && map == d->maps->caustic;
    int envelope = ps->envelope | (caustic ? PM_ESTIMATE_NO_HULL : PM_ESTIMATE_K_MINUS_1);
    if (caustic) reg = NULL;
    return pm_photon_estimate_region(map, hit->p, n, wo, k, radius, envelope, ps->filter, ps->cone_k, brdf, &b, reg,
                                     &d->scratch[tc->index]);
}

static float3 gather_side_normal(const pm_hit *hit, const pm_shade *sh)
{
    float3 wo = pm_frame_to_world(&sh->frame, sh->wo_local);
    return f3_dot(hit->ng, wo) >= 0.0f ? hit->ng : f3_neg(hit->ng);
}

rgb pm_pm_estimate(const pm_render_ctx *rc, pm_thread_ctx *tc, const pm_photon_map *map, int k, float radius,
                   const pm_hit *hit, const pm_shade *sh)
{
    /* only the photons on this side of what stands on the surface around the hit (a wall
     * between two rooms sharing one floor), over the area of surface there: the region cut by
     * rays in its tangent plane and where the surface ends (pm_photon_region.h) */
    pm_region reg;
    /* the caustic map's estimate keeps the plain disc (estimate_in): no region rays for it */
    const pm_pm_data *d = rc->data;
    if (d->maps && map == d->maps->caustic)
        return estimate_in(rc, tc, map, k, radius, hit, sh, NULL);
    pm_region_of_scene_near(&reg, rc->scene, d->near, pm_scene_near_table_small(d->near, hit->shape), hit->p,
                            gather_side_normal(hit, sh), radius, PM_PM_SUPPORT, NULL);
    tc->rays.visibility_rays += PM_REGION_SECTORS + 1;
    return estimate_in(rc, tc, map, k, radius, hit, sh, &reg);
}

rgb pm_pm_estimate_gather(const pm_render_ctx *rc, pm_thread_ctx *tc, const pm_photon_map *map, int k, float radius,
                          const pm_hit *hit, const pm_shade *sh)
{
    /* cut by walls only: where the surface ends costs up to PM_REGION_SECTORS (1 +
     * PM_REGION_BISECT) more rays, too many per gather ray (measured on the gap scene: the
     * irradiance-cache fill took 4x as long) */
    pm_region reg;
    const pm_pm_data *d = rc->data;
    pm_region_of_scene_near(&reg, rc->scene, d->near, pm_scene_near_table_small(d->near, hit->shape), hit->p,
                            gather_side_normal(hit, sh), radius, false, NULL);
    tc->rays.visibility_rays += PM_REGION_SECTORS + 1;
    return estimate_in(rc, tc, map, k, radius, hit, sh, &reg);
}

/* Shadow photons near the hit decide whether light `light` is visible: only illumination
 * photons of that light → visible, only its shadow photons → hidden, a mix or too few →
 * unknown (shadow rays are cast). */
static int shadow_visibility(const pm_render_ctx *rc, pm_thread_ctx *tc, const pm_hit *hit, float3 n, int light)
{
    const pm_pm_data *d = rc->data;
    pm_knn_scratch *ks = &d->scratch[tc->index];
    int k = rc->settings->photons.shadow_estimate;
    int found = pm_photon_map_knn_surface(d->maps->shadow, hit->p, n, k, d->maps->global_radius, PM_ENVELOPE_DISC, ks, NULL);
    const pm_photon *ph = pm_photon_map_photons(d->maps->shadow);
    int lit = 0, dark = 0;
    for (int i = 1; i <= found; i++) {
        const pm_photon *p = &ph[ks->heap[i].index];
        if (pm_photon_light(p) != (uint32_t)light) continue;
        if (p->flags & PM_PHOTON_SHADOW) dark++;
        else lit++;
    }
    if (lit + dark < 4) return -1;
    if (dark == 0) return 1;
    if (lit == 0) return 0;
    return -1;
}

/* Does record q serve the hit: its normal agrees (cos > 0.9) and it is in view (one occlusion
 * test, counted as a ray; the segment is first tested against the near table's shapes and
 * traced only where that proves nothing: pm_surface_points_visible_near, the same answer. A
 * collect of the primitives near the hit, as for the region rays, cost more than the ray:
 * +6% instructions on cornell-specular)? */
static bool precomputed_serves(const pm_render_ctx *rc, pm_thread_ctx *tc, const pm_hit *hit, float3 ng, float3 n,
                               const pm_photon *q)
{
    if (f3_dot(pm_photon_dir(q), n) < 0.9f) return false;
    tc->rays.visibility_rays++;
    const pm_pm_data *d = rc->data;
    return pm_surface_points_visible_near(rc->scene, d->near, hit->p, ng, pm_photon_pos(q), pm_photon_dir(q), NULL);
}

bool pm_pm_precomputed(const pm_render_ctx *rc, pm_thread_ctx *tc, const pm_hit *hit, const pm_shade *sh, rgb *out)
{
    const pm_pm_data *d = rc->data;
    pm_knn_scratch *ks = &d->scratch[tc->index];
    float3 n = sh->frame.n;
    /* The disc envelope: a record must lie near the tangent plane (|h| < 0.2 r), not merely within
     * r in 3D, or a surface facing the same way across a gap (the inside of a closed box's floor
     * seen from the ground below it) lends its irradiance; the stored normal rejects the rest. */
    const pm_photon *recs = pm_photon_map_photons(d->maps->irradiance), *rec = NULL;
    float3 ng = f3_dot(hit->ng, n) >= 0.0f ? hit->ng : f3_neg(hit->ng);
    /* The nearest record in view of the hit: a record on the same plane behind a wall (the lit
     * corridor's floor seen from the dark room's) is nearer than any in a sparse room, and its
     * normal matches. Candidates in order of distance, each checked by one occlusion ray.
     * The nearest alone first (a 1-NN search costs about half of a 4-NN one, and it is the
     * one used at most hits); the other candidates only when it does not serve. */
    int found = pm_photon_map_knn_surface(d->maps->irradiance, hit->p, n, 1, d->maps->global_radius, PM_ENVELOPE_DISC,
                                          ks, NULL);
    if (found < 1) return false;
    uint32_t first = ks->heap[1].index;
    if (precomputed_serves(rc, tc, hit, ng, n, &recs[first])) {
        rec = &recs[first];
    } else {
        found = pm_photon_map_knn_surface(d->maps->irradiance, hit->p, n, PM_PRECOMPUTED_CANDIDATES, d->maps->global_radius,
                                          PM_ENVELOPE_DISC, ks, NULL);
        pm_knn_entry c[PM_PRECOMPUTED_CANDIDATES];
        for (int i = 0; i < found; i++) {
            pm_knn_entry e = ks->heap[i + 1];
            int j = i;
            for (; j > 0 && c[j - 1].d2 > e.d2; j--) c[j] = c[j - 1];
            c[j] = e;
        }
        /* the nearest was tested above (the same search metric; the 1-NN keeps it) */
        for (int i = 0; i < found && !rec; i++) {
            if (c[i].index == first) continue;
            if (precomputed_serves(rc, tc, hit, ng, n, &recs[c[i].index])) rec = &recs[c[i].index];
        }
    }
    if (!rec) return false;
    /* A diffuse BRDF is constant: evaluate it once (at normal incidence) and scale E. */
    rgb f = hit->mat->type->eval(hit->mat->params, &sh->sctx, sh->wo_local, f3(0.0f, 0.0f, 1.0f));
    *out = f3_mul(f, pm_photon_power(rec));
    return true;
}

pm_photon_needs pm_pm_scene_needs(const pm_scene *scene, const pm_photon_settings *ps, bool *any_nondelta, bool *any_delta,
                                  bool *any_transmission, bool *black)
{
    bool nondelta = false, delta = false, transmission = false;
    /* Only materials some shape uses count: a defined but unused mirror would otherwise ask
     * for a caustic map no photon can reach, and tracing would run on to max_emitted (found by
     * the stress suite: 20 M photons and 30 s for a scene that needed 33 k). */
    for (int si = 0; si < pm_scene_nshapes(scene); si++) {
        int i = pm_scene_shape_material(scene, si);
        if (i < 0 || i >= pm_scene_nmaterials(scene)) continue;
        unsigned f = pm_material_flags(pm_scene_material(scene, i));
        if (f & (PM_BSDF_DIFFUSE | PM_BSDF_GLOSSY)) nondelta = true;
        if (f & PM_BSDF_SPECULAR) delta = true;
        if (f & PM_BSDF_TRANSMISSION) transmission = true;
    }
    bool dark = f3_is_zero(pm_scene_total_power(scene));
    if (any_nondelta) *any_nondelta = nondelta;
    if (any_delta) *any_delta = delta;
    if (any_transmission) *any_transmission = transmission;
    if (black) *black = dark;
    pm_photon_needs n;
    n.global = nondelta && !dark && ps->global > 0;
    /* The caustic map is built whenever the scene can have caustics, whichever integrator
     * asks, so cached maps always carry what any job needs. */
    n.caustic = delta && nondelta && !dark && ps->caustic > 0;
    n.shadow = ps->shadow && n.global;
    return n;
}

/* The caustic map's emission (photon_aim.c): aimed at the specular shapes or not, why, and
 * its stored photons per emitted photon against the unaimed stream's. */
void pm_pm_note_aim(pm_render_stats *st, const struct pm_photon_maps *m, const pm_photon_settings *ps)
{
    if (!m || !m->caustic) return;
    double unaimed = m->emitted_unaimed && m->global ? (double)m->caustic_seen / (double)m->emitted_unaimed : -1.0;
    size_t nc = pm_photon_map_count(m->caustic);
    if (m->caustic_aimed) {
        double per = m->emitted_caustic ? (double)nc / (double)m->emitted_caustic : 0.0;
        char cmp[64] = "";
        if (unaimed > 0.0) snprintf(cmp, sizeof cmp, " (unaimed: %.3g; %.3gx)", unaimed, per / unaimed);
        else if (unaimed == 0.0) snprintf(cmp, sizeof cmp, " (unaimed: none)");
        pm_stats_decide(st, "caustic photons aimed at %d specular shape%s (%d bounding sphere%s), where %.3g of the "
                        "lights' power goes (photons.caustic_aim)",
                        m->aim_shapes, m->aim_shapes == 1 ? "" : "s", m->aim_spheres, m->aim_spheres == 1 ? "" : "s",
                        m->aim_fraction);
        pm_stats_decide(st, "caustic map: %.3g photons stored per emitted one%s, %llu emitted for it", per, cmp,
                        (unsigned long long)m->emitted_caustic);
    } else if (m->emitted_caustic && m->emitted_unaimed && (!ps->caustic_aim || (m->aim_spheres == 0 && m->aim_shapes == 0))) {
        pm_stats_decide(st, "caustic photons not aimed (%s): the caustic map stores %.3g per emitted photon",
                        ps->caustic_aim ? "no specular shape to aim at" : "photons.caustic_aim off",
                        (double)nc / (double)m->emitted_caustic);
    }
}

pm_status pm_pm_prepare(pm_render_ctx *rc, bool want_caustic, pm_error *err)
{
    const pm_scene *scene = rc->scene;
    pm_render_job *job = rc->job;
    pm_render_stats *st = &job->stats;
    const pm_photon_settings *ps = &rc->settings->photons;
    pm_pm_data *d = calloc(1, sizeof *d);
    if (!d) return pm_error_set(err, PM_ERR_NOMEM, "", "out of memory");
    rc->data = d;

    /* What does this scene need? */
    bool any_nondelta, any_delta, any_transmission, black;
    pm_photon_needs needs = pm_pm_scene_needs(scene, ps, &any_nondelta, &any_delta, &any_transmission, &black);
    d->use_global = needs.global;
    bool build_caustic = needs.caustic;
    d->use_caustic = want_caustic && build_caustic;
    if (black) pm_stats_decide(st, "skipped photon tracing: the lights emit no power");
    else if (!any_nondelta) pm_stats_decide(st, "skipped photon maps: no diffuse or glossy surface can store photons");
    if (want_caustic && !any_delta) pm_stats_decide(st, "skipped caustic map: no specular surface");
    if (!any_transmission) pm_stats_decide(st, "no refraction handling: no dielectric in the scene");
    pm_note_light_decisions(rc);
    for (int i = 0; i < pm_scene_nlights(scene); i++) {
        float f;
        if (pm_light_projection(pm_scene_light(scene, i), &f))
            pm_stats_decide(st, "projection map: light %d aims its photons at the scene (%.3g of its emission)", i, f);
    }

    bool reused = job->maps != NULL;
    if ((d->use_global || d->use_caustic) && !job->maps) {
        if (job->progress) {
            atomic_store(&job->progress->phase_start_ns, pm_now_ns());
            pm_progress_set_phase(job->progress, PM_PHASE_PHOTONS);
        }
        int64_t t0 = pm_now_ns();
        pm_status s = pm_photon_maps_build(scene, ps, rc->settings->seed, needs, rc->pool, job->progress, &job->maps, err);
        st->photons_s = (double)(pm_now_ns() - t0) * 1e-9;
        if (s != PM_OK) return s;
    }
    d->maps = job->maps;
    if (d->maps) {
        if (!d->maps->global) d->use_global = false;
        if (!d->maps->caustic) d->use_caustic = false;
        else if (!want_caustic) pm_stats_decide(st, "caustic map built for the cache but not used by this integrator");
        st->photons_emitted = d->maps->emitted;
        st->photons_global = d->maps->global ? pm_photon_map_count(d->maps->global) : 0;
        st->photons_caustic = d->maps->caustic ? pm_photon_map_count(d->maps->caustic) : 0;
        /* Maps from the cache were built for exactly these (resolved) settings: their facts,
         * once, and who built them. */
        if (reused)
            pm_stats_decide(st, "photon maps reused (built by %s): %llu global, %llu caustic photons from %llu emitted; radii %.4g, %.4g",
                            job->maps_origin ? job->maps_origin : "an earlier render", (unsigned long long)st->photons_global,
                            (unsigned long long)st->photons_caustic, (unsigned long long)d->maps->emitted,
                            d->maps->global_radius, d->maps->caustic_radius);
        if (d->maps->global && pm_photon_map_count(d->maps->global) < ps->global)
            pm_stats_decide(st, "global map stopped at %zu photons: %llu emitted (photons.max_emitted)",
                            pm_photon_map_count(d->maps->global), (unsigned long long)d->maps->emitted);
        if (d->maps->caustic && pm_photon_map_count(d->maps->caustic) < ps->caustic)
            pm_stats_decide(st, "caustic map stopped at %zu photons: %llu emitted (photons.max_emitted)",
                            pm_photon_map_count(d->maps->caustic),
                            (unsigned long long)(d->maps->caustic_aimed ? d->maps->emitted_caustic : d->maps->emitted));
        pm_pm_note_aim(st, d->maps, ps);
        st->global_radius = d->maps->global_radius;
        st->caustic_radius = d->maps->caustic_radius;
        if (d->maps->importons)
            pm_stats_decide(st, "visual importance: %zu importons; %llu photons not stored away from them",
                            pm_photon_map_count(d->maps->importons), (unsigned long long)d->maps->discarded);
        if (d->maps->importons && d->maps->global) {
            size_t ng = pm_photon_map_count(d->maps->global);
            double kept = ng + d->maps->discarded ? (double)ng / (double)(ng + d->maps->discarded) : 0.0;
            if (d->maps->seen_spheres)
                pm_stats_decide(st, "global photons aimed at what is seen: %d spheres round the importons, %.2g of the "
                                "emission; %.3g of photon hits kept (photons.importon_aim)",
                                d->maps->seen_spheres, 1.0 - d->maps->seen_alpha, kept);
            else
                pm_stats_decide(st, "global photons not aimed at what is seen (photons.importon_aim off): %.3g of photon hits kept", kept);
        }
        if (d->maps->irradiance && rc->settings->fg_precomputed)
            pm_stats_decide(st, "final gathering reads precomputed irradiance (%zu records, every %d-th photon%s)",
                            pm_photon_map_count(d->maps->irradiance), ps->irradiance_stride,
                            ps->sparse_support ? "; sparse ones over the surface found around them: photons.sparse_support" : "");
        /* Automatic radii were resolved (and reported) before the render, except with
         * importons: those radii come from the area the importons cover. */
        if (d->use_global && ps->max_radius <= 0)
            pm_stats_decide(st, "global lookup radius %.4g (%s)", d->maps->global_radius,
                            d->maps->importons ? "from the area the importons cover and photon count"
                                               : "from scene area and photon count");
        if (d->use_caustic && ps->caustic_max_radius <= 0)
            pm_stats_decide(st, "caustic lookup radius %.4g (from %s and photon count)", d->maps->caustic_radius,
                            d->maps->importons ? "the area the importons cover" : "scene area");
    }
    if (d->maps && d->maps->shadow) {
        rc->visibility = shadow_visibility;
        pm_stats_decide(st, "shadow photons decide visibility where unambiguous (%zu photons)",
                        pm_photon_map_count(d->maps->shadow));
    }
    /* the region rays' near table: the one the irradiance records were built with, else one
     * built once here (a scan of the scene's shapes; cheap against one region's rays) */
    if (d->maps && d->use_global) {
        d->near = d->maps->near;
        if (!d->near) d->near = d->near_own = pm_scene_near_table_build(scene);
    }
    int kmax = ps->estimate > ps->caustic_estimate ? ps->estimate : ps->caustic_estimate;
    if (ps->shadow_estimate > kmax) kmax = ps->shadow_estimate;
    if (rc->settings->fg_guide_photons > kmax) kmax = rc->settings->fg_guide_photons;
    d->nscratch = pm_pool_size(rc->pool);
    d->scratch = pm_alloc_lines((size_t)d->nscratch, sizeof *d->scratch);
    if (!d->scratch) return pm_error_set(err, PM_ERR_NOMEM, "", "out of memory");
    for (int i = 0; i < d->nscratch; i++) {
        pm_status s = pm_knn_scratch_init(&d->scratch[i], kmax, err);
        if (s != PM_OK) return s;
    }
    return PM_OK;
}

void pm_pm_cleanup(pm_render_ctx *rc)
{
    pm_pm_data *d = rc->data;
    if (!d) return;
    for (int i = 0; i < d->nscratch; i++) pm_knn_scratch_release(&d->scratch[i]);
    free(d->scratch);
    pm_ic_free(d->ic);
    pm_scene_near_table_free(d->near_own);
    free(d);
    rc->data = NULL;
}

pm_status pm_render_build_photon_maps(pm_render_job *job, pm_error *err)
{
    pm_status s = pm_render_resolve(job, err);
    if (s != PM_OK) return s;
    if (job->maps || !pm_render_uses_cached_maps(&job->settings)) return PM_OK; /* not for progressive photonmap */
    const pm_photon_settings *ps = &job->settings.photons;
    pm_photon_needs needs = pm_pm_scene_needs(job->scene, ps, NULL, NULL, NULL, NULL);
    if (!needs.global && !needs.caustic) return PM_OK;
    if (job->progress) {
        atomic_store(&job->progress->phase_start_ns, pm_now_ns());
        atomic_store(&job->progress->phase, PM_PHASE_PHOTONS);
    }
    int64_t t0 = pm_now_ns();
    s = pm_photon_maps_build(job->scene, ps, job->settings.seed, needs, job->pool, job->progress, &job->maps, err);
    job->stats.photons_s = (double)(pm_now_ns() - t0) * 1e-9;
    return s;
}
