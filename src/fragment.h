/* fragment.h: fragments of a broken plate and their statistics (docs/model.md §8).
 *
 * A fragment is a connected set of nodes joined by intact bonds; removed (hole) nodes belong
 * to none.  Labels are deterministic: fragment 0 is the one holding node 0 (or the lowest
 * node not removed), and fragments are numbered in order of their smallest node, for any
 * thread count.  Areas are in m^2 (node count x A0, unit thickness), lengths in m, positions
 * in the plate frame with the impact point (plate centre) at the origin.
 */
#ifndef RUPERT_FRAGMENT_H
#define RUPERT_FRAGMENT_H

#include <stddef.h>
#include <stdint.h>

#include "error.h"
#include "lattice.h"

/* The fragments of one bond state.  Owns every array; free with fragment_free. */
typedef struct fragment_set {
    size_t count;    /* fragments */
    size_t n_nodes;  /* nodes of the lattice (length of label) */
    long *label;     /* per node: fragment index 0..count-1, -1 for removed nodes */
    size_t *first;   /* per fragment: its smallest node index */
    size_t *nodes;   /* per fragment: node count */
    double *area;    /* per fragment: area, m^2 */
    double *cx, *cy; /* per fragment: centroid, plate frame, m */
    double *rmin, *rmax; /* per fragment: nearest / farthest node from the impact point, m */
} fragment_set;

/* Labels the fragments of the lattice under bond_state (3 n BOND_* values; lat->bond when
 * NULL).  Union-find by smallest index over the row structure, parallel over blocks of rows
 * and merged in a fixed order, so labels do not depend on the thread count.  Removed nodes
 * are those with NODE_REMOVED in lat->flag. */
err_code fragment_find(const lattice_t *lat, const uint8_t *bond_state, fragment_set *f, err_t *e);
void fragment_free(fragment_set *f);

/* Fragments with area >= A_min (m^2) are retained for the statistics; returns how many, and
 * how many were excluded in *excluded (may be NULL). */
size_t fragment_retained(const fragment_set *f, double A_min, size_t *excluded);

/* Fragment counts through a run, exactly at every break, by adding the broken bonds back in
 * reverse order (offline union-find).  final_state: bond states after every listed break
 * (3 n values); bonds: the broken bond ids in break order.  all[k], retained[k] (arrays of
 * nb + 1, caller owned) receive the counts after the first k breaks; retained counts the
 * fragments with area >= A_min (m^2). */
err_code fragment_history(const lattice_t *lat, const uint8_t *final_state, const int64_t *bonds,
                          size_t nb, double A_min, size_t *all, size_t *retained, err_t *e);

/* Cumulative area distribution P(A) = fraction of the n areas >= A.  Writes the distinct
 * areas in ascending order to A (caller owned, n entries) and P at each; returns how many
 * distinct values there are. */
size_t fragment_cumulative(const double *area, size_t n, double *A, double *P);

/* Fit of P(A) = alpha exp(-b A) by least squares on ln P over the distinct areas, each point
 * weighted by its P (the variance of an empirical ln P grows as 1/P toward the tail).  R2 is
 * the weighted coefficient of determination. */
typedef struct fragment_fit {
    size_t n;      /* areas used */
    double A_mean; /* mean area, m^2 */
    double alpha;  /* prefactor, 1 */
    double b;      /* decay rate, 1/m^2 */
    double R2;     /* coefficient of determination of the fit on ln P */
} fragment_fit;
/* ERR_INTERNAL when fewer than two distinct areas make the fit undefined (fit->n, A_mean are
 * still filled; alpha, b, R2 are NaN). */
err_code fragment_fit_exp(const double *area, size_t n, fragment_fit *fit, err_t *e);

/* Ordinary least-squares line y = intercept + slope x (for 1/b against A_mean across runs). */
typedef struct fragment_line {
    size_t n;
    double slope, intercept, R2;
} fragment_line;
err_code fragment_fit_line(const double *x, const double *y, size_t n, fragment_line *fit, err_t *e);

/* Radial fragment count N_c(r): how many distinct fragments a circle of radius r[k] (m)
 * about the impact point passes through, for nr radii.  A circle passes through a fragment
 * when one of the fragment's intact bonds has one end inside it (distance < r) and the
 * other end on or outside it.  nc[k] counts fragments of area >= A_min (m^2), nc_all[k]
 * every fragment (either may be NULL; caller owned, nr entries). */
err_code fragment_nc(const lattice_t *lat, const uint8_t *bond_state, const fragment_set *f,
                     double A_min, const double *r, size_t nr, int *nc, int *nc_all, err_t *e);

#endif
