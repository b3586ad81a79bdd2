/* test_bsdf.c — mathematical tests of every registered BSDF (pm_bsdf_all()) and of the shared
 * Fresnel and refraction routines (core/bsdf/fresnel.c).
 *
 * Each BSDF type has a list of parameter settings below (adding a BSDF means adding its
 * settings here; test_bsdf_coverage fails otherwise). For every setting and several outgoing
 * directions wo (outside, and inside for transmissive types):
 *   - non-delta lobes: chi-square of sample() against pdf() (10^6 samples, 10 x 20 (θ, φ)
 *     cells over the sphere, pooled, α = 0.01 with Šidák correction); pdf() integrates to
 *     <= 1 over the sphere (= 1 for Lambert); reciprocity eval(wo, wi) = eval(wi, wo);
 *     directional albedo ∫ f |cos| dω <= 1 (= albedo for Lambert);
 *   - every sample: weight = eval·|cos θi|/pdf and pdf = pdf() for non-delta lobes; eval() and
 *     pdf() vanish for delta lobes; unit wi on the right side; finite, non-negative weights;
 *   - energy: the mean sample weight (f·cos/pdf) <= 1 + 1e-3 for every wo; = albedo for
 *     Lambert, = reflectance or conductor Fresnel for mirrors; for white dielectrics the
 *     transmitted weight carries the radiance factor 1/η² — with it undone every sample weighs
 *     exactly 1 (Fresnel reflectance + transmittance = 1) and the reflected fraction is F.
 * Fresnel: dielectric at normal incidence ((η-1)/(η+1))², Stokes symmetry, total internal
 * reflection beyond the critical angle from inside, agreement with an independent
 * double-precision evaluation; conductor at normal incidence ((η-1)²+k²)/((η+1)²+k²) and
 * equal to the dielectric formula for k = 0; pm_refract obeys Snell's law. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bsdf/fresnel_model.h"
#include "pm_bsdf.h"
#include "pm_rng.h"
#include "pm_sampling.h"
#include "test_scenes.h"

/* ---- the parameter settings per BSDF type ---- */

typedef struct {
    const char *name;
    int n;
    float v[3];
} pset;
typedef struct {
    const char *type, *label;
    pset p[5];
    /* Furnace expectation for wo outside within 60° of the normal: the mean energy (f·|cos|/pdf, with
     * the radiance factor 1/η² of transmission undone) is at least this (0 = no bound). It is
     * where theory says the model is (nearly) lossless: F = 1 or a lossless dielectric, low
     * roughness, so only the microfacet model's single-scattering loss remains. */
    double min_energy;
} bsdf_case;

/* Enum indices (core/bsdf/microfacet.h, fresnel_model.h). */
#define BLINN 0
#define BECKMANN 1
#define GGX 2
#define FR_DIEL 0
#define FR_COND 1
#define FR_NONE 2
#define GOLD 1
#define SILVER 2
#define COPPER 3
#define ALUMINIUM 4

static const bsdf_case cases[] = {
    {"lambert", "albedo 0.5", {{"albedo", 3, {0.5f, 0.5f, 0.5f}}}, 0},
    {"lambert", "albedo (0.9, 0.5, 0.1)", {{"albedo", 3, {0.9f, 0.5f, 0.1f}}}, 0},
    {"mirror", "plain", {{"reflectance", 3, {1.0f, 1.0f, 1.0f}}}, 0},
    {"mirror", "tinted", {{"reflectance", 3, {0.9f, 0.6f, 0.3f}}}, 0},
    /* Gold at roughly 650/550/450 nm. */
    {"mirror", "gold conductor", {{"eta", 3, {0.143f, 0.374f, 1.442f}}, {"k", 3, {3.983f, 2.385f, 1.603f}}}, 0},
    {"dielectric", "ior 1.5", {{"ior", 1, {1.5f}}}, 0},
    {"dielectric", "ior 1.33", {{"ior", 1, {1.33f}}}, 0},
    {"dielectric", "ior 1.0001", {{"ior", 1, {1.0001f}}}, 0},
    {"oren_nayar", "ON sigma 0", {{"albedo", 3, {0.8f, 0.5f, 0.2f}}, {"sigma_deg", 1, {0.0f}}}, 0},
    {"oren_nayar", "ON sigma 20", {{"albedo", 3, {1.0f, 1.0f, 1.0f}}, {"sigma_deg", 1, {20.0f}}}, 0},
    {"oren_nayar", "ON sigma 90", {{"albedo", 3, {1.0f, 0.5f, 0.1f}}, {"sigma_deg", 1, {90.0f}}}, 0},
    {"torrance_sparrow", "TS blinn 50 F=1", {{"distribution", 1, {BLINN}}, {"exponent", 1, {50}}, {"fresnel", 1, {FR_NONE}}}, 0},
    {"torrance_sparrow", "TS blinn 2000 F=1", {{"distribution", 1, {BLINN}}, {"exponent", 1, {2000}}, {"fresnel", 1, {FR_NONE}}}, 0.97},
    {"torrance_sparrow", "TS ggx 0.05 F=1", {{"distribution", 1, {GGX}}, {"roughness", 1, {0.05f}}, {"fresnel", 1, {FR_NONE}}}, 0.98},
    {"torrance_sparrow", "TS ggx 0.2 gold",
     {{"distribution", 1, {GGX}}, {"roughness", 1, {0.2f}}, {"fresnel", 1, {FR_COND}}, {"preset", 1, {GOLD}}}, 0},
    {"cook_torrance", "CT default", {{"diffuse", 3, {0.5f, 0.5f, 0.5f}}}, 0},
    {"cook_torrance", "CT ggx aniso white",
     {{"diffuse", 3, {1, 1, 1}}, {"specular", 3, {0.3f, 0.3f, 0.3f}}, {"distribution", 1, {GGX}}, {"roughness", 1, {0.1f}},
      {"roughness_t", 1, {0.4f}}}, 0},
    {"cook_torrance", "CT blinn 20 F=1",
     {{"diffuse", 3, {1, 1, 1}}, {"specular", 3, {1, 1, 1}}, {"distribution", 1, {BLINN}}, {"exponent", 1, {20}},
      {"fresnel", 1, {FR_NONE}}}, 0},
    {"conductor", "gold ggx 0.1", {{"preset", 1, {GOLD}}, {"roughness", 1, {0.1f}}}, 0},
    {"conductor", "copper beckmann 0.3", {{"preset", 1, {COPPER}}, {"distribution", 1, {BECKMANN}}, {"roughness", 1, {0.3f}}}, 0},
    {"conductor", "aluminium aniso", {{"preset", 1, {ALUMINIUM}}, {"roughness", 1, {0.05f}}, {"roughness_t", 1, {0.3f}}}, 0},
    {"conductor", "explicit eta/k ggx 0.3", {{"eta", 3, {0.2f, 0.9f, 1.1f}}, {"k", 3, {3.9f, 2.4f, 2.1f}}, {"roughness", 1, {0.3f}}}, 0},
    {"conductor", "silver polished", {{"preset", 1, {SILVER}}, {"roughness", 1, {0.0f}}}, 0},
    {"plastic", "plastic white beckmann 0.3", {{"diffuse", 3, {1, 1, 1}}, {"distribution", 1, {BECKMANN}}, {"roughness", 1, {0.3f}}}, 0},
    {"plastic", "plastic white ggx 0.02 ior 2", {{"diffuse", 3, {1, 1, 1}}, {"roughness", 1, {0.02f}}, {"ior", 1, {2.0f}}}, 0},
    {"rough_dielectric", "rough glass ggx 0.1", {{"ior", 1, {1.5f}}, {"roughness", 1, {0.1f}}}, 0.97},
    {"rough_dielectric", "rough water ggx 0.5", {{"ior", 1, {1.33f}}, {"roughness", 1, {0.5f}}}, 0},
    {"rough_dielectric", "rough glass beckmann 0.3", {{"ior", 1, {1.5f}}, {"distribution", 1, {BECKMANN}}, {"roughness", 1, {0.3f}}}, 0},
    {"rough_dielectric", "rough ggx aniso ior 2", {{"ior", 1, {2.0f}}, {"roughness", 1, {0.05f}}, {"roughness_t", 1, {0.3f}}}, 0},
    {"rough_dielectric", "rough glass blinn 100", {{"ior", 1, {1.5f}}, {"distribution", 1, {BLINN}}, {"exponent", 1, {100}}}, 0},
};
enum { NCASES = sizeof cases / sizeof cases[0] };

