/* test_proto.c — the scene format: bundled scenes parse, defaults, the golden directory of bad
 * scenes (tests/unit/bad_scenes/NAME.json + NAME.expect: line 1 the expected error field, or a
 * prefix of it ending in '*'; line 2 a substring of the message), canonical hashes, --set
 * overrides, mesh loading and path safety, and that the shipped schema/docs match the tables.
 * Run from the repository root (or set PM_SOURCE_DIR). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include <dirent.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "pm_mesh_load.h"
#include "pm_proto.h"
#include "pm_render.h"

static char root_dir[PATH_MAX];

static void src_path(char *out, size_t n, const char *rel)
{
    size_t a = strnlen(root_dir, n - 1), b = strnlen(rel, n - 2 - a);
    memcpy(out, root_dir, a);
    out[a] = '/';
    memcpy(out + a + 1, rel, b);
    out[a + 1 + b] = '\0';
}

static char *slurp(const char *path)
{
    char *text = NULL;
    pm_error err;
    if (pm_read_file(path, &text, NULL, 64 << 20, &err) != PM_OK) fail_msg("cannot read %s: %s", path, err.message);
    return text;
}

static pm_status parse_text(const char *text, const char *base, pm_scene_desc *d, pm_render_settings *rs, pm_error *err)
{
    return pm_proto_parse_scene(text, strlen(text), base, d, rs, err);
}

static void parse_ok(const char *text, const char *base, pm_scene_desc *d, pm_render_settings *rs)
{
    pm_error err = {0};
    pm_status st = parse_text(text, base, d, rs, &err);
    if (st != PM_OK) fail_msg("unexpected error: field=%s message=%s", err.field, err.message);
}

static void write_file(const char *path, const char *text)
{
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
}

/* ---- bundled scenes ---- */

static void test_bundled_scenes(void **state)
{
    const char *names[] = {"cornell-empty.json", "cornell-diffuse.json", "cornell-specular.json"};
    const int nshapes[] = {5, 7, 7};
    char dir[PATH_MAX], path[PATH_MAX + 64];
    src_path(dir, sizeof dir, "scenes");
    for (int i = 0; i < 3; i++) {
        snprintf(path, sizeof path, "%s/%s", dir, names[i]);
        char *text = slurp(path);
        pm_scene_desc d;
        pm_render_settings rs;
        parse_ok(text, dir, &d, &rs);
        assert_int_equal(d.nshapes, nshapes[i]);
        assert_int_equal(d.nlights, 1);
        assert_int_equal(d.width, 256);
        assert_int_equal(d.height, 256);
        assert_string_equal(rs.integrator, "path");
        assert_int_equal(rs.spp, 16);
        assert_int_equal(rs.seed, 1);
        assert_int_equal(d.lights[0].type, PM_LIGHT_AREA);
        assert_int_equal(d.lights[0].shape, -1);
        /* The light faces down into the room. */
        float e1[3], e2[3];
        assert_int_equal(pm_light_get(&d.lights[0], "shape.edge1", e1, 3), 0);
        assert_int_equal(pm_light_get(&d.lights[0], "shape.edge2", e2, 3), 0);
        float3 n = f3_cross(f3(e1[0], e1[1], e1[2]), f3(e2[0], e2[1], e2[2]));
        assert_true(n.y < 0 && n.x == 0 && n.z == 0);
        /* Every wall's normal (edge1 × edge2) points into the room. */
        float3 centre = f3(278, 274.4f, 279.6f);
        for (int s = 0; s < d.nshapes; s++) {
            assert_int_equal(d.shapes[s].light, -1);
            assert_true(d.shapes[s].material >= 0 && d.shapes[s].material < d.nmaterials);
            if (d.shapes[s].type != PM_SHAPE_QUAD) continue;
            const pm_shape_params *q = &d.shapes[s].prm;
            float3 c = f3_add(q->origin, f3_scale(f3_add(q->edge1, q->edge2), 0.5f));
            assert_true(f3_dot(f3_cross(q->edge1, q->edge2), f3_sub(centre, c)) > 0);
        }
        /* The red wall is at x = 556 and is on the image's left: right = forward × up = -x. */
        int red = pm_scene_desc_find_material(&d, "red");
        assert_true(red >= 0);
        assert_float_equal(d.shapes[3].prm.origin.x, 556, 0);
        assert_int_equal(d.shapes[3].material, red);
        float3 fwd = f3_sub(d.camera.look_at, d.camera.position), right = f3_cross(fwd, d.camera.up);
        assert_true(right.x < 0);
        assert_float_equal(d.camera.focus_distance, 800, 1e-3);
        pm_scene_desc_free(&d);
        free(text);
    }
}

/* ---- defaults ---- */

