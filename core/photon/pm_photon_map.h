/* pm_photon_map.h — the photon record, the photon map (a left-balanced kd-tree stored as an
 * implicit heap-ordered array, Jensen 2001 ch. 6) and the density estimates built on it.
 * Owns: the 20-byte photon layout and its codecs, the tree build, k-nearest-neighbour and
 * fixed-radius queries, and the radiance / irradiance estimate with envelopes and filters (and
 * within a region, pm_photon_region.h, that walls around the query cut).
 * Photon tracing (who makes photons) lives elsewhere and only uses this interface.
 *
 * Everything here is allocation-free after build: queries use a caller-owned pm_knn_scratch
 * (one per thread), and a built map is immutable, so any number of threads may query it. */
#ifndef PM_PHOTON_MAP_H
#define PM_PHOTON_MAP_H

#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include "pm_error.h"
#include "pm_math.h"
#include "pm_photon_region.h"

/* ---------------------------------------------------------------------------------------
 * Photon record, 20 bytes, 4-byte aligned:
 *   offset  0  float pos[3]   position, world space (exact; stored as given)
 *   offset 12  uint8 rgbe[4]  power (flux, W) as Ward's shared-exponent RGBE:
 *                             channel = mantissa * 2^(e - 136), mantissa rounded to nearest;
 *                             the largest channel keeps >= 7 significant bits (relative
 *                             error <= 1/256 ~ 0.4%); a channel much smaller than the largest
 *                             has an absolute error <= max/512 (shared exponent). e = 0: black.
 *   offset 16  uint8 theta    incoming direction, theta = acos(w.z) quantised to 256 bins
 *   offset 17  uint8 phi      phi = atan2(w.y, w.x) quantised to 256 bins (decode: bin centre;
 *                             angle error <= ~0.8 degrees)
 *   offset 18  uint8 flags    bits 0-1: kd split axis (written by the build);
 *                             bits 2-5: PM_PHOTON_* flags below (kept by the build);
 *                             bits 6-7: the normal's top two bits (kept by the build)
 *   offset 19  uint8 normal   with PM_PHOTON_NORMAL: the surface normal on the side the photon
 *                             arrived from, a 10-bit octahedral code (5 + 5 bits; the low 8 here,
 *                             the top 2 in flags bits 6-7; pm_normal_encode; angle error <= 7.5
 *                             degrees); surface queries reject a photon whose normal is more
 *                             than 45 degrees (PM_PHOTON_NORMAL_COS) from the query's, so photons
 *                             on the far side of a thin wall, on a perpendicular face at its
 *                             edges or on another object across a gap do not leak into an
 *                             estimate (issue 15)
 * The direction w stored is the direction the photon came FROM: a unit vector pointing away
 * from the surface on the lit side (= -ray direction at the hit).
 *
 * Shadow-photon maps never read a record's power: there rgbe[0..1] hold the index of the light
 * (16 bits, little-endian; pm_photon_set_light) and rgbe[3] = 0, so the power decodes as black. */
typedef struct {
    float pos[3];
    uint8_t rgbe[4];
    uint8_t theta, phi;
    uint8_t flags;
    uint8_t normal;
} pm_photon;

_Static_assert(sizeof(pm_photon) <= 20, "photon record must stay within 20 bytes");

enum {
    PM_PHOTON_AXIS_MASK = 0x03, /* kd split axis 0/1/2; owned by the build */
    PM_PHOTON_CAUSTIC = 0x04,   /* path L S+ D */
    PM_PHOTON_DIRECT = 0x08,    /* first hit after leaving the light */
    PM_PHOTON_SHADOW = 0x10,    /* shadow photon (Jensen & Christensen 1995) */
    PM_PHOTON_NORMAL = 0x20,    /* `normal` (and flags bits 6-7) hold the surface normal */
    PM_PHOTON_NORMAL_HI = 0xc0, /* the normal code's top two bits */
    PM_PHOTON_USER_MASK = 0xfc  /* bits the build preserves */
};

