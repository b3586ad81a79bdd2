/* test_photonmap.c — the photon pass and the photon-map integrators, against mathematics:
 *   - the photon pass is deterministic for any thread count (byte-identical maps);
 *   - stored-photon targets are met (not emitted counts) and the power is conserved: in a
 *     closed box the first-hit photons carry exactly the lights' power;
 *   - final-gathering furnace: inside a diffuse sphere lit by a point light at its centre the
 *     exact radiance is ρ/(1-ρ); `photonmap` matches it within 2% with and without the
 *     irradiance cache and precomputed irradiance, for ρ = 0.5 and 0.9;
 *   - `photonmap-direct` on the same furnace (the global map visualised) within 2%;
 *   - the component layers of `photonmap` sum to beauty;
 *   - reusing maps (a cache hit) gives the same image as building them;
 *   - the scene analysis skips what is not needed, and says so;
 *   - consistency: against a long path-traced reference (committed, tests/bench/ref), the
 *     error of the indirect and caustic components (RMSE of 4x4 block means) falls at each of
 *     four doublings of the photon count. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../../core/photon/pm_photon_trace.h"
#include "pm_image_io.h"
#include "pm_imgdiff.h"
#include "pm_light.h"
#include "pm_proto.h"
#include "pm_render.h"
#include "test_bundled.h"
#include "test_scenes.h"
#include "render_fixture.h"


static double layer_mean(const pm_film *f, int layer)
{
    double s = 0.0;
    size_t n = (size_t)f->width * f->height * 3;
    for (size_t i = 0; i < n; i++) s += f->layers[layer][i];
    return s / (double)n;
}

/* ---- the photon pass ---- */

static void closed_box(pm_scene_desc *d)
{
    ts_cornell_box(d, 1.0f, f3s(0.0f), 16, 16, 10.0f, true);
    int white = pm_scene_desc_find_material(d, "white");
    /* Close the front so every photon lands somewhere (normal -z, into the box). */
    ts_add_quad(d, f3(-1, -1, 1), f3(0, 2, 0), f3(2, 0, 0), white);
}

static void test_photon_pass_deterministic(void **state)
{
    pm_scene_desc d;
    closed_box(&d);
    pm_scene *s = rf_build(&d);
    pm_render_settings rs;
    pm_render_settings_default(&rs);
    rs.photons.global = 30000;
    rs.photons.caustic = 10000;
    pm_photon_needs needs = {true, true, false};
    struct pm_photon_maps *m1 = NULL, *m2 = NULL;
    pm_error err;
    assert_int_equal(pm_photon_maps_build(s, &rs.photons, 7, needs, g_pool1, NULL, &m1, &err), PM_OK);
    assert_int_equal(pm_photon_maps_build(s, &rs.photons, 7, needs, g_pool2, NULL, &m2, &err), PM_OK);
    assert_int_equal(m1->emitted, m2->emitted);
    pm_photon_map *a[3] = {m1->global, m1->caustic, m1->irradiance}, *b[3] = {m2->global, m2->caustic, m2->irradiance};
    for (int i = 0; i < 3; i++) {
        assert_non_null(a[i]);
        assert_int_equal(pm_photon_map_count(a[i]), pm_photon_map_count(b[i]));
        assert_memory_equal(pm_photon_map_photons(a[i]), pm_photon_map_photons(b[i]),
                            pm_photon_map_count(a[i]) * sizeof(pm_photon));
    }
    /* Targets are stored counts: met, overshooting by at most one photon path. */
    assert_true(pm_photon_map_count(m1->global) >= 30000 && pm_photon_map_count(m1->global) < 30000 + 64);
    assert_true(pm_photon_map_count(m1->caustic) >= 10000 && pm_photon_map_count(m1->caustic) < 10000 + 64);
    /* A different seed gives different maps. */
    struct pm_photon_maps *m3 = NULL;
    assert_int_equal(pm_photon_maps_build(s, &rs.photons, 8, needs, g_pool2, NULL, &m3, &err), PM_OK);
    assert_memory_not_equal(pm_photon_map_photons(m1->global), pm_photon_map_photons(m3->global), 1000 * sizeof(pm_photon));
    pm_photon_maps_free(m1);
    pm_photon_maps_free(m2);
    pm_photon_maps_free(m3);
    pm_scene_free(s);
}

