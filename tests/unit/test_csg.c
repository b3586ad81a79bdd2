/* test_csg.c — constructive solid geometry through the built scene (pm_scene_build,
 * pm_scene_intersect, pm_scene_occluded): exact hit distances and outward normals of union,
 * intersection and difference (and of the cone and box primitives, non-uniform scales, nested
 * trees and top-level transforms) for rays from outside, from inside the solid and from inside
 * a subtracted hole; then a rendered silhouette (the direct integrator on an emitting bored
 * sphere) compared pixel by pixel with the analytic coverage of the same camera rays. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "pm_camera.h"
#include "pm_csg.h"
#include "pm_proto.h"
#include "pm_render.h"
#include "pm_scene.h"
#include "test_scenes.h"

static pm_csg_node *leaf(pm_csg_kind k)
{
    pm_csg_node *n = calloc(1, sizeof *n);
    if (!n) abort();
    n->kind = k;
    n->prm.scale = f3s(1.0f);
    return n;
}
static pm_csg_node *sphere(float3 c, float r)
{
    pm_csg_node *n = leaf(PM_CSG_SPHERE);
    n->prm.center = c;
    n->prm.radius = r;
    return n;
}
static pm_csg_node *box(float3 lo, float3 hi)
{
    pm_csg_node *n = leaf(PM_CSG_BOX);
    n->prm.min = lo;
    n->prm.max = hi;
    return n;
}
static pm_csg_node *cylinder(float3 p0, float3 p1, float r)
{
    pm_csg_node *n = leaf(PM_CSG_CYLINDER);
    n->prm.p0 = p0;
    n->prm.p1 = p1;
    n->prm.radius = r;
    return n;
}
static pm_csg_node *cone(float3 p0, float3 p1, float r0, float r1)
{
    pm_csg_node *n = leaf(PM_CSG_CONE);
    n->prm.p0 = p0;
    n->prm.p1 = p1;
    n->prm.radius = r0;
    n->prm.radius1 = r1;
    return n;
}
static pm_csg_node *op(pm_csg_kind k, pm_csg_node *a, pm_csg_node *b)
{
    pm_csg_node *n = leaf(k);
    n->a = a;
    n->b = b;
    return n;
}
static void set_transform(pm_csg_node *n, float3 t, float3 r, float3 s)
{
    n->prm.translate = t;
    n->prm.rotate_deg = r;
    n->prm.scale = s;
    n->prm.has_transform = 1;
}

/* A scene holding one CSG solid (takes the tree) and a dim point light. */
static pm_scene *scene_with(pm_csg_node *root, rgb emission)
{
    pm_scene_desc d;
    memset(&d, 0, sizeof d);
    int m = ts_add_lambert(&d, "solid", 0.0f, 0.0f, 0.0f);
    d.materials[m].emission = emission;
    pm_shape_desc *s = ts_add_shape(&d, PM_SHAPE_CSG, m);
    s->csg = root;
    s->prm.csg_op = root->kind;
    ts_add_point_light(&d, f3(0, 50, 0), f3s(1e-3f));
    ts_set_camera(&d, f3(0, 0, 5), f3(0, 0, 0), f3(0, 1, 0), 40.0f, 48, 48);
    pm_scene *sc = NULL;
    pm_error err;
    memset(&err, 0, sizeof err);
    if (pm_scene_build(&d, &sc, &err) != PM_OK) fail_msg("pm_scene_build: %s (%s)", err.message, err.field);
    pm_scene_desc_free(&d);
    return sc;
}

