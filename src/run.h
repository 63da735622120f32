/* run.h: a scene from start to end: static stage, dynamic stage, outputs on a schedule.
 * Implements docs/architecture.md, Data flow; docs/output.md. */
#ifndef RUPERT_RUN_H
#define RUPERT_RUN_H

#include <signal.h>
#include <stdbool.h>
#include <stdint.h>

#include "derive.h"
#include "lattice.h"
#include "prestress.h"
#include "scene.h"
#include "step.h"

/* What the time loop hands to a frame consumer (the renderer, wired by the CLI).  All
 * pointers are valid during the call only; fields are in the computational frame. */
typedef struct run_frame {
    const step_state *st;             /* u_n, the eigenstrain (the stresses' input, field.h) */
    const lattice_t *lat;             /* the bond states as of step */
    const material_props *mp;         /* the stresses' elastic constants */
    const break_rec *new_breaks;      /* bonds broken since the previous frame */
    size_t n_new_breaks;
    int64_t step;
    int row0, row1;                   /* the rows whose u is valid (with a halo row either side): this rank's own */
    int64_t snapshot_step;            /* the latest snapshot of run.h5, at or before step (a
                                         snapshot precedes a frame of its step); -1: none yet */
    double t, tn;
} run_frame;

typedef struct run_hooks {
    void *ctx;
    int frame_every; /* steps between frames; 0: no frames */
    /* Every rank of an MPI run calls frame with its own rows' state; no state is gathered
     * for it (the consumer computes what it shows, field.h, and reduces the ranks' rows
     * itself). */
    err_code (*frame)(void *ctx, const run_frame *fr, err_t *e);
    /* Whether the frame consumer falls behind (may be NULL).  While it does, the time loop
     * steps on one thread fewer (at least one), leaving a core to the frames; results do
     * not depend on the thread count. */
    bool (*frame_behind)(void *ctx);
    /* Called once, after the static stage and its checks and before the first file is
     * written into out_dir (may be NULL): a run refused before it leaves the folder as it
     * was. */
    err_code (*outputs)(void *ctx, const scene_t *s, err_t *e);
    /* Progress: called about every half second and at the end (may be NULL). */
    void (*progress)(void *ctx, const char *stage, int64_t done, int64_t total, double tn,
                     int64_t broken);
} run_hooks;

typedef struct run_opts {
    const char *out_dir;    /* existing, empty folder */
    const char *cache_dir;  /* static-solution cache (NULL: none) */
    const char *scene_yaml; /* resolved scene text, stored in the HDF5 files */
    bool static_only;       /* --stage static */
    const char *restart_h5; /* continue from this file's snapshot ... */
    int64_t restart_step;   /* ... at this step */
    bool restart_in_place;  /* restart_h5 is out_dir/run.h5: continue it there, appending
                             * (later snapshots and rows are dropped first) */
    volatile sig_atomic_t *stop; /* set to non-zero to stop after the current step */
    run_hooks hooks;
} run_opts;

/* The time loop's events, in table order (src/run.c: one row each, {trigger, action}). */
enum {
    RUN_EV_SNAPSHOT, /* before the step: a snapshot group of run.h5, at the listed steps and at the end */
    RUN_EV_SERIES,   /* after it: a /series row, every dynamics.series_every steps and the last */
    RUN_EV_BREAKS,   /* after it: the step's breaks into /breaks and the next frame */
    RUN_EV_FRAME,    /* before it: a frame to the hooks, every frame_every steps and at the end */
    RUN_EV_FLUSH,    /* after it: the tables to disk, every 2 s of wall time */
    RUN_EV_PROGRESS, /* after it: the progress hook, every 0.5 s and at the end */
    RUN_EV_STOP,     /* after it: the stop flag ends the loop */
    RUN_NEVENTS
};

/* The stage_counts name of event k ("snapshot", "series", "frame"), NULL for the events
 * summary.json does not count. */
const char *run_event_name(int k);

/* The largest energy budget residual (|residual| over the energy scale: U0 with prestress)
 * a run may reach.  Round-off keeps it near 1e-13 (docs/energy.md); past the bound the
 * fields are no longer a solution of the model, and the run fails as NONFINITE. */
#define RUN_BUDGET_MAX 1e-6

/* The checks of one energy record: ERR_NONFINITE when an energy is not finite or the budget
 * residual over scale passes RUN_BUDGET_MAX; *rel gets |residual| / scale (0 when not
 * finite). */
err_code run_check_energy(const series_rec *rec, double scale, double *rel, err_t *e);

/* Stage counts of the whole run, stage name to number of times it ran. */
typedef struct run_counts {
    step_counts step;
    int64_t stress_field;
    int64_t event[RUN_NEVENTS]; /* times each event ran */
    int64_t frame_lent; /* steps on one thread fewer, while the frames fell behind */
    int64_t writer_lent; /* steps on one thread fewer, while run.h5's writer wrote (writer.h) */
} run_counts;

typedef struct run_result {
    size_t nodes, bonds;
    int ranks, threads;     /* MPI ranks of the run, OpenMP threads of each */
    derived_t der;          /* the scene's derived numbers: wave speeds, k_n, k_t, dt, ... */
    prestress_t ps;
    bool dynamic;
    int64_t steps;
    double t_end;
    int64_t broken;
    double seconds_static, seconds_dynamic;
    /* Rank 0's dynamic stage split (docs/scaling.md): in the halo exchanges, in the gathers of
     * the steps' records and of the plate for the outputs, writing outputs (snapshots, series,
     * break log, frames); and the halo bytes all ranks send per step. */
    double seconds_halo, seconds_gather, seconds_output, halo_bytes_per_step;
    /* On one rank, run.h5's writer thread (writer.h): of seconds_output the time the loop
     * waited for it (and how often), the writer's own time, the loop's time copying states
     * for it, and the bytes of one copy. */
    double seconds_output_wait, seconds_writer, seconds_snapshot_copy;
    int64_t output_waits;
    size_t snapshot_copy_bytes;
    double node_steps_per_second;
    double U0, U1, Us0, Us1; /* stored and spring energy at the start and the end, J/m */
    double budget_residual;  /* largest |residual| / U0 over the run */
    run_counts counts;
    bool interrupted;
    size_t peak_bytes_static;  /* the process's peak resident memory after the static stage */
    size_t peak_bytes_dynamic; /* and after the dynamic stage (0: not run) */
} run_result;

/* Runs the scene into opts->out_dir: static.h5 (unless output.static_h5 is false),
 * run.h5 when the scene has dynamics, summary.json.  Returns the first error; outputs
 * written so far stay valid (HDF5 files are flushed and closed, summary.json says how far
 * the run got). */
err_code run_scene(const scene_t *s, const run_opts *o, run_result *r, err_t *e);
void run_result_free(run_result *r);

/* Writes the summary.json sections "static", "dynamic" and "memory" and the top-level keys. */
err_code run_write_summary(const scene_t *s, const run_result *r, const char *dir, err_t *e);

/* Writes the summary.json section "memory": the peaks after the static and the dynamic
 * stage, and the process's peak so far (`peak_bytes`, with the outputs written after the
 * dynamic stage once called last) per node. */
err_code run_write_memory(const run_result *r, const char *dir, err_t *e);

#endif
