/* docs.c — the parameter reference of proto/scene.md (Markdown tables), generated from the
 * parameter tables so the documentation says exactly what the validator enforces. The text
 * between the "BEGIN/END GENERATED" markers in scene.md is this output (checked by
 * tests/unit/test_proto.c). */
#include <string.h>

#include "pm_csg.h"
#include "pm_integrator.h"
#include "pm_proto.h"

static const char *type_name(const pm_param *p)
{
    size_t n = strlen(p->name);
    switch (p->kind) {
    case PM_P_FLOAT: return "number";
    case PM_P_INT: return "integer";
    case PM_P_U64: return "integer";
    case PM_P_RGB: return "[r, g, b]";
    case PM_P_RGB_TEX: return "[r, g, b] or texture";
    case PM_P_VEC3: return (n >= 5 && strcmp(p->name + n - 5, "scale") == 0) ? "number or [x, y, z]" : "[x, y, z]";
    case PM_P_DIR3: return "direction [x, y, z]";
    case PM_P_BOOL: return "true/false";
    case PM_P_ENUM: return "string";
    case PM_P_STRING: return "string";
    }
    return "?";
}

/* Table cells may not contain a bare '|'. */
static void put_cell(FILE *f, const char *s)
{
    for (; s && *s; s++) {
        if (*s == '|') fputc('\\', f);
        fputc(*s, f);
    }
}

/* defs (optional, size bytes): a struct holding the real defaults, for strings whose default is
 * set in code (render.integrator = "auto"). */
static void write_table(FILE *f, const pm_param *t, const char *selector, const void *defs, size_t size)
{
    fprintf(f, "| key | type | default | range | description |\n|---|---|---|---|---|\n");
    for (const pm_param *p = t; p->name; p++) {
        char def[128], range[160], a[32], b[32], c[32];
        if (p->flags & PM_PF_REQUIRED) snprintf(def, sizeof def, "required");
        else if ((p->flags & PM_PF_AUTO) || (p->doc && strstr(p->doc, "(default:"))) snprintf(def, sizeof def, "auto");
        else if (p->kind == PM_P_RGB || p->kind == PM_P_RGB_TEX || p->kind == PM_P_VEC3 || p->kind == PM_P_DIR3) {
            pm_proto_format_number(a, sizeof a, p->def[0]);
            pm_proto_format_number(b, sizeof b, p->def[1]);
            pm_proto_format_number(c, sizeof c, p->def[2]);
            snprintf(def, sizeof def, "[%s, %s, %s]", a, b, c);
        } else if (p->kind == PM_P_BOOL) snprintf(def, sizeof def, "%s", p->def[0] != 0 ? "true" : "false");
        else if (p->kind == PM_P_ENUM && p->enum_values)
            snprintf(def, sizeof def, "\"%s\"", p->enum_values[(int)p->def[0]]);
        else if (p->kind == PM_P_STRING && defs && !pm_proto_param_is_selector(p) &&
                 ((const char *)defs + p->offset)[0])
            snprintf(def, sizeof def, "\"%.*s\"", (int)pm_proto_string_capacity(t, p, size),
                     (const char *)defs + p->offset);
        else if (p->kind == PM_P_STRING) snprintf(def, sizeof def, "—");
        else pm_proto_format_number(def, sizeof def, p->def[0]);

        if (p->kind == PM_P_STRING && pm_proto_param_is_selector(p)) snprintf(range, sizeof range, "\"%s\"", selector);
        else if (p->kind == PM_P_STRING || p->kind == PM_P_BOOL) snprintf(range, sizeof range, "—");
        else if (p->kind == PM_P_ENUM) {
            size_t len = 0;
            range[0] = '\0';
            for (int i = 0; p->enum_values && p->enum_values[i] && len < sizeof range; i++)
                len += (size_t)snprintf(range + len, sizeof range - len, "%s`%s`", i ? ", " : "", p->enum_values[i]);
        } else {
            pm_proto_format_number(a, sizeof a, p->min);
            pm_proto_format_number(b, sizeof b, p->max);
            int vec = p->kind == PM_P_RGB || p->kind == PM_P_RGB_TEX || p->kind == PM_P_VEC3 || p->kind == PM_P_DIR3;
            snprintf(range, sizeof range, "%s%s%s, %s%s", vec ? "each " : "", (p->flags & PM_PF_MIN_EXCL) ? "(" : "[", a,
                     b, (p->flags & PM_PF_MAX_EXCL) ? ")" : "]");
        }
        fprintf(f, "| `%s` | %s | %s | %s | ", p->name, type_name(p), def, range);
        put_cell(f, p->doc);
        fprintf(f, " |\n");
    }
    fputc('\n', f);
}

