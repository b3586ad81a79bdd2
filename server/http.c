/* http.c — the HTTP API on libmicrohttpd: daemon start/stop, per-request context (body
 * accumulation with size limits, logging), routing and the handlers of every endpoint. Runs on
 * MHD's threads (one per connection, so a long-poll blocking on a condition variable never
 * blocks another client) and never renders. Error statuses come from http_errors.c. */
#include "http.h"

#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <microhttpd.h>
#include <netinet/in.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include "assets.h"
#include "auth.h"
#include "bundle.h"
#include "catalog.h"
#include "config.h"
#include "diskcache.h"
#include "fsutil.h"
#include "http_errors.h"
#include "jobs.h"
#include "json_out.h"
#include "layers.h"
#include "live.h"
#include "log.h"
#include "metrics.h"
#include "multipart.h"
#include "pm_render.h"
#include "scheduler.h"
#include "spec.h"
#include "static.h"

static struct MHD_Daemon *daemon_;
static int64_t start_ms;

enum { BODY_NONE = 0, BODY_JOB, BODY_ASSET };
/* bytes past the body limit read and dropped before a connection is closed without an answer */
#define DISCARD_MAX ((size_t)64 << 20)

typedef struct {
    int64_t t0;
    char method[16];
    char url[200];        /* for the log (cut) */
    const char *path;     /* MHD's, valid for the request: used for routing */
    int body_kind;        /* BODY_JOB: POST /v1/jobs, the body is kept */
    bool bundle;          /* the body is a tar/zip scene bundle (bundle.c), not JSON */
    pm_multipart *mp;     /* a multipart/form-data job body, streamed to its upload dir (multipart.c) */
    char *body;
    size_t len, cap;
    bool answered;        /* a response was queued early (limits) */
    bool too_large;       /* the body passed the limit while being read */
    unsigned status;
    pm_job *job;          /* referenced until the response is sent: retention keeps its files */
} req_ctx;

/* ---- responses ---- */

static enum MHD_Result send_response(struct MHD_Connection *c, req_ctx *rq, unsigned status,
                                     struct MHD_Response *r)
{
    if (!r)
        return MHD_NO;
    rq->status = status;
    rq->answered = true;
    enum MHD_Result ok = MHD_queue_response(c, status, r);
    MHD_destroy_response(r);
    return ok;
}

static enum MHD_Result send_text(struct MHD_Connection *c, req_ctx *rq, unsigned status, char *text, size_t len,
                                 const char *ctype, const char *location)
{
    struct MHD_Response *r = MHD_create_response_from_buffer(len, text, MHD_RESPMEM_MUST_FREE);
    if (!r) {
        free(text);
        return MHD_NO;
    }
    MHD_add_response_header(r, MHD_HTTP_HEADER_CONTENT_TYPE, ctype);
    MHD_add_response_header(r, MHD_HTTP_HEADER_CACHE_CONTROL, "no-store");
    if (location)
        MHD_add_response_header(r, MHD_HTTP_HEADER_LOCATION, location);
    return send_response(c, rq, status, r);
}

/* Takes the reference to o. hdr/value: one extra response header (or NULL). */
static enum MHD_Result send_json_h(struct MHD_Connection *c, req_ctx *rq, unsigned status, json_t *o,
                                   const char *hdr, const char *value);
static enum MHD_Result send_json(struct MHD_Connection *c, req_ctx *rq, unsigned status, json_t *o,
                                 const char *location)
{
    return send_json_h(c, rq, status, o, location ? MHD_HTTP_HEADER_LOCATION : NULL, location);
}

static enum MHD_Result send_json_h(struct MHD_Connection *c, req_ctx *rq, unsigned status, json_t *o,
                                   const char *hdr, const char *value)
{
    char *text = o ? json_dumps(o, JSON_INDENT(2) | JSON_PRESERVE_ORDER | JSON_REAL_PRECISION(9)) : NULL;
    json_decref(o);
    if (!text) {
        static const char oom[] = "{\"error\":{\"code\":\"nomem\",\"message\":\"out of memory\",\"field\":null}}\n";
        struct MHD_Response *r =
            MHD_create_response_from_buffer(sizeof oom - 1, (void *)oom, MHD_RESPMEM_PERSISTENT);
        if (r)
            MHD_add_response_header(r, MHD_HTTP_HEADER_CONTENT_TYPE, "application/json");
        return send_response(c, rq, 503, r);
    }
    size_t len = strlen(text);
    char *t2 = realloc(text, len + 2);
    if (t2) {
        text = t2;
        text[len++] = '\n';
        text[len] = 0;
    }
    struct MHD_Response *r = MHD_create_response_from_buffer(len, text, MHD_RESPMEM_MUST_FREE);
    if (!r) {
        free(text);
        return MHD_NO;
    }
    MHD_add_response_header(r, MHD_HTTP_HEADER_CONTENT_TYPE, "application/json");
    MHD_add_response_header(r, MHD_HTTP_HEADER_CACHE_CONTROL, "no-store");
    if (hdr)
        MHD_add_response_header(r, hdr, value);
    return send_response(c, rq, status, r);
}

