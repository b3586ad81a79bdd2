/* test_pbrt.c — the pbrt importer (proto/pbrt_*.c) on small hand-written pbrt snippets (inline,
 * and files in tests/unit/pbrt/): tokens and syntax errors with their line, every directive of
 * the issue (camera and film, the transform directives, attributes, instancing, includes,
 * every shape, material, texture and light kind), the unsupported-feature notes with file and
 * line, and the orientation of the picture: an asymmetric scene rendered and the objects found
 * where pbrt's conventions put them (computed here from the camera, not from an earlier run). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "pbrt_internal.h"
#include "pm_film.h"
#include "pm_import.h"
#include "pm_mesh_load.h"
#include "pm_proto.h"
#include "pm_pool.h"
#include "pm_render.h"

/* ---- helpers ---- */

static pm_import_report rep;
static pm_error err;

/* Import text (a dry run: nothing written); NULL and err set on failure. */
static json_t *imp(const char *text)
{
    pm_import_report_free(&rep);
    pm_import_report_init(&rep);
    pm_error_clear(&err);
    json_t *root = NULL;
    pm_import_options opt = {.prefix = "t", .camera = -1};
    pm_status st = pm_import_pbrt_text(text, strlen(text), "t.pbrt", "tests/unit/pbrt", &opt, &root, &rep, &err);
    return st == PM_OK ? root : NULL;
}

static json_t *imp_ok(const char *text)
{
    json_t *r = imp(text);
    if (!r) fail_msg("import failed: %s", err.message);
    return r;
}

/* A number at a dotted path with [i] indices ("shapes[0].center[1]"). */
static double num(const json_t *root, const char *path)
{
    const json_t *v = root;
    char key[64];
    const char *p = path;
    while (*p && v) {
        if (*p == '.') p++;
        if (*p == '[') {
            v = json_array_get(v, (size_t)strtol(p + 1, (char **)&p, 10));
            p++;
            continue;
        }
        size_t k = strcspn(p, ".[");
        snprintf(key, sizeof key, "%.*s", (int)k, p);
        v = json_object_get(v, key);
        p += k;
    }
    if (!json_is_number(v)) fail_msg("%s is not a number", path);
    return json_number_value(v);
}

static const char *str(const json_t *root, const char *path)
{
    const json_t *v = root;
    char key[64];
    const char *p = path;
    while (*p && v) {
        if (*p == '.') p++;
        if (*p == '[') {
            v = json_array_get(v, (size_t)strtol(p + 1, (char **)&p, 10));
            p++;
            continue;
        }
        size_t k = strcspn(p, ".[");
        snprintf(key, sizeof key, "%.*s", (int)k, p);
        v = json_object_get(v, key);
        p += k;
    }
    return json_is_string(v) ? json_string_value(v) : "";
}

#define NEAR(a, b) assert_true(fabs((a) - (b)) < 1e-5)

static int has_note(const char *needle, int line)
{
    for (int i = 0; i < rep.nnotes; i++)
        if (strstr(rep.notes[i].msg, needle) && (line < 0 || rep.notes[i].line == line)) return 1;
    return 0;
}

#define WORLD "WorldBegin\nLightSource \"point\" \"rgb I\" [1 1 1]\n"
#define HEAD "LookAt 0 0 -5 0 0 0 0 1 0\nCamera \"perspective\"\nWorldBegin\nLightSource \"point\" \"rgb I\" [1 1 1]\n"

/* ---- tokens and syntax ---- */

static void test_lexer(void **state)
{
    const char *t = "Shape # comment \"ignored\"\n \"sphere\" [ 1 -2.5e3 .5 +4 ] \"a \\\"q\\\"\" true";
    pbrt_lexer lx;
    pbrt_lex_init(&lx, t, strlen(t), "x.pbrt");
    pbrt_token k;
    pm_error e;
    assert_int_equal(pbrt_lex_next(&lx, &k, &e), PM_OK);
    assert_int_equal(k.kind, PBRT_TOK_IDENT);
    assert_int_equal(k.len, 5);
    assert_int_equal(pbrt_lex_next(&lx, &k, &e), PM_OK);
    assert_int_equal(k.kind, PBRT_TOK_STRING);
    assert_int_equal(k.line, 2);
    assert_int_equal(pbrt_lex_next(&lx, &k, &e), PM_OK);
    assert_int_equal(k.kind, PBRT_TOK_LBRACK);
    double want[] = {1, -2500, 0.5, 4};
    for (int i = 0; i < 4; i++) {
        assert_int_equal(pbrt_lex_next(&lx, &k, &e), PM_OK);
        assert_int_equal(k.kind, PBRT_TOK_NUMBER);
        NEAR(k.num, want[i]);
    }
    assert_int_equal(pbrt_lex_next(&lx, &k, &e), PM_OK);
    assert_int_equal(k.kind, PBRT_TOK_RBRACK);
    assert_int_equal(pbrt_lex_next(&lx, &k, &e), PM_OK);
    char s[32];
    assert_int_equal(pbrt_unescape(&k, s, sizeof s), 0);
    assert_string_equal(s, "a \"q\"");
    assert_int_equal(pbrt_lex_next(&lx, &k, &e), PM_OK);
    assert_int_equal(k.kind, PBRT_TOK_IDENT);
    assert_int_equal(pbrt_lex_next(&lx, &k, &e), PM_OK);
    assert_int_equal(k.kind, PBRT_TOK_EOF);
}

