/* http_client.c — the libcurl plumbing of the daemon commands: connection settings (--server,
 * $PHOTON_SERVER, bearer token from --token-file or $PHOTON_TOKEN_FILE), one request into
 * memory, one download into a file (atomically), and the display of the daemon's error
 * documents ({"error": {"code", "message", "field"}}) and of connection failures, naming the
 * URL tried. Owns the reply buffers it fills (pm_http_reply_free). */
#include <ctype.h>
#include <curl/curl.h>
#include <errno.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "cli.h"
#include "remote.h"

#define PM_DEFAULT_SERVER "http://127.0.0.1:8080"
/* Bodies read into memory (JSON documents, error bodies) are capped: the daemon's are a few KB,
 * a job list of 10000 summaries a few MB. */
#define PM_MAX_REPLY_BYTES (64u * 1024u * 1024u)
enum { CONNECT_TIMEOUT_S = 10 };

int pm_remote_option(pm_remote *r, int c, const char *arg)
{
    switch (c) {
    case PM_OPT_SERVER: r->server_opt = arg; return 1;
    case PM_OPT_TOKEN_FILE: r->token_file_opt = arg; return 1;
    case PM_OPT_JSON: r->json = 1; return 1;
    default: return 0;
    }
}

static int read_token(pm_remote *r, const char *file)
{
    FILE *f = fopen(file, "r");
    if (!f) {
        fprintf(stderr, "photon: --token-file %s: %s\n", file, strerror(errno));
        return PM_EXIT_USAGE;
    }
    char line[PM_TOKEN_LEN + 2];
    if (!fgets(line, sizeof line, f)) line[0] = '\0';
    fclose(f);
    size_t n = strcspn(line, "\r\n");
    line[n] = '\0';
    while (n > 0 && isspace((unsigned char)line[n - 1])) line[--n] = '\0';
    if (n == 0 || n >= PM_TOKEN_LEN) {
        fprintf(stderr, "photon: --token-file %s: the first line must hold the token (1 to %d characters)\n", file,
                PM_TOKEN_LEN - 1);
        return PM_EXIT_USAGE;
    }
    for (size_t i = 0; i < n; i++)
        if (!isgraph((unsigned char)line[i])) {
            fprintf(stderr, "photon: --token-file %s: the token contains a space or control character\n", file);
            return PM_EXIT_USAGE;
        }
    memcpy(r->token, line, n + 1);
    return PM_EXIT_OK;
}

int pm_remote_setup(pm_remote *r)
{
    static int curl_ready;
    if (!curl_ready) {
        if (curl_global_init(CURL_GLOBAL_DEFAULT) != CURLE_OK) {
            fprintf(stderr, "photon: cannot initialise libcurl\n");
            return PM_EXIT_FAILED;
        }
        curl_ready = 1;
    }
    const char *s = r->server_opt;
    const char *env = getenv("PHOTON_SERVER");
    if (!s && env && *env) s = env;
    if (!s) s = PM_DEFAULT_SERVER;
    size_t n = strlen(s);
    if (strncmp(s, "http://", 7) != 0 && strncmp(s, "https://", 8) != 0) {
        fprintf(stderr, "photon: --server: \"%s\" must start with http:// or https://\n", s);
        return PM_EXIT_USAGE;
    }
    while (n > 0 && s[n - 1] == '/') n--;
    if (n >= sizeof r->server) {
        fprintf(stderr, "photon: --server: the URL is too long\n");
        return PM_EXIT_USAGE;
    }
    memcpy(r->server, s, n);
    r->server[n] = '\0';

    const char *tf = r->token_file_opt;
    const char *tenv = getenv("PHOTON_TOKEN_FILE");
    if (!tf && tenv && *tenv) tf = tenv;
    r->token[0] = '\0';
    return tf ? read_token(r, tf) : PM_EXIT_OK;
}

void pm_http_reply_free(pm_http_reply *r)
{
    if (!r) return;
    free(r->body.data);
    memset(r, 0, sizeof *r);
}

