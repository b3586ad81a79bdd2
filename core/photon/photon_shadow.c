/* photon_shadow.c — shadow photons (Jensen & Christensen 1995): behind the first hit of a
 * photon from a light, one record at every surface its ray passes through, tagged with the
 * light, so lookups can tell lit from shadowed points without shadow rays. */
#include "photon_trace_internal.h"

/* Shadow photons (Jensen & Christensen 1995): the illumination photon at a first hit, and a
 * shadow photon at every later surface its ray passes through (where it would have landed
 * had the first surface not been there), all tagged with the light. A first hit that stores
 * no photon (glass, a mirror) still shadows what lies behind it: store_lit is false then. */
int pm_trace_shadow(const round_ctx *rc, const raw_photon *lit, bool store_lit, const pm_hit *first, float3 d,
                        batch_out *b)
{
    if (store_lit && pm_raw_push(&b->shadow, lit)) return -1;
    pm_hit h = *first;
    for (int k = 0; k < 16; k++) {
        float3 o = pm_scene_spawn(rc->scene, &h, d);
        if (!pm_scene_intersect(rc->scene, o, d, INFINITY, &h)) break;
        if (!h.mat) continue;
        raw_photon sp = *lit;
        sp.pos[0] = h.p.x;
        sp.pos[1] = h.p.y;
        sp.pos[2] = h.p.z;
        sp.n = f3_dot(d, h.ns) < 0.0f ? h.ns : f3_neg(h.ns);
        sp.flags = PM_PHOTON_SHADOW;
        if (pm_raw_push(&b->shadow, &sp)) return -1;
    }
    return 0;
}