static void test_syntax_errors(void **state)
{
    static const struct {
        const char *text, *msg;
    } cases[] = {
        {"WorldBegin\n\n\"unterminated", "t.pbrt:3: unterminated string"},
        {"WorldBegin\nFrobnicate 1", "t.pbrt:2: unknown directive near \"Frobnicate\""},
        {"LookAt 0 0 0\n", "t.pbrt:2: LookAt expects 9 numbers"},
        {"WorldBegin\n  Shape \"sphere\" \"float radius\" [1 \"x\"]", "t.pbrt:2: mixed value kinds"},
        {"WorldBegin\nShape \"sphere\" \"radius\" 1", "expected a parameter declaration"},
        {"WorldBegin\nShape \"sphere\" \"float radius\" [1", "t.pbrt:2: unexpected end of file"},
        {"Shape \"sphere\" \"float r\" 1.5.2", "malformed number"},
        {"WorldBegin @", "t.pbrt:1: unexpected character '@'"},
        {"Shape \"sphere\" \"float radius\" true", "not a bool"},
        {"LookAt 0 0 0 0 0 0 0 1 0", "LookAt: the eye equals the target"},
        {"Include \"../x.pbrt\"", "must not contain \"..\""},
        {"Include \"/etc/passwd\"", "must be a relative path"},
        {"Include \"nothere.pbrt\"", "not found"},
        {HEAD "Shape \"trianglemesh\" \"point3 P\" [0 0 0 1 0 0 0 1 0] \"integer indices\" [0 1 7]", "index 7 is out of range"},
        {HEAD "Shape \"trianglemesh\" \"point3 P\" [0 0 0 1 0 0 0 1]", "must hold whole points"},
        {HEAD "ObjectBegin \"a\"\nObjectBegin \"b\"", "t.pbrt:6: ObjectBegin inside another ObjectBegin"},
        {HEAD "Scale 0 0 0\nShape \"trianglemesh\" \"point3 P\" [0 0 0 1 0 0 0 1 0]", "singular"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        json_t *r = imp(cases[i].text);
        if (r) fail_msg("case %zu imported", i);
        if (!strstr(err.message, cases[i].msg)) fail_msg("case %zu: \"%s\" lacks \"%s\"", i, err.message, cases[i].msg);
        assert_int_not_equal(err.code, PM_OK);
    }
}

static void test_params(void **state)
{
    json_t *r = imp_ok("Sampler \"halton\" \"integer pixelsamples\" 7\nIntegrator \"volpath\" \"integer maxdepth\" [ 9 ]\n"
                       "Film \"rgb\" \"integer xresolution\" [200] \"integer yresolution\" 100 \"string filename\" [\"out.png\"]\n"
                       "  \"float cropwindow\" [0.25 0.75 0 0.5]\n" HEAD);
    assert_int_equal((int)num(r, "render.spp"), 7);
    assert_int_equal((int)num(r, "render.max_depth"), 9);
    assert_string_equal(str(r, "render.integrator"), "path");
    assert_int_equal((int)num(r, "image.width"), 200);
    assert_int_equal((int)num(r, "image.height"), 100);
    assert_string_equal(rep.film_filename, "out.png");
    /* pbrt's pixel bounds: ceil(res * crop) */
    assert_int_equal((int)num(r, "render.region.x0"), 50);
    assert_int_equal((int)num(r, "render.region.x1"), 150);
    assert_int_equal((int)num(r, "render.region.y0"), 0);
    assert_int_equal((int)num(r, "render.region.y1"), 50);
    json_decref(r);
    r = imp_ok("Integrator \"sppm\"\n" HEAD);
    assert_string_equal(str(r, "render.integrator"), "sppm");
    NEAR(num(r, "render.max_depth"), 5); /* pbrt's default */
    json_decref(r);
    r = imp_ok("Integrator \"bdpt\"\nIntegrator \"directlighting\"\n" HEAD);
    assert_string_equal(str(r, "render.integrator"), "direct");
    assert_true(has_note("\"bdpt\" is not available: our \"path\"", 1));
    json_decref(r);
    /* bools: bare (v4) and quoted (v3) */
    r = imp_ok(HEAD "AreaLightSource \"diffuse\" \"bool twosided\" true\nShape \"sphere\"\n"
                    "AreaLightSource \"diffuse\" \"bool twosided\" \"false\"\nShape \"sphere\"");
    assert_true(has_note("twosided", 5));
    assert_false(has_note("twosided", 7));
    json_decref(r);
}

/* ---- camera and orientation ---- */

static void test_camera(void **state)
{
    /* pbrt's image right is up x dir = +x here; ours is forward x up = -x: the world is mirrored */
    json_t *r = imp_ok("LookAt 1 2 -5  1 2 0  0 1 0\nCamera \"perspective\" \"float fov\" 30\n"
                       "Film \"rgb\" \"integer xresolution\" 64 \"integer yresolution\" 32\n"
                       "WorldBegin\nLightSource \"point\" \"rgb I\" [1 1 1]\nTranslate 3 0 0\nShape \"sphere\"");
    NEAR(num(r, "camera.position[0]"), -1);
    NEAR(num(r, "camera.position[1]"), 2);
    NEAR(num(r, "camera.position[2]"), -5);
    NEAR(num(r, "camera.look_at[0]"), -1);
    NEAR(num(r, "camera.look_at[2]"), -4);
    NEAR(num(r, "camera.up[1]"), 1);
    NEAR(num(r, "camera.fov_y_deg"), 30); /* the shorter side is vertical */
    NEAR(num(r, "shapes[0].center[0]"), -3);
    json_decref(r);
    /* portrait: pbrt's fov spans the horizontal (shorter) side */
    r = imp_ok("Camera \"perspective\" \"float fov\" 60\nFilm \"rgb\" \"integer xresolution\" 50 \"integer yresolution\" 100\n" WORLD);
    NEAR(num(r, "camera.fov_y_deg"), 2 * atan(tan(30 * M_PI / 180) * 2) * 180 / M_PI);
    json_decref(r);
    /* a file that mirrors its own camera (Scale -1 1 1, as exporters write) is kept as it is */
    r = imp_ok("Scale -1 1 1\nLookAt 0 0 -5 0 0 0 0 1 0\nCamera \"perspective\"\nWorldBegin\n"
               "LightSource \"point\" \"rgb I\" [1 1 1]\nTranslate 3 0 0\nShape \"sphere\"");
    NEAR(num(r, "shapes[0].center[0]"), 3);
    NEAR(num(r, "camera.position[2]"), -5);
    json_decref(r);
    /* lens */
    r = imp_ok("Camera \"perspective\" \"float lensradius\" 0.1 \"float focaldistance\" 4\n" WORLD);
    NEAR(num(r, "camera.aperture_radius"), 0.1);
    NEAR(num(r, "camera.focus_distance"), 4);
    json_decref(r);
    r = imp_ok("Camera \"orthographic\"\n" WORLD);
    assert_true(has_note("\"orthographic\" is not supported", 1));
    json_decref(r);
}

/* ---- transforms and the graphics state ---- */

static void test_transforms(void **state)
{
    json_t *r = imp_ok(HEAD
                       "AttributeBegin\nTranslate 1 2 3\nShape \"sphere\"\nAttributeEnd\n"           /* 0: (1,2,3) */
                       "AttributeBegin\nRotate 90 0 0 1\nTranslate 1 0 0\nShape \"sphere\"\nAttributeEnd\n" /* 1: (0,1,0) */
                       "AttributeBegin\nScale 2 2 2\nTranslate 1 0 0\nShape \"sphere\" \"float radius\" 0.5\nAttributeEnd\n" /* 2 */
                       "AttributeBegin\nTransform [1 0 0 0  0 1 0 0  0 0 1 0  4 5 6 1]\nShape \"sphere\"\nAttributeEnd\n" /* 3 */
                       "AttributeBegin\nTranslate 1 0 0\nConcatTransform [1 0 0 0  0 1 0 0  0 0 1 0  0 1 0 1]\nShape \"sphere\"\n"
                       "CoordinateSystem \"here\"\nAttributeEnd\n" /* 4: (1,1,0) */
                       "AttributeBegin\nTranslate 9 9 9\nCoordSysTransform \"here\"\nShape \"sphere\"\nAttributeEnd\n" /* 5 */
                       "TransformBegin\nTranslate 0 0 7\nTransformEnd\nShape \"sphere\"\n" /* 6: origin */
                       "AttributeBegin\nCoordSysTransform \"camera\"\nShape \"sphere\"\nAttributeEnd\n" /* 7: the eye */
                       "AttributeEnd\n");
    static const double want[8][3] = {{1, 2, 3}, {0, 1, 0}, {2, 0, 0}, {4, 5, 6}, {1, 1, 0}, {1, 1, 0}, {0, 0, 0}, {0, 0, -5}};
    for (int i = 0; i < 8; i++) {
        char p[64];
        for (int k = 0; k < 3; k++) {
            snprintf(p, sizeof p, "shapes[%d].center[%d]", i, k);
            double v = num(r, p), w = k == 0 ? -want[i][k] : want[i][k];
            if (fabs(v - w) > 1e-6) fail_msg("shape %d axis %d: %g, expected %g", i, k, v, w);
        }
    }
    NEAR(num(r, "shapes[2].radius"), 1);
    assert_true(has_note("AttributeEnd without a matching begin", 42));
    json_decref(r);
}

static void test_reverse_orientation(void **state)
{
    json_t *r = imp_ok(HEAD "Shape \"disk\" \"float height\" 1\nAttributeBegin\nReverseOrientation\nShape \"disk\"\nAttributeEnd\n"
                            "Shape \"disk\"\nRotate 90 1 0 0\nShape \"disk\" \"float radius\" 2");
    NEAR(num(r, "shapes[0].normal[2]"), 1);
    NEAR(num(r, "shapes[0].center[2]"), 1);
    NEAR(num(r, "shapes[1].normal[2]"), -1);
    NEAR(num(r, "shapes[2].normal[2]"), 1); /* restored by AttributeEnd */
    NEAR(num(r, "shapes[3].normal[1]"), -1); /* +z rotated 90 degrees about x */
    NEAR(num(r, "shapes[3].radius"), 2);
    json_decref(r);
}

static void test_instances(void **state)
{
    json_t *r = imp_ok(HEAD "ObjectBegin \"pair\"\nShape \"sphere\" \"float radius\" 0.1\nTranslate 0 1 0\nShape \"sphere\"\nObjectEnd\n"
                            "AttributeBegin\nTranslate 5 0 0\nObjectInstance \"pair\"\nAttributeEnd\n"
                            "Translate 0 0 3\nObjectInstance \"pair\"\nObjectInstance \"nothere\"");
    assert_int_equal(json_array_size(json_object_get(r, "shapes")), 4);
    NEAR(num(r, "shapes[0].center[0]"), -5);
    NEAR(num(r, "shapes[0].radius"), 0.1);
    NEAR(num(r, "shapes[1].center[1]"), 1);
    NEAR(num(r, "shapes[1].center[0]"), -5);
    NEAR(num(r, "shapes[2].center[2]"), 3);
    NEAR(num(r, "shapes[3].center[1]"), 1);
    assert_true(has_note("no such object", 16));
    json_decref(r);
}

static void test_include(void **state)
{
    pm_import_report_free(&rep);
    pm_import_report_init(&rep);
    json_t *r = NULL;
    pm_import_options opt = {.prefix = "t", .camera = -1};
    assert_int_equal(pm_import_pbrt("tests/unit/pbrt/main.pbrt", &opt, &r, &rep, &err), PM_OK);
    assert_int_equal(json_array_size(json_object_get(r, "shapes")), 2);
    assert_string_equal(str(r, "shapes[0].type"), "sphere");
    assert_string_equal(str(r, "shapes[1].type"), "mesh");
    /* the note names the included file and its line */
    int found = 0;
    for (int i = 0; i < rep.nnotes; i++)
        found |= !strcmp(rep.notes[i].file, "geometry.pbrt") && rep.notes[i].line == 4 && strstr(rep.notes[i].msg, "media");
    assert_true(found);
    json_decref(r);
    assert_int_not_equal(pm_import_pbrt("tests/unit/pbrt/escape.pbrt", &opt, &r, &rep, &err), PM_OK);
    assert_non_null(strstr(err.message, "escape.pbrt:1"));
}

/* ---- shapes, written and read back ---- */

static char tmpdir[256];

static void make_tmp(void)
{
    snprintf(tmpdir, sizeof tmpdir, "/tmp/test_pbrt.XXXXXX");
    assert_non_null(mkdtemp(tmpdir));
}

static void rm_tmp(void)
{
    DIR *d = opendir(tmpdir);
    struct dirent *e;
    char p[600];
    while (d && (e = readdir(d)))
        if (e->d_name[0] != '.') {
            snprintf(p, sizeof p, "%s/%s", tmpdir, e->d_name);
            unlink(p);
        }
    if (d) closedir(d);
    rmdir(tmpdir);
}

static json_t *imp_files(const char *text)
{
    pm_import_report_free(&rep);
    pm_import_report_init(&rep);
    json_t *root = NULL;
    pm_import_options opt = {.out_dir = tmpdir, .prefix = "t", .camera = -1};
    if (pm_import_pbrt_text(text, strlen(text), "t.pbrt", "tests/unit/pbrt", &opt, &root, &rep, &err) != PM_OK)
        fail_msg("import: %s", err.message);
    return root;
}

static pm_mesh *load(const json_t *r, int shape)
{
    char p[600];
    snprintf(p, sizeof p, "%s/%s", tmpdir, str(json_array_get(json_object_get(r, "shapes"), (size_t)shape), "file"));
    pm_mesh *m = NULL;
    pm_error e;
    if (pm_mesh_load(p, &m, &e) != PM_OK) fail_msg("load %s: %s", p, e.message);
    return m;
}

static float3 tri_normal(const pm_mesh *m, uint32_t t)
{
    const uint32_t *ix = &m->idx[3 * t];
    return f3_cross(f3_sub(m->p[ix[1]], m->p[ix[0]]), f3_sub(m->p[ix[2]], m->p[ix[0]]));
}

static void test_trianglemesh(void **state)
{
    make_tmp();
    /* a triangle counter-clockwise seen from -z (pbrt's front faces the camera at z = -5) */
    json_t *r = imp_files(HEAD "Shape \"trianglemesh\" \"point3 P\" [0 0 0  0 1 0  1 0 0] \"integer indices\" [0 1 2]\n"
                               "  \"point2 uv\" [0 0 0 1 1 0]\n"
                               "ReverseOrientation\nShape \"trianglemesh\" \"point P\" [0 0 0  0 1 0  1 0 0]\n"
                               "Shape \"trianglemesh\" \"point3 P\" [0 0 0  0 1 0  1 0 0] \"normal N\" [0 0 1 0 0 1 0 0 1]");
    assert_int_equal(rep.nmeshes, 3);
    pm_mesh *m = load(r, 0);
    assert_int_equal(m->ntris, 1);
    assert_non_null(m->uv);
    /* mirrored into our world: vertex x negated; the front still faces -z */
    int found = 0;
    for (uint32_t i = 0; i < 3; i++) found |= fabsf(m->p[i].x + 1) < 1e-6f && fabsf(m->p[i].y) < 1e-6f;
    assert_true(found);
    assert_true(tri_normal(m, 0).z < 0);
    pm_mesh_free(m);
    m = load(r, 1); /* reversed: faces +z */
    assert_true(tri_normal(m, 0).z > 0);
    pm_mesh_free(m);
    m = load(r, 2); /* normals (reversed too, as pbrt-v4 does): the winding follows them */
    assert_non_null(m->n);
    assert_true(m->n[0].z < -0.99f);
    assert_true(tri_normal(m, 0).z < 0);
    pm_mesh_free(m);
    json_decref(r);
    rm_tmp();
}

static void write_binary_ply(const char *path, int big_endian)
{
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    fprintf(f, "ply\nformat %s 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
               "element face 1\nproperty list uchar int vertex_indices\nend_header\n",
            big_endian ? "binary_big_endian" : "binary_little_endian");
    float v[12] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
    for (int i = 0; i < 12; i++) {
        unsigned char b[4];
        memcpy(b, &v[i], 4);
        if (big_endian) {
            unsigned char t = b[0];
            b[0] = b[3], b[3] = t, t = b[1], b[1] = b[2], b[2] = t;
        }
        fwrite(b, 1, 4, f);
    }
    unsigned char n = 4;
    fwrite(&n, 1, 1, f);
    for (int i = 0; i < 4; i++) {
        unsigned char b[4] = {0};
        if (big_endian) b[3] = (unsigned char)i;
        else b[0] = (unsigned char)i;
        fwrite(b, 1, 4, f);
    }
    fclose(f);
}

static void test_plymesh(void **state)
{
    make_tmp();
    char src[600], text[2000];
    /* binary inputs live in the scene directory (the tmpdir) */
    snprintf(src, sizeof src, "%s/le.ply", tmpdir);
    write_binary_ply(src, 0);
    snprintf(src, sizeof src, "%s/be.ply", tmpdir);
    write_binary_ply(src, 1);
    snprintf(text, sizeof text, HEAD "Shape \"plymesh\" \"string filename\" \"le.ply\"\nShape \"plymesh\" \"string filename\" \"be.ply\"\n"
                                     "Shape \"plymesh\" \"string filename\" \"quads.ply\" \"float edgelength\" 1");
    /* quads.ply is in tests/unit/pbrt: copy it over */
    FILE *in = fopen("tests/unit/pbrt/quads.ply", "rb");
    snprintf(src, sizeof src, "%s/quads.ply", tmpdir);
    FILE *out = fopen(src, "wb");
    assert_non_null(in);
    assert_non_null(out);
    char buf[4096];
    size_t n = fread(buf, 1, sizeof buf, in);
    fwrite(buf, 1, n, out);
    fclose(in);
    fclose(out);
    pm_import_report_free(&rep);
    pm_import_report_init(&rep);
    json_t *r = NULL;
    pm_import_options opt = {.out_dir = tmpdir, .prefix = "t", .camera = -1};
    assert_int_equal(pm_import_pbrt_text(text, strlen(text), "t.pbrt", tmpdir, &opt, &r, &rep, &err), PM_OK);
    for (int s = 0; s < 2; s++) {
        pm_mesh *m = load(r, s);
        assert_int_equal(m->ntris, 2); /* the quad, triangulated */
        float area = 0;
        for (uint32_t t = 0; t < m->ntris; t++) area += 0.5f * f3_len(tri_normal(m, t));
        assert_true(fabsf(area - 1) < 1e-5f);
        pm_mesh_free(m);
    }
    pm_mesh *m = load(r, 2);
    assert_int_equal(m->ntris, 4);
    for (uint32_t t = 0; t < m->ntris; t++) assert_true(tri_normal(m, t).z > 0); /* CCW from +z, mirrored twice: still +z */
    pm_mesh_free(m);
    assert_true(has_note("\"float edgelength\" is not supported", 7));
    json_decref(r);
    rm_tmp();
}

static void test_bilinear_and_quadrics(void **state)
{
    make_tmp();
    json_t *r = imp_files(HEAD "Shape \"bilinearmesh\" \"point3 P\" [0 0 0  1 0 0  0 1 0  1 1 0]\n"  /* planar */
                               "Shape \"bilinearmesh\" \"point3 P\" [0 0 0  1 0 0  0 1 0  1 1 1] \"integer indices\" [0 1 2 3]\n"
                               "Scale 1 2 1\nShape \"sphere\"\n"                   /* not a similarity: a mesh */
                               "Shape \"disk\" \"float innerradius\" 0.5\n"        /* an annulus: a mesh */
                               "Shape \"cylinder\" \"float phimax\" 180\n"
                               "Shape \"hyperboloid\"\n");
    pm_mesh *m = load(r, 0);
    assert_int_equal(m->ntris, 2);
    assert_true(tri_normal(m, 0).z > 0); /* pbrt's front is dpdu x dpdv = +z; mirroring x keeps it */
    pm_mesh_free(m);
    m = load(r, 1);
    assert_int_equal(m->ntris, 128);
    pm_mesh_free(m);
    m = load(r, 2);
    /* the ellipsoid x^2 + (y/2)^2 + z^2 = 1 */
    for (uint32_t i = 0; i < m->nverts; i++) {
        float3 p = m->p[i];
        assert_true(fabsf(p.x * p.x + p.y * p.y / 4 + p.z * p.z - 1) < 1e-4f);
    }
    pm_mesh_free(m);
    m = load(r, 3);
    float area = 0;
    for (uint32_t t = 0; t < m->ntris; t++) area += 0.5f * f3_len(tri_normal(m, t));
    /* annulus r in [0.5, 1] scaled by 2 in y: 2 pi (1 - 0.25) / 2 * 2, minus the polygon's shortfall */
    assert_true(fabs(area - 2 * M_PI * 0.75) < 0.02);
    pm_mesh_free(m);
    assert_int_equal(json_array_size(json_object_get(r, "shapes")), 5);
    assert_true(has_note("Shape \"hyperboloid\" is not supported: skipped", 11));
    json_decref(r);
    rm_tmp();
}

/* ---- materials and textures ---- */

/* The material of shapes[i]. */
static const json_t *mat(const json_t *r, int shape)
{
    char p[64];
    snprintf(p, sizeof p, "shapes[%d].material", shape);
    return json_object_get(json_object_get(r, "materials"), str(r, p));
}

static void test_materials(void **state)
{
    json_t *r = imp_ok(HEAD
                       "Material \"matte\" \"rgb Kd\" [0.1 0.2 0.3]\nShape \"sphere\"\n"                           /* 0 */
                       "Material \"diffuse\" \"float sigma\" 20\nShape \"sphere\"\n"                              /* 1 */
                       "Material \"mirror\" \"rgb Kr\" [0.5 0.5 0.5]\nShape \"sphere\"\n"                          /* 2 */
                       "Material \"glass\" \"float index\" 1.7\nShape \"sphere\"\n"                                /* 3 */
                       "Material \"dielectric\" \"float eta\" 1.33 \"float roughness\" 0.04\nShape \"sphere\"\n"   /* 4 */
                       "Material \"metal\" \"spectrum eta\" \"spds/metals/Au.eta.spd\" \"spectrum k\" \"spds/metals/Au.k.spd\"\nShape \"sphere\"\n" /* 5 */
                       "Material \"conductor\" \"spectrum eta\" \"metal-Ag-eta\" \"spectrum k\" \"metal-Ag-k\" \"float roughness\" 0.01\nShape \"sphere\"\n" /* 6 */
                       "Material \"conductor\" \"rgb reflectance\" [0.5 0.5 0.5]\nShape \"sphere\"\n"              /* 7 */
                       "Material \"plastic\" \"rgb Kd\" [0.4 0.4 0.4] \"float roughness\" 0.1 \"bool remaproughness\" false\nShape \"sphere\"\n" /* 8 */
                       "Material \"coateddiffuse\" \"rgb reflectance\" [0.3 0.3 0.3] \"float roughness\" 0.25\nShape \"sphere\"\n" /* 9 */
                       "Material \"uber\" \"rgb Kr\" [0.5 0.5 0.5]\nShape \"sphere\"\n"                            /* 10 */
                       "Material \"hair\"\nShape \"sphere\"\n");                                                   /* 11 */
    const json_t *m = mat(r, 0);
    assert_string_equal(str(m, "type"), "lambert");
    NEAR(num(m, "albedo[2]"), 0.3);
    assert_string_equal(str(mat(r, 1), "type"), "oren_nayar");
    NEAR(num(mat(r, 1), "sigma_deg"), 20);
    assert_string_equal(str(mat(r, 2), "type"), "mirror");
    NEAR(num(mat(r, 2), "reflectance[0]"), 0.5);
    assert_string_equal(str(mat(r, 3), "type"), "dielectric");
    NEAR(num(mat(r, 3), "ior"), 1.7);
    assert_string_equal(str(mat(r, 4), "type"), "rough_dielectric");
    NEAR(num(mat(r, 4), "roughness"), 0.2); /* v4: alpha = sqrt(roughness) */
    assert_string_equal(str(mat(r, 5), "preset"), "gold");
    /* v3 metal's default roughness 0.01, remapped by pbrt-v3's polynomial */
    double x = log(0.01), a3 = 1.62142 + 0.819955 * x + 0.1734 * x * x + 0.0171201 * x * x * x + 0.000640711 * x * x * x * x;
    NEAR(num(mat(r, 5), "roughness"), a3);
    assert_string_equal(str(mat(r, 6), "preset"), "silver");
    NEAR(num(mat(r, 6), "roughness"), 0.1);
    /* reflectance r: eta 1, k = 2 sqrt(r) / sqrt(1 - r) gives normal-incidence reflectance r */
    double k = num(mat(r, 7), "k[0]");
    NEAR(k * k / (4 + k * k), 0.5);
    assert_string_equal(str(mat(r, 8), "type"), "plastic");
    NEAR(num(mat(r, 8), "roughness"), 0.1);
    NEAR(num(mat(r, 8), "specular[0]"), 0.25);
    assert_string_equal(str(mat(r, 9), "type"), "plastic");
    NEAR(num(mat(r, 9), "roughness"), 0.5);
    NEAR(num(mat(r, 9), "diffuse[0]"), 0.3);
    assert_string_equal(str(mat(r, 10), "type"), "plastic");
    assert_true(has_note("\"uber\": Kr, Kt and opacity are not supported", 25));
    assert_string_equal(str(mat(r, 11), "type"), "lambert");
    assert_true(has_note("Material \"hair\" is not supported", 27));
    json_decref(r);

    /* named materials, and the default */
    r = imp_ok(HEAD "Shape \"sphere\"\nMakeNamedMaterial \"my gold\" \"string type\" \"conductor\" \"spectrum eta\" \"metal-Au-eta\"\n"
                    "Shape \"sphere\"\nNamedMaterial \"my gold\"\nShape \"sphere\"\nNamedMaterial \"nope\"\nShape \"sphere\"");
    NEAR(num(mat(r, 0), "albedo[0]"), 0.5);
    assert_string_equal(str(mat(r, 1), "type"), "lambert"); /* MakeNamedMaterial does not change the current one */
    assert_string_equal(str(mat(r, 2), "preset"), "gold");
    assert_string_equal(str(mat(r, 3), "type"), "lambert");
    assert_true(has_note("no such material", 10));
    json_decref(r);
}

static void test_textures(void **state)
{
    make_tmp();
    json_t *r = imp_files(HEAD "Texture \"img\" \"spectrum\" \"imagemap\" \"string filename\" \"tex.png\"\n"
                               "Texture \"chk\" \"spectrum\" \"checkerboard\" \"float uscale\" 8 \"float vscale\" 8 \"rgb tex1\" [1 0 0] \"rgb tex2\" [0 0 1]\n"
                               "Texture \"k\" \"spectrum\" \"constant\" \"rgb value\" [0.2 0.3 0.4]\n"
                               "Texture \"half\" \"float\" \"constant\" \"float value\" 0.5\n"
                               "Texture \"sc\" \"spectrum\" \"scale\" \"texture tex\" \"k\" \"texture scale\" \"half\"\n"
                               "Texture \"w\" \"spectrum\" \"wrinkled\"\n"
                               "Material \"diffuse\" \"texture reflectance\" \"img\"\nShape \"sphere\"\n"
                               "Material \"diffuse\" \"texture reflectance\" \"chk\"\nShape \"sphere\"\n"
                               "Material \"diffuse\" \"texture reflectance\" \"k\"\nShape \"sphere\"\n"
                               "Material \"diffuse\" \"texture reflectance\" \"sc\"\nShape \"sphere\"\n"
                               "Material \"diffuse\" \"texture reflectance\" \"w\"\nShape \"sphere\"\n");
    const char *f = str(mat(r, 0), "albedo.texture");
    assert_true(strlen(f) > 0);
    char p[600];
    snprintf(p, sizeof p, "%s/%s", tmpdir, f);
    assert_int_equal(access(p, R_OK), 0); /* copied next to the scene */
    assert_string_equal(str(r, "shapes[0].type"), "mesh"); /* textured spheres are tessellated (pbrt's uv) */
    NEAR(num(mat(r, 1), "albedo.checker.scale"), 8);
    NEAR(num(mat(r, 1), "albedo.checker.a[0]"), 1);
    NEAR(num(mat(r, 1), "albedo.checker.b[2]"), 1);
    NEAR(num(mat(r, 2), "albedo[1]"), 0.3);
    NEAR(num(mat(r, 3), "albedo[2]"), 0.2);
    assert_true(has_note("class \"wrinkled\" is not supported", 10));
    /* the whole result validates, textures and meshes loaded */
    pm_scene_desc d;
    pm_render_settings rs;
    if (pm_proto_scene_from_json(r, tmpdir, &d, &rs, &err) != PM_OK) fail_msg("%s", err.message);
    assert_int_equal(d.textures.n, 2);
    pm_scene_desc_free(&d);
    json_decref(r);
    rm_tmp();
}

/* ---- lights ---- */

static void test_lights(void **state)
{
    json_t *r = imp_ok("LookAt 0 0 -5 0 0 0 0 1 0\nCamera \"perspective\"\nWorldBegin\n"
                       "LightSource \"point\" \"rgb I\" [1 2 3] \"float scale\" 2 \"point3 from\" [1 0 0]\n"
                       "LightSource \"spot\" \"rgb I\" [5 5 5] \"point3 from\" [0 3 0] \"point3 to\" [0 0 0] \"float coneangle\" 40 \"float conedelta\" 10\n"
                       "LightSource \"distant\" \"rgb L\" [2 2 2] \"point3 from\" [1 1 0] \"point3 to\" [0 0 0]\n"
                       "LightSource \"point\" \"blackbody I\" 6500\n"
                       "LightSource \"infinite\" \"rgb L\" [0.5 0.6 0.7]\n"
                       "AttributeBegin\nRotate -90 1 0 0\nLightSource \"infinite\" \"rgb L\" [0.5 0.4 0.3] \"float scale\" 2\nAttributeEnd\n"
                       "LightSource \"goniometric\"\n"
                       "AttributeBegin\nAreaLightSource \"diffuse\" \"rgb L\" [4 4 4]\nMaterial \"diffuse\" \"rgb reflectance\" [0.1 0.1 0.1]\nShape \"disk\"\nShape \"sphere\"\nAttributeEnd\n"
                       "Shape \"sphere\"\n");
    assert_string_equal(str(r, "lights[0].type"), "point");
    NEAR(num(r, "lights[0].position[0]"), -1);
    NEAR(num(r, "lights[0].intensity[2]"), 6);
    assert_string_equal(str(r, "lights[1].type"), "spot");
    NEAR(num(r, "lights[1].direction[1]"), -1);
    NEAR(num(r, "lights[1].outer_deg"), 40);
    NEAR(num(r, "lights[1].inner_deg"), 30);
    assert_string_equal(str(r, "lights[2].type"), "directional");
    NEAR(num(r, "lights[2].direction[0]"), 1 / sqrt(2)); /* travels from (1,1,0) to 0: (-1,-1,0), mirrored in x */
    NEAR(num(r, "lights[2].direction[1]"), -1 / sqrt(2));
    NEAR(num(r, "lights[2].irradiance[0]"), 2);
    /* a 6500 K blackbody is near white with luminance 1 */
    double br = num(r, "lights[3].intensity[0]"), bg = num(r, "lights[3].intensity[1]"), bb = num(r, "lights[3].intensity[2]");
    assert_true(fabs(0.2126 * br + 0.7152 * bg + 0.0722 * bb - 1) < 0.01);
    assert_true(fabs(br - bb) < 0.1 && fabs(br - 1) < 0.1);
    /* environment lights in the JSON of the environment light; one per scene: uniform ones add up */
    assert_string_equal(str(r, "lights[4].type"), "environment");
    NEAR(num(r, "lights[4].radiance[0]"), 1.5);
    NEAR(num(r, "lights[4].radiance[2]"), 1.3);
    assert_true(has_note("a second uniform environment is added", 11));
    assert_int_equal(json_array_size(json_object_get(r, "lights")), 6);
    assert_true(has_note("\"goniometric\" is not supported", 13));
    /* area lights: the shapes' material emits */
    const json_t *m = mat(r, 0);
    NEAR(num(m, "emission[0]"), 4);
    NEAR(num(m, "albedo[0]"), 0.1);
    assert_string_equal(str(r, "shapes[0].material"), str(r, "shapes[1].material"));
    assert_null(json_object_get(mat(r, 2), "emission")); /* AttributeEnd ended the area light */
    json_decref(r);
}


/* An image infinite light looks, in every direction, at the texel pbrt-v3 would: pbrt's texel
 * from its own convention (θ from the light's +z, φ from +x toward +y) against the texel the
 * environment light's documented convention (θ from +y, φ from -z toward +x) finds after the
 * emitted rotate_deg (about x, then y, then z). */
static void rot_axis(double deg, const double ax[3], double m[3][3])
{
    double l = sqrt(ax[0] * ax[0] + ax[1] * ax[1] + ax[2] * ax[2]), x = ax[0] / l, y = ax[1] / l, z = ax[2] / l;
    double t = deg * M_PI / 180, c = cos(t), s = sin(t), k = 1 - c;
    double r[3][3] = {{c + x * x * k, x * y * k - z * s, x * z * k + y * s},
                      {y * x * k + z * s, c + y * y * k, y * z * k - x * s},
                      {z * x * k - y * s, z * y * k + x * s, c + z * z * k}};
    memcpy(m, r, sizeof r);
}

static void mul33(const double a[3][3], const double b[3][3], double o[3][3])
{
    double r[3][3];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) r[i][j] = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
    memcpy(o, r, sizeof r);
}

