/* render_internal.h — what the render driver's modules share (core/render*.c, and the plan
 * core/resolve.c makes): the per-pixel accumulators of a per-sample render, the pass description
 * the one pass loop hands each kind of integrator, and the modules' entry points. Private to
 * core/. */
#ifndef PM_RENDER_INTERNAL_H
#define PM_RENDER_INTERNAL_H

#include "pm_integrator.h"

/* What a render does, derived from its (read-only) settings and its integrator's kind before
 * the first pass (pm_render_plan_make, core/resolve.c). */
typedef struct {
    bool image;          /* whole-image passes (the integrator's pass ops), not per-sample tiles */
    bool adaptive;       /* per-pixel adaptive sampling (per-sample integrators) */
    bool budget;         /* a time budget with a deadline: no pass starts that would overrun it */
    bool shrinkable;     /* under the budget a pass's samples shrink to what the time left holds */
    bool cut;            /* under the budget a pass after the first stops part-way at the deadline */
    uint32_t spp_max;    /* samples per pixel at most (passes of a whole-image integrator) */
    int first_pass_spp;  /* samples per pixel of the first pass */
    int pass_spp;        /* of the later ones (adaptive: the step each open pixel takes) */
    int planned;         /* passes planned, or 0 when the stop criteria decide */
    float target_error;  /* > 0: stop once the estimated relative error is below it */
} pm_render_plan;

/* The plan of a render of job (resolved) with integrator it; job->deadline_ns decides whether
 * the time budget applies. */
void pm_render_plan_make(const pm_render_job *job, const pm_integrator_type *it, pm_render_plan *plan);

/* Per-pixel accumulators of a per-sample render (owned by the tile renderer). */
typedef struct {
    float *sum[PM_MAX_LAYERS]; /* per layer: sum of samples, width * height * 3 */
    float *odd;                /* beauty: sum of the odd-numbered samples (the second half-buffer) */
    float *lumsq;              /* sum of squared beauty luminance (adaptive sampling) */
    uint32_t *n;               /* samples taken */
    uint8_t *done;             /* adaptive: pixel converged */
} pm_accum;

int pm_accum_init(pm_accum *a, size_t npx, int nlayers, bool adaptive);
void pm_accum_free(pm_accum *a);

/* One pass of the loop: sample indices [s0, s1) of every pixel still open (adaptive pixels
 * choose their own end, capped by the plan's spp_max), and the time after which a pass that
 * can stop part-way leaves its pixels as they are (0: none). */
typedef struct {
    int index;
    uint32_t s0, s1;
    int64_t deadline_ns;
} pm_pass;

/* What the pass loop drives: a per-sample tile renderer or a whole-image integrator. */
typedef struct {
    void *self;
    /* Render one pass into the film. */
    pm_status (*run)(void *self, const pm_pass *p, pm_error *err);
    /* Optional: the error estimate of the image so far (false: none yet). */
    bool (*estimate)(void *self, double *rmse, double *relmse);
    /* Optional (adaptive sampling): mark converged pixels; returns the pixels still open. */
    size_t (*sweep)(void *self);
    /* Samples per pixel so far: the largest over pixels. */
    uint32_t (*max_spp)(void *self);
    /* Optional (a time budget, passes that cannot shrink): the seconds the next pass needs to
     * be worth starting, from the last pass's (without it: the last pass's). */
    double (*next_cost)(void *self, double last_pass_s);
    /* Progress tiles one pass counts (the tile renderer's tiles; 1 for a whole-image pass,
     * which the loop counts itself). */
    int64_t tiles_per_pass;
    bool counts_own_tiles;
} pm_pass_source;

/* The pass/stop/progress loop (render_loop.c): passes until the plan's samples are taken, the
 * adaptive sweep closes every pixel, the estimated error meets stop.target_error, the time
 * budget ends, or the job is cancelled; records stats (passes, stop_reason, estimates, the
 * curve) and progress. Returns PM_OK also when cancelled (the caller checks). */
pm_status pm_render_passes(pm_render_job *job, const pm_render_plan *plan, const pm_pass_source *src, pm_error *err);
/* The loop's start: the RENDERING phase with the planned passes and tiles, and the stats'
 * stop reason and estimates reset. */
void pm_render_progress_start(pm_render_job *job, const pm_render_plan *plan, int64_t ntiles);

/* The per-sample tile renderer (render_tiles.c). */
typedef struct pm_tiles pm_tiles;
pm_status pm_tiles_new(pm_render_ctx *rc, const pm_integrator_type *it, const pm_render_plan *plan, int it_layers,
                       int spp_layer, uint64_t *nan_counts, uint64_t *neg_counts, pm_tiles **out, pm_error *err);
void pm_tiles_source(pm_tiles *t, pm_pass_source *src);
/* Samples taken in total and the largest per-pixel count. */
void pm_tiles_counts(const pm_tiles *t, uint64_t *total, uint32_t *max);
void pm_tiles_free(pm_tiles *t);
#define PM_COUNTER_PAD 8 /* uint64 slots per thread counter: one cache line */

/* Adaptive sampling (render_adaptive.c): after a pass, mark the pixels whose standard error is small
 * enough; returns the pixels still open. Per-pixel work on the pool, deterministic. */
size_t pm_adaptive_sweep(pm_pool *pool, const pm_film *f, pm_accum *a, const pm_render_settings *rs, uint32_t spp_max);

/* The error of the image estimated from its two half-buffers (render_estimate.c); false with
 * fewer than 2 samples. Per-pixel work on the pool, deterministic for any thread count. */
bool pm_estimate_error(pm_pool *pool, const pm_film *f, const pm_accum *a, double *rmse, double *relmse);

/* The film's metadata from the finished render's stats and settings (render_meta.c). */
void pm_render_set_meta(pm_render_job *job);

#endif
