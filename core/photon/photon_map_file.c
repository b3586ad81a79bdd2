/* photon_map_file.c — the photon-map file (.pmaps): encode, checksum, atomic write, and the
 * validating decode/read (see pm_photon_map_file.h for the layout). Records are copied as
 * opaque pm_photon blobs; the kd-tree is the implicit heap order, so loading copies arrays
 * and checks them, it never rebuilds a tree. */
#include "pm_photon_map_file.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include "photon_map_internal.h"
#include "pm_atomic_file.h"

enum { NMAPS = 5 };
static const char MAGIC[8] = {'P', 'H', 'O', 'T', 'M', 'A', 'P', 'S'};
static const char *const MAP_NAMES[NMAPS] = {"global", "caustic", "irradiance", "shadow", "importons"};

typedef struct {
    char magic[8];
    uint32_t version, byte_order, layout, record_size, header_size, nmaps, present, decisions_len;
    char key[PM_MAPS_KEY_LEN];
    uint64_t count[NMAPS];
    uint64_t emitted, emitted_global, emitted_caustic, discarded;
    float global_radius, caustic_radius, important_area, pad;
    double trace_s, build_s, importon_s;
    uint64_t payload_sum, header_sum;
} file_header;

_Static_assert(sizeof(file_header) == PM_MAPS_FILE_HEADER, "header is 256 bytes");
_Static_assert(offsetof(file_header, key) == 40 && offsetof(file_header, count) == 128 &&
                   offsetof(file_header, global_radius) == 200 && offsetof(file_header, trace_s) == 216 &&
                   offsetof(file_header, payload_sum) == 240,
               "header offsets as documented");

static inline uint64_t rotl64(uint64_t x, int r) { return (x << r) | (x >> (64 - r)); }

uint64_t pm_maps_checksum(const void *data, size_t len)
{
    const unsigned char *p = data;
    uint64_t h = 0x27d4eb2f165667c5ull ^ (uint64_t)len;
    size_t i = 0;
    for (; i + 8 <= len; i += 8) {
        uint64_t w;
        memcpy(&w, p + i, 8);
        h ^= rotl64(w * 0x9e3779b97f4a7c15ull, 31) * 0xc2b2ae3d27d4eb4full;
        h = rotl64(h, 27) * 0x100000001b3ull + 0x52dce729ull;
    }
    for (; i < len; i++) h = (h ^ p[i]) * 0x100000001b3ull;
    h ^= h >> 33;
    h *= 0xff51afd7ed558ccdull;
    h ^= h >> 33;
    h *= 0xc4ceb9fe1a85ec53ull;
    h ^= h >> 33;
    return h;
}

static size_t pad8(size_t n) { return (n + 7) & ~(size_t)7; }

void pm_maps_file_info_free(pm_maps_file_info *info)
{
    if (!info) return;
    free(info->decisions);
    info->decisions = NULL;
}

static pm_photon_map *const *map_slot(const struct pm_photon_maps *m, int i)
{
    switch (i) {
    case 0: return &m->global;
    case 1: return &m->caustic;
    case 2: return &m->irradiance;
    case 3: return &m->shadow;
    default: return &m->importons;
    }
}

pm_status pm_photon_maps_encode(const struct pm_photon_maps *m, const char *key, const char *decisions, void **buf,
                                size_t *len, pm_error *err)
{
    *buf = NULL;
    *len = 0;
    if (!key || strlen(key) >= PM_MAPS_KEY_LEN)
        return pm_error_set(err, PM_ERR_INVALID, "maps", "photon key longer than %d characters", PM_MAPS_KEY_LEN - 1);
    size_t dlen = decisions ? strlen(decisions) : 0;
    if (dlen > PM_MAPS_DECISIONS_MAX) dlen = PM_MAPS_DECISIONS_MAX;
    file_header h;
    memset(&h, 0, sizeof h);
    memcpy(h.magic, MAGIC, 8);
    h.version = PM_MAPS_FILE_VERSION;
    h.byte_order = 0x01020304u;
    h.layout = PM_PHOTON_LAYOUT;
    h.record_size = (uint32_t)sizeof(pm_photon);
    h.header_size = PM_MAPS_FILE_HEADER;
    h.nmaps = NMAPS;
    h.decisions_len = (uint32_t)dlen;
    memcpy(h.key, key, strlen(key));
    size_t total = PM_MAPS_FILE_HEADER + pad8(dlen);
    for (int i = 0; i < NMAPS; i++) {
        const pm_photon_map *pm = *map_slot(m, i);
        if (!pm) continue;
        h.present |= 1u << i;
        h.count[i] = pm->n;
        total += pad8((size_t)pm->n * sizeof(pm_photon));
    }
    h.emitted = m->emitted;
    h.emitted_global = m->emitted_global;
    h.emitted_caustic = m->emitted_caustic;
    h.discarded = m->discarded;
    h.global_radius = m->global_radius;
    h.caustic_radius = m->caustic_radius;
    h.important_area = m->important_area;
    h.trace_s = m->trace_s;
    h.build_s = m->build_s;
    h.importon_s = m->importon_s;
    unsigned char *b = calloc(1, total);
    if (!b) return pm_error_set(err, PM_ERR_NOMEM, "maps", "no memory for a %zu-byte photon map file", total);
    size_t off = PM_MAPS_FILE_HEADER;
    if (dlen) memcpy(b + off, decisions, dlen);
    off += pad8(dlen);
    for (int i = 0; i < NMAPS; i++) {
        const pm_photon_map *pm = *map_slot(m, i);
        if (!pm) continue;
        if (pm->n) memcpy(b + off, pm->ph, (size_t)pm->n * sizeof(pm_photon));
        off += pad8((size_t)pm->n * sizeof(pm_photon));
    }
    h.payload_sum = pm_maps_checksum(b + PM_MAPS_FILE_HEADER, total - PM_MAPS_FILE_HEADER);
    h.header_sum = pm_maps_checksum(&h, offsetof(file_header, header_sum));
    memcpy(b, &h, sizeof h);
    *buf = b;
    *len = total;
    return PM_OK;
}