static void test_infinite_orientation(void **state)
{
    static const struct {
        double deg, axis[3];
    } cases[] = {{-90, {1, 0, 0}}, {37, {0.3, 1, 0.2}}, {0, {0, 0, 1}}, {120, {-1, 0.5, 2}}};
    for (size_t ci = 0; ci < sizeof cases / sizeof cases[0]; ci++) {
        char text[600];
        snprintf(text, sizeof text,
                 "LookAt 0 0 -5 0 0 0 0 1 0\nCamera \"perspective\"\nWorldBegin\nAttributeBegin\nRotate %g %g %g %g\n"
                 "LightSource \"infinite\" \"string filename\" \"tex.png\"\nAttributeEnd\n"
                 "LightSource \"infinite\" \"rgb L\" [1 1 1]\n", /* a second one: skipped */
                 cases[ci].deg, cases[ci].axis[0], cases[ci].axis[1], cases[ci].axis[2]);
        json_t *r = imp_ok(text);
        assert_string_equal(str(r, "lights[0].type"), "environment");
        assert_true(strstr(str(r, "lights[0].file"), "tex.png") != NULL);
        NEAR(num(r, "lights[0].scale"), 1);
        double e[3] = {num(r, "lights[0].transform.rotate_deg[0]"), num(r, "lights[0].transform.rotate_deg[1]"),
                       num(r, "lights[0].transform.rotate_deg[2]")};
        assert_int_equal(json_array_size(json_object_get(r, "lights")), 1);
        assert_true(has_note("only one environment light per scene", 8));
        json_decref(r);
        static const double X[3] = {1, 0, 0}, Y[3] = {0, 1, 0}, Z[3] = {0, 0, 1};
        double rx[3][3], ry[3][3], rz[3][3], R[3][3], L[3][3];
        rot_axis(e[0], X, rx), rot_axis(e[1], Y, ry), rot_axis(e[2], Z, rz);
        mul33(ry, rx, R);
        mul33(rz, R, R);
        rot_axis(cases[ci].deg, cases[ci].axis, L);
        for (int k = 0; k < 200; k++) {
            /* a direction in our world, spread over the sphere */
            double zc = 1 - 2 * (k + 0.5) / 200, ph = k * 2.399963, sr = sqrt(1 - zc * zc);
            double d[3] = {sr * cos(ph), zc, sr * sin(ph)};
            /* the environment light's texel: w = R^T d */
            double w[3];
            for (int i = 0; i < 3; i++) w[i] = R[0][i] * d[0] + R[1][i] * d[1] + R[2][i] * d[2];
            double vh = acos(fmax(-1, fmin(1, w[1]))) / M_PI, uh = atan2(w[0], -w[2]) / (2 * M_PI);
            /* pbrt's: its world is ours mirrored in x (this camera), then the light's frame */
            double dp[3] = {-d[0], d[1], d[2]}, wp[3];
            for (int i = 0; i < 3; i++) wp[i] = L[0][i] * dp[0] + L[1][i] * dp[1] + L[2][i] * dp[2];
            double vp = acos(fmax(-1, fmin(1, wp[2]))) / M_PI, up = atan2(wp[1], wp[0]) / (2 * M_PI);
            double du = fabs(uh - up);
            du = fmin(du, 1 - du);
            if (fabs(vh - vp) > 1e-6 || (du > 1e-6 && vp > 1e-4 && vp < 1 - 1e-4))
                fail_msg("case %zu, direction %d: ours (%g, %g), pbrt (%g, %g)", ci, k, uh, vh, up, vp);
        }
    }
}

