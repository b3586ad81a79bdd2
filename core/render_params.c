/* render_params.c — the render settings table: every key of a job's "render" object, its
 * default, range and doc. Defaults marked auto are chosen from the scene by the integrator and
 * reported in the render's decisions. */
#include <pthread.h>
#include <stdio.h>
#include <string.h>

#include "pm_integrator.h"
#include "pm_render.h"

#define DEFAULT_INTEGRATOR "auto"

#define RP(f) offsetof(pm_render_settings, f)
#define PP(f) offsetof(pm_render_settings, photons) + offsetof(pm_photon_settings, f)

static const char *const envelopes[] = {"sphere", "disc", NULL};
static const char *const filters[] = {"none", "cone", "gauss", "simpson", NULL};
static const char *const progressive_modes[] = {"auto", "on", "off", NULL};
static const char *const adaptive_metrics[] = {"absolute", "relative", NULL};

/* Not const: the integrator's doc lists the registry's names (filled on first use). */
static pm_param render_params[] = {
    {"integrator", PM_P_STRING, RP(integrator), {0, 0, 0}, 0, 0, 0, NULL, NULL},
    {"spp", PM_P_INT, RP(spp), {16, 0, 0}, 1, 1 << 20, 0, NULL, "samples per pixel"},
    {"seed", PM_P_U64, RP(seed), {1, 0, 0}, 0, 9007199254740992.0, 0, NULL, "random seed"},
    {"max_depth", PM_P_INT, RP(max_depth), {1024, 0, 0}, 1, 65536, 0, NULL,
     "safety bound on path length (bounces). Russian roulette ends paths (survival = path throughput, "
     "at most 0.99); the default drops < 1e-4 of the light for albedo <= 0.99 (0.99^1024 = 3.4e-5)"},
    {"rr_depth", PM_P_INT, RP(rr_depth), {3, 0, 0}, 1, 65536, 0, NULL, "bounces before Russian roulette starts"},
    {"shadow_rays", PM_P_INT, RP(shadow_rays), {1, 0, 0}, 1, 4096, 0, NULL,
     "shadow rays per area light and shading point (direct, photonmap)"},
    {"threads", PM_P_INT, RP(threads), {0, 0, 0}, 0, 1024, 0, NULL, "render threads (0 = all cores)"},
    {"tile_size", PM_P_INT, RP(tile_size), {32, 0, 0}, 4, 1024, 0, NULL, "tile edge in pixels"},
    {"photons.global", PM_P_U64, PP(global), {200000, 0, 0}, 0, 1e9, 0, NULL, "stored global photons (target; through JSON, unless given: 2 per image pixel, 5e4..2e6, fewer to fit a time budget)"},
    {"photons.caustic", PM_P_U64, PP(caustic), {100000, 0, 0}, 0, 1e9, 0, NULL, "stored caustic photons (target; through JSON, unless given: 1 per image pixel, 2e4..1e6, fewer to fit a time budget)"},
    {"photons.estimate", PM_P_INT, PP(estimate), {100, 0, 0}, 1, 100000, 0, NULL, "photons per global estimate"},
    {"photons.caustic_estimate", PM_P_INT, PP(caustic_estimate), {50, 0, 0}, 1, 100000, 0, NULL,
     "photons per caustic estimate"},
    {"photons.max_radius", PM_P_FLOAT, PP(max_radius), {-1, 0, 0}, 0, 1e9, PM_PF_AUTO | PM_PF_MIN_EXCL, NULL,
     "global lookup radius (default: twice the radius holding `estimate` photons at the 25th percentile of the "
     "photon density the camera sees — 256 primary rays into the deterministic 16384-photon pilot map, scaled to the "
     "map size — capped at the scene-wide radius from the scene area; resolved before the job is keyed and reported "
     "as a decision)"},
    {"photons.caustic_max_radius", PM_P_FLOAT, PP(caustic_max_radius), {-1, 0, 0}, 0, 1e9,
     PM_PF_AUTO | PM_PF_MIN_EXCL, NULL, "caustic lookup radius (default: from the scene area and the map size, resolved before the job is keyed)"},
    {"photons.envelope", PM_P_ENUM, PP(envelope), {1, 0, 0}, 0, 1, 0, envelopes,
     "estimate region: sphere or disc (flattened along the normal)"},
    {"photons.filter", PM_P_ENUM, PP(filter), {0, 0, 0}, 0, 3, 0, filters, "density kernel"},
    {"photons.cone_k", PM_P_FLOAT, PP(cone_k), {1.1, 0, 0}, 1, 100, 0, NULL, "cone filter constant k >= 1"},
    {"photons.max_depth", PM_P_INT, PP(max_depth), {1024, 0, 0}, 1, 65536, 0, NULL,
     "safety bound on photon bounces. Russian roulette ends photon paths (survival = albedo, at most 0.99); "
     "the default drops < 1e-4 of the power for albedo <= 0.99"},
    {"photons.max_emitted", PM_P_U64, PP(max_emitted), {0, 0, 0}, 0, 1e11, 0, NULL,
     "safety bound on emitted photons (0 = automatic: 30 x the larger target through JSON, else 200 x + 1e5; resolved before the job is keyed)"},
    {"photons.irradiance_stride", PM_P_INT, PP(irradiance_stride), {4, 0, 0}, 0, 1000, 0, NULL,
     "precompute irradiance at every k-th global photon (Christensen 1999); 0 = off"},
    {"photons.sparse_support", PM_P_BOOL, PP(sparse_support), {0, 0, 0}, 0, 1, 0, NULL,
     "with photons.irradiance_stride: a precomputed record whose lookup finds fewer than photons.estimate photons "
     "within the radius divides their power, less its own photon's, by the area of the surface that exists around it "
     "(rays into the scene find where it ends) instead of the disc's, so a mesh smaller than the disc is not read dark "
     "(issue 16: the env bench scene's indirect -4.3% to -0.6%; off by default because the window scene's then reads "
     "+3.0% against +0.8%, floor's +1.0% against -0.6%; docs/BENCHMARKS.md). On, it is said in the precomputed "
     "irradiance decision and is part of the photon key (maps built without it are not reused); with "
     "photons.irradiance_stride 0 it does nothing"},
    {"photons.importons", PM_P_U64, PP(importons), {0, 0, 0}, 0, 1e8, 0, NULL,
     "visual importance (Peter & Pietrek 1998): trace this many importons from the camera first and "
     "store photons only near them (0 = off; the maps then depend on the camera)"},
    {"photons.importon_depth", PM_P_INT, PP(importon_depth), {2, 0, 0}, 1, 16, 0, NULL,
     "diffuse bounces of an importon path (2 covers final-gather points)"},
    {"photons.shadow", PM_P_BOOL, PP(shadow), {0, 0, 0}, 0, 1, 0, NULL,
     "shadow photons: skip shadow rays where nearby photons of a light are all lit or all shadow "
     "(Jensen & Christensen 1995; photonmap)"},
    {"photons.caustic_aim", PM_P_BOOL, PP(caustic_aim), {1, 0, 0}, 0, 1, 0, NULL,
     "caustic photons aimed at the specular shapes: emitted only into the cones (directional lights: "
     "the discs) of the bounding spheres of mirrors, smooth conductors, glass and other shapes with a delta lobe or that store no photons, each "
     "photon's power divided by the density it was emitted with (unbiased; Jensen's projection maps). "
     "The caustic map then has a photon stream of its own; off: caustic photons are those of the global "
     "stream that happen to hit a specular surface first"},
    {"photons.importon_aim", PM_P_BOOL, PP(importon_aim), {1, 0, 0}, 0, 1, 0, NULL,
     "with photons.importons: emit global photons half by the lights' own emission and half toward spheres "
     "around the importons (a grid of at most 32, grown by the keep radius), each photon's power divided by "
     "the mixture density (unbiased), so fewer are emitted to be discarded away from what is seen"},
    {"photons.shadow_estimate", PM_P_INT, PP(shadow_estimate), {24, 0, 0}, 4, 10000, 0, NULL,
     "photons examined per visibility decision"},
    {"photons.progressive", PM_P_ENUM, PP(progressive), {0, 0, 0}, 0, 2, 0, progressive_modes,
     "photonmap only: auto | on | off. On: every pass traces new, independent photon maps (seeded from seed and "
     "the pass) and shrinks the lookup radii (Knaus & Zwicker 2011); the image is the average of the passes, so "
     "the error keeps falling (consistent); no irradiance cache, precomputed irradiance or map cache. "
     "auto: on with stop.max_seconds or stop.target_error, off otherwise (render.spp then counts passes when on)"},
    {"photons.progressive_alpha", PM_P_FLOAT, PP(progressive_alpha), {0.6666667f, 0, 0}, 0, 1,
     PM_PF_MIN_EXCL | PM_PF_MAX_EXCL, NULL,
     "progressive photonmap: radius reduction, r_(i+1)^2 = r_i^2 (i + alpha) / (i + 1)"},
    {"photons.progressive_gather_rays", PM_P_INT, PP(progressive_gather_rays), {0, 0, 0}, 0, 65536, 0, NULL,
     "progressive photonmap: final-gather rays per pixel and pass (0 = automatic: 4)"},
    {"photons.progressive_estimate", PM_P_INT, PP(progressive_estimate), {0, 0, 0}, 0, 100000, 0, NULL,
     "progressive photonmap: the k nearest photons that set a global estimate's radius in the first pass, "
     "shrunk in later passes (0 = automatic: 16; photons.estimate is for photonmap without passes)"},
    {"final_gather.rays", PM_P_INT, RP(fg_rays), {64, 0, 0}, 1, 65536, 0, NULL, "final-gather rays per shading point"},
    {"final_gather.precomputed", PM_P_BOOL, RP(fg_precomputed), {1, 0, 0}, 0, 1, 0, NULL,
     "gather rays landing on diffuse surfaces read the precomputed irradiance of the nearest record in view of the "
     "hit (of the 4 nearest, one occlusion ray each, so a record behind a wall on the same plane is not used) "
     "instead of a full radiance estimate"},
    {"final_gather.guided", PM_P_BOOL, RP(fg_guided), {0, 0, 0}, 0, 1, 0, NULL,
     "importance-sample gather rays from a histogram of nearby photons' directions (Jensen 1995), "
     "mixed with the cosine density; used where the irradiance cache is not"},
    {"final_gather.guide_photons", PM_P_INT, RP(fg_guide_photons), {64, 0, 0}, 1, 100000, 0, NULL,
     "photons in the guiding histogram"},
    {"final_gather.guide_mix", PM_P_FLOAT, RP(fg_guide_mix), {0.25, 0, 0}, 0.01, 1, 0, NULL,
     "fraction of the cosine density in the guided mixture (keeps every direction possible)"},
    {"irradiance_cache.enabled", PM_P_BOOL, RP(ic.enabled), {1, 0, 0}, 0, 1, 0, NULL,
     "interpolate final gathering on Lambertian surfaces from an irradiance cache (Ward 1988)"},
    {"irradiance_cache.a", PM_P_FLOAT, RP(ic.a), {0.2, 0, 0}, 0.01, 2, 0, NULL, "Ward's error bound a"},
    {"irradiance_cache.rays", PM_P_INT, RP(ic.rays), {512, 0, 0}, 16, 4096, 0, NULL, "gather rays per cache record"},
    {"irradiance_cache.min_spacing_px", PM_P_FLOAT, RP(ic.min_px), {1.5, 0, 0}, 0.1, 1000, 0, NULL,
     "smallest validity radius of a record, in pixels"},
    {"irradiance_cache.max_spacing_px", PM_P_FLOAT, RP(ic.max_px), {40, 0, 0}, 0.5, 10000, 0, NULL,
     "largest validity radius of a record, in pixels"},
    {"irradiance_cache.stride", PM_P_INT, RP(ic.stride), {16, 0, 0}, 1, 256, 0, NULL,
     "coarsest pixel stride of the cache fill (halved down to 1)"},
    {"irradiance_cache.gradients", PM_P_BOOL, RP(ic.gradients), {1, 0, 0}, 0, 1, 0, NULL,
     "use irradiance gradients (Ward & Heckbert 1992)"},
    {"sppm.photons_per_pass", PM_P_U64, RP(sppm.photons_per_pass), {100000, 0, 0}, 1, 1e8, 0, NULL,
     "photons emitted per pass of the sppm integrator (spp = number of passes)"},
    {"sppm.alpha", PM_P_FLOAT, RP(sppm.alpha), {0.7, 0, 0}, 0, 1, PM_PF_MIN_EXCL | PM_PF_MAX_EXCL, NULL,
     "fraction of new photons kept per pass (radius reduction), in (0, 1)"},
    {"sppm.initial_radius", PM_P_FLOAT, RP(sppm.initial_radius), {-1, 0, 0}, 0, 1e9, PM_PF_AUTO | PM_PF_MIN_EXCL, NULL,
     "initial gather radius (default: from scene area and photons per pass)"},
    {"adaptive.enabled", PM_P_BOOL, RP(adaptive.enabled), {0, 0, 0}, 0, 1, 0, NULL,
     "per-pixel adaptive sampling: spp becomes the maximum; adds an \"spp\" layer"},
    {"adaptive.min_spp", PM_P_INT, RP(adaptive.min_spp), {8, 0, 0}, 2, 1 << 20, 0, NULL,
     "samples every pixel takes before it may stop"},
    {"adaptive.step", PM_P_INT, RP(adaptive.step), {8, 0, 0}, 1, 1 << 20, 0, NULL,
     "samples added per pass to pixels not yet converged"},
    {"adaptive.threshold", PM_P_FLOAT, RP(adaptive.threshold), {0.02, 0, 0}, 1e-5, 10, 0, NULL,
     "a pixel stops when its standard error falls below threshold × the image's mean luminance "
     "(metric absolute) or × sqrt(mean² + 0.01) of the pixel (metric relative)"},
    {"adaptive.metric", PM_P_ENUM, RP(adaptive.metric), {0, 0, 0}, 0, 1, 0, adaptive_metrics,
     "absolute (balances RMSE) or relative (balances relative MSE)"},
    {"stop.max_seconds", PM_P_FLOAT, RP(stop.max_seconds), {0, 0, 0}, 0, 1e6, 0, NULL,
     "time budget for the whole job, from its start to the result written (photons, preprocessing, passes; 0 = off)"},
    {"stop.target_error", PM_P_FLOAT, RP(stop.target_error), {0, 0, 0}, 0, 10, 0, NULL,
     "stop when the estimated relative error (sqrt of relative MSE) is below this (0 = off)"},
    {"stop.pass_spp", PM_P_INT, RP(stop.pass_spp), {0, 0, 0}, 0, 1 << 20, 0, NULL,
     "samples per pixel per pass when a stop criterion is set (0 = automatic)"},
    {"stop.max_spp", PM_P_INT, RP(stop.max_spp), {65536, 0, 0}, 1, 1 << 20, 0, NULL,
     "cap on samples per pixel when a stop criterion is set (spp is ignored then)"},
    {"region.x0", PM_P_INT, RP(region_x0), {0, 0, 0}, 0, 1 << 20, 0, NULL, "region left (pixels, inclusive)"},
    {"region.y0", PM_P_INT, RP(region_y0), {0, 0, 0}, 0, 1 << 20, 0, NULL, "region top (inclusive)"},
    {"region.x1", PM_P_INT, RP(region_x1), {0, 0, 0}, 0, 1 << 20, 0, NULL, "region right (exclusive; 0 = full width)"},
    {"region.y1", PM_P_INT, RP(region_y1), {0, 0, 0}, 0, 1 << 20, 0, NULL, "region bottom (exclusive)"},
    {"split.index", PM_P_INT, RP(split_index), {0, 0, 0}, 0, 1 << 20, 0, NULL,
     "render only band split.index (from 0) of split.count (farm tiles; instead of region)"},
    {"split.count", PM_P_INT, RP(split_count), {0, 0, 0}, 0, 1 << 20, 0, NULL,
     "horizontal bands of whole tile rows (pixel rows if more bands than tile rows); 0 = off"},
    PM_PARAM_END};

