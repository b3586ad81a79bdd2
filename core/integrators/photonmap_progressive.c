/* photonmap_progressive.c — photonmap made consistent: probabilistic progressive photon mapping
 * (Knaus & Zwicker 2011) around Jensen's two-pass method. Pass i (0-based):
 *   1. new, independent global and caustic maps of photons.global / photons.caustic stored
 *      photons (per pass), traced with the seed hash(seed, i): no irradiance precomputation, no
 *      shadow photons, no importons, never cached;
 *   2. one camera sample per pixel, as photonmap's li: direct light by shadow rays, the caustic
 *      map's estimate, and final gathering (photons.progressive_gather_rays rays, stratified)
 *      into the global map — no irradiance cache, no precomputed irradiance (a nearest-record
 *      lookup blurs at the record spacing, which does not shrink with the passes);
 *   3. the image is the plain average of the passes' images (per-pixel sums in pass order, so
 *      it is the same for any thread count).
 * The estimates: the k nearest photons (k = photons.progressive_estimate / caustic_estimate, within the
 * resolved max radius) define the pass's base radius r0(x); of those, the photons within
 * s_i r0(x) are summed and divided by π s_i² r0(x)² (the global map's, at a gather hit: only
 * those within the region of surface around x that walls leave and that does not end or curve
 * out of the disc within s_i r0, each counted by cos(n_p, n), divided by its area;
 * pm_photon_shrunk.h, prog_estimate; where x lies on the dark side of a hard light edge, r0 is
 * the lit side's at x's mirror point, so the blur across the edge keeps the light's power:
 * pm_photon_edge_radius2), with
 * s_0 = 1 and
 *   s_(i+1)² = s_i² (i + 1 + α) / (i + 2)           (r_(j+1)² = r_j² (j + α)/(j + 1), j = i + 1).
 * The k-th photon only defines r0 and is never counted, so in pass 0 this is the (k-1)/(π r²)
 * estimate, unbiased for a uniform density; the bias (∝ the local curvature of the irradiance
 * times the squared radius) falls as s_i² ~ i^(α-1) and the variance of the average as
 * i^(-α): the error keeps falling instead of flattening at the bias of one map. Box kernel.
 * The passes are whole-image passes (pm_image_passes) that the driver's one pass loop runs:
 * stop criteria, progress, cancellation and the curve are there; the estimate, the cost of the
 * next pass under a budget and the final counts come from here. */
#include <stdlib.h>
#include <string.h>

#include "../photon/pm_photon_trace.h"
#include "pm_light.h"
#include "pm_sampling.h"
#include "photon_common.h"
#include "photon/pm_photon_shrunk.h"
#include "photon/pm_photon_region.h"
#include "photon/pm_region_scene.h"

/* Squared radius scale of pass i: s_0² = 1, s_(i+1)² = s_i² (i + 1 + α) / (i + 2). */
double pm_pm_progressive_scale2(int pass, double alpha)
{
    double s2 = 1.0;
    for (int i = 0; i < pass; i++) s2 *= ((double)i + 1.0 + alpha) / ((double)i + 2.0);
    return s2;
}

typedef struct {
    pm_render_ctx *rc;
    pm_film *film;
    const struct pm_photon_maps *maps; /* this pass's */
    bool use_global, use_caustic;
    float s2;                          /* this pass's squared radius scale */
    int pass, gather_rays, k_global;
    pm_knn_scratch *scratch;           /* one per pool thread */
    double *sum[5];                    /* per layer: sum over passes, width * height * 3 */
    double *odd;                       /* beauty: sum over the odd passes */
    uint32_t *n, *nodd;                /* per pixel: passes in the sums, odd ones among them */
    int64_t deadline_ns;               /* 0, or when this pass leaves the remaining rows as they are */
    pm_photon_needs needs;             /* the maps each pass traces */
    int nscratch;                      /* scratch initialised */
    double last_photons_s;             /* the last pass's photon tracing */
    pm_eye_split split;                /* extra chain samples for emission through delta chains (eye_split.c) */
    bool split_on;                     /* emission from extra chains (delta chains, edges of what is seen) */
    uint8_t *edge;                     /* pass 0: per pixel of the region plus a 1-pixel rim, 1 where a
                                        * probe ray saw emission (see edge_row); NULL after */
    int split_pixels, split_top;       /* the most pixels split after a pass, the largest n */
    double split_mean;                 /* the last mean n of the split pixels */
    pm_scene_near_table *near;         /* a small scene's primitives for the region probes, or NULL */
} prog_ctx;

typedef struct {
    const pm_material *mat;
    const pm_shade *sh;
    rgb lambert; /* brdf_lambert's albedo / pi (0 when the viewer is below the surface) */
} brdf_ctx;

