/* photon_trace.c — tracing photons (see pm_photon_trace.h): emitted photon i from its own
 * stream, scattered with Russian roulette that keeps stored powers nearly equal, stored as
 * raw records at non-specular hits (into the global buffer, and the caustic one for paths
 * L S+ D) by batches of consecutive emission indices; and the raw records' buffers and their
 * conversion into a map. Building the maps from rounds of batches is photon_maps.c. */
#include <stdlib.h>
#include <string.h>

#include "pm_light.h"
#include "pm_sampling.h"
#include "photon_trace_internal.h"
#include "pm_limits.h"

/* Shadow-photon records tag their light in 16 bits (pm_photon_set_light). */
_Static_assert(PM_MAX_LIGHTS - 1 <= PM_PHOTON_LIGHT_MAX, "light index must fit a shadow photon's tag");

void pm_raw_free_batches(batch_out *bo, int n)
{
    for (int b = 0; bo && b < n; b++) {
        free(bo[b].global.v);
        free(bo[b].caustic.v);
        free(bo[b].shadow.v);
    }
    free(bo);
}

int pm_raw_push(raw_vec *v, const raw_photon *p)
{
    if (v->n == v->cap) {
        size_t cap = v->cap ? v->cap * 2 : 1024;
        raw_photon *nv = realloc(v->v, cap * sizeof *nv);
        if (!nv) return -1;
        v->v = nv;
        v->cap = cap;
    }
    v->v[v->n++] = *p;
    return 0;
}

/* shadow: the map is of shadow photons, whose records carry the light index instead of a power. */
pm_photon_map *pm_raw_finish_map(raw_vec *v, uint64_t emitted, int nthreads, bool shadow)
{
    pm_photon *ph = malloc((v->n ? v->n : 1) * sizeof *ph);
    if (!ph) return NULL;
    float inv = emitted ? 1.0f / (float)emitted : 0.0f;
    for (size_t k = 0; k < v->n; k++) {
        const raw_photon *r = &v->v[k];
        rgb power = f3_scale(r->flux, inv);
        /* Unbiased RGBE rounding: a dither from the record's position in the map (deterministic),
         * encoded once (pm_photon_make's round-to-nearest encoding, which this used to overwrite,
         * cost ~1.5% of a progressive Cornell pass) */
        uint8_t rgbe[4];
        pm_rgbe_encode_dither(power, pm_hash_unit(0x9b1e5c3a7d24f681ULL, k, emitted), rgbe);
        ph[k] = pm_photon_make_rgbe(f3(r->pos[0], r->pos[1], r->pos[2]), rgbe, r->wi, r->flags);
        pm_photon_set_normal(&ph[k], r->n);
        if (shadow) pm_photon_set_light(&ph[k], r->light);
    }
    pm_photon_map *m = pm_photon_map_build_threads(ph, v->n, nthreads);
    free(ph);
    return m;
}

/* Visual importance: is an importon within reach of p? */
static bool important(const round_ctx *rc, float3 p, int thread_index)
{
    if (!rc->importons) return true;
    return pm_photon_map_knn(rc->importons, p, 1, rc->importon_radius, &rc->iscratch[thread_index], NULL) > 0;
}

