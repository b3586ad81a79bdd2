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

#endif
