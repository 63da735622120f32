/* test_study.c: view/result.c against files written here with known contents, and
 * study/launch.c against children of this very program whose behaviour is known (argv[1] =
 * "run" makes this program the child: what it does is named by argv[2]). */
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "launch.h"
#include "result.h"
#include "snap.h"
#include "testlib.h"

/* --- the child ------------------------------------------------------------------------ */

static volatile sig_atomic_t got_int;
static void on_int(int sig) { got_int = sig == SIGINT; }

static int child(const char *what)
{
    if (!strcmp(what, "ok")) {
        puts("rupert: all fine");
        return 0;
    }
    if (!strcmp(what, "fail")) {
        fputs("rupert: step 1 of 2\nrupert: error [SCENE_RANGE]: lattice.a: -1 is below 0\nrupert: error [X]: later\n",
              stderr);
        return 2;
    }
    if (!strcmp(what, "silent-fail")) {
        fputs("first line\nthe last words\n", stderr);
        return 1;
    }
    if (!strcmp(what, "memory")) {
        /* 64 MB touched: the peak resident memory the launcher reports is at least that */
        size_t n = 64u << 20;
        char *p = malloc(n);
        if (!p)
            return 3;
        memset(p, 1, n);
        int s = 0;
        for (size_t i = 0; i < n; i += 4096)
            s += p[i];
        free(p);
        return s > 0 ? 0 : 3;
    }
    if (!strcmp(what, "kill")) {
        fflush(NULL);
        raise(SIGKILL);
    }
    if (!strcmp(what, "interrupt")) {
        /* SIGINT to the parent alone: it passes it on, and this child ends as an interrupted
         * run would; status 4 when nothing came */
        signal(SIGINT, on_int);
        kill(getppid(), SIGINT);
        for (int k = 0; k < 200 && !got_int; k++)
            usleep(10000);
        if (!got_int)
            return 4;
        fputs("rupert: error [INTERRUPTED]: interrupted\n", stderr);
        return 1;
    }
    return 99;
}

/* --- result.c ----------------------------------------------------------------------------- */

static void write_file(const char *dir, const char *name, const char *text)
{
    char path[1200];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    FILE *f = fopen(path, "w");
    if (f) {
        fputs(text, f);
        fclose(f);
    }
}

/* The paths result_walk gives, space-separated. */
typedef struct walked {
    char paths[1024];
    size_t len;
} walked;

static void walk_one(void *ctx, const char *path, const char *name)
{
    walked *w = ctx;
    const char *dot = strrchr(path, '.');
    if (strcmp(dot ? dot + 1 : path, name)) /* a name with a dot would not match; none here */
        return;
    int n = snprintf(w->paths + w->len, sizeof w->paths - w->len, "%s ", path);
    if (n > 0 && (size_t)n < sizeof w->paths - w->len)
        w->len += (size_t)n;
}

static void last_name(void *ctx, const char *path, const char *name)
{
    snprintf(ctx, 32, "%s", name);
}

