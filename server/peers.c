/* peers.c — photon maps fetched from other farm nodes (see peers.h): libcurl GET with the
 * daemon's bearer token and a size limit, then core's validating decoder with the expected key. */
#include "peers.h"

#include <curl/curl.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "config.h"
#include "log.h"
#include "photon/pm_photon_map_file.h"

static char peers[PM_PEERS_MAX][PM_PEER_URL_LEN];
static int npeers;
static size_t limit;
static atomic_ullong n_fetched, n_not_found, n_rejected, n_failed; /* the scheduler counts, /metrics reads */

pm_status pm_peers_init(const char *list, size_t max_bytes, pm_error *err)
{
    npeers = 0;
    limit = max_bytes;
    if (!list || !*list) return PM_OK;
    const char *p = list;
    while (*p) {
        size_t n = strcspn(p, ",");
        if (n == 0) return pm_error_set(err, PM_ERR_INVALID, "peers", "--peers: empty URL in \"%s\"", list);
        if (npeers == PM_PEERS_MAX)
            return pm_error_set(err, PM_ERR_INVALID, "peers", "--peers: at most %d peers", PM_PEERS_MAX);
        if (n >= PM_PEER_URL_LEN - 1)
            return pm_error_set(err, PM_ERR_INVALID, "peers", "--peers: URL longer than %d characters", PM_PEER_URL_LEN - 2);
        char *u = peers[npeers];
        memcpy(u, p, n);
        u[n] = 0;
        while (n > 0 && u[n - 1] == '/') u[--n] = 0;
        size_t scheme = !strncmp(u, "http://", 7) ? 7 : !strncmp(u, "https://", 8) ? 8 : 0;
        if (!scheme || strlen(u) <= scheme || u[scheme] == '/' || strpbrk(u, " \t\r\n?#"))
            return pm_error_set(err, PM_ERR_INVALID, "peers", "--peers: \"%s\" is not an http:// or https:// base URL", u);
        npeers++;
        p += strcspn(p, ",");
        if (*p == ',') p++;
        if (!*p && p[-1] == ',') return pm_error_set(err, PM_ERR_INVALID, "peers", "--peers: empty URL in \"%s\"", list);
    }
    return PM_OK;
}

bool pm_peers_enabled(void) { return npeers > 0; }

typedef struct {
    char *data;
    size_t len, cap;
    bool too_big;
} body_buf;

static size_t on_data(char *ptr, size_t size, size_t nmemb, void *ud)
{
    body_buf *b = ud;
    size_t n = size * nmemb;
    if (n > limit - b->len) { /* over the limit: abort the transfer */
        b->too_big = true;
        return 0;
    }
    if (b->len + n > b->cap) {
        size_t nc = b->cap ? b->cap : 1 << 16;
        while (nc < b->len + n) nc = nc > limit / 2 ? limit : 2 * nc;
        char *d = realloc(b->data, nc);
        if (!d) return 0;
        b->data = d;
        b->cap = nc;
    }
    memcpy(b->data + b->len, ptr, n);
    b->len += n;
    return n;
}

