/* scene.c — building the render scene from its description (Embree device and scene, shapes,
 * materials, lights and their power distribution) and the ray queries every integrator uses.
 * Ray origins are offset along the geometric normal by an amount relative to the scene's size
 * and the hit point's magnitude, so the same scene at any scale or translation renders alike. */
#include <float.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "scene_internal.h"
#include "shapes/shapes.h"

/* Relative ray offset: 2^-20 of the coordinate magnitude (8-16 ulps of a float; hit points are
 * accurate to a few ulps: triangles by barycentric interpolation, analytic shapes re-projected). */
#define PM_EPS_REL (1.0f / 1048576.0f)

static void embree_error(void *user, enum RTCError code, const char *str) { (void)user; (void)code; (void)str; }

/* A light that is a shape (ops->shape): its geometry, with the black back (material -1). */
static pm_status add_light_shape(pm_scene *s, pm_light *l, int li, pm_error *err)
{
    pm_shape *sh = &s->shapes[s->nshapes];
    pm_shape_desc d;
    memset(&d, 0, sizeof d);
    d.material = -1;
    d.light = li;
    l->ops->shape(&l->prm, &d);
    int r = pm_shape_from_desc(sh, &d);
    if (r < 0) return pm_error_set(err, PM_ERR_NOMEM, "lights", "out of memory building light geometry");
    if (sh->type == PM_SHAPE_QUAD && sh->ntris == 0) {
        pm_shape_release(sh);
        return pm_error_set(err, PM_ERR_INVALID, "lights", "light %d has zero area", li);
    }
    l->shape = s->nshapes++;
    l->area = sh->area;
    return PM_OK;
}

static unsigned attach_triangles(pm_scene *s, pm_shape *sh)
{
    RTCGeometry g = rtcNewGeometry(s->device, RTC_GEOMETRY_TYPE_TRIANGLE);
    rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, sh->p, 0, sizeof(float3), sh->nverts);
    rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, sh->idx, 0, 3 * sizeof(uint32_t), sh->ntris);
    rtcCommitGeometry(g);
    unsigned id = rtcAttachGeometry(s->rtc, g);
    rtcReleaseGeometry(g);
    return id;
}

/* Textures: copy the description's table and point every material at it; a texture index
 * outside the table (a description built by hand) is an error, not a crash. */
static pm_status pm_scene_build_textures(pm_scene *s, const pm_scene_desc *d, pm_error *err)
{
    if (pm_texture_table_copy(&s->textures, &d->textures) != 0)
        return pm_error_set(err, PM_ERR_NOMEM, "", "out of memory copying textures");
    for (int i = 0; i < s->nmaterials; i++) {
        pm_material *m = &s->materials[i];
        m->textures = &s->textures;
        for (const pm_param *p = m->type ? m->type->params : NULL; p && p->name; p++) {
            if (p->kind != PM_P_RGB_TEX) continue;
            const pm_rgb_tex *c = (const pm_rgb_tex *)(m->params + p->offset);
            if (c->tex >= s->textures.n)
                return pm_error_set(err, PM_ERR_INVALID, "materials", "material %s: %s names texture %d of %d", m->name,
                                    p->name, c->tex, s->textures.n);
        }
    }
    return PM_OK;
}

