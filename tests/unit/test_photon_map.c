/* test_photon_map.c — unit tests for core/photon/pm_photon_map.h: the 20-byte photon record
 * (RGBE power, 2-byte direction), the left-balanced kd-tree build (shape invariants,
 * determinism, degenerate inputs), k-NN against brute force on random, clustered, planar,
 * duplicate-heavy and tiny sets, the fixed-radius visit, and the density estimates (exact
 * irradiance for a uniform density with every filter and envelope, corner leakage, back faces,
 * curved surfaces). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "photon/pm_photon_map.h"
#include "photon/photon_trace_internal.h"
#include "pm_render.h"

/* ---- deterministic test randomness ---------------------------------------------------- */
typedef struct {
    uint64_t s;
} trng;
static uint64_t trng_u64(trng *r)
{
    uint64_t z = (r->s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}
static float trng_f(trng *r) { return (float)(trng_u64(r) >> 40) * (1.0f / 16777216.0f); }
static float trng_gauss(trng *r)
{
    float u1 = trng_f(r) + 1e-7f, u2 = trng_f(r);
    return sqrtf(-2.0f * logf(u1)) * cosf(2.0f * PM_PI * u2);
}
static float3 trng_dir(trng *r)
{
    float z = 1.0f - 2.0f * trng_f(r), ph = 2.0f * PM_PI * trng_f(r), s = sqrtf(fmaxf(0.0f, 1.0f - z * z));
    return f3(s * cosf(ph), s * sinf(ph), z);
}
static float3 trng_hemi(trng *r, float3 n)
{
    float3 d = trng_dir(r);
    return f3_dot(d, n) < 0.0f ? f3_neg(d) : d;
}

static double angle_deg(float3 a, float3 b)
{
    double d = (double)a.x * b.x + (double)a.y * b.y + (double)a.z * b.z;
    double la = sqrt((double)a.x * a.x + (double)a.y * a.y + (double)a.z * a.z);
    double lb = sqrt((double)b.x * b.x + (double)b.y * b.y + (double)b.z * b.z);
    d /= la * lb;
    if (d > 1.0) d = 1.0;
    if (d < -1.0) d = -1.0;
    return acos(d) * 180.0 / M_PI;
}

/* ---- record ------------------------------------------------------------------------------ */
static void test_record_layout(void **state)
{
    (void)state;
    assert_true(sizeof(pm_photon) <= 20);
    assert_int_equal(offsetof(pm_photon, rgbe), 12);
    assert_int_equal(offsetof(pm_photon, theta), 16);
    assert_int_equal(offsetof(pm_photon, phi), 17);
    assert_int_equal(offsetof(pm_photon, flags), 18);
}

static void test_rgbe_roundtrip(void **state)
{
    (void)state;
    trng r = {1};
    double worst_max = 0.0, worst_near = 0.0;
    for (int i = 0; i < 200000; i++) {
        float scale = powf(10.0f, -8.0f + 16.0f * trng_f(&r));
        rgb c = f3(scale * trng_f(&r), scale * trng_f(&r), scale * trng_f(&r));
        uint8_t e[4];
        pm_rgbe_encode(c, e);
        rgb d = pm_rgbe_decode(e);
        float m = f3_maxc(c);
        if (m <= 0.0f) continue;
        for (int ch = 0; ch < 3; ch++) {
            double cv = f3_get(c, ch), dv = f3_get(d, ch);
            double abs_err = fabs(dv - cv);
            /* half a mantissa step of the largest channel (m / 256; a hair more when rounding carried
             * the largest channel into the next exponent) */
            assert_true(abs_err <= m / 255.0);
            if (cv == m && abs_err / cv > worst_max) worst_max = abs_err / cv;
            if (cv >= 0.5 * m && abs_err / cv > worst_near) worst_near = abs_err / cv;
        }
    }
    print_message("rgbe: worst rel err of largest channel %.4f%%, of channels >= max/2 %.4f%%\n",
                  100 * worst_max, 100 * worst_near);
    assert_true(worst_max < 0.01);
    assert_true(worst_near < 0.01);
    assert_true(worst_max <= 1.0 / 256.0 + 1e-6);

    uint8_t e[4];
    /* black, negative, NaN */
    pm_rgbe_encode(f3(0, 0, 0), e);
    assert_int_equal(e[3], 0);
    assert_true(f3_is_zero(pm_rgbe_decode(e)));
    pm_rgbe_encode(f3(-1.0f, NAN, 0.0f), e);
    assert_true(f3_is_zero(pm_rgbe_decode(e)));
    pm_rgbe_encode(f3(-1.0f, 2.0f, NAN), e);
    rgb d = pm_rgbe_decode(e);
    assert_true(d.x == 0.0f && d.y == 2.0f && d.z == 0.0f);
    /* powers of two and their neighbours are exact; rounding carries into the exponent */
    pm_rgbe_encode(f3(1.0f, 0.5f, 0.25f), e);
    d = pm_rgbe_decode(e);
    assert_true(d.x == 1.0f && d.y == 0.5f && d.z == 0.25f);
    pm_rgbe_encode(f3(0.99999f, 0.0f, 0.0f), e);
    d = pm_rgbe_decode(e);
    assert_true(d.x == 1.0f);
    assert_true(e[0] == 128);
    /* huge saturates, tiny flushes, infinity saturates */
    pm_rgbe_encode(f3(INFINITY, 1.0f, 0.0f), e);
    d = pm_rgbe_decode(e);
    assert_true(isfinite(d.x) && d.x > 1e38f);
    pm_rgbe_encode(f3(1e-39f, 0.0f, 0.0f), e);
    d = pm_rgbe_decode(e);
    assert_true(d.x < 2e-39f);
    /* small exponents (denormal scale) decode correctly */
    pm_rgbe_encode(f3(1e-37f, 0.0f, 0.0f), e);
    d = pm_rgbe_decode(e);
    assert_true(fabsf(d.x - 1e-37f) <= 1e-37f / 100.0f);
}

static void test_dir_roundtrip(void **state)
{
    (void)state;
    trng r = {2};
    double worst = 0.0;
    float3 special[] = {f3(0, 0, 1),  f3(0, 0, -1), f3(1, 0, 0),  f3(-1, 0, 0),      f3(0, 1, 0),
                        f3(0, -1, 0), f3(1, 1, 1),  f3(-1, -1e-7f, 0.3f), f3(1e-6f, 0, 1), f3(0, 1e-6f, -1)};
    int ns = (int)(sizeof special / sizeof special[0]);
    for (int i = 0; i < 200000 + ns; i++) {
        float3 w = i < ns ? f3_norm(special[i]) : trng_dir(&r);
        uint8_t t, p;
        pm_dir_encode(w, &t, &p);
        float3 d = pm_dir_decode(t, p);
        assert_true(fabsf(f3_len(d) - 1.0f) < 1e-5f);
        double a = angle_deg(w, d);
        if (a > worst) worst = a;
    }
    print_message("direction: worst angle error %.3f deg\n", worst);
    assert_true(worst < 2.0);
    /* a non-unit input is normalised; zero does not crash */
    uint8_t t, p;
    pm_dir_encode(f3(0, 0, 5), &t, &p);
    assert_true(angle_deg(pm_dir_decode(t, p), f3(0, 0, 1)) < 1.0);
    pm_dir_encode(f3(0, 0, 0), &t, &p);
}

static void test_photon_make(void **state)
{
    (void)state;
    trng r = {3};
    for (int i = 0; i < 1000; i++) {
        float3 pos = f3(1e4f * trng_gauss(&r), trng_gauss(&r), 1e-4f * trng_gauss(&r));
        rgb pw = f3(trng_f(&r), trng_f(&r) + 0.5f, trng_f(&r) + 0.5f);
        float3 wi = trng_dir(&r);
        pm_photon p = pm_photon_make(pos, pw, f3_scale(wi, 3.0f), PM_PHOTON_CAUSTIC | 0x3);
        float3 q = pm_photon_pos(&p);
        assert_true(q.x == pos.x && q.y == pos.y && q.z == pos.z);
        assert_true(fabsf(pm_photon_power(&p).y - pw.y) / pw.y < 0.01f);
        assert_true(angle_deg(pm_photon_dir(&p), wi) < 2.0);
        assert_int_equal(p.flags, PM_PHOTON_CAUSTIC); /* axis bits are the build's */
    }
}

/* ---- photon sets ------------------------------------------------------------------------ */
enum { SET_RANDOM, SET_CLUSTERED, SET_PLANAR, SET_DUPLICATES, SET_COUNT };
static const char *set_name[] = {"random", "clustered", "planar", "duplicates"};

static pm_photon *make_set(int kind, size_t n, uint64_t seed)
{
    trng r = {seed};
    pm_photon *ph = malloc(n * sizeof *ph);
    float3 centres[5];
    for (int c = 0; c < 5; c++) centres[c] = f3(trng_f(&r), trng_f(&r), trng_f(&r));
    float3 dups[20];
    for (int c = 0; c < 20; c++) dups[c] = f3(trng_f(&r), trng_f(&r), trng_f(&r));
    for (size_t i = 0; i < n; i++) {
        float3 p;
        switch (kind) {
        case SET_CLUSTERED: {
            float3 c = centres[trng_u64(&r) % 5];
            float s = 0.01f + 0.02f * (float)(i % 3);
            p = f3(c.x + s * trng_gauss(&r), c.y + s * trng_gauss(&r), c.z + s * trng_gauss(&r));
            break;
        }
        case SET_PLANAR: p = f3(trng_f(&r), trng_f(&r), 0.0f); break;
        case SET_DUPLICATES:
            p = (trng_u64(&r) % 10 == 0) ? f3(trng_f(&r), trng_f(&r), trng_f(&r)) : dups[trng_u64(&r) % 20];
            break;
        default: p = f3(trng_f(&r), trng_f(&r), trng_f(&r)); break;
        }
        ph[i] = pm_photon_make(p, f3(1.0f, 1.0f, 1.0f), trng_dir(&r), (i & 1) ? PM_PHOTON_DIRECT : 0);
    }
    return ph;
}

static int cmp_bytes20(const void *a, const void *b) { return memcmp(a, b, sizeof(pm_photon)); }

/* kd property: every node lies on the correct side of every ancestor's plane. */
static void check_tree(const pm_photon_map *m)
{
    const pm_photon *ph = pm_photon_map_photons(m);
    size_t n = pm_photon_map_count(m);
    for (size_t i = 1; i < n; i++) {
        size_t c = i;
        while (c > 0) {
            size_t parent = (c - 1) / 2;
            int a = ph[parent].flags & PM_PHOTON_AXIS_MASK;
            assert_true(a <= 2);
            if (c == 2 * parent + 1)
                assert_true(ph[i].pos[a] <= ph[parent].pos[a]);
            else
                assert_true(ph[i].pos[a] >= ph[parent].pos[a]);
            c = parent;
        }
    }
}

static void test_build_invariants(void **state)
{
    (void)state;
    for (int kind = 0; kind < SET_COUNT; kind++) {
        size_t n = 30001;
        pm_photon *in = make_set(kind, n, 10 + kind);
        pm_photon_map *m = pm_photon_map_build(in, n);
        assert_non_null(m);
        assert_int_equal(pm_photon_map_count(m), n);
        assert_true(pm_photon_map_bytes(m) >= n * sizeof(pm_photon));
        check_tree(m);
        /* same multiset of records, ignoring the axis bits */
        pm_photon *a = malloc(n * sizeof *a), *b = malloc(n * sizeof *b);
        memcpy(a, in, n * sizeof *a);
        memcpy(b, pm_photon_map_photons(m), n * sizeof *b);
        for (size_t i = 0; i < n; i++) b[i].flags &= PM_PHOTON_USER_MASK;
        qsort(a, n, sizeof *a, cmp_bytes20);
        qsort(b, n, sizeof *b, cmp_bytes20);
        assert_memory_equal(a, b, n * sizeof *a);
        /* deterministic, and the threaded build gives the same bytes */
        for (int t = 1; t <= 4; t++) {
            pm_photon_map *m2 = pm_photon_map_build_threads(in, n, t);
            assert_non_null(m2);
            assert_memory_equal(pm_photon_map_photons(m), pm_photon_map_photons(m2), n * sizeof(pm_photon));
            pm_photon_map_free(m2);
        }
        free(a);
        free(b);
        pm_photon_map_free(m);
        free(in);
    }
    /* every size up to 70: the left-balanced shape stays a valid kd-tree */
    pm_photon *in = make_set(SET_RANDOM, 70, 99);
    for (size_t n = 0; n <= 70; n++) {
        pm_photon_map *m = pm_photon_map_build(in, n);
        assert_non_null(m);
        assert_int_equal(pm_photon_map_count(m), n);
        check_tree(m);
        pm_photon_map_free(m);
    }
    /* non-finite positions are dropped */
    in[3].pos[1] = NAN;
    in[7].pos[0] = INFINITY;
    pm_photon_map *m = pm_photon_map_build(in, 70);
    assert_int_equal(pm_photon_map_count(m), 68);
    check_tree(m);
    pm_photon_map_free(m);
    free(in);
    pm_photon_map_free(NULL);
}

/* ---- brute force k-NN ------------------------------------------------------------------- */
enum { Q_PLAIN, Q_SPHERE, Q_DISC };
typedef struct {
    float d2;
    uint32_t index;
} bf_entry;
static int cmp_bf(const void *a, const void *b)
{
    const bf_entry *x = a, *y = b;
    if (x->d2 != y->d2) return x->d2 < y->d2 ? -1 : 1;
    return x->index < y->index ? -1 : (x->index > y->index);
}
static int cmp_float(const void *a, const void *b)
{
    float x = *(const float *)a, y = *(const float *)b;
    return x < y ? -1 : (x > y);
}
static int cmp_u32(const void *a, const void *b)
{
    uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)b;
    return x < y ? -1 : (x > y);
}

