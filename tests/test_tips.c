/* test_tips.c: crack tips followed from the break log, and their least-squares speeds, on
 * synthetic cracks whose speed is known: bonds crossed by a line break when a point moving
 * along the line at speed v reaches them (the break step rounded up to a whole step). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "tips.h"
#include "lattice.h"
#include "holed_plate.h"
#include "testlib.h"

static const double A = 0.1e-3;  /* lattice spacing, m */
static const double CR = 3000.0; /* Rayleigh speed of the test, m/s */
static const double L = 40e-3;   /* plate size, m: 400 a, so that the window is 40 a / c_r */
#define DT (0.45 * A / CR)       /* the study's step */

static break_rec rec_of(const lattice_t *lat, int64_t bond, int64_t step)
{
    break_rec r;
    memset(&r, 0, sizeof r);
    size_t i, j;
    lattice_bond_nodes(lat, (size_t)bond, &i, &j);
    r.bond = bond, r.i = (int64_t)i, r.j = (int64_t)j, r.step = step;
    r.t = (double)step * DT;
    r.tn = r.t * 2 * CR / L;
    lattice_to_plate(lat, 0.5 * (lat->x[i] + lat->x[j]), 0.5 * (lat->y[i] + lat->y[j]), &r.x, &r.y);
    return r;
}

static int cmp_rec(const void *a, const void *b)
{
    const break_rec *x = a, *y = b;
    if (x->step != y->step)
        return (x->step > y->step) - (x->step < y->step);
    return (x->bond > y->bond) - (x->bond < y->bond);
}

/* Breaks of a crack along the cut h[0..n-1] at speed v (m/s), from step s0. */
static size_t crack_breaks(const lattice_t *lat, const t_hit *h, size_t n, double v, int64_t s0,
                           break_rec *out)
{
    for (size_t k = 0; k < n; k++)
        out[k] = rec_of(lat, h[k].bond, s0 + (int64_t)ceil(h[k].u / (v * DT)));
    return n;
}

#define CAP 4000

static int cmpd(const void *x, const void *y)
{
    double a = *(const double *)x, b = *(const double *)y;
    return (a > b) - (a < b);
}

/* The estimator against the known speed, 0.1 to 0.9 c_r, along three directions of the
 * lattice: every speed the estimator returns within 3%, printed as a table. */
static void test_known_speeds(void)
{
    lattice_t lat;
    t_holed_plate(&lat, L, A, 0);
    static t_hit h[CAP];
    static break_rec br[CAP];
    const double angles[3] = {0, 90, 17}; /* degrees: along a bond row, across the rows, oblique */
    printf("  v_true/c_r  angle  bonds  points  median v/c_r  max |err|  median u/c_r  max |err|/u\n");
    double worst = 0;
    int cases = 0, passed = 0;
    for (int ia = 0; ia < 3; ia++) {
        double th = angles[ia] * M_PI / 180, len = 12e-3;
        /* start off the nodes: a quarter spacing right, a third of a row up */
        double ax = 0.25 * A, ay = lat.h / 3;
        size_t n = t_cut(&lat, ax, ay, ax + len * cos(th), ay + len * sin(th), h, CAP);
        for (int iv = 1; iv <= 9; iv++) {
            double v = 0.1 * iv;
            size_t nb = crack_breaks(&lat, h, n, v * CR, 1, br);
            qsort(br, nb, sizeof *br, cmp_rec);
            tips_t t;
            err_t e = {0};
            err_code rc = tips_create(&t, &lat, DT, CR, L, NULL, &e);
            if (!rc)
                rc = tips_add(&t, &lat, br, nb, &e);
            long idx[4];
            size_t nsel = rc ? 0 : tips_select(&t, false, 4, idx);
            tip_speed *sp = NULL;
            size_t np = 0;
            if (nsel)
                rc = tips_speeds(&t, (size_t)idx[0], &sp, &np, &e);
            double maxerr = 0, maxz = 0;
            double *vs = malloc((np + 1) * sizeof *vs), *us = malloc((np + 1) * sizeof *us);
            for (size_t p = 0; p < np; p++) {
                maxerr = fmax(maxerr, fabs(sp[p].v - v) / v);
                maxz = fmax(maxz, fabs(sp[p].v - v) / sp[p].u);
                vs[p] = sp[p].v;
                us[p] = sp[p].u;
            }
            qsort(vs, np, sizeof *vs, cmpd);
            qsort(us, np, sizeof *us, cmpd);
            double vmed = np ? vs[np / 2] : NAN, umed = np ? us[np / 2] : NAN;
            printf("  %10.1f  %5.0f  %5zu  %6zu  %12.4f  %8.2f%%  %12.4f  %10.1f\n", v, angles[ia], nb,
                   np, vmed, 100 * maxerr, umed, maxz);
            bool ok = rc == ERR_OK && nsel == 1 && np > 20 && maxerr < 0.03;
            cases++;
            passed += ok;
            worst = fmax(worst, np ? maxerr : INFINITY);
            free(vs);
            free(us);
            free(sp);
            tips_free(&t);
        }
    }
    t_check(passed == cases, "every speed of a crack at a known 0.1 .. 0.9 c_r is within 3% (window 40 a / c_r, widened to 12 a of advance)",
            "%d of %d cases, worst %.2f%%", passed, cases, 100 * worst);
    lattice_destroy(&lat);
}

