/* auto_predict.c — the `auto` integrator's photon candidates: for sppm, photonmap with one set
 * of maps, and progressive photonmap (new maps each pass, photonmap_progressive.c; what
 * photonmap runs as under a budget) a pilot pair on (part of) the path window, bounded in
 * counted work before it runs, and the predicted relative error at the job with its
 * uncertainty. auto.c runs the stages before them and makes the choice.
 *
 * Bias against path's unbiased pilot mean (auto_bias_vs, on 2x2-pixel blocks): a point
 * estimate sys of the squared bias, its standard error sd and a 2-sigma bound hi. The
 * consistent methods (sppm, progressive photonmap) are charged with max(sys, 0) scaled to the
 * job as if bias grew only linearly with the radius (boundary bias and light leaking through
 * walls do; r² would be optimistic) and shrinking with the passes; sd, scaled the same, goes
 * into the prediction's uncertainty, so a candidate whose bias the pilot cannot resolve has
 * to win by more (auto.c tests its gain over path in sigmas of both predictions). At the few passes
 * of a short budget the radius has hardly shrunk: the bias charged is then the initial
 * radius's. photonmap with one set of maps (no budget) does not converge: it is charged with
 * the bound and must bound it below AUTO_PM_BIAS_MAX. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "auto_internal.h"
#include "photon_common.h"
#include "photon/pm_photon_region.h"

enum { SPPM_PASSES = 2, PROG_PASSES = 2, PM_MIN_SIDE = 24, PROG_MIN_SIDE = 16, PM_FG_RAYS = 16 };
#define PHOTON_DIV 8         /* photonmap pilot maps are this much smaller than the job's */
/* sppm pilot photons per pass: this much fewer (at least). Its bias is measured against path's
 * pilot, whose noise sets the floor of that measurement, and scaled back by 1/div: a pilot with
 * fewer photons (a larger first radius, a larger bias) resolves the job's bias better. At 4 with
 * the larger cap of AUTO_RAYS_PER_S 2e6 the gap pilot (12500 photons a pass) read 1.55 ±2.2 and
 * vetoed sppm at 20 s; at 32 (3125) 4.86 ±2.26, and sppm, the better method there. */
#define SPPM_DIV 32
#define SPPM_MIN_PP 256      /* ... but not fewer than this (its automatic radius holds ~20 of them) */
#define PROG_MIN_GLOBAL 512  /* progressive pilot: stored global photons per pass, at least (k = 16 of them) */
#define PROG_MIN_CAUSTIC 256
#define PROBE_SIDE 8         /* progressive photonmap's cost probe: its window side */
#define PROG_COST_MARGIN 1.5 /* ... and the margin on its measured camera rays a pixel */
#define PROG_PASS_SHARE 0.05 /* progressive job: a pass's photons fit this share of the budget (resolve.c) */
#define PROG_JOB_MIN_GLOBAL 5000 /* ... halved down to no fewer than resolve.c's BUDGET_MIN_GLOBAL */
#define PROG_JOB_MIN_CAUSTIC 2000
#define AUTO_PM_BIAS_MAX 0.02 /* photonmap with one set of maps: rel. bias bounded below this */
/* Model uncertainty (relative, 1 sigma) of extrapolating a 2-pass pilot with fewer photons
 * to the job: the noise laws hold only roughly at few passes, and counted work prices photon
 * methods' look-ups by a constant factor. */
#define MODEL_UNC 0.15

/* The squared bias charged at the job and its 1-sigma spread, from the pilot's estimate and
 * the job's scale factor of bias² (k2). */
static void charge_bias(const auto_bias *b, double k2, double *b2, double *sd_b2)
{
    *b2 = fmax(b->sys, 0.0) * k2;
    *sd_b2 = b->sd * k2;
}

/* pred and its relative uncertainty from noise² (relative
 * standard error u of its estimate) and bias² (with its spread), and the model term. */