/* A photon whose stored normal n_p has n_p . n < PM_PHOTON_NORMAL_COS (45 degrees) is not part
 * of the surface queried at normal n. 45 degrees holds every surface the disc envelope is made
 * for (curvature radius >= 2.5 r turns the normal by <= 23 degrees across the disc) plus the
 * 7.5-degree quantisation, and rejects the inside of a thin closed object (180 degrees), the
 * perpendicular faces at its edges (90 degrees) and a neighbour whose tangent plane merely
 * passes near the photons (a ball under a box, measured at ~55 degrees in the stress case). */
#define PM_PHOTON_NORMAL_COS 0.70710678f

/* RGBE with round-to-nearest. Negative, NaN and zero channels encode as 0; values above the
 * format's range (~1.7e38) saturate; below ~1e-38 flush to black. */
void pm_rgbe_encode(rgb c, uint8_t out[4]);
/* The same with the rounding offset u in [0, 1) (0.5: to nearest). With u uniform per record the
 * decoded power is unbiased: the photon tracer dithers, because in most scenes the photons of
 * one light all carry the same power, and rounding that one value to nearest would bias the
 * whole map by the same <= 0.39% (measured by the furnace tests). */
void pm_rgbe_encode_dither(rgb c, float u, uint8_t out[4]);
static inline rgb pm_rgbe_decode(const uint8_t in[4])
{
    if (in[3] == 0) return f3s(0.0f);
    /* 2^(e-136) built from bits when it is a normal float (e >= 10), else via ldexpf. */
    float s;
    if (in[3] >= 10) {
        uint32_t bits = (uint32_t)(in[3] - 9) << 23;
        memcpy(&s, &bits, sizeof s);
    } else {
        s = ldexpf(1.0f, (int)in[3] - 136);
    }
    return f3((float)in[0] * s, (float)in[1] * s, (float)in[2] * s);
}

/* Direction codec (unit vector in, unit vector out). Decoding is four table lookups. */
void pm_dir_encode(float3 w, uint8_t *theta, uint8_t *phi);
/* photon_dir_table.c; filled before main, read-only after */
extern float pm_dir_cos_theta[256], pm_dir_sin_theta[256];
extern float pm_dir_cos_phi[256], pm_dir_sin_phi[256];
static inline float3 pm_dir_decode(uint8_t theta, uint8_t phi)
{
    float st = pm_dir_sin_theta[theta];
    return f3(st * pm_dir_cos_phi[phi], st * pm_dir_sin_phi[phi], pm_dir_cos_theta[theta]);
}

/* Octahedral normal codec, 5 bits per axis (32 x 32 cells over the folded octahedron): a
 * 10-bit code, u in bits 0-4, v in bits 5-9. pm_normal_decode returns a unit vector (the cell
 * centre). */
uint16_t pm_normal_encode(float3 n);
static inline float3 pm_normal_decode_raw(unsigned c) /* not normalised */
{
    float u = ((float)(c & 31) + 0.5f) * 0.0625f - 1.0f, v = ((float)((c >> 5) & 31) + 0.5f) * 0.0625f - 1.0f;
    float z = 1.0f - fabsf(u) - fabsf(v);
    if (z < 0.0f) {
        float uu = (1.0f - fabsf(v)) * (u < 0.0f ? -1.0f : 1.0f);
        float vv = (1.0f - fabsf(u)) * (v < 0.0f ? -1.0f : 1.0f);
        u = uu;
        v = vv;
    }
    return f3(u, v, z);
}
float3 pm_normal_decode(unsigned c);
/* pm_normal_decode_raw(c) and f3_norm of it for the 1024 codes, filled before main
 * (photon_dir_table.c): the lookups' per-photon normal test reads these instead of decoding
 * (~2.5% of a progressive Cornell pass); the same floats. */
extern float3 pm_normal_raw_table[1024], pm_normal_unit_table[1024];
static inline unsigned pm_photon_normal_code(const pm_photon *p)
{
    return (unsigned)p->normal | ((unsigned)(p->flags & PM_PHOTON_NORMAL_HI) << 2);
}

