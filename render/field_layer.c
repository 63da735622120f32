/* field_layer.c: the field layer on the CPU: each pixel of the view interpolated over its
 * lattice triangle and coloured, in cloned SIMD passes (docs/rendering.md, Frame assembly). */
#include "render_impl.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* c ? a : b.  With bits, through the bit patterns: the compiler then computes both operands
 * and selects without a branch, which the vectorizer needs (a ternary on doubles becomes a
 * branch whose arms it will not merge, as floating-point operations may trap); scalar code
 * is faster with the plain ternary. */
static inline double pick(bool c, double a, double b, bool bits)
{
    if (!bits)
        return c ? a : b;
    uint64_t ua, ub, m = -(uint64_t)c;
    memcpy(&ua, &a, sizeof a);
    memcpy(&ub, &b, sizeof b);
    ua = (ua & m) | (ub & ~m);
    memcpy(&a, &ua, sizeof a);
    return a;
}

static inline float pickf(bool c, float a, float b) /* pick's bits, for floats */
{
    uint32_t ua, ub, m = -(uint32_t)c;
    memcpy(&ua, &a, sizeof a);
    memcpy(&ub, &b, sizeof b);
    ua = (ua & m) | (ub & ~m);
    memcpy(&a, &ua, sizeof a);
    return a;
}

typedef struct field_map {
    const float *val;
    int cols, rows;
    float mapx, mapy;            /* t = value * mapx + mapy */
    uint32_t lut[256];           /* the colour map, 4 bytes per entry as img stores them */
    bool bulk;                   /* pass 1 (span_values) in use */
    bool nearest;                /* render_grid.cells: the nearest node's value everywhere */
} field_map;

static inline const float *grid_row(const field_map *m, int k)
{
    return k >= 0 && k < m->rows ? m->val + (size_t)k * (size_t)m->cols : NULL;
}

/* The triangle of row pair k, k+1 that contains the point (fx, fy) of cell ii (0 <= fx,
 * fy < 1; odd: row k is shifted, row k+1 sits half a spacing left of it): node 0 in row k,
 * node 2 in row k+1, node 1 at column ii + 1 of either, and their barycentric weights.  The
 * choice follows the lattice, not a pattern the branch predictor learns, so it is made by
 * selects (pick's bits for the vectorizer). */
typedef struct tri {
    int i0, i2;                  /* columns of nodes 0 and 2 */
    int k1;                      /* row of node 1: 0 for row k, 1 for row k+1 */
    double w0, w1, w2;
} tri;

static inline tri triangle(int odd, double fx, double fy, int ii, bool bits)
{
    if (!odd) { /* row k+1 shifted right of row k */
        bool c = fx + fy <= 1;
        return (tri){c ? ii : ii + 1, ii, !c, pick(c, 1 - fx - fy, 1 - fy, bits),
                     pick(c, fx, fx + fy - 1, bits), pick(c, fy, 1 - fx, bits)};
    }
    bool c = fx >= fy;
    return (tri){ii, c ? ii + 1 : ii, !c, pick(c, 1 - fx, 1 - fy, bits),
                 pick(c, fx - fy, fx, bits), pick(c, fy, fy - fx, bits)};
}

/* The field at column coordinate xi along the row pair k, k+1 (rows rk and rk1 of the grid,
 * NULL outside it), fy the fraction between the rows: interpolated over the containing
 * triangle, or where one of its nodes has no material, the nearest node's value.  NaN: no
 * material. */
static float field_value(const field_map *m, const float *rk, const float *rk1, int odd,
                         double fy, double xi)
{
    int ii = ifloor(xi);
    tri t = triangle(odd, xi - ii, fy, ii, false);
    const float *r1 = t.k1 ? rk1 : rk;
    unsigned cols = (unsigned)m->cols;
    float v0 = rk && (unsigned)t.i0 < cols ? rk[t.i0] : NAN;
    float v1 = r1 && (unsigned)(ii + 1) < cols ? r1[ii + 1] : NAN;
    float v2 = rk1 && (unsigned)t.i2 < cols ? rk1[t.i2] : NAN;
    if (v0 == v0 && v1 == v1 && v2 == v2 && !m->nearest)
        return (float)(t.w0 * v0 + t.w1 * v1 + t.w2 * v2);
    /* the edge of the material: the nearest node's cell */
    return (t.w0 >= t.w1 && t.w0 >= t.w2) ? v0 : (t.w1 >= t.w2 ? v1 : v2);
}

