/* pm_render.h — one render: settings, progress, statistics, and the driver that runs an
 * integrator over the film's tiles on the thread pool. This is the single entry point used by
 * the local CLI and the daemon alike. */
#ifndef PM_RENDER_H
#define PM_RENDER_H

#include <stdatomic.h>
#include <stdint.h>

#include "pm_camera.h"
#include "pm_error.h"
#include "pm_film.h"
#include "pm_params.h"
#include "pm_pool.h"
#include "pm_scene.h"

enum { PM_ENVELOPE_SPHERE = 0, PM_ENVELOPE_DISC = 1 };
enum { PM_ADAPTIVE_ABSOLUTE = 0, PM_ADAPTIVE_RELATIVE = 1 };
enum { PM_GIVEN_GLOBAL = 1, PM_GIVEN_CAUSTIC = 2, PM_GIVEN_MAX_EMITTED = 4 };
enum { PM_FILTER_NONE = 0, PM_FILTER_CONE = 1, PM_FILTER_GAUSS = 2, PM_FILTER_SIMPSON = 3 };

typedef struct {
    uint64_t global;          /* target number of stored global photons */
    uint64_t caustic;         /* target number of stored caustic photons */
    int estimate;             /* photons per global radiance estimate */
    int caustic_estimate;     /* photons per caustic estimate */
    float max_radius;         /* global lookup radius (< 0: chosen from the scene) */
    float caustic_max_radius; /* caustic lookup radius (< 0: chosen from the scene) */
    int envelope;             /* PM_ENVELOPE_* */
    int filter;               /* PM_FILTER_* */
    float cone_k;             /* cone filter constant k >= 1 */
    int max_depth;            /* safety bound on photon path length */
    uint64_t max_emitted;     /* safety bound on emitted photons */
    int irradiance_stride;    /* precomputed irradiance at every k-th global photon (0: off) */
    int sparse_support;       /* precomputed records with fewer than k photons: divide by the surface found around them */
    int shadow;               /* build shadow photons (Jensen & Christensen 1995) */
    uint64_t importons;       /* visual importance: importon paths traced from the camera (0: off) */
    int importon_depth;       /* non-specular bounces an importon path is followed */
    int shadow_estimate;      /* photons looked at to decide a point's visibility of a light */
    int caustic_aim;          /* caustic photons emitted only toward the specular shapes (photon_aim.c) */
    int importon_aim;         /* with importons: global photons emitted half toward them (photon_aim.c) */
    /* Progressive photonmap (core/integrators/photonmap_progressive.c): PM_PROGRESSIVE_*;
     * pm_render_resolve turns AUTO into ON or OFF. */
    int progressive;
    float progressive_alpha;  /* radius reduction α of Knaus & Zwicker 2011, in (0, 1) */
    int progressive_gather_rays; /* final-gather rays per pixel and pass (0: automatic) */
    int progressive_estimate; /* photons defining a global estimate's first-pass radius (0: automatic) */
} pm_photon_settings;
enum { PM_PROGRESSIVE_AUTO = 0, PM_PROGRESSIVE_ON = 1, PM_PROGRESSIVE_OFF = 2 };

