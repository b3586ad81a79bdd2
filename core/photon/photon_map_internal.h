/* photon_map_internal.h — the photon map's private layout, shared by the build
 * (photon_kdtree_build.c) and the queries (photon_kdtree_query.c). Not for other modules. */
#ifndef PM_PHOTON_MAP_INTERNAL_H
#define PM_PHOTON_MAP_INTERNAL_H

#include "pm_photon_map.h"

struct pm_photon_map {
    uint32_t n;       /* photons stored */
    pm_photon *ph;    /* n photons in heap order: node i has children 2i+1 and 2i+2 */
    float lo[3], hi[3]; /* bounds of the stored positions */
};

/* Jensen's Gaussian filter's constants (photon_estimate.c, photon_region.c). */
#define PM_GAUSS_ALPHA 0.918
#define PM_GAUSS_BETA 1.953

#endif
