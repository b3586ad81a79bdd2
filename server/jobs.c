/* jobs.c — the job store: job records, state transitions, the queue, long-poll wake-ups,
 * persistence (data_dir/jobs/ID/spec.json and status.json, both written atomically) and
 * recovery after a restart (finished jobs are served again, unfinished ones re-queued).
 *
 * Locking: S.mu guards every job's non-atomic fields, the job list and the queue. S.persist_mu
 * serialises status.json writes (snapshot + write) so an older snapshot never overwrites a newer
 * one; it is always taken before S.mu. */
#include "jobs.h"

#include <dirent.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "config.h"
#include "fsutil.h"
#include "json_out.h"
#include "log.h"
#include "queue.h"

static struct {
    pthread_mutex_t mu, persist_mu;
    pthread_cond_t changed;   /* any job's state changed (long-polls) */
    pthread_cond_t work;      /* a job was queued or shutdown began (scheduler) */
    pm_job **all;
    int n, cap;
    pm_queue queue;
    int reserved;             /* submissions persisting, holding a queue slot */
    uint64_t next_seq;
    int64_t last_id_ms;
    unsigned id_counter;
    bool shutdown;
} S = {.mu = PTHREAD_MUTEX_INITIALIZER, .persist_mu = PTHREAD_MUTEX_INITIALIZER, .next_seq = 1};

const char *const pm_reported_state_names[PM_NREPORTED_STATES] = {"queued", "photons", "rendering",
                                                                   "done", "failed", "cancelled"};

int pm_job_reported_state(const pm_job *j)
{
    switch (j->state) {
    case PM_JOB_QUEUED: return 0;
    case PM_JOB_RUNNING: {
        int ph = atomic_load(&j->progress.phase);
        return ph >= PM_PHASE_RENDERING ? 2 : 1;
    }
    case PM_JOB_DONE: return 3;
    case PM_JOB_FAILED: return 4;
    case PM_JOB_CANCELLED: return 5;
    }
    return 4;
}

const char *pm_job_state_name(const pm_job *j) { return pm_reported_state_names[pm_job_reported_state(j)]; }

void pm_jobs_lock(void) { pthread_mutex_lock(&S.mu); }
void pm_jobs_unlock(void) { pthread_mutex_unlock(&S.mu); }

void pm_job_path(const pm_job *j, const char *file, char *buf, size_t n)
{
    snprintf(buf, n, "%s/jobs/%s%s%s", pm_cfg.data_dir, j->id, file ? "/" : "", file ? file : "");
}

static void progress_reset(pm_progress *p)
{
    atomic_store(&p->cancel, 0);
    atomic_store(&p->phase, PM_PHASE_QUEUED);
    atomic_store(&p->tiles_done, 0);
    atomic_store(&p->tiles_total, 0);
    atomic_store(&p->photons_stored, 0);
    atomic_store(&p->photons_target, 0);
    atomic_store(&p->phase_start_ns, 0);
    p->tile_done_map = NULL;
}

static pm_job *job_alloc(void)
{
    pm_job *j = calloc(1, sizeof *j);
    if (!j)
        return NULL;
    pthread_mutex_init(&j->film_mu, NULL);
    progress_reset(&j->progress);
    return j;
}

/* Append to the list (under S.mu). */
static bool list_add(pm_job *j)
{
    if (S.n == S.cap) {
        int cap = S.cap ? S.cap * 2 : 64;
        pm_job **a = realloc(S.all, (size_t)cap * sizeof *a);
        if (!a)
            return false;
        S.all = a;
        S.cap = cap;
    }
    S.all[S.n++] = j;
    return true;
}

void pm_jobs_persist(pm_job *j)
{
    pthread_mutex_lock(&S.persist_mu);
    pthread_mutex_lock(&S.mu);
    json_t *o = pm_job_json(j, -1, 1);
    pthread_mutex_unlock(&S.mu);
    char *text = json_dumps(o, JSON_INDENT(1) | JSON_SORT_KEYS | JSON_REAL_PRECISION(9));
    json_decref(o);
    char path[PATH_MAX];
    pm_job_path(j, "status.json", path, sizeof path);
    pm_error err;
    if (!text || pm_write_file_atomic(path, text, strlen(text), &err) != PM_OK)
        pm_log("job %s: cannot persist status: %s", j->id, text ? err.message : "out of memory");
    free(text);
    pthread_mutex_unlock(&S.persist_mu);
}

