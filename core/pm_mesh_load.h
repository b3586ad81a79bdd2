/* pm_mesh_load.h — loading triangle meshes from files (OBJ, PLY, glTF, ... via assimp) into a
 * pm_mesh. Path safety (staying inside the scene directory) is the caller's job (proto/). */
#ifndef PM_MESH_LOAD_H
#define PM_MESH_LOAD_H

#include "pm_error.h"
#include "pm_scene.h"

/* Load every triangle of the file: all meshes merged, node transforms applied, identical
 * vertices joined, polygons triangulated. Normals are kept only if the file has them for every
 * mesh (else m->n is NULL: use geometric normals); UVs come from channel 0 if present. Checks
 * the file size (PM_MAX_MESH_BYTES) and triangle count (PM_MAX_MESH_TRIANGLES). On success
 * *out is owned by the caller (pm_mesh_free). Error messages do not repeat the path. */
pm_status pm_mesh_load(const char *path, pm_mesh **out, pm_error *err);

#endif