static rgb brdf(void *ctx, float3 wi_world)
{
    const brdf_ctx *b = ctx;
    float3 wi = pm_frame_to_local(&b->sh->frame, wi_world);
    return b->mat->type->eval(b->mat->params, &b->sh->sctx, b->sh->wo_local, wi);
}

/* brdf for a lambert material, the same values: its eval is 0 where wo.z <= 0 or wi.z <= 0 and
 * albedo / pi (the texture at the hit) otherwise, so per photon only wi.z (the same float as
 * pm_frame_to_local's) is left; the eval call per photon was ~2% of a Cornell pass. */
extern const pm_bsdf_type pm_bsdf_lambert;
static rgb brdf_lambert(void *ctx, float3 wi_world)
{
    const brdf_ctx *b = ctx;
    return f3_dot(wi_world, b->sh->frame.n) <= 0.0f ? f3s(0.0f) : b->lambert;
}

static pm_brdf_fn brdf_init(brdf_ctx *b, const pm_material *mat, const pm_shade *sh)
{
    b->mat = mat;
    b->sh = sh;
    if (mat->type != &pm_bsdf_lambert) return brdf;
    b->lambert = mat->type->eval(mat->params, &sh->sctx, sh->wo_local, f3(0.0f, 0.0f, 1.0f));
    return brdf_lambert;
}

/* The region's ray probe counts the rays it casts (pm_scene_probe: 1 up, 16 tangent, 4 to 8
 * support probes, and 4 bisection steps per support ray where the surface ends); it answers
 * those it can prove from the primitives near the lookup (pm_scene_probe_near: on the Cornell
 * boxes nearly all) without tracing them, and the regions come out the same. */
typedef struct {
    pm_scene_probe_near cast;
    float3 x, n; /* the lookup's point and the normal its region was cast for */
} region_probe_ctx;

/* After the lookup: where the surface ends within the radius it uses (pm_region_cut_support). */
static bool region_cut(void *ctx, pm_region *reg, float rho)
{
    region_probe_ctx *p = ctx;
    return pm_region_cut_support(reg, p->x, p->n, rho, pm_scene_probe_near_cast, &p->cast);
}

/* The shrunk-radius estimate described at the top (pm_photon_shrunk.h): reflected radiance
 * toward wo. The global map's estimate at a gather hit counts only the photons within the
 * region of surface around the hit, cut at what stands on it (walls) and where the surface
 * itself ends or curves away out of the disc's lens (a mesh's rim, a strip, a small curved
 * object: pm_region_probe's support), each photon counted by the cosine between its normal and
 * the hit's (PM_SHRUNK_SURFACE_AREA), and divides by that region's area. Without the walls the
 * disc overstated the area beside every wall (window -1.8%, gap -3% indirect at 16 passes);
 * without the support it hung past the surface of every mesh small against the lookup radius
 * (bench-real env -16% indirect at any pass count, floor -1.8%, glass -1.7%: the estimates on
 * the meshes read as low as 0.57 of a uniform density, test_photon_curved); with the support
 * but per projected area, the curved surfaces read bright (+3%). The caustic map keeps the
 * plain disc (as in photonmap). */
static rgb prog_estimate(const prog_ctx *c, pm_thread_ctx *tc, const pm_photon_map *map, int k, float max_radius,
                         const pm_hit *hit, const pm_shade *sh)
{
    const pm_photon_settings *ps = &c->rc->settings->photons;
    float3 n = sh->frame.n;
    float3 wo = pm_frame_to_world(&sh->frame, sh->wo_local);
    if (f3_dot(wo, n) < 0.0f) n = f3_neg(n); /* gather on the side the viewer is on */
    int envelope = ps->envelope == PM_ENVELOPE_DISC ? PM_ENVELOPE_DISC : PM_ENVELOPE_SPHERE;
    brdf_ctx b;
    pm_brdf_fn f = brdf_init(&b, hit->mat, sh);
    if (map != c->maps->global)
        return pm_photon_estimate_shrunk(map, hit->p, n, k, max_radius, c->s2, envelope, NULL, f, &b, &c->scratch[tc->index]);
    /* walls first (17 rays); where the surface ends only within the radius the lookup then
     * uses (4 support probes there where the surface goes on past it all around, else up to 8,
     * 4 bisection steps each where the surface ends: pm_region_cut_support) */
    float3 ng = f3_dot(hit->ng, wo) >= 0.0f ? hit->ng : f3_neg(hit->ng);
    region_probe_ctx pc;
    pc.x = hit->p;
    pc.n = ng;
    float eps = pm_scene_eps(c->rc->scene, hit->p);
    if (pm_scene_near_table_small(c->near, hit->shape)) pm_scene_probe_near_init(&pc.cast, c->rc->scene, c->near, hit->p, ng, max_radius, eps, sqrtf(c->s2) * max_radius);
    else pc.cast = (pm_scene_probe_near){.cast = {c->rc->scene, 0}}; /* near.complete 0: nothing proved */
    pm_region reg;
    pm_region_probe(&reg, hit->p, ng, max_radius, eps, false, pm_scene_probe_near_cast, &pc.cast);
    rgb e = pm_photon_estimate_shrunk_cut(map, hit->p, n, k, max_radius, c->s2, envelope | PM_SHRUNK_SURFACE_AREA, &reg,
                                          region_cut, &pc, f, &b, &c->scratch[tc->index]);
    tc->rays.visibility_rays += pc.cast.cast.rays;
    return e;
}