pm_status pm_scene_build(const pm_scene_desc *d, pm_scene **out, pm_error *err)
{
    *out = NULL;
    pm_status st = PM_OK;
    pm_scene *s = calloc(1, sizeof *s);
    if (!s) return pm_error_set(err, PM_ERR_NOMEM, "", "out of memory");
    s->camera = d->camera;
    s->width = d->width;
    s->height = d->height;
    s->eps_rel = PM_EPS_REL;
    s->env_light = -1;

    s->materials = calloc((size_t)(d->nmaterials > 0 ? d->nmaterials : 1), sizeof(pm_material));
    s->shapes = calloc((size_t)(d->nshapes + d->nlights + 1), sizeof(pm_shape));
    /* Room for the described lights plus one emissive light per shape. */
    s->lights = calloc((size_t)(d->nlights + d->nshapes + 1), sizeof(pm_light));
    if (!s->materials || !s->shapes || !s->lights) {
        st = pm_error_set(err, PM_ERR_NOMEM, "", "out of memory");
        goto fail;
    }
    if (d->nmaterials > 0) memcpy(s->materials, d->materials, sizeof(pm_material) * (size_t)d->nmaterials);
    s->nmaterials = d->nmaterials;
    if ((st = pm_scene_build_textures(s, d, err)) != PM_OK) goto fail;

    s->device = rtcNewDevice("verbose=0");
    if (!s->device) {
        st = pm_error_set(err, PM_ERR_INTERNAL, "", "Embree device creation failed");
        goto fail;
    }
    rtcSetDeviceErrorFunction(s->device, embree_error, NULL);
    s->rtc = rtcNewScene(s->device);
    rtcSetSceneBuildQuality(s->rtc, RTC_BUILD_QUALITY_HIGH);

    for (int i = 0; i < d->nshapes; i++) {
        pm_shape *sh = &s->shapes[s->nshapes];
        char field[64];
        snprintf(field, sizeof field, "shapes[%d]", i);
        int r = pm_shape_from_desc(sh, &d->shapes[i]);
        if (r < 0) {
            st = pm_error_set(err, PM_ERR_INVALID, field, "shape could not be built (invalid mesh indices or out of memory)");
            pm_shape_release(sh);
            goto fail;
        }
        s->skipped += r;
        bool tri = sh->type != PM_SHAPE_SPHERE && sh->type != PM_SHAPE_DISK && sh->type != PM_SHAPE_CYLINDER &&
                   sh->type != PM_SHAPE_CSG;
        if (tri && sh->ntris == 0) { /* all degenerate: skipped and counted */
            pm_shape_release(sh);
            s->skipped++;
            continue;
        }
        s->nshapes++;
    }
    for (int i = 0; i < d->nlights; i++) {
        pm_light *l = &s->lights[i];
        l->type = d->lights[i].type;
        memcpy(l->prm, d->lights[i].prm, sizeof l->prm);
        l->image = d->lights[i].image;
        l->shape = -1;
        l->ops = pm_light_ops_of(l->type);
        if (!l->ops) {
            char field[64];
            snprintf(field, sizeof field, "lights[%d].type", i);
            st = pm_error_set(err, PM_ERR_INVALID, field, "light type not supported by this build");
            goto fail;
        }
        if (l->ops->infinite) {
            char field[64];
            snprintf(field, sizeof field, "lights[%d].type", i);
            if (s->env_light >= 0) {
                st = pm_error_set(err, PM_ERR_INVALID, field, "%s: only one environment light per scene", field);
                goto fail;
            }
            s->env_light = i;
        }
        if (l->ops->shape && (st = add_light_shape(s, l, i, err)) != PM_OK) goto fail;
        s->nlights++;
    }

    /* Bounds over the geometry (analytic bounds in double, triangles from vertices). */
    double lo[3] = {DBL_MAX, DBL_MAX, DBL_MAX}, hi[3] = {-DBL_MAX, -DBL_MAX, -DBL_MAX};
    for (int i = 0; i < s->nshapes; i++) {
        pm_shape *sh = &s->shapes[i];
        if (sh->p) {
            for (uint32_t v = 0; v < sh->nverts; v++) {
                float c[3] = {sh->p[v].x, sh->p[v].y, sh->p[v].z};
                for (int k = 0; k < 3; k++) {
                    lo[k] = fmin(lo[k], c[k]);
                    hi[k] = fmax(hi[k], c[k]);
                }
            }
        } else {
            double a[3], b[3];
            pm_shape_bounds(sh, a, b);
            for (int k = 0; k < 3; k++) {
                lo[k] = fmin(lo[k], a[k]);
                hi[k] = fmax(hi[k], b[k]);
            }
        }
    }
    /* The geometry's own bounding sphere (directional discs, projection maps). */
    s->has_geometry = lo[0] <= hi[0];
    if (s->has_geometry) {
        float3 glo = f3((float)lo[0], (float)lo[1], (float)lo[2]), ghi = f3((float)hi[0], (float)hi[1], (float)hi[2]);
        s->geo_center = f3_scale(f3_add(glo, ghi), 0.5f);
        s->geo_radius = 0.5f * f3_len(f3_sub(ghi, glo));
    }
    for (int i = 0; i < s->nlights; i++) { /* point and spot lights count too (open scenes) */
        float3 p;
        if (s->lights[i].ops->bounds_point && s->lights[i].ops->bounds_point(s->lights[i].prm, &p)) {
            float c[3] = {p.x, p.y, p.z};
            for (int k = 0; k < 3; k++) {
                lo[k] = fmin(lo[k], c[k]);
                hi[k] = fmax(hi[k], c[k]);
            }
        }
    }
    if (lo[0] > hi[0]) {
        for (int k = 0; k < 3; k++) lo[k] = hi[k] = 0.0;
    }
    s->lo = f3((float)lo[0], (float)lo[1], (float)lo[2]);
    s->hi = f3((float)hi[0], (float)hi[1], (float)hi[2]);
    s->center = f3_scale(f3_add(s->lo, s->hi), 0.5f);
    s->radius = 0.5f * f3_len(f3_sub(s->hi, s->lo));
    if (!(s->radius > 0.0f)) s->radius = 1.0f;
    s->extent = s->radius;

    /* Shapes whose material emits become lights (sampled by area; the shape keeps its
     * material). CSG solids only emit where rays hit them: they have no area sampling. */
    for (int i = 0; i < s->nshapes; i++) {
        pm_shape *sh = &s->shapes[i];
        if (sh->material < 0 || sh->light >= 0 || sh->type == PM_SHAPE_CSG) continue;
        rgb em = s->materials[sh->material].emission;
        if (f3_is_zero(em) || !(sh->area > 0.0f)) continue;
        if (pm_emissive_light_init(&s->lights[s->nlights], s, i, em) != 0) {
            st = pm_error_set(err, PM_ERR_NOMEM, "", "out of memory building emissive lights");
            goto fail;
        }
        sh->light = s->nlights++;
    }

    for (int i = 0; i < s->nshapes; i++) {
        pm_shape *sh = &s->shapes[i];
        unsigned id = sh->p ? attach_triangles(s, sh) : pm_shape_attach_analytic(s->device, s->rtc, sh);
        if (id != (unsigned)i) {
            st = pm_error_set(err, PM_ERR_INTERNAL, "", "Embree geometry ids out of order");
            goto fail;
        }
    }
    rtcCommitScene(s->rtc);
    if (rtcGetDeviceError(s->device) != RTC_ERROR_NONE) {
        st = pm_error_set(err, PM_ERR_INTERNAL, "", "Embree failed to build the scene");
        goto fail;
    }
    /* Lights with data of their own (environment maps), now that the scene is complete. */
    for (int i = 0; i < s->nlights; i++)
        if (s->lights[i].ops->prepare && (st = s->lights[i].ops->prepare(&s->lights[i], s, i, err)) != PM_OK) goto fail;

    /* Light powers and the distribution used to pick lights (photons and next-event). */
    s->light_pmf = calloc((size_t)(s->nlights > 0 ? s->nlights : 1), sizeof(float));
    if (!s->light_pmf) {
        st = pm_error_set(err, PM_ERR_NOMEM, "", "out of memory");
        goto fail;
    }
    float *w = calloc((size_t)(s->nlights > 0 ? s->nlights : 1), sizeof(float));
    if (!w) {
        st = pm_error_set(err, PM_ERR_NOMEM, "", "out of memory");
        goto fail;
    }
    for (int i = 0; i < s->nlights; i++) {
        s->lights[i].power = s->lights[i].ops->power(&s->lights[i], s);
        w[i] = f3_avg(s->lights[i].power);
    }
    if (s->nlights > 0 && pm_distrib1d_init(&s->light_distrib, w, s->nlights) == 0) {
        for (int i = 0; i < s->nlights; i++) s->light_pmf[i] = s->light_distrib.pmf[i];
    }
    free(w);
    *out = s;
    return PM_OK;
fail:
    pm_scene_free(s);
    return st;
}