static void test_photon_power_conserved(void **state)
{
    /* Closed box: every emitted photon's first hit is stored (diffuse walls) or reaches the
     * spheres; with diffuse spheres, the first-hit ("direct") photons carry the total power. */
    pm_scene_desc d;
    ts_cornell_box(&d, 1.0f, f3s(0.0f), 16, 16, 10.0f, false);
    int white = pm_scene_desc_find_material(&d, "white");
    ts_add_quad(&d, f3(-1, -1, 1), f3(0, 2, 0), f3(2, 0, 0), white);
    pm_scene *s = rf_build(&d);
    pm_render_settings rs;
    pm_render_settings_default(&rs);
    rs.photons.global = 100000;
    rs.photons.irradiance_stride = 0;
    pm_photon_needs needs = {true, false, false};
    struct pm_photon_maps *m = NULL;
    pm_error err;
    assert_int_equal(pm_photon_maps_build(s, &rs.photons, 3, needs, g_pool2, NULL, &m, &err), PM_OK);
    assert_null(m->irradiance);
    const pm_photon *ph = pm_photon_map_photons(m->global);
    double direct = 0.0, all = 0.0, pmax = 0.0, pmin = 1e30;
    for (size_t i = 0; i < pm_photon_map_count(m->global); i++) {
        rgb p = pm_photon_power(&ph[i]);
        double v = p.x + p.y + p.z;
        if (ph[i].flags & PM_PHOTON_DIRECT) direct += v;
        all += v;
        double mx = f3_maxc(p);
        pmax = fmax(pmax, mx);
        pmin = fmin(pmin, mx);
    }
    rgb power = pm_scene_total_power(s);
    double expect = power.x + power.y + power.z;
    /* Photons of the last emitted paths are all kept, so the estimate is unbiased: within 1%. */
    assert_true(fabs(direct / expect - 1.0) < 0.01);
    assert_true(all > direct * 1.5); /* interreflections carry the rest */
    /* Russian roulette relative to power keeps stored powers nearly equal (max channel). */
    assert_true(pmax / pmin < 1.05);
    pm_photon_maps_free(m);
    pm_scene_free(s);
}

/* ---- furnaces ---- */

static pm_scene *sphere_furnace(float rho)
{
    pm_scene_desc d;
    memset(&d, 0, sizeof d);
    int m = ts_add_lambert(&d, "wall", rho, rho, rho);
    ts_add_sphere(&d, f3s(0.0f), 1.0f, m);
    /* A point light of intensity π·r² at the centre: irradiance π on the wall. */
    ts_add_point_light(&d, f3(0.0f, 0.0f, 0.0f), f3s(PM_PI));
    ts_set_camera(&d, f3(0.0f, 0.0f, 0.0f), f3(0.0f, 0.0f, 1.0f), f3(0, 1, 0), 60.0f, 12, 12);
    return rf_build(&d);
}

static void check_furnace(const char *integrator, float rho, int ic, int precomputed)
{
    pm_scene *s = sphere_furnace(rho);
    pm_render_settings rs;
    pm_render_settings_default(&rs);
    snprintf(rs.integrator, sizeof rs.integrator, "%s", integrator);
    rs.spp = 4;
    rs.photons.global = 100000;
    rs.photons.estimate = 200;
    rs.fg_rays = 64;
    rs.ic.enabled = ic;
    rs.fg_precomputed = precomputed;
    rs.max_depth = 64;
    pm_render_job job;
    rf_render(&job, s, &rs, g_pool2);
    double mean = layer_mean(&job.film, 0) / 1.0;
    double expect = rho / (1.0 - rho);
    print_message("furnace %s rho=%.1f ic=%d pre=%d: %.5f (exact %.5f, %+.2f%%)\n", integrator, rho, ic, precomputed, mean,
                  expect, 100.0 * (mean / expect - 1.0));
    assert_true(fabs(mean / expect - 1.0) < 0.02);
    pm_film_free(&job.film);
    pm_photon_maps_free(job.maps);
    pm_scene_free(s);
}

