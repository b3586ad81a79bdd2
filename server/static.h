/* static.h — the web dashboard's static files (web/: index.html, app.js, style.css...) served
 * at every path outside /v1 and /metrics, from one directory chosen at start-up. */
#ifndef PM_SRV_STATIC_H
#define PM_SRV_STATIC_H

#include <microhttpd.h>

#include "reply.h"

/* --web-dir DIR (copied; "" or NULL: look it up, see pm_static_init). */
void pm_static_set_dir(const char *dir);
/* Chooses the directory once, before the HTTP threads start, and logs it: --web-dir if given,
 * else the first of EXE_DIR/../share/photond/web (an installed photond), EXE_DIR/../web (the
 * source tree: bin/photond beside web/), ./web that holds an index.html. Without one, the
 * daemon runs as before and GET / answers 404 with a hint. */
void pm_static_init(void);
/* Answers GET/HEAD of path ("/" is index.html): 200 with the file, 304 when If-None-Match
 * matches its ETag, 404 for anything that is not a regular file of the directory (paths are
 * restricted to [A-Za-z0-9._-] segments not starting with '.', so ".." cannot climb out), 405
 * for other methods on a file. */
pm_reply pm_static_reply(struct MHD_Connection *c, const char *path, const char *method);

#endif