static void make_material(const bsdf_case *c, pm_material *m)
{
    assert_int_equal(ts_material_init(m, c->label, c->type), 0);
    for (int i = 0; i < 5 && c->p[i].name; i++)
        if (ts_param_setf(m->type->params, m->params, c->p[i].name, c->p[i].v, c->p[i].n) != 0)
            fail_msg("%s/%s: no float parameter \"%s\"", c->type, c->label, c->p[i].name);
}

/* A float parameter of a material, by name (e.g. a dielectric's "ior"). */
static float case_float(const pm_material *m, const char *name)
{
    const pm_param *p = pm_params_find(m->type->params, name);
    assert_non_null(p);
    float v;
    memcpy(&v, m->params + p->offset, sizeof v);
    return v;
}

static bool is_nondelta(const pm_material *m) { return (pm_material_flags(m) & (PM_BSDF_DIFFUSE | PM_BSDF_GLOSSY)) != 0; }
static bool is_transmissive(const pm_material *m) { return (pm_material_flags(m) & PM_BSDF_TRANSMISSION) != 0; }

static float3 dir_from(double theta_deg, double phi)
{
    double t = theta_deg * M_PI / 180.0;
    return f3((float)(sin(t) * cos(phi)), (float)(sin(t) * sin(phi)), (float)cos(t));
}

/* Outgoing directions: outside at several elevations (incl. grazing); for transmissive types
 * also the mirrored ones inside (wo.z < 0). */
static const double wo_theta[] = {0.0, 30.0, 60.0, 85.0, 89.5};
enum { NWO = sizeof wo_theta / sizeof wo_theta[0] };
static int wo_list(const pm_material *m, float3 *wo)
{
    int n = 0;
    for (int i = 0; i < NWO; i++) wo[n++] = dir_from(wo_theta[i], 0.3 + i);
    if (is_transmissive(m))
        for (int i = 0; i < NWO; i++) wo[n++] = dir_from(180.0 - wo_theta[i], 0.3 + i);
    return n;
}

/* The quadrature tests (chi-square expected counts, ∫pdf, ∫f cos) for glossy lobes use the
 * outgoing directions within 60° of the normal (either side): at 85° and beyond, glossy
 * lobes are thinner than a degree out of the plane of incidence and their pdf() jumps where
 * microfacet configurations stop being valid, which no fixed quadrature resolves to the 1e-4
 * that 10^6 samples demand. Those directions are still covered, at every angle, by the
 * per-sample agreement of sample(), eval() and pdf() and by the energy test. */
static int wo_list_quadrature(const pm_material *m, float3 *wo)
{
    float3 all[2 * NWO];
    int n = wo_list(m, all), k = 0;
    bool glossy = (pm_material_flags(m) & PM_BSDF_GLOSSY) != 0;
    for (int i = 0; i < n; i++)
        if (!glossy || fabsf(all[i].z) >= 0.5f - 1e-6f) wo[k++] = all[i];
    return k;
}

static pm_float2 hash_u2(uint64_t seed, uint64_t i)
{
    pm_float2 u = {pm_hash_unit(seed, i, 1), pm_hash_unit(seed, i, 2)};
    return u;
}
static float hash_u1(uint64_t seed, uint64_t i) { return pm_hash_unit(seed, i, 0); }

static bool rel_close(float a, float b, float tol) { return fabsf(a - b) <= tol * fmaxf(fabsf(a), fabsf(b)) + 1e-12f; }