static void test_final_gather_furnace(void **state)
{
    for (int i = 0; i < 2; i++) {
        float rho = i ? 0.9f : 0.5f;
        check_furnace("photonmap", rho, 0, 0);
        check_furnace("photonmap", rho, 0, 1);
        check_furnace("photonmap", rho, 1, 1);
        check_furnace("photonmap-direct", rho, 0, 0);
    }
}

/* ---- furnace for every integrator (issue 15) ----
 * An inward-facing sphere (radius 1, Lambertian albedo ρ) with an isotropic point light of
 * intensity I = π (1 - ρ) / ρ at its centre: the direct irradiance is E0 = I = π (1 - ρ) / ρ,
 * and L = ρ/π (E0 + π L) gives L = 1 exactly, everywhere, for every ρ. `direct` sees only the
 * first term, ρ E0 / π = 1 - ρ.
 * The photon-map integrators have two biases here. One is fixed and checked: every photon carries
 * the same power, so rounding RGBE to nearest biased the whole map by the same <= 0.39% (now
 * dithered: the mean decoded power c must equal the exact one within 1e-3). The other is
 * expected, not tolerated: the k-NN estimate k/(π r_k²) counts the k-th photon, which only
 * defines r_k, so a uniform density comes out k/(k-1) bright. photonmap-direct reads all of L
 * from the map: expected k/(k-1). photonmap reads only the indirect part ρ through final
 * gathering: expected 1 + ρ/(k-1). sppm has no k-NN: expected 1. (Leaving the k-th photon out
 * made the furnaces exact but the Cornell boxes' indirect error ~15% worse: photon_estimate.c.)
 * The sphere envelope is used: on a sphere a ball of
 * radius r cuts a cap of area exactly π r² (Archimedes), whereas the disc envelope counts
 * projected area and is bright by ~(r/R)²/4 (+0.8% at the default radius here; test_photon_map
 * measures it on a large sphere). What remains is noise of the map's total power, bounded, not
 * corrected: a path stores K photons, K geometric with mean 1/(1-ρ) and coefficient of variation
 * sqrt(ρ), so the power per unit area has relative sd sqrt(ρ/E) for E emitted paths (only ~4000
 * paths at ρ = 0.99 even with 400000 stored photons; for photonmap-direct, which sees 8% of the
 * sphere, E is the paths landing there). The photon-map integrators' tolerance is
 * 0.5% + 3 sqrt(ρ/E), printed with each result; `path` and `direct` get 0.5%. Measured (seeded,
 * so fixed; relative to the expected value): path -0.02/-0.09/+0.02%, photonmap -0.03/-0.22/-0.22%, sppm -0.25/-0.07/-0.06%,
 * photonmap-direct +0.57/-0.19/+0.12% at ρ = 0.5/0.9/0.99. */
static pm_scene *unit_furnace(float rho)
{
    pm_scene_desc d;
    memset(&d, 0, sizeof d);
    int m = ts_add_lambert(&d, "wall", rho, rho, rho);
    ts_add_sphere(&d, f3s(0.0f), 1.0f, m);
    ts_add_point_light(&d, f3s(0.0f), f3s(PM_PI * (1.0f - rho) / rho));
    ts_set_camera(&d, f3(0.1f, -0.2f, 0.05f), f3(0.3f, 0.4f, 1.0f), f3(0, 1, 0), 60.0f, 16, 16);
    return rf_build(&d);
}

static double rgbe_factor(const pm_photon_map *m, double exact)
{
    const pm_photon *ph = pm_photon_map_photons(m);
    size_t n = pm_photon_map_count(m);
    double sum = 0.0;
    for (size_t i = 0; i < n; i++) sum += pm_photon_power(&ph[i]).x;
    return n ? sum / (double)n / exact : 1.0;
}

