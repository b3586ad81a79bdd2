/* test_imgdiff.c — image comparison: identical images give zero error; a small synthetic pair
 * whose RMSE, relative MSE, PSNR, max error and over-tolerance fraction are worked out by hand;
 * mismatched sizes and bad layers are errors naming the sizes; NaN/Inf pixels are counted,
 * kept out of the sums and reported by the summary; the false-colour error map has the
 * documented colours. Temporary files live in a mkdtemp() directory under /tmp. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "pm_film.h"
#include "pm_image_io.h"
#include "pm_imgdiff.h"

static void film_from(pm_film *f, int w, int h, const float *px)
{
    pm_error err = {0};
    assert_int_equal(pm_film_init(f, w, h, 0, 0, w, h, NULL, 1, &err), PM_OK);
    memcpy(f->layers[0], px, (size_t)w * h * 3 * sizeof(float));
}

static void test_identical(void **state)
{
    (void)state;
    float px[4 * 3 * 3];
    for (int i = 0; i < 36; i++) px[i] = (float)i * 0.37f;
    pm_film a, b;
    film_from(&a, 4, 3, px);
    film_from(&b, 4, 3, px);
    pm_imgdiff_result r;
    pm_error err = {0};
    assert_int_equal(pm_imgdiff_compare(&a, 0, &b, 0, 0.0, &r, &err), PM_OK);
    assert_true(r.rmse == 0.0);
    assert_true(r.rel_mse == 0.0);
    assert_true(r.max_abs_err == 0.0);
    assert_true(isinf(r.psnr) && r.psnr > 0);
    assert_int_equal(r.over_tolerance, 0);
    assert_true(r.frac_over_tolerance == 0.0);
    assert_int_equal(r.valid_pixels, 12);
    assert_int_equal(r.nonfinite_a, 0);
    assert_int_equal(r.nonfinite_b, 0);
    char buf[512];
    assert_null(strstr(pm_imgdiff_format(&r, buf, sizeof buf), "NON-FINITE"));
    pm_film_free(&a);
    pm_film_free(&b);
}

/* Two pixels, values exact in binary.
 *   reference b: (0,0,0)     (1,1,1)
 *   test      a: (0.25,0,0)  (1,1,0.5)
 * differences 0.25, 0, 0, 0, 0, -0.5; squares 0.0625 and 0.25, sum 0.3125 over 6 values:
 *   RMSE    = sqrt(0.3125 / 6)                          = 0.228217...
 *   relMSE  = (0.0625 / (0 + 0.01) + 0.25 / (1 + 0.01)) / 6 = (6.25 + 0.247525) / 6 = 1.082921...
 *   PSNR    = 20 log10(1 / RMSE)                        = 12.833 dB
 *   max     = 0.5
 *   per-pixel max errors 0.25 and 0.5: with tolerance 0.3 one pixel of two is over. */
static void test_known_pair(void **state)
{
    (void)state;
    const float ref[6] = {0, 0, 0, 1, 1, 1};
    const float tst[6] = {0.25f, 0, 0, 1, 1, 0.5f};
    pm_film a, b;
    film_from(&a, 2, 1, tst);
    film_from(&b, 2, 1, ref);
    pm_imgdiff_result r;
    pm_error err = {0};
    assert_int_equal(pm_imgdiff_compare(&a, 0, &b, 0, 0.3, &r, &err), PM_OK);
    const double rmse = sqrt(0.3125 / 6.0);
    const double relmse = (0.0625 / 0.01 + 0.25 / 1.01) / 6.0;
    assert_true(fabs(r.rmse - rmse) < 1e-12);
    assert_true(fabs(r.rmse - 0.2282177322) < 1e-9);
    assert_true(fabs(r.rel_mse - relmse) < 1e-12);
    assert_true(fabs(r.rel_mse - 1.0829207921) < 1e-9);
    assert_true(fabs(r.psnr - 20.0 * log10(1.0 / rmse)) < 1e-9);
    assert_true(fabs(r.psnr - 12.8328) < 1e-3);
    assert_true(r.max_abs_err == 0.5);
    assert_int_equal(r.over_tolerance, 1);
    assert_true(r.frac_over_tolerance == 0.5);
    assert_int_equal(r.pixels, 2);
    assert_int_equal(r.valid_pixels, 2);

    /* The reference is the second image: swapping them changes the relative MSE only. */
    assert_int_equal(pm_imgdiff_compare(&b, 0, &a, 0, 0.3, &r, &err), PM_OK);
    assert_true(fabs(r.rmse - rmse) < 1e-12);
    assert_true(fabs(r.rel_mse - (0.0625 / (0.0625 + 0.01) + 0.25 / (0.25 + 0.01)) / 6.0) < 1e-12);

    /* A tolerance at the error itself is not exceeded. */
    assert_int_equal(pm_imgdiff_compare(&a, 0, &b, 0, 0.5, &r, &err), PM_OK);
    assert_int_equal(r.over_tolerance, 0);
    pm_film_free(&a);
    pm_film_free(&b);
}

