/* test_dynamic_waves.c: wave speeds of the unstressed network (docs/model.md §1-2, §3b):
 * P and S fronts of radial and torsional pulses against c_l and c_s, and a surface pulse
 * along a free straight edge against the Rayleigh speed, each from the front position at
 * many times, fitted linearly. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lattice.h"
#include "scene.h"
#include "step.h"
#include "testlib.h"

static int load(scene_t *s, const char *text)
{
    err_t e = {0};
    if (scene_load_text(s, text, strlen(text), "test", NULL, 0, &e)) {
        t_check(false, "scene loads", "%s", e.msg);
        return 1;
    }
    return 0;
}

/* Least-squares slope of y against x. */
static double slope(const double *x, const double *y, int n)
{
    double mx = 0, my = 0, sxy = 0, sxx = 0;
    for (int k = 0; k < n; k++)
        mx += x[k], my += y[k];
    mx /= n, my /= n;
    for (int k = 0; k < n; k++)
        sxy += (x[k] - mx) * (y[k] - my), sxx += (x[k] - mx) * (x[k] - mx);
    return sxy / sxx;
}

/* Largest |residual| of the linear fit, for the print-out (a straight track). */
static double fit_scatter(const double *x, const double *y, int n, double c)
{
    double mx = 0, my = 0, w = 0;
    for (int k = 0; k < n; k++)
        mx += x[k], my += y[k];
    mx /= n, my /= n;
    for (int k = 0; k < n; k++) {
        double r = fabs(y[k] - my - c * (x[k] - mx));
        w = r > w ? r : w;
    }
    return w;
}

/* The outermost local maximum of |p| (bins 1..nb-2) at least half the largest |p|, refined
 * by a parabola through it and its two neighbours; in bin units. */
static double outer_peak(const double *p, int nb)
{
    double big = 0;
    for (int b = 0; b < nb; b++)
        big = fabs(p[b]) > big ? fabs(p[b]) : big;
    for (int b = nb - 2; b >= 1; b--) {
        double y0 = fabs(p[b - 1]), y1 = fabs(p[b]), y2 = fabs(p[b + 1]);
        if (y1 >= 0.5 * big && y1 >= y0 && y1 >= y2) {
            double den = y0 - 2.0 * y1 + y2;
            return b + (den != 0.0 ? 0.5 * (y0 - y2) / den : 0.0);
        }
    }
    return -1;
}

/* The outermost point where |p| reaches frac of its largest value, linearly interpolated. */
static double outer_edge(const double *p, int nb, double frac)
{
    double big = 0;
    for (int b = 0; b < nb; b++)
        big = fabs(p[b]) > big ? fabs(p[b]) : big;
    double lev = frac * big;
    for (int b = nb - 1; b >= 1; b--)
        if (fabs(p[b - 1]) >= lev && fabs(p[b]) < lev)
            return b - 1 + (fabs(p[b - 1]) - lev) / (fabs(p[b - 1]) - fabs(p[b]));
    return -1;
}

/* A radial (torsional = false) or torsional pulse from the centre of an unstressed disk of
 * radius 250 a, at rest: u = A g(r) r_hat or A g(r) theta_hat, g(r) = (r/w) exp(-(r/w)^2), the
 * gradient (curl) of a Gaussian potential, so the pulse is pure P (S) in the long-wave limit;
 * w = 8 a, so the pulse spans about 50 spacings.  The ring-averaged u_r (u_theta) profile is
 * taken every few steps; the outgoing pulse's peak and its 10% leading edge are tracked while
 * the front is between 50 a and 200 a (no reflection from the rim yet). */
