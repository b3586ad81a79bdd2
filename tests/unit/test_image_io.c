/* test_image_io.c — films and image files: film allocation limits and metadata; EXR round
 * trips (three layers, a region smaller than the display window, metadata; float bit-exact,
 * half within half precision); a foreign Y-only EXR; cross-reading our EXR with OpenImageIO;
 * PNG written then read back as the expected sRGB-quantised values; in-memory PNG; and the
 * failures (missing, garbage, truncated files, unwritable paths) as errors naming the file.
 * Temporary files live in a mkdtemp() directory under /tmp, removed at the end. */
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

#include <openexr.h>

#include "pm_film.h"
#include "pm_image_io.h"
#include "pm_limits.h"
#include "pm_oiio.h"

static char g_dir[64];

static const char *tmp_path(const char *name)
{
    static char buf[4][256];
    static int k;
    k = (k + 1) % 4;
    snprintf(buf[k], sizeof buf[k], "%s/%s", g_dir, name);
    return buf[k];
}

static int setup(void **state)
{
    (void)state;
    snprintf(g_dir, sizeof g_dir, "/tmp/pm_test_image_io.XXXXXX");
    return mkdtemp(g_dir) ? 0 : -1;
}

static int teardown(void **state)
{
    (void)state;
    DIR *d = opendir(g_dir);
    if (d) {
        struct dirent *e;
        while ((e = readdir(d))) {
            if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, "..")) continue;
            char p[512];
            snprintf(p, sizeof p, "%s/%s", g_dir, e->d_name);
            unlink(p);
        }
        closedir(d);
    }
    return rmdir(g_dir);
}

/* No temporary "*.tmp.*" file may stay behind after a write. */
static void assert_no_tmp_files(void)
{
    DIR *d = opendir(g_dir);
    assert_non_null(d);
    struct dirent *e;
    while ((e = readdir(d))) assert_null(strstr(e->d_name, ".tmp."));
    closedir(d);
}

/* A film with varied values: negative, tiny, large, fractions that are not exact in half. */
static void make_film(pm_film *f, int full_w, int full_h, int x0, int y0, int w, int h)
{
    const char *names[3] = {"beauty", "direct", "caustic"};
    pm_error err = {0};
    assert_int_equal(pm_film_init(f, full_w, full_h, x0, y0, w, h, names, 3, &err), PM_OK);
    for (int l = 0; l < 3; l++)
        for (int i = 0; i < w * h * 3; i++) {
            float v = (float)((i * 7919 + l * 104729) % 1000) / 997.0f;
            if (i % 11 == 3) v = -v;
            if (i % 13 == 5) v *= 1000.0f;
            f->layers[l][i] = v + 0.1f * (float)l;
        }
    pm_film_set_meta(f, "integrator", "photon_map");
    pm_film_set_meta(f, "spp", "%d", 64);
    pm_film_set_meta(f, "a_metadata_key_longer_than_thirty_one_characters", "long name works");
}

/* ---- film ---- */

static void test_film_init_and_meta(void **state)
{
    (void)state;
    pm_film f;
    pm_error err = {0};
    assert_int_equal(pm_film_init(&f, 8, 6, 2, 1, 4, 3, NULL, 2, &err), PM_OK);
    assert_string_equal(f.layer_names[0], "beauty");
    assert_int_equal(pm_film_layer(&f, "beauty"), 0);
    assert_int_equal(pm_film_layer(&f, "nope"), -1);
    for (int i = 0; i < 4 * 3 * 3; i++) assert_true(f.layers[0][i] == 0.0f && f.layers[1][i] == 0.0f);
    pm_film_set_meta(&f, "k", "%d", 1);
    pm_film_set_meta(&f, "k", "%s", "two");
    assert_int_equal(f.nmeta, 1);
    assert_string_equal(pm_film_get_meta(&f, "k"), "two");
    assert_null(pm_film_get_meta(&f, "missing"));
    pm_film_free(&f);
    pm_film_free(&f); /* freeing twice is harmless */

    assert_int_equal(pm_film_init(&f, 8, 6, 6, 0, 4, 3, NULL, 1, &err), PM_ERR_INVALID);
    assert_non_null(strstr(err.message, "region"));
    assert_int_equal(pm_film_init(&f, PM_MAX_IMAGE_SIDE + 1, 4, 0, 0, 4, 4, NULL, 1, &err), PM_ERR_TOO_LARGE);
    assert_int_equal(pm_film_init(&f, PM_MAX_IMAGE_SIDE, PM_MAX_IMAGE_SIDE, 0, 0, PM_MAX_IMAGE_SIDE,
                                  PM_MAX_IMAGE_SIDE, NULL, 1, &err),
                     PM_ERR_TOO_LARGE);
    assert_int_equal(pm_film_init(&f, 8, 8, 0, 0, 8, 8, NULL, PM_MAX_LAYERS + 1, &err), PM_ERR_INVALID);
    const char *dup[2] = {"a", "a"};
    assert_int_equal(pm_film_init(&f, 8, 8, 0, 0, 8, 8, dup, 2, &err), PM_ERR_INVALID);
    pm_film_free(&f);
}

