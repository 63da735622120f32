/* figures.c: the analysis figure panels (docs/model.md §11 items 3, 4, 6, 7, 8, 9) as PNG and PDF. */
#include "figures.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "plot.h"

/* Saves the figure f, or the grid g when f is NULL, as DIR/NAME.png and .pdf and destroys it;
 * ERR_PLOT naming it when saving failed. */
static err_code save_as(plot_fig *f, plot_grid *g, const char *dir, const char *name, err_t *e)
{
    char stem[1200];
    snprintf(stem, sizeof stem, "%s/%s", dir, name);
    plot_err pe;
    plot_code pc = f ? plot_save(f, stem, PLOT_PNG | PLOT_PDF, &pe) : plot_grid_save(g, stem, PLOT_PNG | PLOT_PDF, &pe);
    if (f)
        plot_destroy(f);
    else
        plot_grid_destroy(g);
    if (pc != PLOT_ERR_OK)
        return err_set(e, ERR_PLOT, "%s: %s (%s)", name, pe.msg, plot_err_name(pc));
    return ERR_OK;
}

err_code figures_save(plot_fig *f, const char *dir, const char *name, err_t *e)
{
    if (!f)
        return err_set(e, ERR_NOMEM, "cannot create figure %s", name);
    return save_as(f, NULL, dir, name, e);
}

static err_code fig_pattern(const analysis_t *a, const analysis_input *in, const char *dir, err_t *e)
{
    const lattice_t *lat = &in->lat;
    double L = lat->size, H = lat->height;
    int W = a->pat_w, Wy = a->pat_h; /* the pixels' fragments, from analysis_run */
    if (!a->pat_label || W <= 0 || Wy <= 0)
        return err_set(e, ERR_INTERNAL, "the fragment pattern was not labelled (analysis_opts.no_pattern)");
    uint8_t *img = malloc((size_t)W * (size_t)Wy * 3);
    if (!img)
        return err_set(e, ERR_NOMEM, "cannot allocate the pattern raster");
    for (int py = 0; py < Wy; py++)
        for (int px = 0; px < W; px++) {
            uint8_t *p = &img[3 * ((size_t)py * (size_t)W + (size_t)px)];
            long l = a->pat_label[(size_t)py * (size_t)W + (size_t)px];
            if (l < 0)
                p[0] = p[1] = p[2] = 255;
            else if (a->frag.area[l] < a->A_min * (1.0 - 1e-12))
                p[0] = p[1] = p[2] = 200;
            else
                plot_category_rgb((unsigned)l, p);
        }
    char title[256];
    snprintf(title, sizeof title, "%s: %zu fragments >= %.3g mm^{2} at 2 t c_{r} / L = %.3g", in->name,
             a->retained, a->A_min * 1e6, a->tn);
    plot_desc d = {.width = 360, .height = 360, .title = title, .xlabel = "x (mm)",
                   .ylabel = "y (mm)", .equal_aspect = true, .tight = true,
                   .xmin = -0.5 * L * 1e3, .xmax = 0.5 * L * 1e3, .ymin = -0.5 * H * 1e3,
                   .ymax = 0.5 * H * 1e3};
    plot_fig *f = plot_create(&d);
    if (f)
        plot_image(f, img, W, Wy, -0.5 * L * 1e3, -0.5 * H * 1e3, 0.5 * L * 1e3, 0.5 * H * 1e3);
    free(img);
    return figures_save(f, dir, "fig3_pattern", e);
}

