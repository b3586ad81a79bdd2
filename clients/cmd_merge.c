/* cmd_merge.c — `photon merge -o FULL.exr TILE.exr...`: assembles farm tiles (EXR crops: data
 * window = the tile's region, display window = the full image, as `photon render --split` and
 * region jobs write them) into one full image. Checks before writing anything: every tile has
 * the same display window, the same layers in the same order and the same photond:integrator,
 * photond:seed and photond:photon_key metadata; the tiles do not overlap and together cover
 * every pixel. Because pixel streams are keyed by the full-image pixel index and photon maps are
 * the same on every node, the merge is bit-identical to a whole render with the same settings.
 * Owns nothing beyond the films it reads. */
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "pm_image_io.h"

/* Metadata that must agree between tiles (a seam would follow otherwise). */
static const char *const must_match[] = {"integrator", "seed", "photon_key", NULL};
/* Per-tile metadata that says nothing about the whole image: not carried over. */
static const char *const per_tile[] = {"view_key", "render_seconds", "total_seconds", "nan_samples",
                                       "mean_spp", "estimated_error", NULL};

static int usage(void)
{
    fprintf(stderr, "usage: photon merge -o FULL.exr TILE.exr... [--half] [--quiet]\n"
                    "  assemble region/split renders of one frame into the full image; the tiles must\n"
                    "  cover the image exactly once and agree on size, layers, integrator and seed\n");
    return PM_EXIT_USAGE;
}

static bool in_list(const char *const *list, const char *key)
{
    for (; *list; list++)
        if (strcmp(*list, key) == 0) return true;
    return false;
}

/* The rules every tile must meet against the first one. */
static pm_status check_tile(const pm_film *t, const char *tp, const pm_film *ref, const char *rp, pm_error *err)
{
    if (t->full_width != ref->full_width || t->full_height != ref->full_height)
        return pm_error_set(err, PM_ERR_INVALID, "", "merge: %s: display window %dx%d differs from %s's %dx%d", tp,
                            t->full_width, t->full_height, rp, ref->full_width, ref->full_height);
    bool same = t->nlayers == ref->nlayers;
    for (int l = 0; same && l < t->nlayers; l++) same = strcmp(t->layer_names[l], ref->layer_names[l]) == 0;
    if (!same) {
        char a[PM_MAX_LAYERS * PM_LAYER_NAME_LEN + 16] = "", b[sizeof a] = "";
        for (int l = 0; l < t->nlayers; l++) strcat(strcat(a, l ? "," : ""), t->layer_names[l]);
        for (int l = 0; l < ref->nlayers; l++) strcat(strcat(b, l ? "," : ""), ref->layer_names[l]);
        return pm_error_set(err, PM_ERR_INVALID, "", "merge: %s: layers (%s) differ from %s's (%s)", tp, a, rp, b);
    }
    for (int i = 0; must_match[i]; i++) {
        const char *va = pm_film_get_meta(t, must_match[i]), *vb = pm_film_get_meta(ref, must_match[i]);
        if (!va && !vb) continue;
        if (!va || !vb || strcmp(va, vb) != 0)
            return pm_error_set(err, PM_ERR_INVALID, "", "merge: %s: photond:%s \"%.80s\" differs from %s's \"%.80s\"", tp,
                                must_match[i], va ? va : "(none)", rp, vb ? vb : "(none)");
    }
    return PM_OK;
}

/* No two data windows overlap, and their areas add up to the whole image (so no gaps). */
static pm_status check_cover(pm_film *const *t, char *const *paths, int n, pm_error *err)
{
    int W = t[0]->full_width, H = t[0]->full_height;
    long long area = 0;
    for (int i = 0; i < n; i++) {
        area += (long long)t[i]->width * t[i]->height;
        for (int j = 0; j < i; j++) {
            int x0 = t[i]->x0 > t[j]->x0 ? t[i]->x0 : t[j]->x0, y0 = t[i]->y0 > t[j]->y0 ? t[i]->y0 : t[j]->y0;
            int x1i = t[i]->x0 + t[i]->width, x1j = t[j]->x0 + t[j]->width;
            int y1i = t[i]->y0 + t[i]->height, y1j = t[j]->y0 + t[j]->height;
            int x1 = x1i < x1j ? x1i : x1j, y1 = y1i < y1j ? y1i : y1j;
            if (x0 < x1 && y0 < y1)
                return pm_error_set(err, PM_ERR_INVALID, "",
                                    "merge: %s and %s overlap: both cover pixels [%d,%d) x [%d,%d) (%lld pixels)",
                                    paths[j], paths[i], x0, x1, y0, y1, (long long)(x1 - x0) * (y1 - y0));
        }
    }
    if (area == (long long)W * H) return PM_OK;
    /* A gap: find its first row and the bounding box of the uncovered pixels. */
    unsigned char *cov = calloc((size_t)W * H, 1);
    if (!cov) return pm_error_set(err, PM_ERR_NOMEM, "", "merge: out of memory for the coverage map");
    for (int i = 0; i < n; i++)
        for (int y = t[i]->y0; y < t[i]->y0 + t[i]->height; y++) memset(cov + (size_t)y * W + t[i]->x0, 1, (size_t)t[i]->width);
    int bx0 = W, by0 = H, bx1 = -1, by1 = -1;
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++)
            if (!cov[(size_t)y * W + x]) {
                bx0 = x < bx0 ? x : bx0, bx1 = x > bx1 ? x : bx1;
                by0 = y < by0 ? y : by0, by1 = y > by1 ? y : by1;
            }
    free(cov);
    return pm_error_set(err, PM_ERR_INVALID, "",
                        "merge: the tiles leave %lld of the %dx%d pixels uncovered (within [%d,%d) x [%d,%d)); "
                        "a tile is missing",
                        (long long)W * H - area, W, H, bx0, bx1 + 1, by0, by1 + 1);
}

