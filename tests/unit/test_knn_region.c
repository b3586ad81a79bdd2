/* test_knn_region.c — pm_photon_map_knn_region (core/photon/photon_kdtree_query.c) against brute
 * force: the k nearest photons (sphere and disc envelopes, back-face test) that lie inside a lookup
 * region (pm_photon_region.h), for regions with every sector open, some cut, all cut alike, and cut
 * to zero. The brute force tests each photon with pm_region_contains itself (the sector from atan2f),
 * so it checks that the k-NN's shortcut (the sector looked up only between the least and greatest
 * sector radius) keeps exactly the same photons. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>
#include <stdlib.h>

#include <cmocka.h>

#include "photon/pm_photon_map.h"
#include "photon/pm_photon_region.h"
#include "pm_render.h"

static uint64_t rng_state = 0x9e3779b97f4a7c15ull;
static float rnd(void)
{
    rng_state ^= rng_state << 13;
    rng_state ^= rng_state >> 7;
    rng_state ^= rng_state << 17;
    return (float)((rng_state >> 40) * (1.0 / 16777216.0));
}

typedef struct {
    float d2;
    uint32_t index;
} entry;
static int cmp_entry(const void *a, const void *b)
{
    const entry *x = a, *y = b;
    if (x->d2 != y->d2) return x->d2 < y->d2 ? -1 : 1;
    return x->index < y->index ? -1 : (x->index > y->index);
}

/* the candidates of a query, in the lookup's metric, sorted */
static size_t brute(const pm_photon *ph, size_t n, float3 x, float3 nrm, bool disc, const pm_region *g, entry *out)
{
    size_t c = 0;
    for (size_t i = 0; i < n; i++) {
        const pm_photon *p = ph + i;
        float dx = p->pos[0] - x.x, dy = p->pos[1] - x.y, dz = p->pos[2] - x.z;
        float d2 = dx * dx + dy * dy + dz * dz;
        if (disc) {
            float h = dx * nrm.x + dy * nrm.y + dz * nrm.z;
            float h2 = h * h, t2 = d2 - h2;
            h2 *= 1.0f / (PM_DISC_THICKNESS * PM_DISC_THICKNESS);
            d2 = t2 > h2 ? t2 : h2;
        }
        if (!(f3_dot(pm_photon_dir(p), nrm) > 0.0f)) continue;
        if (!pm_photon_on_surface(p, x, nrm)) continue;
        if (!pm_region_contains(g, dx, dy, dz)) continue;
        out[c++] = (entry){d2, (uint32_t)i};
    }
    qsort(out, c, sizeof *out, cmp_entry);
    return c;
}

static void test_knn_region_vs_brute_force(void **state)
{
    (void)state;
    const size_t n = 6000;
    pm_photon *in = malloc(n * sizeof *in);
    for (size_t i = 0; i < n; i++) { /* a unit square of floor, a few photons lifted off it */
        float z = i % 7 == 0 ? 0.02f * (rnd() - 0.5f) : 0.0f;
        in[i] = pm_photon_make(f3(rnd(), rnd(), z), f3(1.0f, 1.0f, 1.0f), f3_norm(f3(rnd() - 0.5f, rnd() - 0.5f, 1.0f)), 0);
    }
    pm_photon_map *m = pm_photon_map_build(in, n);
    const pm_photon *ph = pm_photon_map_photons(m);
    entry *all = malloc(n * sizeof *all);
    pm_knn_scratch s;
    assert_int_equal(pm_knn_scratch_init(&s, 200, NULL), PM_OK);
    const int ks[] = {1, 16, 100};
    int compared = 0, cut_photons = 0;
    for (int q = 0; q < 120; q++) {
        float3 x = f3(rnd(), rnd(), 0.0f);
        float3 nrm = q % 2 ? f3(0.0f, 0.0f, 1.0f) : f3_norm(f3(0.1f * (rnd() - 0.5f), 0.1f * (rnd() - 0.5f), 1.0f));
        float rmax = 0.05f + 0.2f * rnd();
        pm_region g;
        pm_region_disc(&g, nrm, rmax);
        int kind = q % 4; /* 0: open; 1: some sectors cut; 2: all cut to one radius; 3: some cut to 0 */
        g.bounded = 0;
        for (int j = 0; j < PM_REGION_SECTORS; j++) {
            float r = rmax;
            if (kind == 1 && rnd() < 0.5f) r = rmax * rnd();
            if (kind == 2) r = 0.5f * rmax;
            if (kind == 3 && j % 3 == 0) r = 0.0f;
            g.r2[j] = r * r;
            if (r < rmax) g.bounded++;
        }
        for (int disc = 0; disc < 2; disc++) {
            pm_region o; /* no cut: how many photons the region leaves out */
            pm_region_disc(&o, nrm, INFINITY);
            size_t open = brute(ph, n, x, nrm, disc, &o, all);
            size_t nall = brute(ph, n, x, nrm, disc, &g, all);
            cut_photons += (int)(open - nall);
            for (int ik = 0; ik < 3; ik++) {
                float r2;
                int k = ks[ik];
                int got = pm_photon_map_knn_region(m, x, nrm, k, rmax, disc ? PM_ENVELOPE_DISC : PM_ENVELOPE_SPHERE, &g, &s, &r2);
                size_t within = 0;
                while (within < nall && all[within].d2 < rmax * rmax) within++;
                size_t expect = within < (size_t)k ? within : (size_t)k;
                assert_int_equal(got, (int)expect);
                /* the same photons (no ties: positions are random floats) */
                uint32_t a[200], b[200];
                for (size_t i = 0; i < expect; i++) a[i] = s.heap[i + 1].index, b[i] = all[i].index;
                for (size_t i = 0; i < expect; i++) {
                    bool in_b = false;
                    for (size_t j = 0; j < expect; j++) in_b |= a[i] == b[j];
                    assert_true(in_b);
                }
                if (expect == (size_t)k) assert_true(fabsf(r2 - all[k - 1].d2) <= 1e-6f * all[k - 1].d2);
                compared++;
            }
        }
    }
    assert_true(compared == 120 * 2 * 3);
    assert_true(cut_photons > 1000); /* the regions did cut photons away */
    pm_knn_scratch_release(&s);
    free(all);
    pm_photon_map_free(m);
    free(in);
}

int main(void)
{
    const struct CMUnitTest tests[] = {cmocka_unit_test(test_knn_region_vs_brute_force)};
    return cmocka_run_group_tests(tests, NULL, NULL);
}
