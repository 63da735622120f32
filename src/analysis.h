/* analysis.h: the measurements of docs/model.md §8 on one run, written as CSV, HDF5 and the
 * "analysis" section of summary.json; and the comparisons across runs.
 *
 * Units: areas in m^2 inside the structs (mm^2 in files and the summary, as the names say),
 * lengths in m (mm in files), speeds in units of c_r, times normalised as 2 t c_r / L.
 */
#ifndef RUPERT_ANALYSIS_H
#define RUPERT_ANALYSIS_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "crack.h"
#include "error.h"
#include "fragment.h"
#include "lattice.h"
#include "scene.h"
#include "snap.h"
#include "summary.h"
#include "tips.h"

/* Tracks drawn in crack_speed_traces. */
#define ANALYSIS_MAX_TIPS 8

/* Options; the zero value of each field means its default. */
typedef struct analysis_opts {
    double min_fragment_area; /* A_min, m^2 (2e-6) */
    int speed_window;         /* bonds in the sliding speed window (10) */
    int chains;               /* longest chains traced when none is picked (4) */
    int nc_points;            /* radii on the N_c grid, 2r/L = (k + 1/2)/nc_points (30) */
    double micro_max;         /* m: side clusters shorter than this are micro-branches (10 a) */
    bool have_at;             /* analyse the state at normalised time `at` (else the last) */
    double at;
    bool have_chain;          /* pick the chain nearest (chain_x, chain_y), plate frame, m */
    double chain_x, chain_y;
    bool have_window;         /* sequence window x0, y0, x1, y1, plate frame, m (else one */
    double window[4];         /* 2 mm box on the first chain, around its first negative speed) */
    bool no_pattern;          /* skip the labels of the fragment pattern's pixels (no figures) */
    size_t break_slab;        /* break records read at once (0: 65,536) */
} analysis_opts;

/* Everything a run supplies.  Loaded by analysis_load, or built by hand (tests).  The bond
 * states come from state0 when it is set, else row by row from h5: the analysis never holds
 * a per-node array of the whole plate (docs/analysis.md, "Memory"). */
typedef struct analysis_input {
    char name[128];           /* run name, for legends */
    scene_t scene;
    lattice_t lat;            /* the hole removed: NODE_REMOVED, or the removed list of a
                                 lattice of rows (lattice_create_rows) */
    uint8_t *state0;          /* 3 n bond states after the hole excision, before any break, or
                                 NULL: lattice/bond_state0 of h5 */
    char h5[1100];            /* run.h5 (analysis_load) */
    break_rec *breaks;        /* in break order, or NULL: /breaks of h5, read in slabs */
    size_t nbreaks;           /* records of the log */
    series_rec *series;
    size_t nseries;
    double cr;                /* Rayleigh speed, m/s */
    double dt;                /* time step, s */
} analysis_input;

/* Reads RUN_DIR/run.h5 (scene, the lattice's rows, the removed nodes, the length of the
 * break log, series; the bond states are read again row by row and the break log in slabs
 * by analysis_run).  A run interrupted part way is
 * fine: whatever the log holds is analysed.  Free with analysis_input_free. */
err_code analysis_load(const char *run_dir, analysis_input *in, err_t *e);
void analysis_input_free(analysis_input *in);
/* Records [lo, lo + count) of the input's break log into buf (count records): from
 * in->breaks when it is set, else from /breaks of in->h5. */
err_code analysis_read_breaks(const analysis_input *in, size_t lo, size_t count, break_rec *buf, err_t *e);
/* Break records read at once (4.7 MB). */
#define ANALYSIS_BREAK_SLAB 65536

