/* pm_integrator.h — the interface every integrator implements (core/integrators/ files) and the
 * context the render driver hands it. An integrator estimates the radiance arriving along a
 * camera ray, split into its component layers (out[0] is beauty; out[1..] the components named
 * in `layers`, which must sum to beauty when the integrator says so).
 *
 * Adding an integrator is one file defining a pm_integrator_type and one line in
 * core/integrators/registry.c (docs/EXTENDING.md). */
#ifndef PM_INTEGRATOR_H
#define PM_INTEGRATOR_H

#include "pm_light.h"
#include "pm_pool.h"
#include "pm_render.h"
#include "pm_rng.h"
#include "pm_scene.h"

/* Per-thread state: counters summed after the render (no atomics on the hot path). Written on
 * every ray, so each thread's lies on its own cache line (allocated with pm_alloc_lines). */
typedef struct {
    _Alignas(PM_CACHE_LINE) pm_ray_counts rays;
    int index;       /* 0 .. pool size - 1: indexes per-thread scratch an integrator keeps */
} pm_thread_ctx;
_Static_assert(sizeof(pm_thread_ctx) % PM_CACHE_LINE == 0, "pm_thread_ctx must fill whole cache lines");

typedef struct pm_render_ctx {
    const pm_scene *scene;
    const pm_camera *camera;
    const pm_render_settings *settings;
    pm_render_job *job;             /* for stats/decisions during prepare */
    pm_pool *pool;
    pm_thread_ctx *threads;         /* one per pool thread (prepare may trace rays too) */
    void *data;                     /* the integrator's own prepared state */
    /* Optional visibility oracle for next-event estimation: 1 the light is visible from the
     * hit, 0 it is not, -1 unknown (cast shadow rays). Set by integrators with shadow photons. */
    int (*visibility)(const struct pm_render_ctx *rc, pm_thread_ctx *tc, const pm_hit *hit, float3 n, int light);
    unsigned scene_flags;           /* union of material lobe flags present in the scene */
} pm_render_ctx;

/* How an integrator produces the image. */
typedef enum {
    PM_INTEGRATOR_PER_SAMPLE,   /* li() estimates one camera ray; the render driver runs the passes */
    PM_INTEGRATOR_WHOLE_IMAGE,  /* its passes render the whole film (e.g. SPPM's eye and photon passes) */
} pm_integrator_kind;

/* One integrator: its traits (read by the render driver, the server, the CLI and the docs, so
 * nothing outside this struct decides by the integrator's name) and its operations. */
typedef struct pm_integrator_type {
    const char *name;           /* the job's render.integrator */
    const char *doc;            /* one line: `photon integrators`, scene.md's integrator table */
    const char *const *layers;  /* NULL-terminated component layer names (not incl. beauty); NULL: beauty only */
    pm_integrator_kind kind;    /* PER_SAMPLE: li is used; WHOLE_IMAGE: passes */
    /* Builds the cacheable global and caustic photon maps of core/photon (keyed by the maps key,
     * cached by the daemon, written by `photon photons`, read by --maps). */
    bool uses_photon_maps;
    pm_status (*prepare)(pm_render_ctx *rc, pm_error *err); /* optional */
    void (*li)(const pm_render_ctx *rc, pm_thread_ctx *tc, pm_sampler *s, float3 o, float3 d, rgb *out);
    void (*cleanup)(pm_render_ctx *rc);                   /* optional */
    /* WHOLE_IMAGE integrators render the film themselves by their `passes` (e.g. SPPM's eye
     * and photon passes, progressive photonmap's new maps per pass), run by the driver's one
     * pass loop like the tiles of a per-sample one. li is then unused. */
    const struct pm_image_passes *passes;
} pm_integrator_type;

/* The passes of a whole-image integrator. The driver's one pass loop (core/render_loop.c)
 * runs them as it runs the tiles of a per-sample one: render.spp passes (stop.max_spp with a
 * stop criterion; a time budget ends them before a pass that would overrun it), with the progress,
 * the statistics (passes, spp_done = passes, samples, the curve, stop_reason) and
 * cancellation handled there. Without `estimate` stop.target_error does not apply. State
 * lives in rc->data and is freed by the type's cleanup. */
typedef struct pm_image_passes {
    /* Optional: once, with the film allocated, before the first pass. */
    pm_status (*begin)(pm_render_ctx *rc, pm_film *film, pm_error *err);
    /* Pass `pass` (0-based): leaves the film holding the estimate after pass + 1 passes.
     * deadline_ns is 0, or (`cut` passes under a time budget, after the first) the time after
     * which the pass leaves its remaining pixels as they are. */
    pm_status (*pass)(pm_render_ctx *rc, pm_film *film, int pass, int64_t deadline_ns, pm_error *err);
    /* Optional: the error of the image so far (false: none yet); stop.target_error then applies. */
    bool (*estimate)(pm_render_ctx *rc, double *rmse, double *relmse);
    /* Optional: under a time budget, the seconds the next pass needs to be worth starting
     * (without it: the last pass's time). */
    double (*next_cost)(pm_render_ctx *rc, double last_pass_s);
    /* Optional: once after the last pass of a render that did not fail: final statistics
     * (the driver has set spp_done, mean_spp and samples as if every pass covered every pixel). */
    void (*end)(pm_render_ctx *rc, pm_film *film);
    /* A pass after the first may stop part-way at the budget's deadline (pixels then hold
     * different numbers of passes: with adaptive.enabled the film gets an "spp" layer of them). */
    bool cut;
} pm_image_passes;

