/* multipart.h — multipart/form-data bodies of POST /v1/jobs (`curl -F scene=@scene.json
 * -F models/bunny.obj=@bunny.obj`), parsed with libmicrohttpd's post processor and streamed part
 * by part into a fresh per-job upload directory DATA_DIR/uploads/bundle-XXXXXX, never held in
 * memory whole. The part named "scene" is the scene document (scene.json), "job" the optional job
 * settings (job.json, as in a tar bundle); every other part's name is the relative path the scene
 * refers to it by. Part names get the checks of bundle entry names (pm_bundle_create_file: no
 * "..", absolute names, control characters, duplicates, too deep or long), OBJ/MTL parts the
 * mtllib / texture-path check; errors name the part ("part:NAME"). */
#ifndef PM_SRV_MULTIPART_H
#define PM_SRV_MULTIPART_H

#include <stddef.h>
#include <stdint.h>

#include <jansson.h>
#include <microhttpd.h>

#include "pm_error.h"

typedef struct pm_multipart pm_multipart;

/* Whether a Content-Type is multipart/form-data. */
int pm_multipart_content_type(const char *ct);

/* Start receiving the body of connection c (its Content-Type must be multipart/form-data with a
 * boundary) into a new directory below uploads_dir. max_part: the largest part in bytes (0: no
 * limit; past it 413 naming the part and limit_name, the flag that sets it). NULL with err set
 * (400 without a boundary, I/O errors). */
pm_multipart *pm_multipart_begin(struct MHD_Connection *c, const char *uploads_dir, uint64_t max_part,
                                 const char *limit_name, pm_error *err);
/* Feed the next bytes of the body. After the first error the rest is read and dropped. */
void pm_multipart_feed(pm_multipart *m, const char *data, size_t n);
/* The body has ended: close the last part and compose the job request (pm_bundle_compose). On
 * success the directory's path is copied to dir and belongs to the caller; on error it is
 * removed, dir is "" and err names the part (a missing scene: "part:scene"). */
pm_status pm_multipart_finish(pm_multipart *m, char *dir, size_t dir_len, json_t **req, pm_error *err);
/* Free; removes the directory unless pm_multipart_finish handed it over (an aborted upload). */
void pm_multipart_free(pm_multipart *m);

#endif
