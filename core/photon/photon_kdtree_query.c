/* photon_kdtree_query.c — queries on the photon map: k nearest neighbours (plain, or for a
 * surface point with the back-face test, the stored-normal test and the sphere/disc envelope) and the fixed-radius
 * visit, plus the per-thread query scratch.
 *
 * The traversal is iterative with a fixed 64-entry stack (depth <= 31). Descending, each inner
 * node pushes (node, far child, squared distance to its plane); popping an entry whose plane
 * is nearer than the current search radius tests the node's own photon (it lies on the plane,
 * so it can only be inside if the plane is) and then descends into the far child. Found
 * photons go into a bounded max-heap of (d2, index) in the caller's scratch: filled without
 * ordering until k are found, heapified once, then replace-the-root + sift-down, with the
 * search radius shrinking to the root's distance (Jensen 2001, "locate_photons"). The three
 * variants share one always-inlined body specialised on a compile-time mode, so the hot loop
 * has no function pointers and no mode branches. */
#include <stdlib.h>

#include "photon_map_internal.h"
#include "pm_pool.h"
#include "pm_render.h"

pm_status pm_knn_scratch_init(pm_knn_scratch *s, int kmax, pm_error *err)
{
    s->kmax = 0;
    s->count = 0;
    s->r2 = 0.0f;
    s->heap = NULL;
    s->pts = NULL;
    if (kmax < 1 || kmax > (1 << 24))
        return pm_error_set(err, PM_ERR_INVALID, "", "photon lookup count %d outside [1, %d]", kmax, 1 << 24);
    s->heap = pm_alloc_lines((size_t)kmax + 1, sizeof *s->heap); /* its own cache lines */
    s->pts = pm_alloc_lines(4 * ((size_t)kmax + 1), sizeof *s->pts);
    if (!s->heap || !s->pts) {
        free(s->heap);
        free(s->pts);
        s->heap = NULL;
        s->pts = NULL;
        return pm_error_set(err, PM_ERR_NOMEM, "", "no memory for a %d-photon lookup", kmax);
    }
    s->kmax = kmax;
    return PM_OK;
}

void pm_knn_scratch_release(pm_knn_scratch *s)
{
    if (!s) return;
    free(s->heap);
    free(s->pts);
    s->heap = NULL;
    s->pts = NULL;
    s->kmax = 0;
    s->count = 0;
}

/* Max-heap on d2, 1-based, size k: put e at the root's place and restore the order. */
static inline void heap_replace_root(pm_knn_entry *h, int k, pm_knn_entry e)
{
    int j = 1;
    for (;;) {
        int c = 2 * j;
        if (c > k) break;
        if (c < k && h[c + 1].d2 > h[c].d2) c++;
        if (h[c].d2 <= e.d2) break;
        h[j] = h[c];
        j = c;
    }
    h[j] = e;
}

static inline void heap_sift(pm_knn_entry *h, int k, int j)
{
    pm_knn_entry e = h[j];
    for (;;) {
        int c = 2 * j;
        if (c > k) break;
        if (c < k && h[c + 1].d2 > h[c].d2) c++;
        if (h[c].d2 <= e.d2) break;
        h[j] = h[c];
        j = c;
    }
    h[j] = e;
}

enum { KNN_PLAIN = 0, KNN_SPHERE = 1, KNN_DISC = 2 };

/* pm_region_contains with the sector lookup (an atan2f) only where it matters: rin2 and rout2
 * are the least and the greatest of the sectors' squared radii, so a photon nearer than the
 * first is inside whatever its sector and one not nearer than the second is outside (the same
 * answer, NaN included: outside). */
static inline bool region_contains(const pm_region *g, float rin2, float rout2, float dx, float dy, float dz)
{
    float a = dx * g->s.x + dy * g->s.y + dz * g->s.z, b = dx * g->t.x + dy * g->t.y + dz * g->t.z;
    float q = a * a + b * b;
    if (q < rin2) return true;
    if (!(q < rout2)) return false;
    return q < g->r2[pm_region_sector(a, b)];
}

#define INV_DISC_T2 (1.0f / (PM_DISC_THICKNESS * PM_DISC_THICKNESS))

typedef struct {
    uint32_t node, far;
    float d2;
} knn_frame;

