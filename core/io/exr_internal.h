/* exr_internal.h — what core/io/exr.c (writing, the error capture) and exr_read.c share.
 * Private to core/io/. */
#ifndef PM_EXR_INTERNAL_H
#define PM_EXR_INTERNAL_H

#include <stddef.h>

#include <openexr.h>

#include "pm_image_io.h"

/* Attribute holding the film's layer order (EXR sorts channels by name, which would otherwise
 * reorder the layers on a round trip). Not part of the metadata the caller sees. */
#define PM_EXR_LAYER_ORDER_ATTR "photond:layers"
#define PM_EXR_META_PREFIX "photond:"

/* The last library message on this thread ("" if none since exr_init_ctx). */
extern _Thread_local char exr_last_msg[256];
void exr_capture_error(exr_const_context_t ctxt, exr_result_t code, const char *msg);
/* The detail of a failed call: the captured message, else the library's text for rv. */
const char *exr_detail(exr_result_t rv);
/* A context initializer with our error handler and size limits; clears the last message. */
void exr_init_ctx(exr_context_initializer_t *init);
/* Channel name of film layer l, component c ("R", or "direct.G"). */
void exr_channel_name(const pm_film *f, int l, int c, char *out, size_t n);

#endif
