/* cmd_merge.c — `photon merge -o FULL.exr TILE.exr...`: assembles farm tiles (EXR crops: data
 * window = the tile's region, display window = the full image, as `photon render --split` and
 * region jobs write them) into one full image. Checks before writing anything: every tile has
 * the same display window, the same layers in the same order and the same photond:integrator,
 * photond:seed and photond:photon_key metadata; the tiles do not overlap and together cover
 * every pixel. Because pixel streams are keyed by the full-image pixel index and photon maps are
 * the same on every node, the merge is bit-identical to a whole render with the same settings.
 * Reads the tiles one at a time (the first one's rules and metadata kept): it holds the full
 * image, two tiles and every tile's window. */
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

/* A tile's data window (all the merge keeps of a tile once its pixels are copied). */
typedef struct {
    int x0, y0, w, h;
} tile_win;

static tile_win win_of(const pm_film *f) { return (tile_win){f->x0, f->y0, f->width, f->height}; }

/* Tile i's window overlaps none of the tiles before it. */
static pm_status check_overlap(const tile_win *t, char *const *paths, int i, pm_error *err)
{
    for (int j = 0; j < i; j++) {
        int x0 = t[i].x0 > t[j].x0 ? t[i].x0 : t[j].x0, y0 = t[i].y0 > t[j].y0 ? t[i].y0 : t[j].y0;
        int x1i = t[i].x0 + t[i].w, x1j = t[j].x0 + t[j].w;
        int y1i = t[i].y0 + t[i].h, y1j = t[j].y0 + t[j].h;
        int x1 = x1i < x1j ? x1i : x1j, y1 = y1i < y1j ? y1i : y1j;
        if (x0 < x1 && y0 < y1)
            return pm_error_set(err, PM_ERR_INVALID, "", "merge: %s and %s overlap: both cover pixels [%d,%d) x [%d,%d) (%lld pixels)",
                                paths[j], paths[i], x0, x1, y0, y1, (long long)(x1 - x0) * (y1 - y0));
    }
    return PM_OK;
}

/* Non-overlapping windows whose areas add up to the whole W x H image leave no gap. */
static pm_status check_cover(const tile_win *t, int n, int W, int H, pm_error *err)
{
    long long area = 0;
    for (int i = 0; i < n; i++) area += (long long)t[i].w * t[i].h;
    if (area == (long long)W * H) return PM_OK;
    /* A gap: find its first row and the bounding box of the uncovered pixels. */
    unsigned char *cov = calloc((size_t)W * H, 1);
    if (!cov) return pm_error_set(err, PM_ERR_NOMEM, "", "merge: out of memory for the coverage map");
    for (int i = 0; i < n; i++)
        for (int y = t[i].y0; y < t[i].y0 + t[i].h; y++) memset(cov + (size_t)y * W + t[i].x0, 1, (size_t)t[i].w);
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

/* Tile f's pixels into the full film, row by row. */
static void copy_pixels(const pm_film *f, pm_film *out)
{
    for (int l = 0; l < f->nlayers; l++)
        for (int y = 0; y < f->height; y++)
            memcpy(out->layers[l] + ((size_t)(f->y0 + y) * out->width + f->x0) * 3, f->layers[l] + (size_t)y * f->width * 3,
                   (size_t)f->width * 3 * sizeof(float));
}

/* The metadata of the first tile r that every tile shares (agree[k]: tile r's key k had the
 * same value in every tile), plus the sums. */
static void merged_meta(const pm_film *r, const bool *agree, unsigned long long nan, int n, pm_film *out)
{
    for (int k = 0; k < r->nmeta; k++) {
        const char *key = r->meta_keys[k];
        if (in_list(per_tile, key) || strcmp(key, "merged_tiles") == 0 || !agree[k]) continue;
        pm_film_set_meta(out, key, "%s", r->meta_values[k]);
    }
    pm_film_set_meta(out, "nan_samples", "%llu", nan);
    pm_film_set_meta(out, "merged_tiles", "%d", n);
}

static unsigned long long nan_of(const pm_film *f)
{
    const char *v = pm_film_get_meta(f, "nan_samples");
    return v ? strtoull(v, NULL, 10) : 0;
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
    /* One tile at a time: the first (ref, the rules and the metadata) and the one being copied
     * stay, of the others only their windows; so the merge holds the full image and two tiles,
     * not every tile (a film carries PM_META_VALUE_BYTES per metadata value, 130 KB: 4096 bands
     * of a 4096 x 4096 frame held 550 MB of it besides their 1 GB of pixels). */
    tile_win *wins = calloc((size_t)n, sizeof *wins);
    pm_film ref, tile, full;
    memset(&ref, 0, sizeof ref);
    memset(&tile, 0, sizeof tile);
    memset(&full, 0, sizeof full);
    bool agree[sizeof ref.meta_keys / sizeof ref.meta_keys[0]];
    unsigned long long nan = 0;
    pm_error err;
    pm_error_clear(&err);
    pm_status st = PM_OK;
    if (!wins) {
        st = pm_error_set(&err, PM_ERR_NOMEM, "", "merge: out of memory");
        goto out;
    }
    if ((st = pm_exr_read(paths[0], &ref, &err)) != PM_OK) goto out;
    const char *names[PM_MAX_LAYERS];
    for (int l = 0; l < ref.nlayers; l++) names[l] = ref.layer_names[l];
    if ((st = pm_film_init(&full, ref.full_width, ref.full_height, 0, 0, ref.full_width, ref.full_height, names, ref.nlayers,
                           &err)) != PM_OK)
        goto out;
    copy_pixels(&ref, &full);
    for (int l = 0; l < ref.nlayers; l++) { /* its pixels are in full now; its metadata stays */
        free(ref.layers[l]);
        ref.layers[l] = NULL;
    }
    wins[0] = win_of(&ref);
    nan = nan_of(&ref);
    for (int k = 0; k < ref.nmeta; k++) agree[k] = true;
    for (int i = 1; i < n; i++) {
        if ((st = pm_exr_read(paths[i], &tile, &err)) != PM_OK) goto out;
        if ((st = check_tile(&tile, paths[i], &ref, paths[0], &err)) != PM_OK) goto out;
        wins[i] = win_of(&tile);
        if ((st = check_overlap(wins, paths, i, &err)) != PM_OK) goto out;
        copy_pixels(&tile, &full);
        nan += nan_of(&tile);
        for (int k = 0; k < ref.nmeta; k++) {
            const char *v = pm_film_get_meta(&tile, ref.meta_keys[k]);
            agree[k] = agree[k] && v && strcmp(v, ref.meta_values[k]) == 0;
        }
        pm_film_free(&tile);
    }
    if ((st = check_cover(wins, n, ref.full_width, ref.full_height, &err)) != PM_OK) goto out;
    merged_meta(&ref, agree, nan, n, &full);
    if ((st = pm_exr_write(out_path, &full, half, &err)) != PM_OK) goto out;
    if (!quiet)
        printf("merged %d tile%s into %s (%dx%d, %d layer%s)\n", n, n == 1 ? "" : "s", out_path, full.width, full.height,
               full.nlayers, full.nlayers == 1 ? "" : "s");
out:
    if (st != PM_OK) pm_cli_print_error(&err);
    pm_film_free(&ref);
    pm_film_free(&tile);
    pm_film_free(&full);
    free(wins);
    return st == PM_OK ? PM_EXIT_OK : pm_cli_exit_code(st);
}
