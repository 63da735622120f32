/* test_render_keys.c: each render key of a scene changes a run's own frames as it says:
 * render.field, render.magnify, render.bonds (with render.window), render.layers.fragments.
 * Coarse case 2 (a = 0.6 mm) through the command line; the frames are read back as pixels.
 * Usage: test_render_keys RUPERT [part] */
#include "image.h"
#include "lattice.h"
#include "render.h"
#include "scene.h"
#include "snap.h"
#include "strip.h"
#include "result.h"
#include "testlib.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>

static const char *rupert;
static const char *tmp;

#define W 1280
#define H 720

/* Coarse case 2 into tmp/NAME, 1280 x 720 frames, no movie, with extra --set options. */
static bool run_case(const char *name, const char *sets)
{
    int st = t_sh("%s run %s --out %s/%s --set render.width=%d --set render.height=%d --set render.mp4=false %s "
                "--quiet >%s/%s.log 2>&1",
                rupert, t_src("scenes/verify/coarse-case2.yaml"), tmp, name, W, H, sets, tmp, name);
    return t_check(st == 0, "a coarse case 2 runs", "%s: exit %d (%s/%s.log)", name, st, tmp, name);
}

static bool read_png(const char *name, render_image *img)
{
    char p[512];
    snprintf(p, sizeof p, "%s/%s", tmp, name);
    render_error e = {0};
    bool ok = image_read_png(p, img, &e) == RENDER_OK;
    return t_check(ok, "a frame reads back", "%s %s", p, e.msg);
}

/* The number of the last of the files tmp/DIR/PREFIX_NNNNN.png. */
static int last_of(const char *dir, const char *prefix)
{
    int n = -1;
    for (int k = 0; k < 100000; k++) {
        char p[512];
        snprintf(p, sizeof p, "%s/%s/%s_%05d.png", tmp, dir, prefix, k);
        FILE *f = fopen(p, "rb");
        if (!f)
            break;
        fclose(f);
        n = k;
    }
    return n;
}

/* The number of a run's last frame. */
static int last_frame(const char *name)
{
    char d[128];
    snprintf(d, sizeof d, "%s/frames", name);
    return last_of(d, "frame");
}

/* Whether columns [0, w) of a and of b hold the same bytes (b may be just w wide). */
static bool same_left(const render_image *a, const render_image *b, int w, size_t *differ)
{
    *differ = 0;
    if (a->height != b->height || a->width < w || b->width < w)
        return false;
    for (int y = 0; y < a->height; y++)
        for (int x = 0; x < w; x++)
            *differ += memcmp(a->rgb + 3 * ((size_t)y * (size_t)a->width + (size_t)x),
                              b->rgb + 3 * ((size_t)y * (size_t)b->width + (size_t)x), 3) != 0;
    return *differ == 0;
}

/* The frame's field region (left of the speed strip chart) against rupert render's picture
 * of the same state at the size of that region: byte-identical. */
static void same_as_offline(const char *run, int frame, const char *offline, const char *what)
{
    render_image a = {0}, b = {0};
    char fa[256];
    snprintf(fa, sizeof fa, "%s/frames/frame_%05d.png", run, frame);
    if (read_png(fa, &a) && read_png(offline, &b)) {
        int w = W - strip_width(W, H);
        size_t differ = 0;
        bool same = b.width == w && same_left(&a, &b, w, &differ);
        t_check(same, what, "%s against %s: %zu of %d x %d pixels differ",
                fa, offline, differ, w, H);
    }
    render_image_free(&a);
    render_image_free(&b);
}

/* The case's summary.json, parsed (empty when it could not be read). */
static result_t summary_of(const char *name)
{
    char d[512];
    snprintf(d, sizeof d, "%s/%s", tmp, name);
    err_t e = {0};
    result_t r;
    result_open(&r, d, &e);
    return r;
}

/* render.field: the live frames show the chosen field, the very picture rupert render draws
 * of the same state from the snapshots (u_mag at t = 0, the static displacement; speed and
 * sigma_min at the end), in the range the run wrote under the field's name and unit. */
