/* auto.c — the `auto` integrator: a short deterministic pilot picks path, photonmap or sppm
 * for the job, and the job then runs as the chosen integrator (pm_render_resolve calls
 * pm_auto_choose before anything is keyed, so job->settings.integrator names the method that
 * actually renders, and the daemon caches photon maps only when photonmap was chosen).
 *
 * The pilot renders each candidate at low resolution (long side PILOT_SIDE pixels, the same
 * camera) with PILOT_SPP samples (sppm: passes), twice with independent seeds. From the two
 * images a and b: the relative noise of one pilot render, n² = mean((a−b)²)/2 / mean(a)², and
 * its cost in counted work (rays cast plus PHOTON_RAYS per emitted photon) per sample per pixel.
 * For photonmap a third render at radii r/√2 bounds the bias: if the bias grows like r² then
 * E_r − E_{r/√2} = bias_r/2, so bias ≈ 2·rms(mean(a,b) − c)/mean (noise subtracted).
 *
 * The prediction at the full job: noise falls like 1/√samples for all three (for photonmap
 * this ignores that its photon-map noise does not fall with more camera samples — photonmap's
 * noise is under-predicted, its bias is not). Without a time budget every candidate gets the
 * job's spp (what would actually render); with one, every candidate gets the same work: a
 * nominal AUTO_RAYS_PER_S rays per second for the budget's rendering share. Counting work
 * instead of timing it keeps the choice (and so the pixels) independent of machine load and
 * thread count. error = sqrt(noise² + bias²); the lowest wins, ties in candidate order. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../scene_internal.h"
#include "pm_integrator.h"

enum { PILOT_SIDE = 48, PILOT_SPP = 4, NCAND = 3 };
#define PHOTON_RAYS 3.0
#define PHOTON_DIV 8
#define AUTO_RAYS_PER_S 4.0e6

typedef struct {
    float *img;     /* beauty of the pilot window, n floats */
    double rays;    /* camera-side rays cast */
    double photons; /* photons emitted */
} pilot_img;

typedef struct {
    int x0, y0, x1, y1;
    size_t n; /* floats in the window's beauty */
} window;

static pm_status pilot(const pm_render_job *job, const window *win, const char *name, int spp, uint64_t seed, float radius_scale,
                       pilot_img *out, pm_error *err)
{
    pm_render_job sj;
    memset(&sj, 0, sizeof sj);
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
    /* the pilot models photonmap with one set of maps (its bias from r vs r/√2), not the
     * progressive mode a budget would switch on (photonmap_progressive.c) */
    rs->photons.progressive = PM_PROGRESSIVE_OFF;
    /* resolve with the job's budget: the photon counts and radii the real job would get */
    pm_status st = pm_render_resolve(&sj, err);
    if (st != PM_OK) return st;
    memset(&rs->stop, 0, sizeof rs->stop);
    sj.deadline_ns = sj.prep_deadline_ns = 0;
    rs->spp = spp;
    pm_photon_settings *ps = &rs->photons;
    if (strcmp(name, "photonmap") == 0) {
        /* maps PHOTON_DIV times smaller (radii sqrt(PHOTON_DIV) larger, so as many photons per
         * estimate); the caller scales the bias back (bias ~ r²) and the work up */
        ps->global = ps->global / PHOTON_DIV + 1;
        ps->caustic = ps->caustic ? ps->caustic / PHOTON_DIV + 1 : 0;
        ps->max_emitted = ps->max_emitted / PHOTON_DIV + 1;
        if (ps->importons) ps->importons = ps->importons / PHOTON_DIV + 1;
        /* the cache's fill costs seconds; without it the gather is noisier (pessimistic).
         * Even so this pilot is the slow one (seconds on a loaded 2-core machine). */
        rs->ic.enabled = 0;
        float k = sqrtf((float)PHOTON_DIV) * radius_scale;
        if (ps->max_radius > 0.0f) ps->max_radius *= k;
        if (ps->caustic_max_radius > 0.0f) ps->caustic_max_radius *= k;
    }
    st = pm_render_run(&sj, err);
    if (sj.maps) pm_photon_maps_free(sj.maps);
    if (st != PM_OK) {
        pm_film_free(&sj.film);
        return st;
    }
    out->img = malloc(win->n * sizeof(float));
    if (!out->img) {
        pm_film_free(&sj.film);
        return pm_error_set(err, PM_ERR_NOMEM, "render.integrator", "out of memory for the auto pilot");
    }
    memcpy(out->img, sj.film.layers[0], win->n * sizeof(float));
    const pm_ray_counts *r = &sj.stats.rays;
    out->rays = (double)(r->primary_rays + r->shadow_rays + r->bounce_rays);
    out->photons = (double)sj.stats.photons_emitted;
    pm_film_free(&sj.film);
    return PM_OK;
}

