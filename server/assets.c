/* assets.c — the content-addressed asset store (see assets.h): DATA_DIR/assets/HEX, written
 * atomically after the body's SHA-256 is checked, counted against --asset-quota-mb, linked into
 * job bundles, swept when no job links to them. */
#include "assets.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <pthread.h>
#include <nettle/sha2.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "bundle.h"
#include "config.h"
#include "fsutil.h"
#include "log.h"
#include "pm_limits.h"

static void assets_dir(char *buf, size_t n) { snprintf(buf, n, "%s/assets", pm_cfg.data_dir); }

bool pm_asset_parse_id(const char *id, char hex[65])
{
    if (strncmp(id, "sha256:", 7) != 0 || strlen(id) != 7 + 64)
        return false;
    for (int i = 0; i < 64; i++) {
        char c = id[7 + i];
        if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f')))
            return false;
        hex[i] = c;
    }
    hex[64] = 0;
    return true;
}

bool pm_asset_exists(const char *hex, uint64_t *size)
{
    char d[PATH_MAX], p[PATH_MAX + 80];
    assets_dir(d, sizeof d);
    snprintf(p, sizeof p, "%s/%s", d, hex);
    struct stat sb;
    if (lstat(p, &sb) != 0 || !S_ISREG(sb.st_mode))
        return false;
    if (size)
        *size = (uint64_t)sb.st_size;
    return true;
}

static uint64_t store_bytes(void)
{
    char d[PATH_MAX], p[PATH_MAX + 300];
    assets_dir(d, sizeof d);
    DIR *dir = opendir(d);
    uint64_t total = 0;
    struct dirent *e;
    while (dir && (e = readdir(dir))) {
        struct stat sb;
        snprintf(p, sizeof p, "%s/%s", d, e->d_name);
        if (e->d_name[0] != '.' && lstat(p, &sb) == 0 && S_ISREG(sb.st_mode))
            total += (uint64_t)sb.st_size;
    }
    if (dir)
        closedir(dir);
    return total;
}

pm_status pm_asset_put(const char *hex, const void *data, size_t len, bool *created, pm_error *err)
{
    *created = false;
    struct sha256_ctx c;
    uint8_t dg[SHA256_DIGEST_SIZE];
    sha256_init(&c);
    sha256_update(&c, len, data);
    sha256_digest(&c, sizeof dg, dg);
    char got[65];
    for (int i = 0; i < 32; i++)
        snprintf(got + 2 * i, 3, "%02x", dg[i]);
    if (strcmp(got, hex) != 0)
        return pm_error_set(err, PM_ERR_INVALID, "body", "the body's SHA-256 is %s, not the %s the URL names", got, hex);
    if (pm_asset_exists(hex, NULL))
        return PM_OK;
    static pthread_mutex_t mu = PTHREAD_MUTEX_INITIALIZER;
    pthread_mutex_lock(&mu); /* the quota check and the write, one upload at a time */
    pm_status s = PM_OK;
    uint64_t used = store_bytes();
    if (pm_cfg.asset_quota && used + len > pm_cfg.asset_quota) {
        s = pm_error_set(err, PM_ERR_TOO_LARGE, "quota",
                         "the data directory's asset store is full: %.1f MB used + %.1f MB > quota %.1f MB "
                         "(--asset-quota-mb); assets are freed when the jobs that use them are removed",
                         used / 1048576.0, len / 1048576.0, pm_cfg.asset_quota / 1048576.0);
    } else {
        char d[PATH_MAX], p[PATH_MAX + 80];
        assets_dir(d, sizeof d);
        s = pm_mkdir_p(d, err);
        snprintf(p, sizeof p, "%s/%s", d, hex);
        if (s == PM_OK)
            s = pm_write_file_atomic(p, data, len, err);
        if (s == PM_OK)
            *created = true;
    }
    pthread_mutex_unlock(&mu);
    return s;
}

pm_status pm_assets_link(const json_t *assets, const char *dir, pm_error *err)
{
    if (!json_is_object(assets))
        return pm_error_set(err, PM_ERR_INVALID, "assets", "assets must be an object of file name -> \"sha256:HEX\"");
    if (json_object_size(assets) > PM_MAX_BUNDLE_ENTRIES)
        return pm_error_set(err, PM_ERR_TOO_LARGE, "assets", "more than %d assets", PM_MAX_BUNDLE_ENTRIES);
    const char *name;
    json_t *v;
    json_object_foreach((json_t *)assets, name, v)
    {
        char field[sizeof err->field], hex[65];
        snprintf(field, sizeof field, "assets.%s", name);
        if (!json_is_string(v) || !pm_asset_parse_id(json_string_value(v), hex))
            return pm_error_set(err, PM_ERR_INVALID, field, "%s must be \"sha256:\" and 64 lower-case hex digits", field);
        if (!pm_asset_exists(hex, NULL))
            return pm_error_set(err, PM_ERR_INVALID, field, "%s: no stored asset sha256:%.12s... (PUT /v1/assets/sha256:HEX first)",
                                field, hex);
        char d[PATH_MAX], p[PATH_MAX + 80];
        assets_dir(d, sizeof d);
        snprintf(p, sizeof p, "%s/%s", d, hex);
        pm_status s = pm_bundle_link(dir, name, p, field, err);
        if (s != PM_OK)
            return s;
    }
    return PM_OK;
}

int pm_assets_sweep(void)
{
    char d[PATH_MAX], p[PATH_MAX + 300];
    assets_dir(d, sizeof d);
    DIR *dir = opendir(d);
    int n = 0;
    struct dirent *e;
    time_t now = time(NULL);
    while (dir && (e = readdir(dir))) {
        struct stat sb;
        snprintf(p, sizeof p, "%s/%s", d, e->d_name);
        if (e->d_name[0] == '.' || lstat(p, &sb) != 0 || !S_ISREG(sb.st_mode) || sb.st_nlink != 1)
            continue;
        if (now - sb.st_ctime < pm_cfg.asset_grace_s)
            continue;
        if (unlink(p) == 0) {
            n++;
            pm_log("assets: removed %s (no job uses it)", e->d_name);
        }
    }
    if (dir)
        closedir(dir);
    return n;
}
