/* params_json.c — the one generic validator: checks a JSON object against a core parameter table
 * (pm_param) and stores the values. Every component of the scene and render formats goes through
 * here, so a new material, light or render parameter needs a table line and no proto change.
 * Owns: unknown-key detection for dotted (nested) names, per-kind conversion and range checks,
 * and the wording of those errors ("shapes[3].radius: must be > 0 (got -1)"); textured colours
 * (PM_P_RGB_TEX: [r, g, b], {"texture": FILE} or {"checker": {...}}) add to the scene's texture
 * table through a pm_proto_tex_sink. */
#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "pm_proto.h"
#include "pm_texture.h"

enum { PATH_LEN = 256 };

static void join_path(char *out, size_t n, const char *path, const char *name)
{
    snprintf(out, n, "%s%s%s", path, (path[0] && name[0]) ? "." : "", name);
}

int pm_proto_param_is_selector(const pm_param *p)
{
    if (p->kind != PM_P_STRING) return 0;
    size_t n = strlen(p->name);
    return strcmp(p->name, "type") == 0 || (n > 5 && strcmp(p->name + n - 5, ".type") == 0);
}

size_t pm_proto_string_capacity(const pm_param *table, const pm_param *p, size_t dst_size)
{
    /* The tables give offsets but not sizes: the next field in the table bounds the string. */
    size_t cap = dst_size > p->offset ? dst_size - p->offset : 0;
    for (const pm_param *q = table; q->name; q++)
        if (q->offset > p->offset && q->offset - p->offset < cap) cap = q->offset - p->offset;
    return cap < PM_PARAM_STRLEN ? cap : PM_PARAM_STRLEN;
}

static const char *json_kind(const json_t *v)
{
    switch (json_typeof(v)) {
    case JSON_OBJECT: return "an object";
    case JSON_ARRAY: return "an array";
    case JSON_STRING: return "a string";
    case JSON_INTEGER:
    case JSON_REAL: return "a number";
    case JSON_TRUE:
    case JSON_FALSE: return "a boolean";
    default: return "null";
    }
}

/* The JSON value at a dotted name, or NULL if absent. */
static const json_t *lookup(const json_t *obj, const char *name)
{
    char part[PM_PARAM_STRLEN];
    for (;;) {
        const char *dot = strchr(name, '.');
        if (!dot) return json_object_get(obj, name);
        size_t n = (size_t)(dot - name);
        if (n >= sizeof part) return NULL;
        memcpy(part, name, n);
        part[n] = '\0';
        obj = json_object_get(obj, part);
        if (!obj || !json_is_object(obj)) return NULL;
        name = dot + 1;
    }
}

uint64_t pm_proto_params_given(const json_t *obj, const pm_param *table)
{
    uint64_t given = 0;
    for (int i = 0; table[i].name && i < 64; i++)
        if (lookup(obj, table[i].name)) given |= (uint64_t)1 << i;
    return given;
}

/* Comma-separated list of the keys allowed at one nesting level (prefix "" or "transform."). */
static void allowed_keys(const pm_param *table, const char *prefix, const char *const *extra, char *out, size_t n)
{
    size_t len = 0, plen = strlen(prefix);
    out[0] = '\0';
    for (int i = 0; extra && extra[i]; i++)
        len += (size_t)snprintf(out + len, len < n ? n - len : 0, "%s%s", len ? ", " : "", extra[i]);
    for (const pm_param *p = table; p->name; p++) {
        if (strncmp(p->name, prefix, plen) != 0) continue;
        const char *rest = p->name + plen;
        size_t k = strcspn(rest, ".");
        /* Skip a nested group already listed by an earlier parameter. */
        int seen = 0;
        for (const pm_param *q = table; q < p && !seen; q++)
            seen = strncmp(q->name, prefix, plen) == 0 && strncmp(q->name + plen, rest, k) == 0 &&
                   (q->name[plen + k] == '.' || q->name[plen + k] == '\0');
        if (!seen && len < n) len += (size_t)snprintf(out + len, n - len, "%s%.*s", len ? ", " : "", (int)k, rest);
    }
    if (len >= n && n > 4) strcpy(out + n - 4, "...");
}

