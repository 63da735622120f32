/* summary.c: a small JSON writer and the section merge of summary.json. */
#include "summary.h"
#include "outfile.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

static void put(json_buf *j, const char *t, unsigned long n)
{
    if (j->failed)
        return;
    if (j->len + n + 1 > j->cap) {
        unsigned long cap = j->cap ? j->cap : 256;
        while (cap < j->len + n + 1)
            cap *= 2;
        char *s = realloc(j->s, cap);
        if (!s) {
            j->failed = true;
            return;
        }
        j->s = s;
        j->cap = cap;
    }
    memcpy(j->s + j->len, t, n);
    j->len += n;
    j->s[j->len] = '\0';
}

static void puts_(json_buf *j, const char *t) { put(j, t, strlen(t)); }

static void put_string(json_buf *j, const char *v)
{
    puts_(j, "\"");
    for (const char *p = v; *p; p++) {
        char esc[8];
        unsigned char c = (unsigned char)*p;
        if (c == '"' || c == '\\') {
            esc[0] = '\\', esc[1] = (char)c, esc[2] = 0;
            puts_(j, esc);
        } else if (c < 0x20) {
            snprintf(esc, sizeof esc, "\\u%04x", c);
            puts_(j, esc);
        } else {
            put(j, (const char *)p, 1);
        }
    }
    puts_(j, "\"");
}

static void member(json_buf *j, const char *key)
{
    if (j->depth > 0) {
        if (!j->first[j->depth])
            puts_(j, ",");
        j->first[j->depth] = false;
        puts_(j, "\n");
        for (int i = 0; i < j->depth; i++)
            puts_(j, "  ");
    }
    if (key) {
        put_string(j, key);
        puts_(j, ": ");
    }
}

void json_init(json_buf *j) { memset(j, 0, sizeof *j); }
void json_free(json_buf *j)
{
    free(j->s);
    memset(j, 0, sizeof *j);
}

static void open_(json_buf *j, const char *key, const char *br)
{
    member(j, key);
    puts_(j, br);
    if (j->depth < 31)
        j->depth++;
    j->first[j->depth] = true;
}

static void close_(json_buf *j, const char *br)
{
    bool empty = j->first[j->depth];
    if (j->depth > 0)
        j->depth--;
    if (!empty) {
        puts_(j, "\n");
        for (int i = 0; i < j->depth; i++)
            puts_(j, "  ");
    }
    puts_(j, br);
}

void json_obj_begin(json_buf *j, const char *key) { open_(j, key, "{"); }
void json_obj_end(json_buf *j) { close_(j, "}"); }
void json_arr_begin(json_buf *j, const char *key) { open_(j, key, "["); }
void json_arr_end(json_buf *j) { close_(j, "]"); }

void json_num(json_buf *j, const char *key, double v)
{
    char t[40];
    member(j, key);
    if (!isfinite(v))
        snprintf(t, sizeof t, "null");
    else if (v == floor(v) && fabs(v) < 1e15)
        snprintf(t, sizeof t, "%.1f", v);
    else
        snprintf(t, sizeof t, "%.10g", v);
    puts_(j, t);
}

void json_int(json_buf *j, const char *key, long long v)
{
    char t[32];
    member(j, key);
    snprintf(t, sizeof t, "%lld", v);
    puts_(j, t);
}

void json_str(json_buf *j, const char *key, const char *v)
{
    member(j, key);
    put_string(j, v ? v : "");
}

void json_bool(json_buf *j, const char *key, bool v)
{
    member(j, key);
    puts_(j, v ? "true" : "false");
}

void json_raw(json_buf *j, const char *key, const char *text)
{
    member(j, key);
    /* Re-indent a nested multi-line value to its depth, so merged files stay readable. */
    for (const char *p = text; *p; p++) {
        put(j, p, 1);
        if (*p == '\n' && p[1])
            for (int i = 0; i < j->depth; i++)
                puts_(j, "  ");
    }
}

/* --- merging: just enough JSON to split summary.json's top level into its members, each
 * kept as the text it was written as (view/result.h reads the members themselves) --- */

static const char *skip_ws(const char *p)
{
    while (*p && isspace((unsigned char)*p))
        p++;
    return p;
}

static const char *skip_string(const char *p)
{
    /* p at the opening quote */
    for (p++; *p && *p != '"'; p++)
        if (*p == '\\' && p[1])
            p++;
    return *p ? p + 1 : p;
}

