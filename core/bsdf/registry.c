/* registry.c — the list of material types, looked up by the JSON "type" name. */
#include <string.h>

#include "pm_bsdf.h"

extern const pm_bsdf_type pm_bsdf_lambert, pm_bsdf_mirror, pm_bsdf_dielectric, pm_bsdf_oren_nayar, pm_bsdf_torrance_sparrow,
    pm_bsdf_cook_torrance, pm_bsdf_conductor, pm_bsdf_plastic, pm_bsdf_rough_dielectric;

static const pm_bsdf_type *const all[] = {
    &pm_bsdf_lambert,
    &pm_bsdf_mirror,
    &pm_bsdf_dielectric,
    &pm_bsdf_oren_nayar,
    &pm_bsdf_torrance_sparrow,
    &pm_bsdf_cook_torrance,
    &pm_bsdf_conductor,
    &pm_bsdf_plastic,
    &pm_bsdf_rough_dielectric,
    NULL,
};

const pm_bsdf_type *const *pm_bsdf_all(void) { return all; }

const pm_bsdf_type *pm_bsdf_find(const char *name)
{
    for (int i = 0; all[i]; i++)
        if (strcmp(all[i]->name, name) == 0) return all[i];
    return NULL;
}
