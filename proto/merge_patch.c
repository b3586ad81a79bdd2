/* merge_patch.c — JSON merge patch (RFC 7386) applied to a scene document before validation, so
 * a patched scene obeys exactly the rules of a full one (a job's "patch" on a bundled scene).
 * Also tells whether an error's field path lies inside the patch, so the daemon can name the
 * field where the client wrote it ("patch.camera.fov_y_deg") rather than in the stored scene. */
#include <string.h>

#include "pm_proto.h"

/* RFC 7386 section 2, MergePatch(Target, Patch), with Target replaced in place. Returns the new
 * target (a new reference; the old one is released when it is replaced) or NULL on no memory. */
static json_t *merge(json_t *target, const json_t *patch, int depth)
{
    if (!json_is_object(patch) || depth > PM_MAX_JSON_DEPTH) {
        json_decref(target);
        return json_deep_copy(patch);
    }
    if (!json_is_object(target)) {
        json_decref(target);
        target = json_object();
        if (!target)
            return NULL;
    }
    const char *k;
    json_t *v;
    json_object_foreach((json_t *)patch, k, v)
    {
        if (json_is_null(v)) {
            json_object_del(target, k);
            continue;
        }
        json_t *cur = json_object_get(target, k);
        json_t *nv = merge(cur ? json_incref(cur) : json_null(), v, depth + 1);
        if (!nv || json_object_set_new(target, k, nv) != 0) {
            json_decref(target);
            return NULL;
        }
    }
    return target;
}

json_t *pm_proto_merge_patch(json_t *target, const json_t *patch) { return merge(target, patch, 0); }

/* Whether the error field "a.b[2].c" names a value the patch set: walking the path through the
 * patch's objects, we reach a non-object value of the patch (arrays are replaced whole). */
bool pm_proto_field_in_patch(const json_t *patch, const char *field)
{
    const json_t *p = patch;
    const char *s = field;
    while (json_is_object(p) && *s) {
        size_t k = strcspn(s, ".[");
        char key[256];
        if (k == 0 || k >= sizeof key)
            return false;
        memcpy(key, s, k);
        key[k] = 0;
        p = json_object_get(p, key);
        if (!p)
            return false;
        s += k;
        if (*s == '.')
            s++;
        else if (*s == '[')
            return true; /* an array the patch replaced */
    }
    return p != NULL && p != patch;
}