static enum MHD_Result send_error(struct MHD_Connection *c, req_ctx *rq, unsigned status, const char *code,
                                  const char *field, const char *fmt, ...) __attribute__((format(printf, 6, 7)));
static enum MHD_Result send_error(struct MHD_Connection *c, req_ctx *rq, unsigned status, const char *code,
                                  const char *field, const char *fmt, ...)
{
    char msg[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    return send_json(c, rq, status, pm_error_json(code, msg, field), NULL);
}

static enum MHD_Result send_pm_error(struct MHD_Connection *c, req_ctx *rq, const pm_error *e)
{
    return send_json(c, rq, pm_http_status_for(e), pm_error_json(pm_http_code_for(e), e->message, e->field), NULL);
}

static enum MHD_Result send_method_not_allowed(struct MHD_Connection *c, req_ctx *rq, const char *allow)
{
    char msg[128];
    snprintf(msg, sizeof msg, "method %s is not allowed here (allowed: %s)", rq->method, allow);
    return send_json_h(c, rq, 405, pm_error_json("method_not_allowed", msg, NULL), MHD_HTTP_HEADER_ALLOW, allow);
}

static enum MHD_Result send_file(struct MHD_Connection *c, req_ctx *rq, const char *path, const char *ctype)
{
    int fd = open(path, O_RDONLY | O_CLOEXEC);
    struct stat sb;
    if (fd < 0 || fstat(fd, &sb) != 0) {
        if (fd >= 0)
            close(fd);
        return send_error(c, rq, 500, "io", NULL, "cannot open the result file: %s", strerror(errno));
    }
    struct MHD_Response *r = MHD_create_response_from_fd((uint64_t)sb.st_size, fd);
    if (!r) {
        close(fd);
        return MHD_NO;
    }
    MHD_add_response_header(r, MHD_HTTP_HEADER_CONTENT_TYPE, ctype);
    return send_response(c, rq, 200, r);
}

/* A response built by another module (static.c, layers.c). */
static enum MHD_Result send_reply(struct MHD_Connection *c, req_ctx *rq, pm_reply rp)
{
    return send_response(c, rq, rp.status, rp.r);
}

/* ---- handlers ---- */

static bool is_get(const req_ctx *rq) { return !strcmp(rq->method, "GET") || !strcmp(rq->method, "HEAD"); }

static enum MHD_Result h_health(struct MHD_Connection *c, req_ctx *rq)
{
    long counts[PM_NREPORTED_STATES], qlen;
    pm_jobs_counts(counts, &qlen);
    json_t *o = json_object();
    json_object_set_new(o, "status", json_string(pm_jobs_shutting_down() ? "stopping" : "ok"));
    json_object_set_new(o, "version", json_string(PM_DAEMON_VERSION));
    json_object_set_new(o, "uptime_s", json_real((double)(pm_wall_ms() - start_ms) / 1000.0));
    json_object_set_new(o, "node", pm_cfg.node[0] ? json_string(pm_cfg.node) : json_null());
    json_object_set_new(o, "queue_length", json_integer(qlen));
    json_object_set_new(o, "queue_limit", json_integer(pm_cfg.max_queue));
    json_object_set_new(o, "running", json_integer(counts[1] + counts[2]));
    json_object_set_new(o, "auth", json_boolean(pm_auth_enabled()));
    json_t *ints = json_array();
    const char *const *names = pm_integrator_names();
    for (int i = 0; names && names[i]; i++)
        json_array_append_new(ints, json_string(names[i]));
    json_object_set_new(o, "integrators", ints);
    return send_json(c, rq, 200, o, NULL);
}

static enum MHD_Result h_metrics(struct MHD_Connection *c, req_ctx *rq)
{
    size_t len;
    char *text = pm_metrics_text(&len);
    if (!text)
        return send_error(c, rq, 503, "nomem", NULL, "out of memory");
    return send_text(c, rq, 200, text, len, "text/plain; version=0.0.4; charset=utf-8", NULL);
}

static enum MHD_Result h_scenes(struct MHD_Connection *c, req_ctx *rq)
{
    json_t *a = json_array();
    for (int i = 0; i < pm_catalog_count(); i++) {
        const pm_catalog_entry *e = pm_catalog_get(i);
        json_array_append_new(a, json_pack("{s:s,s:i,s:i,s:s}", "name", e->name, "width", e->width, "height",
                                           e->height, "integrator", e->integrator));
    }
    return send_json(c, rq, 200, json_pack("{s:o}", "scenes", a), NULL);
}

static enum MHD_Result h_list(struct MHD_Connection *c, req_ctx *rq)
{
    long limit = 100;
    const char *ls = MHD_lookup_connection_value(c, MHD_GET_ARGUMENT_KIND, "limit");
    if (ls) {
        char *end;
        limit = strtol(ls, &end, 10);
        if (*end || limit < 1 || limit > 10000)
            return send_error(c, rq, 400, "invalid", "limit", "limit must be an integer in [1, 10000]");
    }
    const char *state = MHD_lookup_connection_value(c, MHD_GET_ARGUMENT_KIND, "state");
    json_t *a = json_array();
    pm_jobs_lock();
    int n;
    pm_job **all = pm_jobs_list(&n);
    long total = 0;
    for (int i = 0; i < n; i++) {
        if (state && strcmp(state, pm_job_state_name(all[i])) != 0)
            continue;
        total++;
        if ((long)json_array_size(a) < limit)
            json_array_append_new(a, pm_job_summary_json(all[i]));
    }
    pm_jobs_unlock();
    free(all);
    return send_json(c, rq, 200, json_pack("{s:o,s:I}", "jobs", a, "total", (json_int_t)total), NULL);
}

static enum MHD_Result h_submit(struct MHD_Connection *c, req_ctx *rq)
{
    json_error_t jerr;
    pm_error err;
    memset(&err, 0, sizeof err);
    json_t *req = NULL;
    char bdir[PATH_MAX] = ""; /* the extracted bundle, until the job owns it */
    if (rq->mp) {
        if (pm_multipart_finish(rq->mp, bdir, sizeof bdir, &req, &err) != PM_OK)
            return send_pm_error(c, rq, &err);
    } else if (rq->bundle) {
        char up[PATH_MAX];
        snprintf(up, sizeof up, "%s/uploads", pm_cfg.data_dir);
        if (pm_bundle_request(rq->body ? rq->body : "", rq->len, up, bdir, sizeof bdir, &req, &err) != PM_OK) {
            pm_bundle_remove(bdir);
            return send_pm_error(c, rq, &err);
        }
    } else {
        req = json_loadb(rq->body ? rq->body : "", rq->len, JSON_REJECT_DUPLICATES, &jerr);
        if (!req)
            return send_error(c, rq, 400, "invalid", "", "the body is not valid JSON: %s (line %d, column %d)", jerr.text,
                              jerr.line, jerr.column);
    }
    const json_t *assets = json_object_get(req, "assets");
    if (assets) {
        /* stored assets, linked into the job's bundle directory (made here for a JSON body) */
        pm_status as = PM_OK;
        if (!bdir[0]) {
            char up[PATH_MAX];
            snprintf(up, sizeof up, "%s/uploads", pm_cfg.data_dir);
            as = pm_bundle_request(NULL, 0, up, bdir, sizeof bdir, NULL, &err);
        }
        if (as == PM_OK)
            as = pm_assets_link(assets, bdir, &err);
        if (as != PM_OK) {
            json_decref(req);
            pm_bundle_remove(bdir);
            return send_pm_error(c, rq, &err);
        }
    }
    pm_spec sp;
    pm_status s = pm_spec_resolve_in(req, bdir[0] ? bdir : NULL, &sp, &err);
    if (s != PM_OK) {
        json_decref(req);
        pm_bundle_remove(bdir);
        return send_pm_error(c, rq, &err);
    }
    uint64_t est = pm_spec_estimate_bytes(&sp);
    pm_job *j = NULL;
    s = pm_jobs_submit(req, bdir[0] ? bdir : NULL, sp.scene_name, sp.rs.integrator, sp.desc.width, sp.desc.height, sp.outputs,
                       sp.priority, est, &j, &err);
    pm_spec_free(&sp);
    json_decref(req);
    if (s != PM_OK)
        pm_bundle_remove(bdir); /* not moved into a job */
    if (s == PM_OK)
        rq->job = j; /* its reference */
    if (s != PM_OK) {
        if (pm_http_status_for(&err) == 429) {
            double avg = pm_metrics_avg_job_seconds();
            char ra[32];
            snprintf(ra, sizeof ra, "%d", avg > 0 ? (int)fmin(3600, ceil(avg)) : 5);
            return send_json_h(c, rq, 429, pm_error_json(pm_http_code_for(&err), err.message, err.field),
                               MHD_HTTP_HEADER_RETRY_AFTER, ra);
        }
        if (err.code == PM_ERR_INTERNAL && pm_jobs_shutting_down())
            return send_error(c, rq, 503, "unavailable", NULL, "%s", err.message);
        return send_pm_error(c, rq, &err);
    }
    char loc[128];
    snprintf(loc, sizeof loc, "/v1/jobs/%s", j->id);
    pm_jobs_lock();
    json_t *o = pm_job_json(j, pm_jobs_queue_position(j), 0);
    pm_jobs_unlock();
    return send_json(c, rq, 202, o, loc);
}

/* HEAD/GET /v1/assets/sha256:HEX: 200 with the size if stored, 404 if not; PUT stores the body
 * (201 new, 200 already there, 400 wrong hash, 507 past the asset quota). */
static enum MHD_Result h_asset(struct MHD_Connection *c, req_ctx *rq, const char *id)
{
    char hex[65];
    if (!pm_asset_parse_id(id, hex))
        return send_error(c, rq, 404, "not_found", "asset", "asset ids are sha256: and 64 lower-case hex digits");
    uint64_t size = 0;
    if (is_get(rq)) {
        if (!pm_asset_exists(hex, &size))
            return send_error(c, rq, 404, "not_found", "asset", "no stored asset %s", id);
        return send_json(c, rq, 200, json_pack("{s:s,s:I}", "id", id, "size", (json_int_t)size), NULL);
    }
    if (strcmp(rq->method, "PUT") != 0)
        return send_method_not_allowed(c, rq, "GET, HEAD, PUT");
    bool created = false;
    pm_error err;
    memset(&err, 0, sizeof err);
    if (pm_asset_put(hex, rq->body ? rq->body : "", rq->len, &created, &err) != PM_OK)
        return send_pm_error(c, rq, &err);
    return send_json(c, rq, created ? 201 : 200, json_pack("{s:s,s:I,s:b}", "id", id, "size", (json_int_t)rq->len, "created", created),
                     NULL);
}

static enum MHD_Result h_job_get(struct MHD_Connection *c, req_ctx *rq, pm_job *j)
{
    const char *ws = MHD_lookup_connection_value(c, MHD_GET_ARGUMENT_KIND, "wait");
    if (ws) {
        char *end;
        errno = 0;
        double w = strtod(ws, &end);
        if (*end || errno || !isfinite(w) || w < 0)
            return send_error(c, rq, 400, "invalid", "wait", "wait must be a number of seconds in [0, 60]");
        if (w > 60)
            w = 60;
        pm_jobs_wait_change(j, w);
    }
    pm_jobs_lock();
    json_t *o = pm_job_json(j, pm_jobs_queue_position(j), 0);
    pm_jobs_unlock();
    return send_json(c, rq, 200, o, NULL);
}

static enum MHD_Result h_job_delete(struct MHD_Connection *c, req_ctx *rq, pm_job *j)
{
    if (!pm_jobs_cancel(j)) {
        pm_jobs_lock();
        const char *st = pm_job_state_name(j);
        pm_jobs_unlock();
        return send_error(c, rq, 409, "conflict", NULL, "job %s is already %s; nothing to cancel", j->id, st);
    }
    pm_jobs_lock();
    json_t *o = pm_job_json(j, pm_jobs_queue_position(j), 0);
    pm_jobs_unlock();
    return send_json(c, rq, 202, o, NULL);
}

static enum MHD_Result h_result(struct MHD_Connection *c, req_ctx *rq, pm_job *j, unsigned out)
{
    pm_jobs_lock();
    pm_job_state st = j->state;
    const char *name = pm_job_state_name(j);
    pm_jobs_unlock();
    if (!(j->outputs & out))
        return send_error(c, rq, 404, "not_found", NULL, "job %s did not ask for %s output (see \"outputs\")", j->id,
                          out == PM_OUT_EXR ? "exr" : "png");
    if (st != PM_JOB_DONE)
        return send_error(c, rq, 409, "not_ready", NULL, "job %s is %s; results exist once it is done", j->id, name);
    char path[PATH_MAX];
    pm_job_path(j, out == PM_OUT_EXR ? "result.exr" : "result.png", path, sizeof path);
    return send_file(c, rq, path, out == PM_OUT_EXR ? "image/x-exr" : "image/png");
}

static enum MHD_Result h_preview(struct MHD_Connection *c, req_ctx *rq, pm_job *j)
{
    pm_jobs_lock();
    pm_job_state st = j->state;
    pm_jobs_unlock();
    if (st == PM_JOB_DONE && (j->outputs & PM_OUT_PNG)) {
        char path[PATH_MAX];
        pm_job_path(j, "result.png", path, sizeof path);
        return send_file(c, rq, path, "image/png");
    }
    /* the running render, held by a reference: encoded without any jobs lock held */
    pm_live *live = pm_jobs_get_live(j);
    if (!live)
        return send_error(c, rq, 409, "not_ready", NULL,
                          "no film to preview (the render phase has not started, or the job ended)");
    pm_png_buf *png = NULL;
    pm_error err;
    memset(&err, 0, sizeof err);
    pm_status s = pm_live_preview(live, &png, &err);
    pm_live_unref(live);
    if (s == PM_ERR_NOT_FOUND)
        return send_error(c, rq, 409, "not_ready", NULL, "%s", err.message);
    if (s != PM_OK)
        return send_pm_error(c, rq, &err);
    /* the shared buffer is sent as is; MHD drops the reference when the response is done */
    struct MHD_Response *r =
        MHD_create_response_from_buffer_with_free_callback_cls(png->len, png->data, pm_png_buf_release, png);
    if (!r) {
        pm_png_buf_release(png);
        return MHD_NO;
    }
    MHD_add_response_header(r, MHD_HTTP_HEADER_CONTENT_TYPE, "image/png");
    MHD_add_response_header(r, MHD_HTTP_HEADER_CACHE_CONTROL, "no-store");
    return send_response(c, rq, 200, r);
}

/* GET /v1/maps/KEY: the .pmaps file of a photon key from this node's disk cache (KEY as in the
 * file name: 64 hex digits, optionally "-env-blocked"), for a farm node that needs the maps
 * another node built. The open descriptor keeps a file evicted meanwhile readable. */
static enum MHD_Result h_maps(struct MHD_Connection *c, req_ctx *rq, const char *name)
{
    if (!is_get(rq))
        return send_method_not_allowed(c, rq, "GET, HEAD");
    char key[96], path[PATH_MAX];
    size_t n = strlen(name);
    const char *suffix = "-env-blocked";
    size_t sl = strlen(suffix);
    if (n >= sizeof key - 1)
        return send_error(c, rq, 404, "not_found", NULL, "not a photon key: %.100s", name);
    if (n > sl && !strcmp(name + n - sl, suffix))
        snprintf(key, sizeof key, "%.*s/env-blocked", (int)(n - sl), name);
    else
        snprintf(key, sizeof key, "%s", name);
    if (!pm_diskcache_path(key, path, sizeof path))
        return send_error(c, rq, 404, "not_found", NULL,
                          "not a photon key (64 hex digits, optionally -env-blocked), or the disk cache is off: %.100s", name);
    int fd = open(path, O_RDONLY | O_CLOEXEC);
    struct stat sb;
    if (fd < 0 || fstat(fd, &sb) != 0) {
        if (fd >= 0)
            close(fd);
        return send_error(c, rq, 404, "not_found", NULL, "no photon maps for key %s on this node", key);
    }
    struct MHD_Response *r = MHD_create_response_from_fd((uint64_t)sb.st_size, fd);
    if (!r) {
        close(fd);
        return MHD_NO;
    }
    MHD_add_response_header(r, MHD_HTTP_HEADER_CONTENT_TYPE, "application/octet-stream");
    MHD_add_response_header(r, "X-Photon-Key", key);
    return send_response(c, rq, 200, r);
}

/* /v1/jobs/ID[/rest] */
static enum MHD_Result route_job(struct MHD_Connection *c, req_ctx *rq, const char *tail)
{
    char id[PM_JOB_ID_LEN];
    size_t n = strcspn(tail, "/");
    if (n == 0 || n >= sizeof id)
        return send_error(c, rq, 404, "not_found", NULL, "no such job");
    memcpy(id, tail, n);
    id[n] = 0;
    const char *rest = tail + n;
    pm_job *j = pm_jobs_get(id);
    if (!j)
        return send_error(c, rq, 404, "not_found", NULL, "no job with id \"%s\"", id);
    rq->job = j; /* released in on_completed, after the response (a result file) is sent */
    if (!*rest || !strcmp(rest, "/")) {
        if (is_get(rq))
            return h_job_get(c, rq, j);
        if (!strcmp(rq->method, "DELETE"))
            return h_job_delete(c, rq, j);
        return send_method_not_allowed(c, rq, "GET, HEAD, DELETE");
    }
    if (!strncmp(rest, "/layers", 7) && (rest[7] == 0 || rest[7] == '/'))
        return is_get(rq) ? send_reply(c, rq, pm_layers_reply(c, j, rest + 7)) : send_method_not_allowed(c, rq, "GET, HEAD");
    unsigned kind = !strcmp(rest, "/result.exr") ? 1 : !strcmp(rest, "/result.png") ? 2
                  : !strcmp(rest, "/preview.png") ? 3 : 0;
    if (!kind)
        return send_error(c, rq, 404, "not_found", NULL, "no such resource: %s", rq->path);
    if (!is_get(rq))
        return send_method_not_allowed(c, rq, "GET, HEAD");
    if (kind == 3)
        return h_preview(c, rq, j);
    return h_result(c, rq, j, kind == 1 ? PM_OUT_EXR : PM_OUT_PNG);
}

static bool auth_ok(struct MHD_Connection *c)
{
    return pm_auth_check(MHD_lookup_connection_value(c, MHD_HEADER_KIND, MHD_HTTP_HEADER_AUTHORIZATION));
}

static enum MHD_Result send_unauthorized(struct MHD_Connection *c, req_ctx *rq)
{
    return send_json_h(c, rq, 401,
                       pm_error_json("unauthorized", "this call needs \"Authorization: Bearer TOKEN\"", NULL),
                       MHD_HTTP_HEADER_WWW_AUTHENTICATE, "Bearer realm=\"photond\"");
}

static enum MHD_Result route(struct MHD_Connection *c, req_ctx *rq)
{
    const char *url = rq->path;
    if (!strcmp(url, "/v1/health"))
        return is_get(rq) ? h_health(c, rq) : send_method_not_allowed(c, rq, "GET, HEAD");
    if (!strcmp(url, "/metrics"))
        return is_get(rq) ? h_metrics(c, rq) : send_method_not_allowed(c, rq, "GET, HEAD");
    if (strncmp(url, "/v1/", 4) != 0 && strcmp(url, "/v1") != 0)
        return send_reply(c, rq, pm_static_reply(c, url, rq->method)); /* the dashboard (web/) */
    if (!auth_ok(c))
        return send_unauthorized(c, rq);
    if (!strcmp(url, "/v1/scenes"))
        return is_get(rq) ? h_scenes(c, rq) : send_method_not_allowed(c, rq, "GET, HEAD");
    if (!strcmp(url, "/v1/jobs") || !strcmp(url, "/v1/jobs/")) {
        if (is_get(rq))
            return h_list(c, rq);
        if (!strcmp(rq->method, "POST"))
            return h_submit(c, rq);
        return send_method_not_allowed(c, rq, "GET, HEAD, POST");
    }
    if (!strncmp(url, "/v1/jobs/", 9))
        return route_job(c, rq, url + 9);
    if (!strncmp(url, "/v1/maps/", 9))
        return h_maps(c, rq, url + 9);
    if (!strncmp(url, "/v1/assets/", 11))
        return h_asset(c, rq, url + 11);
    return send_error(c, rq, 404, "not_found", NULL, "no such path: %s", url);
}

/* ---- MHD callbacks ---- */

static bool json_content_type(const char *ct)
{
    if (!ct)
        return false;
    while (*ct == ' ')
        ct++;
    size_t n = strlen("application/json");
    return strncasecmp(ct, "application/json", n) == 0 && (ct[n] == 0 || ct[n] == ';' || ct[n] == ' ');
}

/* The body limit of a request: --max-asset-mb for PUT /v1/assets (one file), --max-body-mb
 * otherwise; and the text naming it in a 413. */
static size_t body_limit(const req_ctx *rq)
{
    return rq->body_kind == BODY_ASSET ? (size_t)pm_cfg.max_asset_bytes : pm_cfg.max_body;
}

static enum MHD_Result send_too_large(struct MHD_Connection *c, req_ctx *rq, const char *size)
{
    if (rq->body_kind == BODY_ASSET)
        return send_error(c, rq, 413, "too_large", "body", "the asset%s%s%s exceeds the per-asset limit --max-asset-mb %llu",
                          size ? " (" : "", size ? size : "", size ? " bytes)" : "",
                          (unsigned long long)(pm_cfg.max_asset_bytes >> 20));
    return send_error(c, rq, 413, "too_large", NULL, "the body%s%s%s exceeds the limit of %zu bytes (--max-body-mb)",
                      size ? " (" : "", size ? size : "", size ? " bytes)" : "", pm_cfg.max_body);
}

/* First call for POST /v1/jobs: refuse before reading the body when we can. */
static enum MHD_Result check_job_upload(struct MHD_Connection *c, req_ctx *rq)
{
    if (!auth_ok(c))
        return send_unauthorized(c, rq);
    const char *ct = MHD_lookup_connection_value(c, MHD_HEADER_KIND, MHD_HTTP_HEADER_CONTENT_TYPE);
    rq->bundle = pm_bundle_content_type(ct);
    bool multipart = rq->body_kind == BODY_JOB && pm_multipart_content_type(ct);
    if (rq->body_kind == BODY_JOB && !json_content_type(ct) && !rq->bundle && !multipart)
        return send_error(c, rq, 415, "unsupported_media_type", NULL,
                          "the body must be JSON (Content-Type: application/json), a scene bundle (application/x-tar, "
                          "application/gzip, application/zip) or multipart/form-data (curl -F scene=@scene.json), not %s",
                          ct ? ct : "unspecified");
    const char *cl = MHD_lookup_connection_value(c, MHD_HEADER_KIND, MHD_HTTP_HEADER_CONTENT_LENGTH);
    if (cl) {
        char *end;
        errno = 0;
        unsigned long long n = strtoull(cl, &end, 10);
        if (errno || *end || n > body_limit(rq))
            return send_too_large(c, rq, cl);
    }
    if (multipart) {
        pm_error err;
        memset(&err, 0, sizeof err);
        char up[PATH_MAX];
        snprintf(up, sizeof up, "%s/uploads", pm_cfg.data_dir);
        rq->mp = pm_multipart_begin(c, up, pm_cfg.max_asset_bytes, "the per-file limit --max-asset-mb", &err);
        if (!rq->mp)
            return send_pm_error(c, rq, &err);
    }
    return MHD_YES;
}

/* Longest URL (path plus query) answered; longer ones get 414 before any routing. MHD itself
 * only refuses a request line that does not fit the connection's memory pool (64 KB). */
#define PM_MAX_URL_BYTES 8192

static enum MHD_Result add_arg_length(void *cls, enum MHD_ValueKind kind, const char *key, const char *value)
{
    (void)kind;
    *(size_t *)cls += strlen(key) + (value ? strlen(value) : 0) + 2;
    return MHD_YES;
}

static size_t url_length(struct MHD_Connection *c, const char *url)
{
    size_t n = strlen(url);
    MHD_get_connection_values(c, MHD_GET_ARGUMENT_KIND, add_arg_length, &n);
    return n;
}

static enum MHD_Result on_request(void *cls, struct MHD_Connection *c, const char *url, const char *method,
                                  const char *version, const char *upload_data, size_t *upload_data_size,
                                  void **con_cls)
{
    (void)cls;
    (void)version;
    req_ctx *rq = *con_cls;
    if (!rq) {
        rq = calloc(1, sizeof *rq);
        if (!rq)
            return MHD_NO;
        *con_cls = rq;
        rq->t0 = pm_now_ns();
        snprintf(rq->method, sizeof rq->method, "%s", method);
        snprintf(rq->url, sizeof rq->url, "%s", url);
        rq->path = url;
        size_t ulen = url_length(c, url);
        if (ulen > PM_MAX_URL_BYTES)
            return send_error(c, rq, 414, "uri_too_long", NULL, "the URL (%zu bytes with its query) is longer than %d bytes",
                              ulen, PM_MAX_URL_BYTES);
        if (!strcmp(method, "POST") && (!strcmp(url, "/v1/jobs") || !strcmp(url, "/v1/jobs/"))) {
            rq->body_kind = BODY_JOB;
            return check_job_upload(c, rq);
        }
        if (!strcmp(method, "PUT") && !strncmp(url, "/v1/assets/", 11)) {
            rq->body_kind = BODY_ASSET;
            return check_job_upload(c, rq);
        }
        return MHD_YES;
    }
    if (*upload_data_size > 0) {
        size_t n = *upload_data_size;
        *upload_data_size = 0;
        if (rq->answered || rq->body_kind == BODY_NONE)
            return MHD_YES; /* not ours to keep: discard */
        size_t limit = body_limit(rq);
        if (rq->too_large || rq->len + n > limit) {
            /* no Content-Length (chunked): the limit holds while reading too. MHD cannot answer in
             * the middle of a body, so the rest is read and dropped, up to a bound past which the
             * connection is simply closed. */
            free(rq->body);
            rq->body = NULL;
            rq->cap = 0;
            rq->too_large = true;
            pm_multipart_free(rq->mp); /* its directory goes at once */
            rq->mp = NULL;
            rq->len += n;
            return rq->len > limit + DISCARD_MAX ? MHD_NO : MHD_YES;
        }
        if (rq->mp) { /* streamed to files, not kept */
            rq->len += n;
            pm_multipart_feed(rq->mp, upload_data, n);
            return MHD_YES;
        }
        if (rq->len + n + 1 > rq->cap) {
            size_t cap = rq->cap ? rq->cap : 16384;
            while (cap < rq->len + n + 1)
                cap *= 2;
            if (cap > limit + 1)
                cap = limit + 1;
            char *b = realloc(rq->body, cap);
            if (!b)
                return send_error(c, rq, 503, "nomem", NULL, "out of memory reading the body");
            rq->body = b;
            rq->cap = cap;
        }
        memcpy(rq->body + rq->len, upload_data, n);
        rq->len += n;
        rq->body[rq->len] = 0;
        return MHD_YES;
    }
    if (rq->answered)
        return MHD_YES;
    if (rq->too_large)
        return send_too_large(c, rq, NULL);
    return route(c, rq);
}

static void on_completed(void *cls, struct MHD_Connection *c, void **con_cls, enum MHD_RequestTerminationCode toe)
{
    (void)cls;
    (void)c;
    req_ctx *rq = *con_cls;
    if (!rq)
        return;
    double ms = (double)(pm_now_ns() - rq->t0) * 1e-6;
    if (rq->status)
        pm_metrics_request(rq->status);
    pm_log("http %s %s %u %.1fms%s", rq->method, rq->url, rq->status, ms,
           toe == MHD_REQUEST_TERMINATED_COMPLETED_OK ? "" : " (connection ended early)");
    pm_jobs_put(rq->job);
    pm_multipart_free(rq->mp);
    free(rq->body);
    free(rq);
    *con_cls = NULL;
}

static void on_mhd_log(void *cls, const char *fmt, va_list ap)
{
    (void)cls;
    char buf[512];
    vsnprintf(buf, sizeof buf, fmt, ap);
    size_t n = strlen(buf);
    while (n > 0 && buf[n - 1] == '\n')
        buf[--n] = 0;
    pm_log("microhttpd: %s", buf);
}

pm_status pm_http_start(pm_error *err)
{
    start_ms = pm_wall_ms();
    struct sockaddr_storage ss;
    memset(&ss, 0, sizeof ss);
    unsigned flags = MHD_USE_INTERNAL_POLLING_THREAD | MHD_USE_THREAD_PER_CONNECTION | MHD_USE_POLL |
                     MHD_USE_ERROR_LOG | MHD_USE_ITC;
    if (strchr(pm_cfg.listen, ':')) {
        struct sockaddr_in6 *a6 = (struct sockaddr_in6 *)&ss;
        a6->sin6_family = AF_INET6;
        a6->sin6_port = htons((uint16_t)pm_cfg.port);
        if (inet_pton(AF_INET6, pm_cfg.listen, &a6->sin6_addr) != 1)
            return pm_error_set(err, PM_ERR_INVALID, "listen", "not an IP address: %s", pm_cfg.listen);
        flags |= MHD_USE_IPv6;
    } else {
        struct sockaddr_in *a4 = (struct sockaddr_in *)&ss;
        a4->sin_family = AF_INET;
        a4->sin_port = htons((uint16_t)pm_cfg.port);
        if (inet_pton(AF_INET, pm_cfg.listen, &a4->sin_addr) != 1)
            return pm_error_set(err, PM_ERR_INVALID, "listen", "not an IPv4 address: %s", pm_cfg.listen);
    }
    daemon_ = MHD_start_daemon(
        flags, (uint16_t)pm_cfg.port, NULL, NULL, on_request, NULL, MHD_OPTION_EXTERNAL_LOGGER, on_mhd_log, NULL,
        MHD_OPTION_SOCK_ADDR, (struct sockaddr *)&ss,
        MHD_OPTION_CONNECTION_LIMIT, pm_cfg.max_connections, MHD_OPTION_PER_IP_CONNECTION_LIMIT,
        pm_cfg.per_ip_connections, MHD_OPTION_CONNECTION_TIMEOUT, pm_cfg.conn_timeout_s,
        MHD_OPTION_CONNECTION_MEMORY_LIMIT, pm_cfg.conn_memory, MHD_OPTION_NOTIFY_COMPLETED, on_completed, NULL,
        /* no MHD_OPTION_CLIENT_DISCIPLINE_LVL before 0.9.77; this is its predecessor */
        MHD_OPTION_STRICT_FOR_CLIENT, (int)1, MHD_OPTION_LISTEN_BACKLOG_SIZE, (unsigned)128, MHD_OPTION_END);
    if (!daemon_)
        return pm_error_set(err, PM_ERR_IO, "listen", "cannot listen on %s port %d: %s", pm_cfg.listen, pm_cfg.port,
                            strerror(errno));
    const union MHD_DaemonInfo *info = MHD_get_daemon_info(daemon_, MHD_DAEMON_INFO_BIND_PORT);
    pm_log("listening on http://%s%s%s:%d/", strchr(pm_cfg.listen, ':') ? "[" : "", pm_cfg.listen,
           strchr(pm_cfg.listen, ':') ? "]" : "", info ? (int)info->port : pm_cfg.port);
    return PM_OK;
}

void pm_http_quiesce(void)
{
    if (daemon_) {
        MHD_socket s = MHD_quiesce_daemon(daemon_);
        if (s != MHD_INVALID_SOCKET)
            close(s);
    }
}

void pm_http_stop(void)
{
    if (daemon_)
        MHD_stop_daemon(daemon_);
    daemon_ = NULL;
}
