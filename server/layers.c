/* layers.c — serves the layers of a finished job's result.exr as 8-bit sRGB PNG with an exposure
 * in stops (the dashboard's layer viewer; any client may use it). The "spp" layer (sample counts
 * of adaptive sampling) is divided by its largest count first, so 1.0 (white at exposure 0) is
 * the most sampled pixel. Owns a one-entry cache of the last decoded EXR (keyed by job id, size
 * and mtime), so moving an exposure slider does not decode the file again; a mutex serialises
 * its use. */
#include "layers.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <pthread.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "http_errors.h"
#include "json_out.h"
#include "pm_film.h"
#include "pm_image_io.h"

enum { PM_LAYER_MAX_EXPOSURE = 20 };

static pthread_mutex_t cache_mu = PTHREAD_MUTEX_INITIALIZER;
static struct {
    bool valid;
    char id[PM_JOB_ID_LEN];
    long long size, mtime_ns;
    pm_film film;
} cache;

static pm_reply reply_pm_error(const pm_error *e)
{
    return pm_reply_json(pm_http_status_for(e), pm_error_json(pm_http_code_for(e), e->message, e->field));
}

/* Makes cache.film the job's result.exr. Call with cache_mu held. */
static pm_status load_film(const pm_job *j, pm_error *err)
{
    char path[PATH_MAX];
    pm_job_path(j, "result.exr", path, sizeof path);
    struct stat sb;
    if (stat(path, &sb) != 0)
        return pm_error_set(err, PM_ERR_IO, NULL, "cannot read the job's result.exr: %s", strerror(errno));
    long long mt = (long long)sb.st_mtim.tv_sec * 1000000000LL + sb.st_mtim.tv_nsec;
    if (cache.valid && !strcmp(cache.id, j->id) && cache.size == (long long)sb.st_size && cache.mtime_ns == mt)
        return PM_OK;
    if (cache.valid)
        pm_film_free(&cache.film);
    cache.valid = false;
    pm_status s = pm_exr_read(path, &cache.film, err);
    if (s != PM_OK)
        return s;
    snprintf(cache.id, sizeof cache.id, "%s", j->id);
    cache.size = (long long)sb.st_size;
    cache.mtime_ns = mt;
    cache.valid = true;
    return PM_OK;
}

static pm_reply list_reply(const pm_job *j)
{
    json_t *o = json_object(), *a = json_array(), *meta = json_object();
    const pm_film *f = &cache.film;
    char href[PM_JOB_ID_LEN + 64];
    for (int i = 0; i < f->nlayers; i++) {
        snprintf(href, sizeof href, "/v1/jobs/%s/layers/%s.png", j->id, f->layer_names[i]);
        json_array_append_new(a, json_pack("{s:o,s:s}", "name", pm_json_text(f->layer_names[i]), "png", href));
    }
    for (int i = 0; i < f->nmeta && i < 32; i++)
        json_object_set_new(meta, f->meta_keys[i], pm_json_text(f->meta_values[i]));
    json_object_set_new(o, "layers", a);
    json_object_set_new(o, "image", json_pack("{s:i,s:i}", "width", f->full_width, "height", f->full_height));
    json_object_set_new(o, "metadata", meta);
    return pm_reply_json(200, o);
}

static bool layer_name_ok(const char *s, size_t n)
{
    if (n == 0 || n >= PM_LAYER_NAME_LEN)
        return false;
    for (size_t i = 0; i < n; i++) {
        char c = s[i];
        if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-'))
            return false;
    }
    return true;
}

/* The spp layer divided by its largest value, as a one-layer film (free with pm_film_free). */
static pm_status normalised_counts(const pm_film *f, int layer, pm_film *out, pm_error *err)
{
    const char *names[] = {f->layer_names[layer]};
    pm_status s = pm_film_init(out, f->full_width, f->full_height, f->x0, f->y0, f->width, f->height, names, 1, err);
    if (s != PM_OK)
        return s;
    size_t n = (size_t)f->width * (size_t)f->height * 3;
    const float *src = f->layers[layer];
    float mx = 0;
    for (size_t i = 0; i < n; i++)
        if (isfinite(src[i]) && src[i] > mx)
            mx = src[i];
    float k = mx > 0 ? 1.0f / mx : 0.0f;
    for (size_t i = 0; i < n; i++)
        out->layers[0][i] = isfinite(src[i]) ? src[i] * k : 0.0f;
    return PM_OK;
}

