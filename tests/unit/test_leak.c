/* test_leak.c — light leaking through walls into density estimates (issue 16), against exact
 * answers:
 *   - analytic: photons on one plane z = 0, a lit side x < 0 and a dim (or dark) side x > w
 *     behind a wall 0 <= x <= w standing on the plane (same normal on both sides, so the
 *     photon-normal test cannot separate them). A query on the dim side within a lookup
 *     radius of the wall must read the dim side's density exactly (within 1% over many
 *     queries, every filter), and exactly 0 when the dim side has no photons; the plain disc
 *     estimate on the same photons is checked to be far off, so the case really leaks;
 *   - the region's area (pm_region_norm) against its closed form for each filter;
 *   - a scene: a closed room standing on a floor that runs on outside, lit only outside.
 *     Nothing inside can receive light, so every pixel of `photonmap` (precomputed irradiance
 *     and irradiance cache on and off) and `photonmap-direct` from inside must be exactly 0,
 *     with a lookup radius ten times the wall's thickness; the photon map's plain estimate at
 *     the same floor point is checked to be > 0;
 *   - the region in a closed box room (boxes for walls, as the bench scenes are built): photons
 *     uniform on the six inner faces, queries within 0.1, 0.5 and further from an edge; the
 *     region's estimate (walls cut by its rays, as rendering uses it) is within 1% of the exact
 *     density in every band, where the plain disc reads > 3% dark at the edges. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "../../core/photon/pm_photon_trace.h"
#include "../../core/photon/pm_region_scene.h"
#include "photon/pm_photon_map.h"
#include "pm_render.h"
#include "test_scenes.h"

typedef struct { uint64_t s; } trng;
static uint64_t trng_u64(trng *r)
{
    uint64_t z = (r->s += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}
static float trng_f(trng *r) { return (float)(trng_u64(r) >> 40) * (1.0f / 16777216.0f); }

/* the wall: the slab 0 <= x <= W, 0 <= z <= H (unbounded in y) */
#define W 0.05f
#define H 1.0f
static float wall_hit(float3 o, float3 d, float tmax);
/* the plane z = 0 under everything, and the wall standing on it */
static float wall_probe(void *ctx, float3 o, float3 d, float tmax, float3 *ng)
{
    (void)ctx;
    float tp = d.z < 0.0f && o.z > 0.0f ? -o.z / d.z : INFINITY;
    *ng = f3(0, 0, 1);
    float tw = wall_hit(o, d, tmax);
    if (tw < tp) *ng = f3(1, 0, 0);
    float t = fminf(tp, tw);
    return t < tmax ? t : INFINITY;
}

static float wall_hit(float3 o, float3 d, float tmax)
{
    float t0, t1;
    if (d.x == 0.0f) {
        if (o.x < 0.0f || o.x > W) return INFINITY;
        t0 = -INFINITY, t1 = INFINITY;
    } else {
        float a = (0.0f - o.x) / d.x, b = (W - o.x) / d.x;
        t0 = fminf(a, b), t1 = fmaxf(a, b);
    }
    if (d.z != 0.0f) {
        float a = (0.0f - o.z) / d.z, b = (H - o.z) / d.z;
        t0 = fmaxf(t0, fminf(a, b)), t1 = fminf(t1, fmaxf(a, b));
    } else if (o.z < 0.0f || o.z > H) {
        return INFINITY;
    }
    if (t1 < t0 || t1 <= 0.0f) return INFINITY;
    float t = t0 > 0.0f ? t0 : 0.0f;
    return t < tmax ? t : INFINITY;
}

static pm_photon_map *plane_photons(float rho_lit, float rho_dim, uint64_t seed)
{
    trng r = {seed};
    size_t nl = (size_t)(rho_lit * 2.0f * 4.0f), nd = (size_t)(rho_dim * 2.0f * 4.0f), n = 0;
    pm_photon *ph = malloc((nl + nd + 1) * sizeof *ph);
    assert_non_null(ph);
    for (size_t i = 0; i < nl + nd; i++) {
        float x = i < nl ? -2.0f * trng_f(&r) : W + 2.0f * trng_f(&r), y = 4.0f * trng_f(&r) - 2.0f;
        pm_photon q = pm_photon_make(f3(x, y, 0.0f), f3s(1.0f), f3(0, 0, 1), 0);
        pm_photon_set_normal(&q, f3(0, 0, 1));
        ph[n++] = q;
    }
    pm_photon_map *m = pm_photon_map_build(ph, n);
    free(ph);
    assert_non_null(m);
    return m;
}

