/* test_sampling.c — statistical tests of the sampling module (pm_sampling.h) and the
 * counter-based sampler (pm_rng.h).
 *
 * Warps: chi-square goodness of fit (pbrt-v3 style: 10^6 independent hash-uniform inputs,
 * a 10 x 20 grid of (θ, φ) cells for directions or 20 x 20 cells for areas, expected counts
 * by Simpson integration of the stated density over each cell, cells with expected count < 5
 * pooled, significance 0.01 with Šidák correction over all chi-square tests of this file).
 * Discrete distribution: chi-square of the sampled frequencies and of the remapped uniform,
 * zero-weight items never chosen. Sampler: uniform in [0,1)² (chi-square over many streams and
 * over one long stream), the (0,2)-sequence property (2^k consecutive samples of one stream put
 * exactly one point in every elementary interval of area 2^-k, in every dimension pair),
 * independence of different dimension pairs (correlation and joint chi-square), determinism. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "pm_rng.h"
#include "pm_sampling.h"
#include "test_scenes.h"

#define NSAMPLES 1000000
/* Chi-square tests in this file (keep in sync: test_chi2_count checks it). */
#define NCHI2_TESTS 17
static int g_chi2_run;

static double alpha(void) { return ts_sidak(0.01, NCHI2_TESTS); }

/* Independent (non-stratified) uniform inputs for the warps. */
static pm_float2 hash_u2(uint64_t seed, uint64_t i)
{
    pm_float2 u = {pm_hash_unit(seed, i, 0), pm_hash_unit(seed, i, 1)};
    return u;
}

static bool g_control; /* set while running the negative control: expect rejection */
static double g_control_p;

static void expect_fit(const char *what, const double *obs, const double *expct, int ncells, double n)
{
    double chi2;
    int dof;
    double p = ts_chi2_test(obs, expct, ncells, n, &chi2, &dof);
    if (g_control) {
        g_control_p = p;
        printf("  %-34s chi2 = %9.2f  dof = %3d  p = %.4g (control: must reject)\n", what, chi2, dof, p);
        return;
    }
    g_chi2_run++;
    printf("  %-34s chi2 = %9.2f  dof = %3d  p = %.4f\n", what, chi2, dof, p);
    if (!(p >= alpha())) fail_msg("%s: chi-square rejects (chi2 %.2f, dof %d, p %.3g < %.3g)", what, chi2, dof, p, alpha());
}

/* ---- directional warps: cells in (θ, φ), θ in [0, theta_hi] ---- */

enum { NTHETA = 10, NPHI = 20 };

typedef float3 (*dir_warp)(pm_float2 u, float param);
typedef double (*dir_pdf)(float3 w, float param);
typedef struct { dir_pdf pdf; float param; } dir_ctx;

static double dir_density(double theta, double phi, const void *c)
{
    const dir_ctx *dc = c;
    float3 w = f3((float)(sin(theta) * cos(phi)), (float)(sin(theta) * sin(phi)), (float)cos(theta));
    return dc->pdf(w, dc->param) * sin(theta);
}

