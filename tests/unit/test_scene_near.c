/* test_scene_near.c — the lookup-region probes answered from the primitives near the lookup
 * (pm_scene_near.h, pm_scene_probe_near in core/photon/photon_region_scene.c) against the
 * traced rays they stand for (issue 16: the probes' cost in progressive photonmap). Scenes: the
 * Cornell-like box (quads, two analytic spheres, an area light just under the ceiling), a room
 * of box walls with a tilted (not axis-aligned) quad, and a tessellated bumpy ball on a floor
 * (small triangles, where little is provable). At random surface points seen from random
 * points inside, with random lookup radii and scales:
 *   - every probe ray pm_region_probe and pm_region_cut_support cast: a proved miss must be a
 *     traced miss, a proved hit a traced hit within tmax, no farther than the proof's, on a
 *     surface facing the ray (all a support probe asks); random
 *     extra segments around the point too;
 *   - the regions built with the near probe are the same bit for bit as with traced rays, with
 *     the same probe count, and pm_region_cut_support returns the same;
 *   - on the Cornell box most probes are proved (the shortcut works); on the ball the table
 *     keeps the mesh as bounds only, the point query lists its triangles (both must agree).
 * Each scene with the prepared table (what progressive photonmap uses) and the point query.
 * With the table, also what one-map photonmap and sppm use (pm_region_near.h): the region of
 * pm_region_of_scene_near, with and without support, the same bit for bit and with the same
 * ray count as the traced one; and pm_scene_near_table_misses on precomputed irradiance's
 * segments between two nearby surface points (pm_surface_points_visible_near: the same answer
 * as pm_surface_points_visible) and on random segments: a proved miss is not occluded. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "../../core/photon/pm_region_near.h"
#include "../../core/photon/pm_region_scene.h"
#include "photon/pm_photon_region.h"
#include "pm_rng.h"
#include "pm_scene_near.h"
#include "test_scenes.h"

static float rnd(uint64_t *s) { return (float)(pm_mix64(*s += 0x9e3779b97f4a7c15ULL) >> 40) * (1.0f / 16777216.0f); }

static float3 rnd_dir(uint64_t *s)
{
    float z = 1.0f - 2.0f * rnd(s), a = 2.0f * (float)M_PI * rnd(s), r = sqrtf(fmaxf(0.0f, 1.0f - z * z));
    return f3(r * cosf(a), r * sinf(a), z);
}

static pm_scene *build(pm_scene_desc *d)
{
    pm_scene *sc = NULL;
    pm_error err;
    memset(&err, 0, sizeof err);
    if (pm_scene_build(d, &sc, &err) != PM_OK) fail_msg("pm_scene_build: %s (%s)", err.message, err.field);
    pm_scene_desc_free(d);
    return sc;
}

static pm_scene *cornell(void)
{
    pm_scene_desc d;
    memset(&d, 0, sizeof d);
    ts_cornell_box(&d, 1.0f, f3(0, 0, 0), 8, 8, 10.0f, false);
    return build(&d);
}

static pm_scene *box_room(void)
{
    pm_scene_desc d;
    memset(&d, 0, sizeof d);
    int m = ts_add_lambert(&d, "white", 0.5f, 0.5f, 0.5f);
    const float w = 0.1f, X = 4.0f, Y = 2.8f, Z = 4.0f;
    ts_box_room(&d, X, Y, Z, w, m);
    ts_add_box(&d, f3(1.0f, 0.0f, 1.0f), f3(1.6f, 0.5f, 1.4f), m);                      /* a low block */
    ts_add_quad(&d, f3(2.2f, 0.3f, 2.0f), f3(1.1f, 0.37f, 0.2f), f3(-0.15f, 0.6f, 1.3f), m); /* tilted */
    ts_set_camera(&d, f3(2, 1.4f, 2), f3(2, 1.4f, 3), f3(0, 1, 0), 40.0f, 8, 8);
    return build(&d);
}

