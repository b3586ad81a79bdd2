/* test_texture.c — textures for colour parameters (core/texture.c, proto's PM_P_RGB_TEX
 * parsing): the checkerboard at known (u, v); a small PNG written by the test, looked up at
 * texel centres (sRGB-decoded), between texels (bilinear) and past the edges (wrap), with
 * v = 0 at the image's bottom row; a lambert material whose albedo is textured; and the JSON
 * forms {"texture": FILE} / {"checker": {...}} including the path rules and the error wording. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "pm_oiio.h"
#include "pm_proto.h"
#include "pm_texture.h"

static float srgb(unsigned char c)
{
    float v = c / 255.0f;
    return v <= 0.04045f ? v / 12.92f : powf((v + 0.055f) / 1.055f, 2.4f);
}

static bool near3(rgb a, rgb b, float tol)
{
    return fabsf(a.x - b.x) <= tol && fabsf(a.y - b.y) <= tol && fabsf(a.z - b.z) <= tol;
}

static pm_float2 uv(float u, float v)
{
    pm_float2 r = {u, v};
    return r;
}

static void test_checker(void **state)
{
    pm_texture t;
    rgb a = f3(0.1f, 0.2f, 0.3f), b = f3(0.9f, 0.8f, 0.7f);
    pm_texture_checker(&t, a, b, 4.0f); /* squares of 0.25 */
    assert_true(near3(pm_texture_eval(&t, uv(0.1f, 0.1f)), a, 0));
    assert_true(near3(pm_texture_eval(&t, uv(0.3f, 0.1f)), b, 0));
    assert_true(near3(pm_texture_eval(&t, uv(0.1f, 0.3f)), b, 0));
    assert_true(near3(pm_texture_eval(&t, uv(0.3f, 0.3f)), a, 0));
    assert_true(near3(pm_texture_eval(&t, uv(0.9f, 0.6f)), b, 0));  /* (3, 2) */
    assert_true(near3(pm_texture_eval(&t, uv(-0.1f, 0.1f)), b, 0)); /* (-1, 0) */
    assert_true(near3(pm_texture_eval(&t, uv(-0.1f, -0.1f)), a, 0));
    assert_true(near3(pm_texture_eval(&t, uv(1e30f, NAN)), a, 0)); /* no UB on wild uv */
    pm_texture_release(&t);
}

/* A 4 x 2 image: row 0 (top) red-ish ramp, row 1 (bottom) blue-ish ramp. */
static const unsigned char px[2][4][3] = {
    {{255, 0, 0}, {200, 50, 0}, {100, 100, 0}, {0, 255, 0}},
    {{0, 0, 255}, {0, 50, 200}, {0, 100, 100}, {255, 255, 255}},
};
static rgb texel(int x, int y) { return f3(srgb(px[y][x][0]), srgb(px[y][x][1]), srgb(px[y][x][2])); }

static char dir[64];

static int setup(void **state)
{
    snprintf(dir, sizeof dir, "/tmp/pm_test_texture_%d", (int)getpid());
    if (mkdir(dir, 0700) != 0 && access(dir, F_OK) != 0) return -1;
    char path[128], msg[200];
    snprintf(path, sizeof path, "%s/tex.png", dir);
    return pm_oiio_write_rgb8(path, 4, 2, &px[0][0][0], msg, sizeof msg);
}
static int teardown(void **state)
{
    char path[160];
    snprintf(path, sizeof path, "%s/tex.png", dir);
    unlink(path);
    rmdir(dir);
    return 0;
}

