/* render_meta.c — the metadata a finished render writes into its film (pm_render_set_meta):
 * what ran (integrator, seed, depth), how far (spp, passes, why it stopped, the estimated
 * error), how long, what was discarded, and every decision the render made. */
#include <stdio.h>

#include "render_internal.h"

_Static_assert(PM_MAX_DECISIONS * (sizeof ((pm_render_stats *)0)->decisions[0] + 2) <= PM_META_VALUE_BYTES,
               "the decisions metadata holds every decision");

void pm_render_set_meta(pm_render_job *job)
{
    const pm_render_settings *rs = &job->settings;
    const pm_render_stats *st = &job->stats;
    pm_film *f = &job->film;
    pm_film_set_meta(f, "integrator", "%s", rs->integrator);
    pm_film_set_meta(f, "spp", "%d", st->spp_done);
    pm_film_set_meta(f, "mean_spp", "%.2f", st->mean_spp);
    pm_film_set_meta(f, "passes", "%d", st->passes);
    pm_film_set_meta(f, "stop_reason", "%s", st->stop_reason);
    if (st->est_relmse >= 0) pm_film_set_meta(f, "estimated_error", "rmse=%.6g relmse=%.6g", st->est_rmse, st->est_relmse);
    pm_film_set_meta(f, "seed", "%llu", (unsigned long long)rs->seed);
    pm_film_set_meta(f, "max_depth", "%d", rs->max_depth);
    pm_film_set_meta(f, "render_seconds", "%.3f", st->render_s);
    pm_film_set_meta(f, "total_seconds", "%.3f", st->total_s);
    pm_film_set_meta(f, "nan_samples", "%llu", (unsigned long long)st->nan_samples);
    if (st->photons_global || st->photons_caustic)
        pm_film_set_meta(f, "photons", "emitted=%llu global=%llu caustic=%llu", (unsigned long long)st->photons_emitted,
                         (unsigned long long)st->photons_global, (unsigned long long)st->photons_caustic);
    int skipped = pm_scene_skipped_primitives(job->scene);
    if (skipped) pm_film_set_meta(f, "skipped_primitives", "%d", skipped);
    char buf[PM_META_VALUE_BYTES] = "";
    size_t used = 0;
    for (int i = 0; i < st->ndecisions && used + sizeof st->decisions[0] + 2 < sizeof buf; i++)
        used += (size_t)snprintf(buf + used, sizeof buf - used, "%s%s", i ? "; " : "", st->decisions[i]);
    if (used) pm_film_set_meta(f, "decisions", "%s", buf);
}
