/* plot.c: figure panels on cairo: axes arithmetic, layout, series drawing and output. */
#include "plot.h"
#include "colormap.h"
#include "ticks.h"

#include <cairo-pdf.h>
#include <cairo-svg.h>
#include <cairo.h>
#include <fontconfig/fontconfig.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---------------------------------------------------------------------------------------
 * Errors
 */

const char *plot_err_name(plot_code code)
{
    static const char *const names[] = {
#define PLOT_ERR_NAME(id, text) #id,
        PLOT_ERR_LIST(PLOT_ERR_NAME)
#undef PLOT_ERR_NAME
    };
    if ((int)code < 0 || code >= PLOT_ERR_COUNT) return "UNKNOWN";
    return names[code];
}

static plot_code err_fill(plot_err *e, plot_code code, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
static plot_code err_fill(plot_err *e, plot_code code, const char *fmt, ...)
{
    if (e) {
        va_list ap;
        va_start(ap, fmt);
        e->code = code;
        vsnprintf(e->msg, sizeof e->msg, fmt, ap);
        va_end(ap);
    }
    return code;
}

/* ---------------------------------------------------------------------------------------
 * Axis arithmetic: scale/ticks.h, shared with the renderer's colour bar.
 */

#define PI 3.14159265358979323846

bool plot_nice_range(double lo, double hi, plot_scale scale, double *out_lo, double *out_hi)
{
    return scale_nice_range(lo, hi, scale == PLOT_LOG10, out_lo, out_hi);
}

int plot_ticks(double lo, double hi, plot_scale scale, int max_ticks, double *ticks,
               int cap, double *step)
{
    scale_tick_kind kind;
    return scale_ticks(lo, hi, scale == PLOT_LOG10, max_ticks, ticks, cap, step, &kind);
}

int plot_minor_ticks(double lo, double hi, double *ticks, int cap)
{
    return scale_minor_ticks(lo, hi, ticks, cap);
}

/* "-0" -> "0", "-0.00" -> "0.00": zero keeps the axis's decimals but never a sign. */
static void drop_negative_zero(char *buf)
{
    if (buf[0] != '-') return;
    for (const char *q = buf + 1; *q; q++)
        if (*q != '0' && *q != '.') return;
    memmove(buf, buf + 1, strlen(buf));
}

/* m x 10^E with the mantissa to the precision of step; markup form. */
static char *format_sci(double v, double step, char *buf, size_t size)
{
    int E = (int)floor(log10(fabs(v)) + SCALE_TICK_EPS);
    int d = scale_decimals(step / scale_pow10i(E));
    char mant[64];
    snprintf(mant, sizeof mant, "%.*f", d, v / scale_pow10i(E));
    if (strcmp(mant, "10") == 0 || strcmp(mant, "-10") == 0 || strncmp(mant, "10.", 3) == 0 ||
        strncmp(mant, "-10.", 4) == 0) {
        E += 1;
        snprintf(mant, sizeof mant, "%.*f", d > 0 ? d - 1 : 0, v / scale_pow10i(E));
    }
    snprintf(buf, size, "%s\xc3\x97" "10^{%d}", mant, E);
    return buf;
}

char *plot_format_tick(double v, double step, char *buf, size_t size)
{
    if (!buf || size == 0) return buf;
    if (!isfinite(v)) {
        snprintf(buf, size, "%s", isnan(v) ? "nan" : v > 0 ? "inf" : "-inf");
        return buf;
    }
    step = fabs(step);
    if (!(step > 0) || !isfinite(step)) step = fabs(v) > 0 ? fabs(v) : 1;
    if (fabs(v) < 0.5 * step * SCALE_TICK_EPS * 1e3) v = 0; /* a tick at zero up to round-off */
    if (v != 0 && (step < 1e-3 || step >= 1e5)) return format_sci(v, step, buf, size);
    snprintf(buf, size, "%.*f", scale_decimals(step), v);
    drop_negative_zero(buf);
    return buf;
}

char *plot_format_log_tick(double v, char *buf, size_t size)
{
    if (!buf || size == 0) return buf;
    if (!(v > 0) || !isfinite(v)) return plot_format_tick(v, 1, buf, size);
    int k = (int)nearbyint(log10(v));
    if (fabs(v / scale_pow10i(k) - 1) < 1e-9) {
        if (k == 0) snprintf(buf, size, "1");
        else if (k == 1) snprintf(buf, size, "10");
        else snprintf(buf, size, "10^{%d}", k);
        return buf;
    }
    if (v >= 1e-3 && v < 1e5) {
        snprintf(buf, size, "%.*f", scale_decimals(v), v);
        return buf;
    }
    return format_sci(v, v, buf, size);
}

/* ---------------------------------------------------------------------------------------
 * Colours
 */

static const unsigned palette[PLOT_PALETTE_SIZE + 1] = {
    0x000000, 0x0072B2, 0xE69F00, 0x009E73, 0xD55E00,
    0x56B4E9, 0xCC79A7, 0xF0E442, 0x000000, 0x808080,
};
/* Order of automatic colours: strongly distinct neighbours first, yellow last. */
static const unsigned auto_order[] = {PLOT_BLUE,  PLOT_VERMILLION, PLOT_GREEN, PLOT_ORANGE,
                                      PLOT_SKY,   PLOT_PURPLE,     PLOT_BLACK, PLOT_YELLOW};
#define AUTO_COLOURS (sizeof auto_order / sizeof auto_order[0])

static unsigned resolve_rgb(unsigned color)
{
    if (color & 0x1000000u) return color & 0xffffffu;
    if (color >= 1 && color <= PLOT_PALETTE_SIZE) return palette[color];
    return 0x000000;
}

static void set_rgb(cairo_t *cr, unsigned rgb)
{
    cairo_set_source_rgb(cr, ((rgb >> 16) & 255) / 255.0, ((rgb >> 8) & 255) / 255.0,
                         (rgb & 255) / 255.0);
}

/* The maps of scale/colormap.h, as the renderer's frames use them; NaN is mid gray. */
void plot_colormap(plot_cmap map, double t, uint8_t rgb[3])
{
    if (isnan(t)) {
        rgb[0] = rgb[1] = rgb[2] = 128;
        return;
    }
    scale_cmap_rgb(map == PLOT_CMAP_COOLWARM ? SCALE_CMAP_COOLWARM
                   : map == PLOT_CMAP_GRAY   ? SCALE_CMAP_GRAY
                                             : SCALE_CMAP_VIRIDIS,
                   t, rgb);
}

static void hsl_to_rgb(double h, double s, double l, uint8_t rgb[3])
{
    double c = (1 - fabs(2 * l - 1)) * s, hp = h * 6, x = c * (1 - fabs(fmod(hp, 2) - 1));
    double r = 0, g = 0, b = 0;
    if (hp < 1) r = c, g = x;
    else if (hp < 2) r = x, g = c;
    else if (hp < 3) g = c, b = x;
    else if (hp < 4) g = x, b = c;
    else if (hp < 5) r = x, b = c;
    else r = c, b = x;
    double m = l - c / 2;
    rgb[0] = (uint8_t)nearbyint(255 * (r + m));
    rgb[1] = (uint8_t)nearbyint(255 * (g + m));
    rgb[2] = (uint8_t)nearbyint(255 * (b + m));
}

void plot_category_rgb(unsigned k, uint8_t rgb[3])
{
    /* Golden-ratio hue steps keep neighbours apart; lightness and saturation cycle too. */
    double h = fmod(0.13 + k * 0.6180339887498949, 1.0);
    static const double light[3] = {0.62, 0.50, 0.72}, sat[2] = {0.70, 0.50};
    hsl_to_rgb(h, sat[(k / 3) % 2], light[k % 3], rgb);
}

/* ---------------------------------------------------------------------------------------
 * Figure state
 */

typedef enum series_kind {
    S_LINE,
    S_POINTS,
    S_STEP,
    S_HLINE,
    S_VLINE,
    S_TEXT,
    S_NOTE,
    S_LABELS,
    S_IMAGE,
} series_kind;

typedef struct series {
    series_kind kind;
    plot_style st;   /* label points at the owned copy below */
    char *label;     /* legend entry, owned */
    char *text;      /* hline/vline/text/note text, owned */
    char **texts;    /* S_LABELS, n owned strings */
    unsigned rgb;
    double *x, *y;   /* n values each, owned */
    size_t n;
    uint8_t *img;    /* S_IMAGE: w*h*3 bytes */
    int w, h;
    double x0, y0, x1, y1;
} series;

typedef struct inset {
    plot_fig *fig;
    double fx0, fy0, fx1, fy1;
} inset;

typedef struct axis_layout {
    double lo, hi;           /* drawn range, data units */
    double ulo, uhi;         /* the same, transformed (log10 on log axes) */
    double major[64];
    int nmajor;
    double minor[256];
    int nminor;
    double step;             /* linear tick step, for labels */
    bool log_labels;         /* labels in decade form */
} axis_layout;

struct plot_fig {
    plot_desc d;
    char *title, *xlabel, *ylabel, *caption;
    series *s;
    size_t ns, cap;
    unsigned next_color;
    plot_code err;
    char errmsg[256];
    bool has_cbar;
    plot_cmap cmap;
    double cmin, cmax;
    char *cbar_label;
    inset *insets;
    size_t ninsets;
    bool is_inset;
    /* Layout, recomputed before drawing or mapping. */
    double ox, oy, W, H;     /* panel rectangle, points */
    double bx0, by0, bx1, by1; /* axes box: left, top, right, bottom */
    axis_layout ax, ay;
    axis_layout ac;          /* colour bar */
    double cb_x0, cb_x1;     /* colour bar box, x extent */
    double legend_w, legend_h, legend_x, legend_y;
    int nlegend;
};

static char *dupstr(const char *s)
{
    if (!s) return NULL;
    size_t n = strlen(s) + 1;
    char *p = malloc(n);
    if (p) memcpy(p, s, n);
    return p;
}

static plot_code fig_fail(plot_fig *f, plot_code code, const char *what)
{
    if (f && f->err == PLOT_ERR_OK) {
        f->err = code;
        snprintf(f->errmsg, sizeof f->errmsg, "%s", what);
    }
    return code;
}

static bool range_fixed(double a, double b) { return a != b; }

static void check_fixed(plot_fig *f)
{
    const plot_desc *d = &f->d;
    if (range_fixed(d->xmin, d->xmax) &&
        (!isfinite(d->xmin) || !isfinite(d->xmax) || d->xmin > d->xmax ||
         (d->xscale == PLOT_LOG10 && d->xmin <= 0)))
        fig_fail(f, PLOT_ERR_RANGE, "fixed x range is not finite, increasing and (log) > 0");
    if (range_fixed(d->ymin, d->ymax) &&
        (!isfinite(d->ymin) || !isfinite(d->ymax) || d->ymin > d->ymax ||
         (d->yscale == PLOT_LOG10 && d->ymin <= 0)))
        fig_fail(f, PLOT_ERR_RANGE, "fixed y range is not finite, increasing and (log) > 0");
}

static plot_fig *fig_new(const plot_desc *d)
{
    plot_fig *f = calloc(1, sizeof *f);
    if (!f) return NULL;
    if (d) f->d = *d;
    if (!(f->d.width > 0)) f->d.width = 360;
    if (!(f->d.height > 0)) f->d.height = 270;
    if (!(f->d.dpi > 0)) f->d.dpi = 200;
    if (!(f->d.font_size > 0)) f->d.font_size = 9;
    f->title = dupstr(f->d.title);
    f->xlabel = dupstr(f->d.xlabel);
    f->ylabel = dupstr(f->d.ylabel);
    f->caption = dupstr(f->d.caption);
    if ((f->d.title && !f->title) || (f->d.xlabel && !f->xlabel) ||
        (f->d.ylabel && !f->ylabel) || (f->d.caption && !f->caption)) {
        plot_destroy(f);
        return NULL;
    }
    f->d.title = f->d.xlabel = f->d.ylabel = f->d.caption = NULL;
    if (f->d.xscale != PLOT_LOG10) f->d.xscale = PLOT_LINEAR;
    if (f->d.yscale != PLOT_LOG10) f->d.yscale = PLOT_LINEAR;
    check_fixed(f);
    f->W = f->d.width;
    f->H = f->d.height;
    return f;
}

plot_fig *plot_create(const plot_desc *d) { return fig_new(d); }

static void series_free(series *s)
{
    free(s->label);
    free(s->text);
    if (s->texts)
        for (size_t i = 0; i < s->n; i++) free(s->texts[i]);
    free(s->texts);
    free(s->x);
    free(s->y);
    free(s->img);
}

void plot_destroy(plot_fig *f)
{
    if (!f) return;
    for (size_t i = 0; i < f->ns; i++) series_free(&f->s[i]);
    free(f->s);
    for (size_t i = 0; i < f->ninsets; i++) plot_destroy(f->insets[i].fig);
    free(f->insets);
    free(f->title);
    free(f->xlabel);
    free(f->caption);
    free(f->ylabel);
    free(f->cbar_label);
    free(f);
}

/* Appends a zeroed series with the style copied and its colour resolved; NULL on failure
 * (recorded in the figure). */
static series *add_series(plot_fig *f, series_kind kind, const plot_style *st,
                          unsigned default_rgb, bool auto_colour)
{
    if (!f) return NULL;
    if (f->ns == f->cap) {
        size_t cap = f->cap ? 2 * f->cap : 8;
        series *p = realloc(f->s, cap * sizeof *p);
        if (!p) {
            fig_fail(f, PLOT_ERR_NOMEM, "out of memory adding a series");
            return NULL;
        }
        f->s = p;
        f->cap = cap;
    }
    series *s = &f->s[f->ns];
    memset(s, 0, sizeof *s);
    s->kind = kind;
    if (st) s->st = *st;
    if (s->st.label) {
        s->label = dupstr(s->st.label);
        if (!s->label) {
            fig_fail(f, PLOT_ERR_NOMEM, "out of memory copying a label");
            return NULL;
        }
    }
    s->st.label = s->label;
    if (!(s->st.line_width > 0)) s->st.line_width = 1.25;
    if (!(s->st.marker_size > 0)) s->st.marker_size = 4.5;
    if (s->st.color != PLOT_AUTO) s->rgb = resolve_rgb(s->st.color);
    else if (auto_colour) s->rgb = palette[auto_order[f->next_color++ % AUTO_COLOURS]];
    else s->rgb = default_rgb;
    f->ns++;
    return s;
}

static void drop_last(plot_fig *f)
{
    series_free(&f->s[f->ns - 1]);
    f->ns--;
}

static plot_code add_xy(plot_fig *f, series_kind kind, const double *x, const double *y,
                        size_t n, const plot_style *st)
{
    if (!f) return PLOT_ERR_ARG;
    if (n > 0 && (!x || !y)) return fig_fail(f, PLOT_ERR_ARG, "series with n > 0 and NULL data");
    series *s = add_series(f, kind, st, 0, true);
    if (!s) return f->err;
    if (s->st.marker == PLOT_MARKER_DEFAULT)
        s->st.marker = (kind == S_POINTS || kind == S_LABELS) ? PLOT_MARKER_CIRCLE
                                                              : PLOT_MARKER_NONE;
    if (n > 0) {
        s->x = malloc(n * sizeof *s->x);
        s->y = malloc(n * sizeof *s->y);
        if (!s->x || !s->y) {
            drop_last(f);
            return fig_fail(f, PLOT_ERR_NOMEM, "out of memory copying series data");
        }
        memcpy(s->x, x, n * sizeof *x);
        memcpy(s->y, y, n * sizeof *y);
    }
    s->n = n;
    return PLOT_ERR_OK;
}

plot_code plot_line(plot_fig *f, const double *x, const double *y, size_t n,
                    const plot_style *s)
{
    return add_xy(f, S_LINE, x, y, n, s);
}

plot_code plot_points(plot_fig *f, const double *x, const double *y, size_t n,
                      const plot_style *s)
{
    return add_xy(f, S_POINTS, x, y, n, s);
}

plot_code plot_step(plot_fig *f, const double *x, const double *y, size_t n,
                    const plot_style *s)
{
    return add_xy(f, S_STEP, x, y, n, s);
}

static plot_code add_refline(plot_fig *f, series_kind kind, double v, const char *text,
                             const plot_style *st)
{
    if (!f) return PLOT_ERR_ARG;
    plot_style def = {.dash = PLOT_DASHED, .line_width = 0.9};
    if (st) {
        def = *st;
        if (!(def.line_width > 0)) def.line_width = 0.9;
    }
    series *s = add_series(f, kind, &def, 0x606060, false);
    if (!s) return f->err;
    s->st.marker = PLOT_MARKER_NONE;
    s->x = malloc(sizeof *s->x);
    s->text = dupstr(text);
    if (!s->x || (text && !s->text)) {
        drop_last(f);
        return fig_fail(f, PLOT_ERR_NOMEM, "out of memory adding a reference line");
    }
    s->x[0] = v;
    s->n = 1;
    return PLOT_ERR_OK;
}

plot_code plot_hline(plot_fig *f, double y, const char *text, const plot_style *s)
{
    return add_refline(f, S_HLINE, y, text, s);
}

plot_code plot_vline(plot_fig *f, double x, const char *text, const plot_style *s)
{
    return add_refline(f, S_VLINE, x, text, s);
}

static plot_code add_text(plot_fig *f, series_kind kind, double x, double y, const char *text)
{
    if (!f) return PLOT_ERR_ARG;
    if (!text) return fig_fail(f, PLOT_ERR_ARG, "text is NULL");
    series *s = add_series(f, kind, NULL, 0x000000, false);
    if (!s) return f->err;
    s->text = dupstr(text);
    s->x = malloc(sizeof *s->x);
    s->y = malloc(sizeof *s->y);
    if (!s->text || !s->x || !s->y) {
        drop_last(f);
        return fig_fail(f, PLOT_ERR_NOMEM, "out of memory adding text");
    }
    s->x[0] = x;
    s->y[0] = y;
    s->n = 1;
    return PLOT_ERR_OK;
}

plot_code plot_text(plot_fig *f, double x, double y, const char *text)
{
    return add_text(f, S_TEXT, x, y, text);
}

plot_code plot_note(plot_fig *f, double fx, double fy, const char *text)
{
    return add_text(f, S_NOTE, fx, fy, text);
}

plot_code plot_labels(plot_fig *f, const double *x, const double *y, const char *const *text,
                      size_t n, const plot_style *st)
{
    plot_code c = add_xy(f, S_LABELS, x, y, n, st);
    if (c != PLOT_ERR_OK) return c;
    series *s = &f->s[f->ns - 1];
    if (n == 0) return PLOT_ERR_OK;
    s->texts = calloc(n, sizeof *s->texts);
    if (!s->texts) {
        drop_last(f);
        return fig_fail(f, PLOT_ERR_NOMEM, "out of memory copying point labels");
    }
    for (size_t i = 0; i < n; i++) {
        s->texts[i] = dupstr(text && text[i] ? text[i] : "");
        if (!s->texts[i]) {
            drop_last(f);
            return fig_fail(f, PLOT_ERR_NOMEM, "out of memory copying point labels");
        }
    }
    return PLOT_ERR_OK;
}

plot_code plot_image(plot_fig *f, const uint8_t *rgb8, int w, int h, double x0, double y0,
                     double x1, double y1)
{
    if (!f) return PLOT_ERR_ARG;
    if (!rgb8 || w <= 0 || h <= 0 || w > 32767 || h > 32767)
        return fig_fail(f, PLOT_ERR_ARG, "image needs pixels and 1..32767 columns and rows");
    if (!isfinite(x0) || !isfinite(x1) || !isfinite(y0) || !isfinite(y1) || x0 == x1 || y0 == y1)
        return fig_fail(f, PLOT_ERR_ARG, "image rectangle must be finite with positive size");
    if (f->d.xscale == PLOT_LOG10 || f->d.yscale == PLOT_LOG10)
        return fig_fail(f, PLOT_ERR_ARG, "images need linear axes");
    series *s = add_series(f, S_IMAGE, NULL, 0, false);
    if (!s) return f->err;
    size_t bytes = (size_t)w * (size_t)h * 3;
    s->img = malloc(bytes);
    if (!s->img) {
        drop_last(f);
        return fig_fail(f, PLOT_ERR_NOMEM, "out of memory copying an image");
    }
    memcpy(s->img, rgb8, bytes);
    s->w = w;
    s->h = h;
    s->x0 = x0;
    s->y0 = y0;
    s->x1 = x1;
    s->y1 = y1;
    return PLOT_ERR_OK;
}

plot_code plot_colorbar(plot_fig *f, plot_cmap map, double vmin, double vmax,
                        const char *label)
{
    if (!f) return PLOT_ERR_ARG;
    if (!isfinite(vmin) || !isfinite(vmax) || !(vmax > vmin))
        return fig_fail(f, PLOT_ERR_RANGE, "colour bar needs finite vmin < vmax");
    char *l = dupstr(label);
    if (label && !l) return fig_fail(f, PLOT_ERR_NOMEM, "out of memory copying a label");
    free(f->cbar_label);
    f->cbar_label = l;
    f->has_cbar = true;
    f->cmap = map;
    f->cmin = vmin;
    f->cmax = vmax;
    return PLOT_ERR_OK;
}

plot_fig *plot_inset(plot_fig *parent, double fx0, double fy0, double fx1, double fy1,
                     const plot_desc *d)
{
    if (!parent || !(fx0 >= 0 && fx1 <= 1 && fy0 >= 0 && fy1 <= 1 && fx1 > fx0 && fy1 > fy0))
        return NULL;
    plot_desc dd = d ? *d : (plot_desc){0};
    if (!(dd.font_size > 0)) dd.font_size = 0.85 * parent->d.font_size;
    dd.dpi = parent->d.dpi;
    inset *p = realloc(parent->insets, (parent->ninsets + 1) * sizeof *p);
    if (!p) return NULL;
    parent->insets = p;
    plot_fig *f = fig_new(&dd);
    if (!f) return NULL;
    f->is_inset = true;
    p[parent->ninsets++] = (inset){f, fx0, fy0, fx1, fy1};
    return f;
}

/* ---------------------------------------------------------------------------------------
 * Text with ^{...} and _{...}.  Metrics are taken with hinting off so that the layout
 * is the same on every surface and plot_map agrees with the PNG.
 */

#define FONT_FACE "DejaVu Sans"
#define SCRIPT_SCALE 0.7

static void font_setup(cairo_t *cr)
{
    cairo_select_font_face(cr, FONT_FACE, CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
    cairo_font_options_t *o = cairo_font_options_create();
    cairo_font_options_set_hint_metrics(o, CAIRO_HINT_METRICS_OFF);
    cairo_font_options_set_hint_style(o, CAIRO_HINT_STYLE_NONE);
    cairo_set_font_options(cr, o);
    cairo_font_options_destroy(o);
}

/* Walks the markup: calls back (or measures) each run with its size and baseline shift.
 * Returns the total advance. */
static double text_run(cairo_t *cr, const char *s, double size, bool draw, double x, double y)
{
    double adv = 0;
    char buf[512];
    const char *p = s;
    while (*p) {
        double sz = size, shift = 0;
        const char *start = p, *end;
        if ((p[0] == '^' || p[0] == '_') && p[1] == '{' && (end = strchr(p + 2, '}'))) {
            sz = size * SCRIPT_SCALE;
            shift = p[0] == '^' ? -0.38 * size : 0.16 * size;
            start = p + 2;
            p = end + 1;
        } else {
            end = p;
            while (*end) {
                if ((end[0] == '^' || end[0] == '_') && end[1] == '{' && strchr(end + 2, '}'))
                    break;
                end++;
            }
            p = end;
        }
        size_t len = (size_t)(end - start);
        if (len >= sizeof buf) len = sizeof buf - 1;
        memcpy(buf, start, len);
        buf[len] = 0;
        cairo_set_font_size(cr, sz);
        cairo_text_extents_t te;
        cairo_text_extents(cr, buf, &te);
        if (draw) {
            cairo_move_to(cr, x + adv, y + shift);
            cairo_show_text(cr, buf);
        }
        adv += te.x_advance;
    }
    return adv;
}

static double text_width(cairo_t *cr, const char *s, double size)
{
    return s ? text_run(cr, s, size, false, 0, 0) : 0;
}

/* Draws s with (x, y) at the anchor: ha 0 left, 0.5 centre, 1 right; va 0 top, 0.5 middle,
 * 1 bottom, measured on the cap height. */
static void text_at(cairo_t *cr, double x, double y, const char *s, double size, double ha,
                    double va)
{
    if (!s || !*s) return;
    double w = text_width(cr, s, size);
    double cap = 0.73 * size;
    double base = y + cap * (1 - va);
    text_run(cr, s, size, true, x - ha * w, base);
}

/* Tick label with ASCII '-' drawn as U+2212. */
static void tick_text(const char *in, char *out, size_t size)
{
    size_t j = 0;
    for (; *in && j + 4 < size; in++) {
        if (*in == '-') {
            memcpy(out + j, "\xe2\x88\x92", 3);
            j += 3;
        } else {
            out[j++] = *in;
        }
    }
    out[j] = 0;
}

static void tick_label(const axis_layout *a, double v, char *buf, size_t size)
{
    char raw[96];
    if (a->log_labels) plot_format_log_tick(v, raw, sizeof raw);
    else plot_format_tick(v, a->step, raw, sizeof raw);
    tick_text(raw, buf, size);
}

/* ---------------------------------------------------------------------------------------
 * Ranges and layout
 */

static bool usable(double v, plot_scale sc) { return isfinite(v) && (sc != PLOT_LOG10 || v > 0); }

static double fwd(double v, plot_scale sc) { return sc == PLOT_LOG10 ? log10(v) : v; }

typedef struct bounds {
    double lo, hi;
    bool any;
} bounds;

static void grow(bounds *b, double v)
{
    if (!b->any) {
        b->lo = b->hi = v;
        b->any = true;
    } else {
        if (v < b->lo) b->lo = v;
        if (v > b->hi) b->hi = v;
    }
}

static void data_bounds(const plot_fig *f, bounds *bx, bounds *by)
{
    plot_scale xs = f->d.xscale, ys = f->d.yscale;
    *bx = *by = (bounds){0, 0, false};
    for (size_t i = 0; i < f->ns; i++) {
        const series *s = &f->s[i];
        switch (s->kind) {
        case S_LINE:
        case S_POINTS:
        case S_STEP:
        case S_LABELS:
        case S_TEXT:
            for (size_t k = 0; k < s->n; k++)
                if (usable(s->x[k], xs) && usable(s->y[k], ys)) {
                    grow(bx, s->x[k]);
                    grow(by, s->y[k]);
                }
            break;
        case S_HLINE:
            if (usable(s->x[0], ys)) grow(by, s->x[0]);
            break;
        case S_VLINE:
            if (usable(s->x[0], xs)) grow(bx, s->x[0]);
            break;
        case S_IMAGE:
            grow(bx, s->x0);
            grow(bx, s->x1);
            grow(by, s->y0);
            grow(by, s->y1);
            break;
        case S_NOTE:
            break;
        }
    }
}

/* Automatic range for one axis: nice rounding, then a margin (a fraction of the span, in
 * transformed units) at an end the data touch, so markers there are not cut by the frame. */
static void auto_range(bounds b, plot_scale sc, bool tight, int max_ticks, double margin,
                       double *lo, double *hi)
{
    if (!b.any) {
        *lo = sc == PLOT_LOG10 ? 1 : 0;
        *hi = sc == PLOT_LOG10 ? 10 : 1;
        return;
    }
    if (tight && b.hi > b.lo) {
        *lo = b.lo;
        *hi = b.hi;
        return;
    }
    double nlo = b.lo, nhi = b.hi;
    if (sc == PLOT_LOG10) plot_nice_range(b.lo, b.hi, sc, &nlo, &nhi);
    double l = b.lo, h = b.hi;
    if (sc == PLOT_LINEAR && h == l) {
        double w = l == 0 ? 1.0 : 0.1 * fabs(l);
        l -= w;
        h += w;
    }
    double ul = 0, uh = 1, st_prev = 0;
    /* Round to the tick step, add the margins, and repeat if the margins changed the
     * step that the ticks of the final range will use. */
    for (int pass = 0; pass < 4; pass++) {
        if (sc == PLOT_LINEAR) {
            int m, e;
            double st;
            if (pass == 0) {
                scale_lin_step(l, h, max_ticks, &m, &e);
                st = scale_scaled(m, e);
            } else {
                st = st_prev;
                e = (int)floor(log10(st) + SCALE_TICK_EPS);
                m = (int)nearbyint(st / scale_pow10i(e));
            }
            nlo = scale_scaled(floor(l / st + SCALE_TICK_EPS) * m, e);
            nhi = scale_scaled(ceil(h / st - SCALE_TICK_EPS) * m, e);
            st_prev = st;
        }
        ul = fwd(nlo, sc);
        uh = fwd(nhi, sc);
        double span = uh - ul, dl = fwd(b.lo, sc), dh = fwd(b.hi, sc);
        if (dl - ul < 0.01 * span) ul -= margin * span;
        if (uh - dh < 0.01 * span) uh += margin * span;
        if (sc == PLOT_LOG10) break;
        int m2, e2;
        scale_lin_step(ul, uh, max_ticks, &m2, &e2);
        double st2 = scale_scaled(m2, e2);
        if (st2 <= st_prev * (1 + 1e-12)) break;
        st_prev = st2;
    }
    *lo = sc == PLOT_LOG10 ? pow(10, ul) : ul;
    *hi = sc == PLOT_LOG10 ? pow(10, uh) : uh;
}

static int max_ticks_for(double len, double per)
{
    int n = (int)(len / per);
    return n < 3 ? 3 : n > 8 ? 8 : n;
}

static void axis_ticks(axis_layout *a, plot_scale sc, int max_ticks)
{
    scale_tick_kind kind;
    a->ulo = fwd(a->lo, sc);
    a->uhi = fwd(a->hi, sc);
    a->nmajor = scale_ticks(a->lo, a->hi, sc == PLOT_LOG10, max_ticks, a->major, 64, &a->step, &kind);
    if (a->nmajor > 64) a->nmajor = 64;
    a->log_labels = kind != SCALE_TICKS_LINEAR;
    a->nminor = 0;
    if (kind == SCALE_TICKS_DECADES && a->step > 1) {
        /* Unlabelled decades become the minor ticks. */
        for (int k = (int)ceil(a->ulo - SCALE_TICK_EPS); k <= (int)floor(a->uhi + SCALE_TICK_EPS); k++)
            if (a->nminor < 256) a->minor[a->nminor++] = scale_pow10i(k);
    } else if (sc == PLOT_LOG10) {
        a->nminor = plot_minor_ticks(a->lo, a->hi, a->minor, 256);
        if (a->nminor > 256) a->nminor = 256;
    } else if (a->step > 0 && a->nmajor > 0) {
        double lead = a->step / scale_pow10i((int)floor(log10(a->step) + SCALE_TICK_EPS));
        int sub = fabs(lead - 2) < 1e-6 ? 4 : 5;
        double ms = a->step / sub;
        double k0 = ceil(a->lo / ms - SCALE_TICK_EPS), k1 = floor(a->hi / ms + SCALE_TICK_EPS);
        for (double k = k0; k <= k1 && a->nminor < 256; k += 1) a->minor[a->nminor++] = k * ms;
    }
}

static void compute_ranges(plot_fig *f, double ax_len_x, double ax_len_y)
{
    bounds bx, by;
    data_bounds(f, &bx, &by);
    int mx = max_ticks_for(ax_len_x, 5.0 * f->d.font_size);
    int my = max_ticks_for(ax_len_y, 2.6 * f->d.font_size);
    /* 4% of the span, or enough for the largest marker's radius plus 1.5 pt. */
    double rmax = 0;
    for (size_t i = 0; i < f->ns; i++)
        if (f->s[i].st.marker > PLOT_MARKER_NONE && 0.5 * f->s[i].st.marker_size > rmax)
            rmax = 0.5 * f->s[i].st.marker_size;
    double mgx = fmax(0.04, (rmax + 1.5) / ax_len_x), mgy = fmax(0.04, (rmax + 1.5) / ax_len_y);
    if (range_fixed(f->d.xmin, f->d.xmax) && f->err != PLOT_ERR_RANGE) {
        f->ax.lo = f->d.xmin;
        f->ax.hi = f->d.xmax;
    } else {
        auto_range(bx, f->d.xscale, f->d.tight, mx, mgx, &f->ax.lo, &f->ax.hi);
    }
    if (range_fixed(f->d.ymin, f->d.ymax) && f->err != PLOT_ERR_RANGE) {
        f->ay.lo = f->d.ymin;
        f->ay.hi = f->d.ymax;
    } else {
        auto_range(by, f->d.yscale, f->d.tight, my, mgy, &f->ay.lo, &f->ay.hi);
    }
    axis_ticks(&f->ax, f->d.xscale, mx);
    axis_ticks(&f->ay, f->d.yscale, my);
}

static bool in_legend(const series *s)
{
    return s->label && s->kind != S_TEXT && s->kind != S_NOTE && s->kind != S_IMAGE;
}

#define LEGEND_SAMPLE 20.0

static void legend_size(plot_fig *f, cairo_t *cr)
{
    double fs = f->d.font_size;
    double w = 0;
    f->nlegend = 0;
    for (size_t i = 0; i < f->ns; i++)
        if (in_legend(&f->s[i])) {
            double tw = text_width(cr, f->s[i].label, fs);
            if (tw > w) w = tw;
            f->nlegend++;
        }
    f->legend_w = 0.5 * fs + LEGEND_SAMPLE + 0.5 * fs + w + 0.6 * fs;
    f->legend_h = f->nlegend * 1.4 * fs + 0.5 * fs;
}

static double map_x(const plot_fig *f, double x)
{
    double u = (fwd(x, f->d.xscale) - f->ax.ulo) / (f->ax.uhi - f->ax.ulo);
    double p = f->bx0 + u * (f->bx1 - f->bx0);
    return p < -1e6 ? -1e6 : p > 1e6 ? 1e6 : p;
}

static double map_y(const plot_fig *f, double y)
{
    double u = (fwd(y, f->d.yscale) - f->ay.ulo) / (f->ay.uhi - f->ay.ulo);
    double p = f->by1 - u * (f->by1 - f->by0);
    return p < -1e6 ? -1e6 : p > 1e6 ? 1e6 : p;
}

/* How many data points (and samples along lines) fall in a rectangle. */
static size_t crowding(const plot_fig *f, double x0, double y0, double x1, double y1)
{
    size_t n = 0;
    for (size_t i = 0; i < f->ninsets; i++) {
        const inset *in = &f->insets[i];
        double bw = f->bx1 - f->bx0, bh = f->by1 - f->by0;
        double ix0 = f->bx0 + in->fx0 * bw, ix1 = f->bx0 + in->fx1 * bw;
        double iy0 = f->by1 - in->fy1 * bh, iy1 = f->by1 - in->fy0 * bh;
        if (ix1 > x0 && ix0 < x1 && iy1 > y0 && iy0 < y1) n += 100000;
    }
    plot_scale xs = f->d.xscale, ys = f->d.yscale;
    for (size_t i = 0; i < f->ns; i++) {
        const series *s = &f->s[i];
        if (s->kind == S_IMAGE) {
            double a = map_x(f, s->x0), b = map_x(f, s->x1), c = map_y(f, s->y0),
                   d = map_y(f, s->y1);
            if (fmax(a, b) > x0 && fmin(a, b) < x1 && fmax(c, d) > y0 && fmin(c, d) < y1) n += 50;
            continue;
        }
        if (s->kind == S_HLINE || s->kind == S_VLINE) {
            if (!usable(s->x[0], s->kind == S_HLINE ? ys : xs)) continue;
            double p = s->kind == S_HLINE ? map_y(f, s->x[0]) : map_x(f, s->x[0]);
            if (s->kind == S_HLINE ? (p > y0 && p < y1) : (p > x0 && p < x1)) n += 20;
            continue;
        }
        if (s->kind == S_NOTE) {
            double nx = f->bx0 + s->x[0] * (f->bx1 - f->bx0), ny = f->by1 - s->y[0] * (f->by1 - f->by0);
            if (nx + 20 > x0 && nx < x1 && ny + 10 > y0 && ny < y1) n += 50;
            continue;
        }
        if (s->kind == S_TEXT || s->kind == S_LABELS) {
            /* Text extends to the right of its anchor: about 0.55 em per byte. */
            double em = f->d.font_size;
            for (size_t k = 0; k < s->n; k++) {
                if (!usable(s->x[k], xs) || !usable(s->y[k], ys)) continue;
                const char *t = s->kind == S_TEXT ? s->text : s->texts[k];
                double tx = map_x(f, s->x[k]), ty = map_y(f, s->y[k]);
                double tw = 0.55 * em * (double)strlen(t) + (s->kind == S_LABELS ? 0.6 * em : 0);
                double ty0 = s->kind == S_TEXT ? ty - 0.5 * em : ty - 1.4 * em;
                if (tx + tw > x0 && tx < x1 && ty + 0.5 * em > y0 && ty0 < y1) n += 50;
            }
            continue;
        }
        double px = 0, py = 0;
        bool prev = false;
        for (size_t k = 0; k < s->n; k++) {
            if (!usable(s->x[k], xs) || !usable(s->y[k], ys)) {
                prev = false;
                continue;
            }
            double qx = map_x(f, s->x[k]), qy = map_y(f, s->y[k]);
            int samples = 1;
            if (prev && (s->kind == S_LINE || s->kind == S_STEP)) {
                double len = fabs(qx - px) + fabs(qy - py);
                samples = 1 + (int)fmin(20, len / 4);
            }
            for (int j = 1; j <= samples; j++) {
                double t = (double)j / samples;
                double sx = prev ? px + t * (qx - px) : qx;
                double sy = prev ? (s->kind == S_STEP ? py : py + t * (qy - py)) : qy;
                if (sx >= x0 && sx <= x1 && sy >= y0 && sy <= y1) n++;
            }
            px = qx;
            py = qy;
            prev = true;
        }
    }
    return n;
}

static void place_legend(plot_fig *f)
{
    double pad = 0.6 * f->d.font_size;
    double w = f->legend_w, h = f->legend_h;
    double xl = f->bx0 + pad, xr = f->bx1 - pad - w, yt = f->by0 + pad, yb = f->by1 - pad - h;
    plot_legend_pos pos = f->d.legend;
    if (pos == PLOT_LEGEND_OUTSIDE) {
        f->legend_x = f->bx1 + pad;
        f->legend_y = f->by0;
        return;
    }
    if (pos == PLOT_LEGEND_AUTO) {
        static const plot_legend_pos order[4] = {PLOT_LEGEND_UPPER_RIGHT, PLOT_LEGEND_UPPER_LEFT,
                                                 PLOT_LEGEND_LOWER_RIGHT, PLOT_LEGEND_LOWER_LEFT};
        size_t best = (size_t)-1;
        for (int i = 0; i < 4; i++) {
            double x = (order[i] == PLOT_LEGEND_UPPER_LEFT || order[i] == PLOT_LEGEND_LOWER_LEFT)
                           ? xl : xr;
            double y = (order[i] == PLOT_LEGEND_UPPER_RIGHT || order[i] == PLOT_LEGEND_UPPER_LEFT)
                           ? yt : yb;
            size_t c = crowding(f, x - 2, y - 2, x + w + 2, y + h + 2);
            if (c < best) {
                best = c;
                pos = order[i];
            }
        }
    }
    f->legend_x = (pos == PLOT_LEGEND_UPPER_LEFT || pos == PLOT_LEGEND_LOWER_LEFT) ? xl : xr;
    f->legend_y = (pos == PLOT_LEGEND_LOWER_LEFT || pos == PLOT_LEGEND_LOWER_RIGHT) ? yb : yt;
}

static double max_label_width(cairo_t *cr, const axis_layout *a, double fs)
{
    double w = 0;
    char buf[128];
    for (int i = 0; i < a->nmajor; i++) {
        tick_label(a, a->major[i], buf, sizeof buf);
        double tw = text_width(cr, buf, fs);
        if (tw > w) w = tw;
    }
    return w;
}

/* Lays out f in the rectangle (ox, oy, W, H), then its insets.  cr measures text. */
static void layout(plot_fig *f, cairo_t *cr, double ox, double oy, double W, double H)
{
    double fs = f->d.font_size, lfs = fs + 1, tfs = fs + 2, pad = 0.45 * fs, gap = 0.4 * fs;
    f->ox = ox;
    f->oy = oy;
    f->W = W;
    f->H = H;
    compute_ranges(f, 0.75 * W, 0.7 * H);
    legend_size(f, cr);

    double ylab_w = max_label_width(cr, &f->ay, fs);
    double xlab_h = f->ax.log_labels ? 1.15 * fs : 0.75 * fs;
    double top = pad + (f->title ? 0.75 * tfs + pad : 0.4 * fs);
    if (f->ay.log_labels) top += 0.2 * fs;
    double bottom = gap + xlab_h + (f->xlabel ? pad + 0.95 * lfs : 0) + pad +
                    (f->caption ? 0.95 * fs + pad : 0);
    double left = pad + (f->ylabel ? 0.95 * lfs + pad : 0) + ylab_w + gap;
    double right = pad + fmax(0.4 * fs, 0.5 * max_label_width(cr, &f->ax, fs));
    double cb_room = 0;
    if (f->has_cbar) {
        axis_layout *c = &f->ac;
        c->lo = f->cmin;
        c->hi = f->cmax;
        axis_ticks(c, PLOT_LINEAR, max_ticks_for(H - top - bottom, 2.6 * fs));
        cb_room = 0.9 * fs + 1.1 * fs + gap + max_label_width(cr, c, fs) +
                  (f->cbar_label ? pad + 0.95 * lfs : 0) + pad;
    }
    if (f->nlegend > 0 && f->d.legend == PLOT_LEGEND_OUTSIDE) right += f->legend_w + 0.6 * fs;
    f->bx0 = ox + left;
    f->bx1 = ox + W - right - cb_room;
    f->by0 = oy + top;
    f->by1 = oy + H - bottom;
    if (f->bx1 - f->bx0 < 10) f->bx1 = f->bx0 + 10;
    if (f->by1 - f->by0 < 10) f->by1 = f->by0 + 10;
    if (f->d.equal_aspect && f->d.xscale == PLOT_LINEAR && f->d.yscale == PLOT_LINEAR) {
        double aw = f->bx1 - f->bx0, ah = f->by1 - f->by0;
        double sx = aw / (f->ax.hi - f->ax.lo), sy = ah / (f->ay.hi - f->ay.lo);
        if (sx > sy) {
            double nw = sy * (f->ax.hi - f->ax.lo);
            f->bx0 += 0.5 * (aw - nw);
            f->bx1 = f->bx0 + nw;
        } else {
            double nh = sx * (f->ay.hi - f->ay.lo);
            f->by0 += 0.5 * (ah - nh);
            f->by1 = f->by0 + nh;
        }
    }
    f->cb_x0 = f->bx1 + 0.9 * fs;
    f->cb_x1 = f->cb_x0 + 1.1 * fs;
    if (f->nlegend > 0) place_legend(f);
    for (size_t i = 0; i < f->ninsets; i++) {
        const inset *in = &f->insets[i];
        double bw = f->bx1 - f->bx0, bh = f->by1 - f->by0;
        layout(in->fig, cr, f->bx0 + in->fx0 * bw, f->by1 - in->fy1 * bh,
               (in->fx1 - in->fx0) * bw, (in->fy1 - in->fy0) * bh);
    }
}

/* A scratch context for text metrics. */
static cairo_t *measure_context(cairo_surface_t **surf)
{
    *surf = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, 1, 1);
    cairo_t *cr = cairo_create(*surf);
    font_setup(cr);
    return cr;
}

static void layout_alone(plot_fig *f)
{
    cairo_surface_t *s;
    cairo_t *cr = measure_context(&s);
    layout(f, cr, 0, 0, f->d.width, f->d.height);
    cairo_destroy(cr);
    cairo_surface_destroy(s);
}

void plot_range(plot_fig *f, double r[4])
{
    if (!f) return;
    if (!f->is_inset) layout_alone(f);
    r[0] = f->ax.lo;
    r[1] = f->ax.hi;
    r[2] = f->ay.lo;
    r[3] = f->ay.hi;
}

bool plot_map(plot_fig *f, double x, double y, double *px, double *py)
{
    if (!f) return false;
    if (!f->is_inset) layout_alone(f);
    if (!usable(x, f->d.xscale) || !usable(y, f->d.yscale)) return false;
    *px = map_x(f, x) - (f->is_inset ? 0 : f->ox);
    *py = map_y(f, y) - (f->is_inset ? 0 : f->oy);
    return true;
}

/* ---------------------------------------------------------------------------------------
 * Drawing
 */

static void set_dash(cairo_t *cr, plot_dash dash, double lw)
{
    double u = lw < 1 ? 1 : lw;
    double dashed[2] = {4.5 * u, 2.5 * u}, dotted[2] = {0.01, 2.0 * u},
           dashdot[4] = {4.5 * u, 2 * u, 0.01, 2 * u};
    cairo_set_line_cap(cr, dash == PLOT_DOTTED || dash == PLOT_DASHDOT ? CAIRO_LINE_CAP_ROUND
                                                                       : CAIRO_LINE_CAP_BUTT);
    switch (dash) {
    case PLOT_DASHED: cairo_set_dash(cr, dashed, 2, 0); break;
    case PLOT_DOTTED: cairo_set_dash(cr, dotted, 2, 0); break;
    case PLOT_DASHDOT: cairo_set_dash(cr, dashdot, 4, 0); break;
    default: cairo_set_dash(cr, NULL, 0, 0); break;
    }
}

static void draw_marker(cairo_t *cr, plot_marker m, double x, double y, double size,
                        bool open, unsigned rgb)
{
    double r = 0.5 * size;
    cairo_new_path(cr);
    switch (m) {
    case PLOT_MARKER_CIRCLE: cairo_arc(cr, x, y, r, 0, 2 * PI); break;
    case PLOT_MARKER_SQUARE: cairo_rectangle(cr, x - 0.9 * r, y - 0.9 * r, 1.8 * r, 1.8 * r); break;
    case PLOT_MARKER_TRIANGLE:
        cairo_move_to(cr, x, y - 1.15 * r);
        cairo_line_to(cr, x + r, y + 0.6 * r);
        cairo_line_to(cr, x - r, y + 0.6 * r);
        cairo_close_path(cr);
        break;
    case PLOT_MARKER_DIAMOND:
        cairo_move_to(cr, x, y - 1.2 * r);
        cairo_line_to(cr, x + 0.9 * r, y);
        cairo_line_to(cr, x, y + 1.2 * r);
        cairo_line_to(cr, x - 0.9 * r, y);
        cairo_close_path(cr);
        break;
    case PLOT_MARKER_CROSS:
        cairo_move_to(cr, x - 0.8 * r, y - 0.8 * r);
        cairo_line_to(cr, x + 0.8 * r, y + 0.8 * r);
        cairo_move_to(cr, x - 0.8 * r, y + 0.8 * r);
        cairo_line_to(cr, x + 0.8 * r, y - 0.8 * r);
        open = true;
        break;
    case PLOT_MARKER_PLUS:
        cairo_move_to(cr, x - r, y);
        cairo_line_to(cr, x + r, y);
        cairo_move_to(cr, x, y - r);
        cairo_line_to(cr, x, y + r);
        open = true;
        break;
    default: return;
    }
    cairo_set_dash(cr, NULL, 0, 0);
    cairo_set_line_width(cr, 0.9);
    if (open) {
        if (m != PLOT_MARKER_CROSS && m != PLOT_MARKER_PLUS) {
            cairo_set_source_rgb(cr, 1, 1, 1);
            cairo_fill_preserve(cr);
        }
        set_rgb(cr, rgb);
        cairo_stroke(cr);
    } else {
        set_rgb(cr, rgb);
        cairo_fill(cr);
    }
}

static void draw_path(plot_fig *f, cairo_t *cr, const series *s)
{
    plot_scale xs = f->d.xscale, ys = f->d.yscale;
    bool down = false;
    double lasty = 0;
    cairo_new_path(cr);
    for (size_t k = 0; k < s->n; k++) {
        if (!usable(s->x[k], xs) || !usable(s->y[k], ys)) {
            down = false;
            continue;
        }
        double px = map_x(f, s->x[k]), py = map_y(f, s->y[k]);
        if (!down) cairo_move_to(cr, px, py);
        else if (s->kind == S_STEP) {
            cairo_line_to(cr, px, lasty);
            cairo_line_to(cr, px, py);
        } else cairo_line_to(cr, px, py);
        lasty = py;
        down = true;
    }
    set_rgb(cr, s->rgb);
    cairo_set_line_width(cr, s->st.line_width);
    cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
    set_dash(cr, s->st.dash, s->st.line_width);
    cairo_stroke(cr);
}

static void draw_markers(plot_fig *f, cairo_t *cr, const series *s)
{
    if (s->st.marker == PLOT_MARKER_NONE || s->st.marker == PLOT_MARKER_DEFAULT) return;
    for (size_t k = 0; k < s->n; k++)
        if (usable(s->x[k], f->d.xscale) && usable(s->y[k], f->d.yscale))
            draw_marker(cr, s->st.marker, map_x(f, s->x[k]), map_y(f, s->y[k]),
                        s->st.marker_size, s->st.marker_open, s->rgb);
}

static void draw_image(plot_fig *f, cairo_t *cr, const series *s)
{
    cairo_surface_t *img = cairo_image_surface_create(CAIRO_FORMAT_RGB24, s->w, s->h);
    if (cairo_surface_status(img) != CAIRO_STATUS_SUCCESS) {
        fig_fail(f, PLOT_ERR_NOMEM, "cannot allocate the image surface");
        cairo_surface_destroy(img);
        return;
    }
    cairo_surface_flush(img);
    unsigned char *data = cairo_image_surface_get_data(img);
    int stride = cairo_image_surface_get_stride(img);
    for (int j = 0; j < s->h; j++) {
        uint32_t *row = (uint32_t *)(void *)(data + (size_t)j * (size_t)stride);
        const uint8_t *src = s->img + (size_t)j * (size_t)s->w * 3;
        for (int i = 0; i < s->w; i++)
            row[i] = ((uint32_t)src[3 * i] << 16) | ((uint32_t)src[3 * i + 1] << 8) | src[3 * i + 2];
    }
    cairo_surface_mark_dirty(img);
    double px0 = map_x(f, s->x0), px1 = map_x(f, s->x1), py0 = map_y(f, s->y1),
           py1 = map_y(f, s->y0);
    cairo_save(cr);
    cairo_translate(cr, px0, py0);
    cairo_scale(cr, (px1 - px0) / s->w, (py1 - py0) / s->h);
    cairo_set_source_surface(cr, img, 0, 0);
    cairo_pattern_set_filter(cairo_get_source(cr), CAIRO_FILTER_NEAREST);
    cairo_rectangle(cr, 0, 0, s->w, s->h);
    cairo_fill(cr);
    cairo_restore(cr);
    cairo_surface_destroy(img);
}

static void draw_legend(plot_fig *f, cairo_t *cr)
{
    double fs = f->d.font_size, x = f->legend_x, y = f->legend_y;
    cairo_rectangle(cr, x, y, f->legend_w, f->legend_h);
    cairo_set_source_rgba(cr, 1, 1, 1, 0.88);
    cairo_fill_preserve(cr);
    cairo_set_source_rgb(cr, 0.7, 0.7, 0.7);
    cairo_set_line_width(cr, 0.5);
    cairo_set_dash(cr, NULL, 0, 0);
    cairo_stroke(cr);
    double row = y + 0.25 * fs + 0.7 * fs;
    for (size_t i = 0; i < f->ns; i++) {
        const series *s = &f->s[i];
        if (!in_legend(s)) continue;
        double sx0 = x + 0.5 * fs, sx1 = sx0 + LEGEND_SAMPLE;
        if (s->kind == S_LINE || s->kind == S_STEP || s->kind == S_HLINE || s->kind == S_VLINE) {
            cairo_move_to(cr, sx0, row);
            cairo_line_to(cr, sx1, row);
            set_rgb(cr, s->rgb);
            cairo_set_line_width(cr, s->st.line_width);
            set_dash(cr, s->st.dash, s->st.line_width);
            cairo_stroke(cr);
        }
        if (s->st.marker != PLOT_MARKER_NONE && s->st.marker != PLOT_MARKER_DEFAULT)
            draw_marker(cr, s->st.marker, 0.5 * (sx0 + sx1), row, s->st.marker_size,
                        s->st.marker_open, s->rgb);
        cairo_set_source_rgb(cr, 0, 0, 0);
        text_at(cr, sx1 + 0.5 * fs, row, s->label, fs, 0, 0.5);
        row += 1.4 * fs;
    }
}

static void draw_ticks(plot_fig *f, cairo_t *cr)
{
    double fs = f->d.font_size, gap = 0.4 * fs, major = 0.45 * fs, minor = 0.25 * fs;
    char buf[128];
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_set_dash(cr, NULL, 0, 0);
    cairo_set_line_cap(cr, CAIRO_LINE_CAP_BUTT);
    cairo_set_line_width(cr, 0.6);
    for (int pass = 0; pass < 2; pass++) {
        const axis_layout *a = &f->ax;
        const double *t = pass ? a->minor : a->major;
        int n = pass ? a->nminor : a->nmajor;
        double len = pass ? minor : major;
        for (int i = 0; i < n; i++) {
            double px = map_x(f, t[i]);
            if (px < f->bx0 - 0.01 || px > f->bx1 + 0.01) continue;
            cairo_move_to(cr, px, f->by1);
            cairo_line_to(cr, px, f->by1 - len);
            cairo_move_to(cr, px, f->by0);
            cairo_line_to(cr, px, f->by0 + len);
        }
        a = &f->ay;
        t = pass ? a->minor : a->major;
        n = pass ? a->nminor : a->nmajor;
        for (int i = 0; i < n; i++) {
            double py = map_y(f, t[i]);
            if (py < f->by0 - 0.01 || py > f->by1 + 0.01) continue;
            cairo_move_to(cr, f->bx0, py);
            cairo_line_to(cr, f->bx0 + len, py);
            cairo_move_to(cr, f->bx1, py);
            cairo_line_to(cr, f->bx1 - len, py);
        }
    }
    cairo_stroke(cr);
    double xtop = f->by1 + gap + (f->ax.log_labels ? 0.4 * fs : 0);
    for (int i = 0; i < f->ax.nmajor; i++) {
        double px = map_x(f, f->ax.major[i]);
        if (px < f->bx0 - 0.01 || px > f->bx1 + 0.01) continue;
        tick_label(&f->ax, f->ax.major[i], buf, sizeof buf);
        text_at(cr, px, xtop, buf, fs, 0.5, 0);
    }
    for (int i = 0; i < f->ay.nmajor; i++) {
        double py = map_y(f, f->ay.major[i]);
        if (py < f->by0 - 0.01 || py > f->by1 + 0.01) continue;
        tick_label(&f->ay, f->ay.major[i], buf, sizeof buf);
        text_at(cr, f->bx0 - gap, py, buf, fs, 1, 0.5);
    }
}

static void draw_colorbar(plot_fig *f, cairo_t *cr)
{
    double fs = f->d.font_size, gap = 0.4 * fs, pad = 0.45 * fs;
    double x0 = f->cb_x0, x1 = f->cb_x1, y0 = f->by0, y1 = f->by1;
    cairo_surface_t *img = cairo_image_surface_create(CAIRO_FORMAT_RGB24, 1, 256);
    if (cairo_surface_status(img) == CAIRO_STATUS_SUCCESS) {
        cairo_surface_flush(img);
        unsigned char *data = cairo_image_surface_get_data(img);
        int stride = cairo_image_surface_get_stride(img);
        for (int j = 0; j < 256; j++) {
            uint8_t c[3];
            plot_colormap(f->cmap, 1.0 - j / 255.0, c);
            *(uint32_t *)(void *)(data + (size_t)j * (size_t)stride) =
                ((uint32_t)c[0] << 16) | ((uint32_t)c[1] << 8) | c[2];
        }
        cairo_surface_mark_dirty(img);
        cairo_save(cr);
        cairo_translate(cr, x0, y0);
        cairo_scale(cr, x1 - x0, (y1 - y0) / 256.0);
        cairo_set_source_surface(cr, img, 0, 0);
        cairo_pattern_set_extend(cairo_get_source(cr), CAIRO_EXTEND_PAD);
        cairo_rectangle(cr, 0, 0, 1, 256);
        cairo_fill(cr);
        cairo_restore(cr);
    }
    cairo_surface_destroy(img);
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_set_line_width(cr, 0.6);
    cairo_set_dash(cr, NULL, 0, 0);
    cairo_rectangle(cr, x0, y0, x1 - x0, y1 - y0);
    cairo_stroke(cr);
    const axis_layout *a = &f->ac;
    double wmax = 0;
    char buf[128];
    for (int i = 0; i < a->nmajor; i++) {
        double py = y1 - (a->major[i] - a->lo) / (a->hi - a->lo) * (y1 - y0);
        cairo_move_to(cr, x1, py);
        cairo_line_to(cr, x1 - 0.3 * fs, py);
        cairo_stroke(cr);
        tick_label(a, a->major[i], buf, sizeof buf);
        text_at(cr, x1 + gap, py, buf, fs, 0, 0.5);
        double w = text_width(cr, buf, fs);
        if (w > wmax) wmax = w;
    }
    if (f->cbar_label) {
        cairo_save(cr);
        cairo_translate(cr, x1 + gap + wmax + pad, 0.5 * (y0 + y1));
        cairo_rotate(cr, PI / 2);
        text_at(cr, 0, 0, f->cbar_label, fs + 1, 0.5, 1);
        cairo_restore(cr);
    }
}

static void draw_fig(plot_fig *f, cairo_t *cr)
{
    double fs = f->d.font_size, lfs = fs + 1, tfs = fs + 2, pad = 0.45 * fs;
    double bw = f->bx1 - f->bx0, bh = f->by1 - f->by0;
    cairo_save(cr);
    if (f->is_inset) {
        cairo_rectangle(cr, f->ox, f->oy, f->W, f->H);
        cairo_set_source_rgb(cr, 1, 1, 1);
        cairo_fill(cr);
    }
    if (f->d.grid) {
        cairo_set_source_rgb(cr, 0.88, 0.88, 0.88);
        cairo_set_line_width(cr, 0.5);
        for (int i = 0; i < f->ax.nmajor; i++) {
            double px = map_x(f, f->ax.major[i]);
            cairo_move_to(cr, px, f->by0);
            cairo_line_to(cr, px, f->by1);
        }
        for (int i = 0; i < f->ay.nmajor; i++) {
            double py = map_y(f, f->ay.major[i]);
            cairo_move_to(cr, f->bx0, py);
            cairo_line_to(cr, f->bx1, py);
        }
        cairo_stroke(cr);
    }
    /* Data, clipped to the axes box: images first, then lines, then markers and text. */
    cairo_save(cr);
    cairo_rectangle(cr, f->bx0, f->by0, bw, bh);
    cairo_clip(cr);
    for (size_t i = 0; i < f->ns; i++)
        if (f->s[i].kind == S_IMAGE) draw_image(f, cr, &f->s[i]);
    for (size_t i = 0; i < f->ns; i++) {
        const series *s = &f->s[i];
        if (s->kind == S_HLINE || s->kind == S_VLINE) {
            bool h = s->kind == S_HLINE;
            if (!usable(s->x[0], h ? f->d.yscale : f->d.xscale)) continue;
            double p = h ? map_y(f, s->x[0]) : map_x(f, s->x[0]);
            cairo_new_path(cr);
            if (h) {
                cairo_move_to(cr, f->bx0, p);
                cairo_line_to(cr, f->bx1, p);
            } else {
                cairo_move_to(cr, p, f->by0);
                cairo_line_to(cr, p, f->by1);
            }
            set_rgb(cr, s->rgb);
            cairo_set_line_width(cr, s->st.line_width);
            set_dash(cr, s->st.dash, s->st.line_width);
            cairo_stroke(cr);
        } else if ((s->kind == S_LINE || s->kind == S_STEP) && !s->st.on_top) {
            draw_path(f, cr, s);
        }
    }
    for (size_t i = 0; i < f->ns; i++) {
        const series *s = &f->s[i];
        if ((s->kind == S_LINE || s->kind == S_STEP || s->kind == S_POINTS || s->kind == S_LABELS) &&
            !s->st.on_top)
            draw_markers(f, cr, s);
    }
    for (size_t i = 0; i < f->ns; i++) { /* lines over the markers */
        const series *s = &f->s[i];
        if ((s->kind == S_LINE || s->kind == S_STEP) && s->st.on_top) {
            draw_path(f, cr, s);
            draw_markers(f, cr, s);
        }
    }
    for (size_t i = 0; i < f->ns; i++) { /* reference-line labels, readable over the data */
        const series *s = &f->s[i];
        if ((s->kind != S_HLINE && s->kind != S_VLINE) || !s->text) continue;
        bool h = s->kind == S_HLINE;
        if (!usable(s->x[0], h ? f->d.yscale : f->d.xscale)) continue;
        double p = h ? map_y(f, s->x[0]) : map_x(f, s->x[0]);
        double tw = text_width(cr, s->text, fs - 1), th = 0.73 * (fs - 1), m = 0.2 * fs;
        cairo_save(cr);
        if (h) {
            double x1 = f->bx1 - 0.4 * fs, yb = p - 0.3 * fs;
            cairo_rectangle(cr, x1 - tw - m, yb - th - m, tw + 2 * m, th + 2 * m);
        } else {
            cairo_translate(cr, p - 0.3 * fs, f->by0 + 0.5 * fs);
            cairo_rotate(cr, -PI / 2);
            cairo_rectangle(cr, -tw - m, -th - m, tw + 2 * m, th + 2 * m);
        }
        cairo_set_source_rgba(cr, 1, 1, 1, 0.85);
        cairo_fill(cr);
        set_rgb(cr, s->rgb);
        if (h)
            text_at(cr, f->bx1 - 0.4 * fs, p - 0.3 * fs, s->text, fs - 1, 1, 1);
        else
            text_at(cr, 0, 0, s->text, fs - 1, 1, 1);
        cairo_restore(cr);
    }
    for (size_t i = 0; i < f->ns; i++) {
        const series *s = &f->s[i];
        if (s->kind == S_LABELS) {
            set_rgb(cr, 0x202020);
            for (size_t k = 0; k < s->n; k++)
                if (usable(s->x[k], f->d.xscale) && usable(s->y[k], f->d.yscale))
                    text_at(cr, map_x(f, s->x[k]) + 0.5 * s->st.marker_size + 0.2 * fs,
                            map_y(f, s->y[k]) - 0.5 * s->st.marker_size, s->texts[k], fs - 1,
                            0, 1);
        }
        if (s->kind == S_TEXT && usable(s->x[0], f->d.xscale) && usable(s->y[0], f->d.yscale)) {
            cairo_set_source_rgb(cr, 0, 0, 0);
            text_at(cr, map_x(f, s->x[0]), map_y(f, s->y[0]), s->text, fs, 0, 0.5);
        }
        if (s->kind == S_NOTE) {
            cairo_set_source_rgb(cr, 0, 0, 0);
            text_at(cr, f->bx0 + s->x[0] * bw, f->by1 - s->y[0] * bh, s->text, fs, 0, 0);
        }
    }
    cairo_restore(cr);
    /* Frame, ticks, labels. */
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_set_line_width(cr, 0.8);
    cairo_set_dash(cr, NULL, 0, 0);
    cairo_rectangle(cr, f->bx0, f->by0, bw, bh);
    cairo_stroke(cr);
    draw_ticks(f, cr);
    if (f->title) text_at(cr, 0.5 * (f->bx0 + f->bx1), f->oy + pad, f->title, tfs, 0.5, 0);
    double cap_h = f->caption ? 0.95 * fs + pad : 0;
    if (f->xlabel)
        text_at(cr, 0.5 * (f->bx0 + f->bx1), f->oy + f->H - pad - cap_h, f->xlabel, lfs, 0.5, 1);
    if (f->caption) text_at(cr, f->ox + pad, f->oy + f->H - pad, f->caption, fs, 0, 1);
    if (f->ylabel) {
        cairo_save(cr);
        cairo_translate(cr, f->ox + pad, 0.5 * (f->by0 + f->by1));
        cairo_rotate(cr, -PI / 2);
        text_at(cr, 0, 0, f->ylabel, lfs, 0.5, 0);
        cairo_restore(cr);
    }
    if (f->has_cbar) draw_colorbar(f, cr);
    if (f->nlegend > 0 && f->d.legend != PLOT_LEGEND_NONE) draw_legend(f, cr);
    for (size_t i = 0; i < f->ninsets; i++) draw_fig(f->insets[i].fig, cr);
    cairo_restore(cr);
}

/* ---------------------------------------------------------------------------------------
 * Output
 */

typedef struct page {
    plot_fig **figs;     /* panels, row-major */
    int rows, cols;
    double pw, ph;       /* panel size, points */
    double dpi;
} page;

static plot_code cairo_code(cairo_status_t st)
{
    if (st == CAIRO_STATUS_NO_MEMORY) return PLOT_ERR_NOMEM;
    if (st == CAIRO_STATUS_WRITE_ERROR || st == CAIRO_STATUS_FILE_NOT_FOUND) return PLOT_ERR_IO;
    return PLOT_ERR_CAIRO;
}

static void draw_page(const page *pg, cairo_t *cr)
{
    font_setup(cr);
    for (int r = 0; r < pg->rows; r++)
        for (int c = 0; c < pg->cols; c++) {
            plot_fig *f = pg->figs[r * pg->cols + c];
            layout(f, cr, c * pg->pw, r * pg->ph, pg->pw, pg->ph);
            draw_fig(f, cr);
        }
}

/* The file a page is written to: PATH.tmp, renamed to PATH once every byte is written and
 * the file closed, so that a failed write (a full disk) leaves no file cut short. */
typedef struct sink {
    FILE *f;
    bool failed;
} sink;

static cairo_status_t sink_write(void *closure, const unsigned char *data, unsigned int length)
{
    sink *k = closure;
    if (k->failed || fwrite(data, 1, length, k->f) != length) {
        k->failed = true;
        return CAIRO_STATUS_WRITE_ERROR;
    }
    return CAIRO_STATUS_SUCCESS;
}

static plot_code save_one(const page *pg, const char *path, unsigned fmt, plot_err *err)
{
    double W = pg->cols * pg->pw, H = pg->rows * pg->ph;
    size_t len = strlen(path);
    char *tmp = malloc(len + 5);
    if (!tmp) return err_fill(err, PLOT_ERR_NOMEM, "out of memory");
    memcpy(tmp, path, len);
    memcpy(tmp + len, ".tmp", 5);
    sink k = {fopen(tmp, "wb"), false};
    if (!k.f) {
        plot_code rc = err_fill(err, PLOT_ERR_IO, "%s: %s", tmp, strerror(errno));
        free(tmp);
        return rc;
    }
    cairo_surface_t *surf;
    if (fmt == PLOT_PNG) {
        double sc = pg->dpi / 72.0;
        surf = cairo_image_surface_create(CAIRO_FORMAT_ARGB32, (int)ceil(W * sc - 1e-9),
                                          (int)ceil(H * sc - 1e-9));
    } else if (fmt == PLOT_PDF) {
        surf = cairo_pdf_surface_create_for_stream(sink_write, &k, W, H);
    } else {
        surf = cairo_svg_surface_create_for_stream(sink_write, &k, W, H);
    }
    cairo_status_t st = cairo_surface_status(surf);
    if (st == CAIRO_STATUS_SUCCESS) {
        cairo_t *cr = cairo_create(surf);
        if (fmt == PLOT_PNG) cairo_scale(cr, pg->dpi / 72.0, pg->dpi / 72.0);
        cairo_set_source_rgb(cr, 1, 1, 1);
        cairo_paint(cr);
        draw_page(pg, cr);
        st = cairo_status(cr);
        cairo_destroy(cr);
    }
    if (st == CAIRO_STATUS_SUCCESS) {
        if (fmt == PLOT_PNG) st = cairo_surface_write_to_png_stream(surf, sink_write, &k);
        else {
            cairo_surface_finish(surf);
            st = cairo_surface_status(surf);
        }
    }
    cairo_surface_destroy(surf);
    bool closed = fclose(k.f) == 0;
    plot_code rc = PLOT_ERR_OK;
    if (st != CAIRO_STATUS_SUCCESS)
        rc = err_fill(err, cairo_code(st), "%s: %s", path, cairo_status_to_string(st));
    else if (k.failed || !closed)
        rc = err_fill(err, PLOT_ERR_IO, "%s: a write failed (%s)", path, strerror(errno));
    else if (rename(tmp, path) != 0)
        rc = err_fill(err, PLOT_ERR_IO, "%s: %s", path, strerror(errno));
    if (rc != PLOT_ERR_OK)
        remove(tmp);
    free(tmp);
    return rc;
}

/* First error remembered by f or its insets. */
static const plot_fig *first_error(const plot_fig *f)
{
    if (f->err != PLOT_ERR_OK) return f;
    for (size_t i = 0; i < f->ninsets; i++) {
        const plot_fig *g = first_error(f->insets[i].fig);
        if (g) return g;
    }
    return NULL;
}

static plot_code save_page(const page *pg, const char *stem, unsigned formats, plot_err *err)
{
    if (err) {
        err->code = PLOT_ERR_OK;
        err->msg[0] = 0;
    }
    if (!stem || !*stem) return err_fill(err, PLOT_ERR_ARG, "empty output path");
    if (formats == 0) formats = PLOT_PNG | PLOT_PDF;
    if (formats & ~(unsigned)(PLOT_PNG | PLOT_PDF | PLOT_SVG))
        return err_fill(err, PLOT_ERR_ARG, "unknown format bits 0x%x", formats);
    for (int i = 0; i < pg->rows * pg->cols; i++) {
        const plot_fig *e = first_error(pg->figs[i]);
        if (e) return err_fill(err, e->err, "%s", e->errmsg);
    }
    static const struct {
        unsigned bit;
        const char *ext;
    } kinds[3] = {{PLOT_PNG, ".png"}, {PLOT_PDF, ".pdf"}, {PLOT_SVG, ".svg"}};
    size_t len = strlen(stem);
    char *path = malloc(len + 5);
    if (!path) return err_fill(err, PLOT_ERR_NOMEM, "out of memory");
    plot_code rc = PLOT_ERR_OK;
    for (int k = 0; k < 3 && rc == PLOT_ERR_OK; k++) {
        if (!(formats & kinds[k].bit)) continue;
        memcpy(path, stem, len);
        memcpy(path + len, kinds[k].ext, 5);
        rc = save_one(pg, path, kinds[k].bit, err);
    }
    free(path);
    if (rc == PLOT_ERR_OK)
        for (int i = 0; i < pg->rows * pg->cols; i++) {
            const plot_fig *e = first_error(pg->figs[i]);
            if (e) return err_fill(err, e->err, "%s", e->errmsg);
        }
    return rc;
}

plot_code plot_save(plot_fig *f, const char *stem, unsigned formats, plot_err *err)
{
    if (!f) return err_fill(err, PLOT_ERR_ARG, "figure is NULL");
    if (f->is_inset) return err_fill(err, PLOT_ERR_ARG, "save the parent, not the inset");
    page pg = {&f, 1, 1, f->d.width, f->d.height, f->d.dpi};
    return save_page(&pg, stem, formats, err);
}

struct plot_grid {
    plot_fig **figs;
    int rows, cols;
    double pw, ph, dpi;
};

plot_grid *plot_grid_create(int rows, int cols, const plot_desc *panels)
{
    if (rows <= 0 || cols <= 0 || rows > 64 || cols > 64) return NULL;
    plot_grid *g = calloc(1, sizeof *g);
    if (!g) return NULL;
    int n = rows * cols;
    g->figs = calloc((size_t)n, sizeof *g->figs);
    if (!g->figs) {
        free(g);
        return NULL;
    }
    g->rows = rows;
    g->cols = cols;
    for (int i = 0; i < n; i++) {
        g->figs[i] = plot_create(panels ? &panels[i] : NULL);
        if (!g->figs[i]) {
            plot_grid_destroy(g);
            return NULL;
        }
    }
    g->pw = g->figs[0]->d.width;
    g->ph = g->figs[0]->d.height;
    g->dpi = g->figs[0]->d.dpi;
    for (int i = 0; i < n; i++) {
        g->figs[i]->d.width = g->pw;
        g->figs[i]->d.height = g->ph;
        g->figs[i]->d.dpi = g->dpi;
    }
    return g;
}

plot_fig *plot_grid_panel(plot_grid *g, int i)
{
    if (!g || i < 0 || i >= g->rows * g->cols) return NULL;
    return g->figs[i];
}

plot_code plot_grid_save(plot_grid *g, const char *stem, unsigned formats, plot_err *err)
{
    if (!g) return err_fill(err, PLOT_ERR_ARG, "grid is NULL");
    page pg = {g->figs, g->rows, g->cols, g->pw, g->ph, g->dpi};
    return save_page(&pg, stem, formats, err);
}

void plot_grid_destroy(plot_grid *g)
{
    if (!g) return;
    if (g->figs)
        for (int i = 0; i < g->rows * g->cols; i++) plot_destroy(g->figs[i]);
    free(g->figs);
    free(g);
}

void plot_shutdown(void)
{
    cairo_debug_reset_static_data();
    FcFini();
}