static void furnace_one(const char *integrator, float rho)
{
    pm_scene *s = unit_furnace(rho);
    pm_render_settings rs;
    pm_render_settings_default(&rs);
    snprintf(rs.integrator, sizeof rs.integrator, "%s", integrator);
    bool photons = strcmp(integrator, "path") != 0 && strcmp(integrator, "direct") != 0;
    rs.spp = strcmp(integrator, "path") == 0 ? (rho > 0.8f ? 1024 : 256) : 4;
    rs.photons.global = rho > 0.8f ? 400000 : 200000;
    rs.photons.estimate = 200;
    rs.photons.envelope = PM_ENVELOPE_SPHERE;
    rs.fg_rays = 32;
    rs.ic.enabled = 0;
    rs.fg_precomputed = 0;
    if (strcmp(integrator, "sppm") == 0) { /* at ρ = 0.99 a photon path is ~100 bounces long */
        rs.spp = rho > 0.95f ? 8 : 16;
        rs.sppm.photons_per_pass = 50000;
    }
    pm_render_job job;
    rf_render(&job, s, &rs, g_pool2);
    double mean = layer_mean(&job.film, 0);
    double expect = strcmp(integrator, "direct") == 0 ? 1.0 - rho : 1.0, c = 1.0, tol = 0.005;
    const double knn = 1.0 / (rs.photons.estimate - 1); /* k/(k-1) - 1 */
    if (strcmp(integrator, "photonmap-direct") == 0) expect = 1.0 + knn;
    if (strcmp(integrator, "photonmap") == 0) expect = 1.0 + rho * knn;
    const double power = 4.0 * PM_PI * PM_PI * (1.0 - rho) / rho; /* 4π I */
    if (photons && strcmp(integrator, "sppm") != 0) {
        assert_non_null(job.maps);
        c = rgbe_factor(job.maps->global, power / (double)job.maps->emitted_global);
        if (!(fabs(c - 1.0) < 1e-3)) fail_msg("furnace %s rho=%g: mean decoded photon power / exact = %g", integrator, rho, c);
        /* photonmap-direct reads only the photons on the part of the sphere in view: the camera's
         * 60-degree square frustum holds 4 asin(sin² 30°) = 1.01 sr, 8% of the sphere, so its
         * image mean averages over ~8% of the paths (final gathering reaches the whole sphere). */
        double frac = strcmp(integrator, "photonmap-direct") == 0 ? 4.0 * asin(0.25) / (4.0 * PM_PI) : 1.0;
        tol += 3.0 * sqrt(rho / ((double)job.maps->emitted_global * frac));
    } else if (photons) {
        tol += 3.0 * sqrt(rho / ((double)rs.sppm.photons_per_pass * rs.spp));
    }
    print_message("furnace %-16s rho=%.2f: %.5f (exact %.5f, %+.3f%%, tolerance %.2f%%; photon power / exact %.5f)\n",
                  integrator, rho, mean, expect, 100.0 * (mean / expect - 1.0), 100.0 * tol, c);
    if (!(fabs(mean / expect - 1.0) < tol))
        fail_msg("furnace %s rho=%g: mean %g, expected %g (tolerance %g)", integrator, rho, mean, expect, tol);
    pm_film_free(&job.film);
    pm_photon_maps_free(job.maps);
    pm_scene_free(s);
}

static void test_furnace_every_integrator(void **state)
{
    const char *only = getenv("PM_FURNACE_ONLY");
    const char *const ints[] = {"direct", "path", "photonmap-direct", "photonmap", "sppm", NULL};
    const float rhos[] = {0.5f, 0.9f, 0.99f};
    for (int i = 0; ints[i]; i++)
        for (int r = 0; r < 3; r++)
            if (!only || strcmp(only, ints[i]) == 0) furnace_one(ints[i], rhos[r]);
}

