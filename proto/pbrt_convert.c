/* pbrt_convert.c — pbrt directives to our scene JSON: the graphics state (AttributeBegin/End,
 * transforms, CoordinateSystem/CoordSysTransform, ReverseOrientation, ObjectBegin/Instance),
 * Camera, Film, Sampler, Integrator, LightSource and AreaLightSource, and the public entry
 * points. Materials are in pbrt_material.c, shapes in pbrt_shape.c.
 *
 * Handedness: pbrt's camera space is left-handed (x right, y up, z forward), ours right-handed,
 * so the same LookAt shows a mirrored picture. The importer mirrors the whole world (x → -x)
 * when the camera transform has a positive determinant, so an imported scene shows exactly
 * pbrt's picture; files that already mirror their camera (Scale -1 1 1 before LookAt, as
 * exporters from right-handed tools write) are kept as they are. */
#include <libgen.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "pbrt_convert.h"
#include "pm_proto.h"

/* ---- notes ---- */

void pm_import_report_init(pm_import_report *r) { memset(r, 0, sizeof *r); }

void pm_import_report_free(pm_import_report *r)
{
    free(r->notes);
    memset(r, 0, sizeof *r);
}

void pm_import_add_note(pm_import_report *r, const char *file, int line, const char *fmt, ...)
{
    if (!r) return;
    if (r->nnotes >= 100000) return; /* a hostile file cannot grow the list without bound */
    if (r->nnotes == r->cap) {
        int cap = r->cap ? 2 * r->cap : 16;
        pm_import_note *n = realloc(r->notes, (size_t)cap * sizeof *n);
        if (!n) return;
        r->notes = n;
        r->cap = cap;
    }
    pm_import_note *n = &r->notes[r->nnotes++];
    snprintf(n->file, sizeof n->file, "%s", file ? file : "");
    n->line = line;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(n->msg, sizeof n->msg, fmt, ap);
    va_end(ap);
}

void pbrt_note(pbrt_conv *c, const pbrt_directive *d, const char *fmt, ...)
{
    char msg[400];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    pm_import_add_note(c->rep, d ? d->file : "", d ? d->line : 0, "%s", msg);
}

void pbrt_note_unused(pbrt_conv *c, pbrt_directive *d, const char *what)
{
    for (int i = 0; i < d->nparams; i++)
        if (!d->params[i].used)
            pbrt_note(c, d, "%s: parameter \"%s %s\" is not supported: ignored", what, d->params[i].type,
                      d->params[i].name);
}

/* ---- matrices ---- */

void pbrt_mat_identity(pbrt_mat4 *m)
{
    memset(m, 0, sizeof *m);
    for (int i = 0; i < 4; i++) m->m[i][i] = 1;
}

pbrt_mat4 pbrt_mat_mul(const pbrt_mat4 *a, const pbrt_mat4 *b)
{
    pbrt_mat4 r;
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++) {
            double s = 0;
            for (int k = 0; k < 4; k++) s += a->m[i][k] * b->m[k][j];
            r.m[i][j] = s;
        }
    return r;
}

int pbrt_mat_inverse(const pbrt_mat4 *m, pbrt_mat4 *inv)
{
    /* Gauss-Jordan with partial pivoting */
    double a[4][8];
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 8; j++) a[i][j] = j < 4 ? m->m[i][j] : (j - 4 == i);
    for (int col = 0; col < 4; col++) {
        int piv = col;
        for (int r = col + 1; r < 4; r++)
            if (fabs(a[r][col]) > fabs(a[piv][col])) piv = r;
        if (!(fabs(a[piv][col]) > 1e-300)) return -1;
        if (piv != col)
            for (int j = 0; j < 8; j++) {
                double t = a[col][j];
                a[col][j] = a[piv][j];
                a[piv][j] = t;
            }
        double p = a[col][col];
        for (int j = 0; j < 8; j++) a[col][j] /= p;
        for (int r = 0; r < 4; r++)
            if (r != col) {
                double f = a[r][col];
                for (int j = 0; j < 8; j++) a[r][j] -= f * a[col][j];
            }
    }
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++) inv->m[i][j] = a[i][j + 4];
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++)
            if (!isfinite(inv->m[i][j])) return -1;
    return 0;
}

double pbrt_mat_det3(const pbrt_mat4 *x)
{
    const double(*m)[4] = x->m;
    return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
           m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
}

void pbrt_xform_point(const pbrt_mat4 *m, const double p[3], double out[3])
{
    double r[4];
    for (int i = 0; i < 4; i++) r[i] = m->m[i][0] * p[0] + m->m[i][1] * p[1] + m->m[i][2] * p[2] + m->m[i][3];
    double w = r[3] != 0 && isfinite(r[3]) ? r[3] : 1;
    for (int i = 0; i < 3; i++) out[i] = r[i] / w;
}

void pbrt_xform_vector(const pbrt_mat4 *m, const double v[3], double out[3])
{
    double r[3];
    for (int i = 0; i < 3; i++) r[i] = m->m[i][0] * v[0] + m->m[i][1] * v[1] + m->m[i][2] * v[2];
    memcpy(out, r, sizeof r);
}

pbrt_mat4 pbrt_world_from(const pbrt_conv *c, const pbrt_mat4 *ctm)
{
    pbrt_mat4 r = *ctm;
    if (c->mirror < 0)
        for (int j = 0; j < 4; j++) r.m[0][j] = -r.m[0][j];
    return r;
}