/* One final-gather ray: radiance from the global map at the first non-specular hit. As in
 * photonmap.c, glossy surfaces (pm_pm_passes_glossy) and diffuse hits nearer the last diffuse
 * vertex than PM_FG_PASS_RADII of this pass's radius are passed: their light sampled, then on by
 * the BSDF; emission reached from a passed vertex through delta scattering is counted. */
static rgb gather_ray(const prog_ctx *c, pm_thread_ctx *tc, pm_sampler *s, const pm_hit *from, float3 wi)
{
    const pm_render_ctx *rc = c->rc;
    const pm_scene *scene = rc->scene;
    const pm_render_settings *rs = rc->settings;
    float3 o = pm_scene_spawn(scene, from, wi), d = wi;
    rgb beta = f3s(1.0f), acc = f3s(0.0f);
    float len = 0.0f, reach = PM_FG_PASS_RADII * sqrtf(c->s2) * c->maps->global_radius;
    int close = 0, delta = -1; /* delta: delta scatterings since a passed vertex (-1: none passed) */
    for (int depth = 0; depth < rs->max_depth; depth++) {
        pm_hit hit;
        tc->rays.bounce_rays++;
        if (!pm_scene_intersect(scene, o, d, INFINITY, &hit)) return acc;
        if (delta > 0) acc = f3_add(acc, f3_mul(beta, pm_hit_emission(scene, &hit, d)));
        if (!hit.mat) return acc;
        len += hit.t;
        pm_shade sh;
        pm_shade_init(&sh, &hit, f3_neg(d));
        bool near = close < PM_FG_CLOSE_DEPTH && len < reach && !(pm_material_flags(hit.mat) & PM_BSDF_SPECULAR);
        if (pm_pm_passes_glossy(hit.mat) || (pm_material_gathers(hit.mat) && near)) {
            acc = f3_add(acc, f3_mul(beta, pm_estimate_direct(rc, tc, s, &hit, &sh, 1, false)));
            delta = 0;
            if (!pm_pm_passes_glossy(hit.mat)) close++, len = 0.0f;
        } else if (pm_material_gathers(hit.mat)) {
            return f3_add(acc, f3_mul(beta, prog_estimate(c, tc, c->maps->global, c->k_global,
                                                          c->maps->global_radius, &hit, &sh)));
        } else if (delta >= 0) {
            delta++;
        }
        pm_bsdf_sample bs;
        float u1 = pm_next1(s);
        pm_float2 u2 = pm_next2(s);
        if (!hit.mat->type->sample(hit.mat->params, &sh.sctx, sh.wo_local, u1, u2, &bs)) return acc;
        beta = f3_mul(beta, bs.weight);
        if (f3_is_zero(beta)) return acc;
        if (!pm_russian_roulette(rs, depth + 1, s, &beta)) return acc;
        d = pm_frame_to_world(&sh.frame, bs.wi);
        o = pm_scene_spawn(scene, &hit, d);
    }
    return acc;
}

/* One camera sample, split into out[0..4] (beauty, direct, specular, caustic, indirect), as
 * photonmap's li; the emission the camera path reaches (seen directly or through delta
 * scattering) goes to emit[0..4] instead. Without full, only the chain is traced (no light
 * sampling, lookups or gathering): its emission. Returns the chain's rays; *chain: it met a
 * delta vertex. */