static pm_status check_keys(const json_t *obj, const pm_param *table, const char *prefix, const char *path,
                            const char *const *extra, pm_error *err)
{
    const char *key;
    const json_t *v;
    json_object_foreach((json_t *)obj, key, v) {
        char full[PM_PARAM_STRLEN], kpath[PATH_LEN];
        join_path(kpath, sizeof kpath, path, key);
        int is_extra = 0;
        for (int i = 0; extra && extra[i] && !is_extra; i++) is_extra = strcmp(extra[i], key) == 0;
        if (is_extra) continue;
        if ((size_t)snprintf(full, sizeof full, "%s%s", prefix, key) >= sizeof full)
            return pm_error_set(err, PM_ERR_INVALID, kpath, "%s: unknown key (name too long)", kpath);
        if (pm_params_find(table, full)) continue;
        size_t flen = strlen(full);
        int is_group = 0;
        for (const pm_param *p = table; p->name && !is_group; p++)
            is_group = strncmp(p->name, full, flen) == 0 && p->name[flen] == '.';
        if (is_group) {
            if (!json_is_object(v))
                return pm_error_set(err, PM_ERR_INVALID, kpath, "%s: must be an object (got %s)", kpath, json_kind(v));
            char sub[PM_PARAM_STRLEN + 1];
            snprintf(sub, sizeof sub, "%s.", full);
            pm_status st = check_keys(v, table, sub, kpath, NULL, err);
            if (st != PM_OK) return st;
            continue;
        }
        char list[200];
        allowed_keys(table, prefix, prefix[0] ? NULL : extra, list, sizeof list);
        return pm_error_set(err, PM_ERR_INVALID, kpath, "%s: unknown key \"%s\" (expected %s)", kpath, key, list);
    }
    return PM_OK;
}

void pm_proto_format_number(char *out, size_t n, double v)
{
    if (v == 9007199254740992.0) {
        snprintf(out, n, "2^53");
        return;
    }
    /* range first: converting a double outside long long's range is undefined (found by fuzz_scene) */
    if (v > -1e7 && v < 1e7 && v == (double)(long long)v) {
        snprintf(out, n, "%lld", (long long)v);
        return;
    }
    char tmp[48], *e;
    snprintf(tmp, sizeof tmp, "%.6g", v);
    if ((e = strchr(tmp, 'e')) != NULL) { /* 1e+07 -> 1e7 */
        char *d = e + 1;
        int neg = *d == '-';
        if (*d == '+' || *d == '-') d++;
        while (*d == '0' && d[1]) d++;
        snprintf(out, n, "%.*se%s%s", (int)(e - tmp), tmp, neg ? "-" : "", d);
    } else {
        snprintf(out, n, "%s", tmp);
    }
}

/* Range check of one number; comp >= 0 names a vector component. */
static pm_status check_range(const pm_param *p, double v, const char *path, int comp, pm_error *err)
{
    int excl = (p->flags & PM_PF_MIN_EXCL) != 0;
    /* A value above an excluded minimum as a double may still become it as a float
     * ((float)1e-50 == 0): that is "too small" too. */
    int is_float = p->kind != PM_P_INT && p->kind != PM_P_U64;
    int too_small = excl ? (v <= p->min || (is_float && (double)(float)v <= p->min)) : v < p->min;
    int max_excl = (p->flags & PM_PF_MAX_EXCL) != 0;
    int too_big = max_excl ? (v >= p->max || (is_float && (double)(float)v >= p->max)) : v > p->max;
    if (!too_small && !too_big) return PM_OK;
    char what[48] = "", lo[32], hi[32], got[32];
    if (comp >= 0) snprintf(what, sizeof what, "component %d ", comp);
    pm_proto_format_number(lo, sizeof lo, p->min);
    pm_proto_format_number(hi, sizeof hi, p->max);
    pm_proto_format_number(got, sizeof got, v);
    if (excl && too_small)
        return pm_error_set(err, PM_ERR_INVALID, path, "%s: %smust be > %s (got %s)", path, what, lo, got);
    return pm_error_set(err, PM_ERR_INVALID, path, "%s: %smust be in %c%s, %s%c (got %s)", path, what, excl ? '(' : '[',
                        lo, hi, max_excl ? ')' : ']', got);
}

