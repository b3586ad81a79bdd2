/* eye_split.c — how many camera samples a progressive pass spends per pixel on the emission
 * seen through delta chains (pm_eye_split in photon_common.h).
 *
 * A camera path through glass or a mirror that ends on a light (L S+ E: the light seen through
 * a glass bunny) carries rare, very bright samples that no photon map can help with: there is
 * no diffuse vertex. Per camera sample, photonmap has the same variance there as path (bench
 * glass: 99.5% of the squared error in 1% of the pixels, all in the specular layer), but a pass
 * costs many path samples (final gathering, lookups, new maps). The chain alone (the camera
 * path up to its first diffuse vertex, no estimates) costs a few rays. So every pass takes, per
 * pixel, its full sample (sample 0) and N >= 1 chains; the image's emission is the mean over
 * all passes of the chains' emission (they do not depend on the maps, so they pool: a firefly
 * seen early weighs one chain, not a whole pass), the rest the mean of the passes' sample 0.
 * Sample 0's emission is left out of the image: it is the pilot whose statistics choose N, so
 * the chains counted are independent of how many were taken (a pooled mean whose count
 * depended on its own samples would be biased low: a pixel that saw a firefly would dilute it).
 *
 * N minimises (A + B/N) (C + N c): A the variance of a per-pass estimate without emission, B
 * that of one emission sample, C the rays of a full sample, c those of a chain
 * — N* = sqrt(B C / (A c)) (Neyman's allocation), from sample 0 of the earlier passes only (at
 * least two). The sums are pooled over the image (A, C) and over the pixels whose sample 0 met
 * a delta vertex or a light (B, c; those take N chains): per pixel, one sample 0 per pass sees
 * a rare firefly too seldom to find the pixels that need chains (bench glass: 31 of ~2000).
 * Pixel sums in pixel order: the same for any thread count; a region (a farm band) pools its
 * own pixels, so its N, and its noise, may differ from the whole image's.
 * Rays leave out the lookups' and photon tracing's cost, which only makes N smaller than the
 * optimum. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "photon_common.h"
#include "pm_limits.h"

pm_status pm_eye_split_init(pm_eye_split *es, size_t npx, pm_error *err)
{
    *es = (pm_eye_split){.npx = npx};
    es->frays = calloc(npx, sizeof *es->frays);
    es->nx = malloc(npx * sizeof *es->nx);
    if (es->nx) memset(es->nx, 1, npx * sizeof *es->nx);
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
    for (int l = 0; l < 5; l++) free(es->em[l]);
    free(es->emodd);
    free(es->nem);
    free(es->nemodd);
    *es = (pm_eye_split){0};
}

int pm_eye_split_count(const pm_eye_split *es, size_t px) { return es->nx ? es->nx[px] : 1; }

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

int pm_eye_split_decide(pm_eye_split *es, int *nsplit, double *mean_n)
{
    /* pooled: A over all pixels, B and c over those whose sample 0 met a delta vertex or a light */
    double A = 0.0, B = 0.0, C = 0.0, c = 0.0;
    bool enough = false;
    int flagged = 0;
    for (size_t px = 0; px < es->npx; px++) {
        if (es->nd[px] >= 2) enough = true;
        A += pixel_var(es->sd[px], es->sd2[px], es->nd[px]);
        if (es->nd[px]) C += (double)es->frays[px] / es->nd[px];
        if (!es->flag[px] || es->ne[px] == 0) continue;
        flagged++;
        B += pixel_var(es->se[px], es->se2[px], es->ne[px]);
        c += (double)es->crays[px] / es->ne[px];
    }
    int n = 1;
    if (enough && B > 0.0 && c > 0.0 && C > 0.0) {
        double nstar = A > 0.0 ? sqrt(B * C / (A * c)) : (double)PM_MAX_EYE_SPLIT;
        n = nstar >= PM_MAX_EYE_SPLIT ? PM_MAX_EYE_SPLIT : nstar < 1.0 ? 1 : (int)lround(nstar);
    }
    for (size_t px = 0; px < es->npx; px++) es->nx[px] = (uint8_t)(es->flag[px] ? n : 1);
    if (nsplit) *nsplit = n > 1 ? flagged : 0;
    if (mean_n) *mean_n = n;
    return n;
}