void pm_jobs_notify(void)
{
    pthread_mutex_lock(&S.mu);
    pthread_cond_broadcast(&S.changed);
    pthread_mutex_unlock(&S.mu);
}

/* ---- recovery ---- */

static bool id_is_safe(const char *s)
{
    size_t n = strlen(s);
    if (n == 0 || n >= PM_JOB_ID_LEN)
        return false;
    for (size_t i = 0; i < n; i++) {
        char c = s[i];
        if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' || c == '_'))
            return false;
    }
    return true;
}

static int64_t jint(json_t *o, const char *k)
{
    json_t *v = json_object_get(o, k);
    return json_is_integer(v) ? (int64_t)json_integer_value(v) : 0;
}

static double jreal(json_t *o, const char *k)
{
    json_t *v = json_object_get(o, k);
    return json_is_number(v) ? json_number_value(v) : 0;
}

static const char *jstr(json_t *o, const char *k)
{
    json_t *v = json_object_get(o, k);
    return json_is_string(v) ? json_string_value(v) : "";
}

/* Fill a job from its status.json; false if the document is unusable. */
static bool job_from_status(pm_job *j, json_t *st)
{
    json_t *in = json_object_get(st, "internal");
    if (!json_is_object(in))
        return false;
    const char *state = jstr(st, "state");
    if (!strcmp(state, "done"))
        j->state = PM_JOB_DONE;
    else if (!strcmp(state, "failed"))
        j->state = PM_JOB_FAILED;
    else if (!strcmp(state, "cancelled"))
        j->state = PM_JOB_CANCELLED;
    else
        j->state = PM_JOB_QUEUED;  /* queued, photons, rendering: run again */
    j->priority = (int)jint(st, "priority");
    j->seq = (uint64_t)jint(in, "seq");
    j->created_ms = jint(in, "created_ms");
    j->started_ms = jint(in, "started_ms");
    j->finished_ms = jint(in, "finished_ms");
    j->est_bytes = (uint64_t)jint(in, "est_bytes");
    snprintf(j->scene_name, sizeof j->scene_name, "%s", jstr(st, "scene_name"));
    snprintf(j->integrator, sizeof j->integrator, "%s", jstr(st, "integrator"));
    json_t *img = json_object_get(st, "image");
    j->width = (int)jint(img, "width");
    j->height = (int)jint(img, "height");
    json_t *outs = json_object_get(st, "outputs");
    size_t i;
    json_t *v;
    json_array_foreach(outs, i, v)
    {
        if (json_is_string(v) && !strcmp(json_string_value(v), "exr"))
            j->outputs |= PM_OUT_EXR;
        if (json_is_string(v) && !strcmp(json_string_value(v), "png"))
            j->outputs |= PM_OUT_PNG;
    }
    json_t *pr = json_object_get(st, "progress");
    atomic_store(&j->progress.tiles_done, jint(pr, "tiles_done"));
    atomic_store(&j->progress.tiles_total, jint(pr, "tiles_total"));
    atomic_store(&j->progress.photons_stored, jint(pr, "photons_stored"));
    atomic_store(&j->progress.photons_target, jint(pr, "photons_target"));
    atomic_store(&j->progress.phase, (int)jint(in, "phase"));

    json_t *stats = json_object_get(st, "stats");
    j->has_stats = json_is_true(json_object_get(in, "has_stats")) && json_is_object(stats);
    if (j->has_stats) {
        const char *pc = jstr(stats, "photon_cache");
        j->photon_cache = !strcmp(pc, "hit") ? PM_CACHE_HIT : !strcmp(pc, "miss") ? PM_CACHE_MISS : PM_CACHE_NONE;
        const char *ms = jstr(stats, "photon_maps");
        j->maps_source = !strcmp(ms, "memory") ? PM_MAPS_MEMORY : !strcmp(ms, "disk") ? PM_MAPS_DISK
                         : !strcmp(ms, "traced") ? PM_MAPS_TRACED : PM_MAPS_NONE;
        json_t *ph = json_object_get(stats, "photons");
        j->stats.photons_emitted = (uint64_t)jint(ph, "emitted");
        j->stats.photons_global = (uint64_t)jint(ph, "global");
        j->stats.photons_caustic = (uint64_t)jint(ph, "caustic");
        json_t *tm = json_object_get(stats, "times");
        j->stats.photons_s = jreal(tm, "photons_s");
        j->stats.preprocess_s = jreal(tm, "preprocess_s");
        j->stats.render_s = jreal(tm, "render_s");
        j->stats.total_s = jreal(tm, "total_s");
        j->stats.nan_samples = (uint64_t)jint(stats, "nan_samples");
        j->stats.negative_samples = (uint64_t)jint(stats, "negative_samples");
        j->stats.samples = (uint64_t)jint(stats, "samples");
        json_t *sk = json_object_get(stats, "skipped");
        json_array_foreach(sk, i, v)
        {
            if (j->stats.ndecisions < PM_MAX_DECISIONS && json_is_string(v))
                snprintf(j->stats.decisions[j->stats.ndecisions++], sizeof j->stats.decisions[0], "%s",
                         json_string_value(v));
        }
    }
    json_t *e = json_object_get(st, "error");
    if (json_is_object(e)) {
        j->has_error = true;
        j->error.code = (pm_status)jint(in, "error_code");
        snprintf(j->error.message, sizeof j->error.message, "%s", jstr(e, "message"));
        snprintf(j->error.field, sizeof j->error.field, "%s", jstr(e, "field"));
    }
    return true;
}

