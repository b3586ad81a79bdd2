/* diskcache.h — the photon-map cache on disk: DATA_DIR/photon-maps/KEY.pmaps (the key's "/"
 * written as "-"), one .pmaps file per photon key (core/photon/pm_photon_map_file.h), written
 * atomically after a job traced new maps, read back when the in-memory cache misses (e.g.
 * after a restart), least recently used first out within --cache-disk-mb (file mtimes are the
 * use times). A file that fails validation (truncated, corrupt, another format version or
 * record layout, another key) is logged, removed and counted; the job then traces again.
 * Only the scheduler thread writes; reads may come from any thread. Thread-safe. */
#ifndef PM_SRV_DISKCACHE_H
#define PM_SRV_DISKCACHE_H

#include <stddef.h>
#include <stdint.h>

#include <stdbool.h>

#include "pm_error.h"

struct pm_photon_maps;

/* budget 0 turns the disk cache off. Creates the directory, removes stale temporary files. */
pm_status pm_diskcache_init(const char *data_dir, size_t budget_bytes, pm_error *err);
/* A hit returns the maps (the caller owns them) and who built them ("job ID", from the file);
 * NULL on a miss or a rejected file. */
struct pm_photon_maps *pm_diskcache_load(const char *key, char *origin, size_t origin_len);
/* Persist maps built by `origin` ("job ID"); decisions: the build's decisions (may be NULL).
 * Failures are logged, never fatal. Evicts least recently used files over the budget. */
void pm_diskcache_store(const char *key, const struct pm_photon_maps *maps, const char *origin, const char *decisions);
/* The file path of a key (for GET /v1/maps/KEY); false if the key is not a valid one. */
bool pm_diskcache_path(const char *key, char *path, size_t n);

typedef struct {
    uint64_t hits, misses, writes, rejected, evictions;
    uint64_t bytes, budget;
    int files;
} pm_diskcache_stats;
void pm_diskcache_get_stats(pm_diskcache_stats *st);

#endif