static void check_directional(const char *what, dir_warp warp, dir_pdf pdf, float param, double theta_hi, uint64_t seed)
{
    double obs[NTHETA * NPHI + 1], expct[NTHETA * NPHI + 1];
    memset(obs, 0, sizeof obs);
    dir_ctx dc = {pdf, param};
    ts_expected_grid(dir_density, &dc, 0.0, theta_hi, NTHETA, 0.0, 2.0 * M_PI, NPHI, NSAMPLES, expct);
    /* The last cell holds everything beyond theta_hi (expected: what the grid did not get). */
    double inside = 0.0;
    for (int i = 0; i < NTHETA * NPHI; i++) inside += expct[i];
    expct[NTHETA * NPHI] = fmax(0.0, NSAMPLES - inside);
    if (expct[NTHETA * NPHI] < 1e-6 * NSAMPLES) expct[NTHETA * NPHI] = 0.0;
    for (int i = 0; i < NSAMPLES; i++) {
        float3 w = warp(hash_u2(seed, (uint64_t)i), param);
        float len = f3_len(w);
        if (!(fabsf(len - 1.0f) < 1e-4f)) fail_msg("%s: sample %d not a unit vector (|w| = %g)", what, i, len);
        double theta = acos(fmin(1.0, fmax(-1.0, (double)w.z)));
        double phi = atan2((double)w.y, (double)w.x);
        if (phi < 0.0) phi += 2.0 * M_PI;
        int it = (int)(theta / theta_hi * NTHETA), ip = (int)(phi / (2.0 * M_PI) * NPHI);
        if (ip >= NPHI) ip = NPHI - 1;
        if (it >= NTHETA && theta <= theta_hi + 1e-4) it = NTHETA - 1; /* round-off at the rim */
        obs[it >= NTHETA ? NTHETA * NPHI : it * NPHI + ip] += 1.0;
    }
    /* ts_expected_grid's layout is iy * nx + ix with x = θ: transpose into obs' layout. */
    double ex2[NTHETA * NPHI + 1];
    for (int it = 0; it < NTHETA; it++)
        for (int ip = 0; ip < NPHI; ip++) ex2[it * NPHI + ip] = expct[ip * NTHETA + it];
    ex2[NTHETA * NPHI] = expct[NTHETA * NPHI];
    expect_fit(what, obs, ex2, NTHETA * NPHI + 1, NSAMPLES);
}

static float3 w_cosine(pm_float2 u, float p) { return pm_sample_cosine_hemisphere(u); }
static double p_cosine(float3 w, float p) { return pm_pdf_cosine_hemisphere(w.z); }
static float3 w_uhemi(pm_float2 u, float p) { return pm_sample_uniform_hemisphere(u); }
static double p_uhemi(float3 w, float p) { return w.z >= 0.0f ? 1.0 / (2.0 * M_PI) : 0.0; }
static float3 w_sphere(pm_float2 u, float p) { return pm_sample_uniform_sphere(u); }
static double p_sphere(float3 w, float p) { return 1.0 / (4.0 * M_PI); }
static float3 w_cone(pm_float2 u, float cos_max) { return pm_sample_uniform_cone(u, cos_max); }
static double p_cone(float3 w, float cos_max) { return w.z >= cos_max ? pm_pdf_uniform_cone(cos_max) : 0.0; }

static void test_cosine_hemisphere(void **state)
{
    check_directional("cosine hemisphere", w_cosine, p_cosine, 0, M_PI, 11);
}
static void test_uniform_hemisphere(void **state)
{
    check_directional("uniform hemisphere", w_uhemi, p_uhemi, 0, M_PI, 12);
}
static void test_uniform_sphere(void **state) { check_directional("uniform sphere", w_sphere, p_sphere, 0, M_PI, 13); }
static void test_uniform_cone(void **state)
{
    const float deg[3] = {5.0f, 45.0f, 120.0f};
    for (int i = 0; i < 3; i++) {
        char what[64];
        snprintf(what, sizeof what, "uniform cone %.0f deg", deg[i]);
        double tmax = deg[i] * M_PI / 180.0;
        check_directional(what, w_cone, p_cone, (float)cos(tmax), tmax, 20 + (uint64_t)i);
    }
}

/* Negative control: the test has power. Cosine-weighted samples judged against the uniform
 * hemisphere density, and uniform-sphere samples against a cone of 170°, must be rejected. */
static void test_chi2_rejects_wrong_density(void **state)
{
    g_control = true;
    check_directional("cosine vs uniform pdf", w_cosine, p_uhemi, 0, M_PI, 14);
    assert_true(g_control_p < 1e-6);
    check_directional("sphere vs 170 deg cone", w_sphere, p_cone, (float)cos(170.0 * M_PI / 180.0), M_PI, 15);
    assert_true(g_control_p < 1e-6);
    g_control = false;
}

/* ---- area warps: 20 x 20 cells ---- */

enum { NA = 20 };

static double const_density(double x, double y, const void *c) { return *(const double *)c; }

/* Concentric disc: cells in (r², φ); uniform by area on the unit disc means density
 * 1/π · (1/2) in (r², φ) since dA = r dr dφ = ½ d(r²) dφ. */
