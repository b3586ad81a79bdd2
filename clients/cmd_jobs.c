/* cmd_jobs.c — the job commands of the `photon` CLI against a running photond: `status ID`,
 * `wait ID`, `fetch ID -o OUT`, `cancel ID` and `list`. Each parses its options (plus the
 * common --server/--token-file/--json of remote.h), makes its requests through
 * clients/http_client.c and prints a human summary, or with --json the daemon's JSON as is. */
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "remote.h"

typedef struct {
    pm_remote remote;
    const char *id, *out, *out_png, *state;
    double timeout_s;
    long limit;
    int quiet;
} job_args;

enum { O_TIMEOUT = 1, O_QUIET, O_OUT, O_PNG, O_STATE, O_LIMIT };

static int usage(const char *cmd)
{
    if (!strcmp(cmd, "status")) fprintf(stderr, "usage: photon status ID " PM_REMOTE_USAGE "\n");
    else if (!strcmp(cmd, "wait")) fprintf(stderr, "usage: photon wait ID [--timeout S] [--quiet] " PM_REMOTE_USAGE "\n");
    else if (!strcmp(cmd, "fetch"))
        fprintf(stderr, "usage: photon fetch ID -o OUT.exr|OUT.png [--png OUT.png] [--server URL] [--token-file F]\n");
    else if (!strcmp(cmd, "cancel")) fprintf(stderr, "usage: photon cancel ID " PM_REMOTE_USAGE "\n");
    else fprintf(stderr, "usage: photon list [--state STATE] [--limit N] " PM_REMOTE_USAGE "\n");
    return PM_EXIT_USAGE;
}

/* Parse the options of `cmd`; takes_id says whether one ID argument is required. */
static int parse(const char *cmd, int argc, char **argv, int takes_id, job_args *a)
{
    static const struct option opts[] = {{"timeout", required_argument, NULL, O_TIMEOUT},
                                         {"quiet", no_argument, NULL, O_QUIET},
                                         {"output", required_argument, NULL, O_OUT},
                                         {"png", required_argument, NULL, O_PNG},
                                         {"state", required_argument, NULL, O_STATE},
                                         {"limit", required_argument, NULL, O_LIMIT},
                                         PM_REMOTE_LONG_OPTIONS,
                                         {NULL, 0, NULL, 0}};
    memset(a, 0, sizeof *a);
    optind = 1;
    int c;
    while ((c = getopt_long(argc, argv, "o:q", opts, NULL)) != -1) {
        if (pm_remote_option(&a->remote, c, optarg)) continue;
        char *end;
        int ok = 1;
        switch (c) {
        case O_TIMEOUT:
            a->timeout_s = strtod(optarg, &end);
            ok = !strcmp(cmd, "wait") && *optarg && !*end && a->timeout_s >= 0 && a->timeout_s <= 1e9;
            break;
        case 'q':
        case O_QUIET: a->quiet = 1; ok = !strcmp(cmd, "wait"); break;
        case 'o':
        case O_OUT: a->out = optarg; ok = !strcmp(cmd, "fetch"); break;
        case O_PNG: a->out_png = optarg; ok = !strcmp(cmd, "fetch"); break;
        case O_STATE: a->state = optarg; ok = !strcmp(cmd, "list"); break;
        case O_LIMIT:
            a->limit = strtol(optarg, &end, 10);
            ok = !strcmp(cmd, "list") && *optarg && !*end && a->limit >= 1 && a->limit <= 10000;
            if (!ok) fprintf(stderr, "photon: --limit: an integer in [1, 10000]\n");
            break;
        default: ok = 0;
        }
        if (!ok) return usage(cmd);
    }
    if (takes_id) {
        if (optind != argc - 1) return usage(cmd);
        a->id = argv[optind];
        if (!pm_job_id_ok(a->id)) {
            fprintf(stderr, "photon: \"%.80s\" is not a job id (letters, digits, '-' and '_')\n", a->id);
            return PM_EXIT_USAGE;
        }
    } else if (optind != argc) {
        return usage(cmd);
    }
    return pm_remote_setup(&a->remote);
}

