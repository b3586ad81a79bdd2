/* photon_edge.c — the radius of a k-NN lookup on the dark side of a hard light edge
 * (pm_photon_edge_radius2, pm_photon_shrunk.h): the radius the lit side would use at the same
 * distance from the edge, so that the blur across the edge keeps the light's power (issue 16:
 * progressive photonmap read bench-real window's sunlit patch +1.4% bright in indirect light). */
#include "pm_photon_shrunk.h"

#include <string.h>

#include "pm_render.h"

static void sort_floats(float *v, int n) /* insertion sort: n is k (16 by default) */
{
    for (int i = 1; i < n; i++) {
        float t = v[i];
        int j = i;
        for (; j > 0 && v[j - 1] > t; j--) v[j] = v[j - 1];
        v[j] = t;
    }
}

/* The direction of (a, b) as a diamond angle in [0, 4): monotone in the angle, a quarter turn
 * per unit, and opposite directions exactly 2 apart, so it sorts and compares half-turns as the
 * angle does without trigonometry. */
static inline float diamond(float a, float b)
{
    if (b >= 0.0f) return a >= 0.0f ? (a + b > 0.0f ? b / (a + b) : 0.0f) : 1.0f - a / (b - a);
    return a < 0.0f ? 2.0f - b / (-a - b) : 3.0f + a / (a - b);
}

/* A unit vector (in the plane) in the direction of diamond angle p (any real). */
static inline void undiamond(float p, float *a, float *b)
{
    p = fmodf(p, 4.0f);
    if (p < 0.0f) p += 4.0f;
    int q = (int)p;
    float f = p - (float)q, x, y;
    switch (q & 3) {
    case 0: x = 1.0f - f, y = f; break;
    case 1: x = -f, y = 1.0f - f; break;
    case 2: x = f - 1.0f, y = -f; break;
    default: x = f, y = f - 1.0f; break;
    }
    float l = sqrtf(x * x + y * y);
    *a = x / l, *b = y / l;
}

float pm_photon_edge_radius2(const pm_photon_map *map, float3 x, float3 n, int k, float max_radius, int envelope,
                             pm_knn_scratch *ks, float r2)
{
    int m = ks->count, stray = PM_EDGE_STRAYS(m);
    if (m < 2 * stray + 3 || !ks->pts) return r2;
    const pm_photon *ph = pm_photon_map_photons(map);
    pm_frame fr = pm_frame_from_normal(n);
    /* the photons in the tangent plane; a screen first: a half-plane through x lies within 5
     * consecutive octants around x, so if no 5 of them hold m - strays photons, none does (most
     * lookups: a uniform density puts 10 of 16 in 5 octants on average) */
    float *pt = ks->pts + 2 * m; /* (a, b) pairs; the directions go before them */
    int oct[8] = {0};
    for (int i = 1; i <= m; i++) {
        const pm_photon *p = ph + ks->heap[i].index;
        float3 d = f3(p->pos[0] - x.x, p->pos[1] - x.y, p->pos[2] - x.z);
        float a = f3_dot(d, fr.s), b = f3_dot(d, fr.t);
        pt[2 * (i - 1)] = a, pt[2 * (i - 1) + 1] = b;
        int o = a >= 0.0f ? (b >= 0.0f ? (a >= b ? 0 : 1) : (a >= -b ? 7 : 6))
                          : (b >= 0.0f ? (-a >= b ? 3 : 2) : (-a >= -b ? 4 : 5));
        oct[o]++;
    }
    int c = oct[0] + oct[1] + oct[2] + oct[3] + oct[4], most = c; /* 5 octants from o, sliding */
    for (int o = 1; o < 8; o++) {
        c += oct[(o + 4) & 7] - oct[o - 1];
        if (c > most) most = c;
    }
    if (most < m - stray) return r2;
    /* the photons' directions around x (diamond angles), sorted, then again a turn on */
    float *ang = ks->pts;
    for (int i = 0; i < m; i++) ang[i] = diamond(pt[2 * i], pt[2 * i + 1]);
    sort_floats(ang, m);
    for (int i = 0; i < m; i++) ang[m + i] = ang[i] + 4.0f;
    /* the half-plane through x (its edge on a photon's direction) holding the most photons: all
     * but at most PM_EDGE_STRAYS(m) of them, or x is not on the dark side of an edge */
    int best = 0, start = 0;
    for (int i = 0, j = 0; i < m; i++) {
        if (j < i) j = i;
        while (j + 1 < i + m && ang[j + 1] - ang[i] <= 2.0f) j++;
        if (j - i + 1 > best) best = j - i + 1, start = i;
    }
    if (best < m - stray) return r2;
    /* u: toward those photons (the bisector of their directions); depth: how far they begin
     * along u, i.e. the edge */
    float ua, ub;
    undiamond(0.5f * (ang[start] + ang[start + best - 1]), &ua, &ub);
    float3 u = f3_add(f3_scale(fr.s, ua), f3_scale(fr.t, ub));
    /* the (strays + 1)-th nearest along u: the dark side's own photons between x and the edge
     * would put the edge too near (the dim half-plane's excess at s^2 = 1: 0.11 r_k with the
     * nearest, 0.073 with the third) */
    float *pr = ks->pts + 2 * m;
    int np = 0;
    for (int i = 1; i <= m; i++) {
        const pm_photon *p = ph + ks->heap[i].index;
        float3 d = f3(p->pos[0] - x.x, p->pos[1] - x.y, p->pos[2] - x.z);
        float a = f3_dot(d, u);
        if (a > 0.0f) pr[np++] = a;
    }
    if (np <= stray) return r2;
    sort_floats(pr, np);
    float depth = pr[stray];
    /* the mirror point: as deep on the photons' side as x is on the other */
    float3 xm = f3_add(x, f3_scale(u, 2.0f * depth));
    /* x's photons kept aside during the mirror point's query (2 m floats of pts) and put back:
     * those within s times a smaller radius are among them */
    pm_knn_entry *keep = (pm_knn_entry *)(void *)ks->pts;
    memcpy(keep, ks->heap + 1, (size_t)m * sizeof *keep);
    float rm2;
    int found = pm_photon_map_knn_region(map, xm, n, k, max_radius, envelope, NULL, ks, &rm2);
    memcpy(ks->heap + 1, keep, (size_t)m * sizeof *keep);
    ks->count = m;
    ks->r2 = r2;
    if (found < k || !(rm2 > 0.0f)) return r2;
    return fminf(r2, rm2);
}
