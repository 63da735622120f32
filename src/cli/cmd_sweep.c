/* cmd_sweep.c: `rupert sweep`, a scene run over a grid of values with the accuracy and cost
 * of each run measured (docs/accuracy.md). */
#define _XOPEN_SOURCE 700
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "clock.h"
#include "cli.h"
#include "metrics.h"
#include "outfile.h"
#include "launch.h"
#include "plot.h"
#include "result.h"
#include "scene.h"

#define MAX_VARY 4
#define MAX_VALUES 64
#define MAX_SETS 128
#define MAX_METRICS 48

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

/* --- the metrics ------------------------------------------------------------------------ */

typedef enum { SRC_SUMMARY, SRC_DISK, SRC_WAVES, SRC_CRACKS, SRC_NC, SRC_AREA } metric_src;

typedef struct metric_def {
    const char *name;  /* column name, with its unit */
    const char *group;
    metric_src src;
    const char *path;  /* summary.json path, or the field for the HDF5 measures */
    bool rel;          /* gets a rel_ column against the finest run */
    bool dynamic;      /* needs the dynamic stage */
} metric_def;

static const metric_def METRICS[] = {
    {"centre_err", "STATIC", SRC_DISK, "centre", false, false},
    {"ring_err", "STATIC", SRC_DISK, "ring", false, false},
    {"rim_err", "STATIC", SRC_DISK, "rim", false, false},
    {"rms_err", "STATIC", SRC_DISK, "rms", false, false},
    {"sigma_e_max_MPa", "STATIC", SRC_SUMMARY, "static.sigma_e_max_MPa", true, false},
    {"bond_strain_max", "STATIC", SRC_SUMMARY, "static.bond_strain_max", true, false},
    {"iterations", "SOLVER", SRC_SUMMARY, "static.iterations", false, false},
    {"residual", "SOLVER", SRC_SUMMARY, "static.relative_residual", false, false},
    {"solver_s", "SOLVER", SRC_SUMMARY, "static.solver_seconds", false, false},
    {"cP_over_cl", "WAVES", SRC_WAVES, "P", false, true},
    {"cS_over_cs", "WAVES", SRC_WAVES, "S", false, true},
    {"eps_b", "FRACTURE", SRC_SUMMARY, "fracture.eps_b", false, false},
    {"fragments", "FRACTURE", SRC_SUMMARY, "analysis.fragments", true, true},
    {"A_mean_mm2", "FRACTURE", SRC_SUMMARY, "analysis.A_mean_mm2", true, true},
    {"b_per_mm2", "FRACTURE", SRC_SUMMARY, "analysis.b_per_mm2", true, true},
    {"Nc_0.25", "FRACTURE", SRC_NC, "0.25", true, true},
    {"Nc_0.45", "FRACTURE", SRC_NC, "0.45", true, true},
    {"Nc_0.75", "FRACTURE", SRC_NC, "0.75", true, true},
    {"t_last_break", "FRACTURE", SRC_SUMMARY, "analysis.t_last_break", true, true},
    {"broken_bonds", "FRACTURE", SRC_SUMMARY, "dynamic.bonds_broken", true, true},
    {"broken_per_mm2", "FRACTURE", SRC_AREA, "bonds", true, true},
    {"crack_mm_per_mm2", "FRACTURE", SRC_AREA, "length", true, true},
    {"primary_cracks", "FRACTURE", SRC_SUMMARY, "analysis.primary_cracks", true, true},
    {"branches", "FRACTURE", SRC_SUMMARY, "analysis.branches", true, true},
    {"v_over_cr_median", "FRACTURE", SRC_SUMMARY, "analysis.v_over_cr_median", true, true},
    {"crack_c6", "CRACKS", SRC_CRACKS, "c6", false, true},
    {"crack_r6", "CRACKS", SRC_CRACKS, "r6", false, true},
    {"crack_c4", "CRACKS", SRC_CRACKS, "c4", false, true},
    {"budget_residual", "ENERGY", SRC_SUMMARY, "dynamic.energy_budget_residual", false, true},
};
#define NMETRICS ((int)(sizeof METRICS / sizeof METRICS[0]))

/* Radius of the crack-direction statistic (m): "near the hole" for the study's 2.4 mm hole. */
#define CRACK_R_MAX 5e-3

/* Scene keys whose smaller (larger) value is the finer computation. */
static int finer_sign(const char *key)
{
    if (!strcmp(key, "lattice.a") || !strcmp(key, "dynamics.dt_factor") || !strcmp(key, "static.tol"))
        return -1;
    if (!strcmp(key, "static.max_iter"))
        return 1;
    return 0;
}

static const char *key_unit(const char *key)
{
    static const struct { const char *k, *u; } U[] = {
        {"lattice.a", "m"}, {"lattice.angle", "deg"}, {"plate.size", "m"}, {"impact.udot_r", "m_s"},
        {"impact.hole_diameter", "m"}, {"fracture.eps_b", ""}, {"prestress.eps0", ""},
    };
    for (size_t k = 0; k < sizeof U / sizeof U[0]; k++)
        if (!strcmp(U[k].k, key))
            return U[k].u;
    return "";
}

