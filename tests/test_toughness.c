/* test_toughness.c: the breaking threshold given as a fracture energy or a toughness
 * (fracture.G_c, fracture.K_Ic; docs/model.md §5a): conversions against closed forms,
 * the one-of-three rule in a file, across base files and --set, the resolved scene's round
 * trip, and the refusal that names the spacing a scene needs. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "run.h"
#include "scene.h"
#include "testlib.h"
#include "toughness.h"

#define PLATE                                                                  \
    "plate: {shape: square, size: 0.01}\n"                                     \
    "lattice: {a: 2.0e-4}\n"                                                   \
    "prestress: {profile: study, eps0: 0.002, m: 5, R_over_L: 0.84}\n"         \
    "impact: {hole_diameter: 1.0e-3, udot_r: 15}\n"                            \
    "dynamics: {t_end: 0.01}\n"

static bool load(scene_t *s, const char *text, const char *const *sets, int nsets, err_t *e)
{
    return scene_load_text(s, text, strlen(text), "tough.yaml", sets, nsets, e) == ERR_OK;
}

/* eps_b = sqrt(G_c / (C E' a)) with E' = E / (1 - nu^2) in plane strain and E in plane
 * stress, K_Ic = sqrt(G_c E'), strength E' eps_b: the closed forms, computed here from E and
 * nu alone. */
static void conversions(void)
{
    const double E = 70e9, nu = 0.2, a = 2e-4, C = TOUGHNESS_C;
    for (int plane = 0; plane < 2; plane++) {
        double Ep = plane ? E : E / (1 - nu * nu);
        char text[512];
        scene_t s;
        err_t e = {0};
        snprintf(text, sizeof text, PLATE "material: {plane: %s}\nfracture: {G_c: 7.5}\n",
                 plane ? "stress" : "strain");
        if (!t_check(load(&s, text, NULL, 0, &e), "a G_c scene loads", "%s", e.msg))
            continue;
        double want = sqrt(7.5 / (C * Ep * a));
        char name[160];
        snprintf(name, sizeof name, "plane %s: G_c 7.5 J/m^2 gives eps_b = sqrt(G_c / (C E' a))",
                 plane ? "stress" : "strain");
        t_rel(s.fracture.eps_b, want, 1e-14, name);
        t_check(s.fracture.input == TOUGH_G_C, "the input is G_c", "%d", (int)s.fracture.input);
        material_props mp;
        material_derive(&s.material, &mp, &e);
        toughness_t t = scene_toughness(&s, &mp);
        t_rel(t.E_prime, Ep, 1e-14, "E' of the plane condition");
        t_rel(t.K_Ic, sqrt(7.5 * Ep), 1e-14, "K_Ic = sqrt(G_c E')");
        t_rel(t.strength, Ep * want, 1e-14, "strength = E' eps_b");

        /* K_Ic 0.75 MPa sqrt(m): G_c = K^2 / E'. */
        snprintf(text, sizeof text, PLATE "material: {plane: %s}\nfracture: {K_Ic: 0.75e6}\n",
                 plane ? "stress" : "strain");
        if (!t_check(load(&s, text, NULL, 0, &e), "a K_Ic scene loads", "%s", e.msg))
            continue;
        double G = 0.75e6 * 0.75e6 / Ep;
        t_rel(s.fracture.eps_b, sqrt(G / (C * Ep * a)), 1e-14, "K_Ic gives eps_b = sqrt(K^2 / (C E'^2 a))");
        t = scene_toughness(&s, &mp);
        t_rel(t.G_c, G, 1e-14, "K_Ic gives G_c = K_Ic^2 / E'");
    }
    /* eps_b falls as a^-1/2: four times the spacing, half the strain. */
    scene_t s1, s4;
    err_t e = {0};
    const char *fine[] = {"lattice.a=1e-4"}, *coarse[] = {"lattice.a=4e-4"};
    if (load(&s1, PLATE "fracture: {G_c: 20}\n", fine, 1, &e) &&
        load(&s4, PLATE "fracture: {G_c: 20}\n", coarse, 1, &e))
        t_rel(s4.fracture.eps_b, 0.5 * s1.fracture.eps_b, 1e-14, "eps_b(4 a) = eps_b(a) / 2");
    /* An eps_b scene reports the G_c its threshold implies, and back. */
    scene_t s;
    if (load(&s, PLATE "fracture: {eps_b: 0.003}\n", NULL, 0, &e)) {
        material_props mp;
        material_derive(&s.material, &mp, &e);
        toughness_t t = scene_toughness(&s, &mp);
        double Ep = E / (1 - nu * nu);
        t_rel(t.G_c, C * Ep * 0.003 * 0.003 * a, 1e-14, "eps_b 0.003 implies G_c = C E' eps_b^2 a");
        toughness_t back = toughness_resolve(TOUGH_G_C, t.G_c, &mp, a);
        t_rel(back.eps_b, 0.003, 1e-14, "that G_c gives eps_b 0.003 back");
    }
}

