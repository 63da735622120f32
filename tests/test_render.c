/* test_render.c: golden images, determinism, geometry and errors of the renderer, on the
 * backend named by argv[1] (osmesa or egl). */
#include "image.h"
#include "render.h"
#include "render_scene.h"
#include "testlib.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Golden metric: a pixel differs when any channel differs by more than GOLDEN_TOL; the image
 * passes when at most GOLDEN_FRAC of its pixels differ.  llvmpipe was bit-identical across
 * runs, processes and thread counts here, so the tolerance only absorbs Mesa updates. */
#define GOLDEN_TOL 8
#define GOLDEN_FRAC 0.002

static render_backend backend = RENDER_BACKEND_OSMESA;

static render_ctx *make(int w, int h)
{
    render_ctx *r = NULL;
    render_error e = {0};
    render_status st = render_create(&r, &(render_options){.width = w, .height = h,
                                                           .backend = backend}, &e);
    t_check(st == RENDER_OK, "the renderer is created", "%s %s", render_status_name(st), e.msg);
    return r;
}

static bool draw(render_ctx *r, const render_frame *f, render_image *img)
{
    int w, h;
    render_size(r, &w, &h);
    render_error e = {0};
    render_image_alloc(img, w, h, &e);
    render_status st = render_draw(r, f, img, &e);
    return t_check(st == RENDER_OK, "the frame renders", "%s %s", render_status_name(st), e.msg);
}

static void golden(const char *name, const render_image *img)
{
    char ref[512], path[512];
    snprintf(ref, sizeof ref, "%s/tests/golden/%s.png", RUPERT_SOURCE_DIR, name);
    render_error e = {0};
    const char *upd = getenv("RUPERT_UPDATE_GOLDEN");
    if (upd && strcmp(upd, "1") == 0 && backend == RENDER_BACKEND_OSMESA) {
        render_status st = image_write_png(ref, img, 9, &e);
        t_check(st == RENDER_OK, "golden reference rewritten", "%s %s", ref, e.msg);
        return;
    }
    render_image want;
    if (image_read_png(ref, &want, &e) != RENDER_OK) {
        t_check(false, "golden reference exists", "%s (set RUPERT_UPDATE_GOLDEN=1 to create)",
                e.msg);
        return;
    }
    image_diff_stats d;
    render_image diff;
    image_compare(img, &want, GOLDEN_TOL, &d, &diff);
    char prop[128];
    snprintf(prop, sizeof prop, "%s matches its golden image (%s)", name,
             render_backend_name(backend));
    bool ok = t_check(d.same_size && d.frac <= GOLDEN_FRAC, prop,
                      "%ld pixels (%.4f%%) differ by more than %d, max difference %d", d.differing,
                      100 * d.frac, GOLDEN_TOL, d.max_diff);
    if (!ok) {
        snprintf(path, sizeof path, "%s/tests/golden/%s.new.png", RUPERT_SOURCE_DIR, name);
        image_write_png(path, img, 1, &e);
        if (diff.rgb) {
            snprintf(path, sizeof path, "%s/tests/golden/%s.diff.png", RUPERT_SOURCE_DIR, name);
            image_write_png(path, &diff, 1, &e);
        }
        printf("     wrote %s.new.png and %s.diff.png next to the reference\n", name, name);
    }
    render_image_free(&diff);
    render_image_free(&want);
}

static const uint8_t *px(const render_image *img, int x, int y)
{
    return img->rgb + 3 * ((size_t)y * (size_t)img->width + (size_t)x);
}

static bool near_rgb(const uint8_t *p, int r, int g, int b, int tol)
{
    return abs(p[0] - r) <= tol && abs(p[1] - g) <= tol && abs(p[2] - b) <= tol;
}

