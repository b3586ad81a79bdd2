/* pm_photon_region.h — the part of a lookup disc that lies on the query's own side of what
 * blocks the surface around it (issue 16: light leaking through walls). Owns the region type,
 * its photon test, the exact (filter-weighted) area it covers, and its construction from a
 * caller's ray probe. The photon map (pm_photon_map.h) gathers and divides by it.
 *
 * Why: the normal test cannot tell a photon on the corridor's floor from one on the room's
 * floor behind a 2-unit wall (same plane, same normal), and a radius of 10 units gathers both.
 * The region is the disc around x cut by PM_REGION_SECTORS rays cast in the tangent plane,
 * lifted a little off the surface: ray j leaves x at angle 2 pi j / M and hits something at
 * t_j; sector j (between rays j and j + 1) keeps radius
 *     R_j = cos(pi / M) min(t_j, t_{j+1}, r_max / cos(pi / M)),
 * which for a straight wall crossing the sector keeps the whole sector on x's side of it (the
 * wall is nearer than the nearer ray's hit by at most the factor cos(pi / M)). A photon counts
 * only inside its sector's radius, and the estimate divides by the area of the region within
 * the k-NN radius r,
 *     A_W = (2 pi / M) r^2 sum_j F(min(R_j / r, 1)),   F(u) = int_0^u W(s) s ds,
 * which is pi c_W r^2 when no ray hits (the plain estimate, unchanged), so a uniform density
 * stays exact for any region. What the region leaves out is not counted on either side. */
#ifndef PM_PHOTON_REGION_H
#define PM_PHOTON_REGION_H

#include <math.h>
#include <stdbool.h>

#include "pm_math.h"

#define PM_REGION_SECTORS 16

typedef struct {
    float3 s, t;                   /* the tangent plane's axes; in-plane angle measured from s */
    float r2[PM_REGION_SECTORS];   /* squared radius of each sector */
    float rmax;                    /* the lookup radius the rays were cast for */
    int bounded;                   /* how many sectors are cut short of rmax */
    /* pm_region_probe's: the tangent rays' hit distances and their lift off the surface (for
     * pm_region_cut_support after the lookup) */
    float hit[PM_REGION_SECTORS];
    float lift;
} pm_region;

static inline int pm_region_sector(float a, float b)
{
    float ang = atan2f(b, a);
    if (ang < 0.0f) ang += 2.0f * (float)M_PI;
    int j = (int)(ang * (float)(PM_REGION_SECTORS / (2.0 * M_PI)));
    return j < 0 ? 0 : j >= PM_REGION_SECTORS ? PM_REGION_SECTORS - 1 : j;
}

/* d = photon - x: inside the region (in-plane distance below its sector's radius)? */
static inline bool pm_region_contains(const pm_region *g, float dx, float dy, float dz)
{
    float a = dx * g->s.x + dy * g->s.y + dz * g->s.z, b = dx * g->t.x + dy * g->t.y + dz * g->t.z;
    return a * a + b * b < g->r2[pm_region_sector(a, b)];
}

/* The unbounded region (every sector rmax) in the plane of n. */
void pm_region_disc(pm_region *g, float3 n, float rmax);
/* Sets sector radii from the rays' hit distances t[j] (INFINITY or >= rmax / cos(pi/M): no hit);
 * ray j's direction is cos(2 pi j / M) s + sin(2 pi j / M) t. */
void pm_region_from_hits(pm_region *g, const float *t);
/* Direction of ray j. */
float3 pm_region_ray(const pm_region *g, int j);
/* How far the rays must reach: rmax / cos(pi / M). */
float pm_region_ray_length(const pm_region *g);
/* A_W above for the k-NN radius^2 r2 and filter (PM_FILTER_*, cone_k as in the estimate). */
float pm_region_norm(const pm_region *g, float r2, int filter, float cone_k);
/* The unweighted area of the region within r (A_W for PM_FILTER_NONE). */
float pm_region_area(const pm_region *g, float r2);