static pm_status get_number(const json_t *v, const char *path, const char *what, double *out, pm_error *err)
{
    if (!json_is_number(v))
        return pm_error_set(err, PM_ERR_INVALID, path, "%s: %smust be a number (got %s)", path, what, json_kind(v));
    *out = json_number_value(v);
    if (!isfinite(*out)) return pm_error_set(err, PM_ERR_INVALID, path, "%s: %smust be finite", path, what);
    return PM_OK;
}

/* An integer-valued number (1e5 is accepted: it is exactly 100000). */
static pm_status get_integer(const json_t *v, const char *path, double *out, pm_error *err)
{
    if (json_is_integer(v)) {
        *out = (double)json_integer_value(v);
        return PM_OK;
    }
    pm_status st = get_number(v, path, "", out, err);
    if (st != PM_OK) return st;
    if (*out != floor(*out))
    {
        char got[32];
        pm_proto_format_number(got, sizeof got, *out);
        return pm_error_set(err, PM_ERR_INVALID, path, "%s: must be an integer (got %s)", path, got);
    }
    return PM_OK;
}

static pm_status get_vec3(const pm_param *p, const json_t *v, const char *path, double out[3], pm_error *err)
{
    size_t n = strlen(p->name);
    int scale = p->kind == PM_P_VEC3 && n >= 5 && strcmp(p->name + n - 5, "scale") == 0;
    if (scale && json_is_number(v)) { /* a uniform scale may be a single number */
        pm_status st = get_number(v, path, "", &out[0], err);
        if (st == PM_OK) st = check_range(p, out[0], path, -1, err);
        out[1] = out[2] = out[0];
        return st;
    }
    if (!json_is_array(v) || json_array_size(v) != 3) {
        if (json_is_array(v))
            return pm_error_set(err, PM_ERR_INVALID, path, "%s: must be an array of exactly 3 numbers (got %zu elements)",
                                path, json_array_size(v));
        return pm_error_set(err, PM_ERR_INVALID, path, "%s: must be an array of exactly 3 numbers%s (got %s)", path,
                            scale ? " or a number" : "", json_kind(v));
    }
    for (int i = 0; i < 3; i++) {
        char what[32];
        snprintf(what, sizeof what, "component %d ", i);
        pm_status st = get_number(json_array_get(v, (size_t)i), path, what, &out[i], err);
        if (st == PM_OK) st = check_range(p, out[i], path, i, err);
        if (st != PM_OK) return st;
    }
    return PM_OK;
}

/* ---- textured colours (PM_P_RGB_TEX) ---- */

typedef struct {
    rgb a, b;
    float scale;
} checker_params;
static const pm_param checker_table[] = {
    {"a", PM_P_RGB, offsetof(checker_params, a), {0, 0, 0}, 0, 1, PM_PF_REQUIRED, NULL, "colour of the even squares"},
    {"b", PM_P_RGB, offsetof(checker_params, b), {1, 1, 1}, 0, 1, PM_PF_REQUIRED, NULL, "colour of the odd squares"},
    {"scale", PM_P_FLOAT, offsetof(checker_params, scale), {8, 0, 0}, 0, 1e6, PM_PF_MIN_EXCL, NULL,
     "squares per unit of u and of v"},
    PM_PARAM_END};

const pm_param *pm_proto_checker_params(void) { return checker_table; }