static void test_size_mismatch_and_bad_args(void **state)
{
    (void)state;
    const float px[6] = {0};
    pm_film a, b;
    film_from(&a, 2, 1, px);
    film_from(&b, 1, 2, px);
    pm_imgdiff_result r;
    pm_error err = {0};
    assert_int_equal(pm_imgdiff_compare(&a, 0, &b, 0, 0.1, &r, &err), PM_ERR_INVALID);
    assert_non_null(strstr(err.message, "2x1"));
    assert_non_null(strstr(err.message, "1x2"));
    assert_int_equal(pm_imgdiff_compare(&a, 1, &a, 0, 0.1, &r, &err), PM_ERR_INVALID);
    assert_int_equal(pm_imgdiff_compare(&a, 0, &a, -1, 0.1, &r, &err), PM_ERR_INVALID);
    assert_int_equal(pm_imgdiff_compare(&a, 0, &a, 0, -1.0, &r, &err), PM_ERR_INVALID);
    assert_int_equal(pm_imgdiff_compare(&a, 0, &a, 0, NAN, &r, &err), PM_ERR_INVALID);
    assert_int_equal(pm_imgdiff_write_map("/tmp/never-written.png", &a, 0, &b, 0, 1.0, &err), PM_ERR_INVALID);
    assert_int_equal(access("/tmp/never-written.png", F_OK), -1);
    pm_film_free(&a);
    pm_film_free(&b);
}

static void test_nonfinite(void **state)
{
    (void)state;
    /* pixel 0 fine (error 0.5 in R), pixel 1 NaN in the test image, pixel 2 +Inf in the
     * reference, pixel 3 -Inf in both. Only pixel 0 enters the sums. */
    const float ref[12] = {0.5f, 0, 0, 1, 1, 1, 2, INFINITY, 2, -INFINITY, 0, 0};
    const float tst[12] = {1.0f, 0, 0, 1, NAN, 1, 2, 2, 2, 0, -INFINITY, 0};
    pm_film a, b;
    film_from(&a, 4, 1, tst);
    film_from(&b, 4, 1, ref);
    pm_imgdiff_result r;
    pm_error err = {0};
    assert_int_equal(pm_imgdiff_compare(&a, 0, &b, 0, 0.1, &r, &err), PM_OK);
    assert_int_equal(r.nonfinite_a, 2);
    assert_int_equal(r.nonfinite_b, 2);
    assert_int_equal(r.valid_pixels, 1);
    assert_true(fabs(r.rmse - sqrt(0.25 / 3.0)) < 1e-12);
    assert_true(fabs(r.rel_mse - (0.25 / (0.25 + 0.01)) / 3.0) < 1e-12);
    assert_true(r.max_abs_err == 0.5);
    assert_true(isfinite(r.rmse) && isfinite(r.psnr));
    char buf[512];
    pm_imgdiff_format(&r, buf, sizeof buf);
    assert_non_null(strstr(buf, "NON-FINITE"));
    assert_non_null(strstr(buf, "2 in the test image"));

    /* Nothing comparable at all: the statistics are NaN, never a reassuring 0. */
    const float nan3[3] = {NAN, NAN, NAN}, one3[3] = {1, 1, 1};
    assert_int_equal(pm_imgdiff_compare_rgb(nan3, one3, 1, 1, 0.1, &r, &err), PM_OK);
    assert_int_equal(r.nonfinite_a, 1);
    assert_int_equal(r.valid_pixels, 0);
    assert_true(isnan(r.rmse) && isnan(r.rel_mse) && isnan(r.max_abs_err));
    pm_film_free(&a);
    pm_film_free(&b);
}

static void test_error_map(void **state)
{
    (void)state;
    char dir[] = "/tmp/pm_test_imgdiff.XXXXXX";
    assert_non_null(mkdtemp(dir));
    char path[128];
    snprintf(path, sizeof path, "%s/map.png", dir);

    /* errors 0, 1 (the largest, so red with automatic scale), 0.5 (green), NaN (magenta) */
    const float ref[12] = {0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
    const float tst[12] = {0, 0, 0, 1, 0, 0, 0, 0.5f, 0, NAN, 0, 0};
    pm_film a, b, m;
    film_from(&a, 4, 1, tst);
    film_from(&b, 4, 1, ref);
    pm_error err = {0};
    assert_int_equal(pm_imgdiff_write_map(path, &a, 0, &b, 0, 0.0, &err), PM_OK);
    assert_int_equal(pm_image_read(path, &m, &err), PM_OK);
    assert_int_equal(m.width, 4);
    const float want[12] = {0, 0, 1, 1, 0, 0, 0, 1, 0, 1, 0, 1};
    for (int i = 0; i < 12; i++) assert_true(fabsf(m.layers[0][i] - want[i]) < 1e-4f);
    pm_film_free(&m);
    unlink(path);
    assert_int_equal(rmdir(dir), 0);
    pm_film_free(&a);
    pm_film_free(&b);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_identical),
        cmocka_unit_test(test_known_pair),
        cmocka_unit_test(test_size_mismatch_and_bad_args),
        cmocka_unit_test(test_nonfinite),
        cmocka_unit_test(test_error_map),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
