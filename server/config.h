/* config.h — the daemon's run-time configuration (filled from the command line by main.c,
 * read by every other server module; immutable once the daemon runs). */
#ifndef PM_SRV_CONFIG_H
#define PM_SRV_CONFIG_H

#include <limits.h>
#include <stddef.h>
#include <stdint.h>

/* directories leave room below PATH_MAX for "/jobs/ID/file" */
enum { PM_NODE_LEN = 33, PM_TOKEN_LEN = 512, PM_DIR_LEN = PATH_MAX - 512 };

typedef struct {
    char listen[64];           /* address to bind (default 127.0.0.1) */
    int port;                  /* 0: any free port (logged) */
    int threads;               /* render threads, <= 0: all cores */
    int nice;                  /* nice value of the render threads (0: unchanged) */
    char data_dir[PM_DIR_LEN];   /* jobs/ID/ live below it */
    char scenes_dir[PM_DIR_LEN]; /* bundled scenes: NAME.json each */
    char refs_dir[PM_DIR_LEN];   /* reference images for "reference": NAME.exr each */
    size_t cache_bytes;        /* photon-map cache budget */
    size_t cache_disk_bytes;   /* photon-map files in data_dir/photon-maps/ (0: off) */
    char cache_dir[PM_DIR_LEN];  /* --cache-dir: a shared directory for them instead ("" = none) */
    char peers[4096];          /* --peers: base URLs to fetch missing maps from ("" = none) */
    size_t peer_max_bytes;     /* largest map file taken from a peer */
    char token[PM_TOKEN_LEN];  /* bearer token ("" = no auth) */
    int max_queue;             /* queued jobs accepted before 429 */
    size_t max_body;           /* request body limit (bytes) */
    size_t max_job_bytes;      /* estimated memory budget of one job */
    char node[PM_NODE_LEN];    /* optional job-id prefix ("" = none) */
    unsigned max_connections, per_ip_connections, conn_timeout_s;
    size_t conn_memory;        /* MHD per-connection memory pool */
    long keep_jobs;            /* finished jobs kept (0 = no count limit) */
    double keep_days;          /* finished jobs kept this long after they finished (0 = no age limit) */
    uint64_t asset_quota;      /* bytes of DATA_DIR/assets (0 = no limit): past it PUT answers 507 */
    long asset_grace_s;        /* an asset no job links to is removed this long after its last use */
    uint64_t max_asset_bytes;  /* one file: a PUT /v1/assets body, a bundle entry, a multipart part (413) */
} pm_daemon_config;

/* The configuration, set once by main before any thread starts. */
extern pm_daemon_config pm_cfg;

#define PM_DAEMON_VERSION "0.1.0"

#endif
