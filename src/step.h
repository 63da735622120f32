/* step.h: the dynamic state of the network and one damped-Verlet step (docs/model.md §5-6).
 *
 * One step from u_n:
 *   1. one pass over the rows computes, per node, the bond force of the intact bonds, the
 *      least-squares strain and its maximum principal value (only when fracture is on), and
 *      the tentative Verlet update u_{n+1} = 2 u_n - u_{n-1} + dt^2 (f - zeta v_n),
 *      v_n = (u_n - u_{n-1}) / dt (backward difference);
 *   2. bonds whose strain reaches eps_b at u_n are found (all of them, from the strains of
 *      pass 1, none applied until all are found);
 *   3. they break together: their forces and pre-stress leave the two end nodes, whose
 *      u_{n+1} is corrected by dt^2 times that change (Verlet is linear in f, so this is the
 *      step the new topology gives);
 *   4. driven hole-edge nodes are set to u0 + udot_r t_{n+1} r_hat.
 * Energy is kept in the discrete form that this scheme conserves exactly (docs/energy.md):
 * H = K + V of the pair (u_{n-1}, u_n), with the damping, drive and crack-face work and the
 * energy each cut takes out of H booked in the same discrete form, so the budget closes to
 * round-off at any dt.
 * So the breaking criterion is applied after every step, on the new state, before the next
 * force evaluation, exactly as docs/model.md §6 orders it, with one pass over memory instead of two.
 */
#ifndef RUPERT_STEP_H
#define RUPERT_STEP_H

#include <stdbool.h>
#include <stdint.h>

#include "lattice.h"
#include "material.h"
#include "scene.h"
#include "snap.h"

/* How often each part of the step ran: what `summary.json` reports as stage_counts. */
typedef struct step_counts {
    int64_t bond_forces;     /* force passes */
    int64_t inelastic_loads; /* steps whose breaks updated the constant pre-stress loads */
    int64_t strain;          /* strain passes (fracture on) */
    int64_t break_check;     /* bond checks (fracture on) */
    int64_t energy;          /* energy evaluations */
    int64_t drive;           /* drive updates */
} step_counts;

