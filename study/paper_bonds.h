/* paper_bonds.h: the bond-level movie of `rupert paper` (docs/paper.md) and the file helpers
 * the workflow shares. */
#ifndef RUPERT_STUDY_PAPER_BONDS_H
#define RUPERT_STUDY_PAPER_BONDS_H

#include "analysis.h"

/* What the bond-level movie showed. */
typedef struct paper_bonds_result {
    double box[4];        /* window x0, y0, x1, y1, plate frame, m */
    int64_t step0, step1; /* first and last frame step */
    int frames;           /* frames rendered */
    size_t bonds;         /* bonds drawn in the window */
    size_t broken;        /* of which broken by the last frame */
    size_t mismatched;    /* window breaks of the re-run that the run's log has at another step */
    int64_t restart_step; /* snapshot the re-run started from (0: the start) */
    double seconds;       /* re-run and rendering, s */
} paper_bonds_result;

/* The bond-level movie of one branching window of a finished run (docs/model.md §8): the window is
 * a box of 16 a around the first branch point of the chain the analysis sequence follows
 * (else a micro-branch of it, else the sequence window).  The run is continued from its
 * latest snapshot before the window's first break, in WORK_DIR (an empty folder, cleared
 * afterwards), with the static solution from CACHE_DIR, to the window's last break, and
 * every step is drawn: intact bonds gray, broken white, bonds broken since the previous
 * frame marked, failure order numbers, over the maximum principal stress (colours saturate
 * at E eps_b / (rho c_r^2)).  Writes STEM.mp4, STEM.png (the last frame) and STEM.csv
 * (label, bond, step, tn, x_mm, y_mm). */
err_code paper_bond_movie(const char *run_dir, const analysis_t *a, const analysis_input *in,
                          const char *cache_dir, const char *work_dir, const char *stem,
                          const char *gl, paper_bonds_result *res, err_t *e);

/* DIR/NAME.pdf holding the image of DIR/NAME.png at 200 dpi (for the GL-rendered panels). */
err_code paper_png_to_pdf(const char *png, const char *pdf, err_t *e);

/* Copies a file (to a temporary name, then renamed). */
err_code paper_copy(const char *from, const char *to, err_t *e);

/* Removes a folder and everything in it; missing is fine. */
void paper_rmtree(const char *dir);

#endif