const pm_integrator_type *pm_integrator_find(const char *name);
/* The registered integrators, NULL-terminated, in the order `photon integrators` lists them. */
const pm_integrator_type *const *pm_integrator_all(void);
/* The type that renders a job of integrator `it` with these (resolved) settings: `it`, or
 * the progressive photonmap when photons.progressive is on (photonmap_progressive.c). */
const pm_integrator_type *pm_integrator_variant(const pm_integrator_type *it, const pm_render_settings *rs);

/* ---- Shared helpers for integrators (core/integrators/common.c) ---- */

/* Shading frame at a hit for a given outgoing world direction: flips the frame for two-sided
 * non-transmissive materials so wo is on the +z side. */
typedef struct {
    pm_frame frame;
    float3 wo_local;
    pm_shading_ctx sctx;
    bool flipped;
} pm_shade;
void pm_shade_init(pm_shade *sh, const pm_hit *hit, float3 wo_world);

/* Next-event estimation at a hit: sample one light by power (nshadow times for area lights,
 * once for delta lights), with MIS against BSDF sampling when mis is true. Returns reflected
 * radiance toward wo. */
rgb pm_estimate_direct(const pm_render_ctx *rc, pm_thread_ctx *tc, pm_sampler *s, const pm_hit *hit,
                       const pm_shade *sh, int nshadow, bool mis);
/* One vertex of a camera path (k: 1-based, 1 the primary ray): counts the ray, intersects it
 * and adds beta times the radiance it sees (the environment when it escapes, the emission at
 * the hit) to out[0] and out[layer]. Returns false when the ray escaped. */
bool pm_camera_vertex(const pm_render_ctx *rc, pm_thread_ctx *tc, int k, float3 o, float3 d, rgb beta, int layer,
                      pm_hit *hit, rgb *out);
/* Emitted radiance seen at hit from direction -d (d is the ray direction). */
rgb pm_hit_emission(const pm_scene *scene, const pm_hit *hit, float3 d);
/* Density with which pm_estimate_direct would have sampled direction wi from p toward the
 * point on_light of light `light` (solid angle), for MIS of BSDF-sampled hits on lights. */
float pm_direct_light_pdf(const pm_scene *scene, int light, float3 p, float3 wi, const pm_hit *on_light);

/* Radiance of the environment light seen along a ray of direction d that escapes the scene
 * (zero without one), and the density with which pm_estimate_direct samples that direction
 * from p (for MIS of BSDF-sampled rays that escape). */
rgb pm_escaped_radiance(const pm_scene *scene, float3 d);
float pm_escaped_light_pdf(const pm_scene *scene, float3 p, float3 d);
/* Record the environment light's decisions (its sampling, or that it cannot reach the inside);
 * pm_note_light_decisions includes them. */
void pm_note_env_decisions(pm_render_ctx *rc);
/* Russian roulette on the path throughput, after rr_depth bounces (k: the vertex just
 * scattered, 1-based): survive with q = min(PM_RR_MAX_SURVIVAL, max channel of beta) and divide
 * beta by q (unbiased). Survival equal to the throughput keeps the variance finite for any albedo
 * < 1 (E[X^2] grows by albedo^2 / q per bounce); the 0.99 cap ends lossless chains (perfect mirrors,
 * glass, albedo 1) after ~100 bounces on average, so max_depth is only a safety net. Returns
 * false when the path ends. */
#define PM_RR_MAX_SURVIVAL 0.99f
bool pm_russian_roulette(const pm_render_settings *rs, int k, pm_sampler *s, rgb *beta);

/* Record the light-sampling decisions every integrator shares (one shadow ray per delta
 * light; every light sampled at each point, or one picked by power). */
void pm_note_light_decisions(pm_render_ctx *rc);

/* Scenes with at most this many lights sample every light at every shading point. */
#define PM_LIGHT_LOOP_MAX 8

/* Component layers shared by the integrators (classified by the eye path; see docs):
 * direct = E L + E N L; caustic = E N S+ L; indirect = E N S* N ... L; specular = E S+ ...
 * where N is a non-delta scattering event and S a delta (specular) one. */
enum { PM_LAYER_BEAUTY = 0, PM_LAYER_DIRECT = 1, PM_LAYER_SPECULAR = 2, PM_LAYER_CAUSTIC = 3, PM_LAYER_INDIRECT = 4 };
extern const char *const pm_component_layers[]; /* {"direct","specular","caustic","indirect",NULL} */

#endif