static pm_status apply_rgb_tex(const pm_param *p, const json_t *v, pm_rgb_tex *dst, const char *path,
                               pm_proto_tex_sink *sink, pm_error *err)
{
    double vec[3];
    pm_status st;
    if (json_is_array(v)) {
        if ((st = get_vec3(p, v, path, vec, err)) != PM_OK) return st;
        for (int i = 0; i < 3; i++) dst->value[i] = (float)vec[i];
        dst->tex = -1;
        return PM_OK;
    }
    const json_t *file = json_is_object(v) ? json_object_get(v, "texture") : NULL;
    const json_t *chk = json_is_object(v) ? json_object_get(v, "checker") : NULL;
    if (!json_is_object(v) || json_object_size(v) != 1 || (!file && !chk))
        return pm_error_set(err, PM_ERR_INVALID, path,
                            "%s: must be [r, g, b], {\"texture\": FILE} or {\"checker\": {\"a\", \"b\", \"scale\"}} (got %s)",
                            path, json_kind(v));
    if (!sink)
        return pm_error_set(err, PM_ERR_INVALID, path, "%s: textures are only allowed in scene materials", path);
    char sub[PATH_LEN];
    pm_texture t;
    if (file) {
        join_path(sub, sizeof sub, path, "texture");
        if (!json_is_string(file))
            return pm_error_set(err, PM_ERR_INVALID, sub, "%s: must be a string (got %s)", sub, json_kind(file));
        const char *rel = json_string_value(file);
        if (strlen(rel) >= PM_PARAM_STRLEN)
            return pm_error_set(err, PM_ERR_INVALID, sub, "%s: must be at most %d characters", sub, PM_PARAM_STRLEN - 1);
        /* The same file named twice is loaded once. */
        for (int i = 0; i < sink->table->n; i++)
            if (sink->table->tex[i].kind == PM_TEX_IMAGE && strcmp(sink->table->tex[i].file, rel) == 0) {
                dst->tex = i;
                return PM_OK;
            }
        char real[PATH_MAX];
        if ((st = pm_proto_resolve_path(sink->base_dir, rel, real, sizeof real, sub, err)) != PM_OK) return st;
        pm_error terr = {0};
        if ((st = pm_texture_load_image(&t, real, rel, &terr)) != PM_OK)
            return pm_error_set(err, st, sub, "%s: %s", sub, terr.message);
    } else {
        join_path(sub, sizeof sub, path, "checker");
        checker_params cp;
        pm_params_set_defaults(checker_table, &cp);
        if ((st = pm_proto_apply_params(chk, checker_table, &cp, sizeof cp, sub, NULL, err)) != PM_OK) return st;
        pm_texture_checker(&t, cp.a, cp.b, cp.scale);
    }
    int idx = pm_texture_table_add(sink->table, &t);
    if (idx < 0)
        return pm_error_set(err, PM_ERR_TOO_LARGE, path, "%s: more than %d textures (or out of memory)", path,
                            PM_MAX_TEXTURES);
    dst->tex = idx;
    return PM_OK;
}

