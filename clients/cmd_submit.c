/* cmd_submit.c — `photon submit SCENE.json|--scene-name NAME`: builds a job request
 * (proto/api.md, POST /v1/jobs), validates it locally with the same proto code the daemon
 * uses (so invalid input exits 2 before anything is sent), submits it, prints the job id, and
 * with --wait follows the job's progress and fetches its results.
 *
 * --set key=value overrides apply to the scene document exactly as `photon render --set` does
 * (pm_proto_set_override). With --scene-name the scene lives on the server, so only render.*
 * and image.* overrides can be expressed: they become the request's "render" and "image"
 * override objects, validated locally against the same parameter tables.
 *
 * A scene file that names files (meshes, image textures, environment images, an OBJ's mtllib)
 * is packed: each file is hashed (SHA-256), the daemon is asked whether it has it
 * (HEAD /v1/assets/sha256:HEX), only the missing ones are uploaded (PUT), and the job names
 * them all in "assets". --dry-run lists what would be sent and sends nothing. */
#include <getopt.h>
#include <nettle/sha2.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "cli.h"
#include "pm_proto.h"
#include "remote.h"

enum { MAX_SETS = 256, MAX_EXTRA = 8 };

typedef struct {
    const char *scene_file, *scene_name, *out_exr, *out_png;
    const char *sets[MAX_SETS];
    int nsets;
    char extra[MAX_EXTRA][128]; /* --integrator/--spp/--seed as render.* assignments */
    int nextra;
    long priority;
    int has_priority, wait, quiet, dry_run;
    double timeout_s;
    pm_remote remote;
} submit_args;

static int usage(void)
{
    fprintf(stderr,
            "usage: photon submit SCENE.json|--scene-name NAME [--set key.path=value]... [--integrator NAME]\n"
            "                     [--spp N] [--seed N] [--priority P] [--wait] [--timeout S] [-o OUT.exr]\n"
            "                     [--png OUT.png] [--quiet] [--dry-run] " PM_REMOTE_USAGE "\n");
    return PM_EXIT_USAGE;
}

static int parse_number(const char *opt, const char *s, double lo, double hi, double *out)
{
    char *end;
    double v = strtod(s, &end);
    if (!*s || *end || !(v >= lo && v <= hi)) {
        fprintf(stderr, "photon: %s: must be a number in [%g, %g], got \"%s\"\n", opt, lo, hi, s);
        return -1;
    }
    *out = v;
    return 0;
}

static int add_extra(submit_args *a, const char *key, const char *value)
{
    if (a->nextra >= MAX_EXTRA) return -1;
    snprintf(a->extra[a->nextra++], sizeof a->extra[0], "render.%s=%s", key, value);
    return 0;
}

