/* auth.c — loads the bearer token and compares "Authorization: Bearer TOKEN" in constant time
 * (no early exit on the first differing byte, length folded into the result). */
#include "auth.h"

#include <ctype.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "config.h"
#include "pm_proto.h"

pm_status pm_auth_load(const char *path, pm_error *err)
{
    char *text = NULL;
    size_t len = 0;
    pm_status s = pm_read_file(path, &text, &len, PM_TOKEN_LEN * 4, err);
    if (s != PM_OK)
        return s;
    char *p = text;
    while (*p && isspace((unsigned char)*p))
        p++;
    size_t n = strcspn(p, "\r\n");
    while (n > 0 && isspace((unsigned char)p[n - 1]))
        n--;
    if (n == 0 || n >= sizeof pm_cfg.token) {
        free(text);
        return pm_error_set(err, PM_ERR_INVALID, "token-file", "the token in %s must be 1..%d characters", path,
                            (int)sizeof pm_cfg.token - 1);
    }
    memcpy(pm_cfg.token, p, n);
    pm_cfg.token[n] = 0;
    free(text);
    return PM_OK;
}

bool pm_auth_enabled(void) { return pm_cfg.token[0] != 0; }

bool pm_auth_check(const char *authorization)
{
    if (!pm_auth_enabled())
        return true;
    if (!authorization || strncasecmp(authorization, "Bearer ", 7) != 0)
        return false;
    const char *given = authorization + 7;
    while (*given == ' ')
        given++;
    size_t glen = strlen(given), tlen = strlen(pm_cfg.token);
    volatile unsigned char diff = (unsigned char)(glen != tlen);
    /* always walk the whole token; compare against the given bytes where they exist */
    for (size_t i = 0; i < tlen; i++) {
        unsigned char g = i < glen ? (unsigned char)given[i] : 0;
        diff |= (unsigned char)(g ^ (unsigned char)pm_cfg.token[i]);
    }
    return diff == 0;
}
