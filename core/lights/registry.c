/* registry.c — the light types of lights.def: the operations by type (for the scene build)
 * and the describable ones as pm_light_kinds (for proto's parsing, validation, hashing and
 * docs), both read from each type's pm_light_ops; and light descriptions built in C through
 * the type's table (pm_light_desc_init, pm_light_set), for tests and tools. */
#include <pthread.h>
#include <string.h>

#include "../scene_internal.h"

#define PM_LIGHT_TYPE(name, ops) extern const pm_light_ops ops;
#include "lights.def"
#undef PM_LIGHT_TYPE

static const pm_light_ops *const all[PM_LIGHT_TYPE_COUNT] = {
#define PM_LIGHT_TYPE(name, ops) [PM_LIGHT_##name] = &ops,
#include "lights.def"
#undef PM_LIGHT_TYPE
};

const pm_light_ops *pm_light_ops_of(pm_light_type t)
{
    return (unsigned)t < PM_LIGHT_TYPE_COUNT ? all[t] : NULL;
}

/* The described ones (with a name), in lights.def order; filled on first use. */
static pm_light_kind kinds[PM_LIGHT_TYPE_COUNT + 1];
static pthread_once_t kinds_once = PTHREAD_ONCE_INIT;
static void fill_kinds(void)
{
    int n = 0;
    for (int t = 0; t < PM_LIGHT_TYPE_COUNT; t++)
        if (all[t]->name)
            kinds[n++] = (pm_light_kind){.name = all[t]->name, .type = (pm_light_type)t, .params = all[t]->params,
                                         .params_size = all[t]->params_size, .doc = all[t]->doc,
                                         .infinite = all[t]->infinite, .check = all[t]->check};
}

const pm_light_kind *pm_light_kinds(void)
{
    pthread_once(&kinds_once, fill_kinds);
    return kinds;
}

bool pm_light_desc_shape(const pm_light_desc *l, pm_shape_desc *out)
{
    const pm_light_ops *ops = pm_light_ops_of(l->type);
    if (!ops || !ops->shape) return false;
    memset(out, 0, sizeof *out);
    out->material = -1;
    out->light = -1;
    ops->shape(l->prm, out);
    return true;
}

const pm_light_kind *pm_light_kind_find(const char *name)
{
    for (const pm_light_kind *k = pm_light_kinds(); k->name; k++)
        if (strcmp(k->name, name) == 0) return k;
    return NULL;
}

bool pm_light_desc_init(pm_light_desc *l, const char *type)
{
    memset(l, 0, sizeof *l);
    l->shape = -1;
    const pm_light_kind *k = pm_light_kind_find(type);
    if (!k) return false;
    l->type = k->type;
    pm_params_set_defaults(k->params, l->prm);
    return true;
}

static const pm_param *table_of(pm_light_type t)
{
    const pm_light_ops *ops = pm_light_ops_of(t);
    return ops ? ops->params : NULL;
}

int pm_light_set(pm_light_desc *l, const char *name, const float *v, int n)
{
    const pm_param *t = table_of(l->type);
    return t ? pm_params_set(t, l->prm, name, v, n) : -1;
}

int pm_light_get(const pm_light_desc *l, const char *name, float *v, int n)
{
    const pm_param *t = table_of(l->type);
    return t ? pm_params_get(t, l->prm, name, v, n) : -1;
}