/* Unsupported features become notes that name the file and the line. */
static void test_notes(void **state)
{
    json_t *r = imp_ok(HEAD "MakeNamedMedium \"m\" \"string type\" \"homogeneous\"\n"
                            "MediumInterface \"m\" \"\"\n"
                            "Shape \"curve\" \"point3 P\" [0 0 0 1 1 1 2 2 2 3 3 3]\n"
                            "Shape \"sphere\" \"float radius\" 1 \"float frobnicate\" 2\n"
                            "Material \"subsurface\"\nShape \"sphere\"\n"
                            "ActiveTransform EndTime\nTranslate 100 0 0\nActiveTransform All\nShape \"sphere\"\n"
                            "Material \"diffuse\" \"spectrum reflectance\" [400 0.2 500 0.4 600 0.6]\nShape \"sphere\"\n");
    assert_true(has_note("participating media", 5));
    assert_true(has_note("participating media", 6));
    assert_true(has_note("\"curve\" is not supported: skipped", 7));
    assert_true(has_note("\"float frobnicate\" is not supported", 8));
    assert_true(has_note("\"subsurface\" is not supported", 9));
    assert_true(has_note("motion blur", 11));
    NEAR(num(r, "shapes[2].center[0]"), 0); /* the end-time translation is not applied */
    assert_true(has_note("spectral values", 15));
    assert_int_equal(rep.notes[0].line, 5);
    assert_string_equal(rep.notes[0].file, "t.pbrt");
    json_decref(r);
}

