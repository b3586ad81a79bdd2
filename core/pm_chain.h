/* pm_chain.h — the specular chain: a ray followed through delta (specular) scattering and
 * non-gathering surfaces (glass) to the first surface that gathers (pm_material_gathers), and,
 * where the caller says so, on through a mixed material's delta lobe or any sampled lobe. One
 * walk serves the camera paths of photonmap, photonmap-direct and sppm, photonmap's final-
 * gather rays, the irradiance cache's placement of records and the importon tracer; each
 * passes in what it accumulates (pm_chain's callbacks) and how it weights the path. */
#ifndef PM_CHAIN_H
#define PM_CHAIN_H

#include "pm_integrator.h"

/* How a chain goes on from a gathering hit. */
typedef enum {
    PM_CHAIN_STOP = 0, /* it ends here */
    PM_CHAIN_DELTA,    /* through the material's delta lobes only (a material without one: end) */
    PM_CHAIN_ANY,      /* with whatever lobe the BSDF samples */
} pm_chain_next;

typedef struct {
    int max_depth;                      /* scattering vertices at most */
    /* Weight the path (beta, the product of the sampled BSDF weights) and end it by Russian
     * roulette with these settings' rr_depth; NULL: unweighted (beta stays 1), no roulette. */
    const pm_render_settings *roulette;
    pm_thread_ctx *tc;                  /* rays are counted here (NULL: not counted) */
    bool camera;                        /* the first ray is a camera ray (counted as primary) */
    void *ctx;                          /* the callbacks' */
    /* Optional: radiance emitted toward the path at a hit, or the environment's when the ray
     * escapes, with beta applied; through_specular after at least one scattering. With it the
     * chain traces one more ray after max_depth scatterings, for the emission seen there. */
    void (*emitted)(void *ctx, rgb le, bool through_specular);
    /* Optional: every surface hit, first (k: the vertex, from 1). */
    void (*surface)(void *ctx, const pm_hit *hit, int k);
    /* At each gathering hit (wo: the world direction back along the ray): accumulate, and say
     * how to go on. s is the chain's sampler (for light samples, gather rays). */
    pm_chain_next (*gather)(void *ctx, pm_sampler *s, const pm_hit *hit, const pm_shade *sh, float3 wo, rgb beta,
                            bool through_specular);
} pm_chain;

/* The accumulator of a camera path's chain that writes a sample's layers (photonmap,
 * photonmap-direct): emission seen goes to out[0] and, with layers, to the direct layer, or
 * the specular one after a delta scattering (pm_chain_eye_emitted). */
typedef struct {
    const pm_render_ctx *rc;
    pm_thread_ctx *tc;
    rgb *out;
    bool layers;
} pm_chain_eye;
void pm_chain_eye_emitted(void *ctx, rgb le, bool through_specular);

/* Follow the chain from o along d, drawing its scattering decisions from s (two dimensions per
 * vertex, one more per roulette). */
void pm_chain_trace(const pm_chain *c, const pm_scene *scene, pm_sampler *s, float3 o, float3 d);

#endif
