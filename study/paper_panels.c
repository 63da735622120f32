/* paper_panels.c: the items of `rupert paper`: each figure panel as PNG and PDF with its CSV,
 * the two movies and the summary table, from the cases' run folders (docs/paper.md). */
#define _XOPEN_SOURCE 700
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "derive.h"
#include "eigen.h"
#include "figures.h"
#include "frames.h"
#include "lattice.h"
#include "outfile.h"
#include "paper_int.h"
#include "plot.h"
#include "result.h"
#include "snap.h"

static err_code load_case(paper *p, int k, err_t *e)
{
    if (p->loaded[k])
        return ERR_OK;
    err_code rc = analysis_load(p->cdir[k], &p->in[k], e);
    if (rc)
        return rc;
    analysis_opts ao = {0};
    if ((rc = analysis_run(&p->in[k], &ao, &p->an[k], e))) {
        analysis_input_free(&p->in[k]);
        return rc;
    }
    snprintf(p->in[k].name, sizeof p->in[k].name, "case %d", k + 1);
    p->loaded[k] = true;
    return ERR_OK;
}

/* Copies CASE_DIR/FROM.{ext...} to DIR/TO.{ext...} for each extension in exts ("png,pdf"). */
static err_code take(const paper *p, int k, const char *from, const char *to, const char *exts, err_t *e)
{
    char list[64];
    snprintf(list, sizeof list, "%s", exts);
    for (char *x = strtok(list, ","); x; x = strtok(NULL, ",")) {
        char a[1300], b[1300];
        snprintf(a, sizeof a, "%s/%s.%s", p->cdir[k], from, x);
        snprintf(b, sizeof b, "%s/%s.%s", p->dir, to, x);
        err_code rc = paper_copy(a, b, e);
        if (rc)
            return rc;
    }
    return ERR_OK;
}

static FILE *open_csv(const paper *p, const char *name, err_t *e)
{
    char path[1200];
    snprintf(path, sizeof path, "%s/%s.csv", p->dir, name);
    return outfile_open(path, e);
}

static err_code close_csv(const paper *p, FILE *f, const char *name, err_t *e)
{
    char path[1200];
    snprintf(path, sizeof path, "%s/%s.csv", p->dir, name);
    return outfile_close(f, path, e);
}

/* fig1: case 2's GL panel, its PDF, and the stress along the row through the centre. */
static err_code panel_fig1(paper *p, err_t *e)
{
    const char *name = "fig1_residual_stress";
    err_code rc = take(p, 1, name, name, "png", e);
    char png[1200], pdf[1200], h5[1200];
    snprintf(png, sizeof png, "%s/%s.png", p->dir, name);
    snprintf(pdf, sizeof pdf, "%s/%s.pdf", p->dir, name);
    if (rc || (rc = paper_png_to_pdf(png, pdf, e)))
        return rc;
    snprintf(h5, sizeof h5, "%s/static.h5", p->cdir[1]);
    lattice_t lat;
    if ((rc = lattice_create(&lat, &p->sc[1], e)))
        return rc;
    float *smax = malloc(lat.n * sizeof *smax), *smin = malloc(lat.n * sizeof *smin);
    if (!smax || !smin)
        rc = err_set(e, ERR_NOMEM, "fig1: %zu nodes", lat.n);
    if (!rc && !(rc = snap_read(h5, "static/sigma_max", SNAP_F32, smax, lat.n, e)))
        rc = snap_read(h5, "static/sigma_min", SNAP_F32, smin, lat.n, e);
    FILE *f = rc ? NULL : open_csv(p, name, e);
    if (!rc && !f)
        rc = e->code;
    if (f) {
        derived_t der;
        derive_scene(&p->sc[1], &der, e);
        double rc2 = der.rho_cr2;
        int best = 0;
        for (int r = 0; r < lat.nrows; r++)
            if (fabs(lat.y[lat.row_start[r]]) < fabs(lat.y[lat.row_start[best]]))
                best = r;
        fprintf(f, "x_mm,y_mm,sigma_max_MPa,sigma_min_MPa,sigma_max_over_rho_cr2\n");
        for (size_t i = lat.row_start[best]; i < lat.row_start[best + 1]; i++) {
            double px, py;
            lattice_to_plate(&lat, lat.x[i], lat.y[i], &px, &py);
            fprintf(f, "%.5f,%.5f,%.6g,%.6g,%.6g\n", px * 1e3, py * 1e3, smax[i] * 1e-6, smin[i] * 1e-6,
                    smax[i] / rc2);
        }
        rc = close_csv(p, f, name, e);
    }
    free(smax), free(smin);
    lattice_destroy(&lat);
    return rc;
}

