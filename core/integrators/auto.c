/* auto.c — the `auto` integrator (the default when a job names none): from the scene's
 * structure and a short deterministic pilot it picks path, photonmap or sppm for the job, and
 * the job then runs as the chosen integrator (pm_render_resolve calls pm_auto_choose before
 * anything is keyed, so job->settings.integrator names the method that actually renders, and
 * the daemon keys and caches photon maps only when photonmap was chosen).
 *
 * Cost. Everything is measured in counted work, never in wall time, so that the choice (and so
 * the pixels) does not depend on machine load or thread count: rays cast (primary, shadow,
 * bounce) plus PHOTON_RAYS per emitted photon. A budget of B seconds is worth AUTO_RAYS_PER_S·B
 * of work (a nominal rate); the pilot may spend at most PILOT_SHARE of it. Without a budget it
 * may spend PILOT_SHARE of the work a path-traced job at the job's spp would take, and never
 * more than PILOT_CAP_ABS. Every stage's cost is bounded before it runs (photon counts by
 * construction, camera rays from the measured rays per sample); a stage that does not fit the
 * cap left is skipped and the decision says so.
 *
 * Stages (all on one centred window of the image, long side at most PILOT_SIDE pixels):
 *  0. structure: lights with no power -> path; specular (delta) surfaces in the scene?
 *  1. probe: path, 1 spp: rays per sample, which sizes everything else.
 *  2. path, two seeds: its relative noise n² = mean((a−b)²)/2 / mean², its layers. If the scene
 *     has no specular surface (no caustic paths) and the direct layer holds most of the light
 *     and of path's noise, photon maps could only smooth the small indirect part: path, and
 *     the photon pilots are skipped.
 *  3. sppm, two seeds × SPPM_PASSES passes with photons_per_pass / SPPM_DIV (the automatic
 *     initial radius holds as many photons per pass, so a pass is about as noisy as the job's).
 *  4. photonmap, two seeds (two independent maps PHOTON_DIV times smaller, radii √PHOTON_DIV
 *     larger, no irradiance cache). Its bias is measured against path's unbiased pilot mean:
 *     bias² = mean((pm − path)²) − the two noises, with a 2σ upper bound from the spread of the
 *     per-pixel squared differences. That bound, scaled to the job's radius as if bias grew
 *     only linearly with r (boundary bias and light leaking through walls do; r² would be
 *     optimistic), is the bias photonmap is charged with: a bias the pilot cannot bound
 *     counts against it, and it must beat the unbiased/consistent methods by PM_MARGIN.
 *
 * Prediction at the job: noise falls like 1/√samples (sppm: passes); without a budget every
 * candidate gets the job's spp, with one the same work (photonmap pays its full map first, sppm
 * its photons every pass). sppm's bias is measured the same way against path, counted only when
 * the pilot resolves it, and shrinks with passes like R² ~ passes^(α−1). error = sqrt(noise² +
 * bias²); the lowest wins, but sppm (biased at finite passes) must beat path by SPPM_MARGIN,
 * photonmap (biased) must bound its bias below PM_BIAS_MAX and beat the best by PM_MARGIN; ties in the order path, sppm,
 * photonmap. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "photon_common.h"
#include "pm_light.h"
#include "pm_sampling.h"
#include "pm_integrator.h"

enum { PILOT_SIDE = 48, MIN_SIDE = 8, PATH_SPP = 4, SPPM_PASSES = 2, NCAND = 3, NL = 5 };
#define PHOTON_RAYS 3.0         /* work of one emitted photon before the probe prices it, in rays */
#define PROBE_HITS_BOUND 16.0   /* stored hits per photon assumed when bounding the probe */
#define PHOTON_DIV 8            /* photonmap pilot maps are this much smaller than the job's */
#define SPPM_DIV 4              /* sppm pilot photons per pass: this much fewer (at least) */
#define SPPM_MIN_PP 256         /* ... but not fewer than this (its automatic radius holds ~20 of them) */
/* Rays per second a budget is worth: what path tracing gets on the shared 2-core build machine
 * under its usual load (2.7e5..4.9e5 rays/s on the real bench scenes at load ~19; ~4e6 idle),
 * so that the pilot stays a small share of the wall time even under load (on an idle machine
 * it is a smaller one), and photon methods' fixed costs are not under-rated. */
