/* summary.h: building JSON text and merging sections into a run's summary.json.
 * Implements docs/output.md, summary.json. */
#ifndef RUPERT_SUMMARY_H
#define RUPERT_SUMMARY_H

#include <stdbool.h>
#include <stddef.h>

#include "error.h"

/* A growing JSON writer.  Keys are given for members of objects and NULL for array
 * elements; commas and nesting are handled.  Non-finite numbers are written as null. */
typedef struct json_buf {
    char *s;
    unsigned long len, cap;
    int depth;
    bool first[32]; /* no member written yet at this depth */
    bool failed;    /* an allocation failed: text is incomplete */
} json_buf;

void json_init(json_buf *j);
void json_free(json_buf *j);
void json_obj_begin(json_buf *j, const char *key);
void json_obj_end(json_buf *j);
void json_arr_begin(json_buf *j, const char *key);
void json_arr_end(json_buf *j);
void json_num(json_buf *j, const char *key, double v);
void json_int(json_buf *j, const char *key, long long v);
void json_str(json_buf *j, const char *key, const char *v);
void json_bool(json_buf *j, const char *key, bool v);
/* Inserts already formatted JSON text as a value. */
void json_raw(json_buf *j, const char *key, const char *text);

/* Replaces (or adds) the top-level member `key` of DIR/summary.json with the JSON value
 * `value` (text), keeping every other member; creates the file when absent.  The file is
 * written to a temporary name and renamed, so a reader never sees half of it. */
err_code summary_put(const char *dir, const char *key, const char *value, err_t *e);

/* Reads DIR/summary.json whole (malloc'ed text), or NULL with e set.  Its members are read
 * through view/result.h (jansson), never from this text. */
char *summary_read(const char *dir, err_t *e);

#endif