/* A stretch of at most FIELD_SPAN pixels of one pixel row: pixel j at lattice coordinates
 * rr = rr0 + (j0 + j) drr (row) and xb = xb0 + (j0 + j) dxb (column before the shift). */
enum { FIELD_SPAN = 512 };
typedef struct field_span {
    double rr0, drr, xb0, dxb;
    int j0, n, par;
} field_span;

/* Pass 1's verdict on a pixel: its value is final; field_value must redo it (a node of the
 * triangle outside the grid, or the material ends there); no node in the grid, NaN. */
enum { PIX_DONE, PIX_REDO, PIX_NONE };

/* The floats at p[0] and p[1] as bits, from one 8-byte load: the vectorizer gathers them as
 * one element instead of two. */
static inline void load_pair(const float *p, uint32_t *first, uint32_t *second)
{
    uint64_t w;
    memcpy(&w, p, sizeof w);
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
    *first = (uint32_t)(w >> 32), *second = (uint32_t)w;
#else
    *first = (uint32_t)w, *second = (uint32_t)(w >> 32);
#endif
}

static inline float float_of(uint32_t u)
{
    float f;
    memcpy(&f, &u, sizeof f);
    return f;
}

/* field_value's interpolation over triangle t of cell ii of the row pair whose row k starts
 * at g[row] (row k+1 at g[row + cols]), without the tests, and the verdict: PIX_REDO where
 * some but not all of the nodes are NaN, the one case in which field_value takes the nearest
 * node instead.  Indices are int, which the vectorizer gathers with. */
static inline float cell_value(const float *g, int row, int cols, int ii, const tri *t,
                               uint8_t *verdict)
{
    uint32_t a0, a1, b0, b1; /* the cell's nodes: columns ii and ii + 1 of rows k and k+1 */
    load_pair(g + row + ii, &a0, &a1);
    load_pair(g + row + cols + ii, &b0, &b1);
    float v0 = float_of(t->i0 == ii ? a0 : a1), v1 = float_of(t->k1 ? b1 : a1);
    float v2 = float_of(t->i2 == ii ? b0 : b1);
    int nan = (v0 != v0) + (v1 != v1) + (v2 != v2);
    *verdict = (unsigned)(nan - 1) < 2 ? PIX_REDO : PIX_DONE;
    return (float)(t->w0 * v0 + t->w1 * v1 + t->w2 * v2);
}

/* Pass 1 at pixel j along one row pair (rows k and k+1 both in a grid of at least 2 x 2
 * nodes, row k at rk): the pixel through cell_value, its cell clamped into the grid, and the
 * verdict. */
static inline uint8_t pair_pixel(const field_span *s, const float *restrict rk, int cols,
                                 int odd, double fy, double shift, int j, float *restrict val)
{
    double xi = s->xb0 + (s->j0 + j) * s->dxb - shift;
    int ii = ifloor(xi);
    bool in = (unsigned)ii < (unsigned)cols - 1, edge = (unsigned)(ii + 1) <= (unsigned)cols;
    int ic = ii & -(int)in; /* in ? ii : 0, in a form the vectorizer gathers with */
    tri t = triangle(odd, xi - ii, fy, ic, true);
    uint8_t v;
    val[j] = cell_value(rk, 0, cols, ic, &t, &v);
    return in ? v : edge ? PIX_REDO : PIX_NONE;
}

/* Pass 1 along one row pair, a loop for each parity. */
SIMD_CLONES __attribute__((noinline))
static void pass_pair(field_span s, const float *restrict rk, int cols, int odd, double fy,
                      double shift, float *restrict val, uint8_t *restrict verdict)
{
    if (odd)
        for (int j = 0; j < s.n; j++)
            verdict[j] = pair_pixel(&s, rk, cols, 1, fy, shift, j, val);
    else
        for (int j = 0; j < s.n; j++)
            verdict[j] = pair_pixel(&s, rk, cols, 0, fy, shift, j, val);
}