static void test_image_lookup(void **state)
{
    char path[128];
    snprintf(path, sizeof path, "%s/tex.png", dir);
    pm_texture t;
    pm_error err = {0};
    assert_int_equal(pm_texture_load_image(&t, path, "tex.png", &err), PM_OK);
    assert_int_equal(t.width, 4);
    assert_int_equal(t.height, 2);
    /* Texel centres: u = (x + 0.5)/4, v = 1 - (y + 0.5)/2 (v = 0 at the bottom). */
    for (int y = 0; y < 2; y++)
        for (int x = 0; x < 4; x++) {
            rgb c = pm_texture_eval(&t, uv((x + 0.5f) / 4.0f, 1.0f - (y + 0.5f) / 2.0f));
            if (!near3(c, texel(x, y), 1e-5f))
                fail_msg("texel (%d, %d): (%g, %g, %g), expected (%g, %g, %g)", x, y, c.x, c.y, c.z, texel(x, y).x,
                         texel(x, y).y, texel(x, y).z);
        }
    /* Bilinear: half-way between texels (1, 0) and (2, 0). */
    rgb mid = pm_texture_eval(&t, uv(0.5f, 0.75f));
    assert_true(near3(mid, f3_scale(f3_add(texel(1, 0), texel(2, 0)), 0.5f), 1e-5f));
    /* Wrap: u + 1, v - 1 give the same colour; u = 0 blends the first and last column. */
    assert_true(near3(pm_texture_eval(&t, uv(1.375f, -0.75f)), texel(1, 1), 1e-5f));
    rgb edge = pm_texture_eval(&t, uv(0.0f, 0.25f));
    assert_true(near3(edge, f3_scale(f3_add(texel(0, 1), texel(3, 1)), 0.5f), 1e-5f));
    pm_texture_release(&t);
    /* A missing file is an error value, not a crash. */
    assert_int_not_equal(pm_texture_load_image(&t, "/nonexistent/x.png", "x.png", &err), PM_OK);
}

static void test_textured_lambert(void **state)
{
    char path[128];
    snprintf(path, sizeof path, "%s/tex.png", dir);
    pm_texture_table tt = {0};
    pm_texture t;
    pm_error err = {0};
    assert_int_equal(pm_texture_load_image(&t, path, "tex.png", &err), PM_OK);
    assert_int_equal(pm_texture_table_add(&tt, &t), 0);
    pm_texture_checker(&t, f3s(0.2f), f3s(0.6f), 2.0f);
    assert_int_equal(pm_texture_table_add(&tt, &t), 1);
    pm_texture_table copy;
    assert_int_equal(pm_texture_table_copy(&copy, &tt), 0);
    pm_texture_table_free(&tt);

    const pm_bsdf_type *lam = pm_bsdf_find("lambert");
    assert_non_null(lam);
    unsigned char params[PM_MATERIAL_PARAM_BYTES];
    pm_params_set_defaults(lam->params, params);
    const pm_param *p = pm_params_find(lam->params, "albedo");
    assert_int_equal(p->kind, PM_P_RGB_TEX);
    pm_rgb_tex *alb = (pm_rgb_tex *)(params + p->offset);
    assert_int_equal(alb->tex, -1);
    alb->tex = 0;
    pm_shading_ctx ctx = {uv(0.625f, 0.25f), &copy}; /* texel (2, 1) */
    float3 wo = f3(0, 0, 1), wi = f3_norm(f3(0.3f, 0.2f, 0.9f));
    rgb f = lam->eval(params, &ctx, wo, wi);
    assert_true(near3(f, f3_scale(texel(2, 1), PM_INV_PI), 1e-6f));
    pm_bsdf_sample bs;
    pm_float2 u2 = {0.3f, 0.7f};
    assert_true(lam->sample(params, &ctx, wo, 0.5f, u2, &bs));
    assert_true(near3(bs.weight, texel(2, 1), 1e-6f));
    alb->tex = 1;
    ctx.uv = uv(0.75f, 0.25f); /* checker square (1, 0): odd */
    assert_true(near3(lam->eval(params, &ctx, wo, wi), f3s(0.6f * PM_INV_PI), 1e-6f));
    /* Without the scene's table the constant is used. */
    pm_shading_ctx bare = {uv(0.75f, 0.25f), NULL};
    assert_true(near3(lam->eval(params, &bare, wo, wi), f3s(0.5f * PM_INV_PI), 1e-6f));
    pm_texture_table_free(&copy);
}

static pm_status parse(const char *materials, pm_scene_desc *d, pm_error *err)
{
    char text[2048];
    snprintf(text, sizeof text,
             "{\"camera\": {\"position\": [0, 0, 5], \"look_at\": [0, 0, 0], \"up\": [0, 1, 0], \"fov_y_deg\": 40},"
             " \"materials\": {%s},"
             " \"shapes\": [{\"type\": \"sphere\", \"center\": [0, 0, 0], \"radius\": 1, \"material\": \"m\"}],"
             " \"lights\": [{\"type\": \"point\", \"position\": [0, 3, 3], \"intensity\": [10, 10, 10]}]}",
             materials);
    pm_render_settings rs;
    memset(d, 0, sizeof *d);
    memset(err, 0, sizeof *err);
    return pm_proto_parse_scene(text, strlen(text), dir, d, &rs, err);
}

