/* json_out.h — the JSON documents the daemon sends: a job's status (also persisted as
 * status.json), a job summary for lists, and error bodies. */
#ifndef PM_SRV_JSON_OUT_H
#define PM_SRV_JSON_OUT_H

#include <jansson.h>

#include "jobs.h"
#include "pm_error.h"

/* Full status of a job. Call with the job store locked. queue_position < 0 when not queued.
 * With persist, adds the internal fields status.json needs for recovery. */
json_t *pm_job_json(const pm_job *j, int queue_position, int persist);
/* Short form for GET /v1/jobs. Call with the store locked. */
json_t *pm_job_summary_json(const pm_job *j);
/* {"error": {"code", "message", "field"}} */
json_t *pm_error_json(const char *code, const char *message, const char *field);
/* A JSON string from text that may be cut inside a UTF-8 sequence (bad bytes become '?'). */
json_t *pm_json_text(const char *text);
/* The render's run-time-against-error curve as a JSON array (one point per pass). */
json_t *pm_json_curve(const pm_curve_point *curve, int n);
/* "memory" | "disk" | "traced" | "none": where a job's photon maps came from. */
const char *pm_maps_source_name(pm_maps_source s);
/* Progress fraction (0..1) of the job's current phase, and ETA in seconds (< 0 unknown). */
double pm_job_fraction(const pm_job *j, double *eta_s);

#endif