static void combine(auto_cand *o, double n2, double u, double b2, double sd_b2)
{
    o->noise = sqrt(n2), o->bias = sqrt(b2);
    double p2 = n2 + b2;
    o->pred = sqrt(p2);
    double sd_p2 = sqrt(n2 * u * n2 * u + sd_b2 * sd_b2);
    double r = p2 > 0.0 ? 0.5 * sd_p2 / p2 : 1.0;
    o->unc = sqrt(r * r + MODEL_UNC * MODEL_UNC);
}

/* The noise law of a consistent photon method from its 2-pass pilot pair (a, b): the share f
 * of its noise in the direct and specular layers (light sampled at the visible point each pass,
 * falling like 1/passes) and the rest (photon density estimates, falling like passes^−α with the
 * shrinking radii): the factor from the pilot's passes to grow times more. Counting all of it
 * at passes^−α was 1.4x pessimistic on window (sppm 19 passes: 0.116 measured, 0.158 predicted). */
static double consistent_law(const auto_img *a, const auto_img *b, size_t n, double grow, double alpha, double *f_dir)
{
    double v_dir = 0.0, v_all = 0.0;
    for (int l = 1; l < AUTO_NL; l++) {
        if (!a->img[l] || !b->img[l]) continue;
        double v = auto_msd(a->img[l], b->img[l], n, NULL);
        v_all += v;
        if (l == PM_LAYER_DIRECT || l == PM_LAYER_SPECULAR) v_dir += v;
    }
    double f = v_all > 0.0 ? v_dir / v_all : 0.0;
    *f_dir = f;
    grow = fmax(grow, 1.0);
    return f / grow + (1.0 - f) * pow(grow, -alpha);
}

/* The centred PROBE_SIDE window of the cost probes (which need no path pilot images). */
static pm_status probe_window(const auto_ctx *c, auto_window *win, pm_error *err)
{
    float *qa = NULL, *qb = NULL;
    double qm2;
    pm_status st = auto_sub_window(c, PROBE_SIDE, PROBE_SIDE, win, &qa, &qb, &qm2, err);
    free(qa), free(qb);
    return st;
}

/* The job's visible points cast their regions' rays (sppm.c), which the pilot pair leaves out
 * (auto_pilot.c: they would not fit its cap). Their bound is one ray up and PM_REGION_SECTORS
 * tangent rays, each with a support probe and PM_REGION_BISECT bisection steps where the
 * surface ends; only strips and mesh edges need the bisections. So one pass on a PROBE_SIDE
 * window is rendered with and without them (the same seed: the same visible points and
 * photons), and the difference of their rays a pixel, times PROG_COST_MARGIN, is charged to
 * every pass of the job; the bound when the probe does not fit what is left of the cap. */
static pm_status sppm_region_probe(auto_ctx *c, uint64_t pp, auto_cand *out, double *region, pm_error *err)
{
    const double bound = AUTO_REGION_RAY * (1.0 + PM_REGION_SECTORS * (2.0 + PM_REGION_BISECT));
    const double npx = (double)PROBE_SIDE * PROBE_SIDE;
    *region = bound;
    double need = 2.0 * (npx * (3.0 * 1.25 + 0.5 * bound) + c->sppm_photon_rays * (double)pp);
    if (c->ww < PROBE_SIDE || c->wh < PROBE_SIDE || need > 0.2 * (c->cap - c->spent)) return PM_OK;
    auto_window win;
    pm_status st = probe_window(c, &win, err);
    if (st != PM_OK) return st;
    auto_opts qo = {0};
    qo.sppm_pp = pp;
    qo.photon_rays = c->sppm_photon_rays;
    auto_img q0 = {0}, q1 = {0};
    const uint64_t seed = c->seed_a ^ 0x9e3779b97f4a7c15ULL;
    if ((st = auto_pilot(c->job, &win, "sppm", 1, seed, &qo, &q0, err)) == PM_OK) {
        qo.sppm_region = true;
        st = auto_pilot(c->job, &win, "sppm", 1, seed, &qo, &q1, err);
    }
    if (st == PM_OK) {
        double w = q0.work + q1.work;
        c->spent += w, out->work += w, out->wall += q0.wall + q1.wall;
        double meas = fmax(0.0, (q1.rays - q0.rays) / npx) * AUTO_REGION_RAY * PROG_COST_MARGIN;
        if (meas < bound) *region = meas;
        pm_stats_decide(c->stt, "auto: sppm region probe on %dx%d: %.1f region rays a pixel a pass (bound %.0f), charged as %.1f path rays",
                        PROBE_SIDE, PROBE_SIDE, meas / (AUTO_REGION_RAY * PROG_COST_MARGIN), bound / AUTO_REGION_RAY, *region);
    }
    auto_img_free(&q0), auto_img_free(&q1);
    return st;
}

