/* test_render_range.c: the colour range of a run's frames and panels shows the field: one
 * range for the whole movie, from a robust statistic, that the drawn field fills.
 * Usage: test_render_range RUPERT [part] */
#include "image.h"
#include "render.h"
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
static char tmp[] = "/tmp/rupert-range-XXXXXX";

/* A coarse case 2 (a = 0.6 mm) into tmp/NAME with extra --set options. */
static bool run_case(const char *name, const char *sets)
{
    int st = t_sh("%s run %s --out %s/%s --set lattice.a=6e-4 --set render.mp4=false %s --quiet "
                ">%s/%s.log 2>&1",
                rupert, t_src("scenes/case2.yaml"), tmp, name, sets, tmp, name);
    return t_check(st == 0, "a coarse case 2 runs", "%s: exit %d", name, st);
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static void coolwarm_lut(uint8_t lut[256][3])
{
    for (int k = 0; k < 256; k++)
        render_cmap_rgb(RENDER_CMAP_COOLWARM, k / 255.0, lut[k]);
}

/* The entry of the coolwarm map within 3 of pixel p (sum of channel differences), or -1. */
static int lut_index(const uint8_t lut[256][3], const uint8_t *p)
{
    int best = -1, bd = 1 << 30;
    for (int k = 0; k < 256; k++) {
        int d = abs(p[0] - lut[k][0]) + abs(p[1] - lut[k][1]) + abs(p[2] - lut[k][2]);
        if (d < bd)
            bd = d, best = k;
    }
    return bd <= 3 ? best : -1;
}

/* The colour-bar positions (0..1) of the field's pixels in columns [x0, x1) of img: pixels
 * within 3 of an entry of the coolwarm map (the crack lines, fronts, text and background
 * are not); returns the 1st-99th percentile span and the count in *n. */
static double drawn_span(const render_image *img, int x0, int x1, size_t *n)
{
    uint8_t lut[256][3];
    coolwarm_lut(lut);
    double *pos = malloc((size_t)img->width * (size_t)img->height * sizeof *pos);
    size_t m = 0;
    for (int y = 0; y < img->height; y++)
        for (int x = x0; x < x1; x++) {
            int k = lut_index(lut, img->rgb + 3 * ((size_t)y * (size_t)img->width + (size_t)x));
            if (k >= 0)
                pos[m++] = k / 255.0;
        }
    *n = m;
    double span = 0;
    if (m > 100) {
        qsort(pos, m, sizeof *pos, cmp_double);
        span = pos[(size_t)(0.99 * (double)(m - 1))] - pos[(size_t)(0.01 * (double)(m - 1))];
    }
    free(pos);
    return span;
}

/* The layout of a movie frame, found in its pixels: the colour bar is the leftmost column
 * that runs down the whole map, from its top entry (255 - 5 or more) to its bottom (5 or
 * less) without going back up, over at least a third of the height; the field lies left of
 * it and the speed strip chart (render/strip.c) right of the bar's column, from
 * width - strip_width.  Returns the bar's column, or -1 when none is found. */
static int bar_column(const render_image *img)
{
    uint8_t lut[256][3];
    coolwarm_lut(lut);
    int x1 = img->width - strip_width(img->width, img->height);
    for (int x = 0; x < x1; x++) {
        int run = 0, top = -1, last = -1;
        for (int y = 0; y < img->height; y++) {
            int k = lut_index(lut, img->rgb + 3 * ((size_t)y * (size_t)img->width + (size_t)x));
            if (k >= 0 && run > 0 && k <= last) {
                run++, last = k;
            } else if (k >= 0) {
                run = 1, top = last = k;
            } else {
                run = 0;
            }
            if (run >= img->height / 3 && top >= 250 && last <= 5)
                return x;
        }
    }
    return -1;
}

static bool fopen_ok(const char *p)
{
    FILE *f = fopen(p, "rb");
    if (f)
        fclose(f);
    return f != NULL;
}

static bool read_png(const char *name, render_image *img)
{
    char p[512];
    snprintf(p, sizeof p, "%s/%s", tmp, name);
    render_error e = {0};
    return t_check(image_read_png(p, img, &e) == RENDER_OK, "a drawn image reads back", "%s %s", p, e.msg);
}

/* The colour-bar columns of a frame, [x0, width - strip_width), as bytes, for comparing
 * frames: the strip chart right of them grows from frame to frame, the bar must not. */
static bool same_bar(const render_image *a, const render_image *b, int x0)
{
    int x1 = a->width - strip_width(a->width, a->height);
    if (x0 < 0 || a->width != b->width || a->height != b->height)
        return false;
    for (int y = 0; y < a->height; y++)
        if (memcmp(a->rgb + 3 * ((size_t)y * (size_t)a->width + (size_t)x0),
                   b->rgb + 3 * ((size_t)y * (size_t)b->width + (size_t)x0), 3 * (size_t)(x1 - x0)))
            return false;
    return true;
}

/* The colour bar's column of a frame, checked to lie right of most of the frame's width. */
static int find_bar(const render_image *img, const char *name)
{
    int x = bar_column(img);
    t_check(x > img->width / 3, "the frame's colour bar is found right of its field", "%s: column %d of %d", name,
            x, img->width);
    return x;
}

/* The default, render.range auto: every frame and panel of the run fills at least half of
 * one shared colour bar, and summary.json states the range. */
static void auto_range(void)
{
    if (!run_case("auto", ""))
        return;
    char dir[300];
    snprintf(dir, sizeof dir, "%s/auto", tmp);
    err_t e = {0};
    result_t js;
    result_open(&js, dir, &e);
    double vmin = result_num(&js, "render.range.vmin"), vmax = result_num(&js, "render.range.vmax");
    double q = result_num(&js, "render.range.abs_quantile"), mx = result_num(&js, "render.range.abs_max");
    bool have = isfinite(vmin) && isfinite(vmax) && isfinite(q) && isfinite(mx);
    result_close(&js);
    t_check(have && vmin == -vmax && vmax == q && vmax > 0, "summary.json has render.range, symmetric",
            "vmin %g vmax %g abs_quantile %g", vmin, vmax, q);
    t_check(have && mx > 3 * q, "the range is robust, well inside the extremes", "range %g, largest |sigma| %g",
            q, mx);
    /* the frames: the field left of the colour bar, the strip chart right of it */
    render_image first = {0};
    int nfr = 0; /* the frames written, 0 .. nfr - 1 */
    for (char p[400]; snprintf(p, sizeof p, "%s/frames/frame_%05d.png", dir, nfr), fopen_ok(p);)
        nfr++;
    t_check(nfr >= 10, "the run wrote its frames", "%d frames", nfr);
    /* frame 0 is the static state, one-signed (the residual tension of the mid-plane): on a
     * symmetric range it fills less than half the bar, and only its bar is compared */
    int frames[] = {0, 1, nfr / 3, 2 * nfr / 3, nfr - 1};
    for (int k = 0; k < 5; k++) {
        char name[64];
        snprintf(name, sizeof name, "auto/frames/frame_%05d.png", frames[k]);
        render_image img = {0};
        if (!read_png(name, &img))
            continue;
        size_t n = 0;
        int bx = find_bar(&img, name);
        double span = drawn_span(&img, 0, bx > 0 ? bx : 0, &n);
        if (k == 0)
            printf("note  the static state (frame 0) spans %.3f of the bar over %zu field pixels\n", span, n);
        else
            t_check(span >= 0.5, "the 1st-99th percentile span of a frame's field covers half the colour bar",
                    "frame %d of %d: span %.3f of the bar over %zu field pixels", frames[k], nfr, span, n);
        if (k == 0)
            first = img;
        else {
            t_check(same_bar(&first, &img, bx), "every frame has the same colour bar (one range for the movie)",
                    "frame %d against frame 0, columns %d..", frames[k], bx);
            render_image_free(&img);
        }
    }
    render_image_free(&first);
    /* fig5: four panels of 600 px and the shared bar */
    render_image img = {0};
    if (read_png("auto/fig5_evolution.png", &img)) {
        for (int k = 0; k < 4; k++) {
            size_t n = 0;
            double span = drawn_span(&img, 600 * k, 600 * k + 600, &n);
            t_check(span >= 0.5, "the 1st-99th percentile span of a fig5 panel covers half the colour bar",
                    "panel %d: span %.3f over %zu field pixels", k + 1, span, n);
        }
        render_image_free(&img);
    }
}

/* render.range per_frame: each frame its own range (the colour bars differ and say so);
 * [vmin, vmax]: the range as given, in summary.json. */
static void other_modes(void)
{
    if (run_case("per", "--set render.range=per_frame --set render.every=50")) {
        render_image a = {0}, b = {0};
        if (read_png("per/frames/frame_00001.png", &a) && read_png("per/frames/frame_00003.png", &b)) {
            size_t n = 0;
            int bx = find_bar(&b, "per frame 3");
            double span = drawn_span(&b, 0, bx > 0 ? bx : 0, &n);
            t_check(bx > 0 && !same_bar(&a, &b, bx), "per_frame: the colour bars of two frames differ",
                    "frames 1 and 3");
            printf("note  per_frame: frame 3 spans %.3f of its bar over %zu field pixels\n", span, n);
        }
        render_image_free(&a);
        render_image_free(&b);
    }
    if (run_case("fixed", "--set 'render.range=[-0.004, 0.004]' --set render.every=100")) {
        char dir[300];
        snprintf(dir, sizeof dir, "%s/fixed", tmp);
        err_t e = {0};
        result_t js;
        result_open(&js, dir, &e);
        double vmin = result_num(&js, "render.range.vmin"), vmax = result_num(&js, "render.range.vmax");
        bool have = isfinite(vmin) && isfinite(vmax);
        result_close(&js);
        t_check(have && vmin == -0.004 && vmax == 0.004, "a fixed range is the one given", "[%g, %g]", vmin, vmax);
    }
    if (run_case("symlog", "--set render.range=symlog --set render.every=50")) {
        char dir[300];
        snprintf(dir, sizeof dir, "%s/symlog", tmp);
        err_t e = {0};
        result_t js;
        result_open(&js, dir, &e);
        double vmax = result_num(&js, "render.range.vmax"), lin = result_num(&js, "render.range.linear_within");
        double q = result_num(&js, "render.range.abs_quantile");
        bool have = isfinite(vmax) && isfinite(lin) && isfinite(q);
        result_close(&js);
        t_check(have && lin > 0 && lin <= 0.1 * q && vmax > q,
                "symlog: linear within a decade below the robust range, out to the largest value",
                "linear within %g, robust %g, to %g", lin, q, vmax);
        render_image a = {0};
        if (read_png("symlog/frames/frame_00003.png", &a)) {
            size_t n = 0;
            int bx = find_bar(&a, "symlog frame 3");
            double span = drawn_span(&a, 0, bx > 0 ? bx : 0, &n);
            t_check(span >= 0.5, "symlog: a late frame's field covers half the colour bar", "span %.3f", span);
        }
        render_image_free(&a);
    }
}

/* render.layers.tips: the run's frames gain the tips' tracks, in the track colours, on the
 * field and nothing else there (against the fixed-range run of other_modes, the same run
 * without the layer). */
static void tips_layer(void)
{
    char fx[400];
    snprintf(fx, sizeof fx, "%s/fixed/summary.json", tmp);
    if (!fopen_ok(fx) && !run_case("fixed", "--set 'render.range=[-0.004, 0.004]' --set render.every=100"))
        return; /* this part run alone */
    if (!run_case("tips", "--set 'render.range=[-0.004, 0.004]' --set render.every=100 --set render.layers.tips=true"))
        return;
    int nfr = 0;
    for (char p[400]; snprintf(p, sizeof p, "%s/tips/frames/frame_%05d.png", tmp, nfr), fopen_ok(p);)
        nfr++;
    uint8_t lv[RENDER_TRACK_LEVELS][3];
    for (int l = 0; l < RENDER_TRACK_LEVELS; l++)
        render_track_rgb((l + 0.5) / RENDER_TRACK_LEVELS * 1.2, 1.2, lv[l]);
    for (int k = 0; k < 2; k++) {
        int fr = k ? nfr - 1 : 0;
        char a[64], b[64];
        snprintf(a, sizeof a, "tips/frames/frame_%05d.png", fr);
        snprintf(b, sizeof b, "fixed/frames/frame_%05d.png", fr);
        render_image x = {0}, y = {0};
        if (read_png(a, &x) && read_png(b, &y) && x.width == y.width && x.height == y.height) {
            int bx = find_bar(&y, b);
            long diff = 0, coloured = 0;
            for (int r = 0; r < x.height; r++)
                for (int c = 0; c < bx; c++) {
                    const uint8_t *p = x.rgb + 3 * ((size_t)r * (size_t)x.width + (size_t)c);
                    if (!memcmp(p, y.rgb + 3 * ((size_t)r * (size_t)x.width + (size_t)c), 3))
                        continue;
                    diff++;
                    for (int l = 0; l < RENDER_TRACK_LEVELS; l++)
                        if (abs(p[0] - lv[l][0]) + abs(p[1] - lv[l][1]) + abs(p[2] - lv[l][2]) <= 6) {
                            coloured++;
                            break;
                        }
                }
            if (k == 0)
                t_check(diff == 0, "the static state has no tracks: its field is as without the layer", "%ld pixels differ",
                        diff);
            else
                t_check(diff > 200 && coloured >= 0.8 * (double)diff,
                        "the last frame's field gains the tracks, in the track colours",
                        "frame %d: %ld pixels differ, %ld of them a track colour", fr, diff, coloured);
        }
        render_image_free(&x);
        render_image_free(&y);
    }
}

/* The top-level boxes of an MP4 in file order, as four-letter names into out (e.g.
 * "ftyp moov free mdat "); false when the file cannot be read. */
static bool mp4_boxes(const char *path, char *out, size_t cap)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return false;
    out[0] = '\0';
    unsigned char h[16];
    while (fread(h, 1, 8, f) == 8 && strlen(out) + 6 < cap) {
        unsigned long long size = ((unsigned long long)h[0] << 24) | (h[1] << 16) | (h[2] << 8) | h[3];
        long hdr = 8;
        if (size == 1 && fread(h + 8, 1, 8, f) == 8) {
            size = 0;
            for (int k = 8; k < 16; k++)
                size = (size << 8) | h[k];
            hdr = 16;
        }
        size_t l = strlen(out);
        memcpy(out + l, h + 4, 4);
        out[l + 4] = ' ';
        out[l + 5] = '\0';
        if (size == 0 || fseek(f, (long)size - hdr, SEEK_CUR) != 0)
            break;
    }
    fclose(f);
    return true;
}