static void field(void)
{
    static const struct {
        const char *field, *unit;
        bool magnitude;
        int snapshot; /* 0: the static state; 1: the final state */
    } f[] = {{"u_mag", "a", true, 0}, {"speed", "c_r", true, 1}, {"sigma_min", "rho c_r^2", false, 1}};
    int w = W - strip_width(W, H);
    for (int k = 0; k < 3; k++) {
        char name[64], sets[256];
        snprintf(name, sizeof name, "field-%s", f[k].field);
        snprintf(sets, sizeof sets,
                 "--set render.field=%s --set render.every=40 --set 'output.snapshot_times=[0]' "
                 "--set render.layers.cracks=false --set analysis.plots=false", f[k].field);
        if (!run_case(name, sets))
            continue;
        result_t js = summary_of(name);
        const char *got = result_str(&js, "render.range.field"), *unit = result_str(&js, "render.range.unit");
        double vmin = result_num(&js, "render.range.vmin"), vmax = result_num(&js, "render.range.vmax");
        t_check(got && unit && !strcmp(got, f[k].field) && !strcmp(unit, f[k].unit) && vmax > 0 &&
                    (f[k].magnitude ? vmin == 0 : vmin == -vmax),
                "summary.json's render.range names the field shown, its unit, and its own range",
                "%s: field %s, unit %s, [%g, %g]", f[k].field, got ? got : "-", unit ? unit : "-", vmin, vmax);
        result_close(&js);
        int st = t_sh("%s render %s/%s --field %s --size %dx%d --quiet >%s/%s-render.log 2>&1", rupert, tmp, name,
                    f[k].field, w, H, tmp, name);
        if (!t_check(st == 0, "rupert render draws the same field from the snapshots", "exit %d", st))
            continue;
        char off[256], what[160];
        /* the snapshots: t = 0 and the end */
        snprintf(off, sizeof off, "%s/render/%s_%05d.png", name, f[k].field, f[k].snapshot);
        snprintf(what, sizeof what, "the %s frame at %s is rupert render's picture of the same state",
                 f[k].field, f[k].snapshot ? "the end" : "t = 0");
        same_as_offline(name, f[k].snapshot ? last_frame(name) : 0, off, what);
    }
    /* and the key changes the frames: the u_mag frame is not the sigma_max one */
    if (run_case("field-default", "--set render.every=40 --set render.layers.cracks=false --set analysis.plots=false")) {
        render_image a = {0}, b = {0};
        size_t differ = 0;
        if (read_png("field-default/frames/frame_00000.png", &a) && read_png("field-u_mag/frames/frame_00000.png", &b)) {
            bool same = same_left(&a, &b, w, &differ);
            t_check(!same && differ > (size_t)(w * H) / 4,
                    "render.field u_mag draws another picture than the default sigma_max", "%zu pixels differ",
                    differ);
        }
        render_image_free(&a);
        render_image_free(&b);
    }
}

/* The background: the grey around the plate (the frame's corner pixel). */
static bool is_bg(const render_image *img, int x, int y)
{
    const uint8_t *p = img->rgb + 3 * ((size_t)y * (size_t)img->width + (size_t)x), *q = img->rgb;
    return abs(p[0] - q[0]) + abs(p[1] - q[1]) + abs(p[2] - q[2]) <= 6;
}

/* The plate's outline along pixel row y: the last plate column left of x (inside the
 * plate) before the background, and the first right of it. */
static void outline(const render_image *img, int y, int xl_in, int xr_in, int *left, int *right)
{
    int x = xl_in;
    while (x > 0 && !is_bg(img, x - 1, y))
        x--;
    *left = x;
    x = xr_in;
    while (x + 1 < img->width && !is_bg(img, x + 1, y))
        x++;
    *right = x;
}