static int parse_args(int argc, char **argv, submit_args *a)
{
    static const struct option opts[] = {{"scene-name", required_argument, NULL, 'n'},
                                         {"set", required_argument, NULL, 'k'},
                                         {"integrator", required_argument, NULL, 'i'},
                                         {"spp", required_argument, NULL, 's'},
                                         {"seed", required_argument, NULL, 'S'},
                                         {"priority", required_argument, NULL, 'P'},
                                         {"wait", no_argument, NULL, 'w'},
                                         {"timeout", required_argument, NULL, 'T'},
                                         {"output", required_argument, NULL, 'o'},
                                         {"png", required_argument, NULL, 'p'},
                                         {"quiet", no_argument, NULL, 'q'},
                                         {"dry-run", no_argument, NULL, 'D'},
                                         PM_REMOTE_LONG_OPTIONS,
                                         {NULL, 0, NULL, 0}};
    memset(a, 0, sizeof *a);
    optind = 1;
    int c;
    double v;
    while ((c = getopt_long(argc, argv, "o:q", opts, NULL)) != -1) {
        if (pm_remote_option(&a->remote, c, optarg)) continue;
        switch (c) {
        case 'n': a->scene_name = optarg; break;
        case 'k':
            if (a->nsets >= MAX_SETS) {
                fprintf(stderr, "photon: too many --set options (max %d)\n", MAX_SETS);
                return -1;
            }
            a->sets[a->nsets++] = optarg;
            break;
        case 'i': add_extra(a, "integrator", optarg); break;
        case 's': add_extra(a, "spp", optarg); break;
        case 'S': add_extra(a, "seed", optarg); break;
        case 'P':
            if (parse_number("--priority", optarg, -1000, 1000, &v)) return -1;
            a->priority = (long)v;
            a->has_priority = 1;
            break;
        case 'w': a->wait = 1; break;
        case 'T':
            if (parse_number("--timeout", optarg, 0, 1e9, &v)) return -1;
            a->timeout_s = v;
            break;
        case 'o': a->out_exr = optarg; break;
        case 'p': a->out_png = optarg; break;
        case 'q': a->quiet = 1; break;
        case 'D': a->dry_run = 1; break;
        default: return -1;
        }
    }
    if (a->scene_name) {
        if (optind != argc) {
            fprintf(stderr, "photon: submit: give a scene file or --scene-name, not both\n");
            return -1;
        }
    } else {
        if (optind != argc - 1) return -1;
        a->scene_file = argv[optind];
    }
    /* an output to write only makes sense once the job is done */
    if (a->out_exr || a->out_png) a->wait = 1;
    return 0;
}

static char scene_route_key[PM_ROUTE_KEY_LEN]; /* set by scene_request */

/* The inline-scene request: the file's document with the overrides applied, validated as the
 * daemon will (no base directory: meshes are not allowed in inline scenes). */
static pm_status scene_request(const submit_args *a, json_t *req, pm_error *err)
{
    char *text = NULL;
    size_t len = 0;
    pm_status st = pm_read_file(a->scene_file, &text, &len, PM_MAX_SCENE_BYTES, err);
    if (st != PM_OK) return st;
    json_error_t jerr;
    json_t *root = json_loadb(text, len, JSON_REJECT_DUPLICATES, &jerr);
    free(text);
    if (!root)
        return pm_error_set(err, PM_ERR_INVALID, "", "%s: line %d column %d: %s", a->scene_file, jerr.line,
                            jerr.column, jerr.text);
    for (int i = 0; i < a->nsets && st == PM_OK; i++) st = pm_proto_set_override(root, a->sets[i], err);
    for (int i = 0; i < a->nextra && st == PM_OK; i++) st = pm_proto_set_override(root, a->extra[i], err);
    if (st == PM_OK) {
        pm_scene_desc desc;
        memset(&desc, 0, sizeof desc);
        pm_render_settings rs;
        char dir[4096];
        snprintf(dir, sizeof dir, "%s", a->scene_file);
        char *slash = strrchr(dir, '/');
        if (slash) *slash = 0;
        else snprintf(dir, sizeof dir, ".");
        st = pm_proto_scene_from_json(root, dir, &desc, &rs, err);
        if (st == PM_OK) st = pm_proto_check_render(&rs, &desc, err);
        /* the farm routing key: the photon key of the scene as the daemon will load it (files by
         * their contents), computed here where the files are loaded anyway */
        if (st == PM_OK) pm_proto_photon_key(&desc, &rs, scene_route_key);
        pm_scene_desc_free(&desc);
    }
    if (st == PM_OK) json_object_set_new(req, "scene", root);
    else json_decref(root);
    return st;
}

/* The bundled-scene request: overrides collected into {"render": {...}, "image": {...}} by
 * the same override code, each object checked against its parameter table. */
