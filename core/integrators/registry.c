/* registry.c — the integrators by name, and the component layer names they share. */
#include <string.h>

#include "pm_integrator.h"

const char *const pm_component_layers[] = {"direct", "specular", "caustic", "indirect", NULL};

extern const pm_integrator_type pm_integrator_direct, pm_integrator_path, pm_integrator_photonmap_direct,
    pm_integrator_photonmap, pm_integrator_sppm, pm_integrator_auto;

static const pm_integrator_type *const all[] = {
    &pm_integrator_direct,
    &pm_integrator_path,
    &pm_integrator_photonmap_direct,
    &pm_integrator_photonmap,
    &pm_integrator_sppm,
    &pm_integrator_auto,
    NULL,
};

static const char *const names[] = {"direct", "path", "photonmap-direct", "photonmap", "sppm", "auto", NULL};
_Static_assert(sizeof names == sizeof all, "names[] must list every integrator in all[]");

const pm_integrator_type *pm_integrator_find(const char *name)
{
    for (int i = 0; all[i]; i++)
        if (strcmp(all[i]->name, name) == 0) return all[i];
    return NULL;
}

bool pm_integrator_exists(const char *name) { return pm_integrator_find(name) != NULL; }

const char *const *pm_integrator_names(void) { return names; }
