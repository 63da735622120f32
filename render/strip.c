/* strip.c: the crack-speed strip chart beside the field: v / c_r against 2 t c_r / L for the
 * tracks the caller passes, drawn up to the frame's time, with the c_r, c_s and 0.7 c_r
 * levels, the caller's caption lines under the time axis and, when the field shows the tips'
 * tracks, the key of their colours.  Drawn on the CPU into the finished image: a few hundred line segments and a few
 * labels, well under a millisecond. */
#include "strip.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

int strip_width(int w, int h)
{
    int sw = (int)lround(0.3 * w);
    return sw < 160 ? (w > 320 ? 160 : w / 2) : sw > h ? h : sw;
}

typedef struct canvas {
    render_image *img;  /* NULL: the layout alone (strip_layout), nothing drawn */
    int x0, x1, y0, y1; /* clip rectangle, pixels, exclusive ends */
    const font *fn;
    strip_labels *labels; /* where the texts go (may be NULL) */
} canvas;

static void blend(const canvas *c, int x, int y, const uint8_t rgb[3], double a)
{
    if (!c->img || x < c->x0 || x >= c->x1 || y < c->y0 || y >= c->y1 || a <= 0)
        return;
    uint8_t *p = c->img->rgb + 3 * ((size_t)y * (size_t)c->img->width + (size_t)x);
    a = a > 1 ? 1 : a;
    for (int k = 0; k < 3; k++)
        p[k] = (uint8_t)lround(p[k] + a * (rgb[k] - p[k]));
}

static void fill(const canvas *c, int x0, int y0, int x1, int y1, const uint8_t rgb[3])
{
    for (int y = y0; y < y1; y++)
        for (int x = x0; x < x1; x++)
            blend(c, x, y, rgb, 1);
}

/* A segment of width lw pixels, sampled at half-pixel steps, each sample a square stamp;
 * dash > 0: on for dash pixels, off for dash pixels. */
static void line(const canvas *c, double xa, double ya, double xb, double yb, double lw,
                 const uint8_t rgb[3], double dash)
{
    double len = hypot(xb - xa, yb - ya);
    int n = (int)ceil(2 * len) + 1;
    int r0 = (int)floor(-(lw - 1) / 2), r1 = r0 + (int)ceil(lw) - 1;
    for (int k = 0; k <= n; k++) {
        double u = n ? (double)k / n : 0;
        if (dash > 0 && fmod(u * len, 2 * dash) >= dash)
            continue;
        int x = (int)lround(xa + u * (xb - xa)), y = (int)lround(ya + u * (yb - ya));
        for (int dy = r0; dy <= r1; dy++)
            for (int dx = r0; dx <= r1; dx++)
                blend(c, x + dx, y + dy, rgb, 1);
    }
}

/* Text with its baseline's left end at (x, y); its box into c->labels. */
static void text(const canvas *c, const font *fn, double x, double y, const char *s, const uint8_t rgb[3])
{
    int pen = (int)lround(x), base = (int)lround(y);
    strip_labels *l = c->labels;
    if (l && l->n < STRIP_LABELS_MAX) { /* the glyphs' ink */
        strip_label *b = &l->label[l->n++];
        b->x0 = b->y0 = INT32_MAX, b->x1 = b->y1 = INT32_MIN;
        int p = pen;
        for (const char *q = s; *q;) {
            const font_glyph *g = font_glyph_of(fn, font_next_cp(&q));
            if (g->w > 0 && g->h > 0) {
                b->x0 = p + g->bx < b->x0 ? p + g->bx : b->x0;
                b->x1 = p + g->bx + g->w > b->x1 ? p + g->bx + g->w : b->x1;
                b->y0 = base - g->by < b->y0 ? base - g->by : b->y0;
                b->y1 = base - g->by + g->h > b->y1 ? base - g->by + g->h : b->y1;
            }
            p += g->advance;
        }
        snprintf(b->text, sizeof b->text, "%s", s);
    }
    if (!c->img)
        return;
    for (uint32_t cp; (cp = font_next_cp(&s));) {
        const font_glyph *g = font_glyph_of(fn, cp);
        for (int j = 0; j < g->h; j++)
            for (int i = 0; i < g->w; i++) {
                uint8_t cov = fn->atlas[(size_t)(g->y + j) * (size_t)fn->atlas_w + (size_t)(g->x + i)];
                blend(c, pen + g->bx + i, base - g->by + j, rgb, cov / 255.0);
            }
        pen += g->advance;
    }
}