typedef struct step_state {
    lattice_t *lat;        /* the network, its bond states change as bonds break */
    size_t n;
    /* Every per-node array below is indexed by the plate's node number and padded (indices
     * -pad .. n + pad - 1, zero outside the plate), but backed by memory only over the nodes
     * this rank holds, [hold0, hold1), and pad nodes either side (window.h): all of them on
     * one rank. */
    double *ux, *uy;       /* u_n, m */
    double *uxp, *uyp;     /* u_{n-1}, m */
    double *fcx, *fcy;     /* total constant load per unit mass the integrator applies, m/s^2
                            * (NULL without prestress) */
    double *fex, *fey;     /* its crack-face part under crack_faces: study (NULL otherwise) */
    double *T, *e;         /* T*_i (Pa) and e_i, NULL without prestress */
    float *lam;            /* per-node maximum principal strain (the breaking measure) */
    size_t pad;
    size_t hold0, hold1;   /* the nodes this rank holds: its rows and two halo rows each side */

    size_t ndrive;         /* hole-edge nodes (of the whole plate; a rank moves its own) */
    size_t *drive;
    double *drive_x0, *drive_y0;  /* their displacement at t = 0, m */
    double *drive_rx, *drive_ry;  /* outward radial unit vectors */
    double *drive_fx, *drive_fy;  /* scratch: their u_{n-1} during a step, m */

    /* Edge loads of a boundary section in the dynamic stage (docs/model.md §4a): gripped
     * and traction-loaded edge nodes stay ordinary nodes; after the breaks of each step a
     * correction of u_{n+1} holds the gripped components at the grip's displacement or adds
     * dt^2 times the traction load, and the force m (correction) / dt^2 is the edge's. */
    size_t nedge;          /* gripped or traction-loaded edge nodes (of the whole plate) */
    size_t *edge;          /* their indices, in node order */
    int8_t *edge_side;     /* their edge (BOUNDARY_*) */
    uint8_t *edge_fix;     /* 0 traction, 1 held along one direction, 2 held */
    double *edge_bx, *edge_by;   /* held displacement at load scale 0, m */
    double *edge_gx, *edge_gy;   /* held displacement per unit load scale, m */
    double *edge_fdx, *edge_fdy; /* fix 1: the free direction */
    double *edge_tx, *edge_ty;   /* traction load per unit mass at full scale, m/s^2 */
    double *edge_px, *edge_py;   /* scratch: their u_{n-1} during a step, m */
    double ramp;           /* boundary.ramp (2 t c_r / L); 0: at full scale from the static stage */
    double edge_F[4][2];   /* force of each edge on the plate in the last step, N/m, plate frame */
    double *edge_t;        /* scratch: each edge node's work, damping and force terms of a step */

    /* parameters */
    double dt, zeta;       /* s, 1/s */
    double kn, kt, rho;    /* 1/s^2, 1/s^2, kg/m^3 */
    material_props mp;
    double udot;           /* m/s */
    double eps_b, scatter; /* breaking strain and its relative scatter */
    double eps_b_min;      /* the lowest breaking strain of any bond (derived_t) */
    uint64_t seed;
    double cr, L;          /* for normalised time */
    bool prestress, fracture, elastic, impact;
    crack_faces faces;

    /* the clock */
    int64_t step;          /* n */

    /* energy accounts, J/m (per metre of thickness) */
    double W_drive, W_damp, E_broken, W_faces_offset;
    double W_edges;        /* work of the boundary section's grips and tractions */
    double H0;             /* discrete energy K + V of the plate as struck (budget reference) */
    int64_t broken;        /* bonds broken so far */

    /* scratch, allocated once */
    double *row_acc;       /* nrows x 6 partial sums */
    float *row_lmax;       /* per row: largest breaking measure of pass 1 */
    double *wd;            /* per thread, WD_ARRAYS x wd_len: row scratch (step_impl.h) */
    size_t wd_len;
    uint64_t lsq_spans;    /* bit m: lattice_lsq_table[m].spans (the generic loops read a bit, not a byte) */
    double *prev;          /* u_{n-1} of the ends of breaking bonds, 4 per bond */
    size_t prev_cap;
    int nthreads, max_threads; /* threads of the next steps; the most the scratch holds */
    size_t *cand;          /* bonds that broke in the last step, in bond order */
    size_t last_breaks;
    size_t cand_cap;
    double *cand_strain;
    /* The break search of pass 1 (step_search_begin): its slices, each slice's count of
     * breaks so far, and whether pass 1 ran it this step. */
    int brk_slices;
    bool brk_fused;
    size_t brk_count[256];

    step_counts counts;
    double cut_book[3];    /* the last cut's energy terms: out of H, crack-face offsets of its two ends */

    /* The rows this rank steps (docs/scaling.md); all rows [0, nrows) on one rank.  Pass 1
     * runs over [pass0, pass1), the owned rows and one halo row each side; the break search
     * over [brk0, brk1), the bonds whose first end is in an owned row or in the halo row
     * below; the row sums and the energy over [own0, own1). */
    int rank, nranks;
    int own0, own1, pass0, pass1, brk0, brk1;
    int *rank_row0;        /* nranks + 1: each rank's first row (NULL on one rank) */
    size_t *rank_node0;    /* nranks + 1: each rank's first node */
    size_t *rank_acc0;     /* nranks + 1: each rank's first row-sum entry, E_TERMS per row */
    double *par_buf, *par_all; /* the step's outgoing and gathered records */
    size_t par_cap, par_all_cap;
    size_t *par_counts;    /* doubles each rank sent in the last gather */
    double par_halo_bytes; /* bytes this rank sent in halo exchanges */
    double par_seconds_halo, par_seconds_gather; /* wall time in halo exchanges, in the step's gathers */
} step_state;

/* Sets up the dynamic stage from the static solution (u0x, u0y may be NULL: at rest,
 * unstressed): excises the hole, finds the drive nodes, loads, at rest.  The state borrows
 * lat (which it modifies) and owns everything else.  T, e, u0x and u0y are read at the
 * nodes the state holds (all of them on one rank). */
err_code step_init(step_state *st, lattice_t *lat, const scene_t *s, const material_props *mp,
                   const double *T, const double *e, const double *u0x, const double *u0y,
                   err_t *e_out);
/* The same, with split: every rank of an MPI run calls it alike, the rows are split over
 * the ranks in contiguous blocks of about equal node counts, and each rank holds and steps
 * its own rows, with halos of two rows each side (docs/scaling.md).  One rank, or split
 * false: step_init.  ERR_DECOMPOSE when a rank would get fewer than two rows.  Collective. */
err_code step_init_ranks(step_state *st, lattice_t *lat, const scene_t *s, const material_props *mp,
                         const double *T, const double *e, const double *u0x, const double *u0y,
                         bool split, err_t *e_out);
void step_free(step_state *st);

/* Bytes the dynamic stage holds: its own arrays (padding included, drive and scratch) plus
 * the lattice arrays it reads (positions, row index, bond states, mask, flag). */