/* --- a sweep ------------------------------------------------------------------------------ */

typedef struct vary {
    char key[128];
    int nv;
    char *val[MAX_VALUES];
    double num[MAX_VALUES]; /* NaN where the value is not a number */
    bool numeric;
} vary;

typedef struct run_row {
    int idx[MAX_VARY];     /* value index per varied key */
    char name[256];        /* folder name */
    char status[32];       /* ok, failed, killed */
    int exit_status;       /* exit status, or 128 + signal */
    char error[512];
    double wall_s, peak_MB, static_s, dynamic_s, nodes;
    int cached;            /* -1 unknown */
    double m[MAX_METRICS];
    double rel[MAX_METRICS];
} run_row;

typedef struct sweep {
    const char *scene;
    const char *sets[MAX_SETS];
    int nsets;
    vary v[MAX_VARY];
    int nvary;
    int metric[MAX_METRICS]; /* indices into METRICS */
    int nmetric;
    char out[1024];
    int threads;
    bool force, static_only, no_cache, quiet;
    run_row *rows;
    int nrows;
    bool any_rel;
} sweep;

static void split_values(vary *v, char *list)
{
    v->nv = 0;
    v->numeric = true;
    for (char *tok = strtok(list, ","); tok && v->nv < MAX_VALUES; tok = strtok(NULL, ",")) {
        while (*tok == ' ')
            tok++;
        v->val[v->nv] = tok;
        char *end;
        double d = strtod(tok, &end);
        v->num[v->nv] = (end != tok && *end == '\0') ? d : NAN;
        if (!isfinite(v->num[v->nv]))
            v->numeric = false;
        v->nv++;
    }
}

static bool add_metric(sweep *w, int k)
{
    for (int i = 0; i < w->nmetric; i++)
        if (w->metric[i] == k)
            return true;
    if (w->nmetric == MAX_METRICS)
        return false;
    w->metric[w->nmetric++] = k;
    return true;
}

/* "STATIC,iterations" -> the metric list; false names the first unknown word in bad. */
static bool parse_metrics(sweep *w, const char *list, char *bad, size_t nbad)
{
    char buf[1024];
    snprintf(buf, sizeof buf, "%s", list);
    for (char *tok = strtok(buf, ","); tok; tok = strtok(NULL, ",")) {
        bool found = false;
        for (int k = 0; k < NMETRICS; k++)
            if (!strcmp(tok, METRICS[k].name) || !strcasecmp(tok, METRICS[k].group) || !strcasecmp(tok, "all")) {
                add_metric(w, k);
                found = true;
            }
        if (!found) {
            snprintf(bad, nbad, "%s", tok);
            return false;
        }
    }
    return true;
}

static bool wants(const sweep *w, metric_src src)
{
    for (int i = 0; i < w->nmetric; i++)
        if (METRICS[w->metric[i]].src == src)
            return true;
    return false;
}

static bool wants_group(const sweep *w, const char *group)
{
    for (int i = 0; i < w->nmetric; i++)
        if (!strcmp(METRICS[w->metric[i]].group, group))
            return true;
    return false;
}

static const char *short_key(const sweep *w, int k)
{
    const char *dot = strrchr(w->v[k].key, '.');
    const char *s = dot ? dot + 1 : w->v[k].key;
    for (int j = 0; j < w->nvary; j++) {
        if (j == k)
            continue;
        const char *dj = strrchr(w->v[j].key, '.');
        if (!strcmp(dj ? dj + 1 : w->v[j].key, s))
            return w->v[k].key;
    }
    return s;
}

/* The folder name of a run: "a=0.0002_dt_factor=0.3", only letters, digits, . _ - and =. */
static void run_name(const sweep *w, run_row *r)
{
    size_t len = 0;
    r->name[0] = '\0';
    for (int k = 0; k < w->nvary; k++) {
        len += (size_t)snprintf(r->name + len, sizeof r->name - len, "%s%s=%s", k ? "_" : "", short_key(w, k),
                                w->v[k].val[r->idx[k]]);
        if (len >= sizeof r->name)
            len = sizeof r->name - 1;
    }
    for (char *p = r->name; *p; p++)
        if (!((*p >= 'a' && *p <= 'z') || (*p >= 'A' && *p <= 'Z') || (*p >= '0' && *p <= '9') || *p == '.' ||
              *p == '_' || *p == '-' || *p == '=' || *p == '+'))
            *p = '-';
}

/* A label of a run's values for plots: "a=2e-4, tol=1e-8". */
static void run_label(const sweep *w, const run_row *r, char *buf, size_t n, int skip)
{
    size_t len = 0;
    buf[0] = '\0';
    for (int k = 0; k < w->nvary && len < n; k++) {
        if (k == skip)
            continue;
        len += (size_t)snprintf(buf + len, n - len, "%s%s=%s", len ? ", " : "", short_key(w, k),
                                w->v[k].val[r->idx[k]]);
    }
}

/* Copies s into d (n bytes), cut short if need be. */
static void copy_str(char *d, size_t n, const char *s)
{
    size_t l = strlen(s);
    if (l >= n)
        l = n - 1;
    memcpy(d, s, l);
    d[l] = '\0';
}

