/* pm_photon_trace.h — the photon pass: emission from every light in proportion to power,
 * tracing with Russian roulette that keeps stored photon powers nearly equal, storage at
 * non-specular hits into the global map (all photons) and the caustic map (paths L S+ D).
 * The result, pm_photon_maps, depends only on the scene's geometry, materials, lights, the
 * photon settings and the seed — never the camera — so it is what the daemon caches.
 *
 * Determinism: emitted photon i always uses random stream i (an Owen-scrambled Sobol
 * sequence over the photon index, so emission is stratified); photons are traced in batches
 * of consecutive indices and concatenated in index order, so the maps are identical for any
 * thread count. */
#ifndef PM_PHOTON_TRACE_H
#define PM_PHOTON_TRACE_H

#include <stdatomic.h>
#include "pm_photon_map.h"
#include "pm_pool.h"
#include "pm_render.h"
#include "pm_scene.h"

struct pm_photon_maps {
    pm_photon_map *global;     /* NULL when not needed */
    pm_photon_map *caustic;    /* NULL when not needed */
    /* Precomputed irradiance (Christensen 1999): records at every k-th global photon, stored
     * as photons whose power is the irradiance E (W/m²) and whose direction is the surface
     * normal on the lit side. NULL when off. */
    pm_photon_map *irradiance;
    /* Shadow photons (Jensen & Christensen 1995): illumination photons (PM_PHOTON_DIRECT) and
     * shadow photons (PM_PHOTON_SHADOW), each with its light index in place of the power (pm_photon_light). NULL when off. */
    pm_photon_map *shadow;
    /* Importons (visual importance), when on: where the camera's paths land. NULL when off. */
    pm_photon_map *importons;
    uint64_t discarded;        /* photons not stored because no importon was near */
    float important_area;      /* surface area the importons cover */
    uint64_t emitted;          /* photons emitted for the maps (both streams when aimed; not the rounds traced past the maps' stop) */
    uint64_t emitted_global;   /* emitted paths whose photons are in the global map */
    uint64_t emitted_caustic;  /* emitted paths of the caustic map (aimed: of the aimed stream) */
    /* Caustic photons aimed at the specular shapes (photons.caustic_aim, photon_aim.c): the
     * caustic map is then filled from a stream of its own, emitted only toward the bounding
     * spheres of the specular shapes, and `emitted` counts both streams. */
    bool caustic_aimed;
    int aim_spheres, aim_shapes;  /* bounding spheres aimed at, specular shapes they bound */
    double aim_fraction;          /* share of the lights' power the aimed directions carry */
    double aim_flux;              /* (internal) sum of the aimed photons' emitted flux */
    uint64_t emitted_unaimed;     /* photons of the unaimed (global) stream */
    uint64_t emitted_aim;         /* photons of the aimed caustic stream (0 when not aimed) */
    uint64_t caustic_seen;        /* caustic photons among the unaimed stream's global photons */
    /* With importons and photons.importon_aim: the global stream mixes the lights' own
     * emission (share seen_alpha) with emission aimed at seen_spheres spheres around the
     * importons, each photon weighted by the mixture density. 0 spheres: not aimed. */
    int seen_spheres;
    float seen_alpha;
    float global_radius;       /* lookup radii resolved from the settings and the scene */
    float caustic_radius;
    double trace_s, build_s, importon_s;
    /* The scene's small shapes (pm_scene_near.h) the irradiance records' regions were cast
     * through, kept for the integrators' region rays (photon_common.c): built once with the
     * maps. NULL without records, when the scene has too many small primitives, or after a
     * load from a file. */
    struct pm_scene_near_table *near;
};

typedef struct {
    bool global, caustic;      /* which maps to build */
    bool shadow;               /* also the shadow-photon map (needs global) */
} pm_photon_needs;

pm_status pm_photon_maps_build(const pm_scene *scene, const pm_photon_settings *ps, uint64_t seed, pm_photon_needs needs,
                               pm_pool *pool, pm_progress *progress, struct pm_photon_maps **out, pm_error *err);

/* One photon pass of a progressive method (SPPM): emitted photons [first, first + count),
 * stored at every non-specular hit except the first after the light (direct light comes from
 * light sampling), power divided by count, in a map built from them. Deterministic. */
pm_status pm_photon_pass(const pm_scene *scene, const pm_photon_settings *ps, uint64_t seed, uint64_t first, uint64_t count,
                         pm_pool *pool, const atomic_int *cancel, pm_photon_map **out, pm_error *err);

/* The lookup radius chosen when none is given, for estimates of k photons from a map of n:
 * twice the radius of a disc holding k photons spread evenly over the scene's surfaces
 * (at most half the scene's radius). */
float pm_photon_default_radius(const pm_scene *scene, int k, uint64_t n);

#endif
