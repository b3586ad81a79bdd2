/* pbrt_parse.c — pbrt directives from tokens: each directive's positional arguments (strings
 * such as a shape's type, numbers such as LookAt's nine) and its parameter list ("type name"
 * followed by a value or a [list]), handed one at a time to the converter. Follows Include and
 * Import itself (relative to the main file's directory, which they may not leave, at most 16
 * deep). Also the parameter lookups the converter uses. */
#include <libgen.h>
#include <limits.h>
#include <stdlib.h>
#include <string.h>

#include "pbrt_internal.h"
#include "pm_limits.h"
#include "pm_proto.h"

enum { MAX_INCLUDE_DEPTH = 16, MAX_PARAMS = 256 };
/* Values in one parameter: a 20 M triangle mesh has 60 M indices. */
#define MAX_VALUES (3ull * PM_MAX_MESH_TRIANGLES + 16)
/* A pbrt file (inline meshes can be large): the mesh-file limit. */
#define MAX_FILE_BYTES ((size_t)PM_MAX_MESH_BYTES)

typedef struct {
    const char *name;
    int min_str, max_str; /* positional strings */
    int nnum;             /* positional numbers; -16: 16 numbers, optionally in [ ] */
    int params;           /* takes a parameter list */
} directive_spec;

static const directive_spec specs[] = {
    {"Accelerator", 1, 1, 0, 1},      {"ActiveTransform", 0, 0, 0, 0}, {"AreaLightSource", 1, 1, 0, 1},
    {"Attribute", 1, 1, 0, 1},        {"AttributeBegin", 0, 0, 0, 0},  {"AttributeEnd", 0, 0, 0, 0},
    {"Camera", 1, 1, 0, 1},           {"ColorSpace", 1, 1, 0, 0},      {"ConcatTransform", 0, 0, -16, 0},
    {"CoordinateSystem", 1, 1, 0, 0}, {"CoordSysTransform", 1, 1, 0, 0}, {"Film", 1, 1, 0, 1},
    {"Import", 1, 1, 0, 0},           {"Include", 1, 1, 0, 0},         {"Integrator", 1, 1, 0, 1},
    {"LightSource", 1, 1, 0, 1},      {"LookAt", 0, 0, 9, 0},          {"MakeNamedMaterial", 1, 1, 0, 1},
    {"MakeNamedMedium", 1, 1, 0, 1},  {"Material", 1, 1, 0, 1},        {"MediumInterface", 1, 2, 0, 0},
    {"NamedMaterial", 1, 1, 0, 0},    {"ObjectBegin", 1, 1, 0, 0},     {"ObjectEnd", 0, 0, 0, 0},
    {"ObjectInstance", 1, 1, 0, 0},   {"Option", 0, 0, 0, 1},          {"PixelFilter", 1, 1, 0, 1},
    {"ReverseOrientation", 0, 0, 0, 0}, {"Rotate", 0, 0, 4, 0},        {"Sampler", 1, 1, 0, 1},
    {"Scale", 0, 0, 3, 0},            {"Shape", 1, 1, 0, 1},           {"Texture", 3, 3, 0, 1},
    {"Transform", 0, 0, -16, 0},      {"TransformBegin", 0, 0, 0, 0},  {"TransformEnd", 0, 0, 0, 0},
    {"TransformTimes", 0, 0, 2, 0},   {"Translate", 0, 0, 3, 0},       {"WorldBegin", 0, 0, 0, 0},
    {"WorldEnd", 0, 0, 0, 0},
};

typedef struct {
    const char *base_dir;
    pbrt_handler h;
    void *ctx;
    char **files; /* every file name seen (kept for the handler's messages until the end) */
    int nfiles;
} parse_ctx;

static void free_directive(pbrt_directive *d)
{
    for (int i = 0; i < d->nparams; i++) {
        pbrt_param *p = &d->params[i];
        free(p->num);
        if (p->str)
            for (size_t k = 0; k < p->n; k++) free(p->str[k]);
        free(p->str);
    }
    free(d->params);
    d->params = NULL;
    d->nparams = 0;
}

static pm_status syntax(pm_error *err, const pbrt_lexer *lx, int line, const char *what, const char *near)
{
    return pm_error_set(err, PM_ERR_INVALID, "", "%s:%d: %s%s%.40s%s", lx->file, line, what, near ? " near \"" : "",
                        near ? near : "", near ? "\"" : "");
}

static void tok_text(const pbrt_token *t, char *out, size_t cap)
{
    size_t k = t->len < cap - 1 ? t->len : cap - 1;
    memcpy(out, t->s ? t->s : "", t->s ? k : 0);
    out[t->s ? k : 0] = '\0';
}

