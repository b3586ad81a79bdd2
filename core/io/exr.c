/* exr.c — OpenEXR files through the OpenEXR 3 Core C API (openexr.h, -lOpenEXRCore).
 * Writing: one scanline part, ZIP, float or half; film layer 0 as R,G,B, every other layer L
 * as L.R, L.G, L.B; data window = the film's region, display window = the full image; the
 * film's metadata as string attributes "photond:KEY"; atomic (pm_atomic_file.h).
 * Reading is exr_read.c. Also the library's error capture both share: errors are caught by a
 * per-thread handler and turned into pm_error messages that name the file. Owns no state
 * beyond one call. */
#include <errno.h>
#include <fcntl.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <openexr.h>

#include "exr_internal.h"
#include "pm_atomic_file.h"
#include "pm_limits.h"


/* The Core library reports detail through a callback on the failing thread; the default
 * handler prints to stderr, so keep the last message here and put it in our own errors. */
_Thread_local char exr_last_msg[256];

void exr_capture_error(exr_const_context_t ctxt, exr_result_t code, const char *msg)
{
    (void)ctxt;
    snprintf(exr_last_msg, sizeof exr_last_msg, "%s", msg ? msg : exr_get_default_error_message(code));
}

const char *exr_detail(exr_result_t rv)
{
    return exr_last_msg[0] ? exr_last_msg : exr_get_default_error_message(rv);
}

void exr_init_ctx(exr_context_initializer_t *init)
{
    exr_context_initializer_t d = EXR_DEFAULT_CONTEXT_INITIALIZER;
    *init = d;
    init->error_handler_fn = exr_capture_error;
    init->max_image_width = PM_MAX_IMAGE_SIDE;
    init->max_image_height = PM_MAX_IMAGE_SIDE;
    init->flags = EXR_CONTEXT_FLAG_DISABLE_CHUNK_RECONSTRUCTION;
    exr_last_msg[0] = '\0';
}

/* Channel name of film layer l, component c ("R", or "direct.G"). */
void exr_channel_name(const pm_film *f, int l, int c, char *out, size_t n)
{
    static const char comp[3] = {'R', 'G', 'B'};
    if (l == 0) snprintf(out, n, "%c", comp[c]);
    else snprintf(out, n, "%s.%c", f->layer_names[l], comp[c]);
}

uint8_t *exr_film_channel(exr_coding_channel_info_t *ch, const pm_film *f, int l, int comp, int first_row)
{
    ch->user_bytes_per_element = sizeof(float);
    ch->user_data_type = EXR_PIXEL_FLOAT;
    ch->user_pixel_stride = (int32_t)(3 * sizeof(float));
    ch->user_line_stride = (int32_t)((size_t)f->width * 3 * sizeof(float));
    return (uint8_t *)(f->layers[l] + (size_t)first_row * f->width * 3 + comp);
}

exr_result_t exr_walk_chunks(exr_context_t ctxt, bool write, int y0, int height, exr_chunk_fn fn, void *ctx)
{
    int32_t lines_per_chunk = 0;
    exr_result_t rv = exr_get_scanlines_per_chunk(ctxt, 0, &lines_per_chunk);
    if (rv != EXR_ERR_SUCCESS) return rv;
    if (lines_per_chunk <= 0) return EXR_ERR_INVALID_ARGUMENT;
    for (int row = 0; row < height && rv == EXR_ERR_SUCCESS; row += lines_per_chunk) {
        exr_chunk_info_t cinfo;
        rv = write ? exr_write_scanline_chunk_info(ctxt, 0, y0 + row, &cinfo)
                   : exr_read_scanline_chunk_info(ctxt, 0, y0 + row, &cinfo);
        if (rv == EXR_ERR_SUCCESS) rv = fn(ctxt, &cinfo, row == 0, ctx);
    }
    return rv;
}

/* ------------------------------------------------------------------------------------------ */
/* Writing                                                                                     */

typedef struct {
    const pm_film *f;
    const char *path;
    pm_error *err;
    pm_status st;
    exr_encode_pipeline_t enc;
    bool have_enc;
} exr_writer;