static int li(const prog_ctx *c, pm_thread_ctx *tc, pm_sampler *s, float3 o, float3 d, rgb *out, rgb *emit, bool full,
              bool *chain)
{
    const pm_render_ctx *rc = c->rc;
    const pm_scene *scene = rc->scene;
    const pm_render_settings *rs = rc->settings;
    rgb beta = f3s(1.0f);
    bool through_specular = false;
    *chain = false;
    for (int k = 1; k <= rs->max_depth + 1; k++) {
        pm_hit hit;
        int elayer = through_specular ? PM_LAYER_SPECULAR : PM_LAYER_DIRECT;
        if (!pm_camera_vertex(rc, tc, k, o, d, beta, elayer, &hit, emit)) return k;
        if (!hit.mat || k > rs->max_depth) return k;
        unsigned flags = pm_material_flags(hit.mat);
        bool gathers = pm_material_gathers(hit.mat);
        if (!full && gathers && !(flags & PM_BSDF_SPECULAR)) return k; /* a chain ends here: no shading */
        pm_shade sh;
        pm_shade_init(&sh, &hit, f3_neg(d));
        if (gathers && full) {
            rgb ld = pm_estimate_direct(rc, tc, s, &hit, &sh, rs->shadow_rays, false);
            rgb lc = f3s(0.0f), lg = f3s(0.0f);
            if (c->use_caustic)
                lc = prog_estimate(c, tc, c->maps->caustic, rs->photons.caustic_estimate,
                                   c->maps->caustic_radius, &hit, &sh);
            if (c->use_global) {
                pm_sampler gs = pm_sampler_child(s, PM_DOMAIN_GATHER, 0);
                rgb acc = f3s(0.0f);
                for (int j = 0; j < c->gather_rays; j++) {
                    gs.index = (uint32_t)j;
                    gs.dim = 0;
                    float u1 = pm_next1(&gs);
                    pm_float2 u2 = pm_next2(&gs);
                    pm_bsdf_sample bs;
                    if (!hit.mat->type->sample(hit.mat->params, &sh.sctx, sh.wo_local, u1, u2, &bs)) continue;
                    if (bs.lobe & PM_BSDF_SPECULAR) continue; /* delta lobes are followed below */
                    if (f3_is_zero(bs.weight)) continue;
                    float3 wi = pm_frame_to_world(&sh.frame, bs.wi);
                    acc = f3_add(acc, f3_mul(bs.weight, gather_ray(c, tc, &gs, &hit, wi)));
                }
                lg = f3_scale(acc, 1.0f / (float)c->gather_rays);
            }
            ld = f3_mul(beta, ld);
            lc = f3_mul(beta, lc);
            lg = f3_mul(beta, lg);
            rgb all = f3_add(ld, f3_add(lc, lg));
            out[0] = f3_add(out[0], all);
            if (through_specular) {
                out[PM_LAYER_SPECULAR] = f3_add(out[PM_LAYER_SPECULAR], all);
            } else {
                out[PM_LAYER_DIRECT] = f3_add(out[PM_LAYER_DIRECT], ld);
                out[PM_LAYER_CAUSTIC] = f3_add(out[PM_LAYER_CAUSTIC], lc);
                out[PM_LAYER_INDIRECT] = f3_add(out[PM_LAYER_INDIRECT], lg);
            }
        }
        if (gathers && !(flags & PM_BSDF_SPECULAR)) return k;
        pm_bsdf_sample bs;
        float u1 = pm_next1(s);
        pm_float2 u2 = pm_next2(s);
        if (!hit.mat->type->sample(hit.mat->params, &sh.sctx, sh.wo_local, u1, u2, &bs)) return k;
        if (gathers && !(bs.lobe & PM_BSDF_SPECULAR)) return k;
        beta = f3_mul(beta, bs.weight);
        if (f3_is_zero(beta)) return k;
        if (!pm_russian_roulette(rs, k, s, &beta)) return k;
        through_specular = true;
        *chain = true;
        float3 wi = pm_frame_to_world(&sh.frame, bs.wi);
        o = pm_scene_spawn(scene, &hit, wi);
        d = wi;
    }
    return rs->max_depth + 1;
}

/* Rays a thread has traced so far (around a sample: the sample's). */
static uint64_t thread_rays(const pm_thread_ctx *tc)
{
    const pm_ray_counts *r = &tc->rays;
    return r->primary_rays + r->shadow_rays + r->bounce_rays + r->visibility_rays;
}

/* A camera sample at (fx, fy) from sampler s: the ray, then li. */
static int camera_sample(const prog_ctx *c, pm_thread_ctx *tc, pm_sampler *s, int fx, int fy, rgb *out, rgb *emit, bool full,
                         bool *chain)
{
    const pm_render_ctx *rc = c->rc;
    bool lens = rc->camera->aperture > 0.0f;
    pm_float2 pf = pm_next2(s);
    pm_float2 pl = lens ? pm_next2(s) : (pm_float2){0.5f, 0.5f};
    float3 o, d;
    pm_camera_ray(rc->camera, (float)fx + pf.u, (float)fy + pf.v, pl, &o, &d);
    for (int l = 0; l < 5; l++) out[l] = emit[l] = f3s(0.0f);
    return li(c, tc, s, o, d, out, emit, full, chain);
}

/* Pass 0's edge probe: one camera ray per pixel of the region and of a 1-pixel rim around it
 * (full-image coordinates, clamped; its own sampler stream, never part of the image), which
 * records whether it saw emission. A pixel whose probe and its 8 neighbours' do not agree sits
 * on the edge of a light it sees (a lamp's rim, a window onto the sky): there pass 0, which has
 * no history to size its chains from, takes PM_MAX_EYE_SPLIT chains instead of 1 (its emission
 * is its chains' mean alone, independent of the probes, so unbiased for any count), and so does
 * pass 1, whose one pass of history cannot yet tell the variance of the rest (eye_split.c then
 * gives 1). Without it a visible lamp's rim carried one- and two-sample passes at equal weight
 * with the later ones: on cornell-diffuse, 5 passes, RMSE 0.058 with the rim, 0.0078 without. */
