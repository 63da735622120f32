/* test_plot.c: ticks, tick labels, ranges and rendered pixels of the plotting library. */
#include <cairo.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "plot.h"
#include "testlib.h"

static bool same(const double *got, int n, const double *want, int nw)
{
    if (n != nw) return false;
    for (int i = 0; i < n; i++)
        if (got[i] != want[i] || signbit(got[i]) != signbit(want[i])) return false;
    return true;
}

static const char *list(const double *v, int n)
{
    static char buf[1024];
    size_t k = 0;
    buf[0] = 0;
    for (int i = 0; i < n && k + 32 < sizeof buf; i++)
        k += (size_t)snprintf(buf + k, sizeof buf - k, "%s%.17g", i ? " " : "", v[i]);
    return buf;
}

static void check_ticks(double lo, double hi, plot_scale sc, int max_ticks, const double *want,
                        int nw, const char *property)
{
    double t[64];
    int n = plot_ticks(lo, hi, sc, max_ticks, t, 64, NULL);
    t_check(same(t, n, want, nw), property, "got %d: %s", n, list(t, n < 64 ? n : 64));
}

static void check_str(const char *got, const char *want, const char *property)
{
    t_check(strcmp(got, want) == 0, property, "got \"%s\", want \"%s\"", got, want);
}

static void test_ticks(void)
{
    check_ticks(0, 1, PLOT_LINEAR, 7, (double[]){0, 0.2, 0.4, 0.6, 0.8, 1}, 6,
                "linear 0..1 ticks are 0, 0.2, ..., 1 with the doubles nearest those decimals");
    check_ticks(0, 7.3, PLOT_LINEAR, 7, (double[]){0, 2, 4, 6}, 4,
                "linear 0..7.3 ticks are 0, 2, 4, 6 (step 1 would give 8 > 7)");
    check_ticks(0, 7.3, PLOT_LINEAR, 8, (double[]){0, 1, 2, 3, 4, 5, 6, 7}, 8,
                "linear 0..7.3 with up to 8 ticks steps by 1");
    check_ticks(-3, -1, PLOT_LINEAR, 7, (double[]){-3, -2.5, -2, -1.5, -1}, 5,
                "negative range -3..-1 ticks by 0.5, ends included");
    check_ticks(-0.35, 0.12, PLOT_LINEAR, 7, (double[]){-0.3, -0.2, -0.1, 0, 0.1}, 5,
                "range across zero: the zero tick is +0, not -0 or 1e-17");
    check_ticks(1e-4, 1e2, PLOT_LOG10, 7, (double[]){1e-4, 1e-3, 1e-2, 1e-1, 1, 10, 100}, 7,
                "log 1e-4..1e2 ticks at each of the 7 decades");
    check_ticks(1e-12, 1e12, PLOT_LOG10, 7, (double[]){1e-12, 1e-8, 1e-4, 1, 1e4, 1e8, 1e12},
                7, "log over 25 decades labels every 4th decade, including 10^0");
    check_ticks(0.02, 0.9, PLOT_LOG10, 7, (double[]){0.02, 0.05, 0.1, 0.2, 0.5}, 5,
                "log range under one decade ticks at 1, 2, 5 x 10^k");
    double t[64], step = 0;
    int n = plot_ticks(1, 0, PLOT_LINEAR, 7, t, 64, &step);
    t_check(n == 0, "an empty or reversed range has no ticks", "n = %d", n);
    n = plot_ticks(-1, 10, PLOT_LOG10, 7, t, 64, NULL);
    t_check(n == 0, "a log range reaching <= 0 has no ticks", "n = %d", n);
    n = plot_ticks(0, 1e-9, PLOT_LINEAR, 7, t, 64, &step);
    t_check(n == 6 && step == 2e-10, "tiny linear range 0..1e-9 steps by 2e-10", "n = %d, step %g",
            n, step);
    n = plot_minor_ticks(1, 100, t, 64);
    t_check(n == 16 && t[0] == 2 && t[7] == 9 && t[8] == 20 && t[15] == 90,
            "log minor ticks in 1..100 are 2..9 and 20..90", "n = %d: %s", n, list(t, n));

    double lo, hi;
    bool ok = plot_nice_range(0.13, 0.87, PLOT_LINEAR, &lo, &hi);
    t_check(ok && lo == 0.1 && hi == 0.9, "nice range of 0.13..0.87 is 0.1..0.9",
            "%.17g..%.17g", lo, hi);
    ok = plot_nice_range(3e-3, 42, PLOT_LOG10, &lo, &hi);
    t_check(ok && lo == 1e-3 && hi == 100, "nice log range of 3e-3..42 is 1e-3..1e2 (decades)",
            "%g..%g", lo, hi);
    ok = plot_nice_range(5, 5, PLOT_LINEAR, &lo, &hi);
    t_check(ok && lo < 5 && hi > 5, "a single value is widened into a range", "%g..%g", lo, hi);
    ok = plot_nice_range(0, 10, PLOT_LOG10, &lo, &hi);
    t_check(!ok, "nice log range refuses lo <= 0", "%s", "");
}

