/* render.c: the renderer: GL state, frame layout, layers, overlays, readback, still panels. */
#include "render.h"
#include "colormap.h"
#include "ticks.h"
#include "status.h"

#include <glad/gl.h>

#include "backend.h"
#include "font.h"
#include "strip.h"
#include "image.h"
#include "shader.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

struct render_ctx {
    backend *be;
    int w, h;
    int fs;                      /* font size, pixels */
    GLuint fbo, rb, vao;
    GLuint p_field, p_seg, p_quad, p_mesh;
    GLuint t_field, t_frag, t_ux, t_uy, t_lut[4], t_luts, t_atlas; /* t_luts: the four rows */
    int tex_cols, tex_rows;
    GLuint vbo_seg, vbo_quad, ibo_mesh;
    int mesh_cols, mesh_rows;
    size_t mesh_count;
    font font;
    uint8_t *rgba;
    uint8_t *mask;               /* w x h coverage of the broken bonds, framebuffer rows (y up) */
    render_segment *mseg;        /* the segments in mask, for the view of mkey: bonds only
                                    break, so the next frame's list starts with them */
    size_t nmseg, capmseg;
    double mkey[8];
    bool mvalid, many;           /* mask holds mseg; any pixel of it is set */
    GLuint t_mask;
    uint8_t *img;                /* w x h RGBA: the bottom layer (background and field),
                                    framebuffer rows (y up); GL draws the rest over it */
    int dirty[16][4];            /* rectangles of img holding a field: x, y, w, h */
    int ndirty;
    int stale[16][4];            /* the previous frame's rectangles, not yet background again */
    int nstale;
    uint8_t lut[4][256 * 4];     /* the colour maps, as in t_lut */
    float *q;                    /* pending quads: QUAD_FLOATS each (rect, uv, colour,
                                    mode and colour map) */
    size_t nq, capq;
    float *segbuf;
    size_t capseg;
    float *tbuf;                 /* the tracks' segments, sorted by colour step */
    size_t captbuf;
    float *slv;                  /* a field on its symmetric-log axis */
    size_t capslv;
    double prof[RENDER_PROF_PARTS]; /* ms per part, summed over frames (render_profile) */
};


void render_profile(const render_ctx *r, double ms[RENDER_PROF_PARTS])
{
    memcpy(ms, r->prof, sizeof r->prof);
}

#define BG_U8 31 /* the background grey, 0.12, as the framebuffer stores it */

typedef struct limits {
    double lo, hi;               /* displayed units; with symlog, on the scale's axis */
    render_cmap cmap;
    double symlog;               /* > 0: lo and hi are sl(v) = sign(v) log10(1 + |v| / symlog) */
    bool robust;                 /* this frame's own range (RENDER_LIMITS_ROBUST) */
    bool show;                   /* the range is written under the colour bar */
    double vmax;                 /* the largest |v| of the range, displayed units */
} limits;

/* The symmetric-log axis of a displayed value. */
static double sl(double v, double c)
{
    return copysign(log10(1 + fabs(v) / c), v);
}

typedef struct view {
    double x0, y0, x1, y1;       /* plate window, m */
    double left, top, dw, dh;    /* its rectangle, framebuffer pixels, y down */
    double mpp;                  /* metres per pixel */
    float pix[3];                /* plate x, y at framebuffer pixel (0,0) y up, mpp */
} view;

static const char *const status_names[] = {
#define RENDER_X_(id, d) #id,
    RENDER_STATUS_LIST(RENDER_X_)
#undef RENDER_X_
};

const char *render_status_name(render_status s)
{
    return (unsigned)s < RENDER_STATUS_COUNT ? status_names[s] : "UNKNOWN";
}

render_status render_fail(render_error *e, render_status code, const char *fmt, ...)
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

render_status render_image_alloc(render_image *img, int width, int height, render_error *e)
{
    memset(img, 0, sizeof *img);
    if (width <= 0 || height <= 0 || width > 16384 || height > 16384)
        return render_fail(e, RENDER_ARG, "image size %d x %d out of range 1..16384", width, height);
    img->rgb = calloc((size_t)width * (size_t)height, 3);
    if (!img->rgb)
        return render_fail(e, RENDER_NOMEM, "image %d x %d: out of memory", width, height);
    img->width = width;
    img->height = height;
    return RENDER_OK;
}

void render_image_free(render_image *img)
{
    free(img->rgb);
    memset(img, 0, sizeof *img);
}

render_status render_backend_parse(const char *name, render_backend *out, render_error *e)
{
    if (name && strcmp(name, "osmesa") == 0)
        *out = RENDER_BACKEND_OSMESA;
    else if (name && strcmp(name, "egl") == 0)
        *out = RENDER_BACKEND_EGL;
    else
        return render_fail(e, RENDER_ARG, "GL backend '%s': expected osmesa or egl",
                    name ? name : "(null)");
    return RENDER_OK;
}

const char *render_backend_name(render_backend b)
{
    return b == RENDER_BACKEND_EGL ? "egl" : "osmesa";
}

void render_size(const render_ctx *r, int *width, int *height)
{
    *width = r->w;
    *height = r->h;
}

/* ---------------------------------------------------------------------------------------- */

static GLuint make_tex(GLenum ifmt, GLenum fmt, GLenum type, int w, int h, const void *data)
{
    GLuint t;
    glGenTextures(1, &t);
    glBindTexture(GL_TEXTURE_2D, t);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTexImage2D(GL_TEXTURE_2D, 0, (GLint)ifmt, w, h, 0, fmt, type, data);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    return t;
}

static render_status gl_check(render_error *e, const char *where)
{
    GLenum err = glGetError();
    if (err != GL_NO_ERROR)
        return render_fail(e, RENDER_GL, "%s: GL error 0x%x", where, err);
    return RENDER_OK;
}

render_status render_create(render_ctx **out, const render_options *o, render_error *e)
{
    *out = NULL;
    render_options opt = o ? *o : (render_options){0};
    if (!opt.width)
        opt.width = 1280;
    if (!opt.height)
        opt.height = 720;
    if (opt.width < 16 || opt.height < 16 || opt.width > 8192 || opt.height > 8192)
        return render_fail(e, RENDER_ARG, "render size %d x %d out of range 16..8192", opt.width,
                    opt.height);
    render_ctx *r = calloc(1, sizeof *r);
    if (!r)
        return render_fail(e, RENDER_NOMEM, "renderer: out of memory");
    r->w = opt.width;
    r->h = opt.height;
    r->fs = opt.font_px > 0 ? opt.font_px : (int)lround(r->h / 40.0);
    if (r->fs < 11)
        r->fs = 11;
    r->rgba = malloc((size_t)r->w * (size_t)r->h * 4);
    r->mask = calloc((size_t)r->w * (size_t)r->h, 1);
    r->img = malloc((size_t)r->w * (size_t)r->h * 4);
    if (!r->rgba || !r->mask || !r->img) {
        free(r->rgba);
        free(r->mask);
        free(r->img);
        free(r);
        return render_fail(e, RENDER_NOMEM, "renderer: out of memory");
    }
    for (size_t p = 0; p < (size_t)r->w * (size_t)r->h; p++)
        memcpy(r->img + 4 * p, (const uint8_t[4]){BG_U8, BG_U8, BG_U8, 255}, 4);
    render_status st = backend_create(&r->be, opt.backend, e);
    if (st != RENDER_OK) {
        free(r->rgba);
        free(r->mask);
        free(r->img);
        free(r);
        return st;
    }
    if ((st = font_create(&r->font, opt.font_path, r->fs, e)) != RENDER_OK)
        goto fail;
    const char *d = opt.shader_dir;
    if ((st = shader_program(d, "view.vert", "field.frag", &r->p_field, e)) != RENDER_OK ||
        (st = shader_program(d, "seg.vert", "seg.frag", &r->p_seg, e)) != RENDER_OK ||
        (st = shader_program(d, "quad.vert", "quad.frag", &r->p_quad, e)) != RENDER_OK ||
        (st = shader_program(d, "mesh.vert", "mesh.frag", &r->p_mesh, e)) != RENDER_OK)
        goto fail;

    glGenFramebuffers(1, &r->fbo);
    glBindFramebuffer(GL_FRAMEBUFFER, r->fbo);
    glGenRenderbuffers(1, &r->rb);
    glBindRenderbuffer(GL_RENDERBUFFER, r->rb);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, r->w, r->h);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, r->rb);
    if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
        st = render_fail(e, RENDER_GL, "renderer: %d x %d RGBA8 framebuffer incomplete", r->w, r->h);
        goto fail;
    }
    glGenVertexArrays(1, &r->vao);
    glBindVertexArray(r->vao);
    glGenBuffers(1, &r->vbo_seg);
    glGenBuffers(1, &r->vbo_quad);
    glGenBuffers(1, &r->ibo_mesh);

    float nanv = NAN, zero = 0;
    uint32_t none = RENDER_NO_FRAGMENT;
    r->t_field = make_tex(GL_R32F, GL_RED, GL_FLOAT, 1, 1, &nanv);
    r->t_frag = make_tex(GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, 1, 1, &none);
    r->t_ux = make_tex(GL_R32F, GL_RED, GL_FLOAT, 1, 1, &zero);
    r->t_uy = make_tex(GL_R32F, GL_RED, GL_FLOAT, 1, 1, &zero);
    r->tex_cols = r->tex_rows = 1;
    for (int m = 1; m < 4; m++) {
        uint8_t *lut = r->lut[m];
        for (int k = 0; k < 256; k++) {
            render_cmap_rgb((render_cmap)m, k / 255.0, lut + 4 * k);
            lut[4 * k + 3] = 255;
        }
        r->t_lut[m] = make_tex(GL_RGBA8, GL_RGBA, GL_UNSIGNED_BYTE, 256, 1, lut);
    }
    r->t_lut[0] = r->t_lut[1];
    memcpy(r->lut[0], r->lut[1], sizeof r->lut[0]);
    r->t_luts = make_tex(GL_RGBA8, GL_RGBA, GL_UNSIGNED_BYTE, 256, 4, r->lut);
    r->t_mask = make_tex(GL_R8, GL_RED, GL_UNSIGNED_BYTE, r->w, r->h, r->mask);
    r->t_atlas = make_tex(GL_R8, GL_RED, GL_UNSIGNED_BYTE, r->font.atlas_w, r->font.atlas_h,
                          r->font.atlas);
    if ((st = gl_check(e, "renderer setup")) != RENDER_OK)
        goto fail;
    *out = r;
    return RENDER_OK;
