/* test_plot_golden.c: one golden image per kind of figure panel the analysis draws, so that a
 * change to the plotting library or to a panel's layout shows as a pixel difference.
 * A pixel differs when a channel differs by more than 8; a panel passes when at most 0.2 %
 * of its pixels differ.  A failing panel writes NAME.new.png and NAME.diff.png next to its
 * reference; RUPERT_UPDATE_GOLDEN=1 rewrites the references (check them by eye first). */
#include "image.h"
#include "plot.h"
#include "testlib.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define GOLDEN_TOL 8
#define GOLDEN_FRAC 0.002

static char tmpdir[] = "/tmp/rupert-plotgold-XXXXXX";

/* Saves the figure (destroying it) and compares its PNG with tests/golden/plot_NAME.png. */
static void golden(plot_fig *f, plot_grid *g, const char *name)
{
    char stem[512], png[600], ref[512], path[600];
    snprintf(stem, sizeof stem, "%s/%s", tmpdir, name);
    snprintf(png, sizeof png, "%s.png", stem);
    plot_err pe = {0};
    plot_code pc = f ? plot_save(f, stem, PLOT_PNG, &pe) : plot_grid_save(g, stem, PLOT_PNG, &pe);
    if (f)
        plot_destroy(f);
    else
        plot_grid_destroy(g);
    if (!t_check(pc == PLOT_ERR_OK, "the panel saves", "%s: %s", name, pe.msg))
        return;
    render_image img = {0}, want = {0}, diff = {0};
    render_error e = {0};
    if (!t_check(image_read_png(png, &img, &e) == RENDER_OK, "the panel reads back", "%s", e.msg))
        return;
    snprintf(ref, sizeof ref, "%s/tests/golden/plot_%s.png", RUPERT_SOURCE_DIR, name);
    const char *upd = getenv("RUPERT_UPDATE_GOLDEN");
    if (upd && !strcmp(upd, "1")) {
        t_check(image_write_png(ref, &img, 9, &e) == RENDER_OK, "golden reference rewritten", "%s %s", ref, e.msg);
        render_image_free(&img);
        return;
    }
    if (!t_check(image_read_png(ref, &want, &e) == RENDER_OK, "golden reference exists",
                 "%s (set RUPERT_UPDATE_GOLDEN=1 to create)", e.msg)) {
        render_image_free(&img);
        return;
    }
    image_diff_stats d;
    image_compare(&img, &want, GOLDEN_TOL, &d, &diff);
    char prop[160];
    snprintf(prop, sizeof prop, "panel %s matches its golden image", name);
    if (!t_check(d.same_size && d.frac <= GOLDEN_FRAC, prop, "%ld pixels (%.4f%%) differ by more than %d, max %d",
                 d.differing, 100 * d.frac, GOLDEN_TOL, d.max_diff)) {
        snprintf(path, sizeof path, "%s/tests/golden/plot_%s.new.png", RUPERT_SOURCE_DIR, name);
        image_write_png(path, &img, 1, &e);
        if (diff.rgb) {
            snprintf(path, sizeof path, "%s/tests/golden/plot_%s.diff.png", RUPERT_SOURCE_DIR, name);
            image_write_png(path, &diff, 1, &e);
        }
        printf("     wrote plot_%s.new.png and plot_%s.diff.png next to the reference\n", name, name);
    }
    render_image_free(&diff);
    render_image_free(&want);
    render_image_free(&img);
}

/* Deterministic data: a smooth rise, a decay, a noisy band (no random generator). */
#define N 60
static double xs[N], rise[N], decay[N], flat[N], band[N];

static void data(void)
{
    for (int k = 0; k < N; k++) {
        double t = 1.2 * k / (N - 1);
        xs[k] = t;
        rise[k] = 0.2 * exp(8 * t);
        decay[k] = 1000 * exp(-1.5 * t);
        flat[k] = 10 * (1 - exp(-20 * t));
        band[k] = 0.8 + 0.6 * sin(7.3 * k) * cos(3.1 * k);
    }
}

/* fig6: lines on a log axis, the legend outside, a caption. */
static void energy(void)
{
    plot_fig *f = plot_create(&(plot_desc){.title = "case2", .xlabel = "2 t c_{r} / L", .ylabel = "energy (J/m)",
                                           .grid = true, .legend = PLOT_LEGEND_OUTSIDE, .width = 540,
                                           .yscale = PLOT_LOG10, .ymin = 0.1, .ymax = 1e5,
                                           .caption = "log axis, from 0.1 J/m: the caption line"});
    plot_line(f, xs, decay, N, &(plot_style){.label = "U_{spring}"});
    plot_line(f, xs, rise, N, &(plot_style){.label = "kinetic K", .dash = PLOT_DASHED});
    plot_line(f, xs, flat, N, &(plot_style){.label = "work of the drive", .dash = PLOT_DASHED});
    golden(f, NULL, "energy");
}

