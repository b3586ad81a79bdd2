/* bundle.h — scene bundles: a tar (optionally gzip-compressed) or zip body of POST /v1/jobs,
 * extracted with libarchive into a fresh per-job directory. Only regular files and directories
 * with plain relative UTF-8 names are accepted; everything else (.., absolute names, links,
 * devices, FIFOs, duplicates, bombs, too many / too deep entries, truncated archives) is refused
 * with the entry named in the error's field ("bundle:NAME"). Files are written with openat,
 * O_NOFOLLOW and O_EXCL under the directory, and sizes are counted while writing. */
#ifndef PM_SRV_BUNDLE_H
#define PM_SRV_BUNDLE_H

#include <stddef.h>

#include <jansson.h>

#include "pm_error.h"

/* The scene document and the optional job settings inside a bundle. */
#define PM_BUNDLE_SCENE "scene.json"
#define PM_BUNDLE_JOB "job.json"

/* Extract the archive in buf[0..len) into dir (an existing, empty directory). On error the
 * directory may hold part of the bundle; the caller removes it. Errors: PM_ERR_INVALID (400),
 * PM_ERR_TOO_LARGE (413: extracted total, ratio, entry count), PM_ERR_IO. */
pm_status pm_bundle_extract(const void *buf, size_t len, const char *dir, pm_error *err);

/* A job request from a bundle body: extracts into a new directory DATA_DIR/uploads/bundle-XXXXXX
 * (its path in dir, "" if none was made) and composes the request: the optional job.json (job
 * settings: render, image, patch, outputs, priority, stop) with "scene" set to scene.json
 * (required). Files of the bundle that the scene does not name are kept and ignored. On error
 * the caller removes dir (pm_bundle_remove); on success it hands dir to pm_jobs_submit. */
pm_status pm_bundle_request(const void *buf, size_t len, const char *uploads_dir, char *dir, size_t dir_len,
                            json_t **req, pm_error *err);
/* The request composed from an extracted (or multipart-uploaded) directory: job.json (optional)
 * with "scene" set to scene.json (required); errors name "bundle:scene.json" / "bundle:job.json". */
pm_status pm_bundle_compose(const char *dir, json_t **req, pm_error *err);
/* Create the new file name (a relative entry name, checked like an archive entry's: no "..",
 * absolute names, control characters, too deep or long) below the directory root (a descriptor),
 * making its directories; O_EXCL|O_NOFOLLOW, so a duplicate is refused. Returns the descriptor
 * (read-write) or -1 with err set, its field "PREFIX:NAME" (multipart.c uses "part"). */
int pm_bundle_create_file(int root, const char *name, const char *prefix, pm_error *err);
/* For an .obj or .mtl file (by name): 400 if an mtllib or texture path in it leaves the bundle. */
pm_status pm_bundle_check_refs(int fd, const char *name, const char *prefix, pm_error *err);
/* Hard-link src (a stored asset) into dir as the relative file name (checked like an entry
 * name; its directories are created). field names the request key in errors. */
pm_status pm_bundle_link(const char *dir, const char *name, const char *src, const char *field, pm_error *err);
/* (With req NULL: only makes the directory.) */
/* rm -r of an upload directory (no links followed). */
void pm_bundle_remove(const char *dir);

/* The largest single entry (file) of a bundle, in bytes (0: none but the bundle's total); past
 * it 413 naming the entry and --max-asset-mb. Set once at start-up. */
void pm_bundle_set_max_file(unsigned long long bytes);
/* Remove everything in uploads_dir (a start-up's leftovers of uploads a crash cut off: a job's
 * files are moved out of it before the job is accepted). Returns how many entries went. */
int pm_bundle_clean_uploads(const char *uploads_dir);

/* Whether a Content-Type is one of the bundle types (application/x-tar, application/tar,
 * application/gzip, application/x-gzip, application/zip). */
int pm_bundle_content_type(const char *ct);

#endif