static err_code fig_distribution(const analysis_t *a, const analysis_input *in, const char *dir,
                                 bool normalised, err_t *e)
{
    size_t n = a->retained;
    double *A = malloc((n + 1) * sizeof *A), *P = malloc((n + 1) * sizeof *P);
    if (!A || !P) {
        free(A);
        free(P);
        return err_set(e, ERR_NOMEM, "cannot allocate a distribution");
    }
    size_t m = fragment_cumulative(a->areas, n, A, P);
    double scale = normalised ? 1.0 / a->fit.A_mean : 1e6;
    for (size_t k = 0; k < m; k++)
        A[k] *= scale;
    plot_desc d = {.title = in->name,
                   .xlabel = normalised ? "A / A_{mean}" : "fragment area A (mm^{2})",
                   .ylabel = "P (fraction of fragments with area >= A)", .yscale = PLOT_LOG10,
                   .grid = true};
    plot_fig *f = plot_create(&d);
    if (f) {
        plot_points(f, A, P, m, &(plot_style){.label = "simulation", .marker_open = true});
        if (a->fit_ok && m > 0) {
            double x[2] = {0, A[m - 1]}, y[2];
            for (int k = 0; k < 2; k++)
                y[k] = a->fit.alpha * exp(-a->fit.b * x[k] / scale);
            char lab[160];
            if (normalised) /* the axis is A / A_mean: b A_mean is the exponent's factor */
                snprintf(lab, sizeof lab, "%.3g exp(-%.3g A / A_{mean}), R^{2} = %.3f", a->fit.alpha,
                         a->fit.b * a->fit.A_mean, a->fit.R2);
            else
                snprintf(lab, sizeof lab, "%.3g exp(-%.3g A / mm^{2}), R^{2} = %.3f", a->fit.alpha,
                         a->fit.b / 1e6, a->fit.R2);
            plot_line(f, x, y, 2, &(plot_style){.label = lab, .color = PLOT_VERMILLION});
        }
        char note[160];
        snprintf(note, sizeof note, "%zu fragments, A_{mean} = %.3g mm^{2}", n, a->fit.A_mean * 1e6);
        plot_note(f, 0.04, 0.08, note);
    }
    free(A);
    free(P);
    return figures_save(f, dir, normalised ? "fig9_collapse" : "fig3_area_distribution", e);
}

static err_code fig_nc(const analysis_t *a, const analysis_input *in, const char *dir, err_t *e)
{
    double *x = malloc(a->nr * sizeof *x), *y = malloc(a->nr * sizeof *y);
    if (!x || !y) {
        free(x);
        free(y);
        return err_set(e, ERR_NOMEM, "cannot allocate N_c");
    }
    for (size_t k = 0; k < a->nr; k++) {
        x[k] = 2 * a->r[k] / in->lat.size;
        y[k] = a->nc[k];
    }
    plot_desc d = {.title = in->name, .xlabel = "2 r / L", .ylabel = "N_{c} (fragments crossed)",
                   .grid = true, .xmin = 0, .xmax = 1};
    plot_fig *f = plot_create(&d);
    if (f)
        plot_line(f, x, y, a->nr, &(plot_style){.label = in->name, .marker = PLOT_MARKER_CIRCLE});
    free(x);
    free(y);
    return figures_save(f, dir, "fig4_Nc", e);
}

static err_code fig_energy(const analysis_input *in, const char *dir, err_t *e)
{
    size_t n = in->nseries;
    double *t = malloc((n + 1) * sizeof *t), *y = malloc((n + 1) * 7 * sizeof *y);
    if (!t || !y) {
        free(t);
        free(y);
        return err_set(e, ERR_NOMEM, "cannot allocate the energy series");
    }
    for (size_t k = 0; k < n; k++) {
        const series_rec *s = &in->series[k];
        t[k] = s->tn;
        double v[7] = {s->U, s->U_spring, s->K, s->W_drive, s->W_damp, s->E_broken, s->W_faces};
        for (int q = 0; q < 7; q++)
            y[(size_t)q * n + k] = v[q];
    }
    static const char *lab[7] = {"U (residual elastic)", "U_{spring}", "kinetic K", "work of the drive",
                                 "damping", "carried off by broken bonds", "work of crack-face loads"};
    /* A log axis: K and the crack-face work reach 1e5 J/m in the study reading, where the
     * crack-face loads keep pushing the broken faces apart, while U and U_spring stay near
     * 1e1-1e3 J/m; on a linear axis those lie flat on zero.  Values <= 0 are left out. */
    char cap[200];
    double kmax = 0, wmax = 0, top = 1;
    for (size_t k = 0; k < n; k++) {
        kmax = fmax(kmax, in->series[k].K), wmax = fmax(wmax, in->series[k].W_faces);
        for (int q = 0; q < 7; q++)
            top = fmax(top, y[(size_t)q * n + k]);
    }
    if (wmax > 0.5 * kmax && wmax > 0)
        snprintf(cap, sizeof cap, "log axis, from 0.1 J/m: the crack-face loads' work (%.2g J/m) feeds the "
                 "kinetic energy (%.2g J/m)", wmax, kmax);
    else
        snprintf(cap, sizeof cap, "log axis, from 0.1 J/m: the kinetic energy reaches %.2g J/m", kmax);
    plot_desc d = {.title = in->name, .xlabel = "2 t c_{r} / L", .ylabel = "energy (J/m)",
                   .grid = true, .legend = PLOT_LEGEND_OUTSIDE, .width = 540, .yscale = PLOT_LOG10,
                   .ymin = 0.1, .ymax = pow(10, ceil(log10(top))), .caption = cap};
    plot_fig *f = plot_create(&d);
    for (int q = 0; q < 7 && f; q++)
        plot_line(f, t, y + (size_t)q * n, n,
                  &(plot_style){.label = lab[q], .dash = q >= 2 ? PLOT_DASHED : PLOT_SOLID});
    free(t);
    free(y);
    return figures_save(f, dir, "fig6_energy", e);
}

