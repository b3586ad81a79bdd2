/* pbrt_material.c — pbrt materials, textures and colour values to ours. Every pbrt material
 * maps to the nearest of ours (the table in proto/scene.md, "Importing pbrt scenes"); colours
 * may be rgb, blackbody (reduced to RGB through the CIE 1931 observer), spectra (named metals
 * become our measured presets, other spectra their mean, with a note) or named textures
 * (imagemap → an image texture copied next to the scene, checkerboard → our checker, constant
 * and scale of constants → plain colours). */
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "pbrt_convert.h"
#include "pm_proto.h"

/* ---- colours ---- */

static double lobe(double x, double mu, double s1, double s2)
{
    double t = (x - mu) / (x < mu ? s1 : s2);
    return exp(-0.5 * t * t);
}

/* CIE 1931 colour matching functions, the multi-lobe fit of Wyman, Sloan and Shirley (2013). */
static void cie_xyz(double l, double out[3])
{
    out[0] = 1.056 * lobe(l, 599.8, 37.9, 31.0) + 0.362 * lobe(l, 442.0, 16.0, 26.7) - 0.065 * lobe(l, 501.1, 20.4, 26.2);
    out[1] = 0.821 * lobe(l, 568.8, 46.9, 40.5) + 0.286 * lobe(l, 530.9, 16.3, 31.1);
    out[2] = 1.217 * lobe(l, 437.0, 11.8, 36.0) + 0.681 * lobe(l, 459.0, 26.0, 13.8);
}

/* Linear sRGB of a blackbody at kelvin, scaled to luminance 1 (as pbrt-v4 normalises lights). */
void pbrt_blackbody_rgb(double kelvin, double out[3])
{
    if (!(kelvin > 100)) kelvin = 100;
    if (kelvin > 1e6) kelvin = 1e6;
    const double c1 = 2 * 6.62607015e-34 * 2.99792458e8 * 2.99792458e8, c2 = 6.62607015e-34 * 2.99792458e8 / 1.380649e-23;
    double xyz[3] = {0, 0, 0};
    for (double l = 360; l <= 830; l += 1) {
        double m = l * 1e-9, b = c1 / (m * m * m * m * m * (exp(c2 / (m * kelvin)) - 1)), cmf[3];
        cie_xyz(l, cmf);
        for (int i = 0; i < 3; i++) xyz[i] += b * cmf[i];
    }
    double r = 3.2404542 * xyz[0] - 1.5371385 * xyz[1] - 0.4985314 * xyz[2];
    double g = -0.9692660 * xyz[0] + 1.8760108 * xyz[1] + 0.0415560 * xyz[2];
    double bl = 0.0556434 * xyz[0] - 0.2040259 * xyz[1] + 1.0572252 * xyz[2];
    double y = xyz[1] > 0 ? xyz[1] : 1;
    out[0] = fmax(r / y, 0), out[1] = fmax(g / y, 0), out[2] = fmax(bl / y, 0);
}

static pbrt_texture *find_texture(pbrt_conv *c, const char *name)
{
    for (int i = c->ntextures - 1; i >= 0; i--)
        if (!strcmp(c->textures[i].name, name)) return &c->textures[i];
    return NULL;
}

/* The constant colour of a JSON colour value (a texture object: its checker's mean or grey). */
static void json_rgb(const json_t *v, double out[3])
{
    out[0] = out[1] = out[2] = 0.5;
    if (json_is_array(v)) {
        for (int i = 0; i < 3; i++) out[i] = json_number_value(json_array_get(v, (size_t)i));
        return;
    }
    const json_t *ch = json_object_get(v, "checker");
    if (ch)
        for (int i = 0; i < 3; i++)
            out[i] = 0.5 * (json_number_value(json_array_get(json_object_get(ch, "a"), (size_t)i)) +
                            json_number_value(json_array_get(json_object_get(ch, "b"), (size_t)i)));
}