/* Fill a record. wi: direction the photon came from (normalised here); flags: PM_PHOTON_*.
 * The record has no normal (PM_PHOTON_NORMAL clear) until pm_photon_set_normal. */
pm_photon pm_photon_make(float3 pos, rgb power, float3 wi, unsigned flags);
/* The same with the power already encoded (pm_rgbe_encode_dither's, for a map's records). */
pm_photon pm_photon_make_rgbe(float3 pos, const uint8_t rgbe[4], float3 wi, unsigned flags);
/* Store the surface normal n (any length > 0; a zero or non-finite n leaves the record without). */
void pm_photon_set_normal(pm_photon *p, float3 n);
/* Could the photon lie on the surface through x with unit normal n? Without a stored normal:
 * yes. With one, m: its normal must be within 45 degrees of n (PM_PHOTON_NORMAL_COS), and x
 * must lie near the photon's own tangent plane: the chord from the photon to x may rise at
 * most ~20 degrees out of it (|(x - p) . m| <= PM_PHOTON_CHORD_SIN |x - p|). A smooth surface
 * of curvature radius >= 2.5 r (what the disc envelope is made for) tilts a chord of length
 * <= r by <= 11.5 degrees, the quantised normal adds <= 7.5. The chord test rejects a photon of
 * another surface that faces the same way but is offset along its normal, whose plane merely
 * passes near x: the inside of a closed box seen from a ball beside its edge (issue 15). */
#define PM_PHOTON_CHORD_SIN 0.35f
static inline bool pm_photon_on_surface(const pm_photon *p, float3 x, float3 n)
{
    if (!(p->flags & PM_PHOTON_NORMAL)) return true;
    float3 m = pm_normal_raw_table[pm_photon_normal_code(p)]; /* the code has 10 bits */
    float m2 = m.x * m.x + m.y * m.y + m.z * m.z;
    float c = m.x * n.x + m.y * n.y + m.z * n.z;
    if (!(c > 0.0f) || c * c < PM_PHOTON_NORMAL_COS * PM_PHOTON_NORMAL_COS * m2) return false;
    float dx = x.x - p->pos[0], dy = x.y - p->pos[1], dz = x.z - p->pos[2];
    float h = dx * m.x + dy * m.y + dz * m.z;
    return h * h <= PM_PHOTON_CHORD_SIN * PM_PHOTON_CHORD_SIN * (dx * dx + dy * dy + dz * dz) * m2;
}
/* Shadow-photon maps: the emitting light's index in place of the power (see the layout). */
static inline void pm_photon_set_light(pm_photon *p, uint32_t light)
{
    p->rgbe[0] = (uint8_t)(light & 0xff);
    p->rgbe[1] = (uint8_t)((light >> 8) & 0xff);
    p->rgbe[2] = 0;
    p->rgbe[3] = 0;
}
static inline uint32_t pm_photon_light(const pm_photon *p) { return (uint32_t)p->rgbe[0] | ((uint32_t)p->rgbe[1] << 8); }
#define PM_PHOTON_LIGHT_MAX 65535u
static inline float3 pm_photon_pos(const pm_photon *p) { return f3(p->pos[0], p->pos[1], p->pos[2]); }
static inline rgb pm_photon_power(const pm_photon *p) { return pm_rgbe_decode(p->rgbe); }
static inline float3 pm_photon_dir(const pm_photon *p) { return pm_dir_decode(p->theta, p->phi); }

/* ---------------------------------------------------------------------------------------
 * Photon map: immutable after build. The build copies the photons into heap order (node i has
 * children 2i+1, 2i+2; the tree is complete and left-balanced), splitting each subtree at the
 * median along its axis of largest extent. O(n log n), no recursion, deterministic: the same
 * input array always gives a byte-identical tree, for any thread count. Photons with a
 * non-finite position are dropped. Returns NULL only if memory runs out or n exceeds
 * PM_PHOTON_MAP_MAX. */
