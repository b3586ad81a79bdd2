/* registry.c — the integrators by name (one line each in all[]), the lists and decisions derived
 * from their traits, and the component layer names they share. */
#include <pthread.h>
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
#define NINTEGRATORS (sizeof all / sizeof all[0] - 1)

const pm_integrator_type *const *pm_integrator_all(void) { return all; }

const pm_integrator_type *pm_integrator_find(const char *name)
{
    for (int i = 0; all[i]; i++)
        if (strcmp(all[i]->name, name) == 0) return all[i];
    return NULL;
}

bool pm_integrator_exists(const char *name) { return pm_integrator_find(name) != NULL; }

bool pm_integrator_uses_photon_maps(const char *name)
{
    const pm_integrator_type *it = pm_integrator_find(name);
    return it && it->uses_photon_maps;
}

/* The names, read from the types (filled on first use; the table is immutable afterwards). */
static const char *names[NINTEGRATORS + 1];
static pthread_once_t names_once = PTHREAD_ONCE_INIT;
static void fill_names(void)
{
    for (size_t i = 0; i < NINTEGRATORS; i++) names[i] = all[i]->name;
}

const char *const *pm_integrator_names(void)
{
    pthread_once(&names_once, fill_names);
    return names;
}