double pbrt_similarity_scale(const pbrt_mat4 *m)
{
    double col[3][3], len[3];
    for (int j = 0; j < 3; j++) {
        for (int i = 0; i < 3; i++) col[j][i] = m->m[i][j];
        len[j] = sqrt(col[j][0] * col[j][0] + col[j][1] * col[j][1] + col[j][2] * col[j][2]);
    }
    if (!(len[0] > 0) || m->m[3][0] != 0 || m->m[3][1] != 0 || m->m[3][2] != 0 || m->m[3][3] != 1) return 0;
    for (int j = 1; j < 3; j++)
        if (fabs(len[j] - len[0]) > 1e-6 * len[0]) return 0;
    for (int a = 0; a < 3; a++)
        for (int b = a + 1; b < 3; b++) {
            double d = col[a][0] * col[b][0] + col[a][1] * col[b][1] + col[a][2] * col[b][2];
            if (fabs(d) > 1e-6 * len[0] * len[0]) return 0;
        }
    return len[0];
}

/* ---- graphics state ---- */

static void apply_ctm(pbrt_conv *c, const pbrt_directive *d, const pbrt_mat4 *t, int replace)
{
    if (c->active_end_only) return; /* only the end of a motion: we render the start */
    c->gs.ctm = replace ? *t : pbrt_mat_mul(&c->gs.ctm, t);
}

static pm_status push_state(pbrt_conv *c, pm_error *err)
{
    if (c->depth >= 4096) return pm_error_set(err, PM_ERR_INVALID, "", "AttributeBegin nested more than 4096 deep");
    if (c->depth == c->stack_cap) {
        int cap = c->stack_cap ? 2 * c->stack_cap : 16;
        pbrt_gstate *n = realloc(c->stack, (size_t)cap * sizeof *n);
        if (!n) return pm_error_set(err, PM_ERR_NOMEM, "", "out of memory");
        c->stack = n;
        c->stack_cap = cap;
    }
    c->stack[c->depth++] = c->gs;
    return PM_OK;
}

static void pop_state(pbrt_conv *c, const pbrt_directive *d, int transform_only)
{
    if (c->depth == 0) {
        pbrt_note(c, d, "%s without a matching begin: ignored", d->name);
        return;
    }
    pbrt_gstate g = c->stack[--c->depth];
    if (transform_only) c->gs.ctm = g.ctm;
    else c->gs = g;
}

static pbrt_mat4 rotation(double deg, double x, double y, double z)
{
    pbrt_mat4 m;
    pbrt_mat_identity(&m);
    double len = sqrt(x * x + y * y + z * z);
    if (!(len > 0)) return m;
    x /= len, y /= len, z /= len;
    double th = deg * M_PI / 180, s = sin(th), co = cos(th), t = 1 - co;
    m.m[0][0] = x * x * t + co, m.m[0][1] = x * y * t - z * s, m.m[0][2] = x * z * t + y * s;
    m.m[1][0] = y * x * t + z * s, m.m[1][1] = y * y * t + co, m.m[1][2] = y * z * t - x * s;
    m.m[2][0] = z * x * t - y * s, m.m[2][1] = z * y * t + x * s, m.m[2][2] = z * z * t + co;
    return m;
}

/* pbrt's LookAt: camera-from-world with x = up × dir, y = dir × x, z = dir. */
static int look_at(const double *v, pbrt_mat4 *out)
{
    double dir[3] = {v[3] - v[0], v[4] - v[1], v[5] - v[2]}, up[3] = {v[6], v[7], v[8]};
    double dl = sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
    double ul = sqrt(up[0] * up[0] + up[1] * up[1] + up[2] * up[2]);
    if (!(dl > 0) || !(ul > 0)) return -1;
    for (int i = 0; i < 3; i++) dir[i] /= dl, up[i] /= ul;
    double right[3] = {up[1] * dir[2] - up[2] * dir[1], up[2] * dir[0] - up[0] * dir[2], up[0] * dir[1] - up[1] * dir[0]};
    double rl = sqrt(right[0] * right[0] + right[1] * right[1] + right[2] * right[2]);
    if (!(rl > 1e-9)) return -1;
    for (int i = 0; i < 3; i++) right[i] /= rl;
    double nup[3] = {dir[1] * right[2] - dir[2] * right[1], dir[2] * right[0] - dir[0] * right[2],
                     dir[0] * right[1] - dir[1] * right[0]};
    pbrt_mat4 cam_to_world;
    pbrt_mat_identity(&cam_to_world);
    for (int i = 0; i < 3; i++) {
        cam_to_world.m[i][0] = right[i];
        cam_to_world.m[i][1] = nup[i];
        cam_to_world.m[i][2] = dir[i];
        cam_to_world.m[i][3] = v[i];
    }
    return pbrt_mat_inverse(&cam_to_world, out);
}

static pm_status named_coordsys(pbrt_conv *c, const char *name, const pbrt_mat4 *m, pm_error *err)
{
    for (int i = 0; i < c->ncoordsys; i++)
        if (!strcmp(c->coordsys[i].name, name)) {
            c->coordsys[i].m = *m;
            return PM_OK;
        }
    if (c->ncoordsys >= 10000) return pm_error_set(err, PM_ERR_TOO_LARGE, "", "more than 10000 coordinate systems");
    void *n = realloc(c->coordsys, (size_t)(c->ncoordsys + 1) * sizeof *c->coordsys);
    if (!n) return pm_error_set(err, PM_ERR_NOMEM, "", "out of memory");
    c->coordsys = n;
    snprintf(c->coordsys[c->ncoordsys].name, sizeof c->coordsys[0].name, "%s", name);
    c->coordsys[c->ncoordsys++].m = *m;
    return PM_OK;
}

/* ---- camera, film, sampler, integrator ---- */

static void fix_mirror(pbrt_conv *c)
{
    if (c->mirror_fixed) return;
    c->mirror_fixed = 1;
    const pbrt_mat4 *cam = &c->cam_ctm;
    c->mirror = pbrt_mat_det3(cam) > 0 ? -1 : 1;
}