static void edge_row(void *ctx, int64_t row, int thread_index)
{
    prog_ctx *c = ctx;
    const pm_render_ctx *rc = c->rc;
    const pm_film *f = c->film;
    pm_thread_ctx *tc = &rc->threads[thread_index];
    int ew = f->width + 2;
    int fy = f->y0 + (int)row - 1;
    fy = fy < 0 ? 0 : fy >= f->full_height ? f->full_height - 1 : fy;
    for (int i = 0; i < ew; i++) {
        int fx = f->x0 + i - 1;
        fx = fx < 0 ? 0 : fx >= f->full_width ? f->full_width - 1 : fx;
        uint64_t pixel = (uint64_t)fy * (uint64_t)f->full_width + (uint64_t)fx;
        pm_sampler s = pm_sampler_make(pm_hash3(rc->settings->seed, PM_DOMAIN_PASS, UINT64_MAX), PM_DOMAIN_PIXEL, pixel, 0);
        rgb out[5], emit[5];
        bool chain;
        camera_sample(c, tc, &s, fx, fy, out, emit, false, &chain);
        c->edge[(size_t)row * ew + i] = f3_is_zero(emit[0]) ? 0 : 1;
    }
}

/* Region pixel (x, y) sits on the edge of a light it sees (edge_row). */
static bool on_edge(const prog_ctx *c, int x, int y)
{
    int ew = c->film->width + 2;
    uint8_t v = c->edge[(size_t)(y + 1) * ew + x + 1];
    for (int dy = 0; dy <= 2; dy++)
        for (int dx = 0; dx <= 2; dx++)
            if (c->edge[(size_t)(y + dy) * ew + x + dx] != v) return true;
    return false;
}

static void pass_row(void *ctx, int64_t row, int thread_index)
{
    prog_ctx *c = ctx;
    const pm_render_ctx *rc = c->rc;
    const pm_render_settings *rs = rc->settings;
    pm_thread_ctx *tc = &rc->threads[thread_index];
    pm_film *f = c->film;
    int y = (int)row;
    /* A pass after the first stops at the budget's deadline: a row keeps the passes it has
     * (each pixel is the average of its own passes, still consistent). */
    if (c->deadline_ns && pm_now_ns() > c->deadline_ns) return;
    for (int x = 0; x < f->width; x++) {
        int fx = f->x0 + x, fy = f->y0 + y; /* full-image pixel: streams do not depend on the region */
        uint64_t pixel = (uint64_t)fy * (uint64_t)f->full_width + (uint64_t)fx;
        size_t px = (size_t)y * f->width + x, off = px * 3;
        pm_sampler s = pm_sampler_make(rs->seed, PM_DOMAIN_PIXEL, pixel, (uint32_t)c->pass);
        rgb out[5], emit[5], esum[5];
        bool chain;
        /* Sample 0 is the full one; in a scene with delta surfaces n more camera chains (n from
         * the pixel's earlier passes, eye_split.c) add emission samples, and the pass's emission
         * is the mean of its n + 1; the image's is the equal-weight mean of the passes' (so
         * unbiased whatever n). Every emission sample feeds the pixel's statistics. Without
         * delta surfaces, sample 0's emission, as it was. */
        int n = c->split_on ? pm_eye_split_count(&c->split, px) : 0;
        /* pass 1 sizes its chains from one pass, too few for the variance of the rest (eye_split.c
         * gives such pixels 1 chain): on a light's edge, the most (edge_row) */
        if (c->pass == 1 && c->edge && on_edge(c, x, y) && n < PM_MAX_EYE_SPLIT) n = PM_MAX_EYE_SPLIT;
        uint64_t r0 = thread_rays(tc);
        int rays = camera_sample(c, tc, &s, fx, fy, out, emit, true, &chain);
        pm_eye_split_pass(&c->split, px, out[0], thread_rays(tc) - r0);
        if (f3_is_finite(emit[0])) pm_eye_split_sample(&c->split, px, emit[0], rays, chain);
        /* the first pass has no history: n from this sample 0, whose emission is then left out */
        bool first = c->split_on && c->pass == 0;
        if (first) n = chain || (c->edge && on_edge(c, x, y)) ? PM_MAX_EYE_SPLIT : 1;
        for (int l = 0; l < 5; l++) esum[l] = first ? f3s(0.0f) : emit[l];
        pm_sampler es = pm_sampler_make(pm_hash3(rs->seed, PM_DOMAIN_PASS, (uint64_t)c->pass), PM_DOMAIN_PIXEL, pixel, 0);
        rgb dummy[5];
        uint64_t rc0 = thread_rays(tc);
        for (int j = 0; j < n; j++) {
            es.index = (uint32_t)j;
            es.dim = 0;
            int crays = camera_sample(c, tc, &es, fx, fy, dummy, emit, false, &chain);
            if (f3_is_finite(emit[0])) pm_eye_split_sample(&c->split, px, emit[0], crays, chain);
            for (int l = 0; l < 5; l++) esum[l] = f3_add(esum[l], emit[l]);
        }
        tc->rays.chain_rays += thread_rays(tc) - rc0; /* the extra chains' rays, counted apart too (auto's pricing) */
        bool bad = false;
        for (int l = 0; l < 5; l++)
            if (!f3_is_finite(out[l]) || out[l].x < 0.0f || out[l].y < 0.0f || out[l].z < 0.0f || !f3_is_finite(esum[l]) ||
                esum[l].x < 0.0f || esum[l].y < 0.0f || esum[l].z < 0.0f)
                bad = true;
        c->n[px]++;
        if (c->pass & 1) c->nodd[px]++;
        if (bad) { /* a discarded sample counts as zero */
            rgb zero[5] = {{0}};
            pm_eye_split_emit(&c->split, px, zero, first ? n : n + 1, c->pass & 1);
            continue;
        }
        pm_eye_split_emit(&c->split, px, esum, first ? n : n + 1, c->pass & 1);
        for (int l = 0; l < 5; l++) {
            c->sum[l][off] += out[l].x;
            c->sum[l][off + 1] += out[l].y;
            c->sum[l][off + 2] += out[l].z;
        }
        if (c->pass & 1) {
            c->odd[off] += out[0].x;
            c->odd[off + 1] += out[0].y;
            c->odd[off + 2] += out[0].z;
        }
    }
}

