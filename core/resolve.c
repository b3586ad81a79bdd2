/* resolve.c — a job's automatic settings turned into plain ones before anything is keyed or
 * rendered (pm_render_resolve): photon counts from the image size, photons.max_emitted, the
 * lookup radii, and under a time budget (render.stop.max_seconds) the deadlines and the photon
 * counts that fit the budget's photon share, from the rates a short pilot trace measures.
 * The render path then only reads the settings; every choice is reported as a decision. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "integrators/photon_common.h"
#include "pm_integrator.h"
#include "pm_light.h"
#include "pm_sampling.h"
#include "render_internal.h"

/* Emitted photons of the pilot: few enough to cost milliseconds, enough for the stored
 * fractions to be known to about 1%. Fixed, so the radii it predicts are deterministic. */
enum { PILOT_EMITTED = 16384 };
/* The smallest maps a budget may shrink automatic counts to. */
enum { BUDGET_MIN_GLOBAL = 5000, BUDGET_MIN_CAUSTIC = 2000 };

static double secs(int64_t ns) { return (double)ns * 1e-9; }

/* The global map feeds final gathering at secondary hits: about two stored photons per pixel
 * (at least 50k, at most 2M) keeps its blur below what the gather averages away. The caustic
 * map is seen directly: one photon per pixel (20k..1M). */
void pm_render_auto_photons(int width, int height, uint64_t *global, uint64_t *caustic)
{
    double px = (double)width * (double)height;
    if (global) *global = (uint64_t)fmin(2e6, fmax(5e4, 2.0 * px));
    if (caustic) *caustic = (uint64_t)fmin(1e6, fmax(2e4, px));
}

bool pm_render_over_budget(const pm_render_job *job, double cost_s)
{
    if (!job->deadline_ns) return false;
    return pm_now_ns() + (int64_t)(cost_s * 1e9) > job->deadline_ns;
}

/* Writing EXR (float, every layer) and PNG: measured ~0.2 us per pixel and layer for EXR and
 * ~0.5 us per pixel for PNG on the build machine, doubled for a loaded one. */
static double output_estimate_s(const pm_render_job *job)
{
    const pm_integrator_type *it = pm_integrator_find(job->settings.integrator);
    int layers = 1;
    for (int i = 0; it && it->layers && it->layers[i]; i++) layers++;
    if (job->settings.adaptive.enabled) layers++;
    int x0, y0, x1, y1;
    pm_error e;
    int W, H;
    pm_scene_image_size(job->scene, &W, &H);
    if (pm_render_region(&job->settings, W, H, &x0, &y0, &x1, &y1, &e) != PM_OK)
        x0 = y0 = 0, x1 = W, y1 = H;
    double px = (double)(x1 - x0) * (double)(y1 - y0);
    return 0.05 + 2.0 * px * (0.2e-6 * layers + 0.5e-6);
}

typedef struct {
    double fg, fc;              /* stored per emitted photon */
    double t_emit, t_store, t_irr; /* seconds per emitted photon, stored photon, irradiance record */
    int stride;                 /* photons.irradiance_stride */
    bool separate;              /* the caustic map has an (aimed) stream of its own */
} photon_rates;

static double emitted_for(uint64_t tg, uint64_t tc, double fg, double fc, uint64_t max_emitted, bool separate);

/* Predicted seconds to build maps of tg, tc photons, with a 25% margin. */
static double photon_cost(const photon_rates *r, uint64_t tg, uint64_t tc, uint64_t max_emitted)
{
    double e = emitted_for(tg, tc, r->fg, r->fc, max_emitted, r->separate);
    double ng = fmin((double)tg, r->fg * e), nc = fmin((double)tc, r->fc * e);
    double irr = r->stride > 0 ? ng / r->stride * r->t_irr : 0.0;
    return 1.25 * (e * r->t_emit + (ng + nc) * r->t_store + irr);
}

/* Emitted photons the build needs for targets tg, tc, given the stored fractions. */
static double emitted_for(uint64_t tg, uint64_t tc, double fg, double fc, uint64_t max_emitted, bool separate)
{
    if (separate) { /* two streams, each bounded by max_emitted */
        double m = (double)max_emitted;
        double e_g = tg ? (fg > 0.0 ? fmin((double)tg / fg, m) : m) : 0.0;
        double e_c = tc ? (fc > 0.0 ? fmin((double)tc / fc, m) : m) : 0.0;
        return e_g + e_c;
    }
    double e = 0.0;
    if (tg) e = fmax(e, fg > 0.0 ? (double)tg / fg : (double)max_emitted);
    if (tc) e = fmax(e, fc > 0.0 ? (double)tc / fc : (double)max_emitted);
    return fmin(e, (double)max_emitted);
}