/* The first hit from o along d is at distance t with normal n (tolerances relative to 1). */
static void expect_hit(const pm_scene *s, float3 o, float3 d, float t, float3 n)
{
    pm_hit h;
    d = f3_norm(d);
    if (!pm_scene_intersect(s, o, d, INFINITY, &h))
        fail_msg("ray (%g %g %g) -> (%g %g %g): no hit, expected t = %g", o.x, o.y, o.z, d.x, d.y, d.z, t);
    if (fabsf(h.t - t) > 1e-4f * (1.0f + t))
        fail_msg("ray (%g %g %g) -> (%g %g %g): t = %.7g, expected %.7g", o.x, o.y, o.z, d.x, d.y, d.z, h.t, t);
    n = f3_norm(n);
    if (f3_dot(h.ng, n) < 0.9999f)
        fail_msg("ray (%g %g %g) -> (%g %g %g): normal (%g %g %g), expected (%g %g %g)", o.x, o.y, o.z, d.x, d.y, d.z,
                 h.ng.x, h.ng.y, h.ng.z, n.x, n.y, n.z);
    float3 p = f3_madd(o, d, t);
    assert_true(f3_len(f3_sub(h.p, p)) < 1e-4f * (1.0f + t));
    /* Occlusion agrees: blocked just past the hit, free just before it. */
    assert_true(pm_scene_occluded(s, o, d, t * 1.001f + 1e-4f));
    assert_false(pm_scene_occluded(s, o, d, t * 0.999f - 1e-4f));
}
static void expect_miss(const pm_scene *s, float3 o, float3 d)
{
    pm_hit h;
    if (pm_scene_intersect(s, o, f3_norm(d), INFINITY, &h))
        fail_msg("ray (%g %g %g) -> (%g %g %g): unexpected hit at t = %g", o.x, o.y, o.z, d.x, d.y, d.z, h.t);
    assert_false(pm_scene_occluded(s, o, f3_norm(d), INFINITY));
}

static void test_union(void **state)
{
    pm_scene *s = scene_with(op(PM_CSG_UNION, sphere(f3(0, 0, 0), 1), sphere(f3(1.5f, 0, 0), 1)), f3s(0));
    expect_hit(s, f3(-5, 0, 0), f3(1, 0, 0), 4.0f, f3(-1, 0, 0));    /* outside */
    expect_hit(s, f3(0, 0, 0), f3(1, 0, 0), 2.5f, f3(1, 0, 0));      /* inside: no inner wall at x = 1 */
    expect_hit(s, f3(5, 0, 0), f3(-1, 0, 0), 2.5f, f3(1, 0, 0));     /* the other sphere first */
    expect_hit(s, f3(0, 5, 0), f3(0, -1, 0), 4.0f, f3(0, 1, 0));
    expect_miss(s, f3(-5, 3, 0), f3(1, 0, 0));
    pm_scene_free(s);
}

static void test_intersection(void **state)
{
    pm_scene *s = scene_with(op(PM_CSG_INTERSECTION, sphere(f3(0, 0, 0), 1), sphere(f3(1.5f, 0, 0), 1)), f3s(0));
    expect_hit(s, f3(-5, 0, 0), f3(1, 0, 0), 5.5f, f3(-1, 0, 0));    /* the lens [0.5, 1] on the x axis */
    expect_hit(s, f3(0.75f, 0, 0), f3(1, 0, 0), 0.25f, f3(1, 0, 0)); /* inside the lens */
    expect_hit(s, f3(0.75f, 0, 0), f3(-1, 0, 0), 0.25f, f3(-1, 0, 0));
    expect_miss(s, f3(-0.5f, 5, 0), f3(0, -1, 0));                   /* only in the first sphere */
    /* A box ∩ sphere (rounded cube): flat faces in the middle, the sphere at the corners. */
    pm_scene_free(s);
    s = scene_with(op(PM_CSG_INTERSECTION, box(f3s(-1), f3s(1)), sphere(f3(0, 0, 0), 1.3f)), f3s(0));
    expect_hit(s, f3(0, 0, 5), f3(0, 0, -1), 4.0f, f3(0, 0, 1));
    float c = 0.9f, z = sqrtf(1.3f * 1.3f - 2 * c * c);
    expect_hit(s, f3(c, c, 5), f3(0, 0, -1), 5.0f - z, f3(c, c, z));
    expect_hit(s, f3(0, 0, 0), f3(0, 1, 0), 1.0f, f3(0, 1, 0));
    pm_scene_free(s);
}

