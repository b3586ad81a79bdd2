/* exr_read.c — reading OpenEXR files (pm_exr_read) through the Core C API: any scanline
 * channel layout back into a film ("R,G,B" -> "beauty", "X.R,X.G,X.B" -> "X", a lone "Y"
 * replicated), windows kept, string attributes back into metadata; of a multi-part file the
 * first part; tiled and deep files are refused (pm_image_read sends tiled ones to
 * OpenImageIO). Owns no state beyond one call. */
#include <errno.h>
#include <fcntl.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "exr_internal.h"
#include "pm_limits.h"

/* ------------------------------------------------------------------------------------------ */
/* Reading                                                                                     */

/* Where a file channel goes: film layer and component (0-2), or 3 for a luminance "Y". */
typedef struct {
    int layer; /* -1: not used */
    int comp;
} exr_chan_map;

typedef struct {
    char name[PM_LAYER_NAME_LEN];
    int has[4]; /* R, G, B, Y present */
} exr_layer_found;

/* Split "diffuse.R" into layer "diffuse" and component 0; "R" into "" and 0. Returns the
 * component (0-2 for R/G/B, 3 for Y) or -1 for channels we do not read (A, Z, ...). */
static int exr_split_channel(const char *name, char *layer, size_t n)
{
    const char *dot = strrchr(name, '.');
    const char *suffix = dot ? dot + 1 : name;
    size_t plen = dot ? (size_t)(dot - name) : 0;
    if (plen >= n) return -2; /* layer name too long for the film */
    memcpy(layer, name, plen);
    layer[plen] = '\0';
    if (suffix[0] && !suffix[1]) switch (suffix[0]) {
        case 'R': case 'r': return 0;
        case 'G': case 'g': return 1;
        case 'B': case 'b': return 2;
        case 'Y': case 'y': return 3;
        default: break;
        }
    return -1;
}

/* Order the found layers: "beauty" (the unprefixed channels) first, then the order recorded
 * by pm_exr_write if present, then the rest in file (alphabetical) order. */
static void exr_order_layers(exr_layer_found *found, int nfound, const char *order)
{
    exr_layer_found sorted[PM_MAX_LAYERS * 4];
    int used[PM_MAX_LAYERS * 4] = {0};
    int n = 0;
    for (int i = 0; i < nfound; i++)
        if (!found[i].name[0]) {
            sorted[n++] = found[i];
            used[i] = 1;
        }
    if (order) {
        const char *p = order;
        while (*p) {
            const char *e = strchr(p, ',');
            size_t len = e ? (size_t)(e - p) : strlen(p);
            for (int i = 0; i < nfound; i++)
                if (!used[i] && strlen(found[i].name) == len && strncmp(found[i].name, p, len) == 0) {
                    sorted[n++] = found[i];
                    used[i] = 1;
                }
            p += len;
            if (*p == ',') p++;
        }
    }
    for (int i = 0; i < nfound; i++)
        if (!used[i]) sorted[n++] = found[i];
    memcpy(found, sorted, (size_t)nfound * sizeof found[0]);
}

typedef struct {
    pm_film *f;
    int file_y0;
    const exr_chan_map *map;
    int nch;
    const char *path;
    pm_error *err;
    pm_status st;
    exr_decode_pipeline_t dec;
    bool have_dec;
} exr_reader;