static uint64_t auto_max_emitted(const pm_render_settings *rs)
{
    uint64_t m = rs->photons.global > rs->photons.caustic ? rs->photons.global : rs->photons.caustic;
    /* Through the JSON formats: 30 emitted per stored photon of the larger map, so a map only
     * a rare path reaches stops early instead of tracing for minutes. C callers: the build's
     * old bound. */
    return rs->photons_auto ? 30 * m : 200 * m + 100000;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Where the camera looks: a 16 x 16 grid of primary rays to the first surface that gathers
 * photons; at each hit the density of the pilot map's photons (the 16 nearest on that surface,
 * count / (pi r^2), area from the nearest photons alone so it is what a lookup there sees).
 * *q_lo receives the 25th percentile of those densities in stored photons per unit area of the
 * pilot map, *q_med the median; returns the number of hits measured (0: none). Deterministic:
 * fixed rays, a fixed pilot. */
enum { VIS_GRID = 16, VIS_K = 16 };
static int visible_density(const pm_scene *scene, const pm_photon_map *pilot, double *q_lo, double *q_med, pm_error *err)
{
    pm_camera cam;
    int w, h;
    pm_scene_image_size(scene, &w, &h);
    if (pm_camera_init(&cam, pm_scene_camera(scene), w, h, err) != PM_OK) return 0;
    pm_knn_scratch ks;
    if (pm_knn_scratch_init(&ks, VIS_K, err) != PM_OK) return 0;
    double dens[VIS_GRID * VIS_GRID];
    int nd = 0;
    for (int j = 0; j < VIS_GRID; j++)
        for (int i = 0; i < VIS_GRID; i++) {
            float3 o, d;
            pm_camera_ray(&cam, ((float)i + 0.5f) * (float)w / VIS_GRID, ((float)j + 0.5f) * (float)h / VIS_GRID,
                          (pm_float2){0.5f, 0.5f}, &o, &d);
            pm_hit hit;
            /* through smooth specular surfaces (mirrors, glass) to what is seen in them */
            for (int bounce = 0; bounce < 4; bounce++) {
                if (!pm_scene_intersect(scene, o, d, INFINITY, &hit) || !hit.mat) goto next;
                if (pm_material_gathers(hit.mat)) break;
                if (!pm_material_is_specular_only(hit.mat)) goto next;
                float3 n = f3_dot(d, hit.ng) < 0.0f ? hit.ng : f3_neg(hit.ng);
                d = f3_reflect(f3_neg(d), n);
                o = f3_add(hit.p, f3_scale(n, 1e-4f * (1.0f + f3_len(hit.p))));
                if (bounce == 3) goto next;
            }
            float3 n = f3_dot(d, hit.ns) < 0.0f ? hit.ns : f3_neg(hit.ns);
            float r2;
            int c = pm_photon_map_knn_surface(pilot, hit.p, n, VIS_K, INFINITY, PM_ENVELOPE_DISC, &ks, &r2);
            if (c >= 2 && r2 > 0.0f && isfinite(r2)) dens[nd++] = (double)(c - 1) / (PM_PI * (double)r2);
        next:;
        }
    pm_knn_scratch_release(&ks);
    if (nd == 0) return 0;
    qsort(dens, (size_t)nd, sizeof *dens, cmp_double);
    *q_lo = dens[nd / 4];
    *q_med = dens[nd / 2];
    return nd;
}

