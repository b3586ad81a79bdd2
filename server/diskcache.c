/* diskcache.c — the photon-map cache on disk (see diskcache.h): content-addressed .pmaps files
 * in DATA_DIR/photon-maps/, atomic writes (fsutil.c), validating reads (core's
 * pm_photon_maps_read_file), LRU by file mtime within a byte budget; the shared mode of
 * --cache-dir (several daemons, one directory: unique temporary files, see diskcache.h). */
#include "diskcache.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <pthread.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "fsutil.h"
#include "log.h"
#include "photon/pm_photon_map_file.h"

static pthread_mutex_t mu = PTHREAD_MUTEX_INITIALIZER;
static char dir[PATH_MAX - 128];
static size_t budget;
static bool shared;
static pm_diskcache_stats stats;

/* A temporary file left this long in a shared directory is a crashed writer's, not a write in
 * progress on another node. */
#define STALE_TMP_S 3600

/* Keys are 64 hex digits, optionally "/env-blocked": nothing else names a file. */
static bool key_to_name(const char *key, char *name, size_t n)
{
    size_t len = strlen(key);
    if (len < 64 || len >= PM_MAPS_KEY_LEN) return false;
    for (size_t i = 0; i < 64; i++)
        if (!((key[i] >= '0' && key[i] <= '9') || (key[i] >= 'a' && key[i] <= 'f'))) return false;
    if (len > 64 && strcmp(key + 64, "/env-blocked") != 0) return false;
    return snprintf(name, n, "%.64s%s.pmaps", key, len > 64 ? "-env-blocked" : "") < (int)n;
}

bool pm_diskcache_path(const char *key, char *path, size_t n)
{
    char name[128];
    if (!dir[0] || !key_to_name(key, name, sizeof name)) return false;
    return snprintf(path, n, "%s/%s", dir, name) < (int)n;
}

typedef struct {
    char name[128];
    off_t size;
    struct timespec mtime;
} entry;

static int by_mtime(const void *a, const void *b)
{
    const entry *x = a, *y = b;
    if (x->mtime.tv_sec != y->mtime.tv_sec) return x->mtime.tv_sec < y->mtime.tv_sec ? -1 : 1;
    if (x->mtime.tv_nsec != y->mtime.tv_nsec) return x->mtime.tv_nsec < y->mtime.tv_nsec ? -1 : 1;
    return strcmp(x->name, y->name);
}

/* Scan the directory: sizes and use times; with clean, remove temporary files left by a crash.
 * Evict least recently used files until the total fits the budget. Caller holds mu. */
static void scan_and_evict(bool clean)
{
    DIR *d = opendir(dir);
    if (!d) return;
    entry *e = NULL;
    size_t n = 0, cap = 0;
    uint64_t total = 0;
    struct dirent *de;
    while ((de = readdir(d))) {
        const char *nm = de->d_name;
        size_t len = strlen(nm);
        char path[PATH_MAX];
        if (snprintf(path, sizeof path, "%s/%s", dir, nm) >= (int)sizeof path) continue;
        if (clean && strstr(nm, ".pmaps.tmp")) {
            struct stat tb;
            if (!shared || (stat(path, &tb) == 0 && time(NULL) - tb.st_mtime > STALE_TMP_S)) unlink(path);
            continue;
        }
        if (len < 7 || len >= sizeof e->name || strcmp(nm + len - 6, ".pmaps") != 0) continue;
        struct stat sb;
        if (stat(path, &sb) != 0 || !S_ISREG(sb.st_mode)) continue;
        if (n == cap) {
            size_t nc = cap ? 2 * cap : 64;
            entry *ne = realloc(e, nc * sizeof *e);
            if (!ne) break;
            e = ne;
            cap = nc;
        }
        snprintf(e[n].name, sizeof e[n].name, "%s", nm);
        e[n].size = sb.st_size;
        e[n].mtime = sb.st_mtim;
        total += (uint64_t)sb.st_size;
        n++;
    }
    closedir(d);
    if (n > 1) qsort(e, n, sizeof *e, by_mtime);
    size_t i = 0;
    while (total > budget && i < n) {
        char path[PATH_MAX];
        snprintf(path, sizeof path, "%s/%s", dir, e[i].name);
        if (unlink(path) == 0) {
            pm_log("photon-map disk cache: evicted %s (%lld bytes, least recently used)", e[i].name, (long long)e[i].size);
            stats.evictions++;
        }
        total -= (uint64_t)e[i].size;
        i++;
    }
    stats.bytes = total;
    stats.files = (int)(n - i);
    free(e);
}