static double mean_of(const float *a, size_t n)
{
    double s = 0.0;
    for (size_t i = 0; i < n; i++) s += a[i];
    return s / (double)n;
}

pm_status pm_auto_choose(pm_render_job *job, pm_error *err)
{
    pm_render_settings *rs = &job->settings;
    const pm_scene *scene = job->scene;
    int W = scene->width, H = scene->height;
    window win;
    int ww = W < PILOT_SIDE ? W : PILOT_SIDE, wh = H < PILOT_SIDE ? H : PILOT_SIDE;
    win.x0 = (W - ww) / 2, win.y0 = (H - wh) / 2, win.x1 = win.x0 + ww, win.y1 = win.y0 + wh;
    win.n = (size_t)ww * (size_t)wh * 3;
    size_t n = win.n;
    double npx_full = (double)W * (double)H, npx_pilot = (double)ww * (double)wh;
    double budget = rs->stop.max_seconds > 0.0f ? (double)rs->stop.max_seconds : 0.0;
    double work_budget = AUTO_RAYS_PER_S * budget * (1.0 - PM_BUDGET_PREP_SHARE);

    static const char *const cand[NCAND] = {"path", "photonmap", "sppm"};
    static const int cand_spp[NCAND] = {PILOT_SPP, 1, 2};
    double pred[NCAND], noise[NCAND], bias[NCAND], spp_at[NCAND], cand_s[NCAND];
    float *path_mean = malloc(n * sizeof(float));
    double path_rel_mse = 0.0, sppm_pilot_bias = 0.0;
    if (!path_mean) return pm_error_set(err, PM_ERR_NOMEM, "render.integrator", "out of memory for the auto pilot");
    pm_status st = PM_OK;
    int64_t t0 = pm_now_ns();
    for (int c = 0; c < NCAND; c++) {
        int sp = cand_spp[c];
        int64_t tc0 = pm_now_ns();
        bool photonmap = strcmp(cand[c], "photonmap") == 0;
        pilot_img a = {0}, b = {0}, r2 = {0};
        if ((st = pilot(job, &win, cand[c], sp, rs->seed, 1.0f, &a, err)) != PM_OK ||
            (st = pilot(job, &win, cand[c], sp, rs->seed ^ 0x9e3779b97f4a7c15ULL, 1.0f, &b, err)) != PM_OK ||
            (photonmap && (st = pilot(job, &win, cand[c], sp, rs->seed, (float)M_SQRT1_2, &r2, err)) != PM_OK)) {
            free(a.img);
            free(b.img);
            free(r2.img);
            free(path_mean);
            return st;
        }
        double m = 0.5 * (mean_of(a.img, n) + mean_of(b.img, n));
        double d2 = 0.0;
        for (size_t i = 0; i < n; i++) d2 += ((double)a.img[i] - b.img[i]) * ((double)a.img[i] - b.img[i]);
        d2 /= (double)n;
        double m2 = m > 0.0 ? m * m : 1.0;
        double rel_mse = 0.5 * d2 / m2; /* one pilot render's relative noise² */
        bias[c] = 0.0;
        if (photonmap) {
            double e2 = 0.0;
            for (size_t i = 0; i < n; i++) {
                double diff = 0.5 * ((double)a.img[i] + b.img[i]) - r2.img[i];
                e2 += diff * diff;
            }
            e2 = e2 / (double)n / m2;
            /* noise in the difference: half of one render's (the mean of two) plus about twice
             * one render's (half the photons in the smaller radius) */
            double sys = e2 - 2.5 * rel_mse;
            /* at the job's PHOTON_DIV times more photons r² is PHOTON_DIV times smaller */
            bias[c] = sys > 0.0 ? 2.0 * sqrt(sys) / PHOTON_DIV : 0.0;
        }
        if (c == 0) { /* keep path's (unbiased) mean and noise: sppm's bias is measured against it */
            for (size_t i = 0; i < n; i++) path_mean[i] = 0.5f * (a.img[i] + b.img[i]);
            path_rel_mse = rel_mse;
        } else if (strcmp(cand[c], "sppm") == 0) {
            double e2 = 0.0;
            for (size_t i = 0; i < n; i++) {
                double diff = 0.5 * ((double)a.img[i] + b.img[i]) - path_mean[i];
                e2 += diff * diff;
            }
            double sys = e2 / (double)n / m2 - 0.5 * (rel_mse + path_rel_mse);
            sppm_pilot_bias = sys > 0.0 ? sqrt(sys) : 0.0;
        }
        /* work model: photonmap's photons are a fixed cost, sppm's a cost per pass, the rest
         * a cost per sample and pixel */
        double per_px = 0.5 * (a.rays + b.rays) / ((double)sp * npx_pilot);
        double photons = PHOTON_RAYS * 0.5 * (a.photons + b.photons);
        double fixed = photonmap ? photons * PHOTON_DIV : 0.0, per_pass = photonmap ? 0.0 : photons / (double)sp;
        double spp_full = (double)rs->spp;
        if (budget > 0.0) spp_full = (work_budget - fixed) / (per_px * npx_full + per_pass + 1e-30);
        if (spp_full < 1.0) spp_full = 1.0;
        spp_at[c] = spp_full;
        noise[c] = sqrt(rel_mse * (double)sp / spp_full);
        if (strcmp(cand[c], "sppm") == 0) /* progressive: R² (and the bias) ~ passes^(alpha-1) */
            bias[c] = sppm_pilot_bias * pow(spp_full / (double)sp, (double)rs->sppm.alpha - 1.0);
        pred[c] = sqrt(noise[c] * noise[c] + bias[c] * bias[c]);
        free(a.img);
        free(b.img);
        free(r2.img);
        cand_s[c] = (double)(pm_now_ns() - tc0) * 1e-9;
    }
    free(path_mean);
    int best = 0;
    for (int c = 1; c < NCAND; c++)
        if (pred[c] < pred[best]) best = c;
    char at[48];
    if (budget > 0.0) snprintf(at, sizeof at, "at %.3g s", budget);
    else snprintf(at, sizeof at, "at %d spp", rs->spp);
    pm_stats_decide(&job->stats, "auto: chose %s - predicted rel. error %s: path %.3g, photonmap %.3g (bias %.3g), sppm %.3g (bias %.3g)",
                    cand[best], at, pred[0], pred[1], bias[1], pred[2], bias[2]);
    pm_stats_decide(&job->stats, "auto: pilot %dx%d window, 2 seeds (photonmap also r/sqrt2): "
                    "%.2f s (path %.2f, photonmap %.2f, sppm %.2f); predicted spp path %.0f, photonmap %.0f, sppm %.0f", ww, wh,
                    (double)(pm_now_ns() - t0) * 1e-9, cand_s[0], cand_s[1], cand_s[2], spp_at[0], spp_at[1], spp_at[2]);
    snprintf(rs->integrator, sizeof rs->integrator, "%s", cand[best]);
    return PM_OK;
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
    "auto",
    "picks path, photonmap or sppm from a short pilot (lowest predicted error in the budget)",
    NULL,
    prepare,
    li,
    NULL,
    NULL,
    NULL,
};
