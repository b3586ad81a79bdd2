/* test_gltf.c — the glTF importer (proto/gltf_import.c): the bundled scenes/gltf/bunny.glb
 * (node transform baked into the mesh, camera from its node and yfov, the spot light, the
 * emissive panel, the textured ground, metallic-roughness to plastic), and a hand-written .gltf
 * (base64 buffer) with a metal whose normal-incidence reflectance must equal its base colour
 * through our conductor Fresnel, a mirroring node (winding flipped so the front stays where
 * the normals point), point and directional lights, and no camera (the default framing must
 * see the whole model). */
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

#include "pm_bsdf.h"
#include "pm_import.h"
#include "pm_mesh_load.h"
#include "pm_proto.h"

static char tmpdir[256];
static pm_import_report rep;
static pm_error err;

static void make_tmp(void)
{
    snprintf(tmpdir, sizeof tmpdir, "/tmp/test_gltf.XXXXXX");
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

static json_t *import(const char *path)
{
    pm_import_report_free(&rep);
    pm_import_report_init(&rep);
    json_t *r = NULL;
    pm_import_options opt = {.out_dir = tmpdir, .prefix = "g", .camera = -1};
    if (pm_import_gltf(path, &opt, &r, &rep, &err) != PM_OK) fail_msg("import %s: %s", path, err.message);
    return r;
}

static double vnum(const json_t *obj, const char *key, int i)
{
    const json_t *v = json_object_get(obj, key);
    if (i >= 0) v = json_array_get(v, (size_t)i);
    if (!json_is_number(v)) fail_msg("%s[%d] is not a number", key, i);
    return json_number_value(v);
}

static pm_mesh *load_shape(const json_t *r, int i)
{
    char p[600];
    snprintf(p, sizeof p, "%s/%s", tmpdir,
             json_string_value(json_object_get(json_array_get(json_object_get(r, "shapes"), (size_t)i), "file")));
    pm_mesh *m = NULL;
    pm_error e;
    if (pm_mesh_load(p, &m, &e) != PM_OK) fail_msg("%s: %s", p, e.message);
    return m;
}

static const json_t *shape_material(const json_t *r, int i)
{
    const char *name = json_string_value(json_object_get(json_array_get(json_object_get(r, "shapes"), (size_t)i), "material"));
    return json_object_get(json_object_get(r, "materials"), name);
}

static void test_bundled_bunny(void **state)
{
    make_tmp();
    json_t *r = import("scenes/gltf/bunny.glb");
    assert_int_equal(json_array_size(json_object_get(r, "shapes")), 3);
    /* the bunny: positions of the npm package (y in [-0.003149, 9.654748]) scaled 0.1, moved -0.03 */
    pm_mesh *m = load_shape(r, 0);
    assert_int_equal(m->ntris, 3674);
    assert_non_null(m->n);
    float lo = 1e9f, hi = -1e9f;
    for (uint32_t i = 0; i < m->nverts; i++) lo = fminf(lo, m->p[i].y), hi = fmaxf(hi, m->p[i].y);
    assert_true(fabsf(lo - (-0.0003149f - 0.03f)) < 1e-5f);
    assert_true(fabsf(hi - (0.9654748f - 0.03f)) < 1e-5f);
    pm_mesh_free(m);
    const json_t *cam = json_object_get(r, "camera");
    assert_true(fabs(vnum(cam, "position", 2) - 3.2) < 1e-6);
    assert_true(fabs(vnum(cam, "fov_y_deg", -1) - 0.6 * 180 / M_PI) < 1e-6);
    /* it looks down by atan(0.45 / 3.2) */
    double dy = vnum(cam, "look_at", 1) - vnum(cam, "position", 1), dz = vnum(cam, "look_at", 2) - vnum(cam, "position", 2);
    assert_true(fabs(atan2(-dy, -dz) - atan2(0.45, 3.2)) < 1e-5);
    const json_t *l = json_array_get(json_object_get(r, "lights"), 0);
    assert_string_equal(json_string_value(json_object_get(l, "type")), "spot");
    assert_true(fabs(vnum(l, "position", 1) - 2.6) < 1e-6);
    assert_true(fabs(vnum(l, "inner_deg", -1) - 0.35 * 180 / M_PI) < 1e-4);
    /* materials: terracotta plastic, the textured ground, the emitting panel */
    const json_t *mb = shape_material(r, 0), *mg = shape_material(r, 1), *mp = shape_material(r, 2);
    assert_string_equal(json_string_value(json_object_get(mb, "type")), "plastic");
    assert_true(fabs(vnum(mb, "roughness", -1) - 0.45 * 0.45) < 1e-6);
    assert_true(fabs(vnum(mb, "diffuse", 1) - 0.45) < 1e-6);
    const char *tex = json_string_value(json_object_get(json_object_get(mg, "diffuse"), "texture"));
    assert_non_null(tex);
    char p[600];
    snprintf(p, sizeof p, "%s/%s", tmpdir, tex);
    assert_int_equal(access(p, R_OK), 0); /* the embedded PNG, written out */
    assert_true(fabs(vnum(mp, "emission", 0) - 4) < 1e-6);
    /* and the whole scene validates (meshes and texture loaded) */
    pm_scene_desc d;
    pm_render_settings rs;
    if (pm_proto_scene_from_json(r, tmpdir, &d, &rs, &err) != PM_OK) fail_msg("%s", err.message);
    assert_int_equal(d.textures.n, 1);
    pm_scene_desc_free(&d);
    json_decref(r);
    rm_tmp();
}

/* base64 of little-endian bytes */
static void b64(const unsigned char *in, size_t n, char *out)
{
    static const char t[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    size_t k = 0;
    for (size_t i = 0; i < n; i += 3) {
        unsigned v = (unsigned)in[i] << 16 | (i + 1 < n ? (unsigned)in[i + 1] << 8 : 0) | (i + 2 < n ? in[i + 2] : 0);
        out[k++] = t[v >> 18 & 63];
        out[k++] = t[v >> 12 & 63];
        out[k++] = i + 1 < n ? t[v >> 6 & 63] : '=';
        out[k++] = i + 2 < n ? t[v & 63] : '=';
    }
    out[k] = 0;
}

static void test_handwritten(void **state)
{
    make_tmp();
    /* one triangle (counter-clockwise from +z, normals +z), used by two nodes: as is, and
     * mirrored in x (the winding must flip so the front stays on the normals' side) */
    float buf[18] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 1, 0, 0, 1};
    char data[200];
    b64((const unsigned char *)buf, sizeof buf, data);
    char text[4000];
    snprintf(text, sizeof text,
             "{\"asset\":{\"version\":\"2.0\"},"
             "\"buffers\":[{\"byteLength\":72,\"uri\":\"data:application/octet-stream;base64,%s\"}],"
             "\"bufferViews\":[{\"buffer\":0,\"byteOffset\":0,\"byteLength\":36},{\"buffer\":0,\"byteOffset\":36,\"byteLength\":36}],"
             "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\",\"min\":[0,0,0],\"max\":[1,1,0]},"
             "{\"bufferView\":1,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\"}],"
             "\"materials\":[{\"name\":\"brass\",\"pbrMetallicRoughness\":{\"baseColorFactor\":[0.9,0.6,0.2,1],\"metallicFactor\":1,\"roughnessFactor\":0.3}}],"
             "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0,\"NORMAL\":1},\"material\":0}]}],"
             "\"extensionsUsed\":[\"KHR_lights_punctual\"],"
             "\"extensions\":{\"KHR_lights_punctual\":{\"lights\":[{\"type\":\"point\",\"color\":[1,1,1],\"intensity\":5},"
             "{\"type\":\"directional\",\"color\":[1,0.5,0.5],\"intensity\":2}]}},"
             "\"nodes\":[{\"mesh\":0,\"translation\":[2,0,0]},{\"mesh\":0,\"scale\":[-1,1,1]},"
             "{\"translation\":[0,4,0],\"extensions\":{\"KHR_lights_punctual\":{\"light\":0}}},"
             "{\"rotation\":[-0.7071068,0,0,0.7071068],\"extensions\":{\"KHR_lights_punctual\":{\"light\":1}}}],"
             "\"scenes\":[{\"nodes\":[0,1,2,3]}],\"scene\":0}",
             data);
    char path[600];
    snprintf(path, sizeof path, "%s/hand.gltf", tmpdir);
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
    json_t *r = import(path);
    assert_int_equal(json_array_size(json_object_get(r, "shapes")), 2);
    for (int s = 0; s < 2; s++) {
        pm_mesh *m = load_shape(r, s);
        assert_int_equal(m->ntris, 1);
        const uint32_t *ix = m->idx;
        float3 ng = f3_cross(f3_sub(m->p[ix[1]], m->p[ix[0]]), f3_sub(m->p[ix[2]], m->p[ix[0]]));
        assert_true(ng.z > 0);
        assert_true(m->n[0].z > 0.99f);
        float xs = m->p[0].x + m->p[1].x + m->p[2].x;
        assert_true(fabsf(xs - (s == 0 ? 7 : -1)) < 1e-5f); /* translated by 2 / mirrored */
        pm_mesh_free(m);
    }
    /* the metal: eta 1 and k such that the reflectance at normal incidence is the base colour */
    const json_t *mt = shape_material(r, 0);
    assert_string_equal(json_string_value(json_object_get(mt, "type")), "conductor");
    assert_true(fabs(vnum(mt, "roughness", -1) - 0.09) < 1e-6);
    rgb eta = f3((float)vnum(mt, "eta", 0), (float)vnum(mt, "eta", 1), (float)vnum(mt, "eta", 2));
    rgb k = f3((float)vnum(mt, "k", 0), (float)vnum(mt, "k", 1), (float)vnum(mt, "k", 2));
    rgb F0 = pm_fresnel_conductor(1.0f, eta, k);
    assert_true(fabsf(F0.x - 0.9f) < 1e-4f && fabsf(F0.y - 0.6f) < 1e-4f && fabsf(F0.z - 0.2f) < 1e-4f);
    /* lights: point at its node, directional travelling along the node's -z (rotated to -y) */
    const json_t *lp = json_array_get(json_object_get(r, "lights"), 0), *ld = json_array_get(json_object_get(r, "lights"), 1);
    assert_string_equal(json_string_value(json_object_get(lp, "type")), "point");
    assert_true(fabs(vnum(lp, "position", 1) - 4) < 1e-6 && fabs(vnum(lp, "intensity", 0) - 5) < 1e-6);
    assert_string_equal(json_string_value(json_object_get(ld, "type")), "directional");
    assert_true(fabs(vnum(ld, "direction", 1) + 1) < 1e-6 && fabs(vnum(ld, "irradiance", 1) - 1) < 1e-6);
    /* no camera: the default framing sees both triangles (x in [-1, 3]) */
    const json_t *cam = json_object_get(r, "camera");
    double pos[3], at[3];
    for (int i = 0; i < 3; i++) pos[i] = vnum(cam, "position", i), at[i] = vnum(cam, "look_at", i);
    double fov = vnum(cam, "fov_y_deg", -1) * M_PI / 180;
    static const double corners[4][3] = {{-1, 0, 0}, {3, 0, 0}, {0, 1, 0}, {2, 1, 0}};
    double fwd[3] = {at[0] - pos[0], at[1] - pos[1], at[2] - pos[2]}, fl = sqrt(fwd[0] * fwd[0] + fwd[1] * fwd[1] + fwd[2] * fwd[2]);
    for (int c = 0; c < 4; c++) {
        double v[3] = {corners[c][0] - pos[0], corners[c][1] - pos[1], corners[c][2] - pos[2]};
        double vl = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
        double ang = acos((v[0] * fwd[0] + v[1] * fwd[1] + v[2] * fwd[2]) / (vl * fl));
        assert_true(ang < fov / 2); /* inside the (square) field of view's inscribed cone */
    }
    int framed = 0;
    for (int i = 0; i < rep.nnotes; i++) framed |= strstr(rep.notes[i].msg, "no camera") != NULL;
    assert_true(framed);
    json_decref(r);
    rm_tmp();
}

static void test_bad_files(void **state)
{
    make_tmp();
    char path[600];
    snprintf(path, sizeof path, "%s/bad.gltf", tmpdir);
    FILE *f = fopen(path, "w");
    fputs("{\"asset\":{\"version\":\"2.0\"},\"scenes\":[{\"nodes\":[]}],\"scene\":0}", f);
    fclose(f);
    json_t *r = NULL;
    pm_import_options opt = {.prefix = "g", .camera = -1};
    assert_int_not_equal(pm_import_gltf(path, &opt, &r, &rep, &err), PM_OK);
    assert_null(r);
    assert_true(strlen(err.message) > 0);
    assert_int_not_equal(pm_import_gltf("scenes/gltf/nothere.glb", &opt, &r, &rep, &err), PM_OK);
    assert_int_equal(pm_import_kind_of("a/b.GLB"), PM_IMPORT_GLTF);
    assert_int_equal(pm_import_kind_of("a/b.pbrt"), PM_IMPORT_PBRT);
    assert_int_equal(pm_import_kind_of("a.pbrt/b.json"), PM_IMPORT_NONE);
    rm_tmp();
}

int main(void)
{
    pm_import_report_init(&rep);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_bundled_bunny),
        cmocka_unit_test(test_handwritten),
        cmocka_unit_test(test_bad_files),
    };
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    pm_import_report_free(&rep);
    return rc;
}