/* Runs one child `rupert run`; fills status, exit, wall time and peak memory. */
static void run_child(const sweep *w, run_row *r, bool *interrupted)
{
    char dir[1400], log[1400];
    snprintf(dir, sizeof dir, "%s/%s", w->out, r->name);
    snprintf(log, sizeof log, "%s/logs/%s.log", w->out, r->name);
    const char *argv[2 * MAX_SETS + 2 * MAX_VARY + 32];
    static char setbuf[MAX_VARY + 6][1200];
    char threads[16];
    int n = 0;
    argv[n++] = "run";
    argv[n++] = w->scene;
    for (int k = 0; k < w->nsets; k++)
        argv[n++] = "--set", argv[n++] = w->sets[k];
    int nb = 0;
    if (wants(w, SRC_WAVES)) {
        snprintf(setbuf[nb], sizeof setbuf[nb], "output.snapshot_times=[0.05,0.1,0.15,0.2,0.25,0.3,0.35,0.4,0.45]");
        argv[n++] = "--set", argv[n++] = setbuf[nb++];
    }
    if (!w->static_only && (wants_group(w, "FRACTURE") || wants_group(w, "CRACKS")))
        snprintf(setbuf[nb], sizeof setbuf[nb], "analysis.plots=false");
    else
        snprintf(setbuf[nb], sizeof setbuf[nb], "analysis=false");
    argv[n++] = "--set", argv[n++] = setbuf[nb++];
    if (wants(w, SRC_DISK)) {
        snprintf(setbuf[nb], sizeof setbuf[nb], "output.static_h5=true");
        argv[n++] = "--set", argv[n++] = setbuf[nb++];
    }
    for (int k = 0; k < w->nvary; k++) {
        snprintf(setbuf[nb], sizeof setbuf[nb], "%s=%s", w->v[k].key, w->v[k].val[r->idx[k]]);
        argv[n++] = "--set", argv[n++] = setbuf[nb++];
    }
    argv[n++] = "--out", argv[n++] = dir;
    argv[n++] = "--quiet";
    argv[n++] = "--no-frames";
    if (w->force)
        argv[n++] = "--force";
    if (w->static_only)
        argv[n++] = "--stage", argv[n++] = "static";
    if (w->no_cache)
        argv[n++] = "--no-cache";
    if (w->threads) {
        snprintf(threads, sizeof threads, "%d", w->threads);
        argv[n++] = "--threads", argv[n++] = threads;
    }
    argv[n] = NULL;

    launch_result lr;
    err_t e = {0};
    if (launch_run(argv, log, &lr, &e)) {
        snprintf(r->status, sizeof r->status, "failed");
        r->exit_status = -1;
        copy_str(r->error, sizeof r->error, e.msg);
        return;
    }
    *interrupted = lr.interrupted;
    r->wall_s = lr.wall_s;
    r->peak_MB = lr.peak_MB;
    r->exit_status = lr.exit_status;
    snprintf(r->status, sizeof r->status, "%s", lr.killed ? "killed" : lr.exit_status ? "failed" : "ok");
    copy_str(r->error, sizeof r->error, lr.error);
}

/* The plate's area less the hole (mm^2) and the spacing (mm), from the run's own scene.yaml;
 * false when it cannot be read. */
static bool run_area(const char *dir, double *area_mm2, double *a_mm)
{
    char path[1500];
    snprintf(path, sizeof path, "%s/scene.yaml", dir);
    scene_t s;
    err_t e = {0};
    if (scene_load(&s, path, NULL, 0, &e) != ERR_OK)
        return false;
    double L = s.plate.size * 1e3, d = s.impact.on ? s.impact.hole_diameter * 1e3 : 0.0;
    *area_mm2 = (s.plate.shape == PLATE_DISK ? M_PI * L * L / 4.0 : L * L) - M_PI * d * d / 4.0;
    *a_mm = s.lattice.a * 1e3;
    return *area_mm2 > 0;
}

static void note_error(run_row *r, const char *what, const err_t *e)
{
    char buf[1200];
    size_t len = strlen(r->error);
    snprintf(buf, sizeof buf, "%s%s: %.1000s", len ? "; " : "", what, e->msg);
    copy_str(r->error + len, sizeof r->error - len, buf);
}

