/* photon_common.h — what the photon-map integrators share: the scene analysis that decides
 * which maps are needed (and records why anything is skipped), building or reusing the maps,
 * per-thread k-NN scratch, and the radiance estimate at a hit with the hit's BSDF. */
#ifndef PM_PHOTON_COMMON_H
#define PM_PHOTON_COMMON_H

#include "../photon/pm_photon_trace.h"
#include "irradiance_cache.h"
#include "pm_integrator.h"

typedef struct {
    struct pm_photon_maps *maps;   /* borrowed from the job (job->maps) */
    pm_knn_scratch *scratch;       /* one per pool thread */
    int nscratch;
    bool use_global, use_caustic;
    pm_irr_cache *ic;              /* photonmap's irradiance cache, or NULL */
    pm_ic_settings ics;
    bool glossy;                   /* photonmap: some shape is glossy without a diffuse lobe (metal) */
    /* photonmap: diffuse final-gather hits, and those passed (too close: photonmap.c) */
    _Atomic uint64_t fg_hits, fg_close;
    /* the scene's small shapes for the estimates' region rays (pm_region_near.h): the maps'
     * (built with the irradiance records), else near_own, built here; NULL: all traced */
    const struct pm_scene_near_table *near;
    struct pm_scene_near_table *near_own;
} pm_pm_data;

/* A surface final gathering passes instead of reading the global map there: a glossy lobe and
 * no diffuse one (metal). The map's estimate at such a surface blurs a narrow lobe over photons
 * with other normals (and over the empty disc beside a thin part); light is sampled there and
 * the gather ray goes on by the BSDF (photonmap.c). */
static inline bool pm_pm_passes_glossy(const pm_material *m)
{
    unsigned f = pm_material_flags(m);
    return (f & PM_BSDF_GLOSSY) && !(f & PM_BSDF_DIFFUSE) && pm_material_gathers(m);
}

/* Which maps a scene's photon settings build (the same for every photon-map integrator, so
 * cached maps carry what any of them needs), and why (each out-pointer may be NULL). */
pm_photon_needs pm_pm_scene_needs(const pm_scene *scene, const pm_photon_settings *ps, bool *any_nondelta, bool *any_delta,
                                  bool *any_transmission, bool *black);

/* want_caustic: the integrator uses a separate caustic map. Builds the maps into
 * rc->job->maps unless the job already carries them (a cache hit). */
pm_status pm_pm_prepare(pm_render_ctx *rc, bool want_caustic, pm_error *err);
void pm_pm_cleanup(pm_render_ctx *rc);

/* Reflected radiance at hit toward wo from a photon map, with the hit's BSDF, within the region
 * of surface around the hit that its tangent-plane rays find (pm_photon_region.h: on this side
 * of walls; with PM_PM_SUPPORT also cut where the surface ends) for the global map
 * (photonmap-direct); the caustic map's estimate keeps the plain disc. */
#define PM_PM_SUPPORT false
rgb pm_pm_estimate(const pm_render_ctx *rc, pm_thread_ctx *tc, const pm_photon_map *map, int k, float radius,
                   const pm_hit *hit, const pm_shade *sh);
/* The same at a final-gather hit (where no precomputed irradiance serves): the region cut by
 * walls only (PM_REGION_SECTORS + 1 rays), not where the surface ends. */
rgb pm_pm_estimate_gather(const pm_render_ctx *rc, pm_thread_ctx *tc, const pm_photon_map *map, int k, float radius,
                          const pm_hit *hit, const pm_shade *sh);

/* Radiance toward wo at a diffuse hit from the nearest precomputed irradiance record whose
 * normal agrees (cos > 0.9) within the global radius; false if there is none. */
bool pm_pm_precomputed(const pm_render_ctx *rc, pm_thread_ctx *tc, const pm_hit *hit, const pm_shade *sh, rgb *out);

/* ---- progressive photonmap (photonmap_progressive.c) ---- */

/* Resolves photons.progressive (auto: on for photonmap with stop.max_seconds or
 * stop.target_error) into ON or OFF, with its decision; true when on. pm_render_resolve. */
