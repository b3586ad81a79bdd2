/* static.c — serves the dashboard's files from the web directory: path checks (no traversal, no
 * hidden files), content types by extension, validators (ETag from size and mtime, 304) and
 * headers (Cache-Control no-cache: the files are not fingerprinted, so browsers revalidate; a
 * Content-Security-Policy that allows only our own scripts, styles and images). Owns the chosen
 * directory, fixed before the HTTP threads start. */
#include "static.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <stdbool.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "config.h"
#include "log.h"

enum { PM_STATIC_PATH_MAX = 256, PM_STATIC_DEPTH_MAX = 8 };

static char web_dir[PM_DIR_LEN];
static bool web_given, web_ok;

void pm_static_set_dir(const char *dir)
{
    snprintf(web_dir, sizeof web_dir, "%s", dir ? dir : "");
    size_t n = strlen(web_dir);
    while (n > 1 && web_dir[n - 1] == '/')
        web_dir[--n] = 0;
    web_given = web_dir[0] != 0;
}

static bool has_index(const char *dir)
{
    char p[PATH_MAX];
    struct stat sb;
    if (snprintf(p, sizeof p, "%s/index.html", dir) >= (int)sizeof p)
        return false;
    return stat(p, &sb) == 0 && S_ISREG(sb.st_mode);
}

void pm_static_init(void)
{
    if (web_given) {
        web_ok = has_index(web_dir);
        if (web_ok)
            pm_log("web dashboard: %s", web_dir);
        else
            pm_log("web dashboard: --web-dir %s has no index.html; GET / answers 404", web_dir);
        return;
    }
    char exe[PATH_MAX];
    ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
    char cand[3][PM_DIR_LEN];
    int nc = 0;
    if (n > 0) {
        exe[n] = 0;
        char *slash = strrchr(exe, '/');
        if (slash) {
            *slash = 0;
            if (strlen(exe) + 32 < sizeof cand[0]) {
                snprintf(cand[nc++], sizeof cand[0], "%s/../share/photond/web", exe);
                snprintf(cand[nc++], sizeof cand[0], "%s/../web", exe);
            }
        }
    }
    snprintf(cand[nc++], sizeof cand[0], "web");
    for (int i = 0; i < nc; i++)
        if (has_index(cand[i])) {
            char real[PATH_MAX];
            const char *d = realpath(cand[i], real) && strlen(real) < sizeof web_dir ? real : cand[i];
            memcpy(web_dir, d, strlen(d) + 1);
            web_ok = true;
            pm_log("web dashboard: %s", web_dir);
            return;
        }
    pm_log("web dashboard: no web directory found (give --web-dir DIR); GET / answers 404");
}

/* "/a/b.js" -> "a/b.js" when every segment is [A-Za-z0-9._-]+ and does not start with '.'. */
static bool safe_path(const char *path, char *rel, size_t n)
{
    if (path[0] != '/')
        return false;
    if (!strcmp(path, "/")) {
        snprintf(rel, n, "index.html");
        return true;
    }
    size_t len = strlen(path + 1);
    if (len == 0 || len >= n || len >= PM_STATIC_PATH_MAX)
        return false;
    int depth = 0;
    bool seg_start = true;
    for (const char *p = path + 1; *p; p++) {
        char ch = *p;
        if (ch == '/') {
            if (seg_start || ++depth >= PM_STATIC_DEPTH_MAX)
                return false; /* empty segment */
            seg_start = true;
            continue;
        }
        bool ok = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') || ch == '.' ||
                  ch == '_' || ch == '-';
        if (!ok || (seg_start && ch == '.'))
            return false;
        seg_start = false;
    }
    if (seg_start)
        return false; /* trailing slash: no directory listings */
    memcpy(rel, path + 1, len + 1);
    return true;
}

static const struct {
    const char *ext, *type;
} types[] = {
    {".html", "text/html; charset=utf-8"},  {".js", "text/javascript; charset=utf-8"},
    {".mjs", "text/javascript; charset=utf-8"}, {".css", "text/css; charset=utf-8"},
    {".json", "application/json"},          {".map", "application/json"},
    {".svg", "image/svg+xml"},              {".png", "image/png"},
    {".ico", "image/x-icon"},               {".txt", "text/plain; charset=utf-8"},
    {".woff2", "font/woff2"},
};

