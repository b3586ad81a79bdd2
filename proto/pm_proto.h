/* pm_proto.h — the JSON scene and job formats: parsing (jansson), strict validation driven by
 * core's parameter tables, defaults, and canonical hashing. Turns JSON into the plain C structs
 * core understands (pm_scene_desc, pm_render_settings). See proto/scene.md for the format. */
#ifndef PM_PROTO_H
#define PM_PROTO_H

#include <jansson.h>
#include <stddef.h>
#include <stdio.h>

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
/* RFC 7386 JSON merge patch: returns target with patch merged in (null deletes a key, a
 * non-object replaces). Steals the reference to target; NULL on no memory. */
json_t *pm_proto_merge_patch(json_t *target, const json_t *patch);
/* Whether an error field path ("camera.fov_y_deg", "materials[1].albedo") lies in what the
 * patch set (so the error can be reported as "patch.<field>"). */
bool pm_proto_field_in_patch(const json_t *patch, const char *field);
/* Check render settings against the scene (integrator exists, region inside the image...). */
pm_status pm_proto_check_render(const pm_render_settings *rs, const pm_scene_desc *desc, pm_error *err);

/* Canonical hashes (hex, 64 chars + NUL): photon_key covers everything photon maps depend on
 * (shapes incl. mesh bytes, materials, lights, the photon settings that shape the maps, seed)
 * and never the camera (unless importons); view_key covers the camera, image and the other
 * render settings. Key settings resolved by pm_render_resolve: then two jobs share a photon
 * key exactly when they would build the same maps. Unresolved settings (automatic counts)
 * add the image size and time budget they will be resolved from. */
void pm_proto_photon_key(const pm_scene_desc *desc, const pm_render_settings *rs, char out[65]);
void pm_proto_view_key(const pm_scene_desc *desc, const pm_render_settings *rs, char out[65]);
/* The key that names a scene's photon maps in the daemon's cache and in .pmaps files: the
 * photon key, plus "/env-blocked" when an environment light the scene analysis found cannot
 * reach the camera (a closed room) emits no photons. Call after pm_render_resolve. */
enum { PM_PROTO_MAPS_KEY_LEN = 80 };
void pm_proto_maps_key(const pm_scene_desc *desc, const pm_render_settings *rs, const pm_scene *scene,
                       char out[PM_PROTO_MAPS_KEY_LEN]);

/* Read a whole file (malloc'ed, NUL-terminated). */
pm_status pm_read_file(const char *path, char **text, size_t *len, size_t max_len, pm_error *err);

/* ---- Building blocks (also used by server/ and clients/) ---- */

/* Validate one JSON object against a parameter table and store the values into dst (dst_size
 * bytes; defaults are NOT written: call pm_params_set_defaults first). path names the object in
 * errors ("shapes[3]"). extra_keys (NULL-terminated, or NULL) are top-level keys the caller
 * handles itself (e.g. "type"). Dotted names are nested objects; unknown keys are errors.
 * Selector parameters (strings named "type" or "x.type") are checked to be strings but not
 * stored: the caller reads them from the JSON. */
pm_status pm_proto_apply_params(const json_t *obj, const pm_param *table, void *dst, size_t dst_size,
                                const char *path, const char *const *extra_keys, pm_error *err);
/* Where PM_P_RGB_TEX parameters put the textures they name ({"texture": FILE}, relative to
 * base_dir, which it may not leave; or {"checker": {"a", "b", "scale"}}): the scene's table.
 * pm_proto_apply_params (no sink) accepts only plain colours for them. */
typedef struct {
    pm_texture_table *table;
    const char *base_dir;
} pm_proto_tex_sink;
pm_status pm_proto_apply_params_tex(const json_t *obj, const pm_param *table, void *dst, size_t dst_size,
                                    const char *path, const char *const *extra_keys, pm_proto_tex_sink *sink,
                                    pm_error *err);
/* The table of a {"checker": {...}} object (for the schema and docs). */
const pm_param *pm_proto_checker_params(void);
/* True for a selector parameter (see above). */
int pm_proto_param_is_selector(const pm_param *p);
/* Which parameters of a table obj gives (by dotted name): bit i for table[i] (the first 64). */
uint64_t pm_proto_params_given(const json_t *obj, const pm_param *table);
/* Bytes available for a PM_P_STRING parameter in its struct (including the NUL). */
size_t pm_proto_string_capacity(const pm_param *table, const pm_param *p, size_t dst_size);
/* A number as errors and docs print it: integers below 1e7 in full (1048576), else compact
 * (1e7, 2.5e-3), 2^53 by name. */
void pm_proto_format_number(char *out, size_t n, double v);
/* The "image" object's table (width, height stored in pm_scene_desc). */
const pm_param *pm_proto_image_params(void);

/* Resolve a file named in a scene (rel) against base_dir: rel must be relative, without ".."
 * components, and after realpath() inside realpath(base_dir). out gets the resolved path.
 * field names the JSON place for errors. */
pm_status pm_proto_resolve_path(const char *base_dir, const char *rel, char *out, size_t out_len, const char *field,
                                pm_error *err);

/* The scene format as a JSON Schema (draft 2020-12), generated from the tables
 * (proto/scene.schema.json is its output). */
void pm_proto_write_schema(FILE *f);
/* The parameter reference of proto/scene.md (Markdown tables), generated from the tables. */
void pm_proto_write_docs(FILE *f);

#endif
