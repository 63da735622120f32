/* plot.h: 2D figure panels on cairo (PNG, PDF, SVG) for papers; knows nothing of the engine.
 * Implements docs/plotting.md. */
#ifndef RUPERT_PLOT_H
#define RUPERT_PLOT_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

/*
 * A figure (plot_fig) is one axes box with its title, labels, ticks and legend, plus the
 * series drawn into it.  Lengths are in points (1/72 inch); data are in data units.
 * Every function that takes data copies it: the caller keeps ownership of its arrays and
 * strings.  The library never prints and never exits; failures come back as a plot_code
 * and a message in a plot_err.
 *
 * Text (titles, labels, legend entries, notes) is UTF-8 in DejaVu Sans, with a small
 * markup: "^{...}" raises and "_{...}" lowers its contents, e.g. "A (mm^{2})",
 * "v / c_{r}", "10^{-4}".  A '^' or '_' not followed by '{' is printed as is.
 *
 * Values that are not finite are skipped; in a line or a step they break the line.  On a
 * log axis non-positive values are skipped the same way.
 */

/* Stable error ids: X(id, short description).  Tests assert the id, not the message. */
#define PLOT_ERR_LIST(X)                                       \
    X(OK, "no error")                                          \
    X(NOMEM, "out of memory")                                  \
    X(ARG, "bad argument")                                     \
    X(RANGE, "bad axis range (fixed range empty, or <= 0 on a log axis)") \
    X(IO, "cannot write the output file")                      \
    X(CAIRO, "cairo reported a failure")

typedef enum plot_code {
#define PLOT_ERR_ENUM(id, text) PLOT_ERR_##id,
    PLOT_ERR_LIST(PLOT_ERR_ENUM)
#undef PLOT_ERR_ENUM
    PLOT_ERR_COUNT
} plot_code;

typedef struct plot_err {
    plot_code code;  /* PLOT_ERR_OK when nothing went wrong */
    char msg[512];   /* what failed, e.g. the path that could not be written */
} plot_err;

/* Stable identifier of a code, e.g. "IO". */
const char *plot_err_name(plot_code code);

typedef enum plot_scale {
    PLOT_LINEAR = 0,
    PLOT_LOG10, /* decade ticks 10^k with minor ticks at 2..9 x 10^k */
} plot_scale;

typedef enum plot_legend_pos {
    PLOT_LEGEND_AUTO = 0, /* the inside corner that covers the fewest data points */
    PLOT_LEGEND_NONE,
    PLOT_LEGEND_UPPER_RIGHT,
    PLOT_LEGEND_UPPER_LEFT,
    PLOT_LEGEND_LOWER_RIGHT,
    PLOT_LEGEND_LOWER_LEFT,
    PLOT_LEGEND_OUTSIDE, /* right of the axes box; the axes shrink to make room */
} plot_legend_pos;

/* Axes description; the zero value of every field means its default. */
typedef struct plot_desc {
    double width, height;    /* whole panel, points; default 360 x 270 (one column) */
    double dpi;              /* PNG resolution, dots per inch; default 200 */
    double font_size;        /* tick labels, points; labels +1, title +2; default 9 */
    const char *title;       /* above the axes; NULL = none */
    const char *xlabel;      /* with units in the text, e.g. "2 t c_{r} / L"; NULL = none */
    const char *ylabel;
    plot_scale xscale, yscale;
    double xmin, xmax;       /* fixed x range; xmin == xmax (e.g. both 0) = automatic */
    double ymin, ymax;       /* fixed y range; ymin == ymax = automatic */
    bool grid;               /* light grid lines at the major ticks */
    bool equal_aspect;       /* one data unit is as long in x as in y (maps, patterns) */
    bool tight;              /* automatic ranges end at the data, without nice rounding */
    plot_legend_pos legend;
    const char *caption;     /* one line under the x label, left-aligned (what the panel
                                shows and why); NULL = none */
} plot_desc;

/* Colours for plot_style.color: 0 picks the next palette colour of the axes; the named
 * entries are the Okabe-Ito colour-blind-safe palette; PLOT_RGB(0xRRGGBB) is explicit. */
enum {
    PLOT_AUTO = 0,
    PLOT_BLUE,
    PLOT_ORANGE,
    PLOT_GREEN,
    PLOT_VERMILLION,
    PLOT_SKY,
    PLOT_PURPLE,
    PLOT_YELLOW,
    PLOT_BLACK,
    PLOT_GRAY,
    PLOT_PALETTE_SIZE = PLOT_GRAY /* entries 1..PLOT_PALETTE_SIZE */
};
#define PLOT_RGB(hex) (0x1000000u | ((unsigned)(hex) & 0xffffffu))

