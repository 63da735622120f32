/* test_solve.c: the static solver against manufactured and closed-form answers, its residual,
 * thread-count determinism and the multigrid iteration count. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "lattice.h"
#include "material.h"
#include "solve.h"
#include "testlib.h"

typedef struct problem {
    lattice_t lat;
    material_props mp;
    double kn, kt, rho;
    double *bx, *by, *ux, *uy;
} problem;

static int make(problem *pb, plate_shape shape, double size, double a, double nu, double angle)
{
    memset(pb, 0, sizeof *pb);
    scene_t s;
    memset(&s, 0, sizeof s);
    s.plate.shape = shape;
    s.plate.size = size;
    s.lattice.a = a;
    s.lattice.angle_deg = angle;
    s.material = material_glass();
    s.material.nu = nu;
    err_t e = {0};
    if (lattice_create(&pb->lat, &s, &e) || material_derive(&s.material, &pb->mp, &e)) {
        t_check(false, "test problem set-up", "%s", e.msg);
        return 1;
    }
    material_bond_stiffness(&pb->mp, a, &pb->kn, &pb->kt);
    pb->rho = s.material.rho;
    size_t n = pb->lat.n;
    pb->bx = calloc(n, sizeof(double)), pb->by = calloc(n, sizeof(double));
    pb->ux = calloc(n, sizeof(double)), pb->uy = calloc(n, sizeof(double));
    return 0;
}

static void drop(problem *pb)
{
    free(pb->bx), free(pb->by), free(pb->ux), free(pb->uy);
    lattice_destroy(&pb->lat);
}

/* The bond pre-stress load of a uniform eigenstrain e (docs/model.md §3a): every intact
 * bond pushes its ends apart with p = (T*_i + T*_j)/(3 a rho) = 2 T* / (3 a rho),
 * T* = 2 (lambda + mu) e, so b_i = -p sum_(j intact) r_ij (per unit mass). */
static double uniform_load(problem *pb, double eps)
{
    double T = 2.0 * (pb->mp.lambda + pb->mp.mu) * eps;
    double p = 2.0 * T / (3.0 * pb->lat.a * pb->rho);
    for (size_t i = 0; i < pb->lat.n; i++) {
        double sx = 0, sy = 0;
        for (int d = 0; d < 6; d++)
            if (pb->lat.mask[i] >> d & 1)
                sx += lattice_dir_x[d], sy += lattice_dir_y[d];
        pb->bx[i] = -p * sx, pb->by[i] = -p * sy;
    }
    return p;
}

/* |b - A u| / |b|, with lattice_apply_stiffness (independent of the solver's kernels). */
static double relres(const problem *pb)
{
    size_t n = pb->lat.n;
    double *yx = malloc(n * sizeof *yx), *yy = malloc(n * sizeof *yy);
    lattice_apply_stiffness(&pb->lat, pb->kn, pb->kt, pb->ux, pb->uy, yx, yy);
    double r2 = 0, b2 = 0;
    for (size_t i = 0; i < n; i++) {
        double rx = pb->bx[i] - yx[i], ry = pb->by[i] - yy[i];
        r2 += rx * rx + ry * ry;
        b2 += pb->bx[i] * pb->bx[i] + pb->by[i] * pb->by[i];
    }
    free(yx), free(yy);
    return sqrt(r2 / b2);
}

/* Condition-number scale of A on the complement of the null space: omega_max^2 over the
 * lowest non-rigid mode, which is no lower than about c_s^2 (pi / (2 L))^2 on a free plate
 * of size L.  The error of an answer with relative residual tol is at most kappa * tol. */
static double kappa_scale(const problem *pb, double L)
{
    double w = material_omega_max(pb->kn, pb->kt);
    double k = M_PI / (2.0 * L);
    return w * w / (pb->mp.cs * pb->mp.cs * k * k);
}

