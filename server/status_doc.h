/* status_doc.h — the one description of a job's status document (GET /v1/jobs/ID and the
 * persisted data_dir/jobs/ID/status.json): which JSON path holds which pm_job field, for the
 * scalar fields and the named enums. json_out.c writes through it and recovery (jobs.c) reads
 * back through it, so a field added here is both served and restored. */
#ifndef PM_SRV_STATUS_DOC_H
#define PM_SRV_STATUS_DOC_H

#include <jansson.h>

#include "jobs.h"

/* Which parts of the document a field belongs to. */
enum {
    PM_SD_PUBLIC = 1,   /* always written */
    PM_SD_STATS = 2,    /* in "stats" (written when the job has stats or is running) */
    PM_SD_INTERNAL = 4, /* in "internal": persisted only, never served */
};

/* Set every field of the parts `parts` at its path in doc (objects on the way are created). */
void pm_status_doc_write(json_t *doc, const pm_job *j, unsigned parts);
/* Read every field of the parts `parts` from doc into j (missing or mistyped: 0 / ""). */
void pm_status_doc_read(const json_t *doc, pm_job *j, unsigned parts);

/* Named values (both directions). */
const char *pm_cache_use_name(pm_cache_use c);
pm_cache_use pm_cache_use_parse(const char *s);
pm_maps_source pm_maps_source_parse(const char *s);

#endif