fail:
    render_destroy(r);
    return st;
}

void render_destroy(render_ctx *r)
{
    if (!r)
        return;
    if (r->be && backend_make_current(r->be, NULL) == RENDER_OK && r->vao) {
        GLuint progs[] = {r->p_field, r->p_seg, r->p_quad, r->p_mesh};
        for (int k = 0; k < 4; k++)
            if (progs[k])
                glDeleteProgram(progs[k]);
        GLuint tex[] = {r->t_field, r->t_frag, r->t_ux, r->t_uy,
                        r->t_lut[1], r->t_lut[2], r->t_lut[3], r->t_luts, r->t_atlas, r->t_mask};
        glDeleteTextures(10, tex);
        GLuint bufs[] = {r->vbo_seg, r->vbo_quad, r->ibo_mesh};
        glDeleteBuffers(3, bufs);
        glDeleteVertexArrays(1, &r->vao);
        glDeleteRenderbuffers(1, &r->rb);
        glDeleteFramebuffers(1, &r->fbo);
    }
    backend_destroy(r->be);
    font_destroy(&r->font);
    free(r->rgba);
    free(r->mask);
    free(r->mseg);
    free(r->img);
    free(r->q);
    free(r->segbuf);
    free(r->tbuf);
    free(r->slv);
    free(r);
}

/* ---------------------------------------------------------------------------------------- */
/* Layout                                                                                     */

static bool all_zero(const double v[4])
{
    return v[0] == 0 && v[1] == 0 && v[2] == 0 && v[3] == 0;
}

/* Plate-frame bounding box of the grid's nodes. */
static void grid_bounds(const render_grid *g, double b[4])
{
    double cx[2] = {g->x0, g->x0 + g->a * (g->cols - 1 + 0.5)};
    double cy[2] = {g->y0, g->y0 + g->h * (g->rows - 1)};
    double c = cos(g->angle), s = sin(g->angle);
    b[0] = b[1] = INFINITY;
    b[2] = b[3] = -INFINITY;
    for (int i = 0; i < 2; i++)
        for (int j = 0; j < 2; j++) {
            double px = c * cx[i] - s * cy[j], py = s * cx[i] + c * cy[j];
            b[0] = fmin(b[0], px);
            b[1] = fmin(b[1], py);
            b[2] = fmax(b[2], px);
            b[3] = fmax(b[3], py);
        }
}

static void tick_label(char *buf, size_t n, double v, double step);

void render_cmap_rgb(render_cmap m, double t, uint8_t rgb[3])
{
    scale_cmap_rgb(m == RENDER_CMAP_INFERNO    ? SCALE_CMAP_INFERNO
                   : m == RENDER_CMAP_COOLWARM ? SCALE_CMAP_COOLWARM
                                               : SCALE_CMAP_VIRIDIS,
                   t, rgb);
}

#define BAR_TICKS 64

/* The colour bar's ticks: values (displayed units), their positions on the bar (0 at the
 * bottom, 1 at the top) and labels.  Linear: 1-2-5 steps; symmetric log: 0 and +-c 10^k. */
static int bar_ticks(const limits *l, double pos[BAR_TICKS], char lab[BAR_TICKS][48])
{
    int n = 0;
    double span = l->hi - l->lo;
    if (l->symlog > 0) {
        double c = l->symlog;
        for (int k = 0; k < 12 && n + 3 <= BAR_TICKS; k++) {
            double v = c * pow(10, k);
            if (sl(v, c) > l->hi + 1e-9 * span)
                break;
            for (int sg = -1; sg <= 1; sg += 2) {
                if (-sl(v, c) * sg < l->lo - 1e-9 * span)
                    continue;
                pos[n] = (sg * sl(v, c) - l->lo) / span;
                tick_label(lab[n], sizeof lab[n], sg * v, v);
                n++;
            }
        }
        if (l->lo <= 0 && l->hi >= 0) {
            pos[n] = -l->lo / span;
            tick_label(lab[n], sizeof lab[n], 0, 1);
            n++;
        }
        return n;
    }
    /* The figure panels' axis ticks (scale/ticks.h), at most 9 on the bar. */
    double ticks[BAR_TICKS], step = 0;
    scale_tick_kind kind;
    int nt = scale_ticks(l->lo, l->hi, false, 9, ticks, BAR_TICKS, &step, &kind);
    for (int k = 0; k < nt && k < BAR_TICKS; k++, n++) {
        pos[n] = (ticks[k] - l->lo) / span;
        tick_label(lab[n], sizeof lab[n], ticks[k], step);
    }
    return n;
}

/* The line under the colour bar that states the range, or "" when there is none. */
static void bar_note(const limits *l, char *buf, size_t n)
{
    buf[0] = '\0';
    if (!l->show && !l->robust)
        return;
    char v[48];
    tick_label(v, sizeof v, l->vmax, l->vmax > 0 ? pow(10, floor(log10(l->vmax)) - 1) : 1);
    if (l->lo == 0 && !l->robust && !(l->symlog > 0)) /* a magnitude's range, [0, vmax] */
        snprintf(buf, n, "range 0 to %s", v);
    else
        snprintf(buf, n, "%s\xc2\xb1%s%s", l->robust ? "this frame " : "range ", v,
                 l->symlog > 0 ? ", log" : "");
}

/* Width of the colour-bar column: the bar, its ticks and their labels, the title and the
 * range line. */
static double colorbar_width(const font *fn, int fs, const limits *l, const char *label)
{
    double w = 6 * fs;
    double pos[BAR_TICKS];
    char lab[BAR_TICKS][48], note[96];
    int n = bar_ticks(l, pos, lab);
    for (int k = 0; k < n; k++)
        w = fmax(w, 2.2 * fs + font_text_width(fn, lab[k]) + 0.5 * fs);
    if (label)
        w = fmax(w, font_text_width(fn, label) + 0.5 * fs);
    bar_note(l, note, sizeof note);
    if (note[0])
        w = fmax(w, font_text_width(fn, note) + 0.8 * fs);
    return ceil(w);
}

/* Fits the frame's window into the pixel rectangle (x, y, w - reserve, h), y down, keeping
 * the aspect ratio, with a margin; the window and a column of width reserve at its right
 * (the colour bar) are centred together in the rectangle. */
