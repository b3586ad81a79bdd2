/* util.c — exit-code mapping (from pm_status and from photond's HTTP statuses) and error
 * printing for the CLI. */
#include <stdio.h>
#include <string.h>

#include "cli.h"

int pm_cli_exit_code(pm_status st)
{
    switch (st) {
    case PM_OK: return PM_EXIT_OK;
    case PM_ERR_INVALID:
    case PM_ERR_NOT_FOUND:
    case PM_ERR_TOO_LARGE: return PM_EXIT_USAGE;
    default: return PM_EXIT_FAILED;
    }
}

int pm_cli_exit_code_http(long http_status)
{
    if (http_status >= 200 && http_status < 300) return PM_EXIT_OK;
    switch (http_status) {
    case 400: /* invalid */
    case 401: /* unauthorized: a missing or wrong --token-file */
    case 404: /* unknown job or output */
    case 405:
    case 413: /* too large */
    case 415: return PM_EXIT_USAGE;
    default: return PM_EXIT_FAILED; /* 409, 429, 5xx, no answer */
    }
}

void pm_cli_print_error(const pm_error *err)
{
    /* many messages already start with their field ("render.spp: must be ..."): say it once */
    size_t n = strlen(err->field);
    if (n && strncmp(err->message, err->field, n) != 0) fprintf(stderr, "photon: %s: %s\n", err->field, err->message);
    else fprintf(stderr, "photon: %s\n", err->message);
}