/* fig2: e(r) of cases 6, 5, 2 (m = 2, 3, 5), computed from each case's own profile. */
static err_code panel_fig2(paper *p, err_t *e)
{
    const char *name = "fig2_eigenstrain_profiles";
    static const int cases[3] = {6, 5, 2};
    enum { NP = 201 };
    double L = p->sc[1].plate.size, x[NP], y[3][NP];
    eigen_profile pr[3];
    for (int q = 0; q < 3; q++)
        pr[q] = eigen_profile_of(&p->sc[cases[q] - 1]);
    /* out to the plate corner, 2 r / L = sqrt 2 */
    for (int i = 0; i < NP; i++) {
        x[i] = sqrt(2.0) * i / (NP - 1);
        for (int q = 0; q < 3; q++)
            y[q][i] = pr[q].fn(&pr[q], 0.5 * x[i] * L) * 1e3;
    }
    FILE *f = open_csv(p, name, e);
    if (!f)
        return e->code;
    fprintf(f, "two_r_over_L,r_mm,e_case6,e_case5,e_case2\n");
    for (int i = 0; i < NP; i++)
        fprintf(f, "%.6f,%.6f,%.8g,%.8g,%.8g\n", x[i], 0.5 * x[i] * L * 1e3, y[0][i] * 1e-3,
                y[1][i] * 1e-3, y[2][i] * 1e-3);
    err_code rc = close_csv(p, f, name, e);
    if (rc)
        return rc;
    plot_desc d = {.title = "eigenstrain profiles", .xlabel = "2 r / L", .ylabel = "e(r) (10^{-3})",
                   .grid = true, .xmin = 0, .xmax = 1.5, .legend = PLOT_LEGEND_LOWER_RIGHT};
    plot_fig *g = plot_create(&d);
    static const plot_dash dash[3] = {PLOT_DOTTED, PLOT_DASHED, PLOT_SOLID};
    for (int q = 0; q < 3 && g; q++) {
        char lab[96];
        snprintf(lab, sizeof lab, "case %d: m = %g", cases[q], p->sc[cases[q] - 1].prestress.m);
        plot_line(g, x, y[q], NP, &(plot_style){.label = lab, .dash = dash[q]});
    }
    if (g) {
        plot_vline(g, 1.0, "plate edge", NULL);
        plot_vline(g, sqrt(2.0), "corner", NULL);
    }
    return figures_save(g, p->dir, name, e);
}

static err_code panel_fig3(paper *p, err_t *e)
{
    err_code rc = ERR_OK;
    for (int k = 0; k < 2 && !rc; k++) {
        char to[96];
        snprintf(to, sizeof to, "fig3_pattern_case%d", k + 1);
        if (!(rc = take(p, k, "analysis/fig3_pattern", to, "png,pdf", e))) {
            char a[1300], b[1300];
            snprintf(a, sizeof a, "%s/analysis/fragments.csv", p->cdir[k]);
            snprintf(b, sizeof b, "%s/%s.csv", p->dir, to);
            rc = paper_copy(a, b, e);
        }
        snprintf(to, sizeof to, "fig3_area_distribution_case%d", k + 1);
        if (!rc)
            rc = take(p, k, "analysis/fig3_area_distribution", to, "png,pdf,csv", e);
    }
    return rc;
}

/* The overlays of several runs (figures_compare) for the cases in mask, drawn in a scratch
 * folder and renamed to the panel names. */
static err_code compare(paper *p, unsigned mask, const char *const *from, const char *const *to, int n,
                        err_t *e)
{
    const analysis_t *ra[NCASE];
    const analysis_input *ri[NCASE];
    size_t m = 0;
    err_code rc = ERR_OK;
    for (int k = 0; k < NCASE && !rc; k++)
        if (mask & CASE(k + 1) && !(rc = load_case(p, k, e)))
            ra[m] = &p->an[k], ri[m++] = &p->in[k];
    if (rc)
        return rc;
    char work[1200];
    snprintf(work, sizeof work, "%s/.work/compare", p->dir);
    paper_rmtree(work);
    if ((rc = outfile_mkdirs(work, e)))
        return rc;
    fragment_line line;
    if ((rc = analysis_compare(ra, ri, m, work, &line, e)) || (rc = figures_compare(ra, ri, m, &line, work, e)))
        return rc;
    if (mask == ALL_CASES)
        p->line = line, p->have_line = true;
    for (int q = 0; q < n && !rc; q++) {
        char a[1300], b[1300];
        snprintf(a, sizeof a, "%s/%s", work, from[q]);
        snprintf(b, sizeof b, "%s/%s", p->dir, to[q]);
        if (rename(a, b) != 0)
            rc = err_set(e, ERR_IO, "cannot move %s to %s: %s", a, b, strerror(errno));
    }
    paper_rmtree(work);
    return rc;
}

