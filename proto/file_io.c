/* file_io.c — reading scene files and resolving the files a scene names (meshes) safely: a
 * scene may only reach files inside its own directory (no absolute paths, no "..", no symlinks
 * that lead out). */
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "pm_proto.h"

pm_status pm_read_file(const char *path, char **text, size_t *len, size_t max_len, pm_error *err)
{
    *text = NULL;
    if (len) *len = 0;
    int fd = open(path, O_RDONLY | O_CLOEXEC);
    if (fd < 0)
        return pm_error_set(err, errno == ENOENT ? PM_ERR_NOT_FOUND : PM_ERR_IO, "", "cannot open \"%s\": %s", path,
                            strerror(errno));
    struct stat sb;
    if (fstat(fd, &sb) != 0 || !S_ISREG(sb.st_mode)) {
        close(fd);
        return pm_error_set(err, PM_ERR_IO, "", "\"%s\" is not a regular file", path);
    }
    if ((unsigned long long)sb.st_size > max_len) {
        close(fd);
        return pm_error_set(err, PM_ERR_TOO_LARGE, "", "\"%s\" is %lld bytes, more than the limit of %zu", path,
                            (long long)sb.st_size, max_len);
    }
    size_t n = (size_t)sb.st_size;
    char *buf = malloc(n + 1);
    if (!buf) {
        close(fd);
        return pm_error_set(err, PM_ERR_NOMEM, "", "out of memory reading \"%s\"", path);
    }
    size_t got = 0;
    while (got < n) {
        ssize_t r = read(fd, buf + got, n - got);
        if (r < 0 && errno == EINTR) continue;
        if (r <= 0) break;
        got += (size_t)r;
    }
    close(fd);
    if (got != n) {
        free(buf);
        return pm_error_set(err, PM_ERR_IO, "", "short read on \"%s\"", path);
    }
    buf[n] = '\0';
    *text = buf;
    if (len) *len = n;
    return PM_OK;
}

/* True if some '/'-separated component of p is "..". */
static int has_dotdot(const char *p)
{
    while (*p) {
        size_t k = strcspn(p, "/");
        if (k == 2 && p[0] == '.' && p[1] == '.') return 1;
        p += k;
        while (*p == '/') p++;
    }
    return 0;
}

pm_status pm_proto_resolve_path(const char *base_dir, const char *rel, char *out, size_t out_len, const char *field,
                                pm_error *err)
{
    if (!base_dir)
        return pm_error_set(err, PM_ERR_INVALID, field, "%s: files are not allowed here (the scene has no directory)",
                            field);
    if (!rel[0]) return pm_error_set(err, PM_ERR_INVALID, field, "%s: must not be empty", field);
    if (rel[0] == '/')
        return pm_error_set(err, PM_ERR_INVALID, field, "%s: must be a relative path, not absolute (\"%.100s\")", field,
                            rel);
    if (has_dotdot(rel))
        return pm_error_set(err, PM_ERR_INVALID, field, "%s: must not contain \"..\" (\"%.100s\")", field, rel);

    char base_real[PATH_MAX], joined[2 * PATH_MAX + 2], real[PATH_MAX];
    if (!realpath(base_dir, base_real))
        return pm_error_set(err, PM_ERR_IO, field, "%s: the scene directory cannot be resolved: %s", field,
                            strerror(errno));
    snprintf(joined, sizeof joined, "%s/%s", base_real, rel);
    if (!realpath(joined, real)) {
        int e = errno;
        return pm_error_set(err, e == ENOENT || e == ENOTDIR ? PM_ERR_NOT_FOUND : PM_ERR_IO, field,
                            "%s: file \"%.100s\" not found (%s)", field, rel, strerror(e));
    }
    /* Inside base: equal prefix followed by '/' (base "/" is a prefix of everything). */
    size_t bl = strlen(base_real);
    int inside = strncmp(real, base_real, bl) == 0 && (real[bl] == '/' || (bl == 1 && base_real[0] == '/'));
    if (!inside)
        return pm_error_set(err, PM_ERR_INVALID, field,
                            "%s: \"%.100s\" resolves outside the scene directory (symbolic link?)", field, rel);
    struct stat sb;
    if (stat(real, &sb) != 0 || !S_ISREG(sb.st_mode))
        return pm_error_set(err, PM_ERR_INVALID, field, "%s: \"%.100s\" is not a regular file", field, rel);
    if (strlen(real) + 1 > out_len)
        return pm_error_set(err, PM_ERR_INVALID, field, "%s: resolved path too long", field);
    memcpy(out, real, strlen(real) + 1);
    return PM_OK;
}
