/* chain.c — the specular chain (pm_chain.h): the one walk through delta scattering that the
 * integrators' camera paths, final-gather rays, the irradiance cache and the importons share.
 * The order of random draws, ray counts and roulette is what those walks always had, so their
 * images do not move. */
#include "pm_chain.h"

void pm_chain_trace(const pm_chain *c, const pm_scene *scene, pm_sampler *s, float3 o, float3 d)
{
    rgb beta = f3s(1.0f);
    bool through_specular = false;
    int last = c->emitted ? c->max_depth + 1 : c->max_depth;
    for (int k = 1; k <= last; k++) {
        pm_hit hit;
        if (c->tc) {
            if (k == 1 && c->camera) c->tc->rays.primary_rays++;
            else c->tc->rays.bounce_rays++;
        }
        if (!pm_scene_intersect(scene, o, d, INFINITY, &hit)) { /* escaped: the environment */
            if (c->emitted) c->emitted(c->ctx, f3_mul(beta, pm_escaped_radiance(scene, d)), through_specular);
            return;
        }
        if (c->surface) c->surface(c->ctx, &hit, k);
        if (c->emitted) {
            rgb le = pm_hit_emission(scene, &hit, d);
            if (!f3_is_zero(le)) c->emitted(c->ctx, f3_mul(beta, le), through_specular);
        }
        if (!hit.mat || k > c->max_depth) return;
        float3 wo = f3_neg(d);
        pm_shade sh;
        pm_shade_init(&sh, &hit, wo);
        pm_chain_next next = PM_CHAIN_ANY; /* a surface that does not gather (glass): whatever is sampled */
        if (pm_material_gathers(hit.mat)) {
            next = c->gather(c->ctx, s, &hit, &sh, wo, beta, through_specular);
            if (next == PM_CHAIN_STOP) return;
            if (next == PM_CHAIN_DELTA && !(pm_material_flags(hit.mat) & PM_BSDF_SPECULAR)) return;
        }
        pm_bsdf_sample bs;
        float u1 = pm_next1(s);
        pm_float2 u2 = pm_next2(s);
        if (!hit.mat->type->sample(hit.mat->params, &sh.sctx, sh.wo_local, u1, u2, &bs)) return;
        /* a mixed material continues only through its delta part */
        if (next == PM_CHAIN_DELTA && !(bs.lobe & PM_BSDF_SPECULAR)) return;
        if (c->roulette) {
            beta = f3_mul(beta, bs.weight);
            if (f3_is_zero(beta)) return;
            if (!pm_russian_roulette(c->roulette, k, s, &beta)) return;
        }
        through_specular = true;
        float3 wi = pm_frame_to_world(&sh.frame, bs.wi);
        o = pm_scene_spawn(scene, &hit, wi);
        d = wi;
    }
}

void pm_chain_eye_emitted(void *ctx, rgb le, bool through_specular)
{
    pm_chain_eye *e = ctx;
    e->out[0] = f3_add(e->out[0], le);
    if (!e->layers) return;
    int layer = through_specular ? PM_LAYER_SPECULAR : PM_LAYER_DIRECT;
    e->out[layer] = f3_add(e->out[layer], le);
}
