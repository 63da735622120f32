/* material.h: elastic constants, wave speeds and lattice bond stiffnesses (docs/model.md §1-2). */
#ifndef RUPERT_MATERIAL_H
#define RUPERT_MATERIAL_H

#include "error.h"

typedef enum { PLANE_STRAIN = 0, PLANE_STRESS = 1 } plane_t;

/* What a scene gives.  Glass defaults come from material_glass(). */
typedef struct material_t {
    double E;      /* Young's modulus, Pa */
    double nu;     /* Poisson's ratio */
    double rho;    /* density, kg/m^3 */
    plane_t plane; /* plane strain or plane stress */
} material_t;

/* Everything derived from a material_t. */
typedef struct material_props {
    double lambda, mu; /* 2D Lame constants for the plane condition, Pa */
    double kappa;      /* (mu - lambda)/2: the lattice's null-Lagrangian modulus (§3b), Pa */
    double cl, cs, cr; /* longitudinal, shear, Rayleigh wave speeds, m/s */
    double eta;        /* cr / cs */
} material_props;

/* E = 70 GPa, nu = 0.2, rho = 2500 kg/m^3, plane strain. */
material_t material_glass(void);

/* Derives constants; refuses (ERR_SCENE_UNSTABLE_NETWORK) a material with cl^2 > 3 cs^2,
 * for which k_t < 0, and non-physical inputs (ERR_SCENE_RANGE). */
err_code material_derive(const material_t *m, material_props *p, err_t *e);

/* Root eta in (0,1) of the Rayleigh equation
 * (2 - eta^2)^2 = 4 sqrt(1 - eta^2) sqrt(1 - eta^2 cs^2/cl^2), solved to 1e-12 (bisection
 * then Newton polish).  Argument: cs/cl in (0, 1/sqrt(2)). */
double material_rayleigh_eta(double cs_over_cl);

/* Bond stiffnesses per unit mass for spacing a (1/s^2):
 * k_n = (cl^2 - cs^2/3)/a^2, k_t = (cs^2 - cl^2/3)/a^2. */
void material_bond_stiffness(const material_props *p, double a, double *kn, double *kt);

/* Highest angular frequency of the triangular network (rad/s) and the Verlet limit
 * dt_max = 2 / omega_max.  See docs/model.md §6 for the dispersion relation. */
double material_omega_max(double kn, double kt);

/* The stability limit of the damped Verlet update (docs/model.md §6)
 * u_(n+1) = 2 u_n - u_(n-1) + dt^2 (-omega^2 u_n - zeta (u_n - u_(n-1)) / dt)
 * for every mode up to omega_max (rad/s) with damping zeta (1/s):
 * dt_max = 4 / (zeta + sqrt(zeta^2 + 4 omega_max^2)), 2 / omega_max when zeta = 0. */
double material_dt_max(double omega_max, double zeta);

#endif
