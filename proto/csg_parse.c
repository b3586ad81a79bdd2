/* csg_parse.c — the recursive part of a "csg" shape: its operands "a" and "b", each a
 * primitive solid (sphere, box, cylinder, cone) or a nested {"type": "csg", "op", "a", "b"},
 * every one with an optional transform. Each object is checked against its parameter table
 * (core/shapes/csg_desc.c) with the same strict rules and error paths as the rest of the
 * scene (shapes[4].b.a.radius), then the cross-field rules (box max > min, p1 ≠ p0, no zero
 * scale) and the tree limits (core/pm_limits.h). The tree is owned by the shape description. */
#include <stdlib.h>
#include <string.h>

#include "csg_parse.h"
#include "pm_csg.h"

enum { PATH_LEN = 256 };

const char *const pm_proto_csg_keys[] = {"type", "a", "b", NULL};
static const char *const type_only[] = {"type", NULL};

static void path_cat(char *out, const char *base, const char *suffix)
{
    snprintf(out, PATH_LEN, "%.*s%s", (int)strnlen(base, PATH_LEN - 1), base, suffix);
}

static pm_status check_leaf(const pm_csg_node *n, const char *path, pm_error *err)
{
    const pm_csg_params *p = &n->prm;
    char f[PATH_LEN];
    if (p->has_transform && (p->scale.x == 0 || p->scale.y == 0 || p->scale.z == 0)) {
        path_cat(f, path, ".transform.scale");
        return pm_error_set(err, PM_ERR_INVALID, f, "%s: must not have a zero component (the transform would be singular)", f);
    }
    switch (n->kind) {
    case PM_CSG_BOX:
        if (!(p->max.x > p->min.x && p->max.y > p->min.y && p->max.z > p->min.z)) {
            path_cat(f, path, ".max");
            return pm_error_set(err, PM_ERR_INVALID, f, "%s: must be greater than min in every component", f);
        }
        return PM_OK;
    case PM_CSG_CYLINDER:
    case PM_CSG_CONE:
        if (f3_len2(f3_sub(p->p1, p->p0)) == 0) {
            path_cat(f, path, ".p1");
            return pm_error_set(err, PM_ERR_INVALID, f, "%s: must differ from p0", f);
        }
        return PM_OK;
    default: return PM_OK;
    }
}

static pm_status parse_operand(const json_t *v, const char *path, int depth, pm_csg_node **out, pm_error *err);

/* Both operands of an operation node (already allocated, its own table applied). */
static pm_status parse_operands(const json_t *obj, const char *path, int depth, pm_csg_node *n, pm_error *err)
{
    static const char *const names[2] = {"a", "b"};
    for (int i = 0; i < 2; i++) {
        char sub[PATH_LEN];
        snprintf(sub, sizeof sub, "%.*s.%s", PATH_LEN - 8, path, names[i]);
        const json_t *v = json_object_get(obj, names[i]);
        if (!v)
            return pm_error_set(err, PM_ERR_INVALID, sub, "%s: missing required key \"%s\" (the %s operand)", sub, names[i],
                                i ? "second" : "first");
        pm_status st = parse_operand(v, sub, depth + 1, i ? &n->b : &n->a, err);
        if (st != PM_OK) return st;
    }
    return PM_OK;
}

static pm_status parse_operand(const json_t *v, const char *path, int depth, pm_csg_node **out, pm_error *err)
{
    char tpath[PATH_LEN], expected[128] = "";
    if (depth > PM_MAX_CSG_DEPTH)
        return pm_error_set(err, PM_ERR_TOO_LARGE, path, "%s: the CSG tree is deeper than %d levels", path, PM_MAX_CSG_DEPTH);
    if (!json_is_object(v)) return pm_error_set(err, PM_ERR_INVALID, path, "%s: must be an object", path);
    path_cat(tpath, path, ".type");
    const json_t *t = json_object_get(v, "type");
    if (!t) return pm_error_set(err, PM_ERR_INVALID, tpath, "%s: missing required key \"type\"", tpath);
    if (!json_is_string(t)) return pm_error_set(err, PM_ERR_INVALID, tpath, "%s: must be a string", tpath);
    const char *type = json_string_value(t);
    const pm_csg_kind_desc *k = pm_csg_kinds();
    size_t len = 0;
    for (; k->name && strcmp(k->name, type) != 0; k++)
        if (len < sizeof expected)
            len += (size_t)snprintf(expected + len, sizeof expected - len, "%s%s", len ? ", " : "", k->name);
    if (!k->name)
        return pm_error_set(err, PM_ERR_INVALID, tpath, "%s: unknown type \"%.64s\" (expected %s)", tpath, type, expected);
    pm_csg_node *n = calloc(1, sizeof *n);
    if (!n) return pm_error_set(err, PM_ERR_NOMEM, path, "%s: out of memory", path);
    *out = n; /* owned by the parent from here on, so errors below free it with the tree */
    pm_params_set_defaults(k->params, &n->prm);
    int op = strcmp(k->name, "csg") == 0;
    pm_status st = pm_proto_apply_params(v, k->params, &n->prm, sizeof n->prm, path, op ? pm_proto_csg_keys : type_only, err);
    if (st != PM_OK) return st;
    n->prm.has_transform = json_object_get(v, "transform") != NULL;
    if (op) {
        n->kind = (pm_csg_kind)n->prm.op;
        return parse_operands(v, path, depth, n, err);
    }
    n->kind = k->kind;
    return check_leaf(n, path, err);
}

pm_status pm_proto_parse_csg(const json_t *obj, const char *path, pm_shape_desc *s, pm_error *err)
{
    pm_csg_node *root = calloc(1, sizeof *root);
    if (!root) return pm_error_set(err, PM_ERR_NOMEM, path, "%s: out of memory", path);
    s->csg = root;
    root->kind = (pm_csg_kind)s->prm.csg_op;
    root->prm.op = s->prm.csg_op;
    root->prm.translate = s->prm.translate;
    root->prm.rotate_deg = s->prm.rotate_deg;
    root->prm.scale = s->prm.scale;
    root->prm.has_transform = s->prm.has_transform;
    pm_status st = parse_operands(obj, path, 1, root, err);
    if (st != PM_OK) return st;
    int leaves = pm_csg_leaves(root);
    if (leaves > PM_MAX_CSG_LEAVES)
        return pm_error_set(err, PM_ERR_TOO_LARGE, path, "%s: the CSG tree has %d solids, more than %d", path, leaves,
                            PM_MAX_CSG_LEAVES);
    return PM_OK;
}
