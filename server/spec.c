/* spec.c — validates a job request and resolves it into a scene description and render
 * settings: scene (inline, meshes forbidden) or scene_name (bundled, meshes relative to the
 * scenes dir), the "patch" (RFC 7386 merge patch: camera, materials, any scene value) and then
 * the "image" override merged into the scene document before validation,
 * the "render" overrides, outputs and priority. Also the job's memory estimate. */
#include "spec.h"

#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "catalog.h"
#include "config.h"
#include "jobs.h"
#include "pm_integrator.h"
#include "pm_proto.h"

static const char *const known_keys[] = {"scene", "scene_name", "render", "image", "outputs", "priority", "stop", "reference", "patch", "assets", NULL};


/* Prefix a proto error's field with where the scene sits in the request. */
static void prefix_field(pm_error *err, const char *prefix)
{
    char f[sizeof err->field + 32];
    if (err->field[0])
        snprintf(f, sizeof f, "%s.%s", prefix, err->field);
    else
        snprintf(f, sizeof f, "%s", prefix);
    size_t n = strlen(f);
    if (n >= sizeof err->field)
        n = sizeof err->field - 1;
    memcpy(err->field, f, n);
    err->field[n] = 0;
}

static pm_status check_outputs(const json_t *o, unsigned *out, pm_error *err)
{
    if (!o) {
        *out = PM_OUT_EXR | PM_OUT_PNG;
        return PM_OK;
    }
    if (!json_is_array(o) || json_array_size(o) == 0)
        return pm_error_set(err, PM_ERR_INVALID, "outputs", "outputs must be a non-empty array of \"exr\" and \"png\"");
    *out = 0;
    size_t i;
    json_t *v;
    json_array_foreach(o, i, v)
    {
        char f[32];
        snprintf(f, sizeof f, "outputs[%zu]", i);
        const char *s = json_is_string(v) ? json_string_value(v) : NULL;
        unsigned bit = s && !strcmp(s, "exr") ? PM_OUT_EXR : s && !strcmp(s, "png") ? PM_OUT_PNG : 0;
        if (!bit)
            return pm_error_set(err, PM_ERR_INVALID, f, "unknown output (use \"exr\" or \"png\")");
        if (*out & bit)
            return pm_error_set(err, PM_ERR_INVALID, f, "output \"%s\" is listed twice", s);
        *out |= bit;
    }
    return PM_OK;
}

pm_status pm_spec_resolve(const json_t *req, pm_spec *out, pm_error *err) { return pm_spec_resolve_in(req, NULL, out, err); }