typedef enum plot_dash {
    PLOT_SOLID = 0,
    PLOT_DASHED,
    PLOT_DOTTED,
    PLOT_DASHDOT,
} plot_dash;

typedef enum plot_marker {
    PLOT_MARKER_DEFAULT = 0, /* none for lines and steps, circle for points */
    PLOT_MARKER_NONE,
    PLOT_MARKER_CIRCLE,
    PLOT_MARKER_SQUARE,
    PLOT_MARKER_TRIANGLE,
    PLOT_MARKER_DIAMOND,
    PLOT_MARKER_CROSS,
    PLOT_MARKER_PLUS,
} plot_marker;

/* How a series looks; the zero value (or a NULL pointer) means all defaults. */
typedef struct plot_style {
    const char *label;   /* legend entry; NULL = not in the legend */
    unsigned color;      /* PLOT_AUTO, a palette name, or PLOT_RGB(...) */
    double line_width;   /* points; default 1.25 */
    plot_dash dash;
    plot_marker marker;
    double marker_size;  /* points across; default 4.5 */
    bool marker_open;    /* outline only, for overlaid point sets */
    bool on_top;         /* the line is drawn over every series' markers, not under them */
} plot_style;

typedef struct plot_fig plot_fig;

/* New empty axes.  d may be NULL (all defaults).  Strings in d are copied.
 * Returns NULL only when out of memory.  Free with plot_destroy. */
plot_fig *plot_create(const plot_desc *d);
/* Frees the figure, its series and its insets.  NULL is a no-op. */
void plot_destroy(plot_fig *fig);

/*
 * Series.  Each returns PLOT_ERR_OK or PLOT_ERR_NOMEM / PLOT_ERR_ARG; a failure is also
 * remembered by the figure and reported again by plot_save, so callers may ignore these
 * returns.  n == 0 (or NULL arrays with n == 0) adds an empty series: its legend entry is
 * shown, nothing is drawn, and it does not affect the automatic range.
 */
/* Polyline through (x[i], y[i]). */
plot_code plot_line(plot_fig *fig, const double *x, const double *y, size_t n,
                    const plot_style *s);
/* Markers only. */
plot_code plot_points(plot_fig *fig, const double *x, const double *y, size_t n,
                      const plot_style *s);
/* Staircase: y[i] holds from x[i] to x[i+1], then jumps (a "post" step); for cumulative
 * distributions such as P(A) = fraction with area >= A, pass sorted x. */
plot_code plot_step(plot_fig *fig, const double *x, const double *y, size_t n,
                    const plot_style *s);
/* Horizontal reference line across the axes at y, e.g. c_r or 0.7 c_r; text (may be NULL)
 * is written just above the line at the right end.  Included in the automatic y range.
 * Default style: gray dashed. */
plot_code plot_hline(plot_fig *fig, double y, const char *text, const plot_style *s);
/* Vertical reference line at x; text (may be NULL) written along it near the top. */
plot_code plot_vline(plot_fig *fig, double x, const char *text, const plot_style *s);
/* Text with its left end at the data point (x, y), vertically centred. */
plot_code plot_text(plot_fig *fig, double x, double y, const char *text);
/* Text at axes-fraction coordinates (0,0 lower left, 1,1 upper right), left end at fx,
 * top at fy; for fit results or panel letters, e.g. plot_note(f, 0.04, 0.96, "(a)"). */
plot_code plot_note(plot_fig *fig, double fx, double fy, const char *text);
/* Each point marked and labelled with text[i] (e.g. its knob value "a = 0.2 mm"), the
 * label offset up and right of the marker.  s styles the markers (NULL = defaults). */
plot_code plot_labels(plot_fig *fig, const double *x, const double *y,
                      const char *const *text, size_t n, const plot_style *s);
/* A raster of w x h pixels, 3 bytes (r, g, b) each, row-major with row 0 at the top (y1),
 * stretched over the data rectangle [x0, x1] x [y0, y1] and drawn beneath the series with
 * nearest-neighbour sampling (fragment colours stay crisp).  Copied.  Linear axes only. */
plot_code plot_image(plot_fig *fig, const uint8_t *rgb8, int w, int h, double x0,
                     double y0, double x1, double y1);

/* Colour maps for rasters and colour bars. */
typedef enum plot_cmap {
    PLOT_CMAP_VIRIDIS = 0, /* sequential, perceptually uniform */
    PLOT_CMAP_COOLWARM,    /* diverging blue-white-red, for signed stress */
    PLOT_CMAP_GRAY,
} plot_cmap;
/* Colour of t in [0, 1] (clamped; NaN gives mid-gray) on map, into rgb[3]. */
void plot_colormap(plot_cmap map, double t, uint8_t rgb[3]);
/* A distinct, mid-lightness colour for category k (e.g. a fragment label), stable in k;
 * neighbouring k differ strongly. */
