/* photon_importons.c — visual importance from the camera (Peter & Pietrek 1998): importon
 * paths traced from the camera leave a map of where the camera's paths land, and photons are
 * stored only near an importon. Also the surface area the importons cover, from which the
 * lookup radii follow (photon_radius.c). */
#include <stdlib.h>

#include "photon_trace_internal.h"
#include "pm_chain.h"

typedef struct {
    const pm_scene *scene;
    const pm_camera *cam;
    const pm_photon_settings *ps;
    uint64_t seed, n;
    raw_vec *out;   /* per batch */
    int failed;
} imp_ctx;

/* An importon path's chain: a record at each gathering hit, on with any sampled lobe until
 * importon_depth are stored. Unweighted: only where the camera's paths land matters. */
typedef struct {
    imp_ctx *c;
    raw_vec *v;
    uint32_t i;
    int stored;
} imp_acc;

static pm_chain_next imp_gather(void *ctx, pm_sampler *s, const pm_hit *hit, const pm_shade *sh, float3 wo, rgb beta, bool spec)
{
    imp_acc *a = ctx;
    /* The first record of a path (what the camera sees, directly or through specular
     * surfaces) is flagged PM_PHOTON_DIRECT: global photons are aimed there (photon_aim.c). */
    raw_photon p = {{hit->p.x, hit->p.y, hit->p.z}, f3s(1.0f), wo, hit->ns, a->stored == 0 ? PM_PHOTON_DIRECT : 0, 0, a->i};
    if (pm_raw_push(a->v, &p)) {
        a->c->failed = 1;
        return PM_CHAIN_STOP;
    }
    return ++a->stored < a->c->ps->importon_depth ? PM_CHAIN_ANY : PM_CHAIN_STOP;
}

static void importon_batch(void *ctx, int64_t item, int thread_index)
{
    imp_ctx *c = ctx;
    raw_vec *v = &c->out[item];
    if (c->ps->importon_depth < 1) return;
    for (uint64_t k = 0; k < PM_PHOTON_BATCH; k++) {
        uint64_t i = (uint64_t)item * PM_PHOTON_BATCH + k;
        if (i >= c->n) break;
        pm_sampler s = pm_sampler_make(c->seed, PM_DOMAIN_IMPORTON, 0, (uint32_t)i);
        pm_float2 pf = pm_next2(&s);
        float3 o, d;
        pm_camera_ray(c->cam, pf.u * c->cam->width, pf.v * c->cam->height, pm_next2(&s), &o, &d);
        imp_acc a = {c, v, (uint32_t)i, 0};
        pm_chain chain = {c->ps->max_depth, NULL, NULL, false, &a, NULL, NULL, imp_gather};
        pm_chain_trace(&chain, c->scene, &s, o, d);
        if (c->failed) return;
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
float pm_importons_area(const pm_photon_map *imp, pm_knn_scratch *ks)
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

pm_status pm_importons_build(const pm_scene *scene, const pm_photon_settings *ps, uint64_t seed, pm_pool *pool,
                                 pm_photon_map **out, pm_error *err)
{
    pm_camera cam;
    int w, h;
    pm_scene_image_size(scene, &w, &h);
    pm_status st = pm_camera_init(&cam, pm_scene_camera(scene), w, h, err);
    if (st != PM_OK) return st;
    int nb = (int)((ps->importons + PM_PHOTON_BATCH - 1) / PM_PHOTON_BATCH);
    raw_vec *vs = calloc((size_t)nb, sizeof *vs);
    if (!vs) return pm_error_set(err, PM_ERR_NOMEM, "", "out of memory");
    imp_ctx c = {scene, &cam, ps, seed, ps->importons, vs, 0};
    pm_pool_run(pool, nb, importon_batch, &c, NULL);
    raw_vec all = {0};
    for (int b = 0; b < nb && !c.failed; b++)
        for (size_t k = 0; k < vs[b].n; k++)
            if (pm_raw_push(&all, &vs[b].v[k])) c.failed = 1;
    for (int b = 0; b < nb; b++) free(vs[b].v);
    free(vs);
    if (!c.failed) *out = pm_raw_finish_map(&all, 1, pm_pool_size(pool), false);
    free(all.v);
    if (c.failed || !*out) return pm_error_set(err, PM_ERR_NOMEM, "", "out of memory tracing importons");
    return PM_OK;
}
