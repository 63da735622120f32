/* sweep_plots.c: the plots of `rupert sweep`: each metric against wall time (log-log, points
 * labelled by their values) and against each varied key (docs/accuracy.md). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "outfile.h"
#include "plot.h"
#include "sweep_int.h"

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

/* Saves f as DIR/plots/STEM.png and destroys it. */
static err_code save_plot(plot_fig *f, const sweep *w, const char *stem, err_t *e)
{
    char path[1500];
    snprintf(path, sizeof path, "%s/plots/%s", w->out, stem);
    plot_err pe = {0};
    err_code rc = plot_save(f, path, PLOT_PNG, &pe) == PLOT_ERR_OK ? ERR_OK : err_set(e, ERR_PLOT, "%s", pe.msg);
    plot_destroy(f);
    return rc;
}

/* The rows that share row i's values of every key but k, in the order of k's values (the
 * series through row i along k): marked in done, their indices in rows; returns how many. */
static int series_of(const sweep *w, int i, int k, bool *done, int *rows)
{
    int m = 0;
    for (int j = 0; j < w->v[k].nv; j++)
        for (int q = i; q < w->nrows; q++) {
            bool same = w->rows[q].idx[k] == j;
            for (int o = 0; o < w->nvary && same; o++)
                if (o != k && w->rows[q].idx[o] != w->rows[i].idx[o])
                    same = false;
            if (same)
                done[q] = true, rows[m++] = q;
        }
    return m;
}

/* One metric column (values y over the rows) against wall time and against each key. */
static err_code plot_metric(const sweep *w, const char *name, const double *y, err_t *e)
{
    int n = w->nrows;
    double *wt = malloc((size_t)n * sizeof *wt), *xv = malloc((size_t)n * sizeof *xv),
           *yv = malloc((size_t)n * sizeof *yv);
    char (*lab)[160] = malloc((size_t)n * sizeof *lab);
    const char **labp = malloc((size_t)n * sizeof *labp);
    int *qs = malloc((size_t)n * sizeof *qs);
    err_code rc = ERR_OK;
    if (!wt || !xv || !yv || !lab || !labp || !qs) {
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
    char stem[400], title[256];
    /* against wall time; with a resolution key and other keys, one line per combination of
     * the others through the resolution's values, each point labelled by its value */
    int kres = -1;
    for (int k = 0; k < w->nvary && kres < 0; k++)
        if (w->nvary > 1 && sweep_finer_sign(w->v[k].key) && w->v[k].numeric)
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
            int m = 0, ns = series_of(w, i, kres, done_row, qs);
            for (int r = 0; r < ns; r++) {
                int q = qs[r];
                if (isfinite(y[q]) && w->rows[q].wall_s > 0 && (!ypos || y[q] > 0)) {
                    wt[m] = w->rows[q].wall_s, yv[m] = y[q];
                    snprintf(lab[m], sizeof lab[m], "%s", w->v[kres].val[w->rows[q].idx[kres]]);
                    labp[m] = lab[m];
                    m++;
                }
            }
            char slab[160];
            sweep_run_label(w, &w->rows[i], slab, sizeof slab, kres);
            plot_style st = {.label = slab, .color = 1u + (unsigned)(series++ % PLOT_PALETTE_SIZE),
                             .marker = PLOT_MARKER_CIRCLE};
            plot_line(f, wt, yv, (size_t)m, &st);
            st.label = NULL;
            plot_labels(f, wt, yv, labp, (size_t)m, &st);
        }
        free(done_row);
        snprintf(stem, sizeof stem, "%s_vs_wall", name);
        if ((rc = save_plot(f, w, stem, e)))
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
            sweep_run_label(w, &w->rows[i], lab[k], sizeof lab[k], -1);
            labp[k] = lab[k];
            k++;
        }
        plot_labels(f, wt, yv, labp, (size_t)k, NULL);
        snprintf(stem, sizeof stem, "%s_vs_wall", name);
        if ((rc = save_plot(f, w, stem, e)))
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
        snprintf(title, sizeof title, "%s against %s", name, sweep_short_key(w, k));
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
            int m = 0, ns = series_of(w, i, k, done_row, qs);
            for (int r = 0; r < ns; r++) {
                int q = qs[r], j = w->rows[q].idx[k];
                if (isfinite(y[q]) && (!ylog || y[q] > 0)) {
                    xv[m] = v->numeric ? v->num[j] : (double)j;
                    yv[m] = y[q];
                    snprintf(lab[m], sizeof lab[m], "%s", v->val[j]);
                    labp[m] = lab[m];
                    m++;
                }
            }
            char slab[160];
            sweep_run_label(w, &w->rows[i], slab, sizeof slab, k);
            plot_style st = {.label = w->nvary > 1 ? slab : NULL, .marker = PLOT_MARKER_CIRCLE};
            plot_line(f, xv, yv, (size_t)m, &st);
            if (!v->numeric)
                plot_labels(f, xv, yv, labp, (size_t)m, &st);
        }
        free(done_row);
        char sk[128];
        snprintf(sk, sizeof sk, "%s", sweep_short_key(w, k));
        snprintf(stem, sizeof stem, "%s_vs_%s", name, sk);
        if ((rc = save_plot(f, w, stem, e)))
            goto done;
    }
done:
    free(wt), free(xv), free(yv), free(lab), free(labp), free(qs);
    return rc;
}

err_code sweep_write_plots(const sweep *w, err_t *e)
{
    char dir[1100];
    snprintf(dir, sizeof dir, "%s/plots", w->out);
    err_code rc = outfile_mkdirs(dir, e);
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

