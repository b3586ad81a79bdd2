/* main.c — photond: options, start-up (job store recovery, bundled scenes, cache, scheduler,
 * HTTP) and the signal-driven shutdown: SIGTERM/SIGINT stop accepting, cancel the running render
 * (it is re-queued on disk), persist state and exit 0. */
#include <curl/curl.h>
#include <errno.h>
#include <math.h>
#include <getopt.h>
#include <limits.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "auth.h"
#include "cache.h"
#include "diskcache.h"
#include "bundle.h"
#include "catalog.h"
#include "config.h"
#include "http.h"
#include "jobs.h"
#include "log.h"
#include "pm_limits.h"
#include "peers.h"
#include "pm_render.h"
#include "scheduler.h"
#include "static.h"

pm_daemon_config pm_cfg;

static void usage(FILE *f)
{
    fprintf(f,
            "usage: photond [options]\n"
            "  --listen ADDR            address to bind (default 127.0.0.1; loopback unless told otherwise)\n"
            "  --port N                 TCP port (default 8080; 0 = any free port, logged)\n"
            "  --threads N              render threads (default: all cores)\n"
            "  --data-dir DIR           job store (default ./var; jobs live in DIR/jobs/ID/)\n"
            "  --scenes DIR             bundled scenes, NAME.json each (default ./scenes)\n"
            "  --references DIR         reference images for jobs' \"reference\", NAME.exr each\n"
            "                           (default ./tests/bench/ref)\n"
            "  --web-dir DIR            the web dashboard served at / (default: BIN/../share/photond/web,\n"
            "                           BIN/../web, then ./web: the first that has an index.html)\n"
            "  --cache-mb N             photon-map cache budget in MB (default 1024)\n"
            "  --cache-disk-mb N        photon-map cache on disk, DIR/photon-maps/, in MB (default 4096;\n"
            "                           0 = off); survives restarts, least recently used out first\n"
            "  --cache-dir DIR          keep those files in DIR instead, e.g. one directory on shared\n"
            "                           storage for every node of a farm (atomic renames, concurrent\n"
            "                           writers; see deploy/README.md); status says \"shared\"\n"
            "  --peers URL,...          on a cache miss, GET URL/v1/maps/KEY from these nodes (or the\n"
            "                           farm's nginx) before tracing; same bearer token; every file is\n"
            "                           validated (key, checksums, kd order); status says \"peer\"\n"
            "  --peer-max-mb N          largest map file taken from a peer, in MB (default 4096)\n"
            "  --token-file FILE        require \"Authorization: Bearer TOKEN\" on /v1 (not /v1/health, /metrics)\n"
            "  --max-queue N            queued jobs before 429 (default 64)\n"
            "  --max-body-mb N          request body limit in MB (default 16)\n"
            "  --max-job-mb N           per-job memory estimate budget in MB (default 8192)\n"
            "  --asset-quota-mb N       size of the content-addressed asset store in MB (default 10240;\n"
            "                           0 = no limit); uploads past it answer 507\n"
            "  --max-asset-mb N         largest single file in MB: a PUT /v1/assets body, a bundle entry or\n"
            "                           a multipart part (default 64; 413 beyond)\n"
            "  --asset-grace-s S        an asset no job uses is removed S seconds after its last job\n"
            "                           (default 600, so an upload survives until its job is submitted)\n"
            "  --node NAME              job-id prefix for a render farm ([A-Za-z0-9_], ids become NAME-...)\n"
            "  --max-connections N      concurrent HTTP connections (default 256)\n"
            "  --per-ip-connections N   concurrent connections per client address (default 128)\n"
            "  --connection-timeout S   idle connection timeout in seconds (default 30)\n"
            "  --nice N                 nice value of the render threads (default 5, 0 = unchanged)\n"
            "  --keep-jobs N            finished jobs kept, newest first; older ones are deleted with\n"
            "                           their files (default 1000, 0 = no limit)\n"
            "  --keep-days D            finished jobs deleted D days after they finished (default 30,\n"
            "                           fractions allowed, 0 = no limit)\n"
            "  --version, --help\n");
}

static int parse_long(const char *opt, const char *s, long lo, long hi, long *out)
{
    char *end;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (errno || *end || end == s || v < lo || v > hi) {
        fprintf(stderr, "photond: --%s must be an integer in [%ld, %ld], not \"%s\"\n", opt, lo, hi, s);
        return 0;
    }
    *out = v;
    return 1;
}

