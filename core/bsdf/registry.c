/* registry.c — the list of material types, looked up by the JSON "type" name. */
#include <string.h>

#include "pm_bsdf.h"

extern const pm_bsdf_type pm_bsdf_lambert, pm_bsdf_mirror, pm_bsdf_dielectric;

static const pm_bsdf_type *const all[] = {
    &pm_bsdf_lambert,
    &pm_bsdf_mirror,
    &pm_bsdf_dielectric,
    NULL,
};

const pm_bsdf_type *const *pm_bsdf_all(void) { return all; }

const pm_bsdf_type *pm_bsdf_find(const char *name)
{
    for (int i = 0; all[i]; i++)
        if (strcmp(all[i]->name, name) == 0) return all[i];
    return NULL;
}
