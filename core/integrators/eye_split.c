/* eye_split.c — how many camera samples a progressive pass spends per pixel on the emission
 * seen through delta chains (pm_eye_split in photon_common.h).
 *
 * A camera path through glass or a mirror that ends on a light (L S+ E: the light seen through
 * a glass bunny) carries rare, very bright samples that no photon map can help with: there is
 * no diffuse vertex. Per camera sample, photonmap has the same variance there as path (bench
 * glass: 99.5% of the squared error in 1% of the pixels, all in the specular layer), but a pass
 * costs many path samples (final gathering, lookups, new maps). The chain alone (the camera
 * path up to its first diffuse vertex, no estimates) costs a few rays. So every pass takes, per
 * pixel, its full sample (sample 0) and N_p >= 0 chains.
 *
 * The image's emission for a pixel is the equal-weight mean over its passes of each pass's own
 * mean of its N_p + 1 emission samples (sample 0's and the chains'). N_p is fixed before the
 * pass from the pixel's earlier passes only, so each pass mean is unbiased given N_p, and the
 * equal-weight mean of unbiased pass means is unbiased however N_p came from earlier samples
 * (a mean pooled over all samples, whose count depended on those samples, would not be: a pixel
 * that saw a firefly would take more chains and dilute it).
 *
 * N_p minimises (A + B/(N+1)) (C + N c) ~ (A + B/N) (C + N c): A the variance of the pixel's
 * per-pass estimate without emission, B that of one of its emission samples, C the cost of its
 * full sample, c that of its chain — N* = sqrt(B C / (A c)) (Neyman's allocation), from the
 * pixel's own history: A, C (rays) over its passes (at least two for A), B, c (rays) over all
 * its emission samples (chains included, at least two for B). Per pixel:
 *   - its samples never met a delta vertex nor a light: N_p = 0 (sample 0 alone; a chain that
 *     stops at the first diffuse vertex would see nothing);
 *   - they met a light but no delta vertex: N_p = clamp(round(N*), 1, PM_MAX_EYE_SPLIT);
 *   - they met a delta vertex but none reached emission yet: N_p = PM_MAX_EYE_SPLIT (64);
 *   - they met a delta vertex and one of them reached emission: N_p = PM_MAX_EYE_SPLIT_SEEN
 *     (256), from the decision after that pass on.
 *   There N* from the pixel's own samples falls far short: a firefly seen rarely (or not yet)
 *   leaves B unknown or low, and C in rays leaves out what dominates a pass (photon tracing,
 *   lookups); with the equal-weight mean a firefly in a pass of few chains then weighs a whole
 *   pass. Measured on bench glass, seeds 1-2, beauty RMSE: N* at least sqrt(C/c) (Neyman's for
 *   B = A) 0.43, 0.47 at 5 s (the pooled decision of before: 0.12, 0.20); 64 while no emission
 *   is seen, then N* at least sqrt(C/c): 0.167, 0.205 at 7 passes; always 64: 0.096, 0.122 at 7
 *   passes (pooled: 0.107, 0.132). And (h31; seeds 1-3, 8 passes of 128x128; the chains are
 *   ~30% of a pass's CPU time there): always 64 0.088, 0.110, 0.093 (1.02M chains); 64, 128 once
 *   emission is seen 0.080, 0.094, 0.087 (1.12M); 64, 256 0.076, 0.091, 0.079 (1.31M, ~+10% CPU);
 *   64, 512 0.074, 0.089, 0.079 (+15-30% CPU); 64, max(64, N*) up to 255 0.078, 0.096, 0.084
 *   (1.17M): the pixels that have seen a light through glass carry the squared error (their
 *   B = L² p (1 - p) is the largest), more chains there pay, and their own N* is too noisy to
 *   choose how many. Fewer chains for delta pixels that saw no emission lose: on glass 83% of
 *   them see none in 16 passes, but 16% of the emission of those that do comes first after
 *   260-1040 chains (cornell-refraction: 42%), and such a late firefly in a pass of few chains
 *   weighs far more: 16 chains after two passes unseen 0.115, 0.133, 0.115; 64 sqrt(128 / M), at
 *   least 8, after M >= 128 unseen 0.090, 0.112, 0.096 at ~5% less CPU (no gain per second).
 *   The cost: a delta pixel that never sees a light (a mirror showing a wall) keeps 64 chains.
 * The first pass has no history: there each pixel's chains follow its own sample 0 (1, or
 * PM_MAX_EYE_SPLIT if sample 0 met a delta vertex), and that pass's emission is the mean of its
 * chains alone (independent of sample 0, so unbiased though their count is not).
 * The state is per pixel (the pixel's own passes), so N_p, and the pixel, are the same for any
 * thread count, tile size or region (a farm band) of the image. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "photon_common.h"
#include "pm_limits.h"

pm_status pm_eye_split_init(pm_eye_split *es, size_t npx, pm_error *err)
{
    *es = (pm_eye_split){.npx = npx};
    es->frays = calloc(npx, sizeof *es->frays);
    es->nx = calloc(npx, sizeof *es->nx);
    es->sd = calloc(npx, sizeof *es->sd);
    es->sd2 = calloc(npx, sizeof *es->sd2);
    es->se = calloc(npx, sizeof *es->se);
    es->se2 = calloc(npx, sizeof *es->se2);
    es->nd = calloc(npx, sizeof *es->nd);
    es->ne = calloc(npx, sizeof *es->ne);
    es->crays = calloc(npx, sizeof *es->crays);
    es->flag = calloc(npx, sizeof *es->flag);
    bool oom = false;
    for (int l = 0; l < 3; l++) oom = oom || !(es->em[l] = calloc(npx * 3, sizeof(double)));
    es->emodd = calloc(npx * 3, sizeof(double));
    es->nem = calloc(npx, sizeof *es->nem);
    es->nemodd = calloc(npx, sizeof *es->nemodd);
    if (oom || !es->emodd || !es->nem || !es->nemodd || !es->sd || !es->sd2 || !es->se || !es->se2 || !es->nd || !es->ne ||
        !es->crays || !es->flag || !es->frays || !es->nx)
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
    free(es->frays);
    free(es->nx);
    for (int l = 0; l < 3; l++) free(es->em[l]);
    free(es->emodd);
    free(es->nem);
    free(es->nemodd);
    *es = (pm_eye_split){0};
}

int pm_eye_split_count(const pm_eye_split *es, size_t px) { return es->nx ? es->nx[px] : 0; }

static double mean3(rgb v) { return ((double)v.x + (double)v.y + (double)v.z) / 3.0; }

void pm_eye_split_sample(pm_eye_split *es, size_t px, rgb emitted, int chain_rays, bool chain)
{
    double e = mean3(emitted);
    es->se[px] += e;
    es->se2[px] += e * e;
    es->ne[px]++;
    es->crays[px] += (uint64_t)(chain_rays > 0 ? chain_rays : 0);
    if (chain) es->flag[px] |= 2;
    if (e != 0.0) es->flag[px] |= 1;
}

void pm_eye_split_pass(pm_eye_split *es, size_t px, rgb rest, uint64_t rays)
{
    es->frays[px] += rays;
    double d = mean3(rest);
    es->sd[px] += d;
    es->sd2[px] += d * d;
    es->nd[px]++;
}

void pm_eye_split_emit(pm_eye_split *es, size_t px, const rgb *sum, int n, bool odd)
{
    size_t i = px * 3;
    double w = 1.0 / (n > 0 ? n : 1); /* this pass's own mean: passes weigh the same */
    for (int l = 0; l < 3; l++) { /* emission reaches beauty, direct and specular only (pm_camera_vertex) */
        es->em[l][i] += sum[l].x * w;
        es->em[l][i + 1] += sum[l].y * w;
        es->em[l][i + 2] += sum[l].z * w;
    }
    es->nem[px]++;
    if (odd) {
        es->emodd[i] += sum[0].x * w;
        es->emodd[i + 1] += sum[0].y * w;
        es->emodd[i + 2] += sum[0].z * w;
        es->nemodd[px]++;
    }
}

