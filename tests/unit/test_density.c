/* test_density.c — the photon density estimate against exact irradiance on geometry smaller
 * than the lookup disc (issue 16, item 1): thin strips, small spheres, convex and concave
 * corners, and a bumpy mesh of 1-unit triangles. Photons of power 1 (exact in RGBE) are laid
 * uniformly at random (fixed seeds) at rho per unit area, each with its surface normal and
 * arriving along it, so the irradiance is exactly rho everywhere. The estimate (k nearest,
 * disc envelope, no filter, unbounded radius) is averaged over many query points and seeds and
 * must be within 1% of rho; the plain k / (pi r^2) it replaced is checked to be far off on the
 * same photons, so each case really exercises the boundary. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "photon/pm_photon_map.h"
#include "pm_render.h"

typedef struct { uint64_t s; } trng;
static uint64_t trng_u64(trng *r)
{
    uint64_t z = (r->s += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}
static float trng_f(trng *r) { return (float)(trng_u64(r) >> 40) * (1.0f / 16777216.0f); }

typedef struct {
    pm_photon *ph;
    size_t n, cap;
} pvec;

static void put(pvec *v, float3 p, float3 nrm)
{
    if (v->n == v->cap) {
        v->cap = v->cap ? 2 * v->cap : 4096;
        v->ph = realloc(v->ph, v->cap * sizeof *v->ph);
        assert_non_null(v->ph);
    }
    pm_photon q = pm_photon_make(p, f3s(1.0f), nrm, 0);
    pm_photon_set_normal(&q, nrm);
    v->ph[v->n++] = q;
}

/* Poisson-many uniform photons on the parallelogram o + a u + b v, u, v in [0, 1). */
static void quad(pvec *v, trng *r, float rho, float3 o, float3 a, float3 b)
{
    float3 c = f3_cross(a, b);
    float area = f3_len(c);
    float3 nrm = f3_scale(c, 1.0f / area);
    size_t n = (size_t)lrintf(rho * area);
    for (size_t i = 0; i < n; i++) {
        float s = trng_f(r), t = trng_f(r);
        put(v, f3_add(o, f3_add(f3_scale(a, s), f3_scale(b, t))), nrm);
    }
}

static void triangle(pvec *v, trng *r, float rho, float3 p0, float3 p1, float3 p2)
{
    float3 c = f3_cross(f3_sub(p1, p0), f3_sub(p2, p0));
    float area = 0.5f * f3_len(c);
    float3 nrm = f3_norm(c);
    /* the fractional photon by a coin, so the density is rho on average */
    double want = (double)rho * area;
    size_t n = (size_t)want + (trng_f(r) < want - floor(want) ? 1 : 0);
    for (size_t i = 0; i < n; i++) {
        float s = trng_f(r), t = trng_f(r);
        if (s + t > 1.0f) s = 1.0f - s, t = 1.0f - t;
        put(v, f3_add(p0, f3_add(f3_scale(f3_sub(p1, p0), s), f3_scale(f3_sub(p2, p0), t))), nrm);
    }
}

typedef struct {
    double hull, disc; /* sums of the estimate and of count / (pi r^2) */
    int n;
} acc;

static void query(const pm_photon_map *m, pm_knn_scratch *s, float3 x, float3 nrm, int k, acc *a)
{
    rgb e = pm_photon_irradiance(m, x, nrm, k, INFINITY, PM_ENVELOPE_DISC, PM_FILTER_NONE, 1.0f, s);
    a->hull += e.x;
    a->disc += (double)s->count / (PM_PI * s->r2);
    a->n++;
}

static void check(const char *what, const acc *a, double rho, double plain_off)
{
    double e = a->hull / a->n / rho, d = a->disc / a->n / rho;
    print_message("%-34s estimate / exact = %.4f (k / pi r^2 would give %.4f), %d queries\n", what, e, d, a->n);
    assert_true(fabs(e - 1.0) < 0.01);
    assert_true(fabs(d - 1.0) > plain_off); /* the case is one where the disc is wrong */
}

