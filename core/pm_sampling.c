/* pm_sampling.c — the discrete 1-D distribution and the piecewise-constant 2-D one (the
 * non-inline part of the sampling module). */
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

int pm_distrib2d_init(pm_distrib2d *d, const float *weights, int nu, int nv)
{
    d->nu = d->nv = 0;
    d->cond = NULL;
    d->marginal.n = 0;
    d->marginal.cdf = d->marginal.pmf = NULL;
    if (nu <= 0 || nv <= 0) return -1;
    float *row = malloc(sizeof(float) * (size_t)nv), *ones = malloc(sizeof(float) * (size_t)nu);
    d->cond = calloc((size_t)nv, sizeof *d->cond);
    if (!row || !ones || !d->cond) goto fail;
    for (int i = 0; i < nu; i++) ones[i] = 1.0f;
    d->nv = nv;
    for (int v = 0; v < nv; v++) {
        const float *w = weights + (size_t)v * (size_t)nu;
        double t = 0.0;
        for (int i = 0; i < nu; i++) t += w[i] > 0.0f ? w[i] : 0.0f;
        row[v] = (float)t;
        if (pm_distrib1d_init(&d->cond[v], t > 0.0 ? w : ones, nu) != 0) goto fail;
    }
    if (pm_distrib1d_init(&d->marginal, row, nv) != 0) goto fail;
    d->nu = nu;
    free(row);
    free(ones);
    return 0;
fail:
    free(row);
    free(ones);
    pm_distrib2d_free(d);
    return -1;
}

void pm_distrib2d_free(pm_distrib2d *d)
{
    for (int v = 0; d->cond && v < d->nv; v++) pm_distrib1d_free(&d->cond[v]);
    free(d->cond);
    d->cond = NULL;
    pm_distrib1d_free(&d->marginal);
    d->nu = d->nv = 0;
}

pm_float2 pm_distrib2d_sample(const pm_distrib2d *d, pm_float2 u, float *pdf)
{
    float pv, pu, rv, ru;
    int v = pm_distrib1d_sample(&d->marginal, u.v, &pv, &rv);
    int c = pm_distrib1d_sample(&d->cond[v], u.u, &pu, &ru);
    *pdf = pv * pu * (float)d->nu * (float)d->nv;
    pm_float2 p = {((float)c + ru) / (float)d->nu, ((float)v + rv) / (float)d->nv};
    if (p.u >= 1.0f) p.u = 0.99999994f;
    if (p.v >= 1.0f) p.v = 0.99999994f;
    return p;
}

float pm_distrib2d_pdf(const pm_distrib2d *d, pm_float2 p)
{
    if (d->nu <= 0) return 0.0f;
    int c = (int)(p.u * (float)d->nu), v = (int)(p.v * (float)d->nv);
    c = c < 0 ? 0 : (c >= d->nu ? d->nu - 1 : c);
    v = v < 0 ? 0 : (v >= d->nv ? d->nv - 1 : v);
    return d->marginal.pmf[v] * d->cond[v].pmf[c] * (float)d->nu * (float)d->nv;
}