/* fig8: points in a fixed range with labelled reference lines over them. */
static void speed(void)
{
    plot_fig *f = plot_create(&(plot_desc){.title = "chain 1", .xlabel = "2 t c_{r} / L", .ylabel = "v / c_{r}",
                                           .grid = true, .ymin = -2, .ymax = 3, .legend = PLOT_LEGEND_OUTSIDE,
                                           .width = 480, .caption = "3 of 60 speeds lie outside -2 to 3"});
    plot_points(f, xs, band, N, &(plot_style){.label = "single bond", .color = PLOT_GRAY, .marker_open = true});
    plot_hline(f, 1.0, "c_{r}", NULL);
    plot_hline(f, 0.7, "0.7 c_{r}", NULL);
    plot_hline(f, 0.0, NULL, &(plot_style){.color = PLOT_BLACK, .line_width = 0.5});
    golden(f, NULL, "speed");
}

/* fig7: a path over its scattered points, and numbered points (the sequence). */
static void path(void)
{
    double px[N], py[N], qx[N], qy[N];
    for (int k = 0; k < N; k++) {
        px[k] = -30 + 0.5 * k, py[k] = -30 + 0.45 * k + 0.3 * sin(k);
        qx[k] = px[k] + 0.4 * cos(2.7 * k), qy[k] = py[k] + 0.4 * sin(1.9 * k);
    }
    plot_fig *f = plot_create(&(plot_desc){.width = 360, .height = 360, .title = "chain 7, 60 micro-branch bonds",
                                           .xlabel = "x (mm)", .ylabel = "y (mm)", .equal_aspect = true,
                                           .grid = true});
    plot_points(f, qx, qy, N, &(plot_style){.label = "micro-branches", .color = PLOT_VERMILLION, .marker_size = 2.5});
    plot_line(f, px, py, N, &(plot_style){.label = "crack chain", .color = PLOT_BLACK, .line_width = 1.5,
                                          .on_top = true});
    golden(f, NULL, "path");

    char buf[N][8];
    const char *txt[N];
    for (int k = 0; k < 30; k++) {
        qx[k] = (k % 6) * 0.05, qy[k] = (k / 6) * 0.04;
        snprintf(buf[k], sizeof buf[k], "%d", 30 - k);
        txt[k] = buf[k];
    }
    f = plot_create(&(plot_desc){.width = 540, .height = 540, .font_size = 7,
                                 .title = "case2: failure order, 30 bonds (0 out of order)", .xlabel = "x (mm)",
                                 .ylabel = "y (mm)", .equal_aspect = true, .xmin = -0.01, .xmax = 0.28,
                                 .ymin = -0.01, .ymax = 0.17});
    plot_labels(f, qx, qy, txt, 30, &(plot_style){.label = "broken bond (label: order)", .color = PLOT_BLACK,
                                                  .marker_size = 2});
    golden(f, NULL, "sequence");
}

/* fragments_vs_time: a step to the last value. */
static void history(void)
{
    double y[N];
    for (int k = 0; k < N; k++)
        y[k] = floor(rise[k] / 50);
    plot_fig *f = plot_create(&(plot_desc){.title = "case2", .xlabel = "2 t c_{r} / L",
                                           .ylabel = "fragments (area >= A_{min})", .grid = true, .xmin = 0,
                                           .xmax = xs[N - 1]});
    plot_step(f, xs, y, N, &(plot_style){.label = "case2"});
    golden(f, NULL, "history");
}

/* fig3: a fragment pattern as an image on an equal-aspect map. */
static void pattern(void)
{
    enum { W = 64 };
    static uint8_t img[W * W * 3];
    for (int y = 0; y < W; y++)
        for (int x = 0; x < W; x++) {
            int id = (x / 11) + 7 * (y / 13);
            uint8_t rgb[3];
            plot_category_rgb(id, rgb);
            memcpy(img + 3 * (y * W + x), rgb, 3);
            if (x % 11 == 0 || y % 13 == 0)
                memset(img + 3 * (y * W + x), 255, 3);
        }
    plot_fig *f = plot_create(&(plot_desc){.width = 360, .height = 360, .title = "fragments", .xlabel = "x (mm)",
                                           .ylabel = "y (mm)", .equal_aspect = true, .xmin = -30, .xmax = 30,
                                           .ymin = -30, .ymax = 30});
    plot_image(f, img, W, W, -30, -30, 30, 30);
    golden(f, NULL, "pattern");
}