static int buf_append(pm_buf *b, const char *p, size_t n)
{
    if (n > PM_MAX_REPLY_BYTES - b->len) return -1;
    if (b->len + n + 1 > b->cap) {
        size_t cap = b->cap ? b->cap : 4096;
        while (cap < b->len + n + 1) cap *= 2;
        char *d = realloc(b->data, cap);
        if (!d) return -1;
        b->data = d;
        b->cap = cap;
    }
    memcpy(b->data + b->len, p, n);
    b->len += n;
    b->data[b->len] = '\0';
    return 0;
}

static size_t write_mem(char *p, size_t size, size_t nmemb, void *ud)
{
    size_t n = size * nmemb;
    return buf_append(ud, p, n) == 0 ? n : 0;
}

/* A handle with the URL, token, timeouts and error buffer set. */
static CURL *make_handle(const pm_remote *r, const char *path, long timeout_s, char url[PM_URL_LEN + 512],
                         char errbuf[CURL_ERROR_SIZE], struct curl_slist **hdrs)
{
    snprintf(url, PM_URL_LEN + 512, "%s%s", r->server, path);
    CURL *c = curl_easy_init();
    if (!c) return NULL;
    errbuf[0] = '\0';
    curl_easy_setopt(c, CURLOPT_URL, url);
    curl_easy_setopt(c, CURLOPT_ERRORBUFFER, errbuf);
    curl_easy_setopt(c, CURLOPT_NOSIGNAL, 1L);
    curl_easy_setopt(c, CURLOPT_CONNECTTIMEOUT, (long)CONNECT_TIMEOUT_S);
    curl_easy_setopt(c, CURLOPT_TIMEOUT, timeout_s > 0 ? timeout_s : 0L);
    curl_easy_setopt(c, CURLOPT_USERAGENT, "photon-cli/0.1");
    *hdrs = NULL;
    if (r->token[0]) {
        char h[PM_TOKEN_LEN + 32];
        snprintf(h, sizeof h, "Authorization: Bearer %s", r->token);
        *hdrs = curl_slist_append(*hdrs, h);
    }
    if (r->route_key[0]) { /* deploy/nginx/ routes a farm's jobs on it */
        char h[PM_ROUTE_KEY_LEN + 32];
        snprintf(h, sizeof h, "X-Photon-Key: %s", r->route_key);
        *hdrs = curl_slist_append(*hdrs, h);
    }
    return c;
}

static void report_transport(const char *method, const char *url, CURLcode rc, const char *errbuf)
{
    fprintf(stderr, "photon: cannot reach photond at %s (%s): %s\n", url, method, errbuf[0] ? errbuf : curl_easy_strerror(rc));
    if (rc == CURLE_COULDNT_CONNECT || rc == CURLE_COULDNT_RESOLVE_HOST)
        fprintf(stderr, "photon: is the daemon running? (set --server or $PHOTON_SERVER)\n");
}

int pm_http_request(const pm_remote *r, const char *method, const char *path, const char *json_body,
                    long timeout_s, pm_http_reply *out)
{
    return pm_http_request_body(r, method, path, json_body ? "application/json" : NULL, json_body,
                                json_body ? strlen(json_body) : 0, timeout_s, out);
}