/* Queries on the dim side at 0.01 ... 0.3 from the wall, y in [-1, 1]; returns the mean of the
 * estimate / rho (rho_dim > 0) or the largest estimate (rho_dim = 0), and the same for the
 * plain disc estimate in *plain. */
static double dim_side(float rho_lit, float rho_dim, int k, float rmax, int filter, double *plain)
{
    double sum = 0.0, psum = 0.0, mx = 0.0, pmx = 0.0;
    int nq = 0;
    for (int seed = 0; seed < 3; seed++) {
        pm_photon_map *m = plane_photons(rho_lit, rho_dim, 101 + (uint64_t)seed);
        pm_knn_scratch s;
        assert_int_equal(pm_knn_scratch_init(&s, k, NULL), PM_OK);
        trng r = {7 + (uint64_t)seed};
        for (int q = 0; q < 150; q++) {
            const float ds[] = {0.01f, 0.03f, 0.1f, 0.3f};
            float3 x = f3(W + ds[q % 4], 2.0f * trng_f(&r) - 1.0f, 0.0f), n = f3(0, 0, 1);
            pm_region g;
            pm_region_probe(&g, x, n, rmax, 1e-5f, true, wall_probe, NULL);
            assert_true(g.bounded > 0);
            rgb e = pm_photon_irradiance_region(m, x, n, k, rmax, PM_ENVELOPE_DISC, filter, 1.1f, &g, &s);
            rgb p = pm_photon_irradiance(m, x, n, k, rmax, PM_ENVELOPE_DISC, filter, 1.1f, &s);
            sum += e.x, psum += p.x;
            mx = fmax(mx, e.x), pmx = fmax(pmx, p.x);
            nq++;
        }
        pm_knn_scratch_release(&s);
        pm_photon_map_free(m);
    }
    if (rho_dim > 0.0f) {
        *plain = psum / nq / rho_dim;
        return sum / nq / rho_dim;
    }
    *plain = pmx;
    return mx;
}

static void test_wall_dark_side_exactly_zero(void **state)
{
    (void)state;
    double plain;
    double e = dim_side(50000.0f, 0.0f, 100, 0.5f, PM_FILTER_NONE, &plain);
    print_message("dark side behind a %.2f wall: largest estimate %.3g (the plain disc's: %.3g, lit side 50000)\n", W, e,
                  plain);
    assert_true(e == 0.0);
    assert_true(plain > 1000.0); /* without the region the lit side leaks in */
}

static void test_wall_dim_side_exact(void **state)
{
    (void)state;
    const char *names[] = {"none", "cone", "gauss", "simpson"};
    for (int f = PM_FILTER_NONE; f <= PM_FILTER_SIMPSON; f++) {
        double plain;
        /* k = 400 photons: the k-NN estimate's k / (k - 1) brightening stays at 0.25% */
        double e = dim_side(50000.0f, 2000.0f, 400, 0.5f, f, &plain);
        print_message("dim side (2000) beside a lit one (50000), filter %-7s estimate / exact = %.4f (plain disc %.3f)\n",
                      names[f], e, plain);
        assert_true(fabs(e - 1.0) < 0.01);
        assert_true(plain > 1.3);
    }
}

/* pm_region_norm against the closed forms: the full disc gives c_W pi r^2, half the sectors at
 * half the radius give c_W pi r^2 / 2 + (pi / 2) r^2 * 2 F(1/2) with F from the kernel. */