pm_status pm_spec_resolve_in(const json_t *req, const char *bundle_dir, pm_spec *out, pm_error *err)
{
    memset(out, 0, sizeof *out);
    if (!json_is_object(req))
        return pm_error_set(err, PM_ERR_INVALID, "", "the request must be a JSON object");
    const char *key;
    json_t *val;
    json_object_foreach((json_t *)req, key, val)
    {
        bool known = false;
        for (int i = 0; known_keys[i]; i++)
            known = known || !strcmp(key, known_keys[i]);
        if (!known)
            return pm_error_set(err, PM_ERR_INVALID, key,
                                "unknown key (expected scene, scene_name, patch, assets, render, image, outputs, priority, stop, reference)");
    }
    const json_t *scene = json_object_get(req, "scene");
    const json_t *name = json_object_get(req, "scene_name");
    const json_t *render = json_object_get(req, "render");
    const json_t *image = json_object_get(req, "image");
    const json_t *prio = json_object_get(req, "priority");
    const json_t *stop = json_object_get(req, "stop");
    const json_t *refname = json_object_get(req, "reference");
    const json_t *patch = json_object_get(req, "patch");
    if (patch && !json_is_object(patch))
        return pm_error_set(err, PM_ERR_INVALID, "patch", "patch must be an object (a JSON merge patch, RFC 7386, on the scene)");
    if (stop && !json_is_object(stop))
        return pm_error_set(err, PM_ERR_INVALID, "stop", "stop must be an object (max_seconds, target_error, pass_spp, max_spp)");
    if (refname) {
        const char *r = json_is_string(refname) ? json_string_value(refname) : NULL;
        size_t rl = r ? strlen(r) : 0;
        bool ok = r && rl > 0 && rl < sizeof out->reference && r[0] != '.';
        for (size_t i = 0; ok && i < rl; i++)
            ok = (r[i] >= 'a' && r[i] <= 'z') || (r[i] >= 'A' && r[i] <= 'Z') || (r[i] >= '0' && r[i] <= '9') || r[i] == '-' ||
                 r[i] == '_' || r[i] == '.';
        if (!ok)
            return pm_error_set(err, PM_ERR_INVALID, "reference",
                                "reference must be the name of a reference image in the daemon's --references directory (letters, digits, - _ .)");
        char path[PATH_MAX];
        snprintf(path, sizeof path, "%s/%s.exr", pm_cfg.refs_dir, r);
        if (access(path, R_OK) != 0)
            return pm_error_set(err, PM_ERR_INVALID, "reference", "no reference image named \"%s\"", r);
        snprintf(out->reference, sizeof out->reference, "%s", r);
    }

    if (bundle_dir && name)
        return pm_error_set(err, PM_ERR_INVALID, "scene_name",
                            "a bundle carries its own scene (" "scene.json" "); scene_name cannot be combined with it");
    if (!!scene == !!name)
        return pm_error_set(err, PM_ERR_INVALID, scene ? "scene_name" : "scene",
                            "give exactly one of \"scene\" (an object) or \"scene_name\" (a bundled scene)");
    if (render && !json_is_object(render))
        return pm_error_set(err, PM_ERR_INVALID, "render", "render must be an object");
    if (image && !json_is_object(image))
        return pm_error_set(err, PM_ERR_INVALID, "image", "image must be an object");
    if (prio) {
        if (!json_is_integer(prio) || json_integer_value(prio) < PM_PRIORITY_MIN ||
            json_integer_value(prio) > PM_PRIORITY_MAX)
            return pm_error_set(err, PM_ERR_INVALID, "priority", "priority must be an integer in [%d, %d]",
                                PM_PRIORITY_MIN, PM_PRIORITY_MAX);
        out->priority = (int)json_integer_value(prio);
    }
    pm_status s = check_outputs(json_object_get(req, "outputs"), &out->outputs, err);
    if (s != PM_OK)
        return s;

    /* the scene document, with the image override merged in */
    json_t *doc = NULL;
    const char *base_dir = NULL;
    if (scene) {
        if (!json_is_object(scene))
            return pm_error_set(err, PM_ERR_INVALID, "scene", "scene must be an object");
        doc = json_deep_copy(scene);
        base_dir = bundle_dir;
    } else {
        if (!json_is_string(name))
            return pm_error_set(err, PM_ERR_INVALID, "scene_name", "scene_name must be a string");
        const pm_catalog_entry *ce = pm_catalog_find(json_string_value(name));
        if (!ce)
            return pm_error_set(err, PM_ERR_INVALID, "scene_name", "no bundled scene named \"%.64s\" (see GET /v1/scenes)",
                                json_string_value(name));
        snprintf(out->scene_name, sizeof out->scene_name, "%s", ce->name);
        json_error_t jerr;
        doc = json_load_file(ce->path, JSON_REJECT_DUPLICATES, &jerr);
        if (!doc)
            return pm_error_set(err, PM_ERR_IO, "scene_name", "cannot read bundled scene %s: %s", ce->name, jerr.text);
        base_dir = pm_cfg.scenes_dir;
    }
    if (!doc)
        return pm_error_set(err, PM_ERR_NOMEM, NULL, "out of memory");
    if (patch) {
        doc = pm_proto_merge_patch(doc, patch);
        if (!doc)
            return pm_error_set(err, PM_ERR_NOMEM, NULL, "out of memory");
        if (!json_is_object(doc)) {
            json_decref(doc);
            return pm_error_set(err, PM_ERR_INVALID, "patch", "the patched scene is not an object");
        }
    }
    if (image) {
        json_t *cur = json_object_get(doc, "image");
        if (json_is_object(cur)) {
            json_object_update(cur, (json_t *)image);
        } else {
            json_object_set_new(doc, "image", json_deep_copy(image));
        }
    }
    s = pm_proto_scene_from_json(doc, base_dir, &out->desc, &out->rs, err);
    json_decref(doc);
    if (s != PM_OK) {
        /* a problem in the image object the client overrode is reported where the client put it */
        if (image && !strncmp(err->field, "image", 5) && (err->field[5] == 0 || err->field[5] == '.'))
            ; /* named as is */
        else if (patch && pm_proto_field_in_patch(patch, err->field))
            prefix_field(err, "patch");
        else
            prefix_field(err, "scene");
        /* a missing material or file named inside the scene is bad input, not a missing resource */
        if (err->code == PM_ERR_NOT_FOUND)
            err->code = PM_ERR_INVALID;
        return s;
    }
    if (render) {
        s = pm_proto_apply_render(render, "render", &out->rs, err);
        if (s != PM_OK)
            goto fail;
    }
    if (stop) {
        /* "stop" is the render's stop object, named where the client put it. */
        json_t *wrap = json_pack("{s:O}", "stop", (json_t *)stop);
        s = wrap ? pm_proto_apply_render(wrap, "", &out->rs, err) : pm_error_set(err, PM_ERR_NOMEM, NULL, "out of memory");
        json_decref(wrap);
        if (s != PM_OK)
            goto fail;
    }
    s = pm_proto_check_render(&out->rs, &out->desc, err);
    if (s != PM_OK)
        goto fail;

    uint64_t est = pm_spec_estimate_bytes(out);
    if (est > pm_cfg.max_job_bytes) {
        s = pm_error_set(err, PM_ERR_TOO_LARGE, "render",
                         "estimated memory %.1f MB (film layers + photon maps) exceeds this daemon's per-job budget "
                         "of %.1f MB",
                         (double)est / 1048576.0, (double)pm_cfg.max_job_bytes / 1048576.0);
        goto fail;
    }
    return PM_OK;
fail:
    if (err->code == PM_ERR_NOT_FOUND)
        err->code = PM_ERR_INVALID;
    pm_spec_free(out);
    return s;
}

