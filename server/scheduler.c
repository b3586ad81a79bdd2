/* scheduler.c — runs jobs one at a time: spec -> scene -> (cached) photon maps -> pm_render_run
 * on the shared pool -> result files -> final state. Owns the render thread pool, created on
 * this thread after lowering its priority (--nice), so render threads inherit the lower
 * priority and HTTP threads stay responsive while every core renders. */
#include "scheduler.h"

#include <limits.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <unistd.h>

#include "cache.h"
#include "config.h"
#include "diskcache.h"
#include "peers.h"
#include "jobs.h"
#include "live.h"
#include "log.h"
#include "metrics.h"
#include "pm_image_io.h"
#include "pm_light.h"
#include "pm_proto.h"
#include "spec.h"

static pthread_t thread;
static pm_pool *pool;
static bool started;

static pm_status load_spec(pm_job *j, pm_spec *sp, pm_error *err)
{
    char path[PATH_MAX];
    pm_job_path(j, "spec.json", path, sizeof path);
    json_error_t jerr;
    json_t *root = json_load_file(path, 0, &jerr);
    if (!root)
        return pm_error_set(err, PM_ERR_IO, NULL, "cannot read the job's spec %s: %s", path, jerr.text);
    char bdir[PATH_MAX];
    struct stat sb;
    pm_job_path(j, "bundle", bdir, sizeof bdir);
    bool bundled = stat(bdir, &sb) == 0 && S_ISDIR(sb.st_mode);
    pm_status s = pm_spec_resolve_in(root, bundled ? bdir : NULL, sp, err);
    json_decref(root);
    return s;
}

static int scene_w(const pm_scene *s)
{
    int w, h;
    pm_scene_image_size(s, &w, &h);
    return w;
}
static int scene_h(const pm_scene *s)
{
    int w, h;
    pm_scene_image_size(s, &w, &h);
    return h;
}

static pm_status write_outputs(pm_job *j, pm_render_job *rj, pm_error *err)
{
    char path[PATH_MAX];
    pm_status s = PM_OK;
    if (j->outputs & PM_OUT_EXR) {
        pm_job_path(j, "result.exr", path, sizeof path);
        s = pm_exr_write(path, &rj->film, 0, err);
    }
    if (s == PM_OK && (j->outputs & PM_OUT_PNG)) {
        pm_job_path(j, "result.png", path, sizeof path);
        s = pm_png_write(path, &rj->film, 0, 0.0f, err);
    }
    return s;
}

/* Seconds per pixel the last job took to write its outputs and clean up (0: none yet): the
 * next budgeted job keeps that much time free (a calibrated estimate that follows the
 * machine's load). Only the scheduler thread touches it. */
static double write_s_per_px;