static void test_format(void)
{
    char b[64];
    check_str(plot_format_tick(3 * 0.1, 0.1, b, sizeof b), "0.3",
              "3 * 0.1 = 0.30000000000000004 prints as 0.3");
    check_str(plot_format_tick(-1e-17, 0.2, b, sizeof b), "0.0",
              "round-off at zero prints as 0.0 on a 0.2-step axis, without a sign");
    check_str(plot_format_tick(-0.0, 1, b, sizeof b), "0", "-0 prints as 0");
    check_str(plot_format_tick(2.5, 0.5, b, sizeof b), "2.5", "2.5 with step 0.5");
    check_str(plot_format_tick(2, 0.5, b, sizeof b), "2.0", "2 with step 0.5 keeps the step's decimal");
    check_str(plot_format_tick(0.25, 0.25, b, sizeof b), "0.25", "step 0.25 needs two decimals");
    check_str(plot_format_tick(-1500, 500, b, sizeof b), "-1500", "negative integers");
    check_str(plot_format_tick(2e-4, 1e-4, b, sizeof b), "2\xc3\x97" "10^{-4}",
              "tiny steps print m x 10^{k}");
    check_str(plot_format_tick(3e6, 1e6, b, sizeof b), "3\xc3\x97" "10^{6}",
              "huge steps print m x 10^{k}");
    check_str(plot_format_tick(1.5e-5, 5e-6, b, sizeof b), "1.5\xc3\x97" "10^{-5}",
              "scientific mantissa keeps the step's precision");
    check_str(plot_format_log_tick(1e-4, b, sizeof b), "10^{-4}", "decade 1e-4 as 10^{-4}");
    check_str(plot_format_log_tick(1, b, sizeof b), "1", "decade 10^0 as 1");
    check_str(plot_format_log_tick(10, b, sizeof b), "10", "decade 10^1 as 10");
    check_str(plot_format_log_tick(1e2, b, sizeof b), "10^{2}", "decade 100 as 10^{2}");
    check_str(plot_format_log_tick(0.05, b, sizeof b), "0.05", "sub-decade log tick 0.05");
    check_str(plot_format_log_tick(2e-6, b, sizeof b), "2\xc3\x97" "10^{-6}",
              "sub-decade log tick 2e-6 as 2 x 10^{-6}");
}

/* Pixel (r, g, b) of a PNG at a point given in figure points. */
typedef struct png {
    cairo_surface_t *s;
    double k; /* pixels per point */
} png;

static bool png_open(png *p, const char *path, double dpi)
{
    p->s = cairo_image_surface_create_from_png(path);
    p->k = dpi / 72.0;
    return cairo_surface_status(p->s) == CAIRO_STATUS_SUCCESS;
}