/* The words of *p that fit in width (at least one) into buf; *p past them and the spaces
 * after. */
static void next_line(const font *fn, const char **p, double width, char *buf, size_t cap)
{
    const char *from = *p;
    while (*from == ' ')
        from++;
    const char *end = from;
    buf[0] = '\0';
    while (*end) {
        const char *we = end;
        while (*we == ' ')
            we++;
        while (*we && *we != ' ')
            we++;
        size_t m = (size_t)(we - from);
        if (m >= cap)
            break;
        char t[STRIP_TEXT_MAX];
        memcpy(t, from, m);
        t[m] = '\0';
        if (buf[0] && font_text_width(fn, t) > width)
            break;
        memcpy(buf, t, m + 1);
        end = we;
    }
    while (*end == ' ')
        end++;
    *p = end;
}

/* A caption of the column: at x = left when it fits between left and the right edge re,
 * else wrapped to lines that fit between the left margin lm and re (at most max), at
 * x = lm.  Returns the lines. */
static int caption(const font *fn, const char *text, double left, double lm, double re,
                   char lines[][STRIP_TEXT_MAX], int max, double *x)
{
    *x = left;
    if (font_text_width(fn, text) <= re - left) {
        snprintf(lines[0], STRIP_TEXT_MAX, "%s", text);
        return 1;
    }
    *x = lm;
    int n = 0;
    for (const char *p = text; *p && n < max; n++)
        next_line(fn, &p, re - lm, lines[n], STRIP_TEXT_MAX);
    return n;
}

/* The plot box's least height, font sizes, that the captions and the key leave it. */
#define STRIP_BOX_MIN 6

/* The smallest multiple of a tick spacing (px) that leaves room (px) for a tick's label. */
static int label_every(double spacing, double room)
{
    int m = 1;
    while (m < 64 && m * spacing < room)
        m++;
    return m;
}

