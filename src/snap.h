/* snap.h: rupert's HDF5 files (static.h5, run.h5): writing as a run goes, reading back for
 * analysis, rendering and restart.  The schema is docs/output.md.
 *
 * run.h5 layout (every length n = nodes, 3n = bond slots, positions in the plate frame,
 * metres from the plate centre):
 *   /                   attributes: every scene parameter (dotted names), derived constants
 *                       (c_l, c_s, c_r, k_n, k_t, dt, L, a), "scene_yaml" (the resolved scene)
 *   /lattice/x, y       float64 [n]      reference node positions
 *   /lattice/bond_i, bond_j  int64 [3n]  end nodes of each bond slot (-1 where absent)
 *   /lattice/bond_state0     uint8 [3n]  state after hole excision (BOND_* of lattice.h)
 *   /lattice/node_id    int64 [n]        0 .. n-1: the point-cloud connectivity of the XDMF sidecar
 *   /lattice/xy         float64 [n, 2]   x and y side by side: a virtual dataset (no storage)
 *   /breaks             compound, extendible, one row per broken bond (break_rec below)
 *   /series             compound, extendible, one row per series sample (series_rec below)
 *   /snapshots/NNNNNN   group per snapshot (NNNNNN = step), attributes step, t, tn, V0:
 *       ux, uy, vx, vy            float64 [n]  displacement (m), velocity (m/s)
 *       sigma_max, sigma_min      float32 [n]  principal residual stresses, Pa
 *       sigma_angle               float32 [n]  angle of sigma_max to the plate x axis, rad
 *       bond_state                uint8 [3n]
 *       state/                    the rest of the restart point (step_save): ux_prev, uy_prev,
 *                                 fcx, fcy, fex, fey, and ux, uy on a rotated lattice
 */
#ifndef RUPERT_SNAP_H
#define RUPERT_SNAP_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "derive.h"
#include "error.h"
#include "lattice.h"

/* One broken bond. */
typedef struct break_rec {
    int64_t bond;  /* bond id 3 i + k */
    int64_t i, j;  /* end nodes */
    int64_t step;  /* step at which it broke */
    double t;      /* time, s */
    double tn;     /* normalised time 2 t c_r / L */
    double x, y;   /* bond midpoint, plate frame, m from the centre */
    double strain; /* the maximum principal bond strain that broke it */
} break_rec;

/* One row of the time series (energies per metre of thickness, J/m). */
typedef struct series_rec {
    int64_t step;
    double t, tn;
    int64_t broken;     /* bonds broken so far */
    double U;           /* stored elastic (residual) strain energy, docs/model.md §7 */
    double U_spring;    /* spring energy of intact bonds, docs/model.md §7 */
    double V;           /* network potential: bond energies + potential of constant loads */
    double K;           /* kinetic energy */
    double W_drive;     /* work done by the driven hole edge */
    double W_damp;      /* energy removed by damping */
    double E_broken;    /* energy carried off by broken bonds (jump of V at breaks) */
    double W_faces;     /* work of the extra crack-face loads (crack_faces: study) */
    double W_edges;     /* work of the boundary section's grips and tractions, J/m */
    double F_edge[4][2]; /* force of each edge (top, bottom, left, right) on the plate, x and y
                          * in the plate frame, N/m, in the step that reached this row */
    double residual;    /* (V + K + W_damp + E_broken) - (V0 + W_drive + W_faces + W_edges), J/m */
} series_rec;

/* A snapshot's scalar header. */
typedef struct snap_info {
    int64_t step;
    double t, tn;
} snap_info;

/* --- writing -------------------------------------------------------------------------- */

typedef struct snap_file snap_file; /* an HDF5 file open for writing; opaque */
typedef enum { SNAP_F64 = 0, SNAP_F32 = 1, SNAP_U8 = 2, SNAP_I64 = 3, SNAP_I32 = 4, SNAP_NONE = -1 } snap_type;

/* Creates path (which must not exist: callers decide about overwriting).  */
err_code snap_create(snap_file **f, const char *path, err_t *e);
/* Opens an existing file to add to it (a restarted run continues its own copy). */
err_code snap_open_rw(snap_file **f, const char *path, err_t *e);
/* Closes (flushes first); NULL is a no-op.  Safe to call on a file after an error. */
err_code snap_close(snap_file *f, err_t *e);
/* Flushes everything written so far to disk: an interrupted run keeps it.  Every write
 * first holds the disk space it needs: on a full disk it fails whole with ERR_DISK_FULL,
 * naming the disk and what the file holds, and the file opens as its last flush left it. */
err_code snap_flush(snap_file *f, err_t *e);
/* Removes the group or dataset at path, if there (an unfinished snapshot). */
err_code snap_remove(snap_file *f, const char *path, err_t *e);