static void test_concentric_disc(void **state)
{
    double obs[NA * NA + 1] = {0}, expct[NA * NA + 1];
    double dens = 1.0 / (2.0 * M_PI);
    ts_expected_grid(const_density, &dens, 0.0, 2.0 * M_PI, NA, 0.0, 1.0, NA, NSAMPLES, expct);
    expct[NA * NA] = 0.0; /* outside the disc */
    for (int i = 0; i < NSAMPLES; i++) {
        pm_float2 p = pm_sample_concentric_disc(hash_u2(31, (uint64_t)i));
        double r2 = (double)p.u * p.u + (double)p.v * p.v;
        double phi = atan2(p.v, p.u);
        if (phi < 0.0) phi += 2.0 * M_PI;
        if (r2 > 1.0 + 1e-6) {
            obs[NA * NA] += 1.0;
            continue;
        }
        int ir = (int)(fmin(r2, 0.9999999) * NA), ip = (int)(phi / (2.0 * M_PI) * NA);
        if (ip >= NA) ip = NA - 1;
        obs[ir * NA + ip] += 1.0;
    }
    expect_fit("concentric disc (r^2, phi)", obs, expct, NA * NA + 1, NSAMPLES);
}

/* Exact area of the part of [x0,x1]×[y0,y1] with x + y <= c: the integrand
 * clamp(c - x - y0, 0, y1 - y0) is piecewise linear in x, so the trapezoid rule over its
 * breakpoints is exact. */
static double area_below_diagonal(double x0, double x1, double y0, double y1, double c)
{
    double xs[4] = {x0, x1, c - y1, c - y0};
    for (int i = 0; i < 4; i++) xs[i] = fmin(x1, fmax(x0, xs[i]));
    for (int i = 1; i < 4; i++) /* tiny insertion sort */
        for (int j = i; j > 0 && xs[j] < xs[j - 1]; j--) {
            double t = xs[j];
            xs[j] = xs[j - 1];
            xs[j - 1] = t;
        }
    double a = 0.0, h = y1 - y0;
    for (int i = 0; i < 3; i++) {
        double fa = fmin(h, fmax(0.0, c - xs[i] - y0)), fb = fmin(h, fmax(0.0, c - xs[i + 1] - y0));
        a += 0.5 * (fa + fb) * (xs[i + 1] - xs[i]);
    }
    return a;
}

/* Triangle barycentrics (b0, b1): uniform by area means density 2 on b0 + b1 <= 1. */
static void test_triangle(void **state)
{
    double obs[NA * NA + 1] = {0}, expct[NA * NA + 1];
    for (int j = 0; j < NA; j++)
        for (int i = 0; i < NA; i++)
            expct[j * NA + i] =
                NSAMPLES * 2.0 * area_below_diagonal((double)i / NA, (double)(i + 1) / NA, (double)j / NA, (double)(j + 1) / NA, 1.0);
    expct[NA * NA] = 0.0;
    double total = 0.0;
    for (int i = 0; i < NA * NA; i++) total += expct[i];
    assert_true(fabs(total - NSAMPLES) < 1e-6 * NSAMPLES);
    for (int i = 0; i < NSAMPLES; i++) {
        pm_float2 b = pm_sample_triangle(hash_u2(41, (uint64_t)i));
        if (b.u < 0.0f || b.v < 0.0f || b.u + b.v > 1.0f + 1e-6f) {
            obs[NA * NA] += 1.0;
            continue;
        }
        int i0 = (int)(b.u * NA), i1 = (int)(b.v * NA);
        if (i0 >= NA) i0 = NA - 1;
        if (i1 >= NA) i1 = NA - 1;
        obs[i1 * NA + i0] += 1.0;
    }
    expect_fit("triangle barycentrics", obs, expct, NA * NA + 1, NSAMPLES);
}

/* Rectangle: recover (s, t) of each point on a skewed parallelogram in 3D; uniform by area
 * means uniform in (s, t). Also checks the points lie in the plane. */