static int parse_days(const char *s, double *out)
{
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (errno || *end || end == s || !isfinite(v) || v < 0 || v > 36500) {
        fprintf(stderr, "photond: --keep-days must be a number of days in [0, 36500], not \"%s\"\n", s);
        return 0;
    }
    *out = v;
    return 1;
}

static int set_path(char *dst, size_t n, const char *opt, const char *s)
{
    if (strlen(s) == 0 || strlen(s) >= n - 64) {
        fprintf(stderr, "photond: --%s: path empty or too long\n", opt);
        return 0;
    }
    snprintf(dst, n, "%s", s);
    size_t l = strlen(dst);
    while (l > 1 && dst[l - 1] == '/')
        dst[--l] = 0;
    return 1;
}

static int node_ok(const char *s)
{
    size_t n = strlen(s);
    if (n == 0 || n >= PM_NODE_LEN)
        return 0;
    for (size_t i = 0; i < n; i++) {
        char c = s[i];
        if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_'))
            return 0;
    }
    return 1;
}

static int parse_args(int argc, char **argv, const char **token_file)
{
    snprintf(pm_cfg.listen, sizeof pm_cfg.listen, "127.0.0.1");
    pm_cfg.port = 8080;
    pm_cfg.threads = 0;
    pm_cfg.nice = 5;
    snprintf(pm_cfg.data_dir, sizeof pm_cfg.data_dir, "var");
    snprintf(pm_cfg.scenes_dir, sizeof pm_cfg.scenes_dir, "scenes");
    snprintf(pm_cfg.refs_dir, sizeof pm_cfg.refs_dir, "tests/bench/ref");
    pm_cfg.cache_bytes = (size_t)1024 << 20;
    pm_cfg.cache_disk_bytes = (size_t)4096 << 20;
    pm_cfg.peer_max_bytes = (size_t)4096 << 20;
    pm_cfg.max_queue = 64;
    pm_cfg.max_body = PM_MAX_SCENE_BYTES;
    pm_cfg.max_job_bytes = (size_t)8192 << 20;
    pm_cfg.asset_quota = (uint64_t)10240 << 20;
    pm_cfg.asset_grace_s = 600;
    pm_cfg.max_asset_bytes = (uint64_t)64 << 20;
    pm_cfg.max_connections = 256;
    pm_cfg.per_ip_connections = 128;
    pm_cfg.conn_timeout_s = 30;
    pm_cfg.conn_memory = 64 * 1024;
    pm_cfg.keep_jobs = 1000;
    pm_cfg.keep_days = 30;

    enum { O_LISTEN = 256, O_PORT, O_THREADS, O_DATA, O_SCENES, O_CACHE, O_TOKEN, O_QUEUE, O_BODY, O_JOBMB, O_NODE,
           O_CONNS, O_PERIP, O_TIMEOUT, O_NICE, O_WEB, O_REFS, O_KEEPJ, O_KEEPD, O_DISKCACHE,
           O_AQUOTA, O_AGRACE, O_MAXASSET, O_CACHEDIR, O_PEERS, O_PEERMAX, O_VERSION, O_HELP };
    static const struct option opts[] = {
        {"listen", required_argument, NULL, O_LISTEN}, {"port", required_argument, NULL, O_PORT},
        {"threads", required_argument, NULL, O_THREADS}, {"data-dir", required_argument, NULL, O_DATA},
        {"scenes", required_argument, NULL, O_SCENES}, {"cache-mb", required_argument, NULL, O_CACHE},
        {"token-file", required_argument, NULL, O_TOKEN}, {"max-queue", required_argument, NULL, O_QUEUE},
        {"asset-quota-mb", required_argument, NULL, O_AQUOTA}, {"asset-grace-s", required_argument, NULL, O_AGRACE}, {"max-asset-mb", required_argument, NULL, O_MAXASSET}, {"max-body-mb", required_argument, NULL, O_BODY}, {"max-job-mb", required_argument, NULL, O_JOBMB},
        {"node", required_argument, NULL, O_NODE}, {"max-connections", required_argument, NULL, O_CONNS},
        {"per-ip-connections", required_argument, NULL, O_PERIP},
        {"connection-timeout", required_argument, NULL, O_TIMEOUT}, {"nice", required_argument, NULL, O_NICE},
        {"web-dir", required_argument, NULL, O_WEB}, {"references", required_argument, NULL, O_REFS},
        {"keep-jobs", required_argument, NULL, O_KEEPJ}, {"keep-days", required_argument, NULL, O_KEEPD},
        {"cache-disk-mb", required_argument, NULL, O_DISKCACHE}, {"cache-dir", required_argument, NULL, O_CACHEDIR},
        {"peers", required_argument, NULL, O_PEERS}, {"peer-max-mb", required_argument, NULL, O_PEERMAX},
        {"version", no_argument, NULL, O_VERSION}, {"help", no_argument, NULL, O_HELP}, {NULL, 0, NULL, 0}};
    int c;
    long v;
    while ((c = getopt_long(argc, argv, "", opts, NULL)) != -1) {
        switch (c) {
        case O_LISTEN:
            if (strlen(optarg) >= sizeof pm_cfg.listen) {
                fprintf(stderr, "photond: --listen: address too long\n");
                return 0;
            }
            snprintf(pm_cfg.listen, sizeof pm_cfg.listen, "%s", optarg);
            break;
        case O_PORT: if (!parse_long("port", optarg, 0, 65535, &v)) return 0; pm_cfg.port = (int)v; break;
        case O_THREADS: if (!parse_long("threads", optarg, 0, 1024, &v)) return 0; pm_cfg.threads = (int)v; break;
        case O_DATA: if (!set_path(pm_cfg.data_dir, sizeof pm_cfg.data_dir, "data-dir", optarg)) return 0; break;
        case O_SCENES: if (!set_path(pm_cfg.scenes_dir, sizeof pm_cfg.scenes_dir, "scenes", optarg)) return 0; break;
        case O_REFS: if (!set_path(pm_cfg.refs_dir, sizeof pm_cfg.refs_dir, "references", optarg)) return 0; break;
        case O_CACHE: if (!parse_long("cache-mb", optarg, 0, 1L << 24, &v)) return 0; pm_cfg.cache_bytes = (size_t)v << 20; break;
        case O_DISKCACHE:
            if (!parse_long("cache-disk-mb", optarg, 0, 1L << 30, &v)) return 0;
            pm_cfg.cache_disk_bytes = (size_t)v << 20;
            break;
        case O_CACHEDIR: if (!set_path(pm_cfg.cache_dir, sizeof pm_cfg.cache_dir, "cache-dir", optarg)) return 0; break;
        case O_PEERS:
            if (strlen(optarg) >= sizeof pm_cfg.peers) {
                fprintf(stderr, "photond: --peers: list too long\n");
                return 0;
            }
            snprintf(pm_cfg.peers, sizeof pm_cfg.peers, "%s", optarg);
            break;
        case O_PEERMAX:
            if (!parse_long("peer-max-mb", optarg, 1, 1L << 30, &v)) return 0;
            pm_cfg.peer_max_bytes = (size_t)v << 20;
            break;
        case O_TOKEN: *token_file = optarg; break;
        case O_QUEUE: if (!parse_long("max-queue", optarg, 1, 1000000, &v)) return 0; pm_cfg.max_queue = (int)v; break;
        case O_AQUOTA:
            if (!parse_long("asset-quota-mb", optarg, 0, 1L << 30, &v)) return 0;
            pm_cfg.asset_quota = (uint64_t)v << 20;
            break;
        case O_AGRACE:
            if (!parse_long("asset-grace-s", optarg, 0, 365L * 86400, &v)) return 0;
            pm_cfg.asset_grace_s = v;
            break;
        case O_MAXASSET:
            if (!parse_long("max-asset-mb", optarg, 1, PM_MAX_BUNDLE_BYTES >> 20, &v)) return 0;
            pm_cfg.max_asset_bytes = (uint64_t)v << 20;
            break;
        case O_BODY:
            if (!parse_long("max-body-mb", optarg, 1, PM_MAX_SCENE_BYTES >> 20, &v)) return 0;
            pm_cfg.max_body = (size_t)v << 20;
            break;
        case O_JOBMB: if (!parse_long("max-job-mb", optarg, 1, 1L << 24, &v)) return 0; pm_cfg.max_job_bytes = (size_t)v << 20; break;
        case O_NODE:
            if (!node_ok(optarg)) {
                fprintf(stderr, "photond: --node must be 1..%d characters of [A-Za-z0-9_]\n", PM_NODE_LEN - 1);
                return 0;
            }
            snprintf(pm_cfg.node, sizeof pm_cfg.node, "%s", optarg);
            break;
        case O_CONNS: if (!parse_long("max-connections", optarg, 1, 100000, &v)) return 0; pm_cfg.max_connections = (unsigned)v; break;
        case O_PERIP: if (!parse_long("per-ip-connections", optarg, 1, 100000, &v)) return 0; pm_cfg.per_ip_connections = (unsigned)v; break;
        case O_TIMEOUT: if (!parse_long("connection-timeout", optarg, 1, 86400, &v)) return 0; pm_cfg.conn_timeout_s = (unsigned)v; break;
        case O_KEEPJ: if (!parse_long("keep-jobs", optarg, 0, 100000000, &v)) return 0; pm_cfg.keep_jobs = v; break;
        case O_KEEPD: if (!parse_days(optarg, &pm_cfg.keep_days)) return 0; break;
        case O_NICE: if (!parse_long("nice", optarg, 0, 19, &v)) return 0; pm_cfg.nice = (int)v; break;
        case O_WEB: pm_static_set_dir(optarg); break;
        case O_VERSION: printf("photond %s\n", PM_DAEMON_VERSION); exit(0);
        case O_HELP: usage(stdout); exit(0);
        default: usage(stderr); return 0;
        }
    }
    if (optind < argc) {
        fprintf(stderr, "photond: unexpected argument \"%s\"\n", argv[optind]);
        usage(stderr);
        return 0;
    }
    return 1;
}

