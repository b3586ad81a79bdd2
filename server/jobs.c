/* jobs.c — the job store: job records, state transitions, the queue, long-poll wake-ups,
 * persistence (data_dir/jobs/ID/spec.json and status.json, both written atomically) and
 * recovery after a restart (finished jobs are served again, unfinished ones re-queued).
 *
 * Retention (pm_jobs_retain): finished jobs past --keep-jobs / --keep-days leave the id table,
 * the job list and the finished list under S.mu, oldest first, so exactly the newest N stay
 * findable. A job somebody still holds a reference to (an HTTP request from lookup until its
 * response is sent, the scheduler while it runs the job) is only marked retired: new lookups
 * miss it, and its files go when the last reference is dropped (pm_jobs_put), so a client
 * fetching its result always gets the whole file. Removal renames the directory to
 * jobs/.removed-ID (one atomic step: recovery never sees half a job) and deletes it outside
 * the lock.
 *
 * Locking: S.mu guards every job's non-atomic fields, the id table, the lists and the queue.
 * S.persist_mu serialises status.json writes (snapshot + write) so an older snapshot never
 * overwrites a newer one; it is always taken before S.mu. Nothing waits for another lock or for
 * I/O while holding S.mu. */
#include "jobs.h"
#include "status_doc.h"

#include "assets.h"

#include <dirent.h>
#include <errno.h>
#include <ftw.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "config.h"
#include "fsutil.h"
#include "json_out.h"
#include "live.h"
#include "log.h"
#include "queue.h"

