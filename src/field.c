/* field.c: strain, residual stress, principal values and energies of a displacement field. */
#include "field.h"

#include "clones.h"

#include <math.h>
#include <stdlib.h>

/* The least-squares strain of node i from its bonds m (offsets off, table entry t; ia =
 * 1/a): the sums H of the bond differences times the bond directions, then the gradient.
 * Inlined where m is a constant (the six-bond loop of a frame), the bond tests fold away. */
static inline __attribute__((always_inline)) void
node_strain(size_t i, const long *off, unsigned m, const lattice_lsq *t, double ia,
            const double *restrict ux, const double *restrict uy, double *exx, double *eyy,
            double *exy)
{
    double H0 = 0.0, H1 = 0.0, H2 = 0.0, H3 = 0.0;
    for (int d = 0; d < 6; d++)
        if (m >> d & 1) {
            size_t j = (size_t)((long)i + off[d]);
            double dx = ux[j] - ux[i], dy = uy[j] - uy[i];
            H0 += dx * lattice_dir_x[d];
            H1 += dx * lattice_dir_y[d];
            H2 += dy * lattice_dir_x[d];
            H3 += dy * lattice_dir_y[d];
        }
    double gxy = (H0 * t->mxy + H1 * t->myy) * ia, gyx = (H2 * t->mxx + H3 * t->mxy) * ia;
    *exx = (H0 * t->mxx + H1 * t->mxy) * ia;
    *eyy = (H2 * t->mxy + H3 * t->myy) * ia;
    *exy = 0.5 * (gxy + gyx);
}

/* sigma_e = C : (eps - e I) in plane strain, (lam, mu2 = 2 mu). */
static inline void stress_of(double exx, double eyy, double exy, double ei, double lam,
                             double mu2, double *sxx, double *syy, double *sxy)
{
    double axx = exx - ei, ayy = eyy - ei, tr = axx + ayy;
    *sxx = lam * tr + mu2 * axx;
    *syy = lam * tr + mu2 * ayy;
    *sxy = mu2 * exy;
}

/* The larger principal value with sqrt for hypot (no overflow at stresses), as a frame
 * takes it. */
static inline double max_principal_sqrt(double sxx, double syy, double sxy)
{
    double c = 0.5 * (sxx + syy), h = 0.5 * (sxx - syy);
    return c + sqrt(h * h + sxy * sxy);
}

bool field_node_strain(const lattice_t *lat, const double *ux, const double *uy, size_t i,
                       double *exx, double *eyy, double *exy)
{
    unsigned m = lat->mask[i];
    const lattice_lsq *t = &lattice_lsq_table[m];
    if (!t->spans) {
        *exx = *eyy = *exy = 0.0;
        return false;
    }
    node_strain(i, lat->row_off[lat->row_of[i]], m, t, 1.0 / lat->a, ux, uy, exx, eyy, exy);
    return true;
}

double field_max_principal(double sxx, double syy, double sxy)
{
    double c = 0.5 * (sxx + syy), r = hypot(0.5 * (sxx - syy), sxy);
    return c + r;
}

void field_principal(double sxx, double syy, double sxy, double *smax, double *smin, double *angle)
{
    double c = 0.5 * (sxx + syy), r = hypot(0.5 * (sxx - syy), sxy);
    *smax = c + r;
    *smin = c - r;
    *angle = 0.5 * atan2(2.0 * sxy, sxx - syy);
}

double field_bond_strain(const lattice_t *lat, const double *ux, const double *uy,
                         const double *e, size_t b)
{
    size_t i, j;
    lattice_bond_nodes(lat, b, &i, &j);
    double a[3], c[3];
    bool si = field_node_strain(lat, ux, uy, i, &a[0], &a[1], &a[2]);
    bool sj = field_node_strain(lat, ux, uy, j, &c[0], &c[1], &c[2]);
    return field_bond_strain_ends(lat, ux, uy, e, b, si, a, sj, c);
}

/* The strain of bond b from its ends' (field_bond_strain_ends) when it reaches thr: true
 * and the strain in *s; false when it is below thr.  The decision and *s are those of
 * field_bond_strain_ends, but a bond whose strain is clearly below thr is told without
 * hypot: c + sqrt(h^2 + x^2) is within a few ulps of c + hypot(h, x) (each of the squares,
 * the sum and the root is rounded once, 2^-53 each; hypot to within an ulp) wherever the
 * squares neither overflow (then the estimate is inf, and hypot decides) nor underflow
 * (absolute error under 1e-300), so a margin of 1e-12 of |c| + r, plus 1e-300, is safe. */