static pm_status named_request(const submit_args *a, json_t *req, pm_error *err)
{
    json_t *ov = json_object();
    if (!ov) return pm_error_set(err, PM_ERR_NOMEM, "", "out of memory");
    pm_status st = PM_OK;
    for (int i = 0; i < a->nsets && st == PM_OK; i++) st = pm_proto_set_override(ov, a->sets[i], err);
    for (int i = 0; i < a->nextra && st == PM_OK; i++) st = pm_proto_set_override(ov, a->extra[i], err);
    const char *key;
    json_t *val;
    json_object_foreach(ov, key, val)
    {
        if (st != PM_OK) break;
        if (strcmp(key, "render") != 0 && strcmp(key, "image") != 0)
            st = pm_error_set(err, PM_ERR_INVALID, key,
                              "%s: with --scene-name only render.* and image.* can be overridden (the daemon "
                              "holds the scene); submit a scene file to change anything else",
                              key);
        else if (!json_is_object(val))
            st = pm_error_set(err, PM_ERR_INVALID, key, "%s: must be an object (use %s.KEY=VALUE)", key, key);
    }
    json_t *render = json_object_get(ov, "render"), *image = json_object_get(ov, "image");
    if (st == PM_OK && render) {
        pm_render_settings rs;
        pm_render_settings_default(&rs);
        st = pm_proto_apply_render(render, "render", &rs, err);
    }
    if (st == PM_OK && image) {
        pm_scene_desc desc;
        memset(&desc, 0, sizeof desc);
        st = pm_proto_apply_params(image, pm_proto_image_params(), &desc, sizeof desc, "image", NULL, err);
    }
    if (st == PM_OK) {
        json_object_set_new(req, "scene_name", json_string(a->scene_name));
        if (render) json_object_set(req, "render", render);
        if (image) json_object_set(req, "image", image);
    }
    json_decref(ov);
    return st;
}

/* The files a scene names: every "file" and "texture" string (meshes, environment images, image
 * textures), into refs (an object used as a set). */
static void collect_refs(const json_t *o, json_t *refs)
{
    const char *k;
    json_t *v;
    size_t i;
    if (json_is_object(o)) {
        json_object_foreach((json_t *)o, k, v)
        {
            if ((!strcmp(k, "file") || !strcmp(k, "texture")) && json_is_string(v))
                json_object_set_new(refs, json_string_value(v), json_null());
            else
                collect_refs(v, refs);
        }
    } else if (json_is_array(o)) {
        json_array_foreach(o, i, v) collect_refs(v, refs);
    }
}

/* An OBJ's material libraries, relative to the scene directory like the OBJ itself. */
static void add_mtllibs(const char *dir, const char *obj, json_t *refs)
{
    char path[8192];
    snprintf(path, sizeof path, "%s/%s", dir, obj);
    FILE *f = fopen(path, "r");
    if (!f) return;
    char line[4096];
    const char *slash = strrchr(obj, '/');
    int plen = slash ? (int)(slash - obj + 1) : 0;
    while (fgets(line, sizeof line, f)) {
        char *s = line + strspn(line, " \t");
        if (strncmp(s, "mtllib", 6) || (s[6] != ' ' && s[6] != '\t')) continue;
        s += 6;
        for (char *tok = strtok(s, " \t\r\n"); tok; tok = strtok(NULL, " \t\r\n")) {
            char rel[4200];
            snprintf(rel, sizeof rel, "%.*s%s", plen, obj, tok);
            if (strstr(rel, "..") || rel[0] == '/') continue; /* the daemon refuses those; not packed */
            char mp[8400];
            snprintf(mp, sizeof mp, "%s/%s", dir, rel);
            FILE *m = fopen(mp, "r");
            if (m) {
                fclose(m);
                json_object_set_new(refs, rel, json_null());
            }
        }
    }
    fclose(f);
}

static void sha256_hex(const char *data, size_t len, char hex[65])
{
    struct sha256_ctx c;
    uint8_t d[SHA256_DIGEST_SIZE];
    sha256_init(&c);
    sha256_update(&c, len, (const uint8_t *)data);
    sha256_digest(&c, sizeof d, d);
    for (int i = 0; i < 32; i++) snprintf(hex + 2 * i, 3, "%02x", d[i]);
}

