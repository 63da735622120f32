/* common.c: what every subcommand shares: errors, logging, lists, folders, progress. */
#include <errno.h>
#include <getopt.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "cli.h"
#include "progress.h"

bool cli_quiet;

err_code cli_render_code(render_status st)
{
    switch (st) { /* no default: a new status does not compile until it is mapped */
    case RENDER_OK: return ERR_OK;
    case RENDER_NOMEM: return ERR_NOMEM;
    case RENDER_BACKEND:
    case RENDER_GL:
    case RENDER_SHADER: return ERR_GL;
    case RENDER_FONT:
    case RENDER_IO:
    case RENDER_PNG: return ERR_IO;
    case RENDER_VIDEO: return ERR_VIDEO;
    case RENDER_ARG:
    case RENDER_THREAD:
    case RENDER_STATUS_COUNT: return ERR_INTERNAL;
    }
    return ERR_INTERNAL;
}

err_code cli_render_err(err_t *e, const render_error *re, const char *what)
{
    err_code c = cli_render_code(re->code);
    return err_set(e, c == ERR_OK ? ERR_INTERNAL : c, "%s%s%s", what ? what : "", what ? ": " : "", re->msg);
}

void cli_log(const char *fmt, ...)
{
    if (cli_quiet)
        return;
    progress_clear();
    va_list ap;
    va_start(ap, fmt);
    fputs("rupert: ", stderr);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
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
    progress_clear();
    char buf[2048];
    err_format(e, buf, sizeof buf);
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

err_code cli_mkdirs(const char *path, err_t *e)
{
    char tmp[1024];
    snprintf(tmp, sizeof tmp, "%s", path);
    for (char *p = tmp + 1; *p; p++)
        if (*p == '/') {
            *p = '\0';
            if (mkdir(tmp, 0777) != 0 && errno != EEXIST)
                return err_set(e, ERR_IO, "cannot create folder %s: %s", tmp, strerror(errno));
            *p = '/';
        }
    if (mkdir(tmp, 0777) != 0 && errno != EEXIST)
        return err_set(e, ERR_IO, "cannot create folder %s: %s", tmp, strerror(errno));
    return ERR_OK;
}
