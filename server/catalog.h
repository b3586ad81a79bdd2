/* catalog.h — the bundled scenes (--scenes DIR, one NAME.json each): their names, image sizes
 * and default integrators, loaded once at start-up and immutable afterwards. */
#ifndef PM_SRV_CATALOG_H
#define PM_SRV_CATALOG_H

#include "pm_error.h"

typedef struct {
    char name[64];
    char path[4096];
    int width, height;
    char integrator[32];
} pm_catalog_entry;

/* Scan dir (a missing dir gives an empty catalog). Scenes that fail to parse are logged and left
 * out. */
pm_status pm_catalog_load(const char *dir, pm_error *err);
int pm_catalog_count(void);
const pm_catalog_entry *pm_catalog_get(int i);
const pm_catalog_entry *pm_catalog_find(const char *name);

#endif