/* ---- a light inside a thin closed box (issue 15) ----
 * A point light inside a closed box of six one-sided-thin quads (0.3 on a side), floating 0.35
 * above a floor, seen from outside: no light leaves the box, so every pixel is exactly black.
 * Before the photon record kept a surface normal, the estimates on the box's outer faces near
 * its edges gathered the photons of the inner faces (mean ~0.02-0.6 in the stress suite). */
static void test_enclosed_light_black(void **state)
{
    pm_scene_desc d;
    memset(&d, 0, sizeof d);
    int m = ts_add_lambert(&d, "white", 0.8f, 0.8f, 0.8f);
    const float a = 0.15f;
    ts_add_quad(&d, f3(-a, -a, -a), f3(0, 0, 2 * a), f3(2 * a, 0, 0), m);
    ts_add_quad(&d, f3(-a, a, -a), f3(2 * a, 0, 0), f3(0, 0, 2 * a), m);
    ts_add_quad(&d, f3(-a, -a, -a), f3(2 * a, 0, 0), f3(0, 2 * a, 0), m);
    ts_add_quad(&d, f3(-a, -a, a), f3(0, 2 * a, 0), f3(2 * a, 0, 0), m);
    ts_add_quad(&d, f3(-a, -a, -a), f3(0, 2 * a, 0), f3(0, 0, 2 * a), m);
    ts_add_quad(&d, f3(a, -a, -a), f3(0, 0, 2 * a), f3(0, 2 * a, 0), m);
    ts_add_quad(&d, f3(-2, -0.5f, -2), f3(0, 0, 4), f3(4, 0, 0), m); /* floor */
    ts_add_point_light(&d, f3(0.02f, 0.03f, -0.01f), f3s(5.0f));
    ts_set_camera(&d, f3(0.5f, 0.45f, -0.9f), f3(0, -0.1f, 0), f3(0, 1, 0), 50.0f, 24, 24);
    pm_scene *s = rf_build(&d);
    const char *ints[] = {"photonmap", "photonmap-direct", "sppm"};
    for (int e = 0; e < 2; e++)
        for (int i = 0; i < 3; i++) {
            pm_render_settings rs;
            pm_render_settings_default(&rs);
            snprintf(rs.integrator, sizeof rs.integrator, "%s", ints[i]);
            rs.spp = 4;
            rs.photons.global = 20000;
            rs.photons.envelope = e ? PM_ENVELOPE_DISC : PM_ENVELOPE_SPHERE;
            rs.fg_rays = 16;
            rs.sppm.photons_per_pass = 20000;
            pm_render_job job;
            rf_render(&job, s, &rs, g_pool2);
            assert_true(strcmp(ints[i], "sppm") == 0 || (job.maps && job.maps->global && pm_photon_map_count(job.maps->global) > 0));
            size_t n = (size_t)job.film.width * job.film.height * 3, lit = 0;
            for (int l = 0; l < job.film.nlayers; l++)
                for (size_t k = 0; k < n; k++) lit += job.film.layers[l][k] != 0.0f;
            print_message("enclosed light, %s, %s envelope: %zu non-zero values, mean %.3g\n", ints[i], e ? "disc" : "sphere",
                          lit, layer_mean(&job.film, 0));
            assert_int_equal(lit, 0);
            pm_film_free(&job.film);
            pm_photon_maps_free(job.maps);
        }
    pm_scene_free(s);
}

/* ---- streams and tags past their old widths (issue 15) ---- */

/* Photon emission indices are 64-bit: a pass starting at 2^32 traces new photons, not those of
 * index 0 again (the old 32-bit truncation repeated them, and SPPM stopped converging). */