static inline __attribute__((always_inline)) int knn_core(const pm_photon *restrict ph, uint32_t n, float3 x,
                                                          float3 nrm, int k, float maxd2, pm_knn_entry *restrict heap,
                                                          const int mode, const pm_region *reg,
                                                          float rin2, float rout2, float *r2_out)
{
    const float q[3] = {x.x, x.y, x.z};
    /* The disc region {max(t, |h|/T) < R} lies inside the ball of radius R sqrt(1 + T^2). */
    const float prune = mode == KNN_DISC ? 1.0f + PM_DISC_THICKNESS * PM_DISC_THICKNESS : 1.0f;
    float limit = maxd2; /* squared search radius in the ranking metric */
    float plimit = limit * prune;
    int found = 0;
    knn_frame stack[64];
    int sp = 0;
    uint32_t node = 0;

#define KNN_TEST(idx)                                                                                  \
    do {                                                                                               \
        const pm_photon *p_ = ph + (idx);                                                              \
        float dx_ = p_->pos[0] - q[0], dy_ = p_->pos[1] - q[1], dz_ = p_->pos[2] - q[2];                \
        float d2_ = dx_ * dx_ + dy_ * dy_ + dz_ * dz_;                                                 \
        if (mode == KNN_DISC) {                                                                        \
            if (!(d2_ < plimit)) break;                                                                \
            float h_ = dx_ * nrm.x + dy_ * nrm.y + dz_ * nrm.z;                                        \
            float h2_ = h_ * h_;                                                                       \
            float t2_ = d2_ - h2_;                                                                     \
            h2_ *= INV_DISC_T2;                                                                        \
            d2_ = t2_ > h2_ ? t2_ : h2_;                                                               \
        }                                                                                              \
        if (!(d2_ < limit)) break;                                                                     \
        if (mode != KNN_PLAIN) {                                                                       \
            float st_ = pm_dir_sin_theta[p_->theta];                                                   \
            float c_ = st_ * (pm_dir_cos_phi[p_->phi] * nrm.x + pm_dir_sin_phi[p_->phi] * nrm.y) +     \
                       pm_dir_cos_theta[p_->theta] * nrm.z;                                            \
            if (!(c_ > 0.0f)) break;                                                                   \
            if (!pm_photon_on_surface(p_, x, nrm)) break;                                              \
        }                                                                                              \
        if (reg && !region_contains(reg, rin2, rout2, dx_, dy_, dz_)) break;                           \
        pm_knn_entry e_ = {d2_, (idx)};                                                                \
        if (found < k) {                                                                               \
            heap[++found] = e_;                                                                        \
            if (found == k) {                                                                          \
                for (int j_ = k / 2; j_ >= 1; j_--) heap_sift(heap, k, j_);                            \
                limit = heap[1].d2;                                                                    \
                plimit = limit * prune;                                                                \
            }                                                                                          \
        } else {                                                                                       \
            heap_replace_root(heap, k, e_);                                                            \
            limit = heap[1].d2;                                                                        \
            plimit = limit * prune;                                                                    \
        }                                                                                              \
    } while (0)

    if (n == 0 || k <= 0) goto done;
    for (;;) {
        /* Descend towards the query, remembering the far sides. */
        while (node < n) {
            uint32_t l = 2 * node + 1;
            if (l >= n) {
                KNN_TEST(node);
                break;
            }
            const pm_photon *p = ph + node;
            int a = p->flags & PM_PHOTON_AXIS_MASK;
            float d = q[a] - p->pos[a];
            uint32_t nearc = d < 0.0f ? l : l + 1;
            stack[sp].node = node;
            stack[sp].far = (2 * l + 1) - nearc;
            stack[sp].d2 = d * d;
            sp++;
            /* the near child was requested one step ago; ask for its children now (a point
             * kd-tree's descent is a chain of dependent loads; measured ~10% faster) */
            if (2 * (size_t)nearc + 1 < n) __builtin_prefetch(ph + 2 * (size_t)nearc + 1);
            node = nearc; /* may be missing (only a left child): then back up */
        }
        /* Back up to the nearest pending plane that is still within the radius; its far
         * child may be missing, in which case the descent above does nothing. */
        for (;;) {
            if (sp == 0) goto done;
            knn_frame *f = &stack[--sp];
            if (f->d2 < plimit) {
                KNN_TEST(f->node);
                node = f->far;
                break;
            }
        }
    }
#undef KNN_TEST
done:
    if (found == k && k > 0)
        *r2_out = heap[1].d2;
    else if (isinf(maxd2) && found > 0) {
        /* Unbounded search with fewer than k photons in the whole map: the farthest one. */
        float r2 = 0.0f;
        for (int i = 1; i <= found; i++) r2 = heap[i].d2 > r2 ? heap[i].d2 : r2;
        *r2_out = r2;
    } else
        *r2_out = maxd2;
    return found;
}

