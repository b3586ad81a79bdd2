/* pm_error.c — the error record helpers and the one table of status names. */
#include "pm_error.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

static const char *const status_names[] = {
    [PM_OK] = "ok",
    [PM_ERR_INVALID] = "invalid",
    [PM_ERR_NOT_FOUND] = "not_found",
    [PM_ERR_TOO_LARGE] = "too_large",
    [PM_ERR_IO] = "io",
    [PM_ERR_NOMEM] = "out_of_memory",
    [PM_ERR_CANCELLED] = "cancelled",
    [PM_ERR_INTERNAL] = "internal",
};

pm_status pm_error_set(pm_error *err, pm_status code, const char *field, const char *fmt, ...)
{
    if (!err) return code;
    err->code = code;
    snprintf(err->field, sizeof err->field, "%s", field ? field : "");
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err->message, sizeof err->message, fmt, ap);
    va_end(ap);
    return code;
}

void pm_error_clear(pm_error *err)
{
    if (err) memset(err, 0, sizeof *err);
}

const char *pm_status_name(pm_status code)
{
    if ((unsigned)code < sizeof status_names / sizeof status_names[0] && status_names[code]) return status_names[code];
    return "unknown";
}
