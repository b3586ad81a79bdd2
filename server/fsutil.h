/* fsutil.h — small file-system and time helpers used by the job store: atomic file writes,
 * directory creation, wall-clock times and ISO-8601 formatting. */
#ifndef PM_SRV_FSUTIL_H
#define PM_SRV_FSUTIL_H

#include <stddef.h>
#include <stdint.h>

#include "pm_atomic_file.h"
#include "pm_error.h"

/* Write data to path atomically (core's pm_atomic_write: a temporary file in the same
 * directory, fsync, rename, fsync of the directory). After a crash either the old or the new
 * content is there. Every file the daemon keeps is written through this or pm_atomic_commit. */
static inline pm_status pm_write_file_atomic(const char *path, const void *data, size_t len, pm_error *err)
{
    return pm_atomic_write(path, data, len, NULL, err);
}
/* mkdir -p (mode 0755). */
pm_status pm_mkdir_p(const char *path, pm_error *err);
/* Milliseconds since the Unix epoch. */
int64_t pm_wall_ms(void);
/* "2025-01-31T12:34:56.789Z" */
void pm_iso8601(int64_t ms, char *buf, size_t n);

#endif
