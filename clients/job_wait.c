/* job_wait.c — following a daemon job from the CLI: long-polls GET /v1/jobs/ID?wait=S until
 * the job ends, drawing its progress on stderr (a redrawn bar with phase, percent and ETA on
 * a terminal; a plain line on each phase change and every few seconds otherwise, for logs and
 * CI), and fetches results. Owns nothing beyond the job documents it hands back. */
#include <stdio.h>
#include <string.h>
#include <strings.h>
#include <time.h>
#include <unistd.h>

#include "cli.h"
#include "remote.h"

enum { POLL_S = 1, PLAIN_EVERY_S = 5 };

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static const char *jstr(const json_t *o, const char *key, const char *dflt)
{
    const char *s = json_string_value(json_object_get(o, key));
    return s ? s : dflt;
}

static int finished(const char *state)
{
    return !strcmp(state, "done") || !strcmp(state, "failed") || !strcmp(state, "cancelled");
}

/* What the display shows: the finer phase when there is one, else the state. */
static void describe(const json_t *job, const char **phase, double *frac, double *eta)
{
    const json_t *p = json_object_get(job, "progress");
    *phase = jstr(p, "phase", jstr(job, "state", "?"));
    *frac = json_is_number(json_object_get(p, "fraction")) ? json_number_value(json_object_get(p, "fraction")) : 0.0;
    if (*frac < 0) *frac = 0;
    if (*frac > 1) *frac = 1;
    const json_t *e = json_object_get(p, "eta_s");
    *eta = json_is_number(e) ? json_number_value(e) : -1.0;
}

static void draw(const char *id, const json_t *job, int tty, int final)
{
    const char *phase;
    double frac, eta;
    describe(job, &phase, &frac, &eta);
    if (!strcmp(jstr(job, "state", ""), "done")) frac = 1.0, eta = -1.0;
    if (tty) {
        char bar[31];
        int n = (int)(frac * 30.0);
        for (int i = 0; i < 30; i++) bar[i] = i < n ? '#' : '.';
        bar[30] = '\0';
        if (eta >= 0) fprintf(stderr, "\r%-10s [%s] %5.1f%%  eta %6.1fs ", phase, bar, frac * 100.0, eta);
        else fprintf(stderr, "\r%-10s [%s] %5.1f%%               ", phase, bar, frac * 100.0);
        if (final) fputc('\n', stderr);
    } else {
        const json_t *qp = json_object_get(json_object_get(job, "progress"), "queue_position");
        fprintf(stderr, "progress: %s %s %.1f%%", id, phase, frac * 100.0);
        if (eta >= 0) fprintf(stderr, " eta %.1fs", eta);
        if (json_is_integer(qp) && !strcmp(phase, "queued"))
            fprintf(stderr, " (queue position %lld)", (long long)json_integer_value(qp));
        fputc('\n', stderr);
    }
    fflush(stderr);
}

void pm_remote_print_job_error(const json_t *job)
{
    const json_t *e = json_object_get(job, "error");
    if (!json_is_object(e)) return;
    const char *field = jstr(e, "field", ""), *msg = jstr(e, "message", "(no message)");
    if (field[0] && strncmp(msg, field, strlen(field)) != 0)
        fprintf(stderr, "photon: job %s %s: %s: %s: %s\n", jstr(job, "id", "?"), jstr(job, "state", "?"),
                jstr(e, "code", "error"), field, msg);
    else
        fprintf(stderr, "photon: job %s %s: %s: %s\n", jstr(job, "id", "?"), jstr(job, "state", "?"),
                jstr(e, "code", "error"), msg);
}

int pm_remote_wait(const pm_remote *r, const char *id, double timeout_s, int quiet, json_t **job_out)
{
    *job_out = NULL;
    int tty = !quiet && isatty(2);
    double t0 = now_s(), last_line = -1e9;
    char last_phase[32] = "";
    char path[256];
    for (;;) {
        double left = timeout_s > 0 ? timeout_s - (now_s() - t0) : POLL_S;
        int w = left < POLL_S ? (left > 0 ? 1 : 0) : POLL_S;
        snprintf(path, sizeof path, "/v1/jobs/%s?wait=%d", id, w);
        pm_http_reply rep;
        int rc = pm_http_request(r, "GET", path, NULL, w + 30, &rep);
        if (rc) return rc;
        if (rep.status != 200) {
            if (tty) fputc('\n', stderr);
            rc = pm_http_report(r, "GET", path, &rep);
            pm_http_reply_free(&rep);
            return rc;
        }
        json_t *job = pm_http_json(&rep, path);
        pm_http_reply_free(&rep);
        if (!job) return PM_EXIT_FAILED;
        const char *state = jstr(job, "state", "");
        const char *phase;
        double frac, eta;
        describe(job, &phase, &frac, &eta);
        int done = finished(state);
        if (!quiet) {
            double t = now_s();
            if (tty) draw(id, job, 1, done);
            else if (done || strcmp(phase, last_phase) != 0 || t - last_line >= PLAIN_EVERY_S) {
                draw(id, job, 0, done);
                last_line = t;
            }
            snprintf(last_phase, sizeof last_phase, "%s", phase);
        }
        if (done) {
            *job_out = job;
            if (!strcmp(state, "done")) return PM_EXIT_OK;
            if (!strcmp(state, "cancelled") && !json_is_object(json_object_get(job, "error")))
                fprintf(stderr, "photon: job %s was cancelled\n", id);
            else pm_remote_print_job_error(job);
            return PM_EXIT_FAILED;
        }
        char state_now[32];
        snprintf(state_now, sizeof state_now, "%s", state);
        json_decref(job);
        if (timeout_s > 0 && now_s() - t0 >= timeout_s) {
            if (tty) fputc('\n', stderr);
            fprintf(stderr, "photon: job %s is still %s after %.0f s (--timeout); it keeps running on %s\n", id,
                    state_now, timeout_s, r->server);
            return PM_EXIT_FAILED;
        }
    }
}

int pm_remote_fetch(const pm_remote *r, const char *id, const char *out)
{
    size_t n = strlen(out);
    int png = n >= 4 && strcasecmp(out + n - 4, ".png") == 0;
    char path[256];
    snprintf(path, sizeof path, "/v1/jobs/%s/result.%s", id, png ? "png" : "exr");
    return pm_http_download(r, path, out, 600);
}