static const char *minimal_scene =
    "{\"camera\": {\"position\": [0, 0, -5], \"look_at\": [0, 0, 0]},"
    " \"materials\": {\"m\": {\"type\": \"lambert\"}, \"a\": {\"type\": \"mirror\"}},"
    " \"shapes\": [{\"type\": \"disk\", \"center\": [0, 0, 0], \"normal\": [0, 2, 0], \"radius\": 1, \"material\": \"m\","
    "              \"transform\": {\"scale\": 2}},"
    "             {\"type\": \"cylinder\", \"p0\": [0, 0, 0], \"p1\": [0, 1, 0], \"radius\": 1, \"material\": \"a\"}],"
    " \"lights\": [{\"type\": \"point\", \"position\": [0, 5, 0], \"intensity\": [1e5, 1e5, 1e5]},"
    "            {\"type\": \"sphere\", \"center\": [0, 5, 0], \"radius\": 0.5, \"radiance\": [1, 1, 1]}],"
    " \"render\": {\"photons\": {\"global\": 1e5}}}";

static void test_defaults(void **state)
{
    pm_scene_desc d;
    pm_render_settings rs;
    parse_ok(minimal_scene, NULL, &d, &rs);
    /* camera */
    assert_float_equal(d.camera.up.y, 1, 0);
    assert_float_equal(d.camera.fov_y_deg, 40, 0);
    assert_float_equal(d.camera.aperture_radius, 0, 0);
    assert_float_equal(d.camera.focus_distance, 5, 1e-6);
    /* image */
    assert_int_equal(d.width, 256);
    assert_int_equal(d.height, 256);
    /* materials sorted by name: "a" (mirror) before "m" (lambert); defaults in the blobs */
    assert_int_equal(d.nmaterials, 2);
    assert_string_equal(d.materials[0].name, "a");
    assert_string_equal(d.materials[0].type->name, "mirror");
    assert_string_equal(d.materials[1].type->name, "lambert");
    float albedo[3];
    memcpy(albedo, d.materials[1].params, sizeof albedo);
    assert_float_equal(albedo[0], 0.5, 0);
    /* shapes: the disk normal is normalised, scale 2 is uniform, defaults for the rest */
    assert_int_equal(d.shapes[0].type, PM_SHAPE_DISK);
    assert_int_equal(d.shapes[0].material, 1);
    assert_float_equal(d.shapes[0].prm.normal.y, 1, 0);
    assert_int_equal(d.shapes[0].prm.has_transform, 1);
    assert_float_equal(d.shapes[0].prm.scale.x, 2, 0);
    assert_float_equal(d.shapes[0].prm.scale.z, 2, 0);
    assert_float_equal(d.shapes[0].prm.rotate_deg.y, 0, 0);
    assert_int_equal(d.shapes[1].material, 0);
    assert_int_equal(d.shapes[1].prm.capped, 1);
    assert_int_equal(d.shapes[1].prm.has_transform, 0);
    assert_float_equal(d.shapes[1].prm.scale.y, 1, 0);
    assert_null(d.shapes[1].mesh);
    /* lights */
    assert_int_equal(d.lights[0].type, PM_LIGHT_POINT);
    assert_int_equal(d.lights[1].type, PM_LIGHT_SPHERE);
    assert_int_equal(d.lights[1].shape, -1);
    /* render: defaults, 1e5 accepted as an integer, AUTO stays negative */
    assert_string_equal(rs.integrator, "auto");
    assert_int_equal(rs.spp, 16);
    assert_int_equal(rs.max_depth, 1024);
    assert_int_equal(rs.photons.global, 100000);
    assert_int_equal(rs.photons.caustic, 100000);
    assert_true(rs.photons.max_radius < 0);
    assert_true(rs.photons.caustic_max_radius < 0);
    assert_int_equal(rs.photons.envelope, PM_ENVELOPE_DISC);
    pm_scene_desc_free(&d);
    /* err may be NULL */
    assert_int_equal(parse_text("{}", NULL, &d, &rs, NULL), PM_ERR_INVALID);
    assert_int_equal(parse_text("{", NULL, &d, &rs, NULL), PM_ERR_INVALID);
}

/* ---- the golden directory of bad scenes ---- */

static void test_bad_scenes(void **state)
{
    char dir[PATH_MAX];
    src_path(dir, sizeof dir, "tests/unit/bad_scenes");
    DIR *dp = opendir(dir);
    assert_non_null(dp);
    struct dirent *e;
    int n = 0, failed = 0;
    while ((e = readdir(dp)) != NULL) {
        size_t len = strlen(e->d_name);
        if (len < 6 || strcmp(e->d_name + len - 5, ".json") != 0) continue;
        char path[PATH_MAX + 300], expect_path[PATH_MAX + 300];
        snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
        snprintf(expect_path, sizeof expect_path, "%s/%.*s.expect", dir, (int)(len - 5), e->d_name);
        char *text = slurp(path), *expect = slurp(expect_path);
        char *nl = strchr(expect, '\n');
        assert_non_null(nl);
        *nl = '\0';
        char *field = expect, *msg = nl + 1;
        if ((nl = strchr(msg, '\n')) != NULL) *nl = '\0';

        pm_scene_desc d;
        pm_render_settings rs;
        pm_error err = {0};
        pm_status st = parse_text(text, dir, &d, &rs, &err);
        size_t flen = strlen(field);
        int prefix = flen > 0 && field[flen - 1] == '*';
        int field_ok = prefix ? strncmp(err.field, field, flen - 1) == 0 : strcmp(err.field, field) == 0;
        if (st == PM_OK || !field_ok || !strstr(err.message, msg)) {
            print_error("%s: got status %s field \"%s\" message \"%s\"; expected field \"%s\" message ~ \"%s\"\n",
                        e->d_name, pm_status_name(st), err.field, err.message, field, msg);
            failed++;
        }
        /* The message is a full sentence that starts with the field. */
        if (st != PM_OK && err.field[0] && strncmp(err.message, err.field, strlen(err.field)) != 0) {
            print_error("%s: message does not start with the field: %s\n", e->d_name, err.message);
            failed++;
        }
        if (st == PM_OK) pm_scene_desc_free(&d);
        free(text);
        free(expect);
        n++;
    }
    closedir(dp);
    assert_true(n >= 25);
    assert_int_equal(failed, 0);
}