static void test_goldens(void)
{
    scene s;
    scene_make(&s, 1.0);
    render_ctx *r = make(320, 240);
    if (!r)
        return;
    render_image img;
    if (draw(r, &s.f, &img))
        golden("render_field", &img);
    render_image_free(&img);

    render_frame f = s.f;
    f.fragment_id = s.frag;
    f.fronts = false;
    f.show_time = false;
    if (draw(r, &f, &img))
        golden("render_fragments", &img);
    render_image_free(&img);

    f = s.f; /* bond-level view of a window, labels in failure order */
    f.broken = NULL, f.n_broken = 0, f.breaking = NULL, f.n_breaking = 0, f.fronts = false;
    f.bonds = s.bonds, f.n_bonds = (size_t)s.n_bonds, f.labels = s.labels, f.n_labels = 3;
    double wx = f.grid.x0 + 23e-3, wy = f.grid.y0 + 21 * f.grid.h;
    f.window[0] = wx, f.window[1] = wy, f.window[2] = wx + 6e-3, f.window[3] = wy + 5e-3;
    f.title = "bond-level view";
    f.field.cmap = RENDER_CMAP_INFERNO;
    f.field.limits = RENDER_LIMITS_FIXED;
    f.field.vmin = -1, f.field.vmax = 1;
    if (draw(r, &f, &img))
        golden("render_bonds", &img);
    render_image_free(&img);

    f = s.f; /* displaced mesh, viridis with automatic limits */
    f.ux = s.ux, f.uy = s.uy, f.magnify = 20;
    f.field.cmap = RENDER_CMAP_VIRIDIS;
    f.fronts = false;
    if (draw(r, &f, &img))
        golden("render_magnified", &img);
    render_image_free(&img);

    f = s.f; /* rotated lattice */
    f.grid.angle = 0.3;
    f.plate[0] = f.plate[1] = -0.03, f.plate[2] = f.plate[3] = 0.03;
    if (draw(r, &f, &img))
        golden("render_rotated", &img);
    render_image_free(&img);
    render_destroy(r);

    /* The four-snapshot strip: per-panel time labels, one shared colour bar. */
    scene sc[4];
    render_frame fr[4];
    for (int k = 0; k < 4; k++) {
        scene_make(&sc[k], 0.5 + k);
        fr[k] = sc[k].f;
    }
    render_error e = {0};
    render_status st = render_panels(&(render_panels_options){.panel_width = 160,
                                                             .panel_height = 160,
                                                             .backend = backend},
                                     fr, 4, &img, &e);
    if (t_check(st == RENDER_OK, "four panels render", "%s", e.msg)) {
        t_check(img.width > 4 * 160 && img.height == 160, "the strip is 4 panels and a colour bar wide",
                "%d x %d", img.width, img.height);
        golden("render_panels", &img);
    }
    render_image_free(&img);
    /* the still panels of a run (fig1, fig5): mm axes, larger text, the range under the bar */
    for (int k = 0; k < 2; k++) {
        fr[k].field.limits = RENDER_LIMITS_FIXED;
        fr[k].field.vmin = -0.8, fr[k].field.vmax = 0.8;
        fr[k].field.show_range = true;
    }
    st = render_panels(&(render_panels_options){.panel_width = 240, .panel_height = 240, .backend = backend,
                                                .axes_mm = true},
                       fr, 2, &img, &e);
    if (t_check(st == RENDER_OK, "two panels with mm axes render", "%s", e.msg))
        golden("render_panels_mm", &img);
    render_image_free(&img);
    for (int k = 0; k < 4; k++)
        scene_free(&sc[k]);
    scene_free(&s);
}

/* Known broken bond and front radius land on the expected pixels.  The view [-10, 10] mm in
 * a 200 x 200 image with no colour bar has a margin of half a font size (11 px / 2), so
 * mm -> pixel is x = 5.5 + (x + 0.01) / mpp with mpp = 0.02 / 189. */