/* Two of eps_b, G_c, K_Ic in one file: an error naming both keys; none: the missing-value
 * error at the section. */
static void one_of_three(void)
{
    static const char *const pairs[][2] = {{"eps_b: 0.003", "G_c: 7.5"},
                                           {"G_c: 7.5", "K_Ic: 1e6"},
                                           {"eps_b: 0.003", "K_Ic: 1e6"}};
    for (int q = 0; q < 3; q++) {
        char text[512];
        snprintf(text, sizeof text, PLATE "fracture:\n  %s\n  %s\n", pairs[q][0], pairs[q][1]);
        scene_t s;
        err_t e = {0};
        bool ok = load(&s, text, NULL, 0, &e);
        char k0[32], k1[32], name[160];
        snprintf(k0, sizeof k0, "fracture.%.*s", (int)(strchr(pairs[q][0], ':') - pairs[q][0]), pairs[q][0]);
        snprintf(k1, sizeof k1, "fracture.%.*s", (int)(strchr(pairs[q][1], ':') - pairs[q][1]), pairs[q][1]);
        snprintf(name, sizeof name, "%s and %s in one file: SCENE_INCONSISTENT naming both, at the second key's line",
                 k0, k1);
        t_check(!ok && e.code == ERR_SCENE_INCONSISTENT && strstr(e.msg, k0) && strstr(e.msg, k1) &&
                    e.line == 8 && err_exit_status(e.code) == 2,
                name, "code %s, line %d: %s", err_name(e.code), e.line, e.msg);
    }
    scene_t s;
    err_t e = {0};
    bool ok = load(&s, PLATE "fracture: {measure: total}\n", NULL, 0, &e);
    t_check(!ok && e.code == ERR_SCENE_MISSING && !strcmp(e.key, "fracture.eps_b") &&
                strstr(e.msg, "G_c") && strstr(e.msg, "K_Ic"),
            "a fracture section with none of the three: SCENE_MISSING naming all three", "%s: %s",
            e.key, e.msg);
}

/* A child scene or --set replaces whichever of the three the base gave. */
static void replacement(void)
{
    char dir[] = "/tmp/rupert-test-tough-XXXXXX";
    if (!t_check(mkdtemp(dir) != NULL, "a temporary folder", "%s", strerror(errno)))
        return;
    char base[600], child[600];
    snprintf(base, sizeof base, "%s/base.yaml", dir);
    snprintf(child, sizeof child, "%s/child.yaml", dir);
    FILE *f = fopen(base, "w");
    fputs(PLATE "fracture: {eps_b: 0.003, measure: elastic, eps_b_scatter: 0.05}\n", f);
    fclose(f);
    f = fopen(child, "w");
    fputs("base: base.yaml\nfracture: {G_c: 30}\n", f);
    fclose(f);
    scene_t s;
    err_t e = {0};
    bool ok = scene_load(&s, child, NULL, 0, &e) == ERR_OK;
    t_check(ok && s.fracture.input == TOUGH_G_C && s.fracture.G_c == 30 &&
                s.fracture.measure == MEASURE_ELASTIC && s.fracture.eps_b_scatter == 0.05,
            "a child's G_c replaces the base's eps_b; measure and scatter stay", "%s", e.msg);
    const char *sets[] = {"fracture.K_Ic=1.2e6"};
    ok = scene_load(&s, child, sets, 1, &e) == ERR_OK;
    t_check(ok && s.fracture.input == TOUGH_K_IC && s.fracture.K_Ic == 1.2e6,
            "--set fracture.K_Ic replaces the child's G_c", "%s", e.msg);
    const char *back[] = {"fracture.eps_b=0.004"};
    ok = scene_load(&s, child, back, 1, &e) == ERR_OK;
    t_check(ok && s.fracture.input == TOUGH_EPS_B && s.fracture.eps_b == 0.004,
            "--set fracture.eps_b replaces it again", "%s", e.msg);
    const char *gc[] = {"fracture.G_c=50"};
    ok = scene_load(&s, t_src("scenes/paper/case2.yaml"), gc, 1, &e) == ERR_OK;
    t_check(ok && s.fracture.input == TOUGH_G_C && s.fracture.G_c == 50,
            "rupert run scenes/paper/case2.yaml --set fracture.G_c=50 loads", "%s", e.msg);
    /* The resolved scene reads back as the same scene. */
    if (ok) {
        char *y = scene_yaml_text(&s);
        scene_t s2;
        bool ok2 = y && scene_load_text(&s2, y, strlen(y), s.path, NULL, 0, &e) == ERR_OK;
        t_check(ok2 && s2.fracture.input == TOUGH_G_C && s2.fracture.G_c == 50 &&
                    s2.fracture.eps_b == s.fracture.eps_b,
                "the resolved YAML of a G_c scene reads back with the same threshold", "%s", e.msg);
        free(y);
    }
    unlink(base), unlink(child), rmdir(dir);
}

