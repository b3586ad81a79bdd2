/* test_eye_split.c — progressive photonmap's extra camera chains for the emission seen through
 * delta chains (core/integrators/eye_split.c), against mathematics:
 *   - a large area light (radiance L) seen through a glass slab (two parallel faces, ior n) at
 *     near-normal incidence: a camera sample's emission is L if it refracts through both faces
 *     (after any even number of internal reflections) and 0 otherwise (reflected back into the
 *     empty half-space), so it is Bernoulli with p = (1-R)² Σ_k R^(2k) = (1-R)/(1+R),
 *     R = ((n-1)/(n+1))² (no Russian roulette). The lower half of the image is a dark diffuse floor
 *     lit by the same light (photon maps, final gathering). After P passes:
 *       the slab pixels' mean is L p (within 5 standard errors of P samples per pixel);
 *       their spread across pixels (all have the same expectation) is below a quarter of
 *       L² p (1-p) / P, what one emission sample per pass leaves (photonmap before the chains:
 *       that ratio is 1 ± 0.1), and above half of what the chains' stratification must leave
 *       (the front face's Fresnel choice rounds the number of chains it reflects, below); the same
 *       pixels with one thread as with two, and each band of a 2-band split (render.split)
 *       bit for bit the whole image's rows;
 *   - N: per pixel from its own hand-made statistics: PM_MAX_EYE_SPLIT for pixels that met a
 *     delta vertex, PM_MAX_EYE_SPLIT_SEEN once one of their samples also reached emission (only
 *     from the decision after that pass), Neyman's allocation sqrt(B C / (A c)) (at least 1) for a light seen directly, 0
 *     for the rest; the emission the equal-weight mean of the passes' means. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../../core/integrators/photon_common.h"
#include "pm_limits.h"
#include "pm_render.h"
#include "test_scenes.h"
#include "render_fixture.h"

#define RES 32
#define PASSES 6
#define LE 1.0f
#define IOR 1.5f

/* Camera at the origin looking down +z (fov 20°); the light z = 5 facing it; the slab's faces
 * z = 1 and 1.1 over x in [0, 1] (the image's left half: the camera's right is -x); the floor y = -0.4. */
static pm_scene *slab_scene(void)
{
    pm_scene_desc d;
    memset(&d, 0, sizeof d);
    int floor = ts_add_lambert(&d, "floor", 0.05f, 0.05f, 0.05f); /* dark: little rest variance, so N is large */
    int glass = ts_add_material(&d, "glass", "dielectric");
    ts_mat_float(&d.materials[glass], "ior", IOR);
    ts_add_quad(&d, f3(-3, -0.4f, 0), f3(0, 0, 6), f3(6, 0, 0), floor);        /* normal +y */
    ts_add_quad(&d, f3(0, -1, 1.0f), f3(0, 2, 0), f3(1, 0, 0), glass);          /* front, normal -z */
    ts_add_quad(&d, f3(0, -1, 1.1f), f3(1, 0, 0), f3(0, 2, 0), glass);          /* back, normal +z */
    ts_add_area_light(&d, f3(-3, -3, 5), f3(0, 6, 0), f3(6, 0, 0), f3s(LE));    /* emits toward -z */
    ts_set_camera(&d, f3(0, 0, 0), f3(0, 0, 1), f3(0, 1, 0), 20.0f, RES, RES);
    return rf_build(&d);
}

