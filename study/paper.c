/* paper.c: the workflow of `rupert paper`: the cases loaded, run as child processes or
 * reused when their folder holds the finished run of the same scene, then every item asked
 * for, with progress lines and DIR/timing.csv (docs/paper.md). */
#define _XOPEN_SOURCE 700
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "report.h"
#include "clock.h"
#include "derive.h"
#include "lattice.h"
#include "launch.h"
#include "outfile.h"
#include "paper_int.h"
#include "plot.h"
#include "result.h"

void paper_defaults(paper_opts *o)
{
    memset(o, 0, sizeof *o);
    o->items = (1u << paper_nitems) - 1;
}

const char *paper_item_name(int k) { return k >= 0 && k < paper_nitems ? paper_items[k].id : NULL; }

int paper_item_index(const char *name)
{
    for (int k = 0; k < paper_nitems; k++)
        if (!strcmp(paper_items[k].id, name))
            return k;
    return -1;
}

static void clock_text(double s, char *buf, size_t n)
{
    long v = lround(s < 0 ? 0 : s);
    snprintf(buf, n, "%ld:%02ld", v / 60, v % 60);
}

/* One progress line: what finished, with the elapsed time and an estimate of what remains. */
static void report(paper *p, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void report(paper *p, const char *fmt, ...)
{
    char msg[600], el[32], left[32];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    clock_text(clock_seconds() - p->t0, el, sizeof el);
    clock_text(p->pending, left, sizeof left);
    report_log("paper: %s  [elapsed %s, about %s left]", msg, el, left);
}

/* Seconds a case is expected to take: the dynamic work at the rate measured so far (before
 * any measurement, 4 M node-steps per wall second, a 2-core figure with static stage,
 * rendering and analysis included). */
static double case_estimate(const paper *p, int k)
{
    double rate = p->done_wall > 1 ? p->done_work / p->done_wall : 4e6;
    return p->work[k] / rate;
}

static char *read_text(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    char *buf = NULL;
    size_t cap = 0, len = 0, n;
    char chunk[8192];
    while ((n = fread(chunk, 1, sizeof chunk, f)) > 0) {
        if (len + n + 1 > cap) {
            cap = 2 * (len + n + 1);
            char *nb = realloc(buf, cap);
            if (!nb) {
                free(buf);
                fclose(f);
                return NULL;
            }
            buf = nb;
        }
        memcpy(buf + len, chunk, n);
        len += n;
    }
    fclose(f);
    if (!buf)
        buf = calloc(1, 1);
    else
        buf[len] = '\0';
    return buf;
}

static bool exists(const char *dir, const char *name)
{
    char path[1200];
    snprintf(path, sizeof path, "%s/%s", dir, name);
    return access(path, F_OK) == 0;
}

static int64_t case_steps(const scene_t *s)
{
    derived_t d;
    err_t e = {0};
    return derive_scene(s, &d, &e) ? 0 : d.steps;
}

/* What a case folder holds. */
enum { CASE_EMPTY, CASE_FINISHED, CASE_UNFINISHED, CASE_OTHER };

static int case_state(const paper *p, int k)
{
    const char *d = p->cdir[k];
    if (access(d, F_OK) != 0)
        return CASE_EMPTY;
    char path[1200];
    snprintf(path, sizeof path, "%s/scene.yaml", d);
    char *stored = read_text(path);
    if (!stored) {
        static const char *marks[] = {"summary.json", "static.h5", "run.h5"};
        for (int q = 0; q < 3; q++)
            if (exists(d, marks[q]))
                return CASE_OTHER;
        return CASE_EMPTY;
    }
    bool same = p->yaml[k] && !strcmp(stored, p->yaml[k]);
    free(stored);
    if (!same)
        return CASE_OTHER;
    err_t e = {0};
    result_t res;
    result_open(&res, d, &e);
    double steps = result_num(&res, "dynamic.steps");
    bool done = isfinite(steps) && (int64_t)steps == case_steps(&p->sc[k]) &&
                isfinite(result_num(&res, "analysis.fragments")) && exists(d, "run.h5");
    result_close(&res);
    const scene_t *s = &p->sc[k];
    if (s->render.on)
        done = done && exists(d, "fig5_evolution.png") && (!s->render.mp4 || exists(d, "movie.mp4"));
    if (s->output.fields_static && s->render.on)
        done = done && exists(d, "fig1_residual_stress.png");
    if (s->analysis.plots)
        done = done && exists(d, "analysis/fig3_pattern.png");
    return done ? CASE_FINISHED : CASE_UNFINISHED;
}

/* `rupert run` of case k as a child process (study/launch.h). */
static err_code run_child(paper *p, int k, bool replace, launch_result *lr, err_t *e)
{
    const char *argv[2 * PAPER_MAX_SETS + 16];
    int n = 0;
    char threads[16];
    argv[n++] = "run";
    argv[n++] = p->path[k];
    argv[n++] = "--out";
    argv[n++] = p->cdir[k];
    for (int q = 0; q < p->nsets; q++)
        argv[n++] = "--set", argv[n++] = p->sets[q];
    if (p->threads) {
        snprintf(threads, sizeof threads, "%d", p->threads);
        argv[n++] = "--threads", argv[n++] = threads;
    }
    if (replace)
        argv[n++] = "--force";
    argv[n] = NULL;
    char log[1200];
    snprintf(log, sizeof log, "%s/logs/case%d.log", p->dir, k + 1);
    return launch_run(argv, log, lr, e);
}

static void print_log_tail(const paper *p, int k)
{
    char log[1200];
    snprintf(log, sizeof log, "%s/logs/case%d.log", p->dir, k + 1);
    char *t = read_text(log);
    if (!t)
        return;
    size_t len = strlen(t);
    const char *s = t + (len > 1500 ? len - 1500 : 0);
    fprintf(stderr, "rupert: the end of %s:\n%s", log, s);
    free(t);
}

/* Runs (or reuses) the cases in mask. */
static err_code run_cases(paper *p, unsigned mask, err_t *e)
{
    for (int k = 0; k < NCASE; k++) {
        if (!(mask & CASE(k + 1)))
            continue;
        int st = case_state(p, k);
        const char *action;
        double t0 = clock_seconds(), wall = 0;
        if (st == CASE_FINISHED && !p->force) {
            action = "reused";
            p->reused++;
        } else {
            if (st == CASE_OTHER && !p->force)
                return err_set(e, ERR_OUTPUT_EXISTS, "%s holds a run of a different scene (or no rupert run); it "
                               "is not replaced", p->cdir[k]);
            report_log("paper: case%d: running (%s, about %.0f s; log in %s/logs/case%d.log)", k + 1,
                    p->path[k], case_estimate(p, k), p->dir, k + 1);
            launch_result lr;
            err_code rc = run_child(p, k, st != CASE_EMPTY, &lr, e);
            if (rc)
                return rc;
            wall = clock_seconds() - t0;
            p->started++;
            if (lr.exit_status) {
                print_log_tail(p, k);
                return err_set(e, lr.code, "case %d failed (exit status %d): %s", k + 1, lr.exit_status,
                               launch_message(&lr));
            }
            p->done_work += p->work[k];
            p->done_wall += wall;
            action = "run";
        }
        err_t ignored = {0};
        result_t res;
        result_open(&res, p->cdir[k], &ignored);
        double ss = result_num(&res, "static.seconds"), sd = result_num(&res, "dynamic.seconds");
        result_close(&res);
        p->pending -= case_estimate(p, k);
        /* re-estimate what remains with the rate now measured */
        double left = 0;
        for (int q = k + 1; q < NCASE; q++)
            if (mask & CASE(q + 1) && (p->force || case_state(p, q) != CASE_FINISHED))
                left += case_estimate(p, q);
        p->pending = left + 2.0 * paper_nitems;
        if (p->timing)
            fprintf(p->timing, "case%d,%s,%.3f,%.3f,%.3f\n", k + 1, action, wall, ss, sd);
        if (!strcmp(action, "run"))
            report(p, "case%d run in %.1f s (static %.1f s, dynamic %.1f s)", k + 1, wall, ss, sd);
        else
            report(p, "case%d reused (%s holds the finished run of the same scene)", k + 1, p->cdir[k]);
    }
    return ERR_OK;
}

static void free_paper(paper *p)
{
    for (int k = 0; k < NCASE; k++) {
        free(p->yaml[k]);
        if (p->loaded[k]) {
            analysis_free(&p->an[k]);
            analysis_input_free(&p->in[k]);
        }
    }
    if (p->timing)
        fclose(p->timing); /* an early return; the normal end closes it with its check */
}

err_code paper_make(const paper_opts *o, err_t *e)
{
    static paper P;
    paper *p = &P;
    memset(p, 0, sizeof *p);
    p->t0 = clock_seconds();
    p->sets = o->sets;
    p->nsets = o->nsets;
    p->force = o->force;
    p->threads = o->threads;
    p->gl = o->gl;
    p->want = o->items;
    if (o->scenes)
        snprintf(p->scenes, sizeof p->scenes, "%s", o->scenes);
    else
        snprintf(p->scenes, sizeof p->scenes, "%s",
                 access("scenes/paper/base.yaml", R_OK) == 0 ? "scenes/paper" : RUPERT_SOURCE_DIR "/scenes/paper");
    err_code rc = ERR_OK;
    for (int k = 0; k < NCASE && !rc; k++) {
        snprintf(p->path[k], sizeof p->path[k], "%.900s/case%d.yaml", p->scenes, k + 1);
        if ((rc = scene_load(&p->sc[k], p->path[k], p->sets, p->nsets, e)))
            break;
        if (!p->sc[k].dynamics.on || !p->sc[k].analysis.on || !p->sc[k].fracture.on) {
            rc = err_set_at(e, ERR_SCENE_INCONSISTENT, p->path[k], 0, "",
                            "the paper's cases need dynamics, fracture and analysis on");
            break;
        }
        p->yaml[k] = scene_yaml_text(&p->sc[k]);
        p->work[k] = (double)lattice_count_nodes(&p->sc[k]) * (double)case_steps(&p->sc[k]);
    }
    if (rc) {
        free_paper(p);
        return rc;
    }
    if (o->out)
        snprintf(p->dir, sizeof p->dir, "%s", o->out);
    else
        snprintf(p->dir, sizeof p->dir, "outputs/paper-%s", scene_faces_name(p->sc[1].fracture.faces));
    for (int k = 0; k < NCASE; k++)
        snprintf(p->cdir[k], sizeof p->cdir[k], "%.900s/case%d", p->dir, k + 1);
    char logs[1100], tpath[1100];
    snprintf(logs, sizeof logs, "%.900s/logs", p->dir);
    if ((rc = outfile_mkdirs(logs, e))) {
        free_paper(p);
        return rc;
    }
    unsigned mask = 0;
    for (int q = 0; q < paper_nitems; q++)
        if (p->want & (1u << q))
            mask |= paper_items[q].cases;
    for (int k = 0; k < NCASE; k++)
        if (mask & CASE(k + 1) && (p->force || case_state(p, k) != CASE_FINISHED))
            p->pending += case_estimate(p, k);
    p->pending += 2.0 * paper_nitems;
    snprintf(tpath, sizeof tpath, "%.900s/timing.csv", p->dir);
    if (!(p->timing = outfile_open(tpath, e))) {
        free_paper(p);
        return e->code;
    }
    fprintf(p->timing, "item,action,seconds,static_s,dynamic_s\n");
    report_log("paper: %s reading, a = %g mm, into %s", scene_faces_name(p->sc[1].fracture.faces),
            p->sc[1].lattice.a * 1e3, p->dir);

    rc = run_cases(p, mask, e);
    for (int q = 0; q < paper_nitems && !rc; q++) {
        if (!(p->want & (1u << q)))
            continue;
        const paper_item *it = &paper_items[q];
        double t0 = clock_seconds();
        rc = it->make(p, e);
        double dt = clock_seconds() - t0;
        int left = 0;
        for (int r = q + 1; r < paper_nitems; r++)
            left += (p->want >> r) & 1u;
        p->pending = 2.0 * left;
        if (p->timing)
            fprintf(p->timing, "%s,%s,%.3f,nan,nan\n", it->id, rc ? "failed" : "drawn", dt);
        if (!rc)
            report(p, "%-7s %s, %.1f s", it->id, it->what, dt);
    }
    char work[1100];
    snprintf(work, sizeof work, "%.900s/.work", p->dir);
    paper_rmtree(work);
    err_t et = {0};
    if (outfile_close(p->timing, tpath, &et) && !rc) {
        *e = et;
        rc = et.code;
    }
    p->timing = NULL;
    if (!rc)
        report_log("paper: done in %.1f s: %d runs started, %d reused; panels in %s", clock_seconds() - p->t0, p->started,
                p->reused, p->dir);
    free_paper(p);
    /* every figure is destroyed by now: cairo's and fontconfig's caches go too, so that
     * LeakSanitizer reports only real leaks */
    plot_shutdown();
    return rc;
}
