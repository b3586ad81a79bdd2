/* multipart.c — streams a multipart/form-data job body into a per-job upload directory with
 * libmicrohttpd's post processor (see multipart.h). Each part is written as it arrives through a
 * descriptor from pm_bundle_create_file (O_EXCL|O_NOFOLLOW below the directory's descriptor);
 * sizes are counted from the decoded bytes. The first error is kept and answered when the body
 * has been read (MHD cannot answer in the middle of a body). */
#include "multipart.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <unistd.h>

#include "bundle.h"
#include "pm_limits.h"

struct pm_multipart {
    struct MHD_PostProcessor *pp;
    char dir[PATH_MAX];
    int root;            /* descriptor of dir */
    bool handed;         /* dir belongs to the caller now */
    pm_error err;        /* the first error */
    bool failed;
    int fd;              /* the part being written, -1 between parts */
    char name[PM_MAX_BUNDLE_NAME + 2]; /* its file name in dir */
    uint64_t part_bytes; /* bytes of the current part */
    uint64_t total;      /* decoded bytes of all parts */
    int parts;
    bool have_scene;
    uint64_t max_part;
    char limit_name[48];
};

int pm_multipart_content_type(const char *ct)
{
    if (!ct)
        return 0;
    while (*ct == ' ')
        ct++;
    size_t n = strlen("multipart/form-data");
    return strncasecmp(ct, "multipart/form-data", n) == 0 && (ct[n] == 0 || ct[n] == ';' || ct[n] == ' ');
}

static void fail(pm_multipart *m, const pm_error *e)
{
    if (!m->failed) {
        m->err = *e;
        m->failed = true;
    }
}

/* Close the current part: the OBJ/MTL reference check, then the descriptor. */
static void end_part(pm_multipart *m)
{
    if (m->fd < 0)
        return;
    pm_error e;
    memset(&e, 0, sizeof e);
    if (!m->failed && pm_bundle_check_refs(m->fd, m->name, "part", &e) != PM_OK)
        fail(m, &e);
    close(m->fd);
    m->fd = -1;
}

/* The file a part's name stands for. */
static const char *part_file(const char *key)
{
    if (!strcmp(key, "scene"))
        return PM_BUNDLE_SCENE;
    if (!strcmp(key, "job"))
        return PM_BUNDLE_JOB;
    return key;
}

static enum MHD_Result on_part(void *cls, enum MHD_ValueKind kind, const char *key, const char *filename,
                               const char *content_type, const char *transfer_encoding, const char *data, uint64_t off,
                               size_t size)
{
    (void)kind;
    (void)filename;
    (void)content_type;
    (void)transfer_encoding;
    pm_multipart *m = cls;
    pm_error e;
    memset(&e, 0, sizeof e);
    if (m->failed)
        return MHD_NO;
    if (!key)
        key = "";
    const char *file = part_file(key);
    /* a new part starts at offset 0 (MHD may call once more at 0 with no data for the same part) */
    bool same = m->fd >= 0 && off == m->part_bytes && (off > 0 || (m->part_bytes == 0 && !strcmp(file, m->name)));
    if (!same) {
        end_part(m);
        if (m->failed)
            return MHD_NO;
        if (off != 0) {
            pm_error_set(&e, PM_ERR_INVALID, "part", "the multipart body is malformed (part %s continues at %llu)", key,
                         (unsigned long long)off);
            fail(m, &e);
            return MHD_NO;
        }
        if (++m->parts > PM_MAX_BUNDLE_ENTRIES) {
            pm_error_set(&e, PM_ERR_TOO_LARGE, "part", "the body has more than %d parts", PM_MAX_BUNDLE_ENTRIES);
            fail(m, &e);
            return MHD_NO;
        }
        m->fd = pm_bundle_create_file(m->root, file, "part", &e);
        if (m->fd < 0) {
            fail(m, &e);
            return MHD_NO;
        }
        snprintf(m->name, sizeof m->name, "%s", file);
        m->part_bytes = 0;
        if (!strcmp(file, PM_BUNDLE_SCENE))
            m->have_scene = true;
    }
    if (size == 0)
        return MHD_YES;
    m->part_bytes += size;
    m->total += size;
    if (m->max_part && m->part_bytes > m->max_part) {
        char f[sizeof e.field];
        snprintf(f, sizeof f, "part:%.100s", m->name);
        pm_error_set(&e, PM_ERR_TOO_LARGE, f, "part %s is larger than %s (%llu MB)", m->name, m->limit_name,
                     (unsigned long long)(m->max_part >> 20));
        fail(m, &e);
        return MHD_NO;
    }
    if (m->total > (uint64_t)PM_MAX_BUNDLE_BYTES) {
        pm_error_set(&e, PM_ERR_TOO_LARGE, "part", "the parts add up to more than %lld MB", PM_MAX_BUNDLE_BYTES >> 20);
        fail(m, &e);
        return MHD_NO;
    }
    for (size_t done = 0; done < size;) {
        ssize_t w = write(m->fd, data + done, size - done);
        if (w < 0 && errno == EINTR)
            continue;
        if (w <= 0) {
            pm_error_set(&e, PM_ERR_IO, "part", "cannot write part %s: %s", m->name, strerror(errno));
            fail(m, &e);
            return MHD_NO;
        }
        done += (size_t)w;
    }
    return MHD_YES;
}