/* ---- EXR ---- */

static void check_roundtrip_common(const pm_film *f, const pm_film *g)
{
    assert_int_equal(g->full_width, f->full_width);
    assert_int_equal(g->full_height, f->full_height);
    assert_int_equal(g->x0, f->x0);
    assert_int_equal(g->y0, f->y0);
    assert_int_equal(g->width, f->width);
    assert_int_equal(g->height, f->height);
    assert_int_equal(g->nlayers, 3);
    for (int l = 0; l < 3; l++) assert_string_equal(g->layer_names[l], f->layer_names[l]);
    assert_string_equal(pm_film_get_meta(g, "integrator"), "photon_map");
    assert_string_equal(pm_film_get_meta(g, "spp"), "64");
    assert_string_equal(pm_film_get_meta(g, "a_metadata_key_longer_than_thirty_one_characters"), "long name works");
}

static void test_exr_roundtrip_float(void **state)
{
    (void)state;
    pm_film f, g;
    pm_error err = {0};
    make_film(&f, 41, 37, 5, 3, 19, 33); /* 33 lines: three ZIP chunks of 16 */
    f.layers[0][0] = 1.0f / 3.0f;
    f.layers[2][7] = 1e-30f;
    const char *p = tmp_path("float.exr");
    assert_int_equal(pm_exr_write(p, &f, 0, &err), PM_OK);
    assert_no_tmp_files();
    assert_int_equal(pm_exr_read(p, &g, &err), PM_OK);
    check_roundtrip_common(&f, &g);
    for (int l = 0; l < 3; l++)
        assert_memory_equal(f.layers[l], g.layers[l], (size_t)f.width * f.height * 3 * sizeof(float));
    pm_film_free(&g);

    /* The same file through OpenImageIO (the C++ OpenEXR library): the beauty layer's R,G,B. */
    int w = 0, h = 0;
    float *px = NULL;
    char msg[256];
    assert_int_equal(pm_oiio_read_rgbf(p, &w, &h, &px, msg, sizeof msg), 0);
    assert_int_equal(w, f.width);
    assert_int_equal(h, f.height);
    assert_memory_equal(px, f.layers[0], (size_t)w * h * 3 * sizeof(float));
    free(px);

    /* Overwriting an existing file works (rename over it). */
    f.layers[1][4] = 42.0f;
    assert_int_equal(pm_exr_write(p, &f, 0, &err), PM_OK);
    assert_int_equal(pm_image_read(p, &g, &err), PM_OK);
    assert_true(g.layers[1][4] == 42.0f);
    pm_film_free(&g);
    pm_film_free(&f);
}