#define AUTO_RAYS_PER_S 4.0e5
#define PILOT_SHARE 0.05        /* of the job's work */
#define PILOT_CAP_ABS 4.0e5     /* without a budget: at most about a nominal second */
/* Photon-map builds and look-ups are not rays: the photonmap pilot's wall time per counted ray
 * was 1.7x (floor) to 3.5x (gap) path's; its work (and the job's, predicted) is counted so. */
#define PM_OVERHEAD 2.5
#define RPS_BOUND 32.0          /* rays per path sample assumed before the probe measures it */
#define PROBE_PHOTONS 1024.0    /* photon probe: stored hits per emitted photon */
#define SPPM_DEPOSIT 2.0        /* sppm: a photon's deposit into the visible points, in rays */
#define PM_MIN_SIDE 24          /* the photonmap pilot's smallest window (fewer pixels say nothing) */
#define PM_BIAS_MAX 0.02        /* photonmap is a candidate only if its rel. bias is bounded below this */
#define PM_FG_RAYS 16            /* final-gather rays of the photonmap pilot (at most) */
/* sppm is consistent, but biased at any finite number of passes, and its pilot (fewer photons
 * a pass, bias measured against a noisy path pilot) rarely resolves that bias: it must beat
 * path's prediction by this factor */
#define SPPM_MARGIN 0.8
#define PM_MARGIN 0.8           /* photonmap (biased) must predict < this x the best other */
#define DIRECT_DOMINANT 0.7     /* stage 2's rule-out: direct share of light and of noise */

typedef struct {
    float *img[NL]; /* beauty and the component layers of the window (NULL: not rendered) */
    double work;    /* counted work: rays + PHOTON_RAYS per photon */
    double rays, photons;
} pilot_img;

typedef struct {
    int x0, y0, x1, y1;
    size_t n; /* floats in one layer of the window */
} window;

typedef struct {
    int photon_div;       /* photonmap: maps this many times smaller */
    uint64_t sppm_pp;     /* sppm: photons per pass */
    uint64_t max_emitted; /* photonmap: bound on the emitted photons (the cost cap) */
    int fg_rays;          /* photonmap: final-gather rays of the pilot */
    double photon_rays;   /* work of one emitted photon */
} pilot_opts;

static void pilot_free(pilot_img *p)
{
    for (int l = 0; l < NL; l++) free(p->img[l]), p->img[l] = NULL;
}

