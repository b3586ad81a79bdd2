/* render_region.c — the part of the image a render covers (pm_render_region): render.region.*,
 * or one band of render.split.* (a farm's tile of a frame). Pixels never depend on it: every
 * sample's stream is keyed by the full-image pixel index. */
#include "pm_render.h"

pm_status pm_render_region(const pm_render_settings *rs, int W, int H, int *x0, int *y0, int *x1, int *y1, pm_error *err)
{
    bool region = rs->region_x0 || rs->region_y0 || rs->region_x1 || rs->region_y1;
    *x0 = 0, *y0 = 0, *x1 = W, *y1 = H;
    if (region && rs->split_count > 0)
        return pm_error_set(err, PM_ERR_INVALID, "render.split", "render.split: give render.region or render.split, not both");
    if (region) {
        *x0 = rs->region_x0, *y0 = rs->region_y0;
        *x1 = rs->region_x1 > 0 ? rs->region_x1 : W;
        *y1 = rs->region_y1 > 0 ? rs->region_y1 : H;
        if (*x0 < 0 || *y0 < 0 || *x1 > W || *y1 > H || *x0 >= *x1 || *y0 >= *y1)
            return pm_error_set(err, PM_ERR_INVALID, "render.region",
                                "render.region: [%d,%d)-[%d,%d) is empty or outside the %dx%d image", *x0, *y0, *x1, *y1, W, H);
        return PM_OK;
    }
    if (rs->split_count <= 0) {
        if (rs->split_index != 0)
            return pm_error_set(err, PM_ERR_INVALID, "render.split.index", "render.split.index: needs render.split.count");
        return PM_OK;
    }
    /* Bands of whole tile rows keep every tile of the whole render whole; with more bands than
     * tile rows, bands of pixel rows. Pixels do not depend on either (full-image streams). */
    int n = rs->split_count, i = rs->split_index, tile = rs->tile_size > 0 ? rs->tile_size : 32;
    int unit = tile, rows = (H + tile - 1) / tile;
    if (n > rows) unit = 1, rows = H;
    if (n > rows)
        return pm_error_set(err, PM_ERR_INVALID, "render.split.count",
                            "render.split.count: %d bands do not fit the %d pixel rows of the image", n, H);
    if (i < 0 || i >= n)
        return pm_error_set(err, PM_ERR_INVALID, "render.split.index", "render.split.index: must be in [0, %d) (got %d)", n, i);
    int b0 = (int)((int64_t)i * rows / n), b1 = (int)((int64_t)(i + 1) * rows / n);
    *y0 = b0 * unit;
    *y1 = b1 * unit < H ? b1 * unit : H;
    return PM_OK;
}
