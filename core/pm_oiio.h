/* pm_oiio.h — the C API of core/io/oiio_shim.cpp: the only C++ in the project. */
#ifndef PM_OIIO_H
#define PM_OIIO_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Write 8-bit RGB pixels (row 0 top). Returns 0 on success, else writes a message. */
int pm_oiio_write_rgb8(const char *path, int w, int h, const unsigned char *px, char *msg, size_t msglen);
/* Read an image as float RGB (channels 0-2, grey replicated); linear for float formats,
 * sRGB-decoded for 8/16-bit ones. *px is malloc'ed. */
int pm_oiio_read_rgbf(const char *path, int *w, int *h, float **px, char *msg, size_t msglen);
/* Encode 8-bit RGB as PNG in memory. */
int pm_oiio_encode_png(int w, int h, const unsigned char *px, unsigned char **buf, size_t *len, char *msg, size_t msglen);

#ifdef __cplusplus
}
#endif

#endif
