/* photon_trace.c — the photon pass (see pm_photon_trace.h). Photons are traced in rounds of
 * batches; each batch covers consecutive emission indices and fills its own buffers, and after
 * each round the buffers are appended in index order until the stored-photon targets are met.
 * A map holds every photon of the emitted paths 0 .. E-1, where E is the first emission count
 * at which the map reached its target, and each photon's power is divided by that E. */
#include <stdlib.h>
#include <string.h>

#include "pm_light.h"
#include "pm_sampling.h"
#include "pm_integrator.h"
#include "pm_photon_trace.h"
#include "pm_region_scene.h"
#include "pm_limits.h"

/* Shadow-photon records tag their light in 16 bits (pm_photon_set_light). */
_Static_assert(PM_MAX_LIGHTS - 1 <= PM_PHOTON_LIGHT_MAX, "light index must fit a shadow photon's tag");

enum { BATCH = 2048 };

typedef struct {
    float pos[3];
    rgb flux;
    float3 wi;
    float3 n;        /* surface normal on the side the photon arrived from */
    uint32_t flags;
    uint32_t light;  /* index of the emitting light */
    uint32_t emit;   /* emission index */
} raw_photon;

typedef struct {
    raw_photon *v;
    size_t n, cap;
} raw_vec;

typedef struct {
    raw_vec global, caustic, shadow;
    uint64_t traced, discarded;
} batch_out;

typedef struct {
    const pm_scene *scene;
    const pm_photon_settings *ps;
    uint64_t seed;
    uint64_t first;       /* emission index of the round's first photon */
    uint64_t limit;       /* emission indices stop here */
    bool want_global, want_caustic, want_shadow;
    batch_out *out;
    int failed;
    const pm_photon_map *importons; /* store only near these (visual importance), or NULL */
    float importon_radius;
    pm_knn_scratch *iscratch;       /* per thread */
} round_ctx;

static void free_batches(batch_out *bo, int n)
{
    for (int b = 0; bo && b < n; b++) {
        free(bo[b].global.v);
        free(bo[b].caustic.v);
        free(bo[b].shadow.v);
    }
    free(bo);
}

static int vec_push(raw_vec *v, const raw_photon *p)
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

/* Shadow photons (Jensen & Christensen 1995): the illumination photon at a first hit, and a
 * shadow photon at every later surface its ray passes through (where it would have landed
 * had the first surface not been there), all tagged with the light. A first hit that stores
 * no photon (glass, a mirror) still shadows what lies behind it: store_lit is false then. */
static int trace_shadow(const round_ctx *rc, const raw_photon *lit, bool store_lit, const pm_hit *first, float3 d,
                        batch_out *b)
{
    if (store_lit && vec_push(&b->shadow, lit)) return -1;
    pm_hit h = *first;
    for (int k = 0; k < 16; k++) {
        float3 o = pm_scene_spawn(rc->scene, &h, d);
        if (!pm_scene_intersect(rc->scene, o, d, INFINITY, &h)) break;
        if (!h.mat) continue;
        raw_photon sp = *lit;
        sp.pos[0] = h.p.x;
        sp.pos[1] = h.p.y;
        sp.pos[2] = h.p.z;
        sp.n = f3_dot(d, h.ns) < 0.0f ? h.ns : f3_neg(h.ns);
        sp.flags = PM_PHOTON_SHADOW;
        if (vec_push(&b->shadow, &sp)) return -1;
    }
    return 0;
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
    pm_sampler s = pm_sampler_make(rc->seed, PM_DOMAIN_PHOTON, i >> 32, (uint32_t)i);
    float pmf;
    int li = pm_scene_sample_light(scene, pm_next1(&s), &pmf);
    if (li < 0 || pmf <= 0.0f) return 0;
    const pm_light *l = pm_scene_light(scene, li);
    pm_light_le_sample le;
    pm_float2 u1 = pm_next2(&s), u2 = pm_next2(&s);
    if (!pm_light_sample_le(l, scene, u1, u2, &le)) return 0;
    rgb flux = f3_scale(le.weight, 1.0f / pmf);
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
            if (rc->want_global && vec_push(&b->global, &p)) return -1;
            if (rc->want_caustic && caustic && vec_push(&b->caustic, &p)) return -1;
        }
        if (rc->want_shadow && depth == 0 && trace_shadow(rc, &p, stores, &hit, d, b)) return -1;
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