int pm_http_request_body(const pm_remote *r, const char *method, const char *path, const char *ctype,
                         const void *body, size_t len, long timeout_s, pm_http_reply *out)
{
    const char *json_body = body;
    memset(out, 0, sizeof *out);
    char url[PM_URL_LEN + 512], errbuf[CURL_ERROR_SIZE];
    struct curl_slist *hdrs = NULL;
    CURL *c = make_handle(r, path, timeout_s, url, errbuf, &hdrs);
    if (!c) {
        fprintf(stderr, "photon: cannot create a libcurl handle\n");
        return PM_EXIT_FAILED;
    }
    if (json_body) {
        char ct[128];
        snprintf(ct, sizeof ct, "Content-Type: %s", ctype ? ctype : "application/octet-stream");
        hdrs = curl_slist_append(hdrs, ct);
        curl_easy_setopt(c, CURLOPT_POSTFIELDSIZE_LARGE, (curl_off_t)len);
        curl_easy_setopt(c, CURLOPT_POSTFIELDS, json_body);
    }
    if (!strcmp(method, "HEAD"))
        curl_easy_setopt(c, CURLOPT_NOBODY, 1L);
    if (strcmp(method, "GET") != 0 && !(json_body && strcmp(method, "POST") == 0))
        curl_easy_setopt(c, CURLOPT_CUSTOMREQUEST, method);
    curl_easy_setopt(c, CURLOPT_HTTPHEADER, hdrs);
    curl_easy_setopt(c, CURLOPT_WRITEFUNCTION, write_mem);
    curl_easy_setopt(c, CURLOPT_WRITEDATA, &out->body);
    CURLcode rc = curl_easy_perform(c);
    int ret = PM_EXIT_OK;
    if (rc != CURLE_OK) {
        report_transport(method, url, rc, errbuf);
        pm_http_reply_free(out);
        ret = PM_EXIT_FAILED;
    } else {
        curl_easy_getinfo(c, CURLINFO_RESPONSE_CODE, &out->status);
    }
    curl_slist_free_all(hdrs);
    curl_easy_cleanup(c);
    return ret;
}

/* Download state: the body goes to the file while the status is 2xx, else into err. */
typedef struct {
    CURL *c;
    FILE *f;
    pm_buf err;
    int is_error; /* -1 unknown yet, 0 writing the file, 1 collecting an error body */
    int write_failed;
} download;

static size_t write_file(char *p, size_t size, size_t nmemb, void *ud)
{
    download *d = ud;
    size_t n = size * nmemb;
    if (d->is_error < 0) {
        long st = 0;
        curl_easy_getinfo(d->c, CURLINFO_RESPONSE_CODE, &st);
        d->is_error = !(st >= 200 && st < 300);
    }
    if (d->is_error) return buf_append(&d->err, p, n) == 0 ? n : 0;
    if (fwrite(p, 1, n, d->f) != n) {
        d->write_failed = 1;
        return 0;
    }
    return n;
}

int pm_http_download(const pm_remote *r, const char *path, const char *out_path, long timeout_s)
{
    /* the temporary file sits beside the target so rename() is atomic */
    char tmp[PATH_MAX];
    if (snprintf(tmp, sizeof tmp, "%s.part.XXXXXX", out_path) >= (int)sizeof tmp) {
        fprintf(stderr, "photon: %s: path too long\n", out_path);
        return PM_EXIT_USAGE;
    }
    int fd = mkstemp(tmp);
    if (fd < 0) {
        fprintf(stderr, "photon: cannot write %s: %s\n", out_path, strerror(errno));
        return PM_EXIT_FAILED;
    }
    /* mkstemp creates 0600; give the result the permissions a plain fopen() would */
    mode_t um = umask(0);
    umask(um);
    fchmod(fd, 0666 & ~um);
    download d;
    memset(&d, 0, sizeof d);
    d.is_error = -1;
    d.f = fdopen(fd, "wb");
    if (!d.f) {
        close(fd);
        unlink(tmp);
        fprintf(stderr, "photon: cannot write %s: %s\n", out_path, strerror(errno));
        return PM_EXIT_FAILED;
    }
    char url[PM_URL_LEN + 512], errbuf[CURL_ERROR_SIZE];
    struct curl_slist *hdrs = NULL;
    d.c = make_handle(r, path, timeout_s, url, errbuf, &hdrs);
    int ret = PM_EXIT_OK;
    if (!d.c) {
        fprintf(stderr, "photon: cannot create a libcurl handle\n");
        ret = PM_EXIT_FAILED;
        goto out;
    }
    curl_easy_setopt(d.c, CURLOPT_HTTPHEADER, hdrs);
    curl_easy_setopt(d.c, CURLOPT_WRITEFUNCTION, write_file);
    curl_easy_setopt(d.c, CURLOPT_WRITEDATA, &d);
    CURLcode rc = curl_easy_perform(d.c);
    long status = 0;
    curl_easy_getinfo(d.c, CURLINFO_RESPONSE_CODE, &status);
    if (d.write_failed) {
        fprintf(stderr, "photon: writing %s failed: %s\n", out_path, strerror(errno));
        ret = PM_EXIT_FAILED;
    } else if (rc != CURLE_OK && !(d.is_error == 1 && status)) {
        report_transport("GET", url, rc, errbuf);
        ret = PM_EXIT_FAILED;
    } else if (!(status >= 200 && status < 300)) {
        pm_http_reply rep = {status, d.err};
        ret = pm_http_report(r, "GET", path, &rep);
    }
out:
    if (fclose(d.f) != 0 && ret == PM_EXIT_OK) {
        fprintf(stderr, "photon: writing %s failed: %s\n", out_path, strerror(errno));
        ret = PM_EXIT_FAILED;
    }
    if (ret == PM_EXIT_OK && rename(tmp, out_path) != 0) {
        fprintf(stderr, "photon: cannot write %s: %s\n", out_path, strerror(errno));
        ret = PM_EXIT_FAILED;
    }
    if (ret != PM_EXIT_OK) unlink(tmp);
    free(d.err.data);
    curl_slist_free_all(hdrs);
    if (d.c) curl_easy_cleanup(d.c);
    return ret;
}

