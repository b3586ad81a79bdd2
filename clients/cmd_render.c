/* cmd_render.c — `photon render`: parse and validate a scene file (JSON, or pbrt/glTF imported
 * on the fly; with --set overrides, and
 * --split I/N for one band of a farm frame), render it locally on all cores with the same core
 * path the daemon uses, write EXR (and optionally PNG), and print a summary. With --maps F it
 * renders with the photon maps of a .pmaps file instead of tracing them (refused, exit 2,
 * unless the file's key is this scene's and settings'). Also `photon photons`: trace the
 * photon maps only and write them to a .pmaps file (the farm's one photon pass). */
#include <getopt.h>
#include <libgen.h>
#include <math.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"
#include "pm_image_io.h"
#include "photon/pm_photon_map_file.h"
#include "pm_proto.h"

enum { MAX_SETS = 256 };

typedef struct {
    const char *scene, *out_exr, *out_png;
    const char *sets[MAX_SETS];
    int nsets;
    char extra[8][128]; /* --spp etc. turned into render.* assignments */
    int nextra;
    int quiet, half;
    float exposure;
    const char *reference, *curve_csv;
    const char *maps; /* --maps F.pmaps */
    int photons_only; /* `photon photons`: -o is the .pmaps output */
    int allow_none;   /* photons --allow-none: no maps to build is not an error (scripts) */
    char film_out[300]; /* a pbrt scene's Film filename, when it names the output */
} render_args;

static int usage(void)
{
    fprintf(stderr, "usage: photon render SCENE.json|.pbrt|.gltf|.glb -o OUT.exr [--png OUT.png] [--integrator NAME] [--spp N]\n"
                    "                     [--threads N] [--seed N] [--set key.path=value]... [--exposure STOPS]\n"
                    "                     [--split I/N] [--half] [--quiet] [--reference REF.exr] [--curve OUT.csv]\n"
                    "                     [--maps MAPS.pmaps]\n"
                    "       photon photons SCENE.json -o MAPS.pmaps [--integrator NAME] [--threads N] [--seed N]\n"
                    "                     [--set key.path=value]... [--quiet] [--allow-none]\n");
    return PM_EXIT_USAGE;
}

static int add_extra(render_args *a, const char *key, const char *value)
{
    if (a->nextra >= 8) return -1;
    snprintf(a->extra[a->nextra++], sizeof a->extra[0], "render.%s=%s", key, value);
    return 0;
}

static int parse_args(int argc, char **argv, render_args *a)
{
    static const struct option opts[] = {
        {"output", required_argument, NULL, 'o'}, {"png", required_argument, NULL, 'p'},
        {"integrator", required_argument, NULL, 'i'}, {"spp", required_argument, NULL, 's'},
        {"threads", required_argument, NULL, 't'}, {"seed", required_argument, NULL, 'S'},
        {"set", required_argument, NULL, 'k'}, {"quiet", no_argument, NULL, 'q'},
        {"exposure", required_argument, NULL, 'e'}, {"half", no_argument, NULL, 'h'},
        {"split", required_argument, NULL, 'x'}, {"reference", required_argument, NULL, 'r'},
        {"curve", required_argument, NULL, 'c'}, {"maps", required_argument, NULL, 'm'}, {"allow-none", no_argument, NULL, 'A'},
        {NULL, 0, NULL, 0}};
    int photons_only = a->photons_only;
    memset(a, 0, sizeof *a);
    a->photons_only = photons_only;
    optind = 1;
    int c;
    while ((c = getopt_long(argc, argv, "o:q", opts, NULL)) != -1) {
        switch (c) {
        case 'o': a->out_exr = optarg; break;
        case 'p': a->out_png = optarg; break;
        case 'i': add_extra(a, "integrator", optarg); break;
        case 's': add_extra(a, "spp", optarg); break;
        case 't': add_extra(a, "threads", optarg); break;
        case 'S': add_extra(a, "seed", optarg); break;
        case 'k':
            if (a->nsets >= MAX_SETS) {
                fprintf(stderr, "photon: too many --set options (max %d)\n", MAX_SETS);
                return -1;
            }
            a->sets[a->nsets++] = optarg;
            break;
        case 'q': a->quiet = 1; break;
        case 'h': a->half = 1; break;
        case 'r': a->reference = optarg; break;
        case 'c': a->curve_csv = optarg; break;
        case 'm': a->maps = optarg; break;
        case 'A': a->allow_none = 1; break;
        case 'x': { /* --split I/N: band I (from 0) of N, i.e. render.split.index/count */
            int i, n, used = 0;
            if (sscanf(optarg, "%d/%d%n", &i, &n, &used) != 2 || optarg[used] || i < 0 || n < 1 || i >= n) {
                fprintf(stderr, "photon: --split: expected I/N with 0 <= I < N (e.g. 0/4), got \"%s\"\n", optarg);
                return -1;
            }
            char v[16];
            snprintf(v, sizeof v, "%d", i);
            add_extra(a, "split.index", v);
            snprintf(v, sizeof v, "%d", n);
            add_extra(a, "split.count", v);
            break;
        }
        case 'e': {
            char *end;
            a->exposure = strtof(optarg, &end);
            if (*end || a->exposure < -64 || a->exposure > 64) {
                fprintf(stderr, "photon: --exposure: must be a number of stops in [-64, 64]\n");
                return -1;
            }
            break;
        }
        default: return -1;
        }
    }
    if (optind != argc - 1) return -1;
    a->scene = argv[optind];
    if (a->photons_only) {
        if (!a->out_exr || a->out_png || a->maps || a->reference || a->curve_csv) {
            fprintf(stderr, "photon: photons: give -o MAPS.pmaps (and no image options)\n");
            return -1;
        }
        return 0;
    }
    /* a pbrt scene may name its output (Film "filename") */
    if (!a->out_exr && !a->out_png && pm_import_kind_of(a->scene) != PM_IMPORT_PBRT) {
        fprintf(stderr, "photon: render: give -o OUT.exr and/or --png OUT.png\n");
        return -1;
    }
    return 0;
}