/* Pass 1 on a rotated lattice, the row pair pixel by pixel (a grid of at least 2 x 2). */
SIMD_CLONES __attribute__((noinline))
static void pass_rotated(field_span s, const float *restrict grid, int cols, int rows,
                         float *restrict val, uint8_t *restrict verdict)
{
    for (int j = 0; j < s.n; j++) {
        double rr = s.rr0 + (s.j0 + j) * s.drr, xb = s.xb0 + (s.j0 + j) * s.dxb;
        int ki = ifloor(rr), odd = (ki + s.par) & 1;
        double fy = rr - ki, xi = xb - pick(odd, 0.5 - 0.5 * fy, 0.5 * fy, true);
        int ii = ifloor(xi);
        bool in = (unsigned)ki < (unsigned)rows - 1 && (unsigned)ii < (unsigned)cols - 1;
        bool edge = (unsigned)(ki + 1) <= (unsigned)rows && (unsigned)(ii + 1) <= (unsigned)cols;
        int ic = ii & -(int)in, kc = ki & -(int)in;
        tri te = triangle(0, xi - ii, fy, ic, true), to = triangle(1, xi - ii, fy, ic, true);
        tri t = {odd ? to.i0 : te.i0, odd ? to.i2 : te.i2, odd ? to.k1 : te.k1,
                 pick(odd, to.w0, te.w0, true), pick(odd, to.w1, te.w1, true),
                 pick(odd, to.w2, te.w2, true)};
        uint8_t v;
        val[j] = cell_value(grid, kc * cols, cols, ic, &t, &v);
        verdict[j] = in ? v : edge ? PIX_REDO : PIX_NONE;
    }
}

/* The first pixel from j on that pass 1 left to pass 2, n if none; eight verdicts at a
 * time. */
static inline int next_left(const uint8_t *verdict, int j, int n)
{
    for (uint64_t w; j < n; j++) {
        while (j + 8 <= n && (memcpy(&w, verdict + j, sizeof w), w == 0))
            j += 8;
        if (j < n && verdict[j] != PIX_DONE)
            return j;
    }
    return n;
}

/* Values of the span's pixels, as field_value gives them: pass 1 in bulk, then pass 2 redoes
 * the pixels pass 1 could not settle.  Without pass 1, on grids of fewer than 2 x 2 nodes
 * and along the first and last row pairs of an unrotated lattice, every pixel takes
 * field_value. */
static void span_values(const field_map *m, const field_span *s, float *val)
{
    uint8_t verdict[FIELD_SPAN];
    bool bulk = m->bulk && m->cols >= 2 && m->rows >= 2;
    if (s->drr == 0) { /* lattice rows along the pixel row: one row pair for the span */
        int ki = ifloor(s->rr0), odd = (ki + s->par) & 1;
        double fy = s->rr0 - ki, shift = odd ? 0.5 - 0.5 * fy : 0.5 * fy;
        const float *rk = grid_row(m, ki), *rk1 = grid_row(m, ki + 1);
        if (bulk && rk && rk1)
            pass_pair(*s, rk, m->cols, odd, fy, shift, val, verdict);
        else
            memset(verdict, PIX_REDO, (size_t)s->n);
        for (int j = next_left(verdict, 0, s->n); j < s->n; j = next_left(verdict, j + 1, s->n))
            val[j] = verdict[j] == PIX_NONE
                         ? NAN
                         : field_value(m, rk, rk1, odd, fy, s->xb0 + (s->j0 + j) * s->dxb - shift);
        return;
    }
    if (bulk)
        pass_rotated(*s, m->val, m->cols, m->rows, val, verdict);
    else
        memset(verdict, PIX_REDO, (size_t)s->n);
    for (int j = next_left(verdict, 0, s->n); j < s->n; j = next_left(verdict, j + 1, s->n)) {
        double rr = s->rr0 + (s->j0 + j) * s->drr, xb = s->xb0 + (s->j0 + j) * s->dxb;
        int ki = ifloor(rr), odd = (ki + s->par) & 1;
        double fy = rr - ki, shift = odd ? 0.5 - 0.5 * fy : 0.5 * fy;
        val[j] = verdict[j] == PIX_NONE
                     ? NAN
                     : field_value(m, grid_row(m, ki), grid_row(m, ki + 1), odd, fy, xb - shift);
    }
}

