/* pm_import.h — importers from other scene formats into our scene JSON: pbrt-v3/v4 files
 * (proto/pbrt_*.c) and glTF 2.0 through assimp (proto/gltf_import.c). An import yields the
 * scene document (jansson) plus the mesh (binary PLY) and texture files it references, written
 * into an output directory, and a report of everything that could not be carried over exactly
 * (each with its file and line, and what was done instead). */
#ifndef PM_IMPORT_H
#define PM_IMPORT_H

#include <jansson.h>
#include <stddef.h>

#include "pm_error.h"

typedef struct {
    char file[256];
    int line;        /* 0 when the note concerns no particular line */
    char msg[400];
} pm_import_note;

typedef struct {
    pm_import_note *notes;
    int nnotes, cap;
    char film_filename[256]; /* pbrt's Film "filename" (empty if none) */
    int nmeshes;             /* mesh files written */
    unsigned long long ntriangles;
} pm_import_report;

typedef struct {
    const char *out_dir; /* where mesh and texture files are written; NULL: nothing is written
                          * (a dry run: the JSON still names the files) */
    const char *prefix;  /* file-name prefix of the written files (default "scene") */
    int camera;          /* glTF: which camera (-1 = the first; a default framing without one) */
} pm_import_options;

typedef enum { PM_IMPORT_NONE, PM_IMPORT_PBRT, PM_IMPORT_GLTF } pm_import_kind;
/* By file extension: .pbrt → PBRT; .gltf, .glb → GLTF; anything else NONE. */
pm_import_kind pm_import_kind_of(const char *path);

/* Import a pbrt scene (Include/Import files are resolved relative to its directory and may not
 * leave it). *scene is a new reference on success. Unsupported directives and parameters become
 * notes in rep; errors (syntax, missing files, limits) name the file and line. */
pm_status pm_import_pbrt(const char *path, const pm_import_options *opt, json_t **scene, pm_import_report *rep,
                         pm_error *err);
/* The same from text (no Include allowed unless base_dir is given; used by tests and fuzzing). */
pm_status pm_import_pbrt_text(const char *text, size_t len, const char *name, const char *base_dir,
                              const pm_import_options *opt, json_t **scene, pm_import_report *rep, pm_error *err);
/* Import a glTF 2.0 file (.gltf with its buffers, or .glb). */
pm_status pm_import_gltf(const char *path, const pm_import_options *opt, json_t **scene, pm_import_report *rep,
                         pm_error *err);
/* Either of the above by pm_import_kind_of(path). */
pm_status pm_import_file(const char *path, const pm_import_options *opt, json_t **scene, pm_import_report *rep,
                         pm_error *err);

void pm_import_report_init(pm_import_report *r);
void pm_import_report_free(pm_import_report *r);
void pm_import_add_note(pm_import_report *r, const char *file, int line, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));

#endif