typedef struct pm_photon_map pm_photon_map;

#define PM_PHOTON_MAP_MAX 0x7ffffff0u /* node indices stay 32-bit */

pm_photon_map *pm_photon_map_build(const pm_photon *photons, size_t n);
/* Same tree, built on up to nthreads pthreads (the top of the tree is split into independent
 * subtrees). nthreads <= 1 builds on the calling thread. */
pm_photon_map *pm_photon_map_build_threads(const pm_photon *photons, size_t n, int nthreads);
void pm_photon_map_free(pm_photon_map *m);
size_t pm_photon_map_count(const pm_photon_map *m);
size_t pm_photon_map_bytes(const pm_photon_map *m);
/* The photons in heap order (count of them); query results index this array. */
const pm_photon *pm_photon_map_photons(const pm_photon_map *m);
/* Bounding box of the stored photons (lo > hi when the map is empty). */
void pm_photon_map_bounds(const pm_photon_map *m, float3 *lo, float3 *hi);

/* ---------------------------------------------------------------------------------------
 * Query scratch: one per thread, allocated once for the largest k it will be asked for.
 * After a query, heap[1..count] hold the found photons (unordered): index into
 * pm_photon_map_photons() and the squared distance used for ranking (for the disc envelope
 * the squared envelope distance, see below). r2 is the squared radius of the region the
 * photons were counted in: the farthest photon's when k were found, else max_radius^2 (the
 * whole ball was searched, so that is the area a density estimate must divide by). */
typedef struct {
    float d2;
    uint32_t index;
} pm_knn_entry;

/* Written on every query: per-thread arrays of scratches are cache-line aligned (allocate them
 * with pm_alloc_lines, pm_pool.h), and so is each heap (pm_knn_scratch_init). */
typedef struct {
    _Alignas(64) int kmax;
    int count;
    float r2;
    pm_knn_entry *heap; /* kmax + 1 entries, heap[0] unused */
    float *pts;         /* 4 (kmax + 1) floats: the estimate's projected photons and their hull */
} pm_knn_scratch;

pm_status pm_knn_scratch_init(pm_knn_scratch *s, int kmax, pm_error *err);
void pm_knn_scratch_release(pm_knn_scratch *s);

/* The k nearest photons to x with |p - x| < max_radius (k is clamped to s->kmax). Returns the
 * number found; *r2 (optional) receives s->r2. */
int pm_photon_map_knn(const pm_photon_map *m, float3 x, int k, float max_radius, pm_knn_scratch *s,
                      float *r2);

/* The k nearest photons that can light the surface at x with unit normal n: photons arriving
 * from behind (w_p . n <= 0) and photons of another surface (pm_photon_on_surface: stored normal
 * more than 45 degrees from n, or x off the photon's tangent plane) are skipped, and envelope PM_ENVELOPE_DISC ranks by the disc
 * distance described below instead of the 3D distance (PM_ENVELOPE_SPHERE: 3D distance). */
int pm_photon_map_knn_surface(const pm_photon_map *m, float3 x, float3 n, int k, float max_radius,
                              int envelope, pm_knn_scratch *s, float *r2);
/* The same, counting only photons inside reg (pm_photon_region.h; NULL: the whole disc), so the
 * k nearest are the k nearest on x's side of what the region's rays hit. */
int pm_photon_map_knn_region(const pm_photon_map *m, float3 x, float3 n, int k, float max_radius, int envelope,
                             const pm_region *reg, pm_knn_scratch *s, float *r2);

