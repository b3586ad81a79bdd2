/* photonmap_progressive_mode.c — when photonmap runs progressively (photons.progressive: auto
 * turns it on with a time budget or a target error, and reports why), which integrator type a
 * job then runs (pm_integrator_variant), whether it reads cached maps, and the progressive
 * mode's automatic per-pass parameters (photon counts, final-gather rays, k). The passes
 * themselves: photonmap_progressive.c. */
#include <math.h>
#include <string.h>

#include "photon_common.h"

/* Automatic per-pass photon counts: two stored global photons per pixel (5e4..1e6), one caustic
 * per two pixels (1e4..5e5). Measured on the bench-real scenes at 128x128 (docs/BENCHMARKS.md):
 * a pass's cost is mostly its gather lookups, and denser maps make those cheaper (the k nearest
 * are closer) and less biased on meshes, so tracing 4x more than 2e4 photons per pass cost
 * ~10% more per pass; fewer than 2e4 left the floor's indirect light 6% dark. */
void pm_pm_progressive_auto_photons(int width, int height, uint64_t *global, uint64_t *caustic)
{
    double px = (double)width * (double)height;
    if (global) *global = (uint64_t)fmin(1e6, fmax(5e4, 2.0 * px));
    if (caustic) *caustic = (uint64_t)fmin(5e5, fmax(1e4, 0.5 * px));
}

/* Automatic final-gather rays per pixel and pass, and k of the global estimates' first radius.
 * Measured at 128x128 on bench-real floor and gap, 4 passes each (RMSE² x CPU seconds, lower is
 * better): k 32 / 2 rays 3.6e-4 and 0.11, k 16 / 4 rays 1.8e-4 and 0.074, k 16 / 8 rays 1.9e-4
 * and 0.065 — a pass's photons and camera paths cost as much as a few gather rays, and more
 * passes shrink the radii sooner, so 4. */
enum { AUTO_GATHER_RAYS = 4 };
/* Lookups cost about k, and the radius shrinks over the passes anyway: fewer than photonmap's 100. */
enum { AUTO_ESTIMATE = 16 };

int pm_pm_progressive_gather_rays(const pm_photon_settings *ps)
{
    return ps->progressive_gather_rays > 0 ? ps->progressive_gather_rays : AUTO_GATHER_RAYS;
}

int pm_pm_progressive_k(const pm_photon_settings *ps)
{
    return ps->progressive_estimate > 0 ? ps->progressive_estimate : AUTO_ESTIMATE;
}

bool pm_pm_progressive_decide(pm_render_job *job)
{
    pm_render_settings *rs = &job->settings;
    pm_photon_settings *ps = &rs->photons;
    pm_render_stats *st = &job->stats;
    bool photonmap = strcmp(rs->integrator, "photonmap") == 0;
    bool budget = rs->stop.max_seconds > 0.0f || rs->stop.target_error > 0.0f;
    int mode = ps->progressive;
    if (mode == PM_PROGRESSIVE_ON && !photonmap) {
        pm_stats_decide(st, "photons.progressive on ignored: only photonmap has a progressive mode (sppm is progressive)");
        mode = PM_PROGRESSIVE_OFF;
    } else if (mode == PM_PROGRESSIVE_AUTO) {
        mode = photonmap && budget ? PM_PROGRESSIVE_ON : PM_PROGRESSIVE_OFF;
        if (photonmap)
            pm_stats_decide(st, "progressive photon mapping %s (photons.progressive auto: %s)", mode == PM_PROGRESSIVE_ON ? "on" : "off",
                            mode == PM_PROGRESSIVE_ON ? (rs->stop.max_seconds > 0.0f ? "a time budget" : "a target error")
                                                      : "no time budget or target error: one set of cacheable maps");
    } else if (photonmap && mode == PM_PROGRESSIVE_ON) {
        pm_stats_decide(st, "progressive photon mapping on (photons.progressive on)");
    }
    ps->progressive = mode;
    if (mode == PM_PROGRESSIVE_ON)
        pm_stats_decide(st, "progressive: new maps every pass, radii shrinking with alpha %.3g (Knaus & Zwicker 2011); "
                        "per-pass maps are not cached", ps->progressive_alpha);
    return mode == PM_PROGRESSIVE_ON;
}

bool pm_render_uses_cached_maps(const pm_render_settings *rs)
{
    return pm_integrator_uses_photon_maps(rs->integrator) && rs->photons.progressive != PM_PROGRESSIVE_ON;
}

extern const pm_integrator_type pm_integrator_photonmap_progressive;

const pm_integrator_type *pm_integrator_variant(const pm_integrator_type *it, const pm_render_settings *rs)
{
    if (it && strcmp(it->name, "photonmap") == 0 && rs->photons.progressive == PM_PROGRESSIVE_ON)
        return &pm_integrator_photonmap_progressive;
    return it;
}