static void layout_view(const render_ctx *r, const render_frame *f, double x, double y,
                        double w, double h, double reserve, view *v)
{
    w -= reserve;
    double b[4];
    if (!all_zero(f->window))
        memcpy(b, f->window, sizeof b);
    else if (!all_zero(f->plate))
        memcpy(b, f->plate, sizeof b);
    else
        grid_bounds(&f->grid, b);
    if (!(b[2] > b[0]))
        b[2] = b[0] + 1e-3;
    if (!(b[3] > b[1]))
        b[3] = b[1] + 1e-3;
    double m = 0.5 * r->fs;
    double aw = fmax(w - 2 * m, 1), ah = fmax(h - 2 * m, 1);
    v->x0 = b[0];
    v->y0 = b[1];
    v->x1 = b[2];
    v->y1 = b[3];
    v->mpp = fmax((b[2] - b[0]) / aw, (b[3] - b[1]) / ah);
    v->dw = (b[2] - b[0]) / v->mpp;
    v->dh = (b[3] - b[1]) / v->mpp;
    v->left = x + 0.5 * (w - v->dw); /* window and reserve centred together */
    v->top = y + 0.5 * (h - v->dh);
    double bottom_up = r->h - (v->top + v->dh); /* framebuffer y (up) of the window's bottom */
    v->pix[0] = (float)(v->x0 - v->left * v->mpp);
    v->pix[1] = (float)(v->y0 - bottom_up * v->mpp);
    v->pix[2] = (float)v->mpp;
}

static void scissor_view(const render_ctx *r, const view *v)
{
    int x0 = (int)floor(v->left), x1 = (int)ceil(v->left + v->dw);
    int yt = (int)floor(v->top), yb = (int)ceil(v->top + v->dh);
    glEnable(GL_SCISSOR_TEST);
    glScissor(x0, r->h - yb, x1 - x0, yb - yt);
}

/* ---------------------------------------------------------------------------------------- */
/* Limits and ticks                                                                           */

static void field_limits(const render_frame *f, limits *l)
{
    const render_field *fd = &f->field;
    double scale = fd->scale != 0 ? fd->scale : 1;
    size_t cells = (size_t)f->grid.cols * (size_t)f->grid.rows;
    l->cmap = fd->cmap;
    l->symlog = 0;
    l->robust = fd->limits == RENDER_LIMITS_ROBUST;
    l->show = fd->show_range || l->robust;
    if (fd->limits == RENDER_LIMITS_FIXED) {
        l->lo = fd->vmin;
        l->hi = fd->vmax;
    } else if (fd->limits == RENDER_LIMITS_ROBUST) {
        render_range_sample smp = {0};
        double q = 0;
        if (render_range_add(&smp, fd->values, cells, scale, NULL) == RENDER_OK)
            q = render_range_round(render_range_quantile(&smp, RENDER_RANGE_QUANTILE));
        render_range_free(&smp);
        l->lo = -q;
        l->hi = q;
        if (l->cmap == RENDER_CMAP_DEFAULT)
            l->cmap = RENDER_CMAP_COOLWARM;
    } else {
        double lo = INFINITY, hi = -INFINITY;
        for (size_t k = 0; k < cells; k++) {
            float v = fd->values[k];
            if (isfinite(v)) {
                lo = v < lo ? v : lo;
                hi = v > hi ? v : hi;
            }
        }
        if (!(lo <= hi))
            lo = hi = 0;
        l->lo = lo / scale;
        l->hi = hi / scale;
        if (scale < 0) {
            double t = l->lo;
            l->lo = l->hi;
            l->hi = t;
        }
    }
    if (l->cmap == RENDER_CMAP_DEFAULT)
        l->cmap = l->lo < 0 && l->hi > 0 ? RENDER_CMAP_COOLWARM : RENDER_CMAP_VIRIDIS;
    if (l->cmap == RENDER_CMAP_COOLWARM && fd->limits == RENDER_LIMITS_AUTO) {
        double m = fmax(fabs(l->lo), fabs(l->hi));
        l->lo = -m;
        l->hi = m;
    }
    if (!(l->hi > l->lo)) {
        double c = l->lo, d = fabs(c) > 0 ? 0.5 * fabs(c) : 1;
        l->lo = c - d;
        l->hi = c + d;
    }
    l->vmax = fmax(fabs(l->lo), fabs(l->hi));
    if (fd->symlog > 0) {
        l->symlog = fd->symlog;
        l->lo = sl(l->lo, fd->symlog);
        l->hi = sl(l->hi, fd->symlog);
    }
}

/* Tick label with a real minus sign and as many decimals as the step needs (below steps of
 * 0.001 or beyond 1e5, three significant digits with an exponent). */
static void tick_label(char *buf, size_t n, double v, double step)
{
    int dec = step >= 1 ? 0 : (int)ceil(-log10(step) - 1e-9);
    if (dec > 6)
        dec = 6;
    if (fabs(v) < 0.5 * step * 1e-6)
        v = 0;
    char tmp[32];
    if (step >= 1e-3 && fabs(v) < 1e5)
        snprintf(tmp, sizeof tmp, "%.*f", dec, fabs(v));
    else /* tiny or huge values: three significant digits and an exponent */
        snprintf(tmp, sizeof tmp, "%.3g", fabs(v));
    snprintf(buf, n, "%s%s", v < 0 ? "\xe2\x88\x92" : "", tmp);
}

/* ---------------------------------------------------------------------------------------- */
/* Quads and text                                                                             */

enum { QUAD_SOLID, QUAD_CMAP, QUAD_GLYPH, QUAD_FLOATS = 16 };

/* Queues a rectangle (pixels, y down) with texture coordinates, drawn as mode: solid colour,
 * colour map cmap along v, or glyph coverage from the atlas in colour. */
static void quad_push(render_ctx *r, float x0, float y0, float x1, float y1, float u0,
                      float v0, float u1, float v1, int mode, const float color[4], int cmap)
{
    if (r->nq == r->capq) {
        size_t cap = r->capq ? 2 * r->capq : 256;
        float *q = realloc(r->q, cap * QUAD_FLOATS * sizeof *q);
        if (!q)
            return;
        r->q = q;
        r->capq = cap;
    }
    float *p = r->q + QUAD_FLOATS * r->nq++;
    p[0] = x0, p[1] = y0, p[2] = x1, p[3] = y1, p[4] = u0, p[5] = v0, p[6] = u1, p[7] = v1;
    memcpy(p + 8, color, 4 * sizeof *p);
    p[12] = (float)mode, p[13] = (float)cmap, p[14] = p[15] = 0;
}

/* Draws the queued quads in one call, in the order queued (which blending keeps): on
 * llvmpipe every draw call costs about 0.1 ms of binning over the whole framebuffer,
 * far more than the few hundred small rectangles of a frame's text. */
static void quad_flush(render_ctx *r)
{
    if (!r->nq)
        return;
    glUseProgram(r->p_quad);
    glUniform2f(glGetUniformLocation(r->p_quad, "u_fb"), (float)r->w, (float)r->h);
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, r->t_luts);
    glUniform1i(glGetUniformLocation(r->p_quad, "u_luts"), 0);
    glActiveTexture(GL_TEXTURE1);
    glBindTexture(GL_TEXTURE_2D, r->t_atlas);
    glUniform1i(glGetUniformLocation(r->p_quad, "u_atlas"), 1);
    glBindBuffer(GL_ARRAY_BUFFER, r->vbo_quad);
    glBufferData(GL_ARRAY_BUFFER, (GLsizeiptr)(r->nq * QUAD_FLOATS * sizeof(float)), r->q,
                 GL_STREAM_DRAW);
    for (int a = 0; a < 4; a++) {
        glEnableVertexAttribArray((GLuint)a);
        glVertexAttribPointer((GLuint)a, 4, GL_FLOAT, GL_FALSE, QUAD_FLOATS * sizeof(float),
                              (void *)(4 * a * sizeof(float)));
        glVertexAttribDivisor((GLuint)a, 1);
    }
    glDrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, (GLsizei)r->nq);
    for (int a = 0; a < 4; a++) {
        glVertexAttribDivisor((GLuint)a, 0);
        glDisableVertexAttribArray((GLuint)a);
    }
    r->nq = 0;
}

static void rect_fill(render_ctx *r, double x0, double y0, double x1, double y1,
                      const float color[4])
{
    quad_push(r, (float)x0, (float)y0, (float)x1, (float)y1, 0, 0, 0, 0, QUAD_SOLID, color, 0);
}

/* Queues a UTF-8 string in colour with its baseline at y, starting at x (pixels, y down). */
static void text_push(render_ctx *r, double x, double y, const char *s, const float color[4])
{
    const font *f = &r->font;
    double pen = floor(x + 0.5);
    y = floor(y + 0.5);
    uint32_t cp;
    while ((cp = font_next_cp(&s)) != 0) {
        const font_glyph *g = font_glyph_of(f, cp);
        if (g->w > 0 && g->h > 0) {
            float x0 = (float)(pen + g->bx), y0 = (float)(y - g->by);
            quad_push(r, x0, y0, x0 + (float)g->w, y0 + (float)g->h,
                      (float)g->x / (float)f->atlas_w, (float)g->y / (float)f->atlas_h,
                      (float)(g->x + g->w) / (float)f->atlas_w,
                      (float)(g->y + g->h) / (float)f->atlas_h, QUAD_GLYPH, color, 0);
        }
        pen += g->advance;
    }
}