/* rupert render: --field fragment, --fps, and the movie's index at the front. */
static void render_cmd(void)
{
    if (!run_case("rend", "--set render.every=1000 --set render.png=false"))
        return;
    int st = t_sh("%s render %s/rend --field fragment --mp4 --fps 4 --quiet >%s/rend.log 2>&1", rupert, tmp, tmp);
    t_check(st == 0, "rupert render takes --field fragment and --fps", "exit %d", st);
    render_image img = {0};
    if (read_png("rend/render/fragment_00003.png", &img)) {
        /* the fragments: many distinct colours over the plate */
        int seen = 0;
        static uint32_t col[4096];
        for (size_t p = 0; p < (size_t)img.width * (size_t)img.height && seen < 4096; p += 7) {
            const uint8_t *c = img.rgb + 3 * p;
            uint32_t v = (uint32_t)c[0] << 16 | (uint32_t)c[1] << 8 | c[2];
            bool known = false;
            for (int k = 0; k < seen && !known; k++)
                known = col[k] == v;
            if (!known)
                col[seen++] = v;
        }
        t_check(seen > 40, "the fragment frame colours the fragments apart", "%d distinct colours", seen);
        render_image_free(&img);
    }
    char mp4[400], out[4096], boxes[256];
    snprintf(mp4, sizeof mp4, "%s/rend/render/movie.mp4", tmp);
    char cmd[600];
    snprintf(cmd, sizeof cmd, "ffprobe -v error -select_streams v:0 -show_entries stream=r_frame_rate "
             "-of default=nw=1:nk=1 %s", mp4);
    FILE *p = popen(cmd, "r");
    size_t n = p ? fread(out, 1, sizeof out - 1, p) : 0;
    out[n] = '\0';
    if (p)
        pclose(p);
    t_check(!strncmp(out, "4/1", 3), "--fps 4 gives a movie of 4 frames per second", "ffprobe: %s", out);
    bool ok = mp4_boxes(mp4, boxes, sizeof boxes);
    const char *moov = strstr(boxes, "moov"), *mdat = strstr(boxes, "mdat");
    t_check(ok && moov && mdat && moov < mdat, "the movie's index (moov) comes before its data (faststart)",
            "boxes: %s", ok ? boxes : "(unreadable)");
    /* the run's own movie takes render.fps, 10 by default */
    snprintf(cmd, sizeof cmd, "%s check %s | grep -c 'fps: 10$'", rupert, t_src("scenes/case2.yaml"));
    p = popen(cmd, "r");
    n = p ? fread(out, 1, sizeof out - 1, p) : 0;
    out[n] = '\0';
    if (p)
        pclose(p);
    t_check(atoi(out) == 1, "render.fps defaults to 10 (case 2's 81 frames last 8.1 s)", "rupert check: %s", out);
}

