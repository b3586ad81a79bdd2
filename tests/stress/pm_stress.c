/* pm_stress.c — the numerical-stability probe behind tests/stress/numeric.py. Renders one scene
 * file in-process through the same path as `photon render` (proto validation, pm_scene_build,
 * pm_render_run) once per integrator, then checks every pixel of every layer for NaN/Inf and
 * negative values and prints one JSON line per integrator with the render's own counters
 * (nan_samples, negative_samples), the pixel checks, mean and max, wall time, photon counts and
 * skipped (degenerate) primitives. A scene that fails validation prints one "rejected" line.
 *
 *   pm_stress SCENE.json [--set k=v]... [--integrators path,direct,photonmap] [--out PREFIX]
 *   pm_stress --compare A.exr B.exr      (prints rmse, rel_mse, max_abs_err as JSON)
 *
 * Exit status 0 when it could run (whatever the numbers), 2 on usage errors. */
#include <libgen.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "pm_image_io.h"
#include "pm_imgdiff.h"
#include "pm_proto.h"

enum { MAX_SETS = 64, MAX_INTS = 8 };

static void json_str(const char *s)
{
    putchar('"');
    for (; *s; s++) {
        unsigned char c = (unsigned char)*s;
        if (c == '"' || c == '\\') printf("\\%c", c);
        else if (c < 0x20) printf("\\u%04x", c);
        else putchar(c);
    }
    putchar('"');
}

static void print_error_line(const char *integrator, const char *status, const pm_error *e)
{
    printf("{\"integrator\":");
    json_str(integrator);
    printf(",\"status\":\"%s\",\"code\":\"%s\",\"field\":", status, pm_status_name(e->code));
    json_str(e->field);
    printf(",\"message\":");
    json_str(e->message);
    printf("}\n");
    fflush(stdout);
}

static int compare(const char *a_path, const char *b_path)
{
    pm_film a, b;
    memset(&a, 0, sizeof a);
    memset(&b, 0, sizeof b);
    pm_error err;
    pm_error_clear(&err);
    pm_imgdiff_result r;
    pm_status st = pm_image_read(a_path, &a, &err);
    if (st == PM_OK) st = pm_image_read(b_path, &b, &err);
    if (st == PM_OK) st = pm_imgdiff_compare(&a, 0, &b, 0, 0.05, &r, &err);
    if (st != PM_OK) {
        print_error_line("compare", "error", &err);
    } else {
        printf("{\"status\":\"ok\",\"rmse\":%.6g,\"rel_mse\":%.6g,\"max_abs_err\":%.6g,\"nonfinite_a\":%lld,"
               "\"nonfinite_b\":%lld,\"frac_over_0.05\":%.6g}\n",
               r.rmse, r.rel_mse, r.max_abs_err, r.nonfinite_a, r.nonfinite_b, r.frac_over_tolerance);
    }
    pm_film_free(&a);
    pm_film_free(&b);
    return 0;
}

/* Load, override and validate the scene (as clients/cmd_render.c does). */
static pm_status load(const char *path, const char *const *sets, int nsets, pm_scene_desc *desc,
                      pm_render_settings *rs, pm_error *err)
{
    char *text = NULL;
    size_t len = 0;
    pm_status st = pm_read_file(path, &text, &len, PM_MAX_SCENE_BYTES, err);
    if (st != PM_OK) return st;
    json_error_t jerr;
    json_t *root = json_loadb(text, len, JSON_REJECT_DUPLICATES, &jerr);
    free(text);
    if (!root) return pm_error_set(err, PM_ERR_INVALID, "", "line %d column %d: %s", jerr.line, jerr.column, jerr.text);
    for (int i = 0; i < nsets && st == PM_OK; i++) st = pm_proto_set_override(root, sets[i], err);
    if (st == PM_OK) {
        char rp[PATH_MAX];
        const char *base = ".";
        if (realpath(path, rp)) base = dirname(rp);
        st = pm_proto_scene_from_json(root, base, desc, rs, err);
    }
    json_decref(root);
    return st;
}

static void scan_film(const pm_film *f, long long *nonfinite, long long *negative, double mean[3], double *maxv)
{
    *nonfinite = *negative = 0;
    mean[0] = mean[1] = mean[2] = 0;
    *maxv = 0;
    size_t n = (size_t)f->width * (size_t)f->height;
    for (int l = 0; l < f->nlayers; l++) {
        if (!strcmp(f->layer_names[l], "spp")) continue;
        for (size_t i = 0; i < n; i++) {
            const float *p = f->layers[l] + 3 * i;
            bool bad = false, neg = false;
            for (int c = 0; c < 3; c++) {
                if (!isfinite(p[c])) bad = true;
                else if (p[c] < 0) neg = true;
            }
            *nonfinite += bad;
            *negative += neg;
            if (l == 0 && !bad)
                for (int c = 0; c < 3; c++) {
                    mean[c] += p[c];
                    if (p[c] > *maxv) *maxv = p[c];
                }
        }
    }
    for (int c = 0; c < 3; c++) mean[c] /= n ? (double)n : 1.0;
}

