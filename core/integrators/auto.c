/* auto.c — the `auto` integrator (the default when a job names none): from the scene's
 * structure and a short deterministic pilot it picks path, photonmap (progressive under a
 * budget) or sppm for the job, and the job then runs as the chosen integrator
 * (pm_render_resolve calls pm_auto_choose before anything is keyed, so job->settings.integrator
 * names the method that actually renders, and the daemon keys and caches photon maps only when
 * photonmap with one set of maps was chosen). This file owns the stages and the choice;
 * auto_pilot.c one pilot render and the statistics of pilot images; auto_predict.c the photon
 * candidates' pilots and predictions; auto_rim.c the emitter-rim probe.
 *
 * Cost. Everything is measured in counted work, never in wall time, so that the choice (and so
 * the pixels) does not depend on machine load or thread count: rays cast (primary, shadow,
 * bounce) plus a price per emitted photon. A budget of B seconds is worth AUTO_RAYS_PER_S·B
 * of work (a nominal rate, 2e6 rays/s: a 2-core machine under moderate load, auto_internal.h; a
 * constant, so every node of a farm split makes the same choice); the pilot may spend at most
 * PILOT_SHARE of it, and the job's samples and passes are predicted from the rest. Without a budget it
 * may spend PILOT_SHARE of the work a path-traced job at the job's spp would take, and never
 * more than PILOT_CAP_ABS. Every stage's cost is bounded before it runs (photon counts by
 * construction, camera rays from the measured rays per sample); a stage that does not fit the
 * cap left is skipped and the decision says so.
 *
 * Stages (all on one centred window of the image, long side at most PILOT_SIDE pixels):
 *  0. structure: lights with no power -> path; specular (delta) surfaces in the scene?
 *  1. probe: path, 1 spp: rays per sample, which sizes everything else; a photon probe: stored
 *     hits per emitted photon, which prices photons.
 *  2. path, two seeds: its relative noise n² = mean((a−b)²)/2 / mean² (with the standard error
 *     of that estimate), its layers. If the scene has no specular surface (no caustic paths)
 *     and the direct layer holds most of the light and of path's noise, photon maps could only
 *     smooth the small indirect part: path, and the photon pilots are skipped.
 *  2b. the rim of emitters in view (auto_rim.c), over the whole image: anti-aliasing noise that
 *     falls only with camera samples (path's spp, the photon methods' passes) and that the
 *     centred window rarely sees; every prediction adds the image's rim at its own sample count.
 *  3. the photon candidates (auto_predict.c): sppm; photonmap as it will run — progressive
 *     (photons.progressive on, or auto under a budget: consistent, its error keeps falling) or
 *     with one set of maps (biased: must bound its bias below 2%). Progressive photonmap's
 *     extra eye chains through delta surfaces (eye_split.c) are counted on their own and priced
 *     as plain rays, and scaled from the pilot window to the image by the rim probe's share of
 *     first hits on delta surfaces; their effect on noise is in the pilot's images (it runs
 *     them).
 *
 * The choice. Each candidate predicts its relative error at the job, sqrt(noise² + bias²),
 * with a 1-sigma relative uncertainty (the standard errors of the pilot's noise and bias
 * estimates, and a model term for extrapolating a two-pass pilot). path's prediction is the
 * most certain (exactly 1/√samples from its own noise); for the choice it is the quieter half
 * of its pilot window's when the two halves differ beyond their noise (a firefly caught in a
 * few pixels is no evidence against path). A photon candidate replaces path only when its predicted gain is significant: the log
 * of path's prediction over its own is at least AUTO_Z standard deviations of that difference
 * (the two predictions' relative uncertainties in quadrature: auto_gain_sigmas) — on a scene
 * nobody tuned for, a wrong photon method costs more than a missed small gain — and among
 * those the lowest prediction wins (ties: sppm, then photonmap). Until 2026-12-18 it took
 * each side's own AUTO_Z-sigma bound and asked them not to overlap, a test at up to 2.8 sigma
 * of the difference; it left progressive photonmap out on bench glass at 5 s (predicted 2.3-3.3x
 * below path, measured 1.9x) on two seeds of three. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "auto_internal.h"
#include "photon_common.h"
#include "pm_light.h"
#include "pm_sampling.h"
#include "pm_integrator.h"

enum { PILOT_SIDE = 48, MIN_SIDE = 8, PATH_SPP = 4, NCAND = 3 };
#define PROBE_HITS_BOUND 16.0   /* stored hits per photon assumed when bounding the probe */
#define PHOTON_RAYS 3.0         /* work of one emitted photon before the probe prices it, in rays */
#define PILOT_SHARE 0.05        /* of the job's work */
#define PILOT_CAP_ABS 4.0e5     /* without a budget: at most this many rays (0.2 nominal seconds) */
#define RPS_BOUND 32.0          /* rays per path sample assumed before the probe measures it */
#define PROBE_PHOTONS 1024.0    /* photon probe: stored hits per emitted photon */
/* sppm: a photon's deposit into the visible points' grid, in rays. Calibrated on the 20-s
 * back-to-back runs of tests/bench/auto_compare.sh (docs/BENCHMARKS.md, auto section): the
 * passes sppm reached against path's samples, each against its prediction, put it at 1.1
 * (gap, glass) to 2.4 (cornell-empty) with photons at 1 + hits rays; 5-s runs, where scene
 * loading takes half the budget, said less and are not used. */
