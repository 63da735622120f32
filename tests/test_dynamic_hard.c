/* test_dynamic_hard.c: hard cases of the dynamic stage stay finite and keep the energy
 * budget closed: a node left with no bonds, a plate shattered by an eps_b barely above the
 * static maximum, a drive at 0.3 c_r, nu at the edge of the allowed range (k_t = 0), a plate
 * only a few spacings wider than the hole. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "field.h"
#include "lattice.h"
#include "prestress.h"
#include "run.h"
#include "scene.h"
#include "snap.h"
#include "step.h"
#include "test_plate.h"
#include "testlib.h"

/* Case 2's physics at a = 0.6 mm on the study's 60 mm plate. */
#define BASE                                                                               \
    "plate: {shape: square, size: 0.06}\nlattice: {a: 6.0e-4}\n"                           \
    "prestress: {eps0: 0.002, m: 5}\nimpact: {udot_r: 15}\n"

/* The budget tolerances: closed far below the 1% of U0, and to round-off of the
 * largest energy the run moves (under crack_faces: study loose pieces accelerate without
 * bound, and the kinetic energy and the faces' work grow to many times U0). */
#define BUDGET_TOL 1e-6
#define ROUNDOFF_TOL 1e-11

static int load(scene_t *s, const char *text, const char *const *sets, int nsets)
{
    err_t e = {0};
    if (scene_load_text(s, text, strlen(text), "test", sets, nsets, &e)) {
        t_check(false, "scene loads", "%s", e.msg);
        return 1;
    }
    return 0;
}

static const char *tmpdir(void) { return t_tmpdir("hard"); }

static size_t count_nonfinite(const double *v, size_t n)
{
    size_t c = 0;
    for (size_t i = 0; i < n; i++)
        c += !isfinite(v[i]);
    return c;
}

static size_t count_nonfinite_f(const float *v, size_t n)
{
    size_t c = 0;
    for (size_t i = 0; i < n; i++)
        c += !isfinite(v[i]);
    return c;
}

/* Every field of the final snapshot of a run folder is finite: displacement, velocity,
 * principal stresses and angle, and the restart state (u_{n-1}, loads). */
static void check_final_fields(const char *what, const char *dir, int64_t step, size_t n, bool loads)
{
    char p[512];
    snprintf(p, sizeof p, "%s/run.h5", dir);
    const char *f64[] = {"ux", "uy", "vx", "vy", "state/ux_prev", "state/uy_prev", "state/fcx", "state/fcy"};
    const char *f32[] = {"sigma_max", "sigma_min", "sigma_angle"};
    double *d = malloc(n * sizeof *d);
    float *f = malloc(n * sizeof *f);
    size_t bad = 0, read_fail = 0;
    err_t e = {0};
    int nd = loads ? 8 : 6;
    for (int k = 0; k < nd; k++) {
        if (snap_read_field(p, step, f64[k], d, n, &e)) {
            read_fail++;
            printf("  cannot read %s: %s\n", f64[k], e.msg);
            continue;
        }
        bad += count_nonfinite(d, n);
    }
    for (int k = 0; k < 3; k++) {
        if (snap_read_field(p, step, f32[k], f, n, &e)) {
            read_fail++;
            continue;
        }
        bad += count_nonfinite_f(f, n);
    }
    char name[256];
    snprintf(name, sizeof name, "%s: no NaN or Inf in u, v, stresses or the restart state at the end", what);
    t_check(bad == 0 && read_fail == 0, name, "%zu non-finite values in %d fields of %zu nodes (%zu unreadable)",
            bad, nd + 3, n, read_fail);
    free(d), free(f);
}

