/* remote.h — the `photon` CLI's side of the photond HTTP API (proto/api.md): the connection
 * settings every daemon command shares (--server, --token-file, --json), requests over
 * libcurl (clients/http_client.c), error display, and the job helpers built on them —
 * waiting with a progress display and fetching results (clients/job_wait.c). */
#ifndef PM_REMOTE_H
#define PM_REMOTE_H

#include <getopt.h>
#include <jansson.h>
#include <stddef.h>

enum { PM_URL_LEN = 512, PM_TOKEN_LEN = 512, PM_ROUTE_KEY_LEN = 65 };

/* Where and how to reach the daemon. */
typedef struct {
    char server[PM_URL_LEN]; /* base URL without a trailing '/', e.g. http://127.0.0.1:8080 */
    char token[PM_TOKEN_LEN]; /* bearer token ("" = none) */
    const char *server_opt, *token_file_opt;
    int json; /* --json: print the server's JSON as is */
    char route_key[PM_ROUTE_KEY_LEN]; /* sent as "X-Photon-Key: KEY" when set (farm routing) */
} pm_remote;

/* The farm routing key of a job request (clients/route_key.c): the inline scene's photon key,
 * or a hash of the bundled scene's name and photon overrides; "" if there is none. */
void pm_remote_route_key(const json_t *req, char out[PM_ROUTE_KEY_LEN]);

/* The options every daemon command takes; add PM_REMOTE_LONG_OPTIONS to a getopt_long table
 * and pass each option returned to pm_remote_option. */
enum { PM_OPT_SERVER = 1000, PM_OPT_TOKEN_FILE, PM_OPT_JSON };
#define PM_REMOTE_LONG_OPTIONS                                                                          \
    {"server", required_argument, NULL, PM_OPT_SERVER}, {"token-file", required_argument, NULL, PM_OPT_TOKEN_FILE}, \
        {"json", no_argument, NULL, PM_OPT_JSON}
#define PM_REMOTE_USAGE "[--server URL] [--token-file F] [--json]"

/* 1 if c was one of the common options (and is now recorded), else 0. */
int pm_remote_option(pm_remote *r, int c, const char *arg);
/* After option parsing: the server from --server, $PHOTON_SERVER or http://127.0.0.1:8080, the
 * token from --token-file or $PHOTON_TOKEN_FILE. Returns an exit code (0 = ready). */
int pm_remote_setup(pm_remote *r);

/* A growable byte buffer (NUL-terminated when non-empty). */
typedef struct {
    char *data;
    size_t len, cap;
} pm_buf;

typedef struct {
    long status; /* HTTP status; 0 when no answer came (connection failure, already reported) */
    pm_buf body;
} pm_http_reply;

void pm_http_reply_free(pm_http_reply *r);

/* One request: method GET/POST/DELETE, path ("/v1/jobs"), an optional JSON body, a total
 * timeout. A connection failure is reported on stderr with the URL tried, and returns
 * PM_EXIT_FAILED with out->status 0; otherwise 0 with the status and body in *out (any HTTP
 * status: check it, and report a non-2xx one with pm_http_report). */
int pm_http_request(const pm_remote *r, const char *method, const char *path, const char *json_body,
                    long timeout_s, pm_http_reply *out);
/* The same with any body (len bytes, Content-Type ctype; body NULL for none): PUT of assets. */
int pm_http_request_body(const pm_remote *r, const char *method, const char *path, const char *ctype,
                         const void *body, size_t len, long timeout_s, pm_http_reply *out);
/* GET path into the file out_path (written to a temporary file in the same directory, then
 * renamed, so a failed transfer leaves no partial file). Returns an exit code; errors from the
 * server are reported. */
int pm_http_download(const pm_remote *r, const char *path, const char *out_path, long timeout_s);
/* Report a non-2xx reply: "photon: METHOD URL: 400 invalid: FIELD: MESSAGE" from the error
 * body (or the raw status when the body is not an error document). Returns the exit code. */
int pm_http_report(const pm_remote *r, const char *method, const char *path, const pm_http_reply *rep);

/* Print a reply's body to stdout as it came (plus a newline if it lacks one). */
void pm_http_print_body(const pm_http_reply *rep);
/* GET path and print the JSON body as is (--json); a non-2xx answer is reported. Returns the
 * exit code. */
int pm_http_get_print(const pm_remote *r, const char *path);

/* Parse a reply body as a JSON object (NULL with a message on stderr if it is not one). */
json_t *pm_http_json(const pm_http_reply *rep, const char *what);

/* True when id is a plausible job id (URL-safe: letters, digits, '-', '_'; 1..128 chars). */
int pm_job_id_ok(const char *id);

/* Long-poll GET /v1/jobs/ID until the job is done, failed or cancelled, showing progress on
 * stderr unless quiet (a bar with phase, percent and ETA on a terminal, plain lines otherwise).
 * timeout_s <= 0 waits forever. On success *job_out is the final job document (caller frees).
 * Returns 0 when the job is done, PM_EXIT_FAILED when it failed or was cancelled (the job's
 * error is printed) or the wait timed out, another exit code for request errors. */
int pm_remote_wait(const pm_remote *r, const char *id, double timeout_s, int quiet, json_t **job_out);

/* Fetch a finished job's result into path: result.png when path ends in .png (any case), else
 * result.exr. Returns an exit code. */
int pm_remote_fetch(const pm_remote *r, const char *id, const char *path);

/* Print a one-line human summary of the job's error (if any) to stderr. */
void pm_remote_print_job_error(const json_t *job);

#endif