static struct {
    pthread_mutex_t mu, persist_mu;
    pthread_cond_t changed;   /* any job's state changed (long-polls) */
    pthread_cond_t work;      /* a job was queued or shutdown began (scheduler) */
    pm_job **buckets;         /* id hash table: chains through hnext */
    size_t nbuckets;
    pm_job *head, *tail;      /* every job, in the order it was added */
    int n;
    pm_job *fhead, *ftail;    /* finished jobs, oldest finish first */
    long nfinished;
    pm_queue queue;
    int reserved;             /* submissions persisting, holding a queue slot */
    uint64_t next_seq;
    int64_t last_id_ms;
    unsigned id_counter;
    bool shutdown;
    pm_job **rec;             /* recovery only: jobs read from disk */
    int nrec, caprec;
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

/* The render's phase hook: wake long-polls on every phase change. */
static void on_phase(void *ctx)
{
    (void)ctx;
    pm_jobs_notify();
}

static pm_job *job_alloc(void)
{
    pm_job *j = calloc(1, sizeof *j);
    if (!j)
        return NULL;
    progress_reset(&j->progress);
    j->progress.on_phase = on_phase;
    return j;
}

/* ---- the store: id table, job list, finished list (all under S.mu) ---- */

static size_t id_hash(const char *id)
{
    uint64_t h = 1469598103934665603ULL; /* FNV-1a */
    for (const unsigned char *p = (const unsigned char *)id; *p; p++)
        h = (h ^ *p) * 1099511628211ULL;
    return (size_t)h;
}

static bool table_grow(void)
{
    size_t nb = S.nbuckets ? S.nbuckets * 2 : 256;
    pm_job **b = calloc(nb, sizeof *b);
    if (!b)
        return false;
    for (size_t i = 0; i < S.nbuckets; i++)
        for (pm_job *j = S.buckets[i], *nx; j; j = nx) {
            nx = j->hnext;
            size_t k = id_hash(j->id) & (nb - 1);
            j->hnext = b[k];
            b[k] = j;
        }
    free(S.buckets);
    S.buckets = b;
    S.nbuckets = nb;
    return true;
}

static pm_job *table_find(const char *id)
{
    if (!S.nbuckets)
        return NULL;
    for (pm_job *j = S.buckets[id_hash(id) & (S.nbuckets - 1)]; j; j = j->hnext)
        if (!strcmp(j->id, id))
            return j;
    return NULL;
}

/* Add to the id table and the job list. */
static bool store_add(pm_job *j)
{
    if ((size_t)S.n + 1 > S.nbuckets && !table_grow() && !S.nbuckets)
        return false; /* a table that cannot grow still works, with longer chains */
    size_t k = id_hash(j->id) & (S.nbuckets - 1);
    j->hnext = S.buckets[k];
    S.buckets[k] = j;
    j->prev = S.tail;
    j->next = NULL;
    if (S.tail)
        S.tail->next = j;
    else
        S.head = j;
    S.tail = j;
    S.n++;
    return true;
}

static void finished_add(pm_job *j)
{
    if (j->in_finished)
        return;
    j->in_finished = true;
    j->fprev = S.ftail;
    j->fnext = NULL;
    if (S.ftail)
        S.ftail->fnext = j;
    else
        S.fhead = j;
    S.ftail = j;
    S.nfinished++;
}

static void finished_remove(pm_job *j)
{
    if (!j->in_finished)
        return;
    if (j->fprev)
        j->fprev->fnext = j->fnext;
    else
        S.fhead = j->fnext;
    if (j->fnext)
        j->fnext->fprev = j->fprev;
    else
        S.ftail = j->fprev;
    j->fprev = j->fnext = NULL;
    j->in_finished = false;
    S.nfinished--;
}

static void store_remove(pm_job *j)
{
    pm_job **pp = &S.buckets[id_hash(j->id) & (S.nbuckets - 1)];
    while (*pp && *pp != j)
        pp = &(*pp)->hnext;
    if (*pp)
        *pp = j->hnext;
    if (j->prev)
        j->prev->next = j->next;
    else
        S.head = j->next;
    if (j->next)
        j->next->prev = j->prev;
    else
        S.tail = j->prev;
    S.n--;
    finished_remove(j);
}

static bool is_finished(pm_job_state st)
{
    return st == PM_JOB_DONE || st == PM_JOB_FAILED || st == PM_JOB_CANCELLED;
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

static const char *jstr(json_t *o, const char *k)
{
    json_t *v = json_object_get(o, k);
    return json_is_string(v) ? json_string_value(v) : "";
}

/* Fill a job from its status.json (the table of status_doc.c, which json_out.c writes, plus
 * the state, outputs, decisions and error); false if the document is unusable. */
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
    json_t *stats = json_object_get(st, "stats");
    j->has_stats = json_is_true(json_object_get(in, "has_stats")) && json_is_object(stats);
    pm_status_doc_read(st, j, PM_SD_PUBLIC | PM_SD_INTERNAL | (j->has_stats ? PM_SD_STATS : 0));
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
    if (j->has_stats) {
        j->photon_cache = pm_cache_use_parse(jstr(stats, "photon_cache"));
        j->maps_source = pm_maps_source_parse(jstr(stats, "photon_maps"));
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
    if (S.nrec == S.caprec) {
        int cap = S.caprec ? S.caprec * 2 : 64;
        pm_job **a = realloc(S.rec, (size_t)cap * sizeof *a);
        if (!a) {
            free(j);
            return;
        }
        S.rec = a;
        S.caprec = cap;
    }
    S.rec[S.nrec++] = j;
}

static int by_finish(const void *a, const void *b)
{
    const pm_job *x = *(pm_job *const *)a, *y = *(pm_job *const *)b;
    if (x->finished_ms != y->finished_ms)
        return x->finished_ms < y->finished_ms ? -1 : 1;
    return by_seq(a, b);
}

/* Removes a job directory (renamed out of the way first, so it is gone in one step). */
static int rm_entry(const char *path, const struct stat *sb, int flag, struct FTW *ftw)
{
    (void)sb;
    (void)flag;
    (void)ftw;
    if (remove(path) != 0)
        pm_log("retention: cannot remove %s: %s", path, strerror(errno));
    return 0;
}

static void remove_tree(const char *dir) { nftw(dir, rm_entry, 16, FTW_DEPTH | FTW_PHYS); }

static void remove_job_dir(const pm_job *j)
{
    char dir[PATH_MAX], trash[PATH_MAX];
    pm_job_path(j, NULL, dir, sizeof dir);
    snprintf(trash, sizeof trash, "%s/jobs/.removed-%s", pm_cfg.data_dir, j->id);
    if (rename(dir, trash) != 0) {
        pm_log("retention: cannot move %s away: %s", dir, strerror(errno));
        return;
    }
    remove_tree(trash);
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
        if (!strncmp(e->d_name, ".removed-", 9)) {
            /* retention was deleting it when the daemon stopped */
            char p[PATH_MAX + 256];
            snprintf(p, sizeof p, "%s/%s", dir, e->d_name);
            remove_tree(p);
            continue;
        }
        if (e->d_name[0] == '.' || !id_is_safe(e->d_name))
            continue;
        recover_one(e->d_name);
    }
    closedir(d);
    if (S.nrec > 1) /* qsort(NULL, 0, ...) is undefined (UBSan: an empty data dir) */
        qsort(S.rec, (size_t)S.nrec, sizeof *S.rec, by_seq);
    int requeued = 0, finished = 0;
    for (int i = 0; i < S.nrec; i++) {
        pm_job *j = S.rec[i];
        if (!store_add(j)) {
            free(j);
            S.rec[i] = NULL;
            continue;
        }
        if (j->state == PM_JOB_QUEUED) {
            pm_queue_push(&S.queue, j);
            pm_jobs_persist(j);
            requeued++;
        } else {
            finished++;
        }
    }
    /* the finished list in the order the jobs finished */
    int nf = 0;
    for (int i = 0; i < S.nrec; i++)
        if (S.rec[i] && is_finished(S.rec[i]->state))
            S.rec[nf++] = S.rec[i];
    if (nf > 1)
        qsort(S.rec, (size_t)nf, sizeof *S.rec, by_finish);
    for (int i = 0; i < nf; i++)
        finished_add(S.rec[i]);
    free(S.rec);
    S.rec = NULL;
    S.nrec = S.caprec = 0;
    if (S.n)
        pm_log("recovery: %d finished jobs, %d queued again", finished, requeued);
    int removed = pm_jobs_retain();
    if (removed)
        pm_log("retention: removed %d finished jobs past the policy", removed);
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

pm_status pm_jobs_submit(json_t *spec, const char *bundle_dir, const char *scene_name, const char *integrator, int width, int height,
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

    /* move the bundle in, persist the spec, then the status, before anyone is told the job exists */
    char path[PATH_MAX];
    pm_status s = PM_OK;
    if (bundle_dir) {
        pm_job_path(j, "bundle", path, sizeof path);
        if (rename(bundle_dir, path) != 0)
            s = pm_error_set(err, PM_ERR_IO, NULL, "cannot move the bundle into %s: %s", dir, strerror(errno));
    }
    pm_job_path(j, "spec.json", path, sizeof path);
    char *text = s == PM_OK ? json_dumps(spec, JSON_COMPACT | JSON_SORT_KEYS) : NULL;
    if (s == PM_OK)
        s = text ? pm_write_file_atomic(path, text, strlen(text), err) : pm_error_set(err, PM_ERR_NOMEM, NULL, "out of memory");
    free(text);
    if (s == PM_OK) {
        pm_jobs_persist(j);
        pm_job_path(j, "status.json", path, sizeof path);
        if (!file_exists(path))
            s = pm_error_set(err, PM_ERR_IO, NULL, "cannot write the job's status in %s", dir);
    }
    pthread_mutex_lock(&S.mu);
    S.reserved--;
    if (s == PM_OK && !pm_queue_push(&S.queue, j))
        s = pm_error_set(err, PM_ERR_NOMEM, NULL, "out of memory");
    if (s == PM_OK && !store_add(j)) {
        pm_queue_remove(&S.queue, j);
        s = pm_error_set(err, PM_ERR_NOMEM, NULL, "out of memory");
    }
    if (s == PM_OK) {
        j->refs = 1; /* the caller's */
        pthread_cond_signal(&S.work);
        pthread_cond_broadcast(&S.changed);
    }
    pthread_mutex_unlock(&S.mu);
    if (s != PM_OK) {
        pm_job_path(j, "spec.json", path, sizeof path);
        unlink(path);
        pm_job_path(j, "status.json", path, sizeof path);
        unlink(path);
        remove_tree(dir); /* with the bundle, if it was moved in */
        free(j);
        return s;
    }
    pm_log("job %s queued (scene %s, integrator %s, %dx%d, priority %d)", j->id,
           j->scene_name[0] ? j->scene_name : "inline", j->integrator, width, height, priority);
    *out = j;
    return PM_OK;
}

/* ---- lookups ---- */

pm_job *pm_jobs_get(const char *id)
{
    pthread_mutex_lock(&S.mu);
    pm_job *j = table_find(id);
    if (j)
        j->refs++;
    pthread_mutex_unlock(&S.mu);
    return j;
}

void pm_jobs_put(pm_job *j)
{
    if (!j)
        return;
    pthread_mutex_lock(&S.mu);
    bool last = --j->refs == 0 && j->retired;
    pthread_mutex_unlock(&S.mu);
    if (last) { /* retention took it out of the store while it was in use */
        remove_job_dir(j);
        free(j);
        pm_assets_sweep();
    }
}

int pm_jobs_count(void)
{
    pthread_mutex_lock(&S.mu);
    int n = S.n;
    pthread_mutex_unlock(&S.mu);
    return n;
}

int pm_jobs_retain(void)
{
    long keep = pm_cfg.keep_jobs;
    double days = pm_cfg.keep_days;
    if (keep <= 0 && days <= 0)
        return 0;
    int64_t cutoff = days > 0 ? pm_wall_ms() - (int64_t)(days * 86400e3) : INT64_MIN;
    pm_job *victims = NULL; /* chained through hnext once out of the table */
    int n = 0;
    pthread_mutex_lock(&S.mu);
    long excess = keep > 0 ? S.nfinished - keep : 0;
    for (pm_job *j = S.fhead, *nx; j; j = nx) {
        nx = j->fnext;
        bool expired = j->finished_ms < cutoff;
        if (excess <= 0 && !expired)
            break; /* the list is in finishing order: the rest is newer */
        store_remove(j);
        excess--;
        n++;
        if (j->refs > 0) {
            j->retired = true; /* in use (a fetch, a long-poll): the last pm_jobs_put removes it */
            continue;
        }
        j->hnext = victims;
        victims = j;
    }
    pthread_mutex_unlock(&S.mu);
    /* nobody can find them any more: their files go outside the lock */
    for (pm_job *j = victims, *nx; j; j = nx) {
        nx = j->hnext;
        remove_job_dir(j);
        free(j);
    }
    if (victims)
        pm_assets_sweep(); /* assets the removed jobs were the last users of */
    return n;
}

static int by_seq_desc(const void *a, const void *b) { return -by_seq(a, b); }

pm_job **pm_jobs_list(int *n)
{
    pm_job **a = malloc((size_t)(S.n ? S.n : 1) * sizeof *a);
    if (!a) {
        *n = 0;
        return NULL;
    }
    int k = 0;
    for (pm_job *j = S.head; j; j = j->next)
        a[k++] = j;
    if (k > 1)
        qsort(a, (size_t)k, sizeof *a, by_seq_desc);
    *n = k;
    return a;
}

void pm_jobs_counts(long counts[PM_NREPORTED_STATES], long *queue_len)
{
    memset(counts, 0, sizeof(long) * PM_NREPORTED_STATES);
    pthread_mutex_lock(&S.mu);
    for (pm_job *j = S.head; j; j = j->next)
        counts[pm_job_reported_state(j)]++;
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
        finished_add(j);
        pthread_cond_broadcast(&S.changed);
    } else if (st == PM_JOB_RUNNING) {
        /* the film outlives the render while previews hold it (live.c): nothing to wait for */
        j->cancel_requested = true;
        atomic_store(&j->progress.cancel, 1);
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
    for (pm_job *j = S.head; j; j = j->next)
        if (j->state == PM_JOB_RUNNING)
            atomic_store(&j->progress.cancel, 1);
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
    struct timespec deadline, now;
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
        /* every state change broadcasts S.changed, and so does the render's phase hook */
        pthread_cond_timedwait(&S.changed, &S.mu, &deadline);
    }
    pthread_mutex_unlock(&S.mu);
}

pm_job *pm_jobs_next(void)
{
    pthread_mutex_lock(&S.mu);
    while (!S.shutdown && S.queue.len == 0) {
        /* idle: apply --keep-days once a minute even when no job finishes */
        struct timespec t;
        deadline_after(&t, 60.0);
        if (pthread_cond_timedwait(&S.work, &S.mu, &t) == ETIMEDOUT) {
            pthread_mutex_unlock(&S.mu);
            pm_jobs_retain();
            pthread_mutex_lock(&S.mu);
        }
    }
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
    j->refs++; /* the scheduler's */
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
    finished_add(j);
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

void pm_jobs_set_live(pm_job *j, struct pm_live *l)
{
    pthread_mutex_lock(&S.mu);
    j->live = l;
    pthread_mutex_unlock(&S.mu);
}

struct pm_live *pm_jobs_take_live(pm_job *j)
{
    pthread_mutex_lock(&S.mu);
    struct pm_live *l = j->live;
    j->live = NULL;
    pthread_mutex_unlock(&S.mu);
    return l;
}

struct pm_live *pm_jobs_get_live(pm_job *j)
{
    pthread_mutex_lock(&S.mu);
    struct pm_live *l = j->live;
    if (l)
        pm_live_ref(l);
    pthread_mutex_unlock(&S.mu);
    return l;
}