static const pm_shading_ctx g_ctx = {{0.5f, 0.5f}, NULL};

/* ---- coverage ---- */

static void test_bsdf_coverage(void **state)
{
    const pm_bsdf_type *const *all = pm_bsdf_all();
    assert_non_null(all);
    for (int t = 0; all[t]; t++) {
        int n = 0;
        for (int c = 0; c < NCASES; c++) n += strcmp(cases[c].type, all[t]->name) == 0;
        if (n == 0) fail_msg("BSDF \"%s\" is registered but has no settings in test_bsdf.c's cases[]", all[t]->name);
        assert_true(pm_bsdf_find(all[t]->name) == all[t]);
    }
    for (int c = 0; c < NCASES; c++) {
        pm_material m;
        if (!pm_bsdf_find(cases[c].type)) fail_msg("case type \"%s\" is not registered", cases[c].type);
        make_material(&cases[c], &m);
    }
}

/* ---- chi-square of sample() against pdf() ---- */

enum { NTHETA = 10, NPHI = 20, NCHI = 1000000 };
/* Samples per chi-square test: 10^6 for the diffuse types (pbrt-v3's count); 3·10^5 for the
 * glossy ones, whose many settings would otherwise take most of a minute. */
static int chi2_samples(const pm_material *m) { return (pm_material_flags(m) & PM_BSDF_GLOSSY) ? 300000 : NCHI; }
static int g_chi2_tests; /* number of chi-square tests (for Šidák), counted before running */

typedef struct {
    const pm_material *m;
    float3 wo;
} pdf_ctx;

/* Integrals over the sphere of pdf() (per (θ, φ) cell of the chi-square grid, index
 * iφ·NTHETA + iθ as ts_expected_grid, and in total) and of eval()·|cos θi| per channel, by
 * composite Simpson rules aligned with the cells. Glossy lobes at grazing wo are very thin
 * out of the plane of incidence (the reflection of a grazing direction barely moves sideways
 * when the microfacet tilts) and steep at the horizon, so a plain grid misses mass: φ is
 * substituted as φ = φc + π s³ around the mirror azimuth φc = φo + π (nodes crowd where the lobe
 * is) with 16 times the nodes near φc, and the θ cells at the horizon and around the mirror and refracted directions get 8 times
 * more nodes. Results: cells (or NULL)
 * scaled by n; tot[0] = ∫ pdf, tot[1..3] = ∫ f |cos| (transmission with its 1/η'² undone: energy). */
enum { SIMP = 8 };
static double simpson_w(int i, int n) { return (i == 0 || i == n) ? 1.0 : ((i & 1) ? 4.0 : 2.0); }
static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : (x > y ? 1 : 0);
}
static void grid_integrals(const pm_material *m, float3 wo, double n, double *cells, double tot[4])
{
    double phic = atan2((double)wo.y, (double)wo.x) + M_PI;
    /* φ pieces between cell boundaries, as offsets d from φc in [-π, π]. */
    double d[NPHI + 2];
    int nd = 0;
    d[nd++] = -M_PI;
    d[nd++] = M_PI;
    for (int ip = 0; ip < NPHI; ip++) {
        double x = fmod(ip * 2.0 * M_PI / NPHI - phic, 2.0 * M_PI);
        if (x > M_PI) x -= 2.0 * M_PI;
        if (x < -M_PI) x += 2.0 * M_PI;
        if (x > -M_PI && x < M_PI) d[nd++] = x;
    }
    qsort(d, (size_t)nd, sizeof d[0], cmp_double);
    if (cells) memset(cells, 0, sizeof(double) * NTHETA * NPHI);
    memset(tot, 0, 4 * sizeof(double));
    double dt = M_PI / NTHETA;
    /* θ cells at and next to the mirror (and the refracted) direction get the fine spacing. */
    bool hot[NTHETA] = {false}, transmissive = (pm_material_flags(m) & PM_BSDF_TRANSMISSION) != 0;
    hot[NTHETA / 2 - 1] = hot[NTHETA / 2] = true;
    /* Rough transmission ends abruptly where refraction through tilted facets stops (near
     * total internal reflection): fine spacing everywhere. */
    for (int q = 0; q < NTHETA; q++) hot[q] = hot[q] || transmissive;
    double hot_theta[2] = {acos(fmin(1.0, fmax(-1.0, (double)wo.z))), -1.0};
    if (pm_params_find(m->type->params, "ior") && (pm_material_flags(m) & PM_BSDF_TRANSMISSION)) {
        float ior = case_float(m, "ior");
        float3 wt;
        if (pm_refract(wo, f3(0, 0, wo.z > 0 ? 1.0f : -1.0f), wo.z > 0 ? ior : 1.0f / ior, &wt))
            hot_theta[1] = acos(fmin(1.0, fmax(-1.0, (double)wt.z)));
    }
    for (int h = 0; h < 2; h++) {
        if (hot_theta[h] < 0.0) continue;
        int c = (int)(hot_theta[h] / dt);
        for (int q = c - 1; q <= c + 1; q++)
            if (q >= 0 && q < NTHETA) hot[q] = true;
    }
    for (int it = 0; it < NTHETA; it++) {
        int nt = SIMP * (hot[it] ? 16 : 2);
        double ht = dt / nt;
        for (int i = 0; i <= nt; i++) {
            /* End nodes 1e-7 inside the cell: one-sided values at the horizon. */
            double th = it * dt + ht * i + (i == 0 ? 1e-7 * ht : (i == nt ? -1e-7 * ht : 0.0));
            double wt = simpson_w(i, nt) * ht / 3.0 * sin(th), st = sin(th), ct = cos(th);
            for (int k = 0; k + 1 < nd; k++) {
                /* The pieces at and next to the mirror azimuth hold the lobe: 16 times the nodes. */
                int ns = SIMP * (fabs(0.5 * (d[k] + d[k + 1])) < 0.6 ? 32 : 2);
                double s0 = cbrt(d[k] / M_PI), s1 = cbrt(d[k + 1] / M_PI), hs = (s1 - s0) / ns;
                if (!(hs > 0.0)) continue;
                double phm = phic + 0.5 * (d[k] + d[k + 1]);
                phm = fmod(phm, 2.0 * M_PI);
                if (phm < 0.0) phm += 2.0 * M_PI;
                int ip = (int)(phm / (2.0 * M_PI) * NPHI);
                if (ip >= NPHI) ip = NPHI - 1;
                double acc[4] = {0, 0, 0, 0};
                for (int j = 0; j <= ns; j++) {
                    double sj = s0 + hs * j, ph = phic + M_PI * sj * sj * sj;
                    double w = simpson_w(j, ns) * hs / 3.0 * 3.0 * M_PI * sj * sj;
                    float3 wi = f3((float)(st * cos(ph)), (float)(st * sin(ph)), (float)ct);
                    acc[0] += w * m->type->pdf(m->params, &g_ctx, wo, wi);
                    if (!cells) {
                        rgb f = m->type->eval(m->params, &g_ctx, wo, wi);
                        /* Energy, not radiance: undo the 1/η'² of transmission (η' = n_i/n_o). */
                        if (transmissive && wi.z * wo.z < 0.0f) {
                            float ior = case_float(m, "ior"), etap = wo.z > 0.0f ? ior : 1.0f / ior;
                            f = f3_scale(f, etap * etap);
                        }
                        acc[1] += w * f.x * fabs(ct);
                        acc[2] += w * f.y * fabs(ct);
                        acc[3] += w * f.z * fabs(ct);
                    }
                }
                for (int q = 0; q < 4; q++) tot[q] += wt * acc[q];
                if (cells) cells[ip * NTHETA + it] += n * wt * acc[0];
            }
        }
    }
}