/* The film holds each pixel's average of its passes so far without emission, plus the
 * equal-weight mean over its passes of each pass's mean emission (eye_split.c). */
static void store_film(const prog_ctx *c)
{
    pm_film *f = c->film;
    size_t npx = (size_t)f->width * f->height;
    for (size_t px = 0; px < npx; px++) {
        size_t i = px * 3;
        double inv = c->n[px] ? 1.0 / c->n[px] : 0.0;
        for (int l = 0; l < 5 && l < f->nlayers; l++)
            pm_film_store3(&f->layers[l][i], (float)(c->sum[l][i] * inv + pm_eye_split_mean(&c->split, px, l, 0)),
                           (float)(c->sum[l][i + 1] * inv + pm_eye_split_mean(&c->split, px, l, 1)),
                           (float)(c->sum[l][i + 2] * inv + pm_eye_split_mean(&c->split, px, l, 2)));
        float np = (float)c->n[px];
        for (int l = 5; l < f->nlayers; l++) pm_film_store3(&f->layers[l][i], np, np, np); /* "spp": passes */
    }
}

/* The error of the average from its two halves (even and odd passes, independent maps), as
 * render.c estimates it from its half-buffers: the passes' spread, not the bias that the
 * shrinking radii remove. */
static bool estimate_error(const prog_ctx *c, double *rmse, double *relmse)
{
    const pm_film *f = c->film;
    size_t npx = (size_t)f->width * f->height, counted = 0;
    double se = 0.0, re = 0.0;
    for (size_t px = 0; px < npx; px++) {
        uint32_t n = c->n[px], nodd = c->nodd[px], neven = n - nodd;
        if (nodd == 0 || neven == 0) continue;
        for (int ch = 0; ch < 3; ch++) {
            double all = c->sum[0][px * 3 + ch], odd = c->odd[px * 3 + ch], eeven, eodd;
            pm_eye_split_halves(&c->split, px, ch, &eeven, &eodd);
            double A = (all - odd) / neven + eeven, B = odd / nodd + eodd, m = all / n + pm_eye_split_mean(&c->split, px, 0, ch);
            double e2 = 0.25 * (A - B) * (A - B);
            se += e2;
            re += e2 / (m * m + 0.01);
        }
        counted++;
    }
    if (!counted) return false;
    *rmse = sqrt(se / (3.0 * counted));
    *relmse = re / (3.0 * counted);
    return true;
}

static pm_status prepare(pm_render_ctx *rc, pm_error *err)
{
    const pm_render_settings *rs = rc->settings;
    pm_render_stats *st = &rc->job->stats;
    if (rs->ic.enabled) pm_stats_decide(st, "progressive: no irradiance cache (final gathering every pass)");
    if (rs->photons.shadow) pm_stats_decide(st, "progressive: no shadow photons (shadow rays)");
    if (rs->photons.importons) pm_stats_decide(st, "progressive: no importons (maps traced for the whole scene)");
    if (rs->fg_guided) pm_stats_decide(st, "progressive: no photon-guided gathering (BSDF sampling)");
    if (rs->photons.filter != PM_FILTER_NONE) pm_stats_decide(st, "progressive: box kernel (photons.filter ignored)");
    if (rs->adaptive.enabled) pm_stats_decide(st, "progressive: adaptive sampling off (every pass covers every pixel)");
    if (rc->job->maps) pm_stats_decide(st, "progressive: the given photon maps are not used (new maps every pass)");
    pm_note_light_decisions(rc);
    return PM_OK;
}

