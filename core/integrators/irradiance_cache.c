/* irradiance_cache.c — the irradiance cache (see irradiance_cache.h): record computation with
 * gradients, the loose octree, interpolation, and the deterministic level-by-level fill. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "pm_light.h"
#include "pm_sampling.h"
#include "irradiance_cache.h"
#include "pm_chain.h"

enum { IC_MAX_STRATA = 4096, IC_MAX_DEPTH = 24 };

typedef struct {
    float3 c;
    float h;           /* half size; loose bounds are c ± 2h */
    int child[8];
    int *recs;
    int nrec, cap;
} ic_node;

struct pm_irr_cache {
    ic_node *nodes;
    int nnodes, capnodes;
    pm_ic_record *recs;
    size_t nrecs, caprecs;
    float a;           /* the error bound the octree was built for */
    int finest;        /* the finest stride whose level was filled completely (0: none yet) */
    int min_rays;      /* the fewest gather rays a record of the fill got */
};

static int new_node(pm_irr_cache *c, float3 center, float h)
{
    if (c->nnodes == c->capnodes) {
        int cap = c->capnodes ? c->capnodes * 2 : 64;
        ic_node *nn = realloc(c->nodes, (size_t)cap * sizeof *nn);
        if (!nn) return -1;
        c->nodes = nn;
        c->capnodes = cap;
    }
    ic_node *n = &c->nodes[c->nnodes];
    memset(n, 0, sizeof *n);
    n->c = center;
    n->h = h;
    for (int i = 0; i < 8; i++) n->child[i] = -1;
    return c->nnodes++;
}

pm_irr_cache *pm_ic_new(float3 lo, float3 hi)
{
    pm_irr_cache *c = calloc(1, sizeof *c);
    if (!c) return NULL;
    float3 ctr = f3_scale(f3_add(lo, hi), 0.5f);
    float h = 0.5f * f3_maxc(f3_sub(hi, lo)) * 1.01f + 1e-20f;
    if (new_node(c, ctr, h) < 0) {
        free(c);
        return NULL;
    }
    return c;
}

void pm_ic_free(pm_irr_cache *c)
{
    if (!c) return;
    for (int i = 0; i < c->nnodes; i++) free(c->nodes[i].recs);
    free(c->nodes);
    free(c->recs);
    free(c);
}

size_t pm_ic_count(const pm_irr_cache *c) { return c->nrecs; }
int pm_ic_finest_stride(const pm_irr_cache *c) { return c->finest; }
int pm_ic_min_rays(const pm_irr_cache *c) { return c->min_rays; }

/* Insert record index ri: at the deepest node whose half size still covers its validity
 * radius and whose cube contains its centre. */
static int octree_insert(pm_irr_cache *c, int ri, float valid_r)
{
    float3 p = c->recs[ri].p;
    int ni = 0;
    for (int depth = 0; depth < IC_MAX_DEPTH; depth++) {
        ic_node *n = &c->nodes[ni];
        float ch = n->h * 0.5f;
        if (ch < valid_r) break;
        int oct = (p.x > n->c.x) | ((p.y > n->c.y) << 1) | ((p.z > n->c.z) << 2);
        if (n->child[oct] < 0) {
            float3 cc = f3(n->c.x + (oct & 1 ? ch : -ch), n->c.y + (oct & 2 ? ch : -ch), n->c.z + (oct & 4 ? ch : -ch));
            int k = new_node(c, cc, ch);
            if (k < 0) return -1;
            c->nodes[ni].child[oct] = k; /* nodes may have moved */
        }
        ni = c->nodes[ni].child[oct];
    }
    ic_node *n = &c->nodes[ni];
    if (n->nrec == n->cap) {
        int cap = n->cap ? n->cap * 2 : 4;
        int *nr = realloc(n->recs, (size_t)cap * sizeof *nr);
        if (!nr) return -1;
        n->recs = nr;
        n->cap = cap;
    }
    n->recs[n->nrec++] = ri;
    return 0;
}