/* A ray probe: distance to the first surface along o + t d, t in (0, tmax), or INFINITY; *ng
 * receives that surface's unit normal (either orientation). */
typedef float (*pm_probe_fn)(void *ctx, float3 o, float3 d, float tmax, float3 *ng);
/* The region around surface point x with (geometric) normal n for radius rmax:
 *  - one ray up along n decides the lift h (min(PM_REGION_LIFT rmax, half the clearance above
 *    x), at least 2 eps);
 *  - M tangent rays from x + h n cut each sector at what stands on the surface (walls);
 *  - and where the surface itself ends (a table's edge, a thin strip, a small sphere curving
 *    away, a box's edge): along each tangent ray j, rays down along -n from x + h n + rho m_j
 *    (m_j the ray's direction) down to PM_REGION_DEPTH rho below x look for a surface within
 *    45 degrees of n, where photons of this surface lie; 0.2 rho is the least depth of the
 *    estimate's lens at rho for any radius r >= rho (r (PM_DISC_SLACK + PM_DISC_CURVATURE
 *    estimate counts (the disc search's |h| < 0.2 r too); first just short of t_j, and if no
 *    surface is there, bisected PM_REGION_BISECT times down to the last rho that had one,
 *    which then stands for t_j in R_j above (so a straight edge, like a wall, never leaves
 *    area without surface inside a sector). The region is then the
 *    surface that exists around x, measured from the geometry, and the estimate divides by its
 *    area instead of a disc's (issue 16: boundary bias), without looking at where the photons
 *    are (an edge of the light, a shadow or a lit patch, is not an edge of the area). */
#define PM_REGION_LIFT 0.05f
#define PM_REGION_BISECT 4
#define PM_REGION_DEPTH 0.2f
/* support = false: the tangent rays only (walls), not where the surface ends. */
void pm_region_probe(pm_region *g, float3 x, float3 n, float rmax, float eps, bool support, pm_probe_fn probe, void *ctx);
/* The support cut of pm_region_probe (where the surface ends) after the fact, only as far as
 * radius rho, with PM_REGION_SUPPORT support probes (every PM_REGION_SECTORS /
 * PM_REGION_SUPPORT-th tangent ray) instead of one per tangent ray: g from pm_region_probe
 * without support (same x, n, probe). Support ray w (tangent ray j = 2 w) is tested at
 * e = min(its hit, rho / cos(pi / P)), P = PM_REGION_SUPPORT, and bisected PM_REGION_BISECT
 * times where no surface is there; if any is cut, the wedge between support rays w and w + 1
 * (2 pi / P wide: sectors 2 w and 2 w + 1) keeps at most cos(pi / P) min(e_w, e_(w+1)) (a
 * support ray found at rho / cos(pi / P) counts as no end). That is the sectors' wall rule with
 * P wedges: a straight edge crossing the wedge beyond both rays' e is nowhere in the wedge
 * nearer to x than cos(pi / P) min(e_w, e_(w+1)), so it still never leaves area without surface
 * within rho; the price of the wider wedges is area cut short of the edge (up to
 * 1 - cos(pi / 8) = 7.6% of the distance instead of 1.9%, only in wedges that end within rho),
 * which the estimate does not count on either side. First the even support rays alone are
 * tested at rho / cos(2 pi / P) (P / 2 wedges of 90 degrees, where no wall is nearer on them):
 * if all find surface there, a straight edge lies beyond rho everywhere and nothing is cut
 * (P / 2 probes, most lookups on a large surface); a ray that found it there keeps no end
 * within rho / cos(pi / P) either (x and a point beyond it on the surface: a straight edge
 * crosses the ray farther out), so only the others are then tested as above. At most P probes
 * plus PM_REGION_BISECT for each support ray that ends (issue 16: 16 probes a lookup cost
 * +15..+43% CPU a progressive pass). Returns whether a sector was cut. */
#define PM_REGION_SUPPORT 8
bool pm_region_cut_support(pm_region *g, float3 x, float3 n, float rho, pm_probe_fn probe, void *ctx);

#endif