static void test_rectangle(void **state)
{
    float3 o = f3(1.0f, -2.0f, 0.5f), e1 = f3(2.0f, 0.5f, 0.0f), e2 = f3(0.7f, 0.3f, 1.5f);
    float3 n = f3_norm(f3_cross(e1, e2));
    double a11 = f3_dot(e1, e1), a12 = f3_dot(e1, e2), a22 = f3_dot(e2, e2), det = a11 * a22 - a12 * a12;
    double obs[NA * NA + 1] = {0}, expct[NA * NA + 1];
    double dens = 1.0;
    ts_expected_grid(const_density, &dens, 0.0, 1.0, NA, 0.0, 1.0, NA, NSAMPLES, expct);
    expct[NA * NA] = 0.0;
    for (int i = 0; i < NSAMPLES; i++) {
        float3 p = pm_sample_rectangle(o, e1, e2, hash_u2(51, (uint64_t)i));
        float3 q = f3_sub(p, o);
        assert_true(fabsf(f3_dot(q, n)) < 1e-5f);
        double b1 = f3_dot(e1, q), b2 = f3_dot(e2, q);
        double s = (a22 * b1 - a12 * b2) / det, t = (a11 * b2 - a12 * b1) / det;
        if (s < -1e-5 || t < -1e-5 || s > 1 + 1e-5 || t > 1 + 1e-5) {
            obs[NA * NA] += 1.0;
            continue;
        }
        int is = (int)(fmin(fmax(s, 0.0), 0.9999999) * NA), jt = (int)(fmin(fmax(t, 0.0), 0.9999999) * NA);
        obs[jt * NA + is] += 1.0;
    }
    expect_fit("rectangle (s, t)", obs, expct, NA * NA + 1, NSAMPLES);
}

/* ---- discrete distribution ---- */

static void test_distrib1d(void **state)
{
    /* Zeros at both ends and inside; one tiny weight. */
    const float w[] = {0.0f, 1.0f, 3.0f, 0.0f, 0.0f, 0.5f, 7.0f, 2.0f, 0.01f, 4.0f, 0.0f};
    enum { N = sizeof w / sizeof w[0] };
    pm_distrib1d d;
    assert_int_equal(pm_distrib1d_init(&d, w, N), 0);
    double total = 0.0;
    for (int i = 0; i < N; i++) total += w[i];
    assert_true(fabs(d.total - total) < 1e-6 * total);
    for (int i = 0; i < N; i++) assert_true(fabsf(d.pmf[i] - (float)(w[i] / total)) < 1e-6f);

    double obs[N] = {0}, expct[N];
    for (int i = 0; i < N; i++) expct[i] = NSAMPLES * w[i] / total;
    double robs[NA] = {0}, rexp[NA];
    for (int i = 0; i < NA; i++) rexp[i] = (double)NSAMPLES / NA;
    for (int i = 0; i < NSAMPLES; i++) {
        float pmf, rem;
        int k = pm_distrib1d_sample(&d, pm_hash_unit(61, (uint64_t)i, 0), &pmf, &rem);
        assert_true(k >= 0 && k < N);
        assert_true(w[k] > 0.0f); /* zero-weight items are never chosen */
        assert_true(pmf == d.pmf[k]);
        assert_true(rem >= 0.0f && rem < 1.0f);
        obs[k] += 1.0;
        int r = (int)(rem * NA);
        robs[r < NA ? r : NA - 1] += 1.0;
    }
    expect_fit("distrib1d frequencies", obs, expct, N, NSAMPLES);
    expect_fit("distrib1d remapped uniform", robs, rexp, NA, NSAMPLES);

    /* Ends of [0, 1) land on the first and last non-zero items. */
    float pmf;
    assert_int_equal(pm_distrib1d_sample(&d, 0.0f, &pmf, NULL), 1);
    assert_int_equal(pm_distrib1d_sample(&d, 0.99999994f, &pmf, NULL), 9);
    /* Exactly on a cdf step: the item starting there (never a zero-weight one). */
    for (int i = 0; i < N; i++) {
        int k = pm_distrib1d_sample(&d, d.cdf[i] < 1.0f ? d.cdf[i] : 0.99999994f, &pmf, NULL);
        assert_true(w[k] > 0.0f);
    }
    pm_distrib1d_free(&d);

    /* Invalid inputs are errors, not crashes. */
    const float zeros[3] = {0, 0, 0};
    assert_int_equal(pm_distrib1d_init(&d, zeros, 3), -1);
    assert_int_equal(pm_distrib1d_init(&d, w, 0), -1);
    pm_distrib1d_free(&d);
}

