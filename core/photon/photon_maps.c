/* photon_maps.c — building the photon maps of a scene (pm_photon_maps_build): photons are
 * traced in rounds of batches (photon_trace.c); after each round the batches' records are
 * appended in emission order until the stored-photon targets are met. A map holds every
 * photon of the emitted paths 0 .. E-1, where E is the first emission count at which the map
 * reached its target, and each photon's power is divided by that E. Then the radii
 * (photon_radius.c), precomputed irradiance (photon_irradiance.c) and the shadow-photon map.
 * Also freeing the maps and their footprint. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "photon_trace_internal.h"

/* Append photons of emission index < stop from v to dst (in order). */
static int append_until(raw_vec *dst, const raw_vec *v, uint64_t first, uint64_t stop)
{
    for (size_t k = 0; k < v->n; k++) {
        if (first + v->v[k].emit >= stop) break;
        if (pm_raw_push(dst, &v->v[k])) return -1;
    }
    return 0;
}

/* Walk this round's batches in order; find the emission index at which the target is met and
 * append everything before it. Returns the stop index (limit if the target was not met). */
static uint64_t merge_round(raw_vec *dst, raw_vec *shadow_dst, batch_out *out, int nbatches, uint64_t first, uint64_t limit,
                            uint64_t target, bool caustic, int *fail)
{
    uint64_t stop = limit;
    size_t have = dst->n;
    for (int bi = 0; bi < nbatches && stop == limit; bi++) {
        const raw_vec *v = caustic ? &out[bi].caustic : &out[bi].global;
        if (have + v->n < target) {
            have += v->n;
            continue;
        }
        /* The target is reached inside this batch: at photon index target - have - 1. */
        const raw_photon *p = &v->v[target - have - 1];
        stop = first + p->emit + 1;
    }
    for (int bi = 0; bi < nbatches; bi++) {
        const raw_vec *v = caustic ? &out[bi].caustic : &out[bi].global;
        if (append_until(dst, v, first, stop)) *fail = 1;
        /* Shadow photons follow the global map's emitted range. */
        if (shadow_dst && append_until(shadow_dst, &out[bi].shadow, first, stop)) *fail = 1;
    }
    return stop;
}

void pm_photon_maps_free(struct pm_photon_maps *m)
{
    if (!m) return;
    pm_photon_map_free(m->irradiance);
    pm_photon_map_free(m->shadow);
    pm_photon_map_free(m->importons);
    pm_photon_map_free(m->global);
    pm_photon_map_free(m->caustic);
    pm_scene_near_table_free(m->near);
    free(m);
}

size_t pm_photon_maps_bytes(const struct pm_photon_maps *m)
{
    if (!m) return 0;
    return sizeof *m + (m->global ? pm_photon_map_bytes(m->global) : 0) + (m->caustic ? pm_photon_map_bytes(m->caustic) : 0) +
           (m->irradiance ? pm_photon_map_bytes(m->irradiance) : 0) + (m->shadow ? pm_photon_map_bytes(m->shadow) : 0) +
           pm_scene_near_table_bytes(m->near);
}