pm_status pm_render_resolve(pm_render_job *job, pm_error *err)
{
    if (job->resolved) return PM_OK;
    if (!job->start_ns) job->start_ns = pm_now_ns();
    pm_render_settings *rs = &job->settings;
    pm_render_stats *st = &job->stats;
    memset(st, 0, sizeof *st);
    const pm_integrator_type *it = pm_integrator_find(rs->integrator);
    if (!it) return pm_error_set(err, PM_ERR_INVALID, "render.integrator", "unknown integrator \"%s\"", rs->integrator);
    const pm_scene *scene = job->scene;
    int W, H;
    pm_scene_image_size(scene, &W, &H);
    double budget = rs->stop.max_seconds > 0.0f ? (double)rs->stop.max_seconds : 0.0;
    double reserve = job->reserve_s > 0.0 ? job->reserve_s : job->reserve_s < 0.0 ? 0.0 : output_estimate_s(job);
    /* A loaded machine writes slower too: the estimate grows by how much longer than its CPU
     * time loading took on this thread (mostly single-threaded work), when that was measurable. */
    double slow = 1.0;
    if (job->reserve_s == 0.0) {
        struct timespec ts;
        double wall = secs(pm_now_ns() - job->start_ns);
        if (clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts) == 0) {
            double cpu = (double)ts.tv_sec + ts.tv_nsec * 1e-9 - secs(job->start_cpu_ns);
            if (wall > 0.05 && cpu > 0.0) slow = fmin(fmax(wall / cpu, 1.0), 8.0);
        }
        reserve *= slow;
    }
    if (budget > 0.0) {
        job->deadline_ns = job->start_ns + (int64_t)((budget - reserve) * 1e9);
        job->prep_deadline_ns = job->start_ns + (int64_t)(PM_BUDGET_PREP_SHARE * budget * 1e9);
        double used = secs(pm_now_ns() - job->start_ns);
        char why[64] = "";
        if (slow > 1.2) snprintf(why, sizeof why, " (%.1fx the estimate: the machine is loaded)", slow);
        pm_stats_decide(st, "time budget %.3g s from the job's start (%.2f s used loading the scene); %.2f s kept for writing "
                        "the outputs%s", budget, used, reserve, why);
    }
    if (strcmp(rs->integrator, "auto") == 0) {
        pm_status as = pm_auto_choose(job, err);
        if (as != PM_OK) return as;
    }
    if (!pm_integrator_uses_photon_maps(rs->integrator)) goto done;

    pm_photon_settings *ps = &rs->photons;
    uint64_t full_g, full_c;
    pm_render_auto_photons(W, H, &full_g, &full_c);
    /* Progressive photonmap: the counts are per pass, and a budget ends the passes instead of
     * shrinking the maps (photonmap_progressive.c). */
    bool progressive = pm_pm_progressive_decide(job);
    if (progressive) pm_pm_progressive_auto_photons(W, H, &full_g, &full_c);
    bool auto_g = rs->photons_auto && !(rs->photons_given & PM_GIVEN_GLOBAL);
    bool auto_c = rs->photons_auto && !(rs->photons_given & PM_GIVEN_CAUSTIC);
    bool auto_e = !(rs->photons_given & PM_GIVEN_MAX_EMITTED) && ps->max_emitted == 0;
    if (auto_g) ps->global = full_g;
    if (auto_c) ps->caustic = full_c;
    bool nondelta, delta, transmission, black;
    pm_photon_needs needs = pm_pm_scene_needs(scene, ps, &nondelta, &delta, &transmission, &black);
    if (!needs.global) auto_g = false;
    if (!needs.caustic) auto_c = false;
    if (!needs.global && !needs.caustic) goto done; /* no maps: prepare says why */
    if (auto_e) ps->max_emitted = auto_max_emitted(rs);

    /* The pilot: the first PILOT_EMITTED photons of the real trace (same streams, no targets,
     * no precomputation), for the fraction of emitted photons each map stores and, under a
     * budget, the time per emitted photon, per stored photon (kd-tree builds) and per
     * precomputed irradiance record (timed on the pilot's global map). */
    bool want_radius = ps->importons == 0 && ((needs.global && ps->max_radius <= 0.0f) || (needs.caustic && ps->caustic_max_radius <= 0.0f));
    double fg = 0.0, fc = 0.0, t_emit = 0.0, t_store = 0.0, t_irr = 0.0;
    bool aimed_streams = false; /* caustic photons from an aimed stream of their own */
    double vis_lo = 0.0, vis_med = 0.0, vis_n = 0.0; /* visible density of the pilot's global map */
    int vis_hits = 0;
    if (want_radius || budget > 0.0) {
        pm_photon_settings pilot = *ps;
        pilot.global = pilot.caustic = (uint64_t)PILOT_EMITTED * (uint64_t)(ps->max_depth + 2);
        pilot.max_emitted = PILOT_EMITTED;
        pilot.importons = 0;
        pilot.irradiance_stride = 0;
        pilot.shadow = 0;
        pm_photon_needs pneeds = needs;
        pneeds.shadow = false;
        struct pm_photon_maps *m = NULL;
        int64_t t0 = pm_now_ns();
        pm_status s = pm_photon_maps_build(scene, &pilot, rs->seed, pneeds, job->pool, NULL, &m, err);
        if (s != PM_OK) return s;
        double e = m->emitted ? (double)m->emitted : 1.0;
        size_t ng = m->global ? pm_photon_map_count(m->global) : 0, nc = m->caustic ? pm_photon_map_count(m->caustic) : 0;
        /* Aimed caustic photons (photon_aim.c) are a stream of their own: each map's fraction
         * is over its own stream, and the streams' costs add (photon_cost). */
        double eu = m->caustic_aimed && m->emitted_unaimed ? (double)m->emitted_unaimed : e;
        double ea = m->caustic_aimed && m->emitted_aim ? (double)m->emitted_aim : e;
        fg = (double)ng / eu;
        fc = (double)nc / ea;
        aimed_streams = m->caustic_aimed;
        t_emit = m->trace_s / e;
        t_store = ng + nc ? m->build_s / (double)(ng + nc) : 0.0;
        if (budget > 0.0 && !progressive && ps->irradiance_stride > 0 && ng > 0) {
            enum { PROBES = 256 };
            pm_knn_scratch ks;
            if (pm_knn_scratch_init(&ks, ps->estimate, err) != PM_OK) {
                pm_photon_maps_free(m);
                return PM_ERR_NOMEM;
            }
            const pm_photon *ph = pm_photon_map_photons(m->global);
            int64_t ti = pm_now_ns();
            for (int i = 0; i < PROBES; i++) {
                const pm_photon *p = &ph[(size_t)i * ng / PROBES];
                (void)pm_photon_irradiance(m->global, pm_photon_pos(p), f3_neg(pm_photon_dir(p)), ps->estimate, m->global_radius,
                                           ps->envelope, ps->filter, ps->cone_k, &ks);
            }
            t_irr = secs(pm_now_ns() - ti) / PROBES / (double)pm_pool_size(job->pool);
            pm_knn_scratch_release(&ks);
        }
        if (want_radius && needs.global && ps->max_radius <= 0.0f && ng > 0) {
            vis_hits = visible_density(scene, m->global, &vis_lo, &vis_med, err);
            vis_n = (double)ng;
        }
        pm_photon_maps_free(m);
        pm_stats_decide(st, "photon pilot: %llu photons in %.3f s; the global map stores %.3g, the caustic map %.3g per emitted photon",
                        (unsigned long long)e, secs(pm_now_ns() - t0), fg, fc);
    }

    /* Under a budget: halve the automatic counts until the predicted trace (with a 25% margin
     * for the kd-tree builds) fits the photon share. Halving keeps repeated jobs on the same
     * counts, so they share cached maps. */
    if (budget > 0.0 && !progressive) {
        double share = PM_BUDGET_PHOTON_SHARE * budget;
        double left = budget * PM_BUDGET_PREP_SHARE - secs(pm_now_ns() - job->start_ns);
        if (left < share) share = left > 0.0 ? left : 0.0;
        photon_rates pr = {fg, fc, t_emit, t_store, t_irr, ps->irradiance_stride, aimed_streams};
        double cost = photon_cost(&pr, needs.global ? ps->global : 0, needs.caustic ? ps->caustic : 0, ps->max_emitted);
        int halvings = 0;
        while (cost > share && ((auto_g && ps->global / 2 >= BUDGET_MIN_GLOBAL) || (auto_c && ps->caustic / 2 >= BUDGET_MIN_CAUSTIC))) {
            if (auto_g && ps->global / 2 >= BUDGET_MIN_GLOBAL) ps->global /= 2;
            if (auto_c && ps->caustic / 2 >= BUDGET_MIN_CAUSTIC) ps->caustic /= 2;
            if (auto_e) ps->max_emitted = auto_max_emitted(rs);
            cost = photon_cost(&pr, needs.global ? ps->global : 0, needs.caustic ? ps->caustic : 0, ps->max_emitted);
            halvings++;
        }
        if (cost > share)
            pm_stats_decide(st, "photon budget cannot be met: the %s maps need about %.2f s, more than the %.2f s (%.0f%% of %.3g s) "
                            "photons may use", halvings ? "smallest automatic" : auto_g || auto_c ? "automatic" : "given",
                            cost, share, 100.0 * share / budget, budget);
        else
            pm_stats_decide(st, "photon budget: about %.2f s of %.3g s (%.0f%%; photons may use %.0f%%, photons and "
                            "preprocessing %.0f%%)%s", cost, budget, 100.0 * cost / budget, 100.0 * PM_BUDGET_PHOTON_SHARE,
                            100.0 * PM_BUDGET_PREP_SHARE, halvings ? "" : "; automatic counts kept");
        if (halvings)
            pm_stats_decide(st, "photon counts for the budget: global 1/%llu, caustic 1/%llu of the automatic ones",
                            (unsigned long long)(auto_g && ps->global ? full_g / ps->global : 1),
                            (unsigned long long)(auto_c && ps->caustic ? full_c / ps->caustic : 1));
    }
    /* Progressive under a budget: one pass's maps may take PROGRESSIVE_PASS_SHARE of it (the
     * first pass cannot be cut, and the radii shrink per pass, so passes should be many). */
    if (budget > 0.0 && progressive) {
        const double PROGRESSIVE_PASS_SHARE = 0.05;
        double share = PROGRESSIVE_PASS_SHARE * budget;
        photon_rates pr = {fg, fc, t_emit, t_store, 0.0, 0, aimed_streams};
        double cost = photon_cost(&pr, needs.global ? ps->global : 0, needs.caustic ? ps->caustic : 0, ps->max_emitted);
        int halvings = 0;
        while (cost > share && ((auto_g && ps->global / 2 >= BUDGET_MIN_GLOBAL) || (auto_c && ps->caustic / 2 >= BUDGET_MIN_CAUSTIC))) {
            if (auto_g && ps->global / 2 >= BUDGET_MIN_GLOBAL) ps->global /= 2;
            if (auto_c && ps->caustic / 2 >= BUDGET_MIN_CAUSTIC) ps->caustic /= 2;
            if (auto_e) ps->max_emitted = auto_max_emitted(rs);
            cost = photon_cost(&pr, needs.global ? ps->global : 0, needs.caustic ? ps->caustic : 0, ps->max_emitted);
            halvings++;
        }
        pm_stats_decide(st, "progressive: one pass's photons about %.2f s (%.1f%% of %.3g s; a pass's photons may use %.0f%%)%s",
                        cost, 100.0 * cost / budget, budget, 100.0 * PROGRESSIVE_PASS_SHARE,
                        halvings ? "; automatic per-pass counts halved to fit" : "");
    }
    if (auto_g) pm_stats_decide(st, "photons.global %llu (auto: %s)", (unsigned long long)ps->global,
                                progressive ? (ps->global == full_g ? "per pass, 2 per pixel" : "per pass, reduced for the budget") : ps->global == full_g ? "2 per pixel" : "reduced for the budget");
    if (auto_c) pm_stats_decide(st, "photons.caustic %llu (auto: %s)", (unsigned long long)ps->caustic,
                                progressive ? (ps->caustic == full_c ? "per pass, 1 per 2 pixels" : "per pass, reduced for the budget") : ps->caustic == full_c ? "1 per pixel" : "reduced for the budget");
    if (auto_e && rs->photons_auto) pm_stats_decide(st, "photons.max_emitted %llu (auto: 30 per stored photon of the larger map)",
                                                    (unsigned long long)ps->max_emitted);

    /* The radii from the map sizes the build will reach: the target, or fewer where the
     * pilot's stored fraction says max_emitted stops the map first. */
    if (want_radius) {
        if (needs.global && ps->max_radius <= 0.0f) {
            double n = fmin((double)ps->global, floor(fg * (double)ps->max_emitted));
            /* progressive: the bound of its k nearest, fewer than photons.estimate */
            int k = progressive ? pm_pm_progressive_k(ps) : ps->estimate;
            float scene_r = pm_photon_default_radius(scene, k, (uint64_t)n);
            /* From what the camera sees: at the 25th percentile of the visible density (scaled
             * from the pilot's map to the full one) a disc of radius sqrt(k / (pi rho)) holds k
             * photons; twice that bounds the search, so three quarters of what is seen find k
             * photons well inside it and the sparse rest still gathers. Never above the
             * scene-wide radius. */
            if (vis_hits > 0 && vis_lo > 0.0 && n > 0.0) {
                double rho = vis_lo * n / vis_n;
                float r = (float)(2.0 * sqrt((double)k / (PM_PI * rho)));
                ps->max_radius = fminf(r, scene_r);
                pm_stats_decide(st, "global lookup radius %.4g (auto: k = %d photons in a disc of half that at the 25th "
                                "percentile of the photon density the camera sees, %.4g per unit area over %d visible "
                                "points (median %.4g), for %.0f photons%s; the scene-wide radius would be %.4g)",
                                ps->max_radius, k, rho, vis_hits, vis_med * n / vis_n, n,
                                r > scene_r ? ", capped at the scene-wide radius" : "", scene_r);
            } else {
                ps->max_radius = scene_r;
                pm_stats_decide(st, "global lookup radius %.4g (auto: from the scene area and %.0f photons%s; the camera "
                                "sees no surface the pilot's photons reach)", ps->max_radius, n,
                                n < (double)ps->global ? ", where max_emitted will stop the map" : "");
            }
        }
        if (needs.caustic && ps->caustic_max_radius <= 0.0f) {
            double n = fmin((double)ps->caustic, floor(fc * (double)ps->max_emitted));
            ps->caustic_max_radius = pm_photon_default_radius(scene, ps->caustic_estimate, (uint64_t)n);
            pm_stats_decide(st, "caustic lookup radius %.4g (auto: from the scene area and %.0f photons%s)",
                            ps->caustic_max_radius, n, n < (double)ps->caustic ? ", where max_emitted will stop the map" : "");
        }
    }