/* One chunk: every file channel pointed at its component of the interleaved film rows. */
static exr_result_t write_chunk(exr_context_t ctxt, const exr_chunk_info_t *cinfo, bool first, void *ctx)
{
    exr_writer *w = ctx;
    const pm_film *f = w->f;
    exr_result_t rv = w->have_enc ? exr_encoding_update(ctxt, 0, cinfo, &w->enc) : exr_encoding_initialize(ctxt, 0, cinfo, &w->enc);
    if (rv != EXR_ERR_SUCCESS) return rv;
    w->have_enc = true;
    int first_row = cinfo->start_y - f->y0;
    for (int c = 0; c < w->enc.channel_count; c++) {
        exr_coding_channel_info_t *ch = &w->enc.channels[c];
        const uint8_t *src = NULL;
        for (int l = 0; l < f->nlayers && !src; l++)
            for (int k = 0; k < 3; k++) {
                char name[PM_LAYER_NAME_LEN + 4];
                exr_channel_name(f, l, k, name, sizeof name);
                if (strcmp(name, ch->channel_name) == 0) {
                    src = exr_film_channel(ch, f, l, k, first_row);
                    break;
                }
            }
        if (!src) {
            w->st = pm_error_set(w->err, PM_ERR_INTERNAL, "output", "writing '%s': channel '%s' has no film layer", w->path,
                                 ch->channel_name);
            return EXR_ERR_UNKNOWN;
        }
        ch->encode_from_ptr = src;
    }
    rv = exr_encoding_choose_default_routines(ctxt, 0, &w->enc);
    if (rv == EXR_ERR_SUCCESS) rv = exr_encoding_run(ctxt, 0, &w->enc);
    return rv;
}

static pm_status exr_write_pixels(exr_context_t ctxt, const pm_film *f, const char *path, pm_error *err)
{
    exr_writer w = {f, path, err, PM_OK, EXR_ENCODE_PIPELINE_INITIALIZER, false};
    exr_result_t rv = exr_walk_chunks(ctxt, true, f->y0, f->height, write_chunk, &w);
    if (w.st == PM_OK && rv != EXR_ERR_SUCCESS)
        w.st = pm_error_set(err, rv == EXR_ERR_WRITE_IO ? PM_ERR_IO : PM_ERR_INTERNAL, "output", "writing '%s': %s", path,
                            exr_detail(rv));
    if (w.have_enc) exr_encoding_destroy(ctxt, &w.enc);
    return w.st;
}

