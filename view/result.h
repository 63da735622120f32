/* result.h: typed access to what a finished `rupert run` left in its folder: the members of
 * summary.json (parsed with jansson: numbers as numbers, booleans as booleans, strings as
 * strings) and the tables of analysis/analysis.h5.  The one reader of summary.json: the
 * frames' colour range, `rupert render`, study/ and the tests read it here.  Implements
 * docs/output.md, summary.json, and docs/analysis.md, Files. */
#ifndef RUPERT_RESULT_H
#define RUPERT_RESULT_H

#include <stdbool.h>

#include "error.h"

/* One run folder's summary.json, parsed. */
typedef struct result_t {
    void *doc; /* the parsed document (json_t *); NULL when the file could not be read */
} result_t;

/* Reads and parses DIR/summary.json.  On failure (missing, not a regular file, not JSON,
 * not an object) r is empty, so every lookup gives NaN, -1 or NULL, and e says why
 * (ERR_IO, with the line of a syntax error). */
err_code result_open(result_t *r, const char *dir, err_t *e);
/* Frees the document (an empty r is fine); r is empty after it. */
void result_close(result_t *r);

/* Members are named by a dotted path ("analysis.b_per_mm2", "render.range.field"). */

/* Whether the member is there, whatever its value (null included). */
bool result_has(const result_t *r, const char *path);
/* The number; NaN when the member is absent, null (how summary.json writes a non-finite
 * number) or not a number. */
double result_num(const result_t *r, const char *path);
/* The boolean: 1 true, 0 false, -1 absent or not a boolean. */
int result_bool(const result_t *r, const char *path);
/* The string (UTF-8, owned by r, valid until result_close); NULL when absent or not a
 * string. */
const char *result_str(const result_t *r, const char *path);
/* Calls fn with every member, depth first in the file's order (an object, then its
 * members): its dotted path and its own name (a name may hold dots: analysis.Nc's "0.25").
 * An array's elements are not members. */
void result_walk(const result_t *r, void (*fn)(void *ctx, const char *path, const char *name), void *ctx);

/* N_c at the radius 2r/L nearest to two_r_over_L, from RUN_DIR/analysis/analysis.h5 (table
 * fig4_Nc); NaN when the run has no such table. */
double result_nc_at(const char *run_dir, double two_r_over_L);

#endif