static double secs_since(int64_t t0) { return (double)(pm_now_ns() - t0) * 1e-9; }

static void cleanup(pm_render_ctx *rc)
{
    prog_ctx *c = rc->data;
    if (!c) return;
    for (int i = 0; i < c->nscratch; i++) pm_knn_scratch_release(&c->scratch[i]);
    free(c->scratch);
    free(c->edge);
    pm_scene_near_table_free(c->near);
    pm_eye_split_free(&c->split);
    for (int l = 0; l < 5; l++) free(c->sum[l]);
    free(c->odd);
    free(c->n);
    free(c->nodd);
    free(c);
    rc->data = NULL;
}

static pm_status begin(pm_render_ctx *rc, pm_film *film, pm_error *err)
{
    const pm_render_settings *rs = rc->settings;
    const pm_photon_settings *ps = &rs->photons;
    pm_render_stats *rst = &rc->job->stats;
    if (film->nlayers < 5) return pm_error_set(err, PM_ERR_INTERNAL, "", "photonmap needs 5 layers");
    size_t npx = (size_t)film->width * film->height;
    bool nondelta, delta, transmission, black;
    pm_photon_needs needs = pm_pm_scene_needs(rc->scene, ps, &nondelta, &delta, &transmission, &black);
    needs.shadow = false;
    if (black) pm_stats_decide(rst, "skipped photon tracing: the lights emit no power");
    else if (!nondelta) pm_stats_decide(rst, "skipped photon maps: no diffuse or glossy surface can store photons");
    if (!delta) pm_stats_decide(rst, "skipped caustic map: no specular surface");
    prog_ctx *c = calloc(1, sizeof *c);
    if (!c) return pm_error_set(err, PM_ERR_NOMEM, "render", "out of memory for %zu pixels", npx);
    rc->data = c;
    c->rc = rc;
    c->film = film;
    c->needs = needs;
    c->split_on = true;
    c->gather_rays = pm_pm_progressive_gather_rays(ps);
    c->k_global = pm_pm_progressive_k(ps);
    c->near = pm_scene_near_table_build(rc->scene); /* NULL: every probe traced, as before */
    int nthreads = pm_pool_size(rc->pool);
    c->scratch = pm_alloc_lines((size_t)nthreads, sizeof *c->scratch);
    for (int l = 0; l < 5; l++) c->sum[l] = calloc(npx * 3, sizeof(double));
    c->odd = calloc(npx * 3, sizeof(double));
    c->n = calloc(npx, sizeof *c->n);
    c->nodd = calloc(npx, sizeof *c->nodd);
    bool oom = !c->scratch || !c->odd || !c->n || !c->nodd;
    for (int l = 0; l < 5; l++) oom = oom || !c->sum[l];
    if (oom) return pm_error_set(err, PM_ERR_NOMEM, "render", "out of memory for %zu pixels", npx);
    pm_status sst = pm_eye_split_init(&c->split, npx, err);
    if (sst != PM_OK) return sst;
    int kmax = c->k_global > ps->caustic_estimate ? c->k_global : ps->caustic_estimate;
    for (pm_status st; c->nscratch < nthreads; c->nscratch++)
        if ((st = pm_knn_scratch_init(&c->scratch[c->nscratch], kmax, err)) != PM_OK) return st;
    pm_stats_decide(rst, "progressive: per pass %llu global, %llu caustic photons, %d gather ray%s per pixel%s; first radii "
                    "from the %d (global), %d (caustic) nearest", (unsigned long long)(needs.global ? ps->global : 0),
                    (unsigned long long)(needs.caustic ? ps->caustic : 0), c->gather_rays, c->gather_rays == 1 ? "" : "s",
                    ps->progressive_gather_rays > 0 ? "" : " (auto)", c->k_global, ps->caustic_estimate);
    return PM_OK;
}

/* Pass i: its own maps (seed hash(seed, i)), every row (after the first pass, up to the
 * deadline), then the film holds each pixel's average of its passes. */