static err_code panel_overlays(paper *p, const char *fig, err_t *e)
{
    static const struct {
        unsigned mask;
        const char *tag;
    } sets[3] = {{CASE(1) | CASE(2), "1_2"}, {CASE(2) | CASE(3) | CASE(4), "2_3_4"},
                 {CASE(2) | CASE(5) | CASE(6), "2_5_6"}};
    bool nc = !strcmp(fig, "fig4");
    err_code rc = ERR_OK;
    for (int s = nc ? 0 : 1; s < 3 && !rc; s++) {
        char t[3][128];
        const char *from[3], *to[3];
        static const char *ext[3] = {"png", "pdf", "csv"};
        for (int q = 0; q < 3; q++) {
            from[q] = nc ? (q == 0 ? "fig4_Nc_runs.png" : q == 1 ? "fig4_Nc_runs.pdf" : "fig4_Nc_runs.csv")
                         : (q == 0 ? "fig6_energy_runs.png" : q == 1 ? "fig6_energy_runs.pdf" : "fig6_energy_runs.csv");
            snprintf(t[q], sizeof t[q], "%s_cases_%s.%s", nc ? "fig4_Nc" : "fig6_energy", sets[s].tag, ext[q]);
            to[q] = t[q];
        }
        /* N_c: the comparison's own panel; energy: U beside U_spring */
        rc = compare(p, sets[s].mask, nc ? from : from + 2, nc ? to : to + 2, nc ? 3 : 1, e);
        if (!rc && !nc) {
            const analysis_input *ri[NCASE];
            size_t m = 0;
            for (int k = 0; k < NCASE; k++)
                if (sets[s].mask & CASE(k + 1))
                    ri[m++] = &p->in[k];
            char stem[128];
            snprintf(stem, sizeof stem, "fig6_energy_cases_%s", sets[s].tag);
            rc = figures_energy_runs(ri, m, p->dir, stem, e);
        }
    }
    return rc;
}

static err_code panel_fig4(paper *p, err_t *e) { return panel_overlays(p, "fig4", e); }
static err_code panel_fig6(paper *p, err_t *e) { return panel_overlays(p, "fig6", e); }

static err_code panel_fig9(paper *p, err_t *e)
{
    const char *from[4] = {"fig9_collapse_runs.png", "fig9_collapse_runs.pdf", "fig9_collapse.csv",
                           "fig9_inv_b_vs_Amean.csv"};
    const char *to[4] = {"fig9_collapse.png", "fig9_collapse.pdf", "fig9_collapse.csv",
                         "fig9_inv_b_vs_Amean.csv"};
    return compare(p, ALL_CASES, from, to, 4, e);
}

