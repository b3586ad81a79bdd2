/* common.c — pieces every integrator shares: the shading frame at a hit (two-sided handling),
 * emitted radiance at a hit, and next-event estimation of direct light with optional multiple
 * importance sampling.
 *
 * Light selection: with at most PM_LIGHT_LOOP_MAX lights every light is sampled at every
 * shading point (no selection noise); with more, one light is picked by power per shadow
 * ray. pm_direct_light_pdf() matches whichever strategy is used, for MIS. */
#include "pm_light.h"
#include "pm_sampling.h"
#include "pm_integrator.h"

void pm_shade_init(pm_shade *sh, const pm_hit *hit, float3 wo_world)
{
    float3 n = hit->ns;
    sh->flipped = false;
    bool transmissive = hit->mat && (pm_material_flags(hit->mat) & PM_BSDF_TRANSMISSION);
    /* Two-sided surfaces: shade the side the viewer is on. Transmissive ones keep their
     * orientation, since inside and outside differ. */
    if (!transmissive && f3_dot(wo_world, hit->ng) < 0.0f) {
        n = f3_neg(n);
        sh->flipped = true;
    }
    sh->frame = pm_frame_from_normal(n);
    sh->wo_local = pm_frame_to_local(&sh->frame, wo_world);
    sh->sctx.uv = hit->uv;
    sh->sctx.textures = hit->mat ? hit->mat->textures : NULL;
}

rgb pm_hit_emission(const pm_scene *scene, const pm_hit *hit, float3 d)
{
    rgb le = f3s(0.0f);
    float3 w = f3_neg(d);
    /* An emissive shape is a light (its le is the material's emission): count it once. */
    if (hit->light >= 0) le = pm_light_le(pm_scene_light(scene, hit->light), hit->p, hit->ng, w);
    else if (hit->mat && !f3_is_zero(hit->mat->emission) && f3_dot(w, hit->ng) > 0.0f) le = hit->mat->emission;
    return le;
}

bool pm_camera_vertex(const pm_render_ctx *rc, pm_thread_ctx *tc, int k, float3 o, float3 d, rgb beta, int layer,
                      pm_hit *hit, rgb *out)
{
    const pm_scene *scene = rc->scene;
    if (k == 1) tc->rays.primary_rays++;
    else tc->rays.bounce_rays++;
    bool found = pm_scene_intersect(scene, o, d, INFINITY, hit);
    rgb e = found ? pm_hit_emission(scene, hit, d) : pm_escaped_radiance(scene, d);
    if (!found || !f3_is_zero(e)) {
        e = f3_mul(beta, e);
        out[0] = f3_add(out[0], e);
        out[layer] = f3_add(out[layer], e);
    }
    return found;
}

rgb pm_escaped_radiance(const pm_scene *scene, float3 d)
{
    int env = pm_scene_env_light(scene);
    if (env < 0) return f3s(0.0f);
    return pm_light_le(pm_scene_light(scene, env), f3s(0.0f), f3s(0.0f), f3_neg(d));
}

float pm_escaped_light_pdf(const pm_scene *scene, float3 p, float3 d)
{
    int env = pm_scene_env_light(scene);
    if (env < 0) return 0.0f;
    float pdf = pm_light_pdf_li(pm_scene_light(scene, env), p, d, f3s(0.0f), f3s(0.0f));
    if (pm_scene_nlights(scene) > PM_LIGHT_LOOP_MAX) pdf *= pm_scene_light_pmf(scene, env);
    return pdf;
}

void pm_note_env_decisions(pm_render_ctx *rc)
{
    const pm_scene *scene = rc->scene;
    int env = pm_scene_env_light(scene);
    if (env < 0) return;
    const pm_light *l = pm_scene_light(scene, env);
    int w, h;
    pm_environment_info(l, &w, &h);
    if (pm_environment_blocked(l))
        pm_stats_decide(&rc->job->stats,
                        "environment light cannot reach the inside (no ray from the camera escapes the geometry): skipped");
    else if (w > 0)
        pm_stats_decide(&rc->job->stats, "environment light: %d x %d image, sampled by luminance x sin(theta)", w, h);
    else
        pm_stats_decide(&rc->job->stats, "environment light: uniform, sampled uniformly over the sphere");
}

