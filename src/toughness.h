/* toughness.h: the breaking threshold from a fracture energy or toughness (docs/model.md §5a).
 *
 * A scene gives the threshold one of three ways (fracture.eps_b, fracture.G_c or
 * fracture.K_Ic).  The network's crack costs G_c = C E' eps_b^2 a, so the strain threshold
 * that gives a spacing-independent fracture energy is
 *
 *     eps_b(a) = sqrt(G_c / (C E' a)),   G_c = K_Ic^2 / E',
 *
 * with E' = 4 mu (lambda + mu) / (lambda + 2 mu) the 2D modulus of the scene's plane
 * condition (E / (1 - nu^2) in plane strain, E in plane stress) and C the one constant
 * below.  Every number here is derived from (scene, material) in toughness_resolve. */
#ifndef RUPERT_TOUGHNESS_H
#define RUPERT_TOUGHNESS_H

#include "material.h"

/* The constant C of G_c = C E' eps_b^2 a for this network and its strain criterion (the
 * mean of two nodes' least-squares strain tensors, maximum principal value).  docs/model.md
 * §5a derives it (bond-energy count, and what the strain averaging changes) and gives the
 * value measured by the Griffith test (src/griffith.c, `rupert bench griffith`): for glass
 * (plane strain) at c/W = 0.1, the mean of (K / K_Ic)^2 times the C used, K per crack tip,
 * over flaws at 0, 15 and 30 degrees to the rows, 16 placements of the flaw in the lattice
 * cell off the rows (8 at c/a = 80; 4 and 2 along them) and c/a = 20, 40 and 80.  The
 * bond-energy count is 0.5485, 5.550 times smaller. */
#define TOUGHNESS_C 3.044

/* How a scene gave its threshold. */
typedef enum { TOUGH_EPS_B = 0, TOUGH_G_C = 1, TOUGH_K_IC = 2 } tough_input;

/* The four numbers of a threshold at one spacing, whichever was given. */
typedef struct toughness_t {
    tough_input input; /* which key the scene gave */
    double eps_b;      /* breaking strain */
    double G_c;        /* fracture energy, J/m^2 */
    double K_Ic;       /* toughness, Pa sqrt(m) */
    double strength;   /* E' eps_b, Pa */
    double E_prime;    /* 2D modulus of the plane condition, Pa */
    double C;          /* the constant used */
    double a;          /* the spacing, m */
} toughness_t;

/* E' = 4 mu (lambda + mu) / (lambda + 2 mu), Pa. */
double toughness_E_prime(const material_props *mp);

/* All four numbers at spacing a from the one given (value: eps_b, G_c in J/m^2 or K_Ic in
 * Pa sqrt(m), as input says). */
toughness_t toughness_resolve(tough_input input, double value, const material_props *mp, double a);

/* The largest spacing at which a threshold given as G_c stays above the strain eps_needed
 * (m): G_c / (C E' eps_needed^2). */
double toughness_max_spacing(const toughness_t *t, double eps_needed);

/* The bond-energy count of C for a crack along the rows (docs/model.md §5a): the energy of
 * the two bonds per spacing it cuts, each at the uniaxial strain eps_b normal to the crack,
 * (sqrt 3 / 8)(2 lambda + 5 mu) / E'. */
double toughness_C_bond_count(const material_props *mp);

/* Key name of an input kind: "eps_b", "G_c" or "K_Ic". */
const char *toughness_input_name(tough_input k);

#endif
