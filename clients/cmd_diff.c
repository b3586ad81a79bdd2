/* cmd_diff.c — `photon diff A B`: compare an image with a reference (EXR or PNG, same size)
 * and print RMSE, relative MSE, PSNR, max abs error, the fraction of pixels over a per-pixel
 * tolerance and the NaN/Inf counts. Thresholds turn it into a CI check: exit 3 when one is
 * exceeded, and any NaN/Inf in either image also fails when a threshold is given. */
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "pm_image_io.h"
#include "pm_imgdiff.h"

static int usage(void)
{
    fprintf(stderr, "usage: photon diff A B [--layer NAME] [--max-rmse X] [--max-relmse X] [--max-pixel-fail F]\n"
                    "                   [--tolerance T] [--diff-png OUT.png] [--json]\n");
    return PM_EXIT_USAGE;
}

static int parse_num(const char *opt, const char *s, double *out)
{
    char *end;
    *out = strtod(s, &end);
    if (*s == '\0' || *end || !isfinite(*out) || *out < 0) {
        fprintf(stderr, "photon: %s: must be a non-negative number, got \"%s\"\n", opt, s);
        return -1;
    }
    return 0;
}

/* A JSON string literal of s (file names may hold quotes or backslashes). */
static void json_str(const char *key, const char *s)
{
    printf("  \"%s\": \"", key);
    for (const unsigned char *p = (const unsigned char *)s; *p; p++) {
        if (*p == '"' || *p == '\\') printf("\\%c", *p);
        else if (*p < 0x20) printf("\\u%04x", *p);
        else putchar(*p);
    }
    printf("\",\n");
}

static void json_num(const char *key, double v, int last)
{
    if (isfinite(v)) printf("  \"%s\": %.9g%s\n", key, v, last ? "" : ",");
    else printf("  \"%s\": %s%s\n", key, isnan(v) ? "null" : (v > 0 ? "1e999" : "-1e999"), last ? "" : ",");
}

int pm_cmd_diff(int argc, char **argv)
{
    static const struct option opts[] = {{"layer", required_argument, NULL, 'l'},
                                         {"max-rmse", required_argument, NULL, 'r'},
                                         {"max-relmse", required_argument, NULL, 'R'},
                                         {"max-pixel-fail", required_argument, NULL, 'f'},
                                         {"tolerance", required_argument, NULL, 't'},
                                         {"diff-png", required_argument, NULL, 'd'},
                                         {"json", no_argument, NULL, 'j'},
                                         {NULL, 0, NULL, 0}};
    const char *layer = "beauty", *diff_png = NULL;
    double max_rmse = -1, max_relmse = -1, max_fail = -1, tol = 0.05;
    int json = 0, c;
    optind = 1;
    while ((c = getopt_long(argc, argv, "", opts, NULL)) != -1) {
        double v;
        switch (c) {
        case 'l': layer = optarg; break;
        case 'r': if (parse_num("--max-rmse", optarg, &v)) return PM_EXIT_USAGE; max_rmse = v; break;
        case 'R': if (parse_num("--max-relmse", optarg, &v)) return PM_EXIT_USAGE; max_relmse = v; break;
        case 'f':
            if (parse_num("--max-pixel-fail", optarg, &v) || v > 1) {
                fprintf(stderr, "photon: --max-pixel-fail: a fraction in [0, 1]\n");
                return PM_EXIT_USAGE;
            }
            max_fail = v;
            break;
        case 't': if (parse_num("--tolerance", optarg, &v)) return PM_EXIT_USAGE; tol = v; break;
        case 'd': diff_png = optarg; break;
        case 'j': json = 1; break;
        default: return usage();
        }
    }
    if (optind != argc - 2) return usage();
    const char *pa = argv[optind], *pb = argv[optind + 1];
    pm_film a, b;
    memset(&a, 0, sizeof a);
    memset(&b, 0, sizeof b);
    pm_error err;
    pm_error_clear(&err);
    int rc = PM_EXIT_OK;
    pm_status st = pm_image_read(pa, &a, &err);
    if (st == PM_OK) st = pm_image_read(pb, &b, &err);
    if (st != PM_OK) {
        pm_cli_print_error(&err);
        rc = PM_EXIT_USAGE;
        goto out;
    }
    int la = pm_film_layer(&a, layer), lb = pm_film_layer(&b, layer);
    if (la < 0 || lb < 0) {
        fprintf(stderr, "photon: --layer: no layer \"%s\" in %s\n", layer, la < 0 ? pa : pb);
        rc = PM_EXIT_USAGE;
        goto out;
    }
    pm_imgdiff_result r;
    st = pm_imgdiff_compare(&a, la, &b, lb, tol, &r, &err);
    if (st != PM_OK) {
        pm_cli_print_error(&err);
        rc = PM_EXIT_USAGE;
        goto out;
    }
    if (diff_png && (st = pm_imgdiff_write_map(diff_png, &a, la, &b, lb, 0.0, &err)) != PM_OK) {
        pm_cli_print_error(&err);
        rc = PM_EXIT_FAILED;
        goto out;
    }
    bool thresholds = max_rmse >= 0 || max_relmse >= 0 || max_fail >= 0;
    const char *why = NULL;
    if (thresholds && r.nonfinite_a > 0) why = "the tested image has NaN/Inf pixels";
    /* NaN/Inf pixels are left out of the sums, so a broken reference would hide them */
    else if (thresholds && r.nonfinite_b > 0) why = "the reference image has NaN/Inf pixels";
    else if (thresholds && r.valid_pixels == 0) why = "no pixel could be compared";
    else if (max_rmse >= 0 && !(r.rmse <= max_rmse)) why = "RMSE above --max-rmse";
    else if (max_relmse >= 0 && !(r.rel_mse <= max_relmse)) why = "relative MSE above --max-relmse";
    else if (max_fail >= 0 && !(r.frac_over_tolerance <= max_fail)) why = "pixel failure fraction above --max-pixel-fail";
    if (why) rc = PM_EXIT_REGRESSION;
    if (json) {
        printf("{\n");
        json_str("a", pa);
        json_str("b", pb);
        json_str("layer", layer);
        printf("  \"width\": %d,\n  \"height\": %d,\n", r.width, r.height);
        json_num("rmse", r.rmse, 0);
        json_num("rel_mse", r.rel_mse, 0);
        json_num("psnr", r.psnr, 0);
        json_num("max_abs_err", r.max_abs_err, 0);
        json_num("tolerance", r.tolerance, 0);
        json_num("frac_over_tolerance", r.frac_over_tolerance, 0);
        printf("  \"nan_a\": %lld,\n  \"nan_b\": %lld,\n  \"pass\": %s\n}\n", r.nonfinite_a, r.nonfinite_b, why ? "false" : "true");
    } else {
        char buf[512];
        printf("%s\n", pm_imgdiff_format(&r, buf, sizeof buf));
        if (why) printf("FAIL: %s\n", why);
    }
out:
    pm_film_free(&a);
    pm_film_free(&b);
    return rc;
}