/* One value list: a single value or [ values ] of one kind. */
static pm_status parse_values(pbrt_lexer *lx, pbrt_param *p, pm_error *err)
{
    pbrt_token t;
    pm_status st = pbrt_lex_next(lx, &t, err);
    if (st != PM_OK) return st;
    int bracket = t.kind == PBRT_TOK_LBRACK;
    size_t cap = 0;
    int kind = -1;
    for (;;) {
        if (bracket) {
            if ((st = pbrt_lex_next(lx, &t, err)) != PM_OK) return st;
            if (t.kind == PBRT_TOK_RBRACK) break;
        }
        int k;
        if (t.kind == PBRT_TOK_NUMBER) k = PBRT_V_NUM;
        else if (t.kind == PBRT_TOK_STRING) k = PBRT_V_STR;
        else if (t.kind == PBRT_TOK_IDENT && ((t.len == 4 && !memcmp(t.s, "true", 4)) || (t.len == 5 && !memcmp(t.s, "false", 5))))
            k = PBRT_V_BOOL;
        else {
            char near[48];
            tok_text(&t, near, sizeof near);
            return syntax(err, lx, t.line,
                          t.kind == PBRT_TOK_EOF ? "unexpected end of file in a parameter value" : "expected a parameter value",
                          t.kind == PBRT_TOK_EOF ? NULL : near);
        }
        if (kind >= 0 && k != kind && !(kind == PBRT_V_STR && k == PBRT_V_BOOL))
            return syntax(err, lx, t.line, "mixed value kinds in one parameter list", NULL);
        if (kind < 0) kind = k;
        if (p->n >= MAX_VALUES) return pm_error_set(err, PM_ERR_TOO_LARGE, "", "%s:%d: more than %llu values in one parameter", lx->file, t.line, (unsigned long long)MAX_VALUES);
        if (p->n == cap) {
            cap = cap ? 2 * cap : 16;
            if (kind == PBRT_V_STR) {
                char **ns = realloc(p->str, cap * sizeof *ns);
                if (!ns) return pm_error_set(err, PM_ERR_NOMEM, "", "out of memory parsing %s", lx->file);
                p->str = ns;
            } else {
                double *nn = realloc(p->num, cap * sizeof *nn);
                if (!nn) return pm_error_set(err, PM_ERR_NOMEM, "", "out of memory parsing %s", lx->file);
                p->num = nn;
            }
        }
        if (kind == PBRT_V_STR) {
            char *s = malloc(t.len + 1);
            if (!s) return pm_error_set(err, PM_ERR_NOMEM, "", "out of memory parsing %s", lx->file);
            if (k == PBRT_V_BOOL) tok_text(&t, s, t.len + 1);
            else pbrt_unescape(&t, s, t.len + 1);
            p->str[p->n++] = s;
        } else {
            p->num[p->n++] = k == PBRT_V_BOOL ? (t.len == 4) : t.num;
        }
        if (!bracket) break;
    }
    p->kind = kind < 0 ? PBRT_V_NUM : (pbrt_value_kind)kind;
    /* "bool x" "true" (pbrt-v3 writes booleans as strings) */
    if (!strcmp(p->type, "bool") && p->kind == PBRT_V_STR) {
        double *nn = calloc(p->n ? p->n : 1, sizeof *nn);
        if (!nn) return pm_error_set(err, PM_ERR_NOMEM, "", "out of memory parsing %s", lx->file);
        for (size_t i = 0; i < p->n; i++) {
            if (strcmp(p->str[i], "true") && strcmp(p->str[i], "false")) {
                free(nn);
                return syntax(err, lx, t.line, "a bool parameter must be true or false", p->name);
            }
            nn[i] = !strcmp(p->str[i], "true");
            free(p->str[i]);
        }
        free(p->str);
        p->str = NULL;
        p->num = nn;
        p->kind = PBRT_V_BOOL;
    } else if (p->kind == PBRT_V_BOOL && strcmp(p->type, "bool")) {
        return syntax(err, lx, t.line, "true/false given to a parameter that is not a bool", p->name);
    }
    /* the value kind must fit the declared type (spectra may be numbers or a name) */
    int want_str = !strcmp(p->type, "string") || !strcmp(p->type, "texture");
    if (p->n && strcmp(p->type, "spectrum") && strcmp(p->type, "bool") && want_str != (p->kind == PBRT_V_STR))
        return syntax(err, lx, t.line, want_str ? "expected quoted strings for the parameter" : "expected numbers for the parameter",
                      p->name);
    return PM_OK;
}

