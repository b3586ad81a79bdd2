/* jobs.h — the job store: every job the daemon knows (queued, running, finished), their states
 * and transitions, persistence in data_dir/jobs/ID/ (spec.json, status.json, results), recovery
 * after a restart, and retention (--keep-jobs, --keep-days: finished jobs past the policy are
 * removed with their files). One mutex (the jobs lock) guards all jobs and the queue; a
 * condition variable wakes long-polls on any state or phase change. A pm_job pointer is valid
 * while the lock is held, or while the holder has a reference (pm_jobs_get / pm_jobs_put):
 * retention never removes a referenced job. */
#ifndef PM_SRV_JOBS_H
#define PM_SRV_JOBS_H

#include <pthread.h>
#include <stdbool.h>
#include <stdint.h>

#include <jansson.h>

#include "pm_error.h"
#include "pm_render.h"

typedef enum {
    PM_JOB_QUEUED = 0,
    PM_JOB_RUNNING,     /* reported as "photons" or "rendering" by the render's phase */
    PM_JOB_DONE,
    PM_JOB_FAILED,
    PM_JOB_CANCELLED
} pm_job_state;

typedef enum { PM_CACHE_NONE = 0, PM_CACHE_HIT, PM_CACHE_MISS } pm_cache_use;
/* Where a job's photon maps came from: the in-memory cache, the disk cache (a .pmaps file of
 * an earlier daemon run), or traced by the job. */
typedef enum { PM_MAPS_NONE = 0, PM_MAPS_MEMORY, PM_MAPS_DISK, PM_MAPS_TRACED, PM_MAPS_SHARED, PM_MAPS_PEER } pm_maps_source;

enum { PM_OUT_EXR = 1, PM_OUT_PNG = 2 };
enum { PM_JOB_ID_LEN = 80 };

typedef struct pm_job {
    char id[PM_JOB_ID_LEN];
    pm_job_state state;
    int priority;
    uint64_t seq;                   /* creation order (queue FIFO tie-break) */
    int64_t created_ms, started_ms, finished_ms; /* 0 = not yet */
    char scene_name[64];            /* "" for inline scenes */
    char integrator[32];
    int width, height;
    unsigned outputs;               /* PM_OUT_* */
    uint64_t est_bytes;             /* memory estimate at submission */
    /* live progress (atomics; written by the render) */
    pm_progress progress;
    bool cancel_requested;          /* DELETE while running */
    /* results */
    pm_cache_use photon_cache;
    pm_maps_source maps_source;
    bool has_stats;
    pm_render_stats stats;
    bool has_error;
    pm_error error;
    /* the running render (film, published curve, preview cache), NULL when not running;
     * the pointer is guarded by the jobs lock, the object by its own reference count */
    struct pm_live *live;
    /* store bookkeeping (jobs.c, under the jobs lock) */
    int refs;                       /* HTTP requests and the scheduler using the record */
    struct pm_job *hnext;           /* id hash chain */
    struct pm_job *prev, *next;     /* every job */
    struct pm_job *fprev, *fnext;   /* finished jobs, in the order they finished */
    bool in_finished;
    bool retired;                   /* out of the store, in use: removed by the last pm_jobs_put */
} pm_job;

/* Reported states: queued | photons | rendering | done | failed | cancelled. */
enum { PM_NREPORTED_STATES = 6 };
extern const char *const pm_reported_state_names[PM_NREPORTED_STATES];
int pm_job_reported_state(const pm_job *j);   /* index into pm_reported_state_names */
const char *pm_job_state_name(const pm_job *j);

pm_status pm_jobs_init(pm_error *err);  /* creates data_dir/jobs, recovers jobs from disk */
void pm_jobs_shutdown(void);            /* wakes every waiter and the scheduler for exit */
bool pm_jobs_shutting_down(void);

void pm_jobs_lock(void);
void pm_jobs_unlock(void);

/* Submit a validated request: persists spec (the request JSON) and status, then queues it.
 * Fills *out, with a reference (pm_jobs_put). Returns PM_ERR_TOO_LARGE when the queue is full (err->field "queue"). */
/* bundle_dir: NULL, or a directory with the job's extracted bundle, moved (renamed) to
 * jobs/ID/bundle before the job is queued (on the same file system: DATA_DIR/uploads). */
pm_status pm_jobs_submit(json_t *spec, const char *bundle_dir, const char *scene_name, const char *integrator, int width,
                         int height, unsigned outputs, int priority, uint64_t est_bytes,
                         pm_job **out, pm_error *err);
/* Find by id (NULL if unknown), O(1), with a reference the caller gives back with
 * pm_jobs_put. Takes the lock. */
pm_job *pm_jobs_get(const char *id);
void pm_jobs_put(pm_job *j);
/* Retention: removes finished jobs past --keep-jobs / --keep-days that nobody references (from
 * memory, then their directory: renamed to jobs/.removed-ID, then deleted). Returns how many.
 * Runs after every finished job and once a minute; callable any time (takes the lock). */
int pm_jobs_retain(void);
/* Jobs in memory (all states); takes the lock. */
int pm_jobs_count(void);
/* Snapshot of all jobs, newest first (malloc'ed array; caller frees). Call under the lock. */
pm_job **pm_jobs_list(int *n);
/* Counts by reported state and the queue length; takes the lock. */
void pm_jobs_counts(long counts[PM_NREPORTED_STATES], long *queue_len);
/* Queue position of a job (0 = next), -1 if not queued. Call under the lock. */
int pm_jobs_queue_position(const pm_job *j);

/* DELETE: queued -> cancelled now; running -> progress.cancel = 1 (the scheduler then marks it
 * cancelled). Returns false if the job already finished done or failed. */
bool pm_jobs_cancel(pm_job *j);
/* Shutdown: cancel the running job's render without marking it cancelled (it is re-queued). */
void pm_jobs_interrupt_running(void);

/* Long-poll: waits until the job's reported state or phase changes or timeout_s passes; returns at
 * once for a finished job. Woken by the change itself (pm_jobs_notify from the render's phase
 * hook), never by polling. */
void pm_jobs_wait_change(pm_job *j, double timeout_s);

/* For the scheduler: blocks until a job is queued (returns it, now RUNNING and persisted, with
 * a reference: pm_jobs_put) or the daemon shuts down (returns NULL). Runs retention once a
 * minute while it waits. */
pm_job *pm_jobs_next(void);
/* For the scheduler: a running job ends in state (DONE, FAILED, CANCELLED) or, with
 * requeue, goes back to QUEUED on disk only (shutdown interrupted it). */
void pm_jobs_finish(pm_job *j, pm_job_state state, const pm_error *e);
void pm_jobs_requeue_on_disk(pm_job *j);
/* Persist the job's status.json (takes the lock to snapshot). */
void pm_jobs_persist(pm_job *j);
/* Notify long-polls of a change not made through the functions above. */
void pm_jobs_notify(void);
/* Sets / clears the job's live render (under the lock). Setting takes no reference; the store
 * holds the one the caller created, clearing returns it (to pm_live_unref). */
void pm_jobs_set_live(pm_job *j, struct pm_live *l);
struct pm_live *pm_jobs_take_live(pm_job *j);
/* The job's live render with a reference (pm_live_unref), or NULL. */
struct pm_live *pm_jobs_get_live(pm_job *j);

/* Paths inside the job's directory. */
void pm_job_path(const pm_job *j, const char *file, char *buf, size_t n);

#endif
