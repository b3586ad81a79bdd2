/* cache.h — the photon-map cache: maps built by one render are kept for later renders of the
 * same photon key (scene geometry, materials, lights, the resolved photon settings, seed —
 * never the camera; see pm_render_resolve and pm_proto_photon_key), with the id of the job
 * that built them,
 * least recently used first out within a byte budget. Entries are reference counted: maps a
 * running job holds are never freed, even if evicted meanwhile. Thread-safe. */
#ifndef PM_SRV_CACHE_H
#define PM_SRV_CACHE_H

#include <stddef.h>
#include <stdint.h>

struct pm_photon_maps;
typedef struct pm_cache_ref pm_cache_ref;

void pm_cache_init(size_t budget_bytes);
/* A hit returns a reference (use ->maps via pm_cache_maps) or NULL on a miss. */
pm_cache_ref *pm_cache_get(const char *key);
/* Hand new maps to the cache; returns a reference the caller holds (release it when the job is
 * done). Maps larger than the budget are not kept: they are freed at release. Never NULL unless
 * out of memory (then the maps were freed). */
pm_cache_ref *pm_cache_put(const char *key, struct pm_photon_maps *maps, const char *origin);
struct pm_photon_maps *pm_cache_maps(const pm_cache_ref *r);
/* Who built the maps (the origin given to pm_cache_put, e.g. "job 1a2b..."). */
const char *pm_cache_origin(const pm_cache_ref *r);
void pm_cache_release(pm_cache_ref *r);

typedef struct {
    uint64_t hits, misses, insertions, evictions;
    size_t bytes, budget;
    int entries;
} pm_cache_stats;
void pm_cache_get_stats(pm_cache_stats *st);
/* Free everything not in use (at exit). */
void pm_cache_clear(void);

#endif
