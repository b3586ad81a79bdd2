/* http.h — the HTTP API (libmicrohttpd): start, stop accepting, stop. See proto/api.md. */
#ifndef PM_SRV_HTTP_H
#define PM_SRV_HTTP_H

#include "pm_error.h"

pm_status pm_http_start(pm_error *err);
void pm_http_quiesce(void);  /* stop accepting new connections */
void pm_http_stop(void);     /* close every connection and join MHD's threads */

#endif
