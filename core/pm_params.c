/* pm_params.c — defaults, lookup and set/get by name over parameter tables. */
#include "pm_params.h"

#include <math.h>
#include <stdint.h>
#include <string.h>

void pm_params_set_defaults(const pm_param *t, void *dst)
{
    unsigned char *base = dst;
    for (; t->name; t++) {
        void *p = base + t->offset;
        switch (t->kind) {
        case PM_P_FLOAT: *(float *)p = (float)t->def[0]; break;
        case PM_P_INT:
        case PM_P_BOOL:
        case PM_P_ENUM: *(int *)p = (int)t->def[0]; break;
        case PM_P_U64: *(uint64_t *)p = (uint64_t)t->def[0]; break;
        case PM_P_RGB:
        case PM_P_VEC3:
        case PM_P_DIR3:
            for (int i = 0; i < 3; i++) ((float *)p)[i] = (float)t->def[i];
            break;
        case PM_P_STRING: ((char *)p)[0] = '\0'; break;
        case PM_P_RGB_TEX: {
            pm_rgb_tex *c = p;
            for (int i = 0; i < 3; i++) c->value[i] = (float)t->def[i];
            c->tex = -1;
            break;
        }
        }
    }
}

const pm_param *pm_params_find(const pm_param *t, const char *name)
{
    for (; t->name; t++)
        if (strcmp(t->name, name) == 0) return t;
    return NULL;
}

/* Where a parameter's floats are stored (RGB_TEX: its constant), or NULL for the kinds that
 * are not three floats. */
static float *vec3_of(const pm_param *p, unsigned char *at)
{
    switch (p->kind) {
    case PM_P_RGB:
    case PM_P_VEC3:
    case PM_P_DIR3: return (float *)(void *)at;
    case PM_P_RGB_TEX: return ((pm_rgb_tex *)(void *)at)->value;
    default: return NULL;
    }
}

int pm_params_set(const pm_param *table, void *dst, const char *name, const float *v, int n)
{
    const pm_param *p = pm_params_find(table, name);
    if (!p) return -1;
    unsigned char *at = (unsigned char *)dst + p->offset;
    float *f = vec3_of(p, at);
    if (f) {
        if (n != 3) return -1;
        double d[3] = {v[0], v[1], v[2]}, len = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        if (p->kind == PM_P_DIR3 && !(len > 0.0)) return -1;
        for (int i = 0; i < 3; i++) f[i] = (float)(p->kind == PM_P_DIR3 ? d[i] / len : d[i]); /* as parsing stores it */
        return 0;
    }
    if (n != 1) return -1;
    switch (p->kind) {
    case PM_P_FLOAT: memcpy(at, v, sizeof(float)); return 0;
    case PM_P_INT:
    case PM_P_BOOL:
    case PM_P_ENUM: {
        int i = (int)v[0];
        memcpy(at, &i, sizeof i);
        return 0;
    }
    default: return -1;
    }
}

int pm_params_get(const pm_param *table, const void *src, const char *name, float *v, int n)
{
    const pm_param *p = pm_params_find(table, name);
    if (!p) return -1;
    unsigned char *at = (unsigned char *)src + p->offset; /* only read */
    const float *f = vec3_of(p, at);
    if (f) {
        if (n != 3) return -1;
        memcpy(v, f, 3 * sizeof(float));
        return 0;
    }
    if (n != 1) return -1;
    switch (p->kind) {
    case PM_P_FLOAT: memcpy(v, at, sizeof(float)); return 0;
    case PM_P_INT:
    case PM_P_BOOL:
    case PM_P_ENUM: {
        int i;
        memcpy(&i, at, sizeof i);
        v[0] = (float)i;
        return 0;
    }
    default: return -1;
    }
}
