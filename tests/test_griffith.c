/* test_griffith.c: initial flaws, grips and tractions, and the Griffith verification of the
 * toughness threshold (docs/model.md §4a, §5a), at coarse sizes. */
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "boundary.h"
#include "flaw.h"
#include "griffith.h"
#include "gripped_plate.h"
#include "lattice.h"
#include "prestress.h"
#include "run.h"
#include "scene.h"
#include "snap.h"
#include "testlib.h"
#include "toughness.h"

#define PLATE "plate: {shape: square, size: 0.01}\nlattice: {a: 1.0e-4}\n"

static bool load(scene_t *s, const char *text, err_t *e)
{
    return scene_load_text(s, text, strlen(text), "flaw.yaml", NULL, 0, e) == ERR_OK;
}

/* Bad flaws exit 2 naming the flaw's index and key. */
static void flaw_errors(void)
{
    static const struct {
        const char *yaml, *key;
        err_code code;
    } bad[] = {
        {"flaws:\n  - {x: 0, y: 0, length: 1e-3}\n  - {x: 0.0049, y: 0, length: 1e-3}\n", "flaws[1].x", ERR_SCENE_RANGE},
        {"flaws:\n  - {x: 0, y: 0.0048, length: 1e-3, angle: 90}\n", "flaws[0].y", ERR_SCENE_RANGE},
        {"flaws:\n  - {x: 0, y: 0, length: 5e-5}\n", "flaws[0].length", ERR_SCENE_RANGE},
        {"flaws:\n  - {x: 0.0015, y: 0, length: 1e-3}\nimpact: {hole_diameter: 2.4e-3, udot_r: 10}\n"
         "dynamics: {}\n", "flaws[0].x", ERR_SCENE_RANGE},
        {"flaws:\n  - {x: 0, y: 0, len: 1e-3}\n", "flaws[0].len", ERR_SCENE_UNKNOWN_KEY},
        {"flaws:\n  - {x: 0, y: 0}\n", "flaws[0].length", ERR_SCENE_MISSING},
        {"flaws: {x: 0}\n", "flaws", ERR_SCENE_TYPE},
    };
    for (size_t q = 0; q < sizeof bad / sizeof bad[0]; q++) {
        char text[1024];
        snprintf(text, sizeof text, PLATE "%s", bad[q].yaml);
        scene_t s;
        err_t e = {0};
        bool ok = load(&s, text, &e);
        char name[160];
        snprintf(name, sizeof name, "bad flaw %zu: %s, key %s, exit 2", q, err_name(bad[q].code), bad[q].key);
        t_check(!ok && e.code == bad[q].code && !strcmp(e.key, bad[q].key) && err_exit_status(e.code) == 2 &&
                    e.line > 0,
                name, "%s %s line %d: %s", err_name(e.code), e.key, e.line, e.msg);
    }
}

/* A cut along the rows removes the two inclined bonds per spacing between two rows, one
 * across them (at 30 degrees to the rows) 4 / sqrt(3) per spacing; the resolved scene reads
 * back with its flaws. */
static void flaw_cut_counts(void)
{
    static const double ang[] = {0, 90};
    for (int q = 0; q < 2; q++) {
        char text[512];
        snprintf(text, sizeof text, PLATE "flaws:\n  - {x: 1e-5, y: 2e-5, length: 4e-3, angle: %g}\n", ang[q]);
        scene_t s;
        err_t e = {0};
        if (!t_check(load(&s, text, &e), "a flawed scene loads", "%s", e.msg))
            continue;
        lattice_t lat;
        if (lattice_create(&lat, &s, &e))
            continue;
        size_t before = lattice_count_bonds(&lat, BOND_INTACT);
        size_t cut = flaw_cut(&lat, &s);
        double want = q == 0 ? 2 * 4e-3 / 1e-4 : 4 / sqrt(3.0) * 4e-3 / 1e-4;
        char name[160];
        snprintf(name, sizeof name, "a 4 mm flaw %s the rows cuts %s bonds (within 2)",
                 q ? "across" : "along", q ? "4 / sqrt(3) per a" : "2 per a");
        t_check(fabs((double)cut - want) <= 2 && lattice_count_bonds(&lat, BOND_INTACT) == before - cut, name,
                "%zu cut, want %.1f", cut, want);
        lattice_destroy(&lat);
        char *y = scene_yaml_text(&s);
        scene_t s2;
        bool ok = y && scene_load_text(&s2, y, strlen(y), "again", NULL, 0, &e) == ERR_OK;
        t_check(ok && s2.n_flaws == 1 && s2.flaws[0].length == 4e-3 && s2.flaws[0].angle_deg == ang[q] &&
                    s2.flaws[0].x == 1e-5,
                "the resolved scene reads back with the same flaw", "%s", ok ? "" : e.msg);
        free(y);
    }
}

