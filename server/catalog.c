/* catalog.c — scans the bundled scenes directory and validates every scene once (through the
 * same proto path jobs use), keeping name, image size and default integrator for
 * GET /v1/scenes and for resolving "scene_name" in job requests. */
#include "catalog.h"

#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "log.h"
#include "pm_proto.h"

static pm_catalog_entry *entries;
static int nentries;

static int by_name(const void *a, const void *b)
{
    return strcmp(((const pm_catalog_entry *)a)->name, ((const pm_catalog_entry *)b)->name);
}

/* Scene names are file stems of [A-Za-z0-9_-] only, so a name can never form a path. */
static int name_ok(const char *s, size_t n)
{
    if (n == 0 || n >= sizeof entries[0].name)
        return 0;
    for (size_t i = 0; i < n; i++) {
        char c = s[i];
        if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' || c == '_'))
            return 0;
    }
    return 1;
}

pm_status pm_catalog_load(const char *dir, pm_error *err)
{
    DIR *d = opendir(dir);
    if (!d) {
        pm_log("scenes: cannot open %s; no bundled scenes", dir);
        return PM_OK;
    }
    struct dirent *e;
    int cap = 0;
    while ((e = readdir(d))) {
        size_t len = strlen(e->d_name);
        if (len < 6 || strcmp(e->d_name + len - 5, ".json") != 0 || !name_ok(e->d_name, len - 5))
            continue;
        pm_catalog_entry ce;
        memset(&ce, 0, sizeof ce);
        memcpy(ce.name, e->d_name, len - 5);
        snprintf(ce.path, sizeof ce.path, "%s/%s", dir, e->d_name);
        char *text = NULL;
        size_t tlen = 0;
        pm_error perr;
        pm_scene_desc desc;
        pm_render_settings rs;
        memset(&desc, 0, sizeof desc);
        pm_status s = pm_read_file(ce.path, &text, &tlen, PM_MAX_SCENE_BYTES, &perr);
        if (s == PM_OK)
            s = pm_proto_parse_scene(text, tlen, dir, &desc, &rs, &perr);
        free(text);
        if (s != PM_OK) {
            /* proto's messages already start with the field; print it only when one does not */
            bool named = perr.field[0] && !strncmp(perr.message, perr.field, strlen(perr.field));
            pm_log("scenes: %s left out: %s%s%s", ce.path, named ? "" : perr.field, perr.field[0] && !named ? ": " : "",
                   perr.message);
            continue;
        }
        ce.width = desc.width;
        ce.height = desc.height;
        snprintf(ce.integrator, sizeof ce.integrator, "%s", rs.integrator);
        pm_scene_desc_free(&desc);
        if (nentries == cap) {
            cap = cap ? cap * 2 : 16;
            pm_catalog_entry *n = realloc(entries, (size_t)cap * sizeof *n);
            if (!n) {
                closedir(d);
                return pm_error_set(err, PM_ERR_NOMEM, NULL, "out of memory");
            }
            entries = n;
        }
        entries[nentries++] = ce;
    }
    closedir(d);
    if (nentries)
        qsort(entries, (size_t)nentries, sizeof *entries, by_name);
    pm_log("scenes: %d bundled scenes in %s", nentries, dir);
    return PM_OK;
}

int pm_catalog_count(void) { return nentries; }
const pm_catalog_entry *pm_catalog_get(int i) { return i >= 0 && i < nentries ? &entries[i] : NULL; }

const pm_catalog_entry *pm_catalog_find(const char *name)
{
    for (int i = 0; i < nentries; i++)
        if (!strcmp(entries[i].name, name))
            return &entries[i];
    return NULL;
}
