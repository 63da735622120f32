/* cmd_paper.c: `rupert paper`: its options, then the study's workflow (study/paper.h). */
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "report.h"
#include "paper.h"

static const char help[] =
    "usage: rupert paper [options]\n"
    "\n"
    "Makes the study's simulation figures (docs/model.md §11) end to end: runs the six cases of\n"
    "scenes/paper/ that the panels need (as `rupert run` does, into DIR/case1 .. DIR/case6),\n"
    "reusing a finished run whose resolved scene is identical and the cached static\n"
    "solutions in DIR/.cache, then writes every panel as PNG and PDF with a CSV beside it,\n"
    "case 2's movie, a bond-level movie of one branching window, DIR/summary.md and\n"
    "DIR/summary.csv (one row per case), and DIR/timing.csv (what ran, what was reused).\n"
    "\n"
    "options:\n"
    "  --out DIR          output folder (default outputs/paper-<crack-face reading>, e.g.\n"
    "                     outputs/paper-study, or outputs/paper-free with\n"
    "                     --set fracture.crack_faces=free)\n"
    "  --only LIST        comma-separated items: fig1 .. fig9, movie, bonds, summary\n"
    "                     (default: all); only the cases they need are run\n"
    "  --set KEY=VALUE    override a value of every case (repeatable), e.g.\n"
    "                     --set lattice.a=2e-4 for a fast coarse set\n"
    "  --force            run every needed case again, replacing earlier runs\n"
    "  --threads N        OpenMP threads of each run (results are identical for any N)\n"
    "  --scenes DIR       the case files (default scenes/paper, else the source tree's)\n"
    "  --gl osmesa|egl    OpenGL backend of the bond-level movie (default: the scene's)\n"
    "  --quiet            no progress lines\n"
    "\n"
    "A case folder that holds a run of a different scene is not replaced without --force;\n"
    "give --out DIR to keep both.  Each run's log is DIR/logs/caseK.log.\n"
    "Exit status: 0 done, 2 bad input, 1 a run or a panel failed.\n";

static err_code parse_items(const char *arg, unsigned *items, err_t *e)
{
    char list[512];
    snprintf(list, sizeof list, "%s", arg);
    *items = 0;
    for (char *t = strtok(list, ","); t; t = strtok(NULL, ",")) {
        int q = paper_item_index(t);
        if (q < 0)
            return err_set(e, ERR_CLI, "--only: unknown item '%s' (items: fig1 .. fig9, movie, bonds, summary)", t);
        *items |= 1u << q;
    }
    return *items ? ERR_OK : err_set(e, ERR_CLI, "--only: no item given");
}

int cmd_paper(int argc, char **argv)
{
    static const struct option opts[] = {
        {"help", no_argument, NULL, 'h'},      {"out", required_argument, NULL, 'o'},
        {"only", required_argument, NULL, 'O'}, {"set", required_argument, NULL, 's'},
        {"force", no_argument, NULL, 'f'},     {"threads", required_argument, NULL, 't'},
        {"scenes", required_argument, NULL, 'S'}, {"gl", required_argument, NULL, 'g'},
        {"quiet", no_argument, NULL, 'q'},     {NULL, 0, NULL, 0},
    };
    static paper_opts o;
    paper_defaults(&o);
    err_t e = {0};
    err_code rc = ERR_OK;
    int c;
    cli_getopt_begin();
    while (!rc && (c = getopt_long(argc, argv, ":hq", opts, NULL)) != -1) {
        switch (c) {
        case 'h': fputs(help, stdout); return 0;
        case 'o': o.out = optarg; break;
        case 'O': rc = parse_items(optarg, &o.items, &e); break;
        case 's': rc = cli_add_set(o.sets, &o.nsets, PAPER_MAX_SETS, optarg, &e); break;
        case 'f': o.force = true; break;
        case 't': rc = cli_parse_threads(optarg, &o.threads, &e); break;
        case 'S': o.scenes = optarg; break;
        case 'g': o.gl = optarg; break;
        case 'q': report_quiet(true); break;
        default: rc = cli_option_error(argc, argv, "paper", &e); break;
        }
    }
    if (!rc && optind < argc)
        rc = err_set(&e, ERR_CLI, "rupert paper takes no arguments ('%s'); see rupert paper --help", argv[optind]);
    if (!rc)
        rc = paper_make(&o, &e);
    if (rc)
        cli_print_error(&e);
    return err_exit_status(rc);
}