static void png_at(const png *p, double x, double y, int rgb[3])
{
    int w = cairo_image_surface_get_width(p->s), h = cairo_image_surface_get_height(p->s);
    int i = (int)floor(x * p->k), j = (int)floor(y * p->k);
    rgb[0] = rgb[1] = rgb[2] = -1;
    if (i < 0 || j < 0 || i >= w || j >= h) return;
    cairo_surface_flush(p->s);
    const unsigned char *d = cairo_image_surface_get_data(p->s);
    uint32_t v;
    memcpy(&v, d + (size_t)j * (size_t)cairo_image_surface_get_stride(p->s) + 4 * (size_t)i, 4);
    rgb[0] = (v >> 16) & 255;
    rgb[1] = (v >> 8) & 255;
    rgb[2] = v & 255;
}

static bool near_rgb(const int c[3], int r, int g, int b, int tol)
{
    return abs(c[0] - r) <= tol && abs(c[1] - g) <= tol && abs(c[2] - b) <= tol;
}

static void check_pixel(plot_fig *f, const png *p, double x, double y, int r, int g, int b,
                        const char *property)
{
    double px = -1, py = -1;
    int c[3] = {-1, -1, -1};
    if (plot_map(f, x, y, &px, &py)) png_at(p, px, py, c);
    t_check(near_rgb(c, r, g, b, 40), property,
            "data (%g, %g) at (%.1f, %.1f) pt is (%d, %d, %d), want about (%d, %d, %d)", x, y, px,
            py, c[0], c[1], c[2], r, g, b);
}

static bool starts_with(const char *path, const char *magic, size_t n)
{
    char buf[16] = {0};
    FILE *fp = fopen(path, "rb");
    if (!fp) return false;
    size_t got = fread(buf, 1, n, fp);
    fclose(fp);
    return got == n && memcmp(buf, magic, n) == 0;
}