static pm_status parse_params(pbrt_lexer *lx, pbrt_directive *d, pm_error *err)
{
    for (;;) {
        pbrt_token t;
        pm_status st = pbrt_lex_peek(lx, &t, err);
        if (st != PM_OK) return st;
        if (t.kind != PBRT_TOK_STRING) return PM_OK;
        pbrt_lex_next(lx, &t, err);
        char decl[160], type[160], name[160], extra[8];
        pbrt_unescape(&t, decl, sizeof decl);
        int n = sscanf(decl, "%159s %159s %7s", type, name, extra);
        if (n != 2) return syntax(err, lx, t.line, "expected a parameter declaration \"type name\"", decl);
        if (strlen(type) >= sizeof d->params[0].type || strlen(name) >= sizeof d->params[0].name)
            return syntax(err, lx, t.line, "parameter type or name too long", decl);
        if (d->nparams >= MAX_PARAMS) return syntax(err, lx, t.line, "too many parameters", NULL);
        pbrt_param *np = realloc(d->params, (size_t)(d->nparams + 1) * sizeof *np);
        if (!np) return pm_error_set(err, PM_ERR_NOMEM, "", "out of memory parsing %s", lx->file);
        d->params = np;
        pbrt_param *p = &d->params[d->nparams++];
        memset(p, 0, sizeof *p);
        memcpy(p->type, type, strlen(type) + 1);
        memcpy(p->name, name, strlen(name) + 1);
        if ((st = parse_values(lx, p, err)) != PM_OK) return st;
    }
}

static pm_status parse_text(parse_ctx *pc, const char *text, size_t len, const char *file, int depth, pm_error *err);

static pm_status include_file(parse_ctx *pc, const pbrt_lexer *lx, int line, const char *rel, int depth, pm_error *err)
{
    if (depth >= MAX_INCLUDE_DEPTH)
        return pm_error_set(err, PM_ERR_INVALID, "", "%s:%d: Include nested more than %d deep (a loop?)", lx->file, line,
                            MAX_INCLUDE_DEPTH);
    char real[PATH_MAX], where[300];
    snprintf(where, sizeof where, "%s:%d: Include", lx->file, line);
    pm_error e2;
    pm_error_clear(&e2);
    pm_status st = pm_proto_resolve_path(pc->base_dir, rel, real, sizeof real, where, &e2);
    if (st != PM_OK) return pm_error_set(err, st, "", "%s", e2.message);
    char *text = NULL;
    size_t n = 0;
    if ((st = pm_read_file(real, &text, &n, MAX_FILE_BYTES, &e2)) != PM_OK)
        return pm_error_set(err, st, "", "%s: %s", where, e2.message);
    char **nf = realloc(pc->files, (size_t)(pc->nfiles + 1) * sizeof *nf);
    char *name = strdup(rel);
    if (!nf || !name) {
        free(name);
        if (nf) pc->files = nf;
        free(text);
        return pm_error_set(err, PM_ERR_NOMEM, "", "out of memory");
    }
    pc->files = nf;
    pc->files[pc->nfiles++] = name;
    st = parse_text(pc, text, n, name, depth + 1, err);
    free(text);
    return st;
}