static void bulk_pulse(bool torsional)
{
    scene_t s;
    if (load(&s, "plate: {shape: disk, size: 0.5}\nlattice: {a: 1.0e-3}\n"
                 "dynamics: {dt_factor: 0.45, zeta: 0, t_end: 1}\n"))
        return;
    err_t e = {0};
    material_props mp;
    lattice_t lat;
    material_derive(&s.material, &mp, &e);
    if (lattice_create(&lat, &s, &e)) {
        t_check(false, "lattice", "%s", e.msg);
        return;
    }
    const double a = lat.a, w = 8.0 * a, A = 1e-6 * a;
    double *ux = calloc(lat.n, sizeof(double)), *uy = calloc(lat.n, sizeof(double));
    for (size_t i = 0; i < lat.n; i++) {
        double x = lat.x[i], y = lat.y[i], r = hypot(x, y);
        if (r == 0.0)
            continue;
        double g = A * (r / w) * exp(-(r / w) * (r / w));
        double cx = x / r, cy = y / r;
        ux[i] = torsional ? -g * cy : g * cx;
        uy[i] = torsional ? g * cx : g * cy;
    }
    step_state st;
    if (step_init(&st, &lat, &s, &mp, NULL, NULL, ux, uy, &e)) {
        t_check(false, "step_init", "%s", e.msg);
        return;
    }
    const double c = torsional ? mp.cs : mp.cl;
    const double bw = 0.5 * a; /* bin width */
    const int nb = (int)(240.0 * a / bw);
    double *prof = calloc((size_t)nb, sizeof(double)), *cnt = calloc((size_t)nb, sizeof(double));
    enum { MAXS = 256 };
    double tk[MAXS], rp[MAXS], re[MAXS];
    int ns = 0;
    double cross = 0, along = 0; /* largest off-mode and in-mode component over the samples */
    series_rec rec;
    size_t nbrk;
    for (int n = 1; ns < MAXS; n++) {
        step_advance(&st, false, &rec, &nbrk, &e);
        double t = n * st.dt, front = c * t;
        if (front > 200.0 * a)
            break;
        if (front < 50.0 * a || n % 4)
            continue;
        memset(prof, 0, (size_t)nb * sizeof(double));
        memset(cnt, 0, (size_t)nb * sizeof(double));
        for (size_t i = 0; i < lat.n; i++) {
            double x = lat.x[i], y = lat.y[i], r = hypot(x, y);
            int b = (int)(r / bw);
            if (r == 0.0 || b >= nb)
                continue;
            double cx = x / r, cy = y / r;
            double ur = st.ux[i] * cx + st.uy[i] * cy, ut = -st.ux[i] * cy + st.uy[i] * cx;
            double in = torsional ? ut : ur, off = torsional ? ur : ut;
            prof[b] += in, cnt[b] += 1;
            along = fabs(in) > along ? fabs(in) : along;
            cross = fabs(off) > cross ? fabs(off) : cross;
        }
        for (int b = 0; b < nb; b++)
            prof[b] = cnt[b] > 0 ? prof[b] / cnt[b] : 0.0;
        double pk = outer_peak(prof, nb), ed = outer_edge(prof, nb, 0.1);
        /* Bin b holds r in [b, b + 1) bw: its centre is (b + 1/2) bw. */
        tk[ns] = t, rp[ns] = (pk + 0.5) * bw, re[ns] = (ed + 0.5) * bw;
        ns++;
    }
    double vp = slope(tk, rp, ns), ve = slope(tk, re, ns);
    const char *wave = torsional ? "S" : "P", *cname = torsional ? "c_s" : "c_l";
    printf("%s pulse: %d samples, front from %.1f a to %.1f a; peak track: %.2f m/s (%+.3f%% of %s %.2f), "
           "straightness %.3f a; 10%% edge track: %.2f m/s (%+.3f%%), straightness %.3f a\n",
           wave, ns, rp[0] / a, rp[ns - 1] / a, vp, 100.0 * (vp / c - 1.0), cname, c,
           fit_scatter(tk, rp, ns, vp) / a, ve, 100.0 * (ve / c - 1.0), fit_scatter(tk, re, ns, ve) / a);
    char name[160];
    snprintf(name, sizeof name, "%s front (peak of the outgoing pulse, fitted over %d times) travels at %s within 1%%",
             wave, ns, cname);
    t_check(ns >= 20 && fabs(vp / c - 1.0) < 0.01, name, "%.2f m/s vs %.2f m/s, error %+.3f%%", vp, c,
            100.0 * (vp / c - 1.0));
    snprintf(name, sizeof name, "%s leading edge (10%% of the peak) travels at %s within 1%%", wave, cname);
    t_check(fabs(ve / c - 1.0) < 0.01, name, "%.2f m/s, error %+.3f%%", ve, 100.0 * (ve / c - 1.0));
    snprintf(name, sizeof name, "%s pulse stays pure: the other polarisation below 2%% of it", wave);
    t_check(cross < 0.02 * along, name, "%.3g of %.3g", cross, along);
    free(prof), free(cnt), free(ux), free(uy);
    step_free(&st);
    lattice_destroy(&lat);
}

/* Surface-wave speed of the network's free edge.  In the long-wave limit the network's
 * energy is the classical one plus kappa det(grad u) (§3b), which leaves the bulk alone but
 * makes the free-edge (normal n = y) conditions
 *   (lambda + kappa) u_x,x + (lambda + 2 mu) u_y,y = 0,   mu u_x,y + (mu - kappa) u_y,x = 0.
 * For u = grad phi + curl psi decaying as exp(p k y), exp(s k y), p = sqrt(1 - c^2/c_l^2),
 * s = sqrt(1 - c^2/c_s^2), their determinant is
 *   ((lambda + 2 mu) p^2 - lambda - kappa)(mu (1 + s^2) - kappa) - s p (2 mu - kappa)^2,
 * which at kappa = 0 is mu^2 [(2 - c^2/c_s^2)^2 - 4 s p], the Rayleigh equation. */