static void run_job(pm_job *j)
{
    /* The job's clock starts here, when the scheduler takes it (queue wait is not part of its
     * time budget; loading the scene, photons, preprocessing, rendering and writing are). */
    int64_t t_job = pm_now_ns();
    struct timespec cpu0;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &cpu0);
    pm_error err;
    memset(&err, 0, sizeof err);
    pm_spec sp;
    pm_scene *scene = NULL;
    pm_cache_ref *ref = NULL;
    char *decisions = NULL; /* of a job that traced new maps, for their file */
    pm_maps_source source = PM_MAPS_NONE;
    pm_render_job *rj = NULL;
    pm_live *live = NULL; /* owns rj once made */
    pm_film ref_film;
    memset(&ref_film, 0, sizeof ref_film);
    bool have_ref = false;
    pm_status st = load_spec(j, &sp, &err);
    if (st != PM_OK)
        goto end;
    char key[PM_PROTO_MAPS_KEY_LEN], pk[65], vk[65], origin[96], disk_origin[192];
    st = pm_scene_build(&sp.desc, &scene, &err);
    char refname[sizeof sp.reference];
    snprintf(refname, sizeof refname, "%s", sp.reference);
    if (st != PM_OK) {
        pm_spec_free(&sp);
        goto end;
    }
    rj = calloc(1, sizeof *rj);
    if (rj && !(live = pm_live_new(rj, &j->progress))) {
        free(rj);
        rj = NULL;
    }
    if (!rj) {
        pm_spec_free(&sp);
        st = pm_error_set(&err, PM_ERR_NOMEM, NULL, "out of memory");
        goto end;
    }
    rj->scene = scene;
    rj->settings = sp.rs;
    rj->pool = pool;
    rj->progress = &j->progress;
    rj->start_ns = t_job;
    rj->start_cpu_ns = (int64_t)cpu0.tv_sec * 1000000000LL + cpu0.tv_nsec;
    double npx = (double)scene_w(scene) * (double)scene_h(scene);
    if (write_s_per_px > 0.0)
        rj->reserve_s = 0.02 + write_s_per_px * npx;
    /* Automatic photon settings (counts from the image size, max_emitted, radii, a budget's
     * share) become plain settings first, so the photon key names exactly the maps this job
     * would build: jobs that would build different maps never share them. */
    st = pm_render_resolve(rj, &err);
    if (st != PM_OK) {
        pm_spec_free(&sp);
        goto end;
    }
    pm_proto_photon_key(&sp.desc, &rj->settings, pk);
    pm_proto_view_key(&sp.desc, &rj->settings, vk);
    /* The maps depend on the resolved settings only, not on which photon integrator asks
     * (every one builds the maps the scene can use), so the key alone names them; plus the
     * closed-room verdict of an environment light (it then emits no photons), never the
     * camera itself. The same key names the maps on disk and in `photon photons` files. */
    pm_proto_maps_key(&sp.desc, &rj->settings, scene, key);
    pm_spec_free(&sp);
    snprintf(origin, sizeof origin, "job %s", j->id);
    /* A reference image: the render records its true error after every pass. */
    if (refname[0]) {
        char path[PATH_MAX];
        snprintf(path, sizeof path, "%s/%s.exr", pm_cfg.refs_dir, refname);
        st = pm_exr_read(path, &ref_film, &err);
        if (st == PM_OK && (ref_film.full_width != scene_w(scene) || ref_film.full_height != scene_h(scene)))
            st = pm_error_set(&err, PM_ERR_INVALID, "reference", "reference %s is %dx%d, the image is %dx%d", refname,
                              ref_film.full_width, ref_film.full_height, scene_w(scene), scene_h(scene));
        if (st != PM_OK)
            goto end;
        have_ref = true;
    }
    rj->reference = have_ref ? &ref_film : NULL;
    /* Progressive photonmap traces new maps every pass: nothing to look up or keep. */
    if (pm_render_uses_cached_maps(&rj->settings)) {
        ref = pm_cache_get(key);
        if (ref) {
            source = PM_MAPS_MEMORY;
        } else {
            /* not in memory: maybe on disk, from an earlier run of the daemon */
            struct pm_photon_maps *dm = pm_diskcache_load(key, disk_origin, sizeof disk_origin);
            if (dm && (ref = pm_cache_put(key, dm, disk_origin)))
                source = pm_diskcache_shared() ? PM_MAPS_SHARED : PM_MAPS_DISK;
            /* nor on disk: maybe another node of the farm built them (--peers) */
            void *raw = NULL;
            size_t raw_len = 0;
            if (!ref && pm_peers_enabled() &&
                (dm = pm_peers_fetch(key, disk_origin, sizeof disk_origin, &raw, &raw_len))) {
                if ((ref = pm_cache_put(key, dm, disk_origin))) {
                    source = PM_MAPS_PEER;
                    pm_diskcache_store_raw(key, raw, raw_len); /* this node serves and keeps them too */
                }
            }
            free(raw);
        }
        rj->maps = pm_cache_maps(ref);
        rj->maps_origin = pm_cache_origin(ref);
    }
    pm_jobs_lock();
    j->photon_cache = ref ? PM_CACHE_HIT : PM_CACHE_NONE;
    j->maps_source = source;
    pm_jobs_unlock();
    if (atomic_load(&j->progress.cancel)) {
        st = pm_error_set(&err, PM_ERR_CANCELLED, NULL, "cancelled before the render started");
        goto end;
    }
    atomic_store(&j->progress.phase_start_ns, pm_now_ns());
    pm_live_ref(live); /* the job's reference, dropped when it stops running */
    pm_jobs_set_live(j, live);
    pm_jobs_notify();

    st = pm_render_run(rj, &err);

    /* photon maps: cached ones stay with the cache; new ones go into it on success */
    pm_cache_use use = PM_CACHE_NONE;
    if (ref) {
        use = PM_CACHE_HIT;
        if (rj->maps != pm_cache_maps(ref))
            pm_photon_maps_free(rj->maps); /* the integrator built its own anyway */
    } else if (rj->maps) {
        use = PM_CACHE_MISS;
        source = PM_MAPS_TRACED;
        if (st == PM_OK) {
            ref = pm_cache_put(key, rj->maps, origin);
            size_t dl = 1;
            for (int i = 0; i < rj->stats.ndecisions; i++) dl += strlen(rj->stats.decisions[i]) + 1;
            if (ref && (decisions = malloc(dl))) {
                decisions[0] = 0;
                for (int i = 0; i < rj->stats.ndecisions; i++)
                    strcat(strcat(decisions, rj->stats.decisions[i]), "\n");
            }
        } else
            pm_photon_maps_free(rj->maps);
    }
    rj->maps = NULL;
    pm_jobs_lock();
    j->photon_cache = use;
    j->maps_source = source;
    j->stats = rj->stats;
    j->has_stats = true;
    pm_jobs_unlock();
    pm_metrics_job_finished(rj->stats.total_s > 0 ? rj->stats.total_s : rj->stats.photons_s + rj->stats.render_s,
                            use == PM_CACHE_HIT ? 0 : rj->stats.photons_emitted, st == PM_OK ? rj->stats.samples : 0);
    if (st == PM_OK) {
        pm_film_set_meta(&rj->film, "photon_key", "%s", pk);
        pm_film_set_meta(&rj->film, "view_key", "%s", vk);
        pm_film_set_meta(&rj->film, "photond_job", "%s", j->id);
        pm_progress_set_phase(&j->progress, PM_PHASE_WRITING);
        int64_t tw = pm_now_ns();
        st = write_outputs(j, rj, &err);
        if (st == PM_OK && rj->film.width > 0) { /* smoothed over jobs: one slow write moves it halfway */
            double w = (double)(pm_now_ns() - tw) * 1e-9 / ((double)rj->film.width * (double)rj->film.height);
            write_s_per_px = write_s_per_px > 0.0 ? 0.5 * (write_s_per_px + w) : w;
        }
        if (st == PM_OK)
            pm_progress_set_phase(&j->progress, PM_PHASE_DONE);
    }