#define SPPM_DEPOSIT 1.5
#define DIRECT_DOMINANT 0.7     /* stage 2's rule-out: direct share of light and of noise */
#define RIM_SHARE 0.1           /* the emitter-rim probe: at most this share of the cap */

static const char *const cand_name[NCAND] = {"path", "sppm", "photonmap"};
enum { C_PATH = 0, C_SPPM = 1, C_PM = 2 };

double auto_gain_sigmas(double pred, double unc, double ref, double ref_unc)
{
    if (!(pred > 0.0) || !(ref > 0.0)) return pred > 0.0 ? -INFINITY : INFINITY;
    double sd = sqrt(unc * unc + ref_unc * ref_unc);
    return sd > 0.0 ? log(ref / pred) / sd : (ref > pred ? INFINITY : -INFINITY);
}

bool auto_halves_disagree(double q0, double q1, double u)
{
    double lo = fmin(q0, q1), hi = fmax(q0, q1);
    if (!(hi > 0.0)) return false;
    if (!(lo > 0.0)) return true;
    return log(hi / lo) > AUTO_Z * 2.0 * u;
}

pm_status pm_auto_choose(pm_render_job *job, pm_error *err)
{
    pm_render_settings *rs = &job->settings;
    const pm_scene *scene = job->scene;
    pm_render_stats *stt = &job->stats;
    int W, H;
    pm_scene_image_size(scene, &W, &H);
    double npx_full = (double)W * (double)H;
    double budget = rs->stop.max_seconds > 0.0f ? (double)rs->stop.max_seconds : 0.0;
    int64_t t0 = pm_now_ns();
    auto_ctx c;
    memset(&c, 0, sizeof c);
    c.job = job, c.stt = stt, c.npx_full = npx_full, c.budget = budget, c.W = W, c.H = H;
    c.work_budget = AUTO_RAYS_PER_S * budget * (1.0 - PM_BUDGET_PREP_SHARE);
    c.cap = budget > 0.0 ? PILOT_SHARE * AUTO_RAYS_PER_S * budget : PILOT_CAP_ABS;
    c.seed_a = rs->seed, c.seed_b = rs->seed ^ 0x9e3779b97f4a7c15ULL;
    const char *pick = "path";
    char why[600] = "";
    auto_img pa = {0}, pb = {0}, probe = {0};
    auto_cand cd[NCAND];
    memset(cd, 0, sizeof cd);
    pm_status st = PM_OK;
    int side = 0;
    double path_wall = 0.0;
    /* photonmap runs progressive with a budget (photons.progressive auto) or when asked to */
    int pmode = rs->photons.progressive;
    bool prog = pmode == PM_PROGRESSIVE_ON || (pmode == PM_PROGRESSIVE_AUTO && (budget > 0.0 || rs->stop.target_error > 0.0f));

    /* 0. structure */
    bool nondelta = false, delta = false, transmission = false, black = false;
    (void)pm_pm_scene_needs(scene, &rs->photons, &nondelta, &delta, &transmission, &black);
    if (black) {
        snprintf(why, sizeof why, "the lights emit no power");
        goto chosen;
    }

    /* 1. probe: path at 1 spp on a window whose cost is bounded by RPS_BOUND rays a sample */
    double sample_cap = budget > 0.0 ? c.cap / RPS_BOUND : PILOT_SHARE * npx_full * (double)rs->spp;
    double probe_px = fmin(sample_cap, c.cap / RPS_BOUND) / 8.0;
    side = PILOT_SIDE;
    while (side > MIN_SIDE && (double)side * side > probe_px) side /= 2;
    c.ww = W < side ? W : side, c.wh = H < side ? H : side;
    if ((double)c.ww * c.wh > probe_px) {
        snprintf(why, sizeof why, "the job is too small for a pilot (%.3g samples; %.0f%% of them would not fill a %dx%d probe)",
                 npx_full * rs->spp, 100.0 * PILOT_SHARE, MIN_SIDE, MIN_SIDE);
        c.ww = c.wh = 0;
        goto chosen;
    }
    auto_window *win = &c.win;
    win->x0 = (W - c.ww) / 2, win->y0 = (H - c.wh) / 2, win->x1 = win->x0 + c.ww, win->y1 = win->y0 + c.wh;
    win->n = (size_t)c.ww * (size_t)c.wh * 3;
    auto_opts po = {0};
    po.photon_rays = PHOTON_RAYS;
    if ((st = auto_pilot(job, win, "path", 1, rs->seed ^ 0x5851f42d4c957f2dULL, &po, &probe, err)) != PM_OK) goto fail;
    c.spent += probe.work;
    path_wall += probe.wall;
    double rps = probe.rays / ((double)c.ww * c.wh); /* path rays per sample */
    auto_img_free(&probe);
    if (budget <= 0.0) c.cap = fmin(c.cap, PILOT_SHARE * rps * npx_full * (double)rs->spp);

    /* 1b. photon probe: PROBE_PHOTONS photons of the scene's own trace; stored (diffuse)
     * hits per emitted photon price a photon in both photon methods: one ray per segment (and
     * for sppm a deposit into the visible points' grid, SPPM_DEPOSIT rays, at each) */
    double hits = 1.0;
    c.global_share = 1.0;
    if (PROBE_PHOTONS * (1.0 + PROBE_HITS_BOUND) <= 0.2 * (c.cap - c.spent)) {
        pm_photon_settings pps = rs->photons;
        pps.global = pps.caustic = (uint64_t)PROBE_PHOTONS * (uint64_t)(pps.max_depth + 2);
        pps.max_emitted = (uint64_t)PROBE_PHOTONS;
        pps.importons = 0, pps.irradiance_stride = 0, pps.shadow = 0;
        pm_photon_needs pn = pm_pm_scene_needs(scene, &pps, &nondelta, &delta, &transmission, &black);
        pn.shadow = false;
        struct pm_photon_maps *pmaps = NULL;
        if (pn.global || pn.caustic) {
            if ((st = pm_photon_maps_build(scene, &pps, rs->seed, pn, job->pool, NULL, &pmaps, err)) != PM_OK) goto fail;
            double e = pmaps->emitted ? (double)pmaps->emitted : 1.0;
            double ng = pmaps->global ? (double)pm_photon_map_count(pmaps->global) : 0.0;
            double nc = pmaps->caustic ? (double)pm_photon_map_count(pmaps->caustic) : 0.0;
            hits = (ng + nc) / e;
            if (ng > 0.0) c.global_share = ng / e;
            c.spent += e * (1.0 + hits);
            pm_photon_maps_free(pmaps);
        }
    }
    c.photon_rays = 1.0 + hits, c.sppm_photon_rays = 1.0 + hits * (1.0 + SPPM_DEPOSIT);

    /* 2. path, two seeds: the largest window (up to PILOT_SIDE) and spp (up to PATH_SPP) whose
     * pair fits 30% of the cap */
    side = PILOT_SIDE;
    int psp = PATH_SPP;
    for (;;) {
        c.ww = W < side ? W : side, c.wh = H < side ? H : side;
        if (2.0 * psp * (double)c.ww * c.wh * rps * 1.25 <= 0.3 * c.cap - c.spent || (side <= MIN_SIDE && psp == 1)) break;
        if (psp > 1) psp /= 2;
        else side /= 2;
    }
    if (2.0 * psp * (double)c.ww * c.wh * rps * 1.25 > c.cap - c.spent) {
        snprintf(why, sizeof why, "the pilot cap (%.3g rays) leaves no room for a path pilot after the probe (%.3g rays; %.1f rays per sample)",
                 c.cap, c.spent, rps);
        goto chosen;
    }
    win->x0 = (W - c.ww) / 2, win->y0 = (H - c.wh) / 2, win->x1 = win->x0 + c.ww, win->y1 = win->y0 + c.wh;
    win->n = (size_t)c.ww * (size_t)c.wh * 3;
    size_t n = win->n;
    c.npx_pilot = (double)c.ww * c.wh;
    if ((st = auto_pilot(job, win, "path", psp, c.seed_a, &po, &pa, err)) != PM_OK ||
        (st = auto_pilot(job, win, "path", psp, c.seed_b, &po, &pb, err)) != PM_OK)
        goto fail;
    c.spent += pa.work + pb.work;
    path_wall += pa.wall + pb.wall;
    double m = 0.5 * (auto_mean(pa.img[0], n) + auto_mean(pb.img[0], n));
    c.m2 = m > 0.0 ? m * m : 1.0;
    double u_path;
    c.pd2 = auto_msd(pa.img[0], pb.img[0], n, &u_path); /* = 2 x one render's noise variance */
    double path_rel = 0.5 * c.pd2 / c.m2;
    /* layers: light and noise in direct+specular (what photon maps do not replace) */
    double e_dir = 0.0, e_all = 0.0, v_dir = 0.0, v_all = 0.0;
    for (int l = 1; l < AUTO_NL; l++) {
        if (!pa.img[l] || !pb.img[l]) continue;
        double e = 0.5 * (auto_mean(pa.img[l], n) + auto_mean(pb.img[l], n)), v = auto_msd(pa.img[l], pb.img[l], n, NULL);
        e_all += e, v_all += v;
        if (l == PM_LAYER_DIRECT || l == PM_LAYER_SPECULAR) e_dir += e, v_dir += v;
    }
    double dir_share = e_all > 0.0 ? e_dir / e_all : 1.0, dir_noise = v_all > 0.0 ? v_dir / v_all : 1.0;
    c.pa = pa.img[0], c.pb = pb.img[0];

    /* path at the job: noise exactly 1/sqrt(samples); uncertain only by its pilot's estimate */
    double per_px = 0.5 * (pa.rays + pb.rays) / ((double)psp * c.npx_pilot);
    cd[C_PATH].ran = true;
    cd[C_PATH].spp_at = budget > 0.0 ? fmax(1.0, c.work_budget / (per_px * npx_full)) : (double)rs->spp;
    cd[C_PATH].noise = cd[C_PATH].pred = sqrt(path_rel * psp / cd[C_PATH].spp_at);
    cd[C_PATH].unc = 0.5 * u_path;
    cd[C_PATH].work = pa.work + pb.work;

    if (!delta && dir_share >= DIRECT_DOMINANT && dir_noise >= DIRECT_DOMINANT) {
        cd[C_PM].skip = cd[C_SPPM].skip = "ruled out";
        snprintf(why, sizeof why, "no specular surface, direct light dominates (%.0f%% of light, %.0f%% of path's noise; photon maps "
                 "only replace the rest); path's rel. error %.3g", 100.0 * dir_share, 100.0 * dir_noise, cd[C_PATH].pred);
        goto chosen;
    }

    /* 2b. the rim of emitters seen directly, over the whole image (auto_rim.c): its noise falls
     * only with camera samples, which the methods get in different numbers, and the centred
     * window rarely sees it. A step of a quarter of the window's mean counts as a rim. */
    {
        double share = fmin(RIM_SHARE * c.cap, 0.5 * (c.cap - c.spent));
        if ((st = auto_rim_probe(job, 0.25 * sqrt(c.m2), share, &c.rim, err)) != PM_OK) goto fail;
        c.spent += c.rim.work;
        if (c.rim.ran)
            pm_stats_decide(stt, "auto: emitter rim probe (grid %d px): %zu candidate pixels, %zu rim pixels measured, %.0f rays; its rel. "
                            "noise² at 1 sample %.3g (path's sampler), %.3g (a pass's)", c.rim.grid, c.rim.candidates, c.rim.n, c.rim.work,
                            auto_rim_mse(&c.rim, AUTO_RIM_PATH, 0, 0, W, H, 1.0) / c.m2, auto_rim_mse(&c.rim, AUTO_RIM_PASS, 0, 0, W, H, 1.0) / c.m2);
        else
            pm_stats_decide(stt, "auto: emitter rim probe not run (its grid does not fit %.0f rays)", share);
    }
    /* path: noise and rim at its samples */
    double law_path = (double)psp / cd[C_PATH].spp_at, rim_path = 0.0;
    double n2_path = auto_rim_adjust(&c, AUTO_RIM_PATH, win->x0, win->y0, win->x1, win->y1, c.m2, path_rel, psp, law_path,
                                     cd[C_PATH].spp_at, &rim_path);
    double seen_path = c.rim.ran ? auto_rim_mse(&c.rim, AUTO_RIM_PATH, win->x0, win->y0, win->x1, win->y1, psp) / c.m2 : 0.0;
    cd[C_PATH].noise = cd[C_PATH].pred = sqrt(n2_path);
    /* path's prediction for the choice. A noise estimate that one half of the window does not
     * reproduce is no evidence: rare bright paths (caustics through glass) caught in a few
     * pixels make path look several times worse than its job will be (bench glass at 20 s: one
     * half's noise 336x the other's). When the halves differ by more than AUTO_Z standard
     * deviations of their log ratio (each half's relative standard error is √2 u_path, so the
     * log ratio's is 2 u_path), the quieter half's prediction is used, with its uncertainty.
     * Not otherwise: the smaller of two noisy halves reads low by construction. */
    double path_ref = cd[C_PATH].pred, path_unc = cd[C_PATH].unc;
    if (c.wh >= 2) {
        size_t half = (size_t)(c.wh / 2) * (size_t)c.ww * 3;
        double q0 = auto_msd(pa.img[0], pb.img[0], half, NULL), q1 = auto_msd(pa.img[0] + (n - half), pb.img[0] + (n - half), half, NULL);
        double quiet = sqrt(fmax(0.5 * fmin(q0, q1) / c.m2 - seen_path, 0.0) * law_path + rim_path);
        double ratio = fmin(q0, q1) > 0.0 ? fmax(q0, q1) / fmin(q0, q1) : INFINITY;
        if (quiet < path_ref && auto_halves_disagree(q0, q1, u_path)) {
            pm_stats_decide(stt, "auto: path's prediction for the choice %.3g from the quieter half of its pilot window (the other half's noise is "
                            "%.1fx, over %.0f sigma)", quiet, ratio, AUTO_Z);
            path_ref = quiet, path_unc = 0.5 * sqrt(2.0) * u_path;
        }
    }

    /* 3. the photon candidates, within the cap left */
    if ((st = auto_cand_sppm(&c, &cd[C_SPPM], err)) != PM_OK) goto fail;
    if ((st = (prog ? auto_cand_progressive : auto_cand_photonmap)(&c, &cd[C_PM], err)) != PM_OK) goto fail;

    {
        int best = C_PATH;
        char notes[2][200] = {"", ""};
        for (int k = C_SPPM; k < NCAND; k++) {
            auto_cand *q = &cd[k];
            if (!q->ran || q->skip) continue;
            /* robust: its predicted gain over path is AUTO_Z sigmas of the two predictions */
            double z = auto_gain_sigmas(q->pred, q->unc, path_ref, path_unc);
            if (z < AUTO_Z) {
                snprintf(notes[k - 1], sizeof notes[k - 1], "auto: not %s: predicted %.3g against path's %.3g, a gain of %.2f sigma "
                         "(needs %.0f; uncertainties %.0f%%, %.0f%%)", cand_name[k], q->pred, path_ref, z, AUTO_Z, 100.0 * q->unc,
                         100.0 * path_unc);
                continue;
            }
            if (q->pred < cd[best].pred) best = k;
        }
        pick = cand_name[best];
        char at[32], parts[NCAND][120];
        if (budget > 0.0) snprintf(at, sizeof at, "at %.3g s", budget);
        else snprintf(at, sizeof at, "at %d spp", rs->spp);
        for (int k = 0; k < NCAND; k++) {
            const char *nm = k == C_PM && prog ? "photonmap (progressive)" : cand_name[k];
            if (cd[k].ran) snprintf(parts[k], sizeof parts[k], "%s %.3g ±%.0f%% (bias %.3g%s)", nm, cd[k].pred, 100.0 * cd[k].unc,
                                    cd[k].bias, cd[k].skip ? ", over 2%: not a candidate" : "");
            else snprintf(parts[k], sizeof parts[k], "%s %s", nm, cd[k].skip ? cd[k].skip : "not run");
        }
        snprintf(why, sizeof why, "predicted rel. error %s: %s, %s, %s", at, parts[C_PATH], parts[C_SPPM], parts[C_PM]);
        for (int k = 0; k < 2; k++)
            if (notes[k][0]) pm_stats_decide(stt, "%s", notes[k]);
        pm_stats_decide(stt, "auto: predicted spp (sppm, progressive photonmap: passes) path %.0f, sppm %.0f, photonmap %.0f; light %.0f%% "
                        "direct, path's noise %.0f%% direct; %.2f stored hits a photon", cd[C_PATH].spp_at, cd[C_SPPM].ran ? cd[C_SPPM].spp_at : 0.0,
                        cd[C_PM].ran ? cd[C_PM].spp_at : 0.0, 100.0 * dir_share, 100.0 * dir_noise, hits);
    }

chosen:
    pm_stats_decide(stt, "auto: chose %s - %s", pick, why);
    pm_stats_decide(stt, "auto: pilot work %.0f rays of a cap of %.0f (%.0f%% of %s %.3g million%s); window %dx%d", c.spent, c.cap,
                    100.0 * PILOT_SHARE, budget > 0.0 ? "the budget at a nominal" : "the path job, at most",
                    1e-6 * (budget > 0.0 ? AUTO_RAYS_PER_S : PILOT_CAP_ABS), budget > 0.0 ? " rays/s" : " rays", c.ww, c.wh);
    pm_stats_decide(stt, "auto: pilot wall time %.3f s (path %.2f, sppm %.2f, photonmap %.2f; not used for the choice)",
                    (double)(pm_now_ns() - t0) * 1e-9, path_wall, cd[C_SPPM].wall, cd[C_PM].wall);
    pm_stats_decide(stt, "auto: pilot work: path %.0f, sppm %.0f, photonmap %.0f", pa.work + pb.work, cd[C_SPPM].work, cd[C_PM].work);
    snprintf(rs->integrator, sizeof rs->integrator, "%s", pick);
fail:
    auto_img_free(&pa), auto_img_free(&pb), auto_img_free(&probe);
    auto_rim_free(&c.rim);
    return st;
}

/* Registered so that the name validates and is listed; pm_render_resolve replaces it with the
 * chosen integrator before rendering, so these are never called. */
static void li(const pm_render_ctx *rc, pm_thread_ctx *tc, pm_sampler *s, float3 o, float3 d, rgb *out)
{
    (void)rc, (void)tc, (void)s, (void)o, (void)d;
    out[0] = f3s(0.0f);
}

static pm_status prepare(pm_render_ctx *rc, pm_error *err)
{
    (void)rc;
    return pm_error_set(err, PM_ERR_INVALID, "render.integrator", "auto must be resolved (pm_render_resolve) before rendering");
}

const pm_integrator_type pm_integrator_auto = {
    .name = "auto", .prepare = prepare, .li = li,
    .doc = "the default: picks path, photonmap (progressive under a budget) or sppm from the scene and a short pilot (a photon method only when its predicted error is clearly below path's)",
    /* every choice has them (sizes the film and the daemon's memory estimate) */
    .layers = pm_component_layers, .kind = PM_INTEGRATOR_PER_SAMPLE,
};
