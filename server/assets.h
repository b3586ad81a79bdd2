/* assets.h — the content-addressed asset store: files (meshes, textures, environment images)
 * stored once by SHA-256 in DATA_DIR/assets/HEX, uploaded with PUT /v1/assets/sha256:HEX and
 * named by a job's "assets" map ({"models/bunny.obj": "sha256:HEX"}). A job uses an asset
 * through a hard link in its bundle directory, so the link count is the reference count: when
 * retention removes the last job that uses an asset, pm_assets_sweep removes the asset (after a
 * grace period, so an upload that no job uses yet survives until its job is submitted). */
#ifndef PM_SRV_ASSETS_H
#define PM_SRV_ASSETS_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include <jansson.h>

#include "pm_error.h"

/* "sha256:HEX" (64 lower-case hex digits) -> hex (65 bytes); false if malformed. */
bool pm_asset_parse_id(const char *id, char hex[65]);
/* Whether an asset is stored (and its size). */
bool pm_asset_exists(const char *hex, uint64_t *size);
/* Store data as asset hex: the SHA-256 of data must be hex (400 otherwise); past the data
 * directory's asset quota, PM_ERR_TOO_LARGE with field "quota" (507). *created: it was new. */
pm_status pm_asset_put(const char *hex, const void *data, size_t len, bool *created, pm_error *err);
/* Link the assets named by a job's "assets" object into dir (errors name "assets.PATH"). */
pm_status pm_assets_link(const json_t *assets, const char *dir, pm_error *err);
/* Remove assets no job links to any more (link count 1) whose last change is older than the
 * grace period; returns how many were removed. */
int pm_assets_sweep(void);

#endif