pm_status pm_diskcache_init(const char *data_dir, const char *shared_dir, size_t budget_bytes, pm_error *err)
{
    pthread_mutex_lock(&mu);
    budget = budget_bytes;
    stats.budget = budget_bytes;
    dir[0] = 0;
    shared = shared_dir && *shared_dir;
    pm_status s = PM_OK;
    if (budget_bytes > 0) {
        if (shared ? snprintf(dir, sizeof dir, "%s", shared_dir) >= (int)sizeof dir
                   : snprintf(dir, sizeof dir, "%s/photon-maps", data_dir) >= (int)sizeof dir) {
            dir[0] = 0;
            s = pm_error_set(err, PM_ERR_INVALID, shared ? "cache-dir" : "data-dir", "directory path too long");
        } else if ((s = pm_mkdir_p(dir, err)) != PM_OK) {
            dir[0] = 0;
        } else {
            scan_and_evict(true);
        }
    }
    pthread_mutex_unlock(&mu);
    return s;
}

bool pm_diskcache_shared(void) { return shared; }

struct pm_photon_maps *pm_diskcache_load(const char *key, char *origin, size_t origin_len)
{
    char path[PATH_MAX];
    pthread_mutex_lock(&mu);
    if (!pm_diskcache_path(key, path, sizeof path)) {
        pthread_mutex_unlock(&mu);
        return NULL;
    }
    pm_error err;
    pm_error_clear(&err);
    struct pm_photon_maps *m = NULL;
    pm_maps_file_info info;
    struct stat before;
    bool had = stat(path, &before) == 0;
    pm_status s = pm_photon_maps_read_file(path, key, &m, &info, &err);
    if (s == PM_OK) {
        stats.hits++;
        /* the first decision line is "built by job ID" */
        const char *b = info.decisions && !strncmp(info.decisions, "built by ", 9) ? info.decisions + 9 : NULL;
        size_t bl = b ? strcspn(b, "\n") : 0;
        snprintf(origin, origin_len, "%.*s%sthe %s", (int)bl, b ? b : "", b ? ", from " : "",
                 shared ? "shared cache directory" : "disk cache");
        utimensat(AT_FDCWD, path, NULL, 0); /* used now: last out */
    } else if (s == PM_ERR_NOT_FOUND) {
        stats.misses++;
    } else {
        stats.misses++;
        stats.rejected++;
        /* shared: remove it only if it is still the file read, not one another node just renamed */
        struct stat now;
        bool same = !shared || (had && stat(path, &now) == 0 && now.st_ino == before.st_ino &&
                                now.st_dev == before.st_dev && now.st_mtim.tv_sec == before.st_mtim.tv_sec &&
                                now.st_mtim.tv_nsec == before.st_mtim.tv_nsec);
        pm_log("photon-map disk cache: rejected %s; %s, the maps are traced again", err.message,
               same ? "removed" : "replaced meanwhile (kept)");
        if (same) unlink(path);
    }
    pm_maps_file_info_free(&info);
    pthread_mutex_unlock(&mu);
    return m;
}

/* Shared mode: a temporary file no other writer (another host, the same pid) can have opened
 * (mkstemp, O_EXCL), fsync, rename over path, fsync of the directory. */
