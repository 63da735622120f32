/* common.c: what every subcommand shares: its error lines and its options' parsers. */
#include <errno.h>
#include <getopt.h>
#include <omp.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "cli.h"
#include "par.h"
#include "report.h"

const char *cli_ranks_threads(void)
{
    static char buf[64];
    int r = par_size(), t = omp_get_max_threads();
    snprintf(buf, sizeof buf, "%d rank%s x %d thread%s", r, r == 1 ? "" : "s", t, t == 1 ? "" : "s");
    return buf;
}

static const char *hint(err_code c)
{
    switch (c) {
    case ERR_OUTPUT_EXISTS: return "give --force to replace it, or --out DIR for another folder";
    case ERR_OUTPUT_FOREIGN: return "give --out DIR for another folder";
    case ERR_OUTPUT_BUSY: return "wait for that run to end, or give --out DIR for another folder";
    case ERR_EPS_B_TOO_LOW:
        return "raise the threshold (fracture.eps_b, G_c or K_Ic), lower prestress.eps0, or, for G_c and K_Ic, "
               "use a finer lattice.a";
    case ERR_DT_UNSTABLE: return "lower dynamics.dt_factor";
    case ERR_SCENE_UNSTABLE_NETWORK: return "the triangular network needs nu <= 1/4 (plane strain) or 1/3 (plane stress)";
    case ERR_SCENE_TOO_LARGE: return "use a coarser lattice.a";
    case ERR_CLI: return "see rupert --help";
    case ERR_SOLVE: return "raise static.max_iter or loosen static.tol";
    default: return NULL;
    }
}

void cli_print_error(const err_t *e)
{
    /* Bad input (exit status 2) is found alike by every rank of an MPI run, so rank 0
     * alone says it; an error at run time may be one rank's, which names itself. */
    bool bad_input = err_exit_status(e->code) == 2;
    if (par_size() > 1 && bad_input && !par_root())
        return;
    report_clear();
    char buf[2048];
    err_format(e, buf, sizeof buf);
    if (par_size() > 1 && !bad_input)
        fprintf(stderr, "rupert: rank %d: error [%s]: %s\n", par_rank(), err_name(e->code), buf);
    else
        fprintf(stderr, "rupert: error [%s]: %s\n", err_name(e->code), buf);
    const char *h = hint(e->code);
    if (h)
        fprintf(stderr, "rupert: hint: %s\n", h);
}

void cli_usage(const char *fmt, ...)
{
    err_t e = {.code = ERR_CLI};
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(e.msg, sizeof e.msg, fmt, ap);
    va_end(ap);
    cli_print_error(&e);
}

bool cli_parse_list(const char *s, double *v, int n)
{
    const char *p = s;
    for (int k = 0; k < n; k++) {
        char *end;
        errno = 0;
        v[k] = strtod(p, &end);
        if (end == p || errno)
            return false;
        p = end;
        if (k < n - 1) {
            if (*p != ',')
                return false;
            p++;
        }
    }
    return *p == '\0';
}

void cli_getopt_begin(void)
{
    optind = 0;
    opterr = 0;
}

err_code cli_add_set(const char **sets, int *n, int max, const char *arg, err_t *e)
{
    if (*n >= max)
        return err_set(e, ERR_CLI, "at most %d --set options", max);
    sets[(*n)++] = arg;
    return ERR_OK;
}

err_code cli_parse_threads(const char *arg, int *threads, err_t *e)
{
    char *end;
    errno = 0;
    long t = strtol(arg, &end, 10);
    if (end == arg || *end || errno || t < 1 || t > 1024)
        return err_set(e, ERR_CLI, "--threads wants a whole number from 1 to 1024, got '%s'", arg);
    *threads = (int)t;
    return ERR_OK;
}

err_code cli_option_error(int argc, char **argv, const char *cmd, err_t *e)
{
    const char *what = optind > 0 && optind <= argc ? argv[optind - 1] : "?";
    return err_set(e, ERR_CLI, "unknown or incomplete option '%s' (see rupert %s --help)", what, cmd);
}