/* All candidate photons of a query in the given metric, sorted; returns how many. */
static size_t bf_all(const pm_photon *ph, size_t n, float3 x, float3 nrm, int mode, bf_entry *out)
{
    size_t c = 0;
    for (size_t i = 0; i < n; i++) {
        const pm_photon *p = ph + i;
        float dx = p->pos[0] - x.x, dy = p->pos[1] - x.y, dz = p->pos[2] - x.z;
        float d2 = dx * dx + dy * dy + dz * dz;
        if (mode != Q_PLAIN) {
            float st = pm_dir_sin_theta[p->theta];
            float cc = st * (pm_dir_cos_phi[p->phi] * nrm.x + pm_dir_sin_phi[p->phi] * nrm.y) +
                       pm_dir_cos_theta[p->theta] * nrm.z;
            if (!(cc > 0.0f)) continue;
        }
        if (mode == Q_DISC) {
            float h = dx * nrm.x + dy * nrm.y + dz * nrm.z;
            float h2 = h * h, t2 = d2 - h2;
            h2 *= 1.0f / (PM_DISC_THICKNESS * PM_DISC_THICKNESS);
            d2 = t2 > h2 ? t2 : h2;
        }
        out[c++] = (bf_entry){d2, (uint32_t)i};
    }
    qsort(out, c, sizeof *out, cmp_bf);
    return c;
}