static int add_record(pm_irr_cache *c, const pm_ic_record *r, float a)
{
    if (c->nrecs == c->caprecs) {
        size_t cap = c->caprecs ? c->caprecs * 2 : 256;
        pm_ic_record *nr = realloc(c->recs, cap * sizeof *nr);
        if (!nr) return -1;
        c->recs = nr;
        c->caprecs = cap;
    }
    c->recs[c->nrecs] = *r;
    return octree_insert(c, (int)c->nrecs++, a * r->r);
}

typedef struct {
    float3 x, n;
    float a;
    double w;
    double e[3];
} lookup_acc;

static void visit(const pm_irr_cache *c, int ni, lookup_acc *acc)
{
    const ic_node *nd = &c->nodes[ni];
    float3 d = f3_abs(f3_sub(acc->x, nd->c));
    if (f3_maxc(d) > 2.0f * nd->h) return;
    for (int k = 0; k < nd->nrec; k++) {
        const pm_ic_record *r = &c->recs[nd->recs[k]];
        float3 dx = f3_sub(acc->x, r->p);
        float ndot = f3_dot(acc->n, r->n);
        if (ndot <= 0.0f) continue;
        float eps = f3_len(dx) / r->r + pm_safe_sqrt(1.0f - ndot);
        if (eps >= acc->a) continue;
        /* Ward: skip records in front of x (they see a different part of the scene). */
        float3 navg = f3_scale(f3_add(acc->n, r->n), 0.5f);
        if (f3_dot(dx, navg) < -0.05f * r->r) continue;
        /* 1/ε - 1/a: Ward's weight shifted to reach zero at the validity border (no seams). */
        double w = 1.0 / fmax(eps, 1e-6) - 1.0 / acc->a;
        float3 cr = f3_cross(r->n, acc->n);
        float comp[3] = {r->e.x, r->e.y, r->e.z};
        for (int ch = 0; ch < 3; ch++) {
            float v = comp[ch] + f3_dot(cr, r->rgrad[ch]) + f3_dot(dx, r->tgrad[ch]);
            acc->e[ch] += w * (v > 0.0f ? v : 0.0f);
        }
        acc->w += w;
    }
    for (int i = 0; i < 8; i++)
        if (nd->child[i] >= 0) visit(c, nd->child[i], acc);
}

bool pm_ic_lookup(const pm_irr_cache *c, float a, float3 x, float3 n, rgb *e)
{
    lookup_acc acc = {x, n, a, 0.0, {0, 0, 0}};
    visit(c, 0, &acc);
    if (!(acc.w > 0.0)) return false;
    *e = f3((float)(acc.e[0] / acc.w), (float)(acc.e[1] / acc.w), (float)(acc.e[2] / acc.w));
    return true;
}

/* ---- record computation: stratified cosine hemisphere, M × N cells ---- */