bool field_bond_strain_reaches(const lattice_t *lat, const double *ux, const double *uy, const double *e,
                               size_t b, bool si, const double ai[3], bool sj, const double cj[3], double thr,
                               double *s)
{
    size_t i, j;
    lattice_bond_nodes(lat, b, &i, &j);
    double a[3] = {ai[0], ai[1], ai[2]}, c[3] = {cj[0], cj[1], cj[2]};
    if (e) {
        a[0] -= e[i], a[1] -= e[i];
        c[0] -= e[j], c[1] -= e[j];
    }
    double t[3];
    if (si && sj)
        t[0] = 0.5 * (a[0] + c[0]), t[1] = 0.5 * (a[1] + c[1]), t[2] = 0.5 * (a[2] + c[2]);
    else if (si)
        t[0] = a[0], t[1] = a[1], t[2] = a[2];
    else if (sj)
        t[0] = c[0], t[1] = c[1], t[2] = c[2];
    else {
        /* Neither end spans the plane: the bond's own elongation along r is its only strain. */
        int k = (int)(b % 3);
        double el = ((ux[j] - ux[i]) * lattice_dir_x[k] + (uy[j] - uy[i]) * lattice_dir_y[k]) / lat->a;
        if (e)
            el -= 0.5 * (e[i] + e[j]);
        *s = el > 0.0 ? el : 0.0;
        return *s >= thr;
    }
    const double cc = 0.5 * (t[0] + t[1]), h = 0.5 * (t[0] - t[1]);
    const double r = sqrt(h * h + t[2] * t[2]);
    if (cc + r < thr - (1e-12 * (fabs(cc) + r) + 1e-300))
        return false;
    *s = field_max_principal(t[0], t[1], t[2]);
    return *s >= thr;
}

double field_bond_strain_ends(const lattice_t *lat, const double *ux, const double *uy, const double *e,
                              size_t b, bool si, const double ai[3], bool sj, const double cj[3])
{
    double s = 0.0;
    field_bond_strain_reaches(lat, ux, uy, e, b, si, ai, sj, cj, -INFINITY, &s);
    return s;
}

/* Maximum principal residual stress of node i, which has six bonds at offsets o: the
 * arithmetic of field_node_strain and field_compute, with max_principal_sqrt. */
static inline __attribute__((always_inline)) float
smax_six(size_t i, const long o[6], const lattice_lsq *t, double ia, double lam, double mu2,
         const double *restrict ux, const double *restrict uy, double ei)
{
    double exx, eyy, exy, sxx, syy, sxy;
    node_strain(i, o, 63, t, ia, ux, uy, &exx, &eyy, &exy);
    stress_of(exx, eyy, exy, ei, lam, mu2, &sxx, &syy, &sxy);
    return (float)max_principal_sqrt(sxx, syy, sxy);
}

/* smax_six over nodes [i0, i1) of a row, all with six bonds. */
CLONES static void smax_full(const lattice_t *lat, const long *off, size_t i0, size_t i1, double lam,
                      double mu2, const double *restrict ux, const double *restrict uy,
                      const double *restrict e, float *restrict smax)
{
    const lattice_lsq t = lattice_lsq_table[63];
    const long o[6] = {off[0], off[1], off[2], off[3], off[4], off[5]};
    const double ia = 1.0 / lat->a;
    if (e) {
#pragma omp simd
        for (size_t i = i0; i < i1; i++)
            smax[i] = smax_six(i, o, &t, ia, lam, mu2, ux, uy, e[i]);
    } else {
#pragma omp simd
        for (size_t i = i0; i < i1; i++)
            smax[i] = smax_six(i, o, &t, ia, lam, mu2, ux, uy, 0.0);
    }
}

/* The maximum principal value alone (a frame's field), row by row: runs of nodes with six
 * bonds through smax_full, the others through field_node_strain. */
static void smax_rows(const lattice_t *lat, double lam, double mu2, const double *ux,
                      const double *uy, const double *e, float *smax, int k0, int k1)
{
#pragma omp parallel for schedule(static)
    for (int k = k0; k < k1; k++) {
        const long *off = lat->row_off[k];
        size_t i1 = lat->row_start[k + 1];
        for (size_t i = lat->row_start[k]; i < i1;) {
            size_t j = i;
            while (j < i1 && lat->mask[j] == 63)
                j++;
            smax_full(lat, off, i, j, lam, mu2, ux, uy, e, smax);
            for (i = j; i < i1 && lat->mask[i] != 63; i++) {
                double exx, eyy, exy, sxx = 0.0, syy = 0.0, sxy = 0.0;
                if (field_node_strain(lat, ux, uy, i, &exx, &eyy, &exy))
                    stress_of(exx, eyy, exy, e ? e[i] : 0.0, lam, mu2, &sxx, &syy, &sxy);
                smax[i] = (float)max_principal_sqrt(sxx, syy, sxy);
            }
        }
    }
}