void pm_proto_write_docs(FILE *f)
{
    fprintf(f, "### camera\n\n");
    write_table(f, pm_camera_params(), NULL, NULL, 0);
    fprintf(f, "### image\n\n");
    write_table(f, pm_proto_image_params(), NULL, NULL, 0);
    fprintf(f, "### materials\n\nEach entry is `\"name\": {\"type\": T, ...}`.\n\n");
    const pm_bsdf_type *const *all = pm_bsdf_all();
    for (int i = 0; all[i]; i++) {
        fprintf(f, "#### material `%s` — %s\n\n", all[i]->name, all[i]->doc ? all[i]->doc : "");
        write_table(f, all[i]->params, NULL, NULL, 0);
    }
    fprintf(f, "### shapes\n\nEach entry is `{\"type\": T, ...}`.\n\n");
    for (const pm_shape_kind *k = pm_shape_kinds(); k->name; k++) {
        fprintf(f, "#### shape `%s` — %s\n\n", k->name, k->doc ? k->doc : "");
        write_table(f, k->params, NULL, NULL, 0);
    }
    fprintf(f, "#### CSG operands\n\nThe `a` and `b` of a `csg` shape (and of a nested `csg` operand) are each "
               "`{\"type\": T, ...}` with T one of these (no `material`: the shape's applies).\n\n");
    for (const pm_csg_kind_desc *k = pm_csg_kinds(); k->name; k++) {
        fprintf(f, "##### operand `%s` — %s\n\n", k->name, k->doc ? k->doc : "");
        write_table(f, k->params, NULL, NULL, 0);
    }
    fprintf(f, "### lights\n\nEach entry is `{\"type\": T, ...}`.\n\n");
    for (const pm_light_kind *k = pm_light_kinds(); k->name; k++) {
        fprintf(f, "#### light `%s` — %s\n\n", k->name, k->doc ? k->doc : "");
        write_table(f, k->params, "quad", NULL, 0);
    }
    fprintf(f, "### render\n\n");
    pm_render_settings rs;
    pm_render_settings_default(&rs);
    write_table(f, pm_render_params(), NULL, &rs, sizeof rs);
    fprintf(f, "#### integrators\n\nThe values of `render.integrator` (core/integrators/registry.c). Per sample: the "
               "render driver runs the passes and the adaptive and stop settings; whole image: the integrator runs "
               "its own passes. Photon maps: builds the global and caustic maps that are keyed, cached and "
               "shared (`photon photons`, `--maps`).\n\n");
    fprintf(f, "| name | kind | photon maps | layers | description |\n|---|---|---|---|---|\n");
    for (const pm_integrator_type *const *it = pm_integrator_all(); *it; it++) {
        fprintf(f, "| `%s` | %s | %s | beauty", (*it)->name,
                (*it)->kind == PM_INTEGRATOR_WHOLE_IMAGE ? "whole image" : "per sample",
                (*it)->uses_photon_maps ? "yes" : "no");
        for (int i = 0; (*it)->layers && (*it)->layers[i]; i++) fprintf(f, ", %s", (*it)->layers[i]);
        fprintf(f, " | ");
        put_cell(f, (*it)->doc);
        fprintf(f, " |\n");
    }
    fputc('\n', f);
}