double pm_eye_split_mean(const pm_eye_split *es, size_t px, int layer, int ch)
{
    return es->nem[px] && layer < 3 ? es->em[layer][px * 3 + ch] / es->nem[px] : 0.0;
}

void pm_eye_split_halves(const pm_eye_split *es, size_t px, int ch, double *even, double *odd)
{
    size_t i = px * 3 + ch;
    uint32_t no = es->nemodd[px], ne = es->nem[px] - no;
    *odd = no ? es->emodd[i] / no : 0.0;
    *even = ne ? (es->em[0][i] - es->emodd[i]) / ne : 0.0;
}

/* The unbiased variance (Σx² - (Σx)²/n)/(n-1) of n >= 2 samples; -1 for fewer (unknown). */
static double sample_var(double s, double s2, uint32_t n)
{
    if (n < 2) return -1.0;
    double v = (s2 - s * s / n) / (n - 1);
    return v > 0.0 ? v : 0.0;
}

/* Pixel px's chains for its next pass from its own history (the rule in the comment above). */
static int pixel_n(const pm_eye_split *es, size_t px)
{
    if (!es->flag[px] || es->nd[px] == 0 || es->ne[px] == 0) return 0;
    if (es->flag[px] & 2) { /* met a delta vertex: the most, more once emission came through it */
        return es->flag[px] & 1 ? PM_MAX_EYE_SPLIT_SEEN : PM_MAX_EYE_SPLIT;
    }
    double C = (double)es->frays[px] / es->nd[px], c = (double)es->crays[px] / es->ne[px];
    if (c <= 0.0) c = 1.0;
    double A = sample_var(es->sd[px], es->sd2[px], es->nd[px]), B = sample_var(es->se[px], es->se2[px], es->ne[px]);
    double nstar = 0.0;
    if (A >= 0.0 && B > 0.0) nstar = A > 0.0 ? sqrt(B * C / (A * c)) : (double)PM_MAX_EYE_SPLIT;
    return nstar >= PM_MAX_EYE_SPLIT ? PM_MAX_EYE_SPLIT : nstar < 1.0 ? 1 : (int)lround(nstar);
}

int pm_eye_split_decide(pm_eye_split *es, int *nsplit, double *mean_n)
{
    int top = 0, split = 0;
    double sum = 0.0;
    for (size_t px = 0; px < es->npx; px++) {
        int n = pixel_n(es, px);
        es->nx[px] = (uint16_t)n;
        if (n > top) top = n;
        if (n > 0) {
            split++;
            sum += n;
        }
    }
    if (nsplit) *nsplit = split;
    if (mean_n) *mean_n = split ? sum / split : 0.0;
    return top;
}