static pm_status camera(pbrt_conv *c, pbrt_directive *d, pm_error *err)
{
    if (strcmp(d->args[0], "perspective"))
        pbrt_note(c, d, "Camera \"%s\" is not supported: rendered as a perspective camera", d->args[0]);
    c->has_camera = 1;
    c->cam_ctm = c->gs.ctm;
    pbrt_mat4 inv;
    if (pbrt_mat_inverse(&c->cam_ctm, &inv) != 0)
        return pm_error_set(err, PM_ERR_INVALID, "", "%s:%d: Camera: the transform is singular", d->file, d->line);
    c->fov = pbrt_float(d, "fov", 90);
    if (!(c->fov > 0 && c->fov < 180)) {
        pbrt_note(c, d, "Camera: fov %g is out of range: 90 used", c->fov);
        c->fov = 90;
    }
    c->lensradius = pbrt_float(d, "lensradius", 0);
    c->focaldistance = pbrt_float(d, "focaldistance", 1e6);
    pbrt_note_unused(c, d, "Camera");
    return named_coordsys(c, "camera", &inv, err);
}

static void film(pbrt_conv *c, pbrt_directive *d)
{
    c->xres = pbrt_int(d, "xresolution", c->xres);
    c->yres = pbrt_int(d, "yresolution", c->yres);
    const char *fn = pbrt_string(d, "filename", NULL);
    if (fn) snprintf(c->rep->film_filename, sizeof c->rep->film_filename, "%s", fn);
    pbrt_param *p = pbrt_find(d, "cropwindow");
    if (p && p->kind == PBRT_V_NUM && p->n == 4) {
        memcpy(c->crop, p->num, sizeof c->crop);
        c->has_crop = 1;
    }
    pbrt_find(d, "diagonal"); /* the sensor size of the realistic camera: no effect here */
    pbrt_note_unused(c, d, "Film");
}

static const char *integrator_map(const char *pbrt)
{
    static const char *const same[][2] = {{"path", "path"},   {"volpath", "path"}, {"bdpt", "path"},
                                          {"mlt", "path"},    {"pssmlt", "path"},  {"whitted", "path"},
                                          {"sppm", "sppm"},   {"directlighting", "direct"},
                                          {"lightpath", "path"}, {"randomwalk", "path"}, {"simplepath", "path"}};
    for (size_t i = 0; i < sizeof same / sizeof same[0]; i++)
        if (!strcmp(same[i][0], pbrt)) return same[i][1];
    return NULL;
}

static void integrator(pbrt_conv *c, pbrt_directive *d)
{
    json_t *render = json_object_get(c->root, "render");
    const char *ours = integrator_map(d->args[0]);
    if (!ours) {
        pbrt_note(c, d, "Integrator \"%s\" is not supported: the path tracer is used", d->args[0]);
        ours = "path";
    } else if (strcmp(ours, d->args[0]) && strcmp(d->args[0], "volpath")) {
        pbrt_note(c, d, "Integrator \"%s\" is not available: our \"%s\" integrator is used", d->args[0], ours);
    }
    json_object_set_new(render, "integrator", json_string(ours));
    int md = pbrt_int(d, "maxdepth", 5);
    if (md < 1) md = 1;
    if (md > 1024) md = 1024;
    json_object_set_new(render, "max_depth", json_integer(md));
    pbrt_find(d, "regularize");
    pbrt_note_unused(c, d, "Integrator");
}

/* ---- lights ---- */

static double luminance(const double rgb[3]) { return 0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2]; }

static json_t *rgb_json(const double v[3]) { return json_pack("[f,f,f]", v[0], v[1], v[2]); }

static void clamp_rgb(double v[3], double hi)
{
    for (int i = 0; i < 3; i++) v[i] = !(v[i] > 0) ? 0 : v[i] > hi ? hi : v[i];
}

static void normalize3(double v[3])
{
    double l = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    if (l > 0)
        for (int i = 0; i < 3; i++) v[i] /= l;
}

/* Euler angles (degrees; R = Rz Ry Rx, our transform's order) of a rotation matrix. */
static void euler_xyz(const double r[3][3], double out[3])
{
    double sy = -r[2][0];
    if (sy > 1) sy = 1;
    if (sy < -1) sy = -1;
    double y = asin(sy), x, z;
    if (fabs(sy) < 0.999999) {
        x = atan2(r[2][1], r[2][2]);
        z = atan2(r[1][0], r[0][0]);
    } else {
        x = atan2(-r[1][2], r[1][1]);
        z = 0;
    }
    out[0] = x * 180 / M_PI, out[1] = y * 180 / M_PI, out[2] = z * 180 / M_PI;
}

static pm_status infinite_light(pbrt_conv *c, pbrt_directive *d, json_t *l, double scale, pm_error *err)
{
    const char *map = pbrt_string(d, "filename", NULL);
    if (!map) map = pbrt_string(d, "mapname", NULL);
    double L[3] = {1, 1, 1};
    int hasL = pbrt_rgb(c, d, "L", L, L);
    json_object_set_new(l, "type", json_string("environment"));
    if (!map) {
        for (int i = 0; i < 3; i++) L[i] *= scale;
        clamp_rgb(L, 1e9);
        json_object_set_new(l, "radiance", rgb_json(L));
        return PM_OK;
    }
    if (hasL && (L[0] != 1 || L[1] != 1 || L[2] != 1))
        pbrt_note(c, d, "LightSource \"infinite\": L together with an image is not supported: the image alone is used");
    char name[300];
    pm_status st = pbrt_copy_file(c, d, map, name, sizeof name, err);
    if (st != PM_OK) return st;
    json_object_set_new(l, "file", json_string(name));
    json_object_set_new(l, "scale", json_real(scale));
    /* pbrt-v3's map is a lat-long image in the light's frame: texel (u, v) looks at
     * θ = π·v from +z and φ = 2π·u from +x toward +y. Ours (the environment light) looks at
     * θ = π·v from +y and φ = 2π·u from -z toward +x. The same texel is the direction
     * w_pbrt = A·w_ours with A = [[0,0,-1],[1,0,0],[0,1,0]] (a reflection), so the rotation of
     * our environment is R = W·A, W our world from the light's frame (the mirror times the
     * CTM). With the mirror, R is a proper rotation; without it (a file that mirrors its own
     * camera) R is not, and the map would show mirrored. */
    pbrt_mat4 w = pbrt_world_from(c, &c->gs.ctm);
    double r[3][3], s = pbrt_similarity_scale(&w);
    if (!(s > 0)) {
        pbrt_note(c, d, "LightSource \"infinite\": the transform is not a rotation: its rotation part is used");
        s = 1;
    }
    for (int i = 0; i < 3; i++) {
        r[i][0] = w.m[i][1] / s;
        r[i][1] = w.m[i][2] / s;
        r[i][2] = -w.m[i][0] / s;
    }
    double det = r[0][0] * (r[1][1] * r[2][2] - r[1][2] * r[2][1]) - r[0][1] * (r[1][0] * r[2][2] - r[1][2] * r[2][0]) +
                 r[0][2] * (r[1][0] * r[2][1] - r[1][1] * r[2][0]);
    if (det < 0) {
        pbrt_note(c, d, "LightSource \"infinite\": the file mirrors its camera: the environment map shows mirrored");
        for (int i = 0; i < 3; i++) r[i][0] = -r[i][0];
    }
    pbrt_note(c, d, "LightSource \"infinite\": the map is read as a lat-long image (pbrt-v3); pbrt-v4's square equal-area maps are not converted");
    double e[3];
    euler_xyz(r, e);
    json_t *xf = json_object();
    json_object_set_new(xf, "rotate_deg", rgb_json(e));
    json_object_set_new(l, "transform", xf);
    return PM_OK;
}

