/* step_impl.h: what the parts of a step share (src/step.c, step_break.c, step_energy.c,
 * step_edges.c, step_io.c): the row helpers of the hot loops and the parts' entry points.
 * Private to the engine's step files; the rest of rupert uses step.h. */
#ifndef RUPERT_STEP_IMPL_H
#define RUPERT_STEP_IMPL_H

#include <stdint.h>
#include <string.h>

#include "step.h"

/* The kind of the block of nodes [i, i + 8): BLOCK_FULL when all eight are full (mask 63),
 * BLOCK_MASKED otherwise.  Pass 1 and the energy sample run a row in blocks of eight from
 * its start, consecutive blocks of one kind as one loop: full blocks through the pair form
 * of full nodes, the others through the same arithmetic with each bond selected against
 * zero by its bit, which gives a full node the pair form's bits. */
enum { BLOCK_FULL, BLOCK_MASKED };
static inline int block_kind(const uint8_t *mask, size_t i)
{
    uint64_t w;
    memcpy(&w, mask + i, 8);
    return w == 0x3F3F3F3F3F3F3F3Full ? BLOCK_FULL : BLOCK_MASKED;
}

/* The stretches of a row [i0, i1): runs of blocks of eight from the row's start, a run of
 * at least BLOCK_RUN_FULL full blocks as a BLOCK_FULL stretch and everything between them
 * (the row's last few nodes too) as a BLOCK_MASKED one.  The masked form gives a full node
 * the full form's bits, so where the stretches end changes no result, only the time: a
 * short run of full blocks between masked ones costs more as a loop of its own than inside
 * the masked loop (docs/performance.md).  Usage:
 *     block_runs r = block_runs_of(i0, i1);
 *     while (block_runs_next(&r, mask)) work(r.a, r.b, r.kind); */
enum { BLOCK_RUN_FULL = 4 };
typedef struct block_runs {
    size_t a, b; /* the stretch [a, b) */
    int kind;    /* its block kind */
    size_t i, i1;
} block_runs;
static inline block_runs block_runs_of(size_t i0, size_t i1) { return (block_runs){.a = i0, .b = i0, .kind = -1, .i = i0, .i1 = i1}; }
/* The end of the run of full blocks from i (i itself when the block at i is not full). */
static inline size_t block_full_end(const uint8_t *mask, size_t i, size_t i1)
{
    while (i + 8 <= i1 && block_kind(mask, i) == BLOCK_FULL)
        i += 8;
    return i;
}
static inline bool block_runs_next(block_runs *r, const uint8_t *mask)
{
    const size_t i = r->i, i1 = r->i1;
    if (i >= i1)
        return false;
    size_t j = block_full_end(mask, i, i1);
    if (j - i >= 8 * (size_t)BLOCK_RUN_FULL) {
        r->a = i, r->b = j, r->kind = BLOCK_FULL, r->i = j;
        return true;
    }
    /* A masked stretch: up to the next run of full blocks long enough for a loop of its own. */
    while (j < i1) {
        if (j + 8 > i1) {
            j = i1;
            break;
        }
        if (block_kind(mask, j) != BLOCK_FULL) {
            j += 8;
            continue;
        }
        const size_t k = block_full_end(mask, j, i1);
        if (k - j >= 8 * (size_t)BLOCK_RUN_FULL)
            break;
        j = k;
    }
    r->a = i, r->b = j, r->kind = BLOCK_MASKED, r->i = j;
    return true;
}

/* Thread t's row scratch: WD_ARRAYS arrays of wd_len doubles: pass 1's damping work and
 * widened masks (0, 1), which are free again once its row is done; the break search's bond
 * bits (0) and nodal strains of two rows (2 .. 9), which it keeps from row to row; the
 * energy sample's six terms and widened masks (0 .. 6). */
enum { WD_ARRAYS = 10, WD_STRAINS = 2 };
static inline double *thread_wd(const step_state *st, int t) { return st->wd + (size_t)t * WD_ARRAYS * st->wd_len; }

/* Sum of w[0 .. n) in a fixed order: eight interleaved partial sums, then those in order.
 * The order does not depend on the vector width, so every clone gives the same bits. */
static inline double sum8(const double *restrict w, size_t n)
{
    double p[8] = {0, 0, 0, 0, 0, 0, 0, 0};
    size_t i = 0;
    for (; i + 8 <= n; i += 8)
        for (int l = 0; l < 8; l++)
            p[l] += w[i + (size_t)l];
    for (int l = 0; i < n; i++, l++)
        p[l] += w[i];
    return ((p[0] + p[1]) + (p[2] + p[3])) + ((p[4] + p[5]) + (p[6] + p[7]));
}

/* step_break.c: node i's constant loads from the current bond states; the cut of bond b with
 * its energy booking; the bonds whose strain reaches their threshold, in bond order. */
void step_node_loads(const step_state *st, size_t i, double *fx, double *fy, double *ex, double *ey);
void step_cut_bond(step_state *st, size_t b, uint8_t state, bool book, const double pi[2],
                   const double pj[2], double dfi[2], double dfj[2]);
err_code step_find_breaks(step_state *st, size_t *ncand, err_t *e);
/* The break search run inside pass 1: slice s of st->brk_slices (pass 1's rows of thread
 * s) starts its list and strain caches, then searches each of its rows but the last once
 * pass 1 has done the row after it (the search of row k reads the measures of rows k and
 * k + 1), while the rows' displacements are still in the cache; step_find_breaks then
 * searches the slices' last rows and joins the lists in slice order (step_break.c). */
void step_search_begin(step_state *st, int s);
void step_search_row(step_state *st, int s, int k);
/* The step's breaks (step_find_breaks, counted as a break check), with u_{n-1} of both ends
 * of break q kept in st->prev[4 q .. 4 q + 3] for the cut. */
err_code step_breaks_of_step(step_state *st, size_t *nc, err_t *e);

/* step.c: the bond force on node i at u_n with its current bonds; u_{n-1} of node i recovered
 * from u_n and the u_{n+1} that pass 1 wrote over it. */
void step_drive_force(const step_state *st, size_t i, double *fx, double *fy);
void step_node_prev(const step_state *st, size_t i, double p[2]);

/* step_par.c: the rest of a step after pass 1 on the rows of one of several MPI ranks; the
 * energy's row sums of every rank on every rank. */
err_code step_par_rest(step_state *st, bool energy, series_rec *out, size_t *nbrk, err_t *e);
/* step_init_ranks' split of the rows over the ranks: own, pass and search rows. */
err_code step_split_rows(step_state *st, err_t *e);
void step_par_rows(step_state *st);

/* step_edges.c: the edge nodes of the scene's boundary section, and their loads of a step. */
err_code step_edges_init(step_state *st, const scene_t *s, err_t *e);
void step_edges_apply(step_state *st);
/* The load of edge node q on u_{n+1} and its terms t: work, damping (before its factor),
 * force on the plate (x, y, plate frame); the terms of n edge nodes booked in node order. */
void step_edge_node(step_state *st, size_t q, double t[4]);
void step_edges_book(step_state *st, const double *t, size_t n);

#endif
