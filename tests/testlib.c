/* testlib.c: named checks with their numbers printed, and the pass/fail count. */
#define _XOPEN_SOURCE 700 /* nftw */
#include "testlib.h"

#include <errno.h>
#include <ftw.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/wait.h>
#include <unistd.h>

static int checks, failures;

bool t_check(bool ok, const char *property, const char *fmt, ...)
{
    checks++;
    failures += !ok;
    printf("%s  %s", ok ? "ok  " : "FAIL", property);
    if (fmt && fmt[0]) {
        va_list ap;
        va_start(ap, fmt);
        printf(": ");
        vprintf(fmt, ap);
        va_end(ap);
    }
    printf("\n");
    fflush(stdout);
    return ok;
}

bool t_close(double got, double want, double tol, const char *property)
{
    double err = fabs(got - want);
    return t_check(err <= tol, property, "got %.10g, want %.10g, |error| %.3g <= %.3g", got, want,
                   err, tol);
}

bool t_rel(double got, double want, double rtol, const char *property)
{
    double err = fabs(got - want) / fabs(want);
    return t_check(err <= rtol, property, "got %.10g, want %.10g, relative error %.3g <= %.3g", got,
                   want, err, rtol);
}

static char tmpdirs[64][256];
static int ntmp;

const char *t_tmpdir(const char *tag)
{
    char *d = tmpdirs[ntmp % 64];
    snprintf(d, sizeof tmpdirs[0], "/tmp/rupert-%s-XXXXXX", tag);
    if (!mkdtemp(d)) {
        t_check(false, "a temporary folder is made", "%s: %s", d, strerror(errno));
        return NULL;
    }
    ntmp++;
    return d;
}

static int rm_entry(const char *path, const struct stat *st, int flag, struct FTW *ftw)
{
    return remove(path);
}

int t_done(void)
{
    if (!getenv("RUPERT_KEEP_TMP"))
        for (int k = 0; k < ntmp && k < 64; k++)
            if (access(tmpdirs[k], F_OK) == 0 && nftw(tmpdirs[k], rm_entry, 16, FTW_DEPTH | FTW_PHYS) != 0)
                t_check(false, "a temporary folder is removed", "%s: %s", tmpdirs[k], strerror(errno));
    if (checks == 0)
        printf("FAIL  the program checked something: no check ran\n");
    printf("%d checks, %d failed\n", checks, failures);
    return failures || checks == 0 ? 1 : 0;
}

int t_main(int argc, char **argv, const t_case *cases, int n)
{
    const char *w = argc > 1 ? argv[1] : "all";
    bool all = !strcmp(w, "all"), found = all;
    for (int k = 0; k < n; k++)
        if (all || !strcmp(w, cases[k].name)) {
            cases[k].run();
            found = true;
        }
    if (!found)
        t_check(false, "the part asked for exists", "no part '%s' in this program", w);
    return t_done();
}

bool t_have_tool(const char *what, const char *probe, const char *skipped)
{
    char cmd[1024];
    snprintf(cmd, sizeof cmd, "%s >/dev/null 2>&1", probe);
    if (system(cmd) == 0)
        return true;
    const char *ci = getenv("CI");
    if (ci && !strcmp(ci, "true"))
        t_check(false, "every tool the tests use is installed in CI", "%s is missing (`%s` failed): %s cannot run",
                what, probe, skipped);
    else
        printf("skip  %s: %s is missing (`%s` failed); CI=true makes this a failure\n", skipped, what, probe);
    return false;
}

const char *t_src(const char *rel)
{
    static char buf[8][1024];
    static int k;
    k = (k + 1) % 8;
    snprintf(buf[k], sizeof buf[k], "%s/%s", RUPERT_SOURCE_DIR, rel);
    return buf[k];
}

void t_read_src(const char *rel, char *buf, size_t cap)
{
    size_t n = strlen(buf);
    FILE *f = fopen(t_src(rel), "rb");
    if (f) {
        n += fread(buf + n, 1, cap - 1 - n, f);
        fclose(f);
    }
    buf[n] = '\0';
}

int t_sh(const char *fmt, ...)
{
    char cmd[4096];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(cmd, sizeof cmd, fmt, ap);
    va_end(ap);
    printf("$ %s\n", cmd);
    fflush(stdout);
    int st = system(cmd);
    return WIFEXITED(st) ? WEXITSTATUS(st) : 128;
}

static uint64_t rand_state;

void t_seed(uint64_t s) { rand_state = s; }

uint64_t t_rand_u64(void)
{
    uint64_t z = (rand_state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

double t_rand_uniform(void) { return ((double)(t_rand_u64() >> 11) + 0.5) / 9007199254740992.0; }

void t_resident(const void *a, const void *b, size_t *res, size_t *all)
{
    size_t pg = (size_t)sysconf(_SC_PAGESIZE);
    uintptr_t p0 = ((uintptr_t)a + pg - 1) / pg * pg, p1 = (uintptr_t)b / pg * pg;
    *res = *all = 0;
    if (p1 <= p0)
        return;
    size_t np = (p1 - p0) / pg;
    unsigned char *v = malloc(np);
    if (!v || mincore((void *)p0, p1 - p0, v) != 0) {
        free(v);
        *all = np, *res = np;
        return;
    }
    for (size_t k = 0; k < np; k++)
        *res += v[k] & 1;
    *all = np;
    free(v);
}