void plot_category_rgb(unsigned k, uint8_t rgb[3]);
/* A vertical colour bar right of the axes for values vmin..vmax, with its own ticks and
 * label (may be NULL); the axes shrink to make room.  One per figure; a second replaces. */
plot_code plot_colorbar(plot_fig *fig, plot_cmap map, double vmin, double vmax,
                        const char *label);

/* An inset axes placed over the parent's axes box, fx0..fx1 and fy0..fy1 in the parent's
 * axes fractions (0,0 lower left).  d->width/height are ignored.  The inset is owned by
 * the parent, freed with it, and drawn when the parent is saved.  NULL when out of
 * memory or the box is not inside [0,1]^2 with positive size. */
plot_fig *plot_inset(plot_fig *parent, double fx0, double fy0, double fx1, double fy1,
                     const plot_desc *d);

/* Output formats for plot_save; 0 means PLOT_PNG | PLOT_PDF. */
enum { PLOT_PNG = 1, PLOT_PDF = 2, PLOT_SVG = 4 };

/* Writes path_stem.png / .pdf / .svg for each format asked.  err may be NULL.  Returns
 * PLOT_ERR_OK, the first error remembered from adding series, or the save failure. */
plot_code plot_save(plot_fig *fig, const char *path_stem, unsigned formats, plot_err *err);

/*
 * Multi-panel figures: rows x cols panels of the size of panels[0] (the first desc's
 * width and height, default 360 x 270), each panel a plot_fig owned by the grid.  panels
 * holds rows*cols descs in row-major order, or is NULL for all defaults.
 */
typedef struct plot_grid plot_grid;
plot_grid *plot_grid_create(int rows, int cols, const plot_desc *panels);
/* Panel i (row-major, 0-based); NULL when i is out of range.  Do not plot_destroy it. */
plot_fig *plot_grid_panel(plot_grid *g, int i);
plot_code plot_grid_save(plot_grid *g, const char *path_stem, unsigned formats,
                         plot_err *err);
void plot_grid_destroy(plot_grid *g);

/*
 * Axis arithmetic, public so that it can be tested and reused.
 */
/* The range the figure will draw, after automatic ranging: r = {xmin, xmax, ymin, ymax}. */
void plot_range(plot_fig *fig, double r[4]);
/* Where the data point (x, y) lands in the saved figure, in points from the top-left
 * corner of the panel (PNG pixel = points * dpi / 72).  Returns false when the point is
 * not finite or not positive on a log axis. */
bool plot_map(plot_fig *fig, double x, double y, double *px, double *py);
/* Nice range enclosing [lo, hi]: ends at multiples of the linear tick step, or at whole
 * decades for log; lo == hi is widened.  Returns false for non-finite input or lo <= 0 on
 * log. */
bool plot_nice_range(double lo, double hi, plot_scale scale, double *out_lo, double *out_hi);
/* Major ticks inside [lo, hi] (inclusive, with a relative tolerance of 1e-9): linear at
 * multiples of 1, 2 or 5 x 10^k, at most max_ticks (<= 0: 7); log at 10^k, every m-th
 * decade when there are more than max_ticks decades, and at 1/2/5 x 10^k when the range is
 * under one decade.  Writes at most cap values into ticks, returns how many there are;
 * *step gets the linear step (or the decade stride for log) when step is not NULL. */
int plot_ticks(double lo, double hi, plot_scale scale, int max_ticks, double *ticks,
               int cap, double *step);
/* Minor ticks for a log axis: 2..9 x 10^k inside [lo, hi]; count as for plot_ticks. */
int plot_minor_ticks(double lo, double hi, double *ticks, int cap);
/* Tick label for v on a linear axis with the given step: the decimals the step needs
 * ("0.3", not "0.30000000000000004"; zero as "0.0" on a 0.1-step axis, never "-0"), and
 * "2×10^{-4}" in the markup above when the step is under 1e-3 or from 1e5 up.
 * Writes into buf (size bytes), returns buf. */
char *plot_format_tick(double v, double step, char *buf, size_t size);
/* Frees cairo's and fontconfig's process-wide caches so that LeakSanitizer reports only
 * real leaks; call once at exit, after every figure is destroyed.  No plot call may follow. */
void plot_shutdown(void);

/* Tick label for a decade on a log axis: "10^{k}" in the markup above (1 and 10 stay
 * "1" and "10"); for non-decade ticks the plain number, e.g. "2", "0.05". */
char *plot_format_log_tick(double v, char *buf, size_t size);

#endif
