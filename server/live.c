/* live.c — the running render's shared state (see live.h): reference count, published error
 * curve, preview cache.
 *
 * Locking: the curve copy is guarded by the jobs lock (pm_jobs_lock), taken by the on_pass hook
 * for a memcpy only. The preview cache has its own mutex, held for pointer swaps only, never
 * while a film is copied or a PNG encoded, and never taken under the jobs lock. The film is read
 * with relaxed atomic loads (pm_film_copy_layer_shared) while the render stores into it. */
#include "live.h"

#include <pthread.h>
#include <stdlib.h>
#include <string.h>

#include "jobs.h"
#include "json_out.h"
#include "pm_image_io.h"

struct pm_live {
    atomic_int refs;
    pm_render_job *rj;
    const pm_progress *progress;
    /* published curve (jobs lock) */
    int ncurve;
    pm_curve_point curve[PM_MAX_CURVE];
    /* preview cache (mu) */
    pthread_mutex_t mu;
    pthread_cond_t cv;
    bool encoding;
    pm_png_buf *png;          /* last encoded preview, or NULL */
    int64_t png_ns;           /* when its encoding started */
    long long png_tiles;      /* progress when it was taken */
    int png_passes, png_phase;
    double encode_s;          /* how long the last encoding took */
};

void pm_png_buf_release(void *p)
{
    pm_png_buf *b = p;
    if (b && atomic_fetch_sub(&b->refs, 1) == 1) {
        free(b->data);
        free(b);
    }
}

/* render thread, after each pass: publish the curve */
static void on_pass(void *ctx, const pm_render_job *rj)
{
    pm_live *l = ctx;
    int n = rj->stats.ncurve < PM_MAX_CURVE ? rj->stats.ncurve : PM_MAX_CURVE;
    pm_jobs_lock();
    memcpy(l->curve, rj->stats.curve, (size_t)n * sizeof l->curve[0]);
    l->ncurve = n;
    pm_jobs_unlock();
}

pm_live *pm_live_new(pm_render_job *rj, const pm_progress *progress)
{
    pm_live *l = calloc(1, sizeof *l);
    if (!l)
        return NULL;
    atomic_init(&l->refs, 1);
    l->rj = rj;
    l->progress = progress;
    pthread_mutex_init(&l->mu, NULL);
    pthread_cond_init(&l->cv, NULL);
    rj->on_pass = on_pass;
    rj->on_pass_ctx = l;
    rj->keep_film = 1; /* a failed render's film stays until the last reference */
    return l;
}

void pm_live_ref(pm_live *l) { atomic_fetch_add(&l->refs, 1); }

void pm_live_unref(pm_live *l)
{
    if (!l || atomic_fetch_sub(&l->refs, 1) != 1)
        return;
    pm_film_free(&l->rj->film);
    free(l->rj);
    pm_png_buf_release(l->png);
    pthread_mutex_destroy(&l->mu);
    pthread_cond_destroy(&l->cv);
    free(l);
}

json_t *pm_live_curve_json(const pm_live *l) { return pm_json_curve(l->curve, l->ncurve); }

/* Copies the beauty layer (relaxed loads) and encodes it. No lock held. */
static pm_status encode(const pm_film *f, pm_png_buf **out, pm_error *err)
{
    pm_film snap;
    const char *names[1] = {"beauty"};
    pm_status s = pm_film_init(&snap, f->full_width, f->full_height, f->x0, f->y0, f->width, f->height, names, 1, err);
    if (s != PM_OK)
        return s;
    pm_film_copy_layer_shared(f, 0, snap.layers[0]);
    unsigned char *png = NULL;
    size_t len = 0;
    s = pm_png_encode(&snap, 0, 0.0f, &png, &len, err);
    pm_film_free(&snap);
    if (s != PM_OK)
        return s;
    pm_png_buf *b = malloc(sizeof *b);
    if (!b) {
        free(png);
        return pm_error_set(err, PM_ERR_NOMEM, NULL, "out of memory");
    }
    atomic_init(&b->refs, 1);
    b->data = png;
    b->len = len;
    *out = b;
    return PM_OK;
}

pm_status pm_live_preview(pm_live *l, pm_png_buf **out, pm_error *err)
{
    *out = NULL;
    /* the film's header and buffers were set up before the phase reached RENDERING */
    int phase = atomic_load(&l->progress->phase);
    if (phase < PM_PHASE_RENDERING || !l->rj->film.layers[0])
        return pm_error_set(err, PM_ERR_NOT_FOUND, NULL,
                            "no film to preview (the render phase has not started, or the job ended)");
    long long tiles = atomic_load(&l->progress->tiles_done);
    int passes = atomic_load(&l->progress->passes_done);
    pthread_mutex_lock(&l->mu);
    for (;;) {
        int64_t now = pm_now_ns();
        if (l->png) {
            double interval = l->encode_s * PM_PREVIEW_DUTY;
            if (interval < PM_PREVIEW_MIN_S)
                interval = PM_PREVIEW_MIN_S;
            bool same = l->png_tiles == tiles && l->png_passes == passes && l->png_phase == phase;
            bool recent = (double)(now - l->png_ns) * 1e-9 < interval;
            if (same || recent || l->encoding) {
                /* fresh enough, or another request is encoding: the last one, at once */
                atomic_fetch_add(&l->png->refs, 1);
                *out = l->png;
                pthread_mutex_unlock(&l->mu);
                return PM_OK;
            }
        } else if (l->encoding) {
            /* the first preview is being encoded: wait for it */
            pthread_cond_wait(&l->cv, &l->mu);
            continue;
        }
        break;
    }
    l->encoding = true;
    pthread_mutex_unlock(&l->mu);

    int64_t t0 = pm_now_ns();
    pm_png_buf *b = NULL;
    pm_status s = encode(&l->rj->film, &b, err);
    double took = (double)(pm_now_ns() - t0) * 1e-9;

    pthread_mutex_lock(&l->mu);
    l->encoding = false;
    if (s == PM_OK) {
        pm_png_buf_release(l->png);
        l->png = b;
        l->png_ns = t0;
        l->png_tiles = tiles;
        l->png_passes = passes;
        l->png_phase = phase;
        l->encode_s = took;
        atomic_fetch_add(&b->refs, 1);
        *out = b;
    }
    pthread_cond_broadcast(&l->cv);
    pthread_mutex_unlock(&l->mu);
    return s;
}
