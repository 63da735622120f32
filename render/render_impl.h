/* render_impl.h: what the parts of the renderer share (render/render.c, field_layer.c,
 * layers.c): the context, a frame's view and colour limits, the quads and text every overlay
 * is made of, and the layers' entry points.  Private to those files; callers use render.h.
 * Implements docs/rendering.md, Frame data and Frame assembly. */
#ifndef RUPERT_RENDER_IMPL_H
#define RUPERT_RENDER_IMPL_H

#include <math.h>
#include <stdbool.h>
#include <stdint.h>

#include <glad/gl.h>

#include "backend.h"
#include "font.h"
#include "render.h"
#include "status.h"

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
    float *peak;                 /* render_grid.cells: the view's pixels, each its texels' peak */
    size_t cappeak;
    double prof[RENDER_PROF_PARTS]; /* ms per part, summed over frames (render_profile) */
};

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
static inline double sl(double v, double c)
{
    return copysign(log10(1 + fabs(v) / c), v);
}

typedef struct view {
    double x0, y0, x1, y1;       /* plate window, m */
    double left, top, dw, dh;    /* its rectangle, framebuffer pixels, y down */
    double mpp;                  /* metres per pixel */
    float pix[3];                /* plate x, y at framebuffer pixel (0,0) y up, mpp */
} view;

/* The pass-1 loops, the colour map and the composite are compiled for AVX-512, AVX2 and
 * baseline x86-64 and picked at load time.  The vector lanes do the scalar code's operations
 * (no FMA contraction in ISO C mode), so every clone gives the same bits.  Pass 1 pays only
 * with vectors of doubles and gathers: on x86-64 CPUs below x86-64-v3 every pixel takes
 * field_value instead.  Elsewhere (other compilers and targets, sanitizer builds) pass 1
 * runs as plain C. */
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(__SANITIZE_ADDRESS__)
#define SIMD_CLONES __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
static inline bool bulk_pays(void)
{
    return __builtin_cpu_supports("x86-64-v3");
}
#else
#define SIMD_CLONES
static inline bool bulk_pays(void)
{
    return true;
}
#endif

static inline int ifloor(double v)
{
    int i = (int)v;
    return i - (v < i);
}

static const float bg_rgb[3] = {0.12f, 0.12f, 0.12f};
static const float white[4] = {1, 1, 1, 1};
static const float backdrop[4] = {0, 0, 0, 0.55f};

enum { QUAD_SOLID, QUAD_CMAP, QUAD_GLYPH, QUAD_FLOATS = 16 };
#define BAR_TICKS 64

/* render.c: GL helpers, the colour bar's ticks, quads and text. */
GLuint render_make_tex(GLenum ifmt, GLenum fmt, GLenum type, int w, int h, const void *data);
render_status render_gl_check(render_error *e, const char *where);
void render_tick_label(char *buf, size_t n, double v, double step);
int render_bar_ticks(const limits *l, double pos[BAR_TICKS], char lab[BAR_TICKS][48]);
void render_bar_note(const limits *l, char *buf, size_t n);
void render_quad_push(render_ctx *r, float x0, float y0, float x1, float y1, float u0,
                      float v0, float u1, float v1, int mode, const float color[4], int cmap);
void render_rect_fill(render_ctx *r, double x0, double y0, double x1, double y1,
                      const float color[4]);
void render_text_push(render_ctx *r, double x, double y, const char *s, const float color[4]);
void render_text_box(render_ctx *r, double x, double y, const char *s, const float color[4]);

/* field_layer.c: the field on the CPU into the bottom layer. */
void render_reset_stale(render_ctx *r, const int *keep);
void render_fill_field(render_ctx *r, const render_frame *f, const view *v, const limits *l,
                       bool mask_on);

/* layers.c: the GL layers and overlays drawn over it. */
render_status render_draw_grid(render_ctx *r, const render_frame *f, const view *v,
                               const limits *l, bool mask_on, render_error *e);
render_status render_draw_segments(render_ctx *r, const view *v, const float *seg, size_t n,
                                   size_t stride, double width, const float color[4],
                                   render_error *e);
render_status render_draw_tracks(render_ctx *r, const render_frame *f, const view *v, double lw,
                                 render_error *e);
bool render_update_mask(render_ctx *r, const view *v, const render_segment *seg, size_t n,
                        double lw);
void render_mask_layer(render_ctx *r, const view *v);
void render_upload_mask(render_ctx *r);
render_status render_draw_bonds(render_ctx *r, const render_frame *f, const view *v,
                                double lw, render_error *e);
render_status render_draw_fronts(render_ctx *r, const render_frame *f, const view *v,
                                 double lw, render_error *e);
void render_draw_labels(render_ctx *r, const render_frame *f, const view *v);
void render_draw_scale_bar(render_ctx *r, const render_frame *f, const view *v);
void render_draw_colorbar(render_ctx *r, const limits *l, const char *label, double x,
                          double y, double w, double h);
render_status render_symlog_values(render_ctx *r, const render_frame *f, double c,
                                   render_frame *out, render_error *e);
void render_draw_axes_mm(render_ctx *r, const view *v);

#endif