/* A ball of radius 1 at (0, 1, 0), bumped, 48 x 24 quads, on a floor quad. */
static pm_scene *mesh_ball(void)
{
    pm_scene_desc d;
    memset(&d, 0, sizeof d);
    int m = ts_add_lambert(&d, "white", 0.5f, 0.5f, 0.5f);
    ts_add_quad(&d, f3(-4, 0, -4), f3(0, 0, 8), f3(8, 0, 0), m);
    const int nu = 48, nv = 24;
    pm_mesh *mp = calloc(1, sizeof *mp);
    assert_non_null(mp);
    pm_mesh mesh;
    memset(&mesh, 0, sizeof mesh);
    mesh.nverts = (uint32_t)((nu + 1) * (nv + 1));
    mesh.ntris = (uint32_t)(2 * nu * nv);
    mesh.p = malloc(mesh.nverts * sizeof(float3));
    mesh.idx = malloc(3 * mesh.ntris * sizeof(uint32_t));
    assert_non_null(mesh.p);
    assert_non_null(mesh.idx);
    for (int j = 0; j <= nv; j++)
        for (int i = 0; i <= nu; i++) {
            double th = M_PI * j / nv, ph = 2.0 * M_PI * i / nu;
            double r = 1.0 + 0.05 * sin(5.0 * ph) * sin(3.0 * th);
            mesh.p[j * (nu + 1) + i] = f3((float)(r * sin(th) * cos(ph)), (float)(1.0 + r * cos(th)), (float)(r * sin(th) * sin(ph)));
        }
    uint32_t *ix = mesh.idx;
    for (int j = 0; j < nv; j++)
        for (int i = 0; i < nu; i++) {
            uint32_t a = (uint32_t)(j * (nu + 1) + i), b = a + 1, c = a + (uint32_t)(nu + 1), e = c + 1;
            *ix++ = a, *ix++ = c, *ix++ = b;
            *ix++ = b, *ix++ = c, *ix++ = e;
        }
    *mp = mesh;
    ts_add_mesh(&d, mp, m);
    ts_set_camera(&d, f3(0, 1, -4), f3(0, 1, 0), f3(0, 1, 0), 40.0f, 8, 8);
    return build(&d);
}

/* The near probe checked against the traced ray on every call. */
typedef struct {
    pm_scene_probe_near near;
    int proved_miss_bad, proved_hit_bad;
    long proved, asked;
} check_ctx;

static float checked_cast(void *ctx, float3 o, float3 d, float tmax, float3 *ng)
{
    check_ctx *c = ctx;
    uint64_t traced = c->near.traced;
    float3 ngp = f3(0, 0, 0);
    float t = pm_scene_probe_near_cast(&c->near, o, d, tmax, &ngp);
    float3 ngr = f3(0, 0, 0);
    float tr = pm_scene_probe_cast(&c->near.cast, o, d, tmax, &ngr);
    c->near.cast.rays--; /* the check's own ray */
    c->asked++;
    if (c->near.traced == traced) {
        c->proved++;
        if (isinf(t) && !isinf(tr)) {
            c->proved_miss_bad++;
            print_message("proved miss hits: o (%g %g %g) d (%g %g %g) tmax %g: t %g ng (%g %g %g)\n", o.x, o.y, o.z, d.x, d.y,
                          d.z, tmax, tr, ngr.x, ngr.y, ngr.z);
        }
        if (!isinf(t) && !(tr < tmax && fabsf(f3_dot(ngr, d)) >= 0.999f && tr <= t * (1.0f + 1e-5f) + 1e-5f))
        {
            c->proved_hit_bad++;
            print_message("proved hit: o (%g %g %g) d (%g %g %g) tmax %g: t %g, traced %g ng (%g %g %g)\n", o.x, o.y, o.z, d.x,
                          d.y, d.z, tmax, t, tr, ngr.x, ngr.y, ngr.z);
        }
    }
    *ng = ngp;
    return t;
}

static bool same_region(const pm_region *a, const pm_region *b)
{
    if (a->bounded != b->bounded || a->rmax != b->rmax || a->lift != b->lift) return false;
    for (int j = 0; j < PM_REGION_SECTORS; j++)
        if (memcmp(&a->r2[j], &b->r2[j], sizeof(float)) || memcmp(&a->hit[j], &b->hit[j], sizeof(float))) return false;
    return true;
}

typedef struct {
    long asked, proved, queries, cut;
    long seg, seg_proved; /* pm_scene_near_table_misses: segments tested, proved clear */
} tally;

/* The one-map regions (pm_region_of_scene_near) against the traced ones, and the table's
 * segment test against the traced occlusion ray. */