/* ---- the picture's orientation ---- */

static void test_orientation_render(void **state)
{
    make_tmp();
    /* pbrt sees, through this camera (right = up x dir = +x), the red sphere at x = -1 on the
     * left and the lamp at y = 1.2 at the top. */
    json_t *r = imp_files("LookAt 0 0 -5  0 0 0  0 1 0\nCamera \"perspective\" \"float fov\" [40]\n"
                          "Film \"rgb\" \"integer xresolution\" [64] \"integer yresolution\" [48]\n"
                          "Sampler \"halton\" \"integer pixelsamples\" [4]\nWorldBegin\n"
                          "LightSource \"point\" \"rgb I\" [20 20 20] \"point3 from\" [0 0 -4]\n"
                          "AttributeBegin\nMaterial \"diffuse\" \"rgb reflectance\" [0.8 0.05 0.05]\nTranslate -1 0 0\n"
                          "Shape \"sphere\" \"float radius\" [0.5]\nAttributeEnd\n"
                          "AttributeBegin\nAreaLightSource \"diffuse\" \"rgb L\" [50 50 50]\nTranslate 0 1.2 0\n"
                          "Shape \"sphere\" \"float radius\" [0.15]\nAttributeEnd\n");
    pm_scene_desc d;
    pm_render_settings rs;
    if (pm_proto_scene_from_json(r, tmpdir, &d, &rs, &err) != PM_OK) fail_msg("%s", err.message);
    json_decref(r);
    rs.threads = 2;
    pm_scene *sc = NULL;
    assert_int_equal(pm_scene_build(&d, &sc, &err), PM_OK);
    pm_scene_desc_free(&d);
    pm_pool *pool = pm_pool_new(2);
    pm_render_job job;
    memset(&job, 0, sizeof job);
    job.scene = sc;
    job.settings = rs;
    job.pool = pool;
    assert_int_equal(pm_render_run(&job, &err), PM_OK);
    const pm_film *f = &job.film;
    assert_int_equal(f->width, 64);
    /* where pbrt's projection puts the centres: x_ndc = x / (z tan(fov/2)), in half-heights */
    double t = tan(20 * M_PI / 180), half = 24;
    double want_red_x = 32 + (-1.0 / 5 / t) * half, want_red_y = 24;
    double want_lamp_x = 32, want_lamp_y = 24 - (1.2 / 5 / t) * half;
    double sx = 0, sy = 0, sw = 0, best = 0;
    int bx = -1, by = -1;
    for (int y = 0; y < f->height; y++)
        for (int x = 0; x < f->width; x++) {
            const float *px = f->layers[0] + 3 * ((size_t)y * f->width + x);
            double red = px[0] - 0.5 * (px[1] + px[2]);
            if (red > 0.05 && px[0] < 5) sx += x + 0.5, sy += y + 0.5, sw += 1;
            if (px[1] > best) best = px[1], bx = x, by = y;
        }
    assert_true(sw > 20);
    sx /= sw, sy /= sw;
    if (fabs(sx - want_red_x) > 2 || fabs(sy - want_red_y) > 2)
        fail_msg("red sphere centred at (%.1f, %.1f), pbrt puts it at (%.1f, %.1f)", sx, sy, want_red_x, want_red_y);
    if (fabs(bx + 0.5 - want_lamp_x) > 2 || fabs(by + 0.5 - want_lamp_y) > 2)
        fail_msg("lamp at (%d, %d), pbrt puts it at (%.1f, %.1f)", bx, by, want_lamp_x, want_lamp_y);
    pm_film_free(&job.film);
    pm_photon_maps_free(job.maps);
    pm_pool_free(pool);
    pm_scene_free(sc);
    rm_tmp();
}