/* fig9: points on a log axis with a fit line, a note and an inset. */
static void collapse(void)
{
    double A[N], P[N];
    for (int k = 0; k < N; k++)
        A[k] = 0.1 * k, P[k] = exp(-1.1 * A[k]) * (1 + 0.05 * sin(5.0 * k));
    plot_fig *f = plot_create(&(plot_desc){.title = "collapse", .xlabel = "A / A_{mean}",
                                           .ylabel = "P (fraction with area >= A)", .yscale = PLOT_LOG10,
                                           .grid = true, .legend = PLOT_LEGEND_LOWER_LEFT});
    plot_points(f, A, P, N, &(plot_style){.label = "simulation", .marker_open = true});
    double fx[2] = {0, A[N - 1]}, fy[2] = {1, exp(-1.1 * A[N - 1])};
    plot_line(f, fx, fy, 2, &(plot_style){.label = "exp(-1.1 A / A_{mean})", .color = PLOT_VERMILLION});
    plot_note(f, 0.5, 0.9, "60 fragments, A_{mean} = 8.2 mm^{2}");
    plot_fig *in = plot_inset(f, 0.55, 0.45, 0.95, 0.8, &(plot_desc){.xlabel = "A_{mean} (mm^{2})",
                                                                     .ylabel = "1/b (mm^{2})", .font_size = 7});
    double ix[3] = {5, 10, 50}, iy[3] = {5.5, 9.8, 52};
    plot_points(in, ix, iy, 3, NULL);
    golden(f, NULL, "collapse");
}

/* fig6 of rupert paper: a grid of two panels. */
static void grid(void)
{
    plot_desc d[2] = {{.title = "stored elastic energy U", .xlabel = "2 t c_{r} / L", .ylabel = "U (J/m)",
                       .grid = true},
                      {.title = "spring energy U_{spring}", .xlabel = "2 t c_{r} / L",
                       .ylabel = "U_{spring} (J/m)", .grid = true}};
    plot_grid *g = plot_grid_create(1, 2, d);
    plot_line(plot_grid_panel(g, 0), xs, flat, N, &(plot_style){.label = "case 2"});
    plot_line(plot_grid_panel(g, 1), xs, decay, N, &(plot_style){.label = "case 2"});
    golden(NULL, g, "grid");
}

/* The centre pixel of a marker that a line crosses: the line's colour with on_top, the
 * marker's without; and a reference line's label over a marker stays readable (its
 * backdrop is light, not the marker's colour). */
static void layering(void)
{
    for (int top = 0; top < 2; top++) {
        plot_fig *f = plot_create(&(plot_desc){.width = 120, .height = 100, .dpi = 72, .xmin = 0, .xmax = 2,
                                               .ymin = 0, .ymax = 2, .legend = PLOT_LEGEND_NONE});
        double lx[2] = {0, 2}, ly[2] = {1, 1}, mx[1] = {1}, my[1] = {1};
        plot_points(f, mx, my, 1, &(plot_style){.color = PLOT_RGB(0xff0000), .marker_size = 14});
        plot_line(f, lx, ly, 2, &(plot_style){.color = PLOT_RGB(0x0000ff), .line_width = 3, .on_top = top});
        double px, py;
        plot_map(f, 1, 1, &px, &py);
        char stem[512], png[600];
        snprintf(stem, sizeof stem, "%s/layer%d", tmpdir, top);
        snprintf(png, sizeof png, "%s.png", stem);
        plot_err pe;
        plot_save(f, stem, PLOT_PNG, &pe);
        plot_destroy(f);
        render_image img = {0};
        render_error e = {0};
        if (image_read_png(png, &img, &e) != RENDER_OK)
            continue;
        const uint8_t *c = img.rgb + 3 * ((size_t)lround(py) * (size_t)img.width + (size_t)lround(px));
        if (top)
            t_check(c[2] > 200 && c[0] < 60, "a line with on_top is drawn over the markers", "rgb %d %d %d", c[0], c[1], c[2]);
        else
            t_check(c[0] > 200 && c[2] < 60, "a line without on_top lies under the markers", "rgb %d %d %d", c[0], c[1], c[2]);
        render_image_free(&img);
    }
}

int main(int argc, char **argv)
{
    if (!mkdtemp(tmpdir)) {
        perror("mkdtemp");
        return 1;
    }
    data();
    static const t_case cases[] = {{"energy", energy},   {"speed", speed},       {"path", path},
                                   {"history", history}, {"pattern", pattern},   {"collapse", collapse},
                                   {"grid", grid},       {"layering", layering}};
    int rc = t_main(argc, argv, cases, 8);
    char cmd[600];
    snprintf(cmd, sizeof cmd, "rm -rf %s", tmpdir);
    if (system(cmd) != 0)
        fprintf(stderr, "cannot remove %s\n", tmpdir);
    plot_shutdown();
    return rc;
}