static void test_render(void)
{
    plot_fig *f = plot_create(&(plot_desc){.xmin = 0, .xmax = 10, .ymin = 0, .ymax = 10,
                                           .xlabel = "x (mm)", .ylabel = "y (mm)",
                                           .title = "pixels", .legend = PLOT_LEGEND_NONE});
    plot_line(f, (double[]){2, 8}, (double[]){5, 5}, 2,
              &(plot_style){.color = PLOT_RGB(0xff0000), .line_width = 3, .label = "red"});
    plot_line(f, (double[]){0, 10}, (double[]){0, 10}, 2,
              &(plot_style){.color = PLOT_RGB(0x0000ff), .line_width = 3});
    double gx[9], gy[9];
    for (int i = 0; i < 9; i++) gx[i] = 1 + i, gy[i] = 2;
    gy[4] = NAN; /* x = 5 */
    plot_line(f, gx, gy, 9, &(plot_style){.color = PLOT_RGB(0x00c000), .line_width = 3});
    plot_step(f, (double[]){1, 2, 3}, (double[]){9, 8, 7}, 3,
              &(plot_style){.color = PLOT_RGB(0xff00ff), .line_width = 3});
    plot_err e = {0};
    plot_code rc = plot_save(f, "plot_pixels", PLOT_PNG | PLOT_PDF | PLOT_SVG, &e);
    t_check(rc == PLOT_ERR_OK, "a figure with fixed ranges saves as PNG, PDF and SVG", "%s %s",
            plot_err_name(rc), e.msg);
    t_check(starts_with("plot_pixels.png", "\x89PNG\r\n\x1a\n", 8), "PNG starts with its magic",
            "%s", "");
    t_check(starts_with("plot_pixels.pdf", "%PDF-", 5), "PDF starts with %PDF-", "%s", "");
    t_check(starts_with("plot_pixels.svg", "<?xml", 5), "SVG starts with <?xml", "%s", "");
    png p;
    bool ok = png_open(&p, "plot_pixels.png", 200);
    t_check(ok, "the PNG reads back", "%s", "");
    if (ok) {
        int w = cairo_image_surface_get_width(p.s), h = cairo_image_surface_get_height(p.s);
        t_check(w == 1000 && h == 750, "360 x 270 pt at 200 dpi is 1000 x 750 pixels", "%d x %d",
                w, h);
        check_pixel(f, &p, 6.5, 5, 255, 0, 0, "a horizontal line's middle lands on its pixels");
        check_pixel(f, &p, 2.3, 5, 255, 0, 0, "the line near its left end is drawn");
        check_pixel(f, &p, 5, 6, 255, 255, 255, "one data unit above the line is background");
        check_pixel(f, &p, 1, 5, 255, 255, 255, "left of the line's first point is background");
        check_pixel(f, &p, 3, 3, 0, 0, 255, "the diagonal passes through (3, 3)");
        check_pixel(f, &p, 7.5, 7.5, 0, 0, 255, "the diagonal passes through (7.5, 7.5)");
        check_pixel(f, &p, 2.5, 2, 0, 192, 0, "a line with a NaN is drawn away from the gap");
        check_pixel(f, &p, 5, 2, 255, 255, 255, "NaN at x = 5 breaks the line around it");
        check_pixel(f, &p, 1.5, 9, 255, 0, 255, "a step holds y[0] from x[0] to x[1]");
        check_pixel(f, &p, 2, 8.5, 255, 0, 255, "a step jumps vertically at x[1]");
        check_pixel(f, &p, 1.5, 8.5, 255, 255, 255, "a step does not interpolate diagonally");
        double px, py;
        plot_map(f, 0, 5, &px, &py);
        int c[3];
        png_at(&p, px, py, c);
        t_check(c[0] < 100 && c[1] < 100 && c[2] < 100, "the axes frame is at x = xmin",
                "(%d, %d, %d)", c[0], c[1], c[2]);
        png_at(&p, px - 1.5, py, c);
        t_check(near_rgb(c, 255, 255, 255, 20), "nothing is drawn just left of the frame",
                "(%d, %d, %d)", c[0], c[1], c[2]);
        cairo_surface_destroy(p.s);
    }
    plot_destroy(f);
}

static void test_log(void)
{
    plot_fig *f = plot_create(&(plot_desc){.xscale = PLOT_LOG10, .yscale = PLOT_LOG10,
                                           .xlabel = "A / A_{mean}", .ylabel = "P(A)"});
    plot_line(f, (double[]){-1, 0, 1, 100}, (double[]){5, 5, 1, 100}, 4,
              &(plot_style){.color = PLOT_RGB(0x0000ff), .line_width = 3});
    plot_points(f, (double[]){3, 30}, (double[]){-2, 0}, 2, NULL);
    double r[4];
    plot_range(f, r);
    t_check(r[0] > 0.5 && r[0] < 1 && r[1] > 100 && r[1] < 200,
            "log x range covers the positive data 1..100 with a margin, ignoring -1 and 0",
            "%g..%g", r[0], r[1]);
    t_check(r[2] > 0.5 && r[2] < 1 && r[3] > 100 && r[3] < 200,
            "log y range ignores points whose y <= 0", "%g..%g", r[2], r[3]);
    plot_err e;
    plot_code rc = plot_save(f, "plot_log", PLOT_PNG, &e);
    t_check(rc == PLOT_ERR_OK, "a log-log figure with non-positive data saves", "%s", e.msg);
    png p;
    if (png_open(&p, "plot_log.png", 200)) {
        check_pixel(f, &p, 10, 10, 0, 0, 255, "log-log line from (1,1) to (100,100) passes (10,10)");
        check_pixel(f, &p, 3, 3, 0, 0, 255, "and (3,3): straight in log coordinates");
        check_pixel(f, &p, 3, 10, 255, 255, 255, "(3,10) is off the line");
        cairo_surface_destroy(p.s);
    } else {
        t_check(false, "the log PNG reads back", "%s", "");
    }
    plot_destroy(f);

    f = plot_create(&(plot_desc){.yscale = PLOT_LOG10});
    plot_points(f, (double[]){1, 2}, (double[]){0, -3}, 2, NULL);
    plot_range(f, r);
    t_check(r[2] == 1 && r[3] == 10, "log axis with no positive data falls back to 1..10",
            "%g..%g", r[2], r[3]);
    plot_destroy(f);
}