/* A value through the colour map, NaN as background. */
static inline uint32_t colour(const uint32_t *restrict lut, float mapx, float mapy, float v)
{
    uint32_t bg;
    memcpy(&bg, (const uint8_t[4]){BG_U8, BG_U8, BG_U8, 255}, sizeof bg);
    float t = v * mapx + mapy;
    t = pickf(t < 1, t, 1); /* into [0, 1]; NaN to 1, background below */
    t = pickf(t > 0, t, 0);
    uint32_t c = lut[(int)(t * 255.0f + 0.5f)];
    return v == v ? c : bg;
}

/* The span's values through the colour map into out (4 bytes a pixel); pixels under the mask
 * (NULL: none) white. */
SIMD_CLONES __attribute__((noinline))
static void span_colour(const field_map *restrict m, const float *restrict val,
                        const uint8_t *restrict mask, int n, uint8_t *restrict out)
{
    float mapx = m->mapx, mapy = m->mapy;
    if (!mask)
        for (int j = 0; j < n; j++) {
            uint32_t c = colour(m->lut, mapx, mapy, val[j]);
            memcpy(out + 4 * j, &c, sizeof c);
        }
    else
        for (int j = 0; j < n; j++) {
            uint32_t c = colour(m->lut, mapx, mapy, val[j]);
            c = mask[j] ? 0xffffffffu : c;
            memcpy(out + 4 * j, &c, sizeof c);
        }
}

/* The previous frame's field rectangles back to background, except keep (x, y, w, h), which
 * the caller is about to cover whole. */
void render_reset_stale(render_ctx *r, const int *keep)
{
    for (int k = 0; k < r->nstale; k++) {
        const int *d = r->stale[k];
        if (keep && memcmp(d, keep, 4 * sizeof *d) == 0)
            continue;
        for (int y = d[1]; y < d[1] + d[3]; y++) {
            uint8_t *p = r->img + ((size_t)y * (size_t)r->w + (size_t)d[0]) * 4;
            for (int x = 0; x < d[2]; x++, p += 4)
                p[0] = p[1] = p[2] = BG_U8, p[3] = 255;
        }
    }
    r->nstale = 0;
}

/* The field layer on the CPU, into img over the view's rectangle: each pixel centre's plate
 * point is mapped to lattice coordinates and the field interpolated barycentrically over the
 * three nodes of the containing triangle; where one of them has no material, the nearest
 * node's cell is shown.  Values go through the colour map; the broken-bond mask, when on,
 * is composited in white.  A fragment shader doing this per pixel costs llvmpipe several
 * times more (texel gathers, divergent branches on 8-wide vectors, a second pass to copy). */