static bool file_exists(const char *path)
{
    struct stat sb;
    return stat(path, &sb) == 0 && S_ISREG(sb.st_mode);
}

static int by_seq(const void *a, const void *b)
{
    const pm_job *x = *(pm_job *const *)a, *y = *(pm_job *const *)b;
    return x->seq < y->seq ? -1 : x->seq > y->seq;
}

/* Remove leftover temporary files of interrupted atomic writes. */
static void clean_tmp(const char *dir)
{
    DIR *d = opendir(dir);
    if (!d)
        return;
    struct dirent *e;
    while ((e = readdir(d))) {
        if (strstr(e->d_name, ".tmp.")) {
            char p[PATH_MAX + 256];
            snprintf(p, sizeof p, "%s/%s", dir, e->d_name);
            unlink(p);
        }
    }
    closedir(d);
}

static void recover_one(const char *name)
{
    char dir[PATH_MAX], path[PATH_MAX];
    snprintf(dir, sizeof dir, "%s/jobs/%s", pm_cfg.data_dir, name);
    clean_tmp(dir);
    snprintf(path, sizeof path, "%s/jobs/%s/status.json", pm_cfg.data_dir, name);
    json_error_t jerr;
    json_t *st = json_load_file(path, 0, &jerr);
    if (!st) {
        /* spec without status: the submission never got its 202, so nothing was accepted */
        pm_log("recovery: %s has no readable status.json (%s); ignored", name, jerr.text);
        return;
    }
    pm_job *j = job_alloc();
    if (!j) {
        json_decref(st);
        return;
    }
    memcpy(j->id, name, strlen(name) + 1); /* id_is_safe checked it fits */
    bool ok = job_from_status(j, st);
    json_decref(st);
    if (!ok) {
        pm_log("recovery: %s: status.json is incomplete; ignored", name);
        free(j);
        return;
    }
    if (j->state == PM_JOB_DONE) {
        /* a done job whose results are gone is rendered again */
        char rp[PATH_MAX];
        bool have = true;
        if (j->outputs & PM_OUT_EXR) {
            pm_job_path(j, "result.exr", rp, sizeof rp);
            have = have && file_exists(rp);
        }
        if (j->outputs & PM_OUT_PNG) {
            pm_job_path(j, "result.png", rp, sizeof rp);
            have = have && file_exists(rp);
        }
        if (!have) {
            pm_log("recovery: job %s lost its results; queued again", name);
            j->state = PM_JOB_QUEUED;
        }
    }
    if (j->state == PM_JOB_QUEUED) {
        j->started_ms = j->finished_ms = 0;
        j->has_stats = j->has_error = false;
        memset(&j->stats, 0, sizeof j->stats);
        progress_reset(&j->progress);
    }
    if (j->seq >= S.next_seq)
        S.next_seq = j->seq + 1;
    list_add(j);
}

