/* material.c: elastic constants, Rayleigh speed and bond stiffnesses. */
#include "material.h"

#include <math.h>
#include <stddef.h>

#include "lattice.h" /* LATTICE_SIN60 */

material_t material_glass(void)
{
    return (material_t){.E = 70e9, .nu = 0.2, .rho = 2500.0, .plane = PLANE_STRAIN};
}

/* R(eta) = (2 - eta^2)^2 - 4 sqrt(1 - eta^2) sqrt(1 - eta^2 q), q = cs^2/cl^2.
 * R(0) = 0 trivially, R > 0 just above 0 after dividing out the eta^2 root, R(1) = 1 > 0;
 * the physical root is where R changes sign inside (0, 1).  We bracket it on R/eta^2,
 * whose sign at eta -> 0 is 2(1 - q)... negative-definite change is found by scanning. */
static double rayleigh_fn(double eta, double q)
{
    double e2 = eta * eta;
    double t = 2.0 - e2;
    return t * t - 4.0 * sqrt(1.0 - e2) * sqrt(1.0 - e2 * q);
}

double material_rayleigh_eta(double cs_over_cl)
{
    double q = cs_over_cl * cs_over_cl;
    /* Near eta = 0, R ~ 2 (q - 1) eta^2 < 0; R(1) = 1 > 0: one sign change in (0, 1). */
    double lo = 1e-3, hi = 1.0;
    for (int it = 0; it < 200 && hi - lo > 1e-15; it++) {
        double mid = 0.5 * (lo + hi);
        if (rayleigh_fn(mid, q) < 0.0)
            lo = mid;
        else
            hi = mid;
    }
    double eta = 0.5 * (lo + hi);
    /* Newton polish with a numerical derivative: bisection is already at 1e-15. */
    for (int it = 0; it < 3; it++) {
        double h = 1e-7, f = rayleigh_fn(eta, q);
        double df = (rayleigh_fn(eta + h, q) - rayleigh_fn(eta - h, q)) / (2.0 * h);
        if (df == 0.0)
            break;
        double next = eta - f / df;
        if (!(next > lo - 1e-12 && next < hi + 1e-12))
            break;
        eta = next;
    }
    return eta;
}

err_code material_derive(const material_t *m, material_props *p, err_t *e)
{
    if (!(m->E > 0.0) || !isfinite(m->E))
        return err_set_at(e, ERR_SCENE_RANGE, NULL, 0, "material.E",
                          "Young's modulus must be positive and finite (got %g Pa)", m->E);
    if (!(m->rho > 0.0) || !isfinite(m->rho))
        return err_set_at(e, ERR_SCENE_RANGE, NULL, 0, "material.rho",
                          "density must be positive and finite (got %g kg/m^3)", m->rho);
    double numax = m->plane == PLANE_STRAIN ? 0.25 : 1.0 / 3.0;
    if (!(m->nu > -1.0 && m->nu < 0.5))
        return err_set_at(e, ERR_SCENE_RANGE, NULL, 0, "material.nu",
                          "Poisson's ratio must lie in (-1, 0.5) (got %g)", m->nu);
    double mu = m->E / (2.0 * (1.0 + m->nu));
    double lambda = m->plane == PLANE_STRAIN ? m->E * m->nu / ((1.0 + m->nu) * (1.0 - 2.0 * m->nu))
                                             : m->E * m->nu / (1.0 - m->nu * m->nu);
    /* k_t >= 0  <=>  cl^2 <= 3 cs^2  <=>  lambda <= mu (tolerate round-off at equality). */
    if (lambda > mu * (1.0 + 1e-12))
        return err_set_at(e, ERR_SCENE_UNSTABLE_NETWORK, NULL, 0, "material.nu",
                          "nu = %g gives c_l^2 > 3 c_s^2, so the transverse bond stiffness k_t is "
                          "negative and the network is unstable; expected nu <= %g for plane %s",
                          m->nu, numax, m->plane == PLANE_STRAIN ? "strain" : "stress");
    if (lambda > mu)
        lambda = mu;
    p->lambda = lambda;
    p->mu = mu;
    p->kappa = 0.5 * (mu - lambda);
    p->cl = sqrt((lambda + 2.0 * mu) / m->rho);
    p->cs = sqrt(mu / m->rho);
    p->eta = material_rayleigh_eta(p->cs / p->cl);
    p->cr = p->eta * p->cs;
    return ERR_OK;
}