static void test_difference(void **state)
{
    /* A unit box with a hole of radius 0.5 bored along z. */
    pm_scene *s = scene_with(op(PM_CSG_DIFFERENCE, box(f3s(-1), f3s(1)), cylinder(f3(0, 0, -2), f3(0, 0, 2), 0.5f)), f3s(0));
    expect_hit(s, f3(-5, 0, 0), f3(1, 0, 0), 4.0f, f3(-1, 0, 0));
    expect_miss(s, f3(0, 0, -5), f3(0, 0, 1));                       /* through the hole */
    expect_hit(s, f3(-0.8f, 0, 0), f3(1, 0, 0), 0.3f, f3(1, 0, 0));  /* inside the solid, out into the hole */
    expect_hit(s, f3(0, 0, 0), f3(1, 0, 0), 0.5f, f3(-1, 0, 0));     /* from the hole into the solid: flipped */
    expect_hit(s, f3(0, 0, 0), f3(0, -1, 0), 0.5f, f3(0, 1, 0));
    expect_hit(s, f3(0.75f, 0, -5), f3(0, 0, 1), 4.0f, f3(0, 0, -1)); /* the face beside the hole */
    pm_scene_free(s);
    /* Nested: (sphere ∪ sphere) - box, and a sphere minus a sphere containing it: empty. */
    s = scene_with(op(PM_CSG_DIFFERENCE, op(PM_CSG_UNION, sphere(f3(0, 0, 0), 1), sphere(f3(1.5f, 0, 0), 1)),
                      box(f3(0.5f, -2, -2), f3(1.0f, 2, 2))),
                   f3s(0));
    expect_hit(s, f3(-5, 0, 0), f3(1, 0, 0), 4.0f, f3(-1, 0, 0));
    expect_hit(s, f3(0, 0, 0), f3(1, 0, 0), 0.5f, f3(1, 0, 0));      /* the cut face of the box */
    expect_hit(s, f3(0.75f, 0, 0), f3(1, 0, 0), 0.25f, f3(-1, 0, 0)); /* in the cut slot, into the solid */
    pm_scene_free(s);
    s = scene_with(op(PM_CSG_DIFFERENCE, sphere(f3(0, 0, 0), 1), sphere(f3(0, 0, 0), 2)), f3s(0));
    expect_miss(s, f3(-5, 0, 0), f3(1, 0, 0));
    expect_miss(s, f3(0, 0, 0), f3(1, 0, 0));
    pm_scene_free(s);
}