/* ---- canonical hashes ---- */

static void keys_of(const char *text, char pk[65], char vk[65])
{
    pm_scene_desc d;
    pm_render_settings rs;
    parse_ok(text, NULL, &d, &rs);
    pm_proto_photon_key(&d, &rs, pk);
    pm_proto_view_key(&d, &rs, vk);
    assert_int_equal(strlen(pk), 64);
    pm_scene_desc_free(&d);
}

/* A copy of v with every object's keys in reverse order. */
static json_t *reversed(const json_t *v)
{
    if (json_is_object(v)) {
        const char *keys[64];
        size_t n = 0;
        const char *k;
        json_t *c;
        json_object_foreach((json_t *)v, k, c) keys[n++] = k;
        json_t *o = json_object();
        while (n--) json_object_set_new(o, keys[n], reversed(json_object_get(v, keys[n])));
        return o;
    }
    if (json_is_array(v)) {
        json_t *a = json_array();
        size_t i;
        json_t *c;
        json_array_foreach(v, i, c) json_array_append_new(a, reversed(c));
        return a;
    }
    return json_deep_copy(v);
}

/* The scene text with one override applied. */
static char *with(const char *text, const char *assignment)
{
    json_t *root = json_loads(text, 0, NULL);
    assert_non_null(root);
    pm_error err;
    if (pm_proto_set_override(root, assignment, &err) != PM_OK) fail_msg("override %s: %s", assignment, err.message);
    char *out = json_dumps(root, 0);
    json_decref(root);
    return out;
}

static void test_hashes(void **state)
{
    char path[PATH_MAX];
    src_path(path, sizeof path, "scenes/cornell-specular.json");
    char *text = slurp(path);
    char pk[65], vk[65], pk2[65], vk2[65];
    keys_of(text, pk, vk);
    assert_string_not_equal(pk, vk);

    /* Key order and number spelling do not matter. */
    json_t *root = json_loads(text, 0, NULL), *rev = reversed(root);
    char *t2 = json_dumps(rev, JSON_INDENT(3));
    assert_true(strstr(t2, "\"radius\": 100") != NULL);
    char *spelled = strstr(t2, "\"radius\": 100");
    memcpy(spelled, "\"radius\": 1e2", 13);
    keys_of(t2, pk2, vk2);
    assert_string_equal(pk, pk2);
    assert_string_equal(vk, vk2);
    free(t2);
    json_decref(rev);
    json_decref(root);

    /* Explicit defaults hash like absent keys. */
    char *t = with(text, "render.max_depth=1024");
    keys_of(t, pk2, vk2);
    assert_string_equal(pk, pk2);
    assert_string_equal(vk, vk2);
    free(t);

    /* Camera and non-photon render settings change only the view key; so do the photon
     * settings that only steer lookups. (The image size changes both before the automatic
     * photon counts are resolved: they come from it; see test_photon_key_resolved.) */
    const char *view_only[] = {"camera.position=[278,273,-700]", "camera.fov_y_deg=30", "render.spp=64",
                               "render.integrator=photonmap", "render.max_depth=8", "render.photons.shadow_estimate=40"};
    for (size_t i = 0; i < sizeof view_only / sizeof *view_only; i++) {
        t = with(text, view_only[i]);
        keys_of(t, pk2, vk2);
        if (strcmp(pk, pk2) != 0) fail_msg("%s changed the photon key", view_only[i]);
        if (strcmp(vk, vk2) == 0) fail_msg("%s did not change the view key", view_only[i]);
        free(t);
    }
    /* Scene content and photon settings change the photon key (not the view key). */
    const char *photon[] = {"lights[0].radiance=[17,12,5]", "materials.white.albedo=[0.5,0.5,0.5]",
                            "materials.glass.ior=1.33", "render.photons.global=1e5", "render.seed=2",
                            "shapes[5].radius=99", "shapes[5].transform={\"translate\":[1,0,0]}",
                            "render.photons.filter=cone"};
    for (size_t i = 0; i < sizeof photon / sizeof *photon; i++) {
        t = with(text, photon[i]);
        keys_of(t, pk2, vk2);
        if (strcmp(pk, pk2) == 0) fail_msg("%s did not change the photon key", photon[i]);
        if (strcmp(vk, vk2) != 0) fail_msg("%s changed the view key", photon[i]);
        free(t);
    }
    /* Unresolved automatic counts will come from the image size: it is in the photon key. */
    t = with(text, "image.width=128");
    keys_of(t, pk2, vk2);
    assert_string_not_equal(pk, pk2);
    assert_string_not_equal(vk, vk2);
    free(t);
    free(text);
}

