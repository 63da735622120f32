/* render.c: the renderer: GL state, frame layout and assembly, readback, still panels; the
 * field layer is in field_layer.c, the others in layers.c. */
#include "render_impl.h"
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

void render_profile(const render_ctx *r, double ms[RENDER_PROF_PARTS])
{
    memcpy(ms, r->prof, sizeof r->prof);
}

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

GLuint render_make_tex(GLenum ifmt, GLenum fmt, GLenum type, int w, int h, const void *data)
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

render_status render_gl_check(render_error *e, const char *where)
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
    r->t_field = render_make_tex(GL_R32F, GL_RED, GL_FLOAT, 1, 1, &nanv);
    r->t_frag = render_make_tex(GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, 1, 1, &none);
    r->t_ux = render_make_tex(GL_R32F, GL_RED, GL_FLOAT, 1, 1, &zero);
    r->t_uy = render_make_tex(GL_R32F, GL_RED, GL_FLOAT, 1, 1, &zero);
    r->tex_cols = r->tex_rows = 1;
    for (int m = 1; m < 4; m++) {
        uint8_t *lut = r->lut[m];
        for (int k = 0; k < 256; k++) {
            render_cmap_rgb((render_cmap)m, k / 255.0, lut + 4 * k);
            lut[4 * k + 3] = 255;
        }
        r->t_lut[m] = render_make_tex(GL_RGBA8, GL_RGBA, GL_UNSIGNED_BYTE, 256, 1, lut);
    }
    r->t_lut[0] = r->t_lut[1];
    memcpy(r->lut[0], r->lut[1], sizeof r->lut[0]);
    r->t_luts = render_make_tex(GL_RGBA8, GL_RGBA, GL_UNSIGNED_BYTE, 256, 4, r->lut);
    r->t_mask = render_make_tex(GL_R8, GL_RED, GL_UNSIGNED_BYTE, r->w, r->h, r->mask);
    r->t_atlas = render_make_tex(GL_R8, GL_RED, GL_UNSIGNED_BYTE, r->font.atlas_w, r->font.atlas_h,
                          r->font.atlas);
    if ((st = render_gl_check(e, "renderer setup")) != RENDER_OK)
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
    free(r->peak);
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

void render_cmap_rgb(render_cmap m, double t, uint8_t rgb[3])
{
    scale_cmap_rgb(m == RENDER_CMAP_INFERNO    ? SCALE_CMAP_INFERNO
                   : m == RENDER_CMAP_COOLWARM ? SCALE_CMAP_COOLWARM
                                               : SCALE_CMAP_VIRIDIS,
                   t, rgb);
}

/* The colour bar's ticks: values (displayed units), their positions on the bar (0 at the
 * bottom, 1 at the top) and labels.  Linear: 1-2-5 steps; symmetric log: 0 and +-c 10^k. */
int render_bar_ticks(const limits *l, double pos[BAR_TICKS], char lab[BAR_TICKS][48])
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
                render_tick_label(lab[n], sizeof lab[n], sg * v, v);
                n++;
            }
        }
        if (l->lo <= 0 && l->hi >= 0) {
            pos[n] = -l->lo / span;
            render_tick_label(lab[n], sizeof lab[n], 0, 1);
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
        render_tick_label(lab[n], sizeof lab[n], ticks[k], step);
    }
    return n;
}