static err_code fig_path(const analysis_t *a, const analysis_input *in, const char *dir, err_t *e)
{
    const crack_net *net = &a->net;
    size_t n = net->n;
    double *x = malloc((n + 1) * sizeof *x), *y = malloc((n + 1) * sizeof *y);
    double *mx = malloc((n + 1) * sizeof *mx), *my = malloc((n + 1) * sizeof *my);
    if (!x || !y || !mx || !my) {
        free(x), free(y), free(mx), free(my);
        return err_set(e, ERR_NOMEM, "cannot allocate the crack path");
    }
    size_t nc = 0, nm = 0;
    long c0 = a->seq_chain;
    if (c0 >= 0) {
        const crack_chain *ch = &net->chains[c0];
        for (size_t k = 0; k < ch->count; k++) {
            size_t m = net->order[ch->first + k];
            crack_bond_xy(net, m, &x[nc], &y[nc]);
            x[nc] *= 1e3, y[nc++] *= 1e3;
        }
        for (size_t m = 0; m < n; m++)
            if (net->micro[m] >= 0 && net->chain[m] == c0)
                crack_bond_xy(net, m, &mx[nm], &my[nm]), mx[nm] *= 1e3, my[nm++] *= 1e3;
    }
    char title[400];
    snprintf(title, sizeof title, "%s: chain %ld, %zu micro-branch bonds", in->name, c0, nm);
    plot_desc d = {.width = 360, .height = 360, .title = title, .xlabel = "x (mm)", .ylabel = "y (mm)",
                   .equal_aspect = true, .grid = true};
    plot_fig *f = plot_create(&d);
    if (f) {
        plot_points(f, mx, my, nm, &(plot_style){.label = "micro-branches", .color = PLOT_VERMILLION,
                                                  .marker_size = 2.5});
        plot_line(f, x, y, nc, &(plot_style){.label = "crack chain", .color = PLOT_BLACK, .line_width = 1.5,
                                             .on_top = true});
        double bx[5] = {a->window[0], a->window[2], a->window[2], a->window[0], a->window[0]};
        double by[5] = {a->window[1], a->window[1], a->window[3], a->window[3], a->window[1]};
        for (int k = 0; k < 5; k++)
            bx[k] *= 1e3, by[k] *= 1e3;
        plot_line(f, bx, by, 5, &(plot_style){.label = "sequence window", .color = PLOT_BLUE,
                                               .dash = PLOT_DASHED});
    }
    err_code rc = figures_save(f, dir, "fig7_crack_path", e);

    /* the bond-level sequence in the window */
    char **txt = calloc(a->nseq + 1, sizeof *txt);
    size_t ni = 0, no = 0;
    double *ox = mx, *oy = my;
    if (!rc && txt) {
        for (size_t k = 0; k < a->nseq; k++) {
            size_t m = a->seq[k].m;
            txt[k] = malloc(16);
            if (txt[k])
                snprintf(txt[k], 16, "%d", a->seq[k].label);
            crack_bond_xy(net, m, &x[k], &y[k]), x[k] *= 1e3, y[k] *= 1e3;
            if (a->seq[k].out_of_order)
                ox[no] = x[k], oy[no++] = y[k];
            ni++;
        }
        snprintf(title, sizeof title, "%s: failure order, %zu bonds (%zu out of order)", in->name, ni, no);
        /* room for the labels, which stand right of their bonds */
        double ww = (a->window[2] - a->window[0]) * 1e3, wh = (a->window[3] - a->window[1]) * 1e3;
        plot_desc d2 = {.width = 540, .height = 540, .font_size = 7, .title = title, .xlabel = "x (mm)",
                        .ylabel = "y (mm)", .equal_aspect = true,
                        .xmin = a->window[0] * 1e3 - 0.04 * ww, .xmax = a->window[2] * 1e3 + 0.1 * ww,
                        .ymin = a->window[1] * 1e3 - 0.04 * wh, .ymax = a->window[3] * 1e3 + 0.04 * wh};
        plot_fig *g = plot_create(&d2);
        if (g) {
            plot_labels(g, x, y, (const char *const *)txt, ni,
                        &(plot_style){.label = "broken bond (label: order)", .color = PLOT_BLACK,
                                      .marker_size = 2});
            plot_points(g, ox, oy, no, &(plot_style){.label = "out of order", .color = PLOT_VERMILLION,
                                                      .marker_size = 6, .marker_open = true});
        }
        rc = figures_save(g, dir, "fig7_sequence", e);
    }
    if (txt)
        for (size_t k = 0; k < a->nseq; k++)
            free(txt[k]);
    free(txt);
    free(x), free(y), free(mx), free(my);
    return rc;
}

