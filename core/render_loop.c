/* render_loop.c — the one pass/stop/progress loop of every render (pm_render_passes): it runs
 * the passes of a per-sample tile renderer or of a whole-image integrator (sppm, progressive
 * photonmap) alike, and
 * decides when to stop — samples taken, every pixel converged (adaptive), the estimated error
 * below stop.target_error, the time budget spent, or cancelled — keeping the progress, the
 * statistics and the error curve. Owns nothing beyond one call. */
#include <math.h>

#include "render_internal.h"

static double secs_since(int64_t t0) { return (double)(pm_now_ns() - t0) * 1e-9; }

void pm_render_progress_start(pm_render_job *job, const pm_render_plan *plan, int64_t ntiles)
{
    pm_progress *pg = job->progress;
    job->stats.stop_reason = "spp";
    job->stats.est_rmse = job->stats.est_relmse = -1.0;
    if (pg) {
        atomic_store(&pg->tiles_total, plan->planned ? ntiles * plan->planned : ntiles);
        atomic_store(&pg->tiles_done, 0);
        atomic_store(&pg->passes_total, plan->planned);
        atomic_store(&pg->passes_done, 0);
        atomic_store(&pg->est_error, -1.0);
        /* the render's part of a time budget (from now to the job's deadline), for progress */
        atomic_store(&pg->budget_s, job->deadline_ns ? fmax((double)(job->deadline_ns - pm_now_ns()) * 1e-9, 1e-3)
                                                     : (double)job->settings.stop.max_seconds);
        atomic_store(&pg->phase_start_ns, pm_now_ns());
        pm_progress_set_phase(pg, PM_PHASE_RENDERING);
    }
}

pm_status pm_render_passes(pm_render_job *job, const pm_render_plan *plan, const pm_pass_source *src, pm_error *err)
{
    pm_progress *pg = job->progress;
    const atomic_int *cancel = pg ? &pg->cancel : NULL;
    int64_t ntiles = src->tiles_per_pass;
    pm_render_progress_start(job, plan, ntiles);
    int64_t t_render = pm_now_ns();
    int64_t t_start = job->start_ns ? job->start_ns : t_render; /* the job's clock */
    uint32_t done_spp = 0;
    double last_pass_s = 0.0;
    for (int pass = 0;; pass++) {
        if (src->sweep && pass > 0) {
            if (!src->sweep(src->self)) {
                job->stats.stop_reason = "adaptive";
                break;
            }
        } else if (done_spp >= plan->spp_max) {
            break;
        }
        /* A time budget (from the job's start, ending where the outputs must be written)
         * stops before a pass that would overrun it, after at least one; a pass of whole
         * samples is shrunk to what the time left holds at the rate measured so far. */
        int this_spp = pass == 0 ? plan->first_pass_spp : plan->pass_spp;
        if (plan->budget && pass > 0) {
            double left = (double)(job->deadline_ns - pm_now_ns()) * 1e-9;
            if (plan->shrinkable && done_spp > 0) {
                double per_spp = secs_since(t_render) / (double)done_spp;
                int fit = per_spp > 0.0 ? (int)fmin(left / per_spp, (double)this_spp) : this_spp;
                if (fit < this_spp) this_spp = fit;
            } else if (left < (src->next_cost ? src->next_cost(src->self, last_pass_s) : last_pass_s)) {
                this_spp = 0;
            }
            if (this_spp < 1) {
                job->stats.stop_reason = "max_seconds";
                break;
            }
        }
        pm_pass p = {pass, done_spp,
                     done_spp + (uint32_t)this_spp < plan->spp_max ? done_spp + (uint32_t)this_spp : plan->spp_max,
                     plan->cut && plan->budget && pass > 0 ? job->deadline_ns : 0};
        if (pg && plan->planned == 0) {
            atomic_store(&pg->tiles_done, 0);
            atomic_store(&pg->tiles_total, ntiles);
        }
        int64_t tp = pm_now_ns();
        pm_status st = src->run(src->self, &p, err);
        if (st != PM_OK) return st;
        last_pass_s = secs_since(tp);
        if (cancel && atomic_load(cancel)) break;
        if (pg && !src->counts_own_tiles) atomic_fetch_add(&pg->tiles_done, 1);
        bool cut = p.deadline_ns && pm_now_ns() > p.deadline_ns; /* the deadline ended this pass */
        done_spp = p.s1;
        job->stats.passes = pass + 1;
        double ermse = -1, erel = -1;
        if (src->estimate && src->estimate(src->self, &ermse, &erel)) {
            job->stats.est_rmse = ermse;
            job->stats.est_relmse = erel;
        }
        if (pg) {
            atomic_store(&pg->passes_done, pass + 1);
            atomic_store(&pg->est_error, erel >= 0 ? sqrt(erel) : -1.0);
        }
        pm_render_record_pass(job, secs_since(t_start), (int)(src->max_spp ? src->max_spp(src->self) : done_spp), ermse, erel);
        if (plan->target_error > 0.0f && erel >= 0.0 && sqrt(erel) <= plan->target_error) {
            job->stats.stop_reason = "target_error";
            break;
        }
        if (cut) {
            job->stats.stop_reason = "max_seconds";
            break;
        }
    }
    return PM_OK;
}
