/* eye_split.c — how many camera samples a progressive pass spends per pixel on the emission
 * seen through delta chains (pm_eye_split in photon_common.h).
 *
 * A camera path through glass or a mirror that ends on a light (L S+ E: the light seen through
 * a glass bunny) carries rare, very bright samples that no photon map can help with: there is
 * no diffuse vertex. Per camera sample, photonmap has the same variance there as path (bench
 * glass: 99.5% of the squared error in 1% of the pixels, all in the specular layer), but a pass
 * costs many path samples (final gathering, lookups, new maps). The chain alone (the camera
 * path up to its first diffuse vertex, no estimates) costs a few rays, so a pass takes N chain
 * samples of such pixels: sample 0 is the full one, the others trace the chain only. Emission
 * does not depend on the maps, so a pixel's emission is the mean of all its samples over all
 * passes (the first passes, unsplit, weigh one sample each, not a pass each), and the image is
 * the passes' mean without emission plus that (unbiased: the samples are i.i.d. and the pixels
 * that take more are chosen from earlier passes only).
 *
 * N is the one minimising (A + B/N) (C + (N-1) c): A the variance of the per-pass estimates
 * without emission (all pixels), B the variance of one emission sample (summed over the split
 * pixels), C a pass's rays, c the rays of one chain in every split pixel —
 * N* = sqrt(B (C - c) / (A c)), from the earlier passes' samples (pixel by pixel across passes,
 * summed in pixel order, so the same for any thread count). Rays leave out the lookups' and
 * photon tracing's cost, which only makes N smaller than the optimum. */
#include <math.h>
#include <stdlib.h>

#include "photon_common.h"
#include "pm_limits.h"

pm_status pm_eye_split_init(pm_eye_split *es, size_t npx, pm_error *err)
{
    *es = (pm_eye_split){.npx = npx, .n = 1};
    es->sd = calloc(npx, sizeof *es->sd);
    es->sd2 = calloc(npx, sizeof *es->sd2);
    es->se = calloc(npx, sizeof *es->se);
    es->se2 = calloc(npx, sizeof *es->se2);
    es->nd = calloc(npx, sizeof *es->nd);
    es->ne = calloc(npx, sizeof *es->ne);
    es->crays = calloc(npx, sizeof *es->crays);
    es->flag = calloc(npx, sizeof *es->flag);
    bool oom = false;
    for (int l = 0; l < 5; l++) oom = oom || !(es->em[l] = calloc(npx * 3, sizeof(double)));
    es->emodd = calloc(npx * 3, sizeof(double));
    es->nem = calloc(npx, sizeof *es->nem);
    es->nemodd = calloc(npx, sizeof *es->nemodd);
    if (oom || !es->emodd || !es->nem || !es->nemodd || !es->sd || !es->sd2 || !es->se || !es->se2 || !es->nd || !es->ne ||
        !es->crays || !es->flag)
        return pm_error_set(err, PM_ERR_NOMEM, "render", "out of memory for %zu pixels", npx);
    return PM_OK;
}

void pm_eye_split_free(pm_eye_split *es)
{
    free(es->sd);
    free(es->sd2);
    free(es->se);
    free(es->se2);
    free(es->nd);
    free(es->ne);
    free(es->crays);
    free(es->flag);
    for (int l = 0; l < 5; l++) free(es->em[l]);
    free(es->emodd);
    free(es->nem);
    free(es->nemodd);
    *es = (pm_eye_split){0};
}

int pm_eye_split_count(const pm_eye_split *es, size_t px) { return es->flag && es->flag[px] ? es->n : 1; }

static double mean3(rgb v) { return ((double)v.x + (double)v.y + (double)v.z) / 3.0; }

void pm_eye_split_sample(pm_eye_split *es, size_t px, rgb emitted, int chain_rays, bool chain)
{
    double e = mean3(emitted);
    es->se[px] += e;
    es->se2[px] += e * e;
    es->ne[px]++;
    es->crays[px] += (uint64_t)(chain_rays > 0 ? chain_rays : 0);
    if (chain || e != 0.0) es->flag[px] = 1;
}

void pm_eye_split_pass(pm_eye_split *es, size_t px, rgb rest)
{
    double d = mean3(rest);
    es->sd[px] += d;
    es->sd2[px] += d * d;
    es->nd[px]++;
}

void pm_eye_split_emit(pm_eye_split *es, size_t px, const rgb *sum, int n, bool odd)
{
    size_t i = px * 3;
    for (int l = 0; l < 5; l++) {
        es->em[l][i] += sum[l].x;
        es->em[l][i + 1] += sum[l].y;
        es->em[l][i + 2] += sum[l].z;
    }
    es->nem[px] += (uint32_t)n;
    if (odd) {
        es->emodd[i] += sum[0].x;
        es->emodd[i + 1] += sum[0].y;
        es->emodd[i + 2] += sum[0].z;
        es->nemodd[px] += (uint32_t)n;
    }
}

double pm_eye_split_mean(const pm_eye_split *es, size_t px, int layer, int ch)
{
    return es->nem[px] ? es->em[layer][px * 3 + ch] / es->nem[px] : 0.0;
}

void pm_eye_split_halves(const pm_eye_split *es, size_t px, int ch, double *even, double *odd)
{
    size_t i = px * 3 + ch;
    uint32_t no = es->nemodd[px], ne = es->nem[px] - no;
    *odd = no ? es->emodd[i] / no : 0.0;
    *even = ne ? (es->em[0][i] - es->emodd[i]) / ne : 0.0;
}

/* Sum over pixels of the unbiased per-pixel variance (Σx² - (Σx)²/n)/(n-1), n >= 2. */
static double pixel_var(double s, double s2, uint32_t n)
{
    if (n < 2) return 0.0;
    double v = (s2 - s * s / n) / (n - 1);
    return v > 0.0 ? v : 0.0;
}

int pm_eye_split_decide(pm_eye_split *es, double pass_rays, double *var_rest, double *var_emit, double *chain_rays)
{
    double A = 0.0, B = 0.0, c = 0.0;
    bool enough = false;
    for (size_t px = 0; px < es->npx; px++) {
        A += pixel_var(es->sd[px], es->sd2[px], es->nd[px]);
        if (es->nd[px] >= 2) enough = true;
        if (!es->flag[px] || es->ne[px] == 0) continue;
        B += pixel_var(es->se[px], es->se2[px], es->ne[px]);
        c += (double)es->crays[px] / es->ne[px];
    }
    if (var_rest) *var_rest = A;
    if (var_emit) *var_emit = B;
    if (chain_rays) *chain_rays = c;
    int n = 1;
    if (enough && B > 0.0 && c > 0.0 && pass_rays > c) {
        double nstar = A > 0.0 ? sqrt(B * (pass_rays - c) / (A * c)) : (double)PM_MAX_EYE_SPLIT;
        n = nstar >= PM_MAX_EYE_SPLIT ? PM_MAX_EYE_SPLIT : nstar < 1.0 ? 1 : (int)lround(nstar);
    }
    es->n = n;
    return n;
}
