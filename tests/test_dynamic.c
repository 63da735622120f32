/* test_dynamic.c: the dynamic stage: energy budget, stability, dt limit, crack faces,
 * thread determinism, mirror symmetry, stage counts and the break search, on coarse plates (seconds each). */
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "field.h"
#include "lattice.h"
#include "prestress.h"
#include "run.h"
#include "scene.h"
#include "step.h"
#include "test_plate.h"
#include "testlib.h"

static int load(scene_t *s, const char *text)
{
    err_t e = {0};
    if (scene_load_text(s, text, strlen(text), "test", NULL, 0, &e)) {
        t_check(false, "the test's scene loads", "%s", e.msg);
        return 1;
    }
    return 0;
}

static const char *tmpdir(void) { return t_tmpdir("dyn"); }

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
        if (!plate_setup(&s, &mp, &lat, &ps))
            return;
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

/* A frame consumer that is busy on every third step and idle otherwise, with frames every
 * 5 steps that it ignores: the time loop switches between 2 threads and 1 as it runs. */
static int busy_calls, busy_true, busy_switches, busy_last = -1;
static err_code idle_frame(void *ctx, const run_frame *fr, err_t *e)
{
    (void)ctx, (void)fr, (void)e;
    return ERR_OK;
}
static bool busy_behind(void *ctx)
{
    (void)ctx;
    bool b = busy_calls++ % 3 == 0;
    busy_true += b;
    busy_switches += busy_last >= 0 && b != busy_last;
    busy_last = b;
    return b;
}

/* 1 and 2 threads, and the count switched between steps by a busy frame consumer:
 * identical breaks and final state. */
