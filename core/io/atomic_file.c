/* atomic_file.c — replacing a file atomically and durably (pm_atomic_file.h): temporary name,
 * fsync, rename, directory fsync. */
#include "pm_atomic_file.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

pm_status pm_atomic_tmp_name(char *tmp, size_t size, const char *path, const char *ext, const char *field,
                             pm_error *err)
{
    static _Atomic unsigned counter;
    int n = snprintf(tmp, size, "%s.tmp.%d.%u%s", path, (int)getpid(), ++counter, ext ? ext : "");
    if (n < 0 || (size_t)n >= size)
        return pm_error_set(err, PM_ERR_INVALID, field, "path '%.200s...' is too long", path);
    return PM_OK;
}

static void fsync_dir_of(const char *path)
{
    char dir[PATH_MAX];
    snprintf(dir, sizeof dir, "%s", path);
    char *slash = strrchr(dir, '/');
    if (slash == dir)
        slash[1] = 0;
    else if (slash)
        *slash = 0;
    else
        snprintf(dir, sizeof dir, ".");
    int fd = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd >= 0) {
        fsync(fd);
        close(fd);
    }
}

pm_status pm_atomic_commit(const char *tmp, const char *path, const char *field, pm_error *err)
{
    int fd = open(tmp, O_RDONLY | O_CLOEXEC);
    if (fd < 0 || fsync(fd) != 0) {
        int e = errno;
        if (fd >= 0) close(fd);
        unlink(tmp);
        return pm_error_set(err, PM_ERR_IO, field, "flushing '%s': %s", tmp, strerror(e));
    }
    close(fd);
    if (rename(tmp, path) != 0) {
        int e = errno;
        unlink(tmp);
        return pm_error_set(err, PM_ERR_IO, field, "renaming '%s' to '%s': %s", tmp, path, strerror(e));
    }
    fsync_dir_of(path);
    return PM_OK;
}

pm_status pm_atomic_write(const char *path, const void *data, size_t len, const char *field, pm_error *err)
{
    char tmp[PATH_MAX];
    pm_status st = pm_atomic_tmp_name(tmp, sizeof tmp, path, NULL, field, err);
    if (st != PM_OK) return st;
    int fd = open(tmp, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) return pm_error_set(err, PM_ERR_IO, field, "cannot create %s: %s", tmp, strerror(errno));
    const char *p = data;
    size_t left = len;
    while (left > 0) {
        ssize_t w = write(fd, p, left);
        if (w < 0 && errno == EINTR) continue;
        if (w <= 0) {
            int e = w < 0 ? errno : EIO;
            close(fd);
            unlink(tmp);
            return pm_error_set(err, PM_ERR_IO, field, "cannot write %s: %s", tmp, strerror(e));
        }
        p += w;
        left -= (size_t)w;
    }
    if (close(fd) != 0) {
        int e = errno;
        unlink(tmp);
        return pm_error_set(err, PM_ERR_IO, field, "cannot write %s: %s", tmp, strerror(e));
    }
    return pm_atomic_commit(tmp, path, field, err);
}
