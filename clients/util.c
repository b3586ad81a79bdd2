/* util.c — exit-code mapping and error printing for the CLI. */
#include <stdio.h>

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

void pm_cli_print_error(const pm_error *err)
{
    if (err->field[0]) fprintf(stderr, "photon: %s: %s\n", err->field, err->message);
    else fprintf(stderr, "photon: %s\n", err->message);
}
