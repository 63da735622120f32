/* field.h: nodal strain, residual stress, principal values and energies (docs/model.md §5-6). */
#ifndef RUPERT_FIELD_H
#define RUPERT_FIELD_H

#include <stdbool.h>

#include "lattice.h"
#include "material.h"

/* Least-squares displacement gradient over node i's intact bonds,
 * G = (sum_j u_ij (x) r_ij)(a sum_j r_ij (x) r_ij)^-1, and its symmetric part.  Returns
 * false (and zero strain) when the intact bonds do not span the plane: the node has no
 * strain of its own. */
bool field_node_strain(const lattice_t *lat, const double *ux, const double *uy, size_t i,
                       double *exx, double *eyy, double *exy);

/* Largest and smallest eigenvalue of a symmetric 2x2 tensor, and the angle of the largest
 * eigenvector to the x axis (rad, in (-pi/2, pi/2]). */
double field_max_principal(double sxx, double syy, double sxy);
void field_principal(double sxx, double syy, double sxy, double *smax, double *smin, double *angle);

/* The strain of bond b (docs/model.md §5): the mean of its end nodes' tensors; an end without a
 * strain of its own contributes nothing (the other end's tensor alone); with neither, the
 * bond's own elongation (u_ij . r)/a along r.  With e != NULL the eigenstrain e_i I is
 * subtracted at each end first (the elastic measure).  Returns the maximum principal value. */
double field_bond_strain(const lattice_t *lat, const double *ux, const double *uy,
                         const double *e, size_t b);
/* The same from its ends' strains as field_node_strain gives them (si, a at node i; sj, c
 * at node j), for a caller that has them already: the same bits. */
double field_bond_strain_ends(const lattice_t *lat, const double *ux, const double *uy, const double *e,
                              size_t b, bool si, const double a[3], bool sj, const double c[3]);
/* Whether that strain reaches thr, and when it does, the strain in *s (the same bits as
 * field_bond_strain_ends); a bond well below thr costs no hypot. */
bool field_bond_strain_reaches(const lattice_t *lat, const double *ux, const double *uy, const double *e,
                               size_t b, bool si, const double a[3], bool sj, const double c[3], double thr,
                               double *s);

/* Whole fields (arrays of lat->n, caller-owned, any may be NULL; smin and angle go
 * together, and smax alone is the cheapest: what a frame shows, with sqrt for hypot, so
 * that it may differ from a full call's smax in the float's last bit):
 * strain exx, eyy, exy; residual stress sigma_e = C : (eps - e I) as sxx, syy, sxy (Pa);
 * principal residual stresses and angle; the flag of nodes without strain of their own. */
typedef struct field_out {
    double *exx, *eyy, *exy;
    double *sxx, *syy, *sxy;
    float *smax, *smin, *angle;
    unsigned char *no_strain;
} field_out;
void field_compute(const lattice_t *lat, const material_props *mp, const double *ux,
                   const double *uy, const double *e, const field_out *out);
/* The same at the nodes of rows [k0, k1) alone (an MPI rank's own rows, whose neighbours its
 * halo holds); the other entries of the arrays are left as they were. */
void field_compute_rows(const lattice_t *lat, const material_props *mp, const double *ux,
                        const double *uy, const double *e, const field_out *out, int k0, int k1);
/* field_compute's full form (smax alone too: not the frames' cheaper one) over nodes
 * [i0, i1) only, into arrays of i1 - i0 indexed from i0 (out->smax[0] is node i0's): a slab
 * of a snapshot.  It reads u at the nodes' neighbours, one row either side. */
void field_compute_range(const lattice_t *lat, const material_props *mp, const double *ux,
                         const double *uy, const double *e, size_t i0, size_t i1,
                         const field_out *out);

/* Summary of the residual stress over active nodes: the largest maximum principal value
 * and where, the most compressive principal value and where (computational frame, m). */
typedef struct field_extremes {
    double smax, smax_x, smax_y;
    double smin, smin_x, smin_y;
    size_t smax_node, smin_node;
} field_extremes;
field_extremes field_stress_extremes(const lattice_t *lat, const float *smax, const float *smin);
/* The same over the nodes of rows [k0, k1) (node row_start[k0] where none is active): the
 * first extreme of those rows in node order, so that the first of the ranks' in rank order
 * is the plate's (par_first_best). */
field_extremes field_stress_extremes_rows(const lattice_t *lat, const float *smax, const float *smin, int k0,
                                          int k1);

/* Largest maximum-principal bond strain over intact bonds (total strain when e == NULL,
 * elastic otherwise), with the bond that has it. */
double field_bond_strain_max(const lattice_t *lat, const double *ux, const double *uy,
                             const double *e, size_t *bond);
/* The same over the bonds whose first end is in rows [k0, k1) (u and e read in rows
 * k0 - 1 .. k1 + 1); the first largest in bond order, bond 0 where none is intact. */
double field_bond_strain_max_rows(const lattice_t *lat, const double *ux, const double *uy, const double *e,
                                  int k0, int k1, size_t *bond);

/* Energies per unit thickness (J/m):
 * U = sum_i 1/2 (eps_i - e_i I) : C : (eps_i - e_i I) A0 (nodes with strain of their own);
 * U_spring = sum_{intact ij} 1/2 rho A0 u_ij . K_ij u_ij.  Fixed-order sums. */
double field_stored_energy(const lattice_t *lat, const material_props *mp, const double *ux,
                           const double *uy, const double *e);
double field_spring_energy(const lattice_t *lat, double rho, double kn, double kt,
                           const double *ux, const double *uy);
/* The same in parts: rs[k] gets row k's partial for the rows [k0, k1) (u read in rows
 * k0 - 1 .. k1), and the energy is the sum of every row's partial in row order, so rows
 * summed on several ranks give the one-rank bits (run.c, the final sums). */
void field_stored_energy_rows(const lattice_t *lat, const material_props *mp, const double *ux,
                              const double *uy, const double *e, int k0, int k1, double *rs);
double field_stored_energy_sum(const lattice_t *lat, const double *rs);
void field_spring_energy_rows(const lattice_t *lat, double kn, double kt, const double *ux,
                              const double *uy, int k0, int k1, double *rs);
double field_spring_energy_sum(const lattice_t *lat, double rho, const double *rs);

#endif
