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
 *       that ratio is 1 ± 0.1), and above L² p (1-p) / (P·PM_MAX_EYE_SPLIT) / 2; the same
 *       pixels with one thread as with two;
 *   - N: the decision's Neyman allocation sqrt(B C / (A c)) on hand-made statistics, 1 before
 *     two passes, only for pixels whose pilot met a delta vertex or a light. */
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
    assert_true(var > 0.5 * v1 / PASSES / PM_MAX_EYE_SPLIT);
    /* the chains' counts come from pixel sums in pixel order: the same pixels with one thread */
    pm_render_job one;
    rf_render(&one, s, &rs, g_pool1);
    for (int l = 0; l < 5; l++)
        assert_memory_equal(one.film.layers[l], job.film.layers[l], (size_t)RES * RES * 3 * sizeof(float));
    pm_film_free(&one.film);
    pm_film_free(&job.film);
    pm_scene_free(s);
}

static void test_decide(void **state)
{
    (void)state;
    pm_eye_split es;
    pm_error err;
    assert_int_equal(pm_eye_split_init(&es, 3, &err), PM_OK);
    /* pixel 0: rest 1, 3 (variance 2), 10 rays; emission 0, 8 through a delta chain (variance
     * 32), 2 rays. pixel 1: rest 2, 2, 10 rays; no chain, no emission. pixel 2: rest 0, 2
     * (variance 2), 10 rays; emission 0, 0 through a chain. */
    float rest0[2] = {1, 3}, rest2[2] = {0, 2}, em0[2] = {0, 8};
    for (int pass = 0; pass < 2; pass++) {
        pm_eye_split_pass(&es, 0, f3s(rest0[pass]), 10);
        pm_eye_split_sample(&es, 0, f3s(em0[pass]), 2, true);
        pm_eye_split_pass(&es, 1, f3s(2), 10);
        pm_eye_split_sample(&es, 1, f3s(0), 1, false);
        pm_eye_split_pass(&es, 2, f3s(rest2[pass]), 10);
        pm_eye_split_sample(&es, 2, f3s(0), 2, true);
        if (pass == 0) {
            assert_int_equal(pm_eye_split_decide(&es, NULL, NULL), 1); /* one pass: no variance yet */
            for (int px = 0; px < 3; px++) assert_int_equal(pm_eye_split_count(&es, px), 1);
        }
    }
    /* A = 2 + 0 + 2, B = 32 + 0 (pixels 0 and 2), C = 30, c = 4: N = sqrt(32·30/(4·4)) = 7.75 → 8 */
    int nsplit;
    double mean_n;
    assert_int_equal(pm_eye_split_decide(&es, &nsplit, &mean_n), 8);
    assert_int_equal(nsplit, 2);
    assert_int_equal(pm_eye_split_count(&es, 0), 8);
    assert_int_equal(pm_eye_split_count(&es, 1), 1);
    assert_int_equal(pm_eye_split_count(&es, 2), 8);
    /* the emission pooled over samples: sums per layer, means, halves */
    rgb e[5] = {f3s(6), f3s(0), f3s(6), f3s(0), f3s(0)};
    pm_eye_split_emit(&es, 0, e, 3, false);
    pm_eye_split_emit(&es, 0, e, 1, true);
    assert_true(fabs(pm_eye_split_mean(&es, 0, 0, 0) - 3.0) < 1e-12); /* 12 over 4 samples */
    double ev, od;
    pm_eye_split_halves(&es, 0, 0, &ev, &od);
    assert_true(fabs(ev - 2.0) < 1e-12 && fabs(od - 6.0) < 1e-12);
    pm_eye_split_free(&es);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_decide),
        cmocka_unit_test(test_slab_emission),
    };
    return cmocka_run_group_tests(tests, rf_setup, rf_teardown);
}