/* Grips and tractions on an unflawed plate: the grips' reactions balance, the mean stress
 * over the strain is the lattice's uniaxial modulus, and a traction edge gives the force
 * t W it was given. */
static void grips_and_tractions(void)
{
    const char *y = "plate: {shape: square, size: 0.006}\nlattice: {a: 1.0e-4}\n"
                    "boundary:\n  top: {uy: 3e-6}\n  bottom: {uy: -3e-6}\nstatic: {tol: 1e-11}\n";
    scene_t s;
    err_t e = {0};
    lattice_t lat;
    material_props mp;
    prestress_t ps;
    if (!t_gripped_static(y, "the gripped scene loads and solves", &s, &lat, &mp, &ps))
        return;
    double Ft = ps.reaction[BOUNDARY_TOP][1], Fb = ps.reaction[BOUNDARY_BOTTOM][1];
    t_rel(Fb, -Ft, 1e-8, "the bottom grip's reaction balances the top's");
    t_close(ps.reaction[BOUNDARY_TOP][0] / Ft, 0, 1e-8, "grips that leave ux free carry no shear");
    /* Strain between the grips' rows, against the modulus of a uniform uniaxial state in the
     * network (t_uniaxial_modulus). */
    double eyy = 6e-6 / t_grip_gap(&lat), Elat = t_uniaxial_modulus(&mp);
    t_rel(Ft / s.plate.size / eyy, Elat, 0.02, "grip stress over strain is the network's uniaxial modulus (2%)");
    prestress_free(&ps);
    lattice_destroy(&lat);

    const char *yt = "plate: {shape: square, size: 0.006}\nlattice: {a: 1.0e-4}\n"
                     "boundary:\n  top: {ty: 5e6}\n  bottom: {ty: -5e6}\n";
    if (t_gripped_static(yt, "the traction static stage loads and solves", &s, &lat, &mp, &ps)) {
        t_rel(ps.reaction[BOUNDARY_TOP][1], 5e6 * 0.006, 1e-9, "a traction edge carries t W");
        t_check(ps.bond_strain_max > 0, "tractions strain the plate", "%g", ps.bond_strain_max);
        prestress_free(&ps);
        lattice_destroy(&lat);
    }
    const char *yu = "plate: {shape: square, size: 0.006}\nlattice: {a: 1.0e-4}\n"
                     "boundary:\n  top: {ty: 5e6}\n";
    bool ok = load(&s, yu, &e);
    t_check(!ok && e.code == ERR_SCENE_INCONSISTENT && !strcmp(e.key, "boundary"),
            "unbalanced tractions on an ungripped plate are refused", "%s", e.msg);
    const char *ym = "plate: {shape: square, size: 0.006}\nlattice: {a: 1.0e-4}\n"
                     "boundary:\n  top: {uy: 1e-6, ty: 5e6}\n";
    ok = load(&s, ym, &e);
    t_check(!ok && e.code == ERR_SCENE_INCONSISTENT && !strcmp(e.key, "boundary.top.ty"),
            "a grip and a traction on one edge are refused naming the edge", "%s", e.msg);
}

/* The Griffith set-up at a coarse size: at c/a = 20 and c/W = 0.1, for flaws at 0, 15 and 30
 * degrees to the rows, K = sigma_c sqrt(pi c) F(c/W) averaged over placements of the flaw
 * centre in the lattice cell (2 along the rows, 4 off them): per tip within 5% of K_Ic, the
 * plate breaking at its weaker tip, and along the rows the two tips alike. */
