/* render_json.c — the "render" object (from a scene or a job) onto pm_render_settings through
 * core's render table, and the checks of render settings against the scene: integrator exists,
 * region inside the image, photon counts and spp within core/pm_limits.h. */
#include <string.h>

#include "pm_proto.h"

static pm_status check_integrator(const char *name, const char *field, pm_error *err)
{
    if (pm_integrator_exists(name)) return PM_OK;
    char list[200] = "";
    size_t len = 0;
    const char *const *names = pm_integrator_names();
    for (int i = 0; names && names[i] && len < sizeof list; i++)
        len += (size_t)snprintf(list + len, sizeof list - len, "%s%s", i ? ", " : "", names[i]);
    return pm_error_set(err, PM_ERR_INVALID, field, "%s: unknown integrator \"%.64s\" (expected %s)", field, name, list);
}

pm_status pm_proto_apply_render(const json_t *render, const char *field_prefix, pm_render_settings *rs, pm_error *err)
{
    /* Settings that come through the JSON formats let core choose photon counts that were
     * not given (C callers of core get exactly what they set). */
    rs->photons_auto = 1;
    if (!render) return PM_OK;
    const char *prefix = field_prefix ? field_prefix : "render";
    pm_status st = pm_proto_apply_params(render, pm_render_params(), rs, sizeof *rs, prefix, NULL, err);
    if (st != PM_OK) return st;
    /* Remember which photon counts the user chose; core picks the others from the scene. */
    const json_t *ph = json_is_object(render) ? json_object_get(render, "photons") : NULL;
    if (json_is_object(ph)) {
        if (json_object_get(ph, "global")) rs->photons_given |= PM_GIVEN_GLOBAL;
        if (json_object_get(ph, "caustic")) rs->photons_given |= PM_GIVEN_CAUSTIC;
        if (json_object_get(ph, "max_emitted")) rs->photons_given |= PM_GIVEN_MAX_EMITTED;
    }
    if (json_is_object(render) && json_object_get(render, "integrator")) {
        char field[160];
        snprintf(field, sizeof field, "%s%sintegrator", prefix, prefix[0] ? "." : "");
        return check_integrator(rs->integrator, field, err);
    }
    return PM_OK;
}

pm_status pm_proto_check_render(const pm_render_settings *rs, const pm_scene_desc *desc, pm_error *err)
{
    pm_status st = check_integrator(rs->integrator, "render.integrator", err);
    if (st != PM_OK) return st;
    if (rs->spp > PM_MAX_SPP)
        return pm_error_set(err, PM_ERR_TOO_LARGE, "render.spp", "render.spp: more than %d samples per pixel", PM_MAX_SPP);
    if (rs->photons.global > PM_MAX_PHOTONS)
        return pm_error_set(err, PM_ERR_TOO_LARGE, "render.photons.global",
                            "render.photons.global: more than %llu stored photons", (unsigned long long)PM_MAX_PHOTONS);
    if (rs->photons.caustic > PM_MAX_PHOTONS)
        return pm_error_set(err, PM_ERR_TOO_LARGE, "render.photons.caustic",
                            "render.photons.caustic: more than %llu stored photons", (unsigned long long)PM_MAX_PHOTONS);
    /* Region: x1 = y1 = 0 is the whole image; a zero end alone means "to the edge". */
    if (rs->region_x0 || rs->region_y0 || rs->region_x1 || rs->region_y1) {
        int x1 = rs->region_x1 > 0 ? rs->region_x1 : desc->width;
        int y1 = rs->region_y1 > 0 ? rs->region_y1 : desc->height;
        if (x1 > desc->width)
            return pm_error_set(err, PM_ERR_INVALID, "render.region.x1", "render.region.x1: must be <= the image width %d",
                                desc->width);
        if (y1 > desc->height)
            return pm_error_set(err, PM_ERR_INVALID, "render.region.y1",
                                "render.region.y1: must be <= the image height %d", desc->height);
        if (rs->region_x0 >= x1)
            return pm_error_set(err, PM_ERR_INVALID, "render.region.x0", "render.region.x0: must be < region.x1 (%d)", x1);
        if (rs->region_y0 >= y1)
            return pm_error_set(err, PM_ERR_INVALID, "render.region.y0", "render.region.y0: must be < region.y1 (%d)", y1);
    }
    /* render.split.*: the band it names must exist (and not come with a region). */
    int x0, y0, x1, y1;
    return pm_render_region(rs, desc->width, desc->height, &x0, &y0, &x1, &y1, err);
}