static void test_slab_emission(void **state)
{
    (void)state;
    pm_scene *s = slab_scene();
    pm_render_settings rs;
    pm_render_settings_default(&rs);
    snprintf(rs.integrator, sizeof rs.integrator, "photonmap");
    rs.photons.progressive = PM_PROGRESSIVE_ON;
    rs.spp = PASSES;
    rs.seed = 3;
    rs.max_depth = 12;
    rs.rr_depth = rs.max_depth + 2; /* no Russian roulette: each sample is exactly 0 or L */
    rs.photons.global = 20000;
    rs.photons.caustic = 5000;
    pm_render_job job;
    rf_render(&job, s, &rs, g_pool2);
    for (int i = 0; i < job.stats.ndecisions; i++)
        if (strstr(job.stats.decisions[i], "more eye chains")) printf("%s\n", job.stats.decisions[i]);
    double R = (IOR - 1.0) * (IOR - 1.0) / ((IOR + 1.0) * (IOR + 1.0)), p = (1.0 - R) / (1.0 + R);
    /* Slab pixels: the left half but the 3 columns by the slab's edge, the top half but 2 rows
     * by the horizon (those rays reach the light at y in [0, 0.88], not the floor). */
    double sum = 0.0, sum2 = 0.0;
    int n = 0;
    for (int y = 0; y < RES / 2 - 2; y++)
        for (int x = 0; x < RES / 2 - 3; x++) {
            double v = job.film.layers[0][((size_t)y * RES + x) * 3 + 1];
            sum += v;
            sum2 += v * v;
            n++;
        }
    double mean = sum / n, var = (sum2 - sum * sum / n) / (n - 1);
    double v1 = (double)LE * LE * p * (1.0 - p); /* one sample's variance */
    double se = sqrt(v1 / PASSES / n);
    printf("slab: mean %.5f (exact L p = %.5f, 5 se %.5f), spread %.3g (one sample per pass %.3g)\n", mean, LE * p, 5 * se,
           var, v1 / PASSES);
    assert_true(fabs(mean - LE * p) < 5.0 * se);
    assert_true(var < 0.25 * v1 / PASSES);
    /* Not iid either: a pass's N = PM_MAX_EYE_SPLIT chains are the Owen-scrambled Sobol indices
     * 0..N-1 of the pass's own stream of the pixel (pm_rng.h), stratified in every Fresnel choice
     * (spread far below v1/(P·N)). What stratification cannot remove is the front face's
     * rounding: the choice there is u < R on a fresh coordinate, of which the N chains put exactly
     * one in each interval [i/N, (i+1)/N), uniform in it, so the number reflected is floor(N R)
     * or one more, with variance {N R}(1 - {N R}) (N R = 2.56: 0.2464). Given the front face, a
     * refracted chain reaches the light with probability (1-R)/(1-R²) = 1/(1+R) whatever the
     * front face did (the later choices are other coordinates, scrambled independently), so by
     * the law of total variance a pass's chain sum varies at least (1/(1+R))² {N R}(1 - {N R});
     * sample 0 (another stream, left out of the first pass) only adds to it. The pixel is the
     * mean of P pass means (independent streams: the pass seeds the chains' key), the first
     * over N chains, the others over N + 1 samples:
     *   Var >= (1/(1+R))² {N R}(1 - {N R}) (1/N² + (P-1)/(N+1)²) / P² (9.0e-6 here).
     * R changes by 0.2% over the slab pixels (up to 14° off normal), {N R}(1-{N R}) by 0.2%; the
     * spread over n pixels estimates that variance to ~sqrt(2/n) = 10%: half the bound leaves
     * room for both. A spread below it: chains shared between pixels or passes, or counted
     * more often than drawn. */
    double nr = PM_MAX_EYE_SPLIT * R, fr = nr - floor(nr), q = 1.0 / (1.0 + R);
    double lo = q * q * fr * (1.0 - fr) *
                (1.0 / ((double)PM_MAX_EYE_SPLIT * PM_MAX_EYE_SPLIT) +
                 (PASSES - 1) / ((PM_MAX_EYE_SPLIT + 1.0) * (PM_MAX_EYE_SPLIT + 1.0))) /
                ((double)PASSES * PASSES);
    printf("slab: spread %.3g, at least %.3g from the front face's rounding (N = %d chains)\n", var, lo, PM_MAX_EYE_SPLIT);
    assert_true(var > 0.5 * lo);
    /* the chains' counts come from each pixel's own passes: the same pixels with one thread */
    pm_render_job one;
    rf_render(&one, s, &rs, g_pool1);
    for (int l = 0; l < 5; l++)
        assert_memory_equal(one.film.layers[l], job.film.layers[l], (size_t)RES * RES * 3 * sizeof(float));
    pm_film_free(&one.film);
    /* a band split (render.split.count = 2, a farm's nodes): each band's pixels are the whole
     * image's bit for bit (the chains' counts come from each pixel's own passes) */
    for (int b = 0; b < 2; b++) {
        pm_render_settings bs = rs;
        bs.split_count = 2;
        bs.split_index = b;
        pm_render_job band;
        rf_render(&band, s, &bs, g_pool2);
        const pm_film *bf = &band.film;
        assert_int_equal(bf->width, RES);
        assert_true(bf->height > 0 && bf->height < RES);
        for (int l = 0; l < 5; l++)
            for (int y = 0; y < bf->height; y++)
                assert_memory_equal(&bf->layers[l][(size_t)y * RES * 3], &job.film.layers[l][(size_t)(bf->y0 + y) * RES * 3],
                                    (size_t)RES * 3 * sizeof(float));
        pm_film_free(&band.film);
    }
    pm_film_free(&job.film);
    pm_scene_free(s);
}

