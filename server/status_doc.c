/* status_doc.c — the status document's field table (status_doc.h) and the two walks over it. */
#include "status_doc.h"

#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include "json_out.h"

typedef enum {
    SD_INT,      /* int */
    SD_I64,      /* int64_t */
    SD_U64,      /* uint64_t */
    SD_REAL,     /* double */
    SD_TEXT,     /* char[] (size = capacity); "" is written as null when nullable */
    SD_ALL,      /* atomic_llong */
    SD_AINT,     /* atomic_int */
} sd_kind;

typedef struct {
    const char *path;   /* dotted: "stats.photons.emitted" */
    sd_kind kind;
    size_t offset;      /* in pm_job */
    size_t size;        /* SD_TEXT: capacity */
    unsigned part;      /* PM_SD_* */
    int nullable;       /* SD_TEXT: "" <-> null */
} sd_field;

#define J(f) offsetof(pm_job, f), sizeof(((pm_job *)0)->f)
static const sd_field fields[] = {
    {"priority", SD_INT, J(priority), PM_SD_PUBLIC, 0},
    {"scene_name", SD_TEXT, J(scene_name), PM_SD_PUBLIC, 1},
    {"integrator", SD_TEXT, J(integrator), PM_SD_PUBLIC, 0},
    {"image.width", SD_INT, J(width), PM_SD_PUBLIC, 0},
    {"image.height", SD_INT, J(height), PM_SD_PUBLIC, 0},
    {"progress.tiles_done", SD_ALL, J(progress.tiles_done), PM_SD_PUBLIC, 0},
    {"progress.tiles_total", SD_ALL, J(progress.tiles_total), PM_SD_PUBLIC, 0},
    {"progress.photons_stored", SD_ALL, J(progress.photons_stored), PM_SD_PUBLIC, 0},
    {"progress.photons_target", SD_ALL, J(progress.photons_target), PM_SD_PUBLIC, 0},
    {"progress.passes", SD_AINT, J(progress.passes_done), PM_SD_PUBLIC, 0},
    {"stats.photons.emitted", SD_U64, J(stats.photons_emitted), PM_SD_STATS, 0},
    {"stats.photons.global", SD_U64, J(stats.photons_global), PM_SD_STATS, 0},
    {"stats.photons.caustic", SD_U64, J(stats.photons_caustic), PM_SD_STATS, 0},
    {"stats.times.photons_s", SD_REAL, J(stats.photons_s), PM_SD_STATS, 0},
    {"stats.times.preprocess_s", SD_REAL, J(stats.preprocess_s), PM_SD_STATS, 0},
    {"stats.times.render_s", SD_REAL, J(stats.render_s), PM_SD_STATS, 0},
    {"stats.times.total_s", SD_REAL, J(stats.total_s), PM_SD_STATS, 0},
    {"stats.nan_samples", SD_U64, J(stats.nan_samples), PM_SD_STATS, 0},
    {"stats.negative_samples", SD_U64, J(stats.negative_samples), PM_SD_STATS, 0},
    {"stats.samples", SD_U64, J(stats.samples), PM_SD_STATS, 0},
    {"stats.passes", SD_INT, J(stats.passes), PM_SD_STATS, 0},
    {"stats.spp", SD_INT, J(stats.spp_done), PM_SD_STATS, 0},
    {"stats.mean_spp", SD_REAL, J(stats.mean_spp), PM_SD_STATS, 0},
    {"internal.seq", SD_U64, J(seq), PM_SD_INTERNAL, 0},
    {"internal.created_ms", SD_I64, J(created_ms), PM_SD_INTERNAL, 0},
    {"internal.started_ms", SD_I64, J(started_ms), PM_SD_INTERNAL, 0},
    {"internal.finished_ms", SD_I64, J(finished_ms), PM_SD_INTERNAL, 0},
    {"internal.est_bytes", SD_U64, J(est_bytes), PM_SD_INTERNAL, 0},
    {"internal.phase", SD_AINT, J(progress.phase), PM_SD_INTERNAL, 0},
    {"internal.error_code", SD_INT, J(error.code), PM_SD_INTERNAL, 0},
    {NULL, 0, 0, 0, 0, 0},
};
#undef J

/* The object holding the last component of path (created on the way when create), and that
 * component in *key. */