static void test_ranges_and_errors(void)
{
    plot_fig *f = plot_create(NULL);
    plot_points(f, (double[]){0.13, 0.87, NAN}, (double[]){-3.2, 7.9, 100}, 3, NULL);
    double r[4];
    plot_range(f, r);
    t_check(r[0] <= 0.13 && r[1] >= 0.87 && r[2] <= -3.2 && r[3] >= 7.9 && r[3] < 20,
            "automatic range includes all finite data and skips the NaN point",
            "x %g..%g y %g..%g", r[0], r[1], r[2], r[3]);
    plot_destroy(f);

    f = plot_create(NULL);
    plot_line(f, (double[]){0, 0.5, 1}, (double[]){0, 1, 0.5}, 3, NULL);
    plot_range(f, r);
    t_check(r[0] < 0 && r[0] > -0.1 && r[1] > 1 && r[1] < 1.1,
            "data touching the nice end 0..1 get a small margin beyond it", "%g..%g", r[0], r[1]);
    plot_destroy(f);

    f = plot_create(NULL);
    plot_code rc = plot_line(f, NULL, NULL, 0, &(plot_style){.label = "no data"});
    plot_range(f, r);
    t_check(rc == PLOT_ERR_OK && r[0] == 0 && r[1] == 1 && r[2] == 0 && r[3] == 1,
            "an empty series is accepted and leaves the default 0..1 ranges", "%g..%g %g..%g", r[0],
            r[1], r[2], r[3]);
    plot_err e;
    rc = plot_save(f, "plot_empty", PLOT_PNG, &e);
    t_check(rc == PLOT_ERR_OK, "a figure with only an empty series saves", "%s", e.msg);
    rc = plot_save(f, "/nonexistent-dir/plot", PLOT_PNG, &e);
    t_check(rc == PLOT_ERR_IO, "an unwritable PNG path is an IO error", "%s: %s",
            plot_err_name(rc), e.msg);
    rc = plot_save(f, "/nonexistent-dir/plot", PLOT_PDF, &e);
    t_check(rc == PLOT_ERR_IO, "an unwritable PDF path is an IO error", "%s: %s",
            plot_err_name(rc), e.msg);
    rc = plot_line(f, NULL, NULL, 3, NULL);
    t_check(rc == PLOT_ERR_ARG, "NULL data with n > 0 is a bad argument", "%s", plot_err_name(rc));
    rc = plot_save(f, "plot_empty", PLOT_PNG, &e);
    t_check(rc == PLOT_ERR_ARG, "plot_save reports the error remembered from plot_line", "%s",
            plot_err_name(rc));
    plot_destroy(f);

    f = plot_create(&(plot_desc){.xscale = PLOT_LOG10, .xmin = 0, .xmax = 10});
    rc = plot_save(f, "plot_bad", PLOT_PNG, &e);
    t_check(rc == PLOT_ERR_RANGE, "a fixed log range starting at 0 is a RANGE error", "%s",
            plot_err_name(rc));
    plot_destroy(f);
    f = plot_create(&(plot_desc){.ymin = 2, .ymax = 1});
    rc = plot_save(f, "plot_bad", PLOT_PNG, &e);
    t_check(rc == PLOT_ERR_RANGE, "a fixed range with min > max is a RANGE error", "%s",
            plot_err_name(rc));
    plot_destroy(f);
    f = plot_create(&(plot_desc){.yscale = PLOT_LOG10});
    rc = plot_image(f, (const uint8_t[]){0, 0, 0}, 1, 1, 0, 1, 0, 1);
    t_check(rc == PLOT_ERR_ARG, "an image on a log axis is refused", "%s", plot_err_name(rc));
    plot_destroy(f);
    t_check(plot_inset(NULL, 0, 0, 1, 1, NULL) == NULL, "an inset needs a parent", "%s", "");
}

