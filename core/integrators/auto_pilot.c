/* auto_pilot.c — the `auto` integrator's pilot renders and their statistics: one pilot render
 * of a window of the image with a named method (no budget, no wall-time measurement enters it,
 * its counted work returned), and the statistics auto's predictions are built from (mean,
 * mean squared difference of two seeds with its standard error, the systematic difference
 * from path's unbiased pilot with its upper bound). The stages and the choice are auto.c's;
 * the photon candidates are auto_predict.c's. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "auto_internal.h"
#include "photon_common.h"
#include "pm_integrator.h"

void auto_img_free(auto_img *p)
{
    for (int l = 0; l < AUTO_NL; l++) free(p->img[l]), p->img[l] = NULL;
}

pm_status auto_pilot(const pm_render_job *job, const auto_window *win, const char *name, int spp, uint64_t seed,
                     const auto_opts *o, auto_img *out, pm_error *err)
{
    int64_t t0 = pm_now_ns();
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
    bool pm = strcmp(name, "photonmap") == 0;
    /* photonmap: one set of maps (its bias from the radius), or the progressive mode with new
     * maps each pass (photonmap_progressive.c), as the caller models it */
    rs->photons.progressive = pm && o->progressive ? PM_PROGRESSIVE_ON : PM_PROGRESSIVE_OFF;
    /* resolved without the budget: the automatic photon counts and radii of the full image,
     * and no wall-time measurement enters the pilot (determinism) */
    memset(&rs->stop, 0, sizeof rs->stop);
    /* photonmap: automatic radii are set below for the pilot's own map sizes, so resolve needs
     * no photon pilot of its own (a provisional radius keeps it from running one) */
    bool auto_r = pm && rs->photons.max_radius <= 0.0f, auto_cr = pm && rs->photons.caustic_max_radius <= 0.0f;
    if (auto_r) rs->photons.max_radius = 1.0f;
    if (auto_cr) rs->photons.caustic_max_radius = 1.0f;
    pm_status st = pm_render_resolve(&sj, err);
    if (st != PM_OK) return st;
    sj.deadline_ns = sj.prep_deadline_ns = 0;
    rs->spp = spp;
    pm_photon_settings *ps = &rs->photons;
    if (pm && o->progressive) {
        /* per pass: the caller's counts; the first radius from the k nearest, bounded as the
         * job bounds it for its own count */
        uint64_t g0 = ps->global ? ps->global : 1;
        ps->global = o->prog_global;
        ps->caustic = ps->caustic ? o->prog_caustic : 0;
        ps->max_emitted = (uint64_t)((double)ps->max_emitted * (double)o->prog_global / (double)g0) + 1;
        if (o->max_emitted && ps->max_emitted > o->max_emitted) ps->max_emitted = o->max_emitted;
        int k = pm_pm_progressive_k(ps);
        if (auto_r) ps->max_radius = pm_photon_default_radius(job->scene, k, ps->global ? ps->global : 1);
        if (auto_cr) ps->caustic_max_radius = pm_photon_default_radius(job->scene, ps->caustic_estimate, ps->caustic ? ps->caustic : 1);
    } else if (pm) {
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
        /* without the visible points' regions (their rays would not fit the pilot's cap): the
         * pilot reads sppm's bias beside walls as it was without them (pessimistic), and its
         * cost per pass is charged with the regions' bound (auto_predict.c) */
        rs->sppm.no_region = !o->sppm_region;
    }
    st = pm_render_run(&sj, err);
    if (sj.maps) pm_photon_maps_free(sj.maps);
    if (st == PM_OK) {
        int nl = sj.film.nlayers < AUTO_NL ? sj.film.nlayers : AUTO_NL;
        for (int l = 0; l < nl && st == PM_OK; l++) {
            out->img[l] = malloc(win->n * sizeof(float));
            if (!out->img[l]) st = pm_error_set(err, PM_ERR_NOMEM, "render.integrator", "out of memory for the auto pilot");
            else memcpy(out->img[l], sj.film.layers[l], win->n * sizeof(float));
        }
    }
    const pm_ray_counts *r = &sj.stats.rays;
    out->rays = (double)(r->primary_rays + r->shadow_rays + r->bounce_rays + r->visibility_rays);
    out->photons = (double)sj.stats.photons_emitted;
    out->short_rays = (double)r->visibility_rays;
    out->chain_rays = (double)r->chain_rays;
    out->work = out->rays - (1.0 - AUTO_REGION_RAY) * out->short_rays - (1.0 - AUTO_CHAIN_RAY) * out->chain_rays +
                o->photon_rays * out->photons;
    pm_film_free(&sj.film);
    if (st != PM_OK) auto_img_free(out);
    out->wall = (double)(pm_now_ns() - t0) * 1e-9;
    return st;
}

double auto_mean(const float *a, size_t n)
{
    double s = 0.0;
    for (size_t i = 0; i < n; i++) s += a[i];
    return s / (double)n;
}