/* Hash the scene's files, upload those the daemon lacks, name them all in "assets". */
static int pack_assets(const submit_args *a, json_t *req)
{
    json_t *refs = json_object();
    collect_refs(json_object_get(req, "scene"), refs);
    char dir[4096];
    snprintf(dir, sizeof dir, "%s", a->scene_file);
    char *slash = strrchr(dir, '/');
    if (slash) *slash = 0;
    else snprintf(dir, sizeof dir, ".");
    const char *k;
    json_t *v;
    json_t *objs = json_deep_copy(refs);
    json_object_foreach(objs, k, v)
    {
        size_t n = strlen(k);
        if (n > 4 && !strcasecmp(k + n - 4, ".obj")) add_mtllibs(dir, k, refs);
    }
    json_decref(objs);
    if (json_object_size(refs) == 0) {
        json_decref(refs);
        return PM_EXIT_OK;
    }
    json_t *assets = json_object();
    int rc = PM_EXIT_OK;
    size_t sent = 0, total = 0, nup = 0;
    json_object_foreach(refs, k, v)
    {
        char path[8192], hex[65], url[128];
        snprintf(path, sizeof path, "%s/%s", dir, k);
        char *data = NULL;
        size_t len = 0;
        pm_error err;
        pm_error_clear(&err);
        if (pm_read_file(path, &data, &len, PM_MAX_MESH_BYTES, &err) != PM_OK) {
            pm_cli_print_error(&err);
            rc = PM_EXIT_USAGE;
            break;
        }
        sha256_hex(data, len, hex);
        snprintf(url, sizeof url, "/v1/assets/sha256:%s", hex);
        pm_http_reply rep;
        int hrc = pm_http_request_body(&a->remote, "HEAD", url, NULL, NULL, 0, 30, &rep);
        int stored = hrc == PM_EXIT_OK && rep.status == 200;
        pm_http_reply_free(&rep);
        total += len;
        if (a->dry_run) {
            printf("%s %s (%zu bytes, sha256:%s)\n", stored ? "stored     " : "would send ", k, len, hex);
        } else if (!stored) {
            if (hrc != PM_EXIT_OK) {
                free(data);
                rc = hrc;
                break;
            }
            rc = pm_http_request_body(&a->remote, "PUT", url, "application/octet-stream", data, len, 600, &rep);
            if (rc == PM_EXIT_OK && rep.status != 200 && rep.status != 201) rc = pm_http_report(&a->remote, "PUT", url, &rep);
            pm_http_reply_free(&rep);
            if (rc != PM_EXIT_OK) {
                free(data);
                break;
            }
            sent += len;
            nup++;
        }
        free(data);
        char id[80];
        snprintf(id, sizeof id, "sha256:%s", hex);
        json_object_set_new(assets, k, json_string(id));
    }
    if (!a->quiet && !a->dry_run && rc == PM_EXIT_OK)
        fprintf(stderr, "photon: %zu files (%zu bytes); uploaded %zu (%zu bytes), the rest were stored\n",
                json_object_size(refs), total, nup, sent);
    json_decref(refs);
    if (rc == PM_EXIT_OK) json_object_set_new(req, "assets", assets);
    else json_decref(assets);
    return rc;
}

static json_t *build_request(const submit_args *a, int *rc)
{
    json_t *req = json_object();
    pm_error err;
    pm_error_clear(&err);
    pm_status st = req ? (a->scene_name ? named_request(a, req, &err) : scene_request(a, req, &err))
                       : pm_error_set(&err, PM_ERR_NOMEM, "", "out of memory");
    if (st != PM_OK) {
        pm_cli_print_error(&err);
        *rc = pm_cli_exit_code(st);
        json_decref(req);
        return NULL;
    }
    if (a->out_exr || a->out_png) {
        json_t *outs = json_array();
        if (a->out_exr) json_array_append_new(outs, json_string("exr"));
        if (a->out_png) json_array_append_new(outs, json_string("png"));
        json_object_set_new(req, "outputs", outs);
    }
    if (a->has_priority) json_object_set_new(req, "priority", json_integer(a->priority));
    return req;
}