bool pm_russian_roulette(const pm_render_settings *rs, int k, pm_sampler *s, rgb *beta)
{
    if (k < rs->rr_depth) return true;
    float q = fminf(PM_RR_MAX_SURVIVAL, f3_maxc(*beta));
    if (!(q > 0.0f) || pm_next1(s) >= q) return false;
    *beta = f3_scale(*beta, 1.0f / q);
    return true;
}

void pm_note_light_decisions(pm_render_ctx *rc)
{
    pm_note_env_decisions(rc);
    const pm_scene *scene = rc->scene;
    int delta = 0, nlights = pm_scene_nlights(scene);
    for (int i = 0; i < nlights; i++) delta += pm_light_is_delta(pm_scene_light(scene, i));
    if (delta) pm_stats_decide(&rc->job->stats, "one shadow ray per delta light (%d point/spot/directional)", delta);
    if (nlights > PM_LIGHT_LOOP_MAX)
        pm_stats_decide(&rc->job->stats, "%d lights: one picked by power per shadow ray", nlights);
}

float pm_direct_light_pdf(const pm_scene *scene, int light, float3 p, float3 wi, const pm_hit *on_light)
{
    const pm_light *l = pm_scene_light(scene, light);
    float pdf = pm_light_pdf_li(l, p, wi, on_light->p, on_light->ng);
    if (pm_scene_nlights(scene) > PM_LIGHT_LOOP_MAX) pdf *= pm_scene_light_pmf(scene, light);
    return pdf;
}

/* vis: 1 known visible, 0 known hidden, -1 test with a shadow ray. */
static rgb one_light_sample(const pm_render_ctx *rc, pm_thread_ctx *tc, const pm_light *l, pm_float2 u, const pm_hit *hit,
                            const pm_shade *sh, bool mis, float light_scale, int vis)
{
    pm_light_li_sample ls;
    if (!pm_light_sample_li(l, hit->p, u, &ls)) return f3s(0.0f);
    if (f3_is_zero(ls.li)) return f3s(0.0f);
    float3 wi = pm_frame_to_local(&sh->frame, ls.wi);
    rgb f = hit->mat->type->eval(hit->mat->params, &sh->sctx, sh->wo_local, wi);
    if (f3_is_zero(f)) return f3s(0.0f);
    /* Light leaking through a two-sided surface: the geometric side must match too. */
    float side_o = f3_dot(pm_frame_to_world(&sh->frame, sh->wo_local), hit->ng);
    float side_i = f3_dot(ls.wi, hit->ng);
    bool transmit = (wi.z < 0.0f) != (sh->wo_local.z < 0.0f);
    if (!transmit && side_o * side_i <= 0.0f) return f3s(0.0f);
    if (vis >= 0) {
        tc->rays.shadow_skipped++;
        if (vis == 0) return f3s(0.0f);
    } else {
        tc->rays.shadow_rays++;
        if (isinf(ls.dist)) { /* a light at infinity: the shadow ray has no end */
            if (pm_scene_occluded(rc->scene, pm_scene_spawn(rc->scene, hit, ls.wi), ls.wi, INFINITY)) return f3s(0.0f);
        } else if (!pm_scene_visible(rc->scene, hit, ls.p, !ls.delta)) return f3s(0.0f);
    }
    float pdf_light = ls.pdf * light_scale;
    float w = 1.0f;
    if (mis && !ls.delta) {
        float pdf_bsdf = hit->mat->type->pdf(hit->mat->params, &sh->sctx, sh->wo_local, wi);
        w = pm_power_heuristic(pdf_light, pdf_bsdf);
    }
    return f3_scale(f3_mul(f, ls.li), fabsf(wi.z) * w / pdf_light);
}

/* The BSDF half of MIS for an environment light where the caller does no BSDF sampling of its
 * own (direct, photonmap, sppm): a glossy lobe reflecting a bright sky is found by sampling
 * the lobe, the sky's bright spots by sampling the light; the power heuristic joins them. */
