/* test_render_strip.c: the crack-speed strip chart beside the field (render/strip.c): traces
 * land in the reserved column at the heights their speeds say, on a linear axis; an empty
 * chart keeps the layout; the caption goes under the time axis; the tips' tracks on the field
 * take their speed's colour, keyed in the column; the render stream's copy of the traces draws the same pixels;
 * no two of the chart's texts overlap, nor leave the column, from 320 x 180 to 1920 x 1080. */
#include "font.h"
#include "image.h"
#include "render.h"
#include "strip.h"
#include "testlib.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define W 640
#define H 360

typedef struct band {
    long n;
    int xmin, xmax, ymin, ymax;
} band;

/* The pixels of exactly colour rgb. */
static band find(const render_image *img, const uint8_t rgb[3])
{
    band b = {0, W, -1, H, -1};
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            const uint8_t *p = img->rgb + 3 * ((size_t)y * W + (size_t)x);
            if (p[0] == rgb[0] && p[1] == rgb[1] && p[2] == rgb[2]) {
                b.n++;
                b.xmin = x < b.xmin ? x : b.xmin, b.xmax = x > b.xmax ? x : b.xmax;
                b.ymin = y < b.ymin ? y : b.ymin, b.ymax = y > b.ymax ? y : b.ymax;
            }
        }
    return b;
}

/* The chart's texts at w x h (render_create's font size, strip_width's column), with the
 * captions and the key or without: no two texts' ink within a fifth of the font size of
 * each other, each within the column and the frame, and the time axis labelled at its ends. */
static void layout_fits(int w, int h, bool captions)
{
    int fs = (int)lround(h / 40.0);
    fs = fs < 11 ? 11 : fs;
    font fn = {0};
    render_error re = {0};
    if (!t_check(font_create(&fn, NULL, fs, &re) == RENDER_OK, "the chart's font", "%s", re.msg))
        return;
    int sw = strip_width(w, h), x0 = w - sw;
    render_strip s = {.on = true, .tmax = 1.2, .cs_over_cr = 1.0977, .t_now = 0.5};
    if (captions) { /* as a run's frames have them (src/cli/speed_strip.c) */
        snprintf(s.note[0], sizeof s.note[0], "the 4 farthest primary crack tips");
        snprintf(s.note[1], sizeof s.note[1], "fit window \xe2\x89\xa5 0.20 (15 a / c\xe1\xb5\xa3)");
        s.key_vmax = 1.2;
    }
    strip_labels l;
    strip_layout(&fn, fs, &s, h, x0, sw, &l);
    int bad = -1, other = -1, gap = (int)lround(0.2 * fs); /* ink this far apart at least */
    bool zero = false, end = false;
    for (int p = 0; p < l.n && bad < 0; p++) {
        const strip_label *a = &l.label[p];
        zero |= !strcmp(a->text, "0.0") && a->y0 > h / 2;
        end |= !strcmp(a->text, "1.2") && a->y0 > h / 2;
        if (a->x0 < x0 || a->x1 > w || a->y0 < 0 || a->y1 > h)
            bad = p;
        for (int q = p + 1; q < l.n && bad < 0; q++) {
            const strip_label *b = &l.label[q];
            if (a->x0 < b->x1 + gap && b->x0 < a->x1 + gap && a->y0 < b->y1 + gap && b->y0 < a->y1 + gap)
                bad = p, other = q;
        }
    }
    char what[96];
    snprintf(what, sizeof what, "%d x %d%s: the chart's %d texts apart, in the column", w, h,
             captions ? " with captions and key" : "", l.n);
    const strip_label *a = bad >= 0 ? &l.label[bad] : NULL, *b = other >= 0 ? &l.label[other] : NULL;
    t_check(l.n >= 10 && bad < 0 && zero && end, what, "\"%s\" at %d-%d x %d-%d %s \"%s\"%s", a ? a->text : "",
            a ? a->x0 : 0, a ? a->x1 : 0, a ? a->y0 : 0, a ? a->y1 : 0, b ? "overlaps" : "",
            b ? b->text : "", b ? "" : a ? " leaves the column" : " (the time axis' ends unlabelled?)");
    font_destroy(&fn);
}

