/* live.h — the running render's state shared between the scheduler and HTTP threads: the
 * pm_render_job (its film) under a reference count, the error curve as published after each
 * pass, and the preview PNG cache. A render's film is freed when the last holder lets go, never
 * while a preview copies it; no lock is held while a PNG is encoded. */
#ifndef PM_SRV_LIVE_H
#define PM_SRV_LIVE_H

#include <stdatomic.h>
#include <stddef.h>

#include <jansson.h>

#include "pm_error.h"
#include "pm_render.h"

typedef struct pm_live pm_live;

/* An encoded preview, shared by every response that sends it (reference counted). */
typedef struct {
    atomic_int refs;
    size_t len;
    unsigned char *data;
} pm_png_buf;
void pm_png_buf_release(void *buf); /* MHD free callback: drops one reference */

/* Wraps rj (owned from now on: its film and rj itself are freed with the last reference) with
 * one reference, the caller's. Hooks rj->on_pass so the curve is published. progress: the
 * job's, read for the phase (outlives the live: the job record is held by the scheduler). */
pm_live *pm_live_new(pm_render_job *rj, const pm_progress *progress);
void pm_live_ref(pm_live *l);
void pm_live_unref(pm_live *l);

/* The curve as of the last pass, as JSON. Call under the jobs lock (the on_pass hook copies
 * into it under the same lock). */
json_t *pm_live_curve_json(const pm_live *l);

/* The preview of the render's beauty layer, with one reference for the caller
 * (pm_png_buf_release). PM_ERR_NOT_FOUND before the render phase. At most one encoding runs
 * per render; a preview is re-encoded once progress moved and the last one is older than
 * max(PM_PREVIEW_MIN_S, PM_PREVIEW_DUTY x the last encoding's time), so previews cost at most
 * 1/PM_PREVIEW_DUTY of one core however many clients ask; requests meanwhile get the last
 * encoded preview without waiting. Takes no jobs lock. */
#define PM_PREVIEW_MIN_S 0.25
#define PM_PREVIEW_DUTY 20.0
pm_status pm_live_preview(pm_live *l, pm_png_buf **out, pm_error *err);

#endif