/* ---- the sampler ---- */

static pm_float2 draw_pair(uint64_t seed, uint64_t stream, uint32_t index, uint32_t pair)
{
    pm_sampler s = pm_sampler_make(seed, PM_DOMAIN_TEST, stream, index);
    s.dim = pair;
    return pm_next2(&s);
}

static void chi2_unit_square(const char *what, const pm_float2 *pts, int n)
{
    double obs[NA * NA] = {0}, expct[NA * NA];
    for (int i = 0; i < NA * NA; i++) expct[i] = (double)n / (NA * NA);
    for (int i = 0; i < n; i++) {
        assert_true(pts[i].u >= 0.0f && pts[i].u < 1.0f && pts[i].v >= 0.0f && pts[i].v < 1.0f);
        obs[(int)(pts[i].v * NA) * NA + (int)(pts[i].u * NA)] += 1.0;
    }
    expect_fit(what, obs, expct, NA * NA, n);
}

/* Values in [0,1)² and uniform: across many streams at a fixed index and pair (this is how
 * neighbouring pixels see one sample index), and along one long stream. */
static void test_sampler_uniform(void **state)
{
    pm_float2 *pts = malloc(sizeof(pm_float2) * NSAMPLES);
    assert_non_null(pts);
    for (int i = 0; i < NSAMPLES; i++) pts[i] = draw_pair(7, (uint64_t)i, 0, 0);
    chi2_unit_square("sampler: streams, index 0 pair 0", pts, NSAMPLES);
    for (int i = 0; i < NSAMPLES; i++) pts[i] = draw_pair(7, (uint64_t)i, 5, 3);
    chi2_unit_square("sampler: streams, index 5 pair 3", pts, NSAMPLES);
    for (int i = 0; i < (1 << 20) && i < NSAMPLES; i++) pts[i] = draw_pair(9, 1234, (uint32_t)i, 2);
    chi2_unit_square("sampler: one stream, pair 2", pts, NSAMPLES < (1 << 20) ? NSAMPLES : (1 << 20));
    free(pts);
}

/* (0,2)-sequence: for 2^k consecutive indices 0..2^k-1 of one stream, each of the 2^k
 * elementary intervals [a/2^i, (a+1)/2^i) × [b/2^(k-i), (b+1)/2^(k-i)), for every i in 0..k,
 * holds exactly one point, in every dimension pair. i = k and i = 0 are the 1D strata of u
 * and v (so pm_next1 is stratified too). */
static void test_sampler_stratified(void **state)
{
    const int ks[] = {1, 4, 8, 10, 12};
    const uint32_t pairs[] = {0, 1, 2, 5, 13, 40};
    const uint64_t streams[] = {0, 1, 77, 123456789, 0xdeadbeefULL};
    unsigned char *cells = malloc(1u << 12);
    pm_float2 *pts = malloc(sizeof(pm_float2) << 12);
    assert_non_null(cells);
    assert_non_null(pts);
    for (size_t ki = 0; ki < sizeof ks / sizeof ks[0]; ki++) {
        int k = ks[ki];
        uint32_t n = 1u << k;
        for (size_t si = 0; si < sizeof streams / sizeof streams[0]; si++)
            for (size_t pi = 0; pi < sizeof pairs / sizeof pairs[0]; pi++) {
                for (uint32_t i = 0; i < n; i++) pts[i] = draw_pair(3, streams[si], i, pairs[pi]);
                for (int a = 0; a <= k; a++) {
                    memset(cells, 0, n);
                    for (uint32_t i = 0; i < n; i++) {
                        uint32_t cx = (uint32_t)(pts[i].u * (float)(1u << a));
                        uint32_t cy = (uint32_t)(pts[i].v * (float)(1u << (k - a)));
                        uint32_t c = cx * (1u << (k - a)) + cy;
                        if (cells[c]++)
                            fail_msg("not stratified: k=%d stream=%llu pair=%u interval %dx%d cell %u holds two points", k,
                                     (unsigned long long)streams[si], pairs[pi], 1 << a, 1 << (k - a), c);
                    }
                }
            }
    }
    /* pm_next1 is the first coordinate of a fresh pair: stratified in 1D. */
    uint32_t n = 1u << 10;
    memset(cells, 0, n);
    for (uint32_t i = 0; i < n; i++) {
        pm_sampler s = pm_sampler_make(5, PM_DOMAIN_PIXEL, 42, i);
        pm_next2(&s); /* skip one pair, as the renderer does for the pixel position */
        float u = pm_next1(&s);
        assert_false(cells[(uint32_t)(u * (float)n)]++);
    }
    free(cells);
    free(pts);
}