void field_compute(const lattice_t *lat, const material_props *mp, const double *ux,
                   const double *uy, const double *e, const field_out *o)
{
    field_compute_rows(lat, mp, ux, uy, e, o, 0, lat->nrows);
}

void field_compute_rows(const lattice_t *lat, const material_props *mp, const double *ux,
                        const double *uy, const double *e, const field_out *o, int k0, int k1)
{
    double lam = mp->lambda, mu2 = 2.0 * mp->mu;
    if (o->smax && !o->smin && !o->exx && !o->sxx && !o->no_strain) {
        smax_rows(lat, lam, mu2, ux, uy, e, o->smax, k0, k1);
        return;
    }
    /* The general form, node by node, into the arrays from node i0 on. */
    size_t i0 = lat->row_start[k0], i1 = lat->row_start[k1];
    field_out at = *o;
    double **d[] = {&at.exx, &at.eyy, &at.exy, &at.sxx, &at.syy, &at.sxy};
    float **f[] = {&at.smax, &at.smin, &at.angle};
    for (size_t q = 0; q < sizeof d / sizeof *d; q++)
        if (*d[q])
            *d[q] += i0;
    for (size_t q = 0; q < sizeof f / sizeof *f; q++)
        if (*f[q])
            *f[q] += i0;
    if (at.no_strain)
        at.no_strain += i0;
    field_compute_range(lat, mp, ux, uy, e, i0, i1, &at);
}

void field_compute_range(const lattice_t *lat, const material_props *mp, const double *ux,
                         const double *uy, const double *e, size_t i0, size_t i1, const field_out *o)
{
    double lam = mp->lambda, mu2 = 2.0 * mp->mu;
#pragma omp parallel for schedule(static)
    for (size_t i = i0; i < i1; i++) {
        size_t k = i - i0;
        double exx, eyy, exy;
        bool own = field_node_strain(lat, ux, uy, i, &exx, &eyy, &exy);
        if (o->exx)
            o->exx[k] = exx, o->eyy[k] = eyy, o->exy[k] = exy;
        if (o->no_strain)
            o->no_strain[k] = !own;
        double sxx = 0.0, syy = 0.0, sxy = 0.0;
        if (own)
            stress_of(exx, eyy, exy, e ? e[i] : 0.0, lam, mu2, &sxx, &syy, &sxy);
        if (o->sxx)
            o->sxx[k] = sxx, o->syy[k] = syy, o->sxy[k] = sxy;
        if (o->smin) {
            double smax, smin, ang;
            field_principal(sxx, syy, sxy, &smax, &smin, &ang);
            o->smax[k] = (float)smax;
            o->smin[k] = (float)smin;
            o->angle[k] = (float)(ang + lat->angle); /* to the plate frame */
        } else if (o->smax) {
            o->smax[k] = (float)field_max_principal(sxx, syy, sxy);
        }
    }
}

field_extremes field_stress_extremes(const lattice_t *lat, const float *smax, const float *smin)
{
    return field_stress_extremes_rows(lat, smax, smin, 0, lat->nrows);
}

field_extremes field_stress_extremes_rows(const lattice_t *lat, const float *smax, const float *smin, int k0,
                                          int k1)
{
    size_t i0 = lat->row_start[k0], i1 = lat->row_start[k1];
    field_extremes x = {.smax = -INFINITY, .smin = INFINITY, .smax_node = i0, .smin_node = i0};
    for (size_t i = i0; i < i1; i++) {
        if (!(lat->flag[i] & NODE_ACTIVE))
            continue;
        if (smax[i] > x.smax)
            x.smax = smax[i], x.smax_node = i;
        if (smin[i] < x.smin)
            x.smin = smin[i], x.smin_node = i;
    }
    if (i1 > i0) {
        x.smax_x = lat->x[x.smax_node], x.smax_y = lat->y[x.smax_node];
        x.smin_x = lat->x[x.smin_node], x.smin_y = lat->y[x.smin_node];
    }
    return x;
}

double field_bond_strain_max(const lattice_t *lat, const double *ux, const double *uy,
                             const double *e, size_t *bond)
{
    return field_bond_strain_max_rows(lat, ux, uy, e, 0, lat->nrows, bond);
}