pm_multipart *pm_multipart_begin(struct MHD_Connection *c, const char *uploads_dir, uint64_t max_part,
                                 const char *limit_name, pm_error *err)
{
    pm_multipart *m = calloc(1, sizeof *m);
    if (!m) {
        pm_error_set(err, PM_ERR_NOMEM, NULL, "out of memory");
        return NULL;
    }
    m->fd = -1;
    m->root = -1;
    m->max_part = max_part;
    snprintf(m->limit_name, sizeof m->limit_name, "%s", limit_name ? limit_name : "the part limit");
    /* 16 KB: the post processor's buffer for part headers and names */
    m->pp = MHD_create_post_processor(c, 16384, on_part, m);
    if (!m->pp) {
        free(m);
        pm_error_set(err, PM_ERR_INVALID, "Content-Type",
                     "a multipart/form-data body needs a boundary (Content-Type: multipart/form-data; boundary=...)");
        return NULL;
    }
    if (pm_bundle_request(NULL, 0, uploads_dir, m->dir, sizeof m->dir, NULL, err) != PM_OK) {
        MHD_destroy_post_processor(m->pp);
        free(m);
        return NULL;
    }
    m->root = open(m->dir, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
    if (m->root < 0) {
        pm_error_set(err, PM_ERR_IO, NULL, "cannot open %s: %s", m->dir, strerror(errno));
        pm_multipart_free(m);
        return NULL;
    }
    return m;
}

void pm_multipart_feed(pm_multipart *m, const char *data, size_t n)
{
    if (m->failed || !m->pp || n == 0)
        return;
    if (MHD_post_process(m->pp, data, n) != MHD_YES && !m->failed) {
        pm_error e;
        memset(&e, 0, sizeof e);
        pm_error_set(&e, PM_ERR_INVALID, "part", "the multipart body is malformed");
        fail(m, &e);
    }
}

pm_status pm_multipart_finish(pm_multipart *m, char *dir, size_t dir_len, json_t **req, pm_error *err)
{
    *req = NULL;
    dir[0] = 0;
    bool complete = true;
    if (m->pp) {
        complete = MHD_destroy_post_processor(m->pp) == MHD_YES;
        m->pp = NULL;
    }
    end_part(m);
    if (!m->failed && !complete) {
        pm_error e;
        memset(&e, 0, sizeof e);
        pm_error_set(&e, PM_ERR_INVALID, "part",
                     "the multipart body is truncated or malformed (no closing boundary%s%s)",
                     m->name[0] ? " after part " : "", m->name);
        fail(m, &e);
    }
    if (!m->failed && !m->have_scene) {
        pm_error e;
        memset(&e, 0, sizeof e);
        pm_error_set(&e, PM_ERR_INVALID, "part:scene",
                     "the body has no part named scene (the scene document: curl -F scene=@scene.json ...)");
        fail(m, &e);
    }
    if (m->failed) {
        *err = m->err;
        return err->code;
    }
    pm_status s = pm_bundle_compose(m->dir, req, err);
    if (s != PM_OK)
        return s;
    snprintf(dir, dir_len, "%s", m->dir);
    m->handed = true;
    return PM_OK;
}

void pm_multipart_free(pm_multipart *m)
{
    if (!m)
        return;
    if (m->pp)
        MHD_destroy_post_processor(m->pp);
    if (m->fd >= 0)
        close(m->fd);
    if (m->root >= 0)
        close(m->root);
    if (!m->handed)
        pm_bundle_remove(m->dir);
    free(m);
}