/* The line under the colour bar that states the range, or "" when there is none. */
void render_bar_note(const limits *l, char *buf, size_t n)
{
    buf[0] = '\0';
    if (!l->show && !l->robust)
        return;
    char v[48];
    render_tick_label(v, sizeof v, l->vmax, l->vmax > 0 ? pow(10, floor(log10(l->vmax)) - 1) : 1);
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
    int n = render_bar_ticks(l, pos, lab);
    for (int k = 0; k < n; k++)
        w = fmax(w, 2.2 * fs + font_text_width(fn, lab[k]) + 0.5 * fs);
    if (label)
        w = fmax(w, font_text_width(fn, label) + 0.5 * fs);
    render_bar_note(l, note, sizeof note);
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

double render_view_mpp(int width, int height, bool strip, bool colorbar, double w_m, double h_m)
{
    int w = width > 0 ? width : 1280, h = height > 0 ? height : 720;
    int fs = (int)lround(h / 40.0); /* render_create's font size */
    fs = fs < 11 ? 11 : fs;
    double m = 0.5 * fs, bar = colorbar ? 6.0 * fs : 0; /* colorbar_width's least */
    double aw = fmax(w - (strip ? strip_width(w, h) : 0) - bar - 2 * m, 1), ah = fmax(h - 2 * m, 1);
    return fmax(w_m / aw, h_m / ah); /* layout_view's */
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
void render_tick_label(char *buf, size_t n, double v, double step)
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

/* Queues a rectangle (pixels, y down) with texture coordinates, drawn as mode: solid colour,
 * colour map cmap along v, or glyph coverage from the atlas in colour. */
void render_quad_push(render_ctx *r, float x0, float y0, float x1, float y1, float u0,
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

void render_rect_fill(render_ctx *r, double x0, double y0, double x1, double y1,
                      const float color[4])
{
    render_quad_push(r, (float)x0, (float)y0, (float)x1, (float)y1, 0, 0, 0, 0, QUAD_SOLID, color, 0);
}

/* Queues a UTF-8 string in colour with its baseline at y, starting at x (pixels, y down). */
void render_text_push(render_ctx *r, double x, double y, const char *s, const float color[4])
{
    const font *f = &r->font;
    double pen = floor(x + 0.5);
    y = floor(y + 0.5);
    uint32_t cp;
    while ((cp = font_next_cp(&s)) != 0) {
        const font_glyph *g = font_glyph_of(f, cp);
        if (g->w > 0 && g->h > 0) {
            float x0 = (float)(pen + g->bx), y0 = (float)(y - g->by);
            render_quad_push(r, x0, y0, x0 + (float)g->w, y0 + (float)g->h,
                      (float)g->x / (float)f->atlas_w, (float)g->y / (float)f->atlas_h,
                      (float)(g->x + g->w) / (float)f->atlas_w,
                      (float)(g->y + g->h) / (float)f->atlas_h, QUAD_GLYPH, color, 0);
        }
        pen += g->advance;
    }
}

/* Text on a translucent backdrop; (x, y) is the top-left corner of the box. */
void render_text_box(render_ctx *r, double x, double y, const char *s, const float color[4])
{
    double pad = 0.25 * r->fs, w = font_text_width(&r->font, s);
    render_rect_fill(r, x, y, x + w + 2 * pad, y + r->font.ascent + r->font.descent + 2 * pad,
              backdrop);
    render_text_push(r, x + pad, y + pad + r->font.ascent, s, color);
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
    bool mask = f->n_broken && f->broken && render_update_mask(r, &v, f->broken, f->n_broken, lw);
    bool mesh = f->magnify > 0 && f->ux && f->uy;
    if (mask && has_grid && (f->fragment_id || mesh)) /* GL composites it there */
        render_upload_mask(r);
    render_frame fsl; /* with a symmetric-log scale, the field on the scale's axis */
    if (has_field && l.symlog > 0) {
        if ((st = render_symlog_values(r, f, l.symlog, &fsl, e)) != RENDER_OK)
            return st;
        f = &fsl;
    }
    if (has_grid && (st = render_draw_grid(r, f, &v, &l, mask && !mesh, e)) != RENDER_OK)
        return st;
    if (mask && !has_grid) /* the mask on its own, into the bottom layer */
        render_mask_layer(r, &v);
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
    if ((st = render_draw_bonds(r, f, &v, lw, e)) != RENDER_OK)
        return st;
    if ((st = render_draw_tracks(r, f, &v, lw, e)) != RENDER_OK)
        return st;
    static const float red[4] = {1, 0.15f, 0.1f, 1};
    if (f->n_breaking && (st = render_draw_segments(r, &v, &f->breaking[0].x0, f->n_breaking, 4, 3 * lw,
                                             red, e)) != RENDER_OK)
        return st;
    if (f->fronts && (st = render_draw_fronts(r, f, &v, lw, e)) != RENDER_OK)
        return st;
    glDisable(GL_SCISSOR_TEST);
    render_draw_labels(r, f, &v);
    char s[96];
    const char *tl = f->title;
    if (!tl && f->show_time) {
        snprintf(s, sizeof s, "2 t c\xe1\xb5\xa3 / L = %.2f", f->t_norm);
        tl = s;
    }
    if (tl)
        render_text_box(r, v.left + 0.5 * r->fs, v.top + 0.5 * r->fs, tl, white);
    render_draw_scale_bar(r, f, &v);
    if (cbw > 0)
        render_draw_colorbar(r, &l, f->field.label, v.left + v.dw + 0.5 * r->fs, y, cbw, h); /* past the margin */
    quad_flush(r); /* before whatever is drawn next, a panel beside this one */
    return render_gl_check(e, "overlays");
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
    render_reset_stale(r, NULL);
    double t0 = render_now_ms();
    glFinish(); /* the overlays' rasterisation, so that the readback is timed alone */
    double t1 = render_now_ms();
    backend_read_pixels(r->be, r->w, r->h, r->rgba);
    render_status st = render_gl_check(e, "readback");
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
            render_draw_axes_mm(r, &v);
    }
    if (st == RENDER_OK && has_field) {
        render_draw_colorbar(r, &l, f0->field.label, n * pw, 0, cbw, ph);
        st = render_gl_check(e, "colour bar");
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