/* GET a JSON object; 0 and *out on success, else the exit code (reported). */
static int get_json(const pm_remote *r, const char *path, json_t **out)
{
    *out = NULL;
    pm_http_reply rep;
    int rc = pm_http_request(r, "GET", path, NULL, 60, &rep);
    if (rc) return rc;
    if (rep.status != 200) rc = pm_http_report(r, "GET", path, &rep);
    else if (!(*out = pm_http_json(&rep, path))) rc = PM_EXIT_FAILED;
    pm_http_reply_free(&rep);
    return rc;
}

static const char *str_or(const json_t *o, const char *key, const char *dflt)
{
    const char *s = json_string_value(json_object_get(o, key));
    return s ? s : dflt;
}

static double num_or(const json_t *o, const char *key, double dflt)
{
    const json_t *v = json_object_get(o, key);
    return json_is_number(v) ? json_number_value(v) : dflt;
}

static void print_status(const json_t *j)
{
    const json_t *p = json_object_get(j, "progress");
    const json_t *img = json_object_get(j, "image");
    const char *state = str_or(j, "state", "?");
    printf("id          %s\n", str_or(j, "id", "?"));
    printf("state       %s\n", state);
    printf("progress    %s %.1f%%", str_or(p, "phase", state), 100.0 * num_or(p, "fraction", 0));
    int ended = !strcmp(state, "done") || !strcmp(state, "failed") || !strcmp(state, "cancelled");
    if (!ended && num_or(p, "eta_s", -1) >= 0) printf(", eta %.1f s", num_or(p, "eta_s", 0));
    if (json_is_integer(json_object_get(p, "queue_position")) && !strcmp(state, "queued"))
        printf(", queue position %lld", (long long)json_integer_value(json_object_get(p, "queue_position")));
    printf("\n");
    printf("scene       %s\n", str_or(j, "scene_name", "(inline)"));
    printf("integrator  %s\n", str_or(j, "integrator", "?"));
    printf("image       %.0fx%.0f\n", num_or(img, "width", 0), num_or(img, "height", 0));
    printf("priority    %.0f\n", num_or(j, "priority", 0));
    printf("created     %s\n", str_or(j, "created", "-"));
    printf("started     %s\n", str_or(j, "started", "-"));
    printf("finished    %s\n", str_or(j, "finished", "-"));
    const json_t *st = json_object_get(j, "stats");
    if (json_is_object(st)) {
        const json_t *ph = json_object_get(st, "photons"), *tm = json_object_get(st, "times");
        printf("photon maps %s (emitted %.0f, global %.0f, caustic %.0f)\n", str_or(st, "photon_cache", "?"),
               num_or(ph, "emitted", 0), num_or(ph, "global", 0), num_or(ph, "caustic", 0));
        printf("times       photons %.3f s, preprocess %.3f s, render %.3f s, total %.3f s\n",
               num_or(tm, "photons_s", 0), num_or(tm, "preprocess_s", 0), num_or(tm, "render_s", 0),
               num_or(tm, "total_s", 0));
        printf("samples     %.0f (nan/inf %.0f, negative %.0f)\n", num_or(st, "samples", 0),
               num_or(st, "nan_samples", 0), num_or(st, "negative_samples", 0));
        size_t i;
        const json_t *d;
        json_array_foreach(json_object_get(st, "skipped"), i, d) printf("decision    %s\n", json_string_value(d));
    }
    const json_t *e = json_object_get(j, "error");
    if (json_is_object(e)) {
        const char *f = str_or(e, "field", "");
        printf("error       %s: %s%s%s\n", str_or(e, "code", "error"), f, f[0] ? ": " : "", str_or(e, "message", ""));
    }
    const json_t *links = json_object_get(j, "links");
    if (!strcmp(state, "done")) {
        if (json_object_get(links, "result_exr")) printf("result      %s\n", str_or(links, "result_exr", ""));
        if (json_object_get(links, "result_png")) printf("result      %s\n", str_or(links, "result_png", ""));
    }
}

int pm_cmd_status(int argc, char **argv)
{
    job_args a;
    int rc = parse("status", argc, argv, 1, &a);
    if (rc) return rc;
    char path[256];
    snprintf(path, sizeof path, "/v1/jobs/%s", a.id);
    if (a.remote.json) return pm_http_get_print(&a.remote, path);
    json_t *j;
    if ((rc = get_json(&a.remote, path, &j))) return rc;
    print_status(j);
    json_decref(j);
    return PM_EXIT_OK;
}