/* Results of one run.  Owns every array; free with analysis_free. */
typedef struct analysis_t {
    double tn;                /* normalised time analysed */
    size_t nbreaks;           /* breaks up to tn */
    double t_last_break;      /* normalised time of the last break up to tn (NaN: none) */
    double A_min;             /* m^2 */

    fragment_set frag;        /* label NULL: the labeller keeps no per-node array */
    size_t frag_bytes;        /* the most bytes the labeller held (fragment_stream_stats) */
    size_t frag_provisional;  /* its provisional labels */
    int pat_w, pat_h;         /* the fragment pattern: pixels across and up (0: not made) */
    long *pat_label;          /* fragment of each pixel's node, row 0 at the top, -1: none */
    size_t retained, excluded;
    double *areas;            /* retained areas, m^2 (retained entries) */
    fragment_fit fit;         /* on the retained areas */
    bool fit_ok;

    size_t nhist;             /* fragment counts through time: at 0, after each break that
                                 changes a count, and after the last break */
    double *hist_tn;
    size_t *hist_all, *hist_retained;

    size_t nr;                /* N_c grid */
    double *r;                /* m */
    int *nc, *nc_all;

    crack_net net;
    size_t nsel;              /* chains traced for the speed plots */
    long sel[SCENE_MAX_CHAINS];
    crack_speed *sp_single[SCENE_MAX_CHAINS], *sp_window[SCENE_MAX_CHAINS], *sp_tip[SCENE_MAX_CHAINS];
    size_t n_single[SCENE_MAX_CHAINS], n_window[SCENE_MAX_CHAINS], n_tip[SCENE_MAX_CHAINS];

    /* consecutive-bond speeds of every chain (v / c_r) */
    size_t n_speeds;          /* all pairs */
    size_t n_simultaneous;    /* pairs broken in the same step (infinite apparent speed) */
    double v_median, v_p95;   /* over the finite speeds */
    double frac_above_cr;     /* v > 1, the simultaneous pairs included */
    double frac_negative;     /* v < 0 */

    /* crack tips (src/tips.h) and their least-squares speeds */
    tips_t tips;
    size_t ntip;              /* the tracks reported: primary, at least 10 a long, farthest first */
    long tip[ANALYSIS_MAX_TIPS];
    tip_speed *tip_sp[ANALYSIS_MAX_TIPS];
    size_t n_tip_sp[ANALYSIS_MAX_TIPS];
    size_t tip_tracks;        /* primary tracks at least 10 a long (all, not only those reported) */
    size_t tip_points;        /* their speeds */
    double tip_median, tip_p95, tip_max;  /* over those speeds, v / c_r */
    double tip_frac_above_cr, tip_frac_negative;
    double tip_u_median;      /* median standard error, v / c_r */

    double window[4];         /* the sequence window, plate frame, m */
    long seq_chain;           /* chain the sequence follows, -1 */
    crack_seq *seq;
    size_t nseq;
} analysis_t;

/* Runs every measurement on in with options o.  c_r, L and A0 come from in. */
err_code analysis_run(const analysis_input *in, const analysis_opts *o, analysis_t *a, err_t *e);
void analysis_free(analysis_t *a);

/* The "analysis" section as one JSON object (keys: fragments, fragments_excluded,
 * A_mean_mm2, b_per_mm2, alpha, R2, primary_cracks, branches, micro_branches,
 * v_over_cr_median, v_over_cr_p95, frac_v_above_cr, frac_v_negative, t_last_break, Nc, and
 * a few more).  key as for json_obj_begin. */
void analysis_summary_json(const analysis_t *a, const analysis_input *in, json_buf *j, const char *key);

/* Writes OUT_DIR (created) /TABLE.csv for every table, OUT_DIR/analysis.h5 (one group per table, one dataset
 * per column), and the "analysis" section of SUMMARY_DIR/summary.json (summary_dir NULL:
 * not written).  Overwrites earlier analysis files. */
err_code analysis_write(const analysis_t *a, const analysis_input *in, const char *out_dir,
                        const char *summary_dir, err_t *e);

/* Across runs: 1/b against A_mean (both in mm^2) with its least-squares line, and CSVs in
 * out_dir: fig9_collapse.csv (run, A/A_mean, P), fig9_inv_b_vs_Amean.csv, fig4_Nc_runs.csv,
 * fig6_energy_runs.csv.  Runs without a fit are left out of the line. */
err_code analysis_compare(const analysis_t *const *runs, const analysis_input *const *ins, size_t n,
                          const char *out_dir, fragment_line *line, err_t *e);

#endif
