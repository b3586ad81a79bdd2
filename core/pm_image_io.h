/* pm_image_io.h — image files. EXR through the OpenEXR Core C API (float RGB: the beauty layer
 * as R,G,B and every other film layer as NAME.R/G/B, the film's metadata as string attributes,
 * data window = the film's region, display window = the full image). PNG and other 8-bit
 * formats through OpenImageIO (core/io/oiio_shim.cpp, a C API over the C++ library), sRGB
 * encoded with an exposure in stops. Writes are atomic: a temporary file then rename(). */
#ifndef PM_IMAGE_IO_H
#define PM_IMAGE_IO_H

#include <stddef.h>

#include "pm_error.h"
#include "pm_film.h"

/* Write all layers of the film; half_float selects 16-bit storage. */
pm_status pm_exr_write(const char *path, const pm_film *f, int half_float, pm_error *err);
/* Read an EXR (any channel layout: "R,G,B" becomes layer "beauty", "X.R,X.G,X.B" layer "X";
 * a lone "Y" channel is replicated). Initialises the film (free with pm_film_free). */
pm_status pm_exr_read(const char *path, pm_film *f, pm_error *err);
/* Write one layer as 8-bit sRGB PNG (or JPEG etc. by extension) with exposure (stops). The
 * region is written at its own size. */
pm_status pm_png_write(const char *path, const pm_film *f, int layer, float exposure, pm_error *err);
/* Encode one layer as PNG into memory (malloc'ed *buf, free with free()). */
pm_status pm_png_encode(const pm_film *f, int layer, float exposure, unsigned char **buf, size_t *len, pm_error *err);
/* Read any image: EXR by pm_exr_read, anything else through OpenImageIO (8-bit data is
 * sRGB-decoded to linear). One layer "beauty". */
pm_status pm_image_read(const char *path, pm_film *f, pm_error *err);

#endif
