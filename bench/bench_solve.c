/* bench_solve.c: times the static stage of the study's plate (601 x 694 nodes, a = 0.1 mm)
 * for each solver, on a uniform eigenstrain and on the study's profile of case 2.
 * Usage: bench_solve [pcg-mg|pcg-jacobi|cg ...] [--threads N] [--tol T] */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>

#include "lattice.h"
#include "material.h"
#include "solve.h"

/* FNV-1a of the answer's bits: equal for any thread count. */
static unsigned long long digest(const double *ux, const double *uy, size_t n)
{
    unsigned long long h = 1469598103934665603ull;
    const unsigned char *p[2] = {(const unsigned char *)ux, (const unsigned char *)uy};
    for (int k = 0; k < 2; k++)
        for (size_t i = 0; i < n * sizeof(double); i++)
            h = (h ^ p[k][i]) * 1099511628211ull;
    return h;
}

static long peak_rss_kb(void)
{
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    return ru.ru_maxrss;
}

/* b_i = -sum_(j intact) (T*_i + T*_j) / (3 a rho) r_ij (docs/model.md §3a), T* = 2 (lambda + mu) e(r). */
static void load(const lattice_t *lat, const material_props *mp, double rho, int study,
                 double *bx, double *by)
{
    const double eps0 = 0.002, m = 5, R = 0.84 * lat->size;
    double *T = malloc(lat->n * sizeof *T);
    for (size_t i = 0; i < lat->n; i++) {
        double r = hypot(lat->x[i], lat->y[i]);
        double e = study && r <= R ? eps0 * (1.0 - pow(1.0 - r / R, m)) : eps0;
        T[i] = 2.0 * (mp->lambda + mp->mu) * e;
    }
    for (size_t i = 0; i < lat->n; i++) {
        double fx = 0, fy = 0;
        for (int d = 0; d < 6; d++) {
            if (!(lat->mask[i] >> d & 1))
                continue;
            size_t j = (size_t)((long)i + lat->row_off[lat->row_of[i]][d]);
            double p = (T[i] + T[j]) / (3.0 * lat->a * rho);
            fx -= p * lattice_dir_x[d], fy -= p * lattice_dir_y[d];
        }
        bx[i] = fx, by[i] = fy;
    }
    free(T);
}

int main(int argc, char **argv)
{
    solver_kind kinds[3];
    int nk = 0, threads = 0;
    double tol = 1e-10;
    for (int k = 1; k < argc; k++) {
        if (!strcmp(argv[k], "--threads") && k + 1 < argc)
            threads = atoi(argv[++k]);
        else if (!strcmp(argv[k], "--tol") && k + 1 < argc)
            tol = atof(argv[++k]);
        else if (!strcmp(argv[k], "pcg-mg") && nk < 3)
            kinds[nk++] = SOLVER_PCG_MG;
        else if (!strcmp(argv[k], "pcg-jacobi") && nk < 3)
            kinds[nk++] = SOLVER_PCG_JACOBI;
        else if (!strcmp(argv[k], "cg") && nk < 3)
            kinds[nk++] = SOLVER_CG;
        else {
            fprintf(stderr, "usage: bench_solve [pcg-mg|pcg-jacobi|cg ...] [--threads N] [--tol T]\n");
            return 2;
        }
    }
    if (nk == 0)
        kinds[nk++] = SOLVER_PCG_MG;

    scene_t s;
    memset(&s, 0, sizeof s);
    s.plate.shape = PLATE_SQUARE;
    s.plate.size = 0.06;
    s.lattice.a = 1e-4;
    s.material = material_glass();
    lattice_t lat;
    material_props mp;
    err_t e = {0};
    if (lattice_create(&lat, &s, &e) || material_derive(&s.material, &mp, &e)) {
        fprintf(stderr, "bench_solve: %s\n", e.msg);
        return 1;
    }
    double kn, kt;
    material_bond_stiffness(&mp, s.lattice.a, &kn, &kt);
    size_t n = lat.n;
    printf("plate 60 mm square, a = 0.1 mm: %zu nodes (%d rows), tol %.0e, peak RSS after set-up %.1f MB\n",
           n, lat.nrows, tol, peak_rss_kb() / 1024.0);
    double *bx = malloc(n * sizeof *bx), *by = malloc(n * sizeof *by);
    double *ux = malloc(n * sizeof *ux), *uy = malloc(n * sizeof *uy);
    int status = 0;
    for (int study = 0; study < 2; study++) {
        load(&lat, &mp, s.material.rho, study, bx, by);
        for (int k = 0; k < nk; k++) {
            memset(ux, 0, n * sizeof *ux);
            memset(uy, 0, n * sizeof *uy);
            solve_opts o = {.kind = kinds[k], .tol = tol, .threads_hint = threads};
            solve_stats st;
            err_code rc = solve_static(&lat, kn, kt, bx, by, ux, uy, &o, &st, &e);
            printf("%-8s %-10s %s  iterations %5d  residual %.3e  seconds %7.3f (set-up %.3f)  "
                   "levels %d  solver heap %.1f MB  peak RSS %.1f MB  digest %016llx\n",
                   study ? "study" : "uniform", st.method, rc ? "FAILED" : "ok", st.iterations,
                   st.relative_residual, st.seconds, st.setup_seconds, st.levels,
                   (double)st.bytes / 1048576.0, peak_rss_kb() / 1024.0, digest(ux, uy, n));
            if (rc) {
                printf("  %s\n", e.msg);
                status = 1;
            }
            fflush(stdout);
        }
    }
    free(bx), free(by), free(ux), free(uy);
    lattice_destroy(&lat);
    return status;
}
