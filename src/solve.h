/* solve.h: the static equilibrium of the pre-stressed network, A u = b (docs/model.md §4).
 *
 * A is the network stiffness per unit mass, (A u)_i = -sum_(j intact) K_ij (u_j - u_i) with
 * K_ij = (k_n - k_t) r_ij r_ij + k_t I, exactly lattice_apply_stiffness().  It is symmetric
 * positive semi-definite.  Its null space on a connected plate is the two rigid
 * translations, and also the rigid rotation when k_t = 0 (nu = 1/4 in plane strain): a
 * rotation u_ij = w x (x_j - x_i) is perpendicular to r_ij, so central springs do not feel
 * it.  A pre-stress load carries no net force or torque, so the system is consistent; the
 * solver projects b, every preconditioned residual and the answer onto the complement of
 * the null space, and returns the solution with zero mean displacement (and zero mean
 * rotation when k_t = 0).  A node with no intact bond (excised) is no unknown: its
 * displacement comes back 0 and it stays out of the means.
 *
 * Solvers (solver_kind, scene.h):
 *  SOLVER_PCG_MG      conjugate gradients preconditioned by one symmetric geometric
 *                     multigrid V-cycle: coarse lattice = every other node of every other
 *                     row, linear interpolation on the lattice triangles, Galerkin coarse
 *                     operators, Chebyshev smoothing on 2x2 block-Jacobi, a dense Cholesky
 *                     solve on the coarsest level.  Iterations stay flat as the lattice
 *                     grows (9 to 11 for relative residual 1e-10, from 10^4 to 4 10^5 nodes).
 *  SOLVER_PCG_JACOBI  conjugate gradients with the 2x2 block-Jacobi preconditioner.
 *  SOLVER_CG          plain conjugate gradients, the study's method.
 * The fine level is matrix-free (the row_off stencil).  Every loop runs over rows with a
 * static schedule and every sum is formed per row and added in row order, so the answer
 * is bit-identical for any thread count, and for any number of MPI ranks splitting the
 * rows (solve_opts.split, docs/scaling.md).
 */
#ifndef RUPERT_SOLVE_H
#define RUPERT_SOLVE_H

#include <signal.h>
#include <stdbool.h>
#include <stddef.h>

#include "error.h"
#include "lattice.h"
#include "scene.h"

/* The zero value means the defaults. */
typedef struct solve_opts {
    solver_kind kind; /* SOLVER_PCG_MG (default), SOLVER_PCG_JACOBI, SOLVER_CG */
    double tol;       /* target relative residual |b - A u| / |b| (0: 1e-10) */
    int max_iter;     /* iteration limit (0: 20000) */
    int threads_hint; /* OpenMP threads (0: the OpenMP default); never changes the answer */
    const volatile sig_atomic_t *stop; /* non-zero: stop at the next iteration (NULL: never) */
    int split;        /* non-zero: every rank of an MPI run takes part in this one solve, each
                       * on its rows (all must call with the same arguments); 0: this rank
                       * solves the whole plate alone.  Never changes the answer. */
    const size_t (*hold)[2]; /* split only, one entry a rank (NULL: the whole plate on every
                       * rank): rank r's bx, by, ux and uy are nodes [hold[r][0], hold[r][1])
                       * of the plate, its rows and the nodes its solve reads around them at
                       * least (solve_split_ranks says when the solve is split); the answer
                       * comes back in them, each rank's rows solved there and the rest sent
                       * by their owners. */
} solve_opts;

/* What a solve did. */
typedef struct solve_stats {
    const char *method;       /* "pcg-mg", "pcg-jacobi" or "cg" (static string) */
    int iterations;           /* conjugate-gradient iterations */
    double residual_initial;  /* |b - A u0| / |b| of the initial guess */
    double relative_residual; /* |b - A u| / |b| of the answer, recomputed from scratch */
    double seconds;           /* wall time of the whole call, set-up included, s */
    double setup_seconds;     /* of which multigrid set-up, s */
    int levels;               /* multigrid levels, the fine one included (1 otherwise) */
    size_t bytes;             /* heap the solver allocated (all of it is live at the peak), bytes */
    int ranks;                /* ranks the solve was split over (1: one rank solved it whole) */
    int levels_split;         /* multigrid levels split over them; the ones below are gathered */
} solve_stats;

/* Solves A u = b for the intact network of lat with bond stiffnesses kn, kt (per unit
 * mass, 1/s^2; kt >= 0).  bx, by: the load per unit mass (m/s^2), n each.  ux, uy: on entry
 * the initial guess (zeros are fine), on exit the solution (m), n each; caller-owned.  o may
 * be NULL (defaults); st may be NULL.  Returns ERR_SOLVE (with iterations and residual in
 * the message, and st filled) when the tolerance is not reached in max_iter iterations;
 * ux, uy then hold the last iterate; ERR_INTERRUPTED when *o->stop became non-zero.  ERR_NOMEM when the work space cannot be allocated.
 * The plate is assumed connected (a piece cut loose adds rigid modes that are not
 * projected out). */
err_code solve_static(const lattice_t *lat, double kn, double kt, const double *bx,
                      const double *by, double *ux, double *uy, const solve_opts *o,
                      solve_stats *st, err_t *e);

/* Whether a solve split over `ranks` ranks (solve_opts.split) splits its fine level, each
 * rank solving its rows (par_split_rows): each rank must have 4 rows or more, and a
 * multigrid solve more than its coarsest level's nodes.  Otherwise every rank solves the
 * whole plate alone, and needs its whole load. */
bool solve_split_ranks(const lattice_t *lat, solver_kind kind, int ranks);

/* Name of a solver kind as solve_stats.method gives it. */
const char *solve_method_name(solver_kind kind);

#endif
