/* dynfrac.c: dynamic fracture in a strip under fixed grips (docs/model.md §6a). */
#include "dynfrac.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "clock.h"
#include "derive.h"
#include "flaw.h"
#include "lattice.h"
#include "material.h"
#include "prestress.h"
#include "scene.h"
#include "snap.h"
#include "step.h"
#include "tips.h"

/* The scene of a case at grip displacement d, with or without its flaw at height yf. */
static double strip_length(const strip_case *c) { return (c->L_over_W > 0 ? c->L_over_W : 1.0) * c->W; }

static err_code strip_scene(const strip_case *c, double d, bool flaw, double yf, scene_t *s, err_t *e)
{
    double W = c->W, L = strip_length(c), c0 = (c->c0_over_W > 0 ? c->c0_over_W : 0.25) * W;
    double zeta = (c->zeta >= 0 ? c->zeta : 0.1) * L / W, K = c->K_Ic > 0 ? c->K_Ic : 0.75e6;
    /* Long enough to cross the ligament at 0.2 c_r: 2 t c_r / L = 2 (L - c0) / (0.2 L). */
    double t_end = c->t_end > 0 ? c->t_end : 10.0 * (L - c0) / L;
    char text[2048], fl[256] = "", shape[160];
    if (flaw)
        snprintf(fl, sizeof fl, "flaws:\n  - {x: %.17g, y: %.17g, length: %.17g, angle: 0}\n",
                 -0.5 * (L + 0.5 * c->a) + 0.5 * c0, yf, c0 + 0.5 * c->a); /* from a/2 outside */
    if (L == W)
        snprintf(shape, sizeof shape, "{shape: square, size: %.17g}", W);
    else
        snprintf(shape, sizeof shape, "{shape: rectangle, size: %.17g, height: %.17g}", L, W);
    snprintf(text, sizeof text,
             "scene: {name: strip}\n"
             "material: {E: 72e9, nu: 0.22, rho: 2500, plane: strain}\n"
             "plate: %s\nlattice: {a: %.17g}\n"
             "fracture: {K_Ic: %.17g}\n"
             "dynamics: {t_end: %.17g, zeta: %.17g}\n"
             "boundary:\n  top: {uy: %.17g}\n  bottom: {uy: %.17g}\n%s",
             shape, c->a, K, t_end, zeta, d, -d, fl);
    return scene_load_text(s, text, strlen(text), "strip.yaml", NULL, 0, e);
}

/* Least-squares slope of y against x over n points, and its standard error. */
static void ls_slope(const double *x, const double *y, size_t n, double *slope, double *err)
{
    *slope = *err = NAN;
    if (n < 3)
        return;
    double mx = 0, my = 0;
    for (size_t k = 0; k < n; k++)
        mx += x[k], my += y[k];
    mx /= (double)n, my /= (double)n;
    double sxx = 0, sxy = 0;
    for (size_t k = 0; k < n; k++)
        sxx += (x[k] - mx) * (x[k] - mx), sxy += (x[k] - mx) * (y[k] - my);
    if (!(sxx > 0))
        return;
    *slope = sxy / sxx;
    double rss = 0;
    for (size_t k = 0; k < n; k++) {
        double q = y[k] - my - *slope * (x[k] - mx);
        rss += q * q;
    }
    *err = sqrt(rss / (double)(n - 2) / sxx);
}

/* The main tip's x against time over [t0, t1] (s), from its advances: slope and error. */
static void main_tip_speed(const tips_t *tp, size_t k, double dt, double t0, double t1, double *v, double *u)
{
    const tip_track *tr = &tp->tr[k];
    double *x = malloc((tr->nadv + 1) * sizeof(double)), *t = malloc((tr->nadv + 1) * sizeof(double));
    size_t n = 0;
    for (size_t q = 0; x && t && q < tr->nadv; q++) {
        double tq = (double)tr->astep[q] * dt;
        if (tq >= t0 && tq <= t1)
            t[n] = tq, x[n] = tr->ad[q], n++;
    }
    ls_slope(t, x, n, v, u);
    free(x), free(t);
}