static const float white[4] = {1, 1, 1, 1};
static const float backdrop[4] = {0, 0, 0, 0.55f};

/* Text on a translucent backdrop; (x, y) is the top-left corner of the box. */
static void text_box(render_ctx *r, double x, double y, const char *s, const float color[4])
{
    double pad = 0.25 * r->fs, w = font_text_width(&r->font, s);
    rect_fill(r, x, y, x + w + 2 * pad, y + r->font.ascent + r->font.descent + 2 * pad,
              backdrop);
    text_push(r, x + pad, y + pad + r->font.ascent, s, color);
}

/* ---------------------------------------------------------------------------------------- */
/* Layers                                                                                     */

static const float bg_rgb[3] = {0.12f, 0.12f, 0.12f};

static inline int ifloor(double v)
{
    int i = (int)v;
    return i - (v < i);
}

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
    if (v0 == v0 && v1 == v1 && v2 == v2)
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

/* The pass-1 loops, the colour map and the composite are compiled for AVX-512, AVX2 and
 * baseline x86-64 and picked at load time.  The vector lanes do the scalar code's operations
 * (no FMA contraction in ISO C mode), so every clone gives the same bits.  Pass 1 pays only
 * with vectors of doubles and gathers: on x86-64 CPUs below x86-64-v3 every pixel takes
 * field_value instead.  Elsewhere (other compilers and targets, sanitizer builds) pass 1
 * runs as plain C. */
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(__SANITIZE_ADDRESS__)
#define SIMD_CLONES __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
static bool bulk_pays(void)
{
    return __builtin_cpu_supports("x86-64-v3");
}
#else
#define SIMD_CLONES
static bool bulk_pays(void)
{
    return true;
}
#endif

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
static void reset_stale(render_ctx *r, const int *keep)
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
static void fill_field(render_ctx *r, const render_frame *f, const view *v, const limits *l,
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
    reset_stale(r, rect); /* every pixel of rect is written below */
    if (r->ndirty < 16)
        memcpy(r->dirty[r->ndirty++], rect, sizeof rect);
    double scale = f->field.scale != 0 ? f->field.scale : 1;
    field_map m = {.val = f->field.values, .cols = g->cols, .rows = g->rows,
                   .mapx = (float)(1 / (scale * (l->hi - l->lo))),
                   .mapy = (float)(-l->lo / (l->hi - l->lo)), .bulk = bulk_pays()};
    memcpy(m.lut, r->lut[l->cmap], sizeof m.lut);
    double cr = cos(g->angle), sr = sin(g->angle), mpp = v->mpp;
    double ia = 1 / g->a, ih = 1 / g->h;
    float val[FIELD_SPAN];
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
            span_colour(&m, val, mask_on ? mrow + s.j0 : NULL, s.n, out + 4 * s.j0);
        }
    }
}

static render_status upload_grid(render_ctx *r, const render_frame *f, bool mesh,
                                 render_error *e)
{
    const render_grid *g = &f->grid;
    if (g->cols != r->tex_cols || g->rows != r->tex_rows) {
        GLuint t[4] = {r->t_field, r->t_frag, r->t_ux, r->t_uy};
        glDeleteTextures(4, t);
        r->t_field = make_tex(GL_R32F, GL_RED, GL_FLOAT, g->cols, g->rows, NULL);
        r->t_frag = make_tex(GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, g->cols, g->rows, NULL);
        r->t_ux = make_tex(GL_R32F, GL_RED, GL_FLOAT, g->cols, g->rows, NULL);
        r->t_uy = make_tex(GL_R32F, GL_RED, GL_FLOAT, g->cols, g->rows, NULL);
        r->tex_cols = g->cols;
        r->tex_rows = g->rows;
    }
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    if (f->fragment_id) {
        glBindTexture(GL_TEXTURE_2D, r->t_frag);
        glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, g->cols, g->rows, GL_RED_INTEGER,
                        GL_UNSIGNED_INT, f->fragment_id);
    } else {
        glBindTexture(GL_TEXTURE_2D, r->t_field);
        glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, g->cols, g->rows, GL_RED, GL_FLOAT,
                        f->field.values);
    }
    if (f->magnify > 0 && f->ux && f->uy) {
        glBindTexture(GL_TEXTURE_2D, r->t_ux);
        glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, g->cols, g->rows, GL_RED, GL_FLOAT, f->ux);
        glBindTexture(GL_TEXTURE_2D, r->t_uy);
        glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, g->cols, g->rows, GL_RED, GL_FLOAT, f->uy);
    }
    return gl_check(e, "grid upload");
}

/* Index buffer of the grid's triangles (two per cell of the skewed lattice). */
static render_status mesh_indices(render_ctx *r, const render_grid *g, render_error *e)
{
    int parity = g->row0_parity & 1;
    if (r->mesh_cols == g->cols && r->mesh_rows == g->rows * 2 + parity)
        return RENDER_OK;
    size_t n = (size_t)(g->cols - 1) * (size_t)(g->rows - 1) * 6;
    uint32_t *idx = malloc((n ? n : 1) * sizeof *idx);
    if (!idx)
        return render_fail(e, RENDER_NOMEM, "mesh: out of memory");
    size_t m = 0;
    for (int k = 0; k + 1 < g->rows; k++) {
        bool shifted = ((k + parity) & 1) != 0; /* row k+1 sits a/2 to the left of row k */
        for (int i = 0; i + 1 < g->cols; i++) {
            uint32_t a = (uint32_t)(k * g->cols + i), b = a + 1;
            uint32_t c = a + (uint32_t)g->cols, d = c + 1;
            uint32_t t[6];
            if (!shifted) { /* upper row shifted right: triangles (a,b,c) (b,d,c) */
                uint32_t u[6] = {a, b, c, b, d, c};
                memcpy(t, u, sizeof t);
            } else { /* (a,b,d) (a,d,c) */
                uint32_t u[6] = {a, b, d, a, d, c};
                memcpy(t, u, sizeof t);
            }
            memcpy(idx + m, t, sizeof t);
            m += 6;
        }
    }
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, r->ibo_mesh);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, (GLsizeiptr)(m * sizeof *idx), idx, GL_STATIC_DRAW);
    free(idx);
    r->mesh_cols = g->cols;
    r->mesh_rows = g->rows * 2 + parity;
    r->mesh_count = m;
    return RENDER_OK;
}

static void grid_uniforms(GLuint p, const render_grid *g)
{
    glUniform4f(glGetUniformLocation(p, "u_grid"), (float)g->x0, (float)g->y0, (float)g->a,
                (float)g->h);
    glUniform2f(glGetUniformLocation(p, "u_rot"), (float)cos(g->angle), (float)sin(g->angle));
    glUniform1i(glGetUniformLocation(p, "u_parity"), g->row0_parity & 1);
    glUniform2i(glGetUniformLocation(p, "u_size"), g->cols, g->rows);
}

static void bind_grid_textures(render_ctx *r, GLuint p, int cmap)
{
    const char *names[6] = {"u_field", "u_frag", "u_ux", "u_uy", "u_lut", "u_mask"};
    GLuint tex[6] = {r->t_field, r->t_frag, r->t_ux, r->t_uy, r->t_lut[cmap], r->t_mask};
    for (int k = 0; k < 6; k++) {
        glActiveTexture(GL_TEXTURE0 + (GLenum)k);
        glBindTexture(GL_TEXTURE_2D, tex[k]);
        glUniform1i(glGetUniformLocation(p, names[k]), k);
    }
}