pm_status auto_cand_sppm(auto_ctx *c, auto_cand *out, pm_error *err)
{
    const pm_render_settings *rs = &c->job->settings;
    memset(out, 0, sizeof *out);
    uint64_t pp = rs->sppm.photons_per_pass;
    uint64_t spp_pp = pp / SPPM_DIV > SPPM_MIN_PP ? pp / SPPM_DIV : (pp < SPPM_MIN_PP ? pp : SPPM_MIN_PP);
    /* its eye pass stops at the first diffuse hit: a few rays a pixel (3, as bound) */
    /* sppm may use 40% of the cap left, photonmap the rest */
    double cam = 2.0 * SPPM_PASSES * c->npx_pilot * 3.0 * 1.25, left = 0.4 * (c->cap - c->spent);
    while (spp_pp > SPPM_MIN_PP && cam + 2.0 * SPPM_PASSES * c->sppm_photon_rays * (double)spp_pp > left) spp_pp /= 2;
    if (cam + 2.0 * SPPM_PASSES * c->sppm_photon_rays * (double)spp_pp > left) {
        out->skip = "over the pilot cap";
        return PM_OK;
    }
    auto_opts po = {0};
    po.sppm_pp = spp_pp;
    po.photon_rays = c->sppm_photon_rays;
    auto_img sa = {0}, sb = {0};
    size_t n = c->win.n;
    pm_status st;
    if ((st = auto_pilot(c->job, &c->win, "sppm", SPPM_PASSES, c->seed_a, &po, &sa, err)) != PM_OK ||
        (st = auto_pilot(c->job, &c->win, "sppm", SPPM_PASSES, c->seed_b, &po, &sb, err)) != PM_OK) {
        auto_img_free(&sa), auto_img_free(&sb);
        return st;
    }
    out->work = sa.work + sb.work, out->wall = sa.wall + sb.wall;
    c->spent += out->work;
    out->ran = true;
    double u;
    double sd2 = auto_msd(sa.img[0], sb.img[0], n, &u);
    double rel = 0.5 * sd2 / c->m2;
    /* a given initial radius holds div times fewer photons in the pilot than in the job */
    double div = (double)pp / (double)spp_pp;
    if (rs->sppm.initial_radius > 0.0f) rel /= div;
    auto_bias bs;
    auto_bias_vs(sa.img[0], sb.img[0], c->pa, c->pb, c->ww, c->wh, AUTO_BIAS_BLOCK, c->m2, &bs);
    double cam_px = 0.5 * (sa.rays + sb.rays) / ((double)SPPM_PASSES * c->npx_pilot);
    double region;
    if ((st = sppm_region_probe(c, spp_pp < SPPM_MIN_PP ? spp_pp : SPPM_MIN_PP, out, &region, err)) != PM_OK) {
        auto_img_free(&sa), auto_img_free(&sb);
        return st;
    }
    double per_pass = c->sppm_photon_rays * (double)pp + (cam_px + region) * c->npx_full;
    double N = c->budget > 0.0 ? fmax(1.0, c->work_budget / per_pass) : (double)rs->spp;
    out->spp_at = N;
    double alpha = (double)rs->sppm.alpha, grow = N / (double)SPPM_PASSES;
    /* radii shrink (R² ~ passes^(α−1)): the density estimates' variance falls like passes^−α,
     * not 1/passes (Knaus & Zwicker 2011; the direct light's like 1/passes), and the bias (linear in R) like passes^((α−1)/2); the job's
     * radius is sqrt(div) smaller. At few passes it is still the bias of the initial radius. */
    double rim2, f_dir;
    double law = consistent_law(&sa, &sb, n, grow, alpha, &f_dir);
    double n2 = auto_rim_adjust(c, AUTO_RIM_PASS, c->win.x0, c->win.y0, c->win.x1, c->win.y1, c->m2, rel, SPPM_PASSES, law, N, &rim2);
    double b2, sd_b2;
    charge_bias(&bs, pow(fmax(grow, 1.0), alpha - 1.0) / div, &b2, &sd_b2);
    combine(out, n2, u, b2, sd_b2);
    pm_stats_decide(c->stt, "auto: sppm pilot, %d passes of %llu photons: rel. noise² %.3g (±%.0f%%, %.0f%% direct), squared rel. bias "
                    "%.3g ±%.3g", SPPM_PASSES, (unsigned long long)spp_pp, rel, 100.0 * u, 100.0 * f_dir, bs.sys, bs.sd);
    pm_stats_decide(c->stt, "auto: sppm at the job: %.0f passes, bias %.3g, emitter rim %.3g", N, out->bias, sqrt(rim2));
    auto_img_free(&sa), auto_img_free(&sb);
    return PM_OK;
}

