/* test_solve_mpi.c: the static solve split over the ranks of an MPI run (run under mpirun
 * -np N, or alone as one rank) gives the one-rank solve's answer and iteration count bit
 * for bit: multigrid on a disk, on a holed square with k_t = 0 (the rotation is a null
 * mode), on a square with two flaws cut and its lattice rotated, with 1 and 2 threads a
 * rank; the block-Jacobi and plain CG iterates after a fixed count; a plate too small to
 * split.  On several ranks it also checks that the solve was split (docs/scaling.md) and
 * that a rank's solver heap shrinks with its share of the vectors. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "flaw.h"
#include "lattice.h"
#include "material.h"
#include "par.h"
#include "solve.h"
#include "testlib.h"

typedef struct problem {
    lattice_t lat;
    double kn, kt;
    double *bx, *by;
} problem;

/* Every rank reports to rank 0, which says the verdict: one line per check. */
static void check_all(bool ok, const char *name, const char *fmt, double v1, double v2)
{
    bool bad = par_any(!ok);
    if (par_root())
        t_check(!bad, name, fmt, v1, v2);
}

static int make(problem *pb, plate_shape shape, double size, double a, double nu, double angle,
                double hole, int flaws)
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
    s.n_flaws = flaws;
    s.flaws[0] = (scene_flaw){.x = 0.1 * size, .y = -0.05 * size, .length = 0.3 * size, .angle_deg = 20};
    s.flaws[1] = (scene_flaw){.x = -0.2 * size, .y = 0.25 * size, .length = 0.2 * size, .angle_deg = 90};
    material_props mp;
    err_t e = {0};
    if (lattice_create(&pb->lat, &s, &e) || material_derive(&s.material, &mp, &e)) {
        check_all(false, "test problem set-up", "%g %g", 0, 0);
        return 1;
    }
    flaw_cut(&pb->lat, &s);
    for (size_t i = 0; i < pb->lat.n; i++)
        if (hypot(pb->lat.x[i], pb->lat.y[i]) < 0.5 * hole)
            lattice_remove_node(&pb->lat, i);
    material_bond_stiffness(&mp, a, &pb->kn, &pb->kt);
    size_t n = pb->lat.n;
    pb->bx = calloc(n, sizeof(double)), pb->by = calloc(n, sizeof(double));
    /* a torque-free pre-stress load growing outwards: p_ij ~ r_i^2 + r_j^2 along each bond */
    double T0 = 2.0 * (mp.lambda + mp.mu) * 0.002 / (3.0 * a * s.material.rho);
    for (size_t i = 0; i < n; i++) {
        double fx = 0, fy = 0, ri = hypot(pb->lat.x[i], pb->lat.y[i]) / size;
        for (int d = 0; d < 6; d++) {
            long j = lattice_neighbor(&pb->lat, i, d);
            if (!(pb->lat.mask[i] >> d & 1) || j < 0)
                continue;
            double rj = hypot(pb->lat.x[j], pb->lat.y[j]) / size;
            double pij = T0 * (1.0 + ri * ri + rj * rj);
            fx -= pij * lattice_dir_x[d], fy -= pij * lattice_dir_y[d];
        }
        pb->bx[i] = fx, pb->by[i] = fy;
    }
    return 0;
}

static void drop(problem *pb)
{
    free(pb->bx), free(pb->by);
    lattice_destroy(&pb->lat);
}

/* The one-rank solve against the split one with 1 and 2 threads a rank.  max_iter > 0: the
 * iterate after that many iterations (ERR_SOLVE on both).  expect_split: the plate is large
 * enough to split over the ranks. */