static err_code fig_speed(const analysis_t *a, const analysis_input *in, const char *dir, err_t *e)
{
    err_code rc = ERR_OK;
    for (size_t k = 0; k < a->nsel && !rc; k++) {
        char title[320], name[64];
        snprintf(title, sizeof title, "%s: chain %ld (%zu bonds)", in->name, a->sel[k],
                 a->net.chains[a->sel[k]].count);
        const struct {
            const crack_speed *s;
            size_t n;
            const char *lab;
            int kind;
        } tr[3] = {{a->sp_single[k], a->n_single[k], "single bond", 0},
                   {a->sp_window[k], a->n_window[k], "sliding window", 1},
                   {a->sp_tip[k], a->n_tip[k], "connected tip", 2}};
        /* the range is fixed: the caption says how many speeds lie outside it */
        size_t out = 0, all = 0;
        for (int q = 0; q < 3; q++)
            for (size_t i = 0; i < tr[q].n; i++, all++)
                out += !(tr[q].s[i].v >= -2 && tr[q].s[i].v <= 3);
        char cap[160];
        snprintf(cap, sizeof cap, "%zu of %zu speeds lie outside -2 to 3 and are not drawn (same-step pairs: inf)",
                 out, all);
        plot_desc d = {.title = title, .xlabel = "2 t c_{r} / L", .ylabel = "v / c_{r}",
                       .grid = true, .ymin = -2, .ymax = 3, .legend = PLOT_LEGEND_OUTSIDE, .width = 480,
                       .caption = cap};
        plot_fig *f = plot_create(&d);
        for (int q = 0; q < 3 && f; q++) {
            double *x = malloc((tr[q].n + 1) * sizeof *x), *y = malloc((tr[q].n + 1) * sizeof *y);
            if (!x || !y) {
                free(x), free(y);
                continue;
            }
            for (size_t i = 0; i < tr[q].n; i++)
                x[i] = tr[q].s[i].tn, y[i] = tr[q].s[i].v;
            /* single and windowed speeds follow the chain, whose break times need not
             * increase, so they are drawn as points; the connected tip only advances */
            if (tr[q].kind < 2)
                plot_points(f, x, y, tr[q].n,
                            &(plot_style){.label = tr[q].lab,
                                          .color = tr[q].kind == 0 ? PLOT_GRAY : PLOT_BLUE,
                                          .marker_size = tr[q].kind == 0 ? 2.5 : 3.5,
                                          .marker_open = tr[q].kind == 0});
            else
                plot_line(f, x, y, tr[q].n,
                          &(plot_style){.label = tr[q].lab,
                                        .color = tr[q].kind == 1 ? PLOT_BLUE : PLOT_GREEN});
            free(x), free(y);
        }
        if (f) {
            plot_hline(f, 1.0, "c_{r}", NULL);
            plot_hline(f, 0.7, "0.7 c_{r}", NULL);
            plot_hline(f, 0.0, NULL, &(plot_style){.color = PLOT_BLACK, .line_width = 0.5});
        }
        snprintf(name, sizeof name, k == 0 ? "fig8_crack_speed" : "fig8_crack_speed_%zu", k + 1);
        rc = figures_save(f, dir, name, e);
    }
    return rc;
}