done:
    /* Resolved: the counts are plain settings now (a key of them names the maps exactly). */
    rs->photons_auto = 0;
    rs->photons_given = 0;
    job->resolved = true;
    return PM_OK;
}

void pm_render_plan_make(const pm_render_job *job, const pm_integrator_type *it, pm_render_plan *plan)
{
    const pm_render_settings *rs = &job->settings;
    memset(plan, 0, sizeof *plan);
    plan->image = it->passes != NULL;
    plan->budget = rs->stop.max_seconds > 0.0f && job->deadline_ns;
    if (plan->image) {
        /* Whole-image passes: render.spp of them, or with a stop criterion up to stop.max_spp
         * (as for per-sample integrators); a pass cannot shrink, stops part-way only when the
         * integrator says so (cut), and the error criterion needs its estimate. */
        bool stop_mode = rs->stop.max_seconds > 0.0f || rs->stop.target_error > 0.0f;
        plan->spp_max = (uint32_t)(stop_mode ? rs->stop.max_spp : rs->spp);
        plan->first_pass_spp = plan->pass_spp = 1;
        plan->planned = rs->stop.max_seconds > 0.0f ? 0 : (int)plan->spp_max;
        plan->cut = it->passes->cut;
        plan->target_error = it->passes->estimate ? rs->stop.target_error : 0.0f;
        return;
    }
    /* Per-sample: one pass of spp samples, or (with a stop criterion or adaptive sampling)
     * several, each adding samples to every pixel still being refined. */
    bool stop_mode = rs->stop.max_seconds > 0.0f || rs->stop.target_error > 0.0f;
    plan->adaptive = rs->adaptive.enabled != 0;
    plan->spp_max = (uint32_t)(stop_mode ? rs->stop.max_spp : rs->spp);
    int pass_spp = (int)plan->spp_max;
    if (stop_mode) pass_spp = rs->stop.pass_spp > 0 ? rs->stop.pass_spp : 4;
    /* Under a time budget with automatic passes the first pass is 1 spp (the least work that
     * gives every pixel a value); later ones are sized to the time left. */
    plan->first_pass_spp = plan->budget && rs->stop.pass_spp <= 0 && !plan->adaptive ? 1 : pass_spp;
    plan->pass_spp = plan->adaptive ? rs->adaptive.step : pass_spp;
    plan->planned = plan->adaptive ? 0 : (int)((plan->spp_max + (uint32_t)pass_spp - 1) / (uint32_t)pass_spp);
    if (stop_mode && rs->stop.max_seconds > 0.0f) plan->planned = 0;
    plan->shrinkable = !plan->adaptive;
    plan->cut = true;
    plan->target_error = rs->stop.target_error;
}