/* The resolved photon key of a scene text with overrides (NULL-terminated), and the job's
 * resolved settings. */
static void resolved_key(const char *text, const char *const *sets, pm_pool *pool, char pk[65], pm_render_settings *out)
{
    char *t = strdup(text);
    for (int i = 0; sets && sets[i]; i++) {
        char *t2 = with(t, sets[i]);
        free(t);
        t = t2;
    }
    pm_scene_desc d;
    pm_render_settings rs;
    parse_ok(t, NULL, &d, &rs);
    free(t);
    pm_scene *scene = NULL;
    pm_error err;
    assert_int_equal(pm_scene_build(&d, &scene, &err), PM_OK);
    pm_render_job job;
    memset(&job, 0, sizeof job);
    job.scene = scene;
    job.settings = rs;
    job.pool = pool;
    assert_int_equal(pm_render_resolve(&job, &err), PM_OK);
    assert_true(job.resolved);
    pm_proto_photon_key(&d, &job.settings, pk);
    if (out) *out = job.settings;
    pm_scene_free(scene);
    pm_scene_desc_free(&d);
}

/* Jobs that would build different photon maps never share a key; jobs that would build the
 * same maps always do (issue 15: a 512x512 job reused the maps of a 64x64 one). */
static void test_photon_key_resolved(void **state)
{
    char path[PATH_MAX];
    src_path(path, sizeof path, "scenes/cornell-specular.json");
    char *text = slurp(path);
    pm_pool *pool = pm_pool_new(2), *pool1 = pm_pool_new(1);
    assert_non_null(pool);
    assert_non_null(pool1);
    char k64[65], k512[65], k512b[65], k[65];
    pm_render_settings r64, r512, r;
    const char *s64[] = {"render.integrator=photonmap", "image.width=64", "image.height=64", NULL};
    const char *s512[] = {"render.integrator=photonmap", "image.width=512", "image.height=512", NULL};
    resolved_key(text, s64, pool, k64, &r64);
    resolved_key(text, s512, pool, k512, &r512);
    /* Two image sizes: different automatic counts, different keys. */
    assert_int_equal(r64.photons.global, 50000);   /* the floor: 2 x 4096 pixels is less */
    assert_int_equal(r512.photons.global, 524288); /* 2 per pixel */
    assert_int_equal(r512.photons.caustic, 262144);
    assert_int_equal(r512.photons.max_emitted, 30 * 524288);
    assert_true(r512.photons.max_radius > 0.0f && r512.photons.max_radius < r64.photons.max_radius);
    assert_string_not_equal(k64, k512);
    /* The same size, another camera and spp: the same maps, the same key. */
    const char *s512cam[] = {"render.integrator=photonmap", "image.width=512", "image.height=512",
                             "camera.position=[300,250,-700]", "render.spp=7", NULL};
    resolved_key(text, s512cam, pool, k512b, NULL);
    assert_string_equal(k512, k512b);
    /* photonmap-direct builds the same maps. */
    const char *s512pd[] = {"render.integrator=photonmap-direct", "image.width=512", "image.height=512", NULL};
    resolved_key(text, s512pd, pool, k, NULL);
    assert_string_equal(k512, k);
    /* A band of the same image: the same maps (the counts come from the whole image). */
    const char *s512band[] = {"render.integrator=photonmap", "image.width=512", "image.height=512", "render.split.count=4",
                              "render.split.index=1", NULL};
    resolved_key(text, s512band, pool, k, NULL);
    assert_string_equal(k512, k);
    /* Giving the values the automatic choice resolves to builds the same maps: same key. */
    char g[64], c[64], e[64], rg[64], rc[64];
    snprintf(g, sizeof g, "render.photons.global=%llu", (unsigned long long)r512.photons.global);
    snprintf(c, sizeof c, "render.photons.caustic=%llu", (unsigned long long)r512.photons.caustic);
    snprintf(e, sizeof e, "render.photons.max_emitted=%llu", (unsigned long long)r512.photons.max_emitted);
    snprintf(rg, sizeof rg, "render.photons.max_radius=%.9g", r512.photons.max_radius);
    snprintf(rc, sizeof rc, "render.photons.caustic_max_radius=%.9g", r512.photons.caustic_max_radius);
    const char *given[] = {"render.integrator=photonmap", "image.width=512", "image.height=512", g, c, e, rg, rc, NULL};
    resolved_key(text, given, pool, k, &r);
    assert_string_equal(k512, k);
    /* ... but another count is another key. */
    const char *other[] = {"render.integrator=photonmap", "image.width=512", "image.height=512",
                           "render.photons.global=500000", NULL};
    resolved_key(text, other, pool, k, NULL);
    assert_string_not_equal(k512, k);
    /* The resolution (pilot included) does not depend on the thread count. */
    resolved_key(text, s512, pool1, k, &r);
    assert_string_equal(k512, k);
    assert_float_equal(r.photons.max_radius, r512.photons.max_radius, 0);
    assert_float_equal(r.photons.caustic_max_radius, r512.photons.caustic_max_radius, 0);
    pm_pool_free(pool);
    pm_pool_free(pool1);
    free(text);
}