size_t step_state_bytes(const step_state *st);
/* Threads for the next steps, 1 to the OpenMP maximum at step_init (clamped).  The results
 * do not depend on it, so a caller may change it between any two steps. */
void step_set_threads(step_state *st, int n);

/* A per-row array rs (nrows doubles) of which each rank filled its own rows [own0, own1):
 * afterwards every rank has every row's entry, to be summed in row order (the final sums
 * of run.c: the one-rank bits with no gather of the plate).  Collective; a no-op on one rank. */
void step_rows_share(const step_state *st, double *rs);

/* Advances one step; *nbrk gets the number of bonds that broke in it (listed in bond order
 * until the next step: step_break_record).  When energy is true, *energy_out gets the
 * series sample of the new state (step_energy). */
err_code step_advance(step_state *st, bool energy, series_rec *energy_out, size_t *nbrk, err_t *e);
/* The series sample of the current pair (u_{N-1}, u_N), N = st->step: discrete energy
 * K + V, spring energy and U at u_N, the work accounts and the budget residual
 * (K + V + W_damp + E_broken) - (H0 + W_drive + W_faces + W_edges), all J/m, and the
 * edges' forces of the step that reached it. */
void step_energy(step_state *st, series_rec *out);

/* Breaks bond b now, between steps, exactly as a break in a step does (loads of both ends,
 * the energy it takes out booked): for tests and hand-made cracks. */
void step_break_bond(step_state *st, size_t b);

/* Record q (< *nbrk) of the last step's breaks, which happened at step `step`. */
void step_break_record(const step_state *st, size_t q, int64_t step, break_rec *r);

/* The scale of the boundary section's loads at step n: 1 with boundary.ramp 0 (applied in
 * the static stage), else min(1, t_n / ramp) in normalised time. */
double step_load_scale(const step_state *st, int64_t n);

/* Normalised time 2 t c_r / L of step n. */
double step_tn(const step_state *st, int64_t n);

/* Central velocity estimate at u_n, (u_n - u_{n-1}) / dt for snapshots, m/s: of the nodes
 * the rank owns (all of them on one rank). */
void step_velocity(const step_state *st, double *vx, double *vy);

/* Total mechanical energy check helpers for tests: momentum of the free nodes (kg m/s per m),
 * on one rank. */
void step_momentum(const step_state *st, const uint8_t *select, double *px, double *py);

/* The nodes this rank owns, [*lo, *hi): all of them on one rank. */
void step_own_nodes(const step_state *st, size_t *lo, size_t *hi);

/* Writes the snapshot of step st->step into run.h5 at path (docs/output.md): the fields
 * ux, uy, vx, vy, sigma_max, sigma_min, sigma_angle (plate frame, stresses at u_n from mp),
 * bond_state, the attributes step, t, tn, V0 and the restart point (step_save).  Every
 * rank of an MPI run calls it and writes its own nodes, in slabs of rows, through HDF5's
 * MPI-IO driver (snap_par_begin); f is rank 0's handle of the file, NULL on the others.
 * A snapshot that fails is removed, and the file keeps the others. */
err_code step_snapshot(const step_state *st, const material_props *mp, snap_file *f, const char *path,
                       double V0, err_t *e);

/* What a snapshot of a state reads, copied, so that another thread writes it while the
 * state steps on (run.h5's writer, writer.h): a step_state whose arrays u_n, u_{n-1}, the
 * constant loads (fcx, fcy, fex, fey, those the state has) and whose lattice's bond states
 * and masks are copies of the nodes [0, n), the rest (scalars, the lattice's tables, the
 * eigenstrain, which do not change while it steps) shared with the state.  One rank only.
 * step_snapshot takes &fz->st as it takes the state. */
typedef struct step_frozen {
    step_state st;
    lattice_t lat;
    void *buf;  /* the copies, reused from one snapshot to the next */
    size_t cap; /* bytes of buf */
} step_frozen;
/* Bytes of the copy of st: 4 float64 a node for u_n and u_{n-1}, 2 or 4 more for the loads,
 * 3 bond states and a mask byte. */
size_t step_frozen_bytes(const step_state *st);
err_code step_freeze(const step_state *st, step_frozen *fz, err_t *e);
void step_frozen_free(step_frozen *fz);

/* Writes / reads the complete state (restart point) as datasets and attributes of group;
 * writing is collective in a ranks' session of the file, each rank its own nodes. */
err_code step_save(const step_state *st, snap_file *f, const char *group, err_t *e);
err_code step_load(step_state *st, const char *h5path, int64_t step, err_t *e);

/* A numeric attribute of a group of an HDF5 file (restart bookkeeping). */
err_code step_read_attr(const char *path, const char *group, const char *name, double *v, err_t *e);

#endif