static void test_cone_and_transforms(void **state)
{
    /* A pointed cone on the y axis: radius 1 at y = 0, apex at y = 2. */
    pm_scene *s = scene_with(op(PM_CSG_UNION, cone(f3(0, 0, 0), f3(0, 2, 0), 1, 0), sphere(f3(0, -10, 0), 0.1f)), f3s(0));
    expect_hit(s, f3(-5, 1, 0), f3(1, 0, 0), 4.5f, f3(-1, 0.5f, 0));
    expect_hit(s, f3(0, -5, 0.2f), f3(0, 1, 0), 5.0f, f3(0, -1, 0));  /* the base */
    expect_hit(s, f3(0.2f, 0.5f, 0), f3(0, 1, 0), 1.1f, f3(1, 0.5f, 0)); /* from inside to the slant */
    expect_miss(s, f3(-5, 2.1f, 0), f3(1, 0, 0));
    pm_scene_free(s);
    /* A truncated cone (radii 1 and 0.5) tilted: hit along its own axis from outside. */
    pm_csg_node *tc = cone(f3(0, 0, 0), f3(0, 1, 0), 1, 0.5f);
    set_transform(tc, f3(0, 0, 0), f3(0, 0, 90), f3s(1)); /* the y axis turns to -x */
    s = scene_with(op(PM_CSG_UNION, tc, sphere(f3(0, -10, 0), 0.1f)), f3s(0));
    expect_hit(s, f3(-5, 0, 0), f3(1, 0, 0), 4.0f, f3(-1, 0, 0));      /* the small cap at x = -1 */
    expect_hit(s, f3(5, 0, 0), f3(-1, 0, 0), 5.0f, f3(1, 0, 0));       /* the big cap at x = 0 */
    pm_scene_free(s);
    /* Non-uniform scale on a leaf (an ellipsoid 2 × 1 × 1) and a top-level translation. */
    pm_csg_node *e = sphere(f3(0, 0, 0), 1);
    set_transform(e, f3(0, 0, 0), f3(0, 0, 0), f3(2, 1, 1));
    pm_csg_node *root = op(PM_CSG_DIFFERENCE, e, box(f3(-3, -3, 0.5f), f3(3, 3, 3)));
    set_transform(root, f3(10, 0, 0), f3(0, 0, 0), f3s(1));
    s = scene_with(root, f3s(0));
    expect_hit(s, f3(5, 0, 0), f3(1, 0, 0), 3.0f, f3(-1, 0, 0));
    expect_hit(s, f3(10, -5, 0), f3(0, 1, 0), 4.0f, f3(0, -1, 0));
    expect_hit(s, f3(10, 0, 5), f3(0, 0, -1), 4.5f, f3(0, 0, 1));     /* the cut plane z = 0.5 */
    /* The ellipsoid x²/4 + y² = 1 at (1, -√3/2): the normal follows the inverse transpose. */
    float y = sqrtf(1.0f - 0.25f);
    expect_hit(s, f3(11, -5, 0), f3(0, 1, 0), 5.0f - y, f3(1.0f / 4.0f, -y, 0));
    pm_scene_free(s);
}

/* ---- the silhouette of a bored sphere seen along its bore ---- */

/* Analytic: does the ray o + t d (t > 0) meet (sphere r = 1) minus (cylinder r = 0.4 along z,
 * |z| <= 2)? */
static bool analytic_cover(float3 o, float3 d)
{
    double ox = o.x, oy = o.y, oz = o.z, dx = d.x, dy = d.y, dz = d.z;
    double b = ox * dx + oy * dy + oz * dz, c = ox * ox + oy * oy + oz * oz - 1.0, a = dx * dx + dy * dy + dz * dz;
    double disc = b * b - a * c;
    if (disc <= 0) return false;
    double s0 = (-b - sqrt(disc)) / a, s1 = (-b + sqrt(disc)) / a;
    /* The cylinder's interval: infinite cylinder ∩ slab. */
    double ca = dx * dx + dy * dy, cb = ox * dx + oy * dy, cc = ox * ox + oy * oy - 0.16;
    double c0 = INFINITY, c1 = -INFINITY;
    double cd = cb * cb - ca * cc;
    if (ca > 0 && cd > 0) {
        c0 = (-cb - sqrt(cd)) / ca;
        c1 = (-cb + sqrt(cd)) / ca;
        double z0 = (-2 - oz) / dz, z1 = (2 - oz) / dz;
        if (z0 > z1) {
            double t = z0;
            z0 = z1;
            z1 = t;
        }
        c0 = fmax(c0, z0);
        c1 = fmin(c1, z1);
    }
    if (!(c0 < c1)) return true;       /* nothing removed */
    return s0 < c0 || s1 > c1;          /* part of the sphere's interval survives */
}