bool pm_pm_progressive_decide(pm_render_job *job);
/* The automatic per-pass photon counts of a width x height image when progressive. */
void pm_pm_progressive_auto_photons(int width, int height, uint64_t *global, uint64_t *caustic);
/* The decision on how the caustic map's photons were emitted (aimed at the specular shapes
 * or not) and how many it stores per emitted photon against the unaimed stream. */
void pm_pm_note_aim(pm_render_stats *st, const struct pm_photon_maps *m, const pm_photon_settings *ps);
/* Final gathering passes a diffuse hit nearer its ray's last diffuse vertex than
 * PM_FG_PASS_RADII lookup radii (light sampled there, one more bounce), at most
 * PM_FG_CLOSE_DEPTH times per gather ray: photonmap.c says why. */
#define PM_FG_PASS_RADII 2.0f
#define PM_FG_CLOSE_DEPTH 2
/* The k nearest photons that set a progressive global estimate's first radius. */
int pm_pm_progressive_k(const pm_photon_settings *ps);
/* Final-gather rays per pixel and pass: photons.progressive_gather_rays, or the automatic 4. */
int pm_pm_progressive_gather_rays(const pm_photon_settings *ps);
/* The squared radius scale of 0-based pass i for alpha (s_0^2 = 1). */
double pm_pm_progressive_scale2(int pass, double alpha);

/* The camera samples a progressive pass spends per pixel on emission seen through delta
 * chains (eye_split.c says why and how N is chosen). Per pixel across passes: sums of the
 * emission samples and of the per-pass estimates without emission, the chains' rays, and
 * whether any sample met a delta vertex or emission (the pixels split from the next pass). */
typedef struct {
    size_t npx;
    double *sd, *sd2, *se, *se2; /* per pixel: Σ, Σ² of the rest (per pass) and of emission (per sample) */
    uint32_t *nd, *ne;           /* their counts */
    uint64_t *crays, *frays;     /* rays of the chains counted in ne, of the full samples counted in nd */
    uint8_t *flag;               /* met a delta vertex or emission: may be split */
    uint16_t *nx;                /* this pass's chains per pixel (0: sample 0 alone) */
    double *em[3], *emodd;       /* per pixel, layers beauty, direct, specular (emission lands in no other): Σ over passes
                                  * of each pass's mean emission (emodd: beauty, odd passes) */
    uint32_t *nem, *nemodd;      /* passes in em, emodd */
} pm_eye_split;
pm_status pm_eye_split_init(pm_eye_split *es, size_t npx, pm_error *err);
void pm_eye_split_free(pm_eye_split *es);
/* Extra camera chains for pixel px this pass (0: sample 0 alone), from its own earlier passes. */
int pm_eye_split_count(const pm_eye_split *es, size_t px);
/* One camera sample's emission (through its chain of chain_rays rays; chain: it met a delta vertex). */
void pm_eye_split_sample(pm_eye_split *es, size_t px, rgb emitted, int chain_rays, bool chain);
/* The pixel's per-pass estimate without emission, and the rays its full sample took. */
void pm_eye_split_pass(pm_eye_split *es, size_t px, rgb rest, uint64_t rays);
/* A pass's n emission samples of pixel px: their sums per layer (0..4; the caustic and indirect
 * layers hold no emission and are not kept), kept as the pass's mean (odd: an odd pass). */
void pm_eye_split_emit(pm_eye_split *es, size_t px, const rgb *sum, int n, bool odd);
/* The pixel's emission: the equal-weight mean of its passes' means (layer 0..4, channel 0..2)... */
double pm_eye_split_mean(const pm_eye_split *es, size_t px, int layer, int ch);
/* ... and its beauty over the even and the odd passes. */
void pm_eye_split_halves(const pm_eye_split *es, size_t px, int ch, double *even, double *odd);
/* After a pass: each pixel's n for the next pass from its own samples so far (eye_split.c);
 * returns the largest, *nsplit the pixels with n > 0 and *mean_n their mean n (may be NULL). */
int pm_eye_split_decide(pm_eye_split *es, int *nsplit, double *mean_n);

#endif
