/* test_dynamic.c: the dynamic stage: energy budget, stability, dt limit, crack faces,
 * thread determinism and stage counts, on coarse plates (seconds each). */
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "lattice.h"
#include "prestress.h"
#include "run.h"
#include "scene.h"
#include "step.h"
#include "testlib.h"

static int load(scene_t *s, const char *text)
{
    err_t e = {0};
    if (scene_load_text(s, text, strlen(text), "test", NULL, 0, &e)) {
        printf("scene: %s\n", e.msg);
        return 1;
    }
    return 0;
}

static const char *tmpdir(void)
{
    static char buf[8][256];
    static int k;
    k = (k + 1) % 8;
    snprintf(buf[k], sizeof buf[k], "/tmp/rupert-dyn-XXXXXX");
    return mkdtemp(buf[k]);
}

static err_code run_in(const scene_t *s, const char *dir, run_result *r, err_t *e)
{
    run_opts o = {.out_dir = dir};
    return run_scene(s, &o, r, e);
}

/* Case 2 at a = 0.6 mm in both crack-face readings: the budget closes. */
static void budget(void)
{
    const char *faces[2] = {"free", "study"};
    for (int q = 0; q < 2; q++) {
        scene_t s;
        char set[64];
        snprintf(set, sizeof set, "fracture.crack_faces=%s", faces[q]);
        const char *sets[] = {set, "dynamics.t_end=0.6"};
        err_t e = {0};
        if (scene_load(&s, t_src("scenes/verify/coarse-case2.yaml"), sets, 2, &e)) {
            t_check(false, "coarse case 2 loads", "%s", e.msg);
            return;
        }
        run_result r;
        err_code rc = run_in(&s, tmpdir(), &r, &e);
        char name[128];
        snprintf(name, sizeof name, "case 2 at a = 0.6 mm, crack_faces %s, runs", faces[q]);
        t_check(rc == ERR_OK, name, "%s", rc ? e.msg : "");
        snprintf(name, sizeof name, "case 2 at a = 0.6 mm, crack_faces %s: budget closes to 1e-9 U0", faces[q]);
        t_check(r.budget_residual < 1e-9, name, "largest residual %.3g U0, %lld bonds broken",
                r.budget_residual, (long long)r.broken);
        t_check(r.broken > 0, "the coarse case 2 breaks bonds", "%lld", (long long)r.broken);
        run_result_free(&r);
    }
}

/* A small unstressed plate with a smooth random-phase initial displacement, zeta = 0. */
static void free_plate(step_state *st, lattice_t *lat, scene_t *s, material_props *mp, double amp)
{
    err_t e = {0};
    material_derive(&s->material, mp, &e);
    lattice_create(lat, s, &e);
    double *ux = calloc(lat->n, sizeof(double)), *uy = calloc(lat->n, sizeof(double));
    for (size_t i = 0; i < lat->n; i++) {
        double x = lat->x[i] / lat->size, y = lat->y[i] / lat->size;
        ux[i] = amp * (sin(7.1 * x + 1.3 * y) + 0.3 * sin(23.0 * x * y + 0.2));
        uy[i] = amp * (cos(5.3 * y - 2.1 * x) + 0.4 * sin(31.0 * x + 17.0 * y));
    }
    step_init(st, lat, s, mp, NULL, NULL, ux, uy, &e);
    free(ux), free(uy);
}