/* Skips one JSON value; returns the character after it. */
static const char *skip_value(const char *p)
{
    p = skip_ws(p);
    if (*p == '"')
        return skip_string(p);
    if (*p == '{' || *p == '[') {
        int depth = 0;
        for (; *p; p++) {
            if (*p == '"') {
                p = skip_string(p) - 1;
                continue;
            }
            if (*p == '{' || *p == '[')
                depth++;
            else if (*p == '}' || *p == ']') {
                if (--depth == 0)
                    return p + 1;
            }
        }
        return p;
    }
    while (*p && *p != ',' && *p != '}' && *p != ']' && !isspace((unsigned char)*p))
        p++;
    return p;
}

char *summary_read(const char *dir, err_t *e)
{
    /* The path is as long as it needs: a cut one would read another folder's file. */
    size_t plen = strlen(dir) + sizeof "/summary.json";
    char *path = malloc(plen);
    if (!path) {
        err_set(e, ERR_NOMEM, "cannot name %s/summary.json", dir);
        return NULL;
    }
    snprintf(path, plen, "%s/summary.json", dir);
    FILE *f = fopen(path, "rb");
    struct stat sb;
    if (!f || fstat(fileno(f), &sb) != 0 || !S_ISREG(sb.st_mode)) {
        /* A folder opens for reading too, and its "size" would be a huge allocation. */
        err_set(e, ERR_IO, "cannot open %s%s", path, f ? ": not a regular file" : "");
        if (f)
            fclose(f);
        free(path);
        return NULL;
    }
    size_t n = (size_t)sb.st_size;
    char *s = malloc(n + 1);
    if (!s) {
        fclose(f);
        err_set(e, ERR_NOMEM, "cannot read %s", path);
        free(path);
        return NULL;
    }
    size_t got = fread(s, 1, n, f);
    s[got] = '\0';
    fclose(f);
    free(path);
    return s;
}

err_code summary_put(const char *dir, const char *key, const char *value, err_t *e)
{
    err_t ignore = {0};
    char *old = summary_read(dir, &ignore);
    json_buf j;
    json_init(&j);
    json_obj_begin(&j, NULL);
    bool replaced = false;
    if (old) {
        const char *p = skip_ws(old);
        if (*p == '{')
            p++;
        for (;;) {
            p = skip_ws(p);
            if (*p != '"')
                break;
            const char *k0 = p + 1, *k1 = skip_string(p) - 1;
            p = skip_ws(k1 + 1);
            if (*p != ':')
                break;
            const char *v0 = skip_ws(p + 1), *v1 = skip_value(v0);
            char name[256];
            size_t kn = (size_t)(k1 - k0) < sizeof name - 1 ? (size_t)(k1 - k0) : sizeof name - 1;
            memcpy(name, k0, kn);
            name[kn] = '\0';
            if (strcmp(name, key) == 0) {
                json_raw(&j, key, value);
                replaced = true;
            } else {
                char *v = strndup(v0, (size_t)(v1 - v0));
                /* Undo the indentation json_raw gave it at the top level. */
                for (char *q = v ? strchr(v, '\n') : NULL; q; q = strchr(q + 1, '\n'))
                    if (q[1] == ' ' && q[2] == ' ')
                        memmove(q + 1, q + 3, strlen(q + 3) + 1);
                if (v)
                    json_raw(&j, name, v);
                free(v);
            }
            p = skip_ws(v1);
            if (*p == ',')
                p++;
        }
        free(old);
    }
    if (!replaced)
        json_raw(&j, key, value);
    json_obj_end(&j);
    puts_(&j, "\n");
    if (j.failed) {
        json_free(&j);
        return err_set(e, ERR_NOMEM, "cannot build summary.json");
    }
    char path[1024], tmp[1100];
    snprintf(path, sizeof path, "%s/summary.json", dir);
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    FILE *f = fopen(tmp, "wb");
    if (!f) {
        json_free(&j);
        return err_set(e, ERR_IO, "cannot write %s", tmp);
    }
    bool ok = fwrite(j.s, 1, j.len, f) == j.len;
    int err = ok ? 0 : errno;
    if (fclose(f) != 0 && ok)
        ok = false, err = errno;
    json_free(&j);
    if (ok && rename(tmp, path) != 0)
        ok = false, err = errno;
    if (!ok) {
        unlink(tmp); /* never a cut-short summary.json.tmp beside the old summary.json */
        if (err == ENOSPC || err == EDQUOT)
            return outfile_disk_full(dir, e, "summary.json could not be written; the one before it stays");
        return err_set(e, ERR_IO, "cannot write %s: %s", path, err ? strerror(err) : "a write failed");
    }
    return ERR_OK;
}