static void test_decide(void **state)
{
    (void)state;
    pm_eye_split es;
    pm_error err;
    assert_int_equal(pm_eye_split_init(&es, 4, &err), PM_OK);
    /* pixel 0: rest 1, 3 (variance 2), 10 rays; emission 0, 8 through a delta chain (variance
     * 32), 2 rays. pixel 1: rest 2, 2, 10 rays; no chain, no emission. pixel 2: rest 0, 2
     * (variance 2), 10 rays; emission 0, 0 through a chain. pixel 3: rest 2, 2; emission 1, 1
     * seen directly (no delta vertex). */
    float rest0[2] = {1, 3}, rest2[2] = {0, 2}, em0[2] = {0, 8};
    for (int pass = 0; pass < 2; pass++) {
        pm_eye_split_pass(&es, 0, f3s(rest0[pass]), 10);
        pm_eye_split_sample(&es, 0, f3s(em0[pass]), 2, true);
        pm_eye_split_pass(&es, 1, f3s(2), 10);
        pm_eye_split_sample(&es, 1, f3s(0), 1, false);
        pm_eye_split_pass(&es, 2, f3s(rest2[pass]), 10);
        pm_eye_split_sample(&es, 2, f3s(0), 2, true);
        pm_eye_split_pass(&es, 3, f3s(2), 10);
        pm_eye_split_sample(&es, 3, f3s(1), 1, false);
        if (pass == 0) {
            /* one pass: no variances yet; the delta pixels have seen no emission: the most chains,
             * the pixel that saw a light directly 1, the other none */
            assert_int_equal(pm_eye_split_decide(&es, NULL, NULL), PM_MAX_EYE_SPLIT);
            assert_int_equal(pm_eye_split_count(&es, 0), PM_MAX_EYE_SPLIT);
            assert_int_equal(pm_eye_split_count(&es, 1), 0);
            assert_int_equal(pm_eye_split_count(&es, 2), PM_MAX_EYE_SPLIT);
            assert_int_equal(pm_eye_split_count(&es, 3), 1);
        }
    }
    /* per pixel: 0: met a delta vertex and, in the second pass, emission: the most a pixel
     * takes; 2: met a delta vertex, no emission yet: PM_MAX_EYE_SPLIT; 1: none; 3: emission
     * seen directly, A = 0 and B = 0: 1 */
    int nsplit;
    double mean_n;
    assert_int_equal(pm_eye_split_decide(&es, &nsplit, &mean_n), PM_MAX_EYE_SPLIT_SEEN);
    assert_int_equal(nsplit, 3);
    assert_true(fabs(mean_n - (PM_MAX_EYE_SPLIT_SEEN + PM_MAX_EYE_SPLIT + 1.0) / 3.0) < 1e-12);
    assert_int_equal(pm_eye_split_count(&es, 0), PM_MAX_EYE_SPLIT_SEEN);
    assert_int_equal(pm_eye_split_count(&es, 1), 0);
    assert_int_equal(pm_eye_split_count(&es, 2), PM_MAX_EYE_SPLIT);
    assert_int_equal(pm_eye_split_count(&es, 3), 1);
    /* Neyman's allocation for a light seen directly: rest 0, 4 (A = 8), 20 rays; emission 0, 1,
     * 2, 3 (B = 5/3), 1 ray each: N = sqrt(5/3·20/(8·1)) = 2.04 → 2; a pixel's own statistics
     * only (pixel 0 of its own image as among others) */
    pm_eye_split one;
    assert_int_equal(pm_eye_split_init(&one, 1, &err), PM_OK);
    for (int pass = 0; pass < 2; pass++) {
        pm_eye_split_pass(&one, 0, f3s(4.0f * pass), 20);
        pm_eye_split_sample(&one, 0, f3s(2.0f * pass), 1, false);
        pm_eye_split_sample(&one, 0, f3s(2.0f * pass + 1.0f), 1, false);
    }
    assert_int_equal(pm_eye_split_decide(&one, NULL, NULL), 2);
    pm_eye_split_free(&one);
    /* the emission: the equal-weight mean of the passes' own means (per layer), and its halves */
    rgb e[5] = {f3s(6), f3s(0), f3s(6), f3s(0), f3s(0)};
    pm_eye_split_emit(&es, 0, e, 3, false); /* pass mean 2 */
    pm_eye_split_emit(&es, 0, e, 1, true);  /* pass mean 6 */
    assert_true(fabs(pm_eye_split_mean(&es, 0, 0, 0) - 4.0) < 1e-12); /* (2 + 6) / 2, not 12 / 4 */
    assert_true(fabs(pm_eye_split_mean(&es, 0, 2, 1) - 4.0) < 1e-12);
    assert_true(fabs(pm_eye_split_mean(&es, 0, 1, 0)) < 1e-12);
    assert_true(pm_eye_split_mean(&es, 0, 3, 0) == 0.0 && pm_eye_split_mean(&es, 0, 4, 2) == 0.0); /* no emission there */
    double ev, od;
    pm_eye_split_halves(&es, 0, 0, &ev, &od);
    assert_true(fabs(ev - 2.0) < 1e-12 && fabs(od - 6.0) < 1e-12);
    pm_eye_split_free(&es);
}