static void stability(void)
{
    scene_t s;
    if (load(&s, "plate: {shape: square, size: 0.02}\nlattice: {a: 1.0e-3}\n"
                 "dynamics: {dt_factor: 0.45, zeta: 0, t_end: 1}\n"))
        return;
    step_state st;
    lattice_t lat;
    material_props mp;
    free_plate(&st, &lat, &s, &mp, 1e-6);
    series_rec r;
    err_t e = {0};
    size_t nb;
    double E0 = st.H0, worst = 0, first = 0, last = 0;
    const int N = 20000;
    for (int n = 0; n < N; n++) {
        step_advance(&st, true, &r, &nb, &e);
        double d = fabs(r.K + r.V - E0) / E0;
        worst = d > worst ? d : worst;
        if (n < N / 10)
            first = d > first ? d : first;
        if (n >= N - N / 10)
            last = d > last ? d : last;
    }
    t_check(worst < 1e-3, "zeta 0, 20,000 steps at dt_factor 0.45: energy within 1e-3", "worst %.3g", worst);
    t_check(last <= 10 * first + 1e-12, "no growth trend: last tenth's deviation no more than 10x the first's",
            "first %.3g, last %.3g", first, last);
    double kin = r.K;
    t_check(kin > 1e-3 * E0, "the plate moves (the check is not vacuous)", "K %.3g of %.3g", kin, E0);
    step_free(&st);
    lattice_destroy(&lat);

    /* The limit: refused just above, stable just below. */
    double kn, kt;
    material_derive(&s.material, &mp, &e);
    material_bond_stiffness(&mp, s.lattice.a, &kn, &kt);
    double lim = 2.0 / material_omega_max(kn, kt) * mp.cr / s.lattice.a;
    printf("Verlet limit: dt_factor %.6f\n", lim);
    s.dynamics.dt_factor = lim * 1.001;
    run_result rr;
    t_check(run_in(&s, tmpdir(), &rr, &e) == ERR_DT_UNSTABLE, "dt_factor 0.1% above the limit is refused",
            "%s", e.msg);
    run_result_free(&rr);
    s.dynamics.dt_factor = lim * 0.995;
    free_plate(&st, &lat, &s, &mp, 1e-6);
    E0 = st.H0, worst = 0;
    for (int n = 0; n < 4000; n++) {
        step_advance(&st, n % 10 == 0, &r, &nb, &e);
        if (n % 10 == 0) {
            double d = fabs(r.K + r.V - E0) / E0;
            worst = d > worst || !isfinite(d) ? (isfinite(d) ? d : INFINITY) : worst;
        }
    }
    t_check(worst < 1e-6, "dt_factor 0.5% below the limit: 4000 steps stable, discrete energy kept",
            "worst %.3g", worst);
    step_free(&st);
    lattice_destroy(&lat);
    s.dynamics.dt_factor = lim * 1.01;
    free_plate(&st, &lat, &s, &mp, 1e-6);
    for (int n = 0; n < 4000; n++)
        step_advance(&st, false, &r, &nb, &e);
    step_energy(&st, &r);
    t_check(!(r.K < 1e3 * E0), "the limit is real: 1% above it the undamped plate blows up",
            "K %.3g vs E0 %.3g", r.K, E0);
    step_free(&st);
    lattice_destroy(&lat);
}

/* Under free faces a piece cut loose by hand carries no net force: its momentum stays
 * constant; under study its net force is -sum 2 T_i/(3 a rho) r_ij over the cut bonds. */