static void test_exr_roundtrip_half(void **state)
{
    (void)state;
    pm_film f, g;
    pm_error err = {0};
    make_film(&f, 20, 18, 0, 2, 20, 15);
    const char *p = tmp_path("half.exr");
    assert_int_equal(pm_exr_write(p, &f, 1, &err), PM_OK);
    assert_int_equal(pm_exr_read(p, &g, &err), PM_OK);
    check_roundtrip_common(&f, &g);
    /* Half has 11 significant bits: round to nearest is within 2^-11 relative (normal range,
     * which all values here are in, or exactly zero). */
    int inexact = 0;
    for (int l = 0; l < 3; l++)
        for (int i = 0; i < f.width * f.height * 3; i++) {
            float a = f.layers[l][i], b = g.layers[l][i];
            assert_true(fabsf(a - b) <= fabsf(a) * (1.0f / 2048.0f) + 1e-7f);
            inexact += a != b;
        }
    assert_true(inexact > 0); /* it really was stored as half */
    pm_film_free(&g);
    pm_film_free(&f);
}

/* A foreign layout written directly with the Core API: one "Y" channel, uncompressed. */
static void write_y_only_exr(const char *path, int w, int h, const float *y)
{
    exr_context_t ctxt;
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    int part;
    assert_int_equal(exr_start_write(&ctxt, path, EXR_WRITE_FILE_DIRECTLY, &init), EXR_ERR_SUCCESS);
    assert_int_equal(exr_add_part(ctxt, NULL, EXR_STORAGE_SCANLINE, &part), EXR_ERR_SUCCESS);
    assert_int_equal(exr_initialize_required_attr_simple(ctxt, part, w, h, EXR_COMPRESSION_NONE), EXR_ERR_SUCCESS);
    assert_int_equal(exr_add_channel(ctxt, part, "Y", EXR_PIXEL_FLOAT, EXR_PERCEPTUALLY_LOGARITHMIC, 1, 1),
                     EXR_ERR_SUCCESS);
    assert_int_equal(exr_attr_set_string(ctxt, part, "owner", "someone else"), EXR_ERR_SUCCESS);
    assert_int_equal(exr_write_header(ctxt), EXR_ERR_SUCCESS);
    exr_encode_pipeline_t enc = EXR_ENCODE_PIPELINE_INITIALIZER;
    for (int row = 0; row < h; row++) {
        exr_chunk_info_t ci;
        assert_int_equal(exr_write_scanline_chunk_info(ctxt, part, row, &ci), EXR_ERR_SUCCESS);
        if (row == 0) assert_int_equal(exr_encoding_initialize(ctxt, part, &ci, &enc), EXR_ERR_SUCCESS);
        else assert_int_equal(exr_encoding_update(ctxt, part, &ci, &enc), EXR_ERR_SUCCESS);
        enc.channels[0].user_bytes_per_element = 4;
        enc.channels[0].user_data_type = EXR_PIXEL_FLOAT;
        enc.channels[0].user_pixel_stride = 4;
        enc.channels[0].user_line_stride = 4 * w;
        enc.channels[0].encode_from_ptr = (const uint8_t *)(y + row * w);
        assert_int_equal(exr_encoding_choose_default_routines(ctxt, part, &enc), EXR_ERR_SUCCESS);
        assert_int_equal(exr_encoding_run(ctxt, part, &enc), EXR_ERR_SUCCESS);
    }
    exr_encoding_destroy(ctxt, &enc);
    assert_int_equal(exr_finish(&ctxt), EXR_ERR_SUCCESS);
}

static void test_exr_read_y_only(void **state)
{
    (void)state;
    float y[5 * 3];
    for (int i = 0; i < 15; i++) y[i] = 0.25f * (float)i;
    const char *p = tmp_path("y.exr");
    write_y_only_exr(p, 5, 3, y);
    pm_film f;
    pm_error err = {0};
    assert_int_equal(pm_exr_read(p, &f, &err), PM_OK);
    assert_int_equal(f.nlayers, 1);
    assert_string_equal(f.layer_names[0], "beauty");
    assert_int_equal(f.width, 5);
    assert_int_equal(f.height, 3);
    assert_int_equal(f.full_width, 5);
    for (int i = 0; i < 15; i++)
        for (int c = 0; c < 3; c++) assert_true(f.layers[0][3 * i + c] == y[i]);
    assert_string_equal(pm_film_get_meta(&f, "owner"), "someone else");
    pm_film_free(&f);
}

/* ---- PNG ---- */