static void manufactured(void)
{
    const double L = 0.006, a = 1e-4, tol = 1e-10;
    problem pb;
    if (make(&pb, PLATE_SQUARE, L, a, 0.2, 0))
        return;
    size_t n = pb.lat.n;
    double *sx = malloc(n * sizeof *sx), *sy = malloc(n * sizeof *sy);
    double mx = 0, my = 0;
    for (size_t i = 0; i < n; i++) {
        double x = pb.lat.x[i] / L, y = pb.lat.y[i] / L;
        sx[i] = 1e-6 * (sin(2.0 * M_PI * x) * cos(M_PI * y) + 0.3 * x * x);
        sy[i] = 1e-6 * (cos(3.0 * x + 1.0) * sin(2.0 * y) - 0.2 * x * y);
        mx += sx[i], my += sy[i];
    }
    mx /= (double)n, my /= (double)n;
    double s2 = 0;
    for (size_t i = 0; i < n; i++) {
        sx[i] -= mx, sy[i] -= my;
        s2 += sx[i] * sx[i] + sy[i] * sy[i];
    }
    lattice_apply_stiffness(&pb.lat, pb.kn, pb.kt, sx, sy, pb.bx, pb.by);
    double kap = kappa_scale(&pb, L);
    int iters[3] = {0};
    for (int kind = 0; kind < 3; kind++) {
        memset(pb.ux, 0, n * sizeof(double));
        memset(pb.uy, 0, n * sizeof(double));
        solve_opts o = {.kind = (solver_kind)kind, .tol = tol};
        solve_stats st;
        err_t e = {0};
        err_code rc = solve_static(&pb.lat, pb.kn, pb.kt, pb.bx, pb.by, pb.ux, pb.uy, &o, &st, &e);
        char name[160];
        snprintf(name, sizeof name, "manufactured u*, %s: solve succeeds", st.method);
        t_check(rc == ERR_OK, name, "%d iterations, %.3g s, %d levels, %s", st.iterations,
                st.seconds, st.levels, rc ? e.msg : "");
        double e2 = 0;
        for (size_t i = 0; i < n; i++)
            e2 += (pb.ux[i] - sx[i]) * (pb.ux[i] - sx[i]) + (pb.uy[i] - sy[i]) * (pb.uy[i] - sy[i]);
        double err = sqrt(e2 / s2), rr = relres(&pb);
        snprintf(name, sizeof name, "manufactured u*, %s: reported residual <= tol and equals the recomputed one", st.method);
        t_check(st.relative_residual <= tol && fabs(rr - st.relative_residual) <= 1e-3 * tol, name,
                "reported %.3e, recomputed %.3e", st.relative_residual, rr);
        snprintf(name, sizeof name, "manufactured u*, %s: |u - u*|/|u*| <= kappa tol", st.method);
        t_check(err <= kap * tol, name, "%.3e <= %.3e (kappa ~ %.3g)", err, kap * tol, kap);
        iters[kind] = st.iterations;
    }
    /* (5) Measured on this 61 x 70 plate: cg 5xx, pcg-jacobi 5xx, pcg-mg 10 iterations. */
    t_check(iters[SOLVER_PCG_MG] * 20 <= iters[SOLVER_CG], "multigrid needs at least 20x fewer iterations than plain CG",
            "pcg-mg %d, pcg-jacobi %d, cg %d", iters[SOLVER_PCG_MG], iters[SOLVER_PCG_JACOBI], iters[SOLVER_CG]);
    t_check(iters[SOLVER_PCG_JACOBI] <= iters[SOLVER_CG], "block Jacobi does not need more iterations than plain CG",
            "pcg-jacobi %d, cg %d", iters[SOLVER_PCG_JACOBI], iters[SOLVER_CG]);
    /* A budget too small is reported as ERR_SOLVE with the iterate left in u. */
    solve_opts o = {.kind = SOLVER_CG, .tol = tol, .max_iter = 5};
    solve_stats st;
    err_t e = {0};
    memset(pb.ux, 0, n * sizeof(double));
    memset(pb.uy, 0, n * sizeof(double));
    err_code rc = solve_static(&pb.lat, pb.kn, pb.kt, pb.bx, pb.by, pb.ux, pb.uy, &o, &st, &e);
    t_check(rc == ERR_SOLVE && st.iterations == 5 && st.relative_residual > tol,
            "an iteration limit that is too small gives ERR_SOLVE", "%s", e.msg);
    free(sx), free(sy);
    drop(&pb);
}

/* (2) A uniform eigenstrain expands the lattice uniformly, u = s x.  Per node, with
 * u_j - u_i = s a r_ij and K r = k_n r: (A u)_i = -s a k_n sum_j r_ij = b_i when
 * s = p / (a k_n), at every node, corners and rim included.  With p = 4 (lambda + mu) e/(3 a rho)
 * and a^2 k_n = (lambda + 5 mu/3)/rho this is s = 4 (lambda + mu) e / (3 lambda + 5 mu),
 * the closed form 2 (lambda + mu) e / (2 (lambda + mu) + kappa) of docs/model.md §3b. */
