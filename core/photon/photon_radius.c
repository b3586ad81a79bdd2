/* photon_radius.c — the lookup-radius heuristics: the radius a k-photon estimate needs when
 * the photons spread evenly over the scene's surfaces (or over the area the importons cover),
 * the maps' radii resolved from the settings, and the distance from an importon within which
 * photons are worth keeping. */
#include <math.h>

#include "photon_trace_internal.h"

static float default_radius(const pm_scene *scene, int k, uint64_t n)
{
    /* If the photons were spread evenly over every surface, a disc holding k of them would
     * have radius sqrt(k·A/(π n)); twice that bounds the search in sparse regions. */
    float A = pm_scene_surface_area(scene);
    if (n == 0 || !(A > 0.0f)) return pm_scene_radius(scene) * 0.1f;
    float r = 2.0f * sqrtf((float)k * A / (PM_PI * (float)n));
    return fminf(r, pm_scene_radius(scene) * 0.5f);
}

float pm_photon_default_radius(const pm_scene *scene, int k, uint64_t n) { return default_radius(scene, k, n); }

float pm_importon_keep_radius(const pm_photon_settings *ps, float important_area, uint64_t tg, uint64_t tc)
{
    /* Lookups happen where importons land, so photons farther than a lookup radius (with
     * margin) from every importon are never read. */
    float rg = ps->max_radius > 0.0f ? ps->max_radius
                                     : 2.0f * sqrtf((float)ps->estimate * important_area / (PM_PI * (float)(tg ? tg : tc)));
    return 1.5f * rg;
}

void pm_photon_maps_radii(struct pm_photon_maps *m, const pm_scene *scene, const pm_photon_settings *ps, size_t ng, size_t nc)
{
    m->global_radius = ps->max_radius > 0.0f ? ps->max_radius : default_radius(scene, ps->estimate, ng);
    m->caustic_radius = ps->caustic_max_radius > 0.0f ? ps->caustic_max_radius : default_radius(scene, ps->caustic_estimate, nc);
    if (m->importons && m->important_area > 0.0f) {
        /* Photons cover only the area near importons: radii from that area. */
        float A = m->important_area;
        if (ps->max_radius <= 0.0f && ng)
            m->global_radius = 2.0f * sqrtf((float)ps->estimate * A / (PM_PI * (float)ng));
        if (ps->caustic_max_radius <= 0.0f && nc)
            m->caustic_radius = fminf(m->caustic_radius, 2.0f * sqrtf((float)ps->caustic_estimate * A / (PM_PI * (float)nc)));
    }
}