static bool close_rel(float a, float b) { return fabsf(a - b) <= 1e-5f * fmaxf(fabsf(a), fabsf(b)) + 1e-30f; }

/* Compare one kd query (already in s) with the brute-force sorted list. */
static void check_knn(const bf_entry *all, size_t nall, int k, float maxr, const pm_knn_scratch *s, float r2)
{
    float maxd2 = maxr * maxr;
    size_t within = 0;
    while (within < nall && all[within].d2 < maxd2) within++;
    size_t expect = within < (size_t)k ? within : (size_t)k;
    assert_int_equal(s->count, (int)expect);
    float er2;
    if (expect == (size_t)k && k > 0)
        er2 = all[k - 1].d2;
    else if (isinf(maxd2) && expect > 0)
        er2 = all[expect - 1].d2;
    else
        er2 = maxd2;
    assert_true(close_rel(r2, er2) || (isinf(r2) && isinf(er2)));
    if (expect == 0) return;
    /* same distances */
    float *d = malloc(expect * sizeof *d);
    for (size_t i = 0; i < expect; i++) d[i] = s->heap[i + 1].d2;
    qsort(d, expect, sizeof *d, cmp_float);
    for (size_t i = 0; i < expect; i++) assert_true(close_rel(d[i], all[i].d2));
    free(d);
    /* same indices unless a tie straddles the k-th place */
    bool tie = expect < nall && close_rel(all[expect - 1].d2, all[expect].d2);
    if (!tie) {
        uint32_t *a = malloc(expect * sizeof *a), *b = malloc(expect * sizeof *b);
        for (size_t i = 0; i < expect; i++) {
            a[i] = s->heap[i + 1].index;
            b[i] = all[i].index;
        }
        qsort(a, expect, sizeof *a, cmp_u32);
        qsort(b, expect, sizeof *b, cmp_u32);
        assert_memory_equal(a, b, expect * sizeof *a);
        free(a);
        free(b);
    }
}

static void run_knn_checks(const pm_photon_map *m, trng *r, int nq, const int *ks, int nk, const float *radii,
                           int nr, bool surface)
{
    size_t n = pm_photon_map_count(m);
    const pm_photon *ph = pm_photon_map_photons(m);
    bf_entry *all = malloc((n + 1) * sizeof *all);
    pm_knn_scratch s;
    assert_int_equal(pm_knn_scratch_init(&s, 500, NULL), PM_OK);
    for (int q = 0; q < nq; q++) {
        float3 x;
        if (n > 0 && q % 3 == 0) { /* at a photon: exact zero distances and duplicates */
            x = pm_photon_pos(&ph[trng_u64(r) % n]);
        } else {
            x = f3(1.2f * trng_f(r) - 0.1f, 1.2f * trng_f(r) - 0.1f, 1.2f * trng_f(r) - 0.1f);
            if (q % 3 == 1) x.z = 0.0f;
        }
        float3 nrm = q % 4 == 0 ? f3(0, 0, 1) : trng_dir(r);
        for (int mode = 0; mode < (surface ? 3 : 1); mode++) {
            size_t nall = bf_all(ph, n, x, nrm, mode, all);
            for (int ik = 0; ik < nk; ik++) {
                for (int ir = 0; ir < nr; ir++) {
                    float r2;
                    if (mode == Q_PLAIN)
                        pm_photon_map_knn(m, x, ks[ik], radii[ir], &s, &r2);
                    else
                        pm_photon_map_knn_surface(m, x, nrm, ks[ik], radii[ir],
                                                  mode == Q_DISC ? PM_ENVELOPE_DISC : PM_ENVELOPE_SPHERE, &s, &r2);
                    assert_true(s.r2 == r2 || (isnan(s.r2) && isnan(r2)));
                    check_knn(all, nall, ks[ik], radii[ir], &s, r2);
                }
            }
        }
    }
    pm_knn_scratch_release(&s);
    free(all);
}

static void test_knn_vs_brute_force(void **state)
{
    (void)state;
    const int ks[] = {1, 50, 500};
    const float radii[] = {0.03f, 0.15f, INFINITY};
    for (int kind = 0; kind < SET_COUNT; kind++) {
        size_t n = 20000;
        pm_photon *in = make_set(kind, n, 100 + kind);
        pm_photon_map *m = pm_photon_map_build(in, n);
        trng r = {200 + (uint64_t)kind};
        run_knn_checks(m, &r, 24, ks, 3, radii, 3, true);
        print_message("k-NN == brute force: %s set (n = %zu), plain/sphere/disc\n", set_name[kind], n);
        pm_photon_map_free(m);
        free(in);
    }
}

