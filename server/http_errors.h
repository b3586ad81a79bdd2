/* http_errors.h — the one place that maps errors (pm_status + field) to HTTP status codes. */
#ifndef PM_SRV_HTTP_ERRORS_H
#define PM_SRV_HTTP_ERRORS_H

#include "pm_error.h"

/* 400 invalid, 404 not found, 413 too large, 429 queue full (field "queue"), 409 cancelled /
 * not ready, 503 out of memory or shutting down, 500 I/O and internal failures. */
unsigned pm_http_status_for(const pm_error *e);
/* The "code" string of an error body for that error. */
const char *pm_http_code_for(const pm_error *e);

#endif
