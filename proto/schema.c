/* schema.c — the scene format as a JSON Schema (draft 2020-12), generated from the same
 * parameter tables that drive validation, so the schema cannot drift from the parser.
 * proto/scene.schema.json is this output (tests/unit/test_proto.c checks they agree). The schema
 * covers what a schema can say; cross-field rules (look_at ≠ position, quad area, ...) are only
 * in the validator and proto/scene.md. */
#include <string.h>

#include "pm_csg.h"
#include "pm_proto.h"

/* Integer-valued limits print as integers, everything else as reals. */
static json_t *num(double v, int integer)
{
    if (integer && v == (double)(long long)v) return json_integer((json_int_t)v);
    return json_real(v);
}

static json_t *number_schema(const pm_param *p, int integer)
{
    json_t *s = json_pack("{s:s}", "type", integer ? "integer" : "number");
    json_object_set_new(s, (p->flags & PM_PF_MIN_EXCL) ? "exclusiveMinimum" : "minimum", num(p->min, integer));
    json_object_set_new(s, (p->flags & PM_PF_MAX_EXCL) ? "exclusiveMaximum" : "maximum", num(p->max, integer));
    return s;
}

static json_t *object_schema(const pm_param *table, const char *prefix, size_t size, const char *type_name,
                             const char *doc, const void *defs);

static json_t *param_schema(const pm_param *table, const pm_param *p, size_t size, const char *selector_const,
                            const void *defs)
{
    json_t *s = NULL;
    /* AUTO parameters, and those whose doc says "(default: ...)", default to something
     * derived from the scene: no fixed "default" in the schema. */
    int auto_default = (p->flags & PM_PF_AUTO) != 0 || (p->doc && strstr(p->doc, "(default:"));
    int has_default = !(p->flags & PM_PF_REQUIRED) && !auto_default;
    switch (p->kind) {
    case PM_P_FLOAT:
    case PM_P_INT:
    case PM_P_U64:
        s = number_schema(p, p->kind != PM_P_FLOAT);
        if (has_default) json_object_set_new(s, "default", num(p->def[0], p->kind != PM_P_FLOAT));
        break;
    case PM_P_RGB:
    case PM_P_VEC3:
    case PM_P_DIR3: {
        json_t *item = number_schema(p, 0);
        json_t *arr = json_pack("{s:s, s:o, s:i, s:i}", "type", "array", "items", item, "minItems", 3, "maxItems", 3);
        size_t n = strlen(p->name);
        if (p->kind == PM_P_VEC3 && n >= 5 && strcmp(p->name + n - 5, "scale") == 0)
            s = json_pack("{s:[o, o]}", "anyOf", number_schema(p, 0), arr);
        else
            s = arr;
        if (has_default)
            json_object_set_new(s, "default", json_pack("[f, f, f]", p->def[0], p->def[1], p->def[2]));
        break;
    }
    case PM_P_RGB_TEX: { /* [r, g, b] | {"texture": FILE} | {"checker": {a, b, scale}} */
        json_t *arr = json_pack("{s:s, s:o, s:i, s:i}", "type", "array", "items", number_schema(p, 0), "minItems", 3,
                                "maxItems", 3);
        json_t *file = json_pack("{s:s, s:{s:{s:s, s:i, s:i, s:s}}, s:[s], s:b}", "type", "object", "properties",
                                 "texture", "type", "string", "minLength", 1, "maxLength", PM_PARAM_STRLEN - 1,
                                 "description", "image file relative to the scene file's directory (sRGB-decoded)",
                                 "required", "texture", "additionalProperties", 0);
        json_t *chk = json_pack("{s:s, s:{s:o}, s:[s], s:b}", "type", "object", "properties", "checker",
                                object_schema(pm_proto_checker_params(), "", 64, NULL, "a checkerboard in (u, v)", NULL),
                                "required", "checker", "additionalProperties", 0);
        s = json_pack("{s:[o, o, o]}", "anyOf", arr, file, chk);
        if (has_default)
            json_object_set_new(s, "default", json_pack("[f, f, f]", p->def[0], p->def[1], p->def[2]));
        break;
    }
    case PM_P_BOOL:
        s = json_pack("{s:s}", "type", "boolean");
        if (has_default) json_object_set_new(s, "default", json_boolean(p->def[0] != 0));
        break;
    case PM_P_ENUM: {
        json_t *vals = json_array();
        for (int i = 0; p->enum_values && p->enum_values[i]; i++)
            json_array_append_new(vals, json_string(p->enum_values[i]));
        s = json_pack("{s:o}", "enum", vals);
        if (has_default && p->enum_values) json_object_set_new(s, "default", json_string(p->enum_values[(int)p->def[0]]));
        break;
    }
    case PM_P_STRING:
        if (pm_proto_param_is_selector(p) && selector_const) {
            s = json_pack("{s:s}", "const", selector_const);
        } else {
            size_t cap = pm_proto_string_capacity(table, p, size);
            s = json_pack("{s:s, s:i, s:I}", "type", "string", "minLength", 1, "maxLength",
                          (json_int_t)(cap ? cap - 1 : 0));
            const char *d = defs ? (const char *)defs + p->offset : NULL;
            if (d && d[0] && !(p->flags & PM_PF_REQUIRED))
                json_object_set_new(s, "default", json_stringn(d, strnlen(d, cap)));
        }
        break;
    }
    if (p->doc) json_object_set_new(s, "description", json_string(p->doc));
    return s;
}

