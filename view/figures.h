/* figures.h: the figure panels of a run's analysis (`rupert analyze`, the paper), drawn with plot/.
 * Implements docs/analysis.md, Files, and docs/plotting.md. */
#ifndef RUPERT_FIGURES_H
#define RUPERT_FIGURES_H

#include "analysis.h"
#include "plot.h"

/* Saves f as DIR/NAME.png and DIR/NAME.pdf and destroys it; ERR_NOMEM when f is NULL (its
 * creation failed), ERR_PLOT naming it when saving failed. */
err_code figures_save(plot_fig *f, const char *dir, const char *name, err_t *e);

/* Draws every single-run panel (fig3_pattern, fig3_area_distribution, fig4_Nc, fig6_energy,
 * fig7_crack_path, fig7_sequence, fig8_crack_speed, fig9_collapse, fragments_vs_time) as
 * DIR/NAME.png and .pdf.  ERR_PLOT on a drawing failure. */
err_code figures_run(const analysis_t *a, const analysis_input *in, const char *dir, err_t *e);

/* Overlays of several runs in DIR: fig4_Nc_runs, fig6_energy_runs, fig9_collapse_runs (with
 * the 1/b against A_mean inset and its line). */
err_code figures_compare(const analysis_t *const *runs, const analysis_input *const *ins, size_t n,
                         const fragment_line *line, const char *dir, err_t *e);

/* U(t) and U_spring(t) of several runs, two panels side by side, as DIR/NAME.png and .pdf. */
err_code figures_energy_runs(const analysis_input *const *ins, size_t n, const char *dir, const char *name,
                             err_t *e);

#endif