void pm_spec_free(pm_spec *s) { pm_scene_desc_free(&s->desc); }

uint64_t pm_spec_estimate_bytes(const pm_spec *s)
{
    const pm_render_settings *rs = &s->rs;
    uint64_t w = (uint64_t)(s->desc.width > 0 ? s->desc.width : 0);
    uint64_t h = (uint64_t)(s->desc.height > 0 ? s->desc.height : 0);
    if (rs->region_x1 > 0 && rs->region_y1 > 0 && rs->region_x1 > rs->region_x0 && rs->region_y1 > rs->region_y0) {
        w = (uint64_t)(rs->region_x1 - rs->region_x0);
        h = (uint64_t)(rs->region_y1 - rs->region_y0);
    }
    uint64_t layers = 1;
    const pm_integrator_type *it = pm_integrator_find(rs->integrator);
    if (it && it->layers)
        for (int i = 0; it->layers[i]; i++)
            layers++;
    uint64_t bytes = w * h * 3 * sizeof(float) * layers;
    /* auto may choose photonmap (pm_render_resolve decides, after this check): count its maps */
    if ((it && it->uses_photon_maps) || strcmp(rs->integrator, "auto") == 0) {
        /* a stored photon is ~20 bytes; the kd-tree build and tracing buffers about as much again */
        uint64_t g = rs->photons.global, c = rs->photons.caustic, ag, ac;
        /* automatic counts come from the image size (pm_render_resolve; a budget only lowers them) */
        pm_render_auto_photons(s->desc.width, s->desc.height, &ag, &ac);
        if (rs->photons_auto && !(rs->photons_given & PM_GIVEN_GLOBAL))
            g = ag;
        if (rs->photons_auto && !(rs->photons_given & PM_GIVEN_CAUSTIC))
            c = ac;
        uint64_t photons = g + c;
        bytes += photons * 40;
    }
    return bytes;
}