static void expected_cells(const pdf_ctx *pc, double n, double *ex)
{
    double tot[4];
    grid_integrals(pc->m, pc->wo, n, ex, tot);
}

static void test_bsdf_chi2(void **state)
{
    /* Count the tests first so every test uses the corrected significance. */
    g_chi2_tests = 0;
    for (int c = 0; c < NCASES; c++) {
        pm_material m;
        float3 wo[2 * NWO];
        make_material(&cases[c], &m);
        if (is_nondelta(&m)) g_chi2_tests += wo_list_quadrature(&m, wo);
    }
    if (g_chi2_tests == 0) return;
    double alpha = ts_sidak(0.01, g_chi2_tests);
    double *obs = malloc(sizeof(double) * (NTHETA * NPHI + 1)), *ex = malloc(sizeof(double) * (NTHETA * NPHI + 1)),
           *ex_t = malloc(sizeof(double) * (NTHETA * NPHI + 1));
    assert_true(obs && ex && ex_t);
    for (int c = 0; c < NCASES; c++) {
        pm_material m;
        make_material(&cases[c], &m);
        if (!is_nondelta(&m)) continue;
        float3 wo[2 * NWO];
        int nwo = wo_list_quadrature(&m, wo);
        for (int k = 0; k < nwo; k++) {
            pdf_ctx pc = {&m, wo[k]};
            int nchi = chi2_samples(&m);
            expected_cells(&pc, nchi, ex);
            double inside = 0.0;
            for (int it = 0; it < NTHETA; it++)
                for (int ip = 0; ip < NPHI; ip++) {
                    ex_t[it * NPHI + ip] = ex[ip * NTHETA + it];
                    inside += ex[ip * NTHETA + it];
                }
            /* Last cell: no sample produced (or a delta lobe); expected = what pdf() leaves. */
            ex_t[NTHETA * NPHI] = nchi - inside < 1e-6 * nchi ? 0.0 : nchi - inside;
            memset(obs, 0, sizeof(double) * (NTHETA * NPHI + 1));
            for (int i = 0; i < nchi; i++) {
                pm_bsdf_sample bs;
                uint64_t key = (uint64_t)c * 1000 + (uint64_t)k;
                if (!m.type->sample(m.params, &g_ctx, wo[k], hash_u1(key, (uint64_t)i), hash_u2(key, (uint64_t)i), &bs) ||
                    (bs.lobe & PM_BSDF_SPECULAR) || !(bs.pdf > 0.0f)) {
                    obs[NTHETA * NPHI] += 1.0;
                    continue;
                }
                double theta = acos(fmin(1.0, fmax(-1.0, (double)bs.wi.z)));
                double phi = atan2((double)bs.wi.y, (double)bs.wi.x);
                if (phi < 0.0) phi += 2.0 * M_PI;
                int it = (int)(theta / M_PI * NTHETA), ip = (int)(phi / (2.0 * M_PI) * NPHI);
                if (it >= NTHETA) it = NTHETA - 1;
                if (ip >= NPHI) ip = NPHI - 1;
                obs[it * NPHI + ip] += 1.0;
            }
            double chi2;
            int dof;
            double p = ts_chi2_test(obs, ex_t, NTHETA * NPHI + 1, nchi, &chi2, &dof);
            printf("  %-10s %-24s wo θ=%5.1f°  chi2 = %8.2f dof = %3d p = %.4f\n", cases[c].type, cases[c].label,
                   acos(wo[k].z) * 180.0 / M_PI, chi2, dof, p);
            if (!(p >= alpha)) {
                for (int q = 0; q <= NTHETA * NPHI; q++)
                    if (obs[q] > 0 || ex_t[q] > 0) printf("    cell %3d (θ %d, φ %d): observed %8.0f expected %10.1f\n", q, q / NPHI, q % NPHI, obs[q], ex_t[q]);
            }
            if (!(p >= alpha))
                fail_msg("%s/%s wo=(%g,%g,%g): sample() does not follow pdf() (chi2 %.2f, dof %d, p %.3g < %.3g)",
                         cases[c].type, cases[c].label, wo[k].x, wo[k].y, wo[k].z, chi2, dof, p, alpha);
        }
    }
    free(obs);
    free(ex);
    free(ex_t);
}