/* A primary crack from the hole at 0.6 c_r, a branch leaving it at 0.5 c_r, a short side
 * crack that stops, and a crack in the bulk: the tracks, their parents and primary flags;
 * the tracker fed frame by frame equals the one fed the whole log. */
static void test_tracks(void)
{
    lattice_t lat;
    t_holed_plate(&lat, L, A, 0.6e-3);
    static t_hit h[CAP];
    static break_rec br[4 * CAP];
    size_t nb = 0;
    double y0 = lat.h / 3;
    /* main: from the hole edge along +x at 0.6 c_r */
    size_t n = t_cut(&lat, 0.45e-3, y0, 10e-3, y0, h, CAP);
    nb += crack_breaks(&lat, h, n, 0.6 * CR, 1, br + nb);
    /* branch: leaves the main crack at x = 4 mm, 40 degrees up, at 0.5 c_r */
    double xb = 4.0e-3 + 0.013e-3, tb = (xb - 0.45e-3) / (0.6 * CR);
    n = t_cut(&lat, xb, y0 + 0.6 * lat.h, xb + 6e-3 * cos(0.7), y0 + 6e-3 * sin(0.7), h, CAP);
    nb += crack_breaks(&lat, h, n, 0.5 * CR, 1 + (int64_t)ceil(tb / DT), br + nb);
    /* side crack: 0.4 mm down from the main crack at x = 7 mm, stops */
    double xs = 7.0e-3 + 0.021e-3, ts = (xs - 0.45e-3) / (0.6 * CR);
    n = t_cut(&lat, xs, y0 - 0.6 * lat.h, xs + 0.1e-3, y0 - 0.4e-3, h, CAP);
    nb += crack_breaks(&lat, h, n, 0.3 * CR, 1 + (int64_t)ceil(ts / DT), br + nb);
    /* bulk crack: far away, along -x from (-5 mm, 8 mm) */
    n = t_cut(&lat, -5e-3, 8e-3 + y0, -11e-3, 8e-3 + y0, h, CAP);
    nb += crack_breaks(&lat, h, n, 0.4 * CR, 50, br + nb);
    qsort(br, nb, sizeof *br, cmp_rec);

    tips_t t, u;
    err_t e = {0};
    tips_create(&t, &lat, DT, CR, L, NULL, &e);
    err_code rc = tips_add(&t, &lat, br, nb, &e);
    long idx[8];
    size_t nsel = tips_select(&t, false, 8, idx), nprim = tips_select(&t, true, 8, idx + 4);
    t_check(rc == ERR_OK && nsel == 3 && nprim == 2,
            "three tracks reach 10 a (main, branch, bulk), two of them primary; the side crack does not",
            "%zu tracks, %zu long, %zu primary long, %s", t.ntracks, nsel, nprim, e.msg);
    const tip_track *m = nsel == 3 ? &t.tr[idx[4]] : NULL, *b = nprim == 2 ? &t.tr[idx[5]] : NULL;
    t_check(m && b && m->parent < 0 && b->parent == idx[4] && m->primary && b->primary,
            "the branch's parent is the main crack, which started at the hole", "main parent %ld, branch parent %ld",
            m ? m->parent : -9, b ? b->parent : -9);
    tip_speed *sm = NULL, *sb = NULL;
    size_t nm = 0, nbs = 0;
    if (m && b) {
        tips_speeds(&t, (size_t)idx[4], &sm, &nm, &e);
        tips_speeds(&t, (size_t)idx[5], &sb, &nbs, &e);
    }
    double em = 0, eb = 0;
    for (size_t p = 0; p < nm; p++)
        em = fmax(em, fabs(sm[p].v - 0.6) / 0.6);
    for (size_t p = 0; p < nbs; p++)
        eb = fmax(eb, fabs(sb[p].v - 0.5) / 0.5);
    t_check(nm > 50 && nbs > 50 && em < 0.03 && eb < 0.03, "main crack at 0.6 c_r and branch at 0.5 c_r within 3%",
            "main %zu points, worst %.2f%%; branch %zu points, worst %.2f%%", nm, 100 * em, nbs, 100 * eb);

    /* frame by frame: the log cut at whole steps every 37 steps */
    tips_create(&u, &lat, DT, CR, L, NULL, &e);
    size_t q = 0;
    bool prefix = true;
    for (int64_t s = 37; q < nb; s += 37) {
        size_t q1 = q;
        while (q1 < nb && br[q1].step <= s)
            q1++;
        rc = tips_add(&u, &lat, br + q, q1 - q, &e);
        q = q1;
        /* every speed known so far is final */
        if (u.ntracks > (size_t)idx[4]) {
            tip_speed *sp = NULL;
            size_t np = 0;
            tips_speeds(&u, (size_t)idx[4], &sp, &np, &e);
            for (size_t p = 0; p < np && p < nm; p++)
                prefix &= sp[p].v == sm[p].v && sp[p].u == sm[p].u && sp[p].tn == sm[p].tn;
            prefix &= np <= nm;
            free(sp);
        }
    }
    bool same = rc == ERR_OK && u.ntracks == t.ntracks;
    for (size_t k = 0; same && k < t.ntracks; k++)
        same = t.tr[k].nadv == u.tr[k].nadv && t.tr[k].parent == u.tr[k].parent &&
               !memcmp(t.tr[k].ad, u.tr[k].ad, t.tr[k].nadv * sizeof(double)) &&
               !memcmp(t.tr[k].astep, u.tr[k].astep, t.tr[k].nadv * sizeof(int64_t));
    t_check(same && prefix, "fed frame by frame, the tracks equal those of the whole log, and each speed is final once known",
            "%zu and %zu tracks", t.ntracks, u.ntracks);
    err_t e2 = {0};
    t_check(tips_add(&u, &lat, br, 1, &e2) == ERR_INTERNAL, "a step taken twice is refused", "%s", e2.msg);
    free(sm);
    free(sb);
    tips_free(&t);
    tips_free(&u);
    lattice_destroy(&lat);
}