static pm_status pass(pm_render_ctx *rc, pm_film *film, int pass, int64_t deadline_ns, pm_error *err)
{
    prog_ctx *c = rc->data;
    const pm_render_settings *rs = rc->settings;
    const pm_photon_settings *ps = &rs->photons;
    pm_render_stats *rst = &rc->job->stats;
    const atomic_int *cancel = rc->job->progress ? &rc->job->progress->cancel : NULL;
    c->pass = pass;
    double s2 = pm_pm_progressive_scale2(pass, ps->progressive_alpha);
    c->s2 = (float)s2;
    struct pm_photon_maps *maps = NULL;
    if (c->needs.global || c->needs.caustic) {
        pm_photon_settings pps = *ps;
        pps.irradiance_stride = 0;
        pps.shadow = 0;
        pps.importons = 0;
        int64_t t0 = pm_now_ns();
        pm_status st = pm_photon_maps_build(rc->scene, &pps, pm_hash3(rs->seed, PM_DOMAIN_PASS, (uint64_t)pass), c->needs,
                                            rc->pool, NULL, &maps, err);
        c->last_photons_s = secs_since(t0);
        rst->photons_s += c->last_photons_s;
        if (st != PM_OK) return st;
        rst->photons_emitted += maps->emitted;
        rst->photons_global = maps->global ? pm_photon_map_count(maps->global) : 0;
        rst->photons_caustic = maps->caustic ? pm_photon_map_count(maps->caustic) : 0;
        rst->global_radius = maps->global_radius * (float)sqrt(s2);
        rst->caustic_radius = maps->caustic_radius * (float)sqrt(s2);
    }
    c->maps = maps;
    c->deadline_ns = deadline_ns;
    c->use_global = maps && maps->global && pm_photon_map_count(maps->global) > 0;
    c->use_caustic = maps && maps->caustic && pm_photon_map_count(maps->caustic) > 0;
    if (c->split_on && pass == 0) {
        c->edge = malloc((size_t)(film->width + 2) * (size_t)(film->height + 2));
        if (!c->edge) return pm_error_set(err, PM_ERR_NOMEM, "render", "out of memory for the edge probe");
        pm_pool_run(rc->pool, film->height + 2, edge_row, c, cancel);
    }
    pm_pool_run(rc->pool, film->height, pass_row, c, cancel);
    if (pass >= 1) {
        free(c->edge);
        c->edge = NULL;
    }
    if (c->split_on) {
        int nsplit;
        double mean_n;
        int top = pm_eye_split_decide(&c->split, &nsplit, &mean_n);
        c->split_pixels = nsplit > c->split_pixels ? nsplit : c->split_pixels;
        c->split_top = top > c->split_top ? top : c->split_top;
        c->split_mean = nsplit ? mean_n : c->split_mean;
    }
    pm_photon_maps_free(maps);
    c->maps = NULL;
    if (cancel && atomic_load(cancel)) return PM_OK; /* the loop stops; the driver reports it */
    store_film(c);
    return PM_OK;
}

static bool estimate(pm_render_ctx *rc, double *rmse, double *relmse) { return estimate_error(rc->data, rmse, relmse); }

/* Another pass under a time budget if its maps and a fifth of its rows fit before the deadline
 * (the rest of its rows are cut there). */
static double next_cost(pm_render_ctx *rc, double last_pass_s)
{
    const prog_ctx *c = rc->data;
    return c->last_photons_s + 0.2 * (last_pass_s - c->last_photons_s);
}

/* The samples are the rows the passes covered (cut passes leave some out). */
static void end(pm_render_ctx *rc, pm_film *film)
{
    const prog_ctx *c = rc->data;
    pm_render_stats *rst = &rc->job->stats;
    if (rst->passes > 1)
        pm_stats_decide(rst, "progressive: %d passes; last radius scale %.3g of the first", rst->passes,
                        sqrt(pm_pm_progressive_scale2(rst->passes - 1, rc->settings->photons.progressive_alpha)));
    if (c->split_pixels > 0) /* eye_split.c */
        pm_stats_decide(rst, "progressive: up to %d pixels seeing light (through delta chains, or a light's edge) took more eye chains per pass "
                        "for it (mean %.3g, max %d)", c->split_pixels, c->split_mean, c->split_top);
    size_t npx = (size_t)film->width * film->height;
    uint64_t total = 0;
    for (size_t px = 0; px < npx; px++) total += c->n[px];
    rst->mean_spp = npx ? (double)total / (double)npx : 0.0;
    rst->samples = total;
}

static const pm_image_passes prog_passes = {
    .begin = begin, .pass = pass, .estimate = estimate, .next_cost = next_cost, .end = end, .cut = true,
};

/* Not in the registry: photonmap's variant (pm_integrator_variant). Its maps are per pass, never
 * cached, so uses_photon_maps (the cacheable maps) is false. */
const pm_integrator_type pm_integrator_photonmap_progressive = {
    .name = "photonmap", .prepare = prepare, .cleanup = cleanup, .passes = &prog_passes,
    .doc = "progressive photon mapping (photonmap with photons.progressive): new maps and shrinking radii every pass",
    .layers = pm_component_layers, .kind = PM_INTEGRATOR_WHOLE_IMAGE,
};