/* The disc envelope, for a point x with normal n; t is a photon's in-plane distance and h its
 * distance along n, r the radius of the estimate.
 * - Search: the k nearest in the flat-cylinder distance max(t, |h| / PM_DISC_THICKNESS), i.e.
 *   a disc of radius r and half-thickness 0.2 r. Not an ellipsoid: an ellipsoid rejects photons
 *   near its rim as soon as the surface curves (on a sphere of radius 3r it already loses ~30%
 *   of the disc, a dark bias), while the cylinder holds the whole disc of any surface whose
 *   curvature radius is >= r / (2 * 0.2) = 2.5 r.
 * - Estimate (pm_photon_estimate / pm_photon_irradiance): of those, photons outside the lens
 *   |h| <= r (PM_DISC_SLACK + PM_DISC_CURVATURE (t/r)^2) are dropped. The lens still holds any
 *   surface of curvature radius >= 2.5 r (h ~ t^2 / (2 rho) <= 0.2 t^2 / r) and a plane tilted by
 *   up to ~11 degrees, but near the centre it is thin, so a perpendicular wall at a corner,
 *   whose photons sit at small t and large h, keeps only a thin sliver (the test measures the
 *   leak falling from ~50% for the sphere to a few %). The lens is not a valid search metric
 *   (its shape does not scale with r), hence the two steps. The area is always pi r^2 with r
 *   measured in the tangent plane, and the filters weigh by t / r. */
#define PM_DISC_SLACK 0.05f
#define PM_DISC_CURVATURE 0.2f
#define PM_DISC_THICKNESS 0.2f

/* Fixed-radius query: fn(ctx, photon, index, d2) for each photon with |p - x|^2 < radius^2, in
 * tree order. Returns the number of calls. For progressive photon mapping. */
typedef void (*pm_photon_visit_fn)(void *ctx, const pm_photon *p, uint32_t index, float d2);
size_t pm_photon_map_range(const pm_photon_map *m, float3 x, float radius, pm_photon_visit_fn fn,
                           void *ctx);

/* ---------------------------------------------------------------------------------------
 * Density estimates (Jensen 2001 eq. 7.6):
 *   L_r(x, wo) ~= sum_p f(w_p) dPhi_p W(d_p / r) / (c_W pi r^2)
 * over the k nearest photons found by pm_photon_map_knn_surface (for the disc, less those
 * outside the lens above; counting the farthest, which only defines r, makes a uniform density
 * bright by k / (k - 1), see photon_estimate.c), r^2 = s->r2, d_p the 3D
 * distance (sphere envelope) or in-plane distance (disc envelope), and c_W the exact integral
 * of W over the unit disc divided by pi, so a uniform photon density gives exact irradiance
 * with every filter:
 *   PM_FILTER_NONE    W = 1                                         c = 1
 *   PM_FILTER_CONE    W = 1 - t / k        (k = cone_k >= 1)        c = 1 - 2 / (3k)
 *   PM_FILTER_GAUSS   W = a (1 - (1 - e^(-b t^2 / 2)) / (1 - e^(-b)))  a = 0.918, b = 1.953,
 *                     c = a (1 - (1 - 2 (1 - e^(-b/2)) / b) / (1 - e^(-b))) ~= 0.531
 *   PM_FILTER_SIMPSON W = 3 (1 - t^2)^2                             c = 1
 * with t = d_p / r. envelope is PM_ENVELOPE_* and filter PM_FILTER_* (core/pm_render.h);
 * unknown values fall back to sphere / none. n is the shading normal; if wo . n < 0 the normal
 * is flipped so photons on wo's side are gathered. f(ctx, wi) is the BRDF for the fixed wo
 * (ctx knows wo), wi the photon's incoming direction; f == NULL returns irradiance E (W/m^2)
 * instead of radiance. On return s->count and s->r2 tell how many photons and what radius
 * were used. */
typedef rgb (*pm_brdf_fn)(void *ctx, float3 wi_world);
rgb pm_photon_estimate(const pm_photon_map *m, float3 x, float3 n, float3 wo, int k, float max_radius,
                       int envelope, int filter, float cone_k, pm_brdf_fn f, void *ctx,
                       pm_knn_scratch *s);
/* Irradiance only (for precomputed irradiance, Christensen 1999): same as f == NULL, no wo. */
rgb pm_photon_irradiance(const pm_photon_map *m, float3 x, float3 n, int k, float max_radius, int envelope,
                         int filter, float cone_k, pm_knn_scratch *s);