void material_bond_stiffness(const material_props *p, double a, double *kn, double *kt)
{
    double cl2 = p->cl * p->cl, cs2 = p->cs * p->cs;
    *kn = (cl2 - cs2 / 3.0) / (a * a);
    *kt = (cs2 - cl2 / 3.0) / (a * a);
    if (*kt < 0.0)
        *kt = 0.0; /* round-off at the stability edge */
}

/* Dispersion of the triangular network: the dynamical matrix at wave vector k is
 * D(k) = sum_d 2 (1 - cos(a k . r_d)) K_d over the three bond directions d, with
 * K_d = (k_n - k_t) r_d r_d + k_t I.  At the zone corner K all three cosines are -1/2 and
 * omega^2 = 9/2 (k_n + k_t); at the edge centre M omega^2 = 6 k_n + 2 k_t.  Which is larger
 * depends on k_t / k_n, so the maximum is found by a coarse search over the zone refined
 * around the best point: it does not rest on the hand calculation. */
static double omega2_at(double kn, double kt, double kx, double ky)
{
    static const double rx[3] = {1.0, 0.5, -0.5};
    static const double ry[3] = {0.0, LATTICE_SIN60, LATTICE_SIN60};
    double dxx = 0, dxy = 0, dyy = 0;
    for (int d = 0; d < 3; d++) {
        double w = 2.0 * (1.0 - cos(kx * rx[d] + ky * ry[d]));
        dxx += w * ((kn - kt) * rx[d] * rx[d] + kt);
        dxy += w * ((kn - kt) * rx[d] * ry[d]);
        dyy += w * ((kn - kt) * ry[d] * ry[d] + kt);
    }
    double tr = dxx + dyy, det = dxx * dyy - dxy * dxy;
    return 0.5 * tr + sqrt(fmax(0.25 * tr * tr - det, 0.0));
}

double material_omega_max(double kn, double kt)
{
    double best = 0.0, bx = 0.0, by = 0.0, h = 4.0 * M_PI / 120;
    for (int i = 0; i <= 120; i++)
        for (int j = 0; j <= 120; j++) {
            /* a k spans [-2 pi, 2 pi]^2, which covers the Brillouin zone. */
            double kx = -2.0 * M_PI + i * h, ky = -2.0 * M_PI + j * h;
            double w = omega2_at(kn, kt, kx, ky);
            if (w > best)
                best = w, bx = kx, by = ky;
        }
    for (int level = 0; level < 40; level++) {
        double cx = bx, cy = by;
        for (int i = -4; i <= 4; i++)
            for (int j = -4; j <= 4; j++) {
                double w = omega2_at(kn, kt, cx + i * h / 4, cy + j * h / 4);
                if (w > best)
                    best = w, bx = cx + i * h / 4, by = cy + j * h / 4;
            }
        h /= 2;
    }
    return sqrt(best);
}

double material_dt_max(double omega_max, double zeta)
{
    /* The mode's recurrence lambda^2 - (2 - w^2 - z) lambda + (1 - z) = 0, w = omega dt,
     * z = zeta dt, has both roots inside the unit circle (Jury's conditions) exactly when
     * 0 < z < 2 and w^2 + 2 z < 4; the second implies the first, and gives the root of
     * omega^2 dt^2 + 2 zeta dt - 4 = 0 as the limit, written without cancellation. */
    return 4.0 / (zeta + sqrt(zeta * zeta + 4.0 * omega_max * omega_max));
}