/* The statistic itself, against sorted arrays. */
static void quantile(void)
{
    render_range_sample s = {0};
    float v[1001];
    for (int k = 0; k <= 1000; k++)
        v[k] = (float)((k % 2 ? -1 : 1) * (1000 - k) * 1e-3); /* |v| = 0 .. 1 by 1e-3, signs mixed */
    v[500] = NAN;
    render_range_add(&s, v, 1001, 0.5, NULL); /* displayed = |v| / 0.5 */
    t_check(s.n == 1000, "non-finite values are left out", "%zu values", s.n);
    double q = render_range_quantile(&s, 0.995), mx = s.max;
    /* 1000 values 2 x {0, 1e-3, ..., 1} without 2 x 0.5: rank floor(0.995 * 999) = 994 */
    t_close(q, 2 * 0.995, 1e-6, "the 0.995-quantile of |v| / scale is the value of rank floor(q (n - 1))");
    t_close(mx, 2.0, 1e-6, "the sample keeps its largest value");
    t_close(render_range_quantile(&s, 0), 0, 0, "the 0-quantile is the smallest");
    render_range_free(&s);
    t_close(render_range_round(0.002874), 0.0029, 0, "the range rounds up to two significant digits");
    t_close(render_range_round(0.0025), 0.0025, 0, "a range of two digits stays");
    t_close(render_range_round(0.04476), 0.045, 0, "0.04476 rounds up to 0.045");
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: test_render_range RUPERT [part]\n");
        return 2;
    }
    rupert = argv[1];
    if (!mkdtemp(tmp)) {
        perror("mkdtemp");
        return 1;
    }
    static const t_case cases[] = {{"quantile", quantile}, {"auto", auto_range}, {"modes", other_modes},
                                   {"render", render_cmd}, {"tips", tips_layer}};
    int rc = t_main(argc - 1, argv + 1, cases, 5);
    if (rc == 0)
        t_sh("rm -rf %s", tmp);
    else
        fprintf(stderr, "outputs kept in %s\n", tmp);
    return rc;
}