static double srgb_encode(double v)
{
    return v <= 0.0031308 ? 12.92 * v : 1.055 * pow(v, 1.0 / 2.4) - 0.055;
}

static double srgb_decode(double c)
{
    return c <= 0.04045 ? c / 12.92 : pow((c + 0.055) / 1.055, 2.4);
}

/* The byte a linear value should become: exposure, clamp, sRGB curve, round to nearest. */
static int expected_byte(double v, double exposure)
{
    v *= pow(2.0, exposure);
    if (!(v > 0.0)) v = 0.0;
    if (v > 1.0) v = 1.0;
    return (int)floor(srgb_encode(v) * 255.0 + 0.5);
}

static void test_png_write_read(void **state)
{
    (void)state;
    /* Region 4x2 of an 8x8 image: the PNG is written at the region's own size. */
    const float vals[24] = {0.0f,   0.001f, 0.0031308f, 0.01f, 0.05f, 0.18f, 0.2f,   0.3f,
                            0.5f,   0.7f,   0.9f,       1.0f,  2.0f,  -1.0f, 0.214f, 0.0001f,
                            0.404f, 0.6f,   0.8f,       0.95f, 0.45f, 0.33f, 0.12f,  NAN};
    pm_film f, g;
    pm_error err = {0};
    assert_int_equal(pm_film_init(&f, 8, 8, 3, 5, 4, 2, NULL, 1, &err), PM_OK);
    memcpy(f.layers[0], vals, sizeof vals);
    for (int ei = 0; ei < 2; ei++) {
        double exposure = ei ? -1.0 : 0.0;
        const char *p = tmp_path(ei ? "exposed.png" : "plain.png");
        assert_int_equal(pm_png_write(p, &f, 0, (float)exposure, &err), PM_OK);
        assert_no_tmp_files();
        assert_int_equal(pm_image_read(p, &g, &err), PM_OK);
        assert_int_equal(g.width, 4);
        assert_int_equal(g.height, 2);
        assert_int_equal(g.nlayers, 1);
        assert_string_equal(g.layer_names[0], "beauty");
        for (int i = 0; i < 24; i++) {
            double want = srgb_decode(expected_byte(vals[i], exposure) / 255.0);
            assert_true(fabs(g.layers[0][i] - want) < 1e-5);
        }
        pm_film_free(&g);
    }
    /* A known case by hand: 0.18 linear -> sRGB 0.46135 -> byte 118 (117.64 rounds up). */
    assert_int_equal(expected_byte(0.18, 0.0), 118);
    /* Exposure in stops: 0.25 at +1 is 0.5 at 0. */
    assert_int_equal(expected_byte(0.25, 1.0), expected_byte(0.5, 0.0));

    assert_int_equal(pm_png_write(tmp_path("bad.png"), &f, 3, 0.0f, &err), PM_ERR_INVALID);
    pm_film_free(&f);
}

static void test_png_encode(void **state)
{
    (void)state;
    static const unsigned char sig[8] = {0x89, 'P', 'N', 'G', 0x0d, 0x0a, 0x1a, 0x0a};
    pm_film f, g;
    pm_error err = {0};
    assert_int_equal(pm_film_init(&f, 16, 9, 0, 0, 16, 9, NULL, 1, &err), PM_OK);
    for (int i = 0; i < 16 * 9 * 3; i++) f.layers[0][i] = (float)i / (16 * 9 * 3);
    unsigned char *buf = NULL;
    size_t len = 0;
    assert_int_equal(pm_png_encode(&f, 0, 0.0f, &buf, &len, &err), PM_OK);
    assert_non_null(buf);
    assert_true(len > 8);
    assert_memory_equal(buf, sig, 8);

    /* The bytes decode to the same image as a file written by pm_png_write. */
    const char *p = tmp_path("encoded.png");
    FILE *fp = fopen(p, "wb");
    assert_non_null(fp);
    assert_int_equal(fwrite(buf, 1, len, fp), len);
    fclose(fp);
    free(buf);
    assert_int_equal(pm_image_read(p, &g, &err), PM_OK);
    for (int i = 0; i < 16 * 9 * 3; i++) {
        double want = srgb_decode(expected_byte(f.layers[0][i], 0.0) / 255.0);
        assert_true(fabs(g.layers[0][i] - want) < 1e-5);
    }
    pm_film_free(&g);
    pm_film_free(&f);
}