static void fragment(void)
{
    const char *faces[2] = {"free", "study"};
    for (int q = 0; q < 2; q++) {
        char text[512];
        snprintf(text, sizeof text,
                 "plate: {shape: square, size: 0.03}\nlattice: {a: 1.0e-3}\n"
                 "prestress: {eps0: 0.002, m: 5}\nfracture: {eps_b: 0.5, crack_faces: %s}\n"
                 "dynamics: {dt_factor: 0.45, zeta: 0, t_end: 1}\n", faces[q]);
        scene_t s;
        if (load(&s, text))
            return;
        err_t e = {0};
        material_props mp;
        lattice_t lat;
        prestress_t ps;
        material_derive(&s.material, &mp, &e);
        lattice_create(&lat, &s, &e);
        if (prestress_solve(&s, &lat, &mp, NULL, &ps, &e)) {
            t_check(false, "prestress", "%s", e.msg);
            return;
        }
        step_state st;
        step_init(&st, &lat, &s, &mp, ps.T, ps.e, ps.ux, ps.uy, &e);
        /* The piece: nodes within 5 mm of (6 mm, 3 mm); cut every bond leaving it. */
        uint8_t *in = calloc(lat.n, 1);
        for (size_t i = 0; i < lat.n; i++)
            in[i] = hypot(lat.x[i] - 6e-3, lat.y[i] - 3e-3) < 5e-3;
        double Fx = 0, Fy = 0, s3 = 1.0 / (3.0 * lat.a * s.material.rho), m = s.material.rho * lat.node_area;
        int cuts = 0;
        for (size_t i = 0; i < lat.n; i++)
            for (int d = 0; d < 3; d++) {
                long j = lattice_neighbor(&lat, i, d);
                if (j < 0 || lat.bond[3 * i + d] != BOND_INTACT || in[i] == in[j])
                    continue;
                size_t a = in[i] ? i : (size_t)j;
                int dd = in[i] ? d : d + 3; /* r from the piece's node outward */
                Fx -= 2.0 * ps.T[a] * s3 * lattice_dir_x[dd] * m;
                Fy -= 2.0 * ps.T[a] * s3 * lattice_dir_y[dd] * m;
                step_break_bond(&st, 3 * i + (size_t)d);
                cuts++;
            }
        series_rec r;
        size_t nb;
        double p0x, p0y, p1x, p1y;
        step_advance(&st, false, &r, &nb, &e);
        step_momentum(&st, in, &p0x, &p0y);
        const int N = 400;
        for (int n = 0; n < N; n++)
            step_advance(&st, false, &r, &nb, &e);
        step_momentum(&st, in, &p1x, &p1y);
        double gx = (p1x - p0x) / (N * st.dt), gy = (p1y - p0y) / (N * st.dt);
        double scale = 0;
        for (size_t i = 0; i < lat.n; i++)
            if (in[i])
                scale += fabs(st.fcx[i]) * m;
        char name[160];
        if (q == 0) {
            snprintf(name, sizeof name, "free faces: a piece cut loose (%d bonds) keeps its momentum", cuts);
            t_check(hypot(gx, gy) < 1e-9 * scale, name, "net force %.3g N/m, scale %.3g", hypot(gx, gy), scale);
        } else {
            snprintf(name, sizeof name, "study faces: the piece's net force is the closed-form -2 T/(3 a rho) r sum");
            t_check(hypot(gx - Fx, gy - Fy) < 1e-9 * hypot(Fx, Fy), name, "got (%.6g, %.6g), want (%.6g, %.6g) N/m",
                    gx, gy, Fx, Fy);
        }
        step_energy(&st, &r);
        snprintf(name, sizeof name, "crack_faces %s: hand cuts keep the budget closed", faces[q]);
        t_check(fabs(r.residual) < 1e-9 * ps.U, name, "residual %.3g J/m of U0 %.3g", r.residual, ps.U);
        free(in);
        step_free(&st);
        prestress_free(&ps);
        lattice_destroy(&lat);
    }
}

/* 1 and 2 threads: identical breaks and final state. */
static void threads(void)
{
    scene_t s;
    const char *sets[] = {"dynamics.t_end=0.3"};
    err_t e = {0};
    if (scene_load(&s, t_src("scenes/verify/coarse-case2.yaml"), sets, 1, &e))
        return;
    break_rec *b[2];
    size_t nb[2];
    double *ux[2];
    lattice_t lat;
    lattice_create(&lat, &s, &e);
    for (int t = 0; t < 2; t++) {
        omp_set_num_threads(t + 1);
        const char *dir = tmpdir();
        run_result r;
        run_in(&s, dir, &r, &e);
        char p[512];
        snprintf(p, sizeof p, "%s/run.h5", dir);
        snap_read_breaks(p, &b[t], &nb[t], &e);
        ux[t] = malloc(lat.n * sizeof(double));
        snap_read_field(p, r.steps, "ux", ux[t], lat.n, &e);
        run_result_free(&r);
    }
    omp_set_num_threads(2);
    t_check(nb[0] == nb[1] && nb[0] > 0 && !memcmp(b[0], b[1], nb[0] * sizeof *b[0]),
            "1 and 2 threads: break logs bit-identical", "%zu and %zu breaks", nb[0], nb[1]);
    t_check(!memcmp(ux[0], ux[1], lat.n * sizeof(double)), "1 and 2 threads: final displacement bit-identical", " ");
    for (int t = 0; t < 2; t++)
        free(b[t]), free(ux[t]);
    lattice_destroy(&lat);
}

int main(int argc, char **argv)
{
    const char *w = argc > 1 ? argv[1] : "all";
    bool all = !strcmp(w, "all");
    if (all || !strcmp(w, "budget"))
        budget();
    if (all || !strcmp(w, "stability"))
        stability();
    if (all || !strcmp(w, "fragment"))
        fragment();
    if (all || !strcmp(w, "threads"))
        threads();
    return t_done();
}