/* The chart into cv's image, or with none its texts' layout alone. */
static void strip_run(const canvas *cv, int fs, const render_strip *s, int h, int x0, int w)
{
    static const uint8_t bg[3] = {31, 31, 31}, axis[3] = {200, 200, 200}, grid[3] = {60, 60, 60},
                         white[3] = {255, 255, 255}, lvl[3] = {170, 170, 170};
    const font *fn = cv->fn;
    canvas c = *cv;
    fill(&c, x0, 0, x0 + w, h, bg);
    double tmax = s->tmax > 0 ? s->tmax : 1.2, vmax = 1.3;
    /* the plot box: room for tick labels at the left and below, a title above */
    double bl = x0 + 3.2 * fs, br = x0 + w - 1.2 * fs;
    double bt = 0.5 * h - 0.22 * h - fs, bb = 0.5 * h + 0.22 * h;
    if (bt < 2.5 * fs)
        bt = 2.5 * fs;
    /* the captions under the time axis and the key's title: at the box's left edge, or
     * wrapped at the column's left margin where they do not fit there */
    enum { LINES = 4 };
    char lines[3][LINES][STRIP_TEXT_MAX];
    int nl[3] = {0, 0, 0};
    double lx[3] = {bl, bl, bl}, lm = x0 + 0.4 * fs, re = x0 + w - 0.4 * fs;
    for (int k = 0; k < 2; k++)
        if (s->note[k][0])
            nl[k] = caption(fn, s->note[k], bl, lm, re, lines[k], LINES, &lx[k]);
    if (s->key_vmax > 0)
        nl[2] = caption(fn, "tracks on the field: v / c\xe1\xb5\xa3", bl, lm, re, lines[2], LINES, &lx[2]);
    bool key = s->key_vmax > 0;
    int nkey = nl[2] > 1 ? nl[2] - 1 : 0; /* the key title's extra lines */
    /* room under the box for the time axis, the captions and the key; where that would
     * leave the box under STRIP_BOX_MIN font sizes high, the second caption goes, then the
     * first, then the key */
    double bb0 = bb;
    for (int drop = 0;; drop++) {
        double room = (3 + 1.3 * (nl[0] + nl[1]) + (key ? 4.4 + 1.3 * nkey : 0)) * fs;
        bb = bb0 > h - room ? h - room : bb0;
        if (bb - bt >= STRIP_BOX_MIN * fs || drop == 3)
            break;
        if (drop < 2)
            nl[1 - drop] = 0;
        else
            key = false;
    }
    if (!(br > bl + fs) || !(bb > bt + fs))
        return;
#define PX(t) (bl + (t) / tmax * (br - bl))
#define PY(v) (bb - (v) / vmax * (bb - bt))
    char buf[48];
    /* a label at every tick while they have room, else at every m-th */
    int mv = label_every(0.2 / vmax * (bb - bt), fn->ascent + fn->descent);
    for (int k = 0; k <= 6; k++) { /* v: 0, 0.2, .., 1.2 */
        double v = 0.2 * k, y = PY(v);
        line(&c, bl, y, br, y, 1, grid, 0);
        snprintf(buf, sizeof buf, "%.1f", v);
        if (k % mv == 0)
            text(&c, fn, bl - 0.4 * fs - font_text_width(fn, buf), y + 0.35 * fs, buf, axis);
    }
    double tstep = tmax > 0.8 ? 0.2 : tmax > 0.4 ? 0.1 : 0.05, twide = 0;
    for (int k = 0; k * tstep <= tmax + 1e-9; k++) {
        snprintf(buf, sizeof buf, tstep < 0.1 ? "%.2f" : "%.1f", k * tstep);
        twide = fmax(twide, font_text_width(fn, buf));
    }
    int mt = label_every(tstep / tmax * (br - bl), twide + 0.5 * fs);
    for (int k = 0; k * tstep <= tmax + 1e-9; k++) {
        double t = k * tstep, x = PX(t);
        line(&c, x, bt, x, bb, 1, grid, 0);
        snprintf(buf, sizeof buf, "%.1f", t);
        if (tstep < 0.1)
            snprintf(buf, sizeof buf, "%.2f", t);
        if (k % mt == 0)
            text(&c, fn, x - 0.5 * font_text_width(fn, buf), bb + 1.3 * fs, buf, axis);
    }
    const char *xl = "2 t c\xe1\xb5\xa3 / L";
    text(&c, fn, 0.5 * (bl + br) - 0.5 * font_text_width(fn, xl), bb + 2.6 * fs, xl, axis);
    int row = 0;
    for (int k = 0; k < 2; k++)
        for (int q = 0; q < nl[k]; q++)
            text(&c, fn, lx[k], bb + (4.1 + 1.3 * row++) * fs, lines[k][q], lvl);
    if (key) { /* the tracks' colours: a bar from 0 to key_vmax, three ticks */
        for (int q = 0; q < nkey; q++)
            text(&c, fn, lx[2], bb + (4.1 + 1.3 * row++) * fs + 0.4 * fs, lines[2][q], lvl);
        double ky = bb + (4.1 + 1.3 * row) * fs + 0.4 * fs, kh = 0.7 * fs;
        text(&c, fn, lx[2], ky, lines[2][nkey], lvl);
        int kx0 = (int)lround(bl), kx1 = (int)lround(br), ky0 = (int)lround(ky + 0.5 * fs);
        for (int x = kx0; x < kx1 && c.img; x++) {
            uint8_t rgb[3];
            render_track_rgb((x + 0.5 - kx0) / (kx1 - kx0) * s->key_vmax, s->key_vmax, rgb);
            fill(&c, x, ky0, x + 1, ky0 + (int)lround(kh), rgb);
        }
        for (int k = 0; k <= 2; k++) {
            snprintf(buf, sizeof buf, "%.1f", 0.5 * k * s->key_vmax);
            double x = kx0 + 0.5 * k * (kx1 - kx0);
            line(&c, x, ky0 + kh, x, ky0 + kh + 0.3 * fs, 1, axis, 0);
            double tw = font_text_width(fn, buf);
            double tx = k == 0 ? x : k == 2 ? x - tw : x - 0.5 * tw;
            text(&c, fn, tx, ky0 + kh + 1.3 * fs, buf, axis);
        }
    }
    const char *ttl = "crack-tip speed v / c\xe1\xb5\xa3";
    text(&c, fn, 0.5 * (bl + br) - 0.5 * font_text_width(fn, ttl), bt - 0.8 * fs, ttl, white);
    /* levels */
    struct {
        double v;
        const char *lab;
        double dash;
    } lv[3] = {{1.0, "c\xe1\xb5\xa3", 0}, {s->cs_over_cr, "c\xe2\x82\x9b", 6}, {0.7, "0.7 c\xe1\xb5\xa3", 3}};
    for (int k = 0; k < 3; k++) {
        if (!(lv[k].v > 0) || lv[k].v > vmax)
            continue;
        double y = PY(lv[k].v);
        line(&c, bl, y, br, y, 1, lvl, lv[k].dash);
        /* c_r below its line, the others above, at the right end; 0.7 c_r below its own
         * too where it would meet c_r's */
        bool below = k == 0 || (k == 2 && PY(0.7) - PY(1.0) < 2.6 * fs);
        double ty = below ? y + 1.05 * fs : y - 0.3 * fs;
        text(&c, fn, br - font_text_width(fn, lv[k].lab) - 0.2 * fs, ty, lv[k].lab, lvl);
    }
    if (!c.img)
        return;
    /* the traces, clipped to the box */
    canvas in = {c.img, (int)floor(bl), (int)ceil(br) + 1, (int)floor(bt), (int)ceil(bb) + 1, fn, NULL};
    double lw = fmax(2, h / 360.0);
    for (int k = 0; k < s->ntraces && s->start; k++) {
        const uint8_t *rgb = s->rgb ? s->rgb + 3 * k : white;
        for (uint32_t q = s->start[k] + 1; q < s->start[k + 1]; q++) {
            double va = fmin(fmax(s->v[q - 1], -0.05), vmax + 0.05), vb = fmin(fmax(s->v[q], -0.05), vmax + 0.05);
            line(&in, PX(s->tn[q - 1]), PY(va), PX(s->tn[q]), PY(vb), lw, rgb, 0);
        }
    }
    /* the frame's time on the axis */
    if (s->t_now > 0 && s->t_now <= tmax)
        line(&c, PX(s->t_now), bb - 0.5 * fs, PX(s->t_now), bb + 0.3 * fs, 2, white, 0);
    /* the box */
    line(&c, bl, bt, br, bt, 1, axis, 0);
    line(&c, bl, bb, br, bb, 1, axis, 0);
    line(&c, bl, bt, bl, bb, 1, axis, 0);
    line(&c, br, bt, br, bb, 1, axis, 0);
#undef PX
#undef PY
}

void strip_draw(const font *fn, int fs, const render_strip *s, render_image *img, int x0, int w)
{
    canvas c = {img, x0, x0 + w, 0, img->height, fn, NULL};
    strip_run(&c, fs, s, img->height, x0, w);
}

void strip_layout(const font *fn, int fs, const render_strip *s, int h, int x0, int w, strip_labels *out)
{
    out->n = 0;
    canvas c = {NULL, x0, x0 + w, 0, h, fn, out};
    strip_run(&c, fs, s, h, x0, w);
}