static void test_knn_tiny(void **state)
{
    (void)state;
    const int ks[] = {1, 2, 3, 50};
    const float radii[] = {0.1f, 10.0f, INFINITY};
    pm_photon *in = make_set(SET_RANDOM, 5, 7);
    for (size_t n = 0; n <= 5; n++) {
        pm_photon_map *m = pm_photon_map_build(in, n);
        trng r = {300 + n};
        run_knn_checks(m, &r, 12, ks, 4, radii, 3, true);
        pm_photon_map_free(m);
    }
    free(in);
    /* k above the scratch's kmax is clamped; k <= 0 and radius <= 0 find nothing */
    pm_photon *big = make_set(SET_RANDOM, 1000, 8);
    pm_photon_map *m = pm_photon_map_build(big, 1000);
    pm_knn_scratch s;
    assert_int_equal(pm_knn_scratch_init(&s, 10, NULL), PM_OK);
    assert_int_equal(pm_photon_map_knn(m, f3(0.5f, 0.5f, 0.5f), 100, INFINITY, &s, NULL), 10);
    assert_int_equal(pm_photon_map_knn(m, f3(0.5f, 0.5f, 0.5f), 0, INFINITY, &s, NULL), 0);
    assert_int_equal(pm_photon_map_knn(m, f3(0.5f, 0.5f, 0.5f), 5, 0.0f, &s, NULL), 0);
    assert_int_equal(pm_photon_map_knn(m, f3(0.5f, 0.5f, 0.5f), 5, NAN, &s, NULL), 0);
    assert_int_equal(pm_photon_map_knn(m, f3(NAN, 0.5f, 0.5f), 5, 1.0f, &s, NULL), 0);
    assert_int_equal(pm_photon_map_knn(NULL, f3(0.5f, 0.5f, 0.5f), 5, 1.0f, &s, NULL), 0);
    pm_knn_scratch_release(&s);
    pm_error err;
    assert_int_equal(pm_knn_scratch_init(&s, 0, &err), PM_ERR_INVALID);
    pm_photon_map_free(m);
    free(big);
}

static double now_s(void) { return (double)pm_now_ns() * 1e-9; }

static void test_build_degenerate_large(void **state)
{
    (void)state;
    size_t n = 1000000;
    pm_photon *in = malloc(n * sizeof *in);
    pm_photon one = pm_photon_make(f3(0.25f, 0.5f, 0.75f), f3(1, 1, 1), f3(0, 0, 1), 0);
    for (size_t i = 0; i < n; i++) in[i] = one;
    double t0 = now_s();
    pm_photon_map *m = pm_photon_map_build(in, n);
    double t_same = now_s() - t0;
    assert_non_null(m);
    pm_knn_scratch s;
    assert_int_equal(pm_knn_scratch_init(&s, 50, NULL), PM_OK);
    float r2;
    assert_int_equal(pm_photon_map_knn(m, f3(0.25f, 0.5f, 0.75f), 50, 1.0f, &s, &r2), 50);
    assert_true(r2 == 0.0f);
    pm_photon_map_free(m);

    /* sorted along one axis, three distinct values, all on one line */
    for (size_t i = 0; i < n; i++) in[i].pos[0] = (float)i;
    t0 = now_s();
    m = pm_photon_map_build(in, n);
    double t_sorted = now_s() - t0;
    check_tree(m);
    pm_photon_map_free(m);
    for (size_t i = 0; i < n; i++) in[i].pos[0] = (float)(i % 3);
    t0 = now_s();
    m = pm_photon_map_build(in, n);
    double t_three = now_s() - t0;
    check_tree(m);
    assert_int_equal(pm_photon_map_knn(m, f3(1.0f, 0.5f, 0.75f), 50, 0.5f, &s, &r2), 50);
    pm_photon_map_free(m);
    pm_knn_scratch_release(&s);
    print_message("build 1e6: identical %.3f s, sorted line %.3f s, 3 distinct %.3f s\n", t_same, t_sorted, t_three);
    /* Not a speed target (that is make bench): a guard against a quadratic partition on equal
     * keys, which at 1e6 photons takes hours; n log n takes well under a second idle and a few
     * seconds under sanitizers on a loaded machine. */
    assert_true(t_same < 60.0);
    assert_true(t_sorted < 60.0);
    assert_true(t_three < 60.0);
    free(in);
}

/* ---- fixed radius ------------------------------------------------------------------------ */
typedef struct {
    size_t calls;
    uint64_t index_sum;
    const pm_photon *base;
    float3 x;
    bool ok;
} range_ctx;
static void range_cb(void *ctx, const pm_photon *p, uint32_t index, float d2)
{
    range_ctx *c = ctx;
    c->calls++;
    c->index_sum += index;
    if (p != c->base + index) c->ok = false;
    float dx = p->pos[0] - c->x.x, dy = p->pos[1] - c->x.y, dz = p->pos[2] - c->x.z;
    if (!close_rel(d2, dx * dx + dy * dy + dz * dz)) c->ok = false;
}

static void test_range_query(void **state)
{
    (void)state;
    for (int kind = 0; kind < SET_COUNT; kind++) {
        size_t n = 20000;
        pm_photon *in = make_set(kind, n, 400 + kind);
        pm_photon_map *m = pm_photon_map_build(in, n);
        const pm_photon *ph = pm_photon_map_photons(m);
        trng r = {500};
        for (int q = 0; q < 40; q++) {
            float3 x = f3(trng_f(&r), trng_f(&r), q % 2 ? 0.0f : trng_f(&r));
            float rad = 0.01f + 0.2f * trng_f(&r);
            range_ctx c = {0, 0, ph, x, true};
            size_t calls = pm_photon_map_range(m, x, rad, range_cb, &c);
            size_t bc = 0;
            uint64_t bs = 0;
            for (size_t i = 0; i < n; i++) {
                float dx = ph[i].pos[0] - x.x, dy = ph[i].pos[1] - x.y, dz = ph[i].pos[2] - x.z;
                if (dx * dx + dy * dy + dz * dz < rad * rad) {
                    bc++;
                    bs += i;
                }
            }
            assert_true(c.ok);
            assert_int_equal(calls, c.calls);
            assert_int_equal(c.calls, bc);
            assert_true(c.index_sum == bs);
        }
        pm_photon_map_free(m);
        free(in);
    }
}