static rgb env_bsdf_sample(const pm_render_ctx *rc, pm_thread_ctx *tc, pm_sampler *cs, const pm_light *l, const pm_hit *hit,
                           const pm_shade *sh, float light_scale, int vis)
{
    pm_bsdf_sample bs;
    float u1 = pm_next1(cs);
    pm_float2 u2 = pm_next2(cs);
    if (!hit->mat->type->sample(hit->mat->params, &sh->sctx, sh->wo_local, u1, u2, &bs)) return f3s(0.0f);
    if ((bs.lobe & PM_BSDF_SPECULAR) || !(bs.pdf > 0.0f) || f3_is_zero(bs.weight)) return f3s(0.0f);
    float3 wi = pm_frame_to_world(&sh->frame, bs.wi);
    float side_o = f3_dot(pm_frame_to_world(&sh->frame, sh->wo_local), hit->ng), side_i = f3_dot(wi, hit->ng);
    bool transmit = (bs.wi.z < 0.0f) != (sh->wo_local.z < 0.0f);
    if (!transmit && side_o * side_i <= 0.0f) return f3s(0.0f);
    rgb L = pm_light_le(l, f3s(0.0f), f3s(0.0f), f3_neg(wi));
    if (f3_is_zero(L)) return L;
    if (vis >= 0) {
        tc->rays.shadow_skipped++;
        if (vis == 0) return f3s(0.0f);
    } else {
        tc->rays.shadow_rays++;
        if (pm_scene_occluded(rc->scene, pm_scene_spawn(rc->scene, hit, wi), wi, INFINITY)) return f3s(0.0f);
    }
    float pdf_l = pm_light_pdf_li(l, hit->p, wi, f3s(0.0f), f3s(0.0f)) * light_scale;
    return f3_scale(f3_mul(bs.weight, L), pm_power_heuristic(bs.pdf, pdf_l));
}

/* Glossy surfaces under an environment get the BSDF-sampled half of MIS (env_bsdf_sample);
 * only where every light is sampled (with more lights, one is picked by power, unchanged). */
static bool env_mis(const pm_light *l, const pm_hit *hit, bool mis)
{
    return !mis && pm_light_is_infinite(l) && (pm_material_flags(hit->mat) & PM_BSDF_GLOSSY);
}

rgb pm_estimate_direct(const pm_render_ctx *rc, pm_thread_ctx *tc, pm_sampler *s, const pm_hit *hit, const pm_shade *sh,
                       int nshadow, bool mis)
{
    const pm_scene *scene = rc->scene;
    rgb sum = f3s(0.0f);
    int nlights = pm_scene_nlights(scene);
    if (!hit->mat || nlights == 0) return sum;
    if (nshadow < 1) nshadow = 1;
    if (nlights <= PM_LIGHT_LOOP_MAX) {
        for (int i = 0; i < nlights; i++) {
            const pm_light *l = pm_scene_light(scene, i);
            int vis = rc->visibility ? rc->visibility(rc, tc, hit, sh->frame.n, i) : -1;
            if (pm_light_is_delta(l)) { /* one shadow ray is exact for a delta light */
                sum = f3_add(sum, one_light_sample(rc, tc, l, pm_next2(s), hit, sh, false, 1.0f, vis));
                continue;
            }
            /* N shadow rays for an area light: a stratified child stream keeps them well spread. */
            pm_sampler cs = pm_sampler_child(s, PM_DOMAIN_GATHER, 0);
            rgb acc = f3s(0.0f);
            bool em = env_mis(l, hit, mis);
            for (int k = 0; k < nshadow; k++) {
                cs.index = (uint32_t)k;
                cs.dim = 0;
                acc = f3_add(acc, one_light_sample(rc, tc, l, pm_next2(&cs), hit, sh, mis || em, 1.0f, vis));
                if (em) acc = f3_add(acc, env_bsdf_sample(rc, tc, &cs, l, hit, sh, 1.0f, vis));
            }
            sum = f3_add(sum, f3_scale(acc, 1.0f / (float)nshadow));
        }
        return sum;
    }
    for (int k = 0; k < nshadow; k++) {
        float pmf;
        int li = pm_scene_sample_light(scene, pm_next1(s), &pmf);
        if (li < 0 || pmf <= 0.0f) continue;
        int vis = rc->visibility ? rc->visibility(rc, tc, hit, sh->frame.n, li) : -1;
        sum = f3_add(sum, one_light_sample(rc, tc, pm_scene_light(scene, li), pm_next2(s), hit, sh, mis, pmf, vis));
    }
    return f3_scale(sum, 1.0f / (float)nshadow);
}
