/* peers.h — photon maps from the other nodes of a farm (photond --peers URL,...). When a job's
 * maps are neither in memory nor in the disk cache, the scheduler asks each peer in turn for
 * GET URL/v1/maps/KEY (libcurl; this daemon's own bearer token, --token-file; at most
 * --peer-max-mb bytes; 2 s to connect, 60 s in all) before tracing. An answer is never trusted:
 * it is used only if core's validating decoder accepts it (format, version, byte order, record
 * layout, both checksums, counts that fit, finite radii and positions, kd-tree order) with the
 * expected key; anything else is logged, counted and the next peer (then tracing) follows.
 * A peer may be an nginx in front of the farm (deploy/nginx: /v1/maps/KEY tries the node the
 * key routes to, then every other node). Called from the scheduler thread only. */
#ifndef PM_SRV_PEERS_H
#define PM_SRV_PEERS_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "pm_error.h"

struct pm_photon_maps;

enum { PM_PEERS_MAX = 16, PM_PEER_URL_LEN = 256 };

/* list: comma-separated http(s):// base URLs (a trailing "/" is dropped); "" or NULL = none.
 * PM_ERR_INVALID (field "peers") for a malformed list. Call before any thread starts. */
pm_status pm_peers_init(const char *list, size_t max_bytes, pm_error *err);
bool pm_peers_enabled(void);
/* The maps of key from the first peer that has valid ones; NULL if none has. On success
 * *raw and *raw_len hold the validated file bytes (malloc'd, the caller frees them: they go to the
 * local disk cache) and origin says who built them and which peer sent them. */
struct pm_photon_maps *pm_peers_fetch(const char *key, char *origin, size_t origin_len, void **raw, size_t *raw_len);

typedef struct {
    uint64_t fetched, not_found, rejected, failed;
} pm_peers_stats;
void pm_peers_get_stats(pm_peers_stats *st);
/* Free the peer list (at exit). */
void pm_peers_shutdown(void);

#endif