/* ---- per-sample agreement of sample(), eval() and pdf() ---- */

static void test_bsdf_sample_consistency(void **state)
{
    enum { N = 20000 };
    for (int c = 0; c < NCASES; c++) {
        pm_material m;
        make_material(&cases[c], &m);
        unsigned tflags = pm_material_flags(&m);
        float3 wo[2 * NWO];
        int nwo = wo_list(&m, wo);
        for (int k = 0; k < nwo; k++) {
            for (int i = 0; i < N; i++) {
                pm_bsdf_sample bs;
                uint64_t key = 5000 + (uint64_t)c * 100 + (uint64_t)k;
                if (!m.type->sample(m.params, &g_ctx, wo[k], hash_u1(key, (uint64_t)i), hash_u2(key, (uint64_t)i), &bs))
                    continue;
                const char *who = cases[c].label;
                if (!(fabsf(f3_len(bs.wi) - 1.0f) < 1e-4f)) fail_msg("%s: wi not unit (%g)", who, f3_len(bs.wi));
                if (!f3_is_finite(bs.weight) || bs.weight.x < 0 || bs.weight.y < 0 || bs.weight.z < 0)
                    fail_msg("%s: bad weight (%g, %g, %g)", who, bs.weight.x, bs.weight.y, bs.weight.z);
                if (!(bs.pdf > 0.0f) || !isfinite(bs.pdf)) fail_msg("%s: sample pdf %g", who, bs.pdf);
                if ((bs.lobe & ~tflags) & (PM_BSDF_DIFFUSE | PM_BSDF_GLOSSY | PM_BSDF_SPECULAR | PM_BSDF_REFLECTION |
                                            PM_BSDF_TRANSMISSION))
                    fail_msg("%s: sampled lobe 0x%x not among the material's flags 0x%x", who, bs.lobe, tflags);
                bool reflect = (bs.wi.z > 0.0f) == (wo[k].z > 0.0f);
                if (reflect != ((bs.lobe & PM_BSDF_REFLECTION) != 0))
                    fail_msg("%s: lobe 0x%x but wi.z = %g for wo.z = %g", who, bs.lobe, bs.wi.z, wo[k].z);
                if (reflect && bs.eta != 1.0f) fail_msg("%s: reflection with eta %g", who, bs.eta);
                rgb f = m.type->eval(m.params, &g_ctx, wo[k], bs.wi);
                float pdf = m.type->pdf(m.params, &g_ctx, wo[k], bs.wi);
                if (bs.lobe & PM_BSDF_SPECULAR) {
                    /* Delta lobes: eval and pdf of the (measure-zero) direction are zero. */
                    if (!f3_is_zero(f) || pdf != 0.0f) fail_msg("%s: delta lobe but eval/pdf non-zero", who);
                    if (bs.pdf > 1.0f + 1e-6f) fail_msg("%s: discrete lobe probability %g > 1", who, bs.pdf);
                    continue;
                }
                if (!rel_close(bs.pdf, pdf, 1e-4f)) fail_msg("%s: sample pdf %g != pdf() %g", who, bs.pdf, pdf);
                rgb w = f3_scale(f, fabsf(bs.wi.z) / pdf);
                if (!rel_close(bs.weight.x, w.x, 1e-4f) || !rel_close(bs.weight.y, w.y, 1e-4f) || !rel_close(bs.weight.z, w.z, 1e-4f))
                    fail_msg("%s: weight (%g,%g,%g) != eval·cos/pdf (%g,%g,%g)", who, bs.weight.x, bs.weight.y, bs.weight.z, w.x,
                             w.y, w.z);
            }
            /* Delta-only materials: eval and pdf are zero for every pair of directions. */
            if (!is_nondelta(&m))
                for (int i = 0; i < 1000; i++) {
                    float3 wi = pm_sample_uniform_sphere(hash_u2(9, (uint64_t)i));
                    assert_true(f3_is_zero(m.type->eval(m.params, &g_ctx, wo[k], wi)));
                    assert_true(m.type->pdf(m.params, &g_ctx, wo[k], wi) == 0.0f);
                }
        }
    }
}

/* ---- quadrature over the sphere: pdf normalisation and directional albedo ---- */

static void sphere_integrals(const pm_material *m, float3 wo, double out[4]) { grid_integrals(m, wo, 1.0, NULL, out); }

static void test_bsdf_pdf_and_albedo_integrals(void **state)
{
    for (int c = 0; c < NCASES; c++) {
        pm_material m;
        make_material(&cases[c], &m);
        if (!is_nondelta(&m)) continue;
        float3 wo[2 * NWO];
        int nwo = wo_list_quadrature(&m, wo);
        for (int k = 0; k < nwo; k++) {
            double integ[4];
            sphere_integrals(&m, wo[k], integ);
            double ip = integ[0];
            printf("  %-10s %-24s wo θ=%5.1f°  ∫pdf = %.6f  ∫f·cos = (%.5f, %.5f, %.5f)\n", cases[c].type, cases[c].label, acos(wo[k].z) * 180 / M_PI, ip, integ[1], integ[2], integ[3]);
            if (ip > 1.0 + 1e-3) fail_msg("%s: pdf integrates to %.6f > 1", cases[c].label, ip);
            if (!strcmp(cases[c].type, "lambert") && fabs(ip - 1.0) > 1e-3)
                fail_msg("%s: Lambert pdf integrates to %.6f, not 1", cases[c].label, ip);
            for (int ch = 0; ch < 3; ch++) {
                double a = integ[1 + ch];
                if (a > 1.0 + 1e-3) fail_msg("%s: directional albedo %.6f > 1 (channel %d)", cases[c].label, a, ch);
                if (!strcmp(cases[c].type, "lambert") && fabs(a - cases[c].p[0].v[ch]) > 1e-3)
                    fail_msg("%s: ∫ f cos = %.6f, albedo %.3f", cases[c].label, a, cases[c].p[0].v[ch]);
            }
        }
    }
}

