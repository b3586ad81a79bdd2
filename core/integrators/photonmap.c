/* photonmap.c — Jensen's full two-pass method. Camera rays follow specular surfaces (that is
 * the "specular" layer); at the first non-specular hit x1:
 *   direct   light sampling with shadow_rays rays per area light (one for delta lights);
 *   caustic  the caustic map's estimate (paths L S+ D) with x1's BSDF;
 *   indirect final gathering: fg_rays stratified BSDF-sampled rays; each follows specular
 *            surfaces without counting emission (that is direct light or a caustic, both
 *            counted above) and, at the first non-specular hit y, takes the global map's
 *            estimate toward x1 — or, on purely diffuse surfaces, the nearest precomputed
 *            irradiance record with a matching normal (Christensen 1999), one lookup.
 * The layers direct, specular, caustic and indirect sum to beauty. */
#include "../scene_internal.h"
#include "photon_common.h"

static pm_status prepare(pm_render_ctx *rc, pm_error *err) { return pm_pm_prepare(rc, true, err); }

/* One final-gather ray from hit in world direction wi: radiance arriving from the global map. */
static rgb gather_ray(const pm_render_ctx *rc, pm_thread_ctx *tc, pm_sampler *s, const pm_hit *from, float3 wi)
{
    const pm_pm_data *pd = rc->data;
    const pm_scene *scene = rc->scene;
    const pm_render_settings *rs = rc->settings;
    float3 o = pm_scene_spawn(scene, from, wi), d = wi;
    rgb beta = f3s(1.0f);
    for (int depth = 0; depth < rs->max_depth; depth++) {
        pm_hit hit;
        tc->rays.bounce_rays++;
        if (!pm_scene_intersect(scene, o, d, INFINITY, &hit)) return f3s(0.0f);
        if (!hit.mat) return f3s(0.0f);
        pm_shade sh;
        pm_shade_init(&sh, &hit, f3_neg(d));
        unsigned flags = pm_material_flags(hit.mat);
        if (flags & (PM_BSDF_DIFFUSE | PM_BSDF_GLOSSY)) {
            if (pd->maps->irradiance && rs->fg_precomputed && !(flags & PM_BSDF_GLOSSY)) {
                rgb l;
                if (pm_pm_precomputed(rc, tc, &hit, &sh, &l)) return f3_mul(beta, l);
            }
            return f3_mul(beta, pm_pm_estimate(rc, tc, pd->maps->global, rs->photons.estimate, pd->maps->global_radius, &hit, &sh));
        }
        pm_bsdf_sample bs;
        float u1 = pm_next1(s);
        pm_float2 u2 = pm_next2(s);
        if (!hit.mat->type->sample(hit.mat->params, &sh.sctx, sh.wo_local, u1, u2, &bs)) return f3s(0.0f);
        beta = f3_mul(beta, bs.weight);
        if (f3_is_zero(beta)) return beta;
        float3 w = pm_frame_to_world(&sh.frame, bs.wi);
        o = pm_scene_spawn(scene, &hit, w);
        d = w;
    }
    return f3s(0.0f);
}

static void li(const pm_render_ctx *rc, pm_thread_ctx *tc, pm_sampler *s, float3 o, float3 d, rgb *out)
{
    const pm_pm_data *pd = rc->data;
    const pm_scene *scene = rc->scene;
    const pm_render_settings *rs = rc->settings;
    rgb beta = f3s(1.0f);
    bool through_specular = false;
    for (int k = 1; k <= rs->max_depth + 1; k++) {
        pm_hit hit;
        if (k == 1) tc->rays.primary_rays++;
        else tc->rays.bounce_rays++;
        if (!pm_scene_intersect(scene, o, d, INFINITY, &hit)) return;
        rgb le = pm_hit_emission(scene, &hit, d);
        if (!f3_is_zero(le)) {
            rgb c = f3_mul(beta, le);
            out[0] = f3_add(out[0], c);
            out[through_specular ? PM_LAYER_SPECULAR : PM_LAYER_DIRECT] =
                f3_add(out[through_specular ? PM_LAYER_SPECULAR : PM_LAYER_DIRECT], c);
        }
        if (!hit.mat || k > rs->max_depth) return;
        pm_shade sh;
        pm_shade_init(&sh, &hit, f3_neg(d));
        unsigned flags = pm_material_flags(hit.mat);
        if (flags & (PM_BSDF_DIFFUSE | PM_BSDF_GLOSSY)) {
            rgb ld = pm_estimate_direct(rc, tc, s, &hit, &sh, rs->shadow_rays, false);
            rgb lc = f3s(0.0f), lg = f3s(0.0f);
            if (pd->use_caustic)
                lc = pm_pm_estimate(rc, tc, pd->maps->caustic, rs->photons.caustic_estimate, pd->maps->caustic_radius, &hit, &sh);
            if (pd->use_global) {
                /* Stratified final gathering: a child stream over the gather rays. */
                pm_sampler gs = pm_sampler_child(s, PM_DOMAIN_GATHER, 0);
                rgb acc = f3s(0.0f);
                for (int j = 0; j < rs->fg_rays; j++) {
                    gs.index = (uint32_t)j;
                    gs.dim = 0;
                    pm_bsdf_sample bs;
                    float u1 = pm_next1(&gs);
                    pm_float2 u2 = pm_next2(&gs);
                    if (!hit.mat->type->sample(hit.mat->params, &sh.sctx, sh.wo_local, u1, u2, &bs)) continue;
                    if (bs.lobe & PM_BSDF_SPECULAR) continue; /* delta lobes are traced as "specular" below */
                    float3 wi = pm_frame_to_world(&sh.frame, bs.wi);
                    acc = f3_add(acc, f3_mul(bs.weight, gather_ray(rc, tc, &gs, &hit, wi)));
                }
                lg = f3_scale(acc, 1.0f / (float)rs->fg_rays);
            }
            ld = f3_mul(beta, ld);
            lc = f3_mul(beta, lc);
            lg = f3_mul(beta, lg);
            out[0] = f3_add(out[0], f3_add(ld, f3_add(lc, lg)));
            if (through_specular) {
                out[PM_LAYER_SPECULAR] = f3_add(out[PM_LAYER_SPECULAR], f3_add(ld, f3_add(lc, lg)));
            } else {
                out[PM_LAYER_DIRECT] = f3_add(out[PM_LAYER_DIRECT], ld);
                out[PM_LAYER_CAUSTIC] = f3_add(out[PM_LAYER_CAUSTIC], lc);
                out[PM_LAYER_INDIRECT] = f3_add(out[PM_LAYER_INDIRECT], lg);
            }
        }
        if (!(flags & PM_BSDF_SPECULAR)) return;
        /* Follow the delta lobe (a mixed material continues only through its delta part). */
        pm_bsdf_sample bs;
        float u1 = pm_next1(s);
        pm_float2 u2 = pm_next2(s);
        if (!hit.mat->type->sample(hit.mat->params, &sh.sctx, sh.wo_local, u1, u2, &bs)) return;
        if (!(bs.lobe & PM_BSDF_SPECULAR)) return;
        beta = f3_mul(beta, bs.weight);
        if (f3_is_zero(beta)) return;
        through_specular = true;
        float3 wi = pm_frame_to_world(&sh.frame, bs.wi);
        o = pm_scene_spawn(scene, &hit, wi);
        d = wi;
    }
}

const pm_integrator_type pm_integrator_photonmap = {
    "photonmap",
    "photon mapping: direct by shadow rays, caustic map, final gathering on the global map",
    pm_component_layers,
    prepare,
    li,
    pm_pm_cleanup,
};
