/* test_budget.c: the stability limit of the damped Verlet update against the roots of its
 * recurrence, and the energy-budget bound that fails a run whose balance is lost. */
#include <complex.h>
#include <math.h>

#include "material.h"
#include "run.h"
#include "testlib.h"

/* Largest root modulus of lambda^2 - (2 - w^2 - z) lambda + (1 - z) = 0, the recurrence of
 * one mode (w = omega dt, z = zeta dt). */
static double spectral_radius(double omega, double zeta, double dt)
{
    double w2 = omega * omega * dt * dt, z = zeta * dt;
    double b = -(2.0 - w2 - z), c = 1.0 - z;
    double complex d = csqrt((double complex)(b * b - 4.0 * c));
    double complex l1 = (-b + d) / 2.0, l2 = (-b - d) / 2.0;
    return fmax(cabs(l1), cabs(l2));
}

/* The same mode stepped as run.c steps it, from u = 1 at rest: the largest amplitude of
 * the first and of the last 1000 of n steps. */
static void stepped(double omega, double zeta, double dt, int n, double *early, double *late)
{
    double um = 1.0, u = 1.0;
    *early = *late = 0;
    for (int k = 0; k < n; k++) {
        double v = (u - um) / dt;
        double up = 2.0 * u - um + dt * dt * (-omega * omega * u - zeta * v);
        um = u, u = up;
        if (!isfinite(u)) { /* overflowed: grown without bound */
            *late = INFINITY;
            return;
        }
        if (k < 1000)
            *early = fmax(*early, fabs(u));
        if (k >= n - 1000)
            *late = fmax(*late, fabs(u));
    }
}

int main(void)
{
    /* Glass at a = 0.6 mm on the 60 mm plate: omega_max and zeta from dynamics.zeta. */
    material_t g = material_glass();
    material_props p;
    err_t e = {0};
    material_derive(&g, &p, &e);
    double kn, kt, a = 6e-4, L = 0.06;
    material_bond_stiffness(&p, a, &kn, &kt);
    double wmax = material_omega_max(kn, kt);
    t_rel(material_dt_max(wmax, 0.0), 2.0 / wmax, 1e-15, "without damping the limit is 2 / omega_max");
    static const double zetas[] = {0.1, 10, 150, 1000};
    for (int k = 0; k < 4; k++) {
        double zeta = zetas[k] * 2.0 * p.cr / L, lim = material_dt_max(wmax, zeta);
        double below = spectral_radius(wmax, zeta, 0.999 * lim), above = spectral_radius(wmax, zeta, 1.001 * lim);
        t_check(below < 1.0 && above > 1.0,
                "dynamics.zeta = 1000 and below: the recurrence's roots leave the unit circle at dt_max",
                "zeta %g: dt_max %.6g s (undamped %.6g s), radius %.9f below, %.9f above", zetas[k], lim,
                2.0 / wmax, below, above);
        double b0, b1, a0, a1;
        stepped(wmax, zeta, 0.999 * lim, 20000, &b0, &b1);
        stepped(wmax, zeta, 1.001 * lim, 20000, &a0, &a1);
        t_check(b1 < b0 && !(a1 < 1e3 * a0),
                "stepped 20,000 times, the top mode decays below dt_max and grows without bound above",
                "zeta %g: below %.3g then %.3g, above %.3g then %.3g", zetas[k], b0, b1, a0, a1);
    }
    /* The case: dynamics.zeta = 150 at dt_factor 0.45 is beyond the damped limit,
     * though inside the undamped one. */
    double zeta = 150 * 2.0 * p.cr / L, dt = 0.45 * a / p.cr;
    t_check(dt < 2.0 / wmax && !(dt < material_dt_max(wmax, zeta)),
            "zeta 150 at dt_factor 0.45: stable undamped, unstable damped", "dt %.6g, limits %.6g and %.6g", dt,
            2.0 / wmax, material_dt_max(wmax, zeta));

    /* The budget bound: a residual past RUN_BUDGET_MAX of the scale, or a non-finite
     * energy, fails the run as NONFINITE; round-off passes. */
    series_rec r = {.step = 7, .tn = 0.1, .K = 1.0, .V = 2.0, .residual = 1e-13};
    double rel = 0;
    t_check(run_check_energy(&r, 1.0, &rel, &e) == ERR_OK && rel == 1e-13, "a residual of round-off passes", "%s", e.msg);
    r.residual = 2.0 * RUN_BUDGET_MAX;
    t_check(run_check_energy(&r, 1.0, &rel, &e) == ERR_NONFINITE, "a residual past the bound fails as NONFINITE",
            "%s", e.msg);
    r.residual = 0.5 * RUN_BUDGET_MAX * 1e3;
    t_check(run_check_energy(&r, 1e3, &rel, &e) == ERR_OK, "the bound is relative to the energy scale", "%s", e.msg);
    r.residual = 0, r.K = INFINITY;
    t_check(run_check_energy(&r, 1.0, &rel, &e) == ERR_NONFINITE, "an infinite kinetic energy fails as NONFINITE",
            "%s", e.msg);
    r.K = 1.0, r.V = NAN;
    t_check(run_check_energy(&r, 1.0, &rel, &e) == ERR_NONFINITE, "a NaN potential fails as NONFINITE", "%s", e.msg);
    return t_done();
}
