/* bench_step.c: the dynamic step of a scene (default case 2) with 1 and 2 threads, medians;
 * with a fifth argument, a run.h5 of the scene's physics, from its last restart point (the
 * cracked plate) instead of from the strike. */
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "clock.h"
#include "lattice.h"
#include "prestress.h"
#include "restart.h"
#include "scene.h"
#include "step.h"

/* CPU time of the process: on a shared machine wall time also counts other jobs. */
static double cpu(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int cmp_d(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int main(int argc, char **argv)
{
    const char *path = argc > 1 ? argv[1] : RUPERT_SOURCE_DIR "/scenes/paper/case2.yaml";
    int steps = argc > 2 ? atoi(argv[2]) : 200, repeat = argc > 3 ? atoi(argv[3]) : 3;
    int tmax = argc > 4 ? atoi(argv[4]) : 2;
    const char *rh5 = argc > 5 ? argv[5] : NULL;
    int64_t rstep = 0;
    scene_t s;
    err_t e = {0};
    material_props mp;
    lattice_t lat;
    prestress_t ps;
    if (scene_load(&s, path, NULL, 0, &e) || material_derive(&s.material, &mp, &e) ||
        lattice_create(&lat, &s, &e) || prestress_solve(&s, &lat, &mp, NULL, NULL, &ps, &e) ||
        (rh5 && restart_last(rh5, &rstep, &e))) {
        fprintf(stderr, "bench_step: %s\n", e.msg);
        return 1;
    }
    for (int th = 1; th <= tmax; th++) {
        omp_set_num_threads(th);
        double v[32], c[32];
        int nrep = repeat > 32 ? 32 : repeat;
        for (int k = 0; k < nrep; k++) {
            lattice_t l2;
            step_state st;
            series_rec rec;
            size_t nb;
            lattice_create(&l2, &s, &e);
            if (step_init(&st, &l2, &s, &mp, ps.T, ps.e, ps.ux, ps.uy, &e) ||
                (rh5 && step_load(&st, rh5, rstep, &e))) {
                fprintf(stderr, "bench_step: %s\n", e.msg);
                return 1;
            }
            for (int q = 0; q < 5; q++)
                step_advance(&st, false, &rec, &nb, &e);
            double t0 = clock_seconds(), c0 = cpu();
            for (int q = 0; q < steps; q++)
                step_advance(&st, q % 10 == 0, &rec, &nb, &e);
            v[k] = (double)steps * (double)l2.n / (clock_seconds() - t0);
            c[k] = (double)steps * (double)l2.n * th / (cpu() - c0);
            step_free(&st);
            lattice_destroy(&l2);
        }
        qsort(v, (size_t)nrep, sizeof *v, cmp_d);
        qsort(c, (size_t)nrep, sizeof *c, cmp_d);
        printf("%d thread(s): median %.1f M node-steps/s (min %.1f, max %.1f) over %d runs of %d steps, %zu nodes\n",
               th, v[nrep / 2] * 1e-6, v[0] * 1e-6, v[nrep - 1] * 1e-6, nrep, steps, lat.n);
        printf("            CPU-time rate %.1f M node-steps/s (threads x node-steps / CPU seconds)\n", c[nrep / 2] * 1e-6);
    }
    prestress_free(&ps);
    lattice_destroy(&lat);
    return 0;
}