/* GET one peer; 0: got 200 and a body, 1: 404, -1: any other failure (logged). */
static int get(const char *url, body_buf *b)
{
    CURL *h = curl_easy_init();
    if (!h) return -1;
    struct curl_slist *hdr = NULL;
    char auth[PM_TOKEN_LEN + 32];
    if (pm_cfg.token[0]) {
        snprintf(auth, sizeof auth, "Authorization: Bearer %s", pm_cfg.token);
        hdr = curl_slist_append(hdr, auth);
    }
    char errbuf[CURL_ERROR_SIZE] = "";
    curl_easy_setopt(h, CURLOPT_URL, url);
    curl_easy_setopt(h, CURLOPT_HTTPHEADER, hdr);
    curl_easy_setopt(h, CURLOPT_WRITEFUNCTION, on_data);
    curl_easy_setopt(h, CURLOPT_WRITEDATA, b);
    curl_easy_setopt(h, CURLOPT_ERRORBUFFER, errbuf);
    curl_easy_setopt(h, CURLOPT_NOSIGNAL, 1L);
    curl_easy_setopt(h, CURLOPT_CONNECTTIMEOUT_MS, 2000L);
    curl_easy_setopt(h, CURLOPT_TIMEOUT_MS, 60000L);
    curl_easy_setopt(h, CURLOPT_MAXFILESIZE_LARGE, (curl_off_t)limit);
    curl_easy_setopt(h, CURLOPT_FOLLOWLOCATION, 0L); /* the token goes to the peers named, nowhere else */
    curl_easy_setopt(h, CURLOPT_PROTOCOLS_STR, "http,https");
    curl_easy_setopt(h, CURLOPT_USERAGENT, "photond/" PM_DAEMON_VERSION);
    CURLcode rc = curl_easy_perform(h);
    long code = 0;
    curl_easy_getinfo(h, CURLINFO_RESPONSE_CODE, &code);
    curl_slist_free_all(hdr);
    curl_easy_cleanup(h);
    if (b->too_big || rc == CURLE_FILESIZE_EXCEEDED) {
        pm_log("photon maps from peer %s: larger than --peer-max-mb (%zu MB): not taken", url, limit >> 20);
        return -1;
    }
    if (rc != CURLE_OK) {
        pm_log("photon maps from peer %s: %s", url, errbuf[0] ? errbuf : curl_easy_strerror(rc));
        return -1;
    }
    if (code == 404) return 1;
    if (code != 200) {
        pm_log("photon maps from peer %s: HTTP %ld", url, code);
        return -1;
    }
    return 0;
}

struct pm_photon_maps *pm_peers_fetch(const char *key, char *origin, size_t origin_len, void **raw, size_t *raw_len)
{
    *raw = NULL;
    *raw_len = 0;
    if (!npeers || limit == 0) return NULL;
    /* the key as a path segment: 64 hex digits, "/env-blocked" written "-env-blocked" */
    char seg[PM_MAPS_KEY_LEN];
    size_t kl = strlen(key);
    if (kl < 64 || kl >= sizeof seg) return NULL;
    for (size_t i = 0; i < 64; i++)
        if (!((key[i] >= '0' && key[i] <= '9') || (key[i] >= 'a' && key[i] <= 'f'))) return NULL;
    if (kl > 64 && strcmp(key + 64, "/env-blocked")) return NULL;
    snprintf(seg, sizeof seg, "%.64s%s", key, kl > 64 ? "-env-blocked" : "");
    for (int i = 0; i < npeers; i++) {
        char url[PM_PEER_URL_LEN + 128];
        snprintf(url, sizeof url, "%s/v1/maps/%s", peers[i], seg);
        body_buf b = {0};
        int r = get(url, &b);
        if (r != 0) {
            if (r == 1) atomic_fetch_add(&n_not_found, 1);
            else atomic_fetch_add(&n_failed, 1);
            free(b.data);
            continue;
        }
        pm_error err;
        pm_error_clear(&err);
        pm_maps_file_info info;
        memset(&info, 0, sizeof info);
        struct pm_photon_maps *m = NULL;
        if (pm_photon_maps_decode(b.data, b.len, key, &m, &info, &err) != PM_OK) {
            atomic_fetch_add(&n_rejected, 1);
            pm_log("photon maps from peer %s rejected (%zu bytes): %s", peers[i], b.len, err.message);
            pm_maps_file_info_free(&info);
            free(b.data);
            continue;
        }
        atomic_fetch_add(&n_fetched, 1);
        const char *by = info.decisions && !strncmp(info.decisions, "built by ", 9) ? info.decisions + 9 : NULL;
        size_t bl = by ? strcspn(by, "\n") : 0;
        snprintf(origin, origin_len, "%.*s%speer %s", (int)bl, by ? by : "", by ? ", from " : "", peers[i]);
        pm_log("photon maps of %s from peer %s (%zu bytes, validated)", key, peers[i], b.len);
        pm_maps_file_info_free(&info);
        *raw = b.data;
        *raw_len = b.len;
        return m;
    }
    return NULL;
}

void pm_peers_get_stats(pm_peers_stats *st)
{
    st->fetched = atomic_load(&n_fetched);
    st->not_found = atomic_load(&n_not_found);
    st->rejected = atomic_load(&n_rejected);
    st->failed = atomic_load(&n_failed);
}

void pm_peers_shutdown(void) { npeers = 0; }