/* render.magnify: the field is drawn on the grid displaced by magnify u, so the plate's
 * outline moves by magnify u_x of its edge nodes (read from the snapshot of the static
 * state) in pixels.  A magnification of 1e-9 draws the same mesh undisplaced.  rupert
 * render magnifies its pictures of the snapshots alike. */
static void magnify(void)
{
    const double M = 60;
    const char *common = "--set render.every=1000 --set 'output.snapshot_times=[0]' --set dynamics.t_end=0.05 "
                         "--set 'render.window=[-0.04, -0.04, 0.04, 0.04]' --set render.layers.labels=false "
                         "--set render.layers.scalebar=false --set render.layers.fronts=false --set analysis=false";
    char sets[600];
    snprintf(sets, sizeof sets, "%s --set render.magnify=1e-9", common);
    if (!run_case("mag0", sets))
        return;
    snprintf(sets, sizeof sets, "%s --set render.magnify=%g", common, M);
    if (!run_case("mag", sets))
        return;
    /* the edge nodes of the middle row, and their displacement at t = 0 */
    char h5[512];
    snprintf(h5, sizeof h5, "%s/mag/run.h5", tmp);
    scene_t s;
    lattice_t lat;
    err_t e = {0};
    bool made = snap_read_scene(h5, &s, &e) == ERR_OK && lattice_create(&lat, &s, &e) == ERR_OK;
    if (!t_check(made, "the run's lattice is made again", "%s", e.msg))
        return;
    double *ux = malloc(lat.n * sizeof *ux), *uy = malloc(lat.n * sizeof *uy);
    bool ok = snap_read_field(h5, 0, "ux", ux, lat.n, &e) == ERR_OK && snap_read_field(h5, 0, "uy", uy, lat.n, &e) == ERR_OK;
    t_check(ok, "the static state's displacement reads back", "%s", e.msg);
    /* the plate's extent, and the row of nodes nearest y = 0: its first and last node */
    double xl = INFINITY, xr = -INFINITY, ul = 0, ur = 0, yrow = 0, best = INFINITY, ylo = INFINITY, yhi = -INFINITY;
    for (int k = 0; ok && k < lat.nrows; k++) {
        size_t i0 = lat.row_start[k], i1 = lat.row_start[k + 1] - 1;
        double x0, y0, x1, y1;
        lattice_to_plate(&lat, lat.x[i0], lat.y[i0], &x0, &y0);
        lattice_to_plate(&lat, lat.x[i1], lat.y[i1], &x1, &y1);
        ylo = fmin(ylo, y0), yhi = fmax(yhi, y0);
        if (fabs(y0) < best)
            best = fabs(y0), xl = x0, xr = x1, ul = ux[i0], ur = ux[i1], yrow = y0;
    }
    render_image a = {0}, b = {0};
    if (ok && read_png("mag0/frames/frame_00000.png", &a) && read_png("mag/frames/frame_00000.png", &b)) {
        /* columns inside the plate, left and right of the hole (the window is +-40 mm on a
         * 60 mm plate: the plate spans 15% to 85% of the view) */
        int x1 = W - strip_width(W, H), vx0 = (x1 - H) / 2;
        int xin_l = vx0 + H / 4, xin_r = vx0 + 3 * H / 4;
        /* the plate's pixel rows: top and bottom in column xin_l, and so its scale */
        int top = -1, bottom = -1, l0, r0, l1, r1;
        for (int y = 0; y < H; y++)
            if (!is_bg(&a, xin_l, y)) {
                if (top < 0)
                    top = y;
                bottom = y;
            }
        double px_per_m = (bottom - top) / (yhi - ylo);
        int y = (int)lround(0.5 * (top + bottom) - (yrow - 0.5 * (yhi + ylo)) * px_per_m);
        outline(&a, y, xin_l, xin_r, &l0, &r0);
        outline(&b, y, xin_l, xin_r, &l1, &r1);
        double want_l = l0 + M * ul * px_per_m, want_r = r0 + M * ur * px_per_m;
        t_check(fabs(r0 - l0 - (xr - xl) * px_per_m) <= 2,
                "the undisplaced outline spans the row's nodes at the plate's scale",
                "%d px, %.1f px at %.0f px/m", r0 - l0, (xr - xl) * px_per_m, px_per_m);
        t_check(fabs(M * ur * px_per_m) > 5, "the magnified displacement of the edge is several pixels",
                "%.1f px (u_x = %.3g m)", M * ur * px_per_m, ur);
        t_check(fabs(l1 - want_l) <= 1.5 && fabs(r1 - want_r) <= 1.5,
                "render.magnify moves the plate's outline by magnify u_x of its edge nodes",
                "row %d: left %d -> %d (want %.1f), right %d -> %d (want %.1f)", y, l0, l1, want_l, r0, r1,
                want_r);
    }
    render_image_free(&a);
    render_image_free(&b);
    free(ux);
    free(uy);
    lattice_destroy(&lat);
    /* rupert render draws the snapshots on the same displaced lattice */
    int w = W - strip_width(W, H);
    int st = t_sh("%s render %s/mag --size %dx%d --quiet >%s/mag-render.log 2>&1", rupert, tmp, w, H, tmp);
    if (t_check(st == 0, "rupert render draws the magnified run", "exit %d", st))
        same_as_offline("mag", 0, "mag/render/sigma_max_00000.png",
                        "the magnified frame at t = 0 is rupert render's picture of the static state");
}

