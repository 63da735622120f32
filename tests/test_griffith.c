/* test_griffith.c: initial flaws, grips and tractions, and the Griffith verification of the
 * toughness threshold (docs/model.md §4a, §5a), at coarse sizes. */
#include <math.h>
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
 * degrees to the rows, K = sigma_c sqrt(pi c) F(c/W), averaged over placements of the flaw
 * centre in the lattice cell (2 along the rows, 4 off them), within 5% of K_Ic; the log-log slope of sigma_c against c from
 * c/a = 20 to 40 at a fixed c/W (so F cancels) -1/2 within 0.05; and the same K at half the
 * spacing for the same plate in spacings (eps_b ~ a^-1/2). */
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
        printf("%2g deg, W/a 200, c/a 20: K/K_Ic", angle[q]);
        for (int k = 0; k < np; k++)
            printf(" %.4f", r[k].K_ratio);
        printf(", mean %.4f, %.1f s\n", m.K_ratio, m.seconds);
        if (!q)
            t_rel(r[1].K_ratio, r[0].K_ratio, 1e-3, "along the rows K is the same for two placements of the flaw");
        bool tips = true;
        for (int k = 0; k < np; k++)
            tips = tips && fabs(r[k].tip_share - 1.0) < 1e-12;
        t_check(tips, "the plate's largest bond strain is at the flaw's tips", "%g", r[0].tip_share);
        char name[160];
        snprintf(name, sizeof name, "%g degrees to the rows: K over %d placements within 5%% of K_Ic at c/a = 20",
                 angle[q], np);
        t_rel(m.K_ratio, 1.0, 0.05, name);
    }
    griffith_case g20 = {.W = 100 * 2e-4, .a = 2e-4, .c_over_a = 20, .K_Ic = 0.75e6, .tol = 1e-9}, g40 = g20;
    g40.W = 200 * 2e-4, g40.c_over_a = 40;
    griffith_result r20, r40, rh;
    if (griffith_run(&g20, &r20, &e) == ERR_OK && griffith_run(&g40, &r40, &e) == ERR_OK) {
        double slope = log(r40.sigma_c / r20.sigma_c) / log(2.0);
        printf("c/W 0.2, c/a 20 and 40: sigma_c %.4f and %.4f MPa; slope %.4f\n", r20.sigma_c * 1e-6,
               r40.sigma_c * 1e-6, slope);
        t_close(slope, -0.5, 0.05, "sigma_c falls as c^-1/2 from c/a = 20 to 40 at c/W = 0.2 (within 0.05)");
    } else {
        t_check(false, "the slope's plates solve", "%s", e.msg);
    }
    griffith_case gh = g20;
    gh.a = 1e-4, gh.W = 100 * 1e-4;
    if (griffith_run(&gh, &rh, &e) == ERR_OK)
        t_rel(rh.K, r20.K, 1e-6, "the same plate in spacings at half the spacing gives the same K");
}

/* The table's arithmetic against closed forms: the log-log slope of an exact power law, and
 * Feddersen's F = sqrt(sec(pi c / W)) at c/W = 0 and 1/3 (sec(pi/3) = 2). */
static void slope_and_F(void)
{
    double c[4] = {1e-3, 2e-3, 4e-3, 8e-3}, sg[4];
    for (int i = 0; i < 4; i++)
        sg[i] = 3e6 * pow(c[i], -0.5);
    t_close(griffith_slope(c, sg, 4), -0.5, 1e-12, "the slope of sigma = A c^-1/2 is -1/2");
    for (int i = 0; i < 4; i++)
        sg[i] = 2.0 * pow(c[i], -0.3);
    t_close(griffith_slope(c, sg, 4), -0.3, 1e-12, "the slope of sigma = A c^-0.3 is -0.3");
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
                                   {"flaws_not_in_break_log", flaws_not_in_break_log},
                                   {"slope_and_F", slope_and_F}};
    return t_main(argc, argv, cases, 6);
}