static pm_status pilot(const pm_render_job *job, const window *win, const char *name, int spp, uint64_t seed,
                       const pilot_opts *o, pilot_img *out, pm_error *err)
{
    pm_render_job sj;
    memset(&sj, 0, sizeof sj);
    memset(out, 0, sizeof *out);
    sj.scene = job->scene;
    sj.pool = job->pool;
    sj.reserve_s = -1.0;
    pm_render_settings *rs = &sj.settings;
    *rs = job->settings;
    snprintf(rs->integrator, sizeof rs->integrator, "%s", name);
    rs->seed = seed;
    rs->adaptive.enabled = 0;
    rs->region_x0 = win->x0, rs->region_y0 = win->y0, rs->region_x1 = win->x1, rs->region_y1 = win->y1;
    rs->split_index = rs->split_count = 0;
    /* the pilot models photonmap with one set of maps (its bias from the radius), not the
     * progressive mode a budget would switch on (photonmap_progressive.c) */
    rs->photons.progressive = PM_PROGRESSIVE_OFF;
    /* resolved without the budget: the automatic photon counts and radii of the full image,
     * and no wall-time measurement enters the pilot (determinism) */
    memset(&rs->stop, 0, sizeof rs->stop);
    /* photonmap: automatic radii are set below for the pilot's own map sizes, so resolve needs
     * no photon pilot of its own (a placeholder keeps it from running one) */
    bool pm = strcmp(name, "photonmap") == 0;
    bool auto_r = pm && rs->photons.max_radius <= 0.0f, auto_cr = pm && rs->photons.caustic_max_radius <= 0.0f;
    if (auto_r) rs->photons.max_radius = 1.0f;
    if (auto_cr) rs->photons.caustic_max_radius = 1.0f;
    pm_status st = pm_render_resolve(&sj, err);
    if (st != PM_OK) return st;
    sj.deadline_ns = sj.prep_deadline_ns = 0;
    rs->spp = spp;
    pm_photon_settings *ps = &rs->photons;
    if (pm) {
        /* maps photon_div times smaller (radii sqrt(photon_div) larger, so as many photons per
         * estimate); the caller scales bias and work back */
        int d = o->photon_div;
        ps->global = ps->global / d + 1;
        ps->caustic = ps->caustic ? ps->caustic / d + 1 : 0;
        ps->max_emitted = ps->max_emitted / d + 1;
        if (o->max_emitted && ps->max_emitted > o->max_emitted) ps->max_emitted = o->max_emitted;
        if (ps->importons) ps->importons = ps->importons / d + 1;
        if (o->fg_rays > 0) rs->fg_rays = o->fg_rays;
        rs->ic.enabled = 0; /* the cache's fill costs seconds; without it the gather is noisier (pessimistic) */
        float k = sqrtf((float)d);
        ps->max_radius = auto_r ? pm_photon_default_radius(job->scene, ps->estimate, ps->global) : ps->max_radius * k;
        ps->caustic_max_radius = auto_cr ? pm_photon_default_radius(job->scene, ps->caustic_estimate, ps->caustic ? ps->caustic : 1)
                                         : ps->caustic_max_radius * k;
    } else if (strcmp(name, "sppm") == 0) {
        rs->sppm.photons_per_pass = o->sppm_pp;
    }
    st = pm_render_run(&sj, err);
    if (sj.maps) pm_photon_maps_free(sj.maps);
    if (st == PM_OK) {
        int nl = sj.film.nlayers < NL ? sj.film.nlayers : NL;
        for (int l = 0; l < nl && st == PM_OK; l++) {
            out->img[l] = malloc(win->n * sizeof(float));
            if (!out->img[l]) st = pm_error_set(err, PM_ERR_NOMEM, "render.integrator", "out of memory for the auto pilot");
            else memcpy(out->img[l], sj.film.layers[l], win->n * sizeof(float));
        }
    }
    const pm_ray_counts *r = &sj.stats.rays;
    out->rays = (double)(r->primary_rays + r->shadow_rays + r->bounce_rays + r->visibility_rays);
    out->photons = (double)sj.stats.photons_emitted;
    out->work = out->rays + o->photon_rays * out->photons;
    pm_film_free(&sj.film);
    if (st != PM_OK) pilot_free(out);
    return st;
}

static double mean_of(const float *a, size_t n)
{
    double s = 0.0;
    for (size_t i = 0; i < n; i++) s += a[i];
    return s / (double)n;
}

/* mean((a-b)^2) over the window (a, b may be NULL: 0) */
static double msd(const float *a, const float *b, size_t n)
{
    if (!a || !b) return 0.0;
    double s = 0.0;
    for (size_t i = 0; i < n; i++) s += ((double)a[i] - b[i]) * ((double)a[i] - b[i]);
    return s / (double)n;
}

/* Systematic squared difference between the mean of a pair (a, b) and a reference pair's mean
 * ref (already averaged), in units of m²: e2 − the noise of both means; and an upper bound:
 * e2 + 2σ (the spread of the per-pixel squared differences) − the pair's own noise. */
static void bias_vs(const float *a, const float *b, const float *ref, size_t n, double noise2_pair, double noise2_ref,
                    double m2, double *sys, double *sys_hi)
{
    double s = 0.0, s2 = 0.0;
    for (size_t i = 0; i < n; i++) {
        double d = 0.5 * ((double)a[i] + b[i]) - ref[i];
        s += d * d;
        s2 += d * d * d * d;
    }
    double e2 = s / (double)n, var = s2 / (double)n - e2 * e2;
    double sigma = sqrt(var > 0.0 ? var / (double)n : 0.0);
    *sys = (e2 - 0.5 * noise2_pair - 0.5 * noise2_ref) / m2;
    /* the bound subtracts only the candidate's own noise: the reference's noise estimate is
     * itself noisy (heavy-tailed where path tracing struggles), so a noisy reference makes
     * the bound wide, never small */
    *sys_hi = (e2 - 0.5 * noise2_pair + 2.0 * sigma) / m2;
    /* the noise estimates overshoot the difference itself: they are not to be trusted (heavy
     * tails), and the only bound is the raw difference */
    if (*sys < 0.0 && -*sys > *sys_hi) *sys_hi = (e2 + 2.0 * sigma) / m2;
}