static double correlation(const float *a, const float *b, int n)
{
    double ma = 0, mb = 0;
    for (int i = 0; i < n; i++) {
        ma += a[i];
        mb += b[i];
    }
    ma /= n;
    mb /= n;
    double sab = 0, saa = 0, sbb = 0;
    for (int i = 0; i < n; i++) {
        sab += (a[i] - ma) * (b[i] - mb);
        saa += (a[i] - ma) * (a[i] - ma);
        sbb += (b[i] - mb) * (b[i] - mb);
    }
    return sab / sqrt(saa * sbb);
}

/* Different dimension pairs of one stream are independent: the sample correlation of any two
 * coordinates over 4096 indices stays within 5 standard errors (5/√4096 ≈ 0.078) of 0, and
 * the joint distribution of coordinates from different pairs, over many streams, is uniform. */
static void test_sampler_independent_pairs(void **state)
{
    enum { N = 4096, NP = 8 };
    float *c[2 * NP];
    for (int j = 0; j < 2 * NP; j++) {
        c[j] = malloc(sizeof(float) * N);
        assert_non_null(c[j]);
    }
    double worst = 0.0;
    for (uint64_t stream = 0; stream < 8; stream++) {
        for (int i = 0; i < N; i++) {
            pm_sampler s = pm_sampler_make(17, PM_DOMAIN_PIXEL, stream * 7919, (uint32_t)i);
            for (int p = 0; p < NP; p++) {
                pm_float2 u = pm_next2(&s);
                c[2 * p][i] = u.u;
                c[2 * p + 1][i] = u.v;
            }
        }
        for (int a = 0; a < 2 * NP; a++)
            for (int b = a + 1; b < 2 * NP; b++) {
                double r = correlation(c[a], c[b], N);
                if (fabs(r) > worst) worst = fabs(r);
                if (fabs(r) > 5.0 / sqrt((double)N))
                    fail_msg("stream %llu: coordinates %d and %d correlated (r = %.4f)", (unsigned long long)stream, a, b, r);
            }
    }
    printf("  largest |correlation| between coordinates: %.4f (bound %.4f)\n", worst, 5.0 / sqrt((double)N));
    for (int j = 0; j < 2 * NP; j++) free(c[j]);

    /* Joint uniformity of coordinates of different pairs, 1024 streams x 1024 indices. */
    pm_float2 *pts = malloc(sizeof(pm_float2) * (1 << 20));
    assert_non_null(pts);
    const int pa[3] = {0, 0, 1}, pb[3] = {1, 2, 7};
    const int ca[3] = {0, 1, 0}, cb[3] = {0, 1, 1}; /* which coordinate (u or v) of each pair */
    for (int t = 0; t < 3; t++) {
        for (int i = 0; i < (1 << 20); i++) {
            pm_sampler s = pm_sampler_make(23, PM_DOMAIN_PIXEL, (uint64_t)(i >> 10), (uint32_t)(i & 1023));
            pm_float2 x = {0, 0}, y = {0, 0};
            for (int p = 0; p <= pb[t]; p++) {
                pm_float2 u = pm_next2(&s);
                if (p == pa[t]) x = u;
                if (p == pb[t]) y = u;
            }
            pts[i].u = ca[t] ? x.v : x.u;
            pts[i].v = cb[t] ? y.v : y.u;
        }
        char what[64];
        snprintf(what, sizeof what, "sampler: pair %d.%c vs pair %d.%c", pa[t], ca[t] ? 'v' : 'u', pb[t], cb[t] ? 'v' : 'u');
        chi2_unit_square(what, pts, 1 << 20);
    }
    free(pts);
}