static pm_status light_source(pbrt_conv *c, pbrt_directive *d, pm_error *err)
{
    fix_mirror(c);
    const char *type = d->args[0];
    double scale = pbrt_float(d, "scale", 1);
    double sc3[3] = {scale, scale, scale};
    pbrt_param *sp = pbrt_find(d, "scale");
    if (sp && sp->kind == PBRT_V_NUM && sp->n >= 3 && strcmp(sp->type, "float")) { /* v3: "rgb scale" */
        memcpy(sc3, sp->num, sizeof sc3);
        scale = luminance(sc3);
    }
    pbrt_mat4 w = pbrt_world_from(c, &c->gs.ctm);
    json_t *l = json_object();
    if (!l) return pm_error_set(err, PM_ERR_NOMEM, "", "out of memory");
    pm_status st = PM_OK;
    if (!strcmp(type, "point") || !strcmp(type, "spot") || !strcmp(type, "goniometric") || !strcmp(type, "projection")) {
        int spot = !strcmp(type, "spot");
        if (!spot && strcmp(type, "point"))
            pbrt_note(c, d, "LightSource \"%s\" is not supported: a point light of its intensity is used", type);
        double I[3] = {1, 1, 1}, from[3] = {0, 0, 0}, to[3] = {0, 0, 1}, pos[3], dir[3];
        pbrt_rgb(c, d, "I", I, I);
        pbrt_param *p;
        if ((p = pbrt_find(d, "from")) && p->kind == PBRT_V_NUM && p->n >= 3) memcpy(from, p->num, sizeof from);
        if ((p = pbrt_find(d, "to")) && p->kind == PBRT_V_NUM && p->n >= 3) memcpy(to, p->num, sizeof to);
        for (int i = 0; i < 3; i++) I[i] *= sc3[i];
        double cone = pbrt_float(d, "coneangle", 30), delta = pbrt_float(d, "conedelta", 5);
        double power = pbrt_float(d, "power", -1);
        if (power > 0 && luminance(I) > 0) {
            /* pbrt-v4: scale so that the emitted power is "power" */
            double ct = cos(cone * M_PI / 180), cs = cos((cone - delta) * M_PI / 180);
            double k = spot ? 2 * M_PI * ((1 - cs) + (cs - ct) / 2) : 4 * M_PI;
            double f = power / (k * luminance(I));
            for (int i = 0; i < 3; i++) I[i] *= f;
        }
        clamp_rgb(I, 1e15);
        pbrt_xform_point(&w, from, pos);
        json_object_set_new(l, "type", json_string(spot ? "spot" : "point"));
        json_object_set_new(l, "position", rgb_json(pos));
        json_object_set_new(l, "intensity", rgb_json(I));
        if (spot) {
            double v[3] = {to[0] - from[0], to[1] - from[1], to[2] - from[2]};
            pbrt_xform_vector(&w, v, dir);
            normalize3(dir);
            if (!(cone > 0)) cone = 30;
            if (cone > 90) cone = 90;
            double inner = cone - delta;
            if (inner < 0) inner = 0;
            json_object_set_new(l, "direction", rgb_json(dir));
            json_object_set_new(l, "outer_deg", json_real(cone));
            json_object_set_new(l, "inner_deg", json_real(inner));
        } else {
            pbrt_find(d, "coneangle"), pbrt_find(d, "conedelta");
        }
    } else if (!strcmp(type, "distant")) {
        double L[3] = {1, 1, 1}, from[3] = {0, 0, 0}, to[3] = {0, 0, 1}, dir[3];
        pbrt_rgb(c, d, "L", L, L);
        pbrt_param *p;
        if ((p = pbrt_find(d, "from")) && p->kind == PBRT_V_NUM && p->n >= 3) memcpy(from, p->num, sizeof from);
        if ((p = pbrt_find(d, "to")) && p->kind == PBRT_V_NUM && p->n >= 3) memcpy(to, p->num, sizeof to);
        for (int i = 0; i < 3; i++) L[i] *= sc3[i];
        double E = pbrt_float(d, "illuminance", -1);
        if (E > 0 && luminance(L) > 0) {
            double f = E / luminance(L);
            for (int i = 0; i < 3; i++) L[i] *= f;
        }
        clamp_rgb(L, 1e15);
        double v[3] = {to[0] - from[0], to[1] - from[1], to[2] - from[2]};
        pbrt_xform_vector(&w, v, dir);
        normalize3(dir);
        if (!(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2] > 0.5)) dir[0] = 0, dir[1] = -1, dir[2] = 0;
        json_object_set_new(l, "type", json_string("directional"));
        json_object_set_new(l, "direction", rgb_json(dir));
        json_object_set_new(l, "irradiance", rgb_json(L));
    } else if (!strcmp(type, "infinite")) {
        st = infinite_light(c, d, l, scale, err);
        /* our scenes hold one environment light: uniform ones add up, a second image is dropped */
        json_t *prev = NULL;
        for (size_t i = 0; i < json_array_size(c->lights) && !prev; i++)
            if (!strcmp(json_string_value(json_object_get(json_array_get(c->lights, i), "type")), "environment"))
                prev = json_array_get(c->lights, i);
        if (st == PM_OK && prev) {
            json_t *a = json_object_get(prev, "radiance"), *b = json_object_get(l, "radiance");
            if (a && b) {
                for (size_t k = 0; k < 3; k++)
                    json_array_set_new(a, k, json_real(json_number_value(json_array_get(a, k)) + json_number_value(json_array_get(b, k))));
                pbrt_note(c, d, "LightSource \"infinite\": a second uniform environment is added to the first");
            } else {
                pbrt_note(c, d, "LightSource \"infinite\": only one environment light per scene: this one is skipped");
            }
            pbrt_note_unused(c, d, "LightSource");
            json_decref(l);
            return PM_OK;
        }
    } else {
        pbrt_note(c, d, "LightSource \"%s\" is not supported: skipped", type);
        json_decref(l);
        return PM_OK;
    }
    if (st != PM_OK) {
        json_decref(l);
        return st;
    }
    json_array_append_new(c->lights, l);
    pbrt_note_unused(c, d, "LightSource");
    return PM_OK;
}