int main(void)
{
    static const int sizes[][2] = {{320, 180}, {480, 270}, {640, 360}, {854, 480}, {1280, 720}, {1920, 1080}};
    for (size_t k = 0; k < sizeof sizes / sizeof *sizes; k++)
        for (int c = 0; c < 2; c++)
            layout_fits(sizes[k][0], sizes[k][1], c);

    render_options o = {.width = W, .height = H};
    render_ctx *r = NULL;
    render_error re = {0};
    if (!t_check(render_create(&r, &o, &re) == RENDER_OK, "a 640 x 360 renderer", "%s", re.msg))
        return t_done();
    /* three flat traces: v = 0.2, 0.5 and 0.8 from 2 t c_r / L = 0.1 to 0.9 */
    static const uint8_t rgb[9] = {0, 255, 0, 255, 0, 255, 0, 0, 255};
    float tn[3 * 9], v[3 * 9];
    uint32_t start[4] = {0, 9, 18, 27};
    for (int k = 0; k < 3; k++)
        for (int q = 0; q < 9; q++)
            tn[9 * k + q] = 0.1f * (float)(q + 1), v[9 * k + q] = 0.2f + 0.3f * (float)k;
    render_frame f;
    memset(&f, 0, sizeof f);
    f.plate[0] = -1e-3, f.plate[1] = -1e-3, f.plate[2] = 1e-3, f.plate[3] = 1e-3;
    f.scale_bar_mm = -1;
    f.strip = (render_strip){.on = true, .ntraces = 3, .start = start, .tn = tn, .v = v, .rgb = rgb,
                             .tmax = 1.2, .cs_over_cr = 1.0977, .t_now = 0.95};
    render_image img = {0}, empty = {0}, streamed = {0};
    render_image_alloc(&img, W, H, &re);
    render_image_alloc(&empty, W, H, &re);
    t_check(render_draw(r, &f, &img, &re) == RENDER_OK, "a frame with the strip chart draws", "%s", re.msg);
    band b[3];
    for (int k = 0; k < 3; k++)
        b[k] = find(&img, rgb + 3 * k);
    int col = W - (int)lround(0.3 * W); /* strip_width: 30% of the width */
    bool inside = true, flat = true;
    for (int k = 0; k < 3; k++) {
        inside &= b[k].n > 100 && b[k].xmin >= col;
        flat &= b[k].ymax - b[k].ymin <= 3;
    }
    t_check(inside && flat, "each trace is drawn, flat, in the column at the right (x >= 448)",
            "pixels %ld %ld %ld, x from %d %d %d, heights %d %d %d", b[0].n, b[1].n, b[2].n, b[0].xmin,
            b[1].xmin, b[2].xmin, b[0].ymax - b[0].ymin, b[1].ymax - b[1].ymin, b[2].ymax - b[2].ymin);
    double y0 = 0.5 * (b[0].ymin + b[0].ymax), y1 = 0.5 * (b[1].ymin + b[1].ymax), y2 = 0.5 * (b[2].ymin + b[2].ymax);
    t_check(y0 > y1 && y1 > y2 && fabs((y0 - y1) - (y1 - y2)) <= 1.0,
            "faster traces sit higher, on a linear axis (equal steps of 0.3 c_r)", "rows %.1f %.1f %.1f", y0, y1, y2);
    double w0 = b[0].xmax - b[0].xmin;
    t_check(w0 > 0.5 * (W - col) && w0 < (W - col), "a trace spans its time range (0.1 to 0.9 of 1.2)",
            "%.0f px of a %d px column", w0, W - col);

    /* no traces yet: the field's side of the frame is the same */
    render_frame g = f;
    g.strip.ntraces = 0;
    render_draw(r, &g, &empty, &re);
    bool same = true;
    for (int y = 0; y < H && same; y++)
        same = !memcmp(img.rgb + 3 * (size_t)y * W, empty.rgb + 3 * (size_t)y * W, 3 * (size_t)col);
    band none = find(&empty, rgb);
    t_check(same && none.n == 0, "an empty chart keeps the layout: the field's side is unchanged", "%s", "");

    /* the caption lines: drawn in the column, under the time axis, nothing else moves */
    g = f;
    snprintf(g.strip.note[0], sizeof g.strip.note[0], "the 3 primary tips that got farthest");
    snprintf(g.strip.note[1], sizeof g.strip.note[1], "least squares over 0.20");
    render_draw(r, &g, &empty, &re);
    long ndiff = 0;
    int dx0 = W, dy0 = H;
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++)
            if (memcmp(img.rgb + 3 * ((size_t)y * W + (size_t)x), empty.rgb + 3 * ((size_t)y * W + (size_t)x), 3)) {
                ndiff++;
                dx0 = x < dx0 ? x : dx0, dy0 = y < dy0 ? y : dy0;
            }
    t_check(ndiff > 200 && dx0 >= col && dy0 > b[0].ymax + 10,
            "the caption is drawn in the column, below the chart's lowest trace", "%ld pixels from x %d, y %d (trace at %d)",
            ndiff, dx0, dy0, b[0].ymax);

    /* the tips' tracks on the field: two across the plate at y = +0.5 mm (v = 0.2 c_r) and
     * -0.5 mm (v = 1.0 c_r), each in its speed's colour, where the track is; nothing else
     * on the field's side moves; the key of the colours goes in the column */
    render_track trk[2] = {{-0.8e-3f, 0.5e-3f, 0.8e-3f, 0.5e-3f, 0.2f}, {-0.8e-3f, -0.5e-3f, 0.8e-3f, -0.5e-3f, 1.0f}};
    g = f;
    g.tracks = trk, g.n_tracks = 2, g.tracks_vmax = 1.2;
    g.strip.key_vmax = 1.2;
    render_image tk = {0};
    render_image_alloc(&tk, W, H, &re);
    render_draw(r, &g, &tk, &re);
    uint8_t slow[3], fast[3];
    render_track_rgb(0.2, 1.2, slow);
    render_track_rgb(1.0, 1.2, fast);
    band bs = {0, W, -1, H, -1}, bf = {0, W, -1, H, -1}, bd = {0, W, -1, H, -1};
    for (int y = 0; y < H; y++)
        for (int x = 0; x < col; x++) {
            const uint8_t *p = tk.rgb + 3 * ((size_t)y * W + (size_t)x), *q = img.rgb + 3 * ((size_t)y * W + (size_t)x);
            band *hit[3] = {!memcmp(p, slow, 3) ? &bs : NULL, !memcmp(p, fast, 3) ? &bf : NULL, memcmp(p, q, 3) ? &bd : NULL};
            for (int k = 0; k < 3; k++)
                if (hit[k]) {
                    hit[k]->n++;
                    hit[k]->xmin = x < hit[k]->xmin ? x : hit[k]->xmin, hit[k]->xmax = x > hit[k]->xmax ? x : hit[k]->xmax;
                    hit[k]->ymin = y < hit[k]->ymin ? y : hit[k]->ymin, hit[k]->ymax = y > hit[k]->ymax ? y : hit[k]->ymax;
                }
        }
    t_check(memcmp(slow, fast, 3) && bs.n > 100 && bf.n > 100 && bs.ymax - bs.ymin <= 3 && bf.ymax - bf.ymin <= 3 &&
                bs.ymax < bf.ymin,
            "each track is drawn in its speed's colour, flat, the slow one above (y = +0.5 mm) the fast one",
            "slow %ld px rows %d-%d, fast %ld px rows %d-%d", bs.n, bs.ymin, bs.ymax, bf.n, bf.ymin, bf.ymax);
    long stray = 0; /* changed pixels away from both tracks */
    for (int y = 0; y < H; y++)
        for (int x = 0; x < col; x++)
            if (memcmp(tk.rgb + 3 * ((size_t)y * W + (size_t)x), img.rgb + 3 * ((size_t)y * W + (size_t)x), 3) &&
                !((y >= bs.ymin - 2 && y <= bs.ymax + 2) || (y >= bf.ymin - 2 && y <= bf.ymax + 2)))
                stray++;
    t_check(bd.n > 0 && stray == 0 && bd.xmin >= bs.xmin - 2 && bd.xmax <= bs.xmax + 2 &&
                abs((bs.xmax - bs.xmin) - (bf.xmax - bf.xmin)) <= 1,
            "the field's side changes only where the tracks are", "%ld changed pixels away from them, columns %d-%d",
            stray, bd.xmin, bd.xmax);
    band ks = find(&tk, slow), kf = find(&tk, fast);
    long in_strip = 0;
    for (int y = 0; y < H; y++)
        for (int x = col; x < W; x++)
            in_strip += !memcmp(tk.rgb + 3 * ((size_t)y * W + (size_t)x), fast, 3);
    t_check(in_strip > 0 && ks.xmax >= col && kf.xmax > ks.xmax,
            "the key of the track colours is in the column, the fast colour right of the slow", "%ld px of the fast colour there",
            in_strip);
    render_image_free(&tk);
    render_destroy(r);

    /* through the stream, which copies the traces */
    char dir[] = "/tmp/rupert-strip-XXXXXX", pat[64], png[80];
    if (mkdtemp(dir)) {
        snprintf(pat, sizeof pat, "%s/f_%%05d.png", dir);
        render_stream_options so = {.render = o, .png_pattern = pat};
        render_stream *s = NULL;
        render_status st = render_stream_start(&s, &so, &re);
        if (st == RENDER_OK)
            st = render_stream_submit(s, &f, &re);
        memset(v, 0, sizeof v); /* the stream holds its own copy */
        if (s)
            st = render_stream_finish(s, NULL, st == RENDER_OK ? &re : &(render_error){0});
        snprintf(png, sizeof png, "%s/f_00000.png", dir);
        image_diff_stats ds = {0};
        if (st == RENDER_OK && image_read_png(png, &streamed, &re) == RENDER_OK)
            image_compare(&img, &streamed, 0, &ds, NULL);
        t_check(st == RENDER_OK && ds.same_size && ds.differing == 0,
                "the stream draws the same pixels from its copy of the traces", "%s, %ld pixels differ", re.msg,
                ds.differing);
        unlink(png);
        rmdir(dir);
    }
    render_image_free(&img);
    render_image_free(&empty);
    render_image_free(&streamed);
    return t_done();
}