pm_status pm_jobs_init(pm_error *err)
{
    pthread_condattr_t ca;
    pthread_condattr_init(&ca);
    pthread_condattr_setclock(&ca, CLOCK_MONOTONIC);
    pthread_cond_init(&S.changed, &ca);
    pthread_cond_init(&S.work, &ca);
    pthread_condattr_destroy(&ca);

    char dir[PATH_MAX];
    snprintf(dir, sizeof dir, "%s/jobs", pm_cfg.data_dir);
    pm_status s = pm_mkdir_p(dir, err);
    if (s != PM_OK)
        return s;
    DIR *d = opendir(dir);
    if (!d)
        return pm_error_set(err, PM_ERR_IO, NULL, "cannot open %s: %s", dir, strerror(errno));
    struct dirent *e;
    while ((e = readdir(d))) {
        if (e->d_name[0] == '.' || !id_is_safe(e->d_name))
            continue;
        recover_one(e->d_name);
    }
    closedir(d);
    if (S.n > 1) /* qsort(NULL, 0, ...) is undefined (UBSan: an empty data dir) */
        qsort(S.all, (size_t)S.n, sizeof *S.all, by_seq);
    int requeued = 0, finished = 0;
    for (int i = 0; i < S.n; i++) {
        pm_job *j = S.all[i];
        if (j->state == PM_JOB_QUEUED) {
            pm_queue_push(&S.queue, j);
            pm_jobs_persist(j);
            requeued++;
        } else {
            finished++;
        }
    }
    if (S.n)
        pm_log("recovery: %d finished jobs, %d queued again", finished, requeued);
    return PM_OK;
}

void pm_jobs_shutdown(void)
{
    pthread_mutex_lock(&S.mu);
    S.shutdown = true;
    pthread_cond_broadcast(&S.work);
    pthread_cond_broadcast(&S.changed);
    pthread_mutex_unlock(&S.mu);
}

bool pm_jobs_shutting_down(void)
{
    pthread_mutex_lock(&S.mu);
    bool s = S.shutdown;
    pthread_mutex_unlock(&S.mu);
    return s;
}

/* ---- ids ---- */

/* "[node-]YYYYMMDD-HHMMSS-mmm-NNNN": sortable by creation, URL-safe. Under S.mu. */
static void make_id(char *out, size_t n)
{
    int64_t ms = pm_wall_ms();
    if (ms <= S.last_id_ms) {
        ms = S.last_id_ms;
        if (++S.id_counter > 9999) {
            ms++;
            S.id_counter = 0;
        }
    } else {
        S.id_counter = 0;
    }
    S.last_id_ms = ms;
    time_t t = (time_t)(ms / 1000);
    struct tm tm;
    gmtime_r(&t, &tm);
    char ts[16];
    if (strftime(ts, sizeof ts, "%Y%m%d-%H%M%S", &tm) == 0)
        snprintf(ts, sizeof ts, "0");
    snprintf(out, n, "%s%s%s-%03u-%04u", pm_cfg.node, pm_cfg.node[0] ? "-" : "", ts, (unsigned)(ms % 1000),
             S.id_counter % 10000);
}

/* ---- submission ---- */

pm_status pm_jobs_submit(json_t *spec, const char *scene_name, const char *integrator, int width, int height,
                         unsigned outputs, int priority, uint64_t est_bytes, pm_job **out, pm_error *err)
{
    pm_job *j = job_alloc();
    if (!j)
        return pm_error_set(err, PM_ERR_NOMEM, NULL, "out of memory");
    char dir[PATH_MAX];
    pthread_mutex_lock(&S.mu);
    if (S.shutdown) {
        pthread_mutex_unlock(&S.mu);
        free(j);
        return pm_error_set(err, PM_ERR_INTERNAL, NULL, "the daemon is shutting down");
    }
    if (S.queue.len + S.reserved >= pm_cfg.max_queue) {
        int len = S.queue.len + S.reserved;
        pthread_mutex_unlock(&S.mu);
        free(j);
        return pm_error_set(err, PM_ERR_TOO_LARGE, "queue", "the queue is full (%d jobs waiting, limit %d)", len,
                            pm_cfg.max_queue);
    }
    /* an id whose directory does not exist yet (a restart within the same millisecond) */
    for (int tries = 0;; tries++) {
        make_id(j->id, sizeof j->id);
        pm_job_path(j, NULL, dir, sizeof dir);
        if (mkdir(dir, 0755) == 0)
            break;
        if (errno != EEXIST || tries > 100) {
            int e = errno;
            pthread_mutex_unlock(&S.mu);
            free(j);
            return pm_error_set(err, PM_ERR_IO, NULL, "cannot create %s: %s", dir, strerror(e));
        }
    }
    j->seq = S.next_seq++;
    S.reserved++;
    pthread_mutex_unlock(&S.mu);

    j->state = PM_JOB_QUEUED;
    j->priority = priority;
    j->created_ms = pm_wall_ms();
    snprintf(j->scene_name, sizeof j->scene_name, "%s", scene_name ? scene_name : "");
    snprintf(j->integrator, sizeof j->integrator, "%s", integrator);
    j->width = width;
    j->height = height;
    j->outputs = outputs;
    j->est_bytes = est_bytes;

    /* persist the spec, then the status, before anyone is told the job exists */
    char path[PATH_MAX];
    pm_job_path(j, "spec.json", path, sizeof path);
    char *text = json_dumps(spec, JSON_COMPACT | JSON_SORT_KEYS);
    pm_status s = text ? pm_write_file_atomic(path, text, strlen(text), err)
                       : pm_error_set(err, PM_ERR_NOMEM, NULL, "out of memory");
    free(text);
    if (s == PM_OK) {
        pm_jobs_persist(j);
        pm_job_path(j, "status.json", path, sizeof path);
        if (!file_exists(path))
            s = pm_error_set(err, PM_ERR_IO, NULL, "cannot write the job's status in %s", dir);
    }
    pthread_mutex_lock(&S.mu);
    S.reserved--;
    if (s == PM_OK && (!list_add(j) || !pm_queue_push(&S.queue, j)))
        s = pm_error_set(err, PM_ERR_NOMEM, NULL, "out of memory");
    if (s == PM_OK) {
        pthread_cond_signal(&S.work);
        pthread_cond_broadcast(&S.changed);
    }
    pthread_mutex_unlock(&S.mu);
    if (s != PM_OK) {
        pm_job_path(j, "spec.json", path, sizeof path);
        unlink(path);
        pm_job_path(j, "status.json", path, sizeof path);
        unlink(path);
        rmdir(dir);
        free(j);
        return s;
    }
    pm_log("job %s queued (scene %s, integrator %s, %dx%d, priority %d)", j->id,
           j->scene_name[0] ? j->scene_name : "inline", j->integrator, width, height, priority);
    *out = j;
    return PM_OK;
}

