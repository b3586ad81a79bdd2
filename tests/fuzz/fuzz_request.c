/* fuzz_request.c — libFuzzer target: the HTTP request path from body to job, as h_submit in
 * server/http.c runs it: json_loadb (duplicates rejected), pm_spec_resolve (request keys,
 * bundled scene lookup in the catalog of scenes/, image and render overrides, validation,
 * memory estimate against the budget) and pm_spec_estimate_bytes. The daemon's configuration is
 * the default one (main.c is not linked; pm_cfg is defined here). */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "catalog.h"
#include "config.h"
#include "spec.h"

pm_daemon_config pm_cfg;

int LLVMFuzzerInitialize(int *argc, char ***argv)
{
    (void)argc;
    (void)argv;
    const char *dir = getenv("PHOTON_FUZZ_SCENES");
    snprintf(pm_cfg.scenes_dir, sizeof pm_cfg.scenes_dir, "%s", dir ? dir : "scenes");
    pm_cfg.max_body = 16u << 20;
    pm_cfg.max_job_bytes = (size_t)8192 << 20;
    pm_cfg.max_queue = 64;
    pm_error err;
    pm_catalog_load(pm_cfg.scenes_dir, &err);
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > pm_cfg.max_body) return 0;
    json_error_t jerr;
    json_t *req = json_loadb((const char *)data, size, JSON_REJECT_DUPLICATES, &jerr);
    if (!req) return 0;
    pm_spec sp;
    pm_error err;
    memset(&err, 0, sizeof err);
    if (pm_spec_resolve(req, &sp, &err) == PM_OK) {
        uint64_t est = pm_spec_estimate_bytes(&sp);
        if (est > pm_cfg.max_job_bytes) abort(); /* resolve must have refused it */
        pm_spec_free(&sp);
    }
    json_decref(req);
    return 0;
}
