/* fresnel_model.c — the Fresnel parameter block of fresnel_model.h and the metal presets. */
#include "fresnel_model.h"

const char *const pm_fresnel_names[] = {"dielectric", "conductor", "none", NULL};
const char *const pm_metal_names[] = {"none", "gold", "silver", "copper", "aluminium", NULL};

/* Complex indices of refraction at RGB: pbrt-v3's measured spectral curves (Au, Ag, Cu, Al,
 * from Palik, "Handbook of Optical Constants of Solids") integrated against the sRGB primaries,
 * as shipped in Mitsuba's and pbrt's RGB conductor presets. */
static const struct {
    float eta[3], k[3];
} metals[] = {
    {{0, 0, 0}, {0, 0, 0}},
    {{0.143119f, 0.374957f, 1.44248f}, {3.98316f, 2.38572f, 1.60322f}},  /* gold */
    {{0.155265f, 0.116723f, 0.138342f}, {4.82835f, 3.12225f, 2.14696f}}, /* silver */
    {{0.200438f, 0.924033f, 1.10221f}, {3.91295f, 2.45285f, 2.14219f}},  /* copper */
    {{1.65746f, 0.880369f, 0.521229f}, {9.22387f, 6.26952f, 4.837f}},    /* aluminium */
};

bool pm_metal_preset(int preset, rgb *eta, rgb *k)
{
    if (preset <= PM_METAL_NONE || preset > PM_METAL_ALUMINIUM) return false;
    *eta = f3(metals[preset].eta[0], metals[preset].eta[1], metals[preset].eta[2]);
    *k = f3(metals[preset].k[0], metals[preset].k[1], metals[preset].k[2]);
    return true;
}

rgb pm_fresnel_model_eval(const pm_fresnel_params *p, float cos_i)
{
    switch (p->model) {
    case PM_FR_DIELECTRIC: return f3s(pm_fresnel_dielectric(fabsf(cos_i), p->ior));
    case PM_FR_CONDUCTOR: {
        rgb eta = p->eta, k = p->k;
        pm_metal_preset(p->preset, &eta, &k);
        return pm_fresnel_conductor(fabsf(cos_i), eta, k);
    }
    default: return f3s(1.0f);
    }
}

int pm_metal_check(int preset, rgb eta, rgb k, const char **param_name, const char **message)
{
    bool explicit_ = !f3_is_zero(eta) || !f3_is_zero(k);
    if (preset != PM_METAL_NONE && explicit_) {
        *param_name = "preset";
        *message = "give either a preset or eta and k, not both";
        return -1;
    }
    if (preset == PM_METAL_NONE && (eta.x <= 0.0f || eta.y <= 0.0f || eta.z <= 0.0f)) {
        *param_name = "eta";
        *message = "a conductor needs a preset (gold, silver, copper, aluminium) or eta > 0 in every channel";
        return -1;
    }
    return 0;
}

int pm_fresnel_model_check(const pm_fresnel_params *p, const char **param_name, const char **message)
{
    if (p->model == PM_FR_CONDUCTOR) return pm_metal_check(p->preset, p->eta, p->k, param_name, message);
    if (p->preset != PM_METAL_NONE || !f3_is_zero(p->eta) || !f3_is_zero(p->k)) {
        *param_name = p->preset != PM_METAL_NONE ? "preset" : "eta";
        *message = "preset, eta and k need \"fresnel\": \"conductor\"";
        return -1;
    }
    return 0;
}

int pm_mf_fresnel_check(const pm_mf_params *mf, const pm_fresnel_params *fr, const char **param_name, const char **message)
{
    if (pm_mf_check(mf, param_name, message)) return -1;
    return pm_fresnel_model_check(fr, param_name, message);
}