/* render.bonds with render.window: the bond-level view in the run's frames, the very
 * picture rupert render --bonds draws of the final state; refused without a window. */
static void bonds(void)
{
    const char *win = "0.002,-0.004,0.008,0.002";
    char sets[400];
    snprintf(sets, sizeof sets, "--set render.bonds=true --set 'render.window=[%s]' --set render.field=u_mag "
                                "--set render.every=40 --set analysis.plots=false", win);
    if (!run_case("bonds", sets))
        return;
    int w = W - strip_width(W, H);
    int st = t_sh("%s render %s/bonds --bonds --window %s --field u_mag --size %dx%d --quiet >%s/bonds-render.log 2>&1",
                rupert, tmp, win, w, H, tmp);
    char off[64];
    snprintf(off, sizeof off, "bonds/render/bonds_%05d.png", last_of("bonds/render", "bonds"));
    if (t_check(st == 0, "rupert render --bonds draws the window's bonds", "exit %d", st))
        same_as_offline("bonds", last_frame("bonds"), off,
                        "the run's bond-level frame at the end is rupert render --bonds' picture of it");
    /* intact bonds (grey) and broken ones (white) both drawn */
    render_image a = {0};
    char fa[64];
    snprintf(fa, sizeof fa, "bonds/frames/frame_%05d.png", last_frame("bonds"));
    if (read_png(fa, &a)) {
        size_t grey = 0, white = 0;
        for (size_t p = 0; p < (size_t)a.width * (size_t)a.height; p++) {
            const uint8_t *c = a.rgb + 3 * p;
            grey += abs(c[0] - c[1]) < 4 && abs(c[1] - c[2]) < 4 && c[0] > 110 && c[0] < 190;
            white += c[0] == 255 && c[1] == 255 && c[2] == 255;
        }
        t_check(grey > 2000 && white > 500, "the bond-level frame draws intact and broken bonds",
                "%zu grey, %zu white pixels", grey, white);
    }
    render_image_free(&a);
    char out[4096] = "";
    st = t_sh("%s check %s --set render.bonds=true >%s/nowin.log 2>&1", rupert, t_src("scenes/verify/coarse-case2.yaml"),
            tmp);
    char p[512];
    snprintf(p, sizeof p, "%s/nowin.log", tmp);
    FILE *f = fopen(p, "r");
    size_t n = f ? fread(out, 1, sizeof out - 1, f) : 0;
    out[n] = '\0';
    if (f)
        fclose(f);
    t_check(st == 2 && strstr(out, "render.bonds") && strstr(out, "render.window"),
            "render.bonds without render.window is refused, naming both", "exit %d: %s", st, out);
}

