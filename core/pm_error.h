/* pm_error.h — errors as values: a status code plus the field (JSON-pointer-like path such as
 * "shapes[3].radius") and a human message. Produced by proto/ and core/, mapped to HTTP status
 * codes by server/ and to exit codes by clients/, each in one place. */
#ifndef PM_ERROR_H
#define PM_ERROR_H

#include <stddef.h>

typedef enum {
    PM_OK = 0,
    PM_ERR_INVALID,     /* the input breaks a rule; field says where */
    PM_ERR_NOT_FOUND,   /* a named thing (scene, file, material) does not exist */
    PM_ERR_TOO_LARGE,   /* the input exceeds a limit (size, pixels, memory estimate) */
    PM_ERR_IO,          /* reading or writing a file failed */
    PM_ERR_NOMEM,       /* an allocation failed */
    PM_ERR_CANCELLED,   /* the work was cancelled */
    PM_ERR_INTERNAL     /* a library call failed unexpectedly (Embree, OpenEXR...) */
} pm_status;

typedef struct {
    pm_status code;
    char field[128];
    char message[384];
} pm_error;

/* Fill err (if non-NULL) and return code. printf-style message. */
pm_status pm_error_set(pm_error *err, pm_status code, const char *field, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
void pm_error_clear(pm_error *err);
/* Stable lower-case name of a status, e.g. "invalid", used in JSON error bodies. */
const char *pm_status_name(pm_status code);

#endif