/* The object for the params under prefix ("" or "transform."); nested groups recurse. */
static json_t *object_schema(const pm_param *table, const char *prefix, size_t size, const char *type_name,
                             const char *doc, const void *defs)
{
    json_t *props = json_object(), *req = json_array();
    size_t plen = strlen(prefix);
    if (type_name) {
        json_object_set_new(props, "type", json_pack("{s:s}", "const", type_name));
        json_array_append_new(req, json_string("type"));
    }
    for (const pm_param *p = table; p->name; p++) {
        if (strncmp(p->name, prefix, plen) != 0) continue;
        const char *rest = p->name + plen;
        const char *dot = strchr(rest, '.');
        if (!dot) {
            /* A light's "shape.type" selector: only quads for now (see scene_parse.c). */
            json_object_set_new(props, rest, param_schema(table, p, size, "quad", defs));
            if (p->flags & PM_PF_REQUIRED) json_array_append_new(req, json_string(rest));
            continue;
        }
        char group[PM_PARAM_STRLEN], sub[2 * PM_PARAM_STRLEN + 2];
        size_t k = (size_t)(dot - rest);
        if (k >= sizeof group) continue;
        memcpy(group, rest, k);
        group[k] = '\0';
        if (json_object_get(props, group)) continue;
        snprintf(sub, sizeof sub, "%.*s%s.", (int)plen, prefix, group);
        json_object_set_new(props, group, object_schema(table, sub, size, NULL, NULL, defs));
        /* The group is required if anything in it is. */
        for (const pm_param *q = p; q->name; q++)
            if (strncmp(q->name, sub, strlen(sub)) == 0 && (q->flags & PM_PF_REQUIRED)) {
                json_array_append_new(req, json_string(group));
                break;
            }
    }
    json_t *s = json_pack("{s:s, s:o, s:b}", "type", "object", "properties", props, "additionalProperties", 0);
    if (json_array_size(req)) json_object_set_new(s, "required", req);
    else json_decref(req);
    if (doc) json_object_set_new(s, "description", json_string(doc));
    return s;
}

/* CSG: "a" and "b" of a csg shape (and of nested csg operands) refer to #/$defs/csg_operand. */
static void add_csg_operands(json_t *obj)
{
    json_t *props = json_object_get(obj, "properties"), *req = json_object_get(obj, "required");
    json_object_set_new(props, "a", json_pack("{s:s, s:s}", "$ref", "#/$defs/csg_operand", "description", "first solid"));
    json_object_set_new(props, "b", json_pack("{s:s, s:s}", "$ref", "#/$defs/csg_operand", "description",
                                              "second solid (subtracted by \"difference\")"));
    if (req) {
        json_array_append_new(req, json_string("a"));
        json_array_append_new(req, json_string("b"));
    }
}

