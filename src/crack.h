/* crack.h: crack chains traced through the broken bonds of a run, and their apparent speeds
 * (docs/model.md §8).
 *
 * Two broken bonds are adjacent when they share a lattice triangle, i.e. they meet at a node
 * at 60 degrees.  The midpoints of adjacent bonds are a/2 apart, and a straight crack breaks
 * two bonds per spacing, so arc length along a crack is counted as a/2 per bond.
 *
 * Tracing.  A cluster is a connected set of broken bonds.  Its start is every broken bond
 * with an end node next to a removed (hole) node, or, for a cluster that does not reach the
 * hole, its earliest break.  A breadth-first search from the starts gives each bond its arc
 * length s (hops x a/2) and a spanning tree; the tree is cut into chains by always following
 * the deepest subtree (longest-path decomposition).  A side subtree leaves its chain at a
 * branch point; when its longest path is shorter than micro_max it is a micro-branch (a side
 * cluster that stopped growing), else it is a branch and is traced as a chain of its own.  A
 * cluster that started in the bulk has two arms out of its first bond; the second is a chain
 * of its own, not a branch.  A primary crack is a chain that starts at the hole edge and is
 * at least micro_max long.  Everything is linear in the number of broken bonds and does not
 * depend on the thread count.
 */
#ifndef RUPERT_CRACK_H
#define RUPERT_CRACK_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "error.h"
#include "lattice.h"
#include "snap.h"

typedef struct crack_opts {
    double micro_max; /* m: side clusters shorter than this are micro-branches (0: 10 a) */
} crack_opts;

typedef struct crack_chain {
    size_t first, count; /* its bonds: net->order[first .. first + count - 1], by arc length */
    long parent;         /* chain it branches from; -1 for a chain that starts a cluster */
    long attach;         /* index (into the net's bond arrays) of the bond it leaves from, -1 */
    long cluster;        /* cluster index */
    bool primary;        /* starts at the hole edge and is at least micro_max long */
    bool arm;            /* second arm of a crack that started in the bulk (not a branch) */
    double length;       /* m: count x a/2 */
} crack_chain;

typedef struct crack_micro {
    long chain;   /* chain it hangs from */
    long attach;  /* index of the chain bond it leaves from */
    size_t bonds; /* broken bonds in the side cluster */
    double length;/* m: its longest path from the chain, a/2 per bond */
    double x, y;  /* plate frame, m: midpoint of its first bond */
} crack_micro;

/* The traced crack network.  Owns every array; free with crack_free.  Arrays indexed by m
 * (0..n-1, the broken bonds in ascending bond id) describe single bonds. */
typedef struct crack_net {
    size_t n;          /* broken bonds */
    double a;          /* lattice spacing, m */
    const lattice_t *lat; /* the traced lattice: midpoints (crack_bond_xy) come from it */
    int64_t *bond;     /* bond id 3 i + k */
    int64_t *step;     /* step of its break */
    double *t, *tn;    /* break time, s, and 2 t c_r / L */
    double *s;         /* arc length from its cluster's start, m */
    int32_t *chain;    /* chain holding it (for a micro-branch bond: the chain it hangs from) */
    int32_t *micro;    /* micro-branch holding it, or -1 */
    int32_t *cluster;  /* cluster index */
    uint8_t *at_hole;  /* 1 where an end node is next to a removed node */
    size_t nclusters;
    size_t nchains;
    crack_chain *chains;
    uint32_t *order;   /* chain bond lists, concatenated (indices m) */
    size_t nmicro;
    crack_micro *micros;
    size_t primary;    /* chains with primary set */
    size_t branches;   /* branch points: chains with parent >= 0 */
    size_t bytes_peak; /* the most bytes crack_trace held at once (its slab of the log, the
                          net's arrays and its work space) */
} crack_net;

/* Traces the cracks of the breaks br[0..nbr-1] (bond ids of lat; a bond listed twice counts
 * once, at its first break).  Break times come from the records; midpoints are computed
 * from the lattice.  lat supplies adjacency and the removed nodes (NODE_REMOVED). */
err_code crack_trace(const lattice_t *lat, const break_rec *br, size_t nbr, const crack_opts *o,
                     crack_net *net, err_t *e);

/* Reads records [lo, lo + count) of a break log into buf (count records). */
typedef err_code (*crack_read_fn)(void *ctx, size_t lo, size_t count, break_rec *buf, err_t *e);

/* The same trace, of a log of nbr records read in slabs of at most `slab` records (0: 65,536)
 * by read, twice in log order: the log is never held whole.  What the trace keeps is per
 * broken bond: 57 B a bond in the net, 24 B of work space while it is traced (4 B indices:
 * at most INT32_MAX broken bonds), and 8 B a record while the first pass sorts the ids. */
err_code crack_trace_read(const lattice_t *lat, crack_read_fn read, void *ctx, size_t nbr, size_t slab,
                          const crack_opts *o, crack_net *net, err_t *e);
void crack_free(crack_net *net);

/* The midpoint of the net's bond m, plate frame, m, from the lattice (which must outlive
 * the net's use): the same bits wherever it is asked for. */
void crack_bond_xy(const crack_net *net, size_t m, double *x, double *y);

/* Index m of a bond id in the net, or -1 when it is not broken. */
long crack_find_bond(const crack_net *net, int64_t bond);

/* The chain nearest to the plate-frame point (x, y) (m): the chain of the broken bond whose
 * midpoint is closest; -1 when there is no chain. */
long crack_nearest_chain(const crack_net *net, double x, double y);

/* Up to k chains, longest first (ties: lower index), into idx (caller owned, k entries);
 * returns how many. */
size_t crack_longest(const crack_net *net, size_t k, long *idx);

/* One point of a speed trace. */
typedef struct crack_speed {
    double tn;   /* normalised time 2 t c_r / L at the middle of the interval */
    double s;    /* m: arc length at the middle of the interval */
    double v;    /* apparent speed / c_r; +-inf when the two bonds broke in the same step */
} crack_speed;

/* Apparent speeds along chain c (docs/model.md §8), c_r in m/s.  single: v = (s_(k+1) - s_k) /
 * (t_(k+1) - t_k) between consecutive bonds (count - 1 points); window: the same over
 * `window` consecutive bonds, first to last (count - window + 1 points, none when the chain
 * is shorter); tip: the connected tip, the farthest bond whose every predecessor on the
 * chain has broken, between successive advances (always positive).  Arrays are malloc'ed
 * (caller frees; NULL when empty). */
err_code crack_speeds(const crack_net *net, size_t c, double cr, int window, crack_speed **single,
                      size_t *nsingle, crack_speed **win, size_t *nwin, crack_speed **tip,
                      size_t *ntip, err_t *e);

/* One failure of a bond-level sequence. */
typedef struct crack_seq {
    size_t m;          /* bond index in the net */
    int label;         /* 1..n in order of failure (ties: arc length, then bond id) */
    bool on_chain;     /* on the chain the sequence follows */
    bool out_of_order; /* on the chain, and broke before a bond upstream of it on the chain
                          had broken, i.e. ahead of the connected tip */
} crack_seq;

/* The broken bonds whose midpoints lie in the plate-frame box (x0, y0, x1, y1) (m), in order
 * of failure, with out-of-order marks relative to chain c (c < 0: no chain, nothing marked).
 * *out is malloc'ed (caller frees; NULL when empty). */
err_code crack_sequence(const crack_net *net, long c, const double box[4], crack_seq **out,
                        size_t *n, err_t *e);

#endif