/* A G_c scene too weak for its spacing is refused after the static stage, with the spacing
 * it needs; at that spacing (with a margin) it runs. */
static void refusal(void)
{
    char dir[] = "/tmp/rupert-test-tough-XXXXXX";
    if (!t_check(mkdtemp(dir) != NULL, "a temporary folder", "%s", strerror(errno)))
        return;
    const char *y = PLATE "fracture: {G_c: 100}\noutput: {static_h5: false}\n";
    scene_t s;
    err_t e = {0};
    if (!t_check(load(&s, y, NULL, 0, &e), "a weak G_c scene loads", "%s", e.msg))
        return;
    char out[600];
    snprintf(out, sizeof out, "%s/low", dir);
    mkdir(out, 0777);
    run_opts o = {.out_dir = out, .scene_yaml = "", .static_only = true};
    run_result r;
    err_code rc = run_scene(&s, &o, &r, &e);
    const char *p = strstr(e.msg, "needs lattice.a <= ");
    double amax = p ? atof(p + strlen("needs lattice.a <= ")) : 0;
    t_check(rc == ERR_EPS_B_TOO_LOW && !strcmp(e.key, "fracture.G_c") && p && amax > 0 &&
                amax < s.lattice.a,
            "G_c 100 J/m^2 at a = 0.2 mm is refused naming fracture.G_c and the spacing it needs",
            "%s", e.msg);
    run_result_free(&r);
    if (amax > 0) {
        char set[64];
        snprintf(set, sizeof set, "lattice.a=%.6g", 0.9 * amax);
        const char *sets[] = {set};
        if (load(&s, y, sets, 1, &e)) {
            snprintf(out, sizeof out, "%s/ok", dir);
            mkdir(out, 0777);
            rc = run_scene(&s, &o, &r, &e);
            t_check(rc == ERR_OK, "at 0.9 times that spacing the static stage passes", "a = %g: %s",
                    s.lattice.a, rc ? e.msg : "ok");
            run_result_free(&r);
        }
    }
    char cmd[700];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    if (system(cmd) != 0)
        t_check(false, "temporary folder removed", "%s", dir);
}

/* The bond-energy count (sqrt 3 / 8)(2 lambda + 5 mu) / E' from E and nu alone, in plane
 * strain: lambda = E nu / ((1 + nu)(1 - 2 nu)), mu = E / (2 (1 + nu)); 0.5485 for the default
 * glass (docs/model.md §5a). */
static void bond_count(void)
{
    const double E = 70e9, nu = 0.2;
    material_t m = {.E = E, .nu = nu, .rho = 2500, .plane = PLANE_STRAIN};
    material_props mp;
    err_t e = {0};
    if (!t_check(material_derive(&m, &mp, &e) == ERR_OK, "glass derives", "%s", e.msg))
        return;
    double lam = E * nu / ((1 + nu) * (1 - 2 * nu)), mu = E / (2 * (1 + nu)), Ep = E / (1 - nu * nu);
    double want = sqrt(3.0) / 8 * (2 * lam + 5 * mu) / Ep;
    t_rel(toughness_C_bond_count(&mp), want, 1e-13, "the bond-energy count from E and nu");
    t_close(toughness_C_bond_count(&mp), 0.5485, 5e-5, "the bond-energy count of glass is 0.5485");
}

int main(int argc, char **argv)
{
    static const t_case cases[] = {{"conversions", conversions},
                                   {"one_of_three", one_of_three},
                                   {"replacement", replacement},
                                   {"refusal", refusal},
                                   {"bond_count", bond_count}};
    return t_main(argc, argv, cases, 5);
}