/* The metrics of a finished run.  HDF5 measures are computed only when asked. */
static void measure(const sweep *w, run_row *r, FILE *angles)
{
    char dir[1400];
    snprintf(dir, sizeof dir, "%s/%s", w->out, r->name);
    for (int i = 0; i < MAX_METRICS; i++)
        r->m[i] = r->rel[i] = NAN;
    r->static_s = r->dynamic_s = r->nodes = NAN;
    r->cached = -1;
    err_t e = {0};
    run_result res;
    result_open(&res, dir, &e);
    const run_result *js = &res;
    r->static_s = result_num(js, "static.seconds");
    r->dynamic_s = result_num(js, "dynamic.seconds");
    r->nodes = result_num(js, "nodes");
    r->cached = result_bool(js, "static.from_cache");
    if (strcmp(r->status, "ok")) {
        result_close(&res);
        return;
    }
    metrics_disk d;
    metrics_waves wv;
    metrics_cracks cr;
    bool have_d = false, have_w = false, have_c = false, tried_d = false, tried_w = false, tried_c = false;
    for (int i = 0; i < w->nmetric; i++) {
        const metric_def *m = &METRICS[w->metric[i]];
        if (m->dynamic && w->static_only)
            continue;
        switch (m->src) {
        case SRC_SUMMARY:
            r->m[i] = result_num(js, m->path);
            break;
        case SRC_DISK:
            if (!tried_d) {
                tried_d = true;
                err_t ed = {0};
                have_d = metrics_disk_error(dir, &d, &ed) == ERR_OK;
                if (!have_d)
                    note_error(r, "disk error", &ed);
            }
            if (have_d)
                r->m[i] = !strcmp(m->path, "centre") ? d.centre : !strcmp(m->path, "ring") ? d.ring
                        : !strcmp(m->path, "rim") ? d.rim : d.rms;
            break;
        case SRC_WAVES:
            if (!tried_w) {
                tried_w = true;
                err_t ew = {0};
                have_w = metrics_waves_measure(dir, NULL, &wv, &ew) == ERR_OK;
                if (!have_w)
                    note_error(r, "wave fronts", &ew);
            }
            if (have_w)
                r->m[i] = m->path[0] == 'P' ? wv.cP / wv.cl : wv.cS / wv.cs;
            break;
        case SRC_CRACKS:
            if (!tried_c) {
                tried_c = true;
                err_t ec = {0};
                have_c = metrics_crack_angles(dir, 0.0, CRACK_R_MAX, &cr, &ec) == ERR_OK;
                if (!have_c)
                    note_error(r, "crack directions", &ec);
                else if (angles) {
                    fprintf(angles, "%s,%.6g,%zu", r->name, cr.angle_deg, cr.n);
                    for (int k = 0; k < METRICS_ANGLE_BINS; k++)
                        fprintf(angles, ",%.6g", cr.hist[k]);
                    fputc('\n', angles);
                }
            }
            if (have_c)
                r->m[i] = !strcmp(m->path, "c6") ? cr.c6 : !strcmp(m->path, "r6") ? cr.r6 : cr.c4;
            break;
        case SRC_NC:
            r->m[i] = result_nc_at(dir, atof(m->path));
            break;
        case SRC_AREA: {
            double nb = result_num(js, "dynamic.bonds_broken"), area, a_mm;
            if (isfinite(nb) && run_area(dir, &area, &a_mm))
                r->m[i] = nb / area * (!strcmp(m->path, "length") ? a_mm / 2.0 : 1.0);
            break;
        }
        }
    }
    result_close(&res);
}

/* rel_ columns: each run against the finest run with the same values of the other keys. */
static void relative(sweep *w)
{
    int res[MAX_VARY], nres = 0;
    for (int k = 0; k < w->nvary; k++)
        if (finer_sign(w->v[k].key) && w->v[k].numeric)
            res[nres++] = k;
    w->any_rel = nres > 0;
    if (!nres)
        return;
    int finest[MAX_VARY];
    for (int q = 0; q < nres; q++) {
        int k = res[q], sg = finer_sign(w->v[k].key), b = 0;
        for (int j = 1; j < w->v[k].nv; j++)
            if (sg * (w->v[k].num[j] - w->v[k].num[b]) > 0)
                b = j;
        finest[q] = b;
    }
    for (int i = 0; i < w->nrows; i++) {
        run_row *r = &w->rows[i];
        const run_row *ref = NULL;
        for (int j = 0; j < w->nrows && !ref; j++) {
            bool match = true;
            for (int k = 0; k < w->nvary && match; k++) {
                int q;
                for (q = 0; q < nres && res[q] != k; q++)
                    ;
                match = q < nres ? w->rows[j].idx[k] == finest[q] : w->rows[j].idx[k] == r->idx[k];
            }
            if (match)
                ref = &w->rows[j];
        }
        for (int m = 0; m < w->nmetric; m++)
            r->rel[m] = (ref && METRICS[w->metric[m]].rel) ? (r->m[m] - ref->m[m]) / fabs(ref->m[m]) : NAN;
    }
}

static void csv_text(FILE *f, const char *s)
{
    if (!strpbrk(s, ",\"\n")) {
        fputs(s, f);
        return;
    }
    fputc('"', f);
    for (; *s; s++) {
        if (*s == '"')
            fputc('"', f);
        fputc(*s == '\n' ? ' ' : *s, f);
    }
    fputc('"', f);
}

static void csv_num(FILE *f, double v)
{
    if (isfinite(v))
        fprintf(f, ",%.10g", v);
    else
        fputs(",nan", f);
}

