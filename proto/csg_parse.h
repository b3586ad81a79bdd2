/* csg_parse.h — the CSG operand parser used by scene_parse.c (private to proto/). */
#ifndef PM_CSG_PARSE_H
#define PM_CSG_PARSE_H

#include "pm_proto.h"

/* Parse the operands "a" and "b" of the csg shape obj (at path, e.g. "shapes[4]") whose own
 * table (op, material, transform) is already applied to s->prm; builds s->csg (owned by s). */
pm_status pm_proto_parse_csg(const json_t *obj, const char *path, pm_shape_desc *s, pm_error *err);
/* Keys of a csg shape besides its table's. */
extern const char *const pm_proto_csg_keys[];

#endif