/* Attributes of the root group. */
err_code snap_attr_f64(snap_file *f, const char *name, double v, err_t *e);
err_code snap_attr_i64(snap_file *f, const char *name, int64_t v, err_t *e);
err_code snap_attr_str(snap_file *f, const char *name, const char *v, err_t *e);
/* The root attributes static.h5 and run.h5 both carry: the resolved scene text
 * (scene_yaml); every scene value under its dotted name with its own type (float64, int64,
 * uint64 for fracture.seed, a boolean as the int8 enum {FALSE, TRUE} that h5py reads as
 * bool, a string without YAML quotes, a float64 array for lists); each section's on flag
 * as a boolean ("fracture"); the derived constants c_l, c_s, c_r (m/s), k_n, k_t (1/s^2),
 * dt (s), L and a (m). */
err_code snap_write_scene(snap_file *f, const scene_t *s, const derived_t *d, const char *yaml,
                          err_t *e);
/* The unit of a dataset rupert writes, by its path ("snapshots/000120/vx" -> "m/s"; "1" for
 * a pure number): what snap_write stores as the dataset's `units` attribute. */
const char *snap_unit(const char *path);
/* Attributes of a group given by path (created with its parents if absent). */
err_code snap_group_attr_f64(snap_file *f, const char *group, const char *name, double v, err_t *e);
err_code snap_group_attr_i64(snap_file *f, const char *group, const char *name, int64_t v, err_t *e);

/* A 1-D dataset at path ("static/ux", "snapshots/000120/ux"), parent groups created.
 * Large float fields are chunked and compressed (shuffle + gzip 1) only when compress is
 * true; otherwise stored contiguous for speed. */
err_code snap_write(snap_file *f, const char *path, snap_type t, const void *data, size_t n,
                    bool compress, err_t *e);
/* A snapshot's fields, written in parts (each rank of an MPI run its own nodes, each part a
 * slab of rows): chunks of SNAP_FIELD_CHUNK elements, shuffled and deflated (level 1), the
 * layout snap_write gives with compress.  In a file of one rank, a part of whole chunks
 * (from a chunk's start to a chunk's end or the dataset's) is compressed on every thread
 * and written chunk by chunk; any other part goes through HDF5's filters.  On a file of a ranks' session (snap_par_begin)
 * every call is collective: every rank makes it, with the same path, type and length, and
 * as many snap_field_write calls as the others (count 0 for none). */
#define SNAP_FIELD_CHUNK 16384
typedef struct snap_field snap_field; /* an open field; opaque */
/* Creates dataset path of n elements (replacing one there), with its units attribute. */
err_code snap_field_create(snap_file *f, const char *path, snap_type t, size_t n, snap_field **d,
                           err_t *e);
/* Writes its elements [lo, lo + count) from data (count elements of its type). */
err_code snap_field_write(snap_field *d, size_t lo, size_t count, const void *data, err_t *e);
/* Closes it (collective too); NULL is a no-op. */
void snap_field_close(snap_field *d);

/* A session in which every rank of an MPI run has the file open, to write its own rows of a
 * snapshot: rank 0 holds `bytes` of disk for its start (as every write does, snap_flush), closes
 * its own handle f (flushing its tables) and every rank opens path through HDF5's MPI-IO
 * driver into *pf, with collective transfers.  Collective; f is rank 0's handle (NULL on
 * the others, which have none).  On one rank *pf is f and nothing else happens.  An error
 * on any rank fails every rank (ERR_RANKS on the others), and f stays open. */
err_code snap_par_begin(snap_file *f, const char *path, long long bytes, snap_file **pf, err_t *e);
/* Ends it: closes *pf on every rank, and rank 0 opens f again.  Collective. */
err_code snap_par_end(snap_file *f, snap_file *pf, err_t *e);

/* Holds `bytes` of disk past the end of f for what is written next (`what` names it in the
 * error), in a ranks' session, where rank 0 holds it for every rank's writes (the others do
 * nothing): the caller gives the bytes of all ranks' parts.  Not collective; its outcome is
 * rank 0's until snap_agree.  Outside a session nothing: each write holds its own disk. */
err_code snap_reserve(snap_file *f, long long bytes, const char *what, err_t *e);
/* In a ranks' session, collective: every rank learns whether any rank's rc failed, and a
 * rank whose own rc is ERR_OK gets ERR_RANKS then.  Called after every call that can fail on
 * one rank and before the next collective call, so that no rank waits in a collective call
 * that a failed rank never makes.  On one rank it returns rc. */
err_code snap_agree(snap_file *f, err_code rc, err_t *e);
/* One of a run of calls that every rank makes whatever the others' outcome (each is
 * collective in a ranks' session), agreed on after the run: `call` names its error E, which
 * is e until rc holds a failure and a scratch record after it, so that rc and e keep the
 * first failure. */
#define SNAP_KEEP(rc, call)                                                                                   \
    do {                                                                                                      \
        err_t snap_keep_e_ = {0};                                                                             \
        err_t *E = (rc) ? &snap_keep_e_ : e;                                                                  \
        err_code snap_keep_r_ = (call);                                                                       \
        if (!(rc))                                                                                            \
            (rc) = snap_keep_r_;                                                                              \
    } while (0)