void pm_scene_free(pm_scene *s)
{
    if (!s) return;
    if (s->rtc) rtcReleaseScene(s->rtc);
    if (s->device) rtcReleaseDevice(s->device);
    for (int i = 0; i < s->nshapes; i++) pm_shape_release(&s->shapes[i]);
    free(s->shapes);
    free(s->materials);
    pm_texture_table_free(&s->textures);
    for (int i = 0; s->lights && i < s->nlights; i++) {
        pm_distrib1d_free(&s->lights[i].tris);
        if (s->lights[i].ops && s->lights[i].ops->release) s->lights[i].ops->release(&s->lights[i]);
    }
    free(s->lights);
    free(s->light_pmf);
    pm_distrib1d_free(&s->light_distrib);
    free(s);
}

float pm_scene_eps(const pm_scene *s, float3 p)
{
    float m = fmaxf(f3_maxc(f3_abs(p)), s->extent);
    return m * s->eps_rel;
}

static void fill_hit(const pm_scene *s, const struct RTCRayHit *rh, float3 o, float3 d, pm_hit *hit)
{
    const pm_shape *sh = &s->shapes[rh->hit.geomID];
    hit->t = rh->ray.tfar;
    hit->shape = (int)rh->hit.geomID;
    hit->prim = (int)rh->hit.primID;
    hit->mat = sh->material >= 0 ? &s->materials[sh->material] : NULL;
    hit->light = sh->light;
    hit->uv = (pm_float2){0.0f, 0.0f};
    if (sh->p) {
        const uint32_t *ix = sh->idx + 3 * (size_t)rh->hit.primID;
        float u = rh->hit.u, v = rh->hit.v, w = 1.0f - u - v;
        float3 a = sh->p[ix[0]], b = sh->p[ix[1]], c = sh->p[ix[2]];
        /* Barycentric interpolation is more accurate than o + t·d. */
        hit->p = f3_add(f3_add(f3_scale(a, w), f3_scale(b, u)), f3_scale(c, v));
        hit->ng = f3_norm(f3_cross(f3_sub(b, a), f3_sub(c, a)));
        hit->ns = hit->ng;
        if (sh->n) {
            float3 n = f3_norm(f3_add(f3_add(f3_scale(sh->n[ix[0]], w), f3_scale(sh->n[ix[1]], u)), f3_scale(sh->n[ix[2]], v)));
            if (f3_is_finite(n) && f3_len2(n) > 0.5f) {
                hit->ns = n;
                if (f3_dot(hit->ns, hit->ng) < 0.0f) hit->ng = f3_neg(hit->ng);
            }
        }
        if (sh->uv) {
            pm_float2 ua = sh->uv[ix[0]], ub = sh->uv[ix[1]], uc = sh->uv[ix[2]];
            hit->uv.u = w * ua.u + u * ub.u + v * uc.u;
            hit->uv.v = w * ua.v + u * ub.v + v * uc.v;
        }
    } else {
        float3 n = f3_norm(f3(rh->hit.Ng_x, rh->hit.Ng_y, rh->hit.Ng_z));
        float3 p = f3_madd(o, d, hit->t);
        if (sh->type == PM_SHAPE_SPHERE) {
            /* Re-project onto the sphere to remove the error of o + t·d. */
            p = f3((float)(sh->center[0] + sh->radius * n.x), (float)(sh->center[1] + sh->radius * n.y),
                   (float)(sh->center[2] + sh->radius * n.z));
            hit->uv.u = 0.5f + atan2f(n.z, n.x) * PM_INV_2PI;
            hit->uv.v = acosf(pm_clampf(n.y, -1.0f, 1.0f)) * PM_INV_PI;
        } else if (sh->type == PM_SHAPE_CSG) {
            /* CSG boundaries of any primitive: o + t·d in double precision. */
            double tt = rh->ray.tfar;
            p = f3((float)(o.x + tt * (double)d.x), (float)(o.y + tt * (double)d.y), (float)(o.z + tt * (double)d.z));
        } else {
            /* Disks and cylinders: o + t·d in double, projected back onto the surface. */
            double q[3], c[3] = {sh->center[0], sh->center[1], sh->center[2]};
            const double *ax = sh->axis;
            if (sh->type == PM_SHAPE_CYLINDER && rh->hit.primID == 2)
                for (int k = 0; k < 3; k++) c[k] += ax[k] * sh->height;
            double od[3] = {o.x, o.y, o.z}, dd[3] = {d.x, d.y, d.z}, tt = rh->ray.tfar;
            for (int k = 0; k < 3; k++) q[k] = od[k] + tt * dd[k] - c[k];
            double h = q[0] * ax[0] + q[1] * ax[1] + q[2] * ax[2];
            if (sh->type == PM_SHAPE_DISK || rh->hit.primID > 0) {
                for (int k = 0; k < 3; k++) q[k] -= h * ax[k];
            } else {
                double rad[3], l = 0.0;
                for (int k = 0; k < 3; k++) { rad[k] = q[k] - h * ax[k]; l += rad[k] * rad[k]; }
                l = sqrt(l);
                if (l > 0.0) for (int k = 0; k < 3; k++) q[k] = h * ax[k] + rad[k] * (sh->radius / l);
            }
            p = f3((float)(c[0] + q[0]), (float)(c[1] + q[1]), (float)(c[2] + q[2]));
        }
        hit->p = p;
        hit->ng = n;
        hit->ns = n;
    }
}

