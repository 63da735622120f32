/* eigen.c: eigenstrain profiles and the bond pre-stress loads. */
#include "eigen.h"

#include <math.h>

/* eps0 [1 - (1 - r/R)^m] inside R, eps0 outside: the study's profile, zero at the centre
 * with a kink there (e grows linearly in r), flat at R. */
static double profile_study(const eigen_profile *p, double r)
{
    if (r >= p->R)
        return p->eps0;
    return p->eps0 * (1.0 - pow(1.0 - r / p->R, p->m));
}

static double profile_uniform(const eigen_profile *p, double r) { return p->eps0; }

static double profile_power(const eigen_profile *p, double r)
{
    if (r >= p->R)
        return p->eps0;
    return p->eps0 * pow(r / p->R, p->m);
}

static double profile_erfc(const eigen_profile *p, double r)
{
    if (r >= p->R)
        return p->eps0;
    return p->eps0 * erfc((p->R - r) / p->w);
}

eigen_profile eigen_profile_of(const scene_t *s)
{
    eigen_profile p = {
        .eps0 = s->prestress.eps0,
        .m = s->prestress.m,
        .R = s->prestress.R_over_L * s->plate.size,
        .w = s->prestress.width,
    };
    switch (s->prestress.profile) {
    case PROFILE_UNIFORM: p.fn = profile_uniform; break;
    case PROFILE_POWER: p.fn = profile_power; break;
    case PROFILE_ERFC: p.fn = profile_erfc; break;
    default: p.fn = profile_study; break;
    }
    return p;
}

void eigen_nodal(const lattice_t *lat, const material_props *mp, const eigen_profile *p,
                 double *T, double *e)
{
    eigen_nodal_range(lat, mp, p, T, e, 0, lat->n);
}

void eigen_nodal_range(const lattice_t *lat, const material_props *mp, const eigen_profile *p,
                       double *T, double *e, size_t i0, size_t i1)
{
    double c = 2.0 * (mp->lambda + mp->mu);
#pragma omp parallel for schedule(static)
    for (size_t i = i0; i < i1; i++) {
        double r = sqrt(lat->x[i] * lat->x[i] + lat->y[i] * lat->y[i]);
        double ei = p->fn(p, r);
        if (e)
            e[i] = ei;
        T[i] = c * ei;
    }
}

void eigen_bond_loads(const lattice_t *lat, double rho, const double *T, double *fcx, double *fcy)
{
    eigen_bond_loads_rows(lat, rho, T, fcx, fcy, 0, lat->nrows);
}

void eigen_bond_loads_rows(const lattice_t *lat, double rho, const double *T, double *fcx, double *fcy, int k0,
                           int k1)
{
    double s = 1.0 / (3.0 * lat->a * rho);
#pragma omp parallel for schedule(static)
    for (int k = k0; k < k1; k++) {
        const long *off = lat->row_off[k];
        for (size_t i = lat->row_start[k]; i < lat->row_start[k + 1]; i++) {
            unsigned m = lat->mask[i];
            double fx = 0.0, fy = 0.0;
            for (int d = 0; d < 6; d++)
                if (m >> d & 1) {
                    double p = (T[i] + T[(size_t)((long)i + off[d])]) * s;
                    fx -= p * lattice_dir_x[d];
                    fy -= p * lattice_dir_y[d];
                }
            fcx[i] = fx;
            fcy[i] = fy;
        }
    }
}

void eigen_break_load(double a, double rho, double Ti, double Tj, int d, crack_faces faces,
                      double *dfx, double *dfy)
{
    double p = (faces == FACES_STUDY ? Tj - Ti : Ti + Tj) / (3.0 * a * rho);
    *dfx = p * lattice_dir_x[d];
    *dfy = p * lattice_dir_y[d];
}
