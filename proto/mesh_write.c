/* mesh_write.c — writing triangle meshes as binary little-endian PLY files (positions, optional
 * normals and texture coordinates, triangle index lists), the format importers hand to the
 * assimp loader of core/mesh_load.c. */
#include <errno.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "pbrt_internal.h"

void pm_tri_mesh_free(pm_tri_mesh *m)
{
    if (!m) return;
    free(m->p);
    free(m->n);
    free(m->uv);
    free(m->idx);
    memset(m, 0, sizeof *m);
}

static void put_f32(unsigned char *b, double v)
{
    float f = (float)v;
    uint32_t u;
    memcpy(&u, &f, 4);
    for (int i = 0; i < 4; i++) b[i] = (unsigned char)(u >> (8 * i));
}

static void put_u32(unsigned char *b, uint32_t u)
{
    for (int i = 0; i < 4; i++) b[i] = (unsigned char)(u >> (8 * i));
}

pm_status pm_write_ply(const char *path, const pm_tri_mesh *m, pm_error *err)
{
    FILE *f = fopen(path, "wb");
    if (!f) return pm_error_set(err, PM_ERR_IO, "", "cannot write \"%s\": %s", path, strerror(errno));
    fprintf(f, "ply\nformat binary_little_endian 1.0\ncomment written by photond's importer\n");
    fprintf(f, "element vertex %zu\nproperty float x\nproperty float y\nproperty float z\n", m->nverts);
    if (m->n) fprintf(f, "property float nx\nproperty float ny\nproperty float nz\n");
    if (m->uv) fprintf(f, "property float u\nproperty float v\n");
    fprintf(f, "element face %zu\nproperty list uchar uint vertex_indices\nend_header\n", m->ntris);
    unsigned char buf[32];
    for (size_t i = 0; i < m->nverts; i++) {
        size_t k = 0;
        for (int c = 0; c < 3; c++, k += 4) put_f32(buf + k, m->p[3 * i + c]);
        if (m->n)
            for (int c = 0; c < 3; c++, k += 4) put_f32(buf + k, m->n[3 * i + c]);
        if (m->uv)
            for (int c = 0; c < 2; c++, k += 4) put_f32(buf + k, m->uv[2 * i + c]);
        fwrite(buf, 1, k, f);
    }
    for (size_t t = 0; t < m->ntris; t++) {
        buf[0] = 3;
        for (int c = 0; c < 3; c++) put_u32(buf + 1 + 4 * c, m->idx[3 * t + c]);
        fwrite(buf, 1, 13, f);
    }
    int bad = ferror(f);
    if (fclose(f) != 0 || bad) return pm_error_set(err, PM_ERR_IO, "", "cannot write \"%s\": %s", path, strerror(errno));
    return PM_OK;
}