/* ---- failures ---- */

static void assert_error_names(pm_status st, const pm_error *err, const char *path)
{
    assert_true(st == PM_ERR_IO || st == PM_ERR_INVALID);
    assert_int_equal(err->code, st);
    assert_non_null(strstr(err->message, path));
}

static void write_bytes(const char *path, const void *data, size_t n)
{
    FILE *fp = fopen(path, "wb");
    assert_non_null(fp);
    assert_int_equal(fwrite(data, 1, n, fp), n);
    fclose(fp);
}

static void test_missing_and_garbage(void **state)
{
    (void)state;
    pm_film f;
    pm_error err = {0};
    const char *missing = tmp_path("does-not-exist.exr");
    assert_int_equal(pm_exr_read(missing, &f, &err), PM_ERR_IO);
    assert_error_names(PM_ERR_IO, &err, missing);
    assert_int_equal(pm_image_read(missing, &f, &err), PM_ERR_IO);
    assert_error_names(PM_ERR_IO, &err, missing);
    pm_film_free(&f);

    const char junk[] = "this is certainly not an image file\n";
    const char *gexr = tmp_path("garbage.exr"), *gpng = tmp_path("garbage.png");
    write_bytes(gexr, junk, sizeof junk);
    write_bytes(gpng, junk, sizeof junk);
    assert_error_names(pm_exr_read(gexr, &f, &err), &err, gexr);
    assert_error_names(pm_image_read(gexr, &f, &err), &err, gexr);
    assert_error_names(pm_image_read(gpng, &f, &err), &err, gpng);
    const char *empty = tmp_path("empty.exr");
    write_bytes(empty, "", 0);
    assert_error_names(pm_exr_read(empty, &f, &err), &err, empty);
    assert_error_names(pm_image_read(empty, &f, &err), &err, empty);
    pm_film_free(&f);
}

static void test_truncated_exr(void **state)
{
    (void)state;
    pm_film f, g;
    pm_error err = {0};
    make_film(&f, 64, 64, 0, 0, 64, 64);
    const char *p = tmp_path("full.exr");
    assert_int_equal(pm_exr_write(p, &f, 0, &err), PM_OK);
    FILE *fp = fopen(p, "rb");
    assert_non_null(fp);
    static unsigned char data[1 << 20];
    size_t n = fread(data, 1, sizeof data, fp);
    fclose(fp);
    assert_true(n > 1000 && n < sizeof data);
    /* Cut inside the header, inside the offset table and inside the pixel data. */
    const size_t cuts[] = {8, 40, 300, n / 2, n - 10};
    for (size_t i = 0; i < sizeof cuts / sizeof cuts[0]; i++) {
        const char *t = tmp_path("truncated.exr");
        write_bytes(t, data, cuts[i]);
        pm_status st = pm_exr_read(t, &g, &err);
        assert_error_names(st, &err, t);
        assert_int_equal(g.nlayers, 0); /* nothing left allocated */
    }
    /* Writing into a directory that does not exist fails cleanly. */
    const char *bad = tmp_path("no-such-dir/out.exr");
    assert_int_equal(pm_exr_write(bad, &f, 0, &err), PM_ERR_IO);
    assert_non_null(strstr(err.message, "no-such-dir"));
    assert_int_equal(pm_png_write(tmp_path("no-such-dir/out.png"), &f, 0, 0.0f, &err), PM_ERR_IO);
    assert_non_null(strstr(err.message, "no-such-dir"));
    pm_film_free(&f);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_film_init_and_meta),
        cmocka_unit_test(test_exr_roundtrip_float),
        cmocka_unit_test(test_exr_roundtrip_half),
        cmocka_unit_test(test_exr_read_y_only),
        cmocka_unit_test(test_png_write_read),
        cmocka_unit_test(test_png_encode),
        cmocka_unit_test(test_missing_and_garbage),
        cmocka_unit_test(test_truncated_exr),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