static pm_status write_shared(const char *path, const void *data, size_t len, pm_error *err)
{
    char tmp[PATH_MAX];
    if (snprintf(tmp, sizeof tmp, "%s.tmp.XXXXXX", path) >= (int)sizeof tmp)
        return pm_error_set(err, PM_ERR_IO, NULL, "path too long: %s", path);
    int fd = mkostemp(tmp, O_CLOEXEC);
    if (fd < 0) return pm_error_set(err, PM_ERR_IO, NULL, "cannot create %s: %s", tmp, strerror(errno));
    const char *p = data;
    size_t left = len;
    int e = 0;
    while (left > 0 && !e) {
        ssize_t w = write(fd, p, left);
        if (w < 0 && errno == EINTR) continue;
        if (w <= 0) e = w < 0 ? errno : EIO;
        else p += w, left -= (size_t)w;
    }
    if (!e && (fchmod(fd, 0644) != 0 || fsync(fd) != 0)) e = errno;
    if (close(fd) != 0 && !e) e = errno;
    if (!e && rename(tmp, path) != 0) e = errno;
    if (e) {
        unlink(tmp);
        return pm_error_set(err, PM_ERR_IO, NULL, "cannot write %s: %s", path, strerror(e));
    }
    int dfd = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dfd >= 0) {
        fsync(dfd);
        close(dfd);
    }
    return PM_OK;
}

/* Caller holds mu; path is the key's file. */
static pm_status put_bytes(const char *key, const char *path, const void *buf, size_t len, pm_error *err)
{
    if (len > budget) {
        pm_log("photon-map disk cache: maps of %s are %zu bytes, over the %zu-byte budget: not kept", key, len, budget);
        return PM_OK;
    }
    if (shared && access(path, F_OK) == 0) { /* another node wrote the key meanwhile: the same maps */
        utimensat(AT_FDCWD, path, NULL, 0);
        return PM_OK;
    }
    pm_status s = shared ? write_shared(path, buf, len, err) : pm_write_file_atomic(path, buf, len, err);
    if (s == PM_OK) {
        stats.writes++;
        scan_and_evict(false);
    }
    return s;
}

void pm_diskcache_store(const char *key, const struct pm_photon_maps *maps, const char *origin, const char *decisions)
{
    char path[PATH_MAX];
    pthread_mutex_lock(&mu);
    if (!maps || !pm_diskcache_path(key, path, sizeof path)) {
        pthread_mutex_unlock(&mu);
        return;
    }
    pm_error err;
    pm_error_clear(&err);
    size_t dl = (decisions ? strlen(decisions) : 0) + strlen(origin) + 16;
    char *dec = malloc(dl);
    void *buf = NULL;
    size_t len = 0;
    if (dec) snprintf(dec, dl, "built by %s\n%s", origin, decisions ? decisions : "");
    pm_status s = dec ? pm_photon_maps_encode(maps, key, dec, &buf, &len, &err)
                      : pm_error_set(&err, PM_ERR_NOMEM, NULL, "out of memory");
    free(dec);
    if (s == PM_OK) s = put_bytes(key, path, buf, len, &err);
    if (s != PM_OK) pm_log("photon-map disk cache: cannot keep the maps of %s: %s", key, err.message);
    free(buf);
    pthread_mutex_unlock(&mu);
}

void pm_diskcache_store_raw(const char *key, const void *buf, size_t len)
{
    char path[PATH_MAX];
    pthread_mutex_lock(&mu);
    if (buf && pm_diskcache_path(key, path, sizeof path)) {
        pm_error err;
        pm_error_clear(&err);
        if (put_bytes(key, path, buf, len, &err) != PM_OK)
            pm_log("photon-map disk cache: cannot keep the maps of %s: %s", key, err.message);
    }
    pthread_mutex_unlock(&mu);
}

void pm_diskcache_get_stats(pm_diskcache_stats *st)
{
    pthread_mutex_lock(&mu);
    *st = stats;
    pthread_mutex_unlock(&mu);
}