static void area_light(pbrt_conv *c, pbrt_directive *d)
{
    if (strcmp(d->args[0], "diffuse") && strcmp(d->args[0], "area"))
        pbrt_note(c, d, "AreaLightSource \"%s\" is not supported: a diffuse emitter is used", d->args[0]);
    double L[3] = {1, 1, 1};
    pbrt_rgb(c, d, "L", L, L);
    double scale = pbrt_float(d, "scale", 1);
    for (int i = 0; i < 3; i++) L[i] *= scale;
    clamp_rgb(L, 1e9);
    memcpy(c->gs.area_L, L, sizeof L);
    c->gs.area = 1;
    c->gs.area_twosided = pbrt_bool(d, "twosided", 0);
    c->gs.area_file = d->file;
    c->gs.area_line = d->line;
    if (c->gs.area_twosided) pbrt_note(c, d, "AreaLightSource: \"twosided\" is not supported: emits on the front side only");
    if (pbrt_find(d, "power")) pbrt_note(c, d, "AreaLightSource: \"power\" is not supported: L and scale are used as given");
    pbrt_note_unused(c, d, "AreaLightSource");
}

/* ---- object instancing ---- */

static pbrt_object *find_object(pbrt_conv *c, const char *name)
{
    for (int i = 0; i < c->nobjects; i++)
        if (!strcmp(c->objects[i].name, name)) return &c->objects[i];
    return NULL;
}

static pm_status copy_directive(const pbrt_directive *s, pbrt_directive *d, pm_error *err)
{
    *d = *s;
    d->params = calloc((size_t)(s->nparams ? s->nparams : 1), sizeof *d->params);
    if (!d->params) return pm_error_set(err, PM_ERR_NOMEM, "", "out of memory");
    for (int i = 0; i < s->nparams; i++) {
        pbrt_param *p = &d->params[i];
        *p = s->params[i];
        p->num = NULL, p->str = NULL;
        if (s->params[i].num) {
            if (!(p->num = malloc((s->params[i].n ? s->params[i].n : 1) * sizeof *p->num))) goto nomem;
            memcpy(p->num, s->params[i].num, s->params[i].n * sizeof *p->num);
        }
        if (s->params[i].str) {
            if (!(p->str = calloc(s->params[i].n ? s->params[i].n : 1, sizeof *p->str))) goto nomem;
            for (size_t k = 0; k < s->params[i].n; k++)
                if (!(p->str[k] = strdup(s->params[i].str[k]))) goto nomem;
        }
    }
    return PM_OK;
nomem:
    return pm_error_set(err, PM_ERR_NOMEM, "", "out of memory"); /* freed with the object */
}

static void free_directive_copy(pbrt_directive *d)
{
    for (int i = 0; i < d->nparams; i++) {
        free(d->params[i].num);
        if (d->params[i].str)
            for (size_t k = 0; k < d->params[i].n; k++) free(d->params[i].str[k]);
        free(d->params[i].str);
    }
    free(d->params);
}

static pm_status object_shape(pbrt_conv *c, pbrt_directive *d, pm_error *err)
{
    pbrt_object *o = &c->objects[c->cur_object];
    if (o->nshapes >= 100000) return pm_error_set(err, PM_ERR_TOO_LARGE, "", "%s:%d: more than 100000 shapes in one object", d->file, d->line);
    pbrt_shape_rec *n = realloc(o->shapes, (size_t)(o->nshapes + 1) * sizeof *n);
    if (!n) return pm_error_set(err, PM_ERR_NOMEM, "", "out of memory");
    o->shapes = n;
    pbrt_shape_rec *r = &o->shapes[o->nshapes];
    memset(r, 0, sizeof *r);
    snprintf(r->file, sizeof r->file, "%s", d->file);
    pm_status st = copy_directive(d, &r->d, err);
    r->d.file = r->file;
    r->gs = c->gs;
    o->nshapes++;
    return st;
}

