/* cmd_import.c — `photon import SCENE.pbrt|SCENE.gltf|SCENE.glb -o OUT.json`: converts a pbrt or
 * glTF scene into our JSON plus the mesh (binary PLY) and texture files it names, written next
 * to OUT.json, so the result can be edited, hashed and submitted like any scene. Lists every
 * unsupported directive or parameter with its file and line and what was done instead;
 * --strict makes any of them an error (exit 2, nothing written). Also the in-memory import that
 * lets `photon render` take a .pbrt/.gltf/.glb directly (into a temporary directory). */
#include <dirent.h>
#include <errno.h>
#include <getopt.h>
#include <libgen.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "cli.h"
#include "pm_import.h"
#include "pm_proto.h"

static int usage(void)
{
    fprintf(stderr, "usage: photon import SCENE.pbrt|SCENE.gltf|SCENE.glb -o OUT.json [--strict] [--camera N] [--quiet]\n"
                    "  convert a pbrt-v3/v4 or glTF 2.0 scene into our JSON; meshes and textures are written\n"
                    "  next to OUT.json (named after it); unsupported features are listed with file:line\n"
                    "  and what was done instead (--strict: any of them is an error, exit 2)\n");
    return PM_EXIT_USAGE;
}

void pm_cli_print_notes(const pm_import_report *rep)
{
    for (int i = 0; i < rep->nnotes; i++) {
        const pm_import_note *n = &rep->notes[i];
        if (n->file[0] && n->line) fprintf(stderr, "%s:%d: %s\n", n->file, n->line, n->msg);
        else if (n->file[0]) fprintf(stderr, "%s: %s\n", n->file, n->msg);
        else fprintf(stderr, "note: %s\n", n->msg);
    }
}

/* Remove the files of a temporary import directory (flat: the importers write no folders). */
void pm_cli_remove_import_dir(const char *dir)
{
    if (!dir || !dir[0]) return;
    DIR *d = opendir(dir);
    if (d) {
        struct dirent *e;
        char p[PATH_MAX + 260];
        while ((e = readdir(d)))
            if (strcmp(e->d_name, ".") && strcmp(e->d_name, "..")) {
                snprintf(p, sizeof p, "%s/%s", dir, e->d_name);
                unlink(p);
            }
        closedir(d);
    }
    rmdir(dir);
}

pm_status pm_cli_import_temp(const char *path, int quiet, json_t **root, char *tmpdir, size_t cap,
                             pm_import_report *rep, pm_error *err)
{
    const char *t = getenv("TMPDIR");
    snprintf(tmpdir, cap, "%s/photon-import.XXXXXX", t && t[0] ? t : "/tmp");
    if (!mkdtemp(tmpdir)) {
        tmpdir[0] = '\0';
        return pm_error_set(err, PM_ERR_IO, "", "cannot create a temporary directory for the import");
    }
    pm_import_options opt = {.out_dir = tmpdir, .prefix = "scene", .camera = -1};
    pm_status st = pm_import_file(path, &opt, root, rep, err);
    if (!quiet) pm_cli_print_notes(rep);
    return st;
}