static void test_region_norm(void **state)
{
    (void)state;
    pm_region g;
    pm_region_disc(&g, f3(0, 0, 1), 2.0f);
    for (int f = PM_FILTER_NONE; f <= PM_FILTER_SIMPSON; f++)
        assert_float_equal(pm_region_norm(&g, 4.0f, f, 1.5f), pm_filter_normalisation(f, 1.5f) * PM_PI * 4.0f, 1e-4f);
    float t[PM_REGION_SECTORS];
    /* rays 1..7 hit at 1 / cos(pi/M): sectors 0..7 (each between rays j and j + 1) get radius 1 */
    for (int j = 0; j < PM_REGION_SECTORS; j++)
        t[j] = j >= 1 && j < PM_REGION_SECTORS / 2 ? 1.0f / cosf(PM_PI / PM_REGION_SECTORS) : INFINITY;
    pm_region_from_hits(&g, t);
    assert_int_equal(g.bounded, PM_REGION_SECTORS / 2);
    /* u = 1/2: none F = 1/8, cone (k = 1.5) F = 1/8 - 1/36, simpson F = 3 (1/8 - 1/32 + 1/384) */
    double F_none = 0.125, F_cone = 0.125 - 1.0 / 36.0, F_simp = 3.0 * (0.125 - 1.0 / 32.0 + 1.0 / 384.0);
    double r2 = 4.0;
    assert_float_equal(pm_region_norm(&g, 4.0f, PM_FILTER_NONE, 1.5f), PM_PI * r2 * (0.5 * 1.0 + F_none), 1e-3f);
    assert_float_equal(pm_region_norm(&g, 4.0f, PM_FILTER_CONE, 1.5f),
                       PM_PI * r2 * (0.5 * pm_filter_normalisation(PM_FILTER_CONE, 1.5f) + F_cone), 1e-3f);
    assert_float_equal(pm_region_norm(&g, 4.0f, PM_FILTER_SIMPSON, 1.5f), PM_PI * r2 * (0.5 + F_simp), 1e-3f);
    assert_float_equal(pm_region_area(&g, 4.0f), PM_PI * (2.0f + 0.5f), 1e-3f);
    /* a photon in a cut sector beyond its radius is outside; inside it, in */
    float3 a = f3_scale(pm_region_ray(&g, 1), 0.9f), b = f3_scale(pm_region_ray(&g, 1), 1.1f);
    assert_true(pm_region_contains(&g, a.x, a.y, a.z));
    assert_false(pm_region_contains(&g, b.x, b.y, b.z));
}

/* ---- the region in a box room: boundary bias gone at the floor's and walls' edges ---- */

static const float RX = 4.0f, RY = 2.8f, RZ = 4.0f;
static float3 face_point(int f, float u, float v, float3 *n)
{
    switch (f) {
    case 0: *n = f3(0, 1, 0); return f3(u * RX, 0, v * RZ);
    case 1: *n = f3(0, -1, 0); return f3(u * RX, RY, v * RZ);
    case 2: *n = f3(1, 0, 0); return f3(0, u * RY, v * RZ);
    case 3: *n = f3(-1, 0, 0); return f3(RX, u * RY, v * RZ);
    case 4: *n = f3(0, 0, 1); return f3(u * RX, v * RY, 0);
    default: *n = f3(0, 0, -1); return f3(u * RX, v * RY, RZ);
    }
}
static float face_extent(int f, int axis) /* extent of u (axis 0) or v (axis 1) */
{
    static const float e[6][2] = {{4, 4}, {4, 4}, {2.8f, 4}, {2.8f, 4}, {4, 2.8f}, {4, 2.8f}};
    return e[f][axis];
}