/* A crack at 0.6 c_r that stops after 6 mm, and one more bond ahead of its tip three windows
 * later: the speeds end before the arrest (the last half window before it gives none
 * unless little of the window is stationary), none trails off after it, none is made of
 * the lone late advance; a window that holds the arrest fits at least 0.94 of the speed
 * (0.14 of the window stationary), less the staircase's 3%. */
static void test_arrest(void)
{
    lattice_t lat;
    t_holed_plate(&lat, L, A, 0);
    static t_hit h[CAP];
    static break_rec br[CAP];
    double y0 = lat.h / 3;
    size_t n = t_cut(&lat, 0.25 * A, y0, 8e-3, y0, h, CAP), nb = 0;
    while (nb < n && h[nb].u < 6e-3)
        nb++;
    crack_breaks(&lat, h, nb, 0.6 * CR, 1, br);
    int64_t arrest = br[nb - 1].step;
    tips_t t;
    err_t e = {0};
    err_code rc = tips_create(&t, &lat, DT, CR, L, NULL, &e);
    int64_t late = arrest + 3 * (int64_t)(2 * t.half);
    br[nb] = rec_of(&lat, h[nb].bond, late);
    nb++;
    if (!rc)
        rc = tips_add(&t, &lat, br, nb, &e);
    long idx[2];
    size_t nsel = rc ? 0 : tips_select(&t, false, 2, idx);
    tip_speed *sp = NULL;
    size_t np = 0;
    if (nsel)
        rc = tips_speeds(&t, (size_t)idx[0], &sp, &np, &e);
    double tn_arrest = (double)arrest * DT * 2 * CR / L, tn_win = tips_window(&t) * 2 * CR / L;
    double vmin = INFINITY, tlast = -INFINITY;
    for (size_t p = 0; p < np; p++) {
        vmin = fmin(vmin, sp[p].v);
        tlast = fmax(tlast, sp[p].tn);
    }
    t_check(rc == ERR_OK && nsel == 1 && t.tr[idx[0]].step1 == late,
            "the late bond joins the stopped crack's track", "%zu tracks, last advance at step %lld of %lld",
            nsel, nsel ? (long long)t.tr[idx[0]].step1 : -1LL, (long long)late);
    t_check(np > 50 && tlast <= tn_arrest - 0.3 * tn_win && tlast >= tn_arrest - 0.5 * tn_win - 1e-9,
            "the speeds end 0.3 to 0.5 window before the arrest (a window holds at most 0.2 of stationary tip)",
            "%zu points, last at 2 t c_r / L = %.4f, arrest %.4f, window %.4f", np, tlast, tn_arrest, tn_win);
    t_check(np > 0 && vmin >= 0.94 * 0.97 * 0.6, "no speed trails off after the arrest (all >= 0.91 of 0.6 c_r)",
            "smallest v / c_r %.4f", vmin);
    free(sp);
    tips_free(&t);
    lattice_destroy(&lat);
}

int main(int argc, char **argv)
{
    static const t_case cases[] = {{"known_speeds", test_known_speeds}, {"tracks", test_tracks}, {"arrest", test_arrest}};
    return t_main(argc, argv, cases, 3);
}