static render_status draw_grid(render_ctx *r, const render_frame *f, const view *v,
                               const limits *l, bool mask_on, render_error *e)
{
    bool mesh = f->magnify > 0 && f->ux && f->uy;
    if (!f->fragment_id && !mesh) { /* the field layer, under everything GL draws */
        fill_field(r, f, v, l, mask_on);
        return RENDER_OK;
    }
    render_status st = upload_grid(r, f, mesh, e);
    if (st != RENDER_OK)
        return st;
    const render_grid *g = &f->grid;
    int mode = f->fragment_id ? 1 : 0;
    double scale = f->field.scale != 0 ? f->field.scale : 1;
    float mapx = (float)(1 / (scale * (l->hi - l->lo))), mapy = (float)(-l->lo / (l->hi - l->lo));
    GLuint p = mesh ? r->p_mesh : r->p_field;
    glUseProgram(p);
    bind_grid_textures(r, p, l->cmap);
    grid_uniforms(p, g);
    glUniform1i(glGetUniformLocation(p, "u_mode"), mode);
    glUniform3fv(glGetUniformLocation(p, "u_pix"), 1, v->pix);
    glUniform2f(glGetUniformLocation(p, "u_map"), mapx, mapy);
    glUniform2f(glGetUniformLocation(p, "u_fb"), (float)r->w, (float)r->h);
    if (mesh) {
        if ((st = mesh_indices(r, g, e)) != RENDER_OK)
            return st;
        glUniform1f(glGetUniformLocation(p, "u_magnify"), (float)f->magnify);
        glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, r->ibo_mesh);
        glDrawElements(GL_TRIANGLES, (GLsizei)r->mesh_count, GL_UNSIGNED_INT, (void *)0);
    } else {
        glUniform3fv(glGetUniformLocation(p, "u_bg"), 1, bg_rgb);
        glUniform1i(glGetUniformLocation(p, "u_mask_on"), mask_on);
        glUniform3f(glGetUniformLocation(p, "u_mask_color"), 1, 1, 1);
        glUniform4f(glGetUniformLocation(p, "u_rect"), (float)v->left, (float)v->top,
                    (float)(v->left + v->dw), (float)(v->top + v->dh));
        glDrawArrays(GL_TRIANGLE_STRIP, 0, 4);
    }
    return gl_check(e, "grid layer");
}

/* Draws n segments (stride floats apart, first four floats x0 y0 x1 y1) in one colour. */
static render_status draw_segments(render_ctx *r, const view *v, const float *seg, size_t n,
                                   size_t stride, double width, const float color[4],
                                   render_error *e)
{
    if (!n)
        return RENDER_OK;
    glUseProgram(r->p_seg);
    glUniform3fv(glGetUniformLocation(r->p_seg, "u_pix"), 1, v->pix);
    glUniform2f(glGetUniformLocation(r->p_seg, "u_fb"), (float)r->w, (float)r->h);
    glUniform1f(glGetUniformLocation(r->p_seg, "u_width"), (float)width);
    glUniform4fv(glGetUniformLocation(r->p_seg, "u_color"), 1, color);
    glBindBuffer(GL_ARRAY_BUFFER, r->vbo_seg);
    glBufferData(GL_ARRAY_BUFFER, (GLsizeiptr)(n * stride * sizeof(float)), seg,
                 GL_STREAM_DRAW);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 4, GL_FLOAT, GL_FALSE, (GLsizei)(stride * sizeof(float)),
                          (void *)0);
    glVertexAttribDivisor(0, 1);
    glDrawArraysInstanced(GL_TRIANGLE_STRIP, 0, 4, (GLsizei)n);
    glDisableVertexAttribArray(0);
    return gl_check(e, "segments");
}

static int track_level(double v, double vmax)
{
    double t = (vmax > 0 ? v / vmax : v / 1.2) * RENDER_TRACK_LEVELS;
    return t < 1 ? 0 : t >= RENDER_TRACK_LEVELS - 1 ? RENDER_TRACK_LEVELS - 1 : (int)t;
}

void render_track_rgb(double v, double vmax, uint8_t rgb[3])
{
    render_cmap_rgb(RENDER_CMAP_VIRIDIS, (track_level(v, vmax) + 0.5) / RENDER_TRACK_LEVELS, rgb);
}

/* The tips' tracks: one batch of segments per colour step, 2.5 line widths wide. */
static render_status draw_tracks(render_ctx *r, const render_frame *f, const view *v, double lw,
                                 render_error *e)
{
    size_t n = f->tracks ? f->n_tracks : 0;
    if (!n)
        return RENDER_OK;
    if (n > r->captbuf) {
        float *p = realloc(r->tbuf, 4 * n * sizeof *p);
        if (!p)
            return render_fail(e, RENDER_NOMEM, "out of memory for %zu track segments", n);
        r->tbuf = p;
        r->captbuf = n;
    }
    size_t start[RENDER_TRACK_LEVELS + 1] = {0};
    for (size_t k = 0; k < n; k++)
        if (isfinite(f->tracks[k].v))
            start[track_level(f->tracks[k].v, f->tracks_vmax) + 1]++;
    for (int l = 0; l < RENDER_TRACK_LEVELS; l++)
        start[l + 1] += start[l];
    size_t at[RENDER_TRACK_LEVELS];
    memcpy(at, start, sizeof at);
    for (size_t k = 0; k < n; k++) {
        const render_track *t = &f->tracks[k];
        if (!isfinite(t->v))
            continue;
        float *q = r->tbuf + 4 * at[track_level(t->v, f->tracks_vmax)]++;
        q[0] = t->x0, q[1] = t->y0, q[2] = t->x1, q[3] = t->y1;
    }
    for (int l = 0; l < RENDER_TRACK_LEVELS; l++) {
        if (start[l + 1] == start[l])
            continue;
        uint8_t rgb[3];
        render_cmap_rgb(RENDER_CMAP_VIRIDIS, (l + 0.5) / RENDER_TRACK_LEVELS, rgb);
        const float col[4] = {rgb[0] / 255.0f, rgb[1] / 255.0f, rgb[2] / 255.0f, 1};
        render_status st = draw_segments(r, v, r->tbuf + 4 * start[l], start[l + 1] - start[l], 4, 2.5 * lw,
                                         col, e);
        if (st != RENDER_OK)
            return st;
    }
    return RENDER_OK;
}

/* Rasterises the broken bonds into the coverage mask on the CPU: a hundred thousand short
 * segments cost about a millisecond here, against tens of milliseconds as GL primitives on
 * llvmpipe.  Each segment is sampled at pixel steps from end to end (no gaps), the pixels
 * hit get full coverage, and widths of 2 pixels or more stamp a square.  Returns whether
 * any pixel was set. */
static bool raster_mask(render_ctx *r, const view *v, const render_segment *seg, size_t n,
                        double lw)
{
    int x0 = (int)floor(v->left), x1 = (int)ceil(v->left + v->dw);
    int yb = r->h - (int)ceil(v->top + v->dh), yt = r->h - (int)floor(v->top);
    x0 = x0 < 0 ? 0 : x0, yb = yb < 0 ? 0 : yb;
    x1 = x1 > r->w ? r->w : x1, yt = yt > r->h ? r->h : yt;
    int stamp = lw >= 2 ? (int)lround(lw) : 1, lo = -(stamp - 1) / 2;
    double px = v->pix[0], py = v->pix[1], inv = 1 / v->mpp;
    bool any = false;
    for (size_t k = 0; k < n; k++) {
        double ax = (seg[k].x0 - px) * inv, ay = (seg[k].y0 - py) * inv;
        double bx = (seg[k].x1 - px) * inv, by = (seg[k].y1 - py) * inv;
        if (!(fmax(ax, bx) >= x0 && fmin(ax, bx) < x1 && fmax(ay, by) >= yb && fmin(ay, by) < yt))
            continue; /* outside the view, or NaN */
        double len = fmax(fabs(bx - ax), fabs(by - ay));
        if (stamp == 1 && len <= 1) { /* the usual broken bond: its two ends' pixels */
            int cx[2] = {ifloor(ax), ifloor(ax + (bx - ax))};
            int cy[2] = {ifloor(ay), ifloor(ay + (by - ay))};
            int ne = len > 0 ? 2 : 1;
            for (int q = 0; q < ne; q++)
                if (cx[q] >= x0 && cx[q] < x1 && cy[q] >= yb && cy[q] < yt) {
                    r->mask[(size_t)cy[q] * (size_t)r->w + (size_t)cx[q]] = 255;
                    any = true;
                }
            continue;
        }
        int steps = (int)ceil(len);
        if (steps > 4 * (r->w + r->h))
            steps = 4 * (r->w + r->h);
        for (int s = 0; s <= steps; s++) {
            double t = steps ? (double)s / steps : 0;
            int cx = ifloor(ax + t * (bx - ax)), cy = ifloor(ay + t * (by - ay));
            for (int dy = lo; dy < lo + stamp; dy++)
                for (int dx = lo; dx < lo + stamp; dx++) {
                    int qx = cx + dx, qy = cy + dy;
                    if (qx >= x0 && qx < x1 && qy >= yb && qy < yt) {
                        r->mask[(size_t)qy * (size_t)r->w + (size_t)qx] = 255;
                        any = true;
                    }
                }
        }
    }
    return any;
}

/* The mask of a frame's broken bonds.  A frame whose list starts with the segments already
 * in the mask, in the same view, adds only the rest: in a run the list only grows, and
 * checking the kept part costs a compare against rasterising it again.  Returns whether
 * any pixel is set. */
