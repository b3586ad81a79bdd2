/* pm_sampling.c — the discrete distribution (the non-inline part of the sampling module). */
#include "pm_sampling.h"

#include <stdlib.h>

int pm_distrib1d_init(pm_distrib1d *d, const float *weights, int n)
{
    d->n = 0;
    d->cdf = d->pmf = NULL;
    d->total = 0.0;
    if (n <= 0) return -1;
    double total = 0.0;
    for (int i = 0; i < n; i++) total += weights[i] > 0.0f ? weights[i] : 0.0f;
    if (!(total > 0.0)) return -1;
    d->cdf = malloc(sizeof(float) * (size_t)(n + 1));
    d->pmf = malloc(sizeof(float) * (size_t)n);
    if (!d->cdf || !d->pmf) {
        pm_distrib1d_free(d);
        return -1;
    }
    double acc = 0.0;
    d->cdf[0] = 0.0f;
    for (int i = 0; i < n; i++) {
        double w = weights[i] > 0.0f ? weights[i] : 0.0f;
        d->pmf[i] = (float)(w / total);
        acc += w;
        d->cdf[i + 1] = (float)(acc / total);
    }
    d->cdf[n] = 1.0f;
    d->n = n;
    d->total = total;
    return 0;
}

void pm_distrib1d_free(pm_distrib1d *d)
{
    free(d->cdf);
    free(d->pmf);
    d->cdf = d->pmf = NULL;
    d->n = 0;
}

int pm_distrib1d_sample(const pm_distrib1d *d, float u, float *pmf, float *remapped)
{
    /* Largest i with cdf[i] <= u, skipping zero-probability items. */
    int lo = 0, hi = d->n - 1;
    while (lo < hi) {
        int mid = (lo + hi + 1) / 2;
        if (d->cdf[mid] <= u) lo = mid;
        else hi = mid - 1;
    }
    while (lo > 0 && d->pmf[lo] == 0.0f) lo--;
    while (lo < d->n - 1 && d->pmf[lo] == 0.0f) lo++;
    if (pmf) *pmf = d->pmf[lo];
    if (remapped) {
        float w = d->cdf[lo + 1] - d->cdf[lo];
        float r = w > 0.0f ? (u - d->cdf[lo]) / w : 0.5f;
        *remapped = pm_clampf(r, 0.0f, 0.99999994f);
    }
    return lo;
}
