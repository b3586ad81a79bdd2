/* pm_film.h — the image being rendered: a float RGB buffer per layer ("beauty" is layer 0,
 * then the integrator's component layers such as "direct" or "caustic"). A film may cover only
 * a region of the full image (farm tiles): pixel (x, y) of the region is (x0 + x, y0 + y) of
 * the full image, so random streams keyed by full-image pixel index do not depend on the
 * region. Owns its buffers. */
#ifndef PM_FILM_H
#define PM_FILM_H

#include <stdint.h>

#include "pm_error.h"
#include "pm_limits.h"

enum { PM_MAX_LAYERS = 8, PM_LAYER_NAME_LEN = 32 };

typedef struct {
    int full_width, full_height;          /* display window */
    int x0, y0, width, height;            /* data window (region) */
    int nlayers;
    char layer_names[PM_MAX_LAYERS][PM_LAYER_NAME_LEN];
    float *layers[PM_MAX_LAYERS];         /* width * height * 3 floats each, row 0 = top */
    /* metadata written into output files: key/value strings */
    int nmeta;
    char meta_keys[32][64];
    char meta_values[32][PM_META_VALUE_BYTES]; /* room for the render's decisions (render_meta.c) */
} pm_film;

pm_status pm_film_init(pm_film *f, int full_w, int full_h, int x0, int y0, int w, int h,
                       const char *const *layer_names, int nlayers, pm_error *err);
void pm_film_free(pm_film *f);
/* Index of a layer by name, or -1. */
int pm_film_layer(const pm_film *f, const char *name);
void pm_film_set_meta(pm_film *f, const char *key, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
const char *pm_film_get_meta(const pm_film *f, const char *key);

/* Pixels of a film that another thread reads while it is rendered (the daemon's previews):
 * writers store with pm_film_store3, readers copy with pm_film_copy_layer_shared. Both are
 * relaxed atomic accesses (plain moves on x86-64 and AArch64), so the concurrent read is not a
 * data race in the C11 sense; a reader sees each float either old or new. */
static inline void pm_film_store3(float *dst, float r, float g, float b)
{
    __atomic_store(&dst[0], &r, __ATOMIC_RELAXED);
    __atomic_store(&dst[1], &g, __ATOMIC_RELAXED);
    __atomic_store(&dst[2], &b, __ATOMIC_RELAXED);
}
/* Copies layer `layer` of src (n = width*height*3 floats) into dst with relaxed loads. */
void pm_film_copy_layer_shared(const pm_film *src, int layer, float *dst);

#endif