static void griffith_coarse(void)
{
    static const double angle[] = {0, 15, 30};
    err_t e = {0};
    for (int q = 0; q < 3; q++) {
        griffith_case g = {.W = 200 * 2e-4, .a = 2e-4, .c_over_a = 20, .angle_deg = angle[q], .K_Ic = 0.75e6,
                           .tol = 1e-7};
        griffith_result r[4];
        griffith_mean m;
        int np = q ? 4 : 2; /* along the rows K does not depend on the placement (to 1e-4) */
        if (!t_check(griffith_run_placements(&g, np, &m, r, &e) == ERR_OK, "the Griffith plate solves", "%s", e.msg))
            return;
        printf("%2g deg, W/a 200, c/a 20: K/K_Ic per tip", angle[q]);
        for (int k = 0; k < np; k++)
            printf(" %.4f %.4f", r[k].K_tip[0], r[k].K_tip[1]);
        printf("; mean per tip %.4f, per flaw %.4f, %.1f s\n", m.Kt_ratio, m.K_ratio, m.seconds);
        bool tips = true, weaker = true;
        for (int k = 0; k < np; k++) {
            tips = tips && fabs(r[k].tip_share - 1.0) < 1e-12;
            weaker = weaker && r[k].K_ratio == fmin(r[k].K_tip[0], r[k].K_tip[1]);
        }
        t_check(tips, "the plate's largest bond strain is at the flaw's tips", "%g", m.tip_share_min);
        t_check(weaker, "the flaw breaks at its weaker tip", "%.6f %.6f %.6f", r[0].K_ratio, r[0].K_tip[0],
                r[0].K_tip[1]);
        if (!q) {
            t_rel(r[1].K_ratio, r[0].K_ratio, 1e-3, "along the rows K is the same for two placements of the flaw");
            t_rel(r[0].K_tip[1], r[0].K_tip[0], 1e-3, "along the rows the flaw's two tips give the same K");
        }
        char name[160];
        snprintf(name, sizeof name, "%g degrees to the rows: K per tip over %d placements within 5%% of K_Ic at "
                 "c/a = 20", angle[q], np);
        t_rel(m.Kt_ratio, 1.0, 0.05, name);
    }
}

/* Along the rows at c/W = 0.2 (one placement each): sigma_c falls as c^-1/2 from c/a = 20 to
 * 40 within 0.05 (F cancels at fixed c/W), and K rises with c/a as K_inf + B sqrt(a/c), so the
 * successive differences over c/a = 10, 20, 40 shrink by 1/sqrt 2 (1/2 for a correction in
 * a/c, a flaw acting longer than its cut). */
static void griffith_c_over_a(void)
{
    static const double ca[] = {10, 20, 40};
    griffith_mean m[3];
    err_t e = {0};
    for (int j = 0; j < 3; j++) {
        griffith_case g = {.W = 5 * ca[j] * 2e-4, .a = 2e-4, .c_over_a = ca[j], .K_Ic = 0.75e6, .tol = 1e-9};
        if (!t_check(griffith_run_placements(&g, 1, &m[j], NULL, &e) == ERR_OK, "the c/a series solves", "%s", e.msg))
            return;
    }
    double slope = log(m[2].sigma_c / m[1].sigma_c) / log(2.0);
    double ratio = (m[2].K_ratio - m[1].K_ratio) / (m[1].K_ratio - m[0].K_ratio), Kinf, B, res;
    griffith_fit_sqrt(ca, (double[]){m[0].K_ratio, m[1].K_ratio, m[2].K_ratio}, 3, &Kinf, &B, &res);
    printf("c/W 0.2, c/a 10, 20, 40: K/K_Ic %.4f %.4f %.4f; slope (20-40) %.4f; difference ratio %.3f; K_inf %.4f, "
           "B %.4f\n", m[0].K_ratio, m[1].K_ratio, m[2].K_ratio, slope, ratio, Kinf, B);
    t_close(slope, -0.5, 0.05, "sigma_c falls as c^-1/2 from c/a = 20 to 40 at c/W = 0.2 (within 0.05)");
    t_close(ratio, sqrt(0.5), 0.1, "K's steps over c/a 10, 20, 40 shrink by 1/sqrt 2 (a sqrt(a/c) correction)");
}