/* An [n, 2] view at path ("lattice/xy") over the 1-D float64 datasets xsrc and ysrc of the
 * same file ("/lattice/x", "/lattice/y"), as a virtual dataset (no byte stored twice): the
 * point geometry ParaView's Xdmf3 readers need (they crash on XDMF's two-array X_Y form).
 * Needs HDF5 1.10 to read. */
err_code snap_write_xy_view(snap_file *f, const char *path, const char *xsrc, const char *ysrc, size_t n,
                            err_t *e);
/* The lattice: /lattice/x, y (plate frame), the view xy, node_id, bond_i, bond_j, bond_state0, and attributes
 * a, size, angle, shape, nodes, bonds. */
err_code snap_write_lattice(snap_file *f, const lattice_t *lat, err_t *e);

/* Extendible tables, appended as the run goes (chunked, so appends are cheap).  n = 0
 * creates the empty table, so that a run without breaks still has its /breaks. */
err_code snap_append_breaks(snap_file *f, const break_rec *r, size_t n, err_t *e);
err_code snap_append_series(snap_file *f, const series_rec *r, size_t n, err_t *e);
/* Drops break rows with step > step (used when a restart continues from a snapshot). */
err_code snap_truncate_breaks(snap_file *f, int64_t step, err_t *e);
err_code snap_truncate_series(snap_file *f, int64_t step, err_t *e);
/* Removes the snapshot groups of steps above step (a run continued in place from it). */
err_code snap_drop_snapshots_after(snap_file *f, int64_t step, err_t *e);

/* --- reading ---------------------------------------------------------------------------- */

/* Reading back a run folder's run.h5 (or static.h5).  Arrays are malloc'ed, caller frees. */
err_code snap_read_breaks(const char *h5path, break_rec **out, size_t *n, err_t *e);
/* Rows [lo, lo + count) of /breaks into buf (caller owned, count rows); the length is
 * snap_dataset_length(h5path, "breaks"). */
err_code snap_read_breaks_part(const char *h5path, size_t lo, size_t count, break_rec *buf, err_t *e);
err_code snap_read_series(const char *h5path, series_rec **out, size_t *n, err_t *e);
err_code snap_list(const char *h5path, snap_info **out, size_t *n, err_t *e);
/* Reads dataset `name` ("ux", "sigma_max", "bond_state", ...) of the snapshot at `step`
 * into buf, which holds count elements of the dataset's type (double, float or uint8_t). */
err_code snap_read_field(const char *h5path, int64_t step, const char *name, void *buf,
                         size_t count, err_t *e);
/* Any 1-D dataset by path ("static/sigma_max"), converted to the requested type; n is the
 * capacity of buf in elements.  snap_dataset_length gives the length first. */
err_code snap_dataset_length(const char *h5path, const char *dset, size_t *n, err_t *e);
err_code snap_read(const char *h5path, const char *dset, snap_type t, void *buf, size_t n,
                   err_t *e);
/* Elements [lo, lo + count) of a 1-D dataset into buf (buf[0] is element lo). */
err_code snap_read_part(const char *h5path, const char *dset, snap_type t, void *buf, size_t lo,
                        size_t count, err_t *e);
/* A numeric attribute of the root group. */
err_code snap_read_attr_f64(const char *h5path, const char *name, double *v, err_t *e);
/* A numeric attribute of a group (NULL or "": the root). */
err_code snap_read_group_attr_f64(const char *h5path, const char *group, const char *name, double *v,
                                  err_t *e);
/* The resolved scene text stored in the file's "scene_yaml" attribute (malloc'ed). */
err_code snap_read_scene_text(const char *h5path, char **text, err_t *e);
/* That scene, parsed (its errors name the file). */
err_code snap_read_scene(const char *h5path, scene_t *s, err_t *e);

/* A member of a group, as snap_group_list gives it. */
typedef struct snap_entry {
    char name[128];
    bool group;     /* a subgroup (the fields below are then zero) */
    snap_type type; /* the dataset's element type, SNAP_NONE for any other (compound, string) */
    int rank;       /* 1 or 2 for the datasets rupert writes */
    size_t len;     /* elements along the first dimension */
    size_t cols;    /* elements along the second (1 for a 1-D dataset) */
} snap_entry;

/* The members of group ("snapshots/000120", "static", "" for the root), in name order;
 * *out is malloc'ed, caller frees. */
err_code snap_group_list(const char *h5path, const char *group, snap_entry **out, size_t *n,
                         err_t *e);

/* Applies a stored bond-state array to a freshly built lattice of the same scene: bond
 * states, masks, and NODE_REMOVED for nodes whose every bond slot is removed or absent. */
void snap_apply_bond_state(lattice_t *lat, const uint8_t *bond_state);

#endif
