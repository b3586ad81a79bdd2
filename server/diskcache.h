/* diskcache.h — the photon-map cache on disk: DATA_DIR/photon-maps/KEY.pmaps (the key's "/"
 * written as "-"), one .pmaps file per photon key (core/photon/pm_photon_map_file.h), written
 * atomically after a job traced new maps, read back when the in-memory cache misses (e.g.
 * after a restart), least recently used first out within --cache-disk-mb (file mtimes are the
 * use times). A file that fails validation (truncated, corrupt, another format version or
 * record layout, another key) is logged, removed and counted; the job then traces again.
 * Only the scheduler thread writes; reads may come from any thread. Thread-safe.
 *
 * Shared mode (photond --cache-dir DIR, e.g. on NFS for a whole farm): DIR instead of
 * DATA_DIR/photon-maps/, written by several daemons at once. Every write goes to its own
 * temporary file (mkstemp: O_EXCL, unique across hosts, not just pids), fsync, then rename()
 * over KEY.pmaps, which is atomic within one file system: a reader sees the old file, the new
 * one or none, never a mix. Two nodes writing one key write the same maps (same key, same
 * deterministic trace); the last rename wins. A key already there is not written again. At
 * start-up only temporary files older than an hour are removed (others may be another node's
 * write in progress). A rejected file is removed only if it is still the one that was read
 * (same inode and mtime), not a good one another node renamed in meanwhile. Eviction runs on
 * every node against the whole directory with its own --cache-disk-mb: give them one budget. */
#ifndef PM_SRV_DISKCACHE_H
#define PM_SRV_DISKCACHE_H

#include <stddef.h>
#include <stdint.h>

#include <stdbool.h>

#include "pm_error.h"

struct pm_photon_maps;

/* budget 0 turns the disk cache off. shared_dir: NULL or "" for DATA_DIR/photon-maps/, else
 * the shared directory. Creates the directory, removes stale temporary files. */
pm_status pm_diskcache_init(const char *data_dir, const char *shared_dir, size_t budget_bytes, pm_error *err);
/* True in shared mode (--cache-dir): a hit is then reported as "shared". */
bool pm_diskcache_shared(void);
/* A hit returns the maps (the caller owns them) and who built them ("job ID", from the file);
 * NULL on a miss or a rejected file. */
struct pm_photon_maps *pm_diskcache_load(const char *key, char *origin, size_t origin_len);
/* Persist maps built by `origin` ("job ID"); decisions: the build's decisions (may be NULL).
 * Failures are logged, never fatal. Evicts least recently used files over the budget. */
void pm_diskcache_store(const char *key, const struct pm_photon_maps *maps, const char *origin, const char *decisions);
/* Persist a file's bytes as they are (already validated against key: maps from a peer). */
void pm_diskcache_store_raw(const char *key, const void *buf, size_t len);
/* The file path of a key (for GET /v1/maps/KEY); false if the key is not a valid one. */
bool pm_diskcache_path(const char *key, char *path, size_t n);

typedef struct {
    uint64_t hits, misses, writes, rejected, evictions;
    uint64_t bytes, budget;
    int files;
} pm_diskcache_stats;
void pm_diskcache_get_stats(pm_diskcache_stats *st);

#endif