/* A pbrt or glTF scene: imported into a temporary directory (meshes and textures are read
 * during validation, after which the directory is removed). A pbrt Film "filename" is the
 * output when neither -o nor --png is given. */
static pm_status import_scene(render_args *a, json_t **root, char *tmpdir, size_t cap, pm_error *err)
{
    pm_import_report rep;
    pm_import_report_init(&rep);
    pm_status st = pm_cli_import_temp(a->scene, a->quiet, root, tmpdir, cap, &rep, err);
    if (st == PM_OK && !a->out_exr && !a->out_png) {
        const char *f = rep.film_filename[0] ? rep.film_filename : "pbrt.exr";
        size_t n = strlen(f);
        snprintf(a->film_out, sizeof a->film_out, "%s%s", f, n > 4 && (!strcmp(f + n - 4, ".exr") || !strcmp(f + n - 4, ".png")) ? "" : ".exr");
        if (!strcmp(a->film_out + strlen(a->film_out) - 4, ".png")) a->out_png = a->film_out;
        else a->out_exr = a->film_out;
    }
    pm_import_report_free(&rep);
    return st;
}

/* Load the scene document, apply overrides, validate into desc/rs. */
static pm_status load_scene(render_args *a, pm_scene_desc *desc, pm_render_settings *rs, pm_error *err)
{
    char tmpdir[PATH_MAX] = "";
    json_t *root = NULL;
    pm_status st = PM_OK;
    if (pm_import_kind_of(a->scene) != PM_IMPORT_NONE) {
        st = import_scene(a, &root, tmpdir, sizeof tmpdir, err);
    } else {
        char *text = NULL;
        size_t len = 0;
        st = pm_read_file(a->scene, &text, &len, PM_MAX_SCENE_BYTES, err);
        if (st != PM_OK) return st;
        json_error_t jerr;
        root = json_loadb(text, len, JSON_REJECT_DUPLICATES, &jerr);
        free(text);
        if (!root) return pm_error_set(err, PM_ERR_INVALID, "", "%s: line %d column %d: %s", a->scene, jerr.line, jerr.column, jerr.text);
    }
    for (int i = 0; i < a->nsets && st == PM_OK; i++) st = pm_proto_set_override(root, a->sets[i], err);
    for (int i = 0; i < a->nextra && st == PM_OK; i++) st = pm_proto_set_override(root, a->extra[i], err);
    if (st == PM_OK) {
        char path[PATH_MAX];
        const char *base = ".";
        if (tmpdir[0]) base = tmpdir;
        else if (realpath(a->scene, path)) base = dirname(path);
        st = pm_proto_scene_from_json(root, base, desc, rs, err);
    }
    pm_cli_remove_import_dir(tmpdir);
    json_decref(root);
    if (st == PM_OK) st = pm_proto_check_render(rs, desc, err);
    return st;
}