/* Runs a scene into a fresh folder; checks that it ran, stayed finite and closed its budget. */
static void run_case(const char *what, const scene_t *s, double min_broken_fraction)
{
    const char *dir = tmpdir();
    run_opts o = {.out_dir = dir};
    run_result r;
    err_t e = {0};
    err_code rc = run_scene(s, &o, &r, &e);
    char name[256];
    snprintf(name, sizeof name, "%s: runs to the end without error", what);
    if (!t_check(rc == ERR_OK, name, "%s", rc ? e.msg : "")) {
        run_result_free(&r);
        return;
    }
    check_final_fields(what, dir, r.steps, r.nodes, s->prestress.on);
    snprintf(name, sizeof name, "%s: energy budget closes to %.0e of %s", what, BUDGET_TOL,
             r.U0 > 0 ? "U0" : "the injected energy");
    t_check(r.budget_residual < BUDGET_TOL, name, "largest residual %.3g over %lld steps, %lld of %zu bonds broken",
            r.budget_residual, (long long)r.steps, (long long)r.broken, r.bonds);
    /* The same series against the largest account of the run. */
    char p[512];
    snprintf(p, sizeof p, "%s/run.h5", dir);
    series_rec *sr = NULL;
    size_t ns = 0;
    double big = r.U0, worst = 0;
    if (!snap_read_series(p, &sr, &ns, &e)) {
        for (size_t k = 0; k < ns; k++) {
            double terms[6] = {sr[k].K, fabs(sr[k].V), fabs(sr[k].W_drive), fabs(sr[k].W_damp), fabs(sr[k].E_broken),
                               fabs(sr[k].W_faces)};
            for (int q = 0; q < 6; q++)
                big = terms[q] > big ? terms[q] : big;
            worst = fabs(sr[k].residual) > worst ? fabs(sr[k].residual) : worst;
        }
    }
    snprintf(name, sizeof name, "%s: the residual is round-off (%.0e) of the largest account", what, ROUNDOFF_TOL);
    t_check(ns > 0 && worst < ROUNDOFF_TOL * big, name, "%.3g J/m of %.3g J/m (%.3g U0), %zu samples", worst, big,
            r.U0 > 0 ? big / r.U0 : 0.0, ns);
    printf("%s: %lld steps, budget residual %.3g of %s, %.3g of the largest account; %lld bonds broken (%.1f%%)\n",
           what, (long long)r.steps, r.budget_residual, r.U0 > 0 ? "U0" : "injected", big > 0 ? worst / big : 0.0,
           (long long)r.broken, 100.0 * (double)r.broken / (double)r.bonds);
    free(sr);
    if (min_broken_fraction > 0) {
        snprintf(name, sizeof name, "%s: at least %.0f%% of the bonds break (the case is what it says)", what,
                 100.0 * min_broken_fraction);
        t_check((double)r.broken >= min_broken_fraction * (double)r.bonds, name, "%lld of %zu",
                (long long)r.broken, r.bonds);
    }
    run_result_free(&r);
}

/* A node whose six bonds are cut by hand, mid-run, flies free: its velocity stays what it
 * was when it was cut (zeta = 0, no bond, and its loads sum to zero in both readings), and
 * nothing becomes non-finite, its strain-less node included. */
