/* render_curve.c — the run-time-against-error curve (pm_render_record_pass): one point per
 * pass with the estimated error and, when the job has a reference image, the error against
 * it over the rendered region. The curve is private to the render thread; job->on_pass
 * publishes copies. */
#include <math.h>

#include "pm_render.h"

void pm_render_record_pass(pm_render_job *job, double t, int spp, double est_rmse, double est_relmse)
{
    pm_render_stats *st = &job->stats;
    if (st->ncurve >= PM_MAX_CURVE) {
        /* Full: keep every second of the points so far, so the curve still spans the whole run
         * (the past at half the time resolution, the newest pass always present). Only the
         * render thread touches the curve; others see the copies made by job->on_pass. */
        int half = PM_MAX_CURVE / 2;
        st->ncurve = half;
        for (int i = 1; i < half; i++) st->curve[i] = st->curve[2 * i];
    }
    pm_curve_point cp = {t, spp, est_rmse, est_relmse, -1.0, -1.0};
    const pm_film *f = &job->film, *r = job->reference;
    if (r && r->full_width == f->full_width && r->full_height == f->full_height) {
        /* The rendered region against the same region of the reference. */
        double se = 0, re = 0;
        size_t cnt = 0;
        for (int y = 0; y < f->height; y++)
            for (int x = 0; x < f->width; x++) {
                int rx = f->x0 + x - r->x0, ry = f->y0 + y - r->y0;
                if (rx < 0 || ry < 0 || rx >= r->width || ry >= r->height) continue;
                for (int c = 0; c < 3; c++) {
                    double a = f->layers[0][((size_t)y * f->width + x) * 3 + c];
                    double b = r->layers[0][((size_t)ry * r->width + rx) * 3 + c];
                    if (!isfinite(b)) continue;
                    se += (a - b) * (a - b);
                    re += (a - b) * (a - b) / (b * b + 0.01);
                    cnt++;
                }
            }
        if (cnt) {
            cp.rmse = sqrt(se / cnt);
            cp.relmse = re / cnt;
        }
    }
    st->curve[st->ncurve] = cp;
    st->ncurve++;
    if (job->on_pass) job->on_pass(job->on_pass_ctx, job);
}