static err_code write_csv(const sweep *w, int nrows, err_t *e)
{
    char path[1100], tmp[1100];
    snprintf(path, sizeof path, "%s/sweep.csv", w->out);
    snprintf(tmp, sizeof tmp, "%s/.sweep.csv.tmp", w->out);
    FILE *f = outfile_open(tmp, e);
    if (!f)
        return ERR_IO;
    for (int k = 0; k < w->nvary; k++) {
        const char *u = key_unit(w->v[k].key);
        fprintf(f, "%s%s%s,", w->v[k].key, u[0] ? "_" : "", u);
    }
    fputs("run,status,exit,error,wall_s,peak_MB,static_s,dynamic_s,static_cached,nodes", f);
    for (int m = 0; m < w->nmetric; m++)
        fprintf(f, ",%s", METRICS[w->metric[m]].name);
    if (w->any_rel)
        for (int m = 0; m < w->nmetric; m++)
            if (METRICS[w->metric[m]].rel)
                fprintf(f, ",rel_%s", METRICS[w->metric[m]].name);
    fputc('\n', f);
    for (int i = 0; i < nrows; i++) {
        const run_row *r = &w->rows[i];
        for (int k = 0; k < w->nvary; k++) {
            csv_text(f, w->v[k].val[r->idx[k]]);
            fputc(',', f);
        }
        csv_text(f, r->name);
        fprintf(f, ",%s,%d,", r->status, r->exit_status);
        csv_text(f, r->error);
        csv_num(f, r->wall_s), csv_num(f, r->peak_MB), csv_num(f, r->static_s), csv_num(f, r->dynamic_s);
        fprintf(f, ",%d", r->cached);
        csv_num(f, r->nodes);
        for (int m = 0; m < w->nmetric; m++)
            csv_num(f, r->m[m]);
        if (w->any_rel)
            for (int m = 0; m < w->nmetric; m++)
                if (METRICS[w->metric[m]].rel)
                    csv_num(f, r->rel[m]);
        fputc('\n', f);
    }
    err_code rc = outfile_close(f, tmp, e);
    if (!rc && rename(tmp, path) != 0)
        rc = err_set(e, ERR_IO, "cannot write %s: %s", path, strerror(errno));
    return rc;
}

/* --- plots ---------------------------------------------------------------------------- */

static bool positive_span(const double *v, int n, double *lo, double *hi)
{
    *lo = INFINITY, *hi = -INFINITY;
    int cnt = 0;
    for (int i = 0; i < n; i++)
        if (isfinite(v[i])) {
            if (v[i] <= 0)
                return false;
            *lo = fmin(*lo, v[i]), *hi = fmax(*hi, v[i]);
            cnt++;
        }
    return cnt > 0;
}

static const char *pretty_key(const char *key)
{
    static const struct { const char *k, *t; } T[] = {
        {"lattice.a", "lattice.a (m)"}, {"lattice.angle", "lattice.angle (degrees)"},
        {"dynamics.dt_factor", "dt_{factor} = dt c_{r} / a"}, {"static.tol", "static.tol"},
    };
    for (size_t k = 0; k < sizeof T / sizeof T[0]; k++)
        if (!strcmp(T[k].k, key))
            return T[k].t;
    return key;
}

