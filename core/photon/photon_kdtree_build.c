/* photon_kdtree_build.c — builds the photon map: a left-balanced kd-tree in heap order
 * (Jensen 2001, "balance"), plus the map's lifetime and accessors.
 *
 * Each subtree of m photons takes the median along its axis of largest extent; the median's
 * rank is chosen so that the left subtree is exactly the left part of a complete binary tree,
 * which makes the heap array dense (no holes, no pointers). Selection is an introselect:
 * median-of-3 Hoare partitioning (it stops on keys equal to the pivot, so all-equal and
 * duplicate-heavy inputs split evenly and stay linear), with a heapsort fallback when a
 * segment fails to shrink fast enough. The tree is built with an explicit stack (depth is at
 * most 31 for 2^31 photons), so no input can exhaust the call stack. Everything is a pure
 * function of the input order; the threaded build only hands whole subtrees to threads, and
 * each subtree is built by the same code on disjoint memory, so it gives the same bytes. */
#include <pthread.h>
#include <stdlib.h>

#include "photon_map_internal.h"

static inline void swap_ph(pm_photon *a, pm_photon *b)
{
    pm_photon t = *a;
    *a = *b;
    *b = t;
}

static inline int ilog2_sz(size_t v) { return v ? 63 - __builtin_clzll((unsigned long long)v) : 0; }

static void insertion_sort(pm_photon *w, size_t m, int a)
{
    for (size_t i = 1; i < m; i++) {
        pm_photon v = w[i];
        float k = v.pos[a];
        size_t j = i;
        while (j > 0 && k < w[j - 1].pos[a]) {
            w[j] = w[j - 1];
            j--;
        }
        w[j] = v;
    }
}

static void sift_down(pm_photon *w, size_t root, size_t m, int a)
{
    pm_photon v = w[root];
    size_t i = root;
    for (;;) {
        size_t c = 2 * i + 1;
        if (c >= m) break;
        if (c + 1 < m && w[c].pos[a] < w[c + 1].pos[a]) c++;
        if (!(v.pos[a] < w[c].pos[a])) break;
        w[i] = w[c];
        i = c;
    }
    w[i] = v;
}

/* The fallback: O(m log m) whatever the input. */
static void heap_sort(pm_photon *w, size_t m, int a)
{
    if (m < 2) return;
    for (size_t i = m / 2; i-- > 0;) sift_down(w, i, m, a);
    for (size_t end = m - 1; end > 0; end--) {
        swap_ph(&w[0], &w[end]);
        sift_down(w, 0, end, a);
    }
}

/* Swap the median of keys at i, j, k into position r. */
static inline void median_to(pm_photon *w, size_t r, size_t i, size_t j, size_t k, int a)
{
    float ki = w[i].pos[a], kj = w[j].pos[a], kk = w[k].pos[a];
    size_t med;
    if (ki < kj)
        med = kj < kk ? j : (ki < kk ? k : i);
    else
        med = ki < kk ? i : (kj < kk ? k : j);
    swap_ph(&w[r], &w[med]);
}

/* Partition [first, last) around pv (an element equal to pv lies before first and one >= pv
 * inside, so the scans need no bounds checks). Returns cut: keys in [first, cut) <= pv <= keys
 * in [cut, last). */
static inline size_t partition(pm_photon *w, size_t first, size_t last, float pv, int a)
{
    for (;;) {
        while (w[first].pos[a] < pv) first++;
        last--;
        while (pv < w[last].pos[a]) last--;
        if (!(first < last)) return first;
        swap_ph(&w[first], &w[last]);
        first++;
    }
}

/* Reorder w[lo, hi) so that w[nth] holds the element of that rank along axis a, with nothing
 * greater before it and nothing smaller after it. */
static void select_nth(pm_photon *w, size_t lo, size_t hi, size_t nth, int a)
{
    int budget = 2 * ilog2_sz(hi - lo) + 4;
    while (hi - lo > 16) {
        if (budget-- <= 0) {
            heap_sort(w + lo, hi - lo, a);
            return;
        }
        median_to(w, lo, lo + 1, lo + (hi - lo) / 2, hi - 1, a);
        size_t cut = partition(w, lo + 1, hi, w[lo].pos[a], a);
        if (cut <= nth)
            lo = cut;
        else
            hi = cut;
    }
    insertion_sort(w + lo, hi - lo, a);
}

/* Size of the left subtree of a complete, left-filled binary tree of m nodes. */
static inline size_t left_size(size_t m)
{
    if (m <= 1) return 0;
    size_t p = (size_t)1 << ilog2_sz(m); /* 2^h, h = index of the last level */
    size_t last = m - (p - 1);           /* nodes on the last level */
    size_t half = p / 2;                 /* of which the left subtree holds at most this many */
    return (half - 1) + (last < half ? last : half);
}

typedef struct {
    uint32_t node, begin, end;
} build_seg;

/* Place the root of one segment; returns how many child segments were written to kids. */
static int split_segment(pm_photon *w, pm_photon *out, build_seg s, build_seg kids[2])
{
    uint32_t m = s.end - s.begin;
    if (m == 0) return 0;
    int axis = 0;
    if (m > 1) {
        float lo[3], hi[3];
        for (int a = 0; a < 3; a++) lo[a] = hi[a] = w[s.begin].pos[a];
        for (uint32_t i = s.begin + 1; i < s.end; i++) {
            for (int a = 0; a < 3; a++) {
                float v = w[i].pos[a];
                lo[a] = v < lo[a] ? v : lo[a];
                hi[a] = v > hi[a] ? v : hi[a];
            }
        }
        float ex = hi[0] - lo[0], ey = hi[1] - lo[1], ez = hi[2] - lo[2];
        axis = (ey > ex) ? 1 : 0;
        if (ez > (axis ? ey : ex)) axis = 2;
    }
    uint32_t pos = s.begin + (uint32_t)left_size(m);
    if (m > 1) select_nth(w, s.begin, s.end, pos, axis);
    pm_photon p = w[pos];
    p.flags = (uint8_t)((p.flags & PM_PHOTON_USER_MASK) | axis);
    out[s.node] = p;
    int nk = 0;
    if (pos > s.begin) kids[nk++] = (build_seg){2 * s.node + 1, s.begin, pos};
    if (pos + 1 < s.end) kids[nk++] = (build_seg){2 * s.node + 2, pos + 1, s.end};
    return nk;
}