int pbrt_rgb(pbrt_conv *c, pbrt_directive *d, const char *name, const double def[3], double out[3])
{
    double v[3] = {def[0], def[1], def[2]};
    pbrt_param *p = pbrt_find(d, name);
    if (!p) {
        memcpy(out, v, sizeof v);
        return 0;
    }
    const char *t = p->type;
    if ((!strcmp(t, "rgb") || !strcmp(t, "color")) && p->kind == PBRT_V_NUM && p->n >= 3) {
        memcpy(v, p->num, sizeof v);
    } else if (!strcmp(t, "float") && p->kind == PBRT_V_NUM && p->n >= 1) {
        v[0] = v[1] = v[2] = p->num[0];
    } else if (!strcmp(t, "blackbody") && p->kind == PBRT_V_NUM && p->n >= 1) {
        pbrt_blackbody_rgb(p->num[0], v);
        if (p->n >= 2) /* pbrt-v3: [temperature scale] */
            for (int i = 0; i < 3; i++) v[i] *= p->num[1];
    } else if (!strcmp(t, "spectrum") && p->kind == PBRT_V_NUM && p->n >= 2) {
        double sum = 0;
        size_t k = 0;
        for (; k + 1 < p->n; k += 2) sum += p->num[k + 1];
        v[0] = v[1] = v[2] = sum / (double)(k / 2);
        pbrt_note(c, d, "\"spectrum %s\": spectral values are not supported: their mean %g is used as grey", name, v[0]);
    } else if (!strcmp(t, "spectrum") && p->kind == PBRT_V_STR && p->n >= 1) {
        if (!strncmp(p->str[0], "stdillum-", 9)) {
            v[0] = v[1] = v[2] = 1;
        } else {
            pbrt_note(c, d, "\"spectrum %s\" \"%s\": named or measured spectra are not supported: [%g, %g, %g] is used",
                      name, p->str[0], v[0], v[1], v[2]);
        }
    } else if (!strcmp(t, "texture") && p->kind == PBRT_V_STR && p->n >= 1) {
        pbrt_texture *tx = find_texture(c, p->str[0]);
        if (tx && tx->is_float) v[0] = v[1] = v[2] = tx->fvalue;
        else if (tx && tx->value) json_rgb(tx->value, v);
        if (!tx) pbrt_note(c, d, "\"texture %s\": no texture named \"%s\": [%g, %g, %g] is used", name, p->str[0], v[0], v[1], v[2]);
        else if (!(tx->is_float ? tx->float_const : json_is_array(tx->value)))
            pbrt_note(c, d, "\"texture %s\": a texture is not supported here: its mean colour is used", name);
    } else {
        pbrt_note(c, d, "\"%s %s\": unexpected type or value count: [%g, %g, %g] is used", t, name, v[0], v[1], v[2]);
    }
    for (int i = 0; i < 3; i++)
        if (!isfinite(v[i])) v[i] = def[i];
    memcpy(out, v, sizeof v);
    return 1;
}

static json_t *rgb_json(const double v[3]) { return json_pack("[f,f,f]", v[0], v[1], v[2]); }

static json_t *rgb_json_clamped(const double v[3], double hi)
{
    double w[3];
    for (int i = 0; i < 3; i++) w[i] = !(v[i] > 0) ? 0 : v[i] > hi ? hi : v[i];
    return rgb_json(w);
}

json_t *pbrt_color(pbrt_conv *c, pbrt_directive *d, const char *name, const double def[3], int allow_tex)
{
    pbrt_param *p = pbrt_find(d, name);
    if (p && !strcmp(p->type, "texture") && p->kind == PBRT_V_STR && p->n >= 1 && allow_tex) {
        pbrt_texture *tx = find_texture(c, p->str[0]);
        if (tx && !tx->is_float && tx->value) return json_incref(tx->value);
        if (tx && tx->is_float && tx->float_const) {
            double v[3] = {tx->fvalue, tx->fvalue, tx->fvalue};
            return rgb_json_clamped(v, 1);
        }
    }
    double v[3];
    pbrt_rgb(c, d, name, def, v);
    return rgb_json_clamped(v, 1);
}

double pbrt_float_tex(pbrt_conv *c, pbrt_directive *d, const char *name, double def)
{
    pbrt_param *p = pbrt_find(d, name);
    if (!p) return def;
    if (!strcmp(p->type, "texture") && p->kind == PBRT_V_STR && p->n >= 1) {
        pbrt_texture *tx = find_texture(c, p->str[0]);
        if (tx && tx->is_float && tx->float_const) return tx->fvalue;
        pbrt_note(c, d, "\"texture %s\": a varying float texture is not supported: %g is used", name, def);
        return def;
    }
    if (p->kind == PBRT_V_NUM && p->n >= 1 && isfinite(p->num[0])) return p->num[0];
    pbrt_note(c, d, "\"%s %s\": expected a number: %g is used", p->type, name, def);
    return def;
}

/* ---- files ---- */