static void test_box_room_edges(void **state)
{
    (void)state;
    pm_scene_desc d;
    memset(&d, 0, sizeof d);
    int m = ts_add_lambert(&d, "white", 0.5f, 0.5f, 0.5f);
    const float w = 0.1f;
    ts_box_room(&d, RX, RY, RZ, w, m);
    ts_set_camera(&d, f3(1, 1, 1), f3(2, 1, 2), f3(0, 1, 0), 40.0f, 8, 8);
    pm_scene *sc = NULL;
    pm_error err;
    memset(&err, 0, sizeof err);
    if (pm_scene_build(&d, &sc, &err) != PM_OK) fail_msg("pm_scene_build: %s (%s)", err.message, err.field);
    pm_scene_desc_free(&d);
    const float rho = 300.0f, rmax = 0.664f;
    const int k = 100;
    double sum[3] = {0}, plain[3] = {0};
    int nq[3] = {0};
    for (int seed = 0; seed < 6; seed++) {
        trng r = {1000 + (uint64_t)seed};
        size_t cap = (size_t)(rho * 80.0f), n = 0;
        pm_photon *ph = malloc(cap * sizeof *ph);
        assert_non_null(ph);
        for (int f = 0; f < 6; f++) {
            size_t c = (size_t)(rho * face_extent(f, 0) * face_extent(f, 1));
            for (size_t i = 0; i < c; i++) {
                float3 nn, p = face_point(f, trng_f(&r), trng_f(&r), &nn);
                ph[n] = pm_photon_make(p, f3s(1.0f), nn, 0);
                pm_photon_set_normal(&ph[n], nn);
                n++;
            }
        }
        pm_photon_map *mp = pm_photon_map_build(ph, n);
        free(ph);
        pm_knn_scratch ks;
        assert_int_equal(pm_knn_scratch_init(&ks, k, NULL), PM_OK);
        for (int q = 0; q < 400; q++) {
            int f = q % 6;
            float u = trng_f(&r), v = trng_f(&r);
            float3 nn, x = face_point(f, u, v, &nn);
            float de = fminf(fminf(u, 1 - u) * face_extent(f, 0), fminf(v, 1 - v) * face_extent(f, 1));
            int b = de < 0.1f ? 0 : de < 0.5f ? 1 : 2;
            pm_region g;
            pm_region_of_scene(&g, sc, x, nn, rmax, false);
            /* k - 1: the exact estimator, so the bands are compared with the density itself */
            rgb e = pm_photon_irradiance_region(mp, x, nn, k, rmax, PM_ENVELOPE_DISC | PM_ESTIMATE_K_MINUS_1, PM_FILTER_NONE,
                                                1.0f, &g, &ks);
            rgb pl = pm_photon_irradiance_region(mp, x, nn, k, rmax, PM_ENVELOPE_DISC | PM_ESTIMATE_K_MINUS_1 | PM_ESTIMATE_NO_HULL,
                                                 PM_FILTER_NONE, 1.0f, NULL, &ks);
            sum[b] += e.x, plain[b] += pl.x, nq[b]++;
        }
        pm_knn_scratch_release(&ks);
        pm_photon_map_free(mp);
    }
    const char *band[] = {"< 0.1", "0.1-0.5", "> 0.5"};
    for (int b = 0; b < 3; b++) {
        print_message("box room, %-7s from an edge: region %.4f, plain disc %.4f (%d queries)\n", band[b], sum[b] / nq[b] / rho,
                      plain[b] / nq[b] / rho, nq[b]);
        assert_true(fabs(sum[b] / nq[b] / rho - 1.0) < 0.01);
    }
    assert_true(plain[0] / nq[0] / rho < 0.97);
    pm_scene_free(sc);
}

/* ---- a closed room on a floor that runs on outside, lit only outside ---- */

static pm_scene *dark_room(void)
{
    pm_scene_desc d;
    memset(&d, 0, sizeof d);
    int m = ts_add_lambert(&d, "white", 0.8f, 0.8f, 0.8f);
    ts_add_quad(&d, f3(-4, 0, -4), f3(0, 0, 8), f3(8, 0, 0), m); /* the floor, both sides, facing +y */
    const float w = 0.1f;
    ts_add_box(&d, f3(0, 0, -1 - w), f3(w, 1, 1 + w), m);         /* west wall, the lit side beyond */
    ts_add_box(&d, f3(2, 0, -1 - w), f3(2 + w, 1, 1 + w), m);     /* east */
    ts_add_box(&d, f3(w, 0, 1), f3(2, 1, 1 + w), m);              /* north */
    ts_add_box(&d, f3(w, 0, -1 - w), f3(2, 1, -1), m);            /* south */
    ts_add_box(&d, f3(0, 1, -1 - w), f3(2 + w, 1 + w, 1 + w), m); /* ceiling */
    ts_add_point_light(&d, f3(-0.6f, 0.7f, 0.0f), f3s(4.0f));
    ts_set_camera(&d, f3(1.6f, 0.7f, 0.0f), f3(0.15f, 0.0f, 0.0f), f3(0, 1, 0), 60.0f, 16, 16);
    pm_scene *s = NULL;
    pm_error err;
    memset(&err, 0, sizeof err);
    if (pm_scene_build(&d, &s, &err) != PM_OK) fail_msg("pm_scene_build: %s (%s)", err.message, err.field);
    pm_scene_desc_free(&d);
    return s;
}

