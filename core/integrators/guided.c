/* guided.c — the photon-guided gather distribution (see guided.h). */
#include "guided.h"

static int cell_of(float3 w, float *cu, float *cv)
{
    float u = pm_clampf(1.0f - w.z * w.z, 0.0f, 0.99999994f); /* sin² θ */
    float phi = atan2f(w.y, w.x);
    if (phi < 0.0f) phi += 2.0f * PM_PI;
    float v = pm_clampf(phi * PM_INV_2PI, 0.0f, 0.99999994f);
    if (cu) *cu = u;
    if (cv) *cv = v;
    return (int)(u * PM_GUIDE_NT) * PM_GUIDE_NP + (int)(v * PM_GUIDE_NP);
}

void pm_guide_build(pm_guide *g, const pm_photon_map *map, pm_knn_scratch *ks, float3 x, const pm_frame *fr, int k,
                    float radius, float mix)
{
    float h[PM_GUIDE_CELLS] = {0};
    double total = 0.0;
    g->photons = 0;
    int found = map ? pm_photon_map_knn_surface(map, x, fr->n, k, radius, 1, ks, NULL) : 0;
    const pm_photon *ph = map ? pm_photon_map_photons(map) : NULL;
    for (int i = 1; i <= found; i++) {
        const pm_photon *p = &ph[ks->heap[i].index];
        float3 w = pm_frame_to_local(fr, pm_photon_dir(p));
        if (w.z <= 0.0f) continue;
        float e = rgb_luminance(pm_photon_power(p));
        /* The histogram is of incoming power; over the cosine parameter square the photons
         * already carry the cosine (their density), so the power alone is the target. */
        h[cell_of(w, NULL, NULL)] += e;
        total += e;
        g->photons++;
    }
    float m = total > 0.0 ? mix : 1.0f;
    float acc = 0.0f;
    g->cdf[0] = 0.0f;
    for (int c = 0; c < PM_GUIDE_CELLS; c++) {
        float hp = total > 0.0 ? (float)(h[c] / total) : 0.0f;
        g->p[c] = (1.0f - m) * hp + m / (float)PM_GUIDE_CELLS;
        acc += g->p[c];
        g->cdf[c + 1] = acc;
    }
    for (int c = 1; c <= PM_GUIDE_CELLS; c++) g->cdf[c] /= acc;
    for (int c = 0; c < PM_GUIDE_CELLS; c++) g->p[c] /= acc;
    g->cdf[PM_GUIDE_CELLS] = 1.0f;
}

float3 pm_guide_sample(const pm_guide *g, float u1, pm_float2 u2, float *pdf)
{
    int lo = 0, hi = PM_GUIDE_CELLS - 1;
    while (lo < hi) {
        int mid = (lo + hi + 1) / 2;
        if (g->cdf[mid] <= u1) lo = mid;
        else hi = mid - 1;
    }
    while (lo < PM_GUIDE_CELLS - 1 && g->p[lo] == 0.0f) lo++;
    int it = lo / PM_GUIDE_NP, ip = lo % PM_GUIDE_NP;
    float u = ((float)it + u2.u) / PM_GUIDE_NT, v = ((float)ip + u2.v) / PM_GUIDE_NP;
    float st = sqrtf(u), ct = pm_safe_sqrt(1.0f - u), phi = 2.0f * PM_PI * v;
    float3 w = f3(st * cosf(phi), st * sinf(phi), ct);
    *pdf = g->p[lo] * (float)PM_GUIDE_CELLS * ct * PM_INV_PI;
    return w;
}

float pm_guide_pdf(const pm_guide *g, float3 w)
{
    if (w.z <= 0.0f) return 0.0f;
    return g->p[cell_of(w, NULL, NULL)] * (float)PM_GUIDE_CELLS * w.z * PM_INV_PI;
}
