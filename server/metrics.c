/* metrics.c — counters (atomics, updated by the scheduler and the HTTP layer) and gauges read
 * from the job store and photon cache at scrape time, in Prometheus text format 0.0.4. */
#include "metrics.h"

#include <stdarg.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cache.h"
#include "config.h"
#include "jobs.h"
#include "peers.h"

static atomic_llong render_us_total, photons_total, samples_total, jobs_finished;
static atomic_llong requests[6]; /* by status class 1xx..5xx (index 1..5) */

void pm_metrics_job_finished(double render_s, uint64_t photons_emitted, uint64_t samples)
{
    atomic_fetch_add(&render_us_total, (long long)(render_s * 1e6));
    atomic_fetch_add(&photons_total, (long long)photons_emitted);
    atomic_fetch_add(&samples_total, (long long)samples);
    atomic_fetch_add(&jobs_finished, 1);
}

void pm_metrics_request(unsigned http_status)
{
    unsigned c = http_status / 100;
    if (c >= 1 && c <= 5)
        atomic_fetch_add(&requests[c], 1);
}

double pm_metrics_avg_job_seconds(void)
{
    long long n = atomic_load(&jobs_finished);
    return n ? (double)atomic_load(&render_us_total) * 1e-6 / (double)n : 0;
}

typedef struct {
    char *buf;
    size_t len, cap;
} sbuf;

__attribute__((format(printf, 2, 3))) static void put(sbuf *b, const char *fmt, ...)
{
    va_list ap;
    for (;;) {
        va_start(ap, fmt);
        int n = vsnprintf(b->buf + b->len, b->cap - b->len, fmt, ap);
        va_end(ap);
        if (n < 0)
            return;
        if (b->len + (size_t)n < b->cap) {
            b->len += (size_t)n;
            return;
        }
        size_t cap = (b->cap + (size_t)n + 1) * 2;
        char *nb = realloc(b->buf, cap);
        if (!nb)
            return;
        b->buf = nb;
        b->cap = cap;
    }
}

char *pm_metrics_text(size_t *len)
{
    sbuf b = {malloc(4096), 0, 4096};
    if (!b.buf)
        return NULL;
    b.buf[0] = 0;
    long counts[PM_NREPORTED_STATES], qlen;
    pm_jobs_counts(counts, &qlen);
    pm_cache_stats cs;
    pm_cache_get_stats(&cs);

    put(&b, "# HELP photond_jobs Jobs known to the daemon by state.\n# TYPE photond_jobs gauge\n");
    for (int i = 0; i < PM_NREPORTED_STATES; i++)
        put(&b, "photond_jobs{state=\"%s\"} %ld\n", pm_reported_state_names[i], counts[i]);
    put(&b, "# HELP photond_queue_length Jobs waiting to run.\n# TYPE photond_queue_length gauge\n");
    put(&b, "photond_queue_length %ld\n", qlen);
    put(&b, "# HELP photond_queue_limit Queue length at which submissions get 429.\n"
            "# TYPE photond_queue_limit gauge\nphotond_queue_limit %d\n", pm_cfg.max_queue);
    put(&b, "# HELP photond_render_seconds_total Wall seconds spent in renders (photons + render).\n"
            "# TYPE photond_render_seconds_total counter\n");
    put(&b, "photond_render_seconds_total %.6f\n", (double)atomic_load(&render_us_total) * 1e-6);
    put(&b, "# HELP photond_jobs_finished_total Renders that ended (done, failed or cancelled).\n"
            "# TYPE photond_jobs_finished_total counter\n");
    put(&b, "photond_jobs_finished_total %lld\n", atomic_load(&jobs_finished));
    put(&b, "# HELP photond_photon_cache_hits_total Photon-map cache hits.\n"
            "# TYPE photond_photon_cache_hits_total counter\n");
    put(&b, "photond_photon_cache_hits_total %llu\n", (unsigned long long)cs.hits);
    put(&b, "# HELP photond_photon_cache_misses_total Photon-map cache misses.\n"
            "# TYPE photond_photon_cache_misses_total counter\n");
    put(&b, "photond_photon_cache_misses_total %llu\n", (unsigned long long)cs.misses);
    put(&b, "# HELP photond_photon_cache_evictions_total Photon-map cache evictions.\n"
            "# TYPE photond_photon_cache_evictions_total counter\n");
    put(&b, "photond_photon_cache_evictions_total %llu\n", (unsigned long long)cs.evictions);
    put(&b, "# HELP photond_photon_cache_bytes Bytes of photon maps held by the cache.\n"
            "# TYPE photond_photon_cache_bytes gauge\n");
    put(&b, "photond_photon_cache_bytes %zu\n", cs.bytes);
    put(&b, "# HELP photond_photon_cache_budget_bytes The cache's byte budget (--cache-mb).\n"
            "# TYPE photond_photon_cache_budget_bytes gauge\n");
    put(&b, "photond_photon_cache_budget_bytes %zu\n", cs.budget);
    put(&b, "# HELP photond_photon_cache_entries Photon map sets in the cache.\n"
            "# TYPE photond_photon_cache_entries gauge\n");
    put(&b, "photond_photon_cache_entries %d\n", cs.entries);
    put(&b, "# HELP photond_photons_traced_total Photons emitted by all renders.\n"
            "# TYPE photond_photons_traced_total counter\n");
    put(&b, "photond_photons_traced_total %lld\n", atomic_load(&photons_total));
    pm_peers_stats ps;
    pm_peers_get_stats(&ps);
    put(&b, "# HELP photond_peer_maps_total Photon-map requests to --peers: fetched (valid, used), not_found (404), "
            "rejected (failed validation), failed (connection, other HTTP status, over --peer-max-mb).\n"
            "# TYPE photond_peer_maps_total counter\n");
    put(&b, "photond_peer_maps_total{result=\"fetched\"} %llu\n", (unsigned long long)ps.fetched);
    put(&b, "photond_peer_maps_total{result=\"not_found\"} %llu\n", (unsigned long long)ps.not_found);
    put(&b, "photond_peer_maps_total{result=\"rejected\"} %llu\n", (unsigned long long)ps.rejected);
    put(&b, "photond_peer_maps_total{result=\"failed\"} %llu\n", (unsigned long long)ps.failed);
    put(&b, "# HELP photond_samples_total Camera samples taken by all renders.\n"
            "# TYPE photond_samples_total counter\n");
    put(&b, "photond_samples_total %lld\n", atomic_load(&samples_total));
    put(&b, "# HELP photond_http_requests_total HTTP requests answered, by status class.\n"
            "# TYPE photond_http_requests_total counter\n");
    for (int c = 1; c <= 5; c++)
        put(&b, "photond_http_requests_total{code=\"%dxx\"} %lld\n", c, atomic_load(&requests[c]));
    *len = b.len;
    return b.buf;
}
