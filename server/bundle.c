/* bundle.c — extracts a scene bundle (tar, tar.gz, zip) with libarchive into a per-job
 * directory, refusing every hostile entry with its name (see bundle.h). Nothing is ever written
 * outside the directory: each name is checked lexically (relative, no "." / ".." / empty
 * components, UTF-8, no control characters, bounded depth and length), then walked component
 * by component with openat(O_DIRECTORY|O_NOFOLLOW) from the directory's descriptor, and the file
 * is created with O_CREAT|O_EXCL|O_NOFOLLOW (so a duplicate name is refused, never overwritten).
 * Sizes are counted from the bytes libarchive actually decodes, never from headers. OBJ and MTL
 * files are scanned for mtllib / texture-map paths that leave the bundle. */
#include "bundle.h"

#include <archive.h>
#include <archive_entry.h>
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <ftw.h>
#include <limits.h>
#include <stdlib.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <unistd.h>

#include "pm_limits.h"

#define STR_(x) #x
#define PM_STR(x) STR_(x)

/* The entry name as an error field: "bundle:NAME", bytes outside printable ASCII as \xNN. */
static void entry_field_p(const char *prefix, const char *name, char *out, size_t n)
{
    size_t o = (size_t)snprintf(out, n, "%s:", prefix);
    for (const unsigned char *p = (const unsigned char *)name; *p && o + 5 < n; p++) {
        if (*p >= 0x20 && *p < 0x7f && *p != '\\')
            out[o++] = (char)*p;
        else
            o += (size_t)snprintf(out + o, n - o, "\\x%02x", *p);
    }
    out[o] = 0;
}

static void entry_field(const char *name, char *out, size_t n) { entry_field_p("bundle", name, out, n); }

#define FAIL(code, name, ...)                                                                                          \
    do {                                                                                                               \
        char f_[sizeof err->field];                                                                                    \
        entry_field(name, f_, sizeof f_);                                                                              \
        st = pm_error_set(err, code, f_, __VA_ARGS__);                                                                 \
        goto done;                                                                                                     \
    } while (0)

static bool valid_utf8(const unsigned char *s)
{
    while (*s) {
        int n = *s < 0x80 ? 0 : (*s & 0xe0) == 0xc0 ? 1 : (*s & 0xf0) == 0xe0 ? 2 : (*s & 0xf8) == 0xf0 ? 3 : -1;
        if (n < 0 || (n == 1 && *s < 0xc2))
            return false;
        s++;
        for (int i = 0; i < n; i++, s++)
            if ((*s & 0xc0) != 0x80)
                return false;
    }
    return true;
}

/* Lexical checks of an entry name; returns NULL or the reason. A trailing '/' (a directory
 * entry) is allowed and reported through *is_dir. */
static const char *check_name(const char *name, bool *is_dir)
{
    size_t n = strlen(name);
    *is_dir = n > 0 && name[n - 1] == '/';
    if (n == 0)
        return "empty name";
    if (n > PM_MAX_BUNDLE_NAME)
        return "name longer than " PM_STR(PM_MAX_BUNDLE_NAME) " bytes";
    if (name[0] == '/')
        return "absolute name";
    if (!valid_utf8((const unsigned char *)name))
        return "name is not UTF-8";
    int depth = 0;
    const char *s = name;
    while (*s) {
        size_t k = strcspn(s, "/");
        if (k == 0)
            return "empty path component (\"//\")";
        if ((k == 1 && s[0] == '.') || (k == 2 && s[0] == '.' && s[1] == '.'))
            return "\".\" or \"..\" component";
        for (size_t i = 0; i < k; i++)
            if ((unsigned char)s[i] < 0x20 || s[i] == 0x7f || s[i] == '\\')
                return "control character or backslash in the name";
        if (++depth > PM_MAX_BUNDLE_DEPTH)
            return "nested deeper than " PM_STR(PM_MAX_BUNDLE_DEPTH) " directories";
        s += k;
        if (*s == '/')
            s++;
    }
    return NULL;
}

/* Open (creating if needed) the directory holding the last component of name; returns an fd and
 * points *leaf at the last component (in buf). */