int main(int argc, char **argv)
{
    if (argc == 4 && !strcmp(argv[1], "--compare")) return compare(argv[2], argv[3]);
    const char *scene_path = NULL, *out_prefix = NULL;
    const char *sets[MAX_SETS];
    int nsets = 0;
    char ints_buf[256] = "path,direct,photonmap";
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--set") && i + 1 < argc && nsets < MAX_SETS) sets[nsets++] = argv[++i];
        else if (!strcmp(argv[i], "--integrators") && i + 1 < argc) snprintf(ints_buf, sizeof ints_buf, "%s", argv[++i]);
        else if (!strcmp(argv[i], "--out") && i + 1 < argc) out_prefix = argv[++i];
        else if (argv[i][0] != '-' && !scene_path) scene_path = argv[i];
        else {
            fprintf(stderr, "usage: pm_stress SCENE.json [--set k=v]... [--integrators a,b] [--out PREFIX]\n"
                            "       pm_stress --compare A.exr B.exr\n");
            return 2;
        }
    }
    if (!scene_path) {
        fprintf(stderr, "pm_stress: no scene\n");
        return 2;
    }
    const char *ints[MAX_INTS];
    int nints = 0;
    for (char *t = strtok(ints_buf, ","); t && nints < MAX_INTS; t = strtok(NULL, ",")) ints[nints++] = t;

    pm_error err;
    pm_error_clear(&err);
    pm_scene_desc desc;
    memset(&desc, 0, sizeof desc);
    pm_render_settings rs0;
    pm_status st = load(scene_path, sets, nsets, &desc, &rs0, &err);
    if (st != PM_OK) {
        print_error_line("*", "rejected", &err);
        pm_scene_desc_free(&desc);
        return 0;
    }
    pm_scene *scene = NULL;
    int64_t tb = pm_now_ns();
    st = pm_scene_build(&desc, &scene, &err);
    double build_s = (double)(pm_now_ns() - tb) * 1e-9;
    if (st != PM_OK) {
        print_error_line("*", "rejected", &err);
        pm_scene_desc_free(&desc);
        return 0;
    }
    pm_pool *pool = pm_pool_new(rs0.threads);
    if (!pool) {
        fprintf(stderr, "pm_stress: no thread pool\n");
        return 1;
    }
    for (int k = 0; k < nints; k++) {
        pm_render_settings rs = rs0;
        snprintf(rs.integrator, sizeof rs.integrator, "%s", ints[k]);
        pm_error_clear(&err);
        st = pm_proto_check_render(&rs, &desc, &err);
        if (st != PM_OK) {
            print_error_line(ints[k], "rejected", &err);
            continue;
        }
        static pm_progress progress;
        memset(&progress, 0, sizeof progress);
        pm_render_job job;
        memset(&job, 0, sizeof job);
        job.scene = scene;
        job.settings = rs;
        job.pool = pool;
        job.progress = &progress;
        int64_t t0 = pm_now_ns();
        st = pm_render_run(&job, &err);
        double wall = (double)(pm_now_ns() - t0) * 1e-9;
        if (st != PM_OK) {
            print_error_line(ints[k], "error", &err);
        } else {
            long long nonfinite, negative;
            double mean[3], maxv;
            scan_film(&job.film, &nonfinite, &negative, mean, &maxv);
            const pm_render_stats *s = &job.stats;
            printf("{\"integrator\":\"%s\",\"status\":\"ok\",\"nan_samples\":%llu,\"negative_samples\":%llu,"
                   "\"nonfinite_px\":%lld,\"negative_px\":%lld,\"mean\":[%.6g,%.6g,%.6g],\"max\":%.6g,"
                   "\"time_s\":%.4f,\"build_s\":%.4f,\"samples\":%llu,\"photons_emitted\":%llu,\"photons_global\":%llu,"
                   "\"photons_caustic\":%llu,\"skipped_primitives\":%d,\"decisions\":[",
                   ints[k], (unsigned long long)s->nan_samples, (unsigned long long)s->negative_samples, nonfinite,
                   negative, mean[0], mean[1], mean[2], maxv, wall, build_s, (unsigned long long)s->samples,
                   (unsigned long long)s->photons_emitted, (unsigned long long)s->photons_global,
                   (unsigned long long)s->photons_caustic, pm_scene_skipped_primitives(scene));
            for (int i = 0; i < s->ndecisions; i++) {
                if (i) putchar(',');
                json_str(s->decisions[i]);
            }
            printf("],\"layer_means\":{");
            size_t npx = (size_t)job.film.width * (size_t)job.film.height;
            for (int l = 0; l < job.film.nlayers; l++) {
                double m = 0;
                for (size_t i = 0; i < 3 * npx; i++) m += job.film.layers[l][i];
                printf("%s\"%s\":%.6g", l ? "," : "", job.film.layer_names[l], npx ? m / (3.0 * (double)npx) : 0.0);
            }
            printf("}}\n");
            fflush(stdout);
            if (out_prefix) {
                char p[PATH_MAX];
                snprintf(p, sizeof p, "%s.%s.exr", out_prefix, ints[k]);
                if (pm_exr_write(p, &job.film, 0, &err) != PM_OK) fprintf(stderr, "pm_stress: %s\n", err.message);
            }
        }
        pm_film_free(&job.film);
        pm_photon_maps_free(job.maps);
    }
    pm_pool_free(pool);
    pm_scene_free(scene);
    pm_scene_desc_free(&desc);
    return 0;
}
