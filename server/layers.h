/* layers.h — a finished job's EXR layers as PNG images: GET /v1/jobs/ID/layers (the list, the
 * image size and the EXR's metadata) and GET /v1/jobs/ID/layers/NAME.png?exposure=E (one layer,
 * converted on the server). */
#ifndef PM_SRV_LAYERS_H
#define PM_SRV_LAYERS_H

#include <microhttpd.h>

#include "jobs.h"
#include "reply.h"

/* rest: what follows "/v1/jobs/ID/layers" ("" or "/" for the list, "/NAME.png" for a layer).
 * 404 if the job asked for no EXR output or the layer does not exist, 409 until the job is
 * done, 400 for a bad exposure (field "exposure"). */
pm_reply pm_layers_reply(struct MHD_Connection *c, pm_job *j, const char *rest);

#endif