/* The least-squares tip speeds of the farthest primary tracks (src/tips.h), each with its
 * standard-error band, and the c_r, c_s and 0.7 c_r levels. */
static err_code fig_traces(const analysis_t *a, const analysis_input *in, const char *dir, err_t *e)
{
    material_props mp;
    err_t me;
    double cs_over_cr = material_derive(&in->scene.material, &mp, &me) == ERR_OK ? mp.cs / mp.cr : NAN;
    char title[320];
    snprintf(title, sizeof title, "%s: crack-tip speeds, least squares over %.3g a / c_{r} (%.2f of 2 t c_{r} / L)",
             in->name, tips_window(&a->tips) * in->cr / in->lat.a, tips_window(&a->tips) * a->tips.tn_per_s);
    double vmax = 1.3;
    for (size_t k = 0; k < a->ntip && k < 6; k++)
        for (size_t q = 0; q < a->n_tip_sp[k]; q++)
            vmax = fmax(vmax, a->tip_sp[k][q].v + a->tip_sp[k][q].u);
    plot_desc d = {.title = title, .xlabel = "2 t c_{r} / L", .ylabel = "v / c_{r}", .grid = true,
                   .ymin = 0, .ymax = ceil(10 * fmin(vmax, 3.0)) / 10, .legend = PLOT_LEGEND_OUTSIDE,
                   .width = 560};
    plot_fig *f = plot_create(&d);
    static const unsigned col[6] = {PLOT_BLUE, PLOT_ORANGE, PLOT_GREEN, PLOT_VERMILLION, PLOT_SKY, PLOT_PURPLE};
    size_t nshow = a->ntip < 6 ? a->ntip : 6;
    for (size_t k = 0; k < nshow && f; k++) {
        size_t n = a->n_tip_sp[k];
        double *x = malloc((n + 1) * sizeof *x), *y = malloc((n + 1) * sizeof *y);
        double *lo = malloc((n + 1) * sizeof *lo), *hi = malloc((n + 1) * sizeof *hi);
        if (!x || !y || !lo || !hi) {
            free(x), free(y), free(lo), free(hi);
            plot_destroy(f);
            return err_set(e, ERR_NOMEM, "cannot allocate the speed traces");
        }
        for (size_t q = 0; q < n; q++) {
            const tip_speed *s = &a->tip_sp[k][q];
            x[q] = s->tn, y[q] = s->v, lo[q] = s->v - s->u, hi[q] = s->v + s->u;
        }
        const tip_track *tr = &a->tips.tr[a->tip[k]];
        char lab[96];
        if (tr->parent >= 0)
            snprintf(lab, sizeof lab, "tip %ld (branch of %ld), %.1f mm", a->tip[k], tr->parent, tr->d * 1e3);
        else
            snprintf(lab, sizeof lab, "tip %ld, %.1f mm", a->tip[k], tr->d * 1e3);
        /* one line per run of consecutive steps: a gap is where no window gave a speed */
        double gap = 1.5 * a->tips.dt * a->tips.tn_per_s;
        for (size_t q0 = 0, q1; q0 < n; q0 = q1) {
            for (q1 = q0 + 1; q1 < n && x[q1] - x[q1 - 1] <= gap; q1++)
                ;
            size_t m = q1 - q0;
            plot_line(f, x + q0, lo + q0, m, &(plot_style){.color = col[k], .line_width = 0.5, .dash = PLOT_DOTTED});
            plot_line(f, x + q0, hi + q0, m, &(plot_style){.color = col[k], .line_width = 0.5, .dash = PLOT_DOTTED});
            plot_line(f, x + q0, y + q0, m,
                      &(plot_style){.label = q0 ? NULL : lab, .color = col[k], .line_width = 1.5});
        }
        free(x), free(y), free(lo), free(hi);
    }
    if (f) {
        plot_hline(f, 1.0, "c_{r}", &(plot_style){.color = PLOT_BLACK, .line_width = 0.75});
        if (isfinite(cs_over_cr))
            plot_hline(f, cs_over_cr, "c_{s}", &(plot_style){.color = PLOT_BLACK, .line_width = 0.75,
                                                          .dash = PLOT_DASHED});
        plot_hline(f, 0.7, "0.7 c_{r}", &(plot_style){.color = PLOT_GRAY, .line_width = 0.75,
                                                      .dash = PLOT_DASHED});
        if (!nshow)
            plot_note(f, 0.3, 0.5, "no primary crack tip reached 10 a");
        else
            plot_note(f, 0.02, 0.10, "dotted: \xc2\xb1 one standard error; window up to 4\xc3\x97 wider for a slow tip");
    }
    return figures_save(f, dir, "crack_speed_traces", e);
}

