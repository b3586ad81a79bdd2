/* fresnel_model.h — the Fresnel term of the microfacet BSDFs as a parameter block: a dielectric
 * (ior), a conductor (named preset or explicit η + ik per channel) or none (F = 1); and the
 * measured metal presets shared with the `conductor` material. */
#ifndef PM_BSDF_FRESNEL_MODEL_H
#define PM_BSDF_FRESNEL_MODEL_H

#include <stddef.h>

#include "microfacet.h"
#include "pm_bsdf.h"

enum { PM_FR_DIELECTRIC = 0, PM_FR_CONDUCTOR = 1, PM_FR_NONE = 2 };
extern const char *const pm_fresnel_names[]; /* {"dielectric", "conductor", "none", NULL} */
enum { PM_METAL_NONE = 0, PM_METAL_GOLD, PM_METAL_SILVER, PM_METAL_COPPER, PM_METAL_ALUMINIUM };
extern const char *const pm_metal_names[];   /* {"none", "gold", "silver", "copper", "aluminium", NULL} */

/* η and k of a preset (PM_METAL_*), RGB; false for PM_METAL_NONE. */
bool pm_metal_preset(int preset, rgb *eta, rgb *k);

typedef struct {
    int model;
    float ior;
    int preset;
    rgb eta, k;
} pm_fresnel_params;

#define PM_METAL_PARAM_LINES(T, fpreset, feta, fk)                                                              \
    {"preset", PM_P_ENUM, offsetof(T, fpreset), {0, 0, 0}, 0, 0, 0, pm_metal_names,                              \
     "measured metal (η, k at RGB); \"none\" to give eta and k"},                                               \
    {"eta", PM_P_RGB, offsetof(T, feta), {0, 0, 0}, 0, 100, 0, NULL,                                             \
     "conductor index of refraction (real part) per channel (without a preset)"},                              \
    {"k", PM_P_RGB, offsetof(T, fk), {0, 0, 0}, 0, 100, 0, NULL, "conductor absorption coefficient per channel"}

#define PM_FRESNEL_PARAM_LINES(T, f)                                                                             \
    {"fresnel", PM_P_ENUM, offsetof(T, f.model), {PM_FR_DIELECTRIC, 0, 0}, 0, 0, 0, pm_fresnel_names,           \
     "Fresnel term: dielectric (ior), conductor (preset or eta/k) or none (F = 1)"},                           \
    {"ior", PM_P_FLOAT, offsetof(T, f.ior), {1.5, 0, 0}, 1.0, 10.0, 0, NULL,                                    \
     "dielectric Fresnel: index of refraction of the surface relative to the outside"},                        \
    PM_METAL_PARAM_LINES(T, f.preset, f.eta, f.k)

/* F at cos θ = cos_i (the angle between the direction and the microfacet normal, > 0). */
rgb pm_fresnel_model_eval(const pm_fresnel_params *p, float cos_i);
/* For a material's check(): preset/eta/k only with the conductor model, and then one of them. */
int pm_fresnel_model_check(const pm_fresnel_params *p, const char **param_name, const char **message);
/* check() of a material with a microfacet distribution and a Fresnel model. */
int pm_mf_fresnel_check(const pm_mf_params *mf, const pm_fresnel_params *fr, const char **param_name, const char **message);
/* The same rule for a conductor's own preset/eta/k. */
int pm_metal_check(int preset, rgb eta, rgb k, const char **param_name, const char **message);

#endif