typedef struct {
    char integrator[32];
    int spp;
    uint64_t seed;
    int max_depth;
    int rr_depth;         /* path depth after which Russian roulette starts */
    int shadow_rays;      /* shadow rays per area light at each shading point (direct, photonmap) */
    int threads;          /* 0: all cores */
    int tile_size;
    pm_photon_settings photons;
    /* Photon counts chosen from the scene (photons_auto, set by proto) unless given
     * (photons_given: PM_GIVEN_* bits). C callers leave both zero and get what they set. */
    int photons_auto;
    unsigned photons_given;
    int fg_rays;          /* final-gather rays per shading point */
    int fg_precomputed;   /* final-gather rays read precomputed irradiance where they can */
    int fg_guided;        /* photon-guided importance sampling of the gather rays (Jensen 1995) */
    int fg_guide_photons; /* photons in the guiding histogram */
    float fg_guide_mix;   /* fraction of the cosine density in the mixture */
    struct {
        int enabled;      /* irradiance cache for the indirect term on Lambertian surfaces */
        float a;          /* Ward's error bound */
        int rays;         /* gather rays per record */
        float min_px, max_px; /* validity radius clamp, in pixels */
        int stride;       /* coarsest pixel stride of the fill */
        int gradients;
    } ic;
    struct {
        uint64_t photons_per_pass; /* photons emitted per SPPM pass */
        float alpha;               /* radius reduction (Hachisuka & Jensen 2009) */
        float initial_radius;      /* < 0: chosen from the scene */
        /* Internal, not a parameter: no row in render_params.c, so JSON and --set refuse it
         * ("unknown key"), the keys do not hash it and the docs do not list it; a job always
         * has 0 (pm_render_settings_default). Non-zero: every visible point gathers in the
         * whole disc, without the wall-cut region (sppm.c) and its rays. Set only by the auto
         * integrator's sppm pilot (auto_pilot.c): the pilot's ray cap has no room for the
         * regions' rays, so it reads sppm's bias beside walls as it was without them
         * (pessimistic) and auto_predict.c charges the job's passes with the regions' ray
         * bound. Checked in test_sppm_walls.c (no region rays, the lower reading). */
        int no_region;
    } sppm;
    struct {
        int enabled;      /* per-pixel adaptive sampling */
        int min_spp;      /* samples before a pixel may stop */
        int step;         /* samples added per pass to unconverged pixels */
        float threshold;  /* see metric */
        int metric;       /* PM_ADAPTIVE_ABSOLUTE or PM_ADAPTIVE_RELATIVE */
    } adaptive;
    struct {
        float max_seconds;  /* > 0: render in passes until this much render time is used */
        float target_error; /* > 0: stop once the estimated relative error is below this */
        int pass_spp;       /* samples per pixel per pass (0: automatic) */
        int max_spp;        /* cap on samples per pixel when a stop criterion is given */
    } stop;
    /* region of the full image to render; x1 <= 0 means the whole image */
    int region_x0, region_y0, region_x1, region_y1;
    /* or band split_index of split_count (0: off); see pm_render_region */
    int split_index, split_count;
} pm_render_settings;

/* The render settings table (names may be dotted: "photons.global"). */
const pm_param *pm_render_params(void);
void pm_render_settings_default(pm_render_settings *rs);

/* The part of the W x H image a render covers, [x0, x1) x [y0, y1): render.region.* when set
 * (x1/y1 = 0: to the edge), else band split_index of split_count (horizontal bands of whole
 * tile rows, of single pixel rows when there are more bands than tile rows), else the whole
 * image. Errors name the field (render.region.*, render.split.*). */
pm_status pm_render_region(const pm_render_settings *rs, int W, int H, int *x0, int *y0, int *x1, int *y1, pm_error *err);

/* Phases a render goes through (reported in progress). */
typedef enum { PM_PHASE_QUEUED = 0, PM_PHASE_PHOTONS, PM_PHASE_PREPROCESS, PM_PHASE_RENDERING, PM_PHASE_WRITING, PM_PHASE_DONE } pm_phase;
const char *pm_phase_name(pm_phase p);

/* Written by the render, read by anyone (e.g. an HTTP thread) at any time. */
typedef struct {
    atomic_int cancel;          /* set non-zero to stop the render */
    atomic_int phase;           /* pm_phase */
    atomic_llong tiles_done, tiles_total;
    atomic_llong photons_stored, photons_target;
    atomic_llong phase_start_ns;
    atomic_int passes_done;       /* progressive passes finished */
    atomic_int passes_total;      /* planned passes (0 when a time budget decides) */
    _Atomic double est_error;     /* estimated relative error (sqrt of relMSE) after the last pass, or -1 */
    _Atomic double budget_s;      /* the rendering phase's part of a time budget, if any (for progress fractions) */
    unsigned char *tile_done_map; /* optional: tiles_total bytes, set to 1 when a tile finishes */
    /* optional: called (on the render's threads) after every phase change, so a waiter can be
     * woken instead of polling the phase; set before the render starts */
    void (*on_phase)(void *ctx);
    void *on_phase_ctx;
} pm_progress;

