/* path.c — unidirectional path tracing: BSDF importance sampling, next-event estimation with
 * multiple importance sampling (power heuristic), Russian roulette after rr_depth bounces
 * (pm_russian_roulette: survival = throughput, so paths end by roulette, not by max_depth).
 * Contributions are split into the component layers by the eye path's scattering events. */
#include "pm_light.h"
#include "pm_sampling.h"
#include "pm_integrator.h"

/* Layer of a contribution at vertex k (1-based) given the path's history. */
typedef struct {
    bool first_delta;      /* x1 scattered by a delta lobe: everything is "specular" */
    bool nondelta_after;   /* some vertex x2..x(k-1) was non-delta */
} path_class;

static int layer_for_nee(const path_class *pc, int k)
{
    if (pc->first_delta) return PM_LAYER_SPECULAR;
    return k == 1 ? PM_LAYER_DIRECT : PM_LAYER_INDIRECT;
}
static int layer_for_emission(const path_class *pc, int k)
{
    if (k == 1) return PM_LAYER_DIRECT;
    if (pc->first_delta) return PM_LAYER_SPECULAR;
    if (k == 2) return PM_LAYER_DIRECT;
    return pc->nondelta_after ? PM_LAYER_INDIRECT : PM_LAYER_CAUSTIC;
}

static inline void add(rgb *out, int layer, rgb c)
{
    out[0] = f3_add(out[0], c);
    out[layer] = f3_add(out[layer], c);
}

/* A ray that escaped the scene sees the environment, weighted by MIS against light sampling
 * when it was BSDF-sampled from a non-delta lobe (prev_pdf) at prev_p. */
static void add_escaped(const pm_scene *scene, const path_class *pc, int k, bool prev_delta, float prev_pdf, float3 prev_p,
                        rgb beta, float3 d, rgb *out)
{
    rgb le = pm_escaped_radiance(scene, d);
    if (f3_is_zero(le)) return;
    float w = prev_delta ? 1.0f : pm_power_heuristic(prev_pdf, pm_escaped_light_pdf(scene, prev_p, d));
    add(out, layer_for_emission(pc, k), f3_scale(f3_mul(beta, le), w));
}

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
    bool prev_delta = true;
    float prev_pdf = 0.0f;
    float3 prev_p = o;
    path_class pc = {false, false};
    for (int k = 1; k <= rs->max_depth + 1; k++) {
        pm_hit hit;
        if (k == 1) tc->rays.primary_rays++;
        else tc->rays.bounce_rays++;
        if (!pm_scene_intersect(scene, o, d, INFINITY, &hit)) {
            add_escaped(scene, &pc, k, prev_delta, prev_pdf, prev_p, beta, d, out);
            break;
        }
        rgb le = pm_hit_emission(scene, &hit, d);
        if (!f3_is_zero(le)) {
            float w = 1.0f;
            if (!prev_delta && hit.light >= 0) {
                float pdf_l = pm_direct_light_pdf(scene, hit.light, prev_p, d, &hit);
                w = pm_power_heuristic(prev_pdf, pdf_l);
            }
            add(out, layer_for_emission(&pc, k), f3_scale(f3_mul(beta, le), w));
        }
        if (!hit.mat || k > rs->max_depth) break;
        pm_shade sh;
        pm_shade_init(&sh, &hit, f3_neg(d));
        unsigned flags = pm_material_flags(hit.mat);
        if (flags & (PM_BSDF_DIFFUSE | PM_BSDF_GLOSSY)) {
            rgb ld = pm_estimate_direct(rc, tc, s, &hit, &sh, 1, true);
            add(out, layer_for_nee(&pc, k), f3_mul(beta, ld));
        }
        pm_bsdf_sample bs;
        float u1 = pm_next1(s);
        pm_float2 u2 = pm_next2(s);
        if (!hit.mat->type->sample(hit.mat->params, &sh.sctx, sh.wo_local, u1, u2, &bs)) break;
        bool delta = (bs.lobe & PM_BSDF_SPECULAR) != 0;
        if (k == 1) pc.first_delta = delta;
        else if (!delta) pc.nondelta_after = true;
        beta = f3_mul(beta, bs.weight);
        if (f3_is_zero(beta)) break;
        float3 wi = pm_frame_to_world(&sh.frame, bs.wi);
        prev_delta = delta;
        prev_pdf = bs.pdf;
        prev_p = hit.p;
        if (!pm_russian_roulette(rs, k, s, &beta)) break;
        o = pm_scene_spawn(scene, &hit, wi);
        d = wi;
    }
}

const pm_integrator_type pm_integrator_path = {
    .name = "path", .prepare = prepare, .li = li,
    .doc = "path tracing with next-event estimation, MIS and Russian roulette (unbiased reference)",
    .layers = pm_component_layers, .kind = PM_INTEGRATOR_PER_SAMPLE,
};