/* The full film: pixels copied row by row, metadata that all tiles share, plus the sums. */
static pm_status assemble(pm_film *const *t, int n, pm_film *out, pm_error *err)
{
    const pm_film *r = t[0];
    const char *names[PM_MAX_LAYERS];
    for (int l = 0; l < r->nlayers; l++) names[l] = r->layer_names[l];
    pm_status st = pm_film_init(out, r->full_width, r->full_height, 0, 0, r->full_width, r->full_height, names, r->nlayers, err);
    if (st != PM_OK) return st;
    unsigned long long nan = 0;
    for (int i = 0; i < n; i++) {
        const pm_film *f = t[i];
        for (int l = 0; l < f->nlayers; l++)
            for (int y = 0; y < f->height; y++)
                memcpy(out->layers[l] + ((size_t)(f->y0 + y) * out->width + f->x0) * 3, f->layers[l] + (size_t)y * f->width * 3,
                       (size_t)f->width * 3 * sizeof(float));
        const char *v = pm_film_get_meta(f, "nan_samples");
        if (v) nan += strtoull(v, NULL, 10);
    }
    for (int k = 0; k < r->nmeta; k++) {
        const char *key = r->meta_keys[k], *val = r->meta_values[k];
        if (in_list(per_tile, key) || strcmp(key, "merged_tiles") == 0) continue;
        bool all = true;
        for (int i = 1; i < n && all; i++) {
            const char *v = pm_film_get_meta(t[i], key);
            all = v && strcmp(v, val) == 0;
        }
        if (all) pm_film_set_meta(out, key, "%s", val);
    }
    pm_film_set_meta(out, "nan_samples", "%llu", nan);
    pm_film_set_meta(out, "merged_tiles", "%d", n);
    return PM_OK;
}

int pm_cmd_merge(int argc, char **argv)
{
    static const struct option opts[] = {{"output", required_argument, NULL, 'o'},
                                         {"half", no_argument, NULL, 'h'},
                                         {"quiet", no_argument, NULL, 'q'},
                                         {NULL, 0, NULL, 0}};
    const char *out_path = NULL;
    int half = 0, quiet = 0, c;
    optind = 1;
    while ((c = getopt_long(argc, argv, "o:q", opts, NULL)) != -1) {
        switch (c) {
        case 'o': out_path = optarg; break;
        case 'h': half = 1; break;
        case 'q': quiet = 1; break;
        default: return usage();
        }
    }
    int n = argc - optind;
    if (!out_path || n < 1) return usage();
    char **paths = argv + optind;
    pm_film **tiles = calloc((size_t)n, sizeof *tiles);
    pm_film *store = calloc((size_t)n, sizeof *store);
    pm_film full;
    memset(&full, 0, sizeof full);
    pm_error err;
    pm_error_clear(&err);
    pm_status st = PM_OK;
    int nread = 0;
    if (!tiles || !store) {
        st = pm_error_set(&err, PM_ERR_NOMEM, "", "merge: out of memory");
        goto out;
    }
    for (; nread < n; nread++) {
        tiles[nread] = &store[nread];
        if ((st = pm_exr_read(paths[nread], tiles[nread], &err)) != PM_OK) goto out;
        if (nread > 0 && (st = check_tile(tiles[nread], paths[nread], tiles[0], paths[0], &err)) != PM_OK) {
            nread++;
            goto out;
        }
    }
    if ((st = check_cover(tiles, paths, n, &err)) != PM_OK) goto out;
    if ((st = assemble(tiles, n, &full, &err)) != PM_OK) goto out;
    if ((st = pm_exr_write(out_path, &full, half, &err)) != PM_OK) goto out;
    if (!quiet)
        printf("merged %d tile%s into %s (%dx%d, %d layer%s)\n", n, n == 1 ? "" : "s", out_path, full.width, full.height,
               full.nlayers, full.nlayers == 1 ? "" : "s");
out:
    if (st != PM_OK) pm_cli_print_error(&err);
    for (int i = 0; i < nread; i++) pm_film_free(tiles[i]);
    pm_film_free(&full);
    free(tiles);
    free(store);
    return st == PM_OK ? PM_EXIT_OK : pm_cli_exit_code(st);
}