static void check_one_map(const pm_scene *sc, const pm_scene_near_table *tab, const pm_hit *hit, float3 ng, float3 from,
                          float3 dir, float r, uint64_t *s, tally *tl)
{
    for (int support = 0; support < 2; support++) {
        pm_region a, b;
        pm_scene_probe ref = {sc, 0};
        uint64_t traced = 0;
        uint64_t asked = pm_region_of_scene_near(&a, sc, tab, true, hit->p, ng, r, support, &traced);
        pm_region_probe(&b, hit->p, ng, r, pm_scene_eps(sc, hit->p), support, pm_scene_probe_cast, &ref);
        assert_true(same_region(&a, &b));
        assert_int_equal(asked, ref.rays);
        assert_true(traced <= asked);
    }
    /* a nearby surface point seen from the same place (mostly the same surface) */
    for (int i = 0; i < 4; i++) {
        float3 d2 = f3_norm(f3_madd(dir, rnd_dir(s), 0.2f * rnd(s)));
        pm_hit h2;
        if (!pm_scene_intersect(sc, from, d2, INFINITY, &h2)) continue;
        float3 n2 = f3_dot(h2.ng, d2) <= 0.0f ? h2.ng : f3_neg(h2.ng);
        uint64_t traced = 0;
        bool v = pm_surface_points_visible_near(sc, tab, hit->p, ng, h2.p, n2, &traced);
        assert_int_equal(v, pm_surface_points_visible(sc, hit->p, ng, h2.p, n2));
        tl->seg++;
        tl->seg_proved += traced == 0;
    }
    /* random segments around x */
    for (int i = 0; i < 4; i++) {
        float3 o = f3_madd(f3_madd(hit->p, rnd_dir(s), r * rnd(s)), ng, 0.2f * r * rnd(s));
        float3 d = rnd_dir(s);
        float tmax = r * (0.05f + 2.0f * rnd(s));
        if (pm_scene_near_table_misses(tab, sc, o, d, tmax)) {
            if (pm_scene_occluded(sc, o, d, tmax))
                fail_msg("table: proved clear but occluded: o (%g %g %g) d (%g %g %g) tmax %g", o.x, o.y, o.z, d.x, d.y, d.z, tmax);
            tl->seg_proved++;
        }
        tl->seg++;
    }
}

/* nq lookups at surface points seen from points inside lo..hi, radius rmax * [0.3, 1.5]. */
static tally run(const pm_scene *sc, float3 lo, float3 hi, float rmax, int nq, uint64_t seed, bool table)
{
    tally tl = {0, 0, 0, 0, 0, 0};
    pm_scene_near_table *tab = table ? pm_scene_near_table_build(sc) : NULL;
    if (table) assert_non_null(tab);
    uint64_t s = seed;
    for (int q = 0; q < nq; q++) {
        float3 from = f3(lo.x + (hi.x - lo.x) * rnd(&s), lo.y + (hi.y - lo.y) * rnd(&s), lo.z + (hi.z - lo.z) * rnd(&s));
        float3 dir = rnd_dir(&s);
        pm_hit hit;
        if (!pm_scene_intersect(sc, from, dir, INFINITY, &hit)) continue;
        float3 ng = f3_dot(hit.ng, dir) <= 0.0f ? hit.ng : f3_neg(hit.ng);
        float r = rmax * (0.3f + 1.2f * rnd(&s)), s2 = 0.3f + 0.7f * rnd(&s);
        float eps = pm_scene_eps(sc, hit.p);
        check_ctx cc;
        memset(&cc, 0, sizeof cc);
        pm_scene_probe_near_init(&cc.near, sc, tab, hit.p, ng, r, eps, sqrtf(s2) * r);
        pm_scene_probe ref = {sc, 0};
        pm_region a, b;
        pm_region_probe(&a, hit.p, ng, r, eps, false, checked_cast, &cc);
        pm_region_probe(&b, hit.p, ng, r, eps, false, pm_scene_probe_cast, &ref);
        assert_true(same_region(&a, &b));
        assert_int_equal(cc.near.cast.rays, ref.rays);
        /* the support cut at a radius the lookup might use (and sometimes past the expected one) */
        float rho = sqrtf(s2) * r * (q % 7 == 0 ? 1.2f : 0.2f + 0.8f * rnd(&s));
        bool ca = pm_region_cut_support(&a, hit.p, ng, rho, checked_cast, &cc);
        bool cb = pm_region_cut_support(&b, hit.p, ng, rho, pm_scene_probe_cast, &ref);
        assert_int_equal(ca, cb);
        assert_true(same_region(&a, &b));
        assert_int_equal(cc.near.cast.rays, ref.rays);
        /* random segments around x: a proved miss is a miss */
        for (int i = 0; i < 8; i++) {
            float3 o = f3_madd(f3_madd(hit.p, rnd_dir(&s), r * rnd(&s)), ng, 0.2f * r * rnd(&s) + 2.0f * eps);
            float3 d = rnd_dir(&s);
            float3 ng2;
            checked_cast(&cc, o, d, r * (0.05f + rnd(&s)), &ng2);
        }
        assert_int_equal(cc.proved_miss_bad, 0);
        assert_int_equal(cc.proved_hit_bad, 0);
        if (tab) check_one_map(sc, tab, &hit, ng, from, dir, r, &s, &tl);
        tl.asked += cc.asked;
        tl.proved += cc.proved;
        tl.queries++;
        tl.cut += cb;
    }
    pm_scene_near_table_free(tab);
    return tl;
}