static void sanitize(const char *in, char *out, size_t cap)
{
    size_t k = 0;
    for (; *in && k + 1 < cap; in++) {
        char ch = *in;
        int ok = (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') || ch == '_' || ch == '-' ||
                 ch == '.';
        out[k++] = ok ? ch : '_';
    }
    out[k] = '\0';
}

pm_status pbrt_copy_file(pbrt_conv *c, const pbrt_directive *d, const char *rel, char *out, size_t cap, pm_error *err)
{
    char where[300], real[PATH_MAX];
    snprintf(where, sizeof where, "%s:%d: %s", d->file, d->line, d->name);
    pm_error e2;
    pm_error_clear(&e2);
    pm_status st = pm_proto_resolve_path(c->base_dir, rel, real, sizeof real, where, &e2);
    if (st != PM_OK) return pm_error_set(err, st, "", "%s", e2.message);
    const char *base = strrchr(rel, '/');
    char clean[128];
    sanitize(base ? base + 1 : rel, clean, sizeof clean);
    snprintf(out, cap, "%s-%d-%s", c->prefix, c->ncopies++, clean);
    if (!c->out_dir) return PM_OK;
    char dst[PATH_MAX + 200];
    snprintf(dst, sizeof dst, "%s/%s", c->out_dir, out);
    FILE *in = fopen(real, "rb");
    if (!in) return pm_error_set(err, PM_ERR_IO, "", "%s: cannot read \"%s\": %s", where, rel, strerror(errno));
    FILE *o = fopen(dst, "wb");
    if (!o) {
        fclose(in);
        return pm_error_set(err, PM_ERR_IO, "", "cannot write \"%s\": %s", dst, strerror(errno));
    }
    char buf[65536];
    size_t n;
    int bad = 0;
    while ((n = fread(buf, 1, sizeof buf, in)) > 0)
        if (fwrite(buf, 1, n, o) != n) bad = 1;
    bad |= ferror(in);
    fclose(in);
    if (fclose(o) != 0 || bad) return pm_error_set(err, PM_ERR_IO, "", "cannot copy \"%s\" to \"%s\"", rel, dst);
    return PM_OK;
}

/* ---- textures ---- */

static pm_status add_texture(pbrt_conv *c, const char *name, json_t *value, int is_float, double fvalue, int fconst,
                             pm_error *err)
{
    pbrt_texture *t = NULL;
    for (int i = 0; i < c->ntextures && !t; i++)
        if (!strcmp(c->textures[i].name, name)) t = &c->textures[i];
    if (!t) {
        if (c->ntextures >= 100000) {
            json_decref(value);
            return pm_error_set(err, PM_ERR_TOO_LARGE, "", "more than 100000 textures");
        }
        pbrt_texture *n = realloc(c->textures, (size_t)(c->ntextures + 1) * sizeof *n);
        if (!n) {
            json_decref(value);
            return pm_error_set(err, PM_ERR_NOMEM, "", "out of memory");
        }
        c->textures = n;
        t = &c->textures[c->ntextures++];
        memset(t, 0, sizeof *t);
        snprintf(t->name, sizeof t->name, "%s", name);
    }
    json_decref(t->value);
    t->value = value;
    t->is_float = is_float;
    t->fvalue = fvalue;
    t->float_const = fconst;
    return PM_OK;
}

/* A texture parameter's constant value (float or colour) into v; 1 if it is constant. */
static int tex_param_const(pbrt_conv *c, pbrt_directive *d, const char *name, double def, double v[3])
{
    pbrt_param *p = pbrt_find(d, name);
    v[0] = v[1] = v[2] = def;
    if (!p) return 1;
    if (!strcmp(p->type, "texture")) {
        pbrt_texture *tx = p->kind == PBRT_V_STR && p->n ? find_texture(c, p->str[0]) : NULL;
        if (!tx) return 1;
        if (tx->is_float) {
            v[0] = v[1] = v[2] = tx->fvalue;
            return tx->float_const;
        }
        json_rgb(tx->value, v);
        return json_is_array(tx->value);
    }
    double dd[3] = {def, def, def};
    p->used = 0;
    pbrt_rgb(c, d, name, dd, v);
    return 1;
}

pm_status pbrt_texture_directive(pbrt_conv *c, pbrt_directive *d, pm_error *err)
{
    const char *name = d->args[0], *kind = d->args[1], *cls = d->args[2];
    int is_float = !strcmp(kind, "float");
    if (!is_float && strcmp(kind, "spectrum") && strcmp(kind, "color") && strcmp(kind, "rgb"))
        pbrt_note(c, d, "Texture \"%s\": unknown texture type \"%s\": read as a colour texture", name, kind);
    const char *mapping = pbrt_string(d, "mapping", "uv");
    if (strcmp(mapping, "uv")) pbrt_note(c, d, "Texture \"%s\": mapping \"%s\" is not supported: uv is used", name, mapping);
    double us = pbrt_float(d, "uscale", 1), vs = pbrt_float(d, "vscale", 1);
    pbrt_find(d, "udelta"), pbrt_find(d, "vdelta");
    json_t *value = NULL;
    double fv = 0.5;
    int fconst = 1;
    pm_status st = PM_OK;
    if (!strcmp(cls, "constant")) {
        double v[3];
        tex_param_const(c, d, "value", 1, v);
        fv = v[0];
        value = rgb_json_clamped(v, 1);
    } else if (!strcmp(cls, "imagemap")) {
        const char *file = pbrt_string(d, "filename", NULL);
        if (!file) {
            pbrt_note(c, d, "Texture \"%s\": imagemap without a filename: grey is used", name);
            double g[3] = {0.5, 0.5, 0.5};
            value = rgb_json(g);
        } else {
            char copied[300];
            if ((st = pbrt_copy_file(c, d, file, copied, sizeof copied, err)) != PM_OK) return st;
            value = json_pack("{s:s}", "texture", copied);
            fconst = 0;
            if (is_float) pbrt_note(c, d, "Texture \"%s\": float image textures are not supported: 0.5 is used", name);
        }
        double sc = pbrt_float(d, "scale", 1);
        if (sc != 1) pbrt_note(c, d, "Texture \"%s\": imagemap \"scale\" %g is not supported: 1 is used", name, sc);
        if (pbrt_bool(d, "invert", 0)) pbrt_note(c, d, "Texture \"%s\": \"invert\" is not supported: ignored", name);
        const char *wrap = pbrt_string(d, "wrap", "repeat");
        if (strcmp(wrap, "repeat")) pbrt_note(c, d, "Texture \"%s\": wrap \"%s\" is not supported: repeat is used", name, wrap);
        pbrt_find(d, "filter"), pbrt_find(d, "maxanisotropy"), pbrt_find(d, "trilinear"), pbrt_find(d, "encoding"),
            pbrt_find(d, "gamma");
        if (us != 1 || vs != 1) pbrt_note(c, d, "Texture \"%s\": uscale/vscale are not supported for images: 1 is used", name);
    } else if (!strcmp(cls, "checkerboard")) {
        double a[3], b[3];
        int ca = tex_param_const(c, d, "tex1", 1, a), cb = tex_param_const(c, d, "tex2", 0, b);
        if (!ca || !cb) pbrt_note(c, d, "Texture \"%s\": checkerboard of textures is not supported: their mean colours are used", name);
        if (pbrt_int(d, "dimension", 2) != 2)
            pbrt_note(c, d, "Texture \"%s\": a 3D checkerboard is not supported: 2D is used", name);
        if (us != vs) pbrt_note(c, d, "Texture \"%s\": uscale %g differs from vscale %g: uscale is used for both", name, us, vs);
        double s = us > 0 ? us : 1;
        if (s > 1e6) s = 1e6;
        value = json_pack("{s:{s:o,s:o,s:f}}", "checker", "a", rgb_json_clamped(a, 1), "b", rgb_json_clamped(b, 1), "scale", s);
        fv = 0.5 * (a[0] + b[0]);
        fconst = 0;
        pbrt_find(d, "aamode");
    } else if (!strcmp(cls, "scale")) {
        const char *ta = pbrt_find(d, "tex") ? "tex" : "tex1", *tb = pbrt_find(d, "scale") ? "scale" : "tex2";
        double a[3], b[3];
        int ca = tex_param_const(c, d, ta, 1, a), cb = tex_param_const(c, d, tb, 1, b);
        pbrt_param *pa = pbrt_find(d, ta), *pb = pbrt_find(d, tb);
        pbrt_texture *txa = pa && !strcmp(pa->type, "texture") && pa->n ? find_texture(c, pa->str[0]) : NULL;
        pbrt_texture *txb = pb && !strcmp(pb->type, "texture") && pb->n ? find_texture(c, pb->str[0]) : NULL;
        if (ca && cb) {
            double v[3] = {a[0] * b[0], a[1] * b[1], a[2] * b[2]};
            value = rgb_json_clamped(v, 1);
            fv = v[0];
        } else {
            pbrt_texture *tx = !ca ? txa : txb;
            double *k = !ca ? b : a;
            if (!ca && !cb) pbrt_note(c, d, "Texture \"%s\": scale of two varying textures: the first alone is used", name);
            else if (k[0] != 1 || k[1] != 1 || k[2] != 1)
                pbrt_note(c, d, "Texture \"%s\": scaling a varying texture is not supported: the texture is used unscaled", name);
            value = tx && tx->value ? json_incref(tx->value) : NULL;
            fconst = 0;
        }
    } else {
        pbrt_note(c, d, "Texture \"%s\": class \"%s\" is not supported: constant grey 0.5 is used", name, cls);
        double g[3] = {0.5, 0.5, 0.5};
        value = rgb_json(g);
    }
    if (!value) {
        double g[3] = {0.5, 0.5, 0.5};
        value = rgb_json(g);
    }
    st = add_texture(c, name, value, is_float, fv, fconst, err);
    if (st == PM_OK) pbrt_note_unused(c, d, "Texture");
    return st;
}

/* ---- materials ---- */

/* pbrt's roughness to the microfacet α: pbrt-v3 remaps with its polynomial in log(r), v4
 * takes the square root; both unless "remaproughness" is false. */
static double alpha_of(pbrt_conv *c, pbrt_directive *d, const char *name, double def, int v3)
{
    double r = pbrt_float_tex(c, d, name, def);
    if (!(r > 0)) return 0;
    if (!pbrt_bool(d, "remaproughness", 1)) return r;
    if (!v3) return sqrt(r);
    double x = log(fmax(r, 1e-3));
    return 1.62142 + 0.819955 * x + 0.1734 * x * x + 0.0171201 * x * x * x + 0.000640711 * x * x * x * x;
}

static double clampd(double v, double lo, double hi) { return !(v >= lo) ? lo : v > hi ? hi : v; }

/* roughness, or uroughness/vroughness (anisotropic ggx) */
static void set_roughness(pbrt_conv *c, pbrt_directive *d, json_t *m, double def, int v3, double lo)
{
    double a = alpha_of(c, d, "roughness", def, v3);
    pbrt_param *pu = pbrt_find(d, "uroughness"), *pv = pbrt_find(d, "vroughness");
    if (pu || pv) {
        pu ? (void)(pu->used = 0) : (void)0;
        pv ? (void)(pv->used = 0) : (void)0;
        double au = alpha_of(c, d, "uroughness", def, v3), av = alpha_of(c, d, "vroughness", def, v3);
        a = au;
        if (fabs(au - av) > 1e-6) json_object_set_new(m, "roughness_t", json_real(clampd(av, 0.001, 1)));
    }
    json_object_set_new(m, "roughness", json_real(clampd(a, lo, 1)));
    if (json_object_get(m, "roughness_t")) json_object_set_new(m, "distribution", json_string("ggx"));
}

/* The preset of a named metal spectrum ("metal-Au-eta", "spds/Au.eta.spd"), or NULL. */
static const char *metal_preset(const pbrt_param *p)
{
    if (!p || p->kind != PBRT_V_STR || !p->n) return NULL;
    const char *s = p->str[0];
    static const char *const map[][2] = {{"Au", "gold"}, {"Ag", "silver"}, {"Cu", "copper"}, {"Al", "aluminium"}};
    for (int i = 0; i < 4; i++) {
        const char *f = strstr(s, map[i][0]);
        if (f && (f == s || f[-1] == '-' || f[-1] == '/' || f[-1] == '_') && (f[2] == '-' || f[2] == '.' || f[2] == '_'))
            return map[i][1];
    }
    return NULL;
}

static void conductor(pbrt_conv *c, pbrt_directive *d, json_t *m, int v3, const char *prefix)
{
    char en[64], kn[64], rn[64];
    snprintf(en, sizeof en, "%seta", prefix);
    snprintf(kn, sizeof kn, "%sk", prefix);
    snprintf(rn, sizeof rn, "%sreflectance", prefix);
    json_object_set_new(m, "type", json_string("conductor"));
    pbrt_param *pe = pbrt_find(d, en), *pk = pbrt_find(d, kn), *pr = pbrt_find(d, rn);
    if (pr) {
        /* pbrt-v4: eta = 1 and k from the reflectance r at normal incidence */
        double r[3], k[3];
        pbrt_rgb(c, d, rn, (double[3]){1, 1, 1}, r);
        for (int i = 0; i < 3; i++) {
            double x = clampd(r[i], 0, 0.9999);
            k[i] = clampd(2 * sqrt(x) / sqrt(1 - x), 0, 100);
        }
        json_object_set_new(m, "eta", json_pack("[f,f,f]", 1.0, 1.0, 1.0));
        json_object_set_new(m, "k", rgb_json(k));
    } else if (!pe && !pk) {
        json_object_set_new(m, "preset", json_string("copper")); /* both versions default to copper */
    } else {
        const char *pre = metal_preset(pe), *prk = metal_preset(pk);
        if (pre || prk) {
            json_object_set_new(m, "preset", json_string(pre ? pre : prk));
        } else {
            double eta[3], k[3];
            pbrt_rgb(c, d, en, (double[3]){0.2, 0.92, 1.1}, eta);
            pbrt_rgb(c, d, kn, (double[3]){3.9, 2.45, 2.14}, k);
            for (int i = 0; i < 3; i++) eta[i] = clampd(eta[i], 0, 100), k[i] = clampd(k[i], 0, 100);
            json_object_set_new(m, "eta", rgb_json(eta));
            json_object_set_new(m, "k", rgb_json(k));
        }
    }
    if (!*prefix) set_roughness(c, d, m, v3 ? 0.01 : 0, v3, 0);
}

static double eta_of(pbrt_conv *c, pbrt_directive *d, const char *name, double def)
{
    pbrt_param *p = pbrt_find(d, name);
    if (!p) return def;
    if (p->kind == PBRT_V_NUM && !strcmp(p->type, "float") && p->n >= 1) {
        double e = p->num[0];
        if (!(e >= 1 && e <= 10)) {
            pbrt_note(c, d, "\"%s\" %g is outside [1, 10]: clamped", name, e);
            e = clampd(e, 1, 10);
        }
        return e;
    }
    pbrt_note(c, d, "\"%s %s\": spectral indices of refraction are not supported: %g is used", p->type, name, def);
    return def;
}

static int unique_name(pbrt_conv *c, const char *hint, char out[64])
{
    char clean[40];
    sanitize(hint, clean, sizeof clean);
    for (char *p = clean; *p; p++)
        if (*p == '.') *p = '_';
    snprintf(out, 64, "m%d%s%s", c->nmaterials++, clean[0] ? "-" : "", clean);
    return 0;
}

pm_status pbrt_material(pbrt_conv *c, pbrt_directive *d, const char *type, const char *named, pm_error *err)
{
    if (json_object_size(c->materials) >= 4000)
        return pm_error_set(err, PM_ERR_TOO_LARGE, "", "%s:%d: more than 4000 materials", d->file, d->line);
    json_t *m = json_object();
    if (!m) return pm_error_set(err, PM_ERR_NOMEM, "", "out of memory");
    static const double half[3] = {0.5, 0.5, 0.5}, quarter[3] = {0.25, 0.25, 0.25}, one[3] = {1, 1, 1};
    int v3 = 0;
    if (!strcmp(type, "matte") || !strcmp(type, "diffuse")) {
        double sigma = pbrt_float_tex(c, d, "sigma", 0);
        json_object_set_new(m, "type", json_string(sigma > 0 ? "oren_nayar" : "lambert"));
        json_object_set_new(m, "albedo", pbrt_color(c, d, pbrt_find(d, "Kd") ? "Kd" : "reflectance", half, 1));
        if (sigma > 0) json_object_set_new(m, "sigma_deg", json_real(clampd(sigma, 0, 90)));
    } else if (!strcmp(type, "mirror")) {
        json_object_set_new(m, "type", json_string("mirror"));
        json_object_set_new(m, "reflectance", pbrt_color(c, d, "Kr", (double[3]){0.9, 0.9, 0.9}, 0));
    } else if (!strcmp(type, "glass") || !strcmp(type, "dielectric") || !strcmp(type, "thindielectric")) {
        v3 = !strcmp(type, "glass");
        if (!strcmp(type, "thindielectric"))
            pbrt_note(c, d, "Material \"thindielectric\" is not supported: a solid dielectric is used");
        double eta = eta_of(c, d, pbrt_find(d, "index") ? "index" : "eta", 1.5);
        json_object_set_new(m, "ior", json_real(eta));
        json_object_set_new(m, "reflectance", pbrt_color(c, d, "Kr", one, 0));
        json_object_set_new(m, "transmittance", pbrt_color(c, d, "Kt", one, 0));
        json_t *tmp = json_object();
        set_roughness(c, d, tmp, 0, v3, 0);
        double a = json_number_value(json_object_get(tmp, "roughness"));
        if (a > 0) {
            json_object_set_new(m, "type", json_string("rough_dielectric"));
            json_object_update(m, tmp);
            json_object_set_new(m, "roughness", json_real(clampd(a, 0.001, 1)));
        } else {
            json_object_set_new(m, "type", json_string("dielectric"));
        }
        json_decref(tmp);
    } else if (!strcmp(type, "metal") || !strcmp(type, "conductor")) {
        conductor(c, d, m, !strcmp(type, "metal"), "");
    } else if (!strcmp(type, "coatedconductor")) {
        pbrt_note(c, d, "Material \"coatedconductor\" is approximated by a conductor (the coat is dropped)");
        conductor(c, d, m, 0, "conductor.");
        double a = alpha_of(c, d, "conductor.roughness", 0, 0);
        json_object_set_new(m, "roughness", json_real(clampd(a, 0, 1)));
        pbrt_find(d, "interface.roughness"), pbrt_find(d, "interface.eta"), pbrt_find(d, "thickness");
    } else if (!strcmp(type, "plastic") || !strcmp(type, "substrate") || !strcmp(type, "uber") ||
               !strcmp(type, "coateddiffuse")) {
        v3 = strcmp(type, "coateddiffuse") != 0;
        json_object_set_new(m, "type", json_string("plastic"));
        if (!strcmp(type, "coateddiffuse")) {
            json_object_set_new(m, "diffuse", pbrt_color(c, d, "reflectance", half, 1));
            json_object_set_new(m, "specular", json_pack("[f,f,f]", 1.0, 1.0, 1.0));
            json_object_set_new(m, "ior", json_real(eta_of(c, d, "eta", 1.5)));
            set_roughness(c, d, m, 0, 0, 0.001);
            pbrt_find(d, "thickness"), pbrt_find(d, "maxdepth"), pbrt_find(d, "nsamples"), pbrt_find(d, "g");
            double al[3];
            if (pbrt_rgb(c, d, "albedo", (double[3]){0, 0, 0}, al) && (al[0] || al[1] || al[2]))
                pbrt_note(c, d, "Material \"coateddiffuse\": a scattering coat (albedo) is not supported: a clear coat is used");
        } else {
            const double *kd = !strcmp(type, "substrate") ? half : quarter, *ks = kd;
            json_object_set_new(m, "diffuse", pbrt_color(c, d, "Kd", kd, 1));
            json_object_set_new(m, "specular", pbrt_color(c, d, "Ks", ks, 1));
            set_roughness(c, d, m, 0.1, 1, 0.001);
            if (!strcmp(type, "uber")) {
                json_object_set_new(m, "ior", json_real(eta_of(c, d, pbrt_find(d, "index") ? "index" : "eta", 1.5)));
                double kr[3], kt[3], op[3];
                pbrt_rgb(c, d, "Kr", (double[3]){0, 0, 0}, kr);
                pbrt_rgb(c, d, "Kt", (double[3]){0, 0, 0}, kt);
                pbrt_rgb(c, d, "opacity", one, op);
                if (kr[0] + kr[1] + kr[2] + kt[0] + kt[1] + kt[2] > 0 || op[0] + op[1] + op[2] < 3)
                    pbrt_note(c, d, "Material \"uber\": Kr, Kt and opacity are not supported: a plastic (Kd, Ks, roughness) is used");
            } else if (!strcmp(type, "substrate")) {
                pbrt_note(c, d, "Material \"substrate\" is approximated by plastic");
            }
        }
    } else if (!strcmp(type, "interface") || !strcmp(type, "none") || !type[0]) {
        pbrt_note(c, d, "Material \"%s\" (no surface, a medium boundary) is not supported: a clear dielectric of index 1 is used", type);
        json_object_set_new(m, "type", json_string("dielectric"));
        json_object_set_new(m, "ior", json_real(1.0));
    } else if (!strcmp(type, "mix")) {
        const char *first = NULL;
        pbrt_param *p = pbrt_find(d, "materials");
        if (p && p->kind == PBRT_V_STR && p->n) first = p->str[0];
        if (!first) first = pbrt_string(d, "namedmaterial1", NULL);
        pbrt_find(d, "namedmaterial2"), pbrt_find(d, "amount");
        const char *ours = NULL;
        for (int i = 0; first && i < c->nnamed_mats && !ours; i++)
            if (!strcmp(c->named_mats[i].pbrt_name, first)) ours = c->named_mats[i].name;
        json_t *src = ours ? json_object_get(c->materials, ours) : NULL;
        pbrt_note(c, d, "Material \"mix\" is not supported: its first material (%s) is used", src ? first : "default diffuse");
        if (src) {
            json_decref(m);
            m = json_deep_copy(src);
            json_object_del(m, "emission");
        } else {
            json_object_set_new(m, "type", json_string("lambert"));
            json_object_set_new(m, "albedo", rgb_json(half));
        }
    } else {
        /* subsurface, kdsubsurface, translucent, hair, measured, fourier, disney,
         * diffusetransmission...: their diffuse colour, if they have one */
        const char *col = pbrt_find(d, "Kd") ? "Kd" : pbrt_find(d, "reflectance") ? "reflectance" : pbrt_find(d, "color") ? "color" : NULL;
        pbrt_note(c, d, "Material \"%s\" is not supported: a diffuse material%s%s is used", type, col ? " of its " : "",
                  col ? col : "");
        json_object_set_new(m, "type", json_string("lambert"));
        json_object_set_new(m, "albedo", col ? pbrt_color(c, d, col, half, 1) : rgb_json(half));
        for (int i = 0; i < d->nparams; i++) d->params[i].used = 1; /* reported as a whole above */
    }
    pbrt_find(d, "type"), pbrt_find(d, "remaproughness");
    char desc[80];
    snprintf(desc, sizeof desc, "Material \"%.60s\"", type);
    pbrt_note_unused(c, d, desc);

    char name[64];
    unique_name(c, named ? named : type, name);
    json_object_set_new(c->materials, name, m);
    if (!named) {
        snprintf(c->gs.material, sizeof c->gs.material, "%s", name);
        return PM_OK;
    }
    for (int i = 0; i < c->nnamed_mats; i++)
        if (!strcmp(c->named_mats[i].pbrt_name, named)) {
            snprintf(c->named_mats[i].name, sizeof c->named_mats[i].name, "%s", name);
            return PM_OK;
        }
    pbrt_named *nm = realloc(c->named_mats, (size_t)(c->nnamed_mats + 1) * sizeof *nm);
    if (!nm) return pm_error_set(err, PM_ERR_NOMEM, "", "out of memory");
    c->named_mats = nm;
    snprintf(nm[c->nnamed_mats].pbrt_name, sizeof nm[0].pbrt_name, "%s", named);
    snprintf(nm[c->nnamed_mats].name, sizeof nm[0].name, "%s", name);
    c->nnamed_mats++;
    return PM_OK;
}

pm_status pbrt_current_material(pbrt_conv *c, const pbrt_gstate *gs, char out[64], pm_error *err)
{
    const char *base = gs->material;
    if (!base[0] || !json_object_get(c->materials, base)) {
        base = "pbrt-default";
        if (!json_object_get(c->materials, base))
            json_object_set_new(c->materials, base, json_pack("{s:s,s:[f,f,f]}", "type", "lambert", "albedo", 0.5, 0.5, 0.5));
    }
    if (!gs->area || (gs->area_L[0] == 0 && gs->area_L[1] == 0 && gs->area_L[2] == 0)) {
        snprintf(out, 64, "%s", base);
        return PM_OK;
    }
    /* an emitting copy of the material, one per (material, L) */
    for (int i = 0; i < c->nemits; i++)
        if (!strcmp(c->emits[i].base, base) && !memcmp(c->emits[i].L, gs->area_L, sizeof gs->area_L)) {
            snprintf(out, 64, "%s", c->emits[i].name);
            return PM_OK;
        }
    if (json_object_size(c->materials) >= 4000) return pm_error_set(err, PM_ERR_TOO_LARGE, "", "more than 4000 materials");
    void *ne = realloc(c->emits, (size_t)(c->nemits + 1) * sizeof *c->emits);
    json_t *m = json_deep_copy(json_object_get(c->materials, base));
    if (!ne || !m) {
        if (ne) c->emits = ne;
        json_decref(m);
        return pm_error_set(err, PM_ERR_NOMEM, "", "out of memory");
    }
    c->emits = ne;
    json_object_set_new(m, "emission", json_pack("[f,f,f]", gs->area_L[0], gs->area_L[1], gs->area_L[2]));
    snprintf(c->emits[c->nemits].base, 64, "%s", base);
    memcpy(c->emits[c->nemits].L, gs->area_L, sizeof gs->area_L);
    snprintf(c->emits[c->nemits].name, 64, "e%d-%.40s", c->nemits, base);
    json_object_set_new(c->materials, c->emits[c->nemits].name, m);
    snprintf(out, 64, "%s", c->emits[c->nemits].name);
    c->nemits++;
    return PM_OK;
}