static pm_status object_instance(pbrt_conv *c, pbrt_directive *d, pm_error *err)
{
    pbrt_object *o = find_object(c, d->args[0]);
    if (!o) {
        pbrt_note(c, d, "ObjectInstance \"%s\": no such object: skipped", d->args[0]);
        return PM_OK;
    }
    for (int i = 0; i < o->nshapes; i++) {
        pbrt_shape_rec *r = &o->shapes[i];
        r->d.file = r->file; /* the array may have moved since the copy was made */
        pbrt_gstate gs = r->gs;
        gs.ctm = pbrt_mat_mul(&c->gs.ctm, &r->gs.ctm);
        for (int k = 0; k < r->d.nparams; k++) r->d.params[k].used = 0;
        pm_status st = pbrt_shape(c, &r->d, &gs, err);
        if (st != PM_OK) return st;
    }
    return PM_OK;
}

/* ---- dispatch ---- */

static pm_status handle(void *ctx, pbrt_directive *d, pm_error *err)
{
    pbrt_conv *c = ctx;
    const char *n = d->name;
    pbrt_mat4 t;
    pbrt_mat_identity(&t);
    if (!strcmp(n, "Translate")) {
        for (int i = 0; i < 3; i++) t.m[i][3] = d->nums[i];
        apply_ctm(c, d, &t, 0);
    } else if (!strcmp(n, "Scale")) {
        for (int i = 0; i < 3; i++) t.m[i][i] = d->nums[i];
        apply_ctm(c, d, &t, 0);
    } else if (!strcmp(n, "Rotate")) {
        t = rotation(d->nums[0], d->nums[1], d->nums[2], d->nums[3]);
        apply_ctm(c, d, &t, 0);
    } else if (!strcmp(n, "LookAt")) {
        if (look_at(d->nums, &t) != 0)
            return pm_error_set(err, PM_ERR_INVALID, "", "%s:%d: LookAt: the eye equals the target or up is parallel to the view",
                                d->file, d->line);
        apply_ctm(c, d, &t, 0);
    } else if (!strcmp(n, "Transform") || !strcmp(n, "ConcatTransform")) {
        /* pbrt's matrices are given column by column (the transpose of row-major) */
        for (int i = 0; i < 4; i++)
            for (int j = 0; j < 4; j++) t.m[i][j] = d->nums[j * 4 + i];
        apply_ctm(c, d, &t, n[0] == 'T');
    } else if (!strcmp(n, "CoordinateSystem")) {
        return named_coordsys(c, d->args[0], &c->gs.ctm, err);
    } else if (!strcmp(n, "CoordSysTransform")) {
        int found = 0;
        for (int i = 0; i < c->ncoordsys && !found; i++)
            if (!strcmp(c->coordsys[i].name, d->args[0])) {
                apply_ctm(c, d, &c->coordsys[i].m, 1);
                found = 1;
            }
        if (!found) pbrt_note(c, d, "CoordSysTransform \"%s\": no such coordinate system: ignored", d->args[0]);
    } else if (!strcmp(n, "ReverseOrientation")) {
        c->gs.reverse = !c->gs.reverse;
    } else if (!strcmp(n, "AttributeBegin") || !strcmp(n, "TransformBegin")) {
        return push_state(c, err);
    } else if (!strcmp(n, "AttributeEnd") || !strcmp(n, "TransformEnd")) {
        pop_state(c, d, n[0] == 'T');
    } else if (!strcmp(n, "WorldBegin")) {
        fix_mirror(c);
        pbrt_mat_identity(&c->gs.ctm);
        return named_coordsys(c, "world", &c->gs.ctm, err);
    } else if (!strcmp(n, "WorldEnd") || !strcmp(n, "Accelerator")) {
        /* nothing to do (the acceleration structure is ours) */
    } else if (!strcmp(n, "Camera")) {
        return camera(c, d, err);
    } else if (!strcmp(n, "Film")) {
        film(c, d);
    } else if (!strcmp(n, "Sampler")) {
        json_object_set_new(json_object_get(c->root, "render"), "spp", json_integer(pbrt_int(d, "pixelsamples", 16) < 1 ? 1 : pbrt_int(d, "pixelsamples", 16)));
        pbrt_find(d, "seed");
        pbrt_find(d, "jitter");
        pbrt_find(d, "dimensions");
        pbrt_find(d, "randomization");
        pbrt_note_unused(c, d, "Sampler");
    } else if (!strcmp(n, "Integrator")) {
        integrator(c, d);
    } else if (!strcmp(n, "PixelFilter")) {
        if (strcmp(d->args[0], "box")) pbrt_note(c, d, "PixelFilter \"%s\" is not supported: a box filter is used", d->args[0]);
    } else if (!strcmp(n, "ColorSpace")) {
        if (strcmp(d->args[0], "srgb")) pbrt_note(c, d, "ColorSpace \"%s\" is not supported: sRGB primaries are assumed", d->args[0]);
    } else if (!strcmp(n, "Option")) {
        for (int i = 0; i < d->nparams; i++) pbrt_note(c, d, "Option \"%s\" is not supported: ignored", d->params[i].name);
    } else if (!strcmp(n, "Attribute")) {
        pbrt_note(c, d, "Attribute \"%s\" (default parameters) is not supported: ignored", d->args[0]);
    } else if (!strcmp(n, "MakeNamedMedium") || !strcmp(n, "MediumInterface")) {
        pbrt_note(c, d, "%s: participating media are not supported: ignored (surfaces render as in vacuum)", n);
    } else if (!strcmp(n, "TransformTimes")) {
        pbrt_note(c, d, "TransformTimes: motion blur is not supported: the scene at the start time is rendered");
    } else if (!strcmp(n, "ActiveTransform")) {
        c->active_end_only = !strcmp(d->args[0], "EndTime");
        if (strcmp(d->args[0], "All"))
            pbrt_note(c, d, "ActiveTransform %s: motion blur is not supported: only the start-time transforms are used",
                      d->args[0]);
    } else if (!strcmp(n, "LightSource")) {
        return light_source(c, d, err);
    } else if (!strcmp(n, "AreaLightSource")) {
        area_light(c, d);
    } else if (!strcmp(n, "Material")) {
        return pbrt_material(c, d, d->args[0], NULL, err);
    } else if (!strcmp(n, "MakeNamedMaterial")) {
        const char *type = pbrt_string(d, "type", NULL);
        if (!type) {
            pbrt_note(c, d, "MakeNamedMaterial \"%s\" has no \"string type\": diffuse is used", d->args[0]);
            type = "diffuse";
        }
        return pbrt_material(c, d, type, d->args[0], err);
    } else if (!strcmp(n, "NamedMaterial")) {
        int found = 0;
        for (int i = 0; i < c->nnamed_mats && !found; i++)
            if (!strcmp(c->named_mats[i].pbrt_name, d->args[0])) {
                snprintf(c->gs.material, sizeof c->gs.material, "%s", c->named_mats[i].name);
                found = 1;
            }
        if (!found) {
            pbrt_note(c, d, "NamedMaterial \"%s\": no such material: the default diffuse material is used", d->args[0]);
            c->gs.material[0] = '\0';
        }
    } else if (!strcmp(n, "Texture")) {
        return pbrt_texture_directive(c, d, err);
    } else if (!strcmp(n, "ObjectBegin")) {
        if (c->cur_object >= 0)
            return pm_error_set(err, PM_ERR_INVALID, "", "%s:%d: ObjectBegin inside another ObjectBegin", d->file, d->line);
        pm_status st = push_state(c, err);
        if (st != PM_OK) return st;
        pbrt_object *o = find_object(c, d->args[0]);
        if (o) {
            pbrt_note(c, d, "ObjectBegin \"%s\": redefined: the new definition replaces the old", d->args[0]);
            for (int i = 0; i < o->nshapes; i++) free_directive_copy(&o->shapes[i].d);
            free(o->shapes);
            o->shapes = NULL;
            o->nshapes = 0;
        } else {
            if (c->nobjects >= 100000) return pm_error_set(err, PM_ERR_TOO_LARGE, "", "more than 100000 objects");
            pbrt_object *no = realloc(c->objects, (size_t)(c->nobjects + 1) * sizeof *no);
            if (!no) return pm_error_set(err, PM_ERR_NOMEM, "", "out of memory");
            c->objects = no;
            o = &c->objects[c->nobjects++];
            memset(o, 0, sizeof *o);
            snprintf(o->name, sizeof o->name, "%s", d->args[0]);
        }
        c->cur_object = (int)(o - c->objects);
    } else if (!strcmp(n, "ObjectEnd")) {
        if (c->cur_object < 0) {
            pbrt_note(c, d, "ObjectEnd without ObjectBegin: ignored");
            return PM_OK;
        }
        c->cur_object = -1;
        pop_state(c, d, 0);
    } else if (!strcmp(n, "ObjectInstance")) {
        if (c->cur_object >= 0)
            return pm_error_set(err, PM_ERR_INVALID, "", "%s:%d: ObjectInstance inside ObjectBegin", d->file, d->line);
        fix_mirror(c);
        return object_instance(c, d, err);
    } else if (!strcmp(n, "Shape")) {
        fix_mirror(c);
        if (c->cur_object >= 0) return object_shape(c, d, err);
        return pbrt_shape(c, d, &c->gs, err);
    }
    return PM_OK;
}

