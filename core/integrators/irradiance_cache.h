/* irradiance_cache.h — Ward's irradiance cache (1988) with irradiance gradients (Ward &
 * Heckbert 1992, in the form of Křivánek & Gautron's course notes) for the indirect diffuse
 * term of final gathering. Records hold position, normal, irradiance, the harmonic-mean
 * distance of their gather rays (clamped to [min, max] in pixel footprints and scene size),
 * and rotational and translational gradients; a loose octree finds the records whose Ward
 * weight exceeds 1/a.
 *
 * Determinism: the cache is filled before rendering in levels of pixel strides (coarse to
 * fine). Within a level every candidate looks only at records of earlier levels, candidates
 * are computed in parallel, and new records are inserted after the level in pixel order. The
 * render then only reads the cache, so the image does not depend on thread count. Under a
 * deadline (a job's time budget) a level whose predicted time (4x the previous level's) does
 * not fit gets proportionally fewer rays per record (at least 16), and past a hard deadline
 * the fill stops refining (the first level always completes); then the cache, and the
 * image, depend on timing. */
#ifndef PM_IRRADIANCE_CACHE_H
#define PM_IRRADIANCE_CACHE_H

#include <stdatomic.h>
#include "pm_integrator.h"

typedef struct {
    float3 p, n;
    rgb e;
    float r;            /* validity scale R_i (the weight uses |x - x_i| / R_i) */
    float3 rgrad[3];    /* rotational gradient per colour channel */
    float3 tgrad[3];    /* translational gradient per colour channel */
} pm_ic_record;

typedef struct pm_irr_cache pm_irr_cache;

/* The irradiance at a point: gather rays give incident radiance per direction. */
typedef rgb (*pm_ic_radiance_fn)(const pm_render_ctx *rc, pm_thread_ctx *tc, pm_sampler *s, const pm_hit *from,
                                 float3 wi, float *dist);

typedef struct {
    float a;             /* Ward's error bound */
    int rays;            /* gather rays per record (M x N strata, M = sqrt(rays/π)) */
    float min_px, max_px;/* R clamp in pixel footprints */
    int stride;          /* coarsest pixel stride of the fill */
    bool gradients;
    int64_t deadline_ns; /* 0, or the pm_now_ns() time the fill should end by (records get fewer rays) */
    int64_t hard_deadline_ns; /* 0, or the time after which the fill stops refining */
} pm_ic_settings;

pm_irr_cache *pm_ic_new(float3 lo, float3 hi);
void pm_ic_free(pm_irr_cache *c);
size_t pm_ic_count(const pm_irr_cache *c);
/* The finest pixel stride the fill completed (the coarsest level always completes; under a
 * deadline the fill may stop before stride 1). */
int pm_ic_finest_stride(const pm_irr_cache *c);
/* The fewest gather rays a record got (ics->rays unless a deadline shrank the later levels). */
int pm_ic_min_rays(const pm_irr_cache *c);
/* Interpolate at (x, n); false when no record has weight > 1/a. */
bool pm_ic_lookup(const pm_irr_cache *c, float a, float3 x, float3 n, rgb *e);

/* Fill the cache for a render (levels of pixel strides), using radiance() for gather rays.
 * Returns PM_OK or PM_ERR_CANCELLED/NOMEM. */
pm_status pm_ic_fill(pm_irr_cache *c, const pm_render_ctx *rc, const pm_ic_settings *ics, pm_ic_radiance_fn radiance,
                     pm_thread_ctx *threads, const atomic_int *cancel, pm_error *err);
/* Compute a record at a hit (also used for cache misses during rendering). px_size is the
 * pixel footprint at the hit. */
void pm_ic_compute(const pm_render_ctx *rc, pm_thread_ctx *tc, const pm_ic_settings *ics, pm_ic_radiance_fn radiance,
                   pm_sampler *s, const pm_hit *hit, float3 n, float px_size, pm_ic_record *out);

/* Materials whose reflected radiance follows from irradiance alone (Lambertian). */
bool pm_ic_usable(const pm_material *m);

#endif