/* ---- reciprocity ---- */

static void test_bsdf_reciprocity(void **state)
{
    for (int c = 0; c < NCASES; c++) {
        pm_material m;
        make_material(&cases[c], &m);
        if (!is_nondelta(&m)) continue;
        for (int i = 0; i < 100000; i++) {
            float3 a = pm_sample_uniform_hemisphere(hash_u2(71, (uint64_t)i));
            float3 b = pm_sample_uniform_hemisphere(hash_u2(72, (uint64_t)i));
            if (is_transmissive(&m) && (i & 1)) b.z = -b.z; /* transmission pairs too */
            if (i & 2) a.z = -a.z, b.z = -b.z;                /* and from inside */
            rgb fab = m.type->eval(m.params, &g_ctx, a, b), fba = m.type->eval(m.params, &g_ctx, b, a);
            if (a.z * b.z < 0.0f) {
                /* Transmission in the radiance convention: f(wi, wo) = η'² f(wo, wi) with
                 * η' = n(wi side)/n(wo side) (Veach's generalised reciprocity). */
                float ior = case_float(&m, "ior"), etap = a.z > 0.0f ? ior : 1.0f / ior;
                fab = f3_scale(fab, etap * etap);
            }
            /* Transmission: the two evaluations build h from wo + η'wi and wi + wo/η' and take
             * F on opposite sides (Stokes), which agree to float round-off only. */
            float tol = a.z * b.z < 0.0f ? 1e-2f : 1e-5f, abs_tol = a.z * b.z < 0.0f ? 1e-4f : 0.0f;
            /* Where a microfacet sees a grazing ray F' is unbounded and 1 - F carries the
             * round-off of h at up to 1e-2 relative; near the horizon more. */
            if (a.z * b.z < 0.0f && (fabsf(a.z) < 0.02f || fabsf(b.z) < 0.02f)) tol = 3e-2f;
            if ((!rel_close(fab.x, fba.x, tol) || !rel_close(fab.y, fba.y, tol) || !rel_close(fab.z, fba.z, tol)) &&
                !(fabsf(fab.x - fba.x) <= abs_tol && fabsf(fab.y - fba.y) <= abs_tol && fabsf(fab.z - fba.z) <= abs_tol))
                fail_msg("%s: eval(wo,wi) (%g,%g,%g) != eval(wi,wo) (%g,%g,%g)", cases[c].label, fab.x, fab.y, fab.z, fba.x,
                         fba.y, fba.z);
        }
    }
}

/* ---- energy ---- */

static void test_bsdf_energy(void **state)
{
    for (int c = 0; c < NCASES; c++) {
        pm_material m;
        make_material(&cases[c], &m);
        /* 2·10^5 samples (10^5 for glossy types: their error bars are printed with the bound). */
        const int N = (pm_material_flags(&m) & PM_BSDF_GLOSSY) ? 100000 : 200000;
        float3 wo[2 * NWO];
        int nwo = wo_list(&m, wo);
        bool dielectric = !strcmp(cases[c].type, "dielectric");
        for (int k = 0; k < nwo; k++) {
            double sum[3] = {0, 0, 0}, sum_unscaled = 0.0, esum[3] = {0, 0, 0}, esum2[3] = {0, 0, 0};
            int nrefl = 0;
            for (int i = 0; i < N; i++) {
                pm_bsdf_sample bs;
                uint64_t key = 9000 + (uint64_t)c * 100 + (uint64_t)k;
                if (!m.type->sample(m.params, &g_ctx, wo[k], hash_u1(key, (uint64_t)i), hash_u2(key, (uint64_t)i), &bs))
                    continue;
                /* Energy: the weight with the radiance factor 1/η² of transmission undone
                 * (the photon tracer's flux weight). */
                float escale = (bs.lobe & PM_BSDF_TRANSMISSION) ? bs.eta * bs.eta : 1.0f;
                for (int ch = 0; ch < 3; ch++) {
                    double w = f3_get(bs.weight, ch);
                    sum[ch] += w;
                    esum[ch] += w * escale;
                    esum2[ch] += (w * escale) * (w * escale);
                }
                if (bs.lobe & PM_BSDF_REFLECTION) nrefl++;
                if (dielectric) {
                    /* Undo the radiance factor 1/η² of the transmitted lobe: then reflectance
                     * plus transmittance is 1, sample by sample. */
                    float w = bs.weight.x * escale;
                    if (fabsf(w - 1.0f) > 1e-5f)
                        fail_msg("%s wo.z=%g: energy-corrected weight %g != 1 (lobe 0x%x, eta %g)", cases[c].label, wo[k].z, w,
                                 bs.lobe, bs.eta);
                    sum_unscaled += w;
                }
            }
            float cos_o = fabsf(wo[k].z);
            double emean[3];
            for (int ch = 0; ch < 3; ch++) {
                /* The bound applies to energy: for dielectrics that is the weight with the
                 * radiance factor 1/η² undone (leaving glass, radiance legitimately grows by η²). */
                double mean = esum[ch] / N;
                double se = sqrt(fmax(0.0, esum2[ch] / N - mean * mean) / N);
                emean[ch] = mean;
                if (mean > 1.0 + 1e-3 + 4.0 * se)
                    fail_msg("%s wo.z=%g: mean energy %.5f > 1 (channel %d, σ %.2g)", cases[c].label, wo[k].z, mean, ch, se);
                if (cases[c].min_energy > 0.0 && wo[k].z >= 0.5f && mean < cases[c].min_energy - 4.0 * se)
                    fail_msg("%s wo.z=%g: mean energy %.5f, below the model's known loss bound %.3f (channel %d)", cases[c].label,
                             wo[k].z, mean, cases[c].min_energy, ch);
                double want = -1.0;
                if (!strcmp(cases[c].type, "lambert")) want = cases[c].p[0].v[ch];
                if (!strcmp(cases[c].label, "ON sigma 0")) want = cases[c].p[0].v[ch];
                if (!strcmp(cases[c].label, "plain") || !strcmp(cases[c].label, "tinted")) want = cases[c].p[0].v[ch];
                if (!strcmp(cases[c].label, "gold conductor"))
                    want = f3_get(pm_fresnel_conductor(cos_o, f3(0.143f, 0.374f, 1.442f), f3(3.983f, 2.385f, 1.603f)), ch);
                if (!strcmp(cases[c].label, "silver polished")) {
                    rgb eta, kk;
                    assert_true(pm_metal_preset(PM_METAL_SILVER, &eta, &kk));
                    want = f3_get(pm_fresnel_conductor(cos_o, eta, kk), ch);
                }
                if (want >= 0.0 && fabs(mean - want) > 1e-4)
                    fail_msg("%s wo.z=%g: mean weight %.5f, expected %.5f (channel %d)", cases[c].label, wo[k].z, mean, want, ch);
            }
            if (!dielectric && is_nondelta(&m))
                printf("  %-16s %-28s wo θ=%5.1f°  energy = (%.4f, %.4f, %.4f)\n", cases[c].type, cases[c].label,
                       acos(wo[k].z) * 180.0 / M_PI, emean[0], emean[1], emean[2]);
            if (dielectric) {
                float ior = cases[c].p[0].v[0];
                double F = pm_fresnel_dielectric(wo[k].z, ior);
                double frac = (double)nrefl / N, sigma = sqrt(F * (1.0 - F) / N);
                if (fabs(sum_unscaled / N - 1.0) > 1e-5) fail_msg("%s: R + T = %.6f", cases[c].label, sum_unscaled / N);
                if (fabs(frac - F) > 5.0 * sigma + 1e-6)
                    fail_msg("%s wo.z=%g: reflected fraction %.5f, Fresnel %.5f (σ %.2g)", cases[c].label, wo[k].z, frac, F, sigma);
                /* Raw (radiance) mean: F + (1 - F)/η_rel². */
                double eta_rel = wo[k].z > 0.0f ? ior : 1.0 / ior;
                double raw = sum[0] / N, want = frac + (1.0 - frac) / (eta_rel * eta_rel);
                if (fabs(raw - want) > 1e-4)
                    fail_msg("%s wo.z=%g: radiance mean weight %.5f != F + (1-F)/η² = %.5f", cases[c].label, wo[k].z, raw, want);
            }
        }
    }
}