/* Every file of tests/unit/pbrt imports, and the result validates. */
static void test_imported_validates(void **state)
{
    make_tmp();
    pm_import_report_free(&rep);
    pm_import_report_init(&rep);
    json_t *r = NULL;
    pm_import_options opt = {.out_dir = tmpdir, .prefix = "main", .camera = -1};
    assert_int_equal(pm_import_pbrt("tests/unit/pbrt/main.pbrt", &opt, &r, &rep, &err), PM_OK);
    pm_scene_desc d;
    pm_render_settings rs;
    if (pm_proto_scene_from_json(r, tmpdir, &d, &rs, &err) != PM_OK) fail_msg("%s", err.message);
    assert_int_equal(d.nshapes, 2);
    assert_int_equal(d.shapes[1].mesh->ntris, 4);
    pm_scene_desc_free(&d);
    json_decref(r);
    rm_tmp();
}

int main(void)
{
    pm_import_report_init(&rep);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_lexer),           cmocka_unit_test(test_syntax_errors),
        cmocka_unit_test(test_params),          cmocka_unit_test(test_camera),
        cmocka_unit_test(test_transforms),      cmocka_unit_test(test_reverse_orientation),
        cmocka_unit_test(test_instances),       cmocka_unit_test(test_include),
        cmocka_unit_test(test_trianglemesh),    cmocka_unit_test(test_plymesh),
        cmocka_unit_test(test_bilinear_and_quadrics), cmocka_unit_test(test_materials),
        cmocka_unit_test(test_textures),        cmocka_unit_test(test_lights),
        cmocka_unit_test(test_infinite_orientation), cmocka_unit_test(test_notes),           cmocka_unit_test(test_orientation_render),
        cmocka_unit_test(test_imported_validates),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    pm_import_report_free(&rep);
    return rc;
}