/* The photonmap and progressive pilots' fit (one rule for both): the largest window — the path
 * window or its centred half, quarter ... (not below min_side) — whose camera paths (per_px_bound
 * rays a pixel, each of two seeds) and the least photon work the pilot can do with (fixed_min,
 * both seeds) fit the cap left at the overhead factor; *photon_work receives the work (before the
 * overhead) the pair's photons may then take. A larger window with fewer photons a pass is the
 * better trade: the estimate holds as many photons at a larger radius (its bias is scaled back
 * to the job's), while noise and bias against path's pilot are measured on 4x the pixels.
 * False if not even min_side fits. */
static bool pilot_fit(const auto_ctx *c, double per_px_bound, double fixed_min, double overhead, int min_side, int *sw, int *sh,
                      double *photon_work)
{
    double left = (c->cap - c->spent) / overhead;
    *sw = c->ww, *sh = c->wh;
    while (*sw > min_side && 2.0 * *sw * *sh * per_px_bound + fixed_min > left) *sw /= 2, *sh = *sh / 2 > 1 ? *sh / 2 : 1;
    *photon_work = left - 2.0 * *sw * *sh * per_px_bound;
    return *photon_work >= fixed_min;
}

pm_status auto_cand_photonmap(auto_ctx *c, auto_cand *out, pm_error *err)
{
    const pm_render_settings *rs = &c->job->settings;
    memset(out, 0, sizeof *out);
    int fg = rs->fg_rays > 0 ? rs->fg_rays : 1, fgp = fg < PM_FG_RAYS ? fg : PM_FG_RAYS;
    /* a gather ray: its ray and estimate, plus a light sample and a bounce per passed near hit */
    double per_px_bound = (4.0 + (double)fgp * (2.0 + rs->shadow_rays + 2.0 * PM_FG_CLOSE_DEPTH)) * 1.25;
    int sw, sh;
    double pw;
    if (!pilot_fit(c, per_px_bound, 2.0 * c->photon_rays * 4096.0, AUTO_PM_OVERHEAD, PM_MIN_SIDE, &sw, &sh, &pw)) {
        out->skip = "over the pilot cap";
        return PM_OK;
    }
    double emit_max = pw / (2.0 * c->photon_rays);
    auto_window sub;
    float *pa_s = NULL, *pb_s = NULL;
    double ms2;
    pm_status st = auto_sub_window(c, sw, sh, &sub, &pa_s, &pb_s, &ms2, err);
    if (st != PM_OK) return st;
    size_t ns = sub.n;
    auto_opts po = {0};
    po.photon_div = PHOTON_DIV;
    po.max_emitted = (uint64_t)emit_max;
    po.fg_rays = fgp;
    po.photon_rays = c->photon_rays;
    auto_img ma = {0}, mb = {0};
    if ((st = auto_pilot(c->job, &sub, "photonmap", 1, c->seed_a, &po, &ma, err)) != PM_OK ||
        (st = auto_pilot(c->job, &sub, "photonmap", 1, c->seed_b, &po, &mb, err)) != PM_OK)
        goto out;
    out->work = AUTO_PM_OVERHEAD * (ma.work + mb.work), out->wall = ma.wall + mb.wall;
    c->spent += out->work;
    out->ran = true;
    double u;
    double d2 = auto_msd(ma.img[0], mb.img[0], ns, &u);
    /* gather noise (most of one pass's) falls like 1/fg_rays: the job gathers fg/fgp more */
    double rel = 0.5 * d2 / ms2 * (double)fgp / (double)fg;
    auto_bias bs;
    auto_bias_vs(ma.img[0], mb.img[0], pa_s, pb_s, sw, sh, AUTO_BIAS_BLOCK, ms2, &bs);
    double sys = bs.sys, sys_hi = bs.hi;
    double photons = 0.5 * (ma.photons + mb.photons);
    /* the job: its full map first, then per sample its gather (at fg rays, not fgp) */
    double fixed = AUTO_PM_OVERHEAD * c->photon_rays * photons * PHOTON_DIV;
    double per = AUTO_PM_OVERHEAD * 0.5 * (ma.rays + mb.rays) / ((double)sw * sh) * (double)fg / (double)fgp;
    out->spp_at = c->budget > 0.0 ? fmax(1.0, (c->work_budget - fixed) / (per * c->npx_full)) : (double)rs->spp;
    /* one set of maps: the bias does not fall with samples; charged with its bound */
    double b_hi2 = fmax(sys_hi, 0.0) / PHOTON_DIV;
    double rim2;
    combine(out, auto_rim_adjust(c, AUTO_RIM_PATH, sub.x0, sub.y0, sub.x1, sub.y1, ms2, rel, 1.0, 1.0 / out->spp_at, out->spp_at, &rim2),
            u, b_hi2, 0.0);
    if (out->bias > AUTO_PM_BIAS_MAX) out->skip = "its bias bound is not below 2%";
    pm_stats_decide(c->stt, "auto: photonmap pilot on %dx%d, %.0f photons a map: squared rel. bias %.3g, 2-sigma bound %.3g%s", sw,
                    sh, photons, sys, sys_hi, sys_hi > 4.0 * fmax(sys, 0.0) ? " (not resolved: charged with the bound)" : "");
out:
    auto_img_free(&ma), auto_img_free(&mb);
    free(pa_s), free(pb_s);
    return st;
}