static void test_silhouette(void **state)
{
    pm_scene *s = scene_with(op(PM_CSG_DIFFERENCE, sphere(f3(0, 0, 0), 1), cylinder(f3(0, 0, -2), f3(0, 0, 2), 0.4f)),
                             f3s(1.0f));
    pm_pool *pool = pm_pool_new(2);
    pm_render_job job;
    memset(&job, 0, sizeof job);
    job.scene = s;
    pm_render_settings_default(&job.settings);
    snprintf(job.settings.integrator, sizeof job.settings.integrator, "direct");
    job.settings.spp = 16;
    job.pool = pool;
    pm_error err;
    memset(&err, 0, sizeof err);
    if (pm_render_run(&job, &err) != PM_OK) fail_msg("render: %s", err.message);
    assert_int_equal(job.stats.nan_samples, 0);
    pm_camera cam;
    assert_int_equal(pm_camera_init(&cam, pm_scene_camera(s), 48, 48, &err), PM_OK);
    int covered = 0, holes = 0, bad = 0, edge = 0;
    for (int y = 0; y < 48; y++)
        for (int x = 0; x < 48; x++) {
            int in = 0;
            for (int k = 0; k < 16; k++) { /* 4 × 4 sub-pixel coverage */
                float3 o, d;
                pm_camera_ray(&cam, x + (k % 4 + 0.5f) / 4, y + (k / 4 + 0.5f) / 4, (pm_float2){0.5f, 0.5f}, &o, &d);
                in += analytic_cover(o, d);
            }
            float v = job.film.layers[0][3 * (y * 48 + x) + 1];
            if (in > 0 && in < 16) {
                edge++;
                continue;
            }
            if ((v > 0.5f) != (in == 16)) bad++;
            if (in == 16) covered++;
            else if (fabsf(x - 23.5f) < 4 && fabsf(y - 23.5f) < 4) holes++;
        }
    if (bad) fail_msg("%d pixels disagree with the analytic silhouette (%d covered, %d edge)", bad, covered, edge);
    assert_true(covered > 200);
    assert_true(holes > 20); /* the bore is seen through */
    pm_film_free(&job.film);
    pm_photon_maps_free(job.maps);
    pm_pool_free(pool);
    pm_scene_free(s);
}

/* Parsing-independent limits: a tree deeper than PM_MAX_CSG_DEPTH is refused by the build. */
static void test_limits(void **state)
{
    pm_csg_node *n = sphere(f3(0, 0, 0), 1);
    for (int i = 0; i < 20; i++) n = op(PM_CSG_UNION, n, sphere(f3((float)i, 0, 0), 0.5f));
    pm_scene_desc d;
    memset(&d, 0, sizeof d);
    int m = ts_add_lambert(&d, "solid", 0.5f, 0.5f, 0.5f);
    pm_shape_desc *sd = ts_add_shape(&d, PM_SHAPE_CSG, m);
    sd->csg = n;
    ts_add_point_light(&d, f3(0, 5, 0), f3s(1));
    ts_set_camera(&d, f3(0, 0, 5), f3(0, 0, 0), f3(0, 1, 0), 40.0f, 8, 8);
    pm_scene *s = NULL;
    pm_error err;
    memset(&err, 0, sizeof err);
    assert_int_not_equal(pm_scene_build(&d, &s, &err), PM_OK);
    assert_null(s);
    pm_scene_desc_free(&d);
}

/* The JSON form (proto/csg_parse.c): a nested tree parses; errors name the nested field. */
static pm_status parse(const char *shape, pm_scene_desc *d, pm_error *err)
{
    char text[2048];
    snprintf(text, sizeof text,
             "{\"camera\": {\"position\": [0, 0, 5], \"look_at\": [0, 0, 0]},"
             " \"materials\": {\"m\": {\"type\": \"lambert\", \"emission\": [1, 2, 3]}},"
             " \"shapes\": [%s], \"lights\": [{\"type\": \"point\", \"position\": [0, 5, 0], \"intensity\": [1, 1, 1]}]}",
             shape);
    pm_render_settings rs;
    memset(err, 0, sizeof *err);
    return pm_proto_parse_scene(text, strlen(text), NULL, d, &rs, err);
}