/* The run-time-against-error curve, one line per pass. */
static int write_curve(const char *path, const pm_render_stats *s)
{
    FILE *f = strcmp(path, "-") ? fopen(path, "w") : stdout;
    if (!f) return -1;
    fprintf(f, "t,spp,rmse,relmse,est_rmse,est_relmse\n");
    for (int i = 0; i < s->ncurve; i++) {
        const pm_curve_point *c = &s->curve[i];
        fprintf(f, "%.4f,%d,%.7g,%.7g,%.7g,%.7g\n", c->t, c->spp, c->rmse, c->relmse, c->est_rmse, c->est_relmse);
    }
    return f == stdout ? 0 : fclose(f);
}

static void print_summary(const pm_render_job *job, const pm_render_settings *rs)
{
    const pm_render_stats *s = &job->stats;
    double secs = s->render_s > 0 ? s->render_s : 1e-9;
    uint64_t rays = s->rays.primary_rays + s->rays.shadow_rays + s->rays.bounce_rays + s->rays.visibility_rays;
    printf("rendered %dx%d with %s, %d spp (mean %.1f, %d passes, stopped by %s), seed %llu\n", job->film.width,
           job->film.height, rs->integrator, s->spp_done, s->mean_spp, s->passes, s->stop_reason ? s->stop_reason : "spp",
           (unsigned long long)rs->seed);
    if (s->est_relmse >= 0)
        printf("estimated error: rmse %.5g, relative %.5g (from two independent half-images)\n", s->est_rmse,
               sqrt(s->est_relmse));
    if (s->ncurve > 0 && s->curve[s->ncurve - 1].rmse >= 0)
        printf("error against the reference: rmse %.5g, relmse %.5g\n", s->curve[s->ncurve - 1].rmse,
               s->curve[s->ncurve - 1].relmse);
    printf("time: total %.3f s (photons %.3f s, preprocess %.3f s, render %.3f s)\n", s->total_s, s->photons_s,
           s->preprocess_s, s->render_s);
    printf("rays: %.3g/s (primary %.3g/s, shadow %.3g/s, bounce %.3g/s); samples %.3g/s\n", rays / secs,
           s->rays.primary_rays / secs, s->rays.shadow_rays / secs, s->rays.bounce_rays / secs, s->samples / secs);
    if (s->photons_emitted)
        printf("photons: emitted %llu, stored global %llu, caustic %llu\n", (unsigned long long)s->photons_emitted,
               (unsigned long long)s->photons_global, (unsigned long long)s->photons_caustic);
    if (s->rays.shadow_skipped)
        printf("shadow rays skipped by shadow photons: %llu (%.1f%% of shadow tests)\n", (unsigned long long)s->rays.shadow_skipped,
               100.0 * s->rays.shadow_skipped / (double)(s->rays.shadow_skipped + s->rays.shadow_rays));
    printf("nan/inf samples: %llu, negative samples: %llu\n", (unsigned long long)s->nan_samples,
           (unsigned long long)s->negative_samples);
    for (int i = 0; i < s->ndecisions; i++) printf("decision: %s\n", s->decisions[i]);
}

/* When this process started, on the pm_now_ns() clock: a render's time budget covers the
 * whole command, including loading the program's libraries (~0.4 s here) and the scene.
 * Falls back to now when /proc cannot tell. */
static int64_t process_start_ns(void)
{
    int64_t now = pm_now_ns();
    FILE *f = fopen("/proc/self/stat", "r");
    char buf[1024];
    size_t n = f ? fread(buf, 1, sizeof buf - 1, f) : 0;
    if (f) fclose(f);
    buf[n] = 0;
    char *p = strrchr(buf, ')'); /* the command name may hold spaces */
    unsigned long long start = 0;
    /* after ")": state, then fields 4..21; starttime is field 22 */
    if (!p || sscanf(p + 2, "%*c %*d %*d %*d %*d %*d %*u %*u %*u %*u %*u %*u %*u %*d %*d %*d %*d %*d %*d %llu", &start) != 1)
        return now;
    struct timespec bt;
    if (clock_gettime(CLOCK_BOOTTIME, &bt) != 0) return now;
    double since_boot = (double)bt.tv_sec + bt.tv_nsec * 1e-9;
    double age = since_boot - (double)start / (double)sysconf(_SC_CLK_TCK);
    if (!(age >= 0.0 && age < 60.0)) return now;
    return now - (int64_t)(age * 1e9);
}