static err_code fig_history(const analysis_t *a, const analysis_input *in, const char *dir, err_t *e)
{
    size_t n = a->nhist;
    double *t = malloc((n + 1) * sizeof *t), *y = malloc((n + 1) * sizeof *y);
    if (!t || !y) {
        free(t), free(y);
        return err_set(e, ERR_NOMEM, "cannot allocate the fragment history");
    }
    for (size_t k = 0; k < n; k++)
        t[k] = a->hist_tn[k], y[k] = (double)a->hist_retained[k];
    plot_desc d = {.title = in->name, .xlabel = "2 t c_{r} / L",
                   .ylabel = "fragments (area >= A_{min})", .grid = true,
                   .xmin = 0, .xmax = n > 0 ? t[n - 1] : 0}; /* to the last break, not beyond */
    plot_fig *f = plot_create(&d);
    if (f)
        plot_step(f, t, y, n, &(plot_style){.label = in->name});
    free(t), free(y);
    return figures_save(f, dir, "fragments_vs_time", e);
}

err_code figures_run(const analysis_t *a, const analysis_input *in, const char *dir, err_t *e)
{
    err_code rc;
    if ((rc = fig_pattern(a, in, dir, e)) || (rc = fig_distribution(a, in, dir, false, e)) ||
        (rc = fig_nc(a, in, dir, e)) || (rc = fig_energy(in, dir, e)) || (rc = fig_path(a, in, dir, e)) ||
        (rc = fig_speed(a, in, dir, e)) || (rc = fig_traces(a, in, dir, e)) ||
        (rc = fig_history(a, in, dir, e)))
        return rc;
    if (a->fit_ok)
        rc = fig_distribution(a, in, dir, true, e);
    return rc;
}