/* ---- lookups ---- */

pm_job *pm_jobs_find(const char *id)
{
    pm_job *found = NULL;
    pthread_mutex_lock(&S.mu);
    for (int i = S.n - 1; i >= 0; i--)
        if (!strcmp(S.all[i]->id, id)) {
            found = S.all[i];
            break;
        }
    pthread_mutex_unlock(&S.mu);
    return found;
}

static int by_seq_desc(const void *a, const void *b) { return -by_seq(a, b); }

pm_job **pm_jobs_list(int *n)
{
    pm_job **a = malloc((size_t)(S.n ? S.n : 1) * sizeof *a);
    if (!a) {
        *n = 0;
        return NULL;
    }
    if (S.n > 0) { /* S.all is NULL while there is no job: memcpy(.., NULL, 0) is undefined */
        memcpy(a, S.all, (size_t)S.n * sizeof *a);
        qsort(a, (size_t)S.n, sizeof *a, by_seq_desc);
    }
    *n = S.n;
    return a;
}

void pm_jobs_counts(long counts[PM_NREPORTED_STATES], long *queue_len)
{
    memset(counts, 0, sizeof(long) * PM_NREPORTED_STATES);
    pthread_mutex_lock(&S.mu);
    for (int i = 0; i < S.n; i++)
        counts[pm_job_reported_state(S.all[i])]++;
    *queue_len = S.queue.len;
    pthread_mutex_unlock(&S.mu);
}

int pm_jobs_queue_position(const pm_job *j)
{
    return j->state == PM_JOB_QUEUED ? pm_queue_position(&S.queue, j) : -1;
}

/* ---- transitions ---- */

bool pm_jobs_cancel(pm_job *j)
{
    pthread_mutex_lock(&S.mu);
    pm_job_state st = j->state;
    if (st == PM_JOB_QUEUED) {
        pm_queue_remove(&S.queue, j);
        j->state = PM_JOB_CANCELLED;
        j->finished_ms = pm_wall_ms();
        pthread_cond_broadcast(&S.changed);
    } else if (st == PM_JOB_RUNNING) {
        j->cancel_requested = true;
        /* under film_mu: a cancelled render frees its film, so no preview may be encoding it */
        pthread_mutex_lock(&j->film_mu);
        atomic_store(&j->progress.cancel, 1);
        pthread_mutex_unlock(&j->film_mu);
    }
    pthread_mutex_unlock(&S.mu);
    if (st == PM_JOB_QUEUED) {
        pm_log("job %s queued -> cancelled", j->id);
        pm_jobs_persist(j);
    } else if (st == PM_JOB_RUNNING) {
        pm_log("job %s cancel requested", j->id);
    }
    return st != PM_JOB_DONE && st != PM_JOB_FAILED;
}