/* Both within a region (pm_photon_region.h; NULL: the disc): the k nearest photons inside it,
 * divided by the region's filter-weighted area within their radius (pm_region_norm) instead of
 * c_W pi r^2; the hull below is measured against the region's area. */
rgb pm_photon_estimate_region(const pm_photon_map *m, float3 x, float3 n, float3 wo, int k, float max_radius,
                              int envelope, int filter, float cone_k, pm_brdf_fn f, void *ctx, const pm_region *reg,
                              pm_knn_scratch *s);
rgb pm_photon_irradiance_region(const pm_photon_map *m, float3 x, float3 n, int k, float max_radius, int envelope,
                                int filter, float cone_k, const pm_region *reg, pm_knn_scratch *s);
/* The area the photons cover (issue 16). Where the surface around x is smaller than the disc (a
 * thin strip, the edge of a table, a small sphere, a corner whose other face the normal test
 * rejects) pi r^2 overstates the area the k photons came from and the estimate reads low. The
 * estimate therefore also measures the area of the convex hull of the m photons it uses,
 * projected onto the tangent plane, corrected for the hull's own shrinkage by Efron's identity
 * (E[hull area of m uniform points] = A (1 - E[V_{m+1}] / (m + 1)), V the hull's vertex count):
 *   A_hull' = A_hull (m + 1) / (m + 1 - V),
 * and divides the projected area by the photons' mean cos(n_p, n) (n_p their stored normals,
 * n the query's normal quantised the same way, so a flat surface gives exactly 1, which turns
 * the projected area into the area of the curved surface there: for photons uniform on the
 * surface, mean cos = A_projected / A_surface; applied to pi r^2 too). The hull is used only when A_hull' is clearly
 * smaller than pi r^2 (< PM_HULL_FRACTION of it), so filled discs keep the plain estimate and
 * its lower variance; then the filters are normalised by the photons' own mean weight instead of
 * c_W (the kernel's integral over the part of the disc that exists). Needs >= PM_HULL_MIN
 * photons, x inside their hull (photons all off to one side of x, across a wall on the same
 * plane, are not the density around x), and photons spread uniformly over the hull
 * (PM_HULL_UNIFORM_CHI2). */
#define PM_HULL_FRACTION 0.8f
/* ... and only when the photons are uniform over their hull as far as their mean tells: with
 * c the hull's centroid, m (c - mean)^T Cov^-1 (c - mean) (chi-square, 2 degrees of freedom
 * under uniformity) must stay below this (p ~ 0.2%). */
#define PM_HULL_UNIFORM_CHI2 12.0
/* OR'ed into an estimate's envelope: always divide by pi r^2 (no hull). For caustic maps, whose
 * density has sharp edges on open surfaces: there the photons fill one side of the disc because
 * the light does, not because the surface ends, and the hull would carry the caustic's full
 * density past its edge (measured: cornell-specular's caustic layer +23% in energy). The
 * projected-to-surface correction (mean cos) stays. */
#define PM_ESTIMATE_NO_HULL 0x100
/* OR'ed into an estimate's envelope: leave the farthest of k found photons out (it only defines
 * r), making a uniform density exact instead of bright by k / (k - 1) (used for the caustic
 * map, whose k is small: +2% at k = 50). */
#define PM_ESTIMATE_K_MINUS_1 0x200
#define PM_HULL_MIN 8
/* Convex hull area of n 2D points (xy interleaved in p, sorted in place; work holds 2 n floats);
 * *vertices receives the hull's vertex count. Exposed for tests. */
float pm_hull_area(float *p, int n, float *work, int *vertices);
/* A lower bound on that area without a sort (the hull of the extreme points in 16 directions);
 * the estimate skips the hull when the bound already rules it out. Exposed for tests. */
float pm_hull_area_lower_bound(const float *p, int n);

/* c_W above (exposed for tests and for integrators that splat with the same kernels). */
float pm_filter_normalisation(int filter, float cone_k);

#endif
