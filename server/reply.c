/* reply.c — JSON and error responses for the modules that answer requests outside http.c
 * (static.c, layers.c). Same bodies and headers as http.c's own: one error format for the API. */
#include "reply.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "json_out.h"

pm_reply pm_reply_json(unsigned status, json_t *o)
{
    pm_reply rp = {NULL, status};
    char *text = o ? json_dumps(o, JSON_INDENT(2) | JSON_PRESERVE_ORDER | JSON_REAL_PRECISION(9)) : NULL;
    json_decref(o);
    if (!text)
        return rp;
    size_t len = strlen(text);
    char *t2 = realloc(text, len + 2);
    if (t2) {
        text = t2;
        text[len++] = '\n';
        text[len] = 0;
    }
    rp.r = MHD_create_response_from_buffer(len, text, MHD_RESPMEM_MUST_FREE);
    if (!rp.r) {
        free(text);
        return rp;
    }
    MHD_add_response_header(rp.r, MHD_HTTP_HEADER_CONTENT_TYPE, "application/json");
    MHD_add_response_header(rp.r, MHD_HTTP_HEADER_CACHE_CONTROL, "no-store");
    return rp;
}

pm_reply pm_reply_error(unsigned status, const char *code, const char *field, const char *fmt, ...)
{
    char msg[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    return pm_reply_json(status, pm_error_json(code, msg, field));
}

pm_reply pm_reply_method_not_allowed(const char *method, const char *allow)
{
    pm_reply rp = pm_reply_error(405, "method_not_allowed", NULL, "method %s is not allowed here (allowed: %s)",
                                 method, allow);
    if (rp.r)
        MHD_add_response_header(rp.r, MHD_HTTP_HEADER_ALLOW, allow);
    return rp;
}