static void test_geometry(void)
{
    render_ctx *r = make(200, 200);
    if (!r)
        return;
    render_segment seg = {-0.005f, 0.003f, 0.005f, 0.003f};
    render_frame f = {.plate = {-0.01, -0.01, 0.01, 0.01}, .no_colorbar = true,
                      .scale_bar_mm = -1, .broken = &seg, .n_broken = 1, .fronts = true,
                      .front_x = -0.002, .front_y = -0.001, .r_l = 0.006};
    render_image img;
    if (draw(r, &f, &img)) {
        double mpp = 0.02 / 189;
        int sx = (int)floor(5.5 + (0.0 + 0.01) / mpp), sy = (int)floor(5.5 + (0.01 - 0.003) / mpp);
        const uint8_t *p = px(&img, sx, sy);
        t_check(near_rgb(p, 255, 255, 255, 0), "the broken bond's middle pixel is white",
                "(%d, %d) = (%d, %d, %d)", sx, sy, p[0], p[1], p[2]);
        p = px(&img, sx, sy + 3);
        t_check(!near_rgb(p, 255, 255, 255, 60), "three pixels below the bond is not white",
                "(%d, %d) = (%d, %d, %d)", sx, sy + 3, p[0], p[1], p[2]);
        int ex = (int)floor(5.5 + (0.0052 + 0.01) / mpp);
        p = px(&img, ex, sy);
        t_check(!near_rgb(p, 255, 255, 255, 60), "the bond ends at x = 5 mm",
                "(%d, %d) = (%d, %d, %d)", ex, sy, p[0], p[1], p[2]);
        /* P front: radius 6 mm about (-2, -1) mm; east and north points of the circle. */
        int fx = (int)floor(5.5 + (-0.002 + 0.006 + 0.01) / mpp), fy = (int)floor(5.5 + (0.01 + 0.001) / mpp);
        p = px(&img, fx, fy);
        t_check(near_rgb(p, 89, 217, 255, 2), "the P front passes r = c_l t east of the impact",
                "(%d, %d) = (%d, %d, %d)", fx, fy, p[0], p[1], p[2]);
        int nx = (int)floor(5.5 + (-0.002 + 0.01) / mpp), ny = (int)floor(5.5 + (0.01 + 0.001 - 0.006) / mpp);
        p = px(&img, nx, ny);
        t_check(near_rgb(p, 89, 217, 255, 2), "the P front passes r = c_l t north of the impact",
                "(%d, %d) = (%d, %d, %d)", nx, ny, p[0], p[1], p[2]);
        p = px(&img, fx - 4, fy);
        t_check(near_rgb(p, 31, 31, 31, 0), "four pixels inside the front is background",
                "(%d, %d, %d)", p[0], p[1], p[2]);
    }
    render_image_free(&img);

    /* The field: a grid whose one finite node sits at a known place shows its colour there. */
    float v[9 * 8];
    for (int k = 0; k < 72; k++)
        v[k] = NAN;
    for (int k = 0; k < 72; k++)
        if (k / 9 == 4 && k % 9 == 4)
            v[k] = 1;
    render_frame g = {.grid = {.cols = 9, .rows = 8, .a = 2e-3, .h = sqrt(3) * 1e-3,
                               .x0 = -0.008, .y0 = -0.008, .row0_parity = 1},
                      .field = {.values = v, .limits = RENDER_LIMITS_FIXED, .vmin = 0, .vmax = 1,
                                .cmap = RENDER_CMAP_INFERNO},
                      .plate = {-0.01, -0.01, 0.01, 0.01}, .no_colorbar = true,
                      .scale_bar_mm = -1};
    if (draw(r, &g, &img)) {
        /* node (4, 4): row 4 has parity 1 (shifted): x = -8 + 2 (4 + 1/2) = 1 mm,
         * y = -8 + 4 sqrt(3) = -1.072 mm */
        double mpp = 0.02 / 189, nxm = 0.001, nym = -0.008 + 4 * sqrt(3) * 1e-3;
        int cx = (int)floor(5.5 + (nxm + 0.01) / mpp), cy = (int)floor(5.5 + (0.01 - nym) / mpp);
        uint8_t want[3];
        render_cmap_rgb(RENDER_CMAP_INFERNO, 1, want);
        const uint8_t *p = px(&img, cx, cy);
        t_check(near_rgb(p, want[0], want[1], want[2], 0),
                "the lone node of a shifted row is drawn at x0 + a (i + 1/2), y0 + h k",
                "(%d, %d) = (%d, %d, %d)", cx, cy, p[0], p[1], p[2]);
        int off = (int)ceil(1.2e-3 / mpp);
        p = px(&img, cx + off, cy);
        t_check(near_rgb(p, 31, 31, 31, 0), "1.2 mm to its right (beyond half a spacing) is no material",
                "(%d, %d, %d)", p[0], p[1], p[2]);
        p = px(&img, cx - off + 2 * off, cy + off);
        t_check(near_rgb(p, 31, 31, 31, 0), "and below right too", "(%d, %d, %d)", p[0], p[1], p[2]);
    }
    render_image_free(&img);
    render_destroy(r);
}

