/* photonmap_direct.c — direct visualisation of the global photon map (the thesis's ch. 5.5a
 * and Tables 2, 4, 6, 8): camera rays follow specular surfaces; at the first non-specular hit
 * the radiance is the global map's estimate. Fast and blotchy; the reference for how much
 * final gathering gains. Writes the beauty layer only. */
#include "pm_chain.h"
#include "pm_light.h"
#include "pm_sampling.h"
#include "photon_common.h"

static pm_status prepare(pm_render_ctx *rc, pm_error *err) { return pm_pm_prepare(rc, false, err); }

/* The camera path's chain: emission seen, and the global map's estimate at each gathering hit. */
static pm_chain_next eye_gather(void *ctx, pm_sampler *s, const pm_hit *hit, const pm_shade *sh, float3 wo, rgb beta,
                                bool through_specular)
{
    pm_chain_eye *e = ctx;
    const pm_pm_data *pd = e->rc->data;
    const pm_render_settings *rs = e->rc->settings;
    if (pd->use_global) {
        rgb l = pm_pm_estimate(e->rc, e->tc, pd->maps->global, rs->photons.estimate, pd->maps->global_radius, hit, sh);
        e->out[0] = f3_add(e->out[0], f3_mul(beta, l));
    }
    return PM_CHAIN_DELTA; /* on through a mixed material's delta lobe */
}

static void li(const pm_render_ctx *rc, pm_thread_ctx *tc, pm_sampler *s, float3 o, float3 d, rgb *out)
{
    pm_chain_eye e = {rc, tc, out, false};
    pm_chain c = {rc->settings->max_depth, rc->settings, tc, true, &e, pm_chain_eye_emitted, NULL, eye_gather};
    pm_chain_trace(&c, rc->scene, s, o, d);
}

const pm_integrator_type pm_integrator_photonmap_direct = {
    .name = "photonmap-direct", .prepare = prepare, .li = li, .cleanup = pm_pm_cleanup,
    .doc = "direct visualisation of the global photon map at the first non-specular hit",
    /* layers NULL: beauty only, the estimate does not separate components */
    .layers = NULL, .kind = PM_INTEGRATOR_PER_SAMPLE, .uses_photon_maps = true,
};
