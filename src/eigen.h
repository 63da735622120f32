/* eigen.h: the eigenstrain profile e(r) and the loads it puts on the network (docs/model.md §3). */
#ifndef RUPERT_EIGEN_H
#define RUPERT_EIGEN_H

#include "lattice.h"
#include "material.h"
#include "scene.h"

/* A radial profile e(r): a function with its parameters, so profiles are pluggable. */
typedef struct eigen_profile {
    double (*fn)(const struct eigen_profile *p, double r); /* eigenstrain at radius r (m) */
    double eps0; /* maximum eigenstrain */
    double m;    /* exponent */
    double R;    /* profile radius, m */
    double w;    /* erfc width, m */
} eigen_profile;

/* The scene's profile (R = prestress.R_over_L * plate.size). */
eigen_profile eigen_profile_of(const scene_t *s);

/* Nodal apparent inelastic stress T*_i = 2 (lambda + mu) e(r_i) (Pa) and the eigenstrain
 * e(r_i) itself, r measured from the plate centre.  Arrays of lat->n, caller-owned. */
void eigen_nodal(const lattice_t *lat, const material_props *mp, const eigen_profile *p,
                 double *T, double *e);
/* The same at nodes [i0, i1) alone (the other entries are left as they were). */
void eigen_nodal_range(const lattice_t *lat, const material_props *mp, const eigen_profile *p,
                       double *T, double *e, size_t i0, size_t i1);

/* The constant load per unit mass of the bond pre-stress (§3a):
 * fc_i = -sum_{j intact} (T*_i + T*_j) / (3 a rho) r_ij.  Overwrites fcx, fcy. */
void eigen_bond_loads(const lattice_t *lat, double rho, const double *T, double *fcx, double *fcy);
/* The same for the nodes of rows [k0, k1) (T read in rows k0 - 1 .. k1). */
void eigen_bond_loads_rows(const lattice_t *lat, double rho, const double *T, double *fcx, double *fcy, int k0,
                           int k1);

/* The change of node i's constant load when its bond in direction d goes (§3a, §3c):
 * free faces:  +(T_i + T_j) / (3 a rho) r_d   (the bond's pre-stress leaves with it);
 * study faces: +(T_j - T_i) / (3 a rho) r_d   (the body force recomputed over intact
 *              bonds, the outer traction kept), i.e. the free change plus -2 T_i/(3 a rho) r_d. */
void eigen_break_load(double a, double rho, double Ti, double Tj, int d, crack_faces faces,
                      double *dfx, double *dfy);

#endif