/* Whether frame f drawn by r (after whatever r drew before) is the image a fresh renderer
 * draws of it. */
static void same_as_fresh(render_ctx *r, const render_frame *f, const char *what)
{
    int w, h;
    render_size(r, &w, &h);
    render_ctx *fresh = make(w, h);
    render_image a = {0}, b = {0};
    if (fresh && draw(r, f, &a) && draw(fresh, f, &b)) {
        size_t diff = 0;
        for (size_t k = 0; k < (size_t)w * (size_t)h * 3; k++)
            diff += a.rgb[k] != b.rgb[k];
        t_check(diff == 0, what, "%zu bytes differ from a fresh renderer's", diff);
    }
    render_image_free(&a);
    render_image_free(&b);
    render_destroy(fresh);
}

/* The broken-bond mask kept between frames: a frame that extends the last one's list adds
 * only its new segments, and anything else starts again; either way the image is the one
 * drawn from scratch. */
static void test_kept_mask(void)
{
    render_ctx *r = make(160, 120);
    if (!r)
        return;
    enum { N = 3000 };
    render_segment *seg = malloc(N * sizeof *seg);
    unsigned x = 12345;
    for (int k = 0; k < N; k++) {
        float p[3];
        for (int q = 0; q < 3; q++) {
            x = x * 1103515245u + 12345u;
            p[q] = (float)((x >> 8) & 0xffff) / 65536.0f;
        }
        float cx = -0.01f + 0.02f * p[0], cy = -0.01f + 0.02f * p[1], a = 6.2832f * p[2];
        float len = k % 7 == 0 ? 6e-4f : 1.5e-4f; /* one pixel is 1.3e-4 m here */
        seg[k] = (render_segment){cx, cy, cx + len * cosf(a), cy + len * sinf(a)};
    }
    float v[12 * 10];
    for (int k = 0; k < 120; k++)
        v[k] = (float)(k % 12) / 11.0f;
    render_frame f = {.grid = {.cols = 12, .rows = 10, .a = 2e-3, .h = sqrt(3) * 1e-3,
                               .x0 = -0.011, .y0 = -0.009},
                      .field = {.values = v, .limits = RENDER_LIMITS_FIXED, .vmin = 0, .vmax = 1},
                      .plate = {-0.01, -0.01, 0.01, 0.01}, .no_colorbar = true,
                      .scale_bar_mm = -1, .broken = seg, .n_broken = N / 3};
    render_image img = {0};
    draw(r, &f, &img);
    render_image_free(&img);
    f.n_broken = N;
    same_as_fresh(r, &f, "a frame extending the last frame's broken bonds");
    seg[N / 4].x0 += 1e-3f; /* an earlier segment moved: not an extension */
    same_as_fresh(r, &f, "a frame whose earlier broken bonds changed");
    f.broken = seg + N / 2;
    f.n_broken = N / 2;
    same_as_fresh(r, &f, "a frame with fewer, other broken bonds than the last");
    f.n_broken = 0;
    same_as_fresh(r, &f, "a frame without broken bonds after one with them");
    f.broken = seg;
    f.n_broken = N;
    same_as_fresh(r, &f, "the first frame's broken bonds again, after one without");
    f.window[0] = -0.004, f.window[1] = -0.004, f.window[2] = 0.006, f.window[3] = 0.005;
    same_as_fresh(r, &f, "the same broken bonds in another view");
    f.grid.cols = 0; /* the mask on its own, without a field under it */
    same_as_fresh(r, &f, "the broken bonds without a field");
    free(seg);
    render_destroy(r);
}