static pm_status exr_define_part(exr_context_t ctxt, const pm_film *f, int half_float, const char *path, pm_error *err)
{
    exr_result_t rv;
    int part = -1;
    rv = exr_add_part(ctxt, NULL, EXR_STORAGE_SCANLINE, &part);
    if (rv != EXR_ERR_SUCCESS) goto fail;

    /* EXR boxes are inclusive. */
    exr_attr_box2i_t disp, data;
    disp.min.x = 0;
    disp.min.y = 0;
    disp.max.x = f->full_width - 1;
    disp.max.y = f->full_height - 1;
    data.min.x = f->x0;
    data.min.y = f->y0;
    data.max.x = f->x0 + f->width - 1;
    data.max.y = f->y0 + f->height - 1;
    exr_attr_v2f_t swc;
    swc.x = 0.0f;
    swc.y = 0.0f;
    rv = exr_initialize_required_attr(ctxt, part, &disp, &data, 1.0f, &swc, 1.0f, EXR_LINEORDER_INCREASING_Y,
                                      EXR_COMPRESSION_ZIP);
    if (rv != EXR_ERR_SUCCESS) goto fail;

    for (int l = 0; l < f->nlayers; l++)
        for (int k = 0; k < 3; k++) {
            char name[PM_LAYER_NAME_LEN + 4];
            exr_channel_name(f, l, k, name, sizeof name);
            rv = exr_add_channel(ctxt, part, name, half_float ? EXR_PIXEL_HALF : EXR_PIXEL_FLOAT,
                                 EXR_PERCEPTUALLY_LOGARITHMIC, 1, 1);
            if (rv != EXR_ERR_SUCCESS) goto fail;
        }

    /* Names over 31 characters need the file's long-name flag. */
    int need_long = 0;
    char order[PM_MAX_LAYERS * PM_LAYER_NAME_LEN + PM_MAX_LAYERS] = "";
    for (int l = 0; l < f->nlayers; l++) {
        if (l) strcat(order, ",");
        strcat(order, f->layer_names[l]);
        if (strlen(f->layer_names[l]) + 2 > 31) need_long = 1;
    }
    for (int i = 0; i < f->nmeta; i++)
        if (strlen(PM_EXR_META_PREFIX) + strlen(f->meta_keys[i]) > 31) need_long = 1;
    if (need_long) {
        rv = exr_set_longname_support(ctxt, 1);
        if (rv != EXR_ERR_SUCCESS) goto fail;
    }

    rv = exr_attr_set_string(ctxt, part, PM_EXR_LAYER_ORDER_ATTR, order);
    if (rv != EXR_ERR_SUCCESS) goto fail;
    for (int i = 0; i < f->nmeta; i++) {
        char key[sizeof PM_EXR_META_PREFIX + sizeof f->meta_keys[0]];
        snprintf(key, sizeof key, PM_EXR_META_PREFIX "%s", f->meta_keys[i]);
        if (strcmp(key, PM_EXR_LAYER_ORDER_ATTR) == 0) continue;
        rv = exr_attr_set_string(ctxt, part, key, f->meta_values[i]);
        if (rv != EXR_ERR_SUCCESS) goto fail;
    }
    return PM_OK;
fail:
    return pm_error_set(err, PM_ERR_INTERNAL, "output", "writing '%s': %s", path, exr_detail(rv));
}

pm_status pm_exr_write(const char *path, const pm_film *f, int half_float, pm_error *err)
{
    if (!path || !path[0]) return pm_error_set(err, PM_ERR_INVALID, "output", "no output path given");
    if (!f || f->nlayers < 1 || f->nlayers > PM_MAX_LAYERS || f->width <= 0 || f->height <= 0)
        return pm_error_set(err, PM_ERR_INVALID, "output", "writing '%s': the film is empty", path);
    for (int l = 0; l < f->nlayers; l++)
        if (!f->layers[l])
            return pm_error_set(err, PM_ERR_INVALID, "output", "writing '%s': film layer %d has no pixels", path, l);

    char tmp[4096];
    pm_status st = pm_atomic_tmp_name(tmp, sizeof tmp, path, NULL, "output", err);
    if (st != PM_OK) return st;

    exr_context_initializer_t init;
    exr_init_ctx(&init);
    exr_context_t ctxt = NULL;
    exr_result_t rv = exr_start_write(&ctxt, tmp, EXR_WRITE_FILE_DIRECTLY, &init);
    if (rv != EXR_ERR_SUCCESS) {
        if (ctxt) exr_finish(&ctxt);
        unlink(tmp);
        return pm_error_set(err, PM_ERR_IO, "output", "cannot create '%s': %s", tmp, exr_detail(rv));
    }

    st = exr_define_part(ctxt, f, half_float, path, err);
    if (st == PM_OK) {
        rv = exr_write_header(ctxt);
        if (rv != EXR_ERR_SUCCESS)
            st = pm_error_set(err, PM_ERR_IO, "output", "writing the header of '%s': %s", path, exr_detail(rv));
    }
    if (st == PM_OK) st = exr_write_pixels(ctxt, f, path, err);
    /* exr_finish writes the chunk offset table and closes the file. */
    rv = exr_finish(&ctxt);
    if (st == PM_OK && rv != EXR_ERR_SUCCESS)
        st = pm_error_set(err, PM_ERR_IO, "output", "finishing '%s': %s", path, exr_detail(rv));

    /* Flushed and renamed, so a crash never leaves a truncated file at PATH. */
    if (st != PM_OK) {
        unlink(tmp);
        return st;
    }
    return pm_atomic_commit(tmp, path, "output", err);
}
