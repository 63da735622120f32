/* cmd_sweep.c: `rupert sweep`: its options, then the sweep (study/sweep.h). */
#include <getopt.h>
#include <stdio.h>
#include <string.h>

#include "cli.h"
#include "sweep.h"

static const char sweep_help[] =
    "usage: rupert sweep SCENE --vary KEY=V1,V2,... [--vary ...] [options]\n"
    "\n"
    "Runs SCENE once for every combination of the --vary values (the first --vary is the\n"
    "outer loop), each run a `rupert run` child process in its own folder DIR/<values>/, and\n"
    "measures each run's wall time, peak memory and the metrics asked for.  Runs share the\n"
    "static-solution cache DIR/.cache.  A run that fails is a row with its exit status and\n"
    "error; the sweep goes on.  Ctrl-C stops the sweep after the run it interrupts (exit status\n"
    "1).  Writes DIR/sweep.csv (one row per run) and DIR/plots/: each\n"
    "metric against wall time (log-log, points labelled by their values) and against each\n"
    "varied key.\n"
    "\n"
    "options:\n"
    "  --vary KEY=V1,V2,...  a scene key and its values (repeatable, at most 4 keys)\n"
    "  --metric NAME,...     metrics or groups to measure (default: see below)\n"
    "  --set KEY=VALUE       scene override for every run (repeatable)\n"
    "  --out DIR             sweep folder (default outputs/sweep-<scene name>/)\n"
    "  --threads N           OpenMP threads of each run\n"
    "  --stage static        stop every run after the static stage\n"
    "  --no-cache            do not use the static-solution cache (every run solves)\n"
    "  --force               replace an earlier sweep in DIR\n"
    "  --quiet               no progress lines\n"
    "\n"
    "metrics (groups in capitals; a run computes only what is asked):\n"
    "  STATIC   centre_err, ring_err, rim_err, rms_err: residual stress against the\n"
    "           closed-form disk solution of docs/model.md §3b (disk scenes; relative to\n"
    "           |sigma(0)|); sigma_e_max_MPa; bond_strain_max\n"
    "  SOLVER   iterations, residual (final relative residual), solver_s\n"
    "  WAVES    cP_over_cl, cS_over_cs: P and S front speeds fitted to the velocity\n"
    "           snapshots (added at 2tc_r/L = 0.05 ... 0.45) against c_l and c_s\n"
    "  FRACTURE eps_b (the threshold at the run's spacing, as given or from fracture.G_c\n"
    "           or K_Ic), fragments, A_mean_mm2, b_per_mm2, Nc_0.25, Nc_0.45, Nc_0.75 (N_c\n"
    "           at 2r/L), t_last_break, broken_bonds, broken_per_mm2 (over the plate's area\n"
    "           less the hole), crack_mm_per_mm2 (a/2 of crack per broken bond, over the\n"
    "           same area), primary_cracks, branches, v_over_cr_median\n"
    "  CRACKS   crack_c6, crack_r6, crack_c4: six-fold moments of the directions of broken\n"
    "           bonds within 5 mm of the impact point relative to the lattice, and the\n"
    "           four-fold one relative to the plate; DIR/crack_angles.csv has histograms\n"
    "  ENERGY   budget_residual (largest |energy-budget residual| / U0)\n"
    "  ALL      every group\n"
    "Default: STATIC,SOLVER with --stage static, else STATIC,SOLVER,FRACTURE,ENERGY.\n"
    "When lattice.a, dynamics.dt_factor, static.tol or static.max_iter is varied, every\n"
    "metric but the error and wave ones also gets a column rel_NAME: its relative difference\n"
    "from the finest run (smallest a, dt_factor, tol; largest max_iter) with the same other\n"
    "values.  Every row also has wall_s, peak_MB, static_s, dynamic_s, static_cached, nodes.\n"
    "\n"
    "examples:\n"
    "  rupert sweep scenes/paper/case2.yaml --vary lattice.a=4e-4,2e-4,1e-4\n"
    "  rupert sweep scenes/paper/case2.yaml --vary dynamics.dt_factor=0.1,0.2,0.3,0.45 \\\n"
    "      --set lattice.a=2e-4 --metric FRACTURE,WAVES,ENERGY\n"
    "  rupert sweep scenes/verify/disk-quadratic.yaml --stage static \\\n"
    "      --vary static.solver=pcg-mg,pcg-jacobi,cg --vary static.tol=1e-4,1e-8,1e-12\n"
    "  rupert sweep scenes/paper/case2.yaml --set lattice.a=2e-4 --set fracture.eps_b_scatter=0.01 \\\n"
    "      --vary lattice.angle=0,15,30 --vary fracture.seed=1,2,3,4,5 --metric FRACTURE,CRACKS\n"
    "\n"
    "Exit status: 0 when the sweep finished (whatever its runs did), 2 bad input, 1 when it\n"
    "could not write its outputs.\n";

int cmd_sweep(int argc, char **argv)
{
    static const struct option opts[] = {
        {"help", no_argument, NULL, 'h'},        {"vary", required_argument, NULL, 'v'},
        {"metric", required_argument, NULL, 'm'}, {"set", required_argument, NULL, 's'},
        {"out", required_argument, NULL, 'o'},   {"threads", required_argument, NULL, 't'},
        {"stage", required_argument, NULL, 'S'}, {"force", no_argument, NULL, 'f'},
        {"no-cache", no_argument, NULL, 'n'},    {"quiet", no_argument, NULL, 'q'},
        {NULL, 0, NULL, 0},
    };
    static sweep_opts o;
    sweep_defaults(&o);
    err_t e = {0};
    err_code rc = ERR_OK;
    int c;
    cli_getopt_begin();
    while (!rc && (c = getopt_long(argc, argv, ":hq", opts, NULL)) != -1) {
        switch (c) {
        case 'h': fputs(sweep_help, stdout); return 0;
        case 'v':
            if (o.nvary == SWEEP_MAX_VARY)
                rc = err_set(&e, ERR_CLI, "at most %d --vary options", SWEEP_MAX_VARY);
            else
                o.vary[o.nvary++] = optarg;
            break;
        case 'm': o.metrics = optarg; break;
        case 's': rc = cli_add_set(o.sets, &o.nsets, SWEEP_MAX_SETS, optarg, &e); break;
        case 'o': o.out = optarg; break;
        case 't': rc = cli_parse_threads(optarg, &o.threads, &e); break;
        case 'S':
            if (strcmp(optarg, "static"))
                rc = err_set(&e, ERR_CLI, "--stage takes 'static' (got '%s')", optarg);
            o.static_only = true;
            break;
        case 'f': o.force = true; break;
        case 'n': o.no_cache = true; break;
        case 'q': o.quiet = true; break;
        default: rc = cli_option_error(argc, argv, "sweep", &e); break;
        }
    }
    if (!rc && optind < argc)
        o.scene = argv[optind++];
    if (!rc && optind < argc)
        rc = err_set(&e, ERR_CLI, "one scene at a time (extra '%s')", argv[optind]);
    if (!rc)
        rc = sweep_run(&o, &e);
    if (rc)
        cli_print_error(&e);
    return err_exit_status(rc);
}