static bool update_mask(render_ctx *r, const view *v, const render_segment *seg, size_t n,
                        double lw)
{
    double key[8] = {v->left, v->top, v->dw, v->dh, v->mpp, lw, v->pix[0], v->pix[1]};
    bool keep = r->mvalid && memcmp(key, r->mkey, sizeof key) == 0 && n >= r->nmseg &&
                memcmp(seg, r->mseg, r->nmseg * sizeof *seg) == 0;
    if (!keep) {
        if (r->mvalid || r->many)
            memset(r->mask, 0, (size_t)r->w * (size_t)r->h);
        r->nmseg = 0;
        r->many = false;
    }
    r->many |= raster_mask(r, v, seg + r->nmseg, n - r->nmseg, lw);
    r->mvalid = false;
    if (n > r->capmseg) {
        render_segment *m = realloc(r->mseg, (n + n / 4) * sizeof *m);
        if (!m)
            return r->many; /* not kept: the next frame starts again */
        r->mseg = m;
        r->capmseg = n + n / 4;
    }
    memcpy(r->mseg + r->nmseg, seg + r->nmseg, (n - r->nmseg) * sizeof *seg);
    r->nmseg = n;
    memcpy(r->mkey, key, sizeof key);
    r->mvalid = true;
    return r->many;
}

/* The broken-bond mask alone, white in the bottom layer, over the view's scissor box. */
static void mask_layer(render_ctx *r, const view *v)
{
    int x0 = (int)floor(v->left), x1 = (int)ceil(v->left + v->dw);
    int yb = r->h - (int)ceil(v->top + v->dh), yt = r->h - (int)floor(v->top);
    x0 = x0 < 0 ? 0 : x0, yb = yb < 0 ? 0 : yb;
    x1 = x1 > r->w ? r->w : x1, yt = yt > r->h ? r->h : yt;
    if (x1 <= x0 || yt <= yb)
        return;
    reset_stale(r, NULL);
    if (r->ndirty < 16) {
        int *d = r->dirty[r->ndirty++];
        d[0] = x0, d[1] = yb, d[2] = x1 - x0, d[3] = yt - yb;
    }
    for (int y = yb; y < yt; y++) {
        const uint8_t *m = r->mask + (size_t)y * (size_t)r->w;
        uint8_t *out = r->img + (size_t)y * (size_t)r->w * 4;
        for (int x = x0; x < x1; x++)
            if (m[x])
                memset(out + 4 * x, 255, 4);
    }
}

static void upload_mask(render_ctx *r)
{
    glBindTexture(GL_TEXTURE_2D, r->t_mask);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, r->w, r->h, GL_RED, GL_UNSIGNED_BYTE, r->mask);
}

static render_status draw_bonds(render_ctx *r, const render_frame *f, const view *v,
                                double lw, render_error *e)
{
    static const float colors[3][4] = {{0.55f, 0.55f, 0.55f, 1}, {1, 1, 1, 1},
                                       {1, 0.15f, 0.1f, 1}};
    size_t n = f->n_bonds;
    if (!n)
        return RENDER_OK;
    if (r->capseg < n) {
        float *b = realloc(r->segbuf, n * 4 * sizeof *b);
        if (!b)
            return render_fail(e, RENDER_NOMEM, "bonds: out of memory");
        r->segbuf = b;
        r->capseg = n;
    }
    /* Bond width follows the bond's length on screen, within [lw, 6 lw]. */
    const render_bond *b0 = &f->bonds[0];
    double len = hypot(b0->x1 - b0->x0, b0->y1 - b0->y0) / v->mpp;
    double w = fmin(fmax(0.06 * len, lw), 6 * lw);
    double widths[3] = {w, 1.5 * w, 3 * w};
    for (int kind = 0; kind < 3; kind++) {
        size_t m = 0;
        for (size_t k = 0; k < n; k++)
            if (f->bonds[k].kind == kind || (kind == 0 && (f->bonds[k].kind < 0 ||
                                                           f->bonds[k].kind > 2))) {
                float *s = r->segbuf + 4 * m++;
                s[0] = f->bonds[k].x0, s[1] = f->bonds[k].y0;
                s[2] = f->bonds[k].x1, s[3] = f->bonds[k].y1;
            }
        render_status st = draw_segments(r, v, r->segbuf, m, 4, widths[kind], colors[kind], e);
        if (st != RENDER_OK)
            return st;
    }
    return RENDER_OK;
}

/* Wave fronts as closed polygons of chords at most 3 pixels long (the sagitta is below a
 * hundredth of a pixel for radii up to 100 pixels); P front light blue, S front orange. */
static render_status draw_fronts(render_ctx *r, const render_frame *f, const view *v,
                                 double lw, render_error *e)
{
    static const float colors[2][4] = {{0.35f, 0.85f, 1.0f, 1}, {1.0f, 0.65f, 0.15f, 1}};
    double radii[2] = {f->r_l, f->r_s};
    for (int c = 0; c < 2; c++) {
        double rad = radii[c];
        if (!(rad > 0) || !isfinite(rad))
            continue;
        size_t n = (size_t)ceil(2 * M_PI * rad / v->mpp / 3);
        n = n < 64 ? 64 : n > 8192 ? 8192 : n;
        if (r->capseg < n) {
            float *b = realloc(r->segbuf, n * 4 * sizeof *b);
            if (!b)
                return render_fail(e, RENDER_NOMEM, "fronts: out of memory");
            r->segbuf = b;
            r->capseg = n;
        }
        for (size_t k = 0; k < n; k++) {
            double t0 = 2 * M_PI * (double)k / (double)n, t1 = 2 * M_PI * (double)(k + 1) / (double)n;
            float *s = r->segbuf + 4 * k;
            s[0] = (float)(f->front_x + rad * cos(t0)), s[1] = (float)(f->front_y + rad * sin(t0));
            s[2] = (float)(f->front_x + rad * cos(t1)), s[3] = (float)(f->front_y + rad * sin(t1));
        }
        render_status st = draw_segments(r, v, r->segbuf, n, 4, 1.5 * lw, colors[c], e);
        if (st != RENDER_OK)
            return st;
    }
    return RENDER_OK;
}

static void draw_labels(render_ctx *r, const render_frame *f, const view *v)
{
    static const float yellow[4] = {1, 0.95f, 0.3f, 1};
    for (size_t k = 0; k < f->n_labels; k++) {
        char s[16];
        snprintf(s, sizeof s, "%d", f->labels[k].number);
        double tw = font_text_width(&r->font, s);
        double px = v->left + (f->labels[k].x - v->x0) / v->mpp;
        double py = v->top + (v->y1 - f->labels[k].y) / v->mpp;
        double pad = 0.25 * r->fs;
        double bx = px - 0.5 * tw - pad, by = py - 0.5 * (r->font.ascent + r->font.descent) - pad;
        text_box(r, bx, by, s, yellow);
    }
}

static void draw_scale_bar(render_ctx *r, const render_frame *f, const view *v)
{
    double mm = f->scale_bar_mm;
    if (mm < 0)
        return;
    if (mm == 0) { /* about a fifth of the window, rounded to 1-2-5 */
        double target = 0.2 * (v->x1 - v->x0) * 1e3, p = pow(10, floor(log10(target)));
        double m = target / p;
        mm = (m < 2 ? 1 : m < 5 ? 2 : 5) * p;
    }
    char s[48];
    if (mm >= 1)
        snprintf(s, sizeof s, "%g mm", mm);
    else
        snprintf(s, sizeof s, "%g \xce\xbcm", mm * 1e3);
    double len = mm * 1e-3 / v->mpp, pad = 0.25 * r->fs, th = fmax(2, 0.2 * r->fs);
    double tw = font_text_width(&r->font, s);
    double boxw = fmax(len, tw) + 2 * pad;
    double boxh = r->font.ascent + r->font.descent + th + 3 * pad;
    double x = v->left + 0.5 * r->fs, y = v->top + v->dh - 0.5 * r->fs - boxh;
    rect_fill(r, x, y, x + boxw, y + boxh, backdrop);
    rect_fill(r, x + pad, y + boxh - pad - th, x + pad + len, y + boxh - pad, white);
    text_push(r, x + pad + 0.5 * (len - tw) * (len > tw), y + pad + r->font.ascent, s, white);
}