/* Stores the phase, then calls progress->on_phase. */
static inline void pm_progress_set_phase(pm_progress *p, int phase)
{
    atomic_store(&p->phase, phase);
    if (p->on_phase) p->on_phase(p->on_phase_ctx);
}

/* Decisions a job keeps: auto's (up to ~15) and then the chosen method's own (~10-15). When
 * they run out, the last one kept says how many were not (pm_stats_decide). */
enum { PM_MAX_DECISIONS = 40, PM_MAX_CURVE = 512 };

/* One point of the run-time-against-error curve (after each pass). */
typedef struct {
    double t;           /* seconds since the render started (including photons, preprocessing) */
    int spp;            /* samples per pixel so far (the maximum over pixels with adaptive sampling) */
    double est_rmse;    /* estimated from the two independent half-buffers */
    double est_relmse;
    double rmse, relmse;/* against the reference, when the job has one (else -1) */
} pm_curve_point;

typedef struct {
    double photons_s, preprocess_s, render_s, total_s;
    uint64_t nan_samples;         /* NaN/Inf samples discarded */
    uint64_t negative_samples;    /* samples with a negative channel discarded */
    pm_ray_counts rays;
    uint64_t samples;
    uint64_t photons_emitted, photons_global, photons_caustic;
    float global_radius, caustic_radius; /* the radii used */
    int ndecisions;
    int decisions_dropped;         /* decisions past PM_MAX_DECISIONS (the last kept says so) */
    char decisions[PM_MAX_DECISIONS][160];  /* "skipped caustic map: no specular surface" */
    int passes;
    int spp_done;                  /* samples per pixel taken (max over pixels) */
    double mean_spp;               /* mean over pixels */
    double est_rmse, est_relmse;   /* final error estimate (-1 if fewer than 2 samples per pixel) */
    const char *stop_reason;       /* "spp", "max_seconds", "target_error", "adaptive" */
    int ncurve;
    pm_curve_point curve[PM_MAX_CURVE];
} pm_render_stats;

