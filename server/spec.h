/* spec.h — a job request ("spec": the JSON body of POST /v1/jobs, persisted as spec.json) turned
 * into what core renders: the scene description and render settings, with every check a
 * submission must pass. The HTTP handler validates with it before answering 202 and the
 * scheduler resolves the same spec again when the job runs, so both follow one path. */
#ifndef PM_SRV_SPEC_H
#define PM_SRV_SPEC_H

#include <stdbool.h>
#include <stdint.h>

#include <jansson.h>

#include "pm_error.h"
#include "pm_render.h"
#include "pm_scene.h"

typedef struct {
    pm_scene_desc desc;
    pm_render_settings rs;
    char scene_name[64];   /* "" for an inline scene */
    unsigned outputs;      /* PM_OUT_* */
    int priority;
    char reference[64];    /* "" or the name of a reference image in --references */
} pm_spec;

enum { PM_PRIORITY_MIN = -1000, PM_PRIORITY_MAX = 1000 };

/* Validate and resolve a request. Errors name the field ("scene.shapes[2].radius",
 * "render.spp", "image.width", "outputs[1]", "priority"). On success free with pm_spec_free. */
pm_status pm_spec_resolve(const json_t *req, pm_spec *out, pm_error *err);
/* The same for a job with a bundle: the inline scene's files (meshes, textures, environment
 * images) resolve relative to bundle_dir and may not leave it; scene_name is refused. */
pm_status pm_spec_resolve_in(const json_t *req, const char *bundle_dir, pm_spec *out, pm_error *err);
void pm_spec_free(pm_spec *s);
/* Estimated peak memory of the render (film layers + photon maps), in bytes. */
uint64_t pm_spec_estimate_bytes(const pm_spec *s);

#endif
