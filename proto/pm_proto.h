/* pm_proto.h — the JSON scene and job formats: parsing (jansson), strict validation driven by
 * core's parameter tables, defaults, and canonical hashing. Turns JSON into the plain C structs
 * core understands (pm_scene_desc, pm_render_settings). See proto/scene.md for the format. */
#ifndef PM_PROTO_H
#define PM_PROTO_H

#include <jansson.h>
#include <stddef.h>

#include "pm_error.h"
#include "pm_render.h"
#include "pm_scene.h"

/* Limits on what a scene may ask for (each with its reason). */
#include "pm_limits.h"

/* Parse and validate a scene document (text). base_dir is the directory mesh paths are
 * relative to (and may not escape); NULL forbids meshes. On success *desc and *rs are filled
 * (rs from the scene's "render" object over the defaults). Errors name the field. */
pm_status pm_proto_parse_scene(const char *text, size_t len, const char *base_dir, pm_scene_desc *desc,
                               pm_render_settings *rs, pm_error *err);
/* The same from a parsed JSON object (borrowed). */
pm_status pm_proto_scene_from_json(const json_t *root, const char *base_dir, pm_scene_desc *desc,
                                   pm_render_settings *rs, pm_error *err);
/* Apply a "render" object of overrides (e.g. from a job) onto rs. field_prefix names its place
 * in the error ("render"). */
pm_status pm_proto_apply_render(const json_t *render, const char *field_prefix, pm_render_settings *rs, pm_error *err);
/* Apply one "--set key.path=value" override: keys are render.* (e.g. render.spp=64,
 * render.photons.global=1e5) or any scene path (camera.fov_y_deg=30). Applied to the JSON
 * document before validation, so the same rules hold. */
pm_status pm_proto_set_override(json_t *root, const char *assignment, pm_error *err);
/* Check render settings against the scene (integrator exists, region inside the image...). */
pm_status pm_proto_check_render(const pm_render_settings *rs, const pm_scene_desc *desc, pm_error *err);

/* Canonical hashes (hex, 64 chars + NUL): photon_key covers everything photon maps depend on
 * (shapes incl. mesh bytes, materials, lights, photon settings, seed) and never the camera;
 * view_key covers the camera, image and the other render settings. */
void pm_proto_photon_key(const pm_scene_desc *desc, const pm_render_settings *rs, char out[65]);
void pm_proto_view_key(const pm_scene_desc *desc, const pm_render_settings *rs, char out[65]);

/* Read a whole file (malloc'ed, NUL-terminated). */
pm_status pm_read_file(const char *path, char **text, size_t *len, size_t max_len, pm_error *err);

#endif