void pm_ic_compute(const pm_render_ctx *rc, pm_thread_ctx *tc, const pm_ic_settings *ics, pm_ic_radiance_fn radiance,
                   pm_sampler *s, const pm_hit *hit, float3 n, float px_size, pm_ic_record *out)
{
    int M = (int)lroundf(sqrtf((float)ics->rays / PM_PI));
    if (M < 2) M = 2;
    int N = (int)lroundf(PM_PI * (float)M);
    while (M * N > IC_MAX_STRATA) {
        M--;
        N = (int)lroundf(PM_PI * (float)M);
    }
    static _Thread_local rgb L[IC_MAX_STRATA];
    static _Thread_local float D[IC_MAX_STRATA];
    pm_frame fr = pm_frame_from_normal(n);
    pm_sampler cs = pm_sampler_child(s, PM_DOMAIN_GATHER, 0);
    for (int j = 0; j < M; j++) {
        for (int k = 0; k < N; k++) {
            cs.index = (uint32_t)(j * N + k);
            cs.dim = 0;
            pm_float2 u = pm_next2(&cs);
            float sin2 = ((float)j + u.u) / (float)M;
            float st = sqrtf(sin2), ct = pm_safe_sqrt(1.0f - sin2);
            float phi = 2.0f * PM_PI * ((float)k + u.v) / (float)N;
            float3 wi = pm_frame_to_world(&fr, f3(st * cosf(phi), st * sinf(phi), ct));
            float dist = INFINITY;
            L[j * N + k] = radiance(rc, tc, &cs, hit, wi, &dist);
            D[j * N + k] = dist;
        }
    }
    rgb E = f3s(0.0f);
    float3 rg[3] = {f3s(0), f3s(0), f3s(0)}, tg[3] = {f3s(0), f3s(0), f3s(0)};
    double inv_d = 0.0;
    float dmin = INFINITY;
    for (int j = 0; j < M; j++) {
        float ct_minus = sqrtf(1.0f - (float)j / M), st_minus = sqrtf((float)j / M);
        float st_c = sqrtf(((float)j + 0.5f) / M), ct_c = sqrtf(1.0f - ((float)j + 0.5f) / M);
        float ct_plus = pm_safe_sqrt(1.0f - ((float)j + 1.0f) / M);
        float tan_c = st_c / ct_c;
        for (int k = 0; k < N; k++) {
            float phi_c = 2.0f * PM_PI * ((float)k + 0.5f) / N, phi_minus = 2.0f * PM_PI * (float)k / N;
            float3 uk = pm_frame_to_world(&fr, f3(cosf(phi_c), sinf(phi_c), 0.0f));
            float3 vk = pm_frame_to_world(&fr, f3(sinf(phi_c), -cosf(phi_c), 0.0f));   /* φ - π/2 */
            float3 vkm = pm_frame_to_world(&fr, f3(-sinf(phi_minus), cosf(phi_minus), 0.0f)); /* φ- + π/2 */
            rgb l = L[j * N + k];
            float lc[3] = {l.x, l.y, l.z};
            E = f3_add(E, l);
            for (int ch = 0; ch < 3; ch++) rg[ch] = f3_madd(rg[ch], vk, -tan_c * lc[ch]);
            if (ics->gradients) {
                /* Change across the θ boundary between cells j-1 and j (along u_k). */
                if (j > 0) {
                    float md = fminf(D[j * N + k], D[(j - 1) * N + k]);
                    if (isfinite(md) && md > 0.0f) {
                        rgb lo = L[(j - 1) * N + k];
                        float f = 2.0f * PM_PI * ct_minus * ct_minus * st_minus / ((float)N * md);
                        float dl[3] = {l.x - lo.x, l.y - lo.y, l.z - lo.z};
                        for (int ch = 0; ch < 3; ch++) tg[ch] = f3_madd(tg[ch], uk, f * dl[ch]);
                    }
                }
                /* Change across the φ boundary between cells k-1 and k (along v_k-). */
                int kp = k == 0 ? N - 1 : k - 1;
                float md = fminf(D[j * N + k], D[j * N + kp]);
                if (isfinite(md) && md > 0.0f) {
                    rgb lo = L[j * N + kp];
                    float f = ct_c * (ct_minus - ct_plus) / (md * st_c);
                    float dl[3] = {l.x - lo.x, l.y - lo.y, l.z - lo.z};
                    for (int ch = 0; ch < 3; ch++) tg[ch] = f3_madd(tg[ch], vkm, f * dl[ch]);
                }
            }
            float d = D[j * N + k];
            if (isfinite(d) && d > 0.0f) {
                inv_d += 1.0 / d;
                if (ct_c > 0.17f) dmin = fminf(dmin, d);
            }
        }
    }
    float norm = PM_PI / (float)(M * N);
    E = f3_scale(E, norm);
    for (int ch = 0; ch < 3; ch++) rg[ch] = f3_scale(rg[ch], norm);
    float R = inv_d > 0.0 ? (float)((double)(M * N) / inv_d) : INFINITY;
    if (isfinite(dmin)) R = fminf(R, dmin * 4.0f);
    /* Křivánek: the record may not extrapolate further than its gradient allows. */
    float ecomp[3] = {E.x, E.y, E.z};
    if (ics->gradients)
        for (int ch = 0; ch < 3; ch++) {
            float g = f3_len(tg[ch]);
            if (g > 0.0f && ecomp[ch] > 0.0f) R = fminf(R, ecomp[ch] / g);
        }
    float rmin = ics->min_px * px_size / ics->a, rmax = ics->max_px * px_size / ics->a;
    if (!isfinite(R)) R = rmax;
    R = pm_clampf(R, rmin, rmax);
    /* The clamp may raise R above E / |grad E| (a record next to a corner, where a gather ray
     * hits at a tiny distance, has a huge translational gradient). Extrapolating that gradient
     * over R would overshoot by many times E (found by the scale-invariance stress test: the
     * indirect layer came out 7x too bright, differently at every scene scale), so the
     * gradient is scaled down until |grad E| R <= E holds again. */
    if (ics->gradients)
        for (int ch = 0; ch < 3; ch++) {
            float g = f3_len(tg[ch]);
            if (g * R > ecomp[ch]) tg[ch] = f3_scale(tg[ch], g > 0.0f ? fmaxf(ecomp[ch], 0.0f) / (g * R) : 0.0f);
        }
    out->p = hit->p;
    out->n = n;
    out->e = E;
    out->r = R;
    for (int ch = 0; ch < 3; ch++) {
        out->rgrad[ch] = ics->gradients ? rg[ch] : f3s(0.0f);
        out->tgrad[ch] = ics->gradients ? tg[ch] : f3s(0.0f);
    }
}