double auto_msd(const float *a, const float *b, size_t n, double *rel_se)
{
    if (rel_se) *rel_se = 1.0;
    if (!a || !b) return 0.0;
    double s = 0.0, s2 = 0.0;
    size_t npx = n / 3;
    for (size_t p = 0; p < npx; p++) {
        double q = 0.0;
        for (int c = 0; c < 3; c++) {
            double d = (double)a[p * 3 + c] - b[p * 3 + c];
            q += d * d;
        }
        s += q, s2 += q * q;
    }
    if (!npx) return 0.0;
    double mq = s / (double)npx, var = s2 / (double)npx - mq * mq;
    if (rel_se) *rel_se = mq > 0.0 ? sqrt(fmax(var, 0.0) / (double)npx) / mq : 1.0;
    return mq / 3.0;
}

/* Systematic squared difference between a candidate pair's mean (a, b) and path's pair mean
 * (pa, pb), all w x h pixels, on blocks of bs x bs pixels, in units of m²: the bias that
 * matters on a scene nobody tuned for is energy (light leaking through walls, dark corners),
 * which is smooth at that scale, while the per-pixel noise of the path reference falls bs²
 * times. sys = e2 − the noise of both means (each from its own pair's spread at block scale);
 * sd its 1-sigma standard error, from the spread of the blocks' own estimates e − d − r (their
 * squared difference less both noise terms: a firefly in path's pair is in its mean's
 * difference and in its spread alike and cancels there, while adding the three terms'
 * standard errors in quadrature, as until 2026-12-18, counted it twice and as if independent);
 * hi = e2 − the candidate's own noise + 2σ, which trusts no
 * estimate of the reference's noise (heavy-tailed where path tracing struggles). */
void auto_bias_vs(const float *a, const float *b, const float *pa, const float *pb, int w, int h, int bs, double m2,
                  auto_bias *out)
{
    int bw = w / bs > 0 ? w / bs : 1, bh = h / bs > 0 ? h / bs : 1;
    if (w < bs || h < bs) bs = 1, bw = w, bh = h;
    double s_e = 0.0, s_e2 = 0.0, s_d = 0.0, s_r = 0.0, s_v = 0.0, s_v2 = 0.0;
    size_t nb = 0;
    double inv = 1.0 / ((double)bs * bs);
    for (int by = 0; by < bh; by++)
        for (int bx = 0; bx < bw; bx++)
            for (int ch = 0; ch < 3; ch++) {
                double A = 0.0, D = 0.0, R = 0.0, E = 0.0;
                for (int y = by * bs; y < (by + 1) * bs; y++)
                    for (int x = bx * bs; x < (bx + 1) * bs; x++) {
                        size_t i = ((size_t)y * w + x) * 3 + ch;
                        A += 0.5 * ((double)a[i] + b[i]), D += (double)a[i] - b[i];
                        R += 0.5 * ((double)pa[i] + pb[i]), E += (double)pa[i] - pb[i];
                    }
                A *= inv, D *= inv, R *= inv, E *= inv;
                double e = (A - R) * (A - R), d = 0.25 * D * D, r = 0.25 * E * E; /* d, r: noise of A, R */
                s_e += e, s_e2 += e * e, s_d += d, s_r += r, s_v += e - d - r, s_v2 += (e - d - r) * (e - d - r);
                nb++;
            }
    double N = (double)nb;
    double e2 = s_e / N, nd = s_d / N, nr = s_r / N;
    double se_e = sqrt(fmax(s_e2 / N - e2 * e2, 0.0) / N), mv = s_v / N;
    out->sys = (e2 - nd - nr) / m2;
    out->sd = sqrt(fmax(s_v2 / N - mv * mv, 0.0) / N) / m2;
    out->hi = (e2 - nd + 2.0 * se_e) / m2;
    /* the noise estimates overshoot the difference itself: they are not to be trusted (heavy
     * tails), and the only bound is the raw difference */
    if (out->sys < 0.0 && -out->sys > out->hi) out->hi = (e2 + 2.0 * se_e) / m2;
}

pm_status auto_sub_window(const auto_ctx *c, int sw, int sh, auto_window *sub, float **pa_s, float **pb_s, double *ms2,
                          pm_error *err)
{
    const auto_window *win = &c->win;
    sub->x0 = win->x0 + (c->ww - sw) / 2, sub->y0 = win->y0 + (c->wh - sh) / 2;
    sub->x1 = sub->x0 + sw, sub->y1 = sub->y0 + sh;
    sub->n = (size_t)sw * (size_t)sh * 3;
    size_t ns = sub->n;
    float *a = malloc(ns * sizeof(float)), *b = malloc(ns * sizeof(float));
    if (!a || !b) {
        free(a), free(b);
        return pm_error_set(err, PM_ERR_NOMEM, "render.integrator", "out of memory for the auto pilot");
    }
    double ms = 0.0;
    for (int y = 0; y < sh; y++)
        for (int x = 0; x < sw * 3; x++) {
            size_t i = ((size_t)(y + sub->y0 - win->y0) * c->ww + (sub->x0 - win->x0)) * 3 + x, j = (size_t)y * sw * 3 + x;
            a[j] = c->pa[i], b[j] = c->pb[i];
            ms += 0.5 * ((double)a[j] + b[j]);
        }
    ms /= (double)ns;
    *ms2 = ms > 0.0 ? ms * ms : 1.0;
    *pa_s = a, *pb_s = b;
    return PM_OK;
}
