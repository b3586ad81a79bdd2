/* test_region_support.c — unit tests for the support cut after the lookup
 * (pm_region_cut_support, core/photon/photon_region.c) with its PM_REGION_SUPPORT probes in
 * 45-degree wedges and the 4-probe screen (issue 16: the cut's cost). The surface is the plane
 * z = 0 cut by one or two straight edges (a half-plane or a convex corner) at random angles and
 * distances; the region within rho must hold no point off the surface (the straight-edge rule
 * of pm_photon_region.h, checked on each sector's arc), must keep most of the surface there
 * (measured against the exact area of the disc on the surface), and where the surface goes on
 * past rho / cos(pi / 4) all around it must cut nothing with only PM_REGION_SUPPORT / 2
 * probes. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "photon/pm_photon_region.h"
#include "pm_rng.h"

typedef struct {
    int edges;
    float ux[2], uy[2], d[2]; /* the surface: p . u_i < d_i for every edge i */
    int rays;
} plane_ctx;

static bool on_surface(const plane_ctx *c, float px, float py, float tol)
{
    for (int i = 0; i < c->edges; i++)
        if (px * c->ux[i] + py * c->uy[i] > c->d[i] + tol) return false;
    return true;
}

/* The plane z = 0 within the edges (either side), normal +z. */
static float probe(void *ctx, float3 o, float3 d, float tmax, float3 *ng)
{
    plane_ctx *c = ctx;
    c->rays++;
    if (!(fabsf(d.z) > 1e-6f)) return INFINITY;
    float t = -o.z / d.z;
    if (!(t > 0.0f) || !(t < tmax) || !on_surface(c, o.x + t * d.x, o.y + t * d.y, 0.0f)) return INFINITY;
    *ng = f3(0, 0, 1);
    return t;
}

static float rnd(uint64_t *s) { return (float)(pm_mix64(*s += 0x9e3779b97f4a7c15ULL) >> 40) * (1.0f / 16777216.0f); }

/* Exact area of the disc of radius r on a half-plane at distance d from its centre. */
static double disc_on_half_plane(double r, double d)
{
    if (d >= r) return PM_PI * r * r;
    if (d <= -r) return 0.0;
    return PM_PI * r * r - (r * r * acos(d / r) - d * sqrt(r * r - d * d));
}

/* The region's area within rho, from its sector radii. */
static double area_within(const pm_region *g, float rho)
{
    double a = 0.0;
    for (int j = 0; j < PM_REGION_SECTORS; j++) {
        double r2 = fmin((double)g->r2[j], (double)rho * rho);
        a += 0.5 * r2 * (2.0 * PM_PI / PM_REGION_SECTORS);
    }
    return a;
}

static void cut_region(pm_region *g, plane_ctx *c, float rmax, float rho)
{
    pm_region_probe(g, f3(0, 0, 0), f3(0, 0, 1), rmax, 1e-4f, false, probe, c);
    c->rays = 0;
    pm_region_cut_support(g, f3(0, 0, 0), f3(0, 0, 1), rho, probe, c);
}

/* No point of the region within rho off the surface, for one edge or a convex corner. */
static void test_straight_edges_leave_no_uncovered_area(void **state)
{
    (void)state;
    uint64_t s = 7;
    int kept_checked = 0;
    double worst = 1.0;
    for (int it = 0; it < 4000; it++) {
        plane_ctx c = {.edges = 1 + (it & 1)};
        for (int i = 0; i < c.edges; i++) {
            float phi = 2.0f * PM_PI * rnd(&s);
            c.ux[i] = cosf(phi), c.uy[i] = sinf(phi), c.d[i] = 0.02f + 1.6f * rnd(&s);
        }
        float rmax = 1.0f, rho = 0.2f + 0.8f * rnd(&s);
        pm_region g;
        cut_region(&g, &c, rmax, rho);
        assert_true(c.rays <= PM_REGION_SUPPORT * (1 + PM_REGION_BISECT) + PM_REGION_SUPPORT / 2);
        for (int j = 0; j < PM_REGION_SECTORS; j++) {
            float r = fminf(sqrtf(g.r2[j]), rho) * 0.9999f;
            for (int q = 0; q <= 8; q++) {
                float a = 2.0f * PM_PI * ((float)j + q / 8.0f) / PM_REGION_SECTORS;
                float3 m = f3_add(f3_scale(g.s, cosf(a)), f3_scale(g.t, sinf(a)));
                if (!on_surface(&c, r * m.x, r * m.y, 1e-5f)) {
                    print_error("edge %d: d %g, rho %g, sector %d radius %g off the surface\n", it, c.d[0], rho, j, r);
                    fail();
                }
            }
        }
        /* one edge not too near x: most of the surface within rho is kept (the wedges cut at
         * cos(pi / 8) of the edge's distance, the bisection at 1/16 of the reach) */
        if (c.edges == 1 && c.d[0] > 0.3f * rho) {
            double exact = disc_on_half_plane(rho, c.d[0]), got = area_within(&g, rho);
            assert_true(got <= exact * (1.0 + 1e-4));
            if (got / exact < worst) worst = got / exact;
            if (!(got >= 0.75 * exact)) {
                print_error("edge %d: d %g, rho %g: kept %g of %g\n", it, c.d[0], rho, got, exact);
                fail();
            }
            kept_checked++;
        }
    }
    assert_true(kept_checked > 500);
    print_message("one edge beyond 0.3 rho: the least kept share %.3f\n", worst);
}

/* Where the surface goes on past rho / cos(pi / 4) on the four screen rays (here: all around),
 * nothing is cut and only PM_REGION_SUPPORT / 2 probes are cast; with the edge just inside
 * rho, the cut happens. */
static void test_screen_cuts_nothing_with_four_probes(void **state)
{
    (void)state;
    uint64_t s = 11;
    for (int it = 0; it < 500; it++) {
        float phi = 2.0f * PM_PI * rnd(&s), rho = 0.2f + 0.8f * rnd(&s);
        plane_ctx c = {.edges = 1, .ux = {cosf(phi)}, .uy = {sinf(phi)}, .d = {rho * (1.45f + rnd(&s))}};
        pm_region g;
        cut_region(&g, &c, 1.0f, rho);
        assert_int_equal(c.rays, PM_REGION_SUPPORT / 2);
        assert_int_equal(g.bounded, 0);
        c.d[0] = 0.9f * rho; /* the edge within rho: cut */
        cut_region(&g, &c, 1.0f, rho);
        assert_true(c.rays > PM_REGION_SUPPORT / 2);
        assert_true(g.bounded > 0);
        assert_true(area_within(&g, rho) < PM_PI * rho * rho * 0.999);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_straight_edges_leave_no_uncovered_area),
        cmocka_unit_test(test_screen_cuts_nothing_with_four_probes),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
