/* sweep.h: a scene run over a grid of values (`rupert sweep`), with the accuracy and cost of
 * each run measured.  Implements docs/accuracy.md, rupert sweep. */
#ifndef RUPERT_STUDY_SWEEP_H
#define RUPERT_STUDY_SWEEP_H

#include <stdbool.h>

#include "error.h"

#define SWEEP_MAX_VARY 4
#define SWEEP_MAX_SETS 128

/* What to run and measure.  sweep_defaults() gives every default. */
typedef struct sweep_opts {
    const char *scene;                      /* the scene file every run starts from */
    const char *vary[SWEEP_MAX_VARY];       /* "KEY=V1,V2,...", the first the outer loop */
    int nvary;
    const char *sets[SWEEP_MAX_SETS];       /* KEY=VALUE overrides of every run */
    int nsets;
    const char *metrics;                    /* "NAME,GROUP,..."; NULL: STATIC,SOLVER with
                                             * static_only, else STATIC,SOLVER,FRACTURE,ENERGY */
    const char *out;                        /* NULL: outputs/sweep-<scene name> */
    int threads;                            /* OpenMP threads of each run; 0: the run's own */
    bool force;                             /* replace an earlier sweep in out */
    bool static_only;                       /* stop every run after the static stage */
    bool no_cache;                          /* every run solves its static stage */
    bool quiet;                             /* no progress lines */
} sweep_opts;

void sweep_defaults(sweep_opts *o);

/* Runs the sweep: DIR/sweep.csv, DIR/plots/, DIR/crack_angles.csv with CRACKS.  Bad options
 * or a base scene that does not load are errors before any run (ERR_CLI, the scene's id,
 * ERR_OUTPUT_EXISTS); a run that fails is a row and the sweep goes on; an interrupted run
 * ends the sweep with ERR_INTERRUPTED after its row is written. */
err_code sweep_run(const sweep_opts *o, err_t *e);

#endif