/* The job's per-pass stored photons: the automatic counts of photonmap_progressive.c, halved
 * (as resolve.c halves them in time) until a pass's photons fit PROG_PASS_SHARE of the budget,
 * here in counted work. */
static void prog_job_counts(const auto_ctx *c, uint64_t *g, uint64_t *cs)
{
    const pm_render_settings *rs = &c->job->settings;
    int W, H;
    pm_scene_image_size(c->job->scene, &W, &H);
    uint64_t fg, fc;
    pm_pm_progressive_auto_photons(W, H, &fg, &fc);
    bool auto_g = rs->photons_auto && !(rs->photons_given & PM_GIVEN_GLOBAL);
    bool auto_c = rs->photons_auto && !(rs->photons_given & PM_GIVEN_CAUSTIC);
    *g = auto_g ? fg : rs->photons.global;
    *cs = auto_c ? fc : rs->photons.caustic;
    if (c->budget <= 0.0) return;
    double share = PROG_PASS_SHARE * AUTO_RAYS_PER_S * c->budget, gs = c->global_share > 0.0 ? c->global_share : 1.0;
    for (;;) {
        double cost = AUTO_PROG_OVERHEAD * c->photon_rays * ((double)*g + (double)*cs) / gs;
        bool hg = auto_g && *g / 2 >= PROG_JOB_MIN_GLOBAL, hc = auto_c && *cs / 2 >= PROG_JOB_MIN_CAUSTIC;
        if (cost <= share || (!hg && !hc)) break;
        if (hg) *g /= 2;
        if (hc) *cs /= 2;
    }
}

/* Progressive photonmap's camera-side rays of a pilot in path-ray units before
 * AUTO_PROG_OVERHEAD (which prices its kd-tree builds and look-ups): the lookup regions'
 * short rays at AUTO_REGION_RAY each and the extra eye chains' rays at AUTO_CHAIN_RAY, not at
 * the overhead. */