bool pm_scene_intersect(const pm_scene *s, float3 o, float3 d, float tmax, pm_hit *hit)
{
    struct RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    struct RTCRayHit rh;
    rh.ray.org_x = o.x; rh.ray.org_y = o.y; rh.ray.org_z = o.z;
    rh.ray.dir_x = d.x; rh.ray.dir_y = d.y; rh.ray.dir_z = d.z;
    rh.ray.tnear = 0.0f;
    rh.ray.tfar = tmax;
    rh.ray.time = 0.0f;
    rh.ray.mask = 0xffffffffu;
    rh.ray.id = 0;
    rh.ray.flags = 0;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(s->rtc, &ctx, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return false;
    fill_hit(s, &rh, o, d, hit);
    return true;
}

bool pm_scene_occluded(const pm_scene *s, float3 o, float3 d, float tmax)
{
    struct RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    struct RTCRay r;
    r.org_x = o.x; r.org_y = o.y; r.org_z = o.z;
    r.dir_x = d.x; r.dir_y = d.y; r.dir_z = d.z;
    r.tnear = 0.0f;
    r.tfar = tmax;
    r.time = 0.0f;
    r.mask = 0xffffffffu;
    r.id = 0;
    r.flags = 0;
    rtcOccluded1(s->rtc, &ctx, &r);
    return r.tfar < 0.0f;
}

float3 pm_scene_spawn(const pm_scene *s, const pm_hit *hit, float3 dir)
{
    float eps = pm_scene_eps(s, hit->p);
    return f3_madd(hit->p, hit->ng, f3_dot(dir, hit->ng) >= 0.0f ? eps : -eps);
}

bool pm_scene_visible(const pm_scene *s, const pm_hit *hit, float3 target, bool target_on_surface)
{
    float3 dir0 = f3_sub(target, hit->p);
    float3 o = pm_scene_spawn(s, hit, dir0);
    float3 d = f3_sub(target, o);
    float dist = f3_len(d);
    if (!(dist > 0.0f)) return true;
    d = f3_scale(d, 1.0f / dist);
    float tmax = dist * (1.0f - 1e-4f);
    if (target_on_surface) tmax -= 2.0f * pm_scene_eps(s, target);
    if (tmax <= 0.0f) return true;
    return !pm_scene_occluded(s, o, d, tmax);
}

void pm_scene_bounds(const pm_scene *s, float3 *lo, float3 *hi)
{
    *lo = s->lo;
    *hi = s->hi;
}
float pm_scene_radius(const pm_scene *s) { return s->radius; }
float3 pm_scene_center(const pm_scene *s) { return s->center; }
int pm_scene_nshapes(const pm_scene *s) { return s->nshapes; }
int pm_scene_nmaterials(const pm_scene *s) { return s->nmaterials; }
const pm_material *pm_scene_material(const pm_scene *s, int i) { return &s->materials[i]; }
const pm_camera_desc *pm_scene_camera(const pm_scene *s) { return &s->camera; }
void pm_scene_image_size(const pm_scene *s, int *w, int *h)
{
    *w = s->width;
    *h = s->height;
}
int pm_scene_skipped_primitives(const pm_scene *s) { return s->skipped; }
int pm_scene_shape_material(const pm_scene *s, int i) { return s->shapes[i].material; }
float pm_scene_surface_area(const pm_scene *s)
{
    double a = 0.0;
    for (int i = 0; i < s->nshapes; i++)
        if (s->shapes[i].material >= 0) a += s->shapes[i].area;
    return (float)a;
}

/* ---- lights as seen through the scene ---- */

int pm_scene_nlights(const pm_scene *s) { return s->nlights; }
const pm_light *pm_scene_light(const pm_scene *s, int i) { return &s->lights[i]; }
int pm_scene_sample_light(const pm_scene *s, float u, float *pmf)
{
    if (s->light_distrib.n == 0) {
        *pmf = 0.0f;
        return -1;
    }
    return pm_distrib1d_sample(&s->light_distrib, u, pmf, NULL);
}
float pm_scene_light_pmf(const pm_scene *s, int i) { return s->light_pmf[i]; }
rgb pm_scene_total_power(const pm_scene *s)
{
    rgb t = f3s(0.0f);
    for (int i = 0; i < s->nlights; i++) t = f3_add(t, s->lights[i].power);
    return t;
}