static double edge_det(const material_props *mp, double kappa, double c)
{
    double p = sqrt(1.0 - c * c / (mp->cl * mp->cl)), q = sqrt(1.0 - c * c / (mp->cs * mp->cs));
    double l = mp->lambda, m = mp->mu;
    return ((l + 2.0 * m) * p * p - l - kappa) * (m * (1.0 + q * q) - kappa) - q * p * (2.0 * m - kappa) * (2.0 * m - kappa);
}

static double edge_speed(const material_props *mp, double kappa)
{
    /* The root in (0.5 c_s, c_s): scan for the sign change, then bisect. */
    double lo = 0.5 * mp->cs, hi = mp->cs * (1.0 - 1e-12);
    const int N = 2000;
    double x0 = lo, f0 = edge_det(mp, kappa, lo);
    for (int k = 1; k <= N; k++) {
        double x1 = lo + (hi - lo) * k / N, f1 = edge_det(mp, kappa, x1);
        if ((f0 > 0) != (f1 > 0)) {
            lo = x0, hi = x1;
            break;
        }
        x0 = x1, f0 = f1;
    }
    double flo = edge_det(mp, kappa, lo);
    for (int it = 0; it < 200; it++) {
        double mid = 0.5 * (lo + hi), fm = edge_det(mp, kappa, mid);
        if ((fm > 0) == (flo > 0))
            lo = mid, flo = fm;
        else
            hi = mid;
    }
    return 0.5 * (lo + hi);
}

/* A localised normal displacement at the middle of the top edge (a horizontal lattice row)
 * of an unstressed square plate of 500 a, at rest: u_y = A exp(-((x^2 + (y - y_top)^2)/w^2)),
 * w = 10 a.  The surface pulse's peak of |u_y| along the edge row (both directions folded
 * together) is tracked from about 100 a to 215 a, where it has left the skimming S wave
 * behind (nearer, their overlap biases the track slow by about 0.5%), and before the
 * corners. */
static double surface_pulse(const char *material_yaml, material_props *mp_out)
{
    char text[512];
    snprintf(text, sizeof text,
             "plate: {shape: square, size: 0.5}\nlattice: {a: 1.0e-3}\n%s"
             "dynamics: {dt_factor: 0.45, zeta: 0, t_end: 1}\n", material_yaml);
    scene_t s;
    if (load(&s, text))
        return NAN;
    err_t e = {0};
    material_props mp;
    lattice_t lat;
    if (material_derive(&s.material, &mp, &e) || lattice_create(&lat, &s, &e)) {
        t_check(false, "material and lattice", "%s", e.msg);
        return NAN;
    }
    *mp_out = mp;
    const double a = lat.a, w = 10.0 * a, A = 1e-6 * a;
    int top = lat.nrows - 1;
    double ytop = lat.y[lat.row_start[top]];
    double *ux = calloc(lat.n, sizeof(double)), *uy = calloc(lat.n, sizeof(double));
    for (size_t i = 0; i < lat.n; i++) {
        double dx = lat.x[i], dy = lat.y[i] - ytop;
        uy[i] = -A * exp(-(dx * dx + dy * dy) / (w * w));
    }
    step_state st;
    if (step_init(&st, &lat, &s, &mp, NULL, NULL, ux, uy, &e)) {
        t_check(false, "step_init", "%s", e.msg);
        return NAN;
    }
    /* The edge row, folded onto x >= 0: profile[q] = mean |u_y| at |x| = q a (half-integer q
     * on an odd row are rounded down to the bin of width a/2). */
    size_t r0 = lat.row_start[top], r1 = lat.row_start[top + 1];
    const int nb = (int)(250.0 * a / (0.5 * a));
    double *prof = calloc((size_t)nb, sizeof(double)), *cnt = calloc((size_t)nb, sizeof(double));
    enum { MAXS = 512 };
    double tk[MAXS], xp[MAXS];
    int ns = 0;
    series_rec rec;
    size_t nbrk;
    const double c0 = mp.cs; /* bounds the surface wave: it is slower than S */
    for (int n = 1; ns < MAXS; n++) {
        step_advance(&st, false, &rec, &nbrk, &e);
        double t = n * st.dt, front = c0 * t;
        if (front > 230.0 * a)
            break;
        if (front < 110.0 * a || n % 2)
            continue;
        memset(prof, 0, (size_t)nb * sizeof(double));
        memset(cnt, 0, (size_t)nb * sizeof(double));
        for (size_t i = r0; i < r1; i++) {
            int b = (int)floor(fabs(lat.x[i]) / (0.5 * a) + 0.5);
            if (b >= nb)
                continue;
            prof[b] += st.uy[i], cnt[b] += 1;
        }
        /* Only the bins that hold nodes (rows hold every other half-spacing bin). */
        double px[1024], pv[1024];
        int np = 0;
        for (int b = 0; b < nb && np < 1024; b++)
            if (cnt[b] > 0)
                px[np] = b * 0.5 * a, pv[np] = prof[b] / cnt[b], np++;
        /* The surface pulse: the largest |u_y| beyond half its expected distance. */
        int best = -1;
        double big = 0;
        for (int q = 1; q + 1 < np; q++)
            if (px[q] > 0.5 * 0.9 * c0 * t && fabs(pv[q]) > big)
                big = fabs(pv[q]), best = q;
        if (best < 0)
            continue;
        double y0 = fabs(pv[best - 1]), y1 = fabs(pv[best]), y2 = fabs(pv[best + 1]);
        double den = y0 - 2.0 * y1 + y2, h = px[best + 1] - px[best];
        tk[ns] = t;
        xp[ns] = px[best] + (den != 0.0 ? 0.5 * (y0 - y2) / den : 0.0) * h;
        ns++;
    }
    double v = slope(tk, xp, ns);
    printf("surface pulse: %d samples, peak from %.1f a to %.1f a, speed %.2f m/s, straightness %.3f a\n", ns,
           xp[0] / a, xp[ns - 1] / a, v, fit_scatter(tk, xp, ns, v) / a);
    free(prof), free(cnt), free(ux), free(uy);
    step_free(&st);
    lattice_destroy(&lat);
    return ns >= 20 ? v : NAN;
}

