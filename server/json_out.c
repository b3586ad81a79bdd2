/* json_out.c — builds the job status, summary and error JSON objects (jansson). The same
 * status object is served by GET /v1/jobs/ID and persisted as status.json, so what a client
 * sees after a restart is what it saw before. */
#include "json_out.h"

#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <math.h>
#include <string.h>

#include "fsutil.h"
#include "live.h"
#include "status_doc.h"

/* A JSON string of text that may not be valid UTF-8 (messages truncated to a fixed buffer can
 * end inside a multi-byte character): invalid bytes become '?'. */
json_t *pm_json_text(const char *text)
{
    if (!text)
        return json_string("");
    json_t *v = json_string(text);
    if (v)
        return v;
    size_t n = strlen(text);
    char *buf = malloc(n + 1);
    if (!buf)
        return json_string("");
    const unsigned char *p = (const unsigned char *)text;
    for (size_t i = 0; i < n;) {
        size_t len = p[i] < 0x80 ? 1 : (p[i] >> 5) == 6 ? 2 : (p[i] >> 4) == 14 ? 3 : (p[i] >> 3) == 30 ? 4 : 0;
        bool ok = len > 0 && i + len <= n;
        for (size_t k = 1; ok && k < len; k++)
            ok = (p[i + k] & 0xC0) == 0x80;
        if (ok && len > 1) {
            json_t *t = json_stringn(text + i, len);
            ok = t != NULL;
            json_decref(t);
        }
        if (!ok) {
            buf[i] = '?';
            i++;
            continue;
        }
        memcpy(buf + i, text + i, len);
        i += len;
    }
    buf[n] = 0;
    v = json_string(buf);
    free(buf);
    return v ? v : json_string("");
}

static json_t *time_or_null(int64_t ms)
{
    if (ms <= 0)
        return json_null();
    char buf[40];
    pm_iso8601(ms, buf, sizeof buf);
    return json_string(buf);
}

static const char *phase_of(const pm_job *j)
{
    switch (j->state) {
    case PM_JOB_QUEUED: return "queued";
    case PM_JOB_DONE: return "done";
    default: return pm_phase_name((pm_phase)atomic_load(&j->progress.phase));
    }
}

double pm_job_fraction(const pm_job *j, double *eta_s)
{
    *eta_s = -1;
    if (j->state == PM_JOB_DONE) {
        *eta_s = 0;
        return 1.0;
    }
    if (j->state != PM_JOB_RUNNING)
        return 0.0;
    int phase = atomic_load(&j->progress.phase);
    double f = 0;
    if (phase == PM_PHASE_PHOTONS) {
        long long t = atomic_load(&j->progress.photons_target);
        long long s = atomic_load(&j->progress.photons_stored);
        f = t > 0 ? (double)s / (double)t : 0;
    } else if (phase == PM_PHASE_RENDERING && atomic_load(&j->progress.budget_s) > 0) {
        /* A time budget: the fraction of it used. */
        long long start = atomic_load(&j->progress.phase_start_ns);
        f = start > 0 ? (double)(pm_now_ns() - start) * 1e-9 / atomic_load(&j->progress.budget_s) : 0;
    } else if (phase == PM_PHASE_RENDERING) {
        long long t = atomic_load(&j->progress.tiles_total);
        long long d = atomic_load(&j->progress.tiles_done);
        f = t > 0 ? (double)d / (double)t : 0;
    } else if (phase >= PM_PHASE_WRITING) {
        f = 1;
    }
    if (f > 1)
        f = 1;
    long long start = atomic_load(&j->progress.phase_start_ns);
    if (f > 0 && start > 0 && phase == PM_PHASE_RENDERING) {
        double el = (double)(pm_now_ns() - start) * 1e-9;
        *eta_s = el * (1 - f) / f;
    }
    return f;
}

json_t *pm_json_curve(const pm_curve_point *curve, int n)
{
    /* The run-time-against-error curve: one point per pass; "rmse"/"relmse" against the
     * job's reference when it has one, the estimates from the half-buffers otherwise too. */
    json_t *a = json_array();
    if (n > PM_MAX_CURVE)
        n = PM_MAX_CURVE;
    for (int i = 0; i < n; i++) {
        const pm_curve_point *c = &curve[i];
        json_t *p = json_pack("{s:f,s:i}", "t", c->t, "spp", c->spp);
        if (c->rmse >= 0) {
            json_object_set_new(p, "rmse", json_real(c->rmse));
            json_object_set_new(p, "relmse", json_real(c->relmse));
        }
        if (c->est_relmse >= 0) {
            json_object_set_new(p, "est_rmse", json_real(c->est_rmse));
            json_object_set_new(p, "est_relmse", json_real(c->est_relmse));
        }
        json_array_append_new(a, p);
    }
    return a;
}

