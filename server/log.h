/* log.h — one-line log records to stderr (requests, job transitions, daemon events). */
#ifndef PM_SRV_LOG_H
#define PM_SRV_LOG_H

void pm_log(const char *fmt, ...) __attribute__((format(printf, 1, 2)));

#endif