static const char *const cand[NCAND] = {"path", "photonmap", "sppm"};
enum { C_PATH = 0, C_PM = 1, C_SPPM = 2 };

pm_status pm_auto_choose(pm_render_job *job, pm_error *err)
{
    pm_render_settings *rs = &job->settings;
    const pm_scene *scene = job->scene;
    pm_render_stats *stt = &job->stats;
    int W, H;
    pm_scene_image_size(scene, &W, &H);
    double npx_full = (double)W * (double)H;
    double budget = rs->stop.max_seconds > 0.0f ? (double)rs->stop.max_seconds : 0.0;
    double work_budget = AUTO_RAYS_PER_S * budget * (1.0 - PM_BUDGET_PREP_SHARE);
    int64_t t0 = pm_now_ns();
    double spent = 0.0, cap = budget > 0.0 ? PILOT_SHARE * AUTO_RAYS_PER_S * budget : PILOT_CAP_ABS;
    const char *pick = "path";
    char why[480] = "";
    pilot_img pa = {0}, pb = {0}, sa = {0}, sb = {0}, ma = {0}, mb = {0}, probe = {0};
    float *ref = NULL;
    pm_status st = PM_OK;
    int side = 0, ww = 0, wh = 0;
    double wall[4] = {0}; /* probe+path, sppm, photonmap: reported, never used for the choice */

    /* 0. structure */
    bool nondelta = false, delta = false, transmission = false, black = false;
    (void)pm_pm_scene_needs(scene, &rs->photons, &nondelta, &delta, &transmission, &black);
    if (black) {
        snprintf(why, sizeof why, "the lights emit no power");
        goto chosen;
    }

    /* 1. probe: path at 1 spp on a window whose cost is bounded by RPS_BOUND rays a sample */
    double sample_cap = budget > 0.0 ? cap / RPS_BOUND : PILOT_SHARE * npx_full * (double)rs->spp;
    double probe_px = fmin(sample_cap, cap / RPS_BOUND) / 8.0;
    side = PILOT_SIDE;
    while (side > MIN_SIDE && (double)side * side > probe_px) side /= 2;
    ww = W < side ? W : side, wh = H < side ? H : side;
    if ((double)ww * wh > probe_px) {
        snprintf(why, sizeof why, "the job is too small for a pilot (%.3g samples; %.0f%% of them would not fill a %dx%d probe)",
                 npx_full * rs->spp, 100.0 * PILOT_SHARE, MIN_SIDE, MIN_SIDE);
        goto chosen;
    }
    window win;
    win.x0 = (W - ww) / 2, win.y0 = (H - wh) / 2, win.x1 = win.x0 + ww, win.y1 = win.y0 + wh;
    win.n = (size_t)ww * (size_t)wh * 3;
    pilot_opts po = {PHOTON_DIV, 0, 0, 0, PHOTON_RAYS};
    if ((st = pilot(job, &win, "path", 1, rs->seed ^ 0x5851f42d4c957f2dULL, &po, &probe, err)) != PM_OK) goto fail;
    spent += probe.work;
    double rps = probe.rays / ((double)ww * wh); /* path rays per sample */
    pilot_free(&probe);
    if (budget <= 0.0) cap = fmin(cap, PILOT_SHARE * rps * npx_full * (double)rs->spp);

    /* 1b. photon probe: PROBE_PHOTONS photons of the scene's own trace; stored (diffuse)
     * hits per emitted photon price a photon in both photon methods: one ray per segment, and
     * for sppm a deposit into the visible points' grid (SPPM_DEPOSIT rays) at each */
    double hits = 1.0;
    if (PROBE_PHOTONS * (1.0 + PROBE_HITS_BOUND) <= 0.2 * (cap - spent)) {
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
            spent += e * (1.0 + hits);
            pm_photon_maps_free(pmaps);
        }
    }
    double photon_rays = 1.0 + hits, sppm_photon_rays = 1.0 + hits * (1.0 + SPPM_DEPOSIT);

    /* 2. path, two seeds: the largest window (up to PILOT_SIDE) and spp (up to PATH_SPP) whose
     * pair fits 30% of the cap */
    side = PILOT_SIDE;
    int psp = PATH_SPP;
    for (;;) {
        ww = W < side ? W : side, wh = H < side ? H : side;
        if (2.0 * psp * (double)ww * wh * rps * 1.25 <= 0.3 * cap - spent || (side <= MIN_SIDE && psp == 1)) break;
        if (psp > 1) psp /= 2;
        else side /= 2;
    }
    if (2.0 * psp * (double)ww * wh * rps * 1.25 > cap - spent) {
        snprintf(why, sizeof why, "the pilot cap (%.3g rays) leaves no room for a path pilot after the probe (%.3g rays; %.1f rays per sample)",
                 cap, spent, rps);
        goto chosen;
    }
    win.x0 = (W - ww) / 2, win.y0 = (H - wh) / 2, win.x1 = win.x0 + ww, win.y1 = win.y0 + wh;
    win.n = (size_t)ww * (size_t)wh * 3;
    size_t n = win.n;
    double npx_pilot = (double)ww * wh;
    const uint64_t seed_b = rs->seed ^ 0x9e3779b97f4a7c15ULL;
    if ((st = pilot(job, &win, "path", psp, rs->seed, &po, &pa, err)) != PM_OK ||
        (st = pilot(job, &win, "path", psp, seed_b, &po, &pb, err)) != PM_OK)
        goto fail;
    spent += pa.work + pb.work;
    double m = 0.5 * (mean_of(pa.img[0], n) + mean_of(pb.img[0], n));
    double m2 = m > 0.0 ? m * m : 1.0;
    double pd2 = msd(pa.img[0], pb.img[0], n); /* = 2 x one render's noise variance */
    double path_rel = 0.5 * pd2 / m2;
    /* layers: light and noise in direct+specular (what photon maps do not replace) */
    double e_dir = 0.0, e_all = 0.0, v_dir = 0.0, v_all = 0.0;
    for (int l = 1; l < NL; l++) {
        if (!pa.img[l] || !pb.img[l]) continue;
        double e = 0.5 * (mean_of(pa.img[l], n) + mean_of(pb.img[l], n)), v = msd(pa.img[l], pb.img[l], n);
        e_all += e, v_all += v;
        if (l == PM_LAYER_DIRECT || l == PM_LAYER_SPECULAR) e_dir += e, v_dir += v;
    }
    double dir_share = e_all > 0.0 ? e_dir / e_all : 1.0, dir_noise = v_all > 0.0 ? v_dir / v_all : 1.0;
    wall[0] = (double)(pm_now_ns() - t0) * 1e-9;
    ref = malloc(n * sizeof(float));
    if (!ref) {
        st = pm_error_set(err, PM_ERR_NOMEM, "render.integrator", "out of memory for the auto pilot");
        goto fail;
    }
    for (size_t i = 0; i < n; i++) ref[i] = 0.5f * (pa.img[0][i] + pb.img[0][i]);

    double pred[NCAND], noise[NCAND], bias[NCAND], spp_at[NCAND];
    bool ran[NCAND] = {true, false, false};
    const char *skip[NCAND] = {NULL, NULL, NULL};
    for (int c = 0; c < NCAND; c++) pred[c] = noise[c] = bias[c] = spp_at[c] = INFINITY;
    /* path at the job */
    double per_px = 0.5 * (pa.rays + pb.rays) / ((double)psp * npx_pilot);
    spp_at[C_PATH] = budget > 0.0 ? fmax(1.0, work_budget / (per_px * npx_full)) : (double)rs->spp;
    noise[C_PATH] = sqrt(path_rel * psp / spp_at[C_PATH]);
    bias[C_PATH] = 0.0;
    pred[C_PATH] = noise[C_PATH];

    if (!delta && dir_share >= DIRECT_DOMINANT && dir_noise >= DIRECT_DOMINANT) {
        skip[C_PM] = skip[C_SPPM] = "ruled out";
        snprintf(why, sizeof why, "no specular surface, direct light dominates (%.0f%% of light, %.0f%% of path's noise; photon maps "
                 "only replace the rest); path's rel. error %.3g", 100.0 * dir_share, 100.0 * dir_noise, pred[C_PATH]);
        goto chosen;
    }

    /* 3. sppm: 2 seeds x SPPM_PASSES passes, photons per pass cut to fit the cap */
    uint64_t pp = rs->sppm.photons_per_pass;
    uint64_t spp_pp = pp / SPPM_DIV > SPPM_MIN_PP ? pp / SPPM_DIV : (pp < SPPM_MIN_PP ? pp : SPPM_MIN_PP);
    /* its eye pass stops at the first diffuse hit: a few rays a pixel (3, as bound) */
    double cam = 2.0 * SPPM_PASSES * npx_pilot * 3.0 * 1.25;
    while (spp_pp > SPPM_MIN_PP && cam + 2.0 * SPPM_PASSES * sppm_photon_rays * (double)spp_pp > 0.6 * (cap - spent)) spp_pp /= 2;
    if (cam + 2.0 * SPPM_PASSES * sppm_photon_rays * (double)spp_pp > 0.6 * (cap - spent)) {
        skip[C_SPPM] = "over the pilot cap";
    } else {
        po.sppm_pp = spp_pp;
        po.photon_rays = sppm_photon_rays;
        int64_t ts = pm_now_ns();
        if ((st = pilot(job, &win, "sppm", SPPM_PASSES, rs->seed, &po, &sa, err)) != PM_OK ||
            (st = pilot(job, &win, "sppm", SPPM_PASSES, seed_b, &po, &sb, err)) != PM_OK)
            goto fail;
        spent += sa.work + sb.work;
        ran[C_SPPM] = true;
        double ms = 0.5 * (mean_of(sa.img[0], n) + mean_of(sb.img[0], n));
        double sd2 = msd(sa.img[0], sb.img[0], n);
        double rel = 0.5 * sd2 / m2;
        /* a given initial radius holds div times fewer photons in the pilot than in the job */
        double div = (double)pp / (double)spp_pp;
        if (rs->sppm.initial_radius > 0.0f) rel /= div;
        double sys, sys_hi;
        bias_vs(sa.img[0], sb.img[0], ref, n, sd2 * 0.5, pd2 * 0.5, m2, &sys, &sys_hi);
        (void)ms;
        double cam_px = 0.5 * (sa.rays + sb.rays) / ((double)SPPM_PASSES * npx_pilot);
        double per_pass = sppm_photon_rays * (double)pp + cam_px * npx_full;
        spp_at[C_SPPM] = budget > 0.0 ? fmax(1.0, work_budget / per_pass) : (double)rs->spp;
        /* progressive: radii shrink (R² ~ passes^(α−1)), so the variance falls like passes^−α,
         * not 1/passes (Knaus & Zwicker 2011) */
        noise[C_SPPM] = sqrt(rel * pow(spp_at[C_SPPM] / (double)SPPM_PASSES, -(double)rs->sppm.alpha));
        /* consistent: its bias counts only where the pilot resolves it (2 sigma), scaled to the
         * job's photons per pass (r ~ 1/sqrt(photons), linear) and shrinking with passes */
        double b = sys > 2.0 * (sys_hi - sys) && sys > 0.0 ? sqrt(sys) : 0.0; /* resolved: above its spread */
        bias[C_SPPM] = b / sqrt(div) * pow(spp_at[C_SPPM] / (double)SPPM_PASSES, (double)rs->sppm.alpha - 1.0);
        pred[C_SPPM] = sqrt(noise[C_SPPM] * noise[C_SPPM] + bias[C_SPPM] * bias[C_SPPM]);
        wall[1] = (double)(pm_now_ns() - ts) * 1e-9;
    }

    /* 4. photonmap: 2 seeds, maps PHOTON_DIV smaller, on the path window or its centred half
     * (whichever fits the cap left); emitted photons bounded to fit the cap by construction */
    {
        int fg = rs->fg_rays > 0 ? rs->fg_rays : 1, fgp = fg < PM_FG_RAYS ? fg : PM_FG_RAYS;
        double per_px_bound = (4.0 + (double)fgp * (2.0 + rs->shadow_rays)) * 1.25;
        double fixed_bound = 2.0 * photon_rays * 4096.0;
        int sw = ww, sh = wh;
        while (sw > PM_MIN_SIDE && PM_OVERHEAD * (2.0 * sw * sh * per_px_bound + fixed_bound) > cap - spent) sw /= 2, sh = sh / 2 > 1 ? sh / 2 : 1;
        double cam_pm = 2.0 * sw * sh * per_px_bound;
        double left = (cap - spent) / PM_OVERHEAD - cam_pm;
        double emit_max = left / (2.0 * photon_rays);
        if (emit_max < 4096.0) {
            skip[C_PM] = "over the pilot cap";
        } else {
            window sub;
            sub.x0 = win.x0 + (ww - sw) / 2, sub.y0 = win.y0 + (wh - sh) / 2, sub.x1 = sub.x0 + sw, sub.y1 = sub.y0 + sh;
            sub.n = (size_t)sw * (size_t)sh * 3;
            size_t ns = sub.n;
            float *ref_s = malloc(ns * sizeof(float)), *pa_s = malloc(ns * sizeof(float)), *pb_s = malloc(ns * sizeof(float));
            if (!ref_s || !pa_s || !pb_s) {
                free(ref_s), free(pa_s), free(pb_s);
                st = pm_error_set(err, PM_ERR_NOMEM, "render.integrator", "out of memory for the auto pilot");
                goto fail;
            }
            for (int y = 0; y < sh; y++)
                for (int x = 0; x < sw * 3; x++) {
                    size_t i = ((size_t)(y + sub.y0 - win.y0) * ww + (sub.x0 - win.x0)) * 3 + x, j = (size_t)y * sw * 3 + x;
                    ref_s[j] = ref[i], pa_s[j] = pa.img[0][i], pb_s[j] = pb.img[0][i];
                }
            double ms = mean_of(ref_s, ns), ms2 = ms > 0.0 ? ms * ms : 1.0;
            double pd2s = msd(pa_s, pb_s, ns);
            free(pa_s), free(pb_s);
            po.max_emitted = (uint64_t)emit_max;
            po.fg_rays = fgp;
            po.photon_rays = photon_rays;
            int64_t ts = pm_now_ns();
            if ((st = pilot(job, &sub, "photonmap", 1, rs->seed, &po, &ma, err)) != PM_OK ||
                (st = pilot(job, &sub, "photonmap", 1, seed_b, &po, &mb, err)) != PM_OK) {
                free(ref_s);
                goto fail;
            }
            ma.work *= PM_OVERHEAD, mb.work *= PM_OVERHEAD;
            spent += ma.work + mb.work;
            ran[C_PM] = true;
            double d2 = msd(ma.img[0], mb.img[0], ns);
            /* gather noise (most of one pass's) falls like 1/fg_rays: the job gathers fg/fgp more */
            double rel = 0.5 * d2 / ms2 * (double)fgp / (double)fg;
            double sys, sys_hi;
            bias_vs(ma.img[0], mb.img[0], ref_s, ns, d2 * 0.5, pd2s * 0.5, ms2, &sys, &sys_hi);
            free(ref_s);
            double b_hi = sys_hi > 0.0 ? sqrt(sys_hi) : 0.0;
            double photons = 0.5 * (ma.photons + mb.photons);
            /* the job: its full map first, then per sample its gather (at fg rays, not fgp) */
            double fixed = PM_OVERHEAD * photon_rays * photons * PHOTON_DIV;
            double per = PM_OVERHEAD * 0.5 * (ma.rays + mb.rays) / ((double)sw * sh) * (double)fg / (double)fgp;
            spp_at[C_PM] = budget > 0.0 ? fmax(1.0, (work_budget - fixed) / (per * npx_full)) : (double)rs->spp;
            noise[C_PM] = sqrt(rel / spp_at[C_PM]);
            bias[C_PM] = b_hi / sqrt((double)PHOTON_DIV);
            pred[C_PM] = sqrt(noise[C_PM] * noise[C_PM] + bias[C_PM] * bias[C_PM]);
            wall[2] = (double)(pm_now_ns() - ts) * 1e-9;
            pm_stats_decide(stt, "auto: photonmap pilot on %dx%d, %.0f photons a map: squared rel. bias %.3g, 2-sigma bound %.3g%s", sw,
                            sh, photons, sys, sys_hi, sys_hi > 4.0 * fmax(sys, 0.0) ? " (not resolved: charged with the bound)" : "");
            (void)ms;
        }
    }

    {
        int best = C_PATH;
        if (ran[C_SPPM] && pred[C_SPPM] < SPPM_MARGIN * pred[best]) best = C_SPPM;
        bool pm_ok = ran[C_PM] && bias[C_PM] <= PM_BIAS_MAX;
        if (pm_ok && pred[C_PM] < PM_MARGIN * pred[best]) best = C_PM;
        pick = cand[best];
        char at[32], parts[3][80];
        if (budget > 0.0) snprintf(at, sizeof at, "at %.3g s", budget);
        else snprintf(at, sizeof at, "at %d spp", rs->spp);
        snprintf(parts[0], sizeof parts[0], "path %.3g", pred[C_PATH]);
        if (ran[C_PM]) snprintf(parts[1], sizeof parts[1], "photonmap %.3g (bias bound %.3g)", pred[C_PM], bias[C_PM]);
        else snprintf(parts[1], sizeof parts[1], "photonmap %s", skip[C_PM]);
        if (ran[C_SPPM]) snprintf(parts[2], sizeof parts[2], "sppm %.3g (bias %.3g)", pred[C_SPPM], bias[C_SPPM]);
        else snprintf(parts[2], sizeof parts[2], "sppm %s", skip[C_SPPM]);
        snprintf(why, sizeof why, "predicted rel. error %s: %s, %s, %s", at, parts[0], parts[1], parts[2]);
        if (ran[C_PM] && best != C_PM)
            pm_stats_decide(stt, "auto: not photonmap: %s", !pm_ok ? "its bias bound is not below 2%" : "its prediction is not below 0.8 x the best");
        if (best == C_PATH && ran[C_SPPM] && pred[C_SPPM] < pred[C_PATH])
            pm_stats_decide(stt, "auto: not sppm: its prediction is not below 0.8 x path's");
        pm_stats_decide(stt, "auto: predicted spp (sppm: passes) path %.0f, photonmap %.0f, sppm %.0f; light %.0f%% direct, "
                        "path's noise %.0f%% direct; %.2f stored hits a photon", spp_at[0], ran[C_PM] ? spp_at[1] : 0.0,
                        ran[C_SPPM] ? spp_at[2] : 0.0, 100.0 * dir_share, 100.0 * dir_noise, hits);
    }