static json_t *stats_json(const pm_job *j)
{
    json_t *st = json_object();
    json_object_set_new(st, "photon_cache", json_string(pm_cache_use_name(j->photon_cache)));
    json_object_set_new(st, "photon_maps", json_string(pm_maps_source_name(j->maps_source)));
    json_t *sk = json_array();
    int nd = j->stats.ndecisions < PM_MAX_DECISIONS ? j->stats.ndecisions : PM_MAX_DECISIONS;
    for (int i = 0; i < nd; i++)
        json_array_append_new(sk, pm_json_text(j->stats.decisions[i]));
    json_object_set_new(st, "skipped", sk);
    if (j->stats.stop_reason) json_object_set_new(st, "stop_reason", json_string(j->stats.stop_reason));
    if (j->stats.est_relmse >= 0) {
        json_t *e = json_object();
        json_object_set_new(e, "rmse", json_real(j->stats.est_rmse));
        json_object_set_new(e, "relmse", json_real(j->stats.est_relmse));
        json_object_set_new(e, "rel_error", json_real(sqrt(j->stats.est_relmse)));
        json_object_set_new(st, "estimated_error", e);
    }
    json_object_set_new(st, "curve", pm_json_curve(j->stats.curve, j->stats.ncurve));
    return st;
}

static json_t *outputs_json(unsigned o)
{
    json_t *a = json_array();
    if (o & PM_OUT_EXR)
        json_array_append_new(a, json_string("exr"));
    if (o & PM_OUT_PNG)
        json_array_append_new(a, json_string("png"));
    return a;
}

json_t *pm_job_json(const pm_job *j, int queue_position, int persist)
{
    json_t *o = json_object();
    json_object_set_new(o, "id", json_string(j->id));
    json_object_set_new(o, "state", json_string(pm_job_state_name(j)));
    json_object_set_new(o, "outputs", outputs_json(j->outputs));

    double eta;
    double f = pm_job_fraction(j, &eta);
    json_t *pr = json_object();
    json_object_set_new(pr, "phase", json_string(phase_of(j)));
    json_object_set_new(pr, "fraction", json_real(f));
    json_object_set_new(pr, "eta_s", eta >= 0 ? json_real(eta) : json_null());
    double ee = atomic_load(&j->progress.est_error);
    json_object_set_new(pr, "est_error", ee >= 0 ? json_real(ee) : json_null());
    if (j->state == PM_JOB_RUNNING && j->live) {
        /* The live error curve, as the render published it after its last pass (under the jobs
         * lock, which the caller holds). */
        json_object_set_new(pr, "curve", pm_live_curve_json(j->live));
    }
    if (queue_position >= 0)
        json_object_set_new(pr, "queue_position", json_integer(queue_position));
    json_object_set_new(o, "progress", pr);

    json_object_set_new(o, "created", time_or_null(j->created_ms));
    json_object_set_new(o, "started", time_or_null(j->started_ms));
    json_object_set_new(o, "finished", time_or_null(j->finished_ms));
    bool stats = j->has_stats || j->state == PM_JOB_RUNNING;
    json_object_set_new(o, "stats", stats ? stats_json(j) : json_null());
    /* the fields of status_doc.c (recovery reads the same table back) */
    pm_status_doc_write(o, j, PM_SD_PUBLIC | (stats ? PM_SD_STATS : 0) | (persist ? PM_SD_INTERNAL : 0));
    if (j->has_error) {
        json_t *e = json_object();
        json_object_set_new(e, "code", json_string(pm_status_name(j->error.code)));
        json_object_set_new(e, "message", pm_json_text(j->error.message));
        json_object_set_new(e, "field", j->error.field[0] ? pm_json_text(j->error.field) : json_null());
        json_object_set_new(o, "error", e);
    } else
        json_object_set_new(o, "error", json_null());

    json_t *links = json_object();
    char buf[160];
    snprintf(buf, sizeof buf, "/v1/jobs/%s", j->id);
    json_object_set_new(links, "self", json_string(buf));
    if (j->outputs & PM_OUT_EXR) {
        snprintf(buf, sizeof buf, "/v1/jobs/%s/result.exr", j->id);
        json_object_set_new(links, "result_exr", json_string(buf));
    }
    if (j->outputs & PM_OUT_PNG) {
        snprintf(buf, sizeof buf, "/v1/jobs/%s/result.png", j->id);
        json_object_set_new(links, "result_png", json_string(buf));
    }
    snprintf(buf, sizeof buf, "/v1/jobs/%s/preview.png", j->id);
    json_object_set_new(links, "preview", json_string(buf));
    json_object_set_new(o, "links", links);

    if (persist) /* the rest of "internal" is in status_doc.c's table */
        json_object_set_new(json_object_get(o, "internal"), "has_stats", json_boolean(j->has_stats));
    return o;
}

json_t *pm_job_summary_json(const pm_job *j)
{
    double eta;
    double f = pm_job_fraction(j, &eta);
    json_t *o = json_pack("{s:s,s:s,s:i,s:s,s:f}", "id", j->id, "state", pm_job_state_name(j), "priority",
                          j->priority, "integrator", j->integrator, "fraction", f);
    json_object_set_new(o, "scene_name", j->scene_name[0] ? json_string(j->scene_name) : json_null());
    json_object_set_new(o, "created", time_or_null(j->created_ms));
    json_object_set_new(o, "finished", time_or_null(j->finished_ms));
    return o;
}

json_t *pm_error_json(const char *code, const char *message, const char *field)
{
    json_t *e = json_object();
    json_object_set_new(e, "code", json_string(code ? code : "error"));
    json_object_set_new(e, "message", pm_json_text(message));
    json_object_set_new(e, "field", field && field[0] ? pm_json_text(field) : json_null());
    return json_pack("{s:o}", "error", e);
}