static pm_reply png_reply(const char *name, float exposure)
{
    const pm_film *f = &cache.film;
    int layer = pm_film_layer(f, name);
    if (layer < 0) {
        char names[PM_MAX_LAYERS * (PM_LAYER_NAME_LEN + 2)] = "";
        for (int i = 0; i < f->nlayers; i++) {
            size_t l = strlen(names);
            snprintf(names + l, sizeof names - l, "%s%s", i ? ", " : "", f->layer_names[i]);
        }
        return pm_reply_error(404, "not_found", NULL, "this job's EXR has no layer \"%s\" (it has: %s)", name, names);
    }
    pm_error err;
    memset(&err, 0, sizeof err);
    unsigned char *png = NULL;
    size_t len = 0;
    pm_status s;
    if (!strcmp(name, "spp")) {
        pm_film tmp;
        s = normalised_counts(f, layer, &tmp, &err);
        if (s == PM_OK) {
            s = pm_png_encode(&tmp, 0, exposure, &png, &len, &err);
            pm_film_free(&tmp);
        }
    } else {
        s = pm_png_encode(f, layer, exposure, &png, &len, &err);
    }
    if (s != PM_OK)
        return reply_pm_error(&err);
    pm_reply rp = {MHD_create_response_from_buffer(len, png, MHD_RESPMEM_MUST_FREE), 200};
    if (!rp.r) {
        free(png);
        return rp;
    }
    MHD_add_response_header(rp.r, MHD_HTTP_HEADER_CONTENT_TYPE, "image/png");
    /* a done job's results do not change */
    MHD_add_response_header(rp.r, MHD_HTTP_HEADER_CACHE_CONTROL, "private, max-age=300");
    return rp;
}

static bool parse_exposure(struct MHD_Connection *c, float *out)
{
    *out = 0;
    const char *es = MHD_lookup_connection_value(c, MHD_GET_ARGUMENT_KIND, "exposure");
    if (!es)
        return true;
    char *end;
    errno = 0;
    double e = strtod(es, &end);
    if (end == es || *end || errno || !isfinite(e) || fabs(e) > PM_LAYER_MAX_EXPOSURE)
        return false;
    *out = (float)e;
    return true;
}

pm_reply pm_layers_reply(struct MHD_Connection *c, pm_job *j, const char *rest)
{
    bool list = !rest[0] || !strcmp(rest, "/");
    char name[PM_LAYER_NAME_LEN];
    if (!list) {
        size_t n = strlen(rest);
        if (n < 6 || rest[0] != '/' || strcmp(rest + n - 4, ".png") != 0 || !layer_name_ok(rest + 1, n - 5))
            return pm_reply_error(404, "not_found", NULL, "no such resource: /v1/jobs/%s/layers%.100s (expected "
                                  "layers/NAME.png)", j->id, rest);
        memcpy(name, rest + 1, n - 5);
        name[n - 5] = 0;
    }
    float exposure = 0;
    if (!list && !parse_exposure(c, &exposure))
        return pm_reply_error(400, "invalid", "exposure", "exposure must be a number of stops in [-%d, %d]",
                              PM_LAYER_MAX_EXPOSURE, PM_LAYER_MAX_EXPOSURE);
    if (!(j->outputs & PM_OUT_EXR))
        return pm_reply_error(404, "not_found", NULL,
                              "job %s did not ask for exr output; layers come from the EXR (see \"outputs\")", j->id);
    pm_jobs_lock();
    pm_job_state st = j->state;
    const char *st_name = pm_job_state_name(j);
    pm_jobs_unlock();
    if (st != PM_JOB_DONE)
        return pm_reply_error(409, "not_ready", NULL, "job %s is %s; layers exist once it is done", j->id, st_name);

    pm_error err;
    memset(&err, 0, sizeof err);
    pthread_mutex_lock(&cache_mu);
    pm_status s = load_film(j, &err);
    pm_reply rp = s != PM_OK ? reply_pm_error(&err) : list ? list_reply(j) : png_reply(name, exposure);
    pthread_mutex_unlock(&cache_mu);
    return rp;
}
