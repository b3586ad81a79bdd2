/* cli.h — shared pieces of the `photon` command-line tool: exit codes (one mapping from
 * pm_status), progress display, and the subcommands' entry points. */
#ifndef PM_CLI_H
#define PM_CLI_H

#include "pm_error.h"
#include "pm_render.h"

/* Exit codes (documented in README.md). */
enum { PM_EXIT_OK = 0, PM_EXIT_FAILED = 1, PM_EXIT_USAGE = 2, PM_EXIT_REGRESSION = 3 };

/* The one place a pm_status becomes an exit code. */
int pm_cli_exit_code(pm_status st);
/* Print "photon: FIELD: MESSAGE" to stderr. */
void pm_cli_print_error(const pm_error *err);

/* Progress display for a running render: a bar on a terminal, plain lines otherwise. */
typedef struct pm_cli_progress pm_cli_progress;
pm_cli_progress *pm_cli_progress_start(pm_progress *p, int quiet);
void pm_cli_progress_stop(pm_cli_progress *cp);

int pm_cmd_render(int argc, char **argv);
int pm_cmd_diff(int argc, char **argv);

#endif
