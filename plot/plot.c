/* plot.c: placeholder until the plotting module lands. */
int plot_placeholder_(void);
int plot_placeholder_(void) { return 0; }