pm_status pm_photon_maps_write_file(const char *path, const struct pm_photon_maps *m, const char *key,
                                    const char *decisions, pm_error *err)
{
    void *buf;
    size_t len;
    pm_status s = pm_photon_maps_encode(m, key, decisions, &buf, &len, err);
    if (s != PM_OK) return s;
    s = pm_atomic_write(path, buf, len, "maps", err);
    free(buf);
    return s;
}

/* Every photon inside the half-spaces of all its ancestors' splits, axes in range, finite
 * positions: exactly what the queries rely on. O(n log n), no memory. */
static pm_status check_tree(const pm_photon *ph, uint32_t n, const char *name, pm_error *err)
{
    for (uint32_t j = 0; j < n; j++) {
        const pm_photon *p = &ph[j];
        if (!isfinite(p->pos[0]) || !isfinite(p->pos[1]) || !isfinite(p->pos[2]))
            return pm_error_set(err, PM_ERR_INVALID, "maps", "%s map: photon %u has a non-finite position", name, j);
        if ((uint64_t)2 * j + 1 < n && (p->flags & PM_PHOTON_AXIS_MASK) > 2)
            return pm_error_set(err, PM_ERR_INVALID, "maps", "%s map: node %u has split axis 3", name, j);
        for (uint32_t c = j; c > 0;) {
            uint32_t par = (c - 1) / 2;
            int a = ph[par].flags & PM_PHOTON_AXIS_MASK;
            bool left = c == 2 * par + 1;
            if (left ? p->pos[a] > ph[par].pos[a] : p->pos[a] < ph[par].pos[a])
                return pm_error_set(err, PM_ERR_INVALID, "maps",
                                    "%s map: the records are not in kd-tree order (photon %u is on the wrong side of "
                                    "node %u's split)",
                                    name, j, par);
            c = par;
        }
    }
    return PM_OK;
}

static pm_photon_map *map_from(const pm_photon *src, uint32_t n)
{
    pm_photon_map *m = calloc(1, sizeof *m);
    if (!m) return NULL;
    for (int a = 0; a < 3; a++) {
        m->lo[a] = INFINITY;
        m->hi[a] = -INFINITY;
    }
    m->n = n;
    if (n == 0) return m;
    m->ph = malloc((size_t)n * sizeof *m->ph);
    if (!m->ph) {
        free(m);
        return NULL;
    }
    memcpy(m->ph, src, (size_t)n * sizeof *m->ph);
    for (uint32_t i = 0; i < n; i++)
        for (int a = 0; a < 3; a++) {
            m->lo[a] = fminf(m->lo[a], m->ph[i].pos[a]);
            m->hi[a] = fmaxf(m->hi[a], m->ph[i].pos[a]);
        }
    return m;
}

static bool finite_nonneg(float v) { return isfinite(v) && v >= 0.0f; }

