/* photon_trace_internal.h — what the photon tracing files share (core/photon/photon_*.c):
 * the raw photon records a trace produces before they become a map, the per-batch buffers
 * and the round of batches traced in parallel. Private to core/photon/. */
#ifndef PM_PHOTON_TRACE_INTERNAL_H
#define PM_PHOTON_TRACE_INTERNAL_H

#include "pm_integrator.h"
#include "pm_light.h"
#include "pm_photon_trace.h"
#include "pm_scene_near.h"

/* Emitted photons per batch (one pool item). */
enum { PM_PHOTON_BATCH = 2048 };

typedef struct {
    float pos[3];
    rgb flux;
    float3 wi;
    float3 n;        /* surface normal on the side the photon arrived from */
    uint32_t flags;
    uint32_t light;  /* index of the emitting light */
    uint32_t emit;   /* emission index */
} raw_photon;

typedef struct {
    raw_photon *v;
    size_t n, cap;
} raw_vec;

typedef struct {
    raw_vec global, caustic, shadow;
    uint64_t traced, discarded;
    uint64_t caustic_seen;  /* unaimed stream: caustic photons among the global ones */
    double aim_flux;        /* aimed stream: the emitted photons' flux (mean of RGB, / light pmf) */
} batch_out;

/* photon_aim.c: caustic photons aimed at the specular shapes' bounding spheres. */
enum { PM_AIM_MAX_SPHERES = 32 };
typedef struct {
    int n;                          /* spheres (0: no specular shape) */
    int nshapes;                    /* specular shapes they bound */
    float3 c[PM_AIM_MAX_SPHERES];
    float r[PM_AIM_MAX_SPHERES];
} pm_aim;
void pm_aim_init(const pm_scene *s, pm_aim *a);
/* An emitted ray of light l aimed at a's spheres, its weight divided by the density it was
 * emitted with (environment lights: their own emission). uc picks the sphere. */
bool pm_aim_sample_le(const pm_aim *a, const pm_light *l, const pm_scene *s, float uc, pm_float2 u1, pm_float2 u2,
                      pm_light_le_sample *out);
/* Global photons toward what is seen: with probability alpha (usel < alpha) the light's own
 * emission, else aimed at a's spheres; the weight divided by the mixture density. */
bool pm_aim_mix_sample_le(const pm_aim *a, float alpha, const pm_light *l, const pm_scene *s, float usel, float uc,
                          pm_float2 u1, pm_float2 u2, pm_light_le_sample *out);
/* Spheres (at most PM_AIM_MAX_SPHERES, from a grid) around n points (stride bytes apart), grown by margin. */
void pm_aim_from_points(const float3 *p, size_t n, size_t stride, float margin, pm_aim *a);

typedef struct {
    const pm_scene *scene;
    const pm_photon_settings *ps;
    uint64_t seed;
    uint64_t first;       /* emission index of the round's first photon */
    uint64_t limit;       /* emission indices stop here */
    bool want_global, want_caustic, want_shadow;
    batch_out *out;
    int failed;
    const pm_photon_map *importons; /* store only near these (visual importance), or NULL */
    float importon_radius;
    pm_knn_scratch *iscratch;       /* per thread */
    const pm_aim *aim;              /* aimed caustic stream (caustic photons only), or NULL */
    const pm_aim *seen;             /* global stream: a mixture aimed at what is seen, or NULL */
    float seen_alpha;               /* its share of the lights' own emission */
} round_ctx;

/* photon_trace.c: raw records and batches */
int pm_raw_push(raw_vec *v, const raw_photon *p);
void pm_raw_free_batches(batch_out *bo, int n);
/* The map of raw records, each power divided by emitted. shadow: a map of shadow photons,
 * whose records carry the light index instead of a power. NULL when out of memory. */
pm_photon_map *pm_raw_finish_map(raw_vec *v, uint64_t emitted, int nthreads, bool shadow);
/* Pool item: trace the emitted photons of batch `item` of the round (ctx is a round_ctx). */
void pm_trace_batch(void *ctx, int64_t item, int thread_index);

/* photon_shadow.c: the shadow photons behind a photon's first hit; -1 when out of memory. */
int pm_trace_shadow(const round_ctx *rc, const raw_photon *lit, bool store_lit, const pm_hit *first, float3 d, batch_out *b);

/* photon_importons.c: the importon map (visual importance) and the area it covers. */
pm_status pm_importons_build(const pm_scene *scene, const pm_photon_settings *ps, uint64_t seed, pm_pool *pool,
                             pm_photon_map **out, pm_error *err);
float pm_importons_area(const pm_photon_map *imp, pm_knn_scratch *ks);

/* photon_irradiance.c: precomputed irradiance at every stride-th global photon (NULL when
 * out of memory); near: the scene's near table (pm_scene_near.h) the records' region rays are
 * answered from where provable, or NULL (all traced). */
pm_photon_map *pm_irradiance_build(const pm_photon_map *global, const pm_scene *scene, const pm_scene_near_table *near,
                                   const raw_vec *raw, const pm_photon_settings *ps, float radius, pm_pool *pool);

/* photon_radius.c: the lookup-radius heuristics. */
/* The distance from an importon within which photons are kept (the global lookup radius the
 * importons' area predicts for tg (or tc) photons, with margin). */
float pm_importon_keep_radius(const pm_photon_settings *ps, float important_area, uint64_t tg, uint64_t tc);
/* The maps' lookup radii from the settings, the scene and the stored counts ng, nc. */
void pm_photon_maps_radii(struct pm_photon_maps *m, const pm_scene *scene, const pm_photon_settings *ps, size_t ng, size_t nc);

#endif