static pm_status apply_one(const pm_param *table, const pm_param *p, const json_t *v, unsigned char *base,
                           size_t dst_size, const char *path, pm_proto_tex_sink *sink, pm_error *err)
{
    void *dst = base + p->offset;
    double d, vec[3];
    pm_status st;
    switch (p->kind) {
    case PM_P_FLOAT:
        if ((st = get_number(v, path, "", &d, err)) != PM_OK || (st = check_range(p, d, path, -1, err)) != PM_OK)
            return st;
        *(float *)dst = (float)d;
        return PM_OK;
    case PM_P_INT:
    case PM_P_U64:
        if ((st = get_integer(v, path, &d, err)) != PM_OK || (st = check_range(p, d, path, -1, err)) != PM_OK)
            return st;
        if (p->kind == PM_P_INT) {
            *(int *)dst = (int)d;
        } else {
            if (d < 0 || d > 9007199254740992.0)
                return pm_error_set(err, PM_ERR_INVALID, path, "%s: must be an integer in [0, 2^53]", path);
            *(uint64_t *)dst = json_is_integer(v) ? (uint64_t)json_integer_value(v) : (uint64_t)d;
        }
        return PM_OK;
    case PM_P_RGB:
    case PM_P_VEC3:
    case PM_P_DIR3:
        if ((st = get_vec3(p, v, path, vec, err)) != PM_OK) return st;
        if (p->kind == PM_P_DIR3) {
            double len = sqrt(vec[0] * vec[0] + vec[1] * vec[1] + vec[2] * vec[2]);
            if (!(len > 1e-30) || !isfinite(len))
                return pm_error_set(err, PM_ERR_INVALID, path, "%s: must be a non-zero direction", path);
            for (int i = 0; i < 3; i++) vec[i] /= len;
        }
        for (int i = 0; i < 3; i++) ((float *)dst)[i] = (float)vec[i];
        return PM_OK;
    case PM_P_RGB_TEX: return apply_rgb_tex(p, v, (pm_rgb_tex *)dst, path, sink, err);
    case PM_P_BOOL:
        if (!json_is_boolean(v))
            return pm_error_set(err, PM_ERR_INVALID, path, "%s: must be true or false (got %s)", path, json_kind(v));
        *(int *)dst = json_is_true(v) ? 1 : 0;
        return PM_OK;
    case PM_P_ENUM: {
        char list[200] = "";
        size_t len = 0;
        for (int i = 0; p->enum_values && p->enum_values[i]; i++) {
            if (json_is_string(v) && strcmp(json_string_value(v), p->enum_values[i]) == 0) {
                *(int *)dst = i;
                return PM_OK;
            }
            if (len < sizeof list)
                len += (size_t)snprintf(list + len, sizeof list - len, "%s%s", len ? ", " : "", p->enum_values[i]);
        }
        if (!json_is_string(v))
            return pm_error_set(err, PM_ERR_INVALID, path, "%s: must be a string, one of %s (got %s)", path, list,
                                json_kind(v));
        return pm_error_set(err, PM_ERR_INVALID, path, "%s: unknown value \"%.64s\" (expected %s)", path,
                            json_string_value(v), list);
    }
    case PM_P_STRING: {
        if (!json_is_string(v))
            return pm_error_set(err, PM_ERR_INVALID, path, "%s: must be a string (got %s)", path, json_kind(v));
        size_t n = json_string_length(v);
        if (n == 0) return pm_error_set(err, PM_ERR_INVALID, path, "%s: must not be empty", path);
        if (pm_proto_param_is_selector(p)) return PM_OK; /* the caller reads it */
        size_t cap = pm_proto_string_capacity(table, p, dst_size);
        if (n + 1 > cap)
            return pm_error_set(err, PM_ERR_INVALID, path, "%s: must be at most %zu characters (got %zu)", path,
                                cap ? cap - 1 : 0, n);
        memcpy(dst, json_string_value(v), n + 1);
        return PM_OK;
    }
    }
    return pm_error_set(err, PM_ERR_INTERNAL, path, "%s: parameter kind %d not handled", path, (int)p->kind);
}

pm_status pm_proto_apply_params(const json_t *obj, const pm_param *table, void *dst, size_t dst_size,
                                const char *path, const char *const *extra_keys, pm_error *err)
{
    return pm_proto_apply_params_tex(obj, table, dst, dst_size, path, extra_keys, NULL, err);
}

pm_status pm_proto_apply_params_tex(const json_t *obj, const pm_param *table, void *dst, size_t dst_size,
                                    const char *path, const char *const *extra_keys, pm_proto_tex_sink *sink,
                                    pm_error *err)
{
    if (!json_is_object(obj))
        return pm_error_set(err, PM_ERR_INVALID, path, "%s: must be an object (got %s)", path, json_kind(obj));
    pm_status st = check_keys(obj, table, "", path, extra_keys, err);
    if (st != PM_OK) return st;
    for (const pm_param *p = table; p->name; p++) {
        char ppath[PATH_LEN];
        join_path(ppath, sizeof ppath, path, p->name);
        if (!pm_proto_param_is_selector(p) && p->offset + (p->kind == PM_P_STRING ? 1 : sizeof(float)) > dst_size)
            return pm_error_set(err, PM_ERR_INTERNAL, ppath, "%s: parameter table offset outside its struct", ppath);
        const json_t *v = lookup(obj, p->name);
        if (!v) {
            if (p->flags & PM_PF_REQUIRED)
            {
                const char *leaf = strrchr(p->name, '.');
                return pm_error_set(err, PM_ERR_INVALID, ppath, "%s: missing required key \"%s\"", ppath,
                                    leaf ? leaf + 1 : p->name);
            }
            continue; /* the default (or the AUTO marker < 0) stays */
        }
        if ((st = apply_one(table, p, v, dst, dst_size, ppath, sink, err)) != PM_OK) return st;
    }
    return PM_OK;
}