err_code figures_compare(const analysis_t *const *runs, const analysis_input *const *ins, size_t n,
                         const fragment_line *line, const char *dir, err_t *e)
{
    err_code rc;
    /* N_c overlay */
    plot_desc dn = {.title = "radial fragment count", .xlabel = "2 r / L",
                    .ylabel = "N_{c} (fragments crossed)", .grid = true, .xmin = 0, .xmax = 1};
    plot_fig *f = plot_create(&dn);
    for (size_t k = 0; k < n && f; k++) {
        const analysis_t *a = runs[k];
        double x[256], y[256];
        size_t m = a->nr < 256 ? a->nr : 256;
        for (size_t q = 0; q < m; q++)
            x[q] = 2 * a->r[q] / ins[k]->lat.size, y[q] = a->nc[q];
        plot_line(f, x, y, m, &(plot_style){.label = ins[k]->name, .marker = PLOT_MARKER_CIRCLE});
    }
    if ((rc = figures_save(f, dir, "fig4_Nc_runs", e)))
        return rc;
    /* U(t) overlay */
    plot_desc de = {.title = "stored elastic energy", .xlabel = "2 t c_{r} / L", .ylabel = "U (J/m)",
                    .grid = true};
    f = plot_create(&de);
    for (size_t k = 0; k < n && f; k++) {
        size_t m = ins[k]->nseries;
        double *x = malloc((m + 1) * sizeof *x), *y = malloc((m + 1) * sizeof *y);
        if (x && y) {
            for (size_t q = 0; q < m; q++)
                x[q] = ins[k]->series[q].tn, y[q] = ins[k]->series[q].U;
            plot_line(f, x, y, m, &(plot_style){.label = ins[k]->name});
        }
        free(x), free(y);
    }
    if ((rc = figures_save(f, dir, "fig6_energy_runs", e)))
        return rc;
    /* collapse with the 1/b against A_mean inset */
    plot_desc dc = {.title = "collapse of the area distributions", .xlabel = "A / A_{mean}",
                    .ylabel = "P (fraction with area >= A)", .yscale = PLOT_LOG10, .grid = true,
                    .legend = PLOT_LEGEND_LOWER_LEFT};
    f = plot_create(&dc);
    double bx[64], by[64];
    size_t nbp = 0;
    for (size_t k = 0; k < n && f; k++) {
        const analysis_t *a = runs[k];
        if (!a->fit_ok)
            continue;
        double *A = malloc((a->retained + 1) * sizeof *A), *P = malloc((a->retained + 1) * sizeof *P);
        if (A && P) {
            size_t m = fragment_cumulative(a->areas, a->retained, A, P);
            for (size_t q = 0; q < m; q++)
                A[q] /= a->fit.A_mean;
            plot_points(f, A, P, m, &(plot_style){.label = ins[k]->name, .marker_open = true,
                                                   .marker_size = 3});
        }
        free(A), free(P);
        if (nbp < 64)
            bx[nbp] = a->fit.A_mean * 1e6, by[nbp++] = 1e6 / a->fit.b;
    }
    if (f) {
        plot_desc di = {.xlabel = "A_{mean} (mm^{2})", .ylabel = "1/b (mm^{2})", .font_size = 7};
        plot_fig *in_ = plot_inset(f, 0.55, 0.55, 0.97, 0.97, &di);
        if (in_) {
            plot_points(in_, bx, by, nbp, NULL);
            if (line && isfinite(line->slope) && nbp > 1) {
                double lo = bx[0], hi = bx[0];
                for (size_t q = 1; q < nbp; q++)
                    lo = fmin(lo, bx[q]), hi = fmax(hi, bx[q]);
                double lx[2] = {lo, hi}, ly[2] = {line->intercept + line->slope * lo,
                                                  line->intercept + line->slope * hi};
                plot_line(in_, lx, ly, 2, &(plot_style){.color = PLOT_VERMILLION});
                char note[96];
                snprintf(note, sizeof note, "slope %.3g", line->slope);
                plot_note(in_, 0.05, 0.95, note);
            }
        }
    }
    return figures_save(f, dir, "fig9_collapse_runs", e);
}

err_code figures_energy_runs(const analysis_input *const *ins, size_t n, const char *dir, const char *name,
                             err_t *e)
{
    /* U, the stored residual energy, beside U_spring, the energy of the total strain: the
     * study's curves behave like the latter (docs/model.md §7), so the two are shown together */
    plot_desc d[2] = {{.title = "stored elastic energy U", .xlabel = "2 t c_{r} / L", .ylabel = "U (J/m)",
                       .grid = true},
                      {.title = "spring energy U_{spring}", .xlabel = "2 t c_{r} / L",
                       .ylabel = "U_{spring} (J/m)", .grid = true}};
    plot_grid *g = plot_grid_create(1, 2, d);
    if (!g)
        return err_set(e, ERR_NOMEM, "cannot create figure %s", name);
    for (size_t k = 0; k < n; k++) {
        size_t m = ins[k]->nseries;
        double *x = malloc((m + 1) * sizeof *x), *u = malloc((m + 1) * sizeof *u),
               *us = malloc((m + 1) * sizeof *us);
        if (x && u && us) {
            for (size_t q = 0; q < m; q++)
                x[q] = ins[k]->series[q].tn, u[q] = ins[k]->series[q].U, us[q] = ins[k]->series[q].U_spring;
            plot_line(plot_grid_panel(g, 0), x, u, m, &(plot_style){.label = ins[k]->name});
            plot_line(plot_grid_panel(g, 1), x, us, m, &(plot_style){.label = ins[k]->name});
        }
        free(x), free(u), free(us);
    }
    return save_as(NULL, g, dir, name, e);
}
