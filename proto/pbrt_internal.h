/* pbrt_internal.h — the pieces of the pbrt importer (private to proto/): the tokenizer
 * (pbrt_lex.c), the directive parser with Include/Import (pbrt_parse.c), the converter to our
 * scene JSON (pbrt_convert.c, pbrt_shapes.c, pbrt_materials.c) and the binary PLY writer
 * (mesh_write.c). The public entry point is pm_import_pbrt (pm_import.h). */
#ifndef PM_PBRT_INTERNAL_H
#define PM_PBRT_INTERNAL_H

#include <jansson.h>
#include <stddef.h>

#include "pm_error.h"
#include "pm_import.h"

/* ---- tokens ---- */

typedef enum {
    PBRT_TOK_EOF,
    PBRT_TOK_IDENT,  /* a directive name, or true/false */
    PBRT_TOK_STRING, /* "..." (s/len: the contents, escapes not yet decoded) */
    PBRT_TOK_NUMBER,
    PBRT_TOK_LBRACK,
    PBRT_TOK_RBRACK
} pbrt_tok_kind;

typedef struct {
    pbrt_tok_kind kind;
    const char *s; /* points into the text */
    size_t len;
    double num;
    int line;
} pbrt_token;

typedef struct {
    const char *text;
    size_t len, pos;
    int line;
    const char *file; /* for messages */
    int has_peek;
    pbrt_token peek;
} pbrt_lexer;

void pbrt_lex_init(pbrt_lexer *lx, const char *text, size_t len, const char *file);
/* The next token (or the peeked one). On a lexical error (bad character, unterminated string,
 * malformed number) returns the error with "FILE:LINE: ..." in the message. */
pm_status pbrt_lex_next(pbrt_lexer *lx, pbrt_token *t, pm_error *err);
pm_status pbrt_lex_peek(pbrt_lexer *lx, pbrt_token *t, pm_error *err);
/* Decode a string token's escapes (\" \\ \n \t \b \f \r) into out (NUL-terminated, truncated
 * to cap). Returns 0, or -1 if it did not fit. */
int pbrt_unescape(const pbrt_token *t, char *out, size_t cap);

/* ---- directives ---- */

enum { PBRT_NAME_LEN = 256 };

typedef enum { PBRT_V_NUM, PBRT_V_STR, PBRT_V_BOOL } pbrt_value_kind;

typedef struct {
    char type[32];            /* "float", "rgb", "texture", "point3", ... */
    char name[64];            /* "radius", "Kd", ... */
    pbrt_value_kind kind;
    double *num;              /* kind NUM or BOOL (0/1) */
    char **str;               /* kind STR */
    size_t n;                 /* values */
    int used;                 /* set by the converter when it reads the parameter */
} pbrt_param;

typedef struct {
    char name[32];            /* "Shape", "LookAt", ... */
    const char *file;         /* the file it came from (for messages) */
    int line;
    char args[3][PBRT_NAME_LEN]; /* positional strings ("sphere", a texture's name/type/class) */
    int nargs;
    double nums[16];          /* positional numbers (LookAt, Translate, Transform, ...) */
    int nnums;
    pbrt_param *params;
    int nparams;
} pbrt_directive;

/* Called for every directive but Include/Import (the parser follows those itself). A non-OK
 * return stops the parse. */
typedef pm_status (*pbrt_handler)(void *ctx, pbrt_directive *d, pm_error *err);

/* Parse a file (its includes resolved against base_dir, which they may not leave; NULL base_dir
 * forbids includes) or a text. */
pm_status pbrt_parse_file(const char *path, const char *base_dir, pbrt_handler h, void *ctx, pm_error *err);
pm_status pbrt_parse_text(const char *text, size_t len, const char *file, const char *base_dir, pbrt_handler h,
                          void *ctx, pm_error *err);

/* Parameter lookup (marks the parameter used). Types are matched loosely: "point3" = "point",
 * "normal3" = "normal", "vector3" = "vector", "rgb" = "color". */
pbrt_param *pbrt_find(pbrt_directive *d, const char *name);
double pbrt_float(pbrt_directive *d, const char *name, double def);
int pbrt_int(pbrt_directive *d, const char *name, int def);
int pbrt_bool(pbrt_directive *d, const char *name, int def);
const char *pbrt_string(pbrt_directive *d, const char *name, const char *def);

/* Replace -0.0 by 0 everywhere in a document (importers' output is meant to be read and edited). */
void pm_import_tidy_json(json_t *v);

/* ---- mesh writing ---- */

typedef struct {
    size_t nverts, ntris;
    double *p;     /* 3 * nverts */
    double *n;     /* 3 * nverts, or NULL */
    double *uv;    /* 2 * nverts, or NULL */
    unsigned *idx; /* 3 * ntris */
} pm_tri_mesh;

void pm_tri_mesh_free(pm_tri_mesh *m);
/* Binary little-endian PLY (float x y z [nx ny nz] [u v], uint vertex_indices lists). */
pm_status pm_write_ply(const char *path, const pm_tri_mesh *m, pm_error *err);

#endif