static void test_photon_streams_64bit(void **state)
{
    pm_scene_desc d;
    closed_box(&d);
    pm_scene *s = rf_build(&d);
    pm_render_settings rs;
    pm_render_settings_default(&rs);
    pm_photon_map *a = NULL, *b = NULL, *c = NULL;
    pm_error err;
    assert_int_equal(pm_photon_pass(s, &rs.photons, 3, 0, 4096, g_pool2, NULL, &a, &err), PM_OK);
    assert_int_equal(pm_photon_pass(s, &rs.photons, 3, 1ULL << 32, 4096, g_pool2, NULL, &b, &err), PM_OK);
    assert_int_equal(pm_photon_pass(s, &rs.photons, 3, 1ULL << 32, 4096, g_pool1, NULL, &c, &err), PM_OK);
    size_t na = pm_photon_map_count(a), nb = pm_photon_map_count(b);
    assert_true(na > 1000 && nb > 1000);
    /* deterministic, and a different set: count positions of b that also occur in a */
    assert_int_equal(nb, pm_photon_map_count(c));
    assert_memory_equal(pm_photon_map_photons(b), pm_photon_map_photons(c), nb * sizeof(pm_photon));
    size_t same = 0;
    const pm_photon *pa = pm_photon_map_photons(a), *pb = pm_photon_map_photons(b);
    for (size_t i = 0; i < nb; i++)
        for (size_t j = 0; j < na; j++)
            if (memcmp(pb[i].pos, pa[j].pos, sizeof pa[j].pos) == 0) {
                same++;
                break;
            }
    print_message("photon pass at 2^32: %zu of %zu photons also in the pass at 0\n", same, nb);
    assert_true(same < nb / 100);
    pm_photon_map_free(a);
    pm_photon_map_free(b);
    pm_photon_map_free(c);
    pm_scene_free(s);
}

/* Shadow photons tag their light in 16 bits: with 300 lights, indices past 255 are kept apart. */
static void test_shadow_photon_light_tags(void **state)
{
    pm_scene_desc d;
    closed_box(&d);
    for (int i = 0; i < 300; i++)
        ts_add_point_light(&d, f3(-0.9f + 1.8f * (float)(i % 20) / 19.0f, 0.9f, -0.9f + 1.8f * (float)(i / 20) / 14.0f), f3s(0.05f));
    pm_scene *s = rf_build(&d);
    int nl = pm_scene_nlights(s);
    pm_render_settings rs;
    pm_render_settings_default(&rs);
    rs.photons.global = 60000;
    rs.photons.caustic = 0;
    pm_photon_needs needs = {true, false, true};
    struct pm_photon_maps *m = NULL;
    pm_error err;
    assert_int_equal(pm_photon_maps_build(s, &rs.photons, 5, needs, g_pool2, NULL, &m, &err), PM_OK);
    assert_non_null(m->shadow);
    const pm_photon *ph = pm_photon_map_photons(m->shadow);
    size_t n = pm_photon_map_count(m->shadow);
    int *seen = calloc((size_t)nl, sizeof *seen);
    for (size_t i = 0; i < n; i++) {
        uint32_t l = pm_photon_light(&ph[i]);
        assert_true(l < (uint32_t)nl);
        seen[l]++;
    }
    int distinct_high = 0;
    for (int l = 256; l < nl; l++) distinct_high += seen[l] > 0;
    print_message("shadow photons: %zu, %d lights; %d of the lights 256..%d tagged\n", n, nl, distinct_high, nl - 1);
    assert_true(distinct_high > (nl - 256) * 3 / 4);
    free(seen);
    pm_photon_maps_free(m);
    pm_scene_free(s);
}

/* ---- layers, map reuse, analysis ---- */

static void test_layers_sum_and_reuse(void **state)
{
    const char *sets[] = {"image.width=32", "image.height=32", "render.integrator=photonmap", "render.spp=2",
                          "render.photons.global=20000", "render.photons.caustic=20000", NULL};
    pm_render_settings rs;
    pm_scene *s = ts_load_bundled("cornell-specular", sets, &rs);
    pm_render_job a, b;
    rf_render(&a, s, &rs, g_pool2);
    assert_int_equal(a.film.nlayers, 5);
    size_t n = (size_t)a.film.width * a.film.height * 3;
    for (size_t i = 0; i < n; i++) {
        float sum = a.film.layers[1][i] + a.film.layers[2][i] + a.film.layers[3][i] + a.film.layers[4][i];
        assert_true(fabsf(sum - a.film.layers[0][i]) <= 1e-4f * fmaxf(1.0f, a.film.layers[0][i]));
    }
    /* Every component contributes in this scene. */
    for (int l = 1; l <= 4; l++) assert_true(layer_mean(&a.film, l) > 0.0);
    assert_non_null(a.maps);
    /* A second render handed the same maps (what the daemon's cache does) is identical. */
    memset(&b, 0, sizeof b);
    b.scene = s;
    b.settings = rs;
    b.pool = g_pool1;
    b.maps = a.maps;
    pm_error err;
    assert_int_equal(pm_render_run(&b, &err), PM_OK);
    assert_ptr_equal(b.maps, a.maps);
    assert_memory_equal(a.film.layers[0], b.film.layers[0], n * sizeof(float));
    pm_film_free(&a.film);
    pm_film_free(&b.film);
    pm_photon_maps_free(a.maps);
    pm_scene_free(s);
}