/* One metric column (values y over the rows) against wall time and against each key. */
static err_code plot_metric(const sweep *w, const char *name, const double *y, err_t *e)
{
    int n = w->nrows;
    double *wt = malloc((size_t)n * sizeof *wt), *xv = malloc((size_t)n * sizeof *xv),
           *yv = malloc((size_t)n * sizeof *yv);
    char (*lab)[160] = malloc((size_t)n * sizeof *lab);
    const char **labp = malloc((size_t)n * sizeof *labp);
    err_code rc = ERR_OK;
    if (!wt || !xv || !yv || !lab || !labp) {
        rc = err_set(e, ERR_NOMEM, "no memory for plots");
        goto done;
    }
    int cnt = 0;
    for (int i = 0; i < n; i++)
        if (isfinite(y[i]) && isfinite(w->rows[i].wall_s))
            cnt++;
    if (!cnt)
        goto done;
    double lo, hi;
    bool ypos = positive_span(y, n, &lo, &hi);
    bool ylog = ypos && hi / lo >= 10.0;
    char stem[1400], title[256];
    plot_err pe = {0};
    /* against wall time; with a resolution key and other keys, one line per combination of
     * the others through the resolution's values, each point labelled by its value */
    int kres = -1;
    for (int k = 0; k < w->nvary && kres < 0; k++)
        if (w->nvary > 1 && finer_sign(w->v[k].key) && w->v[k].numeric)
            kres = k;
    if (kres >= 0) {
        plot_desc d = {.width = 520, .height = 300, .xlabel = "wall time (s)", .ylabel = name,
                       .xscale = PLOT_LOG10, .yscale = ypos ? PLOT_LOG10 : PLOT_LINEAR, .grid = true,
                       .legend = PLOT_LEGEND_OUTSIDE};
        snprintf(title, sizeof title, "%s against cost", name);
        d.title = title;
        plot_fig *f = plot_create(&d);
        bool *done_row = f ? calloc((size_t)n, sizeof *done_row) : NULL;
        if (!done_row) {
            plot_destroy(f);
            rc = err_set(e, ERR_NOMEM, "no memory for plots");
            goto done;
        }
        int series = 0;
        for (int i = 0; i < n; i++) {
            if (done_row[i])
                continue;
            int m = 0;
            for (int j = 0; j < w->v[kres].nv; j++)
                for (int q = i; q < n; q++) {
                    bool same = w->rows[q].idx[kres] == j;
                    for (int o = 0; o < w->nvary && same; o++)
                        if (o != kres && w->rows[q].idx[o] != w->rows[i].idx[o])
                            same = false;
                    if (!same)
                        continue;
                    done_row[q] = true;
                    if (isfinite(y[q]) && w->rows[q].wall_s > 0 && (!ypos || y[q] > 0)) {
                        wt[m] = w->rows[q].wall_s, yv[m] = y[q];
                        snprintf(lab[m], sizeof lab[m], "%s", w->v[kres].val[j]);
                        labp[m] = lab[m];
                        m++;
                    }
                }
            char slab[160];
            run_label(w, &w->rows[i], slab, sizeof slab, kres);
            plot_style st = {.label = slab, .color = 1u + (unsigned)(series++ % PLOT_PALETTE_SIZE),
                             .marker = PLOT_MARKER_CIRCLE};
            plot_line(f, wt, yv, (size_t)m, &st);
            st.label = NULL;
            plot_labels(f, wt, yv, labp, (size_t)m, &st);
        }
        free(done_row);
        snprintf(stem, sizeof stem, "%s/plots/%s_vs_wall", w->out, name);
        if (plot_save(f, stem, PLOT_PNG, &pe) != PLOT_ERR_OK)
            rc = err_set(e, ERR_PLOT, "%s", pe.msg);
        plot_destroy(f);
        if (rc)
            goto done;
    } else {
        plot_desc d = {.width = 400, .height = 300, .title = NULL, .xlabel = "wall time (s)", .ylabel = name,
                       .xscale = PLOT_LOG10, .yscale = ypos ? PLOT_LOG10 : PLOT_LINEAR, .grid = true,
                       .legend = PLOT_LEGEND_NONE};
        snprintf(title, sizeof title, "%s against cost", name);
        d.title = title;
        plot_fig *f = plot_create(&d);
        if (!f) {
            rc = err_set(e, ERR_NOMEM, "no memory for plots");
            goto done;
        }
        int k = 0;
        for (int i = 0; i < n; i++) {
            if (!isfinite(y[i]) || !(w->rows[i].wall_s > 0) || (ypos && !(y[i] > 0)))
                continue;
            wt[k] = w->rows[i].wall_s, yv[k] = y[i];
            run_label(w, &w->rows[i], lab[k], sizeof lab[k], -1);
            labp[k] = lab[k];
            k++;
        }
        plot_labels(f, wt, yv, labp, (size_t)k, NULL);
        snprintf(stem, sizeof stem, "%s/plots/%s_vs_wall", w->out, name);
        if (plot_save(f, stem, PLOT_PNG, &pe) != PLOT_ERR_OK)
            rc = err_set(e, ERR_PLOT, "%s", pe.msg);
        plot_destroy(f);
        if (rc)
            goto done;
    }
    /* against each varied key, one series per combination of the other keys */
    for (int k = 0; k < w->nvary; k++) {
        const vary *v = &w->v[k];
        double xlo, xhi;
        bool xlog = v->numeric && positive_span(v->num, v->nv, &xlo, &xhi) && xhi / xlo >= 10.0;
        plot_desc d = {.height = 300, .xlabel = pretty_key(v->key), .ylabel = name,
                       .xscale = xlog ? PLOT_LOG10 : PLOT_LINEAR, .yscale = ylog ? PLOT_LOG10 : PLOT_LINEAR,
                       .grid = true, .legend = w->nvary > 1 ? PLOT_LEGEND_OUTSIDE : PLOT_LEGEND_NONE,
                       .width = w->nvary > 1 ? 520 : 400};
        snprintf(title, sizeof title, "%s against %s", name, short_key(w, k));
        d.title = title;
        plot_fig *f = plot_create(&d);
        if (!f) {
            rc = err_set(e, ERR_NOMEM, "no memory for plots");
            goto done;
        }
        bool *done_row = calloc((size_t)n, sizeof *done_row);
        if (!done_row) {
            plot_destroy(f);
            rc = err_set(e, ERR_NOMEM, "no memory for plots");
            goto done;
        }
        for (int i = 0; i < n; i++) {
            if (done_row[i])
                continue;
            /* the series of rows that share row i's other values, in value order */
            int m = 0;
            for (int j = 0; j < v->nv; j++)
                for (int q = i; q < n; q++) {
                    bool same = w->rows[q].idx[k] == j;
                    for (int o = 0; o < w->nvary && same; o++)
                        if (o != k && w->rows[q].idx[o] != w->rows[i].idx[o])
                            same = false;
                    if (!same)
                        continue;
                    done_row[q] = true;
                    if (isfinite(y[q]) && (!ylog || y[q] > 0)) {
                        xv[m] = v->numeric ? v->num[j] : (double)j;
                        yv[m] = y[q];
                        snprintf(lab[m], sizeof lab[m], "%s", v->val[j]);
                        labp[m] = lab[m];
                        m++;
                    }
                }
            char slab[160];
            run_label(w, &w->rows[i], slab, sizeof slab, k);
            plot_style st = {.label = w->nvary > 1 ? slab : NULL, .marker = PLOT_MARKER_CIRCLE};
            plot_line(f, xv, yv, (size_t)m, &st);
            if (!v->numeric)
                plot_labels(f, xv, yv, labp, (size_t)m, &st);
        }
        free(done_row);
        char sk[128];
        snprintf(sk, sizeof sk, "%s", short_key(w, k));
        snprintf(stem, sizeof stem, "%s/plots/%s_vs_%s", w->out, name, sk);
        if (plot_save(f, stem, PLOT_PNG, &pe) != PLOT_ERR_OK)
            rc = err_set(e, ERR_PLOT, "%s", pe.msg);
        plot_destroy(f);
        if (rc)
            goto done;
    }
done:
    free(wt), free(xv), free(yv), free(lab), free(labp);
    return rc;
}