static const char *content_type(const char *rel)
{
    const char *dot = strrchr(rel, '.');
    for (size_t i = 0; dot && i < sizeof types / sizeof types[0]; i++)
        if (!strcmp(dot, types[i].ext))
            return types[i].type;
    return "application/octet-stream";
}

static bool etag_matches(const char *inm, const char *etag)
{
    if (!inm)
        return false;
    if (!strcmp(inm, "*"))
        return true;
    /* a list of (possibly weak) tags: "a", W/"b" */
    size_t el = strlen(etag);
    for (const char *p = inm; (p = strstr(p, etag)); p += el)
        if ((p == inm || p[-1] == ' ' || p[-1] == ',' || p[-1] == '/') &&
            (p[el] == 0 || p[el] == ',' || p[el] == ' '))
            return true;
    return false;
}

static void common_headers(struct MHD_Response *r, const char *etag)
{
    MHD_add_response_header(r, MHD_HTTP_HEADER_CACHE_CONTROL, "no-cache");
    MHD_add_response_header(r, MHD_HTTP_HEADER_ETAG, etag);
    MHD_add_response_header(r, "X-Content-Type-Options", "nosniff");
    MHD_add_response_header(r, "Referrer-Policy", "no-referrer");
    MHD_add_response_header(r, "Content-Security-Policy",
                            "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' blob: data:; "
                            "connect-src 'self'; form-action 'none'; frame-ancestors 'none'; base-uri 'none'");
}

pm_reply pm_static_reply(struct MHD_Connection *c, const char *path, const char *method)
{
    char rel[PM_STATIC_PATH_MAX + 16], full[PATH_MAX];
    if (!safe_path(path, rel, sizeof rel))
        return pm_reply_error(404, "not_found", NULL, "no such path: %.200s", path);
    if (!web_ok)
        return pm_reply_error(404, "not_found", NULL,
                              "no such path: %.200s (this photond serves no web dashboard: start it with --web-dir DIR)",
                              path);
    if (snprintf(full, sizeof full, "%s/%s", web_dir, rel) >= (int)sizeof full)
        return pm_reply_error(404, "not_found", NULL, "no such path: %.200s", path);
    int fd = open(full, O_RDONLY | O_CLOEXEC); /* symlinks the operator put there are followed */
    struct stat sb;
    if (fd < 0 || fstat(fd, &sb) != 0 || !S_ISREG(sb.st_mode)) {
        int e = errno;
        if (fd >= 0)
            close(fd);
        if (fd >= 0 || e == ENOENT || e == ENOTDIR || e == ELOOP || e == EACCES || e == ENAMETOOLONG)
            return pm_reply_error(404, "not_found", NULL, "no such path: %.200s", path);
        return pm_reply_error(500, "io", NULL, "cannot open %.200s: %s", path, strerror(e));
    }
    if (strcmp(method, "GET") != 0 && strcmp(method, "HEAD") != 0) {
        close(fd);
        return pm_reply_method_not_allowed(method, "GET, HEAD");
    }
    char etag[64];
    snprintf(etag, sizeof etag, "\"%llx-%llx\"", (unsigned long long)sb.st_size,
             (unsigned long long)sb.st_mtim.tv_sec * 1000000000ULL + (unsigned long long)sb.st_mtim.tv_nsec);
    pm_reply rp = {NULL, 200};
    if (etag_matches(MHD_lookup_connection_value(c, MHD_HEADER_KIND, MHD_HTTP_HEADER_IF_NONE_MATCH), etag)) {
        close(fd);
        rp.status = 304;
        rp.r = MHD_create_response_from_buffer(0, NULL, MHD_RESPMEM_PERSISTENT);
    } else {
        rp.r = MHD_create_response_from_fd((uint64_t)sb.st_size, fd);
        if (!rp.r) {
            close(fd);
            return rp;
        }
        MHD_add_response_header(rp.r, MHD_HTTP_HEADER_CONTENT_TYPE, content_type(rel));
    }
    if (rp.r)
        common_headers(rp.r, etag);
    return rp;
}