int pm_cmd_import(int argc, char **argv)
{
    static const struct option opts[] = {{"output", required_argument, NULL, 'o'}, {"strict", no_argument, NULL, 's'},
                                         {"camera", required_argument, NULL, 'c'}, {"quiet", no_argument, NULL, 'q'},
                                         {NULL, 0, NULL, 0}};
    const char *out = NULL;
    int strict = 0, quiet = 0, camera = -1, c;
    optind = 1;
    while ((c = getopt_long(argc, argv, "o:q", opts, NULL)) != -1) {
        switch (c) {
        case 'o': out = optarg; break;
        case 's': strict = 1; break;
        case 'q': quiet = 1; break;
        case 'c': {
            char *end;
            long v = strtol(optarg, &end, 10);
            if (*end || v < 0 || v > 100000) {
                fprintf(stderr, "photon: --camera: expected a camera index >= 0, got \"%s\"\n", optarg);
                return PM_EXIT_USAGE;
            }
            camera = (int)v;
            break;
        }
        default: return usage();
        }
    }
    if (optind != argc - 1 || !out) return usage();
    const char *in = argv[optind];
    if (pm_import_kind_of(in) == PM_IMPORT_NONE) {
        fprintf(stderr, "photon: import: \"%s\" is not a .pbrt, .gltf or .glb file\n", in);
        return PM_EXIT_USAGE;
    }
    size_t ol = strlen(out);
    if (ol < 6 || strcmp(out + ol - 5, ".json")) {
        fprintf(stderr, "photon: import: the output must be a .json file (got \"%s\")\n", out);
        return PM_EXIT_USAGE;
    }
    /* files go next to OUT.json, named after it */
    char dirbuf[PATH_MAX], basebuf[PATH_MAX], prefix[PATH_MAX];
    snprintf(dirbuf, sizeof dirbuf, "%s", out);
    snprintf(basebuf, sizeof basebuf, "%s", out);
    const char *dir = dirname(dirbuf);
    snprintf(prefix, sizeof prefix, "%s", basename(basebuf));
    prefix[strlen(prefix) - 5] = '\0';

    if (mkdir(dir, 0777) != 0 && errno != EEXIST) { /* one level, like the files it will hold */
        fprintf(stderr, "photon: import: cannot create \"%s\": %s\n", dir, strerror(errno));
        return PM_EXIT_FAILED;
    }
    pm_error err;
    pm_error_clear(&err);
    pm_import_report rep;
    pm_import_report_init(&rep);
    json_t *root = NULL;
    pm_import_options opt = {.out_dir = strict ? NULL : dir, .prefix = prefix, .camera = camera};
    pm_status st = pm_import_file(in, &opt, &root, &rep, &err);
    if (st == PM_OK && strict && rep.nnotes > 0) {
        pm_cli_print_notes(&rep);
        fprintf(stderr, "photon: import --strict: %d unsupported feature%s (listed above): nothing written\n", rep.nnotes,
                rep.nnotes == 1 ? "" : "s");
        json_decref(root);
        pm_import_report_free(&rep);
        return PM_EXIT_USAGE;
    }
    if (st == PM_OK && strict) { /* clean: now write the files */
        json_decref(root);
        pm_import_report_free(&rep);
        opt.out_dir = dir;
        st = pm_import_file(in, &opt, &root, &rep, &err);
    }
    if (st != PM_OK) {
        pm_cli_print_error(&err);
        pm_import_report_free(&rep);
        return pm_cli_exit_code(st);
    }
    if (!quiet) pm_cli_print_notes(&rep);
    int rc = PM_EXIT_OK;
    if (json_dump_file(root, out, JSON_INDENT(2) | JSON_SORT_KEYS | JSON_REAL_PRECISION(9)) != 0) {
        fprintf(stderr, "photon: cannot write \"%s\"\n", out);
        rc = PM_EXIT_FAILED;
    } else {
        /* the result must be a valid scene like any other */
        pm_scene_desc desc;
        pm_render_settings rs;
        if ((st = pm_proto_scene_from_json(root, dir, &desc, &rs, &err)) != PM_OK) {
            fprintf(stderr, "photon: import: the written scene does not validate:\n");
            pm_cli_print_error(&err);
            rc = PM_EXIT_FAILED;
        } else {
            pm_scene_desc_free(&desc);
        }
        if (!quiet)
            printf("wrote %s: %zu materials, %zu shapes (%d mesh files, %llu triangles), %zu lights; %d note%s\n", out,
                   json_object_size(json_object_get(root, "materials")), json_array_size(json_object_get(root, "shapes")),
                   rep.nmeshes, rep.ntriangles, json_array_size(json_object_get(root, "lights")), rep.nnotes,
                   rep.nnotes == 1 ? "" : "s");
    }
    json_decref(root);
    pm_import_report_free(&rep);
    return rc;
}