static int walk_dirs(int root, char *buf, bool create_last, const char **leaf)
{
    int dfd = dup(root);
    char *s = buf;
    for (;;) {
        char *slash = strchr(s, '/');
        if (!slash || (!slash[1] && !create_last)) {
            if (slash)
                *slash = 0;
            *leaf = s;
            return dfd;
        }
        *slash = 0;
        if (mkdirat(dfd, s, 0755) != 0 && errno != EEXIST) {
            close(dfd);
            return -1;
        }
        int nfd = openat(dfd, s, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
        close(dfd);
        if (nfd < 0)
            return -1;
        dfd = nfd;
        s = slash + 1;
        if (!*s) {
            *leaf = NULL;
            return dfd;
        }
    }
}

/* A path written in an OBJ or MTL file: relative and without "..". */
static bool ref_leaves(const char *p)
{
    if (p[0] == '/' || p[0] == '\\' || (p[0] && p[1] == ':'))
        return true;
    for (const char *s = p; (s = strstr(s, "..")); s += 2) {
        bool start = s == p || s[-1] == '/' || s[-1] == '\\' || s[-1] == ' ' || s[-1] == '\t';
        bool end = !s[2] || s[2] == '/' || s[2] == '\\' || s[2] == ' ' || s[2] == '\t' || s[2] == '\r' || s[2] == '\n';
        if (start && end)
            return true;
    }
    return false;
}

static bool ends_with(const char *s, const char *suf)
{
    size_t a = strlen(s), b = strlen(suf);
    return a >= b && strcasecmp(s + a - b, suf) == 0;
}

/* Scan an OBJ ("mtllib") or MTL ("map_*", "bump", "disp", "decal", "refl") file for paths that
 * leave the bundle; returns 0 or the offending line number. */
static long scan_refs(int fd, bool mtl, char *what, size_t wn)
{
    if (lseek(fd, 0, SEEK_SET) != 0)
        return -1;
    FILE *f = fdopen(dup(fd), "r");
    if (!f)
        return -1;
    char line[4096];
    long no = 0, bad = 0;
    while (!bad && fgets(line, sizeof line, f)) {
        no++;
        char *s = line + strspn(line, " \t");
        size_t k = strcspn(s, " \t\r\n");
        bool ref = mtl ? (k > 4 && !strncasecmp(s, "map_", 4)) || (k == 4 && !strncasecmp(s, "bump", 4)) ||
                             (k == 4 && !strncasecmp(s, "disp", 4)) || (k == 5 && !strncasecmp(s, "decal", 5)) ||
                             (k == 4 && !strncasecmp(s, "refl", 4))
                       : k == 6 && !strncmp(s, "mtllib", 6);
        if (ref) {
            char *arg = s + k + strspn(s + k, " \t");
            arg[strcspn(arg, "\r\n")] = 0;
            if (ref_leaves(arg)) {
                bad = no;
                snprintf(what, wn, "%.*s \"%.80s\"", (int)k, s, arg);
            }
        }
    }
    fclose(f);
    return bad;
}

static unsigned long long max_file_bytes;

void pm_bundle_set_max_file(unsigned long long bytes) { max_file_bytes = bytes; }

int pm_bundle_content_type(const char *ct)
{
    if (!ct)
        return 0;
    while (*ct == ' ')
        ct++;
    static const char *const types[] = {"application/x-tar", "application/tar", "application/gzip",
                                        "application/x-gzip", "application/x-gtar", "application/zip", NULL};
    for (int i = 0; types[i]; i++) {
        size_t n = strlen(types[i]);
        if (!strncasecmp(ct, types[i], n) && (ct[n] == 0 || ct[n] == ';' || ct[n] == ' '))
            return 1;
    }
    return 0;
}

int pm_bundle_create_file(int root, const char *name, const char *prefix, pm_error *err)
{
    char f[sizeof err->field];
    entry_field_p(prefix, name, f, sizeof f);
    bool is_dir;
    const char *why = strlen(name) > PM_MAX_BUNDLE_NAME ? "name longer than " PM_STR(PM_MAX_BUNDLE_NAME) " bytes"
                                                        : check_name(name, &is_dir);
    if (!why && is_dir)
        why = "a directory name (ends in '/')";
    if (why) {
        pm_error_set(err, PM_ERR_INVALID, f, "%s refused: %s", f, why);
        return -1;
    }
    char tmp[PM_MAX_BUNDLE_NAME + 2];
    snprintf(tmp, sizeof tmp, "%s", name);
    const char *leaf;
    int dfd = walk_dirs(root, tmp, false, &leaf);
    if (dfd < 0) {
        pm_error_set(err, PM_ERR_INVALID, f, "%s refused: its directory cannot be created (%s; a file of that name?)", f,
                     strerror(errno));
        return -1;
    }
    int fd = openat(dfd, leaf, O_RDWR | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
    int oe = errno;
    close(dfd);
    if (fd < 0)
        pm_error_set(err, oe == EEXIST ? PM_ERR_INVALID : PM_ERR_IO, f, "%s refused: %s", f,
                     oe == EEXIST ? "duplicate name" : strerror(oe));
    return fd;
}

pm_status pm_bundle_check_refs(int fd, const char *name, const char *prefix, pm_error *err)
{
    if (!ends_with(name, ".obj") && !ends_with(name, ".mtl"))
        return PM_OK;
    char what[128] = "", f[sizeof err->field];
    long line = scan_refs(fd, ends_with(name, ".mtl"), what, sizeof what);
    if (line <= 0)
        return PM_OK;
    entry_field_p(prefix, name, f, sizeof f);
    return pm_error_set(err, PM_ERR_INVALID, f, "%s line %ld: %s leaves the bundle (paths must be relative, without \"..\")",
                        f, line, what);
}

pm_status pm_bundle_extract(const void *buf, size_t len, const char *dir, pm_error *err)
{
    pm_status st = PM_OK;
    int root = open(dir, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
    if (root < 0)
        return pm_error_set(err, PM_ERR_IO, "bundle", "cannot open the bundle directory: %s", strerror(errno));
    struct archive *a = archive_read_new();
    if (!a) {
        close(root);
        return pm_error_set(err, PM_ERR_NOMEM, NULL, "out of memory");
    }
    archive_read_support_format_tar(a);
    archive_read_support_format_zip(a);
    archive_read_support_filter_gzip(a);
    if (archive_read_open_memory(a, buf, len) != ARCHIVE_OK) {
        st = pm_error_set(err, PM_ERR_INVALID, "bundle", "the body is not a tar or zip archive: %s",
                          archive_error_string(a) ? archive_error_string(a) : "unknown format");
        archive_read_free(a);
        close(root);
        return st;
    }
    long long total = 0;
    int entries = 0;
    char name[PM_MAX_BUNDLE_NAME + 2] = "";
    for (;;) {
        struct archive_entry *e;
        int r = archive_read_next_header(a, &e);
        if (r == ARCHIVE_EOF)
            break;
        if (r != ARCHIVE_OK && r != ARCHIVE_WARN)
            FAIL(PM_ERR_INVALID, name[0] ? name : "", "the archive is damaged or truncated after entry %d: %s", entries,
                 archive_error_string(a) ? archive_error_string(a) : "read error");
        const char *raw = archive_entry_pathname(e);
        if (!raw)
            raw = "";
        snprintf(name, sizeof name, "%s", raw);
        if (++entries > PM_MAX_BUNDLE_ENTRIES)
            FAIL(PM_ERR_TOO_LARGE, name, "the bundle has more than %d entries", PM_MAX_BUNDLE_ENTRIES);
        if (strlen(raw) > PM_MAX_BUNDLE_NAME)
            FAIL(PM_ERR_INVALID, name, "bundle entry name longer than %d bytes", PM_MAX_BUNDLE_NAME);
        bool is_dir;
        const char *why = check_name(name, &is_dir);
        if (why)
            FAIL(PM_ERR_INVALID, name, "bundle entry refused: %s", why);
        if (archive_entry_hardlink(e))
            FAIL(PM_ERR_INVALID, name, "bundle entry refused: hard links are not allowed");
        mode_t type = archive_entry_filetype(e);
        if (type == AE_IFLNK || archive_entry_symlink(e))
            FAIL(PM_ERR_INVALID, name, "bundle entry refused: symbolic links are not allowed");
        if (type == AE_IFDIR || (is_dir && type == AE_IFREG && archive_entry_size(e) == 0)) {
            char tmp[sizeof name];
            snprintf(tmp, sizeof tmp, "%s%s", name, is_dir ? "" : "/");
            const char *leaf;
            int dfd = walk_dirs(root, tmp, true, &leaf);
            if (dfd < 0)
                FAIL(PM_ERR_INVALID, name, "bundle entry refused: cannot create the directory (%s)", strerror(errno));
            close(dfd);
            continue;
        }
        if (type != AE_IFREG || is_dir)
            FAIL(PM_ERR_INVALID, name, "bundle entry refused: only regular files and directories are allowed (%s)",
                 type == AE_IFCHR ? "character device" : type == AE_IFBLK ? "block device" : type == AE_IFIFO ? "FIFO"
                 : type == AE_IFSOCK ? "socket" : "unknown type");
        char tmp[sizeof name];
        snprintf(tmp, sizeof tmp, "%s", name);
        const char *leaf;
        int dfd = walk_dirs(root, tmp, false, &leaf);
        if (dfd < 0)
            FAIL(PM_ERR_INVALID, name, "bundle entry refused: its directory cannot be created (%s; a file of that name?)",
                 strerror(errno));
        int fd = openat(dfd, leaf, O_RDWR | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
        int oe = errno;
        close(dfd);
        if (fd < 0)
            FAIL(oe == EEXIST ? PM_ERR_INVALID : PM_ERR_IO, name, "bundle entry refused: %s",
                 oe == EEXIST ? "duplicate name" : strerror(oe));
        long long entry_bytes = 0;
        for (;;) {
            const void *p;
            size_t n;
            la_int64_t off;
            r = archive_read_data_block(a, &p, &n, &off);
            if (r == ARCHIVE_EOF)
                break;
            if (r != ARCHIVE_OK && r != ARCHIVE_WARN) {
                close(fd);
                FAIL(PM_ERR_INVALID, name, "bundle entry is damaged or truncated: %s",
                     archive_error_string(a) ? archive_error_string(a) : "read error");
            }
            total += (long long)n;
            entry_bytes += (long long)n;
            if (max_file_bytes && ((unsigned long long)entry_bytes > max_file_bytes ||
                                   (off > 0 && (unsigned long long)off + n > max_file_bytes))) {
                close(fd);
                FAIL(PM_ERR_TOO_LARGE, name, "bundle entry is larger than the per-file limit --max-asset-mb %llu",
                     max_file_bytes >> 20);
            }
            if (total > PM_MAX_BUNDLE_BYTES) {
                close(fd);
                FAIL(PM_ERR_TOO_LARGE, name, "the bundle extracts to more than %lld MB", PM_MAX_BUNDLE_BYTES >> 20);
            }
            if (total > PM_BUNDLE_RATIO_FREE && (unsigned long long)total > (unsigned long long)len * PM_MAX_BUNDLE_RATIO) {
                close(fd);
                FAIL(PM_ERR_TOO_LARGE, name,
                     "the bundle expands more than %dx (%lld bytes from %zu): refused as a decompression bomb",
                     PM_MAX_BUNDLE_RATIO, total, len);
            }
            /* sparse entries: holes count against the limit too */
            if (off < 0 || off > PM_MAX_BUNDLE_BYTES - (la_int64_t)n) {
                close(fd);
                FAIL(PM_ERR_TOO_LARGE, name, "bundle entry data lies past %lld MB", PM_MAX_BUNDLE_BYTES >> 20);
            }
            const char *q = p;
            if (pwrite(fd, q, n, (off_t)off) != (ssize_t)n) {
                int we = errno;
                close(fd);
                FAIL(PM_ERR_IO, name, "cannot write the bundle entry: %s", strerror(we));
            }
        }
        if (ends_with(name, ".obj") || ends_with(name, ".mtl")) {
            char what[128] = "";
            long line = scan_refs(fd, ends_with(name, ".mtl"), what, sizeof what);
            if (line > 0) {
                close(fd);
                FAIL(PM_ERR_INVALID, name, "line %ld: %s leaves the bundle (paths must be relative, without \"..\")", line,
                     what);
            }
        }
        close(fd);
    }
done:
    archive_read_free(a);
    close(root);
    return st;
}

static int rm_entry(const char *path, const struct stat *sb, int flag, struct FTW *ftw)
{
    (void)sb;
    (void)flag;
    (void)ftw;
    remove(path);
    return 0;
}

void pm_bundle_remove(const char *dir)
{
    if (dir && dir[0])
        nftw(dir, rm_entry, 16, FTW_DEPTH | FTW_PHYS);
}

int pm_bundle_clean_uploads(const char *uploads_dir)
{
    DIR *d = opendir(uploads_dir);
    if (!d)
        return 0;
    int n = 0;
    struct dirent *e;
    char p[PATH_MAX];
    while ((e = readdir(d))) {
        if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, ".."))
            continue;
        if ((size_t)snprintf(p, sizeof p, "%s/%s", uploads_dir, e->d_name) >= sizeof p)
            continue;
        nftw(p, rm_entry, 16, FTW_DEPTH | FTW_PHYS);
        n++;
    }
    closedir(d);
    return n;
}

/* Read a small JSON file of the bundle (no links: O_NOFOLLOW from the directory). */
static json_t *read_json(const char *dir, const char *file, bool required, pm_error *err)
{
    char path[PATH_MAX], f[64];
    snprintf(path, sizeof path, "%s/%s", dir, file);
    snprintf(f, sizeof f, "bundle:%s", file);
    int fd = open(path, O_RDONLY | O_NOFOLLOW | O_CLOEXEC);
    if (fd < 0) {
        if (required)
            pm_error_set(err, PM_ERR_INVALID, f, "the bundle has no %s at its top level (the scene document)", file);
        else
            pm_error_clear(err);
        return NULL;
    }
    FILE *fp = fdopen(fd, "r");
    json_error_t jerr;
    json_t *j = fp ? json_loadf(fp, JSON_REJECT_DUPLICATES, &jerr) : NULL;
    if (fp)
        fclose(fp);
    else
        close(fd);
    if (!j)
        pm_error_set(err, PM_ERR_INVALID, f, "%s is not valid JSON: %s (line %d, column %d)", file, jerr.text, jerr.line,
                     jerr.column);
    else if (!json_is_object(j)) {
        json_decref(j);
        j = NULL;
        pm_error_set(err, PM_ERR_INVALID, f, "%s must be a JSON object", file);
    }
    return j;
}

pm_status pm_bundle_request(const void *buf, size_t len, const char *uploads_dir, char *dir, size_t dir_len,
                            json_t **req, pm_error *err)
{
    if (req)
        *req = NULL;
    dir[0] = 0;
    if (mkdir(uploads_dir, 0755) != 0 && errno != EEXIST)
        return pm_error_set(err, PM_ERR_IO, NULL, "cannot create %s: %s", uploads_dir, strerror(errno));
    if ((size_t)snprintf(dir, dir_len, "%s/bundle-XXXXXX", uploads_dir) >= dir_len || !mkdtemp(dir)) {
        dir[0] = 0;
        return pm_error_set(err, PM_ERR_IO, NULL, "cannot create an upload directory in %s", uploads_dir);
    }
    if (!req)
        return PM_OK; /* only the directory (a JSON job with stored assets) */
    pm_status s = pm_bundle_extract(buf, len, dir, err);
    if (s != PM_OK)
        return s;
    return pm_bundle_compose(dir, req, err);
}

pm_status pm_bundle_compose(const char *dir, json_t **req, pm_error *err)
{
    *req = NULL;
    json_t *scene = read_json(dir, PM_BUNDLE_SCENE, true, err);
    if (!scene)
        return err->code;
    json_t *job = read_json(dir, PM_BUNDLE_JOB, false, err);
    if (!job && err->code != PM_OK) {
        json_decref(scene);
        return err->code;
    }
    if (!job)
        job = json_object();
    if (json_object_get(job, "scene") || json_object_get(job, "scene_name")) {
        json_decref(scene);
        json_decref(job);
        return pm_error_set(err, PM_ERR_INVALID, "bundle:" PM_BUNDLE_JOB,
                            "job.json holds the job settings (render, image, patch, outputs, ...); the scene is " PM_BUNDLE_SCENE);
    }
    json_object_set_new(job, "scene", scene);
    *req = job;
    return PM_OK;
}

pm_status pm_bundle_link(const char *dir, const char *name, const char *src, const char *field, pm_error *err)
{
    bool is_dir;
    const char *why = check_name(name, &is_dir);
    if (why || is_dir)
        return pm_error_set(err, PM_ERR_INVALID, field, "%s: bad file name: %s", field, why ? why : "a directory");
    int root = open(dir, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
    if (root < 0)
        return pm_error_set(err, PM_ERR_IO, field, "cannot open the bundle directory: %s", strerror(errno));
    char tmp[PM_MAX_BUNDLE_NAME + 2];
    snprintf(tmp, sizeof tmp, "%s", name);
    const char *leaf;
    int dfd = walk_dirs(root, tmp, false, &leaf);
    close(root);
    if (dfd < 0)
        return pm_error_set(err, PM_ERR_INVALID, field, "%s: its directory cannot be created (%s)", field, strerror(errno));
    int r = linkat(AT_FDCWD, src, dfd, leaf, 0);
    int e = errno;
    close(dfd);
    if (r != 0)
        return pm_error_set(err, e == EEXIST ? PM_ERR_INVALID : PM_ERR_IO, field, "%s: %s", field,
                            e == EEXIST ? "the bundle already has a file of that name" : strerror(e));
    return PM_OK;
}