void pm_stats_decide(pm_render_stats *st, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

struct pm_photon_maps; /* core/photon/: immutable, shareable between renders of one scene */
/* Free maps built by a render (NULL is fine); their memory footprint in bytes. */
void pm_photon_maps_free(struct pm_photon_maps *m);
size_t pm_photon_maps_bytes(const struct pm_photon_maps *m);

typedef struct pm_render_job_s {
    const pm_scene *scene;
    pm_render_settings settings;
    pm_pool *pool;
    pm_progress *progress;             /* optional */
    /* Photon maps: if non-NULL on entry they are used (a cache hit); otherwise an integrator
     * that needs them builds them and leaves them here for the caller to keep or free. */
    struct pm_photon_maps *maps;
    /* Optional reference image (same full size; its beauty layer is compared with the
     * render's after every pass and the curve recorded in stats). Borrowed. */
    const pm_film *reference;
    /* Filled by pm_render_run. The film is allocated before the RENDERING phase starts and
     * each pixel is written (with pm_film_store3) when a pass finishes it, so another thread
     * that saw the phase reach RENDERING may copy it for a preview with
     * pm_film_copy_layer_shared (unfinished pixels read as 0). */
    pm_film film;
    pm_render_stats stats;
    /* The job's clock: its time budget (render.stop.max_seconds) counts from start_ns (set by
     * the caller, e.g. when the daemon's scheduler picks the job; 0: pm_render_resolve sets
     * it). reserve_s: seconds the caller needs after pm_render_run returns (writing the
     * outputs), which the budget keeps free; 0: estimated from the image size. */
    int64_t start_ns;
    double reserve_s;
    /* CLOCK_THREAD_CPUTIME_ID of the calling thread at start_ns (0 for a thread that began
     * then, e.g. a CLI's main thread): with reserve_s = 0 the estimate is scaled by how much
     * slower than its CPU time the job's start ran (a loaded machine). */
    int64_t start_cpu_ns;
    /* With maps on entry: who built them ("job 1a2b..."), for the reuse decision. Borrowed. */
    const char *maps_origin;
    /* Set by pm_render_resolve. Deadlines are pm_now_ns() times, 0 without a budget:
     * photons and preprocessing should end by prep_deadline_ns, the render by deadline_ns. */
    bool resolved;
    int64_t prep_deadline_ns, deadline_ns;
    /* Optional: called on the render thread after every point appended to stats.curve (the
     * curve itself is private to the render thread while it runs: copy it here to publish). */
    void (*on_pass)(void *ctx, const struct pm_render_job_s *job);
    void *on_pass_ctx;
    /* Non-zero: a failed or cancelled run leaves the film allocated (the caller frees it), for
     * callers whose other threads may still be reading it. */
    int keep_film;
} pm_render_job;

/* The share of a time budget that photon tracing and preprocessing may use (the photon
 * counts are chosen to need at most PM_BUDGET_PHOTON_SHARE of it). */
#define PM_BUDGET_PREP_SHARE 0.30
#define PM_BUDGET_PHOTON_SHARE 0.20

/* Resolves everything the job leaves automatic into plain settings, so that job->settings
 * then names exactly what the render does: photon counts from the image size (when
 * photons_auto), photons.max_emitted, the lookup radii (from the scene's area and the map
 * sizes a short deterministic pilot trace predicts; left automatic with importons, whose
 * radii depend on the importons), and under a time budget the photon counts that fit
 * PM_BUDGET_PHOTON_SHARE of it (measured from the pilot) and the deadlines. Every choice is
 * a decision in job->stats (kept by pm_render_run). Call it before keying the photon maps
 * (pm_proto_photon_key hashes the resolved settings); pm_render_run calls it if the caller
 * did not. Needs job->scene, settings and pool. Idempotent. */
pm_status pm_render_resolve(pm_render_job *job, pm_error *err);

/* The `auto` integrator's choice (core/integrators/auto.c): a short deterministic pilot of
 * path, photonmap and sppm predicts each one's error for the job; the lowest wins, replaces
 * settings.integrator and is explained in job->stats decisions. pm_render_resolve calls it. */
pm_status pm_auto_choose(pm_render_job *job, pm_error *err);

/* The automatic photon counts of a width x height image (before any budget halves them). */
void pm_render_auto_photons(int width, int height, uint64_t *global, uint64_t *caustic);

/* True if the job has a time budget and, starting now, work taking `cost_s` seconds would
 * end after its render deadline. */
bool pm_render_over_budget(const pm_render_job *job, double cost_s);

/* Integrators that use (cacheable) photon maps: the uses_photon_maps trait of the registry
 * (core/integrators/registry.c); false for an unknown name. */
bool pm_integrator_uses_photon_maps(const char *name);

/* Does the job read photon maps it may take from a cache or a maps file (job->maps)? True for
 * the photon-map integrators except progressive photonmap (photons.progressive resolved on),
 * which traces new maps every pass and never keeps them. Call after pm_render_resolve. */
bool pm_render_uses_cached_maps(const pm_render_settings *rs);

/* Append a point to the job's error curve (comparing the film with job->reference when
 * set). For integrators that drive their own passes. */
void pm_render_record_pass(pm_render_job *job, double t, int spp, double est_rmse, double est_relmse);

/* Builds the photon maps the job's integrator would build (after pm_render_resolve), into
 * job->maps, without rendering: for `photon photons` (a farm's one photon pass). Leaves
 * job->maps NULL when the integrator uses no cacheable maps or the scene needs none. */
pm_status pm_render_build_photon_maps(pm_render_job *job, pm_error *err);

/* Runs the whole render. Returns PM_OK, PM_ERR_CANCELLED, or an error. The film is allocated
 * by this call (free with pm_film_free) and carries metadata. */
pm_status pm_render_run(pm_render_job *job, pm_error *err);

/* Names of the registered integrators (NULL-terminated) and their component layers. */
const char *const *pm_integrator_names(void);
bool pm_integrator_exists(const char *name);

static inline int64_t pm_now_ns(void);
#include <time.h>
static inline int64_t pm_now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000LL + ts.tv_nsec;
}

#endif