pm_status pm_photon_maps_build(const pm_scene *scene, const pm_photon_settings *ps, uint64_t seed, pm_photon_needs needs,
                               pm_pool *pool, pm_progress *progress, struct pm_photon_maps **out, pm_error *err)
{
    *out = NULL;
    int64_t t0 = pm_now_ns();
    struct pm_photon_maps *m = calloc(1, sizeof *m);
    if (!m) return pm_error_set(err, PM_ERR_NOMEM, "", "out of memory");
    uint64_t tg = needs.global ? ps->global : 0, tc = needs.caustic ? ps->caustic : 0;
    uint64_t max_emit = ps->max_emitted ? ps->max_emitted : 200 * (tg > tc ? tg : tc) + 100000;
    raw_vec gv = {0}, cv = {0}, sv = {0};
    bool gdone = tg == 0, cdone = tc == 0;
    uint64_t eg = 0, ec = 0, emitted = 0; /* emitted: both streams */
    int nthreads = pm_pool_size(pool);
    int nbatches = nthreads * 8;
    batch_out *bo = calloc((size_t)nbatches, sizeof *bo);
    pm_knn_scratch *iscratch = NULL;
    pm_status st = PM_OK;
    if (!bo) {
        st = pm_error_set(err, PM_ERR_NOMEM, "", "out of memory");
        goto fail;
    }
    float importon_radius = 0.0f;
    pm_aim seen;
    const pm_aim *seen_p = NULL;
    if (ps->importons > 0) {
        /* Visual importance first: photons will be kept only within reach of an importon,
         * at twice the global lookup radius (so every lookup still sees all it needs). */
        int64_t ti = pm_now_ns();
        st = pm_importons_build(scene, ps, seed, pool, &m->importons, err);
        if (st != PM_OK) goto fail;
        iscratch = pm_alloc_lines((size_t)nthreads, sizeof *iscratch);
        if (!iscratch) {
            st = pm_error_set(err, PM_ERR_NOMEM, "", "out of memory");
            goto fail;
        }
        for (int t = 0; t < nthreads; t++)
            if ((st = pm_knn_scratch_init(&iscratch[t], 8, err)) != PM_OK) goto fail;
        m->important_area = pm_importons_area(m->importons, &iscratch[0]);
        importon_radius = pm_importon_keep_radius(ps, m->important_area, tg, tc);
        if (ps->importon_aim && tg > 0) {
            /* Global photons toward what is seen: spheres around the importons the camera sees
             * (each path's first), grown by the keep radius (photon_aim.c), mixed half and half
             * with the lights' own emission, which reaches the importons farther out. */
            size_t ni = pm_photon_map_count(m->importons);
            float3 *pts = malloc((ni ? ni : 1) * sizeof *pts);
            if (!pts) {
                st = pm_error_set(err, PM_ERR_NOMEM, "", "out of memory");
                goto fail;
            }
            const pm_photon *ip = pm_photon_map_photons(m->importons);
            size_t np = 0;
            for (size_t k = 0; k < ni; k++)
                if (ip[k].flags & PM_PHOTON_DIRECT) pts[np++] = pm_photon_pos(&ip[k]);
            pm_aim_from_points(pts, np, sizeof *pts, importon_radius, &seen);
            free(pts);
            if (seen.n > 0) {
                seen_p = &seen;
                m->seen_spheres = seen.n;
                m->seen_alpha = 0.5f;
            }
        }
        m->importon_s = (double)(pm_now_ns() - ti) * 1e-9;
    }
    if (progress) {
        atomic_store(&progress->photons_target, (long long)(tg + tc));
        atomic_store(&progress->photons_stored, 0);
    }
    /* Caustic photons aimed at the specular shapes (photon_aim.c): a stream of their own, so
     * the global stream's photons no longer fill the caustic map. */
    pm_aim aim;
    pm_aim_init(scene, &aim);
    bool aimed = ps->caustic_aim && tc > 0 && aim.n > 0;
    uint64_t emitted_aim = 0;
    for (int pass = 0; pass < 2; pass++) {
        bool aim_pass = pass == 1;
        if (aim_pass && !aimed) break;
        uint64_t done_e = 0;
        while (aim_pass ? !cdone && done_e < max_emit : ((!gdone || (!cdone && !aimed)) && done_e < max_emit)) {
            if (progress && atomic_load(&progress->cancel)) {
                st = pm_error_set(err, PM_ERR_CANCELLED, "", "cancelled");
                goto fail;
            }
            bool wg = !aim_pass && !gdone, wc = !cdone && (aim_pass || !aimed);
            round_ctx rc = {scene, ps, seed, done_e, max_emit, wg, wc, needs.shadow && wg, bo, 0,
                            m->importons, importon_radius, iscratch, aim_pass ? &aim : NULL,
                            aim_pass ? NULL : seen_p, m->seen_alpha};
            uint64_t span = (uint64_t)nbatches * PM_PHOTON_BATCH;
            if (rc.limit > done_e + span) rc.limit = done_e + span;
            int nb = (int)((rc.limit - done_e + PM_PHOTON_BATCH - 1) / PM_PHOTON_BATCH);
            for (int b = 0; b < nb; b++) {
                bo[b].global.n = bo[b].caustic.n = bo[b].shadow.n = 0;
                bo[b].discarded = bo[b].traced = bo[b].caustic_seen = 0;
                bo[b].aim_flux = 0.0;
            }
            pm_pool_run(pool, nb, pm_trace_batch, &rc, progress ? &progress->cancel : NULL);
            if (rc.failed) {
                st = pm_error_set(err, PM_ERR_NOMEM, "", "out of memory while tracing photons");
                goto fail;
            }
            int fail = 0;
            if (wg) {
                uint64_t stop = merge_round(&gv, needs.shadow ? &sv : NULL, bo, nb, done_e, rc.limit, tg, false, &fail);
                if (stop < rc.limit || gv.n >= tg) gdone = true;
                eg = stop;
            }
            if (wc) {
                uint64_t stop = merge_round(&cv, NULL, bo, nb, done_e, rc.limit, tc, true, &fail);
                if (stop < rc.limit || cv.n >= tc) cdone = true;
                ec = stop;
            }
            if (fail) {
                st = pm_error_set(err, PM_ERR_NOMEM, "", "out of memory while storing photons");
                goto fail;
            }
            for (int b = 0; b < nb; b++) {
                m->discarded += bo[b].discarded;
                m->caustic_seen += bo[b].caustic_seen;
                m->aim_flux += bo[b].aim_flux;
            }
            done_e = rc.limit;
            if (progress) atomic_store(&progress->photons_stored, (long long)(gv.n + cv.n));
        }
        if (aim_pass) emitted_aim = done_e;
        else emitted = done_e;
    }
    m->caustic_aimed = aimed;
    m->aim_spheres = aim.n;
    m->aim_shapes = aim.nshapes;
    m->emitted_unaimed = emitted;
    m->emitted_aim = emitted_aim;
    if (aimed) {
        /* The aimed photons' mean flux over the lights' total power: the share of the emitted
         * power that heads for the specular shapes. */
        rgb P = pm_scene_total_power(scene);
        double tp = (double)(P.x + P.y + P.z) / 3.0;
        m->aim_fraction = emitted_aim && tp > 0.0 ? m->aim_flux / (double)emitted_aim / tp : 0.0;
    }
    /* The photons the maps were built from (thread-independent; the rounds traced beyond a
     * map's stop index depend on the round size): with aiming, the two streams' counts add. */
    if (aimed) emitted = (tg ? eg : 0) + ec;
    else emitted = eg > ec ? eg : ec;
    m->emitted = emitted;
    m->emitted_global = eg;
    m->emitted_caustic = ec;
    m->trace_s = (double)(pm_now_ns() - t0) * 1e-9;
    int64_t t1 = pm_now_ns();
    if (needs.global) {
        m->global = pm_raw_finish_map(&gv, eg, nthreads, false);
        if (!m->global) {
            st = pm_error_set(err, PM_ERR_NOMEM, "", "out of memory building the global photon map");
            goto fail;
        }
    }
    if (needs.caustic) {
        m->caustic = pm_raw_finish_map(&cv, ec, nthreads, false);
        if (!m->caustic) {
            st = pm_error_set(err, PM_ERR_NOMEM, "", "out of memory building the caustic photon map");
            goto fail;
        }
    }
    pm_photon_maps_radii(m, scene, ps, gv.n, cv.n);
    if (m->global && ps->irradiance_stride > 0) {
        if (progress) pm_progress_set_phase(progress, PM_PHASE_PREPROCESS);
        m->near = pm_scene_near_table_build(scene); /* NULL: every region ray traced */
        m->irradiance = pm_irradiance_build(m->global, scene, m->near, &gv, ps, m->global_radius, pool);
        if (!m->irradiance) {
            st = pm_error_set(err, PM_ERR_NOMEM, "", "out of memory precomputing irradiance");
            goto fail;
        }
    }
    if (needs.shadow && m->global) {
        m->shadow = pm_raw_finish_map(&sv, eg, nthreads, true);
        if (!m->shadow) {
            st = pm_error_set(err, PM_ERR_NOMEM, "", "out of memory building the shadow photon map");
            goto fail;
        }
    }
    m->build_s = (double)(pm_now_ns() - t1) * 1e-9;
    *out = m;
    m = NULL;
fail: /* and success: the round buffers go either way, the maps only on failure */
    pm_raw_free_batches(bo, nbatches);
    free(gv.v);
    free(cv.v);
    free(sv.v);
    if (iscratch)
        for (int t = 0; t < nthreads; t++) pm_knn_scratch_release(&iscratch[t]);
    free(iscratch);
    pm_photon_maps_free(m);
    return st;
}
