/* result.c: a run folder's summary.json through jansson, its analysis tables through HDF5. */
#include "result.h"

#include <jansson.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "snap.h"

err_code result_open(result_t *r, const char *dir, err_t *e)
{
    r->doc = NULL;
    char path[1200];
    snprintf(path, sizeof path, "%s/summary.json", dir);
    struct stat sb;
    if (stat(path, &sb) == 0 && !S_ISREG(sb.st_mode)) /* a folder, a FIFO: never waited on */
        return err_set(e, ERR_IO, "cannot read %s: not a regular file", path);
    json_error_t je;
    json_t *doc = json_load_file(path, 0, &je);
    if (!doc && je.line < 1)
        return err_set(e, ERR_IO, "cannot read %s: %s", path, je.text);
    if (!doc)
        return err_set(e, ERR_IO, "%s:%d: %s", path, je.line, je.text);
    if (!json_is_object(doc)) {
        json_decref(doc);
        return err_set(e, ERR_IO, "%s: not a JSON object", path);
    }
    r->doc = doc;
    return ERR_OK;
}

void result_close(result_t *r)
{
    json_decref(r->doc);
    r->doc = NULL;
}

/* The member at a dotted path, or NULL. */
static json_t *lookup(const result_t *r, const char *path)
{
    json_t *v = r->doc;
    char part[128];
    while (v && *path) {
        const char *dot = strchr(path, '.');
        size_t n = dot ? (size_t)(dot - path) : strlen(path);
        if (n >= sizeof part || !json_is_object(v))
            return NULL;
        memcpy(part, path, n);
        part[n] = '\0';
        path += n + (dot != NULL);
        v = json_object_get(v, part);
    }
    return v;
}

double result_num(const result_t *r, const char *path)
{
    json_t *v = lookup(r, path);
    return json_is_number(v) ? json_number_value(v) : NAN;
}

int result_bool(const result_t *r, const char *path)
{
    json_t *v = lookup(r, path);
    return json_is_boolean(v) ? json_is_true(v) : -1;
}

bool result_has(const result_t *r, const char *path)
{
    return r->doc && *path && lookup(r, path) != NULL;
}

const char *result_str(const result_t *r, const char *path)
{
    json_t *v = lookup(r, path);
    return json_is_string(v) ? json_string_value(v) : NULL;
}

/* The members of object o under prefix (len bytes of buf), depth first. */
static void walk(json_t *o, char *buf, size_t len, size_t cap, void (*fn)(void *, const char *, const char *),
                 void *ctx)
{
    const char *key;
    json_t *v;
    json_object_foreach(o, key, v) {
        int n = snprintf(buf + len, cap - len, "%s%s", len ? "." : "", key);
        if (n < 0 || (size_t)n >= cap - len)
            continue; /* a path longer than any summary.json holds */
        fn(ctx, buf, key);
        if (json_is_object(v))
            walk(v, buf, len + (size_t)n, cap, fn, ctx);
        buf[len] = '\0';
    }
}

void result_walk(const result_t *r, void (*fn)(void *ctx, const char *path, const char *name), void *ctx)
{
    char buf[1024] = "";
    if (json_is_object((json_t *)r->doc))
        walk(r->doc, buf, 0, sizeof buf, fn, ctx);
}

double result_nc_at(const char *run_dir, double two_r_over_L)
{
    char h5[1200];
    snprintf(h5, sizeof h5, "%s/analysis/analysis.h5", run_dir);
    err_t e = {0};
    size_t n = 0;
    if (snap_dataset_length(h5, "fig4_Nc/two_r_over_L", &n, &e) || n == 0)
        return NAN;
    double *q = malloc(n * sizeof *q), *nc = malloc(n * sizeof *nc);
    double best = NAN, bd = INFINITY;
    if (q && nc && !snap_read(h5, "fig4_Nc/two_r_over_L", SNAP_F64, q, n, &e) &&
        !snap_read(h5, "fig4_Nc/Nc", SNAP_F64, nc, n, &e))
        for (size_t k = 0; k < n; k++)
            if (fabs(q[k] - two_r_over_L) < bd)
                bd = fabs(q[k] - two_r_over_L), best = nc[k];
    free(q);
    free(nc);
    return best;
}