static void compare(const char *what, problem *pb, solver_kind kind, int max_iter, bool expect_split)
{
    size_t n = pb->lat.n;
    double *u1[2] = {calloc(n, sizeof(double)), calloc(n, sizeof(double))};
    double *u2[2] = {calloc(n, sizeof(double)), calloc(n, sizeof(double))};
    solve_stats s1, s2;
    err_t e = {0};
    solve_opts o = {.kind = kind, .threads_hint = 1, .max_iter = max_iter};
    err_code r1 = solve_static(&pb->lat, pb->kn, pb->kt, pb->bx, pb->by, u1[0], u1[1], &o, &s1, &e);
    for (int nt = 1; nt <= 2; nt++) {
        memset(u2[0], 0, n * sizeof(double));
        memset(u2[1], 0, n * sizeof(double));
        o.split = 1, o.threads_hint = nt;
        err_code r2 = solve_static(&pb->lat, pb->kn, pb->kt, pb->bx, pb->by, u2[0], u2[1], &o, &s2, &e);
        char name[240];
        snprintf(name, sizeof name, "%s, %s, %d rank(s) x %d thread(s): the one-rank answer bit for bit",
                 what, s1.method, par_size(), nt);
        check_all(r1 == r2 && (r1 == ERR_OK || max_iter > 0) && s1.iterations == s2.iterations &&
                      s1.relative_residual == s2.relative_residual &&
                      !memcmp(u1[0], u2[0], n * sizeof(double)) && !memcmp(u1[1], u2[1], n * sizeof(double)),
                  name, "%g and %g iterations", s1.iterations, s2.iterations);
        if (par_size() > 1 && nt == 1) {
            bool split = s2.ranks == par_size() && s2.levels_split >= 1 &&
                         (kind != SOLVER_PCG_MG || s2.levels_split < s2.levels);
            bool whole = s2.ranks == 1 && s2.levels_split == 0;
            snprintf(name, sizeof name, "%s, %s, %d ranks: %s", what, s1.method, par_size(),
                     !expect_split ? "solved whole on every rank"
                     : kind == SOLVER_PCG_MG ? "split over the ranks, its coarsest levels gathered"
                                             : "split over the ranks");
            check_all(expect_split ? split : whole, name, "%g ranks, %g levels split", s2.ranks, s2.levels_split);
            if (expect_split) {
                /* a rank's solver vectors hold its rows and halos, not the whole plate */
                snprintf(name, sizeof name, "%s, %s, %d ranks: the solver's heap a rank below the one-rank heap "
                         "by its share of the vectors", what, s1.method, par_size());
                double ratio = (double)s2.bytes / (double)s1.bytes;
                check_all(ratio < 1.0 - 0.4 * (1.0 - 1.0 / par_size()), name, "%.3f of %.0f bytes", ratio,
                          (double)s1.bytes);
            }
        }
    }
    free(u1[0]), free(u1[1]), free(u2[0]), free(u2[1]);
}

int main(int argc, char **argv)
{
    par_init(&argc, &argv);
    problem pb;
    /* above the solver's 60000-node threshold for threading a level */
    if (!make(&pb, PLATE_DISK, 0.03, 1e-4, 0.2, 0, 0, 0)) {
        compare("3 cm disk", &pb, SOLVER_PCG_MG, 0, true);
        drop(&pb);
    }
    if (!make(&pb, PLATE_SQUARE, 0.01, 1e-4, 0.25, 0, 2.4e-3, 0)) {
        compare("1 cm square with a 2.4 mm hole, k_t = 0", &pb, SOLVER_PCG_MG, 0, true);
        drop(&pb);
    }
    if (!make(&pb, PLATE_SQUARE, 0.012, 1e-4, 0.2, 15, 0, 2)) {
        compare("1.2 cm square with two flaws, lattice rotated 15 deg", &pb, SOLVER_PCG_MG, 0, true);
        compare("1.2 cm square with two flaws, lattice rotated 15 deg", &pb, SOLVER_PCG_JACOBI, 40, true);
        compare("1.2 cm square with two flaws, lattice rotated 15 deg", &pb, SOLVER_CG, 40, true);
        drop(&pb);
    }
    if (!make(&pb, PLATE_SQUARE, 1e-3, 1e-4, 0.2, 0, 0, 0)) {
        compare("an 11 x 13 plate, its fine level the coarsest", &pb, SOLVER_PCG_MG, 0, false);
        drop(&pb);
    }
    int rc = par_root() ? t_done() : 0;
    rc = par_any(rc != 0) ? 1 : 0;
    par_finalize();
    return rc;
}
