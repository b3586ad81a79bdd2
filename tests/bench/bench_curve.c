/* bench_curve.c — one progressive render with a reference attached, printing its run-time-
 * against-error curve: after every pass the render compares its beauty layer with the
 * reference (core/render.c, the same RMSE and relative-MSE formulas as `photon diff`) and this
 * tool prints those points as CSV. One run with render.stop.max_seconds=64 thus gives the
 * error at every pass time up to 64 s, which is how tests/bench/bench.py draws the
 * error-vs-time lines (the equal-time table itself comes from separate `photon render` runs
 * checked with `photon diff`).
 *
 * usage: bench_curve SCENE.json REF.exr [-o OUT.exr] [--set key.path=value]...
 * Output (stdout): "# key value" summary lines (times, photons, rays), then the CSV
 *   t_s,spp,rmse,rel_mse,est_rmse,est_rel_mse
 * t_s counts from the start of the render (photon tracing and preprocessing included). */
#include <jansson.h>
#include <libgen.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "pm_image_io.h"
#include "pm_pool.h"
#include "pm_proto.h"
#include "pm_render.h"
#include "pm_scene.h"

enum { MAX_SETS = 64 };

static int fail(const pm_error *err)
{
    fprintf(stderr, "bench_curve: %s%s%s\n", err->field[0] ? err->field : "", err->field[0] ? ": " : "", err->message);
    return 1;
}

int main(int argc, char **argv)
{
    const char *scene_path = NULL, *ref_path = NULL, *out_path = NULL;
    const char *sets[MAX_SETS];
    int nsets = 0;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--set") == 0 && i + 1 < argc && nsets < MAX_SETS) {
            sets[nsets++] = argv[++i];
        } else if (strcmp(argv[i], "-o") == 0 && i + 1 < argc) {
            out_path = argv[++i];
        } else if (!scene_path) {
            scene_path = argv[i];
        } else if (!ref_path) {
            ref_path = argv[i];
        } else {
            fprintf(stderr, "usage: bench_curve SCENE.json REF.exr [-o OUT.exr] [--set key.path=value]...\n");
            return 2;
        }
    }
    if (!scene_path || !ref_path) {
        fprintf(stderr, "usage: bench_curve SCENE.json REF.exr [-o OUT.exr] [--set key.path=value]...\n");
        return 2;
    }
    pm_error err;
    pm_error_clear(&err);
    char *text = NULL;
    size_t len = 0;
    if (pm_read_file(scene_path, &text, &len, 64u << 20, &err) != PM_OK) return fail(&err);
    json_error_t jerr;
    json_t *root = json_loadb(text, len, JSON_REJECT_DUPLICATES, &jerr);
    free(text);
    if (!root) {
        fprintf(stderr, "bench_curve: %s: line %d: %s\n", scene_path, jerr.line, jerr.text);
        return 2;
    }
    pm_status st = PM_OK;
    for (int i = 0; i < nsets && st == PM_OK; i++) st = pm_proto_set_override(root, sets[i], &err);
    pm_scene_desc desc;
    memset(&desc, 0, sizeof desc);
    pm_render_settings rs;
    if (st == PM_OK) {
        char path[PATH_MAX];
        const char *base = ".";
        if (realpath(scene_path, path)) base = dirname(path);
        st = pm_proto_scene_from_json(root, base, &desc, &rs, &err);
    }
    json_decref(root);
    if (st == PM_OK) st = pm_proto_check_render(&rs, &desc, &err);
    if (st != PM_OK) return fail(&err);

    pm_film ref;
    if (pm_exr_read(ref_path, &ref, &err) != PM_OK) return fail(&err);
    if (ref.full_width != desc.width || ref.full_height != desc.height) {
        fprintf(stderr, "bench_curve: reference %dx%d does not match the scene's %dx%d\n", ref.full_width,
                ref.full_height, desc.width, desc.height);
        return 2;
    }
    pm_scene *scene = NULL;
    st = pm_scene_build(&desc, &scene, &err);
    pm_scene_desc_free(&desc);
    if (st != PM_OK) return fail(&err);
    pm_pool *pool = pm_pool_new(rs.threads);
    if (!pool) {
        fprintf(stderr, "bench_curve: cannot start threads\n");
        return 1;
    }
    static pm_render_job job; /* large (the curve): not on the stack */
    job.scene = scene;
    job.settings = rs;
    job.pool = pool;
    job.reference = &ref;
    st = pm_render_run(&job, &err);
    if (st != PM_OK) return fail(&err);
    if (out_path && pm_exr_write(out_path, &job.film, 0, &err) != PM_OK) return fail(&err);

    const pm_render_stats *s = &job.stats;
    printf("# integrator %s\n", rs.integrator);
    printf("# threads %d\n", pm_pool_size(pool));
    printf("# total_s %.4f\n# photons_s %.4f\n# preprocess_s %.4f\n# render_s %.4f\n", s->total_s, s->photons_s,
           s->preprocess_s, s->render_s);
    printf("# passes %d\n# spp %d\n# mean_spp %.2f\n# stop_reason %s\n", s->passes, s->spp_done, s->mean_spp,
           s->stop_reason ? s->stop_reason : "");
    printf("# photons_emitted %llu\n# photons_global %llu\n# photons_caustic %llu\n",
           (unsigned long long)s->photons_emitted, (unsigned long long)s->photons_global,
           (unsigned long long)s->photons_caustic);
    printf("# primary_rays %llu\n# shadow_rays %llu\n# bounce_rays %llu\n# samples %llu\n",
           (unsigned long long)s->rays.primary_rays, (unsigned long long)s->rays.shadow_rays,
           (unsigned long long)s->rays.bounce_rays, (unsigned long long)s->samples);
    printf("t_s,spp,rmse,rel_mse,est_rmse,est_rel_mse\n");
    for (int i = 0; i < s->ncurve; i++) {
        const pm_curve_point *c = &s->curve[i];
        printf("%.4f,%d,%.6g,%.6g,%.6g,%.6g\n", c->t, c->spp, c->rmse, c->relmse, c->est_rmse, c->est_relmse);
    }
    pm_film_free(&job.film);
    pm_photon_maps_free(job.maps);
    pm_pool_free(pool);
    pm_scene_free(scene);
    pm_film_free(&ref);
    return 0;
}
