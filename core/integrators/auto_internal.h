/* auto_internal.h — internal to the `auto` integrator (not a public header): the pilot's
 * types and constants shared by auto.c (the stages and the choice), auto_pilot.c (one pilot
 * render and the statistics of pilot images), auto_predict.c (the photon candidates: their
 * pilots and their predicted error at the job) and auto_rim.c (the emitter-rim probe). */
#ifndef PM_AUTO_INTERNAL_H
#define PM_AUTO_INTERNAL_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "pm_render.h"

enum { AUTO_NL = 5, AUTO_BIAS_BLOCK = 2 /* pixels a side of the blocks bias is measured on */ };
/* Rays per second a budget is worth: what path tracing gets on a 2-core machine under a moderate
 * load, the nominal rate that sizes the pilot's cap (PILOT_SHARE of it) and predicts the samples
 * and passes of the job. Measured on this shared 2-core build machine (bench-real scenes, 128x128,
 * 5-s renders, path's own "rays:" line): ~4e6 idle (the idle bench's path samples were 1.0-1.75x
 * what 4e6 predicts), 2.0e6 at load 7 (gap), 1.2-1.8e6 at load 3.5 (glass), 2.7e5..4.9e5 at load
 * 19. It was 4e5 (the load-19 rate): that predicted sppm at 1 pass in 5 s on gap where it runs 18
 * (the unshrunk first radius's bias then decided) and left progressive photonmap no pilot. A
 * constant, never a measured rate: the choice stays the same on every node of a farm and for
 * any load or thread count. */
#define AUTO_RAYS_PER_S 2.0e6
/* Photon-map builds and look-ups are not rays: the photonmap pilot's wall time per counted ray
 * was 1.7x (floor) to 3.5x (gap) path's; its work (and the job's, predicted) is counted so. */
#define AUTO_PM_OVERHEAD 2.5
/* Progressive photonmap: a kd-tree build every pass and a 16-nearest look-up at each of 4
 * gather rays. Its passes against path's samples on the 20-s runs of auto_compare.sh
 * (docs/BENCHMARKS.md), each against its prediction, put its counted work at 1.0x (floor) to
 * 2.3x (window) of 2.0 per ray, 1.7x on average: counted at this factor. */
#define AUTO_PROG_OVERHEAD 3.4
/* A lookup region's ray (pm_photon_region.h: PM_REGION_SECTORS + 1 occlusion rays no longer
 * than the lookup radius, counted as visibility rays) costs this share of a path ray: measured
 * as the render time they add (progressive photonmap and sppm at 8 passes on cornell-diffuse
 * and bench-real gap/window at 128x128, before and after the regions: 8.5e6 region rays/s
 * against 2.2e6 path rays/s in the same minutes, load 3; docs/BENCHMARKS.md, auto). */
#define AUTO_REGION_RAY 0.26
/* A ray of progressive photonmap's extra eye chains (eye_split.c: up to PM_MAX_EYE_SPLIT a pixel a
 * pass where the camera sees delta surfaces; each follows only the delta vertices, with no light
 * sample, lookup or gather) costs this many path rays: counted on their own (pm_ray_counts
 * .chain_rays) and priced apart from AUTO_PROG_OVERHEAD, which prices a pass's kd-tree builds and
 * look-ups. Priced as a path ray (one closest hit, a BSDF sample), which also has light samples
 * and shadow rays and so is, if anything, dearer. */
#define AUTO_CHAIN_RAY 1.0
/* a photon method must predict below path by this many sigma of the predictions' uncertainty */
#define AUTO_Z 2.0
/* The significance of a candidate's predicted gain over a reference: ln(ref / pred) over the
 * standard deviation of that log ratio, the two relative 1-sigma uncertainties in quadrature
 * (independent pilots). +inf when the reference is positive and pred is 0. */
double auto_gain_sigmas(double pred, double unc, double ref, double ref_unc);
/* Whether two halves' mean squared differences q0, q1 of one pilot pair differ by more than
 * AUTO_Z standard deviations of their log ratio, u being the relative standard error of the
 * whole window's (each half's is √2 u, the log ratio's 2 u): one half then holds noise the
 * other does not reproduce (a firefly) and path's prediction is the quieter half's. */
bool auto_halves_disagree(double q0, double q1, double u);

typedef struct {
    float *img[AUTO_NL]; /* beauty and the component layers of the window (NULL: not rendered) */
    double work;         /* counted work: rays + photon_rays per emitted photon */
    double rays, photons;
    double short_rays;   /* of rays: the lookup regions' occlusion rays (AUTO_REGION_RAY) */
    double chain_rays;   /* of rays: progressive photonmap's extra eye chains (AUTO_CHAIN_RAY) */
    double wall;         /* seconds it took: reported, never used for the choice */
} auto_img;

typedef struct {
    int x0, y0, x1, y1;
    size_t n; /* floats in one layer of the window */
} auto_window;

typedef struct {
    int photon_div;       /* photonmap: maps this many times smaller */
    uint64_t sppm_pp;     /* sppm: photons per pass */
    uint64_t max_emitted; /* photonmap: bound on the emitted photons (the cost cap; per pass if progressive) */
    int fg_rays;          /* photonmap: final-gather rays of the pilot */
    double photon_rays;   /* work of one emitted photon */
    bool progressive;     /* photonmap: its progressive mode (new maps each pass), spp = passes */
    uint64_t prog_global, prog_caustic; /* progressive: stored photons per pass of the pilot */
    bool sppm_region;     /* sppm: keep the visible points' regions (the region probe) */
} auto_opts;