/* fig5: case 2's GL strip, its PDF, and the snapshots it shows. */
static err_code panel_fig5(paper *p, err_t *e)
{
    const char *name = "fig5_evolution_case2";
    err_code rc = take(p, 1, "fig5_evolution", name, "png", e);
    char png[1200], pdf[1200], h5[1200];
    snprintf(png, sizeof png, "%s/%s.png", p->dir, name);
    snprintf(pdf, sizeof pdf, "%s/%s.pdf", p->dir, name);
    if (rc || (rc = paper_png_to_pdf(png, pdf, e)) || (rc = load_case(p, 1, e)))
        return rc;
    snprintf(h5, sizeof h5, "%s/run.h5", p->cdir[1]);
    snap_info *si = NULL;
    size_t ns = 0;
    if ((rc = snap_list(h5, &si, &ns, e)))
        return rc;
    const scene_t *s = &p->sc[1];
    const analysis_input *in = &p->in[1];
    FILE *f = open_csv(p, name, e);
    if (!f) {
        free(si);
        return e->code;
    }
    fprintf(f, "tn_asked,tn,step,broken_bonds\n");
    /* fig5's snapshots, as `rupert render` picks them (frames_strip_pick) */
    size_t pick[FRAMES_STRIP_MAX];
    double target[FRAMES_STRIP_MAX];
    int want = frames_strip_pick(s, si, ns, pick, target);
    size_t broken[FRAMES_STRIP_MAX] = {0};
    break_rec *buf = malloc(ANALYSIS_BREAK_SLAB * sizeof *buf);
    rc = buf ? ERR_OK : err_set(e, ERR_NOMEM, "cannot allocate a slab of break records");
    for (size_t lo = 0; !rc && lo < in->nbreaks; lo += ANALYSIS_BREAK_SLAB) {
        size_t cnt = in->nbreaks - lo < ANALYSIS_BREAK_SLAB ? in->nbreaks - lo : ANALYSIS_BREAK_SLAB;
        if ((rc = analysis_read_breaks(in, lo, cnt, buf, e)))
            break;
        for (int k = 0; k < want; k++)
            for (size_t q = 0; q < cnt; q++)
                broken[k] += buf[q].step < si[pick[k]].step;
    }
    free(buf);
    for (int k = 0; !rc && k < want; k++) {
        size_t best = pick[k];
        fprintf(f, "%.6g,%.6f,%lld,%zu\n", target[k], si[best].tn, (long long)si[best].step, broken[k]);
    }
    free(si);
    if (rc) {
        fclose(f);
        return rc;
    }
    return close_csv(p, f, name, e);
}

static err_code panel_fig7(paper *p, err_t *e)
{
    err_code rc = take(p, 1, "analysis/fig7_crack_path", "fig7_crack_path_case2", "png,pdf,csv", e);
    if (!rc)
        rc = take(p, 1, "analysis/fig7_sequence", "fig7_sequence_case2", "png,pdf,csv", e);
    return rc;
}

/* One speed panel: the analysis drawing of the chain, and its three traces as one CSV. */
static err_code speed_panel(paper *p, int k, size_t chain, const char *to, err_t *e)
{
    err_code rc = load_case(p, k, e);
    if (rc)
        return rc;
    const analysis_t *a = &p->an[k];
    if (chain >= a->nsel)
        return err_set(e, ERR_CLI, "case %d has %zu traced chains; %s needs chain %zu", k + 1, a->nsel,
                       to, chain + 1);
    char from[64];
    snprintf(from, sizeof from, chain == 0 ? "analysis/fig8_crack_speed" : "analysis/fig8_crack_speed_%zu",
             chain + 1);
    if ((rc = take(p, k, from, to, "png,pdf", e)))
        return rc;
    FILE *f = open_csv(p, to, e);
    if (!f)
        return e->code;
    fprintf(f, "chain,series,tn,s_mm,v_over_cr\n");
    const struct {
        const char *name;
        const crack_speed *s;
        size_t n;
    } tr[3] = {{"single", a->sp_single[chain], a->n_single[chain]},
               {"window", a->sp_window[chain], a->n_window[chain]},
               {"tip", a->sp_tip[chain], a->n_tip[chain]}};
    for (int q = 0; q < 3; q++)
        for (size_t i = 0; i < tr[q].n; i++)
            fprintf(f, "%ld,%s,%.6f,%.5f,%.6g\n", a->sel[chain], tr[q].name, tr[q].s[i].tn,
                    tr[q].s[i].s * 1e3, tr[q].s[i].v);
    return close_csv(p, f, to, e);
}

static err_code panel_fig8(paper *p, err_t *e)
{
    err_code rc = speed_panel(p, 1, 0, "fig8_crack_speed_case2_chainA", e);
    if (!rc)
        rc = speed_panel(p, 1, 1, "fig8_crack_speed_case2_chainB", e);
    if (!rc)
        rc = speed_panel(p, 3, 0, "fig8_crack_speed_case4", e);
    return rc;
}

static err_code panel_movie(paper *p, err_t *e) { return take(p, 1, "movie", "movie_case2", "mp4", e); }

static err_code panel_bonds(paper *p, err_t *e)
{
    err_code rc = load_case(p, 1, e);
    if (rc)
        return rc;
    char work[1200], stem[1200], cache[1200];
    snprintf(work, sizeof work, "%s/.work/bonds", p->dir);
    snprintf(stem, sizeof stem, "%s/movie_bonds_case2", p->dir);
    snprintf(cache, sizeof cache, "%s/.cache", p->dir);
    paper_rmtree(work);
    if ((rc = outfile_mkdirs(work, e)))
        return rc;
    const char *gl = p->gl ? p->gl : p->sc[1].render.gl;
    rc = paper_bond_movie(p->cdir[1], &p->an[1], &p->in[1], cache, work, stem, gl, &p->bonds, e);
    paper_rmtree(work);
    if (!rc)
        p->have_bonds = true;
    return rc;
}

