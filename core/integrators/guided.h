/* guided.h — photon-guided importance sampling for final gathering (Jensen 1995): a (θ, φ)
 * histogram of the incoming power of the photons near a shading point, mixed with the
 * cosine density so that no direction has zero probability. Cells live in the cosine
 * hemisphere's parameter square (u = sin²θ, v = φ/2π), where the cosine density is uniform, so
 * the mixture's density is pdf(ω) = P(cell)·NT·NP·cos θ/π. */
#ifndef PM_GUIDED_H
#define PM_GUIDED_H

#include "../photon/pm_photon_map.h"
#include "pm_math.h"
#include "pm_rng.h"

enum { PM_GUIDE_NT = 8, PM_GUIDE_NP = 16, PM_GUIDE_CELLS = PM_GUIDE_NT * PM_GUIDE_NP };

typedef struct {
    float p[PM_GUIDE_CELLS];        /* cell probabilities (mixture) */
    float cdf[PM_GUIDE_CELLS + 1];
    int photons;                    /* photons that went into the histogram */
} pm_guide;

/* Build from the k nearest photons of map around x (local frame fr, +z = normal); mix is the
 * cosine fraction in (0, 1]. */
void pm_guide_build(pm_guide *g, const pm_photon_map *map, pm_knn_scratch *ks, float3 x, const pm_frame *fr, int k,
                    float radius, float mix);
/* Sample a local direction (z > 0) with its solid-angle density. */
float3 pm_guide_sample(const pm_guide *g, float u1, pm_float2 u2, float *pdf);
float pm_guide_pdf(const pm_guide *g, float3 w_local);

#endif
