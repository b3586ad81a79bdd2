/* http_errors.c — maps pm_status (and the few server-specific cases, told apart by field) to HTTP
 * status codes and error-body codes, in one table. */
#include "http_errors.h"

#include <string.h>

unsigned pm_http_status_for(const pm_error *e)
{
    switch (e->code) {
    case PM_OK: return 200;
    case PM_ERR_INVALID: return 400;
    case PM_ERR_NOT_FOUND: return 404;
    case PM_ERR_TOO_LARGE: return strcmp(e->field, "queue") == 0 ? 429 : strcmp(e->field, "quota") == 0 ? 507 : 413;
    case PM_ERR_CANCELLED: return 409;
    case PM_ERR_NOMEM: return 503;
    case PM_ERR_IO: return 500;
    case PM_ERR_INTERNAL: return 500;
    }
    return 500;
}

const char *pm_http_code_for(const pm_error *e)
{
    if (e->code == PM_ERR_TOO_LARGE && strcmp(e->field, "queue") == 0)
        return "queue_full";
    if (e->code == PM_ERR_TOO_LARGE && strcmp(e->field, "quota") == 0)
        return "insufficient_storage";
    return pm_status_name(e->code);
}