static void uniform(plate_shape shape, double nu, solver_kind kind, const char *what, double L,
                    double angle, double hole)
{
    const double a = 1e-4, eps = 0.002, tol = 1e-10;
    problem pb;
    if (make(&pb, shape, L, a, nu, angle))
        return;
    for (size_t i = 0; i < pb.lat.n; i++) /* a hole: its rim is a free surface too */
        if (hypot(pb.lat.x[i], pb.lat.y[i]) < 0.5 * hole)
            lattice_remove_node(&pb.lat, i);
    uniform_load(&pb, eps);
    double lm = pb.mp.lambda + pb.mp.mu;
    double s = 2.0 * lm * eps / (2.0 * lm + pb.mp.kappa);
    solve_opts o = {.kind = kind, .tol = tol};
    solve_stats st;
    err_t e = {0};
    err_code rc = solve_static(&pb.lat, pb.kn, pb.kt, pb.bx, pb.by, pb.ux, pb.uy, &o, &st, &e);
    char name[200];
    snprintf(name, sizeof name, "uniform eigenstrain, %s, %s: solve succeeds", what, st.method);
    t_check(rc == ERR_OK, name, "%zu nodes, %d iterations, residual %.3e, %.3g s %s", pb.lat.n,
            st.iterations, st.relative_residual, st.seconds, rc ? e.msg : "");
    size_t n = pb.lat.n;
    double cx = 0, cy = 0, na = 0, rmax = 0, err = 0, gone = 0;
    for (size_t i = 0; i < n; i++)
        if (pb.lat.mask[i])
            cx += pb.lat.x[i], cy += pb.lat.y[i], na++;
    cx /= na, cy /= na;
    for (size_t i = 0; i < n; i++) {
        if (!pb.lat.mask[i]) {
            gone = fmax(gone, fabs(pb.ux[i]) + fabs(pb.uy[i]));
            continue;
        }
        double dx = pb.lat.x[i] - cx, dy = pb.lat.y[i] - cy;
        rmax = fmax(rmax, hypot(dx, dy));
        err = fmax(err, hypot(pb.ux[i] - s * dx, pb.uy[i] - s * dy));
    }
    double bound = kappa_scale(&pb, L) * tol;
    snprintf(name, sizeof name,
             "uniform eigenstrain, %s, %s: u = s x at every node, s = 2(l+m)e/(2(l+m)+kappa) (docs/model.md §3b)",
             what, st.method);
    t_check(err <= bound * s * rmax && gone == 0.0, name, "s = %.6e, max |u - s x| / (s r_max) = %.3e <= kappa tol = %.3e",
            s, err / (s * rmax), bound);
    double rr = relres(&pb);
    snprintf(name, sizeof name, "uniform eigenstrain, %s, %s: recomputed residual <= tol", what, st.method);
    t_check(rr <= tol, name, "%.3e", rr);
    drop(&pb);
}

/* (3) Bit-identical answers (or iterates) for one and two threads. */
static void determinism(solver_kind kind, double size, int max_iter)
{
    problem pb;
    if (make(&pb, PLATE_DISK, size, 1e-4, 0.2, 0))
        return;
    size_t n = pb.lat.n;
    /* a non-uniform, torque-free load: a radial pre-stress growing outwards */
    double T0 = 2.0 * (pb.mp.lambda + pb.mp.mu) * 0.002 / (3.0 * pb.lat.a * pb.rho);
    for (size_t i = 0; i < n; i++) {
        double fx = 0, fy = 0, ri = hypot(pb.lat.x[i], pb.lat.y[i]) / 0.01;
        for (int d = 0; d < 6; d++) {
            long j = lattice_neighbor(&pb.lat, i, d);
            if (!(pb.lat.mask[i] >> d & 1) || j < 0)
                continue;
            double rj = hypot(pb.lat.x[j], pb.lat.y[j]) / 0.01;
            double pij = T0 * (ri * ri + rj * rj);
            fx -= pij * lattice_dir_x[d], fy -= pij * lattice_dir_y[d];
        }
        pb.bx[i] = fx, pb.by[i] = fy;
    }
    {
        double *u1[2] = {calloc(n, sizeof(double)), calloc(n, sizeof(double))};
        solve_stats s1, s2;
        err_t e = {0};
        solve_opts o = {.kind = kind, .threads_hint = 1, .max_iter = max_iter};
        err_code r1 = solve_static(&pb.lat, pb.kn, pb.kt, pb.bx, pb.by, u1[0], u1[1], &o, &s1, &e);
        o.threads_hint = 2;
        memset(pb.ux, 0, n * sizeof(double));
        memset(pb.uy, 0, n * sizeof(double));
        err_code r2 = solve_static(&pb.lat, pb.kn, pb.kt, pb.bx, pb.by, pb.ux, pb.uy, &o, &s2, &e);
        char name[160];
        snprintf(name, sizeof name, "%s: 1 and 2 threads give bit-identical answers", s1.method);
        t_check(r1 == r2 && (r1 == ERR_OK || max_iter > 0) && s1.iterations == s2.iterations &&
                    !memcmp(u1[0], pb.ux, n * sizeof(double)) && !memcmp(u1[1], pb.uy, n * sizeof(double)),
                name, "%zu nodes, %d and %d iterations, %.3g s and %.3g s", n, s1.iterations,
                s2.iterations, s1.seconds, s2.seconds);
        if (kind == SOLVER_PCG_MG) {
            /* multigrid iterations stay flat as the lattice grows (compare the 1 cm plates) */
            t_check(s1.iterations <= 20, "pcg-mg on a 3 cm disk at a = 0.1 mm needs <= 20 iterations",
                    "%d iterations, %d levels, %zu bytes", s1.iterations, s1.levels, s1.bytes);
        }
        free(u1[0]), free(u1[1]);
    }
    drop(&pb);
}

