/* exr_internal.h — what core/io/exr.c (writing, the error capture) and exr_read.c share.
 * Private to core/io/. */
#ifndef PM_EXR_INTERNAL_H
#define PM_EXR_INTERNAL_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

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

/* Points a coding channel at component comp of film layer l (interleaved RGB floats), from
 * film row first_row on; returns the address. */
uint8_t *exr_film_channel(exr_coding_channel_info_t *ch, const pm_film *f, int l, int comp, int first_row);

/* One scanline chunk of part 0 (its info read or written already): the caller's coding of it.
 * Returns EXR_ERR_SUCCESS to go on; anything else stops the walk. */
typedef exr_result_t (*exr_chunk_fn)(exr_context_t ctxt, const exr_chunk_info_t *ci, bool first, void *ctx);
/* Walks the scanline chunks of part 0 that hold the file lines y0 .. y0 + height - 1, in
 * order, writing (write) or reading each chunk's info and handing it to fn. Returns the first
 * failure (EXR_ERR_INVALID_ARGUMENT for a file without scanline chunks). */
exr_result_t exr_walk_chunks(exr_context_t ctxt, bool write, int y0, int height, exr_chunk_fn fn, void *ctx);

#endif
