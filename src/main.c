/* main.c: the rupert command line; the one place that wires engine, renderer and plots. */
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli/cli.h"
#include "cli/outdir.h"
#include "par.h"
#include "plot.h"

static const char help[] =
    "rupert: how residually stressed (chemically toughened) glass shatters, on a triangular\n"
    "bond network of the plate's tensile mid-plane.\n"
    "\n"
    "usage: rupert COMMAND [options]     (rupert COMMAND --help for each)\n"
    "\n"
    "commands:\n"
    "  run SCENE       static stage (residual stress) and impact; writes outputs/<name>/\n"
    "  check SCENE     validate a scene, print it resolved with derived quantities\n"
    "  analyze RUN...  fragments, crack chains, crack speeds, N_c(r), figure panels\n"
    "  render RUN      frames, movie and figure panels again from a run's snapshots\n"
    "  bench WHAT      time the static solve (static), the time step (step), the\n"
    "                  renderer (render); dynamic fracture in a strip (strip), the\n"
    "                  Griffith table (griffith)\n"
    "  sweep SCENE     run a scene over a grid of values; accuracy and cost of each run\n"
    "  paper           the study's six cases: every figure panel, movies, summary table\n"
    "\n"
    "examples:\n"
    "  rupert run scenes/case2.yaml                    the study's case 2, movie and figures\n"
    "  rupert run scenes/case2.yaml --set lattice.a=4e-4 --out outputs/case2-coarse\n"
    "  rupert check scenes/paper/case4.yaml\n"
    "  rupert analyze outputs/case2\n"
    "\n"
    "Scenes are YAML (docs/scenes.md); outputs are HDF5, CSV, PNG/PDF and MP4 (docs/output.md).\n"
    "Exit status: 0 success, 2 bad input (scene or command line), 1 failure at run time.\n";

/* OpenMP threads that wait at a barrier spin for a short while and then sleep, instead of
 * spinning for about 300,000 rounds: on a shared machine a spinning thread holds a core that
 * another job (or the other thread) needs, and the default 2 threads took 28 s where 1 took
 * 16 s (docs/performance.md, Threads on a shared machine).  libgomp reads GOMP_SPINCOUNT
 * when it is loaded, before main, so rupert sets it and runs itself again, once; a value the
 * user set (GOMP_SPINCOUNT or OMP_WAIT_POLICY) is kept. */
static void short_spin(char **argv)
{
    if (getenv("GOMP_SPINCOUNT") || getenv("OMP_WAIT_POLICY"))
        return;
    if (setenv("GOMP_SPINCOUNT", RUPERT_SPINCOUNT, 1) != 0)
        return;
    execv("/proc/self/exe", argv);
    /* no exec (no /proc): run on with libgomp's default spinning */
}

int main(int argc, char **argv)
{
    short_spin(argv);
    par_init(&argc, &argv); /* under mpirun: one of its ranks (docs/scaling.md) */
    /* A closed stdout or stderr (`rupert run ... 2>&1 | head`) fails the writes to it,
     * which nothing depends on; it never ends the run. */
    signal(SIGPIPE, SIG_IGN);
    if (argc < 2 || !strcmp(argv[1], "--help") || !strcmp(argv[1], "-h") || !strcmp(argv[1], "help")) {
        fputs(help, argc < 2 ? stderr : stdout);
        par_finalize();
        return argc < 2 ? 2 : 0;
    }
    if (!strcmp(argv[1], "--version")) {
        puts("rupert " RUPERT_VERSION);
        par_finalize();
        return 0;
    }
    static const struct {
        const char *name;
        int (*fn)(int, char **);
    } cmds[] = {
        {"run", cmd_run}, {"check", cmd_check}, {"analyze", cmd_analyze}, {"render", cmd_render}, {"bench", cmd_bench},
        {"sweep", cmd_sweep},
        {"paper", cmd_paper},
    };
    for (size_t k = 0; k < sizeof cmds / sizeof cmds[0]; k++)
        if (!strcmp(argv[1], cmds[k].name)) {
            int status = cmds[k].fn(argc - 1, argv + 1);
            outdir_track_end(); /* what analyze or render added to run folders, in their manifests */
            plot_shutdown(); /* cairo's and fontconfig's caches: nothing left for leak checkers */
            par_finalize();
            return status;
        }
    fprintf(stderr, "rupert: error: unknown command '%s' (commands: run, check, analyze, render, bench, sweep, paper; see rupert --help)\n",
            argv[1]);
    par_finalize();
    return 2;
}