/* ---- estimates ---------------------------------------------------------------------------- */
/* Photons of power `power` on a jittered grid (cell 1, one photon per cell) over
 * [-half, half]^2 of the plane z = 0 (or x = 0 if wall), direction from the given side. */
static size_t plane_photons(pm_photon *out, trng *r, int half, int wall_height, rgb power, float3 dir, bool random_hemi)
{
    size_t c = 0;
    if (wall_height == 0) {
        for (int i = -half; i < half; i++)
            for (int j = -half; j < half; j++) {
                float3 p = f3((float)i + trng_f(r), (float)j + trng_f(r), 0.0f);
                float3 w = random_hemi ? trng_hemi(r, dir) : dir;
                out[c++] = pm_photon_make(p, power, w, 0);
            }
    } else {
        for (int j = -half; j < half; j++)
            for (int k = 0; k < wall_height; k++) {
                float3 p = f3(0.0f, (float)j + trng_f(r), (float)k + trng_f(r));
                out[c++] = pm_photon_make(p, power, dir, 0);
            }
    }
    return c;
}

static rgb lambert_white(void *ctx, float3 wi)
{
    (void)wi;
    int *calls = ctx;
    (*calls)++;
    return f3s(PM_INV_PI);
}

static void test_filter_normalisation_integrals(void **state)
{
    (void)state;
    /* midpoint rule over u = t^2 in [0, 1] of the kernels as the estimator applies them */
    const double a = 0.918, b = 1.953;
    for (int f = PM_FILTER_NONE; f <= PM_FILTER_SIMPSON; f++) {
        for (float kc = 1.0f; kc <= 3.0f; kc += 1.0f) {
            double sum = 0.0;
            int steps = 200000;
            for (int i = 0; i < steps; i++) {
                double u = (i + 0.5) / steps, t = sqrt(u), w;
                switch (f) {
                case PM_FILTER_CONE: w = 1.0 - t / kc; break;
                case PM_FILTER_GAUSS: w = a * (1.0 - (1.0 - exp(-b * u / 2.0)) / (1.0 - exp(-b))); break;
                case PM_FILTER_SIMPSON: w = 3.0 * (1.0 - u) * (1.0 - u); break;
                default: w = 1.0; break;
                }
                sum += w / steps;
            }
            float c = pm_filter_normalisation(f, kc);
            assert_true(fabs(c - sum) < 1e-5);
            if (f == PM_FILTER_GAUSS && kc == 1.0f) print_message("gauss filter: integral over the disc = %.5f pi r^2\n", sum);
        }
    }
    /* cone k below 1 is treated as 1 */
    assert_true(fabsf(pm_filter_normalisation(PM_FILTER_CONE, 0.2f) - (1.0f / 3.0f)) < 1e-6f);
}

static void test_irradiance_uniform_plane(void **state)
{
    (void)state;
    int half = 110;
    size_t cap = (size_t)(2 * half) * (2 * half);
    pm_photon *ph = malloc(cap * sizeof *ph);
    trng r = {600};
    rgb power = f3(1.0f, 0.5f, 0.25f); /* 1 photon per unit area: E = power */
    size_t n = plane_photons(ph, &r, half, 0, power, f3(0, 0, 1), true);
    pm_photon_map *m = pm_photon_map_build(ph, n);
    pm_knn_scratch s;
    assert_int_equal(pm_knn_scratch_init(&s, 500, NULL), PM_OK);
    const int filters[] = {PM_FILTER_NONE, PM_FILTER_CONE, PM_FILTER_GAUSS, PM_FILTER_SIMPSON};
    const char *fname[] = {"none", "cone", "gauss", "simpson"};
    double worst = 0.0;
    for (int env = PM_ENVELOPE_SPHERE; env <= PM_ENVELOPE_DISC; env++) {
        for (int fi = 0; fi < 4; fi++) {
            for (float kc = 1.0f; kc <= (filters[fi] == PM_FILTER_CONE ? 2.0f : 1.0f); kc += 1.0f) {
                double mean = 0.0, wpt = 0.0;
                for (int q = 0; q < 12; q++) {
                    float3 x = f3(100.0f * trng_f(&r) - 50.0f, 100.0f * trng_f(&r) - 50.0f, 0.0f);
                    rgb e = pm_photon_irradiance(m, x, f3(0, 0, 1), 500, 100.0f, env, filters[fi], kc, &s);
                    assert_int_equal(s.count, 500);
                    for (int ch = 0; ch < 3; ch++) {
                        double rel = f3_get(e, ch) / f3_get(power, ch) - 1.0;
                        assert_true(fabs(rel) < 0.02);
                        if (fabs(rel) > wpt) wpt = fabs(rel);
                    }
                    mean += e.x / 12.0;
                }
                print_message("uniform plane: %s envelope, %s filter (k=%g): mean E %.4f (exact 1), worst point %.2f%%\n",
                              env == PM_ENVELOPE_DISC ? "disc" : "sphere", fname[fi], kc, mean, 100.0 * wpt);
                if (wpt > worst) worst = wpt;
            }
        }
    }
    /* radiance of a white Lambertian seen from above = E / pi, BRDF called once per photon */
    int calls = 0;
    rgb L = pm_photon_estimate(m, f3(3, -7, 0), f3(0, 0, 1), f3_norm(f3(1, 2, 3)), 500, 100.0f, PM_ENVELOPE_DISC,
                               PM_FILTER_CONE, 1.0f, lambert_white, &calls, &s);
    assert_int_equal(calls, 500);
    assert_true(fabsf(L.x * PM_PI - 1.0f) < 0.02f);
    /* radius-limited: fewer than k photons inside max_radius, divide by the max-radius disc */
    double mean = 0.0;
    for (int q = 0; q < 40; q++) {
        float3 x = f3(100.0f * trng_f(&r) - 50.0f, 100.0f * trng_f(&r) - 50.0f, 0.0f);
        rgb e = pm_photon_irradiance(m, x, f3(0, 0, 1), 500, 6.0f, PM_ENVELOPE_SPHERE, PM_FILTER_NONE, 1.0f, &s);
        assert_true(s.count < 500);
        assert_true(s.r2 == 36.0f);
        mean += e.x / 40.0;
    }
    print_message("uniform plane, radius-limited (r = 6): mean E %.4f\n", mean);
    assert_true(fabs(mean - 1.0) < 0.02);
    pm_knn_scratch_release(&s);
    pm_photon_map_free(m);
    free(ph);
}