/* One candidate's prediction at the job. */
typedef struct {
    bool ran;
    const char *skip;   /* why it has no prediction */
    double noise, bias; /* relative, at the job */
    double pred;        /* sqrt(noise² + bias²) */
    double unc;         /* 1-sigma relative uncertainty of pred (pilot statistics + model) */
    double spp_at;      /* samples (passes) the job reaches */
    double work;        /* pilot work it took */
    double wall;        /* pilot wall seconds (reported only) */
} auto_cand;

/* The emitter-rim probe (auto_rim.c): pixels that see an emitter (or the environment) over
 * part of their area, and the squared error of their first-hit emission at N = 1, 2, 4, 8
 * camera samples with path's sampler (kind 0) and the per-pass one (kind 1). */
enum { AUTO_RIM_LEVELS = 4, AUTO_RIM_PATH = 0, AUTO_RIM_PASS = 1 };
typedef struct {
    int x, y;
    float w; /* pixels it stands for (thinning) */
    float e2[2][AUTO_RIM_LEVELS];
} auto_rim_px;
typedef struct {
    bool ran;
    int grid;          /* stage A's grid step, pixels */
    size_t candidates; /* pixels stage B looked at (before thinning) */
    auto_rim_px *px;
    size_t n;
    double work;       /* rays */
    unsigned char *chain; /* stage A's grid (gw x gh, every grid-th pixel): the first hit goes on
                           * through a delta (or non-gathering) surface, as a progressive pass's
                           * eye chains do (auto_rim_chain_share) */
    int gw, gh;
} auto_rim;
/* What stages 0-2 found, shared by the photon candidates. */
typedef struct {
    const pm_render_job *job;
    pm_render_stats *stt;
    auto_window win;
    int ww, wh;
    double npx_full, npx_pilot;
    double budget, work_budget; /* seconds (0: none) and its nominal counted work */
    double cap, spent;          /* pilot cap and work spent so far */
    const float *pa, *pb;       /* path pair's beauty */
    double m2, pd2;             /* squared mean; mean squared difference of the path pair */
    double photon_rays, sppm_photon_rays, global_share; /* photon prices; stored global per emitted */
    uint64_t seed_a, seed_b;
    auto_rim rim;               /* the emitter-rim probe (rim.ran false: not run) */
    int W, H;
} auto_ctx;
/* A candidate's relative noise² at the job with the rim of visible emitters: the pilot's rel.
 * noise² rel over region (x0,y0)-(x1,y1) (squared mean ms2) at n_pilot camera samples,
 * extrapolated by law, less the rim part the pilot saw there, plus the whole image's rim at the
 * job's n_job samples (kind: AUTO_RIM_PATH or AUTO_RIM_PASS); *rim2 receives that rim term. */
double auto_rim_adjust(const auto_ctx *c, int kind, int x0, int y0, int x1, int y1, double ms2, double rel, double n_pilot,
                       double law, double n_job, double *rim2);

pm_status auto_pilot(const pm_render_job *job, const auto_window *win, const char *name, int spp, uint64_t seed,
                     const auto_opts *o, auto_img *out, pm_error *err);
void auto_img_free(auto_img *p);
double auto_mean(const float *a, size_t n);
/* mean((a-b)²) over the window (a, b may be NULL: 0); *rel_se (may be NULL): the relative
 * standard error of that mean, from the spread over pixels (channels summed) */
double auto_msd(const float *a, const float *b, size_t n, double *rel_se);
typedef struct {
    double sys; /* squared relative bias, point estimate (may be < 0) */
    double sd;  /* its 1-sigma standard error */
    double hi;  /* 2-sigma upper bound that trusts no reference-noise estimate */
} auto_bias;
void auto_bias_vs(const float *a, const float *b, const float *pa, const float *pb, int w, int h, int bs, double m2,
                  auto_bias *out);
/* The centred sw x sh part of the path window: the path pair there (malloc'd) and its squared
 * mean. */
pm_status auto_sub_window(const auto_ctx *c, int sw, int sh, auto_window *sub, float **pa_s, float **pb_s, double *ms2,
                          pm_error *err);

/* thresh: a luminance step that counts as a rim; share: the rays it may cast */
pm_status auto_rim_probe(const pm_render_job *job, double thresh, double share, auto_rim *r, pm_error *err);
void auto_rim_free(auto_rim *r);
/* the share of stage A's grid points in the region (x0,y0)-(x1,y1) whose first hit goes on
 * through a delta surface (-1: the probe did not run or no point falls in the region) */
double auto_rim_chain_share(const auto_rim *r, int x0, int y0, int x1, int y1);
/* the rim's mean squared error (per channel) over the region's pixels at N camera samples */
double auto_rim_mse(const auto_rim *r, int kind, int x0, int y0, int x1, int y1, double N);

/* The candidates (auto_predict.c): each runs its pilot pair within the cap left, adds its
 * work to c->spent and fills *out (or out->skip). */
pm_status auto_cand_sppm(auto_ctx *c, auto_cand *out, pm_error *err);
pm_status auto_cand_photonmap(auto_ctx *c, auto_cand *out, pm_error *err);
pm_status auto_cand_progressive(auto_ctx *c, auto_cand *out, pm_error *err);

#endif
