/* cli.h: the subcommands of the rupert program and the helpers they share.
 * Implements README.md and docs/architecture.md. */
#ifndef RUPERT_CLI_H
#define RUPERT_CLI_H

/* Rounds an OpenMP thread spins at a barrier before it sleeps (GOMP_SPINCOUNT), set by main
 * unless the environment says otherwise; libgomp's default is 300,000. */
#define RUPERT_SPINCOUNT "10000"

#include <stdbool.h>
#include <stdio.h>

#include "error.h"
#include "render.h"

/* Each returns the process exit status: 0 success, 2 bad input, 1 failure at run time.
 * argv[0] is the subcommand's name. */
int cmd_run(int argc, char **argv);
int cmd_check(int argc, char **argv);
int cmd_analyze(int argc, char **argv);
int cmd_render(int argc, char **argv);
int cmd_bench(int argc, char **argv);
/* `rupert bench strip`: the dynamic-fracture table at width W, length L_over_W W and spacing a (bench_strip.c). */
int bench_strip(double W, double L_over_W, double a);
int cmd_sweep(int argc, char **argv);
int cmd_paper(int argc, char **argv);

/* Options of `rupert analyze` that a finished `rupert run` also uses. */
typedef struct cli_analyze_opts {
    double at;          /* normalised time of the state to analyse; < 0: the last one */
    bool have_chain;    /* --chain X,Y given */
    double chain_x, chain_y; /* m from the plate centre */
    bool have_window;   /* --window X0,Y0,X1,Y1 given */
    double window[4];   /* m */
    bool plots;         /* draw the figure panels (else CSV, HDF5 and summary only) */
    bool quiet;
} cli_analyze_opts;
/* The defaults: the last state, plots on, no chain or window. */
cli_analyze_opts cli_analyze_defaults(void);

/* Analyses one run folder (RUN_DIR/run.h5 or RUN_DIR/static.h5): writes RUN_DIR/analysis/
 * and the "analysis" section of RUN_DIR/summary.json. */
err_code cli_analyze_dir(const char *run_dir, const cli_analyze_opts *o, err_t *e);

/* Draws the still figure panels of a run folder: fig1_residual_stress.png (static.h5) and
 * fig5_evolution.png (the strip of snapshots at the scene's listed times, run.h5). */
err_code cli_render_panels(const char *run_dir, const char *gl, err_t *e);

/* Prints an error the way every command does: "rupert: file:line: key: message" and a hint. */
void cli_print_error(const err_t *e);
/* A command-line error (ERR_CLI) printed as cli_print_error prints every error; the caller
 * then exits 2. */
void cli_usage(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
/* How this process runs, for the log and the progress line: "2 ranks x 1 thread". */
const char *cli_ranks_threads(void);

/* Parses "x,y,..." into n doubles; false on a malformed list. */
bool cli_parse_list(const char *s, double *v, int n);
/* Starts a getopt_long loop over a subcommand's argv: from its first option, with no
 * messages of getopt's own (cli_option_error gives them). */
void cli_getopt_begin(void);
/* --set KEY=VALUE: appended to sets (n of at most max), else ERR_CLI. */
err_code cli_add_set(const char **sets, int *n, int max, const char *arg, err_t *e);
/* --threads N: a whole number from 1 to 1024, else ERR_CLI. */
err_code cli_parse_threads(const char *arg, int *threads, err_t *e);
/* ERR_CLI for the option getopt_long just refused (unknown, or missing its value), naming
 * it and `rupert CMD --help`. */
err_code cli_option_error(int argc, char **argv, const char *cmd, err_t *e);

#endif