/* ---- the result ---- */

void pm_import_tidy_json(json_t *v)
{
    if (json_is_real(v) && json_real_value(v) == 0) {
        json_real_set(v, 0.0);
    } else if (json_is_object(v)) {
        const char *k;
        json_t *c;
        json_object_foreach(v, k, c) pm_import_tidy_json(c);
    } else if (json_is_array(v)) {
        size_t i;
        json_t *c;
        json_array_foreach(v, i, c) pm_import_tidy_json(c);
    }
}

static pm_status finish(pbrt_conv *c, pm_error *err)
{
    fix_mirror(c);
    json_t *root = c->root;
    /* camera: pbrt's camera space mirrored into ours (see the top of the file) */
    pbrt_mat4 inv;
    if (pbrt_mat_inverse(&c->cam_ctm, &inv) != 0) pbrt_mat_identity(&inv);
    pbrt_mat4 w = pbrt_world_from(c, &inv);
    double o[3] = {0, 0, 0}, z[3] = {0, 0, 1}, y[3] = {0, 1, 0}, pos[3], at[3], up[3];
    pbrt_xform_point(&w, o, pos);
    pbrt_xform_point(&w, z, at);
    pbrt_xform_vector(&w, y, up);
    double fov = c->fov;
    if (c->yres > c->xres) /* pbrt's fov spans the shorter side: here the horizontal one */
        fov = 2 * atan(tan(fov * M_PI / 360) * (double)c->yres / c->xres) * 180 / M_PI;
    json_t *cam = json_pack("{s:[f,f,f],s:[f,f,f],s:[f,f,f],s:f}", "position", pos[0], pos[1], pos[2], "look_at", at[0],
                            at[1], at[2], "up", up[0], up[1], up[2], "fov_y_deg", fov);
    if (!cam) return pm_error_set(err, PM_ERR_NOMEM, "", "out of memory");
    if (c->lensradius > 0) {
        json_object_set_new(cam, "aperture_radius", json_real(c->lensradius));
        json_object_set_new(cam, "focus_distance", json_real(c->focaldistance));
    }
    json_object_set_new(root, "camera", cam);
    json_object_set_new(root, "image", json_pack("{s:i,s:i}", "width", c->xres, "height", c->yres));
    if (c->has_crop) {
        int x0 = (int)ceil(c->xres * fmin(c->crop[0], c->crop[1])), x1 = (int)ceil(c->xres * fmax(c->crop[0], c->crop[1]));
        int y0 = (int)ceil(c->yres * fmin(c->crop[2], c->crop[3])), y1 = (int)ceil(c->yres * fmax(c->crop[2], c->crop[3]));
        if (x0 < 0) x0 = 0;
        if (y0 < 0) y0 = 0;
        if (x1 > c->xres) x1 = c->xres;
        if (y1 > c->yres) y1 = c->yres;
        if (x1 > x0 && y1 > y0)
            json_object_set_new(json_object_get(root, "render"), "region",
                                json_pack("{s:i,s:i,s:i,s:i}", "x0", x0, "y0", y0, "x1", x1, "y1", y1));
    }
    if (!c->has_camera) pm_import_add_note(c->rep, "", 0, "the file has no Camera: pbrt's default (at the origin looking along +z, fov 90) is used");
    if (json_array_size(c->lights) == 0) {
        int emissive = 0;
        const char *k;
        json_t *v;
        json_object_foreach(c->materials, k, v) emissive |= json_object_get(v, "emission") != NULL;
        if (!emissive) pm_import_add_note(c->rep, "", 0, "the scene has no lights: it will render black (and our format needs a light)");
    }
    json_object_set_new(root, "description", json_string("imported from a pbrt scene by photon import"));
    c->rep->nmeshes = c->nmeshes;
    c->rep->ntriangles = c->ntriangles;
    return PM_OK;
}