static void test_corner_leak(void **state)
{
    (void)state;
    int half = 60, height = 60;
    size_t cap = (size_t)(2 * half) * (2 * half) + (size_t)(2 * half) * height;
    pm_photon *ph = malloc(cap * sizeof *ph);
    trng r = {700};
    size_t n = plane_photons(ph, &r, half, 0, f3s(1.0f), f3(0, 0, 1), true);
    /* the wall x = 0 is lit from +x; its photons come from up and to the right, so they pass the
     * floor's back-face test and only the envelope can keep them out */
    n += plane_photons(ph + n, &r, half, height, f3s(1.0f), f3_norm(f3(1, 0, 1)), false);
    pm_photon_map *m = pm_photon_map_build(ph, n);
    pm_knn_scratch s;
    assert_int_equal(pm_knn_scratch_init(&s, 500, NULL), PM_OK);
    const float deltas[] = {2.0f, 4.0f, 8.0f};
    for (int i = 0; i < 3; i++) {
        double es = 0.0, ed = 0.0;
        int nq = 8;
        for (int q = 0; q < nq; q++) {
            float3 x = f3(deltas[i], 30.0f * trng_f(&r) - 15.0f, 0.0f);
            es += pm_photon_irradiance(m, x, f3(0, 0, 1), 500, 100.0f, PM_ENVELOPE_SPHERE, PM_FILTER_NONE, 1, &s).x / nq;
            ed += pm_photon_irradiance(m, x, f3(0, 0, 1), 500, 100.0f, PM_ENVELOPE_DISC, PM_FILTER_NONE, 1, &s).x / nq;
        }
        print_message("corner, %g from the wall: sphere E %.3f, disc E %.3f (exact 1)\n", deltas[i], es, ed);
        /* the sphere leaks the wall's light; the disc keeps a sliver of it (the price of
         * accepting curved surfaces, see PM_DISC_CURVATURE) */
        assert_true(es - 1.0 > 0.2);
        assert_true(fabs(ed - 1.0) < 0.1);
        assert_true(fabs(ed - 1.0) < 0.5 * (es - 1.0));
        if (deltas[i] <= 4.0f) assert_true(fabs(ed - 1.0) < 0.2 * (es - 1.0));
    }
    pm_knn_scratch_release(&s);
    pm_photon_map_free(m);
    free(ph);
}

static void test_back_faces(void **state)
{
    (void)state;
    int half = 60;
    size_t cap = (size_t)(2 * half) * (2 * half);
    pm_photon *ph = malloc(cap * sizeof *ph);
    trng r = {800};
    size_t n = plane_photons(ph, &r, half, 0, f3s(1.0f), f3(0, 0, -1), true); /* all from below */
    pm_photon_map *m = pm_photon_map_build(ph, n);
    pm_knn_scratch s;
    assert_int_equal(pm_knn_scratch_init(&s, 500, NULL), PM_OK);
    for (int env = 0; env <= 1; env++) {
        rgb e = pm_photon_irradiance(m, f3(1, 2, 0), f3(0, 0, 1), 200, 100.0f, env, PM_FILTER_NONE, 1, &s);
        assert_true(f3_is_zero(e));
        assert_int_equal(s.count, 0);
        /* seen from below, the normal flips and the photons count */
        e = pm_photon_estimate(m, f3(1, 2, 0), f3(0, 0, 1), f3(0, 0, -1), 200, 100.0f, env, PM_FILTER_NONE, 1, NULL,
                               NULL, &s);
        assert_true(fabsf(e.x - 1.0f) < 0.03f);
    }
    pm_photon_map_free(m);
    /* half from above, half from below (alternating): only the lit half counts */
    for (size_t i = 0; i < n; i += 2) {
        float3 w = pm_photon_dir(&ph[i]);
        pm_dir_encode(f3(w.x, w.y, -w.z), &ph[i].theta, &ph[i].phi);
    }
    m = pm_photon_map_build(ph, n);
    rgb e = pm_photon_irradiance(m, f3(1, 2, 0), f3(0, 0, 1), 400, 100.0f, PM_ENVELOPE_DISC, PM_FILTER_NONE, 1, &s);
    print_message("two-sided plane: lit side E %.3f (exact 0.5)\n", e.x);
    assert_true(fabsf(e.x - 0.5f) < 0.02f);
    pm_knn_scratch_release(&s);
    pm_photon_map_free(m);
    free(ph);
}