int pm_http_report(const pm_remote *r, const char *method, const char *path, const pm_http_reply *rep)
{
    json_t *root = rep->body.data ? json_loadb(rep->body.data, rep->body.len, 0, NULL) : NULL;
    json_t *e = json_is_object(root) ? json_object_get(root, "error") : NULL;
    const char *code = json_string_value(json_object_get(e, "code"));
    const char *msg = json_string_value(json_object_get(e, "message"));
    const char *field = json_string_value(json_object_get(e, "field"));
    if (msg) {
        fprintf(stderr, "photon: %s %s%s: %ld %s: ", method, r->server, path, rep->status, code ? code : "error");
        /* the daemon's messages often start with the field already ("render.spp: must be ...") */
        if (field && field[0] && strncmp(msg, field, strlen(field)) != 0) fprintf(stderr, "%s: ", field);
        fprintf(stderr, "%s\n", msg);
    } else {
        fprintf(stderr, "photon: %s %s%s: HTTP status %ld", method, r->server, path, rep->status);
        if (rep->body.data && rep->body.len) fprintf(stderr, ": %.200s", rep->body.data);
        fputc('\n', stderr);
    }
    json_decref(root);
    return pm_cli_exit_code_http(rep->status);
}

void pm_http_print_body(const pm_http_reply *rep)
{
    if (!rep->body.data) return;
    fwrite(rep->body.data, 1, rep->body.len, stdout);
    if (rep->body.len && rep->body.data[rep->body.len - 1] != '\n') fputc('\n', stdout);
    fflush(stdout);
}

int pm_http_get_print(const pm_remote *r, const char *path)
{
    pm_http_reply rep;
    int rc = pm_http_request(r, "GET", path, NULL, 60, &rep);
    if (rc) return rc;
    if (rep.status >= 200 && rep.status < 300) pm_http_print_body(&rep);
    else rc = pm_http_report(r, "GET", path, &rep);
    pm_http_reply_free(&rep);
    return rc;
}

json_t *pm_http_json(const pm_http_reply *rep, const char *what)
{
    json_error_t jerr;
    json_t *root = rep->body.data ? json_loadb(rep->body.data, rep->body.len, 0, &jerr) : NULL;
    if (!json_is_object(root)) {
        fprintf(stderr, "photon: %s: the daemon's answer is not a JSON object\n", what);
        json_decref(root);
        return NULL;
    }
    return root;
}

int pm_job_id_ok(const char *id)
{
    size_t n = strlen(id);
    if (n == 0 || n > 128) return 0;
    for (size_t i = 0; i < n; i++)
        if (!isalnum((unsigned char)id[i]) && id[i] != '-' && id[i] != '_') return 0;
    return 1;
}
