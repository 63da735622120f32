/* render.c: placeholder until the renderer lands. */
int render_placeholder_(void);
int render_placeholder_(void) { return 0; }
