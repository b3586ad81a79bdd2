/* pm_params.c — defaults and lookup over parameter tables. */
#include "pm_params.h"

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