pm_status pm_photon_maps_decode(const void *buf, size_t len, const char *expected_key, struct pm_photon_maps **out,
                                pm_maps_file_info *info, pm_error *err)
{
    *out = NULL;
    if (info) memset(info, 0, sizeof *info);
    file_header h;
    if (len < PM_MAPS_FILE_HEADER)
        return pm_error_set(err, PM_ERR_INVALID, "maps", "truncated: %zu bytes, the header alone is %u", len,
                            PM_MAPS_FILE_HEADER);
    memcpy(&h, buf, sizeof h);
    if (memcmp(h.magic, MAGIC, 8) != 0) return pm_error_set(err, PM_ERR_INVALID, "maps", "not a photon map file (bad magic)");
    if (h.byte_order != 0x01020304u)
        return pm_error_set(err, PM_ERR_INVALID, "maps", "written with another byte order (mark 0x%08x)", h.byte_order);
    if (h.version != PM_MAPS_FILE_VERSION)
        return pm_error_set(err, PM_ERR_INVALID, "maps", "format version %u, this build reads version %u", h.version,
                            PM_MAPS_FILE_VERSION);
    if (h.layout != PM_PHOTON_LAYOUT || h.record_size != sizeof(pm_photon))
        return pm_error_set(err, PM_ERR_INVALID, "maps",
                            "photon record layout %u of %u bytes, this build uses layout %u of %zu bytes", h.layout,
                            h.record_size, PM_PHOTON_LAYOUT, sizeof(pm_photon));
    if (h.header_size != PM_MAPS_FILE_HEADER || h.nmaps != NMAPS)
        return pm_error_set(err, PM_ERR_INVALID, "maps", "header of %u bytes with %u map slots, expected %u and %d",
                            h.header_size, h.nmaps, PM_MAPS_FILE_HEADER, NMAPS);
    if (pm_maps_checksum(&h, offsetof(file_header, header_sum)) != h.header_sum)
        return pm_error_set(err, PM_ERR_INVALID, "maps", "header checksum mismatch (corrupt file)");
    if (memchr(h.key, 0, sizeof h.key) == NULL)
        return pm_error_set(err, PM_ERR_INVALID, "maps", "photon key is not NUL-terminated");
    if (h.present & ~((1u << NMAPS) - 1))
        return pm_error_set(err, PM_ERR_INVALID, "maps", "present mask 0x%x names unknown maps", h.present);
    if (h.decisions_len > PM_MAPS_DECISIONS_MAX)
        return pm_error_set(err, PM_ERR_INVALID, "maps", "decisions text of %u bytes (at most %u)", h.decisions_len,
                            PM_MAPS_DECISIONS_MAX);
    /* sizes: every count is bounded first, so the sum cannot overflow */
    uint64_t need = PM_MAPS_FILE_HEADER + pad8(h.decisions_len);
    for (int i = 0; i < NMAPS; i++) {
        if (!(h.present & (1u << i)) && h.count[i])
            return pm_error_set(err, PM_ERR_INVALID, "maps", "%s map absent but counts %llu photons", MAP_NAMES[i],
                                (unsigned long long)h.count[i]);
        if (h.count[i] > PM_PHOTON_MAP_MAX)
            return pm_error_set(err, PM_ERR_INVALID, "maps", "%s map counts %llu photons (at most %u)", MAP_NAMES[i],
                                (unsigned long long)h.count[i], PM_PHOTON_MAP_MAX);
        need += pad8(h.count[i] * sizeof(pm_photon));
    }
    if (need != len)
        return pm_error_set(err, PM_ERR_INVALID, "maps", "the header's counts need %llu bytes, the file has %zu (%s)",
                            (unsigned long long)need, len, need > len ? "truncated or lying counts" : "trailing bytes");
    const unsigned char *b = buf;
    if (pm_maps_checksum(b + PM_MAPS_FILE_HEADER, len - PM_MAPS_FILE_HEADER) != h.payload_sum)
        return pm_error_set(err, PM_ERR_INVALID, "maps", "payload checksum mismatch (corrupt file)");
    if (!finite_nonneg(h.global_radius) || !finite_nonneg(h.caustic_radius) || !finite_nonneg(h.important_area))
        return pm_error_set(err, PM_ERR_INVALID, "maps", "lookup radii %g, %g / area %g: not finite and >= 0",
                            h.global_radius, h.caustic_radius, h.important_area);
    if (h.emitted_global > h.emitted || h.emitted_caustic > h.emitted)
        return pm_error_set(err, PM_ERR_INVALID, "maps", "emitted counts inconsistent (%llu global, %llu caustic of %llu)",
                            (unsigned long long)h.emitted_global, (unsigned long long)h.emitted_caustic,
                            (unsigned long long)h.emitted);
    if (info) {
        memcpy(info->key, h.key, sizeof info->key);
        info->version = h.version;
        info->layout = h.layout;
        info->file_bytes = len;
        info->decisions = malloc((size_t)h.decisions_len + 1);
        if (!info->decisions) return pm_error_set(err, PM_ERR_NOMEM, "maps", "out of memory");
        memcpy(info->decisions, b + PM_MAPS_FILE_HEADER, h.decisions_len);
        info->decisions[h.decisions_len] = 0;
    }
    if (expected_key && strcmp(expected_key, h.key) != 0)
        return pm_error_set(err, PM_ERR_INVALID, "maps",
                            "the maps were built for photon key %s, this scene and these settings have key %s", h.key,
                            expected_key);
    size_t off = PM_MAPS_FILE_HEADER + pad8(h.decisions_len);
    for (int i = 0; i < NMAPS; i++) {
        if (!(h.present & (1u << i))) continue;
        /* records may not be aligned in the caller's buffer: check through an aligned copy */
        pm_status s = PM_OK;
        size_t bytes = (size_t)h.count[i] * sizeof(pm_photon);
        if (((uintptr_t)(b + off) % _Alignof(pm_photon)) == 0) {
            s = check_tree((const pm_photon *)(const void *)(b + off), (uint32_t)h.count[i], MAP_NAMES[i], err);
        } else {
            pm_photon *tmp = bytes ? malloc(bytes) : NULL;
            if (bytes && !tmp) return pm_error_set(err, PM_ERR_NOMEM, "maps", "out of memory");
            if (bytes) memcpy(tmp, b + off, bytes);
            s = check_tree(tmp, (uint32_t)h.count[i], MAP_NAMES[i], err);
            free(tmp);
        }
        if (s != PM_OK) return s;
        off += pad8(bytes);
    }
    struct pm_photon_maps *m = calloc(1, sizeof *m);
    if (!m) return pm_error_set(err, PM_ERR_NOMEM, "maps", "out of memory");
    off = PM_MAPS_FILE_HEADER + pad8(h.decisions_len);
    for (int i = 0; i < NMAPS; i++) {
        if (!(h.present & (1u << i))) continue;
        pm_photon_map *pm = map_from((const pm_photon *)(const void *)(b + off), (uint32_t)h.count[i]);
        if (!pm) {
            pm_photon_maps_free(m);
            return pm_error_set(err, PM_ERR_NOMEM, "maps", "no memory for %llu photons", (unsigned long long)h.count[i]);
        }
        *(pm_photon_map **)map_slot(m, i) = pm;
        off += pad8((size_t)h.count[i] * sizeof(pm_photon));
    }
    m->emitted = h.emitted;
    m->emitted_global = h.emitted_global;
    m->emitted_caustic = h.emitted_caustic;
    m->discarded = h.discarded;
    m->global_radius = h.global_radius;
    m->caustic_radius = h.caustic_radius;
    m->important_area = h.important_area;
    m->trace_s = h.trace_s;
    m->build_s = h.build_s;
    m->importon_s = h.importon_s;
    *out = m;
    return PM_OK;
}