/* The same plate in spacings (same c/a, c/W, placement) at a = 0.2, 0.141 and 0.1 mm gives the
 * same K (eps_b ~ a^-1/2 and the static state is the same in spacings), along the rows and
 * at 30 degrees.  The placement must not put a flaw's end on a bond's crossing of its line,
 * where rounding at one spacing and not another decides whether that bond is cut. */
static void griffith_spacing(void)
{
    static const double sp[] = {2e-4, 1.41421356e-4, 1e-4};
    err_t e = {0};
    for (int q = 0; q < 2; q++) {
        double K[3];
        for (int k = 0; k < 3; k++) {
            griffith_case g = {.W = 100 * sp[k], .a = sp[k], .c_over_a = 20, .angle_deg = q ? 30 : 0,
                               .K_Ic = 0.75e6, .tol = 1e-9};
            griffith_mean m;
            if (!t_check(griffith_run_placements(&g, 1, &m, NULL, &e) == ERR_OK, "the spacing plates solve", "%s",
                         e.msg))
                return;
            K[k] = m.K_ratio;
        }
        printf("%g deg, c/a 20, c/W 0.2: K/K_Ic %.7f %.7f %.7f at a = 0.2, 0.141, 0.1 mm\n", q ? 30.0 : 0.0, K[0],
               K[1], K[2]);
        char name[160];
        snprintf(name, sizeof name, "%s: the same plate in spacings at a = 0.141 and 0.1 mm gives the K of 0.2 mm",
                 q ? "30 degrees" : "along the rows");
        t_check(fabs(K[1] / K[0] - 1) < 1e-6 && fabs(K[2] / K[0] - 1) < 1e-6, name, "%.7f %.7f %.7f", K[0], K[1],
                K[2]);
    }
}

/* The placements run in parallel: the means are the same bits on 1 and 2 threads. */
static void griffith_threads(void)
{
    griffith_case g = {.W = 100 * 2e-4, .a = 2e-4, .c_over_a = 10, .angle_deg = 15, .K_Ic = 0.75e6, .tol = 1e-7};
    griffith_mean m[2];
    err_t e = {0};
    for (int k = 0; k < 2; k++) {
        omp_set_num_threads(k + 1);
        if (!t_check(griffith_run_placements(&g, 4, &m[k], NULL, &e) == ERR_OK, "the placements solve", "%s", e.msg))
            return;
    }
    t_check(m[0].Kt_ratio == m[1].Kt_ratio && m[0].K_ratio == m[1].K_ratio && m[0].K_min == m[1].K_min &&
                m[0].Kt_max == m[1].Kt_max && m[0].sigma_t == m[1].sigma_t,
            "the placements' means are bit-identical on 1 and 2 threads", "%.17g %.17g", m[0].Kt_ratio, m[1].Kt_ratio);
}

/* The table's arithmetic against closed forms: the log-log slope of an exact power law, the
 * fit K_inf + B sqrt(a/c) of exact data, Feddersen's F = sqrt(sec(pi c / W)) at c/W = 0 and
 * 1/3 (sec(pi/3) = 2), and the placements inside the cell, distinct, none at s = 0 or 1/2. */
