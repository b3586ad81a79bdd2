/* pbrt_lex.c — the pbrt scene-file tokenizer (pbrt-v3 and pbrt-v4 share it): "#" comments to
 * the end of the line, double-quoted strings with backslash escapes, numbers, [ and ], and bare
 * words (directive names, true/false). Tracks line numbers for every message. */
#include <ctype.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "pbrt_internal.h"

void pbrt_lex_init(pbrt_lexer *lx, const char *text, size_t len, const char *file)
{
    memset(lx, 0, sizeof *lx);
    lx->text = text;
    lx->len = len;
    lx->line = 1;
    lx->file = file ? file : "<text>";
}

static int is_word_char(int c) { return isalnum(c) || c == '_'; }

static pm_status scan(pbrt_lexer *lx, pbrt_token *t, pm_error *err)
{
    const char *s = lx->text;
    size_t n = lx->len;
    for (;;) {
        while (lx->pos < n && (s[lx->pos] == ' ' || s[lx->pos] == '\t' || s[lx->pos] == '\r' || s[lx->pos] == '\n')) {
            if (s[lx->pos] == '\n') lx->line++;
            lx->pos++;
        }
        if (lx->pos < n && s[lx->pos] == '#') {
            while (lx->pos < n && s[lx->pos] != '\n') lx->pos++;
            continue;
        }
        break;
    }
    memset(t, 0, sizeof *t);
    t->line = lx->line;
    if (lx->pos >= n) {
        t->kind = PBRT_TOK_EOF;
        return PM_OK;
    }
    size_t p = lx->pos;
    unsigned char c = (unsigned char)s[p];
    if (c == '[' || c == ']') {
        t->kind = c == '[' ? PBRT_TOK_LBRACK : PBRT_TOK_RBRACK;
        t->s = s + p;
        t->len = 1;
        lx->pos = p + 1;
        return PM_OK;
    }
    if (c == '"') {
        size_t q = p + 1;
        while (q < n && s[q] != '"') {
            if (s[q] == '\n') break; /* pbrt does not allow newlines inside strings */
            if (s[q] == '\\' && q + 1 < n) q++;
            q++;
        }
        if (q >= n || s[q] != '"') {
            return pm_error_set(err, PM_ERR_INVALID, "", "%s:%d: unterminated string", lx->file, lx->line);
        }
        t->kind = PBRT_TOK_STRING;
        t->s = s + p + 1;
        t->len = q - p - 1;
        lx->pos = q + 1;
        return PM_OK;
    }
    if (isdigit(c) || c == '-' || c == '+' || c == '.') {
        /* [+-] digits [. digits] [(e|E) [+-] digits]; at least one digit */
        size_t q = p, digits = 0;
        if (s[q] == '-' || s[q] == '+') q++;
        while (q < n && isdigit((unsigned char)s[q])) q++, digits++;
        if (q < n && s[q] == '.') {
            q++;
            while (q < n && isdigit((unsigned char)s[q])) q++, digits++;
        }
        if (digits && q < n && (s[q] == 'e' || s[q] == 'E')) {
            size_t r = q + 1, ed = 0;
            if (r < n && (s[r] == '-' || s[r] == '+')) r++;
            while (r < n && isdigit((unsigned char)s[r])) r++, ed++;
            if (ed) q = r;
        }
        if (!digits || (q < n && (is_word_char((unsigned char)s[q]) || s[q] == '.')))
            return pm_error_set(err, PM_ERR_INVALID, "", "%s:%d: malformed number \"%.*s\"", lx->file, lx->line,
                                (int)((q - p) + 1 < 40 ? (q - p) + 1 : 40), s + p);
        char buf[64];
        size_t k = q - p;
        if (k >= sizeof buf)
            return pm_error_set(err, PM_ERR_INVALID, "", "%s:%d: number too long", lx->file, lx->line);
        memcpy(buf, s + p, k);
        buf[k] = '\0';
        t->num = strtod(buf, NULL);
        if (!isfinite(t->num))
            return pm_error_set(err, PM_ERR_INVALID, "", "%s:%d: number out of range \"%s\"", lx->file, lx->line, buf);
        t->kind = PBRT_TOK_NUMBER;
        t->s = s + p;
        t->len = k;
        lx->pos = q;
        return PM_OK;
    }
    if (isalpha(c)) {
        size_t q = p;
        while (q < n && is_word_char((unsigned char)s[q])) q++;
        t->kind = PBRT_TOK_IDENT;
        t->s = s + p;
        t->len = q - p;
        lx->pos = q;
        return PM_OK;
    }
    if (isprint(c))
        return pm_error_set(err, PM_ERR_INVALID, "", "%s:%d: unexpected character '%c'", lx->file, lx->line, c);
    return pm_error_set(err, PM_ERR_INVALID, "", "%s:%d: unexpected byte 0x%02x", lx->file, lx->line, c);
}

pm_status pbrt_lex_next(pbrt_lexer *lx, pbrt_token *t, pm_error *err)
{
    if (lx->has_peek) {
        *t = lx->peek;
        lx->has_peek = 0;
        return PM_OK;
    }
    return scan(lx, t, err);
}

pm_status pbrt_lex_peek(pbrt_lexer *lx, pbrt_token *t, pm_error *err)
{
    if (!lx->has_peek) {
        pm_status st = scan(lx, &lx->peek, err);
        if (st != PM_OK) return st;
        lx->has_peek = 1;
    }
    *t = lx->peek;
    return PM_OK;
}

int pbrt_unescape(const pbrt_token *t, char *out, size_t cap)
{
    size_t k = 0;
    for (size_t i = 0; i < t->len; i++) {
        char c = t->s[i];
        if (c == '\\' && i + 1 < t->len) {
            char e = t->s[++i];
            switch (e) {
            case 'n': c = '\n'; break;
            case 't': c = '\t'; break;
            case 'b': c = '\b'; break;
            case 'f': c = '\f'; break;
            case 'r': c = '\r'; break;
            default: c = e; break; /* \" \\ \' and anything else: the character itself */
            }
        }
        if (c == '\0') c = '?';
        if (k + 1 >= cap) {
            out[k] = '\0';
            return -1;
        }
        out[k++] = c;
    }
    out[k] = '\0';
    return 0;
}