/* Trace emitted photon i; store into b. */
static int trace_one(const round_ctx *rc, uint64_t i, batch_out *b, int thread_index)
{
    const pm_scene *scene = rc->scene;
    /* 64-bit emission index: the low 32 bits index the Sobol stream, the high bits pick the
     * stream, so photons past 2^32 never repeat earlier ones (and photons below are unchanged). */
    pm_sampler s = pm_sampler_make(rc->seed, rc->aim ? PM_DOMAIN_CAUSTIC_AIM : PM_DOMAIN_PHOTON, i >> 32, (uint32_t)i);
    float pmf;
    int li = pm_scene_sample_light(scene, pm_next1(&s), &pmf);
    if (li < 0 || pmf <= 0.0f) return 0;
    const pm_light *l = pm_scene_light(scene, li);
    pm_light_le_sample le;
    pm_float2 u1 = pm_next2(&s), u2 = pm_next2(&s);
    if (rc->aim) {
        /* Aimed caustic stream: into the specular shapes' bounds only (photon_aim.c). */
        if (!pm_aim_sample_le(rc->aim, l, scene, pm_next1(&s), u1, u2, &le)) return 0;
    } else if (rc->seen) {
        /* Global stream with importons: a mixture aimed at where the importons are. */
        pm_float2 us = pm_next2(&s);
        if (!pm_aim_mix_sample_le(rc->seen, rc->seen_alpha, l, scene, us.u, us.v, u1, u2, &le)) return 0;
    } else if (!pm_light_sample_le(l, scene, u1, u2, &le)) {
        return 0;
    }
    rgb flux = f3_scale(le.weight, 1.0f / pmf);
    if (rc->aim) b->aim_flux += (double)(flux.x + flux.y + flux.z) / 3.0;
    float3 o = le.p, d = le.dir;
    if (!f3_is_zero(le.n)) o = f3_madd(o, le.n, pm_scene_eps(scene, o));
    int nspec = 0;
    bool specular_path = true;
    for (int depth = 0; depth < rc->ps->max_depth; depth++) {
        pm_hit hit;
        if (!pm_scene_intersect(scene, o, d, INFINITY, &hit)) break;
        if (!hit.mat) break; /* the black back of a light absorbs */
        bool gathers = pm_material_gathers(hit.mat);
        float3 n = f3_dot(d, hit.ns) < 0.0f ? hit.ns : f3_neg(hit.ns);
        raw_photon p = {{hit.p.x, hit.p.y, hit.p.z}, flux, f3_neg(d), n, 0, (uint32_t)li, (uint32_t)(i - rc->first)};
        bool stores = gathers && important(rc, hit.p, thread_index);
        if (gathers && !stores) {
            b->discarded++;
        } else if (stores) {
            bool caustic = specular_path && nspec > 0;
            if (depth == 0) p.flags |= PM_PHOTON_DIRECT;
            if (caustic) p.flags |= PM_PHOTON_CAUSTIC;
            if (caustic && !rc->want_caustic) b->caustic_seen++;
            if (rc->want_global && pm_raw_push(&b->global, &p)) return -1;
            if (rc->want_caustic && caustic && pm_raw_push(&b->caustic, &p)) return -1;
        }
        if (rc->want_shadow && depth == 0 && pm_trace_shadow(rc, &p, stores, &hit, d, b)) return -1;
        pm_shade sh;
        pm_shade_init(&sh, &hit, f3_neg(d));
        pm_bsdf_sample bs;
        float su = pm_next1(&s);
        pm_float2 su2 = pm_next2(&s);
        if (!hit.mat->type->sample(hit.mat->params, &sh.sctx, sh.wo_local, su, su2, &bs)) break;
        rgb w = bs.weight;
        /* Photons carry flux: undo the 1/η² radiance compression of refraction. */
        if (bs.lobe & PM_BSDF_TRANSMISSION) w = f3_scale(w, bs.eta * bs.eta);
        /* Passing through glass (smooth or rough) keeps a path "specular" for caustics. */
        bool delta = (bs.lobe & PM_BSDF_SPECULAR) != 0 || !gathers;
        specular_path = specular_path && delta;
        if (delta) nspec++;
        /* Only caustic photons still wanted: a path that left the specular chain is done. */
        if (!rc->want_global && !specular_path) break;
        /* Russian roulette relative to the photon's power keeps stored powers nearly equal:
         * survive with q = max(Φ·w)/max(Φ) and scale by w/q (Jensen 2001). q is at most
         * PM_RR_MAX_SURVIVAL (0.99), so lossless chains (glass, perfect mirrors, albedo 1) end
         * after ~100 bounces on average and photons.max_depth is only a safety net. */
        rgb nf = f3_mul(flux, w);
        float mf = f3_maxc(flux);
        float q = mf > 0.0f ? fminf(PM_RR_MAX_SURVIVAL, f3_maxc(nf) / mf) : 0.0f;
        if (!(q > 0.0f) || pm_next1(&s) >= q) break;
        flux = f3_scale(nf, 1.0f / q);
        float3 wi = pm_frame_to_world(&sh.frame, bs.wi);
        o = pm_scene_spawn(scene, &hit, wi);
        d = wi;
    }
    return 0;
}

void pm_trace_batch(void *ctx, int64_t item, int thread_index)
{
    round_ctx *rc = ctx;
    batch_out *b = &rc->out[item];
    uint64_t start = rc->first + (uint64_t)item * PM_PHOTON_BATCH;
    for (uint64_t k = 0; k < PM_PHOTON_BATCH; k++) {
        uint64_t i = start + k;
        if (i >= rc->limit) break;
        if (trace_one(rc, i, b, thread_index) != 0) {
            rc->failed = 1;
            return;
        }
        b->traced++;
    }
}
