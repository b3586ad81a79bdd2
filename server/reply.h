/* reply.h — responses built outside http.c (static files, image layers): a response object and
 * the HTTP status to queue it with. http.c queues it (and logs the status); modules never queue
 * responses themselves. */
#ifndef PM_SRV_REPLY_H
#define PM_SRV_REPLY_H

#include <jansson.h>
#include <microhttpd.h>

typedef struct {
    struct MHD_Response *r; /* NULL: out of memory (the connection is closed) */
    unsigned status;
} pm_reply;

/* A JSON body (takes the reference to o), Content-Type application/json, Cache-Control no-store. */
pm_reply pm_reply_json(unsigned status, json_t *o);
/* The API's error body {"error": {code, message, field}}. */
pm_reply pm_reply_error(unsigned status, const char *code, const char *field, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
/* 405 with an Allow header. */
pm_reply pm_reply_method_not_allowed(const char *method, const char *allow);

#endif
