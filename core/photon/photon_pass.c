/* photon_pass.c — one photon pass of a progressive method (pm_photon_pass, for sppm): a
 * fresh range of emitted photons traced like the maps' (photon_trace.c), kept at every
 * non-specular hit but the first after the light, in a map of its own. */
#include <stdlib.h>

#include "photon_trace_internal.h"

/* One photon pass of a progressive method: emitted photons [first, first + count), stored at
 * every non-specular hit except the first one after the light (direct light is computed by
 * light sampling), each with power divided by count. */
pm_status pm_photon_pass(const pm_scene *scene, const pm_photon_settings *ps, uint64_t seed, uint64_t first, uint64_t count,
                         pm_pool *pool, const atomic_int *cancel, pm_photon_map **out, pm_error *err)
{
    *out = NULL;
    int nbatches = (int)((count + PM_PHOTON_BATCH - 1) / PM_PHOTON_BATCH);
    batch_out *bo = calloc((size_t)(nbatches > 0 ? nbatches : 1), sizeof *bo);
    if (!bo) return pm_error_set(err, PM_ERR_NOMEM, "", "out of memory");
    round_ctx rc = {scene, ps, seed, first, first + count, true, false, false, bo, 0, NULL, 0.0f, NULL, NULL, NULL, 0.0f};
    pm_pool_run(pool, nbatches, pm_trace_batch, &rc, cancel);
    pm_status st = PM_OK;
    raw_vec all = {0};
    if (rc.failed) st = pm_error_set(err, PM_ERR_NOMEM, "", "out of memory while tracing photons");
    for (int b = 0; b < nbatches && st == PM_OK; b++)
        for (size_t k = 0; k < bo[b].global.n; k++) {
            if (bo[b].global.v[k].flags & PM_PHOTON_DIRECT) continue;
            if (pm_raw_push(&all, &bo[b].global.v[k])) {
                st = pm_error_set(err, PM_ERR_NOMEM, "", "out of memory while storing photons");
                break;
            }
        }
    if (st == PM_OK && cancel && *cancel) st = pm_error_set(err, PM_ERR_CANCELLED, "", "cancelled");
    if (st == PM_OK) {
        *out = pm_raw_finish_map(&all, count, pm_pool_size(pool), false);
        if (!*out) st = pm_error_set(err, PM_ERR_NOMEM, "", "out of memory building the photon map");
    }
    pm_raw_free_batches(bo, nbatches);
    free(all.v);
    return st;
}
