/* auto_rim.c — the `auto` integrator's emitter-rim probe: the part of the job's error that the
 * centred pilot window does not see and that no light transport method changes, the
 * anti-aliasing noise of pixels that see an emitter (or the environment) directly over part of
 * their area. It falls only with the camera samples a pixel gets — path's samples, sppm's and
 * progressive photonmap's passes — and with the renderers' stratified (Owen-scrambled Sobol)
 * pixel positions faster than 1/N, so a method with fewer, dearer samples pays for it at the
 * rim of a visible light even when it is the quieter one everywhere else (cornell-diffuse at
 * 20 s: sppm 9 passes against path's 16 samples is 0.69x path's RMSE without the light's
 * pixels and 1.54x with them; the 48x48 centred pilot sees no light).
 *
 * The probe, every ray counted (auto.c adds them to the pilot's work; no timing):
 *  A. first-hit emission (pm_hit_emission, or the escaped environment radiance) at the centre
 *     of every g-th pixel in x and y over the whole image (g the smallest of 2, 4, 8, 16 that
 *     fits its share); where the grid's corners of a cell differ by more than a threshold, the
 *     pixels of the cell are candidates;
 *  B. 4 samples in each candidate at the job's own pixel positions (render_tiles.c's
 *     interleaved path sampler); where they agree the pixel is taken as no rim;
 *  C. in the rest (the rim) RIM_K samples with path's sampler and RIM_K with the per-pass one
 *     (sppm.c, photonmap_progressive.c): for N = 1, 2, 4, 8 the squared error of the aligned
 *     N-sample block means against the pixel's other samples, averaged over blocks.
 * Candidates and rim pixels beyond the probe's share are thinned (every k-th, weighted k).
 * Stage A also keeps which grid points' first hit goes on through a delta (or non-gathering)
 * surface, where progressive photonmap casts its extra eye chains: auto_rim_chain_share gives
 * their share over a region (auto_predict.c scales the pilot window's chain rays to the image).
 * auto_rim_mse gives a region's rim mean squared error (per channel, as auto_msd) at N camera
 * samples: interpolated in log N between the measured levels, beyond 8 extrapolated with the
 * slope between N = 2 and 8 (bounded to [1, 2]). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "auto_internal.h"
#include "pm_camera.h"
#include "pm_integrator.h"
#include "pm_rng.h"

enum { RIM_K = 16, RIM_FIRST = 4 };

/* *chain (may be NULL): the first hit's material has a delta lobe or does not gather, so a
 * progressive pass's camera path goes on through it (photonmap_progressive.c's li) */
static rgb first_hit_emission(const pm_scene *scene, const pm_camera *cam, float px, float py, pm_float2 lens, bool *chain)
{
    float3 o, d;
    pm_camera_ray(cam, px, py, lens, &o, &d);
    pm_hit hit;
    bool h = pm_scene_intersect(scene, o, d, INFINITY, &hit);
    if (chain) *chain = h && hit.mat && (!pm_material_gathers(hit.mat) || (pm_material_flags(hit.mat) & PM_BSDF_SPECULAR));
    return h ? pm_hit_emission(scene, &hit, d) : pm_escaped_radiance(scene, d);
}

static float lum(rgb c) { return (c.x + c.y + c.z) * (1.0f / 3.0f); }

/* The camera sample si of pixel (x, y) with path's sampler (kind 0, render_tiles.c) or the
 * per-pass one (kind 1, sppm.c / photonmap_progressive.c). */
static rgb pixel_emission(const pm_scene *scene, const pm_camera *cam, uint64_t seed, int W, int x, int y, int kind, uint32_t si)
{
    uint64_t pixel = (uint64_t)y * (uint64_t)W + (uint64_t)x;
    pm_sampler s = kind == 0 ? pm_sampler_make(seed, PM_DOMAIN_PIXEL, pixel * 2 + (si & 1), si >> 1)
                             : pm_sampler_make(seed, PM_DOMAIN_PIXEL, pixel, si);
    pm_float2 pf = pm_next2(&s);
    pm_float2 pl = cam->aperture > 0.0f ? pm_next2(&s) : (pm_float2){0.5f, 0.5f};
    return first_hit_emission(scene, cam, (float)x + pf.u, (float)y + pf.v, pl, NULL);
}

void auto_rim_free(auto_rim *r)
{
    free(r->px), r->px = NULL, r->n = 0;
    free(r->chain), r->chain = NULL;
}