static bool has_decision(const pm_render_stats *st, const char *needle)
{
    for (int i = 0; i < st->ndecisions; i++)
        if (strstr(st->decisions[i], needle)) return true;
    return false;
}

static void test_scene_analysis(void **state)
{
    /* Diffuse only: no caustic map. */
    const char *sets[] = {"image.width=16", "image.height=16", "render.integrator=photonmap", "render.spp=1",
                          "render.photons.global=5000", NULL};
    pm_render_settings rs;
    pm_scene *s = ts_load_bundled("cornell-diffuse", sets, &rs);
    pm_render_job job;
    rf_render(&job, s, &rs, g_pool2);
    assert_true(has_decision(&job.stats, "skipped caustic map"));
    assert_true(has_decision(&job.stats, "no refraction"));
    /* The film's metadata (the EXR header) carries every decision, also those the integrator
     * notes at the end from the render's counters (the near gather hits' share). */
    assert_true(has_decision(&job.stats, "diffuse gather hits within"));
    const char *meta = pm_film_get_meta(&job.film, "decisions");
    assert_non_null(meta);
    for (int i = 0; i < job.stats.ndecisions; i++) assert_non_null(strstr(meta, job.stats.decisions[i]));
    assert_non_null(job.maps);
    assert_null(job.maps->caustic);
    pm_film_free(&job.film);
    pm_photon_maps_free(job.maps);
    pm_scene_free(s);

    /* Only a mirror and a point light: nothing can store photons, no maps are built. */
    pm_scene_desc d;
    memset(&d, 0, sizeof d);
    int mir = ts_add_material(&d, "m", "mirror");
    ts_add_sphere(&d, f3(0, 0, 5), 1.0f, mir);
    ts_add_point_light(&d, f3(0, 3, 5), f3s(10.0f));
    ts_set_camera(&d, f3(0, 0, 0), f3(0, 0, 1), f3(0, 1, 0), 40.0f, 8, 8);
    s = rf_build(&d);
    pm_render_settings_default(&rs);
    snprintf(rs.integrator, sizeof rs.integrator, "photonmap");
    rs.spp = 1;
    rf_render(&job, s, &rs, g_pool2);
    assert_true(has_decision(&job.stats, "skipped photon maps"));
    assert_true(has_decision(&job.stats, "one shadow ray per delta light"));
    assert_null(job.maps);
    pm_film_free(&job.film);
    pm_scene_free(s);
}

/* ---- consistency against the committed reference ---- */

/* RMSE of component layers of a photonmap render of `scene` with n photons against the
 * committed 64x64 path-traced reference (tests/bench/ref/SCENE-64.exr). */