int pm_cmd_wait(int argc, char **argv)
{
    job_args a;
    int rc = parse("wait", argc, argv, 1, &a);
    if (rc) return rc;
    json_t *final = NULL;
    rc = pm_remote_wait(&a.remote, a.id, a.timeout_s, a.quiet, &final);
    if (final) {
        if (a.remote.json) {
            char path[256];
            snprintf(path, sizeof path, "/v1/jobs/%s", a.id);
            int prc = pm_http_get_print(&a.remote, path);
            if (!rc) rc = prc;
        } else {
            printf("%s %s\n", a.id, str_or(final, "state", "?"));
        }
    }
    json_decref(final);
    return rc;
}

int pm_cmd_fetch(int argc, char **argv)
{
    job_args a;
    int rc = parse("fetch", argc, argv, 1, &a);
    if (rc) return rc;
    if (!a.out && !a.out_png) {
        fprintf(stderr, "photon: fetch: give -o OUT.exr (or OUT.png) and/or --png OUT.png\n");
        return usage("fetch");
    }
    if (a.out && (rc = pm_remote_fetch(&a.remote, a.id, a.out))) return rc;
    if (a.out_png) {
        char path[256];
        snprintf(path, sizeof path, "/v1/jobs/%s/result.png", a.id);
        rc = pm_http_download(&a.remote, path, a.out_png, 600);
    }
    return rc;
}

int pm_cmd_cancel(int argc, char **argv)
{
    job_args a;
    int rc = parse("cancel", argc, argv, 1, &a);
    if (rc) return rc;
    char path[256];
    snprintf(path, sizeof path, "/v1/jobs/%s", a.id);
    pm_http_reply rep;
    if ((rc = pm_http_request(&a.remote, "DELETE", path, NULL, 60, &rep))) return rc;
    if (rep.status < 200 || rep.status >= 300) {
        rc = pm_http_report(&a.remote, "DELETE", path, &rep);
    } else if (a.remote.json) {
        pm_http_print_body(&rep);
    } else {
        json_t *j = pm_http_json(&rep, path);
        const char *st = str_or(j, "state", "?");
        if (!strcmp(st, "cancelled")) printf("%s cancelled\n", a.id);
        else printf("%s cancel requested (was %s; it stops within about a second)\n", a.id, st);
        json_decref(j);
    }
    pm_http_reply_free(&rep);
    return rc;
}

int pm_cmd_list(int argc, char **argv)
{
    job_args a;
    int rc = parse("list", argc, argv, 0, &a);
    if (rc) return rc;
    char path[256];
    int n = snprintf(path, sizeof path, "/v1/jobs?limit=%ld", a.limit ? a.limit : 100);
    if (a.state) {
        /* states are plain words; anything else could not match and must not reach the URL raw */
        for (const char *s = a.state; *s; s++)
            if (!((*s >= 'a' && *s <= 'z') || *s == '_')) {
                fprintf(stderr, "photon: --state: one of queued, photons, rendering, done, failed, cancelled\n");
                return PM_EXIT_USAGE;
            }
        snprintf(path + n, sizeof path - (size_t)n, "&state=%.32s", a.state);
    }
    if (a.remote.json) return pm_http_get_print(&a.remote, path);
    json_t *j;
    if ((rc = get_json(&a.remote, path, &j))) return rc;
    const json_t *jobs = json_object_get(j, "jobs");
    printf("%-28s %-10s %5s %-17s %6s  %-20s %s\n", "ID", "STATE", "PRIO", "INTEGRATOR", "DONE", "SCENE", "CREATED");
    size_t i;
    const json_t *s;
    json_array_foreach(jobs, i, s)
    {
        printf("%-28s %-10s %5.0f %-17s %5.1f%%  %-20s %s\n", str_or(s, "id", "?"), str_or(s, "state", "?"),
               num_or(s, "priority", 0), str_or(s, "integrator", "?"), 100.0 * num_or(s, "fraction", 0),
               str_or(s, "scene_name", "(inline)"), str_or(s, "created", "-"));
    }
    printf("%zu of %.0f jobs\n", json_array_size(jobs), num_or(j, "total", (double)json_array_size(jobs)));
    json_decref(j);
    return PM_EXIT_OK;
}