/* `photon photons`: trace the maps the job's integrator would use and write them. */
static int photons_only(const render_args *a, pm_render_job *job, const char *key, pm_progress *progress, pm_pool *pool,
                        pm_scene *scene)
{
    pm_error err;
    pm_error_clear(&err);
    atomic_store(&progress->phase_start_ns, pm_now_ns());
    pm_cli_progress *cp = pm_cli_progress_start(progress, a->quiet);
    pm_status st = pm_render_build_photon_maps(job, &err);
    pm_cli_progress_stop(cp);
    int rc = PM_EXIT_OK;
    if (st == PM_OK && !job->maps) {
        bool progressive = pm_integrator_uses_photon_maps(job->settings.integrator) && !pm_render_uses_cached_maps(&job->settings);
        fprintf(stderr, "photon: photons: integrator %s with this scene builds no photon maps%s%s\n", job->settings.integrator,
                progressive ? " it keeps (render.photons.progressive is on: new maps every pass; set it to off)" : "",
                a->allow_none ? "; nothing written" : "");
        rc = a->allow_none ? PM_EXIT_OK : PM_EXIT_USAGE;
    } else if (st != PM_OK) {
        pm_cli_print_error(&err);
        rc = pm_cli_exit_code(st);
    } else {
        /* the decisions that shaped the maps (resolved counts, radii) travel with them */
        char dec[PM_MAX_DECISIONS * 161 + 1];
        size_t n = 0;
        dec[0] = 0;
        for (int i = 0; i < job->stats.ndecisions; i++)
            n += (size_t)snprintf(dec + n, sizeof dec - n, "%s\n", job->stats.decisions[i]);
        st = pm_photon_maps_write_file(a->out_exr, job->maps, key, dec, &err);
        if (st != PM_OK) {
            pm_cli_print_error(&err);
            rc = PM_EXIT_FAILED;
        } else if (!a->quiet) {
            const struct pm_photon_maps *m = job->maps;
            printf("photon maps for key %s: %llu emitted, global %zu, caustic %zu photons; radii %.4g, %.4g; "
                   "traced in %.3f s\n",
                   key, (unsigned long long)m->emitted, pm_photon_map_count(m->global), pm_photon_map_count(m->caustic),
                   m->global_radius, m->caustic_radius, job->stats.photons_s);
            printf("wrote %s\n", a->out_exr);
        }
    }
    pm_photon_maps_free(job->maps);
    job->maps = NULL;
    pm_pool_free(pool);
    pm_scene_free(scene);
    return rc;
}

int pm_cmd_photons(int argc, char **argv);

static int render_main(int argc, char **argv, int photons);

int pm_cmd_render(int argc, char **argv) { return render_main(argc, argv, 0); }
int pm_cmd_photons(int argc, char **argv) { return render_main(argc, argv, 1); }

