/* auth.h — bearer-token check for /v1 requests (--token-file). */
#ifndef PM_SRV_AUTH_H
#define PM_SRV_AUTH_H

#include <stdbool.h>

#include "pm_error.h"

/* Read the token (first line, surrounding whitespace trimmed) into pm_cfg.token. */
pm_status pm_auth_load(const char *path, pm_error *err);
bool pm_auth_enabled(void);
/* The value of the Authorization header (may be NULL). Constant time in the token. */
bool pm_auth_check(const char *authorization);

#endif
