/* fuzz_scene.c — libFuzzer target: the scene JSON parser and validator (proto/). Each input
 * is a scene document: pm_proto_parse_scene (no base dir, so meshes are refused without touching
 * the file system), then on success the render check, both canonical hashes and a JSON
 * override of the first line when the input starts with "//set " (exercising override.c).
 * Run by tests/fuzz/run.sh (make fuzz). */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "pm_proto.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > PM_MAX_SCENE_BYTES) return 0;
    const char *text = (const char *)data;
    size_t len = size;
    char assign[256] = "";
    if (size > 6 && !memcmp(data, "//set ", 6)) {
        const uint8_t *nl = memchr(data, '\n', size);
        if (!nl) return 0;
        size_t n = (size_t)(nl - data) - 6;
        if (n >= sizeof assign) n = sizeof assign - 1;
        memcpy(assign, data + 6, n);
        assign[n] = 0;
        text = (const char *)nl + 1;
        len = size - (size_t)(nl + 1 - data);
    }
    pm_scene_desc desc;
    pm_render_settings rs;
    pm_error err;
    memset(&desc, 0, sizeof desc);
    pm_error_clear(&err);
    pm_status st;
    if (assign[0]) {
        json_error_t je;
        json_t *root = json_loadb(text, len, JSON_REJECT_DUPLICATES, &je);
        if (!root) return 0;
        st = pm_proto_set_override(root, assign, &err);
        if (st == PM_OK) st = pm_proto_scene_from_json(root, NULL, &desc, &rs, &err);
        json_decref(root);
    } else {
        st = pm_proto_parse_scene(text, len, NULL, &desc, &rs, &err);
    }
    if (st == PM_OK) {
        char k1[65], k2[65];
        if (pm_proto_check_render(&rs, &desc, &err) == PM_OK) {
            pm_proto_photon_key(&desc, &rs, k1);
            pm_proto_view_key(&desc, &rs, k2);
        }
    }
    /* every error names a NUL-terminated field and message */
    if (st != PM_OK && (strnlen(err.field, sizeof err.field) == sizeof err.field ||
                        strnlen(err.message, sizeof err.message) == sizeof err.message))
        abort();
    pm_scene_desc_free(&desc);
    return 0;
}