static void test_json_forms(void **state)
{
    pm_scene_desc d;
    pm_error err;
    pm_status st = parse("\"m\": {\"type\": \"lambert\", \"albedo\": {\"texture\": \"tex.png\"}},"
                         " \"n\": {\"type\": \"plastic\", \"diffuse\": {\"checker\": {\"a\": [0, 0, 0], \"b\": [1, 1, 1]}},"
                         " \"specular\": {\"texture\": \"tex.png\"}}",
                         &d, &err);
    if (st != PM_OK) fail_msg("%s: %s", err.field, err.message);
    assert_int_equal(d.textures.n, 2); /* tex.png loaded once */
    assert_int_equal(d.textures.tex[0].kind, PM_TEX_IMAGE);
    assert_int_equal(d.textures.tex[1].kind, PM_TEX_CHECKER);
    assert_true(d.textures.tex[1].scale == 8.0f);
    const pm_material *m = &d.materials[pm_scene_desc_find_material(&d, "m")];
    assert_int_equal(((const pm_rgb_tex *)(m->params + pm_params_find(m->type->params, "albedo")->offset))->tex, 0);
    const pm_material *n = &d.materials[pm_scene_desc_find_material(&d, "n")];
    assert_int_equal(((const pm_rgb_tex *)(n->params + pm_params_find(n->type->params, "diffuse")->offset))->tex, 1);
    assert_int_equal(((const pm_rgb_tex *)(n->params + pm_params_find(n->type->params, "specular")->offset))->tex, 0);
    /* The built scene points its materials at its own copy of the table. */
    pm_scene *s = NULL;
    assert_int_equal(pm_scene_build(&d, &s, &err), PM_OK);
    const pm_material *bm = pm_scene_material(s, 0);
    assert_non_null(bm->textures);
    assert_int_equal(bm->textures->n, 2);
    pm_scene_free(s);
    pm_scene_desc_free(&d);

    /* Plain colours still work. */
    assert_int_equal(parse("\"m\": {\"type\": \"lambert\", \"albedo\": [0.2, 0.3, 0.4]}", &d, &err), PM_OK);
    assert_int_equal(d.textures.n, 0);
    pm_scene_desc_free(&d);

    /* Errors name the field. */
    static const struct {
        const char *mat, *field, *msg_part;
    } bad[] = {
        {"\"m\": {\"type\": \"lambert\", \"albedo\": {\"texture\": \"../tex.png\"}}", "materials.m.albedo.texture", "\"..\""},
        {"\"m\": {\"type\": \"lambert\", \"albedo\": {\"texture\": \"/etc/passwd\"}}", "materials.m.albedo.texture",
         "relative"},
        {"\"m\": {\"type\": \"lambert\", \"albedo\": {\"texture\": \"missing.png\"}}", "materials.m.albedo.texture",
         "not found"},
        {"\"m\": {\"type\": \"lambert\", \"albedo\": {\"checker\": {\"a\": [0, 0, 0]}}}", "materials.m.albedo.checker.b",
         "missing"},
        {"\"m\": {\"type\": \"lambert\", \"albedo\": {\"checker\": {\"a\": [0, 0, 2], \"b\": [1, 1, 1]}}}",
         "materials.m.albedo.checker.a", "[0, 1]"},
        {"\"m\": {\"type\": \"lambert\", \"albedo\": {\"checker\": {\"a\": [0, 0, 0], \"b\": [1, 1, 1], \"scale\": 0}}}",
         "materials.m.albedo.checker.scale", "> 0"},
        {"\"m\": {\"type\": \"lambert\", \"albedo\": {\"image\": \"tex.png\"}}", "materials.m.albedo", "texture"},
        {"\"m\": {\"type\": \"lambert\", \"albedo\": \"red\"}", "materials.m.albedo", "[r, g, b]"},
    };
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        pm_status st = parse(bad[i].mat, &d, &err);
        if (st == PM_OK) fail_msg("accepted: %s", bad[i].mat);
        if (strcmp(err.field, bad[i].field) != 0 || !strstr(err.message, bad[i].msg_part))
            fail_msg("%s: field \"%s\", message \"%s\"", bad[i].mat, err.field, err.message);
        pm_scene_desc_free(&d);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_checker),
        cmocka_unit_test(test_image_lookup),
        cmocka_unit_test(test_textured_lambert),
        cmocka_unit_test(test_json_forms),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