static void test_image_inset_grid(void)
{
    /* 2 x 2 image: row 0 (top) red, green; row 1 blue, white. */
    const uint8_t img[12] = {255, 0, 0, 0, 255, 0, 0, 0, 255, 255, 255, 255};
    plot_fig *f = plot_create(&(plot_desc){.xmin = 0, .xmax = 10, .ymin = 0, .ymax = 10,
                                           .equal_aspect = true, .xlabel = "x (mm)"});
    plot_code rc = plot_image(f, img, 2, 2, 0, 0, 10, 10);
    plot_colorbar(f, PLOT_CMAP_VIRIDIS, -50, 120, "\xcf\x83_{1} (MPa)");
    plot_fig *in = plot_inset(f, 0.55, 0.05, 0.95, 0.45,
                              &(plot_desc){.xmin = 0, .xmax = 1, .ymin = 0, .ymax = 1});
    t_check(in != NULL, "an inset inside [0,1]^2 is created", "%s", "");
    plot_line(in, (double[]){0, 1}, (double[]){0.5, 0.5}, 2,
              &(plot_style){.color = PLOT_RGB(0xffa000), .line_width = 3});
    plot_err e;
    rc = plot_save(f, "plot_image", PLOT_PNG | PLOT_PDF, &e);
    t_check(rc == PLOT_ERR_OK, "image, colour bar and inset save", "%s", e.msg);
    png p;
    if (png_open(&p, "plot_image.png", 200)) {
        check_pixel(f, &p, 2.5, 7.5, 255, 0, 0, "image row 0, column 0 is drawn at the top left");
        check_pixel(f, &p, 7.5, 7.5, 0, 255, 0, "image row 0, column 1 at the top right");
        check_pixel(f, &p, 2.5, 2.5, 0, 0, 255, "image row 1, column 0 at the bottom left");
        check_pixel(f, &p, 0.6, 9.4, 255, 0, 0, "nearest-neighbour: no blending inside a pixel");
        check_pixel(in, &p, 0.5, 0.5, 255, 160, 0, "the inset's line is drawn over the parent");
        check_pixel(in, &p, 0.5, 0.8, 255, 255, 255, "the inset background hides the image");
        double x0, y0, x1, y1;
        plot_map(f, 0, 0, &x0, &y0);
        plot_map(f, 10, 10, &x1, &y1);
        t_close(x1 - x0, y0 - y1, 1e-9, "equal aspect: 10 units are as long in x as in y");
        cairo_surface_destroy(p.s);
    } else {
        t_check(false, "the image PNG reads back", "%s", "");
    }
    plot_destroy(f);

    plot_grid *g = plot_grid_create(1, 2, (plot_desc[]){{.width = 200, .height = 150, .dpi = 144},
                                                        {.yscale = PLOT_LOG10}});
    plot_line(plot_grid_panel(g, 0), (double[]){0, 1}, (double[]){0, 1}, 2, NULL);
    plot_line(plot_grid_panel(g, 1), (double[]){0, 1}, (double[]){1, 1e3}, 2, NULL);
    t_check(plot_grid_panel(g, 2) == NULL, "panel index out of range gives NULL", "%s", "");
    rc = plot_grid_save(g, "plot_grid", PLOT_PNG | PLOT_SVG, &e);
    t_check(rc == PLOT_ERR_OK, "a 1 x 2 grid saves", "%s", e.msg);
    if (png_open(&p, "plot_grid.png", 144)) {
        int w = cairo_image_surface_get_width(p.s), h = cairo_image_surface_get_height(p.s);
        t_check(w == 800 && h == 300, "two 200 x 150 pt panels at 144 dpi make 800 x 300 px",
                "%d x %d", w, h);
        cairo_surface_destroy(p.s);
    }
    plot_grid_destroy(g);
}