/* A lamp's edge seen directly (no delta surface): the lamp (radiance LE, z = 5, facing the
 * camera) covers x >= EDGE_X, which covers 0.3 of one pixel column; the rest of the
 * view above the floor is black. That column's pixels (the rows by the lamp, away from the
 * horizon) all have the same expectation LE f (f their covered fraction), and one camera
 * sample's emission is Bernoulli: variance v1 = LE² f (1 - f). Pass 0 has no history and pass
 * 1 one pass of it; with one emission sample each at equal weight the pixels' spread after P
 * passes is of the order of v1 (1 + 1/2) / P² (0.094 v1 for P = 4; the code before the edge
 * probe measured 0.16 v1, its sample 0 stratified over the passes only). With the probe's
 * PM_MAX_EYE_SPLIT chains in both it is ~v1 (4 / 65) / P² before the chains' stratification
 * (measured 2e-4 v1): the test asks for below 0.025 v1 (0.1 v1 / P). */
#define EDGE_X (-0.3f * 2.0f * 5.0f * 0.17632698f / RES) /* 0.3 of a pixel right of the centre at z = 5 */
static void test_lamp_edge(void **state)
{
    (void)state;
    pm_scene_desc d;
    memset(&d, 0, sizeof d);
    int floor = ts_add_lambert(&d, "floor", 0.3f, 0.3f, 0.3f);
    ts_add_quad(&d, f3(-3, -0.4f, 0), f3(0, 0, 6), f3(6, 0, 0), floor);           /* normal +y */
    ts_add_area_light(&d, f3(EDGE_X, -3, 5), f3(0, 6, 0), f3(3, 0, 0), f3s(LE)); /* emits toward -z */
    ts_set_camera(&d, f3(0, 0, 0), f3(0, 0, 1), f3(0, 1, 0), 20.0f, RES, RES);
    pm_scene *s = rf_build(&d);
    pm_render_settings rs;
    pm_render_settings_default(&rs);
    snprintf(rs.integrator, sizeof rs.integrator, "photonmap");
    rs.photons.progressive = PM_PROGRESSIVE_ON;
    enum { P = 4 };
    rs.spp = P;
    rs.seed = 5;
    rs.photons.global = 5000;
    pm_render_job job;
    rf_render(&job, s, &rs, g_pool2);
    /* the image's left is +x: the edge column is the one whose mean is between 0 and LE */
    int col = -1;
    double best = 1.0;
    for (int x = 0; x < RES; x++) {
        double m = 0.0;
        for (int y = 0; y < RES / 2 - 2; y++) m += job.film.layers[0][((size_t)y * RES + x) * 3 + 1];
        m /= (RES / 2 - 2) * LE;
        if (fabs(m - 0.3) < best) best = fabs(m - 0.3), col = x;
    }
    double sum = 0.0, sum2 = 0.0;
    int n = 0;
    for (int y = 0; y < RES / 2 - 2; y++) {
        double v = job.film.layers[0][((size_t)y * RES + col) * 3 + 1];
        sum += v, sum2 += v * v, n++;
    }
    double mean = sum / n, var = (sum2 - sum * sum / n) / (n - 1), f = mean / LE;
    double v1 = (double)LE * LE * f * (1.0 - f);
    printf("lamp edge: column %d covered %.3f, spread %.3g (one sample per pass %.3g, bound %.3g)\n", col, f, var,
           v1 / P, 0.1 * v1 / P);
    assert_true(f > 0.2 && f < 0.4);
    assert_true(var < 0.1 * v1 / P);
    pm_film_free(&job.film);
    pm_scene_free(s);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_decide),
        cmocka_unit_test(test_slab_emission),
        cmocka_unit_test(test_lamp_edge),
    };
    return cmocka_run_group_tests(tests, rf_setup, rf_teardown);
}