/* --- summary --------------------------------------------------------------------------------- */

/* The columns of summary.csv: a summary.json path, or NULL for those the scene gives or that
 * are computed from other columns (summary_row). */
static const struct {
    const char *name, *path;
} sum_cols[] = {
    {"case", NULL},
    {"udot_r_m_per_s", NULL},
    {"m", NULL},
    {"eps0", NULL},
    {"eps_b_over_eps0", NULL},
    {"sigma_e_max_MPa", "static.sigma_e_max_MPa"},
    {"bond_strain_max", "static.bond_strain_max"},
    {"fragments", "analysis.fragments"},
    {"fragments_excluded", "analysis.fragments_excluded"},
    {"A_mean_mm2", "analysis.A_mean_mm2"},
    {"b_per_mm2", "analysis.b_per_mm2"},
    {"inv_b_mm2", NULL},
    {"primary_cracks", "analysis.primary_cracks"},
    {"branches", "analysis.branches"},
    {"micro_branches", "analysis.micro_branches"},
    {"v_over_cr_median", "analysis.v_over_cr_median"},
    {"v_over_cr_p95", "analysis.v_over_cr_p95"},
    {"frac_v_above_cr", "analysis.frac_v_above_cr"},
    {"t_frag_end", "analysis.t_last_break"},
    {"stored_energy_left", NULL},
    {"spring_energy_left", NULL},
};
enum { NSUM = sizeof sum_cols / sizeof sum_cols[0] };

static void summary_row(const paper *p, int k, double v[NSUM])
{
    err_t e = {0};
    result_t res;
    result_open(&res, p->cdir[k], &e);
    for (int c = 0; c < NSUM; c++)
        v[c] = sum_cols[c].path ? result_num(&res, sum_cols[c].path) : NAN;
    const scene_t *s = &p->sc[k];
    v[0] = k + 1;
    v[1] = s->impact.udot_r;
    v[2] = s->prestress.m;
    v[3] = s->prestress.eps0;
    v[4] = s->fracture.eps_b / s->prestress.eps0;
    v[11] = 1.0 / v[10];
    v[19] = result_num(&res, "dynamic.stored_energy_final_J_per_m") /
            result_num(&res, "dynamic.stored_energy_initial_J_per_m");
    v[20] = result_num(&res, "dynamic.spring_energy_final_J_per_m") /
            result_num(&res, "dynamic.spring_energy_initial_J_per_m");
    result_close(&res);
}