static void test_parse(void **state)
{
    pm_scene_desc d;
    pm_error err;
    pm_status st = parse("{\"type\": \"csg\", \"op\": \"difference\", \"material\": \"m\","
                         " \"a\": {\"type\": \"csg\", \"op\": \"union\", \"a\": {\"type\": \"sphere\", \"radius\": 1},"
                         "        \"b\": {\"type\": \"cone\", \"p0\": [0, 0, 0], \"p1\": [0, 2, 0], \"radius\": 1}},"
                         " \"b\": {\"type\": \"box\", \"min\": [-1, -1, -1], \"max\": [1, 1, 1],"
                         "        \"transform\": {\"scale\": [1, 2, 1]}},"
                         " \"transform\": {\"translate\": [1, 0, 0]}}",
                         &d, &err);
    if (st != PM_OK) fail_msg("parse: %s", err.message);
    assert_int_equal(d.nshapes, 1);
    const pm_csg_node *n = d.shapes[0].csg;
    assert_non_null(n);
    assert_int_equal(n->kind, PM_CSG_DIFFERENCE);
    assert_int_equal(n->a->kind, PM_CSG_UNION);
    assert_int_equal(n->a->b->kind, PM_CSG_CONE);
    assert_true(n->b->prm.has_transform && n->b->prm.scale.y == 2.0f);
    assert_true(n->prm.has_transform && n->prm.translate.x == 1.0f);
    assert_true(d.materials[0].emission.z == 3.0f);
    pm_scene *s = NULL;
    assert_int_equal(pm_scene_build(&d, &s, &err), PM_OK);
    pm_scene_free(s);
    pm_scene_desc_free(&d);
    static const struct { const char *shape, *field; } bad[] = {
        {"{\"type\": \"csg\", \"op\": \"union\", \"material\": \"m\", \"a\": {\"type\": \"sphere\", \"radius\": 1},"
         " \"b\": {\"type\": \"csg\", \"op\": \"union\", \"a\": {\"type\": \"sphere\", \"radius\": -1},"
         " \"b\": {\"type\": \"sphere\", \"radius\": 1}}}", "shapes[0].b.a.radius"},
        {"{\"type\": \"csg\", \"op\": \"union\", \"material\": \"m\", \"a\": {\"type\": \"sphere\", \"radius\": 1}}",
         "shapes[0].b"},
        {"{\"type\": \"csg\", \"op\": \"xor\", \"material\": \"m\", \"a\": {}, \"b\": {}}", "shapes[0].op"},
        {"{\"type\": \"csg\", \"op\": \"union\", \"material\": \"m\", \"a\": {\"type\": \"torus\"},"
         " \"b\": {\"type\": \"sphere\", \"radius\": 1}}", "shapes[0].a.type"},
        {"{\"type\": \"csg\", \"op\": \"union\", \"material\": \"m\", \"a\": {\"type\": \"sphere\", \"radius\": 1,"
         " \"material\": \"m\"}, \"b\": {\"type\": \"sphere\", \"radius\": 1}}", "shapes[0].a.material"},
        {"{\"type\": \"csg\", \"op\": \"union\", \"material\": \"m\", \"a\": {\"type\": \"box\", \"min\": [0, 0, 0],"
         " \"max\": [1, 0, 1]}, \"b\": {\"type\": \"sphere\", \"radius\": 1}}", "shapes[0].a.max"},
        {"{\"type\": \"csg\", \"op\": \"union\", \"material\": \"m\", \"a\": {\"type\": \"cylinder\", \"p0\": [0, 0, 0],"
         " \"p1\": [0, 0, 0], \"radius\": 1}, \"b\": {\"type\": \"sphere\", \"radius\": 1}}", "shapes[0].a.p1"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        st = parse(bad[i].shape, &d, &err);
        if (st == PM_OK) fail_msg("case %zu: accepted", i);
        if (strcmp(err.field, bad[i].field) != 0) fail_msg("case %zu: field %s (%s), expected %s", i, err.field, err.message, bad[i].field);
        pm_scene_desc_free(&d);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_union),        cmocka_unit_test(test_intersection), cmocka_unit_test(test_difference),
        cmocka_unit_test(test_cone_and_transforms), cmocka_unit_test(test_silhouette), cmocka_unit_test(test_limits),
        cmocka_unit_test(test_parse),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
