/* result.h: typed access to what a finished `rupert run` left in its folder: the members of
 * summary.json (parsed with jansson, numbers as numbers, booleans as booleans) and the
 * tables of analysis/analysis.h5.  Implements docs/output.md, summary.json, and
 * docs/analysis.md. */
#ifndef RUPERT_STUDY_RESULT_H
#define RUPERT_STUDY_RESULT_H

#include <stdbool.h>

#include "error.h"

/* One run folder's summary.json, parsed. */
typedef struct run_result {
    void *doc; /* the parsed document (json_t *); NULL when the file could not be read */
} run_result;

/* Reads and parses DIR/summary.json.  On failure (missing, not JSON, not an object) r is
 * empty, so every lookup gives NaN or -1, and e says why (ERR_IO). */
err_code result_open(run_result *r, const char *dir, err_t *e);
void result_close(run_result *r);

/* The number at a dotted path ("analysis.b_per_mm2"); NaN when the member is absent, null
 * (how summary.json writes a non-finite number) or not a number. */
double result_num(const run_result *r, const char *path);
/* The boolean at a dotted path: 1 true, 0 false, -1 absent or not a boolean. */
int result_bool(const run_result *r, const char *path);

/* N_c at the radius 2r/L nearest to two_r_over_L, from RUN_DIR/analysis/analysis.h5 (table
 * fig4_Nc); NaN when the run has no such table. */
double result_nc_at(const char *run_dir, double two_r_over_L);

#endif