static void build_subtree(pm_photon *w, pm_photon *out, build_seg root)
{
    build_seg stack[128]; /* holds at most depth + 1 <= 33 segments */
    int sp = 0;
    stack[sp++] = root;
    while (sp > 0) {
        build_seg kids[2];
        int nk = split_segment(w, out, stack[--sp], kids);
        /* right first so the left subtree is built first (any order gives the same tree) */
        for (int i = nk - 1; i >= 0; i--) stack[sp++] = kids[i];
    }
}

typedef struct {
    pm_photon *w, *out;
    const build_seg *segs;
    int nsegs, stride, first;
} build_job;

static void *build_worker(void *arg)
{
    build_job *j = arg;
    for (int i = j->first; i < j->nsegs; i += j->stride) build_subtree(j->w, j->out, j->segs[i]);
    return NULL;
}

enum { PM_BUILD_MAX_THREADS = 64, PM_BUILD_PAR_MIN = 65536 };

pm_photon_map *pm_photon_map_build_threads(const pm_photon *photons, size_t n, int nthreads)
{
    if (n > PM_PHOTON_MAP_MAX || (n > 0 && !photons)) return NULL;
    pm_photon_map *m = calloc(1, sizeof *m);
    pm_photon *w = NULL;
    if (!m) goto err;
    m->lo[0] = m->lo[1] = m->lo[2] = INFINITY;
    m->hi[0] = m->hi[1] = m->hi[2] = -INFINITY;
    if (n == 0) return m;

    /* Working copy without photons at non-finite positions (they would break the ordering). */
    w = malloc(n * sizeof *w);
    if (!w) goto err;
    uint32_t cnt = 0;
    for (size_t i = 0; i < n; i++) {
        const pm_photon *p = &photons[i];
        if (!isfinite(p->pos[0]) || !isfinite(p->pos[1]) || !isfinite(p->pos[2])) continue;
        w[cnt++] = *p;
        for (int a = 0; a < 3; a++) {
            m->lo[a] = fminf(m->lo[a], p->pos[a]);
            m->hi[a] = fmaxf(m->hi[a], p->pos[a]);
        }
    }
    m->n = cnt;
    if (cnt == 0) {
        free(w);
        return m;
    }
    m->ph = malloc((size_t)cnt * sizeof *m->ph);
    if (!m->ph) goto err;

    if (nthreads > PM_BUILD_MAX_THREADS) nthreads = PM_BUILD_MAX_THREADS;
    if (nthreads <= 1 || cnt < PM_BUILD_PAR_MIN) {
        build_subtree(w, m->ph, (build_seg){0, 0, cnt});
    } else {
        /* Split the top levels on this thread until there are ~2 subtrees per thread, then
         * hand the subtrees out round-robin. */
        build_seg segs[4 * PM_BUILD_MAX_THREADS], next[4 * PM_BUILD_MAX_THREADS];
        int ns = 1;
        segs[0] = (build_seg){0, 0, cnt};
        while (ns < 2 * nthreads) {
            int nn = 0;
            for (int i = 0; i < ns; i++) nn += split_segment(w, m->ph, segs[i], &next[nn]);
            for (int i = 0; i < nn; i++) segs[i] = next[i];
            ns = nn;
            if (ns == 0) break;
        }
        pthread_t tid[PM_BUILD_MAX_THREADS];
        build_job jobs[PM_BUILD_MAX_THREADS];
        bool started[PM_BUILD_MAX_THREADS] = {false};
        for (int t = 0; t < nthreads; t++)
            jobs[t] = (build_job){w, m->ph, segs, ns, nthreads, t};
        for (int t = 1; t < nthreads; t++)
            started[t] = pthread_create(&tid[t], NULL, build_worker, &jobs[t]) == 0;
        build_worker(&jobs[0]);
        for (int t = 1; t < nthreads; t++) {
            if (started[t])
                pthread_join(tid[t], NULL);
            else
                build_worker(&jobs[t]); /* could not start a thread: do its share here */
        }
    }
    free(w);
    return m;
err:
    free(w);
    pm_photon_map_free(m);
    return NULL;
}

pm_photon_map *pm_photon_map_build(const pm_photon *photons, size_t n)
{
    return pm_photon_map_build_threads(photons, n, 1);
}

void pm_photon_map_free(pm_photon_map *m)
{
    if (!m) return;
    free(m->ph);
    free(m);
}

size_t pm_photon_map_count(const pm_photon_map *m) { return m ? m->n : 0; }

size_t pm_photon_map_bytes(const pm_photon_map *m)
{
    return m ? sizeof *m + (size_t)m->n * sizeof(pm_photon) : 0;
}

const pm_photon *pm_photon_map_photons(const pm_photon_map *m) { return m ? m->ph : NULL; }

void pm_photon_map_bounds(const pm_photon_map *m, float3 *lo, float3 *hi)
{
    if (!m) {
        *lo = f3s(INFINITY);
        *hi = f3s(-INFINITY);
        return;
    }
    *lo = f3(m->lo[0], m->lo[1], m->lo[2]);
    *hi = f3(m->hi[0], m->hi[1], m->hi[2]);
}