static void test_colours(void)
{
    uint8_t a[3], b[3];
    plot_colormap(PLOT_CMAP_VIRIDIS, 0, a);
    plot_colormap(PLOT_CMAP_VIRIDIS, 1, b);
    t_check(a[0] == 68 && a[1] == 1 && a[2] == 84 && b[0] == 253 && b[1] == 231 && b[2] == 37,
            "viridis ends at its published colours", "(%d,%d,%d) (%d,%d,%d)", a[0], a[1], a[2],
            b[0], b[1], b[2]);
    plot_colormap(PLOT_CMAP_COOLWARM, 2.0, a);
    plot_colormap(PLOT_CMAP_COOLWARM, 1.0, b);
    t_check(memcmp(a, b, 3) == 0, "colour map input is clamped to [0, 1]", "%s", "");
    int close = 0;
    for (unsigned k = 0; k < 200; k++) {
        plot_category_rgb(k, a);
        plot_category_rgb(k + 1, b);
        int d = abs(a[0] - b[0]) + abs(a[1] - b[1]) + abs(a[2] - b[2]);
        close += d < 60;
    }
    t_check(close == 0, "neighbouring category colours differ by at least 60 (sum of |dRGB|)",
            "%d close pairs", close);
}

static void test_showcase(void)
{
    /* Every element together, for a look by eye and for the sanitizers. */
    plot_fig *f = plot_create(&(plot_desc){.title = "Crack speed", .xlabel = "2 t c_{r} / L",
                                           .ylabel = "v / c_{r}", .grid = true});
    double x[50], y[50], y2[50];
    for (int i = 0; i < 50; i++) {
        x[i] = 0.02 * i;
        y[i] = 0.6 + 0.5 * sin(0.4 * i);
        y2[i] = 0.5 + 0.2 * cos(0.3 * i);
    }
    plot_line(f, x, y, 50, &(plot_style){.label = "single bond", .marker = PLOT_MARKER_CIRCLE,
                                         .marker_size = 3});
    plot_line(f, x, y2, 50, &(plot_style){.label = "window of 10", .line_width = 2});
    plot_hline(f, 1, "c_{r}", NULL);
    plot_hline(f, 0.7, "0.7 c_{r}", &(plot_style){.dash = PLOT_DOTTED});
    plot_vline(f, 0.5, "t_{1}", NULL);
    plot_labels(f, (double[]){0.2, 0.6}, (double[]){-0.2, -0.3}, (const char *[]){"a = 0.2 mm", "a = 0.1 mm"},
                2, &(plot_style){.marker = PLOT_MARKER_SQUARE});
    plot_note(f, 0.03, 0.97, "(a)");
    plot_text(f, 0.8, 1.2, "10^{-4} s");
    plot_fig *in = plot_inset(f, 0.6, 0.05, 0.98, 0.4, &(plot_desc){.xlabel = "A_{mean}"});
    plot_points(in, (double[]){1, 2, 3}, (double[]){2, 4, 6}, 3, &(plot_style){.marker_open = true});
    plot_err e;
    plot_code rc = plot_save(f, "plot_showcase", 0, &e);
    t_check(rc == PLOT_ERR_OK, "every element together saves as PNG and PDF", "%s", e.msg);
    t_check(starts_with("plot_showcase.pdf", "%PDF-", 5) && starts_with("plot_showcase.png", "\x89PNG", 4),
            "formats = 0 writes PNG and PDF", "%s", "");
    plot_destroy(f);
}

int main(void)
{
    test_ticks();
    test_format();
    test_render();
    test_log();
    test_ranges_and_errors();
    test_image_inset_grid();
    test_colours();
    test_showcase();
    plot_shutdown();
    return t_done();
}