/* Distinct colours of at least min_px pixels in columns [0, x1), the background left out. */
static int colours(const render_image *img, int x1, int min_px)
{
    enum { CAP = 8192 };
    static uint32_t col[CAP];
    static int cnt[CAP];
    int seen = 0;
    for (int y = 0; y < img->height; y++)
        for (int x = 0; x < x1; x++) {
            if (is_bg(img, x, y))
                continue;
            const uint8_t *c = img->rgb + 3 * ((size_t)y * (size_t)img->width + (size_t)x);
            uint32_t v = (uint32_t)c[0] << 16 | (uint32_t)c[1] << 8 | c[2];
            int k = 0;
            while (k < seen && col[k] != v)
                k++;
            if (k == seen && seen < CAP)
                col[seen] = v, cnt[seen++] = 0;
            if (k < seen)
                cnt[k]++;
        }
    int n = 0;
    for (int k = 0; k < seen; k++)
        n += cnt[k] >= min_px;
    return n;
}

/* render.layers.fragments and render.field fragment: the final frame shows as many distinct
 * colours as the analysis finds fragments of at least analysis.min_fragment_area (each such
 * fragment covers hundreds of pixels; the smaller ones are background).  The layer starts at
 * the first snapshot: frames before it show the field. */
static void fragments(void)
{
    const char *bare = "--set render.layers.cracks=false --set render.layers.fronts=false "
                       "--set render.layers.labels=false --set render.layers.scalebar=false "
                       "--set analysis.plots=false --set render.every=40";
    char sets[600];
    snprintf(sets, sizeof sets, "%s --set render.layers.fragments=true --set 'output.snapshot_times=[0.5]'", bare);
    bool layer = run_case("frag-layer", sets);
    snprintf(sets, sizeof sets, "%s --set render.field=fragment", bare);
    bool fld = run_case("frag-field", sets);
    int x1 = W - strip_width(W, H);
    for (int k = 0; k < 2; k++) {
        const char *name = k ? "frag-field" : "frag-layer";
        if (!(k ? fld : layer))
            continue;
        result_t js = summary_of(name);
        double want = result_num(&js, "analysis.fragments");
        t_check(want > 3, "the analysis finds fragments", "%s: %g", name, want);
        const char *fname = result_str(&js, "render.range.field"), *unit = result_str(&js, "render.range.unit");
        if (k)
            t_check(fname && unit && !strcmp(fname, "fragment") && !strcmp(unit, "-"),
                    "summary.json's render.range names the fragment field, which has no unit", "%s, %s",
                    fname ? fname : "-", unit ? unit : "-");
        result_close(&js);
        render_image a = {0};
        char fa[64];
        snprintf(fa, sizeof fa, "%s/frames/frame_%05d.png", name, last_frame(name));
        if (read_png(fa, &a)) {
            int got = colours(&a, x1, 40);
            t_check(got == (int)want, k ? "render.field fragment colours each fragment the analysis keeps"
                                        : "render.layers.fragments colours each fragment the analysis keeps",
                    "%d colours of >= 40 pixels, %g fragments of >= analysis.min_fragment_area", got, want);
        }
        render_image_free(&a);
    }
    /* before the snapshot at 0.5 the layer's frames show the field: the colours of a smooth
     * map, far more than fragments */
    render_image a = {0};
    if (layer && read_png("frag-layer/frames/frame_00001.png", &a)) {
        int got = colours(&a, x1, 1);
        t_check(got > 200, "render.layers.fragments leaves the frames before the first snapshot to the field",
                "%d colours", got);
    }
    render_image_free(&a);
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: test_render_keys RUPERT [part]\n");
        return 2;
    }
    rupert = argv[1];
    tmp = t_tmpdir("render-keys");
    if (!tmp)
        return t_done();
    static const t_case cases[] = {{"field", field}, {"magnify", magnify}, {"bonds", bonds}, {"fragments", fragments}};
    return t_main(argc - 1, argv + 1, cases, 4);
}