static err_code write_plots(const sweep *w, err_t *e)
{
    char dir[1100];
    snprintf(dir, sizeof dir, "%s/plots", w->out);
    err_code rc = cli_mkdirs(dir, e);
    double *y = malloc((size_t)w->nrows * sizeof *y);
    if (!y)
        return err_set(e, ERR_NOMEM, "no memory for plots");
    for (int m = 0; m < w->nmetric && !rc; m++) {
        for (int i = 0; i < w->nrows; i++)
            y[i] = w->rows[i].m[m];
        rc = plot_metric(w, METRICS[w->metric[m]].name, y, e);
        if (!rc && w->any_rel && METRICS[w->metric[m]].rel) {
            char name[96];
            snprintf(name, sizeof name, "rel_%s", METRICS[w->metric[m]].name);
            /* |relative difference|: the finest run itself (0) drops out of a log plot */
            for (int i = 0; i < w->nrows; i++)
                y[i] = fabs(w->rows[i].rel[m]);
            rc = plot_metric(w, name, y, e);
        }
    }
    free(y);
    return rc;
}

/* --- the command ----------------------------------------------------------------------- */

static int usage_error(const char *fmt, const char *arg)
{
    fputs("rupert: error: ", stderr);
    fprintf(stderr, fmt, arg);
    fputs(" (see rupert sweep --help)\n", stderr);
    return 2;
}

