/* sweep_int.h: the state the sweep (sweep.c) and its plots (sweep_plots.c) share.
 * Implements docs/accuracy.md, `rupert sweep`. */
#ifndef RUPERT_STUDY_SWEEP_INT_H
#define RUPERT_STUDY_SWEEP_INT_H

#include <stdbool.h>

#include "sweep.h"

#define MAX_VALUES 64
#define MAX_METRICS 48

/* --- the metrics ------------------------------------------------------------------------ */

typedef enum { SRC_SUMMARY, SRC_DISK, SRC_WAVES, SRC_CRACKS, SRC_NC, SRC_AREA } metric_src;

typedef struct metric_def {
    const char *name;  /* column name, with its unit */
    const char *group;
    metric_src src;
    const char *path;  /* summary.json path, or the field for the HDF5 measures */
    bool rel;          /* gets a rel_ column against the finest run */
    bool dynamic;      /* needs the dynamic stage */
} metric_def;

extern const metric_def METRICS[];
extern const int NMETRICS;

/* --- a sweep ------------------------------------------------------------------------------ */

typedef struct vary {
    char key[128];
    char list[8192];        /* the values' text, cut at the commas */
    int nv;
    char *val[MAX_VALUES];
    double num[MAX_VALUES]; /* NaN where the value is not a number */
    bool numeric;
} vary;

typedef struct run_row {
    int idx[SWEEP_MAX_VARY];     /* value index per varied key */
    char name[256];        /* folder name */
    char status[32];       /* ok, failed, killed */
    int exit_status;       /* exit status, or 128 + signal */
    char error[512];
    double wall_s, peak_MB, static_s, dynamic_s, nodes;
    int cached;            /* -1 unknown */
    double m[MAX_METRICS];
    double rel[MAX_METRICS];
} run_row;

typedef struct sweep {
    const char *scene;
    const char *sets[SWEEP_MAX_SETS];
    int nsets;
    vary v[SWEEP_MAX_VARY];
    int nvary;
    int metric[MAX_METRICS]; /* indices into METRICS */
    int nmetric;
    char out[1024];
    int threads;
    bool force, static_only, no_cache, quiet;
    run_row *rows;
    int nrows;
    bool any_rel;
} sweep;

/* Scene keys whose smaller value is the finer computation: -1; larger: 1; else 0. */
int sweep_finer_sign(const char *key);
/* The shortest name of varied key k that tells it from the others ("a", "dt_factor"). */
const char *sweep_short_key(const sweep *w, int k);
/* A label of a run's values for plots ("a=2e-4, tol=1e-8"), leaving out key skip (-1: none). */
void sweep_run_label(const sweep *w, const run_row *r, char *buf, size_t n, int skip);
/* DIR/plots/: each metric against wall time and against each varied key. */
err_code sweep_write_plots(const sweep *w, err_t *e);

#endif
