/* paper.h: the study's workflow (`rupert paper`): the six cases of scenes/paper/ run or
 * reused, every figure panel of docs/model.md §11, two movies and a summary table.
 * Implements docs/paper.md. */
#ifndef RUPERT_STUDY_PAPER_H
#define RUPERT_STUDY_PAPER_H

#include <stdbool.h>

#include "error.h"

#define PAPER_MAX_SETS 128

/* What to make, and how.  paper_defaults() gives every default. */
typedef struct paper_opts {
    const char *out;        /* output folder; NULL: outputs/paper-<crack-face reading> */
    const char *scenes;     /* folder of case1.yaml .. case6.yaml; NULL: scenes/paper when
                             * it is there, else the source tree's */
    const char *sets[PAPER_MAX_SETS]; /* KEY=VALUE overrides of every case */
    int nsets;
    unsigned items;         /* bit k: item k of paper_item_name(); 0 is never asked for */
    bool force;             /* run every needed case again */
    int threads;            /* OpenMP threads of each run; 0: the run's own default */
    const char *gl;         /* GL backend of the bond-level movie; NULL: the scene's */
} paper_opts;

void paper_defaults(paper_opts *o);

/* The items (fig1 .. fig9, movie, bonds, summary): the name of item k, NULL past the last;
 * the index of a name, -1 when it is none. */
const char *paper_item_name(int k);
int paper_item_index(const char *name);

/* Runs the workflow into o->out.  Progress lines go through report_log.  A case that fails is
 * the error of its run (its id from the run's log, the log's end on stderr); a case folder
 * holding another scene's run is ERR_OUTPUT_EXISTS unless o->force. */
err_code paper_make(const paper_opts *o, err_t *e);

#endif