chosen:
    pm_stats_decide(stt, "auto: chose %s - %s", pick, why);
    pm_stats_decide(stt, "auto: pilot work %.0f rays of a cap of %.0f (%.0f%% of %s); window %dx%d", spent, cap,
                    100.0 * PILOT_SHARE, budget > 0.0 ? "the budget at a nominal 4e5 rays/s" : "the path job, at most 4e5", ww, wh);
    pm_stats_decide(stt, "auto: pilot wall time %.3f s (path %.2f, sppm %.2f, photonmap %.2f; not used for the choice)",
                    (double)(pm_now_ns() - t0) * 1e-9, wall[0], wall[1], wall[2]);
    pm_stats_decide(stt, "auto: pilot work: path %.0f, sppm %.0f, photonmap %.0f", pa.work + pb.work, sa.work + sb.work, ma.work + mb.work);
    snprintf(rs->integrator, sizeof rs->integrator, "%s", pick);
fail:
    pilot_free(&pa), pilot_free(&pb), pilot_free(&sa), pilot_free(&sb), pilot_free(&ma), pilot_free(&mb), pilot_free(&probe);
    free(ref);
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
    .doc = "the default: picks path, photonmap or sppm from the scene and a short pilot (lowest predicted error in the budget)",
    /* every choice has them (sizes the film and the daemon's memory estimate) */
    .layers = pm_component_layers, .kind = PM_INTEGRATOR_PER_SAMPLE,
};