/* A strip 0.05 wide and 40 long; the k = 200 nearest photons reach ~0.5 along it, ten times
 * its width. Queries on the centre line and at a quarter of the width. */
static void test_thin_strip(void **state)
{
    (void)state;
    const float rho = 4000.0f, w = 0.05f, len = 40.0f;
    acc a = {0};
    for (int seed = 0; seed < 4; seed++) {
        trng r = {11 + (uint64_t)seed};
        pvec v = {0};
        quad(&v, &r, rho, f3(0, 0, 0), f3(len, 0, 0), f3(0, w, 0));
        pm_photon_map *m = pm_photon_map_build(v.ph, v.n);
        pm_knn_scratch s;
        assert_int_equal(pm_knn_scratch_init(&s, 200, NULL), PM_OK);
        for (int q = 0; q < 60; q++) {
            float xq = 2.0f + (len - 4.0f) * ((float)q + 0.5f) / 60.0f;
            query(m, &s, f3(xq, q % 2 ? 0.5f * w : 0.25f * w, 0), f3(0, 0, 1), 200, &a);
        }
        pm_knn_scratch_release(&s);
        pm_photon_map_free(m);
        free(v.ph);
    }
    check("thin strip (0.05 wide, r ~ 0.5)", &a, rho, 0.5);
}

/* A sphere of radius 0.1 with k = 400 photons: the normal and chord tests keep a cap of
 * ~40 degrees, whose surface is larger than its projection; pi r^2 of the search disc is not
 * the area of either. */
static void test_small_sphere(void **state)
{
    (void)state;
    const float R = 0.1f, rho = 2.0e6f;
    acc a = {0};
    for (int seed = 0; seed < 3; seed++) {
        trng r = {21 + (uint64_t)seed};
        pvec v = {0};
        size_t n = (size_t)lrintf(rho * 4.0f * PM_PI * R * R);
        for (size_t i = 0; i < n; i++) {
            float z = 1.0f - 2.0f * trng_f(&r), ph = 2.0f * PM_PI * trng_f(&r), sn = sqrtf(fmaxf(0.0f, 1.0f - z * z));
            float3 nrm = f3(sn * cosf(ph), sn * sinf(ph), z);
            put(&v, f3_scale(nrm, R), nrm);
        }
        pm_photon_map *m = pm_photon_map_build(v.ph, v.n);
        pm_knn_scratch s;
        assert_int_equal(pm_knn_scratch_init(&s, 4000, NULL), PM_OK);
        trng rq = {31 + (uint64_t)seed};
        for (int q = 0; q < 40; q++) {
            float z = 1.0f - 2.0f * trng_f(&rq), ph = 2.0f * PM_PI * trng_f(&rq), sn = sqrtf(fmaxf(0.0f, 1.0f - z * z));
            float3 nrm = f3(sn * cosf(ph), sn * sinf(ph), z);
            query(m, &s, f3_scale(nrm, R), nrm, 4000, &a);
        }
        pm_knn_scratch_release(&s);
        pm_photon_map_free(m);
        free(v.ph);
    }
    check("small sphere (R = 0.1, k = 4000)", &a, rho, 0.01);
}

/* Two faces meeting at a right angle, the query on one face at a tenth and a third of the
 * lookup radius from the edge. convex: the other face turns away (a box's edge); concave: it
 * rises (floor and wall). The normal test drops the other face's photons, so the photons fill
 * a disc cut by the edge. */