static void lone_node(void)
{
    const char *faces[2] = {"free", "study"};
    for (int q = 0; q < 2; q++) {
        char text[512];
        snprintf(text, sizeof text, BASE "fracture: {eps_b: 0.003, crack_faces: %s}\n"
                 "dynamics: {dt_factor: 0.45, zeta: 0, t_end: 1}\n", faces[q]);
        scene_t s;
        if (load(&s, text, NULL, 0))
            return;
        err_t e = {0};
        material_props mp;
        lattice_t lat;
        prestress_t ps;
        if (!plate_setup(&s, &mp, &lat, &ps))
            return;
        step_state st;
        step_init(&st, &lat, &s, &mp, ps.T, ps.e, ps.ux, ps.uy, &e);
        /* The node nearest (3 mm, 1 mm): clear of the hole, reached by the drive's waves. */
        size_t lone = 0;
        double best = INFINITY;
        for (size_t i = 0; i < lat.n; i++) {
            double d = hypot(lat.x[i] - 3e-3, lat.y[i] - 1e-3);
            if (d < best)
                best = d, lone = i;
        }
        series_rec r;
        size_t nb;
        for (int n = 0; n < 40; n++)
            step_advance(&st, false, &r, &nb, &e);
        int cut = 0;
        for (int d = 0; d < 6; d++) {
            long b = lattice_bond_id(&lat, lone, d);
            if (b >= 0 && lat.bond[b] == BOND_INTACT) {
                step_break_bond(&st, (size_t)b);
                cut++;
            }
        }
        step_advance(&st, false, &r, &nb, &e);
        double v0x = (st.ux[lone] - st.uxp[lone]) / st.dt, v0y = (st.uy[lone] - st.uyp[lone]) / st.dt;
        double x0 = st.ux[lone], y0 = st.uy[lone];
        const int N = 300;
        for (int n = 0; n < N; n++)
            step_advance(&st, false, &r, &nb, &e);
        double v1x = (st.ux[lone] - st.uxp[lone]) / st.dt, v1y = (st.uy[lone] - st.uyp[lone]) / st.dt;
        double v0 = hypot(v0x, v0y), dv = hypot(v1x - v0x, v1y - v0y);
        double travel = hypot(st.ux[lone] - x0 - N * st.dt * v0x, st.uy[lone] - y0 - N * st.dt * v0y);
        char name[200];
        snprintf(name, sizeof name, "crack_faces %s: the node's %d cut bonds leave it with none", faces[q], cut);
        t_check(cut >= 5 && lat.mask[lone] == 0, name, "mask %#x", lat.mask[lone]);
        snprintf(name, sizeof name, "crack_faces %s: the lone node flies free at constant velocity", faces[q]);
        t_check(v0 > 1e-4 && dv < 1e-9 * v0, name, "|v| %.6g m/s, change %.3g m/s over %d steps", v0, dv, N);
        snprintf(name, sizeof name, "crack_faces %s: its path is the straight line u0 + v t", faces[q]);
        t_check(travel < 1e-9 * (N * st.dt * v0), name, "off by %.3g m over %.3g m", travel, N * st.dt * v0);

        /* Every field finite: u, velocity, and the stress of the whole plate. */
        size_t n = lat.n;
        double *vx = malloc(n * sizeof(double)), *vy = malloc(n * sizeof(double));
        double *sx = malloc(n * sizeof(double)), *sy = malloc(n * sizeof(double)), *sxy = malloc(n * sizeof(double));
        float *smax = malloc(n * sizeof(float)), *smin = malloc(n * sizeof(float)), *ang = malloc(n * sizeof(float));
        step_velocity(&st, vx, vy);
        field_out fo = {.sxx = sx, .syy = sy, .sxy = sxy, .smax = smax, .smin = smin, .angle = ang};
        field_compute(&lat, &mp, st.ux, st.uy, st.e, &fo);
        size_t bad = count_nonfinite(st.ux, n) + count_nonfinite(st.uy, n) + count_nonfinite(vx, n) +
                     count_nonfinite(vy, n) + count_nonfinite(sx, n) + count_nonfinite(sy, n) +
                     count_nonfinite(sxy, n) + count_nonfinite_f(smax, n) + count_nonfinite_f(smin, n) +
                     count_nonfinite_f(ang, n) + count_nonfinite(st.fcx, n) + count_nonfinite(st.fcy, n);
        snprintf(name, sizeof name, "crack_faces %s: no NaN or Inf in u, v, stresses or loads", faces[q]);
        t_check(bad == 0, name, "%zu non-finite of %zu nodes (lone node stress %.4g Pa)", bad, n, (double)smax[lone]);
        step_energy(&st, &r);
        snprintf(name, sizeof name, "crack_faces %s: the budget stays closed with a node flying free", faces[q]);
        t_check(fabs(r.residual) < 1e-9 * ps.U, name, "residual %.3g U0 (%lld bonds broken)",
                fabs(r.residual) / ps.U, (long long)st.broken);
        printf("lone node, crack_faces %s: |v| %.4g m/s, budget residual %.3g U0\n", faces[q], v0,
               fabs(r.residual) / ps.U);
        free(vx), free(vy), free(sx), free(sy), free(sxy), free(smax), free(smin), free(ang);
        step_free(&st);
        prestress_free(&ps);
        lattice_destroy(&lat);
    }
}

/* eps_b = 1.0001 times the static stage's largest bond strain: the plate breaks everywhere
 * the drive's waves add the least strain. */
