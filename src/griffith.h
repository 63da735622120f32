/* griffith.h: the Griffith verification of the toughness threshold (docs/model.md §5a).
 *
 * A square plate of width W with a central flaw of half-length c normal to the load, in
 * uniaxial tension from grips on its top and bottom edges ({uy: +d} and {uy: -d}, ux free),
 * the lattice rotated by `angle` against the plate (so the flaw runs at that angle to the
 * rows).  The threshold is the one a toughness K_Ic gives at the spacing.  The static stage
 * is linear, so the state at grip displacement d is d / d0 times the one solved at d0; a
 * bisection on d finds, for each tip, the grip displacement at which the largest strain of
 * that tip's bonds (both ends within 3 a of it) reaches eps_b; the plate breaks at the
 * smaller, d_c, and sigma_c is the top grip's reaction over W at d_c.  Then
 * K = sigma_c sqrt(pi c) F(c/W), and the same for each tip alone, with the finite-width correction
 * F = sqrt(sec(pi c / W)) (Feddersen 1966, in Tada, Paris and Irwin, The Stress Analysis of
 * Cracks Handbook, 3rd ed., 2000, for a centre crack in a strip in uniform tension). */
#ifndef RUPERT_GRIFFITH_H
#define RUPERT_GRIFFITH_H

#include <stddef.h>

#include "error.h"
#include "material.h"

typedef struct griffith_case {
    material_t material; /* zero E: glass */
    double W;            /* plate width, m */
    double a;            /* spacing, m */
    double c_over_a;     /* flaw half-length over a */
    double angle_deg;    /* flaw to the lattice rows, degrees */
    double K_Ic;         /* input toughness, Pa sqrt(m) */
    double tol;          /* static solver tolerance (0: 1e-9) */
    double cell_s, cell_t; /* the flaw centre's place in the lattice cell: the plate centre
                            * plus s (a, 0) + t (a/2, sqrt(3)/2 a) in the lattice's frame,
                            * s, t in [0, 1); s = 0 and 1/2 are ties (griffith_placement) */
} griffith_case;

typedef struct griffith_result {
    double c;            /* flaw half-length, m */
    double eps_b;        /* the threshold at a */
    double sigma_c;      /* critical remote stress, top reaction / W, Pa: the weaker tip's */
    double F;            /* finite-width correction sqrt(sec(pi c / W)) */
    double K;            /* sigma_c sqrt(pi c) F, Pa sqrt(m) */
    double K_ratio;      /* K / K_Ic */
    double K_tip[2];     /* K / K_Ic at which each tip alone reaches eps_b (K_ratio is the smaller) */
    double d_c;          /* critical grip displacement, m */
    double tip_share;    /* largest tip-bond strain over the plate's largest bond strain (1: the tip is the maximum) */
    size_t nodes, flaw_bonds;
    int iterations;      /* of the static solve */
    int bisections;
    double seconds;
} griffith_result;

/* The k-th of n placements of the flaw centre in the lattice cell (k < n): the points
 * ((k + 1/2) / n, frac(alpha (k + 1/2))) of a rank-1 lattice rule with alpha the golden
 * ratio's fractional part, spread evenly over the cell for any n; for odd n the first
 * coordinate is (k + 1/4) / n.  A flaw along the rows whose centre has s = 0 or 1/2 (the
 * middle point of (k + 1/2) / n for odd n, the only point for n = 1) ends exactly where an
 * inclined bond crosses its line: whether that bond is cut is then decided by rounding, and
 * differs between spacings (docs/model.md §5a). */
void griffith_placement(int k, int n, double *s, double *t);

/* K over n placements of one case (the k-th at griffith_placement(k, n), also for n = 1):
 * per flaw (the weaker tip's K, the plate's strength) the mean of K / K_Ic, its smallest and
 * largest value and the mean sigma_c; per tip (each of the 2 n tips alone, the toughness of
 * one crack tip) the same; every run's result in r[0..n-1] when r is not NULL. */
typedef struct griffith_mean {
    double K_ratio, K_min, K_max, sigma_c;     /* per flaw */
    double Kt_ratio, Kt_min, Kt_max, sigma_t;  /* per tip */
    double c, seconds, tip_share_min;          /* tip_share_min: the smallest over the runs */
    size_t nodes;
    int n;
} griffith_mean;
err_code griffith_run_placements(const griffith_case *g, int n, griffith_mean *m, griffith_result *r, err_t *e);

/* F(c/W) = sqrt(sec(pi c / W)). */
double griffith_F(double c_over_W);

/* The least-squares fit K = K_inf + B sqrt(a / c) over n points (n >= 2), of the tip's
 * near-field correction (docs/model.md §5a): *K_inf, *B, and the largest |residual|. */
void griffith_fit_sqrt(const double *c_over_a, const double *K, int n, double *K_inf, double *B, double *resid);

/* The least-squares slope of log sigma against log c over n points (n >= 2). */
double griffith_slope(const double *c, const double *sigma, int n);

/* Runs one case; the result holds the critical stress and K. */
err_code griffith_run(const griffith_case *g, griffith_result *r, err_t *e);

#endif