static double prog_cam_rays(const auto_img *a)
{
    return a->rays - a->short_rays * (1.0 - AUTO_REGION_RAY / AUTO_PROG_OVERHEAD) - a->chain_rays * (1.0 - AUTO_CHAIN_RAY / AUTO_PROG_OVERHEAD);
}

/* A progressive pilot's counted work: its camera side and its photons at the overhead. */
static double prog_work(const auto_img *a, double photon_rays)
{
    return AUTO_PROG_OVERHEAD * (prog_cam_rays(a) + photon_rays * a->photons);
}

pm_status auto_cand_progressive(auto_ctx *c, auto_cand *out, pm_error *err)
{
    const pm_render_settings *rs = &c->job->settings;
    const pm_photon_settings *ps = &rs->photons;
    memset(out, 0, sizeof *out);
    uint64_t jg, jc;
    prog_job_counts(c, &jg, &jc);
    bool dlt = false, nond = false, tr = false, blk = false;
    pm_photon_needs pn = pm_pm_scene_needs(c->job->scene, ps, &nond, &dlt, &tr, &blk);
    if (!pn.caustic) jc = 0;
    if (!pn.global) jg = 0;
    int gr = ps->progressive_gather_rays > 0 ? ps->progressive_gather_rays : 4;
    /* a gather ray: its rays, a light sample and a bounce per passed near hit, and its global
     * lookup's region (PM_REGION_SECTORS + 1 rays, photonmap_progressive.c). Not in the bound:
     * the lookup's support cut after it (4 to 8 probes, 4 bisection steps where the surface
     * ends: pm_region_cut_support), which the cost probe below measures with the rest; a bound
     * at its worst case (40 more rays) would put most pilots over the cap. */
    double pass_base = (3.0 + rs->shadow_rays +
                        (double)gr * (2.0 + 2.0 * PM_FG_CLOSE_DEPTH + (PM_REGION_SECTORS + 1.0) * AUTO_REGION_RAY / AUTO_PROG_OVERHEAD)) *
                       1.25;
    /* with delta surfaces, camera chains a pixel through them (eye_split.c; a few rays each,
     * priced at AUTO_CHAIN_RAY: plain ray casts, no look-ups): in the bound, so that the cost
     * probe below measures them. The bound counts PM_MAX_EYE_SPLIT a pass, what a first pass
     * takes; in the pilot's second pass a pixel whose chains saw a light takes up to
     * PM_MAX_EYE_SPLIT_SEEN. Bounding every pixel by that put glass's pilot over the cap,
     * where 17% of the pixels behind glass see a light (a second pass's chains ~1.5x the
     * first's, ~1.15x the pair): PROG_COST_MARGIN covers that, and the pilot's work is said
     * against its cap in the decisions. */
    double first_chains = dlt ? PM_MAX_EYE_SPLIT * 4.0 * 1.25 * AUTO_CHAIN_RAY / AUTO_PROG_OVERHEAD : 0.0;
    double per_px_bound = (pass_base + first_chains) * PROG_PASSES;
    /* the pilot's per-pass maps: the job's divided by a power of two, at the largest window
     * that fits with the least of them, then as many as fit there */
    double gs = c->global_share > 0.0 ? c->global_share : 1.0;
    uint64_t pg_min = jg, pc_min = jc;
    while (pg_min / 2 >= PROG_MIN_GLOBAL) pg_min /= 2;
    while (pc_min / 2 >= PROG_MIN_CAUSTIC) pc_min /= 2;
    int sw, sh;
    double pw;
    /* The bound (every gather ray passing PM_FG_CLOSE_DEPTH near hits) is 3-6x what a camera
     * path costs on the bench scenes (6-11.5 rays a pass against 35) and squeezed the pilot to
     * 12x12, where its bias against path's pilot could not be resolved (gap: ±156%). If the
     * bound does not fit the path window, one pass on a PROBE_SIDE window with the least photons
     * measures the cost, and the pair is sized at PROG_COST_MARGIN times that (as path's pilot
     * is sized from the probe's measured rays a sample). */
    double fixed_min = 2.0 * PROG_PASSES * c->photon_rays * (double)pg_min / gs;
    if (AUTO_PROG_OVERHEAD * (2.0 * c->ww * c->wh * per_px_bound + fixed_min) > c->cap - c->spent && c->ww > PROBE_SIDE &&
        c->wh > PROBE_SIDE) {
        double probe_bound = AUTO_PROG_OVERHEAD * ((double)PROBE_SIDE * PROBE_SIDE * per_px_bound / PROG_PASSES + fixed_min / 4.0);
        if (probe_bound <= 0.2 * (c->cap - c->spent)) {
            auto_window pw_win;
            pm_status qs = probe_window(c, &pw_win, err);
            if (qs != PM_OK) return qs;
            auto_opts qo = {0};
            qo.progressive = true;
            qo.prog_global = pg_min ? pg_min : 1, qo.prog_caustic = pc_min;
            qo.photon_rays = c->photon_rays;
            qo.max_emitted = (uint64_t)fmax(1.0, fixed_min / (4.0 * c->photon_rays));
            auto_img q = {0};
            if ((qs = auto_pilot(c->job, &pw_win, "photonmap", 1, c->seed_a ^ 0x2545f4914f6cdd1dULL, &qo, &q, err)) != PM_OK) return qs;
            double w = prog_work(&q, c->photon_rays);
            c->spent += w, out->work += w, out->wall += q.wall;
            double meas = prog_cam_rays(&q) / ((double)PROBE_SIDE * PROBE_SIDE) * PROG_PASSES * PROG_COST_MARGIN;
            auto_img_free(&q);
            { /* measured, also above the bound: the pilot must fit what it will cast */
                pm_stats_decide(c->stt, "auto: progressive photonmap cost probe: %.1f camera rays a pixel a pass (bound %.0f); the pilot is "
                                "sized at %.1fx that", meas / (PROG_PASSES * PROG_COST_MARGIN), per_px_bound / PROG_PASSES, PROG_COST_MARGIN);
                per_px_bound = meas;
            }
        }
    }
    if (!pilot_fit(c, per_px_bound, fixed_min, AUTO_PROG_OVERHEAD, PROG_MIN_SIDE, &sw, &sh, &pw)) {
        out->skip = "over the pilot cap";
        return PM_OK;
    }
    uint64_t pg = jg, pc = jc;
    while (2.0 * PROG_PASSES * c->photon_rays * (double)pg / gs > pw && (pg / 2 >= PROG_MIN_GLOBAL || pc / 2 >= PROG_MIN_CAUSTIC)) {
        if (pg / 2 >= PROG_MIN_GLOBAL) pg /= 2;
        if (pc / 2 >= PROG_MIN_CAUSTIC) pc /= 2;
    }
    auto_window sub;
    float *pa_s = NULL, *pb_s = NULL;
    double ms2;
    pm_status st = auto_sub_window(c, sw, sh, &sub, &pa_s, &pb_s, &ms2, err);
    if (st != PM_OK) return st;
    size_t ns = sub.n;
    auto_opts po = {0};
    po.progressive = true;
    po.prog_global = pg ? pg : 1, po.prog_caustic = pc;
    po.photon_rays = c->photon_rays;
    /* emitted photons bounded so the pair's photons stay within the cap left (x PROG_PASSES) */
    po.max_emitted = (uint64_t)fmax(1.0, pw / (2.0 * PROG_PASSES * c->photon_rays));
    auto_img a = {0}, b = {0};
    if ((st = auto_pilot(c->job, &sub, "photonmap", PROG_PASSES, c->seed_a, &po, &a, err)) != PM_OK ||
        (st = auto_pilot(c->job, &sub, "photonmap", PROG_PASSES, c->seed_b, &po, &b, err)) != PM_OK)
        goto out;
    double wk = prog_work(&a, c->photon_rays) + prog_work(&b, c->photon_rays);
    out->work += wk, out->wall += a.wall + b.wall;
    c->spent += wk;
    out->ran = true;
    double u;
    double d2 = auto_msd(a.img[0], b.img[0], ns, &u);
    double rel = 0.5 * d2 / ms2;
    auto_bias bs;
    auto_bias_vs(a.img[0], b.img[0], pa_s, pb_s, sw, sh, AUTO_BIAS_BLOCK, ms2, &bs);
    /* the job per pass: its photons (the pilot's emitted per stored, at the job's counts) and
     * its camera paths over the whole image */
    double emit_pass = 0.5 * (a.photons + b.photons) / PROG_PASSES;
    double div = (double)(jg + jc) / (double)(pg + pc);
    double cam_px = 0.5 * (prog_cam_rays(&a) + prog_cam_rays(&b)) / ((double)PROG_PASSES * sw * sh);
    /* the eye chains are cast where the camera sees delta surfaces: the centred window (a glass
     * object in view) holds more of those than the image. Their rays are scaled to the image by
     * the share of the rim probe's first hits that go on through a delta surface, over the image
     * against over the window (bench glass: 12% of the image's pixels, most of the window's) */
    double chain_px = 0.5 * (a.chain_rays + b.chain_rays) * (AUTO_CHAIN_RAY / AUTO_PROG_OVERHEAD) / ((double)PROG_PASSES * sw * sh);
    double sh_img = auto_rim_chain_share(&c->rim, 0, 0, c->W, c->H), sh_win = auto_rim_chain_share(&c->rim, sub.x0, sub.y0, sub.x1, sub.y1);
    double chain_scale = chain_px > 0.0 && sh_img >= 0.0 && sh_win > 0.0 ? sh_img / sh_win : 1.0; /* no grid point: as measured */
    cam_px += chain_px * (chain_scale - 1.0);
    double per_pass = AUTO_PROG_OVERHEAD * (c->photon_rays * emit_pass * div + cam_px * c->npx_full);
    double N = c->budget > 0.0 ? fmax(1.0, c->work_budget / per_pass) : (double)rs->spp;
    out->spp_at = N;
    double alpha = (double)ps->progressive_alpha, grow = N / (double)PROG_PASSES;
    /* variance ~ passes^−α (the shrinking radii, Knaus & Zwicker 2011; the gather's own noise
     * falls faster), bias linear in the radius: r² ∝ 1/photons a pass (the pilot's maps are
     * div times smaller) times the shrink s_N² / s_P² */
    double rim2, f_dir;
    double law = consistent_law(&a, &b, ns, grow, alpha, &f_dir);
    double n2 = auto_rim_adjust(c, AUTO_RIM_PASS, sub.x0, sub.y0, sub.x1, sub.y1, ms2, rel, PROG_PASSES, law, N, &rim2);
    double shrink = pm_pm_progressive_scale2((int)fmin(N, 1e6) - 1, alpha) / pm_pm_progressive_scale2(PROG_PASSES - 1, alpha);
    double b2, sd_b2;
    charge_bias(&bs, fmin(shrink, 1.0) / div, &b2, &sd_b2);
    combine(out, n2, u, b2, sd_b2);
    pm_stats_decide(c->stt, "auto: progressive photonmap pilot on %dx%d, %d passes of %llu + %llu photons, %.1f camera rays a pixel a "
                    "pass: rel. noise² %.3g (±%.0f%%, %.0f%% direct), squared rel. bias %.3g ±%.3g", sw, sh, PROG_PASSES,
                    (unsigned long long)pg, (unsigned long long)pc, cam_px, rel, 100.0 * u, 100.0 * f_dir, bs.sys, bs.sd);

    /* (one decision: a job has PM_MAX_DECISIONS, and the chosen method's own come after these) */
    char chains[80] = "";
    if (chain_px > 0.0)
        snprintf(chains, sizeof chains, "; eye chains %.1f/px x%.2f (delta %.0f%% vs %.0f%%)", chain_px, chain_scale,
                 100.0 * sh_img, 100.0 * sh_win);
    pm_stats_decide(c->stt, "auto: progressive photonmap at the job: %llu + %llu photons a pass, %.0f passes, bias %.3g, emitter rim %.3g%s",
                    (unsigned long long)jg, (unsigned long long)jc, N, out->bias, sqrt(rim2), chains);
out:
    auto_img_free(&a), auto_img_free(&b);
    free(pa_s), free(pb_s);
    return st;
}