/* The colour bar in the pixel rectangle (x, y, w, h), y down. */
static void draw_colorbar(render_ctx *r, const limits *l, const char *label, double x,
                          double y, double w, double h)
{
    char note[96];
    bar_note(l, note, sizeof note);
    double fs = r->fs, top = y + 2.2 * fs, bottom = y + h - 1.2 * fs - (note[0] ? 1.4 * fs : 0);
    double bx0 = x + 0.6 * fs, bx1 = bx0 + fs;
    if (note[0])
        text_push(r, bx0 - 0.1 * fs, y + h - 1.0 * fs, note, white);
    if (label) {
        double tw = font_text_width(&r->font, label);
        double tx = fmax(x, fmin(x + 0.5 * (w - tw), r->w - tw - 0.25 * fs));
        text_push(r, tx, y + 0.9 * fs + r->font.ascent * 0.5, label, white);
    }
    rect_fill(r, bx0 - 1, top - 1, bx1 + 1, bottom + 1, white);
    quad_push(r, (float)bx0, (float)top, (float)bx1, (float)bottom, 0, 1, 1, 0, QUAD_CMAP, white,
              l->cmap);
    double pos[BAR_TICKS];
    char lab[BAR_TICKS][48];
    int nt = bar_ticks(l, pos, lab);
    for (int pass = 0; pass < 2; pass++) /* the labels, then the tick marks over them */
        for (int k = 0; k < nt; k++) {
            double py = bottom - pos[k] * (bottom - top);
            if (pass == 0) {
                text_push(r, bx1 + 0.6 * fs, py + 0.5 * (r->font.ascent - r->font.descent), lab[k], white);
            } else {
                rect_fill(r, bx1, py - 0.5, bx1 + 0.4 * fs, py + 0.5, white);
            }
        }
}

/* A copy of the frame whose field is sl(v / scale) in r->slv, with scale 1. */
static render_status symlog_values(render_ctx *r, const render_frame *f, double c,
                                   render_frame *out, render_error *e)
{
    size_t n = (size_t)f->grid.cols * (size_t)f->grid.rows;
    if (n > r->capslv) {
        float *p = realloc(r->slv, n * sizeof *p);
        if (!p)
            return render_fail(e, RENDER_NOMEM, "symmetric-log field: out of memory");
        r->slv = p, r->capslv = n;
    }
    double inv = 1 / (f->field.scale != 0 ? f->field.scale : 1);
    for (size_t k = 0; k < n; k++) {
        float v = f->field.values[k];
        r->slv[k] = isfinite(v) ? (float)sl(v * inv, c) : v;
    }
    *out = *f;
    out->field.values = r->slv;
    out->field.scale = 1;
    return RENDER_OK;
}

/* Ticks and labels in mm along the view's bottom and left edges, outside it. */
static void draw_axes_mm(render_ctx *r, const view *v)
{
    double fs = r->fs, tl = 0.35 * fs;
    for (int ax = 0; ax < 2; ax++) {
        double lo = (ax ? v->y0 : v->x0) * 1e3, hi = (ax ? v->y1 : v->x1) * 1e3;
        double ticks[64], step = 0;
        scale_tick_kind kind;
        int nt = scale_ticks(lo, hi, false, 7, ticks, 64, &step, &kind);
        for (int k = 0; k < nt && k < 64; k++) {
            double t = ticks[k];
            char s[48];
            tick_label(s, sizeof s, t, step);
            double tw = font_text_width(&r->font, s);
            if (ax == 0) {
                double px = v->left + (t * 1e-3 - v->x0) / v->mpp, py = v->top + v->dh;
                rect_fill(r, px - 0.5, py, px + 0.5, py + tl, white);
                text_push(r, px - 0.5 * tw, py + tl + 0.2 * fs + r->font.ascent, s, white);
            } else {
                double py = v->top + (v->y1 - t * 1e-3) / v->mpp, px = v->left;
                rect_fill(r, px - tl, py - 0.5, px, py + 0.5, white);
                text_push(r, px - tl - 0.25 * fs - tw, py + 0.5 * (r->font.ascent - r->font.descent), s, white);
            }
        }
    }
    const char *unit = "mm";
    double uw = font_text_width(&r->font, unit);
    /* the unit (of both axes) centred under the x labels */
    text_push(r, v->left + 0.5 * (v->dw - uw), v->top + v->dh + tl + 1.4 * fs + r->font.ascent, unit, white);
}

/* Everything of one frame inside the pixel rectangle (x, y, w, h), y down.  lim_in, when
 * not NULL, overrides the frame's limits; colorbar draws the bar at the rectangle's right. */
static render_status draw_frame_rect(render_ctx *r, const render_frame *f, double x, double y,
                                     double w, double h, const limits *lim_in, bool colorbar,
                                     view *vout, render_error *e)
{
    const render_grid *g = &f->grid;
    bool has_grid = g->cols > 0 && g->rows > 0 && (f->field.values || f->fragment_id);
    if (has_grid && !(g->a > 0 && g->h > 0))
        return render_fail(e, RENDER_ARG, "frame grid: spacing a = %g and pitch h = %g must be > 0",
                    g->a, g->h);
    if (g->cols > 16384 || g->rows > 16384)
        return render_fail(e, RENDER_ARG, "frame grid %d x %d: at most 16384 per side", g->cols,
                    g->rows);
    limits l = {.lo = 0, .hi = 1, .cmap = RENDER_CMAP_VIRIDIS};
    bool has_field = has_grid && !f->fragment_id;
    if (lim_in)
        l = *lim_in;
    else if (has_field)
        field_limits(f, &l);
    double cbw = colorbar && has_field ? colorbar_width(&r->font, r->fs, &l, f->field.label) : 0;
    view v;
    layout_view(r, f, x, y, w, h, cbw, &v);
    if (vout)
        *vout = v;
    double lw = fmax(1.0, r->h / 720.0);
    render_status st = RENDER_OK;

    glEnable(GL_BLEND);
    /* premultiplied colour and coverage over a transparent framebuffer, composited over
     * the bottom layer (img) at readback */
    glBlendFuncSeparate(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA, GL_ONE, GL_ONE_MINUS_SRC_ALPHA);
    scissor_view(r, &v);
    double t0 = render_now_ms();
    bool mask = f->n_broken && f->broken && update_mask(r, &v, f->broken, f->n_broken, lw);
    bool mesh = f->magnify > 0 && f->ux && f->uy;
    if (mask && has_grid && (f->fragment_id || mesh)) /* GL composites it there */
        upload_mask(r);
    render_frame fsl; /* with a symmetric-log scale, the field on the scale's axis */
    if (has_field && l.symlog > 0) {
        if ((st = symlog_values(r, f, l.symlog, &fsl, e)) != RENDER_OK)
            return st;
        f = &fsl;
    }
    if (has_grid && (st = draw_grid(r, f, &v, &l, mask && !mesh, e)) != RENDER_OK)
        return st;
    if (mask && !has_grid) /* the mask on its own, into the bottom layer */
        mask_layer(r, &v);
    if (mask && has_grid && mesh) { /* over the displaced mesh, blended */
        glUseProgram(r->p_field);
        glActiveTexture(GL_TEXTURE5);
        glBindTexture(GL_TEXTURE_2D, r->t_mask);
        glUniform1i(glGetUniformLocation(r->p_field, "u_mask"), 5);
        glUniform1i(glGetUniformLocation(r->p_field, "u_mode"), 2);
        glUniform3f(glGetUniformLocation(r->p_field, "u_mask_color"), 1, 1, 1);
        glUniform2f(glGetUniformLocation(r->p_field, "u_fb"), (float)r->w, (float)r->h);
        glUniform4f(glGetUniformLocation(r->p_field, "u_rect"), (float)v.left, (float)v.top,
                    (float)(v.left + v.dw), (float)(v.top + v.dh));
        glDrawArrays(GL_TRIANGLE_STRIP, 0, 4);
    }
    r->prof[RENDER_PROF_FILL] += render_now_ms() - t0;
    if ((st = draw_bonds(r, f, &v, lw, e)) != RENDER_OK)
        return st;
    if ((st = draw_tracks(r, f, &v, lw, e)) != RENDER_OK)
        return st;
    static const float red[4] = {1, 0.15f, 0.1f, 1};
    if (f->n_breaking && (st = draw_segments(r, &v, &f->breaking[0].x0, f->n_breaking, 4, 3 * lw,
                                             red, e)) != RENDER_OK)
        return st;
    if (f->fronts && (st = draw_fronts(r, f, &v, lw, e)) != RENDER_OK)
        return st;
    glDisable(GL_SCISSOR_TEST);
    draw_labels(r, f, &v);
    char s[96];
    const char *tl = f->title;
    if (!tl && f->show_time) {
        snprintf(s, sizeof s, "2 t c\xe1\xb5\xa3 / L = %.2f", f->t_norm);
        tl = s;
    }
    if (tl)
        text_box(r, v.left + 0.5 * r->fs, v.top + 0.5 * r->fs, tl, white);
    draw_scale_bar(r, f, &v);
    if (cbw > 0)
        draw_colorbar(r, &l, f->field.label, v.left + v.dw + 0.5 * r->fs, y, cbw, h); /* past the margin */
    quad_flush(r); /* before whatever is drawn next, a panel beside this one */
    return gl_check(e, "overlays");
}

