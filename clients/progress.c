/* progress.c — shows a render's progress while it runs: a redrawn bar with phase, percent and
 * ETA on a terminal, a plain line every few seconds otherwise (logs, CI). */
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include <unistd.h>

#include "cli.h"

struct pm_cli_progress {
    pm_progress *p;
    pthread_t thread;
    int tty;
    atomic_int stop;
};

static void draw(pm_cli_progress *cp, int final)
{
    pm_progress *p = cp->p;
    int phase = atomic_load(&p->phase);
    double frac = 0.0;
    if (phase == PM_PHASE_PHOTONS) {
        long long t = atomic_load(&p->photons_target);
        frac = t > 0 ? (double)atomic_load(&p->photons_stored) / (double)t : 0.0;
    } else if (phase == PM_PHASE_RENDERING || phase == PM_PHASE_DONE) {
        long long t = atomic_load(&p->tiles_total);
        frac = t > 0 ? (double)atomic_load(&p->tiles_done) / (double)t : 0.0;
    }
    if (frac > 1.0) frac = 1.0;
    double el = (double)(pm_now_ns() - atomic_load(&p->phase_start_ns)) * 1e-9;
    double eta = frac > 0.01 ? el * (1.0 - frac) / frac : -1.0;
    if (cp->tty) {
        char bar[31];
        int n = (int)(frac * 30.0);
        for (int i = 0; i < 30; i++) bar[i] = i < n ? '#' : '.';
        bar[30] = '\0';
        if (eta >= 0) fprintf(stderr, "\r%-10s [%s] %5.1f%%  eta %5.1fs ", pm_phase_name(phase), bar, frac * 100.0, eta);
        else fprintf(stderr, "\r%-10s [%s] %5.1f%%              ", pm_phase_name(phase), bar, frac * 100.0);
        if (final) fputc('\n', stderr);
    } else {
        fprintf(stderr, "progress: %s %.1f%%\n", pm_phase_name(phase), frac * 100.0);
    }
    fflush(stderr);
}

static void *run(void *arg)
{
    pm_cli_progress *cp = arg;
    int ticks = 0;
    while (!atomic_load(&cp->stop)) {
        struct timespec ts = {0, 100 * 1000 * 1000};
        nanosleep(&ts, NULL);
        ticks++;
        if (cp->tty ? (ticks % 2 == 0) : (ticks % 50 == 0)) draw(cp, 0);
    }
    return NULL;
}

pm_cli_progress *pm_cli_progress_start(pm_progress *p, int quiet)
{
    if (quiet) return NULL;
    pm_cli_progress *cp = calloc(1, sizeof *cp);
    if (!cp) return NULL;
    cp->p = p;
    cp->tty = isatty(2);
    if (pthread_create(&cp->thread, NULL, run, cp) != 0) {
        free(cp);
        return NULL;
    }
    return cp;
}

void pm_cli_progress_stop(pm_cli_progress *cp)
{
    if (!cp) return;
    atomic_store(&cp->stop, 1);
    pthread_join(cp->thread, NULL);
    if (cp->tty) draw(cp, 1);
    free(cp);
}