/* ---- the fill ---- */

typedef struct {
    pm_irr_cache *cache;
    const pm_render_ctx *rc;
    const pm_ic_settings *ics;
    pm_ic_radiance_fn radiance;
    pm_thread_ctx *threads;
    int stride, first_level;
    int cols, rows;          /* candidates of this level, in a cols x rows lattice */
    pm_ic_record *out;
    unsigned char *have;
    const atomic_int *cancel;
} fill_ctx;

/* Follow the camera ray through delta scattering to the first non-delta hit (unweighted: only
 * where it lands matters), summing the distances along the way. */
typedef struct {
    pm_hit *hit;
    float tsum;
    bool found;
} first_acc;

static void first_surface(void *ctx, const pm_hit *hit, int k) { ((first_acc *)ctx)->tsum += hit->t; }

static pm_chain_next first_gather(void *ctx, pm_sampler *s, const pm_hit *hit, const pm_shade *sh, float3 wo, rgb beta, bool spec)
{
    first_acc *a = ctx;
    *a->hit = *hit;
    a->found = true;
    return PM_CHAIN_STOP;
}

static bool first_diffuse(const pm_render_ctx *rc, pm_sampler *s, float3 o, float3 d, pm_hit *hit, float *tsum)
{
    first_acc a = {hit, 0.0f, false};
    pm_chain c = {rc->settings->max_depth, NULL, NULL, false, &a, NULL, first_surface, first_gather};
    pm_chain_trace(&c, rc->scene, s, o, d);
    *tsum = a.tsum;
    return a.found;
}

bool pm_ic_usable(const pm_material *m) { return m && (m->type->traits & PM_BSDF_TRAIT_LAMBERTIAN); }