/* One chunk decoded into the film rows it covers. */
static exr_result_t read_chunk(exr_context_t ctxt, const exr_chunk_info_t *cinfo, bool first, void *ctx)
{
    exr_reader *r = ctx;
    pm_film *f = r->f;
    exr_result_t rv = r->have_dec ? exr_decoding_update(ctxt, 0, cinfo, &r->dec) : exr_decoding_initialize(ctxt, 0, cinfo, &r->dec);
    if (rv != EXR_ERR_SUCCESS) return rv;
    r->have_dec = true;
    int first_row = cinfo->start_y - r->file_y0;
    if (first_row < 0 || first_row + cinfo->height > f->height || r->dec.channel_count != r->nch) {
        r->st = pm_error_set(r->err, PM_ERR_INVALID, "input", "reading '%s': chunk at line %d lies outside the data window",
                             r->path, cinfo->start_y);
        return EXR_ERR_UNKNOWN;
    }
    for (int c = 0; c < r->dec.channel_count; c++) {
        exr_coding_channel_info_t *ch = &r->dec.channels[c];
        const exr_chan_map *m = &r->map[c];
        /* Y lands in R, replicated later */
        ch->decode_to_ptr = m->layer < 0 ? NULL : exr_film_channel(ch, f, m->layer, m->comp == 3 ? 0 : m->comp, first_row);
    }
    rv = exr_decoding_choose_default_routines(ctxt, 0, &r->dec);
    if (rv == EXR_ERR_SUCCESS) rv = exr_decoding_run(ctxt, 0, &r->dec);
    return rv;
}

/* Decode every scanline chunk into the film; file_y0 is the data window's first line in the
 * file's own coordinates. */
static pm_status exr_read_pixels(exr_context_t ctxt, pm_film *f, int file_y0, const exr_chan_map *map, int nch,
                                 const char *path, pm_error *err)
{
    exr_reader r = {f, file_y0, map, nch, path, err, PM_OK, EXR_DECODE_PIPELINE_INITIALIZER, false};
    exr_result_t rv = exr_walk_chunks(ctxt, false, file_y0, f->height, read_chunk, &r);
    if (r.st == PM_OK && rv != EXR_ERR_SUCCESS)
        r.st = pm_error_set(err, PM_ERR_INVALID, "input", "reading '%s': truncated or corrupt pixel data (%s)", path,
                            exr_detail(rv));
    if (r.have_dec) exr_decoding_destroy(ctxt, &r.dec);
    return r.st;
}

static void exr_read_meta(exr_context_t ctxt, pm_film *f)
{
    int32_t count = 0;
    if (exr_get_attribute_count(ctxt, 0, &count) != EXR_ERR_SUCCESS) return;
    for (int32_t i = 0; i < count; i++) {
        const exr_attribute_t *a = NULL;
        if (exr_get_attribute_by_index(ctxt, 0, EXR_ATTR_LIST_FILE_ORDER, i, &a) != EXR_ERR_SUCCESS || !a) continue;
        if (a->type != EXR_ATTR_STRING || !a->string || !a->name) continue;
        /* "type" and "name" are the format's own (multi-part, deep, long names), not metadata. */
        if (strcmp(a->name, PM_EXR_LAYER_ORDER_ATTR) == 0 || strcmp(a->name, "type") == 0 ||
            strcmp(a->name, "name") == 0)
            continue;
        const char *key = a->name;
        size_t plen = strlen(PM_EXR_META_PREFIX);
        if (strncmp(key, PM_EXR_META_PREFIX, plen) == 0 && key[plen]) key += plen;
        int len = a->string->length > 0 ? a->string->length : 0;
        pm_film_set_meta(f, key, "%.*s", len, a->string->str ? a->string->str : "");
    }
}