/* Inside a dielectric beyond the critical angle every sample is a full reflection. */
static void test_dielectric_tir(void **state)
{
    pm_material m;
    make_material(&cases[5], &m); /* ior 1.5: critical angle 41.8° */
    assert_string_equal(cases[5].type, "dielectric");
    float3 wo = dir_from(180.0 - 50.0, 0.4);
    for (int i = 0; i < 1000; i++) {
        pm_bsdf_sample bs;
        assert_true(m.type->sample(m.params, &g_ctx, wo, hash_u1(3, (uint64_t)i), hash_u2(3, (uint64_t)i), &bs));
        assert_true(bs.lobe & PM_BSDF_REFLECTION);
        assert_true(fabsf(bs.wi.x + wo.x) < 1e-6f && fabsf(bs.wi.y + wo.y) < 1e-6f && fabsf(bs.wi.z - wo.z) < 1e-6f);
        assert_true(fabsf(bs.weight.x - 1.0f) < 1e-6f);
    }
}

/* ---- Fresnel and refraction ---- */

/* Independent reference: unpolarised dielectric Fresnel in double precision, from the side
 * where the ray arrives with cos_i > 0 into a medium of relative index eta. */
static double fresnel_ref(double cos_i, double eta)
{
    double sin2_t = (1.0 - cos_i * cos_i) / (eta * eta);
    if (sin2_t >= 1.0) return 1.0;
    double cos_t = sqrt(1.0 - sin2_t);
    double rs = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    double rp = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    return 0.5 * (rs * rs + rp * rp);
}

static void test_fresnel_dielectric(void **state)
{
    const float etas[] = {1.0001f, 1.33f, 1.5f, 2.42f};
    for (size_t e = 0; e < sizeof etas / sizeof etas[0]; e++) {
        float eta = etas[e];
        double r0 = pow((eta - 1.0) / (eta + 1.0), 2.0);
        assert_true(fabs(pm_fresnel_dielectric(1.0f, eta) - r0) < 1e-6);
        assert_true(fabs(pm_fresnel_dielectric(-1.0f, eta) - r0) < 1e-6); /* same from inside */
        assert_true(pm_fresnel_dielectric(1e-5f, eta) > 0.99f);          /* grazing: mirror */
        double crit = asin(1.0 / eta);
        for (int i = 0; i <= 1000; i++) {
            double th = (M_PI / 2.0) * i / 1000.0;
            float Fo = pm_fresnel_dielectric((float)cos(th), eta);
            assert_true(Fo >= 0.0f && Fo <= 1.0f);
            /* Float round-off grows near grazing for η ≈ 1 (cos θt ≈ cos θi): 1e-3 relative. */
            if (fabs(Fo - fresnel_ref(cos(th), eta)) > 1e-5 + 1e-3 * fresnel_ref(cos(th), eta)) fail_msg("eta %g θ %g: F %g, reference %g", eta, th, Fo, fresnel_ref(cos(th), eta));
            /* Stokes: the transmitted angle seen from inside reflects the same fraction. */
            double th_t = asin(sin(th) / eta);
            float Fi = pm_fresnel_dielectric(-(float)cos(th_t), eta);
            if (th_t < crit - 0.0175 && fabs(Fi - Fo) > 1e-4 + 1e-3 * Fo) fail_msg("eta %g θ %g: outside %g, inside %g", eta, th, Fo, Fi);
            /* From inside: total internal reflection beyond the critical angle. */
            float Fin = pm_fresnel_dielectric(-(float)cos(th), eta);
            if (th > crit + 1e-3 && Fin != 1.0f) fail_msg("eta %g θ %g > θc %g: F %g, no TIR", eta, th, crit, Fin);
            if (th < crit - 1e-3 && !(Fin < 1.0f)) fail_msg("eta %g θ %g < θc %g: F = 1", eta, th, crit);
            /* (Compared away from θc, where F's slope is unbounded and float round-off rules.) */
            if (th < crit - 0.0175 && fabs(Fin - fresnel_ref(cos(th), 1.0 / eta)) > 1e-5 + 1e-3 * fresnel_ref(cos(th), 1.0 / eta))
                fail_msg("eta %g inside θ %g: F %g, reference %g", eta, th, Fin, fresnel_ref(cos(th), 1.0 / eta));
        }
    }
    /* Index-matched interface reflects nothing. */
    assert_true(pm_fresnel_dielectric(0.5f, 1.0f) < 1e-7f);
}