double field_bond_strain_max_rows(const lattice_t *lat, const double *ux, const double *uy, const double *e,
                                  int k0, int k1, size_t *bond)
{
    int nr = k1 > k0 ? k1 - k0 : 0;
    double *row_best = malloc((size_t)(nr ? nr : 1) * sizeof *row_best);
    size_t *row_bond = malloc((size_t)(nr ? nr : 1) * sizeof *row_bond);
    if (!row_best || !row_bond) {
        free(row_best);
        free(row_bond);
        return NAN;
    }
#pragma omp parallel for schedule(static)
    for (int k = k0; k < k1; k++) {
        double best = -INFINITY;
        size_t bb = 0;
        for (size_t i = lat->row_start[k]; i < lat->row_start[k + 1]; i++)
            for (int d = 0; d < 3; d++)
                if (lat->bond[3 * i + d] == BOND_INTACT) {
                    double s = field_bond_strain(lat, ux, uy, e, 3 * i + (size_t)d);
                    if (s > best)
                        best = s, bb = 3 * i + (size_t)d;
                }
        row_best[k - k0] = best;
        row_bond[k - k0] = bb;
    }
    double best = -INFINITY;
    size_t bb = 0;
    for (int k = 0; k < nr; k++)
        if (row_best[k] > best)
            best = row_best[k], bb = row_bond[k];
    free(row_best);
    free(row_bond);
    if (bond)
        *bond = bb;
    return best;
}

void field_stored_energy_rows(const lattice_t *lat, const material_props *mp, const double *ux,
                              const double *uy, const double *e, int k0, int k1, double *rs)
{
#pragma omp parallel for schedule(static)
    for (int k = k0; k < k1; k++) {
        double s = 0.0;
        for (size_t i = lat->row_start[k]; i < lat->row_start[k + 1]; i++) {
            double exx, eyy, exy;
            if (!field_node_strain(lat, ux, uy, i, &exx, &eyy, &exy))
                continue;
            double ei = e ? e[i] : 0.0;
            double axx = exx - ei, ayy = eyy - ei, tr = axx + ayy;
            s += 0.5 * (mp->lambda * tr * tr + 2.0 * mp->mu * (axx * axx + ayy * ayy + 2.0 * exy * exy));
        }
        rs[k] = s;
    }
}

double field_stored_energy_sum(const lattice_t *lat, const double *rs)
{
    double U = 0.0;
    for (int k = 0; k < lat->nrows; k++)
        U += rs[k];
    return U * lat->node_area;
}

double field_stored_energy(const lattice_t *lat, const material_props *mp, const double *ux,
                           const double *uy, const double *e)
{
    double *rs = calloc((size_t)lat->nrows, sizeof *rs);
    if (!rs)
        return NAN;
    field_stored_energy_rows(lat, mp, ux, uy, e, 0, lat->nrows, rs);
    double U = field_stored_energy_sum(lat, rs);
    free(rs);
    return U;
}

void field_spring_energy_rows(const lattice_t *lat, double kn, double kt, const double *ux,
                              const double *uy, int k0, int k1, double *rs)
{
    double kd = kn - kt;
#pragma omp parallel for schedule(static)
    for (int k = k0; k < k1; k++) {
        const long *off = lat->row_off[k];
        double s = 0.0;
        for (size_t i = lat->row_start[k]; i < lat->row_start[k + 1]; i++) {
            unsigned m = lat->mask[i];
            for (int d = 0; d < 3; d++)
                if (m >> d & 1) {
                    size_t j = (size_t)((long)i + off[d]);
                    double dx = ux[j] - ux[i], dy = uy[j] - uy[i];
                    double dn = dx * lattice_dir_x[d] + dy * lattice_dir_y[d];
                    s += kd * dn * dn + kt * (dx * dx + dy * dy);
                }
        }
        rs[k] = s;
    }
}

double field_spring_energy_sum(const lattice_t *lat, double rho, const double *rs)
{
    double U = 0.0;
    for (int k = 0; k < lat->nrows; k++)
        U += rs[k];
    return 0.5 * rho * lat->node_area * U;
}

double field_spring_energy(const lattice_t *lat, double rho, double kn, double kt,
                           const double *ux, const double *uy)
{
    double *rs = calloc((size_t)lat->nrows, sizeof *rs);
    if (!rs)
        return NAN;
    field_spring_energy_rows(lat, kn, kt, ux, uy, 0, lat->nrows, rs);
    double U = field_spring_energy_sum(lat, rho, rs);
    free(rs);
    return U;
}