err_code strip_run(const strip_case *c, strip_result *r, err_t *e)
{
    memset(r, 0, sizeof *r);
    double t0 = clock_seconds();
    const double W = c->W, L = strip_length(c), c0 = (c->c0_over_W > 0 ? c->c0_over_W : 0.25) * W, d0 = 1e-6;
    /* G per d^2: the spring energy of the unflawed plate at the grips over its length. */
    scene_t s;
    err_code rc = strip_scene(c, d0, false, 0, &s, e);
    if (rc)
        return rc;
    derived_t der;
    material_props mp;
    if ((rc = material_derive(&s.material, &mp, e)))
        return rc;
    derive_from(&s, &mp, &der);
    lattice_t lat;
    prestress_t ps;
    if ((rc = lattice_create(&lat, &s, e)))
        return rc;
    rc = prestress_solve(&s, &lat, &mp, NULL, NULL, &ps, e);
    lattice_destroy(&lat);
    if (rc)
        return rc;
    double G0 = ps.U_spring / L, F0 = ps.reaction[0][1];
    prestress_free(&ps);
    r->G_c = der.tough.G_c;
    r->eps_b = der.tough.eps_b;
    r->cr = mp.cr;
    r->G = c->g * r->G_c;
    r->d = d0 * sqrt(r->G / G0);
    r->sigma = F0 / L * r->d / d0;
    r->L = L;
    r->v_theory = c->g > 1 ? mp.cr * (1.0 - 1.0 / c->g) : 0.0;

    /* The flaw midway between the row nearest the centre line and the one above it. */
    if ((rc = lattice_create(&lat, &s, e)))
        return rc;
    double yrow = INFINITY, px, py;
    for (size_t i = 0; i < lat.n; i++) {
        lattice_to_plate(&lat, lat.x[i], lat.y[i], &px, &py);
        if (fabs(py) < fabs(yrow))
            yrow = py;
    }
    lattice_destroy(&lat);
    double yf = yrow + 0.5 * LATTICE_SIN60 * c->a;
    if ((rc = strip_scene(c, r->d, true, yf, &s, e)) || (rc = lattice_create(&lat, &s, e)))
        return rc;
    flaw_cut(&lat, &s);
    r->nodes = lat.n;
    step_state st;
    tips_t tp;
    memset(&tp, 0, sizeof tp);
    if ((rc = prestress_solve(&s, &lat, &mp, NULL, NULL, &ps, e))) {
        lattice_destroy(&lat);
        return rc;
    }
    rc = step_init(&st, &lat, &s, &mp, ps.T, ps.e, ps.ux, ps.uy, e);
    prestress_free(&ps);
    if (rc) {
        lattice_destroy(&lat);
        return rc;
    }
    tips_opts to = {0};
    if ((rc = tips_create(&tp, &lat, st.dt, mp.cr, L, &to, e)))
        goto out;

    /* The energy window: the middle half of the ligament ahead of the flaw. */
    const double xs = -0.5 * L + c0, lig = 0.5 * L - xs;
    const double xa = xs + 0.25 * lig, xb = xs + 0.75 * lig, xm = xs + 0.5 * lig;
    series_rec rec, ra = {0}, rb = {0};
    double xa_at = NAN, xb_at = NAN, ta = NAN, tb = NAN, tm = NAN, worst = 0;
    long main_k = -1;
    size_t cap = 1024;
    break_rec *br = malloc(cap * sizeof *br);
    if (!br) {
        rc = err_set(e, ERR_NOMEM, "cannot allocate the break list");
        goto out;
    }
    int64_t nsteps = (int64_t)ceil(s.dynamics.t_end * L / (2.0 * st.dt * mp.cr));
    /* The front's position every 4 steps. */
    size_t nfr = 0, capf = (size_t)(nsteps / 4 + 2);
    double *ft = malloc(capf * sizeof *ft), *fx = malloc(capf * sizeof *fx);
    if (!ft || !fx) {
        free(br), free(ft), free(fx);
        rc = err_set(e, ERR_NOMEM, "cannot allocate the front's track");
        goto out;
    }
    double branch_t = NAN, t_run = NAN;
    for (int64_t n = 0; n < nsteps; n++) {
        size_t nb;
        /* The energy every 4 steps: the window's ends are known to 4 steps. */
        bool en = n % 4 == 3;
        if ((rc = step_advance(&st, en, &rec, &nb, e)))
            break;
        if (en)
            worst = fmax(worst, fabs(rec.residual));
        if (nb > cap) {
            while (cap < nb)
                cap *= 2;
            break_rec *b2 = realloc(br, cap * sizeof *br);
            if (!b2) {
                rc = err_set(e, ERR_NOMEM, "cannot grow the break list");
                break;
            }
            br = b2;
        }
        for (size_t q = 0; q < nb; q++)
            step_break_record(&st, q, st.step - 1, &br[q]);
        if (nb && (rc = tips_add(&tp, &lat, br, nb, e)))
            break;
        /* The crack's front: the tip farthest right; the main tip, whose speed is measured,
         * the track reaching farthest right until the first branch. */
        double xmax = -INFINITY;
        for (size_t k = 0; k < tp.ntracks; k++)
            if (tp.tr[k].x > xmax) {
                xmax = tp.tr[k].x;
                if (isnan(branch_t))
                    main_k = (long)k;
            }
        if (main_k >= 0 && isnan(branch_t))
            for (size_t k = 0; k < tp.ntracks; k++)
                if (tp.tr[k].parent >= 0 && tp.tr[k].d >= 10 * c->a) {
                    branch_t = (double)tp.tr[k].step0 * st.dt;
                    r->x_branch = tp.tr[k].x0;
                    main_k = tp.tr[k].parent; /* the tip that ran before the branch */
                    break;
                }
        double tn = (double)st.step * st.dt;
        if (isnan(t_run) && xmax >= xs + 10 * c->a)
            t_run = tn;
        if (en && isnan(xa_at) && xmax >= xa)
            xa_at = xmax, ta = tn, ra = rec;
        if (en && isnan(xb_at) && xmax >= xb)
            xb_at = xmax, tb = tn, rb = rec;
        if (isnan(tm) && xmax >= xm)
            tm = tn;
        if (en && nfr < capf && xmax > -INFINITY)
            ft[nfr] = tn, fx[nfr++] = xmax;
        if (main_k >= 0)
            r->x_tip = xmax;
        /* Nothing left to measure: the crack is at the far edge, or the static state
         * holds (no break by 8 W / c_r, four times the waves' crossing of the width). */
        if (xmax >= 0.5 * L - 2 * c->a || (st.broken == 0 && tn > 8 * W / mp.cr))
            break;
    }
    free(br);
    if (!rc && !isnan(ta) && !isnan(tm) && !isnan(tb)) {
        /* The front over [ta, tb] and its halves. */
        const double lim[3][2] = {{ta, tb}, {ta, tm}, {tm, tb}};
        double *out_v[3] = {&r->vf, &r->vf1, &r->vf2};
        for (int q = 0; q < 3; q++) {
            size_t k0 = 0, n = 0;
            while (k0 < nfr && ft[k0] < lim[q][0])
                k0++;
            while (k0 + n < nfr && ft[k0 + n] <= lim[q][1])
                n++;
            double err;
            ls_slope(ft + k0, fx + k0, n, out_v[q], &err);
        }
    }
    free(ft), free(fx);
    if (rc)
        goto out;
    r->steps = st.step;
    r->broken = st.broken;
    r->budget = worst / (r->G * L);
    for (size_t k = 0; k < tp.ntracks; k++)
        r->branches += tp.tr[k].parent >= 0 && tp.tr[k].d >= 10 * c->a;
    r->branched = !isnan(branch_t);
    r->ran = !isnan(tb) && main_k >= 0;
    if (!isnan(t_run) && main_k >= 0) {
        /* The speed over the window, or from 10 a of travel on when the crack branches
         * before the window, stopped at the first branch. */
        double t_lo = isnan(ta) || (r->branched && branch_t < ta) ? t_run : ta;
        double t_hi = isnan(tb) ? (double)st.step * st.dt : tb;
        if (r->branched && branch_t < t_hi)
            t_hi = branch_t;
        if (t_hi > t_lo)
            main_tip_speed(&tp, (size_t)main_k, st.dt, t_lo, t_hi, &r->v, &r->v_err);
        if (!isnan(ta) && !isnan(tm) && !isnan(tb) && !(r->branched && branch_t < tb)) {
            main_tip_speed(&tp, (size_t)main_k, st.dt, ta, tm, &r->v1, &(double){0});
            main_tip_speed(&tp, (size_t)main_k, st.dt, tm, tb, &r->v2, &(double){0});
        }
        if (r->branched) {
            /* The main tip's speed over the 40 a / c_r before the branch started. */
            double w = 40.0 * c->a / mp.cr, t0b = fmax(branch_t - w, t_run);
            if (branch_t > t0b)
                main_tip_speed(&tp, (size_t)main_k, st.dt, t0b, branch_t, &r->v_branch, &(double){0});
        }
    }
    if (r->ran) {
        double dx = xb_at - xa_at;
        r->dx = dx;
        r->Gamma_bonds = (rb.E_broken - ra.E_broken) / dx;
        r->Gamma_damp = (rb.W_damp - ra.W_damp) / dx;
        r->Gamma_kin = (rb.K - ra.K) / dx;
        r->release = -(rb.V - ra.V) / dx;
        r->bonds_per_a = (double)(rb.broken - ra.broken) / (dx / c->a);
    }
out:
    tips_free(&tp);
    step_free(&st);
    lattice_destroy(&lat);
    r->seconds = clock_seconds() - t0;
    return rc;
}
