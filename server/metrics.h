/* metrics.h — daemon counters and the Prometheus text exposition for GET /metrics. */
#ifndef PM_SRV_METRICS_H
#define PM_SRV_METRICS_H

#include <stddef.h>
#include <stdint.h>

void pm_metrics_job_finished(double render_s, uint64_t photons_emitted, uint64_t samples);
void pm_metrics_request(unsigned http_status);
/* Average seconds a finished job took (0 if none yet); used for Retry-After. */
double pm_metrics_avg_job_seconds(void);
/* The exposition text (malloc'ed, NUL-terminated). */
char *pm_metrics_text(size_t *len);

#endif