static void trace_batch(void *ctx, int64_t item, int thread_index)
{
    round_ctx *rc = ctx;
    batch_out *b = &rc->out[item];
    uint64_t start = rc->first + (uint64_t)item * BATCH;
    for (uint64_t k = 0; k < BATCH; k++) {
        uint64_t i = start + k;
        if (i >= rc->limit) break;
        if (trace_one(rc, i, b, thread_index) != 0) {
            rc->failed = 1;
            return;
        }
        b->traced++;
    }
}

/* Append photons of emission index < stop from v to dst (in order). */
static int append_until(raw_vec *dst, const raw_vec *v, uint64_t first, uint64_t stop)
{
    for (size_t k = 0; k < v->n; k++) {
        if (first + v->v[k].emit >= stop) break;
        if (vec_push(dst, &v->v[k])) return -1;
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

/* shadow: the map is of shadow photons, whose records carry the light index instead of a power. */
static pm_photon_map *finish_map(raw_vec *v, uint64_t emitted, int nthreads, bool shadow)
{
    pm_photon *ph = malloc((v->n ? v->n : 1) * sizeof *ph);
    if (!ph) return NULL;
    float inv = emitted ? 1.0f / (float)emitted : 0.0f;
    for (size_t k = 0; k < v->n; k++) {
        const raw_photon *r = &v->v[k];
        rgb power = f3_scale(r->flux, inv);
        ph[k] = pm_photon_make(f3(r->pos[0], r->pos[1], r->pos[2]), power, r->wi, r->flags);
        /* Unbiased RGBE rounding: a dither from the record's position in the map (deterministic). */
        pm_rgbe_encode_dither(power, pm_hash_unit(0x9b1e5c3a7d24f681ULL, k, emitted), ph[k].rgbe);
        pm_photon_set_normal(&ph[k], r->n);
        if (shadow) pm_photon_set_light(&ph[k], r->light);
    }
    pm_photon_map *m = pm_photon_map_build_threads(ph, v->n, nthreads);
    free(ph);
    return m;
}

/* Irradiance at every stride-th global photon, computed in parallel from the finished map. */
typedef struct {
    const pm_photon_map *global;
    const pm_scene *scene;
    const raw_vec *raw;
    int stride;
    const pm_photon_settings *ps;
    float radius;
    pm_photon *out;
    size_t n;
    pm_knn_scratch *scratch;
} irr_ctx;

enum { IRR_CHUNK = 1024 };

static void irradiance_chunk(void *ctx, int64_t item, int thread_index)
{
    irr_ctx *c = ctx;
    for (size_t j = (size_t)item * IRR_CHUNK; j < c->n && j < (size_t)(item + 1) * IRR_CHUNK; j++) {
        const raw_photon *r = &c->raw->v[j * (size_t)c->stride];
        float3 x = f3(r->pos[0], r->pos[1], r->pos[2]);
        pm_region reg; /* the photons on this side of any wall (pm_region_scene.h) */
        pm_region_of_scene(&reg, c->scene, x, r->n, c->radius, false);
        rgb e = pm_photon_irradiance_region(c->global, x, r->n, c->ps->estimate, c->radius,
                                            c->ps->envelope | PM_ESTIMATE_K_MINUS_1, c->ps->filter, c->ps->cone_k, &reg,
                                            &c->scratch[thread_index]);
        c->out[j] = pm_photon_make(x, e, r->n, 0);
        pm_photon_set_normal(&c->out[j], r->n);
    }
}

static pm_photon_map *build_irradiance(const pm_photon_map *global, const pm_scene *scene, const raw_vec *raw,
                                       const pm_photon_settings *ps, float radius, pm_pool *pool)
{
    int stride = ps->irradiance_stride;
    irr_ctx c = {global, scene, raw, stride, ps, radius, NULL, raw->n / (size_t)stride, NULL};
    int nt = pm_pool_size(pool);
    c.out = malloc((c.n ? c.n : 1) * sizeof *c.out);
    c.scratch = pm_alloc_lines((size_t)nt, sizeof *c.scratch);
    pm_photon_map *m = NULL;
    if (!c.out || !c.scratch) goto done;
    for (int t = 0; t < nt; t++)
        if (pm_knn_scratch_init(&c.scratch[t], ps->estimate, NULL) != PM_OK) goto done;
    pm_pool_run(pool, (int64_t)((c.n + IRR_CHUNK - 1) / IRR_CHUNK), irradiance_chunk, &c, NULL);
    m = pm_photon_map_build_threads(c.out, c.n, nt);
done:
    if (c.scratch)
        for (int t = 0; t < nt; t++) pm_knn_scratch_release(&c.scratch[t]);
    free(c.scratch);
    free(c.out);
    return m;
}

void pm_photon_maps_free(struct pm_photon_maps *m)
{
    if (!m) return;
    pm_photon_map_free(m->irradiance);
    pm_photon_map_free(m->shadow);
    pm_photon_map_free(m->importons);
    pm_photon_map_free(m->global);
    pm_photon_map_free(m->caustic);
    free(m);
}

size_t pm_photon_maps_bytes(const struct pm_photon_maps *m)
{
    if (!m) return 0;
    return sizeof *m + (m->global ? pm_photon_map_bytes(m->global) : 0) + (m->caustic ? pm_photon_map_bytes(m->caustic) : 0) +
           (m->irradiance ? pm_photon_map_bytes(m->irradiance) : 0) + (m->shadow ? pm_photon_map_bytes(m->shadow) : 0);
}

static float default_radius(const pm_scene *scene, int k, uint64_t n);

/* ---- importons: visual importance from the camera (Peter & Pietrek 1998) ---- */

typedef struct {
    const pm_scene *scene;
    const pm_camera *cam;
    const pm_photon_settings *ps;
    uint64_t seed, n;
    raw_vec *out;   /* per batch */
    int failed;
} imp_ctx;

static void importon_batch(void *ctx, int64_t item, int thread_index)
{
    imp_ctx *c = ctx;
    raw_vec *v = &c->out[item];
    for (uint64_t k = 0; k < BATCH; k++) {
        uint64_t i = (uint64_t)item * BATCH + k;
        if (i >= c->n) break;
        pm_sampler s = pm_sampler_make(c->seed, PM_DOMAIN_IMPORTON, 0, (uint32_t)i);
        pm_float2 pf = pm_next2(&s);
        float3 o, d;
        pm_camera_ray(c->cam, pf.u * c->cam->width, pf.v * c->cam->height, pm_next2(&s), &o, &d);
        int stored = 0;
        for (int depth = 0; depth < c->ps->max_depth && stored < c->ps->importon_depth; depth++) {
            pm_hit hit;
            if (!pm_scene_intersect(c->scene, o, d, INFINITY, &hit) || !hit.mat) break;
            if (pm_material_gathers(hit.mat)) {
                raw_photon p = {{hit.p.x, hit.p.y, hit.p.z}, f3s(1.0f), f3_neg(d), hit.ns, 0, 0, (uint32_t)i};
                if (vec_push(v, &p)) {
                    c->failed = 1;
                    return;
                }
                stored++;
            }
            pm_shade sh;
            pm_shade_init(&sh, &hit, f3_neg(d));
            pm_bsdf_sample bs;
            float su = pm_next1(&s);
            pm_float2 su2 = pm_next2(&s);
            if (!hit.mat->type->sample(hit.mat->params, &sh.sctx, sh.wo_local, su, su2, &bs)) break;
            float3 wi = pm_frame_to_world(&sh.frame, bs.wi);
            o = pm_scene_spawn(c->scene, &hit, wi);
            d = wi;
        }
    }
}

/* The surface area the importons cover, from their local density: each importon stands
 * for π r8² / 8 of surface, r8 the distance to its 8th nearest neighbour (median over a
 * deterministic sample of importons, robust to clusters). */
static int cmp_float(const void *a, const void *b)
{
    float x = *(const float *)a, y = *(const float *)b;
    return x < y ? -1 : x > y;
}
static float importance_area(const pm_photon_map *imp, pm_knn_scratch *ks)
{
    size_t n = pm_photon_map_count(imp);
    if (n < 16) return 0.0f;
    enum { SAMPLES = 1024 };
    float a[SAMPLES];
    int m = 0;
    const pm_photon *ph = pm_photon_map_photons(imp);
    size_t step = n / SAMPLES ? n / SAMPLES : 1;
    for (size_t i = 0; i < n && m < SAMPLES; i += step) {
        float r2;
        if (pm_photon_map_knn(imp, pm_photon_pos(&ph[i]), 8, INFINITY, ks, &r2) == 8) a[m++] = PM_PI * r2 / 8.0f;
    }
    if (!m) return 0.0f;
    qsort(a, (size_t)m, sizeof a[0], cmp_float);
    return a[m / 2] * (float)n;
}

static pm_status build_importons(const pm_scene *scene, const pm_photon_settings *ps, uint64_t seed, pm_pool *pool,
                                 pm_photon_map **out, pm_error *err)
{
    pm_camera cam;
    int w, h;
    pm_scene_image_size(scene, &w, &h);
    pm_status st = pm_camera_init(&cam, pm_scene_camera(scene), w, h, err);
    if (st != PM_OK) return st;
    int nb = (int)((ps->importons + BATCH - 1) / BATCH);
    raw_vec *vs = calloc((size_t)nb, sizeof *vs);
    if (!vs) return pm_error_set(err, PM_ERR_NOMEM, "", "out of memory");
    imp_ctx c = {scene, &cam, ps, seed, ps->importons, vs, 0};
    pm_pool_run(pool, nb, importon_batch, &c, NULL);
    raw_vec all = {0};
    for (int b = 0; b < nb && !c.failed; b++)
        for (size_t k = 0; k < vs[b].n; k++)
            if (vec_push(&all, &vs[b].v[k])) c.failed = 1;
    for (int b = 0; b < nb; b++) free(vs[b].v);
    free(vs);
    if (!c.failed) *out = finish_map(&all, 1, pm_pool_size(pool), false);
    free(all.v);
    if (c.failed || !*out) return pm_error_set(err, PM_ERR_NOMEM, "", "out of memory tracing importons");
    return PM_OK;
}

static float default_radius(const pm_scene *scene, int k, uint64_t n)
{
    /* If the photons were spread evenly over every surface, a disc holding k of them would
     * have radius sqrt(k·A/(π n)); twice that bounds the search in sparse regions. */
    float A = pm_scene_surface_area(scene);
    if (n == 0 || !(A > 0.0f)) return pm_scene_radius(scene) * 0.1f;
    float r = 2.0f * sqrtf((float)k * A / (PM_PI * (float)n));
    return fminf(r, pm_scene_radius(scene) * 0.5f);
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
    uint64_t eg = 0, ec = 0, emitted = 0;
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
    if (ps->importons > 0) {
        /* Visual importance first: photons will be kept only within reach of an importon,
         * at twice the global lookup radius (so every lookup still sees all it needs). */
        int64_t ti = pm_now_ns();
        st = build_importons(scene, ps, seed, pool, &m->importons, err);
        if (st != PM_OK) goto fail;
        iscratch = pm_alloc_lines((size_t)nthreads, sizeof *iscratch);
        if (!iscratch) {
            st = pm_error_set(err, PM_ERR_NOMEM, "", "out of memory");
            goto fail;
        }
        for (int t = 0; t < nthreads; t++)
            if ((st = pm_knn_scratch_init(&iscratch[t], 8, err)) != PM_OK) goto fail;
        m->important_area = importance_area(m->importons, &iscratch[0]);
        /* Lookups happen where importons land, so photons farther than a lookup radius (with
         * margin) from every importon are never read. */
        float rg = ps->max_radius > 0.0f ? ps->max_radius
                                         : 2.0f * sqrtf((float)ps->estimate * m->important_area / (PM_PI * (float)(tg ? tg : tc)));
        importon_radius = 1.5f * rg;
        m->importon_s = (double)(pm_now_ns() - ti) * 1e-9;
    }
    if (progress) {
        atomic_store(&progress->photons_target, (long long)(tg + tc));
        atomic_store(&progress->photons_stored, 0);
    }
    while ((!gdone || !cdone) && emitted < max_emit) {
        if (progress && atomic_load(&progress->cancel)) {
            st = pm_error_set(err, PM_ERR_CANCELLED, "", "cancelled");
            goto fail;
        }
        round_ctx rc = {scene, ps, seed, emitted, max_emit, !gdone, !cdone, needs.shadow && !gdone, bo, 0,
                        m->importons, importon_radius, iscratch};
        uint64_t span = (uint64_t)nbatches * BATCH;
        if (rc.limit > emitted + span) rc.limit = emitted + span;
        int nb = (int)((rc.limit - emitted + BATCH - 1) / BATCH);
        for (int b = 0; b < nb; b++) {
            bo[b].global.n = bo[b].caustic.n = bo[b].shadow.n = 0;
            bo[b].discarded = 0;
            bo[b].traced = 0;
        }
        pm_pool_run(pool, nb, trace_batch, &rc, progress ? &progress->cancel : NULL);
        if (rc.failed) {
            st = pm_error_set(err, PM_ERR_NOMEM, "", "out of memory while tracing photons");
            goto fail;
        }
        int fail = 0;
        if (!gdone) {
            uint64_t stop = merge_round(&gv, needs.shadow ? &sv : NULL, bo, nb, emitted, rc.limit, tg, false, &fail);
            if (stop < rc.limit || gv.n >= tg) gdone = true;
            eg = stop;
        }
        if (!cdone) {
            uint64_t stop = merge_round(&cv, NULL, bo, nb, emitted, rc.limit, tc, true, &fail);
            if (stop < rc.limit || cv.n >= tc) cdone = true;
            ec = stop;
        }
        if (fail) {
            st = pm_error_set(err, PM_ERR_NOMEM, "", "out of memory while storing photons");
            goto fail;
        }
        for (int b = 0; b < nb; b++) m->discarded += bo[b].discarded;
        emitted = rc.limit;
        if (progress) atomic_store(&progress->photons_stored, (long long)(gv.n + cv.n));
    }
    m->emitted = emitted;
    m->emitted_global = eg;
    m->emitted_caustic = ec;
    m->trace_s = (double)(pm_now_ns() - t0) * 1e-9;
    int64_t t1 = pm_now_ns();
    if (needs.global) {
        m->global = finish_map(&gv, eg, nthreads, false);
        if (!m->global) {
            st = pm_error_set(err, PM_ERR_NOMEM, "", "out of memory building the global photon map");
            goto fail;
        }
    }
    if (needs.caustic) {
        m->caustic = finish_map(&cv, ec, nthreads, false);
        if (!m->caustic) {
            st = pm_error_set(err, PM_ERR_NOMEM, "", "out of memory building the caustic photon map");
            goto fail;
        }
    }
    m->global_radius = ps->max_radius > 0.0f ? ps->max_radius : default_radius(scene, ps->estimate, gv.n);
    m->caustic_radius = ps->caustic_max_radius > 0.0f ? ps->caustic_max_radius : default_radius(scene, ps->caustic_estimate, cv.n);
    if (m->importons && m->important_area > 0.0f) {
        /* Photons cover only the area near importons: radii from that area. */
        float A = m->important_area;
        if (ps->max_radius <= 0.0f && gv.n)
            m->global_radius = 2.0f * sqrtf((float)ps->estimate * A / (PM_PI * (float)gv.n));
        if (ps->caustic_max_radius <= 0.0f && cv.n)
            m->caustic_radius = fminf(m->caustic_radius, 2.0f * sqrtf((float)ps->caustic_estimate * A / (PM_PI * (float)cv.n)));
    }
    if (m->global && ps->irradiance_stride > 0) {
        if (progress) pm_progress_set_phase(progress, PM_PHASE_PREPROCESS);
        m->irradiance = build_irradiance(m->global, scene, &gv, ps, m->global_radius, pool);
        if (!m->irradiance) {
            st = pm_error_set(err, PM_ERR_NOMEM, "", "out of memory precomputing irradiance");
            goto fail;
        }
    }
    if (needs.shadow && m->global) {
        m->shadow = finish_map(&sv, eg, nthreads, true);
        if (!m->shadow) {
            st = pm_error_set(err, PM_ERR_NOMEM, "", "out of memory building the shadow photon map");
            goto fail;
        }
    }
    m->build_s = (double)(pm_now_ns() - t1) * 1e-9;
    free_batches(bo, nbatches);
    free(gv.v);
    free(cv.v);
    free(sv.v);
    if (iscratch)
        for (int t = 0; t < nthreads; t++) pm_knn_scratch_release(&iscratch[t]);
    free(iscratch);
    *out = m;
    return PM_OK;
fail:
    free_batches(bo, nbatches);
    free(gv.v);
    free(cv.v);
    free(sv.v);
    if (iscratch)
        for (int t = 0; t < nthreads; t++) pm_knn_scratch_release(&iscratch[t]);
    free(iscratch);
    pm_photon_maps_free(m);
    return st;
}

/* One photon pass of a progressive method: emitted photons [first, first + count), stored at
 * every non-specular hit except the first one after the light (direct light is computed by
 * light sampling), each with power divided by count. */
pm_status pm_photon_pass(const pm_scene *scene, const pm_photon_settings *ps, uint64_t seed, uint64_t first, uint64_t count,
                         pm_pool *pool, const atomic_int *cancel, pm_photon_map **out, pm_error *err)
{
    *out = NULL;
    int nbatches = (int)((count + BATCH - 1) / BATCH);
    batch_out *bo = calloc((size_t)(nbatches > 0 ? nbatches : 1), sizeof *bo);
    if (!bo) return pm_error_set(err, PM_ERR_NOMEM, "", "out of memory");
    round_ctx rc = {scene, ps, seed, first, first + count, true, false, false, bo, 0, NULL, 0.0f, NULL};
    pm_pool_run(pool, nbatches, trace_batch, &rc, cancel);
    pm_status st = PM_OK;
    raw_vec all = {0};
    if (rc.failed) st = pm_error_set(err, PM_ERR_NOMEM, "", "out of memory while tracing photons");
    for (int b = 0; b < nbatches && st == PM_OK; b++)
        for (size_t k = 0; k < bo[b].global.n; k++) {
            if (bo[b].global.v[k].flags & PM_PHOTON_DIRECT) continue;
            if (vec_push(&all, &bo[b].global.v[k])) {
                st = pm_error_set(err, PM_ERR_NOMEM, "", "out of memory while storing photons");
                break;
            }
        }
    if (st == PM_OK && cancel && *cancel) st = pm_error_set(err, PM_ERR_CANCELLED, "", "cancelled");
    if (st == PM_OK) {
        *out = finish_map(&all, count, pm_pool_size(pool), false);
        if (!*out) st = pm_error_set(err, PM_ERR_NOMEM, "", "out of memory building the photon map");
    }
    free_batches(bo, nbatches);
    free(all.v);
    return st;
}

float pm_photon_default_radius(const pm_scene *scene, int k, uint64_t n) { return default_radius(scene, k, n); }
