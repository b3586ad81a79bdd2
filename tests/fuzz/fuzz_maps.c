/* fuzz_maps.c — libFuzzer target: the photon-map file reader (pm_photon_maps_decode, the code
 * behind the daemon's disk cache and `photon render --maps`). Each input is decoded twice: as
 * is (the cheap header checks), and with both checksums recomputed over it, so the fuzzer
 * reaches the checks behind them (sizes against counts, radii, positions, split axes, kd-tree
 * order). Maps that load are queried (k nearest and fixed radius at the middle of their
 * bounds): a reader that let a bad tree through would show here as an ASan/UBSan report. */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "photon/pm_photon_map_file.h"

static void use(const struct pm_photon_maps *m)
{
    const pm_photon_map *maps[] = {m->global, m->caustic, m->irradiance, m->shadow, m->importons};
    pm_knn_scratch s;
    if (pm_knn_scratch_init(&s, 16, NULL) != PM_OK) return;
    for (int i = 0; i < 5; i++) {
        if (!maps[i]) continue;
        float3 lo, hi;
        pm_photon_map_bounds(maps[i], &lo, &hi);
        float3 c = pm_photon_map_count(maps[i]) ? f3_scale(f3_add(lo, hi), 0.5f) : f3s(0.0f);
        pm_photon_map_knn(maps[i], c, 16, 1e30f, &s, NULL);
        pm_photon_irradiance(maps[i], c, f3(0.0f, 0.0f, 1.0f), 8, 1e3f, 0, 0, 1.0f, &s);
    }
    pm_knn_scratch_release(&s);
}

static void try(const uint8_t *data, size_t size)
{
    struct pm_photon_maps *m = NULL;
    pm_maps_file_info info;
    pm_error err;
    pm_error_clear(&err);
    if (pm_photon_maps_decode(data, size, NULL, &m, &info, &err) == PM_OK) {
        use(m);
        pm_photon_maps_free(m);
    }
    pm_maps_file_info_free(&info);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > (4u << 20)) return 0;
    try(data, size);
    if (size >= PM_MAPS_FILE_HEADER) {
        uint8_t *b = malloc(size);
        if (!b) return 0;
        memcpy(b, data, size);
        uint64_t p = pm_maps_checksum(b + PM_MAPS_FILE_HEADER, size - PM_MAPS_FILE_HEADER);
        memcpy(b + 240, &p, 8);
        uint64_t h = pm_maps_checksum(b, 248);
        memcpy(b + 248, &h, 8);
        try(b, size);
        free(b);
    }
    return 0;
}
