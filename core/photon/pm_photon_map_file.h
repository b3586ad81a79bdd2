/* pm_photon_map_file.h — the photon-map file (.pmaps): a set of photon maps (global, caustic,
 * precomputed irradiance, shadow, importons) as built by pm_photon_maps_build, written so that
 * loading is one read/mmap and a validation pass, never a trace or a tree build.
 * Owns: the on-disk layout, its checksum, the writer and the validating reader. The daemon's
 * disk cache (server/cache.c), `photon photons` and `photon render --maps` use it.
 *
 * Layout (version 1, all fields in the writer's byte order, which must be the reader's):
 *   0   char magic[8] "PHOTMAPS"        8   u32 format version (PM_MAPS_FILE_VERSION)
 *   12  u32 byte-order mark 0x01020304   16  u32 photon record layout (PM_PHOTON_LAYOUT)
 *   20  u32 record size (bytes)          24  u32 header size (256)
 *   28  u32 map slots (5)                32  u32 present mask (bit i: map i exists)
 *   36  u32 decisions length (bytes)     40  char key[88] (NUL-terminated photon/cache key)
 *   128 u64 count[5]: global, caustic, irradiance, shadow, importons
 *   168 u64 emitted, emitted_global, emitted_caustic, discarded
 *   200 f32 global_radius, caustic_radius, important_area, 0
 *   216 f64 trace_s, build_s, importon_s (what building them cost)
 *   240 u64 payload checksum (bytes 256..end)   248 u64 header checksum (bytes 0..248)
 *   256 decisions text (the build's decisions, '\n'-separated), padded to 8 bytes
 *       then for each present map, count records of record-size bytes in kd-tree (heap)
 *       order — the tree is implicit (node i has children 2i+1, 2i+2), so the records ARE the
 *       tree order — each map padded to 8 bytes.
 * Records are copied as opaque blobs of the in-memory pm_photon: any change of the record's
 * bit layout must bump PM_PHOTON_LAYOUT, which makes old files "foreign" (rejected, rebuilt).
 *
 * The reader checks everything and rejects with PM_ERR_INVALID and a message saying what is
 * wrong: size against the header, magic, version, byte order, layout, checksums, counts that
 * do not fit the file, non-finite or negative radii, non-finite positions, split axes out of
 * range, and records that are not in kd-tree order (some photon outside the half-space of an
 * ancestor's split: the queries would then miss photons, i.e. give wrong estimates). */
#ifndef PM_PHOTON_MAP_FILE_H
#define PM_PHOTON_MAP_FILE_H

#include <stddef.h>
#include <stdint.h>

#include "pm_error.h"
#include "pm_photon_trace.h"

#define PM_MAPS_FILE_VERSION 1u
#define PM_MAPS_FILE_HEADER 256u
#define PM_MAPS_KEY_LEN 88
#define PM_MAPS_DECISIONS_MAX 65536u

/* Record layout tag: 1 = the 20-byte record of pm_photon_map.h as of the format's first version
 * (pos f32x3, RGBE power or a 16-bit light index for shadow photons, theta/phi bytes, flags with
 * the kd axis in bits 0-1 and the normal's top bits in 6-7, the normal's low byte). Bump it
 * together with any change of that layout or of what a field means. */
#ifndef PM_PHOTON_LAYOUT
#define PM_PHOTON_LAYOUT 1u
#endif

/* What the file says besides the maps. decisions: malloc'd, NUL-terminated (may be ""). */
typedef struct {
    char key[PM_MAPS_KEY_LEN];
    char *decisions;
    uint32_t version, layout;
    uint64_t file_bytes;
} pm_maps_file_info;

void pm_maps_file_info_free(pm_maps_file_info *info);

/* The 64-bit checksum the format uses (word-wise multiply-rotate with a final avalanche). */
uint64_t pm_maps_checksum(const void *data, size_t len);

/* Serialise maps (key at most PM_MAPS_KEY_LEN - 1 chars; decisions may be NULL). *buf is
 * malloc'd. */
pm_status pm_photon_maps_encode(const struct pm_photon_maps *m, const char *key, const char *decisions, void **buf,
                                size_t *len, pm_error *err);
/* Write the file atomically (temporary file in the same directory, fsync, rename). */
pm_status pm_photon_maps_write_file(const char *path, const struct pm_photon_maps *m, const char *key,
                                    const char *decisions, pm_error *err);

/* Validate and load. expected_key: NULL to accept any key, else a mismatch is PM_ERR_INVALID
 * (field "maps", message names both keys). info (optional) receives the header facts, also
 * when only the key mismatched. */
pm_status pm_photon_maps_decode(const void *buf, size_t len, const char *expected_key, struct pm_photon_maps **out,
                                pm_maps_file_info *info, pm_error *err);
/* The same from a file (mmap'd read-only; PM_ERR_NOT_FOUND if it does not exist). */
pm_status pm_photon_maps_read_file(const char *path, const char *expected_key, struct pm_photon_maps **out,
                                   pm_maps_file_info *info, pm_error *err);

#endif