static void summary(void)
{
    const char *dir = t_tmpdir("study-summary");
    if (!dir)
        return;
    write_file(dir, "summary.json",
               "{\"nodes\": 1234, \"static\": {\"seconds\": 1.5e-3, \"from_cache\": true, \"sigma\": null,"
               " \"name\": \"x\"}, \"dynamic\": {\"steps\": 600, \"nested\": {\"deep\": -2.25}},"
               " \"analysis\": {\"fragments\": 17, \"plots\": false}}\n");
    result_t r;
    err_t e = {0};
    err_code rc = result_open(&r, dir, &e);
    t_check(rc == ERR_OK, "a summary.json opens", "code %s: %s", err_name(rc), e.msg);
    t_check(result_num(&r, "nodes") == 1234 && result_num(&r, "static.seconds") == 1.5e-3 &&
                result_num(&r, "dynamic.steps") == 600 && result_num(&r, "dynamic.nested.deep") == -2.25 &&
                result_num(&r, "analysis.fragments") == 17,
            "numbers at top level and nested paths read exactly", "nodes %g", result_num(&r, "nodes"));
    t_check(isnan(result_num(&r, "static.sigma")) && isnan(result_num(&r, "static.name")) &&
                isnan(result_num(&r, "static.missing")) && isnan(result_num(&r, "nodes.x")) &&
                isnan(result_num(&r, "static")) && isnan(result_num(&r, "static.from_cache")),
            "null, a string, a missing member, a path through a number and an object are NaN", " ");
    t_check(result_bool(&r, "static.from_cache") == 1 && result_bool(&r, "analysis.plots") == 0 &&
                result_bool(&r, "nodes") == -1 && result_bool(&r, "static.nope") == -1,
            "booleans read as 1 and 0; a number or a missing member is -1", " ");
    const char *name = result_str(&r, "static.name");
    t_check(name && !strcmp(name, "x") && !result_str(&r, "nodes") && !result_str(&r, "static.sigma") &&
                !result_str(&r, "static.none"),
            "a string reads as itself; a number, null or a missing member is no string", "%s", name ? name : "-");
    t_check(result_has(&r, "static.sigma") && result_has(&r, "dynamic.nested") && !result_has(&r, "static.none") &&
                !result_has(&r, "nodes.x") && !result_has(&r, ""),
            "a member is there whatever its value, null included; a path through a number is not", " ");
    walked w = {0};
    result_walk(&r, walk_one, &w);
    t_check(!strcmp(w.paths, "nodes static static.seconds static.from_cache static.sigma static.name dynamic "
                             "dynamic.steps dynamic.nested dynamic.nested.deep analysis analysis.fragments "
                             "analysis.plots "),
            "the walk gives every member's path, depth first in the file's order", "%s", w.paths);
    result_close(&r);
    /* a member's name with a dot in it (analysis.Nc's radii) comes whole */
    write_file(dir, "summary.json", "{\"Nc\": {\"0.25\": 3}}");
    char last[32] = "";
    rc = result_open(&r, dir, &e);
    result_walk(&r, last_name, last);
    t_check(rc == ERR_OK && !strcmp(last, "0.25"), "the walk names a member whose name holds a dot whole", "'%s'",
            last);
    /* the same key text inside a string is no member */
    write_file(dir, "summary.json", "{\"note\": \"\\\"from_cache\\\": true\", \"static\": {\"from_cache\": false}}");
    result_close(&r);
    rc = result_open(&r, dir, &e);
    t_check(rc == ERR_OK && result_bool(&r, "static.from_cache") == 0,
            "a member's text quoted inside a string is not the member", "got %d", result_bool(&r, "static.from_cache"));
    result_close(&r);

    write_file(dir, "summary.json", "{\"a\": 1,\n \"b\": }\n");
    rc = result_open(&r, dir, &e);
    t_check(rc == ERR_IO && strstr(e.msg, "summary.json:2") && isnan(result_num(&r, "a")) &&
                result_bool(&r, "a") == -1,
            "malformed JSON is ERR_IO naming the file and line; lookups then give NaN", "%s", e.msg);
    write_file(dir, "summary.json", "[1, 2]");
    rc = result_open(&r, dir, &e);
    t_check(rc == ERR_IO && isnan(result_num(&r, "0")), "a document that is not an object is ERR_IO", "%s", e.msg);
    const char *empty = t_tmpdir("study-none");
    rc = result_open(&r, empty ? empty : "/nonexistent", &e);
    t_check(rc == ERR_IO && strstr(e.msg, "summary.json"), "a folder without summary.json is ERR_IO", "%s", e.msg);
    result_close(&r);
}

static void nc_table(void)
{
    const char *dir = t_tmpdir("study-nc");
    if (!dir)
        return;
    t_check(isnan(result_nc_at(dir, 0.25)), "a run without analysis.h5 has no N_c", " ");
    char sub[1200], h5[1300];
    snprintf(sub, sizeof sub, "%s/analysis", dir);
    snprintf(h5, sizeof h5, "%s/analysis.h5", sub);
    err_t e = {0};
    if (mkdir(sub, 0777) != 0)
        t_check(false, "the analysis folder can be made", "%s", sub);
    snap_file *f = NULL;
    enum { N = 30 };
    double q[N], nc[N];
    for (int k = 0; k < N; k++)
        q[k] = (k + 0.5) / N, nc[k] = 100 - 3 * k;
    err_code rc = snap_create(&f, h5, &e);
    if (!rc)
        rc = snap_write(f, "fig4_Nc/two_r_over_L", SNAP_F64, q, N, false, &e);
    if (!rc)
        rc = snap_write(f, "fig4_Nc/Nc", SNAP_F64, nc, N, false, &e);
    if (f)
        snap_close(f, &e);
    t_check(rc == ERR_OK, "a fig4_Nc table is written", "%s", e.msg);
    /* 0.25 = 7.5/30 is the 8th radius; 0.26 is nearest to it too; 0.75 = 22.5/30; 2.0 the last */
    t_check(result_nc_at(dir, 0.25) == 100 - 3 * 7 && result_nc_at(dir, 0.26) == 100 - 3 * 7 &&
                result_nc_at(dir, 0.75) == 100 - 3 * 22 && result_nc_at(dir, 2.0) == 100 - 3 * 29 &&
                result_nc_at(dir, 0.0) == 100,
            "N_c at the radius nearest the one asked", "0.25: %g, 0.75: %g", result_nc_at(dir, 0.25),
            result_nc_at(dir, 0.75));
}