static int render_main(int argc, char **argv, int photons)
{
    int64_t t_start = process_start_ns();
    render_args a;
    a.photons_only = photons;
    if (parse_args(argc, argv, &a) != 0) return usage();
    pm_error err;
    pm_error_clear(&err);
    pm_scene_desc desc;
    memset(&desc, 0, sizeof desc);
    pm_render_settings rs;
    pm_status st = load_scene(&a, &desc, &rs, &err);
    if (st != PM_OK) {
        pm_cli_print_error(&err);
        pm_scene_desc_free(&desc);
        return pm_cli_exit_code(st);
    }
    pm_scene *scene = NULL;
    st = pm_scene_build(&desc, &scene, &err);
    if (st != PM_OK) {
        pm_scene_desc_free(&desc);
        pm_cli_print_error(&err);
        return pm_cli_exit_code(st);
    }
    pm_pool *pool = pm_pool_new(rs.threads);
    if (!pool) {
        fprintf(stderr, "photon: cannot start render threads\n");
        pm_scene_desc_free(&desc);
        pm_scene_free(scene);
        return PM_EXIT_FAILED;
    }
    static pm_progress progress;
    pm_render_job job;
    memset(&job, 0, sizeof job);
    job.scene = scene;
    job.settings = rs;
    job.pool = pool;
    job.progress = &progress;
    job.start_ns = t_start;
    /* The keys name the resolved settings (automatic photon counts, radii: what the maps are). */
    if ((st = pm_render_resolve(&job, &err)) != PM_OK) {
        pm_cli_print_error(&err);
        pm_scene_desc_free(&desc);
        pm_pool_free(pool);
        pm_scene_free(scene);
        return pm_cli_exit_code(st);
    }
    char photon_key[65], view_key[65], maps_key[PM_PROTO_MAPS_KEY_LEN];
    pm_proto_photon_key(&desc, &job.settings, photon_key);
    pm_proto_view_key(&desc, &job.settings, view_key);
    pm_proto_maps_key(&desc, &job.settings, scene, maps_key);
    pm_scene_desc_free(&desc);
    if (a.photons_only) return photons_only(&a, &job, maps_key, &progress, pool, scene);
    /* --maps: the maps of `photon photons` (or a daemon's cache) instead of tracing */
    struct pm_photon_maps *loaded = NULL;
    char maps_origin[PATH_MAX + 32];
    if (a.maps) {
        if (!pm_render_uses_cached_maps(&job.settings)) {
            fprintf(stderr, "photon: --maps: integrator %s uses no photon maps%s\n", job.settings.integrator,
                    pm_integrator_uses_photon_maps(job.settings.integrator)
                        ? " it could read (photons.progressive is on: new maps every pass; set render.photons.progressive=off)"
                        : "");
            pm_pool_free(pool);
            pm_scene_free(scene);
            return PM_EXIT_USAGE;
        }
        pm_maps_file_info info;
        st = pm_photon_maps_read_file(a.maps, maps_key, &loaded, &info, &err);
        pm_maps_file_info_free(&info);
        if (st != PM_OK) {
            fprintf(stderr, "photon: --maps: %s\n", err.message);
            pm_pool_free(pool);
            pm_scene_free(scene);
            return pm_cli_exit_code(st) == PM_EXIT_OK ? PM_EXIT_FAILED : pm_cli_exit_code(st);
        }
        snprintf(maps_origin, sizeof maps_origin, "file %s", a.maps);
        job.maps = loaded;
        job.maps_origin = maps_origin;
    }
    /* A reference image: the render records its true error after every pass. */
    pm_film ref;
    memset(&ref, 0, sizeof ref);
    if (a.reference) {
        if ((st = pm_image_read(a.reference, &ref, &err)) != PM_OK) {
            pm_cli_print_error(&err);
            pm_photon_maps_free(loaded);
            pm_pool_free(pool);
            pm_scene_free(scene);
            return PM_EXIT_USAGE;
        }
        int w, h;
        pm_scene_image_size(scene, &w, &h);
        if (ref.full_width != w || ref.full_height != h) {
            fprintf(stderr, "photon: --reference: %s is %dx%d, the image is %dx%d\n", a.reference, ref.full_width,
                    ref.full_height, w, h);
            pm_film_free(&ref);
            pm_photon_maps_free(loaded);
            pm_pool_free(pool);
            pm_scene_free(scene);
            return PM_EXIT_USAGE;
        }
    }
    job.reference = a.reference ? &ref : NULL;
    atomic_store(&progress.phase_start_ns, pm_now_ns());
    pm_cli_progress *cp = pm_cli_progress_start(&progress, a.quiet);
    st = pm_render_run(&job, &err);
    pm_cli_progress_stop(cp);
    int rc = PM_EXIT_OK;
    if (st != PM_OK) {
        pm_cli_print_error(&err);
        rc = pm_cli_exit_code(st);
        goto out;
    }
    pm_film_set_meta(&job.film, "photon_key", "%s", photon_key);
    pm_film_set_meta(&job.film, "view_key", "%s", view_key);
    pm_film_set_meta(&job.film, "scene_file", "%s", a.scene);
    if (a.out_exr && (st = pm_exr_write(a.out_exr, &job.film, a.half, &err)) != PM_OK) {
        pm_cli_print_error(&err);
        rc = PM_EXIT_FAILED;
        goto out;
    }
    if (a.out_png && (st = pm_png_write(a.out_png, &job.film, 0, a.exposure, &err)) != PM_OK) {
        pm_cli_print_error(&err);
        rc = PM_EXIT_FAILED;
        goto out;
    }
    if (!a.quiet) print_summary(&job, &rs);
    if (a.curve_csv && write_curve(a.curve_csv, &job.stats) != 0) {
        fprintf(stderr, "photon: --curve: cannot write %s\n", a.curve_csv);
        rc = PM_EXIT_FAILED;
    }
out:
    pm_film_free(&ref);
    pm_film_free(&job.film);
    if (job.maps != loaded) pm_photon_maps_free(job.maps); /* the render built its own */
    pm_photon_maps_free(loaded);
    pm_pool_free(pool);
    pm_scene_free(scene);
    return rc;
}