static void corner(bool convex, acc *a)
{
    const float rho = 20000.0f;
    for (int seed = 0; seed < 4; seed++) {
        trng r = {41 + (uint64_t)seed + (convex ? 100 : 0)};
        pvec v = {0};
        /* the query face: z = 0, y in [-0.5, 0], x in [0, 4], normal +z */
        quad(&v, &r, rho, f3(0, -0.5f, 0), f3(0, 0.5f, 0), f3(4, 0, 0));
        for (size_t i = 0; i < v.n; i++) { /* make the normal +z (quad's order gives -z) */
            pm_photon_set_normal(&v.ph[i], f3(0, 0, 1));
            v.ph[i] = pm_photon_make(pm_photon_pos(&v.ph[i]), f3s(1.0f), f3(0, 0, 1), 0);
            pm_photon_set_normal(&v.ph[i], f3(0, 0, 1));
        }
        size_t nq = v.n;
        /* the other face: y = 0, normal +y; below the query face (convex) or above it (concave) */
        if (convex)
            quad(&v, &r, rho, f3(0, 0, -0.5f), f3(0, 0, 0.5f), f3(4, 0, 0));
        else
            quad(&v, &r, rho, f3(0, 0, 0), f3(0, 0, 0.5f), f3(4, 0, 0));
        for (size_t i = nq; i < v.n; i++) {
            v.ph[i] = pm_photon_make(pm_photon_pos(&v.ph[i]), f3s(1.0f), f3(0, convex ? 1 : -1, 0), 0);
            pm_photon_set_normal(&v.ph[i], f3(0, convex ? 1 : -1, 0));
        }
        pm_photon_map *m = pm_photon_map_build(v.ph, v.n);
        pm_knn_scratch s;
        assert_int_equal(pm_knn_scratch_init(&s, 300, NULL), PM_OK);
        /* k = 300 at rho = 20000 fills a disc of r ~ 0.07 (half-disc ~ 0.1) */
        for (int q = 0; q < 120; q++) {
            float xq = 0.2f + 3.6f * ((float)q + 0.5f) / 120.0f;
            float d = q % 2 ? 0.01f : 0.03f;
            query(m, &s, f3(xq, -d, 0), f3(0, 0, 1), 300, a);
        }
        pm_knn_scratch_release(&s);
        pm_photon_map_free(m);
        free(v.ph);
    }
}

static void test_convex_corner(void **state)
{
    (void)state;
    acc a = {0};
    corner(true, &a);
    check("convex corner (box edge)", &a, 20000.0, 0.1);
}

static void test_concave_corner(void **state)
{
    (void)state;
    acc a = {0};
    corner(false, &a);
    check("concave corner (floor and wall)", &a, 20000.0, 0.1);
}

/* A bumpy height field of 1-unit right triangles (a 12 x 12 grid, heights +-0.08), k = 2000 at
 * rho = 8000 reaching r ~ 0.28 across neighbouring triangles; queries at triangle centroids
 * with the face normal. Exercised: the estimate over a surface that is not one plane. */
static void test_triangle_mesh(void **state)
{
    (void)state;
    const float rho = 8000.0f;
    enum { G = 12 };
    acc a = {0};
    for (int seed = 0; seed < 2; seed++) {
        trng r = {61 + (uint64_t)seed};
        float hgt[G + 1][G + 1];
        for (int i = 0; i <= G; i++)
            for (int j = 0; j <= G; j++) hgt[i][j] = 0.16f * (trng_f(&r) - 0.5f);
        pvec v = {0};
        float3 cen[2 * G * G], nrm[2 * G * G];
        int nt = 0;
        for (int i = 0; i < G; i++)
            for (int j = 0; j < G; j++) {
                float3 p00 = f3((float)i, (float)j, hgt[i][j]), p10 = f3((float)i + 1, (float)j, hgt[i + 1][j]);
                float3 p01 = f3((float)i, (float)j + 1, hgt[i][j + 1]), p11 = f3((float)i + 1, (float)j + 1, hgt[i + 1][j + 1]);
                float3 tri[2][3] = {{p00, p10, p11}, {p00, p11, p01}};
                for (int t = 0; t < 2; t++) {
                    triangle(&v, &r, rho, tri[t][0], tri[t][1], tri[t][2]);
                    cen[nt] = f3_scale(f3_add(tri[t][0], f3_add(tri[t][1], tri[t][2])), 1.0f / 3.0f);
                    nrm[nt] = f3_norm(f3_cross(f3_sub(tri[t][1], tri[t][0]), f3_sub(tri[t][2], tri[t][0])));
                    nt++;
                }
            }
        pm_photon_map *m = pm_photon_map_build(v.ph, v.n);
        pm_knn_scratch s;
        assert_int_equal(pm_knn_scratch_init(&s, 2000, NULL), PM_OK);
        for (int t = 0; t < nt; t++) {
            int i = t / (2 * G), j = (t / 2) % G;
            if (i == 0 || j == 0 || i == G - 1 || j == G - 1) continue; /* inner triangles */
            query(m, &s, cen[t], nrm[t], 2000, &a);
        }
        pm_knn_scratch_release(&s);
        pm_photon_map_free(m);
        free(v.ph);
    }
    double e = a.hull / a.n / rho;
    print_message("%-34s estimate / exact = %.4f (k / pi r^2: %.4f), %d queries\n", "mesh of 1-unit triangles", e,
                  a.disc / a.n / rho, a.n);
    assert_true(fabs(e - 1.0) < 0.01);
}