/* A tiny plate: the fine level is itself the dense coarsest level. */
static void tiny(void)
{
    problem pb;
    if (make(&pb, PLATE_SQUARE, 1e-3, 1e-4, 0.2, 0))
        return;
    uniform_load(&pb, 0.002);
    solve_stats st;
    err_t e = {0};
    err_code rc = solve_static(&pb.lat, pb.kn, pb.kt, pb.bx, pb.by, pb.ux, pb.uy, NULL, &st, &e);
    t_check(rc == ERR_OK && st.relative_residual <= 1e-10 && relres(&pb) <= 1e-10,
            "an 11 x 13 plate is solved (default options)", "%zu nodes, %d levels, %d iterations, residual %.3e",
            pb.lat.n, st.levels, st.iterations, st.relative_residual);
    memset(pb.bx, 0, pb.lat.n * sizeof(double));
    memset(pb.by, 0, pb.lat.n * sizeof(double));
    rc = solve_static(&pb.lat, pb.kn, pb.kt, pb.bx, pb.by, pb.ux, pb.uy, NULL, &st, &e);
    double m = 0;
    for (size_t i = 0; i < pb.lat.n; i++)
        m = fmax(m, fabs(pb.ux[i]) + fabs(pb.uy[i]));
    t_check(rc == ERR_OK && m == 0.0, "no load gives no displacement", "max |u| = %g", m);
    drop(&pb);
}

int main(void)
{
    manufactured();
    uniform(PLATE_SQUARE, 0.2, SOLVER_PCG_MG, "square", 0.01, 0, 0);
    uniform(PLATE_DISK, 0.2, SOLVER_PCG_MG, "disk", 0.01, 0, 0);
    uniform(PLATE_SQUARE, 0.25, SOLVER_PCG_MG, "square, k_t = 0", 0.01, 0, 0);
    uniform(PLATE_DISK, 0.25, SOLVER_PCG_MG, "disk, k_t = 0", 0.01, 0, 0);
    uniform(PLATE_SQUARE, 0.2, SOLVER_PCG_MG, "square, lattice rotated 15 deg", 0.01, 15, 0);
    uniform(PLATE_SQUARE, 0.2, SOLVER_PCG_MG, "square with a 2.4 mm hole", 0.01, 0, 2.4e-3);
    uniform(PLATE_DISK, 0.25, SOLVER_PCG_MG, "disk with a 2.4 mm hole, k_t = 0", 0.01, 0, 2.4e-3);
    uniform(PLATE_DISK, 0.2, SOLVER_PCG_JACOBI, "disk", 0.006, 0, 0);
    uniform(PLATE_SQUARE, 0.25, SOLVER_CG, "square, k_t = 0", 0.006, 0, 0);
    /* above the solver's 60000-node threshold for threading a level; pcg-jacobi's iterate
     * after 60 iterations */
    determinism(SOLVER_PCG_MG, 0.03, 0);
    determinism(SOLVER_PCG_JACOBI, 0.03, 60);
    tiny();
    return t_done();
}