static void shatter(void)
{
    const char *faces[2] = {"free", "study"};
    for (int q = 0; q < 2; q++) {
        char text[512];
        snprintf(text, sizeof text, BASE "fracture: {eps_b: 0.003, crack_faces: %s}\n"
                 "dynamics: {dt_factor: 0.45, zeta: 0.1, t_end: 1.2}\n", faces[q]);
        scene_t s;
        if (load(&s, text, NULL, 0))
            return;
        material_props mp;
        lattice_t lat;
        prestress_t ps;
        if (!plate_setup(&s, &mp, &lat, &ps))
            return;
        s.fracture.eps_b = 1.0001 * ps.bond_strain_max;
        printf("static largest bond strain %.6g, eps_b %.6g\n", ps.bond_strain_max, s.fracture.eps_b);
        prestress_free(&ps);
        lattice_destroy(&lat);
        char what[128];
        snprintf(what, sizeof what, "shattered plate (eps_b 1.0001 x static max), crack_faces %s", faces[q]);
        run_case(what, &s, 0.2);
    }
}

static void fast_drive(void)
{
    scene_t s;
    if (load(&s, BASE "fracture: {eps_b: 0.003, crack_faces: study}\n"
                      "dynamics: {dt_factor: 0.45, zeta: 0.1, t_end: 1.2}\n", NULL, 0))
        return;
    material_props mp;
    err_t e = {0};
    material_derive(&s.material, &mp, &e);
    s.impact.udot_r = 0.3 * mp.cr;
    if (!t_check(scene_validate(&s, &e) == ERR_OK, "a drive at 0.3 c_r is a valid scene", "%s", e.msg))
        return;
    char what[128];
    snprintf(what, sizeof what, "drive at 0.3 c_r (%.1f m/s)", s.impact.udot_r);
    run_case(what, &s, 0);
    /* The same drive into an unstressed, unbreakable plate: the budget's scale is the
     * injected work. */
    if (load(&s, "plate: {shape: square, size: 0.06}\nlattice: {a: 6.0e-4}\nimpact: {udot_r: 15}\n"
                 "dynamics: {dt_factor: 0.45, zeta: 0.1, t_end: 1.2}\n", NULL, 0))
        return;
    s.impact.udot_r = 0.3 * mp.cr;
    snprintf(what, sizeof what, "drive at 0.3 c_r into an unstressed plate without fracture");
    run_case(what, &s, 0);
}

static void nu_edge(void)
{
    scene_t s;
    if (load(&s, BASE "material: {nu: 0.25, plane: strain}\nfracture: {eps_b: 0.003, crack_faces: study}\n"
                      "dynamics: {dt_factor: 0.45, zeta: 0.1, t_end: 1.2}\n", NULL, 0))
        return;
    material_props mp;
    err_t e = {0};
    material_derive(&s.material, &mp, &e);
    double kn, kt;
    material_bond_stiffness(&mp, s.lattice.a, &kn, &kt);
    t_check(fabs(kt) <= 1e-12 * kn, "nu 1/4 plane strain is the edge of the range: k_t = 0", "k_t %.3g, k_n %.3g",
            kt, kn);
    run_case("nu 0.25 plane strain (k_t = 0), study faces", &s, 0);
    s.fracture.faces = FACES_FREE;
    run_case("nu 0.25 plane strain (k_t = 0), free faces", &s, 0);
}

static void narrow(void)
{
    /* The hole is 2.4 mm = 4 a; the plate is 3 spacings wider on each side. */
    scene_t s;
    if (load(&s, "plate: {shape: square, size: 6.0e-3}\nlattice: {a: 6.0e-4}\n"
                 "prestress: {eps0: 0.002, m: 5}\nimpact: {udot_r: 15}\n"
                 "fracture: {eps_b: 0.003, crack_faces: study}\n"
                 "dynamics: {dt_factor: 0.45, zeta: 0.1, t_end: 20}\n", NULL, 0))
        return;
    run_case("plate 3 spacings wider than the hole on each side, study faces", &s, 0);
    s.fracture.faces = FACES_FREE;
    run_case("plate 3 spacings wider than the hole on each side, free faces", &s, 0);
}

int main(int argc, char **argv)
{
    static const t_case cases[] = {{"lone", lone_node}, {"shatter", shatter}, {"fast", fast_drive},
                                   {"nu", nu_edge},     {"narrow", narrow}};
    return t_main(argc, argv, cases, sizeof cases / sizeof cases[0]);
}