/* The hull of known point sets. */
static void test_hull_area(void **state)
{
    (void)state;
    float p[2 * 9], w[2 * 9];
    int v, n = 0;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) p[2 * n] = (float)i, p[2 * n + 1] = (float)j, n++; /* 3x3 grid, 2x2 square */
    assert_float_equal(pm_hull_area(p, n, w, &v), 4.0f, 1e-6f);
    float t[] = {0, 0, 4, 0, 0, 3, 1, 1};
    assert_float_equal(pm_hull_area(t, 4, w, &v), 6.0f, 1e-6f);
    assert_int_equal(v, 3);
}

/* The sort-free lower bound never exceeds the hull (random clouds, degenerate ones), is exact
 * for a square, and is close for a filled disc (where it lets the estimate skip the sort). */
static void test_hull_lower_bound(void **state)
{
    (void)state;
    enum { N = 200 };
    float p[2 * N], q[2 * N], w[2 * N];
    int v;
    float sq[] = {0, 0, 2, 0, 2, 2, 0, 2, 1, 1};
    assert_float_equal(pm_hull_area_lower_bound(sq, 5), 4.0f, 1e-6f);
    unsigned s = 12345u;
    double worst_disc = 1.0;
    for (int trial = 0; trial < 300; trial++) {
        int n = 3 + trial % (N - 3), kind = trial % 4;
        for (int i = 0; i < n; i++) {
            s = s * 1664525u + 1013904223u;
            float a = (float)(s >> 8) / 16777216.0f;
            s = s * 1664525u + 1013904223u;
            float b = (float)(s >> 8) / 16777216.0f;
            if (kind == 0) p[2 * i] = a, p[2 * i + 1] = b;                        /* square */
            if (kind == 1) p[2 * i] = a, p[2 * i + 1] = 0.5f * a + 0.01f * b;     /* thin strip */
            if (kind == 2) p[2 * i] = a, p[2 * i + 1] = 2.0f * a;                 /* collinear */
            if (kind == 3) {                                                     /* disc */
                float r = sqrtf(a), t = 6.2831853f * b;
                p[2 * i] = r * cosf(t), p[2 * i + 1] = r * sinf(t);
            }
        }
        memcpy(q, p, sizeof(float) * 2 * (size_t)n);
        float lb = pm_hull_area_lower_bound(p, n), hull = pm_hull_area(q, n, w, &v);
        assert_true(lb >= 0.0f);
        assert_true(lb <= hull * (1.0f + 1e-5f) + 1e-7f);
        if (kind == 3 && n >= 50) worst_disc = fmin(worst_disc, lb / hull);
    }
    print_message("filled discs (n >= 50): lower bound / hull >= %.3f\n", worst_disc);
    assert_true(worst_disc > 0.9);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_hull_area), cmocka_unit_test(test_hull_lower_bound),     cmocka_unit_test(test_thin_strip),     cmocka_unit_test(test_small_sphere),
        cmocka_unit_test(test_convex_corner), cmocka_unit_test(test_concave_corner), cmocka_unit_test(test_triangle_mesh),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
