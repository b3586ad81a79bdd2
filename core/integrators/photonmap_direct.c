/* photonmap_direct.c — direct visualisation of the global photon map (the thesis's ch. 5.5a
 * and Tables 2, 4, 6, 8): camera rays follow specular surfaces; at the first non-specular hit
 * the radiance is the global map's estimate. Fast and blotchy; the reference for how much
 * final gathering gains. Writes the beauty layer only. */
#include "pm_light.h"
#include "pm_sampling.h"
#include "photon_common.h"

static pm_status prepare(pm_render_ctx *rc, pm_error *err) { return pm_pm_prepare(rc, false, err); }

static void li(const pm_render_ctx *rc, pm_thread_ctx *tc, pm_sampler *s, float3 o, float3 d, rgb *out)
{
    const pm_pm_data *pd = rc->data;
    const pm_scene *scene = rc->scene;
    const pm_render_settings *rs = rc->settings;
    rgb beta = f3s(1.0f);
    for (int k = 1; k <= rs->max_depth + 1; k++) {
        pm_hit hit;
        if (k == 1) tc->rays.primary_rays++;
        else tc->rays.bounce_rays++;
        if (!pm_scene_intersect(scene, o, d, INFINITY, &hit)) { /* escaped: the environment */
            out[0] = f3_add(out[0], f3_mul(beta, pm_escaped_radiance(scene, d)));
            break;
        }
        rgb le = pm_hit_emission(scene, &hit, d);
        if (!f3_is_zero(le)) out[0] = f3_add(out[0], f3_mul(beta, le));
        if (!hit.mat || k > rs->max_depth) break;
        pm_shade sh;
        pm_shade_init(&sh, &hit, f3_neg(d));
        unsigned flags = pm_material_flags(hit.mat);
        bool gathers = pm_material_gathers(hit.mat);
        if (gathers && pd->use_global) {
            rgb l = pm_pm_estimate(rc, tc, pd->maps->global, rs->photons.estimate, pd->maps->global_radius, &hit, &sh);
            out[0] = f3_add(out[0], f3_mul(beta, l));
        }
        if (gathers && !(flags & PM_BSDF_SPECULAR)) break;
        pm_bsdf_sample bs;
        float u1 = pm_next1(s);
        pm_float2 u2 = pm_next2(s);
        if (!hit.mat->type->sample(hit.mat->params, &sh.sctx, sh.wo_local, u1, u2, &bs)) break;
        if (gathers && !(bs.lobe & PM_BSDF_SPECULAR)) break;
        beta = f3_mul(beta, bs.weight);
        if (f3_is_zero(beta)) break;
        if (!pm_russian_roulette(rs, k, s, &beta)) break;
        float3 wi = pm_frame_to_world(&sh.frame, bs.wi);
        o = pm_scene_spawn(scene, &hit, wi);
        d = wi;
    }
}

const pm_integrator_type pm_integrator_photonmap_direct = {
    .name = "photonmap-direct", .prepare = prepare, .li = li, .cleanup = pm_pm_cleanup,
    .doc = "direct visualisation of the global photon map at the first non-specular hit",
    /* layers NULL: beauty only, the estimate does not separate components */
    .layers = NULL, .kind = PM_INTEGRATOR_PER_SAMPLE, .uses_photon_maps = true,
};
