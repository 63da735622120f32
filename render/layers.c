/* layers.c: the layers GL draws over the field: the grid on the GPU, broken bonds and their
 * mask, crack-tip tracks, the bond-level view, wave fronts, labels, the scale bar, the colour
 * bar and mm axes (docs/rendering.md, Frame data). */
#include "render_impl.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "colormap.h"
#include "strip.h"
#include "ticks.h"

static render_status upload_grid(render_ctx *r, const render_frame *f, bool mesh,
                                 render_error *e)
{
    const render_grid *g = &f->grid;
    if (g->cols != r->tex_cols || g->rows != r->tex_rows) {
        GLuint t[4] = {r->t_field, r->t_frag, r->t_ux, r->t_uy};
        glDeleteTextures(4, t);
        r->t_field = render_make_tex(GL_R32F, GL_RED, GL_FLOAT, g->cols, g->rows, NULL);
        r->t_frag = render_make_tex(GL_R32UI, GL_RED_INTEGER, GL_UNSIGNED_INT, g->cols, g->rows, NULL);
        r->t_ux = render_make_tex(GL_R32F, GL_RED, GL_FLOAT, g->cols, g->rows, NULL);
        r->t_uy = render_make_tex(GL_R32F, GL_RED, GL_FLOAT, g->cols, g->rows, NULL);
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
    return render_gl_check(e, "grid upload");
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

render_status render_draw_grid(render_ctx *r, const render_frame *f, const view *v,
                               const limits *l, bool mask_on, render_error *e)
{
    bool mesh = f->magnify > 0 && f->ux && f->uy;
    if (!f->fragment_id && !mesh) { /* the field layer, under everything GL draws */
        render_fill_field(r, f, v, l, mask_on);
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
    return render_gl_check(e, "grid layer");
}

/* Draws n segments (stride floats apart, first four floats x0 y0 x1 y1) in one colour. */
render_status render_draw_segments(render_ctx *r, const view *v, const float *seg, size_t n,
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
    return render_gl_check(e, "segments");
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
render_status render_draw_tracks(render_ctx *r, const render_frame *f, const view *v, double lw,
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
        render_status st = render_draw_segments(r, v, r->tbuf + 4 * start[l], start[l + 1] - start[l], 4, 2.5 * lw,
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
bool render_update_mask(render_ctx *r, const view *v, const render_segment *seg, size_t n,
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
void render_mask_layer(render_ctx *r, const view *v)
{
    int x0 = (int)floor(v->left), x1 = (int)ceil(v->left + v->dw);
    int yb = r->h - (int)ceil(v->top + v->dh), yt = r->h - (int)floor(v->top);
    x0 = x0 < 0 ? 0 : x0, yb = yb < 0 ? 0 : yb;
    x1 = x1 > r->w ? r->w : x1, yt = yt > r->h ? r->h : yt;
    if (x1 <= x0 || yt <= yb)
        return;
    render_reset_stale(r, NULL);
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

void render_upload_mask(render_ctx *r)
{
    glBindTexture(GL_TEXTURE_2D, r->t_mask);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, r->w, r->h, GL_RED, GL_UNSIGNED_BYTE, r->mask);
}

render_status render_draw_bonds(render_ctx *r, const render_frame *f, const view *v,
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
        render_status st = render_draw_segments(r, v, r->segbuf, m, 4, widths[kind], colors[kind], e);
        if (st != RENDER_OK)
            return st;
    }
    return RENDER_OK;
}

/* Wave fronts as closed polygons of chords at most 3 pixels long (the sagitta is below a
 * hundredth of a pixel for radii up to 100 pixels); P front light blue, S front orange. */
render_status render_draw_fronts(render_ctx *r, const render_frame *f, const view *v,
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
        render_status st = render_draw_segments(r, v, r->segbuf, n, 4, 1.5 * lw, colors[c], e);
        if (st != RENDER_OK)
            return st;
    }
    return RENDER_OK;
}

void render_draw_labels(render_ctx *r, const render_frame *f, const view *v)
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
        render_text_box(r, bx, by, s, yellow);
    }
}

void render_draw_scale_bar(render_ctx *r, const render_frame *f, const view *v)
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
    render_rect_fill(r, x, y, x + boxw, y + boxh, backdrop);
    render_rect_fill(r, x + pad, y + boxh - pad - th, x + pad + len, y + boxh - pad, white);
    render_text_push(r, x + pad + 0.5 * (len - tw) * (len > tw), y + pad + r->font.ascent, s, white);
}

/* The colour bar in the pixel rectangle (x, y, w, h), y down. */
void render_draw_colorbar(render_ctx *r, const limits *l, const char *label, double x,
                          double y, double w, double h)
{
    char note[96];
    render_bar_note(l, note, sizeof note);
    double fs = r->fs, top = y + 2.2 * fs, bottom = y + h - 1.2 * fs - (note[0] ? 1.4 * fs : 0);
    double bx0 = x + 0.6 * fs, bx1 = bx0 + fs;
    if (note[0])
        render_text_push(r, bx0 - 0.1 * fs, y + h - 1.0 * fs, note, white);
    if (label) {
        double tw = font_text_width(&r->font, label);
        double tx = fmax(x, fmin(x + 0.5 * (w - tw), r->w - tw - 0.25 * fs));
        render_text_push(r, tx, y + 0.9 * fs + r->font.ascent * 0.5, label, white);
    }
    render_rect_fill(r, bx0 - 1, top - 1, bx1 + 1, bottom + 1, white);
    render_quad_push(r, (float)bx0, (float)top, (float)bx1, (float)bottom, 0, 1, 1, 0, QUAD_CMAP, white,
              l->cmap);
    double pos[BAR_TICKS];
    char lab[BAR_TICKS][48];
    int nt = render_bar_ticks(l, pos, lab);
    for (int pass = 0; pass < 2; pass++) /* the labels, then the tick marks over them */
        for (int k = 0; k < nt; k++) {
            double py = bottom - pos[k] * (bottom - top);
            if (pass == 0) {
                render_text_push(r, bx1 + 0.6 * fs, py + 0.5 * (r->font.ascent - r->font.descent), lab[k], white);
            } else {
                render_rect_fill(r, bx1, py - 0.5, bx1 + 0.4 * fs, py + 0.5, white);
            }
        }
}

/* A copy of the frame whose field is sl(v / scale) in r->slv, with scale 1. */
render_status render_symlog_values(render_ctx *r, const render_frame *f, double c,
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
void render_draw_axes_mm(render_ctx *r, const view *v)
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
            render_tick_label(s, sizeof s, t, step);
            double tw = font_text_width(&r->font, s);
            if (ax == 0) {
                double px = v->left + (t * 1e-3 - v->x0) / v->mpp, py = v->top + v->dh;
                render_rect_fill(r, px - 0.5, py, px + 0.5, py + tl, white);
                render_text_push(r, px - 0.5 * tw, py + tl + 0.2 * fs + r->font.ascent, s, white);
            } else {
                double py = v->top + (v->y1 - t * 1e-3) / v->mpp, px = v->left;
                render_rect_fill(r, px - tl, py - 0.5, px, py + 0.5, white);
                render_text_push(r, px - tl - 0.25 * fs - tw, py + 0.5 * (r->font.ascent - r->font.descent), s, white);
            }
        }
    }
    const char *unit = "mm";
    double uw = font_text_width(&r->font, unit);
    /* the unit (of both axes) centred under the x labels */
    render_text_push(r, v->left + 0.5 * (v->dw - uw), v->top + v->dh + tl + 1.4 * fs + r->font.ascent, unit, white);
}