static json_t *csg_defs(void)
{
    json_t *ops = json_array();
    for (const pm_csg_kind_desc *k = pm_csg_kinds(); k->name; k++) {
        json_t *o = object_schema(k->params, "", sizeof(pm_csg_params), k->name, k->doc, NULL);
        if (pm_csg_is_op(k->kind)) add_csg_operands(o);
        json_array_append_new(ops, o);
    }
    return json_pack("{s:{s:o}}", "csg_operand", "oneOf", ops);
}

void pm_proto_write_schema(FILE *f)
{
    json_t *mats = json_array(), *shapes = json_array(), *lights = json_array();
    const pm_bsdf_type *const *all = pm_bsdf_all();
    for (int i = 0; all[i]; i++)
    {
        json_t *o = object_schema(all[i]->params, "", PM_MATERIAL_PARAM_BYTES, all[i]->name, all[i]->doc, NULL);
        /* "emission" is accepted by every material (scene_parse.c). */
        json_object_set_new(json_object_get(o, "properties"), "emission",
                            json_pack("{s:s, s:{s:s, s:f}, s:i, s:i, s:[f, f, f], s:s}", "type", "array", "items", "type",
                                      "number", "minimum", 0.0, "minItems", 3, "maxItems", 3, "default", 0.0, 0.0, 0.0,
                                      "description", "radiance emitted on the front side; the shape becomes a light"));
        json_array_append_new(mats, o);
    }
    for (const pm_shape_kind *k = pm_shape_kinds(); k->name; k++)
    {
        json_t *o = object_schema(k->params, "", sizeof(pm_shape_params), k->name, k->doc, NULL);
        if (k->type == PM_SHAPE_CSG) add_csg_operands(o);
        json_array_append_new(shapes, o);
    }
    for (const pm_light_kind *k = pm_light_kinds(); k->name; k++)
        json_array_append_new(lights, object_schema(k->params, "", k->params_size, k->name, k->doc, NULL));

    char name_pattern[64];
    snprintf(name_pattern, sizeof name_pattern, "^[A-Za-z0-9_-]{1,%d}$", PM_NAME_LEN - 1);
    json_t *props = json_object();
    json_object_set_new(props, "$schema", json_pack("{s:s}", "type", "string"));
    json_object_set_new(props, "description", json_pack("{s:s, s:s}", "type", "string", "description", "free text"));
    json_object_set_new(props, "camera", object_schema(pm_camera_params(), "", sizeof(pm_camera_desc), NULL,
                                                       "the pinhole or thin-lens camera", NULL));
    json_object_set_new(props, "image",
                        object_schema(pm_proto_image_params(), "", sizeof(pm_scene_desc), NULL, "image size", NULL));
    json_object_set_new(props, "materials",
                        json_pack("{s:s, s:i, s:{s:s}, s:{s:o}, s:s}", "type", "object", "maxProperties", PM_MAX_MATERIALS,
                                  "propertyNames", "pattern", name_pattern, "additionalProperties", "oneOf", mats,
                                  "description", "named materials, referenced by shapes"));
    json_object_set_new(props, "shapes",
                        json_pack("{s:s, s:i, s:{s:o}}", "type", "array", "maxItems", PM_MAX_SHAPES, "items", "oneOf",
                                  shapes));
    json_object_set_new(props, "lights",
                        json_pack("{s:s, s:i, s:i, s:{s:o}}", "type", "array", "minItems", 1, "maxItems", PM_MAX_LIGHTS,
                                  "items", "oneOf", lights));
    pm_render_settings rs;
    pm_render_settings_default(&rs);
    json_object_set_new(props, "render",
                        object_schema(pm_render_params(), "", sizeof rs, NULL,
                                      "render settings (also accepted in a job's \"render\" object)", &rs));
    json_t *root = json_pack("{s:s, s:s, s:s, s:s, s:o, s:[s, s], s:b}", "$schema",
                             "https://json-schema.org/draft/2020-12/schema", "$id", "photond/scene.schema.json", "title",
                             "photond scene", "type", "object", "properties", props, "required", "camera", "lights",
                             "additionalProperties", 0);
    json_object_set_new(root, "$defs", csg_defs());
    json_dumpf(root, f, JSON_INDENT(2) | JSON_PRESERVE_ORDER | JSON_REAL_PRECISION(9));
    fputc('\n', f);
    json_decref(root);
}
