/* test_bundled.h — loading a bundled scene (scenes/NAME.json) through proto with --set style
 * overrides ("render.spp=4", "image.width=32"), for tests that render the real scenes.
 * Include after <cmocka.h>. */
#ifndef PM_TEST_BUNDLED_H
#define PM_TEST_BUNDLED_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "pm_proto.h"
#include "pm_scene.h"

static inline pm_scene *ts_load_bundled(const char *name, const char *const *sets, pm_render_settings *rs)
{
    char path[256];
    snprintf(path, sizeof path, "scenes/%s.json", name);
    char *text = NULL;
    size_t len = 0;
    pm_error err;
    memset(&err, 0, sizeof err);
    if (pm_read_file(path, &text, &len, PM_MAX_SCENE_BYTES, &err) != PM_OK) fail_msg("%s: %s", path, err.message);
    json_t *root = json_loadb(text, len, JSON_REJECT_DUPLICATES, NULL);
    free(text);
    assert_non_null(root);
    for (int i = 0; sets && sets[i]; i++)
        if (pm_proto_set_override(root, sets[i], &err) != PM_OK) fail_msg("%s: %s", sets[i], err.message);
    pm_scene_desc d;
    memset(&d, 0, sizeof d);
    if (pm_proto_scene_from_json(root, "scenes", &d, rs, &err) != PM_OK) fail_msg("%s: %s: %s", path, err.field, err.message);
    json_decref(root);
    pm_scene *s = NULL;
    if (pm_scene_build(&d, &s, &err) != PM_OK) fail_msg("%s: build: %s (%s)", path, err.message, err.field);
    pm_scene_desc_free(&d);
    return s;
}

#endif
