/* pm_photon_shrunk.h — the shrunk-radius estimate of progressive photon mapping (Knaus & Zwicker
 * 2011) from one pass's photon map, within the region of surface around the query that what
 * stands on it leaves (pm_photon_region.h), so that a uniform density reads exact beside a wall
 * in every pass (issue 16: progressive photonmap's indirect light read dark on real scenes). */
#ifndef PM_PHOTON_SHRUNK_H
#define PM_PHOTON_SHRUNK_H

#include "pm_photon_map.h"
#include "pm_photon_region.h"

/* Reflected radiance at x (unit normal n on the viewer's side) from map: the k nearest photons
 * inside reg (NULL: the whole disc) within max_radius define the base radius r0 (the k-th only
 * defines it; fewer than k: r0 = max_radius); of those, the photons strictly within s r0
 * (s2 = s^2 in (0, 1]) are summed with f (the BSDF toward the viewer for a photon's world
 * direction) and their power, and divided by the area of reg within s r0 (pi s^2 r0^2 without
 * a region), A(s r0). For a uniform density rho over the region this is exact in expectation
 * for any s: given r0, the k - 1 nearer photons are uniform over the region within r0, so
 * (k - 1) A(s r0) / A(r0) of them fall within s r0 on average, and E[(k - 1) / A(r0)] = rho (the
 * area A(r) maps the photons to a 1-D Poisson process); with fewer than k the count within
 * s max_radius is Poisson with mean rho A(s max_radius). Without the region the disc's area
 * overstates A next to a wall and the estimate reads low there, in every pass (half, on the
 * wall's foot). envelope: PM_ENVELOPE_SPHERE or PM_ENVELOPE_DISC (its lens). */
/* OR'ed into the envelope (with PM_ENVELOPE_DISC): each photon that carries a normal counts
 * cos(n_p, n) (both quantised alike, so a flat surface counts 1), turning the disc's projected
 * area into the area of the surface over it. On a curved surface the photons over a projected
 * area A lie on a larger surface (A / cos), so a uniform surface density counted per projected
 * area reads bright by 1 / cos: on a sphere of radius R over a disc of radius 0.4 R, +4.4%. The
 * disc's lens used to hide that by dropping the rim photons of a surface curving away (dark);
 * with the region cut where the surface leaves the lens (pm_region_probe's support) only the
 * brightening was left (issue 16: progressive photonmap's indirect light on meshes). */
#define PM_SHRUNK_SURFACE_AREA 0x400
/* OR'ed into the envelope: keep the k-NN radius on the dark side of a hard light edge too (the
 * estimate before pm_photon_edge_radius2; for comparisons and tests). */
#define PM_SHRUNK_NO_EDGE 0x800

rgb pm_photon_estimate_shrunk(const pm_photon_map *map, float3 x, float3 n, int k, float max_radius, float s2,
                              int envelope, const pm_region *reg, pm_brdf_fn f, void *ctx, pm_knn_scratch *ks);

/* Refines the region for the radius the estimate will use (rho = s r0, after the lookup): may
 * only take area away (pm_region_cut_support); returns whether it did. */
typedef bool (*pm_region_cut_fn)(void *ctx, pm_region *reg, float rho);
/* pm_photon_estimate_shrunk with the region refined after the lookup: the k nearest photons
 * inside reg define r0, then cut(cut_ctx, reg, s r0) may shrink reg's sectors, and the photons
 * within s r0 inside the refined region are summed and divided by its area within s r0. Still
 * exact in expectation for a uniform density over the surface when what the cut removes holds
 * no surface: given r0 the k - 1 nearer photons are uniform over the surface in reg within r0,
 * so a sub-region of it within s r0 holds its area's share of them. */
rgb pm_photon_estimate_shrunk_cut(const pm_photon_map *map, float3 x, float3 n, int k, float max_radius, float s2,
                                  int envelope, pm_region *reg, pm_region_cut_fn cut, void *cut_ctx, pm_brdf_fn f,
                                  void *ctx, pm_knn_scratch *ks);

/* The squared base radius for a lookup at x (unit normal n) whose k nearest photons (in ks
 * after the query: heap[1..count], r2 the k-th's squared distance) lie, all but at most
 * PM_EDGE_STRAYS(count) of them, on one side of a line through x in the tangent plane (the dark
 * side of a hard light edge: the density drops between x and them; the strays are the dark
 * side's own light): the k-NN radius at x's mirror point, as deep on the photons' side (twice
 * how far along their bisector they begin: the (strays + 1)-th nearest along it), when that is
 * smaller than r2; otherwise r2. The k-NN radius on the dark side is larger than on the lit
 * side at the same distance from the edge (there the k nearest fill a segment of the disc,
 * here most of it), so the dark side gained more of the blur than the lit side lost: over a
 * half-lit plane the estimate's integral was bright by 0.24 r_k of width per unit of edge at
 * s^2 = 1, 0.13 at 0.5 (black dark side; 0.22 / 0.11 with 1/25 of the light there), and
 * 0.05 / 0.0 (0.07 / 0.01) with this radius (tests/unit/test_photon_edge.c). With the lit
 * side's radius at the same depth, what one side gains is what the other loses (a straight
 * edge). On the lit side the photons fill a half-disc or more around x, so nothing changes
 * there. ks keeps x's photons (the mirror point's query uses it and puts them back). */
/* Strays allowed on x's side: the dark side has light of its own (bench-real window: the room's
 * bounced light beside the sunlit patch, ~1/25 of its density). A uniform density puts k / 8 or
 * fewer of 16 on one side of some line through x in ~7% of the lookups; there the mirror point
 * is x's near neighbour and the radius barely moves (the test's uniform plane: +0.003 r_k at
 * s^2 = 1, within noise at 0.5). On the dim half-plane (1/25), 0, 1, 2, 3 strays of 16 (with the
 * nearest along the bisector as the edge) left 0.16, 0.12, 0.11, 0.11 r_k of the 0.22 at
 * s^2 = 1 and 0.066, 0.039, 0.031, 0.030 of the 0.11 at 0.5. */
#define PM_EDGE_STRAYS(k) ((k) / 8)
float pm_photon_edge_radius2(const pm_photon_map *map, float3 x, float3 n, int k, float max_radius, int envelope,
                             pm_knn_scratch *ks, float r2);

#endif