static inline int clamp_k(int k, const pm_knn_scratch *s) { return k > s->kmax ? s->kmax : k; }

static inline float max_r2(float max_radius)
{
    return max_radius > 0.0f ? max_radius * max_radius : 0.0f; /* NaN and <= 0: empty ball */
}

int pm_photon_map_knn(const pm_photon_map *m, float3 x, int k, float max_radius, pm_knn_scratch *s, float *r2)
{
    float rr;
    uint32_t n = m ? m->n : 0;
    s->count = knn_core(n ? m->ph : NULL, n, x, f3s(0.0f), clamp_k(k, s), max_r2(max_radius), s->heap, KNN_PLAIN,
                        NULL, 0.0f, 0.0f, &rr);
    s->r2 = rr;
    if (r2) *r2 = rr;
    return s->count;
}

/* The surface and region lookups: one body, inlined into each (a NULL reg stays a constant). */
static inline __attribute__((always_inline)) int knn_envelope(const pm_photon_map *m, float3 x, float3 nrm, int k,
                                                              float max_radius, int envelope, const pm_region *reg,
                                                              pm_knn_scratch *s, float *r2)
{
    float rr;
    uint32_t n = m ? m->n : 0;
    const pm_photon *ph = n ? m->ph : NULL;
    k = clamp_k(k, s);
    float md2 = max_r2(max_radius);
    float rin2 = 0.0f, rout2 = 0.0f;
    if (reg) {
        bool nan = false;
        rin2 = INFINITY, rout2 = -INFINITY;
        for (int j = 0; j < PM_REGION_SECTORS; j++) {
            float r = reg->r2[j];
            nan |= isnan(r);
            rin2 = r < rin2 ? r : rin2;
            rout2 = r > rout2 ? r : rout2;
        }
        if (nan) rin2 = -INFINITY, rout2 = INFINITY; /* a NaN radius: every photon takes the sector test */
    }
    if (envelope == PM_ENVELOPE_DISC)
        s->count = knn_core(ph, n, x, nrm, k, md2, s->heap, KNN_DISC, reg, rin2, rout2, &rr);
    else
        s->count = knn_core(ph, n, x, nrm, k, md2, s->heap, KNN_SPHERE, reg, rin2, rout2, &rr);
    s->r2 = rr;
    if (r2) *r2 = rr;
    return s->count;
}

int pm_photon_map_knn_surface(const pm_photon_map *m, float3 x, float3 nrm, int k, float max_radius, int envelope,
                              pm_knn_scratch *s, float *r2)
{
    return knn_envelope(m, x, nrm, k, max_radius, envelope, NULL, s, r2);
}

int pm_photon_map_knn_region(const pm_photon_map *m, float3 x, float3 nrm, int k, float max_radius, int envelope,
                             const pm_region *reg, pm_knn_scratch *s, float *r2)
{
    return knn_envelope(m, x, nrm, k, max_radius, envelope, reg, s, r2);
}

size_t pm_photon_map_range(const pm_photon_map *m, float3 x, float radius, pm_photon_visit_fn fn, void *ctx)
{
    if (!m || m->n == 0 || !fn) return 0;
    const float q[3] = {x.x, x.y, x.z};
    const float r2 = max_r2(radius);
    const pm_photon *ph = m->ph;
    const uint32_t n = m->n;
    uint32_t stack[64];
    int sp = 0;
    size_t calls = 0;
    uint32_t node = 0;
    /* Simpler than the k-NN walk: the radius is fixed, so each node is tested on the way
     * down and both children are visited whenever the plane is within the radius. */
    for (;;) {
        const pm_photon *p = ph + node;
        float dx = p->pos[0] - q[0], dy = p->pos[1] - q[1], dz = p->pos[2] - q[2];
        float d2 = dx * dx + dy * dy + dz * dz;
        if (d2 < r2) {
            fn(ctx, p, node, d2);
            calls++;
        }
        uint32_t l = 2 * node + 1;
        uint32_t next = n; /* none */
        if (l < n) {
            int a = p->flags & PM_PHOTON_AXIS_MASK;
            float d = q[a] - p->pos[a];
            uint32_t nearc = d < 0.0f ? l : l + 1, farc = (2 * l + 1) - nearc;
            if (d * d < r2 && farc < n) stack[sp++] = farc;
            if (nearc < n) next = nearc;
        }
        if (next < n) {
            node = next;
        } else {
            if (sp == 0) break;
            node = stack[--sp];
        }
    }
    return calls;
}