static void fill_row(void *ctx, int64_t item, int thread_index)
{
    fill_ctx *fc = ctx;
    const pm_render_ctx *rc = fc->rc;
    pm_thread_ctx *tc = &fc->threads[thread_index];
    int W = rc->camera->width;
    int y = (int)item * fc->stride;
    for (int ci = 0; ci < fc->cols; ci++) {
        int x = ci * fc->stride;
        size_t slot = (size_t)item * (size_t)fc->cols + (size_t)ci;
        fc->have[slot] = 0;
        if (fc->cancel && *fc->cancel) continue; /* a cancelled job stops within one record */
        /* Past the deadline a level after the first stops within one record (the records of
         * the coarser levels cover the image; the render gathers where none is valid). */
        if (!fc->first_level && fc->ics->hard_deadline_ns && pm_now_ns() > fc->ics->hard_deadline_ns) continue;
        /* Finer levels only visit the lattice points the coarser ones did not. */
        if (!fc->first_level && (x % (2 * fc->stride)) == 0 && (y % (2 * fc->stride)) == 0) continue;
        pm_sampler s = pm_sampler_make(rc->settings->seed, PM_DOMAIN_CACHE, (uint64_t)y * (uint64_t)W + (uint64_t)x, 0);
        float3 o, d;
        pm_camera_ray(rc->camera, (float)x + 0.5f, (float)y + 0.5f, (pm_float2){0.5f, 0.5f}, &o, &d);
        pm_hit hit;
        float tsum;
        if (!first_diffuse(rc, &s, o, d, &hit, &tsum) || !pm_ic_usable(hit.mat)) continue;
        pm_shade sh;
        pm_shade_init(&sh, &hit, f3_neg(d));
        rgb e;
        if (pm_ic_lookup(fc->cache, fc->ics->a, hit.p, sh.frame.n, &e)) continue;
        float px = tsum * 2.0f * rc->camera->tan_half_y / (float)rc->camera->height;
        pm_ic_compute(rc, tc, fc->ics, fc->radiance, &s, &hit, sh.frame.n, px, &fc->out[slot]);
        fc->have[slot] = 1;
    }
}

pm_status pm_ic_fill(pm_irr_cache *c, const pm_render_ctx *rc, const pm_ic_settings *ics, pm_ic_radiance_fn radiance,
                     pm_thread_ctx *threads, const atomic_int *cancel, pm_error *err)
{
    c->a = ics->a;
    c->min_rays = ics->rays;
    int W = rc->camera->width, H = rc->camera->height;
    int first = 1;
    double last_level_s = 0.0;
    pm_ic_settings lv = *ics; /* this level's settings (rays shrink under a deadline) */
    for (int stride = ics->stride; stride >= 1; stride /= 2) {
        /* Under a deadline: a finer level has up to 4x the candidates of the one before. If
         * that would not fit in the time left, its records get fewer rays (noisier, never
         * fewer records: where the cache has no record the render gathers, which costs more). */
        if (!first && ics->deadline_ns) {
            double left = (double)(ics->deadline_ns - pm_now_ns()) * 1e-9, cost = 4.0 * last_level_s;
            if (cost > left) {
                int rays = (int)((double)lv.rays * fmax(left, 0.0) / cost);
                lv.rays = rays < 16 ? 16 : rays;
                if (lv.rays < c->min_rays) c->min_rays = lv.rays;
            }
        }
        int64_t t_level = pm_now_ns();
        int cols = (W + stride - 1) / stride, rows = (H + stride - 1) / stride;
        fill_ctx fc = {c, rc, &lv, radiance, threads, stride, first, cols, rows, NULL, NULL, cancel};
        fc.out = malloc((size_t)cols * rows * sizeof *fc.out);
        fc.have = calloc((size_t)cols * rows, 1);
        if (!fc.out || !fc.have) {
            free(fc.out);
            free(fc.have);
            return pm_error_set(err, PM_ERR_NOMEM, "", "out of memory filling the irradiance cache");
        }
        pm_pool_run(rc->pool, rows, fill_row, &fc, cancel);
        int fail = 0;
        for (size_t i = 0; i < (size_t)cols * rows; i++)
            if (fc.have[i] && add_record(c, &fc.out[i], ics->a)) fail = 1;
        free(fc.out);
        free(fc.have);
        if (fail) return pm_error_set(err, PM_ERR_NOMEM, "", "out of memory filling the irradiance cache");
        if (cancel && *cancel) return pm_error_set(err, PM_ERR_CANCELLED, "", "cancelled");
        if (first || !ics->hard_deadline_ns || pm_now_ns() <= ics->hard_deadline_ns) c->finest = stride;
        last_level_s = (double)(pm_now_ns() - t_level) * 1e-9 * ((double)ics->rays / (double)lv.rays);
        first = 0;
    }
    return PM_OK;
}