static void slope_and_F(void)
{
    double c[4] = {1e-3, 2e-3, 4e-3, 8e-3}, sg[4];
    for (int i = 0; i < 4; i++)
        sg[i] = 3e6 * pow(c[i], -0.5);
    t_close(griffith_slope(c, sg, 4), -0.5, 1e-12, "the slope of sigma = A c^-1/2 is -1/2");
    for (int i = 0; i < 4; i++)
        sg[i] = 2.0 * pow(c[i], -0.3);
    t_close(griffith_slope(c, sg, 4), -0.3, 1e-12, "the slope of sigma = A c^-0.3 is -0.3");
    double ca[4] = {10, 20, 40, 80}, K[4], Kinf, B, res;
    for (int i = 0; i < 4; i++)
        K[i] = 1.08 - 0.34 * sqrt(1 / ca[i]);
    griffith_fit_sqrt(ca, K, 4, &Kinf, &B, &res);
    t_check(fabs(Kinf - 1.08) < 1e-12 && fabs(B + 0.34) < 1e-12 && res < 1e-12,
            "the fit of K = 1.08 - 0.34 sqrt(a/c) gives K_inf 1.08, B -0.34", "%.15g %.15g %g", Kinf, B, res);
    bool inside = true, distinct = true;
    for (int n = 1; n <= 16; n++)
        for (int k = 0; k < n; k++) {
            double s1, t1;
            griffith_placement(k, n, &s1, &t1);
            inside = inside && s1 > 0 && s1 < 1 && s1 != 0.5 && t1 > 0 && t1 < 1;
            for (int j = 0; j < k; j++) {
                double s2, t2;
                griffith_placement(j, n, &s2, &t2);
                distinct = distinct && (s1 != s2 || t1 != t2);
            }
        }
    t_check(inside && distinct, "placements lie inside the cell, off s = 0 and 1/2, and differ", "n 1 to 16");
    t_close(griffith_F(0), 1.0, 1e-15, "F(0) = 1");
    t_close(griffith_F(1.0 / 3), sqrt(2.0), 1e-12, "F(1/3) = sqrt 2");
}

/* A run with a flaw: the flaw's bonds are removed before the static stage, so they are no
 * breaks. The run breaks bonds, its break log holds exactly the broken bonds, and none of
 * them is a flaw's. */
static void flaws_not_in_break_log(void)
{
    scene_t s;
    err_t e = {0};
    const char *sets[] = {"dynamics.t_end=0.3", "output.static_h5=false"};
    if (!t_check(scene_load(&s, t_src("scenes/verify/coarse-case2.yaml"), sets, 2, &e) == ERR_OK,
                 "coarse case 2 loads", "%s", e.msg))
        return;
    s.n_flaws = 1;
    s.flaws[0] = (scene_flaw){.x = 0.006, .y = 0.004, .length = 0.008, .angle_deg = 20};
    lattice_t lat;
    if (lattice_create(&lat, &s, &e))
        return;
    size_t cut = flaw_cut(&lat, &s);
    const char *dir = t_tmpdir("flawlog");
    run_result r;
    run_opts o = {.out_dir = dir};
    err_code rc = run_scene(&s, &o, &r, &e);
    char p[512];
    snprintf(p, sizeof p, "%s/run.h5", dir);
    break_rec *b = NULL;
    size_t nb = 0, flawed = 0;
    if (t_check(rc == ERR_OK && snap_read_breaks(p, &b, &nb, &e) == ERR_OK, "the flawed run and its break log",
                "%s", e.msg)) {
        for (size_t q = 0; q < nb; q++)
            flawed += flaw_bond(&lat, &s, (size_t)b[q].bond);
        t_check(cut > 10 && r.broken > 0 && nb == (size_t)r.broken, "the flaw cuts bonds, the run breaks others, "
                "and the break log holds the broken bonds", "%zu cut, %lld broken, %zu logged", cut,
                (long long)r.broken, nb);
        t_check(flawed == 0, "the break log lists none of the flaw's bonds", "%zu of %zu", flawed, nb);
    }
    free(b);
    run_result_free(&r);
    lattice_destroy(&lat);
}

int main(int argc, char **argv)
{
    static const t_case cases[] = {{"flaw_errors", flaw_errors},
                                   {"flaw_cut_counts", flaw_cut_counts},
                                   {"grips_and_tractions", grips_and_tractions},
                                   {"griffith_coarse", griffith_coarse},
                                   {"griffith_c_over_a", griffith_c_over_a},
                                   {"griffith_spacing", griffith_spacing},
                                   {"griffith_threads", griffith_threads},
                                   {"flaws_not_in_break_log", flaws_not_in_break_log},
                                   {"slope_and_F", slope_and_F}};
    return t_main(argc, argv, cases, 9);
}
