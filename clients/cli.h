/* cli.h — shared pieces of the `photon` command-line tool: exit codes (one mapping from
 * pm_status), progress display, and the subcommands' entry points. */
#ifndef PM_CLI_H
#define PM_CLI_H

#include "pm_error.h"
#include "pm_render.h"

/* Exit codes (documented in README.md and in `photon --help`). */
enum { PM_EXIT_OK = 0, PM_EXIT_FAILED = 1, PM_EXIT_USAGE = 2, PM_EXIT_REGRESSION = 3 };

/* The one place a pm_status becomes an exit code. */
int pm_cli_exit_code(pm_status st);
/* The one place an HTTP status from photond becomes an exit code: 2xx 0; 400, 401, 404, 405,
 * 413, 415 (the request was wrong) 2; anything else (409 not ready or conflict, 429 queue full,
 * 5xx, no answer at all) 1. */
int pm_cli_exit_code_http(long http_status);
/* Print "photon: FIELD: MESSAGE" to stderr. */
void pm_cli_print_error(const pm_error *err);

/* Progress display for a running render: a bar on a terminal, plain lines otherwise. */
typedef struct pm_cli_progress pm_cli_progress;
pm_cli_progress *pm_cli_progress_start(pm_progress *p, int quiet);
void pm_cli_progress_stop(pm_cli_progress *cp);

int pm_cmd_render(int argc, char **argv);
int pm_cmd_photons(int argc, char **argv); /* clients/cmd_render.c: trace and write photon maps */
int pm_cmd_diff(int argc, char **argv);
int pm_cmd_merge(int argc, char **argv); /* clients/cmd_merge.c: farm tiles into one image */
/* clients/cmd_import.c: pbrt and glTF scenes into our JSON, and the temporary import that lets
 * `photon render` take them directly (files in tmpdir: remove with pm_cli_remove_import_dir). */
int pm_cmd_import(int argc, char **argv);
#include <jansson.h>
#include "pm_import.h"
pm_status pm_cli_import_temp(const char *path, int quiet, json_t **root, char *tmpdir, size_t cap,
                             pm_import_report *rep, pm_error *err);
void pm_cli_remove_import_dir(const char *dir);
void pm_cli_print_notes(const pm_import_report *rep);
/* The daemon's client side (clients/cmd_submit.c, clients/cmd_jobs.c over clients/remote.h). */
int pm_cmd_submit(int argc, char **argv);
int pm_cmd_status(int argc, char **argv);
int pm_cmd_wait(int argc, char **argv);
int pm_cmd_fetch(int argc, char **argv);
int pm_cmd_cancel(int argc, char **argv);
int pm_cmd_list(int argc, char **argv);

#endif