static render_status begin(render_ctx *r, render_error *e)
{
    render_status st = backend_make_current(r->be, e);
    if (st != RENDER_OK)
        return st;
    glBindFramebuffer(GL_FRAMEBUFFER, r->fbo);
    glBindVertexArray(r->vao);
    glViewport(0, 0, r->w, r->h);
    glDisable(GL_SCISSOR_TEST);
    glDisable(GL_DEPTH_TEST);
    glClearColor(0, 0, 0, 0);
    glClear(GL_COLOR_BUFFER_BIT);
    /* the last frame's field goes back to background lazily: a field filling the same
     * rectangle again overwrites it anyway (reset_stale) */
    for (int k = 0; k < r->ndirty && r->nstale < 16; k++)
        memcpy(r->stale[r->nstale++], r->dirty[k], sizeof r->dirty[k]);
    r->ndirty = 0;
    return RENDER_OK;
}

/* One pixel of the composite: out = C + (1 - A) F for premultiplied colour C and coverage A
 * (s, RGBA) over the bottom layer F (b, RGBA), into d (RGB); where A = 0, F as it is. */
static inline void composite_pixel(const uint8_t *restrict s, const uint8_t *restrict b,
                                   uint8_t *restrict d)
{
    unsigned a = s[3], ia = 255 - a;
    for (int c = 0; c < 3; c++) {
        unsigned v = s[c] + (ia * b[c] + 127) / 255;
        v = v > 255 ? 255 : v;
        d[c] = (uint8_t)(a == 0 ? b[c] : v);
    }
}

/* A row of w pixels of the composite, sixteen at a time: the overlays cover few pixels, so a
 * run with no coverage at all is the bottom layer's colours alone. */
SIMD_CLONES __attribute__((noinline))
static void composite_row(const uint8_t *restrict s, const uint8_t *restrict b,
                          uint8_t *restrict d, int w)
{
    int x = 0;
    for (; x + 16 <= w; x += 16) {
        unsigned cover = 0;
        for (int k = 0; k < 16; k++)
            cover |= s[4 * (x + k) + 3];
        if (cover == 0)
            for (int k = 0; k < 16; k++)
                for (int c = 0; c < 3; c++)
                    d[3 * (x + k) + c] = b[4 * (x + k) + c];
        else
            for (int k = 0; k < 16; k++)
                composite_pixel(s + 4 * (x + k), b + 4 * (x + k), d + 3 * (x + k));
    }
    for (; x < w; x++)
        composite_pixel(s + 4 * x, b + 4 * x, d + 3 * x);
}

/* Reads the framebuffer and composites it over the bottom layer into img, top row first. */
static render_status finish(render_ctx *r, render_image *img, render_error *e)
{
    quad_flush(r);
    reset_stale(r, NULL);
    double t0 = render_now_ms();
    glFinish(); /* the overlays' rasterisation, so that the readback is timed alone */
    double t1 = render_now_ms();
    backend_read_pixels(r->be, r->w, r->h, r->rgba);
    render_status st = gl_check(e, "readback");
    double t2 = render_now_ms();
    r->prof[RENDER_PROF_GL] += t1 - t0;
    r->prof[RENDER_PROF_READBACK] += t2 - t1;
    if (st != RENDER_OK)
        return st;
    for (int y = 0; y < r->h; y++) {
        size_t src = (size_t)(r->h - 1 - y) * (size_t)r->w * 4;
        composite_row(r->rgba + src, r->img + src, img->rgb + (size_t)y * (size_t)r->w * 3, r->w);
    }
    r->prof[RENDER_PROF_COMPOSITE] += render_now_ms() - t2;
    return RENDER_OK;
}

render_status render_draw(render_ctx *r, const render_frame *f, render_image *img,
                          render_error *e)
{
    if (!r || !f || !img || !img->rgb)
        return render_fail(e, RENDER_ARG, "render_draw: NULL renderer, frame or image");
    if (img->width != r->w || img->height != r->h)
        return render_fail(e, RENDER_ARG, "render_draw: image %d x %d, renderer %d x %d", img->width,
                    img->height, r->w, r->h);
    double t0 = render_now_ms(), fill0 = r->prof[RENDER_PROF_FILL];
    render_status st = begin(r, e);
    int sw = f->strip.on ? strip_width(r->w, r->h) : 0; /* render/strip.c */
    if (st == RENDER_OK)
        st = draw_frame_rect(r, f, 0, 0, r->w - sw, r->h, NULL, !f->no_colorbar, NULL, e);
    r->prof[RENDER_PROF_GL] += render_now_ms() - t0 - (r->prof[RENDER_PROF_FILL] - fill0);
    if (st == RENDER_OK)
        st = finish(r, img, e);
    if (st == RENDER_OK && sw)
        strip_draw(&r->font, r->fs, &f->strip, img, r->w - sw, sw);
    return st;
}

/* ---------------------------------------------------------------------------------------- */
/* Still panels                                                                               */

render_status render_panels(const render_panels_options *o, const render_frame *frames, int n,
                            render_image *out, render_error *e)
{
    if (out)
        memset(out, 0, sizeof *out);
    if (!o || !frames || n < 1)
        return render_fail(e, RENDER_ARG, "render_panels: no frames");
    int pw = o->panel_width ? o->panel_width : 640, ph = o->panel_height ? o->panel_height : 640;
    /* Shared limits: the union over the panels, or the first frame's fixed ones. */
    const render_frame *f0 = &frames[0];
    bool has_field = f0->field.values && !f0->fragment_id;
    limits l = {.lo = 0, .hi = 1, .cmap = RENDER_CMAP_VIRIDIS};
    if (has_field) {
        field_limits(f0, &l);
        for (int k = 1; k < n && f0->field.limits != RENDER_LIMITS_FIXED; k++) {
            if (!frames[k].field.values)
                continue;
            limits lk;
            render_frame fk = frames[k];
            fk.field.cmap = f0->field.cmap;
            field_limits(&fk, &lk);
            l.lo = fmin(l.lo, lk.lo);
            l.hi = fmax(l.hi, lk.hi);
            l.vmax = fmax(l.vmax, lk.vmax);
        }
    }
    /* text of a still panel: large enough to read once the strip is scaled to a page (fig5's
     * four panels of 600 px: 21 px) */
    int fs = (int)lround(ph / (o->axes_mm ? 28.0 : 40.0));
    fs = fs < 11 ? 11 : fs;
    int cbw = 0;
    if (has_field) { /* wide enough for the title and the tick labels */
        font fn;
        render_status fst = font_create(&fn, o->font_path, fs, e);
        if (fst != RENDER_OK)
            return fst;
        cbw = (int)colorbar_width(&fn, fs, &l, f0->field.label);
        font_destroy(&fn);
    }
    render_options ro = {.width = n * pw + cbw, .height = ph, .backend = o->backend,
                         .font_path = o->font_path, .shader_dir = o->shader_dir, .font_px = fs};
    render_ctx *r;
    render_status st = render_create(&r, &ro, e);
    if (st != RENDER_OK)
        return st;
    render_image img = {0};
    if ((st = render_image_alloc(&img, ro.width, ro.height, e)) != RENDER_OK)
        goto done;
    if ((st = begin(r, e)) != RENDER_OK)
        goto done;
    /* with mm axes, each panel's view leaves room for the tick labels at its left and bottom */
    double ml = o->axes_mm ? 3.4 * fs : 0, mb = o->axes_mm ? 3.2 * fs : 0;
    for (int k = 0; k < n && st == RENDER_OK; k++) {
        view v;
        st = draw_frame_rect(r, &frames[k], k * pw + ml, 0, pw - ml, ph - mb, has_field ? &l : NULL, false,
                             &v, e);
        if (st == RENDER_OK && o->axes_mm)
            draw_axes_mm(r, &v);
    }
    if (st == RENDER_OK && has_field) {
        draw_colorbar(r, &l, f0->field.label, n * pw, 0, cbw, ph);
        st = gl_check(e, "colour bar");
    }
    if (st == RENDER_OK)
        st = finish(r, &img, e);
    if (st == RENDER_OK && o->png_path)
        st = image_write_png(o->png_path, &img, 1, e);
done:
    render_destroy(r);
    if (st == RENDER_OK && out)
        *out = img;
    else
        render_image_free(&img);
    return st;
}