/* ---- --set overrides ---- */

static void test_overrides(void **state)
{
    json_t *root = json_loads(minimal_scene, 0, NULL);
    assert_non_null(root);
    json_object_del(root, "render"); /* render.* must create the object */
    pm_error err;
    const char *sets[] = {"render.spp=64", "camera.fov_y_deg=30", "render.photons.global=1e5",
                          "materials.m.albedo=[0.25,0.5,0.75]", "shapes[0].radius=3", "render.integrator=direct",
                          "shapes[1].capped=false", "image.width=320"};
    for (size_t i = 0; i < sizeof sets / sizeof *sets; i++)
        if (pm_proto_set_override(root, sets[i], &err) != PM_OK) fail_msg("%s: %s", sets[i], err.message);
    pm_scene_desc d;
    pm_render_settings rs;
    assert_int_equal(pm_proto_scene_from_json(root, NULL, &d, &rs, &err), PM_OK);
    assert_int_equal(rs.spp, 64);
    assert_int_equal(rs.photons.global, 100000);
    assert_string_equal(rs.integrator, "direct");
    assert_float_equal(d.camera.fov_y_deg, 30, 0);
    assert_float_equal(d.shapes[0].prm.radius, 3, 0);
    assert_int_equal(d.shapes[1].prm.capped, 0);
    assert_int_equal(d.width, 320);
    float albedo[3];
    memcpy(albedo, d.materials[pm_scene_desc_find_material(&d, "m")].params, sizeof albedo);
    assert_float_equal(albedo[2], 0.75, 1e-7);
    pm_scene_desc_free(&d);

    /* Bad assignments are rejected naming the key. */
    const char *bad[][2] = {{"spp", ""},
                            {"=5", ""},
                            {"shapes[9].radius=1", "shapes[9].radius"},
                            {"camera.position.x=1", "camera.position.x"},
                            {"render..spp=1", "render..spp"},
                            {"shapes[x].radius=1", "shapes[x].radius"}};
    for (size_t i = 0; i < sizeof bad / sizeof *bad; i++) {
        pm_error_clear(&err);
        if (pm_proto_set_override(root, bad[i][0], &err) == PM_OK) fail_msg("%s was accepted", bad[i][0]);
        assert_string_equal(err.field, bad[i][1]);
    }
    /* A value that breaks a rule is caught by the normal validation, at the right place. */
    assert_int_equal(pm_proto_set_override(root, "render.spp=0", &err), PM_OK);
    assert_int_equal(pm_proto_scene_from_json(root, NULL, &d, &rs, &err), PM_ERR_INVALID);
    assert_string_equal(err.field, "render.spp");
    assert_int_equal(pm_proto_set_override(root, "render.spp=8", &err), PM_OK);
    assert_int_equal(pm_proto_set_override(root, "render.colour=red", &err), PM_OK);
    assert_int_equal(pm_proto_scene_from_json(root, NULL, &d, &rs, &err), PM_ERR_INVALID);
    assert_string_equal(err.field, "render.colour");
    json_decref(root);

    /* apply_render on its own (a job's "render" object) */
    pm_render_settings_default(&rs);
    json_t *job = json_loads("{\"spp\": 2, \"photons\": {\"caustic\": 10}}", 0, NULL);
    assert_int_equal(pm_proto_apply_render(job, "job.render", &rs, &err), PM_OK);
    assert_int_equal(rs.spp, 2);
    assert_int_equal(rs.photons.caustic, 10);
    json_decref(job);
    job = json_loads("{\"spp\": -2}", 0, NULL);
    assert_int_equal(pm_proto_apply_render(job, "job.render", &rs, &err), PM_ERR_INVALID);
    assert_string_equal(err.field, "job.render.spp");
    json_decref(job);
}

/* ---- meshes ---- */

static const char *tetra_obj = "# tetrahedron\n"
                               "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"
                               "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";

/* The photon key takes meshes, textures and environment images by their contents, never their
 * paths: the same files under other names in another directory (two bundle jobs) give the same
 * key; one byte of geometry or of a pixel changed gives another; a comment-only edit of an OBJ
 * (nothing loaded changes, so the maps would be the same) keeps it. */
static void key_in_dir(const char *dir, const char *mesh, const char *obj, const char *tex, const char *ppm,
                       const char *env, const char *env_ppm, char pk[65])
{
    char p[PATH_MAX + 64], text[2048];
    snprintf(p, sizeof p, "%s/%s", dir, mesh);
    write_file(p, obj);
    snprintf(p, sizeof p, "%s/%s", dir, tex);
    write_file(p, ppm);
    snprintf(p, sizeof p, "%s/%s", dir, env);
    write_file(p, env_ppm);
    snprintf(text, sizeof text,
             "{\"camera\": {\"position\": [0, 0, -5], \"look_at\": [0, 0, 0]},"
             " \"materials\": {\"m\": {\"type\": \"lambert\", \"albedo\": {\"texture\": \"%s\"}}},"
             " \"shapes\": [{\"type\": \"mesh\", \"file\": \"%s\", \"material\": \"m\"}],"
             " \"lights\": [{\"type\": \"point\", \"position\": [0, 5, 0], \"intensity\": [1, 1, 1]},"
             "              {\"type\": \"environment\", \"file\": \"%s\"}]}",
             tex, mesh, env);
    pm_scene_desc d;
    pm_render_settings rs;
    parse_ok(text, dir, &d, &rs);
    pm_proto_photon_key(&d, &rs, pk);
    pm_scene_desc_free(&d);
}