/* Random numbers are a pure function of (seed, domain, stream, index, dimension). */
static void test_sampler_deterministic(void **state)
{
    for (uint32_t idx = 0; idx < 64; idx++) {
        pm_sampler a = pm_sampler_make(99, PM_DOMAIN_PIXEL, 1000 + idx, idx);
        pm_sampler b = pm_sampler_make(99, PM_DOMAIN_PIXEL, 1000 + idx, idx);
        for (int p = 0; p < 32; p++) {
            pm_float2 x = pm_next2(&a), y = pm_next2(&b);
            assert_memory_equal(&x, &y, sizeof x);
        }
        assert_int_equal(a.dim, 32);
        /* Drawing pair p directly equals drawing it in sequence. */
        pm_sampler c = pm_sampler_make(99, PM_DOMAIN_PIXEL, 1000 + idx, idx), d = c;
        for (int p = 0; p < 9; p++) pm_next2(&c);
        d.dim = 9;
        pm_float2 x = pm_next2(&c), y = pm_next2(&d);
        assert_memory_equal(&x, &y, sizeof x);
        /* pm_next1 is the u of the pair it consumes. */
        pm_sampler e = pm_sampler_make(99, PM_DOMAIN_PIXEL, 1000 + idx, idx), f = e;
        float u1 = pm_next1(&e);
        pm_float2 u2 = pm_next2(&f);
        assert_true(u1 == u2.u);
        assert_int_equal(e.dim, f.dim);
        /* Child streams: deterministic, and they advance the parent by one dimension. */
        pm_sampler g = pm_sampler_make(99, PM_DOMAIN_PIXEL, 5, idx), h = g;
        pm_sampler cg = pm_sampler_child(&g, PM_DOMAIN_GATHER, 3), ch = pm_sampler_child(&h, PM_DOMAIN_GATHER, 3);
        assert_int_equal(g.dim, 1);
        pm_float2 gx = pm_next2(&cg), hx = pm_next2(&ch);
        assert_memory_equal(&gx, &hx, sizeof gx);
    }
    /* Seed, domain and stream each change the values. */
    pm_float2 base = draw_pair(1, 2, 3, 0);
    pm_sampler s1 = pm_sampler_make(2, PM_DOMAIN_TEST, 2, 3), s2 = pm_sampler_make(1, PM_DOMAIN_PIXEL, 2, 3),
               s3 = pm_sampler_make(1, PM_DOMAIN_TEST, 4, 3);
    pm_float2 v1 = pm_next2(&s1), v2 = pm_next2(&s2), v3 = pm_next2(&s3);
    assert_false(v1.u == base.u && v1.v == base.v);
    assert_false(v2.u == base.u && v2.v == base.v);
    assert_false(v3.u == base.u && v3.v == base.v);
    /* pm_hash_unit: pure and in [0, 1). */
    for (uint64_t i = 0; i < 1000; i++) {
        float a = pm_hash_unit(1, i, 2), b = pm_hash_unit(1, i, 2);
        assert_true(a == b && a >= 0.0f && a < 1.0f);
    }
}

/* Runs last: every chi-square test above ran, so the Šidák count is right. */
static void test_chi2_count(void **state)
{
    if (g_chi2_run != NCHI2_TESTS) fail_msg("ran %d chi-square tests, NCHI2_TESTS says %d", g_chi2_run, NCHI2_TESTS);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_cosine_hemisphere),
        cmocka_unit_test(test_uniform_hemisphere),
        cmocka_unit_test(test_uniform_sphere),
        cmocka_unit_test(test_uniform_cone),
        cmocka_unit_test(test_chi2_rejects_wrong_density),
        cmocka_unit_test(test_concentric_disc),
        cmocka_unit_test(test_triangle),
        cmocka_unit_test(test_rectangle),
        cmocka_unit_test(test_distrib1d),
        cmocka_unit_test(test_sampler_uniform),
        cmocka_unit_test(test_sampler_stratified),
        cmocka_unit_test(test_sampler_independent_pairs),
        cmocka_unit_test(test_sampler_deterministic),
        cmocka_unit_test(test_chi2_count),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
