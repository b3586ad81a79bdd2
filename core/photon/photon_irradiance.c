/* photon_irradiance.c — precomputed irradiance (Christensen 1999): the irradiance at every
 * stride-th global photon, computed in parallel from the finished global map, stored as a map
 * of records whose power is E (W/m²) and whose direction is the surface normal, which final
 * gathering reads in one lookup on diffuse surfaces (photons.sparse_support: records whose
 * lookup finds fewer than k photons divide by the surface found around them). */
#include <stdlib.h>

#include "photon_trace_internal.h"
#include "pm_region_near.h"

/* Irradiance at every stride-th global photon, computed in parallel from the finished map. */
typedef struct {
    const pm_photon_map *global;
    const pm_scene *scene;
    const pm_scene_near_table *near;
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
        /* the photons on this side of any wall (pm_region_scene.h): the rays the primitives
         * near x decide are not traced (pm_region_near.h; the same region). A raw photon does
         * not know its shape: always listed (on a large mesh the list stops at its bounds) */
        pm_region reg;
        pm_region_of_scene_near(&reg, c->scene, c->near, true, x, r->n, c->radius, false, NULL);
        rgb e = pm_photon_irradiance_region(c->global, x, r->n, c->ps->estimate, c->radius,
                                            c->ps->envelope | PM_ESTIMATE_K_MINUS_1, c->ps->filter, c->ps->cone_k, &reg,
                                            &c->scratch[thread_index]);
        /* Fewer than k photons within the radius: the disc's area is wrong where the surface does
         * not fill it (a mesh smaller than the disc: the env bench scene's meshes read 4-16% of
         * their radiance, issue 16). photons.sparse_support: measure the surface that exists
         * around x (pm_region_of_scene with support) and divide by its area; and leave the
         * record's own photon out (the record sits on a photon, so the m photons found are that
         * one plus the others, which alone are the density there: m - 1 of m; the open quad of
         * tests/unit/test_sparse_records.c read +3.2% with it counted, +0.3% without). */
        if (c->ps->sparse_support && c->scratch[thread_index].count < c->ps->estimate) {
            pm_region sup;
            pm_region_of_scene_near(&sup, c->scene, c->near, true, x, r->n, c->radius, true, NULL);
            e = pm_photon_irradiance_region(c->global, x, r->n, c->ps->estimate, c->radius,
                                            c->ps->envelope | PM_ESTIMATE_K_MINUS_1, c->ps->filter, c->ps->cone_k, &sup,
                                            &c->scratch[thread_index]);
            int m = c->scratch[thread_index].count;
            if (m > 1) e = f3_scale(e, (float)(m - 1) / (float)m);
        }
        c->out[j] = pm_photon_make(x, e, r->n, 0);
        pm_photon_set_normal(&c->out[j], r->n);
    }
}

pm_photon_map *pm_irradiance_build(const pm_photon_map *global, const pm_scene *scene, const pm_scene_near_table *near,
                                   const raw_vec *raw, const pm_photon_settings *ps, float radius, pm_pool *pool)
{
    int stride = ps->irradiance_stride;
    irr_ctx c = {global, scene, near, raw, stride, ps, radius, NULL, raw->n / (size_t)stride, NULL};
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
