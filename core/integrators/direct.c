/* direct.c — Monte Carlo ray tracing of direct light (the thesis's "ray tracing"): light
 * seen directly, direct illumination at non-specular surfaces by light sampling with
 * `shadow_rays` rays per area light (one for delta lights), and recursion through specular
 * reflection and refraction (one Fresnel-chosen branch per sample). No indirect diffuse light. */
#include "pm_light.h"
#include "pm_sampling.h"
#include "pm_integrator.h"

static pm_status prepare(pm_render_ctx *rc, pm_error *err)
{
    pm_note_light_decisions(rc);
    return PM_OK;
}

static void li(const pm_render_ctx *rc, pm_thread_ctx *tc, pm_sampler *s, float3 o, float3 d, rgb *out)
{
    const pm_scene *scene = rc->scene;
    const pm_render_settings *rs = rc->settings;
    rgb beta = f3s(1.0f);
    bool through_specular = false;
    for (int k = 1; k <= rs->max_depth + 1; k++) {
        pm_hit hit;
        int layer = through_specular ? PM_LAYER_SPECULAR : PM_LAYER_DIRECT;
        if (!pm_camera_vertex(rc, tc, k, o, d, beta, layer, &hit, out)) break; /* escaped: the environment */
        if (!hit.mat || k > rs->max_depth) break;
        pm_shade sh;
        pm_shade_init(&sh, &hit, f3_neg(d));
        unsigned flags = pm_material_flags(hit.mat);
        if (flags & (PM_BSDF_DIFFUSE | PM_BSDF_GLOSSY)) {
            rgb c = f3_mul(beta, pm_estimate_direct(rc, tc, s, &hit, &sh, rs->shadow_rays, false));
            out[0] = f3_add(out[0], c);
            out[layer] = f3_add(out[layer], c);
        }
        if (!(flags & PM_BSDF_SPECULAR)) break;
        pm_bsdf_sample bs;
        float u1 = pm_next1(s);
        pm_float2 u2 = pm_next2(s);
        if (!hit.mat->type->sample(hit.mat->params, &sh.sctx, sh.wo_local, u1, u2, &bs)) break;
        if (!(bs.lobe & PM_BSDF_SPECULAR)) break; /* only delta lobes are followed */
        beta = f3_mul(beta, f3_scale(bs.weight, 1.0f));
        if (f3_is_zero(beta)) break;
        if (!pm_russian_roulette(rs, k, s, &beta)) break;
        through_specular = true;
        float3 wi = pm_frame_to_world(&sh.frame, bs.wi);
        o = pm_scene_spawn(scene, &hit, wi);
        d = wi;
    }
}

const pm_integrator_type pm_integrator_direct = {
    .name = "direct", .prepare = prepare, .li = li,
    .doc = "ray tracing of direct light with N shadow rays per area light and specular recursion",
    .layers = pm_component_layers, .kind = PM_INTEGRATOR_PER_SAMPLE,
};