static void test_photon_key_file_contents(void **state)
{
    (void)state;
    char tmpl[] = "/tmp/pm_test_key_XXXXXX";
    char *dir = mkdtemp(tmpl);
    assert_non_null(dir);
    char a[PATH_MAX], b[PATH_MAX];
    snprintf(a, sizeof a, "%s/a", dir);
    snprintf(b, sizeof b, "%s/b", dir);
    assert_int_equal(mkdir(a, 0700), 0);
    assert_int_equal(mkdir(b, 0700), 0);
    const char *obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvt 0 0\nvt 1 0\nvt 0 1\nvt 1 1\n"
                      "f 1/1 3/3 2/2\nf 1/1 2/2 4/4\nf 1/1 4/4 3/3\nf 2/2 3/3 4/4\n";
    const char *obj_byte = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 2\nvt 0 0\nvt 1 0\nvt 0 1\nvt 1 1\n"
                           "f 1/1 3/3 2/2\nf 1/1 2/2 4/4\nf 1/1 4/4 3/3\nf 2/2 3/3 4/4\n";
    char obj_comment[1024];
    snprintf(obj_comment, sizeof obj_comment, "# edited: a comment only\n%s", obj);
    const char *ppm = "P3\n2 2\n255\n200 10 10  10 200 10\n10 10 200  200 200 200\n";
    const char *ppm_byte = "P3\n2 2\n255\n200 10 10  10 200 10\n10 10 200  200 200 201\n";
    const char *sky = "P3\n4 2\n255\n90 90 200 90 90 200 90 90 200 90 90 200\n40 40 40 40 40 40 40 40 40 40 40 40\n";
    const char *sky_byte = "P3\n4 2\n255\n90 90 200 90 90 200 90 90 200 90 90 201\n40 40 40 40 40 40 40 40 40 40 40 40\n";
    char k1[65], k2[65], k3[65], k4[65], k5[65], k6[65];
    key_in_dir(a, "tet.obj", obj, "wood.ppm", ppm, "sky.ppm", sky, k1);
    key_in_dir(b, "bunny.obj", obj, "tex.ppm", ppm, "env.ppm", sky, k2);
    assert_string_equal(k1, k2); /* same files, other names, other directory */
    key_in_dir(b, "bunny.obj", obj_byte, "tex.ppm", ppm, "env.ppm", sky, k3);
    assert_string_not_equal(k1, k3); /* one byte of geometry */
    key_in_dir(b, "bunny.obj", obj, "tex.ppm", ppm_byte, "env.ppm", sky, k4);
    assert_string_not_equal(k1, k4); /* one byte of a texture pixel */
    key_in_dir(b, "bunny.obj", obj, "tex.ppm", ppm, "env.ppm", sky_byte, k5);
    assert_string_not_equal(k1, k5); /* one byte of an environment pixel */
    assert_string_not_equal(k3, k4);
    assert_string_not_equal(k4, k5);
    key_in_dir(b, "bunny.obj", obj_comment, "tex.ppm", ppm, "env.ppm", sky, k6);
    assert_string_equal(k1, k6); /* nothing loaded changed: the same maps */
    char cmd[PATH_MAX + 16];
    snprintf(cmd, sizeof cmd, "rm -rf %s", dir);
    assert_int_equal(system(cmd), 0);
}

