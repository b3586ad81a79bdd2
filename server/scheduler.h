/* scheduler.h — the one thread that runs jobs: takes the next queued job, resolves its spec,
 * builds the scene, consults the photon-map cache, renders on the daemon's single thread pool
 * and writes the results. */
#ifndef PM_SRV_SCHEDULER_H
#define PM_SRV_SCHEDULER_H

#include "pm_error.h"

struct pm_job;

pm_status pm_sched_start(pm_error *err);
/* Call after pm_jobs_shutdown() and pm_jobs_interrupt_running(): waits for the thread. */
void pm_sched_join(void);
/* Encode the running job's film so far as PNG (preview). PM_ERR_NOT_FOUND (-> 409) if the job
 * has no film now. */
pm_status pm_sched_preview(struct pm_job *j, unsigned char **png, size_t *len, pm_error *err);

#endif