int cmd_sweep(int argc, char **argv)
{
    static sweep w;
    memset(&w, 0, sizeof w);
    const char *out = NULL, *metrics = NULL;
    static char listbuf[MAX_VARY][8192];
    for (int i = 1; i < argc; i++) {
        const char *s = argv[i];
        bool more = i + 1 < argc;
        if (!strcmp(s, "--help") || !strcmp(s, "-h")) {
            fputs(sweep_help, stdout);
            return 0;
        } else if (!strcmp(s, "--vary") && more) {
            const char *kv = argv[++i], *eq = strchr(kv, '=');
            if (w.nvary == MAX_VARY)
                return usage_error("at most %s --vary options", "4");
            if (!eq || eq == kv || !eq[1])
                return usage_error("--vary wants KEY=V1,V2,... (got '%s')", kv);
            vary *v = &w.v[w.nvary];
            snprintf(v->key, sizeof v->key, "%.*s", (int)(eq - kv), kv);
            for (int k = 0; k < w.nvary; k++)
                if (!strcmp(w.v[k].key, v->key))
                    return usage_error("--vary %s given twice", v->key);
            snprintf(listbuf[w.nvary], sizeof listbuf[w.nvary], "%s", eq + 1);
            split_values(v, listbuf[w.nvary]);
            if (!v->nv)
                return usage_error("--vary %s has no values", v->key);
            w.nvary++;
        } else if (!strcmp(s, "--metric") && more) {
            metrics = argv[++i];
        } else if (!strcmp(s, "--set") && more) {
            if (w.nsets == MAX_SETS)
                return usage_error("at most %s --set options", "128");
            w.sets[w.nsets++] = argv[++i];
        } else if (!strcmp(s, "--out") && more) {
            out = argv[++i];
        } else if (!strcmp(s, "--threads") && more) {
            char *end;
            long t = strtol(argv[++i], &end, 10);
            if (*end || t < 1 || t > 1024)
                return usage_error("--threads wants a whole number from 1 to 1024, got '%s'", argv[i]);
            w.threads = (int)t;
        } else if (!strcmp(s, "--stage") && more) {
            if (strcmp(argv[++i], "static"))
                return usage_error("--stage takes 'static' (got '%s')", argv[i]);
            w.static_only = true;
        } else if (!strcmp(s, "--force")) {
            w.force = true;
        } else if (!strcmp(s, "--no-cache")) {
            w.no_cache = true;
        } else if (!strcmp(s, "--quiet") || !strcmp(s, "-q")) {
            w.quiet = true;
        } else if (s[0] == '-') {
            return usage_error("unknown or incomplete option '%s'", s);
        } else if (!w.scene) {
            w.scene = s;
        } else {
            return usage_error("one scene at a time (extra '%s')", s);
        }
    }
    if (!w.scene)
        return usage_error("no scene given%s", "");
    if (!w.nvary)
        return usage_error("nothing to vary: give --vary KEY=V1,V2,...%s", "");
    char bad[128];
    if (!parse_metrics(&w, metrics ? metrics : w.static_only ? "STATIC,SOLVER" : "STATIC,SOLVER,FRACTURE,ENERGY",
                       bad, sizeof bad))
        return usage_error("unknown metric '%s'", bad);

    /* The base scene must load: a typo in it is bad input, not a sweep of failures. */
    scene_t sc;
    err_t e = {0};
    if (scene_load(&sc, w.scene, w.sets, w.nsets, &e)) {
        cli_print_error(&e);
        return err_exit_status(e.code);
    }
    if (out)
        snprintf(w.out, sizeof w.out, "%s", out);
    else
        snprintf(w.out, sizeof w.out, "outputs/sweep-%s", sc.name);
    char path[1200];
    snprintf(path, sizeof path, "%s/sweep.csv", w.out);
    if (access(path, F_OK) == 0 && !w.force) {
        fprintf(stderr, "rupert: error [OUTPUT_EXISTS]: %s holds an earlier sweep; it is not overwritten\n"
                        "rupert: hint: give --force to replace it, or --out DIR for another folder\n",
                w.out);
        return 2;
    }
    snprintf(path, sizeof path, "%s/logs", w.out);
    if (cli_mkdirs(path, &e)) {
        cli_print_error(&e);
        return err_exit_status(e.code);
    }
    int nrows = 1;
    for (int k = 0; k < w.nvary; k++)
        nrows *= w.v[k].nv;
    w.rows = calloc((size_t)nrows, sizeof *w.rows);
    if (!w.rows) {
        fprintf(stderr, "rupert: error [NOMEM]: no memory for %d runs\n", nrows);
        return 1;
    }
    w.nrows = nrows;
    for (int i = 0; i < nrows; i++) {
        int rem = i;
        for (int k = w.nvary - 1; k >= 0; k--)
            w.rows[i].idx[k] = rem % w.v[k].nv, rem /= w.v[k].nv;
        run_name(&w, &w.rows[i]);
        for (int m = 0; m < MAX_METRICS; m++)
            w.rows[i].m[m] = w.rows[i].rel[m] = NAN;
    }
    FILE *angles = NULL;
    char apath[1100] = "";
    if (wants(&w, SRC_CRACKS) && !w.static_only) {
        snprintf(apath, sizeof apath, "%s/crack_angles.csv", w.out);
        angles = outfile_open(apath, &e);
        if (!angles) {
            cli_print_error(&e);
            free(w.rows);
            return 1;
        }
        fputs("run,lattice_angle_deg,bonds", angles);
        for (int k = 0; k < METRICS_ANGLE_BINS; k++)
            fprintf(angles, ",frac_%d_%d_deg", 60 * k / METRICS_ANGLE_BINS, 60 * (k + 1) / METRICS_ANGLE_BINS);
        fputc('\n', angles);
    }
    if (!w.quiet)
        fprintf(stderr, "rupert: sweep of %s: %d runs into %s\n", w.scene, nrows, w.out);
    err_code rc = ERR_OK;
    for (int i = 0; i < nrows; i++) {
        run_row *r = &w.rows[i];
        bool interrupted = false;
        run_child(&w, r, &interrupted);
        measure(&w, r, angles);
        if (angles)
            fflush(angles);
        if (!w.quiet) {
            char line[1024];
            int l = snprintf(line, sizeof line, "rupert: sweep [%d/%d] %s: %s", i + 1, nrows, r->name, r->status);
            if (r->exit_status)
                l += snprintf(line + l, sizeof line - (size_t)l, " (exit %d: %.200s)", r->exit_status, r->error);
            l += snprintf(line + l, sizeof line - (size_t)l, ", %.2f s, %.0f MB", r->wall_s, r->peak_MB);
            for (int m = 0; m < w.nmetric && m < 6 && l < (int)sizeof line - 40; m++)
                if (isfinite(r->m[m]))
                    l += snprintf(line + l, sizeof line - (size_t)l, ", %s %.4g", METRICS[w.metric[m]].name, r->m[m]);
            fprintf(stderr, "%s\n", line);
        }
        /* The table so far, so that an interrupted sweep keeps its finished rows. */
        relative(&w);
        err_t ew = {0};
        if ((rc = write_csv(&w, i + 1, &ew))) {
            cli_print_error(&ew);
            break;
        }
        if (interrupted) {
            rc = err_set(&ew, ERR_INTERRUPTED, "sweep stopped after run %d of %d; %s/sweep.csv has the runs so far",
                         i + 1, nrows, w.out);
            cli_print_error(&ew);
            break;
        }
    }
    err_t ea = {0};
    err_code arc = outfile_close(angles, apath, &ea);
    if (arc && !rc)
        cli_print_error(&ea);
    rc = rc ? rc : arc;
    if (!rc) {
        rc = write_plots(&w, &e);
        if (rc)
            cli_print_error(&e);
    }
    if (!w.quiet && !rc)
        fprintf(stderr, "rupert: sweep done: %s/sweep.csv, plots in %s/plots/\n", w.out, w.out);
    free(w.rows);
    plot_shutdown();
    return rc ? 1 : 0;
}