static void test_dark_room_beside_lit_floor(void **state)
{
    (void)state;
    pm_scene *s = dark_room();
    pm_pool *pool = pm_pool_new(2);
    assert_non_null(pool);
    const char *ints[] = {"photonmap", "photonmap", "photonmap", "photonmap-direct"};
    const int pre[] = {1, 0, 1, 0}, ic[] = {1, 1, 0, 0};
    for (int c = 0; c < 4; c++) {
        pm_render_settings rs;
        pm_render_settings_default(&rs);
        snprintf(rs.integrator, sizeof rs.integrator, "%s", ints[c]);
        rs.spp = 2;
        rs.photons.global = 30000;
        rs.photons.max_radius = 1.0f; /* ten times the wall */
        rs.fg_rays = 16;
        rs.fg_precomputed = pre[c];
        rs.ic.enabled = ic[c];
        pm_render_job job;
        memset(&job, 0, sizeof job);
        job.scene = s;
        job.settings = rs;
        job.pool = pool;
        pm_error err;
        memset(&err, 0, sizeof err);
        if (pm_render_run(&job, &err) != PM_OK) fail_msg("render: %s: %s", err.field, err.message);
        assert_non_null(job.maps);
        assert_non_null(job.maps->global);
        assert_true(pm_photon_map_count(job.maps->global) > 10000);
        if (c == 0) {
            /* the case leaks without the region: the plain estimate on the room's floor by the wall */
            pm_knn_scratch ks;
            assert_int_equal(pm_knn_scratch_init(&ks, 100, NULL), PM_OK);
            float3 x = f3(0.15f, 0.0f, 0.0f), n = f3(0, 1, 0);
            rgb plain = pm_photon_irradiance(job.maps->global, x, n, 100, 1.0f, PM_ENVELOPE_DISC, PM_FILTER_NONE, 1.0f, &ks);
            pm_region g;
            pm_region_of_scene(&g, s, x, n, 1.0f, true);
            rgb cut = pm_photon_irradiance_region(job.maps->global, x, n, 100, 1.0f, PM_ENVELOPE_DISC, PM_FILTER_NONE, 1.0f, &g, &ks);
            print_message("room floor by the wall: plain estimate %.4g, within the region %.4g (%d of %d sectors cut)\n", plain.x,
                          cut.x, g.bounded, PM_REGION_SECTORS);
            assert_true(plain.x > 0.01f);
            assert_true(cut.x == 0.0f);
            pm_knn_scratch_release(&ks);
        }
        size_t n = (size_t)job.film.width * job.film.height * 3, lit = 0;
        double mx = 0.0;
        for (int l = 0; l < job.film.nlayers; l++)
            for (size_t k = 0; k < n; k++) {
                lit += job.film.layers[l][k] != 0.0f;
                mx = fmax(mx, job.film.layers[l][k]);
            }
        print_message("dark room, %s (precomputed %d, cache %d): %zu non-zero values, largest %.3g\n", ints[c], pre[c], ic[c],
                      lit, mx);
        assert_int_equal(lit, 0);
        pm_film_free(&job.film);
        pm_photon_maps_free(job.maps);
    }
    pm_pool_free(pool);
    pm_scene_free(s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_region_norm),
        cmocka_unit_test(test_wall_dark_side_exactly_zero),
        cmocka_unit_test(test_wall_dim_side_exact),
        cmocka_unit_test(test_box_room_edges),
        cmocka_unit_test(test_dark_room_beside_lit_floor),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