static void test_cornell(void **state)
{
    (void)state;
    pm_scene *sc = cornell();
    float3 lo, hi;
    pm_scene_bounds(sc, &lo, &hi);
    float3 e = f3_sub(hi, lo);
    float3 a = f3_add(lo, f3_scale(e, 0.05f)), b = f3_sub(hi, f3_scale(e, 0.05f));
    tally t = run(sc, a, b, 0.03f * f3_len(e), 1500, 11, true);
    tally u = run(sc, a, b, 0.03f * f3_len(e), 300, 21, false); /* the point query instead of the scan */
    assert_true(u.proved > u.asked / 2);
    print_message("cornell: %ld lookups, %ld of %ld probes proved (%.1f%%), %ld cut\n", t.queries, t.proved, t.asked,
                  100.0 * (double)t.proved / (double)t.asked, t.cut);
    assert_true(t.queries > 1000);
    assert_true(t.proved > t.asked / 2);
    print_message("cornell: %ld of %ld segments proved clear from the table\n", t.seg_proved, t.seg);
    assert_true(t.seg_proved > t.seg / 3);
    pm_scene_free(sc);
}

static void test_box_room(void **state)
{
    (void)state;
    pm_scene *sc = box_room();
    tally t = run(sc, f3(0.2f, 0.2f, 0.2f), f3(3.8f, 2.6f, 3.8f), 0.3f, 1200, 12, true);
    tally u = run(sc, f3(0.2f, 0.2f, 0.2f), f3(3.8f, 2.6f, 3.8f), 0.3f, 300, 22, false); /* the point query */
    assert_true(u.proved > u.asked / 4);
    print_message("box room: %ld lookups, %ld of %ld probes proved (%.1f%%), %ld cut\n", t.queries, t.proved, t.asked,
                  100.0 * (double)t.proved / (double)t.asked, t.cut);
    assert_true(t.queries > 1000);
    assert_true(t.proved > t.asked / 2);
    assert_true(t.cut > 0);
    print_message("box room: %ld of %ld segments proved clear from the table\n", t.seg_proved, t.seg);
    assert_true(t.seg_proved > t.seg / 4);
    pm_scene_free(sc);
}

static void test_mesh_ball(void **state)
{
    (void)state;
    pm_scene *sc = mesh_ball();
    tally t = run(sc, f3(-3, 0.1f, -3), f3(3, 3, 3), 0.25f, 1200, 13, true); /* the ball: bounds only */
    tally u = run(sc, f3(-3, 0.1f, -3), f3(3, 3, 3), 0.25f, 300, 23, false); /* the point query lists its triangles */
    assert_true(u.queries > 100);
    print_message("mesh ball: %ld lookups, %ld of %ld probes proved (%.1f%%), %ld cut\n", t.queries, t.proved, t.asked,
                  100.0 * (double)t.proved / (double)t.asked, t.cut);
    assert_true(t.queries > 400);
    assert_true(t.proved > t.asked / 4); /* the floor around it */
    assert_true(t.cut > 0);
    pm_scene_free(sc);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_cornell),
        cmocka_unit_test(test_box_room),
        cmocka_unit_test(test_mesh_ball),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