static void test_fresnel_conductor(void **state)
{
    const rgb etas[] = {{0.143f, 0.374f, 1.442f}, {0.2f, 0.9f, 1.1f}, {2.5f, 3.0f, 1.2f}};
    const rgb ks[] = {{3.983f, 2.385f, 1.603f}, {3.9f, 2.4f, 2.2f}, {0.0f, 0.5f, 6.0f}};
    for (int s = 0; s < 3; s++) {
        rgb F0 = pm_fresnel_conductor(1.0f, etas[s], ks[s]);
        for (int ch = 0; ch < 3; ch++) {
            double n = f3_get(etas[s], ch), k = f3_get(ks[s], ch);
            double want = ((n - 1) * (n - 1) + k * k) / ((n + 1) * (n + 1) + k * k);
            if (fabs(f3_get(F0, ch) - want) > 1e-5) fail_msg("conductor (%g, %g): F(0°) %g, expected %g", n, k, f3_get(F0, ch), want);
        }
        for (int i = 0; i <= 200; i++) {
            float c = (float)i / 200.0f;
            rgb F = pm_fresnel_conductor(c, etas[s], ks[s]);
            assert_true(F.x >= 0 && F.x <= 1.0f + 1e-6f && F.y >= 0 && F.y <= 1.0f + 1e-6f && F.z >= 0 && F.z <= 1.0f + 1e-6f);
        }
        rgb Fg = pm_fresnel_conductor(1e-5f, etas[s], ks[s]);
        assert_true(Fg.x > 0.99f && Fg.y > 0.99f && Fg.z > 0.99f);
    }
    /* k = 0: the conductor formula is the dielectric one. */
    for (int i = 1; i <= 100; i++) {
        float c = (float)i / 100.0f;
        rgb F = pm_fresnel_conductor(c, f3(1.33f, 1.5f, 2.0f), f3s(0.0f));
        assert_true(fabsf(F.x - pm_fresnel_dielectric(c, 1.33f)) < 1e-5f);
        assert_true(fabsf(F.y - pm_fresnel_dielectric(c, 1.5f)) < 1e-5f);
        assert_true(fabsf(F.z - pm_fresnel_dielectric(c, 2.0f)) < 1e-5f);
    }
}

static void test_refract_snell(void **state)
{
    const float etas[] = {1.5f, 1.0f / 1.5f, 1.33f, 1.0001f};
    for (size_t e = 0; e < sizeof etas / sizeof etas[0]; e++) {
        float eta = etas[e];
        for (int side = 0; side < 2; side++) {
            float3 n = side ? f3(0, 0, -1) : f3(0, 0, 1);
            for (int i = 0; i < 20000; i++) {
                float3 wi = pm_sample_uniform_hemisphere(hash_u2(80 + side, (uint64_t)i));
                if (side) wi.z = -wi.z;
                float cos_i = f3_dot(wi, n);
                double sin_i = sqrt(fmax(0.0, 1.0 - (double)cos_i * cos_i));
                float3 wt;
                bool ok = pm_refract(wi, n, eta, &wt);
                if (sin_i / eta >= 1.0 + 1e-6) {
                    if (ok) fail_msg("eta %g sinθi %g: refracted through total internal reflection", eta, sin_i);
                    continue;
                }
                if (sin_i / eta > 1.0 - 1e-5) continue; /* too close to the critical angle to judge */
                if (!ok) fail_msg("eta %g sinθi %g: no refraction below the critical angle", eta, sin_i);
                assert_true(fabsf(f3_len(wt) - 1.0f) < 1e-5f);
                float cos_t = f3_dot(wt, n);
                assert_true(cos_t < 0.0f || (cos_i < 1e-6f)); /* the other side */
                double sin_t = sqrt(fmax(0.0, 1.0 - (double)cos_t * cos_t));
                if (fabs(eta * sin_t - sin_i) > 2e-5) fail_msg("Snell: eta %g sinθi %g, η·sinθt %g", eta, sin_i, eta * sin_t);
                /* In the plane of incidence, on the far side of the normal: wt_tangent = -wi_tangent / η. */
                float3 ti = f3_sub(wi, f3_scale(n, cos_i)), tt = f3_sub(wt, f3_scale(n, cos_t));
                float3 d = f3_add(tt, f3_scale(ti, 1.0f / eta));
                assert_true(f3_len(d) < 1e-5f);
            }
            /* Normal incidence passes straight through. */
            float3 wt;
            assert_true(pm_refract(n, n, eta, &wt));
            assert_true(f3_len(f3_add(wt, n)) < 1e-6f);
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_bsdf_coverage),
        cmocka_unit_test(test_bsdf_chi2),
        cmocka_unit_test(test_bsdf_sample_consistency),
        cmocka_unit_test(test_bsdf_pdf_and_albedo_integrals),
        cmocka_unit_test(test_bsdf_reciprocity),
        cmocka_unit_test(test_bsdf_energy),
        cmocka_unit_test(test_dielectric_tir),
        cmocka_unit_test(test_fresnel_dielectric),
        cmocka_unit_test(test_fresnel_conductor),
        cmocka_unit_test(test_refract_snell),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