int pm_cmd_submit(int argc, char **argv)
{
    submit_args a;
    if (parse_args(argc, argv, &a) != 0) return usage();
    int rc = PM_EXIT_OK;
    json_t *req = build_request(&a, &rc);
    if (!req) return rc;
    if ((rc = pm_remote_setup(&a.remote)) != PM_EXIT_OK) {
        json_decref(req);
        return rc;
    }
    /* X-Photon-Key for a farm's nginx (deploy/nginx/): set first, so that the asset HEADs and PUTs
     * go to the node the job will go to (a scene file: its photon key with the files loaded) */
    if (a.scene_file) snprintf(a.remote.route_key, sizeof a.remote.route_key, "%s", scene_route_key);
    else pm_remote_route_key(req, a.remote.route_key);
    if (a.scene_file && (rc = pack_assets(&a, req)) != PM_EXIT_OK) {
        json_decref(req);
        return rc;
    }
    char *body = json_dumps(req, JSON_COMPACT);
    json_decref(req);
    if (body && a.dry_run) {
        printf("would send   POST /v1/jobs (%zu bytes of JSON)\n", strlen(body));
        free(body);
        return PM_EXIT_OK;
    }
    if (!body) {
        fprintf(stderr, "photon: out of memory\n");
        return PM_EXIT_FAILED;
    }
    pm_http_reply rep;
    rc = pm_http_request(&a.remote, "POST", "/v1/jobs", body, 120, &rep);
    free(body);
    if (rc) return rc;
    if (rep.status != 202 && rep.status != 200) {
        rc = pm_http_report(&a.remote, "POST", "/v1/jobs", &rep);
        pm_http_reply_free(&rep);
        return rc;
    }
    json_t *job = pm_http_json(&rep, "POST /v1/jobs");
    const char *id = job ? json_string_value(json_object_get(job, "id")) : NULL;
    if (!id || !pm_job_id_ok(id)) {
        if (job) fprintf(stderr, "photon: POST /v1/jobs: the answer has no valid job id\n");
        json_decref(job);
        pm_http_reply_free(&rep);
        return PM_EXIT_FAILED;
    }
    char jid[160];
    snprintf(jid, sizeof jid, "%s", id);
    json_decref(job);
    if (!a.wait) {
        if (a.remote.json) pm_http_print_body(&rep);
        else printf("%s\n", jid);
        pm_http_reply_free(&rep);
        return PM_EXIT_OK;
    }
    pm_http_reply_free(&rep);
    if (!a.remote.json) {
        printf("%s\n", jid);
        fflush(stdout);
    }
    json_t *final = NULL;
    rc = pm_remote_wait(&a.remote, jid, a.timeout_s, a.quiet, &final);
    json_decref(final);
    if (a.remote.json) {
        char path[256];
        snprintf(path, sizeof path, "/v1/jobs/%s", jid);
        int prc = pm_http_get_print(&a.remote, path);
        if (rc == PM_EXIT_OK) rc = prc;
    }
    char path[256];
    if (rc == PM_EXIT_OK && a.out_exr) {
        snprintf(path, sizeof path, "/v1/jobs/%s/result.exr", jid);
        rc = pm_http_download(&a.remote, path, a.out_exr, 600);
    }
    if (rc == PM_EXIT_OK && a.out_png) {
        snprintf(path, sizeof path, "/v1/jobs/%s/result.png", jid);
        rc = pm_http_download(&a.remote, path, a.out_png, 600);
    }
    if (rc == PM_EXIT_OK && !a.quiet && (a.out_exr || a.out_png))
        fprintf(stderr, "photon: job %s done%s%s%s%s\n", jid, a.out_exr ? ", wrote " : "", a.out_exr ? a.out_exr : "",
                a.out_png ? ", wrote " : "", a.out_png ? a.out_png : "");
    return rc;
}