void pm_jobs_interrupt_running(void)
{
    pthread_mutex_lock(&S.mu);
    for (int i = 0; i < S.n; i++)
        if (S.all[i]->state == PM_JOB_RUNNING) {
            pthread_mutex_lock(&S.all[i]->film_mu);
            atomic_store(&S.all[i]->progress.cancel, 1);
            pthread_mutex_unlock(&S.all[i]->film_mu);
        }
    pthread_mutex_unlock(&S.mu);
}

static void deadline_after(struct timespec *ts, double s)
{
    clock_gettime(CLOCK_MONOTONIC, ts);
    long long ns = ts->tv_nsec + (long long)(s * 1e9);
    ts->tv_sec += (time_t)(ns / 1000000000LL);
    ts->tv_nsec = (long)(ns % 1000000000LL);
}

static bool ts_before(const struct timespec *a, const struct timespec *b)
{
    return a->tv_sec < b->tv_sec || (a->tv_sec == b->tv_sec && a->tv_nsec < b->tv_nsec);
}

void pm_jobs_wait_change(pm_job *j, double timeout_s)
{
    if (timeout_s <= 0)
        return;
    struct timespec deadline, now, slice;
    deadline_after(&deadline, timeout_s);
    pthread_mutex_lock(&S.mu);
    if (j->state == PM_JOB_DONE || j->state == PM_JOB_FAILED || j->state == PM_JOB_CANCELLED) {
        /* nothing will change any more */
        pthread_mutex_unlock(&S.mu);
        return;
    }
    int st0 = pm_job_reported_state(j);
    int ph0 = atomic_load(&j->progress.phase);
    while (!S.shutdown) {
        if (pm_job_reported_state(j) != st0 || atomic_load(&j->progress.phase) != ph0)
            break;
        clock_gettime(CLOCK_MONOTONIC, &now);
        if (!ts_before(&now, &deadline))
            break;
        /* phase changes inside the render are not signalled: look again every 50 ms */
        deadline_after(&slice, 0.05);
        pthread_cond_timedwait(&S.changed, &S.mu, ts_before(&slice, &deadline) ? &slice : &deadline);
    }
    pthread_mutex_unlock(&S.mu);
}

pm_job *pm_jobs_next(void)
{
    pthread_mutex_lock(&S.mu);
    while (!S.shutdown && S.queue.len == 0)
        pthread_cond_wait(&S.work, &S.mu);
    if (S.shutdown) {
        pthread_mutex_unlock(&S.mu);
        return NULL;
    }
    pm_job *j = pm_queue_pop(&S.queue);
    j->state = PM_JOB_RUNNING;
    j->started_ms = pm_wall_ms();
    j->finished_ms = 0;
    j->cancel_requested = false;
    j->has_error = j->has_stats = false;
    j->photon_cache = PM_CACHE_NONE;
    j->maps_source = PM_MAPS_NONE;
    memset(&j->stats, 0, sizeof j->stats);
    progress_reset(&j->progress);
    pthread_cond_broadcast(&S.changed);
    pthread_mutex_unlock(&S.mu);
    pm_log("job %s queued -> running", j->id);
    pm_jobs_persist(j);
    return j;
}

void pm_jobs_finish(pm_job *j, pm_job_state state, const pm_error *e)
{
    pthread_mutex_lock(&S.mu);
    j->state = state;
    j->finished_ms = pm_wall_ms();
    if (e && e->code != PM_OK) {
        j->has_error = true;
        j->error = *e;
    }
    pthread_cond_broadcast(&S.changed);
    pthread_mutex_unlock(&S.mu);
    if (e && e->code != PM_OK)
        pm_log("job %s running -> %s: %s%s%s", j->id, pm_reported_state_names[pm_job_reported_state(j)],
               e->field[0] ? e->field : "", e->field[0] ? ": " : "", e->message);
    else
        pm_log("job %s running -> %s", j->id, pm_reported_state_names[pm_job_reported_state(j)]);
    pm_jobs_persist(j);
}

void pm_jobs_requeue_on_disk(pm_job *j)
{
    pthread_mutex_lock(&S.mu);
    j->state = PM_JOB_QUEUED;
    j->started_ms = 0;
    j->has_stats = false;
    progress_reset(&j->progress);
    pthread_cond_broadcast(&S.changed);
    pthread_mutex_unlock(&S.mu);
    pm_log("job %s running -> queued (interrupted by shutdown; it runs again after a restart)", j->id);
    pm_jobs_persist(j);
}