static void component_errors(const char *scene, int n, const pm_film *ref, const char *const *layers, double *out)
{
    char g[64], c[64], k[64], kc[64];
    /* k ∝ n^(2/3): the estimate's noise (∝ 1/√k) and its blur bias (∝ r² ∝ k/n) fall together. */
    int est = (int)lround(40.0 * pow(n / 25000.0, 2.0 / 3.0));
    snprintf(g, sizeof g, "render.photons.global=%d", n);
    snprintf(c, sizeof c, "render.photons.caustic=%d", n);
    snprintf(k, sizeof k, "render.photons.estimate=%d", est);
    snprintf(kc, sizeof kc, "render.photons.caustic_estimate=%d", est);
    const char *sets[] = {"image.width=64", "image.height=64", "render.integrator=photonmap", "render.spp=16",
                          "render.final_gather.rays=32", "render.irradiance_cache.enabled=false", g, c, k, kc, NULL};
    pm_render_settings rs;
    pm_scene *s = ts_load_bundled(scene, sets, &rs);
    pm_render_job job;
    rf_render(&job, s, &rs, g_pool2);
    for (int i = 0; layers[i]; i++) {
        /* RMSE over 4x4 block means: pixel-sampling noise (16 eye samples straddling sharp
         * caustics) and the reference's own noise average out there, the photon map's blur
         * and blotches do not — that is the error this test follows. */
        int la = pm_film_layer(&job.film, layers[i]), lb = pm_film_layer(ref, layers[i]);
        assert_true(la >= 0 && lb >= 0);
        double se = 0.0;
        int nb = 0;
        for (int by = 0; by + 4 <= job.film.height; by += 4)
            for (int bx = 0; bx + 4 <= job.film.width; bx += 4)
                for (int c = 0; c < 3; c++) {
                    double a = 0.0, b = 0.0;
                    for (int y = by; y < by + 4; y++)
                        for (int x = bx; x < bx + 4; x++) {
                            a += job.film.layers[la][((size_t)y * job.film.width + x) * 3 + c];
                            b += ref->layers[lb][((size_t)y * ref->width + x) * 3 + c];
                        }
                    se += (a - b) * (a - b) / 256.0;
                    nb++;
                }
        out[i] = sqrt(se / nb);
    }
    pm_film_free(&job.film);
    pm_photon_maps_free(job.maps);
    pm_scene_free(s);
}

/* Four doublings of the photon count, from 12,500 to 200,000: the error of each component
 * must fall at every step. */
static void check_consistency(const char *scene, const char *const *layers)
{
    char path[256];
    snprintf(path, sizeof path, "tests/bench/ref/%s-64.exr", scene);
    pm_film ref;
    pm_error err;
    if (pm_exr_read(path, &ref, &err) != PM_OK) fail_msg("missing reference %s (make references): %s", path, err.message);
    double prev[4] = {INFINITY, INFINITY, INFINITY, INFINITY}, e[4];
    for (int i = 0; i < 5; i++) {
        int n = 12500 << i;
        component_errors(scene, n, &ref, layers, e);
        for (int l = 0; layers[l]; l++) {
            print_message("consistency %s %s: %d photons: rmse %.6f\n", scene, layers[l], n, e[l]);
            assert_true(e[l] < prev[l]);
            prev[l] = e[l];
        }
    }
    pm_film_free(&ref);
}

static void test_consistency(void **state)
{
    const char *const diffuse[] = {"indirect", NULL};
    const char *const specular[] = {"caustic", "indirect", NULL};
    check_consistency("cornell-diffuse", diffuse);
    check_consistency("cornell-specular", specular);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_photon_pass_deterministic), cmocka_unit_test(test_photon_power_conserved),
        cmocka_unit_test(test_final_gather_furnace),      cmocka_unit_test(test_furnace_every_integrator),
        cmocka_unit_test(test_enclosed_light_black),      cmocka_unit_test(test_photon_streams_64bit),
        cmocka_unit_test(test_shadow_photon_light_tags),
        cmocka_unit_test(test_layers_sum_and_reuse),
        cmocka_unit_test(test_scene_analysis),            cmocka_unit_test(test_consistency),
    };
    const char *filter = getenv("PM_TEST_FILTER"); /* e.g. PM_TEST_FILTER=test_furnace_every_integrator */
    if (filter) cmocka_set_test_filter(filter);
    const char *skip = getenv("PM_TEST_SKIP");
    if (skip) cmocka_set_skip_filter(skip);
    return cmocka_run_group_tests(tests, rf_setup, rf_teardown);
}