static void conv_free(pbrt_conv *c)
{
    free(c->stack);
    free(c->named_mats);
    free(c->emits);
    for (int i = 0; i < c->ntextures; i++) json_decref(c->textures[i].value);
    free(c->textures);
    free(c->coordsys);
    for (int i = 0; i < c->nobjects; i++) {
        for (int k = 0; k < c->objects[i].nshapes; k++) free_directive_copy(&c->objects[i].shapes[k].d);
        free(c->objects[i].shapes);
    }
    free(c->objects);
    json_decref(c->root);
}

static pm_status conv_init(pbrt_conv *c, const pm_import_options *opt, const char *base_dir, pm_import_report *rep,
                           pm_error *err)
{
    memset(c, 0, sizeof *c);
    c->rep = rep;
    c->out_dir = opt ? opt->out_dir : NULL;
    c->prefix = opt && opt->prefix ? opt->prefix : "scene";
    c->base_dir = base_dir;
    c->cur_object = -1;
    c->mirror = -1;
    c->fov = 90;
    c->focaldistance = 1e6;
    c->xres = 1280, c->yres = 720; /* pbrt-v4's defaults (v3: 640 x 480) */
    pbrt_mat_identity(&c->gs.ctm);
    pbrt_mat_identity(&c->cam_ctm);
    c->root = json_object();
    c->materials = json_object();
    c->shapes = json_array();
    c->lights = json_array();
    if (!c->root || !c->materials || !c->shapes || !c->lights) {
        json_decref(c->materials), json_decref(c->shapes), json_decref(c->lights);
        return pm_error_set(err, PM_ERR_NOMEM, "", "out of memory");
    }
    json_object_set_new(c->root, "materials", c->materials);
    json_object_set_new(c->root, "shapes", c->shapes);
    json_object_set_new(c->root, "lights", c->lights);
    json_object_set_new(c->root, "render", json_pack("{s:s,s:i,s:i}", "integrator", "path", "spp", 16, "max_depth", 5));
    return PM_OK;
}

static pm_status run(const char *path, const char *text, size_t len, const char *name, const char *base_dir,
                     const pm_import_options *opt, json_t **scene, pm_import_report *rep, pm_error *err)
{
    *scene = NULL;
    pm_error_clear(err);
    pbrt_conv c;
    pm_status st = conv_init(&c, opt, base_dir, rep, err);
    if (st != PM_OK) return st;
    st = path ? pbrt_parse_file(path, base_dir, handle, &c, err) : pbrt_parse_text(text, len, name, base_dir, handle, &c, err);
    if (st == PM_OK) st = finish(&c, err);
    if (st == PM_OK) {
        pm_import_tidy_json(c.root);
        *scene = c.root;
        c.root = NULL;
    }
    conv_free(&c);
    return st;
}

pm_status pm_import_pbrt_text(const char *text, size_t len, const char *name, const char *base_dir,
                              const pm_import_options *opt, json_t **scene, pm_import_report *rep, pm_error *err)
{
    return run(NULL, text, len, name ? name : "<text>", base_dir, opt, scene, rep, err);
}

pm_status pm_import_pbrt(const char *path, const pm_import_options *opt, json_t **scene, pm_import_report *rep,
                         pm_error *err)
{
    char real[PATH_MAX], dir[PATH_MAX];
    if (!realpath(path, real)) {
        *scene = NULL;
        return pm_error_set(err, PM_ERR_NOT_FOUND, "", "cannot open \"%s\"", path);
    }
    snprintf(dir, sizeof dir, "%s", real);
    return run(real, NULL, 0, NULL, dirname(dir), opt, scene, rep, err);
}

pm_import_kind pm_import_kind_of(const char *path)
{
    const char *dot = strrchr(path, '.');
    if (!dot || strchr(dot, '/')) return PM_IMPORT_NONE;
    if (!strcasecmp(dot, ".pbrt")) return PM_IMPORT_PBRT;
    if (!strcasecmp(dot, ".gltf") || !strcasecmp(dot, ".glb")) return PM_IMPORT_GLTF;
    return PM_IMPORT_NONE;
}

pm_status pm_import_file(const char *path, const pm_import_options *opt, json_t **scene, pm_import_report *rep,
                         pm_error *err)
{
    switch (pm_import_kind_of(path)) {
    case PM_IMPORT_PBRT: return pm_import_pbrt(path, opt, scene, rep, err);
    case PM_IMPORT_GLTF: return pm_import_gltf(path, opt, scene, rep, err);
    default:
        *scene = NULL;
        return pm_error_set(err, PM_ERR_INVALID, "", "\"%s\": not a .pbrt, .gltf or .glb file", path);
    }
}