static json_t *parent_of(json_t *doc, const char *path, int create, char *key, size_t keysize)
{
    json_t *o = doc;
    const char *p = path, *dot;
    while ((dot = strchr(p, '.'))) {
        char part[64];
        snprintf(part, sizeof part, "%.*s", (int)(dot - p), p);
        json_t *next = json_object_get(o, part);
        if (!json_is_object(next)) {
            if (!create) return NULL;
            next = json_object();
            json_object_set_new(o, part, next);
        }
        o = next;
        p = dot + 1;
    }
    snprintf(key, keysize, "%s", p);
    return json_is_object(o) ? o : NULL;
}

void pm_status_doc_write(json_t *doc, const pm_job *j, unsigned parts)
{
    for (const sd_field *f = fields; f->path; f++) {
        if (!(f->part & parts)) continue;
        char key[64];
        json_t *o = parent_of(doc, f->path, 1, key, sizeof key);
        if (!o) continue;
        const char *base = (const char *)j + f->offset;
        json_t *v = NULL;
        switch (f->kind) {
        case SD_INT: v = json_integer(*(const int *)base); break;
        case SD_I64: v = json_integer((json_int_t)*(const int64_t *)base); break;
        case SD_U64: v = json_integer((json_int_t)*(const uint64_t *)base); break;
        case SD_REAL: v = json_real(*(const double *)base); break;
        case SD_TEXT: v = (f->nullable && !base[0]) ? json_null() : pm_json_text(base); break;
        case SD_ALL: v = json_integer((json_int_t)atomic_load((const atomic_llong *)base)); break;
        case SD_AINT: v = json_integer(atomic_load((const atomic_int *)base)); break;
        }
        json_object_set_new(o, key, v);
    }
}

void pm_status_doc_read(const json_t *doc, pm_job *j, unsigned parts)
{
    for (const sd_field *f = fields; f->path; f++) {
        if (!(f->part & parts)) continue;
        char key[64];
        json_t *o = parent_of((json_t *)doc, f->path, 0, key, sizeof key);
        json_t *v = o ? json_object_get(o, key) : NULL;
        char *base = (char *)j + f->offset;
        json_int_t i = json_is_integer(v) ? json_integer_value(v) : 0;
        switch (f->kind) {
        case SD_INT: *(int *)base = (int)i; break;
        case SD_I64: *(int64_t *)base = (int64_t)i; break;
        case SD_U64: *(uint64_t *)base = (uint64_t)i; break;
        case SD_REAL: *(double *)base = json_is_number(v) ? json_number_value(v) : 0; break;
        case SD_TEXT: snprintf(base, f->size, "%s", json_is_string(v) ? json_string_value(v) : ""); break;
        case SD_ALL: atomic_store((atomic_llong *)base, (long long)i); break;
        case SD_AINT: atomic_store((atomic_int *)base, (int)i); break;
        }
    }
}

static const char *const cache_names[] = {[PM_CACHE_NONE] = "none", [PM_CACHE_HIT] = "hit", [PM_CACHE_MISS] = "miss"};
static const char *const source_names[] = {[PM_MAPS_NONE] = "none", [PM_MAPS_MEMORY] = "memory",
                                           [PM_MAPS_DISK] = "disk", [PM_MAPS_TRACED] = "traced",
                                           [PM_MAPS_SHARED] = "shared", [PM_MAPS_PEER] = "peer"};

/* One name table in both directions: the name of v ("none" outside it), and the index of
 * name s (0, "none", when it is not there). */
static const char *name_of(const char *const *names, unsigned n, unsigned v)
{
    return v < n && names[v] ? names[v] : "none";
}
static unsigned index_of(const char *const *names, unsigned n, const char *s)
{
    for (unsigned i = 0; i < n; i++)
        if (names[i] && s && !strcmp(s, names[i])) return i;
    return 0;
}
#define NNAMES(a) (unsigned)(sizeof a / sizeof *a)

const char *pm_cache_use_name(pm_cache_use c) { return name_of(cache_names, NNAMES(cache_names), (unsigned)c); }
pm_cache_use pm_cache_use_parse(const char *s) { return (pm_cache_use)index_of(cache_names, NNAMES(cache_names), s); }
const char *pm_maps_source_name(pm_maps_source s) { return name_of(source_names, NNAMES(source_names), (unsigned)s); }
pm_maps_source pm_maps_source_parse(const char *s) { return (pm_maps_source)index_of(source_names, NNAMES(source_names), s); }