pm_status pm_exr_read(const char *path, pm_film *f, pm_error *err)
{
    if (f) memset(f, 0, sizeof *f);
    if (!path || !path[0]) return pm_error_set(err, PM_ERR_INVALID, "input", "no input path given");
    if (!f) return pm_error_set(err, PM_ERR_INVALID, "input", "reading '%s': no film to read into", path);

    /* Tell "cannot open" (an I/O problem) apart from "not an EXR" before the library runs. */
    int fd = open(path, O_RDONLY);
    if (fd < 0) return pm_error_set(err, PM_ERR_IO, "input", "cannot open '%s': %s", path, strerror(errno));
    unsigned char magic[4] = {0};
    ssize_t got = read(fd, magic, sizeof magic);
    close(fd);
    if (got != 4 || magic[0] != 0x76 || magic[1] != 0x2f || magic[2] != 0x31 || magic[3] != 0x01)
        return pm_error_set(err, PM_ERR_INVALID, "input", "'%s' is not an OpenEXR file", path);

    exr_context_initializer_t init;
    exr_init_ctx(&init);
    exr_context_t ctxt = NULL;
    exr_result_t rv = exr_start_read(&ctxt, path, &init);
    if (rv != EXR_ERR_SUCCESS) {
        pm_status code = (rv == EXR_ERR_FILE_ACCESS || rv == EXR_ERR_READ_IO) ? PM_ERR_IO : PM_ERR_INVALID;
        if (code == PM_ERR_IO) pm_error_set(err, code, "input", "cannot read '%s': %s", path, exr_detail(rv));
        else pm_error_set(err, code, "input", "'%s' is not a readable OpenEXR file (truncated or corrupt header: %s)", path,
                          exr_detail(rv));
        if (ctxt) exr_finish(&ctxt);
        return code;
    }

    pm_status st = PM_OK;
    exr_chan_map *map = NULL;
    exr_storage_t storage;
    exr_attr_box2i_t dw, disp;
    const exr_attr_chlist_t *chl = NULL;
    if (exr_get_storage(ctxt, 0, &storage) != EXR_ERR_SUCCESS || exr_get_data_window(ctxt, 0, &dw) != EXR_ERR_SUCCESS ||
        exr_get_display_window(ctxt, 0, &disp) != EXR_ERR_SUCCESS || exr_get_channels(ctxt, 0, &chl) != EXR_ERR_SUCCESS ||
        !chl) {
        st = pm_error_set(err, PM_ERR_INVALID, "input", "'%s': incomplete EXR header%s%s", path,
                          exr_last_msg[0] ? ": " : "", exr_last_msg);
        goto out;
    }
    if (storage != EXR_STORAGE_SCANLINE) {
        st = pm_error_set(err, PM_ERR_INVALID, "input", "'%s': only scanline EXR images are read here (this one is %s)",
                          path, storage == EXR_STORAGE_TILED ? "tiled" : "deep");
        goto out;
    }

    /* Find the layers. Channels of layers beyond the film's limit (or with names too long for
     * it) are dropped and their count recorded in the metadata, never silently. */
    exr_layer_found found[PM_MAX_LAYERS * 4];
    int nfound = 0, dropped = 0;
    map = calloc((size_t)(chl->num_channels > 0 ? chl->num_channels : 1), sizeof *map);
    if (!map) {
        st = pm_error_set(err, PM_ERR_NOMEM, "input", "reading '%s': out of memory", path);
        goto out;
    }
    for (int c = 0; c < chl->num_channels; c++) {
        const exr_attr_chlist_entry_t *e = &chl->entries[c];
        char lname[PM_LAYER_NAME_LEN];
        map[c].layer = -1;
        int comp = exr_split_channel(e->name.str, lname, sizeof lname);
        if (comp < 0) continue;
        if (e->x_sampling != 1 || e->y_sampling != 1) {
            st = pm_error_set(err, PM_ERR_INVALID, "input", "'%s': channel '%s' is subsampled, which is not supported",
                              path, e->name.str);
            goto out;
        }
        int li = -1;
        for (int i = 0; i < nfound; i++)
            if (strcmp(found[i].name, lname) == 0) li = i;
        if (li < 0) {
            if (nfound == (int)(sizeof found / sizeof found[0])) continue;
            li = nfound++;
            memset(&found[li], 0, sizeof found[li]);
            snprintf(found[li].name, sizeof found[li].name, "%s", lname);
        }
        found[li].has[comp] = 1;
    }
    if (nfound == 0) {
        st = pm_error_set(err, PM_ERR_INVALID, "input", "'%s' has no R, G, B or Y channels", path);
        goto out;
    }
    const char *order = NULL;
    int32_t olen = 0;
    if (exr_attr_get_string(ctxt, 0, PM_EXR_LAYER_ORDER_ATTR, &olen, &order) != EXR_ERR_SUCCESS) order = NULL;
    exr_order_layers(found, nfound, order);
    if (nfound > PM_MAX_LAYERS) nfound = PM_MAX_LAYERS;

    /* Map each channel to its film layer. A layer with R/G/B ignores its Y; one with only Y
     * reads it into R and replicates it. */
    for (int c = 0; c < chl->num_channels; c++) {
        char lname[PM_LAYER_NAME_LEN];
        int comp = exr_split_channel(chl->entries[c].name.str, lname, sizeof lname);
        map[c].layer = -1;
        if (comp == -2) dropped++;
        if (comp < 0) continue;
        int placed = 0;
        for (int i = 0; i < nfound && !placed; i++)
            if (strcmp(found[i].name, lname) == 0) {
                placed = 1;
                int rgb = found[i].has[0] || found[i].has[1] || found[i].has[2];
                if (comp == 3 && rgb) break;
                map[c].layer = i;
                map[c].comp = comp;
            }
        if (!placed) dropped++;
    }

    long long dw_w = (long long)dw.max.x - dw.min.x + 1, dw_h = (long long)dw.max.y - dw.min.y + 1;
    long long full_w = (long long)disp.max.x - disp.min.x + 1, full_h = (long long)disp.max.y - disp.min.y + 1;
    long long x0 = (long long)dw.min.x - disp.min.x, y0 = (long long)dw.min.y - disp.min.y;
    if (dw_w <= 0 || dw_h <= 0 || dw_w > PM_MAX_IMAGE_SIDE || dw_h > PM_MAX_IMAGE_SIDE) {
        st = pm_error_set(err, dw_w <= 0 || dw_h <= 0 ? PM_ERR_INVALID : PM_ERR_TOO_LARGE, "input",
                          "'%s': data window %lldx%lld is empty or too large", path, dw_w, dw_h);
        goto out;
    }
    /* A data window reaching outside the display window (overscan) has no place in a film
     * region: read it as a full image of its own. */
    if (x0 < 0 || y0 < 0 || x0 + dw_w > full_w || y0 + dw_h > full_h || full_w > PM_MAX_IMAGE_SIDE ||
        full_h > PM_MAX_IMAGE_SIDE) {
        full_w = dw_w;
        full_h = dw_h;
        x0 = y0 = 0;
    }

    const char *names[PM_MAX_LAYERS];
    char beauty[] = "beauty";
    for (int i = 0; i < nfound; i++) names[i] = found[i].name[0] ? found[i].name : beauty;
    st = pm_film_init(f, (int)full_w, (int)full_h, (int)x0, (int)y0, (int)dw_w, (int)dw_h, names, nfound, err);
    if (st != PM_OK) {
        if (err) {
            char why[sizeof err->message], field[sizeof err->field];
            memcpy(why, err->message, sizeof why);
            memcpy(field, err->field, sizeof field);
            pm_error_set(err, err->code, field, "reading '%.150s': %.200s", path, why);
        }
        goto out;
    }

    st = exr_read_pixels(ctxt, f, dw.min.y, map, chl->num_channels, path, err);
    if (st != PM_OK) {
        pm_film_free(f);
        goto out;
    }
    for (int i = 0; i < nfound; i++)
        if (!(found[i].has[0] || found[i].has[1] || found[i].has[2]) && found[i].has[3]) {
            float *px = f->layers[i];
            for (size_t p = 0, n = (size_t)f->width * f->height; p < n; p++) px[3 * p + 1] = px[3 * p + 2] = px[3 * p];
        }
    exr_read_meta(ctxt, f);
    if (dropped) pm_film_set_meta(f, "dropped_channels", "%d", dropped);

out:
    free(map);
    exr_finish(&ctxt);
    return st;
}