static void test_mesh_load(void **state)
{
    char tmpl[] = "/tmp/pm_test_proto_XXXXXX";
    char *dir = mkdtemp(tmpl);
    assert_non_null(dir);
    char scene_dir[PATH_MAX], p[PATH_MAX + 64], outside[PATH_MAX + 64];
    snprintf(scene_dir, sizeof scene_dir, "%s/scene", dir);
    assert_int_equal(mkdir(scene_dir, 0700), 0);
    snprintf(p, sizeof p, "%s/scene/tet.obj", dir);
    write_file(p, tetra_obj);

    pm_mesh *m = NULL;
    pm_error err = {0};
    if (pm_mesh_load(p, &m, &err) != PM_OK) fail_msg("mesh load: %s", err.message);
    assert_int_equal(m->nverts, 4);
    assert_int_equal(m->ntris, 4);
    assert_null(m->n); /* the file has no normals */
    for (uint32_t i = 0; i < 3 * m->ntris; i++) assert_true(m->idx[i] < m->nverts);
    float sum = 0;
    for (uint32_t i = 0; i < m->nverts; i++) sum += m->p[i].x + m->p[i].y + m->p[i].z;
    assert_float_equal(sum, 3, 1e-6);
    pm_mesh_free(m);

    /* A quad face with normals and UVs is triangulated; the normals and UVs are kept. */
    snprintf(p, sizeof p, "%s/scene/quad.obj", dir);
    write_file(p, "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
                  "f 1/1/1 2/2/1 3/3/1 4/4/1\n");
    assert_int_equal(pm_mesh_load(p, &m, &err), PM_OK);
    assert_int_equal(m->ntris, 2);
    assert_int_equal(m->nverts, 4);
    assert_non_null(m->n);
    assert_non_null(m->uv);
    assert_float_equal(m->n[0].z, 1, 1e-6);
    pm_mesh_free(m);

    /* Missing and non-mesh files */
    snprintf(p, sizeof p, "%s/scene/none.obj", dir);
    assert_int_equal(pm_mesh_load(p, &m, &err), PM_ERR_NOT_FOUND);
    snprintf(p, sizeof p, "%s/scene/empty.obj", dir);
    write_file(p, "# nothing\n");
    assert_int_not_equal(pm_mesh_load(p, &m, &err), PM_OK);
    assert_null(m);

    /* Through a scene: relative path, transform stored (not applied), mesh bytes in the hash. */
    const char *scene_fmt =
        "{\"camera\": {\"position\": [0, 0, -5], \"look_at\": [0, 0, 0]},"
        " \"materials\": {\"m\": {\"type\": \"lambert\"}},"
        " \"shapes\": [{\"type\": \"mesh\", \"file\": \"%s\", \"material\": \"m\","
        "              \"transform\": {\"translate\": [1, 2, 3], \"rotate_deg\": [0, 90, 0], \"scale\": 2}}],"
        " \"lights\": [{\"type\": \"point\", \"position\": [0, 5, 0], \"intensity\": [1, 1, 1]}]}";
    char text[2048];
    snprintf(text, sizeof text, scene_fmt, "tet.obj");
    pm_scene_desc d;
    pm_render_settings rs;
    parse_ok(text, scene_dir, &d, &rs);
    assert_non_null(d.shapes[0].mesh);
    assert_int_equal(d.shapes[0].mesh->ntris, 4);
    assert_int_equal(d.shapes[0].prm.has_transform, 1);
    assert_float_equal(d.shapes[0].prm.translate.z, 3, 0);
    assert_float_equal(d.shapes[0].prm.rotate_deg.y, 90, 0);
    assert_float_equal(d.shapes[0].mesh->p[1].x + d.shapes[0].mesh->p[1].y + d.shapes[0].mesh->p[1].z, 1, 1e-6);
    char pk1[65], pk2[65];
    pm_proto_photon_key(&d, &rs, pk1);
    pm_scene_desc_free(&d);
    snprintf(p, sizeof p, "%s/scene/tet.obj", dir);
    write_file(p, "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1.5\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n");
    parse_ok(text, scene_dir, &d, &rs);
    pm_proto_photon_key(&d, &rs, pk2);
    assert_string_not_equal(pk1, pk2);
    pm_scene_desc_free(&d);

    /* Meshes are forbidden without a base directory; symlinks may not lead out. */
    assert_int_equal(parse_text(text, NULL, &d, &rs, &err), PM_ERR_INVALID);
    assert_string_equal(err.field, "shapes[0].file");
    snprintf(outside, sizeof outside, "%s/outside.obj", dir);
    write_file(outside, tetra_obj);
    snprintf(p, sizeof p, "%s/scene/link.obj", dir);
    assert_int_equal(symlink(outside, p), 0);
    snprintf(text, sizeof text, scene_fmt, "link.obj");
    assert_int_equal(parse_text(text, scene_dir, &d, &rs, &err), PM_ERR_INVALID);
    assert_string_equal(err.field, "shapes[0].file");
    assert_non_null(strstr(err.message, "outside"));
    /* A symlink that stays inside is fine. */
    snprintf(p, sizeof p, "%s/scene/inner.obj", dir);
    assert_int_equal(symlink("tet.obj", p), 0);
    snprintf(text, sizeof text, scene_fmt, "inner.obj");
    parse_ok(text, scene_dir, &d, &rs);
    pm_scene_desc_free(&d);

    const char *files[] = {"scene/tet.obj", "scene/quad.obj", "scene/empty.obj", "scene/link.obj",
                           "scene/inner.obj", "outside.obj"};
    for (size_t i = 0; i < sizeof files / sizeof *files; i++) {
        snprintf(p, sizeof p, "%s/%s", dir, files[i]);
        unlink(p);
    }
    rmdir(scene_dir);
    rmdir(dir);
}

/* ---- the shipped schema and docs are the generated ones ---- */

static char *generated(void (*gen)(FILE *))
{
    char *buf = NULL;
    size_t len = 0;
    FILE *f = open_memstream(&buf, &len);
    assert_non_null(f);
    gen(f);
    fclose(f);
    return buf;
}

static void test_schema_and_docs(void **state)
{
    char path[PATH_MAX];
    char *schema = generated(pm_proto_write_schema);
    json_error_t je;
    json_t *js = json_loads(schema, JSON_REJECT_DUPLICATES, &je);
    assert_non_null(js);
    assert_non_null(json_object_get(json_object_get(json_object_get(js, "properties"), "render"), "properties"));
    json_decref(js);
    src_path(path, sizeof path, "proto/scene.schema.json");
    char *shipped = slurp(path);
    if (strcmp(schema, shipped) != 0)
        fail_msg("proto/scene.schema.json is stale: regenerate it with pm_proto_write_schema");
    free(shipped);
    free(schema);

    char *docs = generated(pm_proto_write_docs);
    src_path(path, sizeof path, "proto/scene.md");
    char *md = slurp(path);
    if (!strstr(md, docs)) fail_msg("proto/scene.md's generated section is stale: regenerate it with pm_proto_write_docs");
    free(md);
    free(docs);
}


