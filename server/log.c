/* log.c — one-line log records to stderr with a UTC timestamp. A whole line is written with
 * one call so lines from different threads never interleave. */
#include "log.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "fsutil.h"

void pm_log(const char *fmt, ...)
{
    char line[1024];
    char ts[40];
    pm_iso8601(pm_wall_ms(), ts, sizeof ts);
    int n = snprintf(line, sizeof line, "%s ", ts);
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(line + n, sizeof line - (size_t)n - 1, fmt, ap);
    va_end(ap);
    size_t len = strlen(line);
    line[len++] = '\n';
    ssize_t w = write(STDERR_FILENO, line, len);
    (void)w;
}