/* "direct | path | ... (default path; ...)" from core/integrators/registry.c. */
static char integrator_doc[512];
static pthread_once_t doc_once = PTHREAD_ONCE_INIT;
static void fill_integrator_doc(void)
{
    size_t len = 0;
    const pm_integrator_type *const *all = pm_integrator_all();
    for (int i = 0; all[i] && len < sizeof integrator_doc; i++)
        len += (size_t)snprintf(integrator_doc + len, sizeof integrator_doc - len, "%s%s", i ? " | " : "", all[i]->name);
    if (len < sizeof integrator_doc)
        snprintf(integrator_doc + len, sizeof integrator_doc - len,
                 " (default " DEFAULT_INTEGRATOR ": from the scene and a short pilot, at most 5%% of the job's work, it picks path, "
                 "photonmap or sppm and says why in the decisions; proto/scene.md's integrators table describes each)");
    render_params[0].doc = integrator_doc;
}

const pm_param *pm_render_params(void)
{
    pthread_once(&doc_once, fill_integrator_doc);
    return render_params;
}

void pm_render_settings_default(pm_render_settings *rs)
{
    memset(rs, 0, sizeof *rs);
    pm_params_set_defaults(render_params, rs);
    snprintf(rs->integrator, sizeof rs->integrator, DEFAULT_INTEGRATOR);
}
