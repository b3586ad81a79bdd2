/* override.c — "--set key.path=value" overrides, applied to the JSON document before validation
 * so they obey exactly the same rules as the file. The value is parsed as JSON (64, 1e5, true,
 * [0.5,0.5,0.5]) and, if that fails, taken as a string (path). Paths are dotted keys with
 * optional array indices: render.photons.global, shapes[0].radius. Missing objects on the way
 * are created (render.photons.global on a scene without "render"); array elements must exist. */
#include <stdlib.h>
#include <string.h>

#include "pm_proto.h"

enum { KEY_LEN = 256 };

typedef struct {
    char name[KEY_LEN]; /* object key, or "" for an array index */
    size_t index;
} segment;

/* Split "a.b[2].c" into segments; returns the count or -1 on a malformed path. */
static int split_path(const char *key, segment *seg, int max)
{
    int n = 0;
    const char *s = key;
    while (*s) {
        if (n >= max) return -1;
        size_t k = strcspn(s, ".[");
        if (k == 0 || k >= KEY_LEN) return -1;
        memcpy(seg[n].name, s, k);
        seg[n].name[k] = '\0';
        n++;
        s += k;
        while (*s == '[') {
            char *end;
            if (s[1] < '0' || s[1] > '9' || n >= max) return -1;
            unsigned long long idx = strtoull(s + 1, &end, 10);
            if (*end != ']' || idx > 1000000000ull) return -1;
            seg[n].name[0] = '\0';
            seg[n].index = (size_t)idx;
            n++;
            s = end + 1;
        }
        if (*s == '.') {
            s++;
            if (!*s) return -1;
        } else if (*s) {
            return -1;
        }
    }
    return n;
}

pm_status pm_proto_set_override(json_t *root, const char *assignment, pm_error *err)
{
    const char *eq = strchr(assignment, '=');
    if (!eq || eq == assignment)
        return pm_error_set(err, PM_ERR_INVALID, "", "override \"%.100s\" must look like key.path=value", assignment);
    char key[KEY_LEN];
    size_t klen = (size_t)(eq - assignment);
    if (klen >= sizeof key) return pm_error_set(err, PM_ERR_INVALID, "", "override key is too long");
    memcpy(key, assignment, klen);
    key[klen] = '\0';
    if (!json_is_object(root)) return pm_error_set(err, PM_ERR_INVALID, key, "%s: the document is not an object", key);

    enum { MAX_SEG = PM_MAX_JSON_DEPTH };
    segment *seg = malloc(MAX_SEG * sizeof *seg);
    if (!seg) return pm_error_set(err, PM_ERR_NOMEM, key, "%s: out of memory", key);
    int n = split_path(key, seg, MAX_SEG);
    pm_status st = PM_OK;
    json_t *value = NULL;
    if (n <= 0) {
        st = pm_error_set(err, PM_ERR_INVALID, key, "%s: malformed override path (use a.b.c or a[0].b)", key);
        goto done;
    }
    json_error_t je;
    value = json_loads(eq + 1, JSON_DECODE_ANY | JSON_REJECT_DUPLICATES, &je);
    if (!value) value = json_string(eq + 1); /* NULL only if not UTF-8 */
    if (!value) {
        st = pm_error_set(err, PM_ERR_INVALID, key, "%s: the value is neither JSON nor a UTF-8 string", key);
        goto done;
    }

    json_t *cur = root;
    for (int i = 0; i < n; i++) {
        int last = i == n - 1;
        if (seg[i].name[0]) {
            if (!json_is_object(cur)) {
                st = pm_error_set(err, PM_ERR_INVALID, key, "%s: \"%s\" is inside something that is not an object", key,
                                  seg[i].name);
                goto done;
            }
            if (last) {
                json_object_set_new(cur, seg[i].name, value);
                value = NULL;
                break;
            }
            json_t *next = json_object_get(cur, seg[i].name);
            if (!next) {
                /* Create the missing container the next segment needs (an object; arrays must exist). */
                if (!seg[i + 1].name[0]) {
                    st = pm_error_set(err, PM_ERR_INVALID, key, "%s: \"%s\" does not exist", key, seg[i].name);
                    goto done;
                }
                next = json_object();
                if (!next || json_object_set_new(cur, seg[i].name, next) != 0) {
                    st = pm_error_set(err, PM_ERR_NOMEM, key, "%s: out of memory", key);
                    goto done;
                }
            }
            cur = next;
        } else {
            if (!json_is_array(cur)) {
                st = pm_error_set(err, PM_ERR_INVALID, key, "%s: [%zu] applied to something that is not an array", key,
                                  seg[i].index);
                goto done;
            }
            if (seg[i].index >= json_array_size(cur)) {
                st = pm_error_set(err, PM_ERR_INVALID, key, "%s: index %zu is out of range (the array has %zu elements)",
                                  key, seg[i].index, json_array_size(cur));
                goto done;
            }
            if (last) {
                json_array_set_new(cur, seg[i].index, value);
                value = NULL;
                break;
            }
            cur = json_array_get(cur, seg[i].index);
        }
    }
done:
    json_decref(value);
    free(seg);
    return st;
}