static void dump(const char *path)
{
    scene s;
    scene_make(&s, 1.0);
    render_ctx *r = make(320, 240);
    render_image img;
    if (r && draw(r, &s.f, &img)) {
        render_error e;
        image_write_png(path, &img, 1, &e);
        render_image_free(&img);
    }
    render_destroy(r);
    scene_free(&s);
}

static void test_determinism(const char *self)
{
    scene s;
    scene_make(&s, 1.0);
    render_ctx *r = make(320, 240);
    if (!r)
        return;
    render_image a, b;
    draw(r, &s.f, &a);
    draw(r, &s.f, &b);
    t_check(memcmp(a.rgb, b.rgb, (size_t)a.width * a.height * 3) == 0,
            "two renders of one frame give the same bytes", "%d x %d", a.width, a.height);
    render_destroy(r);
    /* Other processes with 1 and 2 llvmpipe threads. */
    const char *threads[2] = {"1", "2"};
    for (int k = 0; k < 2; k++) {
        char cmd[1200], out[64];
        snprintf(out, sizeof out, "render_det_%s_%s.png", render_backend_name(backend), threads[k]);
        snprintf(cmd, sizeof cmd, "LP_NUM_THREADS=%s '%s' %s dump %s", threads[k], self,
                 render_backend_name(backend), out);
        int rc = system(cmd);
        render_image c;
        render_error e;
        bool ok = rc == 0 && image_read_png(out, &c, &e) == RENDER_OK;
        char prop[128];
        snprintf(prop, sizeof prop, "LP_NUM_THREADS=%s in another process gives the same pixels",
                 threads[k]);
        t_check(ok && c.width == a.width && c.height == a.height &&
                    memcmp(a.rgb, c.rgb, (size_t)a.width * a.height * 3) == 0,
                prop, "rc %d", rc);
        if (ok)
            render_image_free(&c);
        remove(out);
    }
    render_image_free(&a);
    render_image_free(&b);
    scene_free(&s);
}

static void test_errors(void)
{
    render_error e = {0};
    render_backend b;
    t_check(render_backend_parse("vulkan", &b, &e) == RENDER_ARG, "an unknown backend is an ARG error",
            "%s", e.msg);
    render_ctx *r = NULL;
    render_status st = render_create(&r, &(render_options){.width = 64, .height = 64,
                                                           .backend = backend,
                                                           .shader_dir = "/nonexistent"}, &e);
    t_check(st == RENDER_SHADER && r == NULL && strstr(e.msg, "view.vert"),
            "a missing shader file is a SHADER error naming the file", "%s", e.msg);
    /* one folder per backend: the two test programs run at once in the same folder */
    char dir[64];
    snprintf(dir, sizeof dir, "render_badshaders_%s", render_backend_name(backend));
    char cmd[600];
    snprintf(cmd, sizeof cmd, "mkdir -p %s && cp %s/shaders/* %s/ && printf '#version 330 core\\nvoid main() { oops; }\\n' > %s/seg.frag",
             dir, RUPERT_SOURCE_DIR, dir, dir);
    if (system(cmd) == 0) {
        st = render_create(&r, &(render_options){.width = 64, .height = 64, .backend = backend,
                                                 .shader_dir = dir}, &e);
        t_check(st == RENDER_SHADER && strstr(e.msg, "seg.frag") && strstr(e.msg, "oops"),
                "a failing shader names the file and carries the compiler log", "%s", e.msg);
    }
    r = make(64, 64);
    if (r) {
        render_image img;
        render_image_alloc(&img, 32, 32, &e);
        render_frame f = {0};
        st = render_draw(r, &f, &img, &e);
        t_check(st == RENDER_ARG, "an image of the wrong size is an ARG error", "%s", e.msg);
        render_image_free(&img);
        render_destroy(r);
    }
    uint8_t c[3];
    render_cmap_rgb(RENDER_CMAP_VIRIDIS, 0, c);
    t_check(near_rgb(c, 68, 1, 84, 2), "viridis starts at (68, 1, 84)", "(%d, %d, %d)", c[0], c[1], c[2]);
    render_cmap_rgb(RENDER_CMAP_VIRIDIS, 1, c);
    t_check(near_rgb(c, 253, 231, 37, 2), "viridis ends at (253, 231, 37)", "(%d, %d, %d)", c[0], c[1], c[2]);
    render_cmap_rgb(RENDER_CMAP_INFERNO, 1, c);
    t_check(near_rgb(c, 252, 255, 164, 3), "inferno ends at (252, 255, 164)", "(%d, %d, %d)", c[0], c[1], c[2]);
    render_cmap_rgb(RENDER_CMAP_COOLWARM, 0.5, c);
    t_check(near_rgb(c, 221, 221, 221, 1), "coolwarm is light gray at zero", "(%d, %d, %d)", c[0], c[1], c[2]);
}

