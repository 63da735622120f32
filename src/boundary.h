/* boundary.h: loads on the edges of a square or rectangular plate, grips and tractions (docs/model.md §4a).
 *
 * Each of the four edges (top, bottom, left, right, in the plate frame) is free, held by a
 * grip at a prescribed displacement {ux, uy} (a component not given stays free), or loaded
 * by a uniform traction {tx, ty} (Pa: force per unit edge length and unit thickness, on the
 * plate).  The nodes of an edge are the plate's outline nodes (those with a bond slot
 * outside the plate) within one spacing of that side; a corner node belongs to the top or
 * bottom edge.  A traction edge spreads t W over its nodes in equal shares.
 *
 * The static stage with grips solves A u = b + f_t for the free components only, the gripped
 * ones held at their values: conjugate gradients on the free subspace with a 2x2
 * block-Jacobi preconditioner projected onto it (a grip that holds one component leaves the
 * node free along the other; with the lattice rotated, that direction is not a lattice
 * axis).  A translation no grip resists is projected out.  Sums run in node order on one
 * thread, so the answer does not depend on the thread count. */
#ifndef RUPERT_BOUNDARY_H
#define RUPERT_BOUNDARY_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "error.h"
#include "lattice.h"
#include "scene.h"
#include "solve.h"

enum { BOUNDARY_TOP = 0, BOUNDARY_BOTTOM, BOUNDARY_LEFT, BOUNDARY_RIGHT, BOUNDARY_SIDES };

typedef struct boundary_t {
    size_t n;
    int8_t *side;          /* per node: the edge it belongs to (BOUNDARY_*), -1 for none */
    uint8_t *fix;          /* per node: 0 free, 1 held along one direction, 2 held */
    double *fdx, *fdy;     /* fix 1: the free direction (unit, computational frame) */
    double *upx, *upy;     /* held part of the prescribed displacement, m (computational) */
    double *tfx, *tfy;     /* traction load per unit mass, m/s^2 (computational frame) */
    size_t count[BOUNDARY_SIDES]; /* nodes on each edge */
    int nnull;             /* translations no grip resists (0, 1 or 2) */
    double null_x[2], null_y[2]; /* their directions (computational frame) */
    bool grips;            /* some edge is gripped */
    bool tractions;        /* some edge carries a traction */
} boundary_t;

/* The edge nodes and their loads for the scene's boundary section (s->boundary.on), on the
 * lattice of s; rho gives the node mass of the traction loads.  Owned by bnd; free with
 * boundary_free. */
err_code boundary_create(boundary_t *bnd, const lattice_t *lat, const scene_t *s, err_t *e);
void boundary_free(boundary_t *bnd);

/* Static equilibrium with the loads scaled by `scale` (grip displacements and tractions;
 * b, the eigenstrain load per unit mass, is not scaled; NULL for none): on exit ux, uy hold
 * the solution (m, computational frame, caller-owned, n each).  Grips need this solver; a
 * plate under tractions alone is solved by solve_static with the traction load added.
 * Relative residual |r| / |r_0| of the free components, r_0 that of the held values with a
 * zero free part.  ERR_SOLVE when o->tol is not reached in o->max_iter iterations. */
err_code boundary_solve(const boundary_t *bnd, const lattice_t *lat, double kn, double kt,
                        const double *bx, const double *by, double scale, double *ux,
                        double *uy, const solve_opts *o, solve_stats *st, err_t *e);

/* The force each edge's grip or traction exerts on the plate, N per metre of thickness,
 * plate frame: F[side] = sum over its nodes of m (A u - b), with m = rho A0.  Free edges
 * give zero. */
void boundary_reactions(const boundary_t *bnd, const lattice_t *lat, double kn, double kt,
                        double rho, const double *bx, const double *by, const double *ux,
                        const double *uy, double F[BOUNDARY_SIDES][2]);

/* Name of an edge: "top", "bottom", "left", "right". */
const char *boundary_side_name(int side);

#endif