int main(int argc, char **argv)
{
    const char *token_file = NULL;
    if (!parse_args(argc, argv, &token_file))
        return 2;

    /* every thread inherits this mask; the main thread takes the signals with sigwait */
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGINT);
    sigaddset(&set, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &set, NULL);
    signal(SIGPIPE, SIG_IGN);
    /* A file-size limit (ulimit -f) must fail the write (EFBIG) and so the job, not kill the
     * daemon. */
    signal(SIGXFSZ, SIG_IGN);

    pm_error err;
    memset(&err, 0, sizeof err);
    if (token_file && pm_auth_load(token_file, &err) != PM_OK) {
        fprintf(stderr, "photond: --token-file: %s\n", err.message);
        return 2;
    }
    if (pm_peers_init(pm_cfg.peers, pm_cfg.peer_max_bytes, &err) != PM_OK) {
        fprintf(stderr, "photond: %s\n", err.message);
        return 2;
    }
    pm_log("photond %s starting: data dir %s, scenes %s, cache %zu MB (disk %zu MB), queue %d%s", PM_DAEMON_VERSION,
           pm_cfg.data_dir, pm_cfg.scenes_dir, pm_cfg.cache_bytes >> 20, pm_cfg.cache_disk_bytes >> 20, pm_cfg.max_queue,
           pm_auth_enabled() ? ", bearer auth on" : "");
    curl_global_init(CURL_GLOBAL_DEFAULT); /* before any thread: not thread-safe */
    pm_cache_init(pm_cfg.cache_bytes);
    pm_static_init();
    if (pm_diskcache_init(pm_cfg.data_dir, pm_cfg.cache_dir, pm_cfg.cache_disk_bytes, &err) != PM_OK) {
        pm_log("fatal: photon-map disk cache: %s", err.message);
        return 1;
    }
    if (pm_cfg.cache_dir[0])
        pm_log("photon-map disk cache: shared directory %s", pm_cfg.cache_dir);
    if (pm_peers_enabled())
        pm_log("photon maps missing here are asked of: %s", pm_cfg.peers);
    if (pm_catalog_load(pm_cfg.scenes_dir, &err) != PM_OK || pm_jobs_init(&err) != PM_OK) {
        pm_log("fatal: %s", err.message);
        return 1;
    }
    pm_bundle_set_max_file(pm_cfg.max_asset_bytes);
    {
        /* uploads still in DATA_DIR/uploads/ were cut off by a crash or a kill: no job owns them */
        char up[PATH_MAX];
        snprintf(up, sizeof up, "%s/uploads", pm_cfg.data_dir);
        int n = pm_bundle_clean_uploads(up);
        if (n > 0)
            pm_log("uploads: removed %d partial upload%s left in %s", n, n == 1 ? "" : "s", up);
    }
    if (pm_sched_start(&err) != PM_OK || pm_http_start(&err) != PM_OK) {
        pm_log("fatal: %s", err.message);
        pm_jobs_shutdown();
        pm_sched_join();
        return 1;
    }

    int sig = 0;
    sigwait(&set, &sig);
    pm_log("%s: shutting down", sig == SIGINT ? "SIGINT" : "SIGTERM");
    pm_http_quiesce();
    pm_jobs_shutdown();
    pm_jobs_interrupt_running();
    pm_sched_join();
    pm_http_stop();
    pm_cache_clear();
    pm_peers_shutdown();
    curl_global_cleanup();
    pm_log("stopped");
    return 0;
}