/* --- launch.c ------------------------------------------------------------------------------- */

static void launcher(void)
{
    const char *dir = t_tmpdir("study-launch");
    if (!dir)
        return;
    char log[1200];
    snprintf(log, sizeof log, "%s/child.log", dir);
    launch_result r;
    err_t e = {0};

    const char *ok[] = {"run", "ok", NULL};
    err_code rc = launch_run(ok, log, &r, &e);
    FILE *f = fopen(log, "r");
    char line[256] = "";
    if (f) {
        if (!fgets(line, sizeof line, f))
            line[0] = '\0';
        fclose(f);
    }
    t_check(rc == ERR_OK && r.exit_status == 0 && !r.killed && !r.interrupted && !r.error[0] && r.code == ERR_OK &&
                r.wall_s > 0 &&
                !strcmp(line, "rupert: all fine\n"),
            "a child that succeeds: status 0, its output in the log", "status %d, log '%s'", r.exit_status, line);

    const char *fail[] = {"run", "fail", NULL};
    rc = launch_run(fail, log, &r, &e);
    t_check(rc == ERR_OK && r.exit_status == 2 && !r.killed && r.code == ERR_SCENE_RANGE &&
                !strcmp(r.error, "error [SCENE_RANGE]: lattice.a: -1 is below 0") &&
                !strcmp(launch_message(&r), "lattice.a: -1 is below 0"),
            "a failing child: its exit status and its first error line", "status %d, error '%s'", r.exit_status,
            r.error);

    const char *silent[] = {"run", "silent-fail", NULL};
    rc = launch_run(silent, log, &r, &e);
    t_check(rc == ERR_OK && r.exit_status == 1 && r.code == ERR_INTERNAL && !strcmp(r.error, "the last words") &&
                !strcmp(launch_message(&r), "the last words"),
            "a failing child without an error line: its last line", "'%s'", r.error);

    const char *mem[] = {"run", "memory", NULL};
    rc = launch_run(mem, log, &r, &e);
    t_check(rc == ERR_OK && r.exit_status == 0 && r.peak_MB >= 64.0 && r.peak_MB < 4096.0,
            "the child's peak memory is measured (64 MB touched)", "%.1f MB", r.peak_MB);

    const char *kill9[] = {"run", "kill", NULL};
    rc = launch_run(kill9, log, &r, &e);
    t_check(rc == ERR_OK && r.killed && r.exit_status == 128 + SIGKILL && r.code == ERR_INTERNAL, "a child ended by a signal: 128 + signal",
            "status %d", r.exit_status);

    const char *intr[] = {"run", "interrupt", NULL};
    rc = launch_run(intr, log, &r, &e);
    t_check(rc == ERR_OK && r.interrupted && r.exit_status == 1 && r.code == ERR_INTERRUPTED,
            "SIGINT while a child runs: passed on to the child, noted, and waited out", "interrupted %d, status %d",
            r.interrupted, r.exit_status);
    rc = launch_run(ok, log, &r, &e);
    t_check(rc == ERR_OK && !r.interrupted, "the next child starts with no interruption noted", " ");

    char bad[1300];
    snprintf(bad, sizeof bad, "%s/no/such/folder/child.log", dir);
    rc = launch_run(ok, bad, &r, &e);
    t_check(rc == ERR_IO && strstr(e.msg, bad), "a log that cannot be written is ERR_IO naming it", "%s", e.msg);
}

int main(int argc, char **argv)
{
    if (argc == 3 && !strcmp(argv[1], "run"))
        return child(argv[2]);
    static const t_case cases[] = {{"summary", summary}, {"nc", nc_table}, {"launch", launcher}};
    return t_main(argc, argv, cases, 3);
}
