/* sweep.c: `rupert sweep`: the grid of runs, each a child `rupert run` (study/launch.h), its
 * metrics read back by type (view/result.h) or measured from its files (metrics_*), and
 * sweep.csv with each run against the finest (docs/accuracy.md). */
#define _XOPEN_SOURCE 700
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <unistd.h>

#include "launch.h"
#include "metrics.h"
#include "outfile.h"
#include "plot.h"
#include "result.h"
#include "scene.h"
#include "sweep_int.h"

/* --- the metrics ------------------------------------------------------------------------ */

const metric_def METRICS[] = {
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
const int NMETRICS = (int)(sizeof METRICS / sizeof METRICS[0]);

/* Radius of the crack-direction statistic (m): "near the hole" for the study's 2.4 mm hole. */
#define CRACK_R_MAX 5e-3

int sweep_finer_sign(const char *key)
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

const char *sweep_short_key(const sweep *w, int k)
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
        len += (size_t)snprintf(r->name + len, sizeof r->name - len, "%s%s=%s", k ? "_" : "", sweep_short_key(w, k),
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
void sweep_run_label(const sweep *w, const run_row *r, char *buf, size_t n, int skip)
{
    size_t len = 0;
    buf[0] = '\0';
    for (int k = 0; k < w->nvary && len < n; k++) {
        if (k == skip)
            continue;
        len += (size_t)snprintf(buf + len, n - len, "%s%s=%s", len ? ", " : "", sweep_short_key(w, k),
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
    const char *argv[2 * SWEEP_MAX_SETS + 2 * SWEEP_MAX_VARY + 32];
    static char setbuf[SWEEP_MAX_VARY + 6][1200];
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
    *area_mm2 = (s.plate.shape == PLATE_DISK ? M_PI * L * L / 4.0 : L * scene_plate_height(&s) * 1e3) - M_PI * d * d / 4.0;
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
    result_t res;
    result_open(&res, dir, &e);
    const result_t *js = &res;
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
    int res[SWEEP_MAX_VARY], nres = 0;
    for (int k = 0; k < w->nvary; k++)
        if (sweep_finer_sign(w->v[k].key) && w->v[k].numeric)
            res[nres++] = k;
    w->any_rel = nres > 0;
    if (!nres)
        return;
    int finest[SWEEP_MAX_VARY];
    for (int q = 0; q < nres; q++) {
        int k = res[q], sg = sweep_finer_sign(w->v[k].key), b = 0;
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


/* --- the sweep ---------------------------------------------------------------------------- */

void sweep_defaults(sweep_opts *o) { memset(o, 0, sizeof *o); }

/* One --vary KEY=V1,V2,... into w->v[w->nvary]. */
static err_code add_vary(sweep *w, const char *kv, err_t *e)
{
    const char *eq = strchr(kv, '=');
    if (!eq || eq == kv || !eq[1])
        return err_set(e, ERR_CLI, "--vary wants KEY=V1,V2,... (got '%s')", kv);
    vary *v = &w->v[w->nvary];
    snprintf(v->key, sizeof v->key, "%.*s", (int)(eq - kv), kv);
    for (int k = 0; k < w->nvary; k++)
        if (!strcmp(w->v[k].key, v->key))
            return err_set(e, ERR_CLI, "--vary %s given twice", v->key);
    snprintf(v->list, sizeof v->list, "%s", eq + 1);
    split_values(v, v->list);
    if (!v->nv)
        return err_set(e, ERR_CLI, "--vary %s has no values", v->key);
    w->nvary++;
    return ERR_OK;
}

/* The options checked and the grid laid out, before any run. */
static err_code setup(sweep *w, const sweep_opts *o, err_t *e)
{
    w->scene = o->scene;
    w->nsets = o->nsets;
    for (int k = 0; k < o->nsets; k++)
        w->sets[k] = o->sets[k];
    w->threads = o->threads;
    w->force = o->force;
    w->static_only = o->static_only;
    w->no_cache = o->no_cache;
    w->quiet = o->quiet;
    if (!w->scene)
        return err_set(e, ERR_CLI, "no scene given");
    if (o->nvary > SWEEP_MAX_VARY)
        return err_set(e, ERR_CLI, "at most %d --vary options", SWEEP_MAX_VARY);
    for (int k = 0; k < o->nvary; k++) {
        err_code rc = add_vary(w, o->vary[k], e);
        if (rc)
            return rc;
    }
    if (!w->nvary)
        return err_set(e, ERR_CLI, "nothing to vary: give --vary KEY=V1,V2,...");
    char bad[128];
    const char *metrics = o->metrics ? o->metrics : w->static_only ? "STATIC,SOLVER" : "STATIC,SOLVER,FRACTURE,ENERGY";
    if (!parse_metrics(w, metrics, bad, sizeof bad))
        return err_set(e, ERR_CLI, "unknown metric '%s'", bad);

    /* The base scene must load: a typo in it is bad input, not a sweep of failures. */
    static scene_t sc;
    err_code rc = scene_load(&sc, w->scene, w->sets, w->nsets, e);
    if (rc)
        return rc;
    if (o->out)
        snprintf(w->out, sizeof w->out, "%s", o->out);
    else
        snprintf(w->out, sizeof w->out, "outputs/sweep-%s", sc.name);
    char path[1200];
    snprintf(path, sizeof path, "%s/sweep.csv", w->out);
    if (access(path, F_OK) == 0 && !w->force)
        return err_set(e, ERR_OUTPUT_EXISTS, "%s holds an earlier sweep; it is not overwritten", w->out);
    snprintf(path, sizeof path, "%s/logs", w->out);
    if ((rc = outfile_mkdirs(path, e)))
        return rc;
    int nrows = 1;
    for (int k = 0; k < w->nvary; k++)
        nrows *= w->v[k].nv;
    w->rows = calloc((size_t)nrows, sizeof *w->rows);
    if (!w->rows)
        return err_set(e, ERR_NOMEM, "no memory for %d runs", nrows);
    w->nrows = nrows;
    for (int i = 0; i < nrows; i++) {
        int rem = i;
        for (int k = w->nvary - 1; k >= 0; k--)
            w->rows[i].idx[k] = rem % w->v[k].nv, rem /= w->v[k].nv;
        run_name(w, &w->rows[i]);
        for (int m = 0; m < MAX_METRICS; m++)
            w->rows[i].m[m] = w->rows[i].rel[m] = NAN;
    }
    return ERR_OK;
}

static void progress_line(const sweep *w, int i, const run_row *r)
{
    char line[1024];
    int l = snprintf(line, sizeof line, "rupert: sweep [%d/%d] %s: %s", i + 1, w->nrows, r->name, r->status);
    if (r->exit_status)
        l += snprintf(line + l, sizeof line - (size_t)l, " (exit %d: %.200s)", r->exit_status, r->error);
    l += snprintf(line + l, sizeof line - (size_t)l, ", %.2f s, %.0f MB", r->wall_s, r->peak_MB);
    for (int m = 0; m < w->nmetric && m < 6 && l < (int)sizeof line - 40; m++)
        if (isfinite(r->m[m]))
            l += snprintf(line + l, sizeof line - (size_t)l, ", %s %.4g", METRICS[w->metric[m]].name, r->m[m]);
    fprintf(stderr, "%s\n", line);
}

err_code sweep_run(const sweep_opts *o, err_t *e)
{
    static sweep W;
    sweep *w = &W;
    memset(w, 0, sizeof *w);
    err_code rc = setup(w, o, e);
    if (rc) {
        free(w->rows);
        return rc;
    }
    FILE *angles = NULL;
    char apath[1100] = "";
    if (wants(w, SRC_CRACKS) && !w->static_only) {
        snprintf(apath, sizeof apath, "%s/crack_angles.csv", w->out);
        if (!(angles = outfile_open(apath, e))) {
            free(w->rows);
            return e->code;
        }
        fputs("run,lattice_angle_deg,bonds", angles);
        for (int k = 0; k < METRICS_ANGLE_BINS; k++)
            fprintf(angles, ",frac_%d_%d_deg", 60 * k / METRICS_ANGLE_BINS, 60 * (k + 1) / METRICS_ANGLE_BINS);
        fputc('\n', angles);
    }
    if (!w->quiet)
        fprintf(stderr, "rupert: sweep of %s: %d runs into %s\n", w->scene, w->nrows, w->out);
    for (int i = 0; i < w->nrows && !rc; i++) {
        run_row *r = &w->rows[i];
        bool interrupted = false;
        run_child(w, r, &interrupted);
        measure(w, r, angles);
        if (angles)
            fflush(angles);
        if (!w->quiet)
            progress_line(w, i, r);
        /* The table so far, so that an interrupted sweep keeps its finished rows. */
        relative(w);
        if (!(rc = write_csv(w, i + 1, e)) && interrupted)
            rc = err_set(e, ERR_INTERRUPTED, "sweep stopped after run %d of %d; %s/sweep.csv has the runs so far",
                         i + 1, w->nrows, w->out);
    }
    err_t ea = {0};
    err_code arc = outfile_close(angles, apath, &ea);
    if (arc && !rc) {
        *e = ea;
        rc = arc;
    }
    if (!rc)
        rc = sweep_write_plots(w, e);
    if (!w->quiet && !rc)
        fprintf(stderr, "rupert: sweep done: %s/sweep.csv, plots in %s/plots/\n", w->out, w->out);
    free(w->rows);
    plot_shutdown();
    return rc;
}