/* PNG frames at the frame settings (level 1, no row filter) decode to the
 * same pixels, for noise (no runs), flat areas (runs across rows), a single pixel and odd
 * sizes. */
/* Whether ffmpeg decodes the PNG at path to img's RGB pixels, in one frame. */
static bool ffmpeg_same(const char *path, const render_image *img)
{
    size_t n = (size_t)img->width * (size_t)img->height * 3;
    uint8_t *buf = malloc(n);
    bool same = buf && scene_ffmpeg_decode(path, img->width, img->height, buf, 1) == 1 &&
                !memcmp(buf, img->rgb, n);
    free(buf);
    return same;
}

/* PNG files decode to their pixels: frames (libdeflate's stream in libpng's chunks, at the
 * frames' level and at level 0, several IDAT chunks when the stream passes 1 MB) and stills
 * (libpng's zlib, every filter), read back through libpng and through ffmpeg. */
static void test_png(void)
{
    static const int sizes[][3] = {{1, 1, 1}, {7, 3, 1}, {640, 360, 1}, {1281, 17, 1}, {1024, 1024, 1},
                                   {333, 100, 0}, {640, 360, 9}};
    uint64_t s = 0x2545f4914f6cdd1dull;
    for (size_t k = 0; k < sizeof sizes / sizeof sizes[0]; k++) {
        render_image img, back;
        render_error e = {0};
        int level = sizes[k][2];
        render_image_alloc(&img, sizes[k][0], sizes[k][1], &e);
        size_t n = (size_t)img.width * (size_t)img.height * 3;
        size_t noisy = img.width == 1024 ? (size_t)img.width : (size_t)img.width / 3;
        for (size_t p = 0; p < n; p++) { /* noise in the left third (all of 1024 x 1024), bands elsewhere */
            s ^= s << 13, s ^= s >> 7, s ^= s << 17;
            size_t x = (p / 3) % (size_t)img.width, y = p / 3 / (size_t)img.width;
            img.rgb[p] = x < noisy ? (uint8_t)s : (uint8_t)(y / 5 * 40 + (x > 500) * 7);
        }
        char path[64];
        snprintf(path, sizeof path, "render_png_%s_%zu.png", render_backend_name(backend), k);
        render_status st = image_write_png(path, &img, level, &e);
        bool ok = st == RENDER_OK && image_read_png(path, &back, &e) == RENDER_OK;
        ok = ok && back.width == img.width && back.height == img.height && !memcmp(back.rgb, img.rgb, n);
        t_check(ok, "a PNG file decodes to its pixels (libpng)", "%d x %d at level %d: %s", img.width,
                img.height, level, e.msg);
        t_check(ok && ffmpeg_same(path, &img), "a PNG file decodes to its pixels (ffmpeg)",
                "%d x %d at level %d", img.width, img.height, level);
        if (ok)
            render_image_free(&back);
        render_image_free(&img);
        remove(path);
    }
}

int main(int argc, char **argv)
{
    scene_pin_mesa_driver();
    if (argc > 1 && render_backend_parse(argv[1], &backend, NULL) != RENDER_OK) {
        fprintf(stderr, "usage: %s [osmesa|egl] [dump FILE]\n", argv[0]);
        return 2;
    }
    if (argc > 3 && strcmp(argv[2], "dump") == 0) {
        dump(argv[3]);
        return t_done();
    }
    printf("backend %s\n", render_backend_name(backend));
    test_errors();
    test_png();
    test_geometry();
    test_kept_mask();
    test_goldens();
    test_determinism(argv[0]);
    return t_done();
}