/* RFC 7386 Appendix A: every (target, patch, result) example of the RFC, verbatim. */
static void test_merge_patch_rfc7386(void **state)
{
    (void)state;
    static const char *const cases[][3] = {
        {"{\"a\":\"b\"}", "{\"a\":\"c\"}", "{\"a\":\"c\"}"},
        {"{\"a\":\"b\"}", "{\"b\":\"c\"}", "{\"a\":\"b\",\"b\":\"c\"}"},
        {"{\"a\":\"b\"}", "{\"a\":null}", "{}"},
        {"{\"a\":\"b\",\"b\":\"c\"}", "{\"a\":null}", "{\"b\":\"c\"}"},
        {"{\"a\":[\"b\"]}", "{\"a\":\"c\"}", "{\"a\":\"c\"}"},
        {"{\"a\":\"c\"}", "{\"a\":[\"b\"]}", "{\"a\":[\"b\"]}"},
        {"{\"a\":{\"b\":\"c\"}}", "{\"a\":{\"b\":\"d\",\"c\":null}}", "{\"a\":{\"b\":\"d\"}}"},
        {"{\"a\":[{\"b\":\"c\"}]}", "{\"a\":[1]}", "{\"a\":[1]}"},
        {"[\"a\",\"b\"]", "[\"c\",\"d\"]", "[\"c\",\"d\"]"},
        {"{\"a\":\"b\"}", "[\"c\"]", "[\"c\"]"},
        {"{\"a\":\"foo\"}", "null", "null"},
        {"{\"a\":\"foo\"}", "\"bar\"", "\"bar\""},
        {"{\"e\":null}", "{\"a\":1}", "{\"e\":null,\"a\":1}"},
        {"[1,2]", "{\"a\":\"b\",\"c\":null}", "{\"a\":\"b\"}"},
        {"{}", "{\"a\":{\"bb\":{\"ccc\":null}}}", "{\"a\":{\"bb\":{}}}"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        json_t *target = json_loads(cases[i][0], JSON_DECODE_ANY, NULL);
        json_t *patch = json_loads(cases[i][1], JSON_DECODE_ANY, NULL);
        json_t *want = json_loads(cases[i][2], JSON_DECODE_ANY, NULL);
        assert_non_null(target);
        assert_non_null(patch);
        assert_non_null(want);
        json_t *got = pm_proto_merge_patch(target, patch);
        assert_non_null(got);
        if (!json_equal(got, want)) {
            char *g = json_dumps(got, JSON_ENCODE_ANY);
            print_error("case %zu: got %s, want %s\n", i, g, cases[i][2]);
            free(g);
            fail();
        }
        json_decref(got);
        json_decref(patch);
        json_decref(want);
    }
    /* the error-field locator: a field set by the patch, one only in the stored scene */
    json_t *patch = json_loads("{\"camera\":{\"fov_y_deg\":-5},\"materials\":[{}]}", 0, NULL);
    assert_true(pm_proto_field_in_patch(patch, "camera.fov_y_deg"));
    assert_true(pm_proto_field_in_patch(patch, "materials[0].albedo"));
    assert_false(pm_proto_field_in_patch(patch, "camera.position"));
    assert_false(pm_proto_field_in_patch(patch, "shapes[0].radius"));
    assert_false(pm_proto_field_in_patch(patch, ""));
    json_decref(patch);
}

int main(void)
{
    const char *env = getenv("PM_SOURCE_DIR");
    const char *file = __FILE__; /* tests/unit/test_proto.c, relative to the root or absolute */
    const char *tail = strstr(file, "tests/unit/test_proto.c");
    if (env) snprintf(root_dir, sizeof root_dir, "%s", env);
    else if (file[0] == '/' && tail) snprintf(root_dir, sizeof root_dir, "%.*s", (int)(tail - file), file);
    else snprintf(root_dir, sizeof root_dir, ".");
    /* Not run from the root: the binary is ROOT/build/tests/test_proto. */
    struct stat sb;
    char probe[PATH_MAX];
    src_path(probe, sizeof probe, "scenes");
    if (!env && stat(probe, &sb) != 0) {
        ssize_t n = readlink("/proc/self/exe", root_dir, sizeof root_dir - 1);
        root_dir[n > 0 ? n : 0] = '\0';
        for (int up = 0; up < 3; up++) {
            char *slash = strrchr(root_dir, '/');
            if (slash) *slash = '\0';
        }
    }

    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_bundled_scenes), cmocka_unit_test(test_defaults),  cmocka_unit_test(test_bad_scenes),
        cmocka_unit_test(test_hashes),         cmocka_unit_test(test_photon_key_resolved), cmocka_unit_test(test_overrides), cmocka_unit_test(test_mesh_load), cmocka_unit_test(test_photon_key_file_contents),
        cmocka_unit_test(test_schema_and_docs), cmocka_unit_test(test_merge_patch_rfc7386),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