static void surface(void)
{
    material_props mp;
    /* nu = 1/4 in plane strain: lambda = mu, kappa = 0, the network's free edge is the
     * classical one and the surface wave is the Rayleigh wave. */
    double v = surface_pulse("material: {nu: 0.25, plane: strain}\n", &mp);
    printf("nu 0.25: kappa %.3g Pa, c_r %.2f m/s, measured %.2f m/s, error %+.3f%%\n", mp.kappa, mp.cr, v,
           100.0 * (v / mp.cr - 1.0));
    t_check(fabs(v / mp.cr - 1.0) < 0.02, "nu 1/4 (kappa 0): the surface pulse on a free edge travels at c_r within 2%",
            "%.2f m/s vs c_r %.2f m/s, error %+.3f%%", v, mp.cr, 100.0 * (v / mp.cr - 1.0));

    /* Glass (nu = 0.2): the study's network has kappa = 4.86 GPa, and its free edge carries
     * the surface wave of the kappa-modified edge conditions, 1.040 c_r, not the classical
     * one: a property of the study's network (§3b), which the last check pins down. */
    v = surface_pulse("", &mp);
    double ck = edge_speed(&mp, mp.kappa), c0 = edge_speed(&mp, 0.0);
    printf("glass: c_r %.2f m/s (closed form here %.2f), kappa-modified edge speed %.2f m/s = %.4f c_r; "
           "measured %.2f m/s: %+.3f%% of c_r, %+.3f%% of the kappa-modified speed\n",
           mp.cr, c0, ck, ck / mp.cr, v, 100.0 * (v / mp.cr - 1.0), 100.0 * (v / ck - 1.0));
    t_check(fabs(c0 / mp.cr - 1.0) < 1e-9, "the edge determinant at kappa 0 gives material_derive's c_r",
            "%.6f vs %.6f", c0, mp.cr);
    t_check(fabs(v / ck - 1.0) < 0.02,
            "glass: the surface pulse on a free edge travels at the kappa-modified edge speed within 2%",
            "%.2f m/s vs %.2f m/s, error %+.3f%%", v, ck, 100.0 * (v / ck - 1.0));
    t_check(fabs(v / ck - 1.0) < fabs(v / mp.cr - 1.0),
            "glass: the measured edge speed is nearer the kappa-modified speed than classical c_r",
            "%+.3f%% vs %+.3f%%", 100.0 * (v / ck - 1.0), 100.0 * (v / mp.cr - 1.0));
}

static void pulse_p(void) { bulk_pulse(false); }
static void pulse_s(void) { bulk_pulse(true); }

int main(int argc, char **argv)
{
    static const t_case cases[] = {{"p", pulse_p}, {"s", pulse_s}, {"surface", surface}};
    return t_main(argc, argv, cases, sizeof cases / sizeof cases[0]);
}
