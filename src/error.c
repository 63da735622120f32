/* error.c: filling and formatting the error record. */
#include "error.h"

#include <stdio.h>
#include <string.h>

static const char *const names[] = {
#define ERR_NAME(id, status, text) #id,
    ERR_LIST(ERR_NAME)
#undef ERR_NAME
};
static const int statuses[] = {
#define ERR_STATUS(id, status, text) status,
    ERR_LIST(ERR_STATUS)
#undef ERR_STATUS
};

err_code err_vset_at(err_t *e, err_code code, const char *file, int line, const char *key,
                     const char *fmt, va_list ap)
{
    if (!e)
        return code;
    e->code = code;
    snprintf(e->file, sizeof e->file, "%s", file ? file : "");
    e->line = line;
    snprintf(e->key, sizeof e->key, "%s", key ? key : "");
    vsnprintf(e->msg, sizeof e->msg, fmt, ap);
    return code;
}

err_code err_set_at(err_t *e, err_code code, const char *file, int line, const char *key,
                    const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    err_vset_at(e, code, file, line, key, fmt, ap);
    va_end(ap);
    return code;
}

err_code err_set(err_t *e, err_code code, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    err_vset_at(e, code, NULL, 0, NULL, fmt, ap);
    va_end(ap);
    return code;
}

const char *err_name(err_code code)
{
    return (unsigned)code < ERR_COUNT ? names[code] : "UNKNOWN";
}

int err_exit_status(err_code code)
{
    return (unsigned)code < ERR_COUNT ? statuses[code] : 1;
}

void err_format(const err_t *e, char *buf, unsigned long size)
{
    size_t n = 0;
    buf[0] = '\0';
    if (e->file[0])
        n += (size_t)snprintf(buf + n, size - n, e->line > 0 ? "%s:%d: " : "%s: ", e->file, e->line);
    if (e->key[0] && n < size)
        n += (size_t)snprintf(buf + n, size - n, "%s: ", e->key);
    if (n < size)
        snprintf(buf + n, size - n, "%s", e->msg);
}
