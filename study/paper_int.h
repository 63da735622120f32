/* paper_int.h: the state the paper workflow (paper.c) and its panels (paper_panels.c) share.
 * Implements docs/paper.md. */
#ifndef RUPERT_STUDY_PAPER_INT_H
#define RUPERT_STUDY_PAPER_INT_H

#include <stdio.h>

#include "analysis.h"
#include "paper.h"
#include "paper_bonds.h"
#include "scene.h"

#define NCASE 6
#define CASE(k) (1u << ((k) - 1))
#define ALL_CASES 0x3fu

typedef struct paper {
    char dir[1024];
    char scenes[1024];
    const char *const *sets;
    int nsets;
    bool force;
    int threads;
    const char *gl;
    unsigned want;       /* items asked for, bit per paper_items[] entry */
    scene_t sc[NCASE];
    char *yaml[NCASE];   /* resolved scene text, as `rupert run` stores it */
    char path[NCASE][1100];
    char cdir[NCASE][1100];
    double work[NCASE];  /* node-steps of the dynamic stage */
    bool loaded[NCASE];
    analysis_input in[NCASE];
    analysis_t an[NCASE];
    double t0;
    double done_work, done_wall; /* of the cases run so far: the measured rate */
    double pending;      /* estimated seconds still to go */
    FILE *timing;
    int started, reused;
    fragment_line line;  /* 1/b against A_mean, once fig9 is drawn */
    bool have_line;
    paper_bonds_result bonds;
    bool have_bonds;
} paper;

/* Every item the workflow makes, with the cases it needs (docs/model.md §11). */
typedef struct paper_item {
    const char *id;
    unsigned cases;
    const char *what;
    err_code (*make)(paper *p, err_t *e);
} paper_item;

extern const paper_item paper_items[];
extern const int paper_nitems;

#endif