static pm_status parse_text(parse_ctx *pc, const char *text, size_t len, const char *file, int depth, pm_error *err)
{
    pbrt_lexer lx;
    pbrt_lex_init(&lx, text, len, file);
    pbrt_directive d;
    memset(&d, 0, sizeof d);
    pm_status st = PM_OK;
    for (;;) {
        pbrt_token t;
        if ((st = pbrt_lex_next(&lx, &t, err)) != PM_OK) break;
        if (t.kind == PBRT_TOK_EOF) break;
        char word[48];
        tok_text(&t, word, sizeof word);
        if (t.kind != PBRT_TOK_IDENT) {
            st = syntax(err, &lx, t.line, "expected a directive", word);
            break;
        }
        const directive_spec *sp = NULL;
        for (size_t i = 0; i < sizeof specs / sizeof specs[0] && !sp; i++)
            if (strlen(specs[i].name) == t.len && !memcmp(specs[i].name, t.s, t.len)) sp = &specs[i];
        if (!sp) {
            st = syntax(err, &lx, t.line, "unknown directive", word);
            break;
        }
        memset(&d, 0, sizeof d);
        snprintf(d.name, sizeof d.name, "%s", sp->name);
        d.file = file;
        d.line = t.line;
        /* ActiveTransform takes a bare word. */
        if (!strcmp(sp->name, "ActiveTransform")) {
            pbrt_token w;
            if ((st = pbrt_lex_next(&lx, &w, err)) != PM_OK) break;
            if (w.kind != PBRT_TOK_IDENT) {
                st = syntax(err, &lx, w.line, "ActiveTransform expects StartTime, EndTime or All", NULL);
                break;
            }
            tok_text(&w, d.args[0], sizeof d.args[0]);
            d.nargs = 1;
        }
        for (int k = 0; k < sp->max_str; k++) {
            pbrt_token s;
            if ((st = pbrt_lex_peek(&lx, &s, err)) != PM_OK) goto out;
            /* beyond the minimum, a string with a space is the first parameter declaration */
            if (s.kind != PBRT_TOK_STRING || (k >= sp->min_str && sp->params && memchr(s.s, ' ', s.len))) {
                if (k < sp->min_str) {
                    st = syntax(err, &lx, s.line, "expected a quoted string argument after", sp->name);
                    goto out;
                }
                break;
            }
            pbrt_lex_next(&lx, &s, err);
            if (pbrt_unescape(&s, d.args[k], sizeof d.args[k]) != 0) {
                st = syntax(err, &lx, s.line, "string argument too long", NULL);
                goto out;
            }
            d.nargs = k + 1;
        }
        if (sp->nnum) {
            int want = sp->nnum < 0 ? -sp->nnum : sp->nnum, bracket = 0;
            pbrt_token s;
            if ((st = pbrt_lex_peek(&lx, &s, err)) != PM_OK) goto out;
            if (s.kind == PBRT_TOK_LBRACK) {
                bracket = 1;
                pbrt_lex_next(&lx, &s, err);
            }
            for (int k = 0; k < want; k++) {
                if ((st = pbrt_lex_next(&lx, &s, err)) != PM_OK) goto out;
                if (s.kind != PBRT_TOK_NUMBER) {
                    char msg[96];
                    snprintf(msg, sizeof msg, "%s expects %d numbers", sp->name, want);
                    st = syntax(err, &lx, s.line, msg, NULL);
                    goto out;
                }
                d.nums[k] = s.num;
            }
            d.nnums = want;
            if (bracket) {
                if ((st = pbrt_lex_next(&lx, &s, err)) != PM_OK) goto out;
                if (s.kind != PBRT_TOK_RBRACK) {
                    st = syntax(err, &lx, s.line, "expected ] after the matrix", NULL);
                    goto out;
                }
            }
        }
        if (sp->params && (st = parse_params(&lx, &d, err)) != PM_OK) goto out;
        if (!strcmp(d.name, "Include") || !strcmp(d.name, "Import")) {
            st = include_file(pc, &lx, d.line, d.args[0], depth, err);
        } else {
            st = pc->h(pc->ctx, &d, err);
        }
        free_directive(&d);
        if (st != PM_OK) break;
    }
out:
    free_directive(&d);
    return st;
}

pm_status pbrt_parse_text(const char *text, size_t len, const char *file, const char *base_dir, pbrt_handler h,
                          void *ctx, pm_error *err)
{
    parse_ctx pc = {.base_dir = base_dir, .h = h, .ctx = ctx};
    pm_status st = parse_text(&pc, text, len, file, 0, err);
    for (int i = 0; i < pc.nfiles; i++) free(pc.files[i]);
    free(pc.files);
    return st;
}

pm_status pbrt_parse_file(const char *path, const char *base_dir, pbrt_handler h, void *ctx, pm_error *err)
{
    char *text = NULL;
    size_t n = 0;
    pm_status st = pm_read_file(path, &text, &n, MAX_FILE_BYTES, err);
    if (st != PM_OK) return st;
    const char *base = strrchr(path, '/');
    st = pbrt_parse_text(text, n, base ? base + 1 : path, base_dir, h, ctx, err);
    free(text);
    return st;
}

/* ---- parameter lookup ---- */

pbrt_param *pbrt_find(pbrt_directive *d, const char *name)
{
    for (int i = d->nparams - 1; i >= 0; i--)
        if (!strcmp(d->params[i].name, name)) {
            d->params[i].used = 1;
            return &d->params[i];
        }
    return NULL;
}

double pbrt_float(pbrt_directive *d, const char *name, double def)
{
    pbrt_param *p = pbrt_find(d, name);
    return p && p->kind != PBRT_V_STR && p->n >= 1 ? p->num[0] : def;
}

int pbrt_int(pbrt_directive *d, const char *name, int def)
{
    double v = pbrt_float(d, name, def);
    if (!(v > -2e9 && v < 2e9)) return def;
    return (int)v;
}

int pbrt_bool(pbrt_directive *d, const char *name, int def)
{
    pbrt_param *p = pbrt_find(d, name);
    return p && p->kind == PBRT_V_BOOL && p->n >= 1 ? p->num[0] != 0 : def;
}

const char *pbrt_string(pbrt_directive *d, const char *name, const char *def)
{
    pbrt_param *p = pbrt_find(d, name);
    return p && p->kind == PBRT_V_STR && p->n >= 1 ? p->str[0] : def;
}
