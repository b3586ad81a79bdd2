/* pm_atomic_file.h — the one way files are replaced (EXR and PNG results, photon-map files, the
 * daemon's status documents, assets, disk-cached maps): written under a temporary name beside
 * the target, flushed (fsync), renamed over the target, and the directory flushed, so after a
 * crash the path holds either the old or the whole new content, never a part. Temporary names
 * contain ".tmp." (PATH.tmp.PID.N[EXT]); the daemon removes leftovers at start-up. */
#ifndef PM_ATOMIC_FILE_H
#define PM_ATOMIC_FILE_H

#include <stddef.h>

#include "pm_error.h"

/* A temporary name for path (unique within the process): PATH.tmp.PID.N, then ext if given
 * (writers that pick the format from the extension). field names errors (NULL: none). */
pm_status pm_atomic_tmp_name(char *tmp, size_t size, const char *path, const char *ext, const char *field,
                             pm_error *err);
/* tmp (written and closed) becomes path: fsync tmp, rename, fsync path's directory. tmp is
 * removed on failure. */
pm_status pm_atomic_commit(const char *tmp, const char *path, const char *field, pm_error *err);
/* The whole of data as the new content of path. */
pm_status pm_atomic_write(const char *path, const void *data, size_t len, const char *field, pm_error *err);

#endif
