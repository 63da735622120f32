/* dynfrac.h: dynamic fracture in a strip under fixed grips (docs/model.md §6a).
 *
 * A rectangular plate of width W (along y) and length L (along x; L = W: a square), held by
 * grips on its top and bottom edges at uy = +d and -d (ux free), with a flaw along the rows
 * from the left edge, of length c0, midway between two rows.  The
 * grips are applied in the static stage (boundary.ramp 0) and held; where the flaw's tip
 * reaches the threshold, it runs at the first step.  The energy a running crack can draw
 * from far ahead of its tip, per unit length, is that of the strip's uniform uniaxial
 * tension across its width,
 *     G = sigma^2 W / (2 M),
 * W the full width, sigma the tension before the crack runs, M = sigma / eps the network's
 * uniaxial modulus with ux free (the G = sigma^2 W / E' of the literature takes W as the
 * half-width and the continuum's E').  G is measured, not assumed: the spring energy of the
 * unflawed plate at the same grips over its length L.  G_c = K_Ic^2 / E' is the fracture
 * energy the threshold is set from (docs/model.md §5a).
 *
 * Measured, over the middle half of the ligament ahead of the flaw (or up to the first
 * branch): the crack speed, and the speeds over the window's two halves (steadiness); the
 * crack front's speed (the farthest tip, whichever track it is on) over the window and its
 * halves, a least-squares slope of the main tip's position (src/tips.c)
 * against time; the energy per unit of new crack going to broken bonds, to damping, and
 * the released spring energy, from the budget's accounts; and, when the crack branches, the
 * main tip's speed over the window before the branch starts. */
#ifndef RUPERT_DYNFRAC_H
#define RUPERT_DYNFRAC_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "error.h"

typedef struct strip_case {
    double W;          /* strip width, m */
    double L_over_W;   /* strip length over W (0: 1, a square) */
    double a;          /* spacing, m */
    double g;          /* G / G_c */
    double c0_over_W;  /* flaw length over W (0: 0.25) */
    double K_Ic;       /* toughness, Pa sqrt(m) (0: 0.75e6, soda-lime glass) */
    double zeta;       /* damping per 2 c_r / W (negative: the default 0.1); the scene's
                        * dynamics.zeta, per 2 c_r / L, is zeta L / W */
    double t_end;      /* end time in 2 t c_r / L (0: long enough to cross at 0.2 c_r); the run
                        * stops earlier when the crack reaches the far edge, or when no bond has
                        * broken by 8 W / c_r */
} strip_case;

typedef struct strip_result {
    size_t nodes;
    double G_c, G, sigma, d, eps_b;  /* J/m^2, J/m^2, Pa, m, 1 */
    double cr;                       /* Rayleigh speed, m/s */
    int64_t broken, steps;
    bool ran;                        /* the crack crossed the measuring window */
    double x_tip;                    /* the main tip's final x (plate frame), m */
    double L;                        /* strip length, m */
    double v, v_err;                 /* steady speed over the window, and its standard error, m/s */
    double v1, v2;                   /* the speeds over the window's first and second half, m/s */
    double vf, vf1, vf2;             /* the crack front's (the farthest tip's, branches or not) speed
                                      * over the window and over its two halves, m/s */
    double v_theory;                 /* c_r (1 - G_c / G), m/s (0 below G_c) */
    bool branched;
    double x_branch, v_branch;       /* where the first branch starts, the main tip's speed before it */
    int branches;                    /* tracks that branched off and ran at least 10 a */
    double dx;                       /* crack advance over the energy window, m */
    double Gamma_bonds, Gamma_damp;  /* energy to broken bonds and to damping per unit new crack, J/m^2 */
    double Gamma_kin;                /* growth of the kinetic energy per unit new crack, J/m^2 */
    double release;                  /* spring and load potential released per unit new crack, J/m^2 */
    double bonds_per_a;              /* bonds broken per spacing of new crack */
    double budget;                   /* largest abs(budget residual) over the run, over G L */
    double seconds;
} strip_result;

/* Runs one case. */
err_code strip_run(const strip_case *c, strip_result *r, err_t *e);

#endif