double auto_rim_chain_share(const auto_rim *r, int x0, int y0, int x1, int y1)
{
    if (!r->ran || !r->chain) return -1.0;
    size_t in = 0, ch = 0;
    for (int j = 0; j < r->gh; j++)
        for (int i = 0; i < r->gw; i++) {
            int x = i * r->grid, y = j * r->grid;
            if (x < x0 || x >= x1 || y < y0 || y >= y1) continue;
            in++;
            ch += r->chain[(size_t)j * r->gw + i];
        }
    return in ? (double)ch / (double)in : -1.0;
}

pm_status auto_rim_probe(const pm_render_job *job, double thresh, double share, auto_rim *r, pm_error *err)
{
    memset(r, 0, sizeof *r);
    const pm_scene *scene = job->scene;
    int W, H;
    pm_scene_image_size(scene, &W, &H);
    pm_camera cam;
    if (pm_camera_init(&cam, pm_scene_camera(scene), W, H, err) != PM_OK) return PM_ERR_INVALID;
    uint64_t seed = job->settings.seed;
    /* A: the coarsest grid is at most a quarter of the share */
    int g = 2;
    while (g < 16 && (double)(W / g + 2) * (H / g + 2) > 0.25 * share) g *= 2;
    int gw = (W - 1) / g + 1, gh = (H - 1) / g + 1;
    if ((double)gw * gh > 0.25 * share) return PM_OK; /* not run: r->ran stays false */
    float *G = malloc((size_t)gw * gh * sizeof *G);
    unsigned char *cand = calloc((size_t)W * H, 1);
    r->chain = malloc((size_t)gw * gh);
    if (!G || !cand || !r->chain) {
        free(G), free(cand), free(r->chain), r->chain = NULL;
        return pm_error_set(err, PM_ERR_NOMEM, "render.integrator", "out of memory for the auto pilot");
    }
    for (int j = 0; j < gh; j++)
        for (int i = 0; i < gw; i++) {
            bool ch;
            G[(size_t)j * gw + i] = lum(first_hit_emission(scene, &cam, (float)(i * g) + 0.5f, (float)(j * g) + 0.5f, (pm_float2){0.5f, 0.5f}, &ch));
            r->chain[(size_t)j * gw + i] = ch;
        }
    r->gw = gw, r->gh = gh;
    r->work += (double)gw * gh;
    size_t nc = 0;
    for (int j = 0; j < gh; j++)
        for (int i = 0; i < gw; i++) {
            float lo = G[(size_t)j * gw + i], hi = lo;
            for (int dj = 0; dj <= 1; dj++)
                for (int di = 0; di <= 1; di++) {
                    int ii = i + di < gw ? i + di : i, jj = j + dj < gh ? j + dj : j;
                    float v = G[(size_t)jj * gw + ii];
                    lo = fminf(lo, v), hi = fmaxf(hi, v);
                }
            if (!(hi - lo > thresh)) continue;
            for (int y = j * g; y <= (j + 1) * g && y < H; y++)
                for (int x = i * g; x <= (i + 1) * g && x < W; x++)
                    if (!cand[(size_t)y * W + x]) cand[(size_t)y * W + x] = 1, nc++;
        }
    free(G);
    r->ran = true, r->grid = g, r->candidates = nc;
    /* B: RIM_FIRST samples a candidate, thinned to a third of the share */
    double left = share - r->work;
    size_t kb = 1;
    while ((double)(nc / kb) * RIM_FIRST > left / 3.0 && kb < nc) kb *= 2;
    size_t cap_px = nc / kb + 1, nrim = 0;
    auto_rim_px *rim = malloc(cap_px * sizeof *rim);
    if (!rim) {
        free(cand);
        return pm_error_set(err, PM_ERR_NOMEM, "render.integrator", "out of memory for the auto pilot");
    }
    size_t seen = 0;
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            if (!cand[(size_t)y * W + x]) continue;
            if (seen++ % kb) continue;
            float lo = INFINITY, hi = -INFINITY;
            for (uint32_t si = 0; si < RIM_FIRST; si++) {
                float v = lum(pixel_emission(scene, &cam, seed, W, x, y, 0, si));
                lo = fminf(lo, v), hi = fmaxf(hi, v);
            }
            r->work += RIM_FIRST;
            if (!(hi - lo > thresh)) continue;
            if (nrim < cap_px) rim[nrim].x = x, rim[nrim].y = y, rim[nrim].w = (float)kb, nrim++;
        }
    free(cand);
    /* C: 2 x RIM_K samples a rim pixel, thinned to what is left of the share */
    left = share - r->work;
    size_t kc = 1;
    while ((double)(nrim / kc) * (2.0 * RIM_K - RIM_FIRST) > left && kc < nrim) kc *= 2;
    size_t nk = 0;
    for (size_t p = 0; p < nrim; p++) {
        if (p % kc) continue;
        auto_rim_px q = rim[p];
        q.w *= (float)kc;
        rgb v[2][RIM_K];
        for (int kind = 0; kind < 2; kind++)
            for (uint32_t si = 0; si < RIM_K; si++) v[kind][si] = pixel_emission(scene, &cam, seed, W, q.x, q.y, kind, si);
        r->work += 2.0 * RIM_K - RIM_FIRST;
        double tot[3] = {0, 0, 0};
        for (int kind = 0; kind < 2; kind++)
            for (int si = 0; si < RIM_K; si++) tot[0] += v[kind][si].x, tot[1] += v[kind][si].y, tot[2] += v[kind][si].z;
        for (int kind = 0; kind < 2; kind++)
            for (int l = 0; l < AUTO_RIM_LEVELS; l++) {
                int N = 1 << l, nb = RIM_K / N;
                double e2 = 0.0;
                for (int b = 0; b < nb; b++) {
                    double s[3] = {0, 0, 0};
                    for (int si = b * N; si < (b + 1) * N; si++) s[0] += v[kind][si].x, s[1] += v[kind][si].y, s[2] += v[kind][si].z;
                    for (int ch = 0; ch < 3; ch++) {
                        double d = s[ch] / N - (tot[ch] - s[ch]) / (2.0 * RIM_K - N);
                        e2 += d * d;
                    }
                }
                q.e2[kind][l] = (float)(e2 / (3.0 * nb));
            }
        rim[nk++] = q;
    }
    r->px = rim, r->n = nk;
    return PM_OK;
}