/* The stored surface normal (issue 15): the 10-bit octahedral code, and the surface test. */
static void test_normal_codec(void **state)
{
    (void)state;
    trng r = {900};
    double worst = 0.0;
    for (int i = 0; i < 200000; i++) {
        float3 n = trng_dir(&r);
        double a = angle_deg(n, pm_normal_decode(pm_normal_encode(n)));
        if (a > worst) worst = a;
    }
    const float3 axes[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    for (int i = 0; i < 6; i++) {
        double a = angle_deg(axes[i], pm_normal_decode(pm_normal_encode(axes[i])));
        if (a > worst) worst = a;
    }
    print_message("normal codec: worst angle error %.2f degrees over 200006 directions\n", worst);
    assert_true(worst <= 7.6);
    /* the record: flag set, user flags kept, the build keeps the code, a zero normal means none */
    pm_photon p = pm_photon_make(f3(1, 2, 3), f3s(1.0f), f3(0, 0, 1), PM_PHOTON_CAUSTIC | PM_PHOTON_NORMAL | 0xc0);
    assert_int_equal(p.flags, PM_PHOTON_CAUSTIC); /* the normal bits are the setter's */
    float3 n = f3_norm(f3(-0.3f, 0.8f, -0.52f));
    pm_photon_set_normal(&p, n);
    assert_true(p.flags & PM_PHOTON_NORMAL);
    assert_true(p.flags & PM_PHOTON_CAUSTIC);
    assert_true(angle_deg(n, pm_normal_decode(pm_photon_normal_code(&p))) <= 7.6);
    pm_photon ph[3] = {p, p, p};
    ph[1].pos[0] = 5.0f;
    ph[2].pos[0] = -5.0f;
    pm_photon_map *m = pm_photon_map_build(ph, 3);
    for (size_t i = 0; i < 3; i++)
        assert_int_equal(pm_photon_normal_code(&pm_photon_map_photons(m)[i]), pm_photon_normal_code(&p));
    pm_photon_map_free(m);
    pm_photon_set_normal(&p, f3s(0.0f));
    assert_false(p.flags & PM_PHOTON_NORMAL);
    assert_true(pm_photon_on_surface(&p, f3(0, 0, 0), f3(0, 0, -1))); /* no normal: any surface */
    /* shadow-photon light tags: 16 bits, the power decodes as black */
    for (uint32_t l = 0; l < 65536; l += 97) {
        pm_photon_set_light(&p, l);
        assert_int_equal(pm_photon_light(&p), l);
        assert_true(f3_is_zero(pm_photon_power(&p)));
    }
    pm_photon_set_light(&p, 4095);
    assert_int_equal(pm_photon_light(&p), 4095);
}

/* The decode tables (filled before main) hold exactly what the decoders compute, for every
 * code, and the bits above the 10 of a code are ignored. */
static void test_normal_tables(void **state)
{
    (void)state;
    for (unsigned c = 0; c < 1024; c++) {
        float3 raw = pm_normal_decode_raw(c), unit = f3_norm(raw);
        assert_memory_equal(&pm_normal_raw_table[c], &raw, sizeof raw);
        float3 d = pm_normal_decode(c), hi = pm_normal_decode(c | 0xfc00u);
        assert_memory_equal(&d, &unit, sizeof unit);
        assert_memory_equal(&hi, &unit, sizeof unit);
        assert_true(fabsf(f3_len(unit) - 1.0f) < 1e-6f);
    }
}

/* A finished map's records are pm_photon_make's, with the power's RGBE dithered from the
 * record's index (unbiased rounding) and the normal set; byte for byte. */
static void test_finish_map_records(void **state)
{
    (void)state;
    trng r = {77};
    enum { N = 300 };
    raw_vec v = {0};
    pm_photon want[N];
    const uint64_t emitted = 1234;
    for (int k = 0; k < N; k++) {
        raw_photon rp;
        memset(&rp, 0, sizeof rp);
        for (int a = 0; a < 3; a++) rp.pos[a] = trng_gauss(&r);
        rp.flux = f3(trng_f(&r) * 1e3f, trng_f(&r), k % 7 == 0 ? 0.0f : trng_f(&r) * 50.0f);
        rp.wi = trng_dir(&r);
        rp.n = k % 5 == 0 ? f3s(0.0f) : trng_dir(&r);
        rp.flags = (k & 1 ? PM_PHOTON_CAUSTIC : PM_PHOTON_DIRECT) | PM_PHOTON_NORMAL | 0x3;
        assert_int_equal(pm_raw_push(&v, &rp), 0);
        rgb power = f3_scale(rp.flux, 1.0f / (float)emitted);
        want[k] = pm_photon_make(f3(rp.pos[0], rp.pos[1], rp.pos[2]), power, rp.wi, rp.flags);
        pm_rgbe_encode_dither(power, pm_hash_unit(0x9b1e5c3a7d24f681ULL, (uint64_t)k, emitted), want[k].rgbe);
        pm_photon_set_normal(&want[k], rp.n);
    }
    pm_photon_map *got = pm_raw_finish_map(&v, emitted, 1, false), *ref = pm_photon_map_build(want, N);
    assert_non_null(got);
    assert_non_null(ref);
    assert_int_equal(pm_photon_map_count(got), N);
    assert_memory_equal(pm_photon_map_photons(got), pm_photon_map_photons(ref), N * sizeof(pm_photon));
    pm_photon_map_free(got);
    pm_photon_map_free(ref);
    free(v.v);
}

static pm_photon at(float3 pos, float3 n)
{
    pm_photon p = pm_photon_make(pos, f3s(1.0f), n, 0);
    pm_photon_set_normal(&p, n);
    return p;
}

static bool on(pm_photon p, float3 x, float3 n) { return pm_photon_on_surface(&p, x, n); }

static void test_surface_test(void **state)
{
    (void)state;
    const float3 up = f3(0, 0, 1);
    /* the same plane, at any distance */
    for (float d = 0.01f; d < 100.0f; d *= 3.0f) {
        pm_photon p = at(f3(d, 0.3f * d, 0), up);
        assert_true(pm_photon_on_surface(&p, f3(0, 0, 0), up));
    }
    /* a sphere of radius R >= 2.5 r (what the disc envelope is for), every photon within r of
     * the query: accepted, from outside (convex) and inside (concave) */
    trng r = {901};
    const float R = 2.5f, rad = 1.0f;
    for (int i = 0; i < 20000; i++) {
        float3 a = trng_dir(&r), b = trng_dir(&r);
        float3 pa = f3_scale(a, R), pb = f3_scale(b, R);
        if (f3_len(f3_sub(pa, pb)) > rad) continue;
        assert_true(on(at(pb, b), pa, a));
        assert_true(on(at(pb, f3_neg(b)), pa, f3_neg(a)));
    }
    /* the far side of a thin wall (normal opposite) and a perpendicular face at an edge */
    assert_false(on(at(f3(0.1f, 0, -0.001f), f3(0, 0, -1)), f3(0, 0, 0), up));
    assert_false(on(at(f3(0.05f, 0, -0.05f), f3(-1, 0, 0)), f3(0, 0, 0), up));
    /* normals 50 degrees apart: rejected; 40: accepted (on the photon's plane) */
    float3 n50 = f3(sinf(50.0f * PM_PI / 180.0f), 0, cosf(50.0f * PM_PI / 180.0f));
    float3 n40 = f3(sinf(40.0f * PM_PI / 180.0f), 0, cosf(40.0f * PM_PI / 180.0f));
    assert_false(on(at(f3(0, 0.2f, 0), n50), f3(0, 0, 0), up));
    assert_true(on(at(f3(0, 0.2f, 0), n40), f3(0, 0, 0), up));
    /* the stress case: a ball beside a closed box's edge; the photon inside the box faces the
     * same way (-z) but the query lies 0.13 in front of the photon's plane at distance 0.18 */
    float3 q = f3(0.62f, 0.27f, 0.47f), qn = f3_norm(f3(-0.33f, 0.49f, -0.8f));
    assert_true(f3_dot(qn, f3(0, 0, -1)) > 0.75f); /* the normal test alone would accept it */
    assert_false(on(at(f3(0.6f, 0.4f, 0.6f), f3(0, 0, -1)), q, qn));
}

/* A thin closed box lit only from inside: before issue 15 an estimate on its outer faces near an
 * edge gathered the photons on the inner faces (of the adjacent faces: their directions point
 * out through the query's face, so they passed the back-face test; of the same face: with the
 * sphere envelope at a grazing normal). Now none, with either envelope. (A surface coplanar with
 * an inner face, e.g. the floor a box stands on, still cannot be told apart by any local test:
 * docs/ROBUSTNESS.md.) */
static void test_thin_box_no_leak(void **state)
{
    (void)state;
    trng r = {902};
    enum { PER_FACE = 4000 };
    pm_photon *ph = malloc(6 * PER_FACE * sizeof *ph);
    size_t n = 0;
    /* box [-0.1, 0.1]^2 x [0.0, 0.2]; photons on the inner faces, normals pointing into the box,
     * coming from its centre */
    const float3 c = f3(0, 0, 0.1f);
    for (int f = 0; f < 6; f++) {
        int axis = f / 2;
        float side = (f & 1) ? 0.1f : -0.1f;
        for (int i = 0; i < PER_FACE; i++) {
            float u = 0.2f * trng_f(&r) - 0.1f, v = 0.2f * trng_f(&r) - 0.1f;
            float p[3] = {u, v, 0};
            p[axis] = side;
            float3 pos = f3(p[0], p[1], p[2] + 0.1f);
            float3 nin = f3(axis == 0 ? -side : 0, axis == 1 ? -side : 0, axis == 2 ? -side : 0);
            ph[n] = pm_photon_make(pos, f3s(1.0f), f3_norm(f3_sub(c, pos)), 0);
            pm_photon_set_normal(&ph[n], nin);
            n++;
        }
    }
    pm_photon_map *m = pm_photon_map_build(ph, n);
    pm_knn_scratch s;
    assert_int_equal(pm_knn_scratch_init(&s, 100, NULL), PM_OK);
    for (int env = PM_ENVELOPE_SPHERE; env <= PM_ENVELOPE_DISC; env++) {
        /* the outer top face (centre, near an edge, at a corner), an outer side face near the
         * top edge and the bottom face from below */
        const float3 xs[5] = {{0.0f, 0.0f, 0.2f}, {0.09f, 0.02f, 0.2f}, {0.099f, 0.099f, 0.2f}, {0.1f, 0.03f, 0.19f},
                              {-0.05f, 0.08f, 0.0f}};
        const float3 ns[5] = {{0, 0, 1}, {0, 0, 1}, {0, 0, 1}, {1, 0, 0}, {0, 0, -1}};
        for (int q = 0; q < 5; q++) {
            rgb e = pm_photon_irradiance(m, xs[q], ns[q], 100, 0.3f, env, PM_FILTER_NONE, 1, &s);
            if (!f3_is_zero(e)) fail_msg("envelope %d, point %d: E %g from %d photons inside the box", env, q, e.x, s.count);
        }
        /* inside, the walls still see their photons */
        rgb e = pm_photon_irradiance(m, f3(0.0f, 0.0f, 0.2f), f3(0, 0, -1), 100, 0.3f, env, PM_FILTER_NONE, 1, &s);
        assert_true(e.x > 0.0f);
    }
    /* without the stored normals the same map leaks (what the old records did) */
    for (size_t i = 0; i < n; i++) ph[i].flags &= (uint8_t)~PM_PHOTON_NORMAL;
    pm_photon_map *old = pm_photon_map_build(ph, n);
    rgb e = pm_photon_irradiance(old, f3(0.09f, 0.02f, 0.2f), f3(0, 0, 1), 100, 0.3f, PM_ENVELOPE_SPHERE, PM_FILTER_NONE, 1, &s);
    rgb ed = pm_photon_irradiance(old, f3(0.09f, 0.02f, 0.2f), f3(0, 0, 1), 100, 0.3f, PM_ENVELOPE_DISC, PM_FILTER_NONE, 1, &s);
    print_message("thin box: its top near an edge gets E %.3g (sphere) / %.3g (disc) without stored normals, 0 with them\n", e.x, ed.x);
    assert_true(e.x > 0.0f);
    pm_photon_map_free(old);
    pm_knn_scratch_release(&s);
    pm_photon_map_free(m);
    free(ph);
}

static void test_curved_surface(void **state)
{
    (void)state;
    /* Fibonacci points on a sphere of radius 40, one photon per unit area, lit from outside:
     * the k = 500 radius (~12.6) is a third of the curvature radius. */
    const float rho = 40.0f;
    size_t n = (size_t)(4.0 * M_PI * rho * rho);
    pm_photon *ph = malloc(n * sizeof *ph);
    const double ga = M_PI * (3.0 - sqrt(5.0));
    for (size_t i = 0; i < n; i++) {
        double z = 1.0 - (2.0 * i + 1.0) / (double)n, rr = sqrt(1.0 - z * z), a = ga * (double)i;
        float3 nn = f3((float)(rr * cos(a)), (float)(rr * sin(a)), (float)z);
        ph[i] = pm_photon_make(f3_scale(nn, rho), f3s(1.0f), nn, 0);
    }
    pm_photon_map *m = pm_photon_map_build(ph, n);
    pm_knn_scratch s;
    assert_int_equal(pm_knn_scratch_init(&s, 500, NULL), PM_OK);
    trng r = {900};
    double es = 0.0, ed = 0.0;
    int nq = 10;
    for (int q = 0; q < nq; q++) {
        float3 nn = trng_dir(&r);
        if (fabsf(nn.z) > 0.9f) nn = f3_norm(f3(nn.x, nn.y, 0.5f * nn.z)); /* off the poles */
        float3 x = f3_scale(nn, rho);
        es += pm_photon_irradiance(m, x, nn, 500, 100.0f, PM_ENVELOPE_SPHERE, PM_FILTER_NONE, 1, &s).x / nq;
        ed += pm_photon_irradiance(m, x, nn, 500, 100.0f, PM_ENVELOPE_DISC, PM_FILTER_NONE, 1, &s).x / nq;
    }
    print_message("sphere of radius 40: sphere envelope E %.3f, disc E %.3f (exact 1; the disc counts projected "
                  "area, +2.6%% expected)\n", es, ed);
    assert_true(fabs(es - 1.0) < 0.02);
    assert_true(fabs(ed - 1.0) < 0.05);
    pm_knn_scratch_release(&s);
    pm_photon_map_free(m);
    free(ph);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_record_layout),
        cmocka_unit_test(test_rgbe_roundtrip),
        cmocka_unit_test(test_dir_roundtrip),
        cmocka_unit_test(test_photon_make),
        cmocka_unit_test(test_build_invariants),
        cmocka_unit_test(test_knn_vs_brute_force),
        cmocka_unit_test(test_knn_tiny),
        cmocka_unit_test(test_build_degenerate_large),
        cmocka_unit_test(test_range_query),
        cmocka_unit_test(test_filter_normalisation_integrals),
        cmocka_unit_test(test_irradiance_uniform_plane),
        cmocka_unit_test(test_corner_leak),
        cmocka_unit_test(test_back_faces),
        cmocka_unit_test(test_curved_surface),
        cmocka_unit_test(test_normal_codec),
        cmocka_unit_test(test_normal_tables),
        cmocka_unit_test(test_finish_map_records),
        cmocka_unit_test(test_surface_test),
        cmocka_unit_test(test_thin_box_no_leak),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