end:
    pm_scene_free(scene);
    pm_film_free(&ref_film);
    bool shutting = pm_jobs_shutting_down();
    pm_jobs_lock();
    bool user_cancel = j->cancel_requested;
    pm_jobs_unlock();
    if (st == PM_OK)
        pm_jobs_finish(j, PM_JOB_DONE, NULL);
    else if (st == PM_ERR_CANCELLED && shutting && !user_cancel)
        pm_jobs_requeue_on_disk(j);
    else if (st == PM_ERR_CANCELLED)
        pm_jobs_finish(j, PM_JOB_CANCELLED, NULL);
    else
        pm_jobs_finish(j, PM_JOB_FAILED, &err);
    if (live) {
        /* previews may read the film until here (the job is already done, so one that asks now
         * gets result.png when there is one); the last of the references (this one, the job's,
         * those of previews being encoded) frees it */
        pm_live_unref(pm_jobs_take_live(j));
        pm_live_unref(live);
    }
    /* New maps go to the disk cache after the job is reported done (the write is not part of
     * its time); the next job waits for it, a shutdown too (the scheduler is joined). */
    if (decisions && ref)
        pm_diskcache_store(key, pm_cache_maps(ref), origin, decisions);
    free(decisions);
    pm_cache_release(ref);
}

static void *sched_main(void *arg)
{
    (void)arg;
    if (pm_cfg.nice > 0) {
        /* per-thread on Linux; the pool's threads inherit it from this thread */
        pid_t tid = (pid_t)syscall(SYS_gettid);
        if (setpriority(PRIO_PROCESS, (id_t)tid, pm_cfg.nice) != 0)
            pm_log("scheduler: cannot lower render priority (nice %d)", pm_cfg.nice);
    }
    pool = pm_pool_new(pm_cfg.threads);
    if (!pool) {
        pm_log("scheduler: cannot start the render thread pool; no job will run");
        return NULL;
    }
    pm_log("scheduler: %d render threads", pm_pool_size(pool));
    pm_job *j;
    while ((j = pm_jobs_next())) {
        run_job(j);
        pm_jobs_put(j);
        pm_jobs_retain();
    }
    pm_pool_free(pool);
    pool = NULL;
    return NULL;
}

pm_status pm_sched_start(pm_error *err)
{
    if (pthread_create(&thread, NULL, sched_main, NULL) != 0)
        return pm_error_set(err, PM_ERR_INTERNAL, NULL, "cannot start the scheduler thread");
    started = true;
    return PM_OK;
}

void pm_sched_join(void)
{
    if (started)
        pthread_join(thread, NULL);
    started = false;
}