static void threads(void)
{
    scene_t s;
    const char *sets[] = {"dynamics.t_end=0.3"};
    err_t e = {0};
    if (scene_load(&s, t_src("scenes/verify/coarse-case2.yaml"), sets, 1, &e))
        return;
    break_rec *b[3];
    size_t nb[3];
    double *ux[3];
    lattice_t lat;
    lattice_create(&lat, &s, &e);
    int after = 0;
    int64_t lent = -1;
    for (int t = 0; t < 3; t++) {
        omp_set_num_threads(t ? 2 : 1);
        const char *dir = tmpdir();
        run_result r;
        run_opts o = {.out_dir = dir};
        if (t == 2)
            o.hooks = (run_hooks){.frame = idle_frame, .frame_every = 5, .frame_behind = busy_behind};
        run_scene(&s, &o, &r, &e);
        if (t == 2)
            after = omp_get_max_threads(), lent = r.counts.frame_lent;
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
    t_check(busy_calls > 20 && busy_switches >= busy_calls / 2 && after == 2, "a busy frame consumer switches the thread count, and it is restored",
            "%d switches over %d steps, %d threads after the run", busy_switches, busy_calls, after);
    t_check(lent == busy_true && lent > 0, "stage_counts.frame_lent_steps counts the steps on one thread fewer",
            "%lld counted, %d lent", (long long)lent, busy_true);
    t_check(nb[2] == nb[1] && !memcmp(b[2], b[1], nb[1] * sizeof *b[1]) &&
                !memcmp(ux[2], ux[1], lat.n * sizeof(double)),
            "threads switched between steps: break log and final displacement bit-identical",
            "%zu and %zu breaks", nb[2], nb[1]);
    for (int t = 0; t < 3; t++)
        free(b[t]), free(ux[t]);
    lattice_destroy(&lat);
}

/* The mirror image (x, -y) of every node, or -1 where the node set has none. */
static long *mirror_map(const lattice_t *lat)
{
    long kxm = 0, kym = 0;
    for (size_t i = 0; i < lat->n; i++) {
        long kx = labs(lround(2.0 * lat->x[i] / lat->a)), ky = labs(lround(lat->y[i] / lat->h));
        kxm = kx > kxm ? kx : kxm, kym = ky > kym ? ky : kym;
    }
    long W = 2 * kxm + 1, H = 2 * kym + 1;
    long *grid = malloc((size_t)(W * H) * sizeof(long)), *m = malloc(lat->n * sizeof(long));
    for (long q = 0; q < W * H; q++)
        grid[q] = -1;
    for (size_t i = 0; i < lat->n; i++)
        grid[(lround(lat->y[i] / lat->h) + kym) * W + lround(2.0 * lat->x[i] / lat->a) + kxm] = (long)i;
    for (size_t i = 0; i < lat->n; i++) {
        long j = grid[(-lround(lat->y[i] / lat->h) + kym) * W + lround(2.0 * lat->x[i] / lat->a) + kxm];
        m[i] = j >= 0 && lat->x[(size_t)j] == lat->x[i] && lat->y[(size_t)j] == -lat->y[i] ? j : -1;
    }
    free(grid);
    return m;
}

/* Largest of |ux(x,-y) - ux(x,y)| and |uy(x,-y) + uy(x,y)| over active nodes, relative to max |u|. */
static double asymmetry(const lattice_t *lat, const long *mir, const double *ux, const double *uy)
{
    double worst = 0, big = 0;
    for (size_t i = 0; i < lat->n; i++) {
        if (lat->flag[i] & NODE_REMOVED)
            continue;
        size_t j = (size_t)mir[i];
        double d = fmax(fabs(ux[j] - ux[i]), fabs(uy[j] + uy[i]));
        worst = d > worst ? d : worst;
        big = fmax(big, hypot(ux[i], uy[i]));
    }
    return big > 0 ? worst / big : 0.0;
}

/* A disk centred on a node (mirror-symmetric about the x axis), the axisymmetric study
 * prestress and the drive: the displacement stays mirror-symmetric to round-off until the
 * first break (with fracture), and over 600 steps of reflections off the rim (without). */
static void symmetry(void)
{
    for (int q = 0; q < 2; q++) {
        bool frac = q == 0;
        char text[512];
        snprintf(text, sizeof text,
                 "plate: {shape: disk, size: 0.06}\nlattice: {a: 6.0e-4}\n"
                 "prestress: {eps0: 0.002, m: 5}\nimpact: {udot_r: 1}\n%s"
                 "dynamics: {dt_factor: 0.45, zeta: 0.1, t_end: 1}\n",
                 frac ? "fracture: {eps_b: 0.003, crack_faces: study}\n" : "");
        scene_t s;
        if (load(&s, text))
            return;
        err_t e = {0};
        material_props mp;
        lattice_t lat;
        prestress_t ps;
        if (!plate_setup(&s, &mp, &lat, &ps))
            return;
        long *mir = mirror_map(&lat);
        size_t missing = 0, centre = 0;
        for (size_t i = 0; i < lat.n; i++) {
            missing += mir[i] < 0;
            centre += lat.x[i] == 0.0 && lat.y[i] == 0.0;
        }
        if (q == 0)
            t_check(missing == 0 && centre == 1, "the disk is centred on a node and its node set is mirror-symmetric",
                    "%zu nodes without an image, %zu at the centre", missing, centre);
        if (missing) {
            free(mir);
            return;
        }
        double a0 = asymmetry(&lat, mir, ps.ux, ps.uy);
        step_state st;
        step_init(&st, &lat, &s, &mp, ps.T, ps.e, ps.ux, ps.uy, &e);
        size_t flag_bad = 0;
        for (size_t i = 0; i < lat.n; i++)
            flag_bad += lat.flag[i] != lat.flag[(size_t)mir[i]];
        if (q == 0)
            t_check(flag_bad == 0, "the hole and its driven edge are mirror-symmetric", "%zu nodes differ", flag_bad);
        series_rec r;
        size_t nb = 0;
        double worst = 0;
        int checks = 0, n = 0, first = -1;
        const int N = frac ? 2000 : 600;
        for (n = 1; n <= N; n++) {
            step_advance(&st, false, &r, &nb, &e);
            if (nb) {
                first = n - 1;
                break;
            }
            if (frac || n % 10 == 0) {
                double d = asymmetry(&lat, mir, st.ux, st.uy);
                worst = d > worst ? d : worst;
                checks++;
            }
        }
        char name[200];
        printf("symmetry (%s): static asymmetry %.3g, worst dynamic %.3g over %d checks%s%d\n",
               frac ? "fracture on" : "no fracture", a0, worst, checks, frac ? ", first break at step " : ", steps ",
               frac ? first : N);
        snprintf(name, sizeof name, "%s: the displacement stays mirror-symmetric to round-off (1e-11 of max |u|)%s",
                 frac ? "fracture on" : "no fracture", frac ? " until the first break" : " over 600 steps");
        t_check(checks >= 5 && worst < 1e-11 && a0 < 1e-11, name, "worst %.3g over %d checks (static %.3g)", worst, checks, a0);
        if (frac)
            t_check(first > 0, "fracture on: the drive breaks a bond within 2000 steps (the check ends where it should)",
                    "first break at step %d", first);
        free(mir);
        step_free(&st);
        prestress_free(&ps);
        lattice_destroy(&lat);
    }
}

/* Stage counts of run_scene, with and without each effect. */
static err_code count_frame(void *ctx, const run_frame *fr, err_t *e)
{
    (void)fr, (void)e;
    (*(int *)ctx)++;
    return ERR_OK;
}

static void counts(void)
{
    const char *names[] = {"all effects", "no prestress", "no fracture", "no impact", "no snapshots", "with frames"};
    for (int v = 0; v < 6; v++) {
        char text[1024];
        snprintf(text, sizeof text,
                 "plate: {shape: square, size: 0.03}\nlattice: {a: 1.0e-3}\n%s%s%s"
                 "dynamics: {dt_factor: 0.45, zeta: 0.1, t_end: 1, series_every: 5}\n%s",
                 v == 1 ? "" : "prestress: {eps0: 0.002, m: 5}\n", v == 3 ? "" : "impact: {udot_r: 15}\n",
                 v == 2 ? "" : "fracture: {eps_b: 0.003, crack_faces: study}\n",
                 v == 4 ? "" : "output: {snapshot_times: [0.2, 0.5]}\n");
        scene_t s;
        if (load(&s, text)) {
            t_check(false, "stage counts: the scene loads", "%s", names[v]);
            return;
        }
        bool pre = v != 1, frac = v != 2, imp = v != 3, snaps = v != 4, frames = v == 5;
        const char *dir = tmpdir();
        int nframes = 0;
        run_opts o = {.out_dir = dir};
        if (frames)
            o.hooks = (run_hooks){.ctx = &nframes, .frame_every = 7, .frame = count_frame};
        run_result r;
        err_t e = {0};
        err_code rc = run_scene(&s, &o, &r, &e);
        char name[200];
        snprintf(name, sizeof name, "stage counts, %s: runs", names[v]);
        if (!t_check(rc == ERR_OK, name, "%s", rc ? e.msg : "")) {
            run_result_free(&r);
            continue;
        }
        const run_counts *c = &r.counts;
        int64_t N = r.steps;
        /* What the schedule asks for. */
        int64_t series = 0, frame = 0;
        for (int64_t n0 = 0; n0 < N; n0++) {
            series += n0 % 5 == 0 || n0 == N - 1;
            frame += frames && n0 % 7 == 0;
        }
        frame += frames; /* the final frame */
        double per = 2.0 * s.dynamics.dt_factor * s.lattice.a / s.plate.size;
        int64_t snap = 1; /* the final state */
        if (snaps)
            snap += (llround(0.2 / per) < N) + (llround(0.5 / per) < N);
        char p[512];
        snprintf(p, sizeof p, "%s/run.h5", dir);
        break_rec *b = NULL;
        size_t nb = 0;
        snap_read_breaks(p, &b, &nb, &e);
        int64_t break_steps = 0;
        for (size_t k = 0; k < nb; k++)
            break_steps += k == 0 || b[k].step != b[k - 1].step;
        free(b);
        printf("%s: %lld steps, bond_forces %lld, inelastic_loads %lld, strain %lld, break_check %lld, energy %lld, "
               "drive %lld, stress_field %lld, snapshot %lld, frame %lld, series %lld; %zu breaks in %lld steps\n",
               names[v], (long long)N, (long long)c->step.bond_forces, (long long)c->step.inelastic_loads,
               (long long)c->step.strain, (long long)c->step.break_check, (long long)c->step.energy,
               (long long)c->step.drive, (long long)c->stress_field, (long long)c->event[RUN_EV_SNAPSHOT],
               (long long)c->event[RUN_EV_FRAME], (long long)c->event[RUN_EV_SERIES], nb, (long long)break_steps);
#define COUNT(field, want, why)                                                            \
    snprintf(name, sizeof name, "stage counts, %s: %s %s", names[v], #field, why);         \
    t_check(c->field == (want), name, "%lld, want %lld", (long long)c->field, (long long)(want));
        COUNT(step.bond_forces, N, "= steps")
        COUNT(step.strain, frac ? N : 0, frac ? "= steps (fracture on)" : "= 0 (no fracture)")
        COUNT(step.break_check, frac ? N : 0, frac ? "= steps (fracture on)" : "= 0 (no fracture)")
        COUNT(step.inelastic_loads, pre && frac ? break_steps : 0,
              pre && frac ? "= steps with breaks (prestress and fracture)" : "= 0 (no prestress or no fracture)")
        COUNT(step.drive, imp ? N : 0, imp ? "= steps (impact)" : "= 0 (no impact)")
        COUNT(step.energy, series, "= series samples scheduled")
        COUNT(event[RUN_EV_SERIES], series, "= series samples scheduled")
        COUNT(event[RUN_EV_SNAPSHOT], snap, "= snapshots scheduled + the final one")
        COUNT(event[RUN_EV_FRAME], frame, frames ? "= frames scheduled + the final one" : "= 0 (no frame hook)")
        COUNT(stress_field, snap + frame, "= snapshots + frames")
#undef COUNT
        if (frames)
            t_check(nframes == frame, "stage counts, with frames: the hook ran once per counted frame", "%d", nframes);
        if (pre && frac && imp)
            t_check(break_steps > 0, "stage counts: the scene with every effect breaks bonds (inelastic_loads is tested)",
                    "%lld steps with breaks", (long long)break_steps);
        run_result_free(&r);
    }
}

/* The break search against an independent scan: before every step of case 2's physics at
 * a = 0.6 mm (total and elastic measure), every intact bond whose field_bond_strain at u_n
 * reaches eps_b, in bond order; the step must break exactly those, with those strains to
 * the bit. */
static void search(void)
{
    const char *measure[2] = {"total", "elastic"};
    for (int q = 0; q < 2; q++) {
        char text[512];
        snprintf(text, sizeof text,
                 "plate: {shape: square, size: 0.06}\nlattice: {a: 6.0e-4}\n"
                 "prestress: {eps0: 0.002, m: 5}\nimpact: {udot_r: 15}\n"
                 "fracture: {eps_b: %s, measure: %s}\ndynamics: {t_end: 1.2}\n",
                 q ? "0.00062" : "0.0023", measure[q]);
        scene_t s;
        if (load(&s, text))
            return;
        err_t e = {0};
        material_props mp;
        lattice_t lat;
        prestress_t ps;
        if (!plate_setup(&s, &mp, &lat, &ps))
            return;
        step_state st;
        if (!t_check(step_init(&st, &lat, &s, &mp, ps.T, ps.e, ps.ux, ps.uy, &e) == ERR_OK, "search: the plate steps",
                     "%s", e.msg))
            return;
        size_t cap = 3 * lat.n, *want = malloc(cap * sizeof *want);
        double *ws = malloc(cap * sizeof *ws);
        long steps = 0, total = 0, bad = -1;
        char why[160] = "";
        while (step_tn(&st, st.step) < s.dynamics.t_end && bad < 0) {
            size_t nw = 0;
            for (size_t b = 0; b < 3 * lat.n; b++)
                if (lat.bond[b] == BOND_INTACT) {
                    double v = field_bond_strain(&lat, st.ux, st.uy, q ? st.e : NULL, b);
                    if (v >= s.fracture.eps_b)
                        want[nw] = b, ws[nw++] = v;
                }
            series_rec r;
            size_t nb;
            step_advance(&st, false, &r, &nb, &e);
            if (nb != nw) {
                bad = st.step;
                snprintf(why, sizeof why, "%zu breaks, the scan %zu", nb, nw);
            }
            for (size_t k = 0; k < nb && bad < 0; k++) {
                break_rec br;
                step_break_record(&st, k, st.step, &br);
                if ((size_t)br.bond != want[k] || br.strain != ws[k]) {
                    bad = st.step;
                    snprintf(why, sizeof why, "break %zu: bond %lld strain %.17g, the scan's %zu %.17g", k,
                             (long long)br.bond, br.strain, want[k], ws[k]);
                }
            }
            total += (long)nb;
            steps++;
        }
        char name[160];
        snprintf(name, sizeof name, "search, %s measure: each step breaks exactly the bonds an exact scan finds",
                 measure[q]);
        t_check(bad < 0 && total > 500, name, "%ld steps, %ld breaks; first difference at step %ld: %s", steps,
                total, bad, bad < 0 ? "none" : why);
        free(want), free(ws);
        step_free(&st);
        prestress_free(&ps);
        lattice_destroy(&lat);
    }
}

/* One step of a plate at rest (u_{-1} = u_0, zeta 0, no loads), so that u_1 = u_0 + dt^2 f:
 * the force f per unit mass of every node, recovered from u_1, and its scale (the sum of
 * returns dt^2. */
static double one_step_force(const scene_t *s, lattice_t *lat, const material_props *mp, const double *ux,
                             const double *uy, double *fx, double *fy, double *u1x, double *u1y)
{
    step_state st;
    err_t e = {0};
    step_init(&st, lat, s, mp, NULL, NULL, ux, uy, &e);
    series_rec r;
    size_t nb;
    step_advance(&st, false, &r, &nb, &e);
    const double dt2 = st.dt * st.dt;
    for (size_t i = 0; i < lat->n; i++) {
        u1x[i] = st.ux[i], u1y[i] = st.uy[i];
        fx[i] = (st.ux[i] - ux[i]) / dt2, fy[i] = (st.uy[i] - uy[i]) / dt2;
    }
    step_free(&st);
    return dt2;
}

/* Whether node i runs in pass 1's full form: in a run of at least four blocks of eight full
 * nodes (blocks from its row's start, as pass 1 cuts a row: step_impl.h, block_runs). */
static bool block_full(const lattice_t *lat, size_t b0, size_t r1)
{
    if (b0 + 8 > r1)
        return false;
    for (size_t q = b0; q < b0 + 8; q++)
        if (lat->mask[q] != 63)
            return false;
    return true;
}
static bool in_full_stretch(const lattice_t *lat, size_t i)
{
    const size_t r0 = lat->row_start[lat->row_of[i]], r1 = lat->row_start[lat->row_of[i] + 1];
    const size_t b0 = r0 + (i - r0) / 8 * 8;
    if (!block_full(lat, b0, r1))
        return false;
    size_t lo = b0, hi = b0 + 8;
    while (lo >= r0 + 8 && block_full(lat, lo - 8, r1))
        lo -= 8;
    while (block_full(lat, hi, r1))
        hi += 8;
    return hi - lo >= 32;
}

/* Pass 1's force on a randomly cracked plate (a fifth of the bonds cut, white-noise
 * displacements): every node's force is the linear sum of its intact bonds'
 * kd (d . r) r + kt d (summed here bond by bond in long double) to round-off, and a full
 * node that runs in the masked form gets the bits of the full form, which the same
 * displacements on the intact plate give it. */
static void masked(void)
{
    scene_t s;
    if (load(&s, "plate: {shape: square, size: 0.04}\nlattice: {a: 5.0e-4}\n"
                 "dynamics: {dt_factor: 0.45, zeta: 0, t_end: 1}\n"))
        return;
    err_t e = {0};
    material_props mp;
    lattice_t intact, cut;
    material_derive(&s.material, &mp, &e);
    lattice_create(&intact, &s, &e);
    lattice_create(&cut, &s, &e);
    const size_t n = cut.n;
    t_seed(1717);
    size_t ncut = 0;
    for (size_t b = 0; b < 3 * n; b++)
        if (cut.bond[b] == BOND_INTACT && t_rand_uniform() < 0.2)
            lattice_cut_bond(&cut, b, BOND_BROKEN), ncut++;
    double *u = malloc(8 * n * sizeof(double));
    double *ux = u, *uy = u + n, *fx = u + 2 * n, *fy = u + 3 * n, *ax = u + 4 * n, *ay = u + 5 * n;
    double *bx = u + 6 * n, *by = u + 7 * n;
    for (size_t i = 0; i < n; i++)
        ux[i] = 1e-6 * (t_rand_uniform() - 0.5), uy[i] = 1e-6 * (t_rand_uniform() - 0.5);
    one_step_force(&s, &intact, &mp, ux, uy, fx, fy, ax, ay); /* ax, ay: u_1 of the intact plate */
    const double dt2 = one_step_force(&s, &cut, &mp, ux, uy, fx, fy, bx, by); /* bx, by: u_1 of the cut plate */
    double kn, kt;
    material_bond_stiffness(&mp, s.lattice.a, &kn, &kt);
    const double kd = kn - kt, kts = kt; /* per unit mass */
    double worst = 0;
    size_t nmasked = 0, nfull_masked = 0, nbits = 0;
    for (size_t i = 0; i < n; i++) {
        if (cut.mask[i] == 0)
            continue;
        long double sx = 0, sy = 0, scale = 0;
        for (int d = 0; d < 6; d++) {
            if (!(cut.mask[i] >> d & 1))
                continue;
            const size_t j = (size_t)lattice_neighbor(&cut, i, d);
            const long double dx = (long double)ux[j] - ux[i], dy = (long double)uy[j] - uy[i];
            const long double rx = lattice_dir_x[d], ry = lattice_dir_y[d], dn = kd * (dx * rx + dy * ry);
            sx += dn * rx + kts * dx, sy += dn * ry + kts * dy;
            scale += fabsl(dn) + kts * (fabsl(dx) + fabsl(dy));
        }
        /* What u_1 = u_0 + dt^2 f can hold of f: its rounding, over dt^2. */
        const double ulp = 4e-16 * (fabs(ux[i]) + fabs(uy[i]) + fabs(bx[i]) + fabs(by[i])) / dt2;
        const double err = (double)(fabsl((long double)fx[i] - sx) + fabsl((long double)fy[i] - sy));
        const double rel = err / ((double)scale * 1e-14 + ulp);
        worst = rel > worst ? rel : worst;
        if (!in_full_stretch(&cut, i)) {
            nmasked++;
            if (cut.mask[i] == 63 && in_full_stretch(&intact, i)) {
                nfull_masked++;
                nbits += bx[i] != ax[i] || by[i] != ay[i];
            }
        }
    }
    t_check(ncut > n / 2 && nmasked > n / 2, "the cracked plate: most nodes run in the masked form", "%zu of %zu bonds cut, %zu of %zu nodes in the masked form",
            ncut, 3 * n, nmasked, n);
    t_check(worst <= 1.0, "every node's force is its intact bonds' linear sum to round-off (1e-14 of its scale)",
            "worst error %.3g of the bound", worst);
    t_check(nfull_masked > 100 && nbits == 0,
            "full nodes in the masked form get the full form's bits",
            "%zu of %zu such nodes differ", nbits, nfull_masked);
    free(u);
    lattice_destroy(&intact);
    lattice_destroy(&cut);
}

int main(int argc, char **argv)
{
    static const t_case cases[] = {{"budget", budget},     {"stability", stability}, {"fragment", fragment},
                                   {"threads", threads},   {"symmetry", symmetry},   {"counts", counts},
                                   {"search", search},     {"masked", masked}};
    return t_main(argc, argv, cases, sizeof cases / sizeof cases[0]);
}