double auto_rim_mse(const auto_rim *r, int kind, int x0, int y0, int x1, int y1, double N)
{
    if (!r->ran || r->n == 0 || x1 <= x0 || y1 <= y0) return 0.0;
    double s[AUTO_RIM_LEVELS] = {0}, all[AUTO_RIM_LEVELS] = {0};
    for (size_t p = 0; p < r->n; p++) {
        const auto_rim_px *q = &r->px[p];
        bool in = q->x >= x0 && q->x < x1 && q->y >= y0 && q->y < y1;
        for (int l = 0; l < AUTO_RIM_LEVELS; l++) {
            all[l] += q->w * q->e2[kind][l];
            if (in) s[l] += q->w * q->e2[kind][l];
        }
    }
    double npx = (double)(x1 - x0) * (double)(y1 - y0), t = log2(fmax(N, 1.0));
    int top = AUTO_RIM_LEVELS - 1;
    double v;
    if (t >= top) {
        /* the slope of the whole rim (more pixels than the region's) between N = 2 and 8 */
        double beta = all[1] > 0.0 && all[top] > 0.0 ? log2(all[1] / all[top]) / (double)(top - 1) : 1.5;
        beta = fmin(fmax(beta, 1.0), 2.0);
        v = s[top] * pow(2.0, -beta * (t - top));
    } else {
        int l = (int)t;
        double f = t - l;
        v = s[l] > 0.0 && s[l + 1] > 0.0 ? exp((1.0 - f) * log(s[l]) + f * log(s[l + 1])) : (1.0 - f) * s[l] + f * s[l + 1];
    }
    return v / npx;
}

double auto_rim_adjust(const auto_ctx *c, int kind, int x0, int y0, int x1, int y1, double ms2, double rel, double n_pilot,
                       double law, double n_job, double *rim2)
{
    *rim2 = 0.0;
    if (!c->rim.ran) return rel * law;
    double seen = auto_rim_mse(&c->rim, kind, x0, y0, x1, y1, n_pilot) / ms2;
    /* the full image's rim relative to the window's squared mean, as the window's noise is */
    *rim2 = auto_rim_mse(&c->rim, kind, 0, 0, c->W, c->H, n_job) / ms2;
    return fmax(rel - seen, 0.0) * law + *rim2;
}