static err_code panel_summary(paper *p, err_t *e)
{
    double v[NCASE][NSUM];
    for (int k = 0; k < NCASE; k++)
        summary_row(p, k, v[k]);
    FILE *f = open_csv(p, "summary", e);
    if (!f)
        return e->code;
    for (int c = 0; c < NSUM; c++)
        fprintf(f, "%s%s", c ? "," : "", sum_cols[c].name);
    fputc('\n', f);
    for (int k = 0; k < NCASE; k++)
        for (int c = 0; c < NSUM; c++)
            fprintf(f, "%.10g%s", v[k][c], c + 1 < NSUM ? "," : "\n");
    err_code rc = close_csv(p, f, "summary", e);
    if (rc)
        return rc;

    char path[1200];
    snprintf(path, sizeof path, "%s/summary.md", p->dir);
    if (!(f = outfile_open(path, e)))
        return ERR_IO;
    const scene_t *s = &p->sc[1];
    bool study = s->fracture.faces == FACES_STUDY;
    fprintf(f, "# The study's six cases: summary\n\n");
    fprintf(f, "Crack-face reading: **`%s`** (docs/model.md §3c): %s\n\n", scene_faces_name(s->fracture.faces),
            study ? "the study's algorithm as published; after a break the inelastic body force is "
                    "recomputed over the intact bonds and the outer traction is kept, so new crack "
                    "faces carry a load of order T*."
                  : "a broken bond loses its stiffness and its pre-stress together; crack faces are "
                    "free of residual traction and free fragments carry no net load.");
    fprintf(f, "Lattice a = %g mm, plate L = %g mm, t_end = %g (2 t c_r / L), measured %s "
               "strain, A_min = %g mm^2.\n",
            s->lattice.a * 1e3, s->plate.size * 1e3, s->dynamics.t_end,
            scene_measure_name(s->fracture.measure), s->analysis.min_fragment_area * 1e6);
    if (p->nsets) {
        fprintf(f, "Overrides applied to every case:");
        for (int q = 0; q < p->nsets; q++)
            fprintf(f, " `--set %s`", p->sets[q]);
        fprintf(f, "\n");
    }
    fprintf(f, "\n| case | udot_r (m/s) | m | eps0 | sigma_e max (MPa) | bond strain max | fragments "
               "(excluded) | A_mean (mm^2) | b (1/mm^2) | 1/b (mm^2) | primary | branches | "
               "micro-branches | v/c_r median | v/c_r p95 | v > c_r | last break (2tc_r/L) | U "
               "left | U_spring left |\n");
    fprintf(f, "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for (int k = 0; k < NCASE; k++) {
        const double *r = v[k];
        fprintf(f, "| %d | %g | %g | %g | %.2f | %.5f | %.0f (%.0f) | %.3g | %.3g | %.3g | %.0f | %.0f | %.0f "
                   "| %.3f | %.3f | %.3f | %.3f | %.3g | %.3g |\n",
                k + 1, r[1], r[2], r[3], r[5], r[6], r[7], r[8], r[9], r[10], r[11], r[12], r[13], r[14],
                r[15], r[16], r[17], r[18], r[19], r[20]);
    }
    fprintf(f, "\nColumns as in summary.csv (docs/paper.md): fragments are retained ones (area >= "
               "A_min), the excluded ones in brackets; v/c_r over the finite consecutive-bond speeds "
               "of every chain; `v > c_r` the fraction of chain steps above c_r, same-step pairs "
               "included; U left and U_spring left the final over the initial stored and spring "
               "energy.\n");
    if (p->have_line && !isfinite(p->line.slope))
        fprintf(f, "\nNo 1/b against A_mean line: fewer than two cases have an area distribution to fit.\n");
    else if (p->have_line)
        fprintf(f, "\nAcross the six cases 1/b = %.4g + %.4g A_mean (mm^2), R^2 = %.4f (fig9 inset).\n",
                p->line.intercept, p->line.slope, p->line.R2);
    if (p->have_bonds)
        fprintf(f, "\nBond-level movie: window x %.3f..%.3f mm, y %.3f..%.3f mm, steps %lld..%lld, "
                   "%zu bonds of which %zu break, %d frames%s.\n",
                p->bonds.box[0] * 1e3, p->bonds.box[2] * 1e3, p->bonds.box[1] * 1e3, p->bonds.box[3] * 1e3,
                (long long)p->bonds.step0, (long long)p->bonds.step1, p->bonds.bonds, p->bonds.broken,
                p->bonds.frames, p->bonds.mismatched ? " (re-run breaks differ from the log!)" : "");
    return outfile_close(f, path, e);
}

/* --- the items ------------------------------------------------------------------------------ */

const paper_item paper_items[] = {
    {"fig1", CASE(2), "residual stress after static equilibration (case 2)", panel_fig1},
    {"fig2", 0, "eigenstrain profiles e(r) for m = 2, 3, 5", panel_fig2},
    {"fig3", CASE(1) | CASE(2), "fracture patterns and area distributions, cases 1 and 2", panel_fig3},
    {"fig4", ALL_CASES, "N_c(r) for cases 1, 2; 2, 3, 4; 2, 5, 6", panel_fig4},
    {"fig5", CASE(2), "fracture evolution of case 2", panel_fig5},
    {"fig6", ALL_CASES & ~CASE(1), "U(t) for cases 2, 3, 4 and 2, 5, 6", panel_fig6},
    {"fig7", CASE(2), "crack path of case 2 and a bond-level sequence on it", panel_fig7},
    {"fig8", CASE(2) | CASE(4), "crack speeds: two chains of case 2, one of case 4", panel_fig8},
    {"fig9", ALL_CASES, "collapse under A / A_mean with 1/b against A_mean", panel_fig9},
    {"movie", CASE(2), "whole-plate movie of case 2", panel_movie},
    {"bonds", CASE(2), "bond-level movie of a branching window of case 2", panel_bonds},
    {"summary", ALL_CASES, "summary.md and summary.csv", panel_summary},
};
const int paper_nitems = sizeof paper_items / sizeof paper_items[0];
