/* microfacet.h — microfacet normal distributions shared by the glossy BSDFs (torrance_sparrow,
 * cook_torrance, conductor, plastic, rough_dielectric): the distribution D, the shadowing-
 * masking term G and sampling of microfacet normals with its density.
 *
 *   blinn     D = (e+2)/(2π) cos^e θh (Blinn 1977, normalised so ∫ D cos θh dω = 1), with the
 *             V-cavity G of Torrance-Sparrow / Cook-Torrance; samples all normals (D cos θh).
 *   beckmann  roughness α (rms slope); Smith G (height-correlated); samples all normals.
 *   ggx       Trowbridge-Reitz / GGX (Walter et al. 2007); anisotropic when roughness_t ≠
 *             roughness (α along the frame's s axis = x, α_t along t = y); Smith G (height-
 *             correlated); samples the visible normals (Heitz 2018).
 *
 * Normals wh are in the upper hemisphere (z > 0); wo and wi may be on either side: every
 * routine works with |cos| and the microfacet facing the direction, so the same code serves
 * reflection from inside a dielectric. */
#ifndef PM_BSDF_MICROFACET_H
#define PM_BSDF_MICROFACET_H

#include <stddef.h>

#include "pm_bsdf.h"

enum { PM_MF_BLINN = 0, PM_MF_BECKMANN = 1, PM_MF_GGX = 2 };
extern const char *const pm_mf_names[]; /* {"blinn", "beckmann", "ggx", NULL} */

/* The JSON-facing parameters, embedded in each glossy material's parameter struct. */
typedef struct {
    int distribution;
    float exponent;    /* blinn */
    float roughness;   /* beckmann, ggx: α (along s for anisotropic ggx) */
    float roughness_t; /* ggx: α along t; < 0 = same as roughness */
} pm_mf_params;

/* Table lines for a pm_mf_params field f of struct T, with the default distribution index. */
#define PM_MF_PARAM_LINES(T, f, def_dist, def_rough)                                                           \
    {"distribution", PM_P_ENUM, offsetof(T, f.distribution), {def_dist, 0, 0}, 0, 0, 0, pm_mf_names,            \
     "microfacet distribution: blinn (exponent), beckmann or ggx (roughness)"},                               \
    {"exponent", PM_P_FLOAT, offsetof(T, f.exponent), {100, 0, 0}, 0, 1e5, 0, NULL,                            \
     "Blinn exponent e of D ∝ cos^e θh (blinn only; larger is smoother)"},                                     \
    {"roughness", PM_P_FLOAT, offsetof(T, f.roughness), {def_rough, 0, 0}, 1e-3, 1, 0, NULL,                   \
     "roughness α (beckmann, ggx; for anisotropic ggx α along the tangent s)"},                                \
    {"roughness_t", PM_P_FLOAT, offsetof(T, f.roughness_t), {-1, 0, 0}, 1e-3, 1, PM_PF_AUTO, NULL,            \
     "ggx only: α along the bitangent t (default: same as roughness, isotropic)"}

typedef struct {
    int kind;
    float ax, ay; /* beckmann, ggx */
    float e;      /* blinn */
} pm_microfacet;

pm_microfacet pm_mf_from_params(const pm_mf_params *p);
/* Cross-parameter check for a material's check(): roughness_t only with ggx. */
int pm_mf_check(const pm_mf_params *p, const char **param_name, const char **message);

float pm_mf_D(const pm_microfacet *m, float3 wh);
/* Shadowing-masking of the pair (wo, wi) on microfacet wh; 0 if either sees its back. */
float pm_mf_G(const pm_microfacet *m, float3 wo, float3 wi, float3 wh);
/* Sample a microfacet normal (z > 0) as seen from wo (either side); false if none. */
bool pm_mf_sample_wh(const pm_microfacet *m, float3 wo, pm_float2 u, float3 *wh);
/* Density (solid angle) with which pm_mf_sample_wh produces wh for wo. */
float pm_mf_pdf_wh(const pm_microfacet *m, float3 wo, float3 wh);

/* The glossy reflection lobe F·D·G/(4 |cos θo| |cos θi|) without F (the caller multiplies its
 * Fresnel term at *cos_oh = |wo·h|, computed symmetrically), for wo and wi on the same side;
 * and the density of pm_mf_sample_reflect. */
float pm_mf_reflect_f(const pm_microfacet *m, float3 wo, float3 wi, float *cos_oh);
float pm_mf_reflect_pdf(const pm_microfacet *m, float3 wo, float3 wi);
/* Sample wi by reflecting wo about a sampled microfacet normal; false if it leaves the side. */
bool pm_mf_sample_reflect(const pm_microfacet *m, float3 wo, pm_float2 u, float3 *wi);
/* Sample wi of a glossy-over-diffuse reflection (cook_torrance, plastic): the microfacet
 * reflection of p with probability p_spec (*spec: u1 < p_spec), else the cosine-weighted
 * hemisphere; false if the microfacet reflection leaves the side. */
bool pm_mf_sample_mix(const pm_mf_params *p, float p_spec, float3 wo, float u1, pm_float2 u2, float3 *wi, bool *spec);
/* The flags of such a reflection: diffuse when the diffuse reflectance may be nonzero (NULL:
 * none), glossy when the specular one may be. */
unsigned pm_mf_mix_flags(const pm_rgb_tex *diffuse, const pm_rgb_tex *specular);

#endif