pm_status pm_photon_maps_read_file(const char *path, const char *expected_key, struct pm_photon_maps **out,
                                   pm_maps_file_info *info, pm_error *err)
{
    *out = NULL;
    if (info) memset(info, 0, sizeof *info);
    int fd = open(path, O_RDONLY | O_CLOEXEC);
    if (fd < 0)
        return pm_error_set(err, errno == ENOENT ? PM_ERR_NOT_FOUND : PM_ERR_IO, "maps", "cannot open %s: %s", path,
                            strerror(errno));
    struct stat sb;
    if (fstat(fd, &sb) != 0 || !S_ISREG(sb.st_mode)) {
        close(fd);
        return pm_error_set(err, PM_ERR_IO, "maps", "%s is not a regular file", path);
    }
    size_t len = (size_t)sb.st_size;
    if (len < PM_MAPS_FILE_HEADER) {
        close(fd);
        return pm_error_set(err, PM_ERR_INVALID, "maps", "%s: truncated: %zu bytes, the header alone is %u", path, len,
                            PM_MAPS_FILE_HEADER);
    }
    void *map = mmap(NULL, len, PROT_READ, MAP_PRIVATE, fd, 0);
    close(fd);
    if (map == MAP_FAILED) return pm_error_set(err, PM_ERR_IO, "maps", "cannot map %s: %s", path, strerror(errno));
    pm_status s = pm_photon_maps_decode(map, len, expected_key, out, info, err);
    munmap(map, len);
    if (err && s != PM_OK && s != PM_ERR_NOMEM && !strstr(err->message, path)) {
        char msg[sizeof err->message];
        memcpy(msg, err->message, sizeof msg);
        int n = snprintf(err->message, sizeof err->message, "%s: ", path);
        for (size_t i = 0; n >= 0 && (size_t)n + 1 < sizeof err->message && msg[i]; i++) err->message[n++] = msg[i];
        if (n >= 0 && (size_t)n < sizeof err->message) err->message[n] = 0;
    }
    return s;
}