void render_fill_field(render_ctx *r, const render_frame *f, const view *v, const limits *l,
                       bool mask_on)
{
    const render_grid *g = &f->grid;
    /* the pixels whose centres are inside the view, as a rasterised rectangle covers them
     * (centres on the left and bottom edges in, on the right and top edges out; the slack
     * absorbs the rounding of the view's edges) */
    const double eps = 1e-3;
    int x0 = (int)ceil(v->left - 0.5 - eps), x1 = (int)ceil(v->left + v->dw - 0.5 - eps);
    int yb = (int)ceil(r->h - v->top - v->dh - 0.5 - eps), yt = (int)ceil(r->h - v->top - 0.5 - eps);
    x0 = x0 < 0 ? 0 : x0, yb = yb < 0 ? 0 : yb;
    x1 = x1 > r->w ? r->w : x1, yt = yt > r->h ? r->h : yt;
    if (x1 <= x0 || yt <= yb)
        return;
    int rect[4] = {x0, yb, x1 - x0, yt - yb};
    render_reset_stale(r, rect); /* every pixel of rect is written below */
    if (r->ndirty < 16)
        memcpy(r->dirty[r->ndirty++], rect, sizeof rect);
    double scale = f->field.scale != 0 ? f->field.scale : 1;
    field_map m = {.val = f->field.values, .cols = g->cols, .rows = g->rows,
                   .mapx = (float)(1 / (scale * (l->hi - l->lo))),
                   .mapy = (float)(-l->lo / (l->hi - l->lo)), .bulk = bulk_pays() && !g->cells,
                   .nearest = g->cells};
    memcpy(m.lut, r->lut[l->cmap], sizeof m.lut);
    double cr = cos(g->angle), sr = sin(g->angle), mpp = v->mpp;
    double ia = 1 / g->a, ih = 1 / g->h;
    float val[FIELD_SPAN];
    /* render_grid.cells: each texel's value into the pixel its node falls in, the peak where
     * several do (largest magnitude, + over - on a tie); a pixel none falls in shows its
     * nearest texel */
    float *peak = NULL;
    size_t pw = (size_t)(x1 - x0);
    if (g->cells) {
        size_t np = pw * (size_t)(yt - yb);
        if (np > r->cappeak) {
            float *p = realloc(r->peak, np * sizeof *p);
            if (p)
                r->peak = p, r->cappeak = np;
        }
        if (np <= r->cappeak)
            peak = r->peak;
    }
    if (peak) {
        for (size_t q = 0; q < pw * (size_t)(yt - yb); q++)
            peak[q] = NAN;
        for (int k = 0; k < g->rows; k++) {
            const float *row = m.val + (size_t)k * (size_t)g->cols;
            double yc = g->y0 + g->h * k, s = 0.5 * ((k + g->row0_parity) & 1);
            for (int i = 0; i < g->cols; i++) {
                float t = row[i];
                if (t != t)
                    continue;
                double xc = g->x0 + g->a * (i + s);
                double px = cr * xc - sr * yc, py = sr * xc + cr * yc;
                double fx = (px - v->pix[0]) / mpp, fy = (py - v->pix[1]) / mpp;
                if (!(fx >= x0 && fx < x1 && fy >= yb && fy < yt))
                    continue;
                float *d = peak + (size_t)((int)fy - yb) * pw + (size_t)((int)fx - x0);
                float at = fabsf(t), ad = fabsf(*d);
                if (*d != *d || at > ad || (at == ad && !signbit(t) && signbit(*d)))
                    *d = t;
            }
        }
    }
    for (int y = yb; y < yt; y++) {
        uint8_t *out = r->img + ((size_t)y * (size_t)r->w + (size_t)x0) * 4;
        const uint8_t *mrow = r->mask + (size_t)y * (size_t)r->w + (size_t)x0;
        double py = v->pix[1] + (y + 0.5) * mpp, px = v->pix[0] + (x0 + 0.5) * mpp;
        /* lattice coordinates are affine in the pixel: rr = row, xb = column before the
         * shift */
        field_span s = {.rr0 = ((-sr * px + cr * py) - g->y0) * ih, .drr = -sr * mpp * ih,
                        .xb0 = ((cr * px + sr * py) - g->x0) * ia, .dxb = cr * mpp * ia,
                        .par = g->row0_parity & 1};
        for (s.j0 = 0; s.j0 < x1 - x0; s.j0 += FIELD_SPAN) {
            s.n = x1 - x0 - s.j0 < FIELD_SPAN ? x1 - x0 - s.j0 : FIELD_SPAN;
            span_values(&m, &s, val);
            if (peak)
                for (int j = 0; j < s.n; j++) {
                    float p = peak[(size_t)(y - yb) * pw + (size_t)(s.j0 + j)];
                    val[j] = p == p ? p : val[j];
                }
            span_colour(&m, val, mask_on ? mrow + s.j0 : NULL, s.n, out + 4 * s.j0);
        }
    }
}

