/* test_split.c — pm_render_region (core/render.c), the one place render.split.* and
 * render.region.* become the rectangle a render covers: for many image sizes, tile sizes and
 * band counts the bands of a split tile the image exactly once, in order, on tile-row boundaries
 * when there are at most as many bands as tile rows; regions pass through; the errors (index out
 * of range, more bands than pixel rows, region and split together, a region outside the image)
 * name their field. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <string.h>

#include "pm_render.h"

static void test_bands_cover_once(void **state)
{
    (void)state;
    static const int sizes[] = {1, 7, 32, 33, 64, 100, 257};
    static const int tiles[] = {4, 8, 32};
    pm_render_settings rs;
    for (size_t a = 0; a < sizeof sizes / sizeof *sizes; a++)
        for (size_t t = 0; t < sizeof tiles / sizeof *tiles; t++)
            for (int n = 1; n <= sizes[a] && n <= 40; n++) {
                int W = 3 + (int)a, H = sizes[a], tile = tiles[t], rows = (H + tile - 1) / tile, next = 0;
                pm_render_settings_default(&rs);
                rs.tile_size = tile;
                rs.split_count = n;
                for (int i = 0; i < n; i++) {
                    rs.split_index = i;
                    int x0, y0, x1, y1;
                    pm_error err;
                    assert_int_equal(pm_render_region(&rs, W, H, &x0, &y0, &x1, &y1, &err), PM_OK);
                    assert_int_equal(x0, 0);
                    assert_int_equal(x1, W);
                    assert_int_equal(y0, next); /* bands follow each other: no gap, no overlap */
                    assert_true(y1 > y0);        /* and none is empty */
                    if (n <= rows) assert_true(y0 % tile == 0);
                    next = y1;
                }
                assert_int_equal(next, H);
            }
}

static void expect_error(const pm_render_settings *rs, int W, int H, const char *field)
{
    int x0, y0, x1, y1;
    pm_error err;
    pm_error_clear(&err);
    assert_int_equal(pm_render_region(rs, W, H, &x0, &y0, &x1, &y1, &err), PM_ERR_INVALID);
    assert_string_equal(err.field, field);
}

static void test_region_and_errors(void **state)
{
    (void)state;
    pm_render_settings rs;
    int x0, y0, x1, y1;
    pm_render_settings_default(&rs);
    assert_int_equal(pm_render_region(&rs, 64, 48, &x0, &y0, &x1, &y1, NULL), PM_OK);
    assert_true(x0 == 0 && y0 == 0 && x1 == 64 && y1 == 48); /* default: the whole image */
    rs.region_x0 = 5, rs.region_y0 = 6, rs.region_x1 = 20, rs.region_y1 = 0;
    assert_int_equal(pm_render_region(&rs, 64, 48, &x0, &y0, &x1, &y1, NULL), PM_OK);
    assert_true(x0 == 5 && y0 == 6 && x1 == 20 && y1 == 48);
    rs.split_count = 2;
    expect_error(&rs, 64, 48, "render.split");
    pm_render_settings_default(&rs);
    rs.region_x1 = 65;
    expect_error(&rs, 64, 48, "render.region");
    pm_render_settings_default(&rs);
    rs.split_count = 4, rs.split_index = 4;
    expect_error(&rs, 64, 48, "render.split.index");
    rs.split_count = 49, rs.split_index = 0;
    expect_error(&rs, 64, 48, "render.split.count");
    rs.split_count = 0, rs.split_index = 1;
    expect_error(&rs, 64, 48, "render.split.index");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_bands_cover_once),
        cmocka_unit_test(test_region_and_errors),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
