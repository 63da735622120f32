/* render_scene.h: small synthetic frames shared by the renderer tests. */
#ifndef RUPERT_RENDER_SCENE_H
#define RUPERT_RENDER_SCENE_H

#include "render.h"

#include <dlfcn.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>

/* Keeps Mesa's DRI driver mapped after eglTerminate, so that LeakSanitizer can name the
 * module of Mesa's own exit-time allocations and tests/lsan.supp can match them. */
static inline void scene_pin_mesa_driver(void)
{
    (void)dlopen("/usr/lib/x86_64-linux-gnu/dri/swrast_dri.so", RTLD_NOW | RTLD_GLOBAL);
}

/* A 40 mm plate on a 41 x 48 lattice (a = 1 mm) with a hole of radius 4 mm, a signed field,
 * fragment ids by quadrant, displacements, broken bonds along two cracks, fronts. */
typedef struct scene {
    float *field, *ux, *uy;
    uint32_t *frag;
    render_segment broken[64];
    int n_broken;
    render_bond bonds[400];
    int n_bonds;
    render_label labels[4];
    render_frame f;
} scene;

static inline void scene_make(scene *s, double t)
{
    const int cols = 41, rows = 48;
    const double a = 1e-3, h = sqrt(3) / 2 * a;
    size_t n = (size_t)cols * rows;
    s->field = malloc(n * sizeof(float));
    s->ux = malloc(n * sizeof(float));
    s->uy = malloc(n * sizeof(float));
    s->frag = malloc(n * sizeof(uint32_t));
    render_grid g = {.cols = cols, .rows = rows, .a = a, .h = h, .x0 = -0.02,
                     .y0 = -0.5 * (rows - 1) * h, .row0_parity = 0, .angle = 0};
    for (int k = 0; k < rows; k++)
        for (int i = 0; i < cols; i++) {
            double x = g.x0 + a * (i + 0.5 * (k & 1)), y = g.y0 + h * k, r = hypot(x, y);
            size_t m = (size_t)k * cols + i;
            bool hole = r < 0.004 || x > 0.02;
            s->field[m] = hole ? NAN : (float)(1e8 * (cos(r / 0.004 - t) * (1 - r / 0.03)));
            s->frag[m] = hole ? RENDER_NO_FRAGMENT : (uint32_t)((x > 0) + 2 * (y > 0));
            s->ux[m] = (float)(1e-4 * x / 0.02);
            s->uy[m] = (float)(-1e-4 * y / 0.02);
        }
    s->n_broken = 0;
    for (int k = 0; k < 30; k++) { /* two cracks from the hole */
        double r0 = 0.004 + 0.0005 * k, r1 = r0 + 0.0005;
        s->broken[s->n_broken++] = (render_segment){(float)r0, (float)(0.0002 * k), (float)r1,
                                                    (float)(0.0002 * (k + 1))};
        s->broken[s->n_broken++] = (render_segment){(float)-r0, (float)(-0.0003 * k),
                                                    (float)-r1, (float)(-0.0003 * (k + 1))};
    }
    s->n_bonds = 0;
    for (int k = 20; k < 28; k++) /* bond-level view: the lattice bonds of rows 20..27 */
        for (int i = 22; i < 30; i++) {
            double x = g.x0 + a * (i + 0.5 * (k & 1)), y = g.y0 + h * k;
            for (int d = 0; d < 3; d++) {
                double ang = d * M_PI / 3;
                int kind = k != 24 || d != 1 ? RENDER_BOND_INTACT
                           : i == 27             ? RENDER_BOND_BREAKING
                                                 : RENDER_BOND_BROKEN;
                s->bonds[s->n_bonds++] = (render_bond){(float)x, (float)y,
                                                       (float)(x + a * cos(ang)),
                                                       (float)(y + a * sin(ang)), kind};
            }
        }
    for (int k = 0; k < 3; k++) {
        double x = g.x0 + a * (24 + 2 * k + 0.5), y = g.y0 + h * 24 + 0.5 * h;
        s->labels[k] = (render_label){(float)x, (float)y, k + 1};
    }
    s->f = (render_frame){.grid = g,
                          .field = {.values = s->field, .scale = 1e8,
                                    .label = "\xcf\x83\xe2\x82\x81 / \xcf\x81 c\xe1\xb5\xa3\xc2\xb2"},
                          .broken = s->broken, .n_broken = (size_t)s->n_broken,
                          .breaking = s->broken + s->n_broken - 2, .n_breaking = 2,
                          .fronts = true, .front_x = 0, .front_y = 0,
                          .r_l = 0.005 + 0.004 * t, .r_s = 0.003 + 0.0025 * t,
                          .show_time = true, .t_norm = 0.1 * t,
                          .plate = {-0.02, -0.02, 0.02, 0.02}};
}

static inline void scene_free(scene *s)
{
    free(s->field);
    free(s->ux);
    free(s->uy);
    free(s->frag);
}

/* Decodes the movie or image at path (w x h) to RGB with ffmpeg (a decoder other than
 * rupert's, a test dependency): up to max frames into rgb.  Returns the frames decoded,
 * max + 1 when there are more, 0 when ffmpeg fails. */
static inline int scene_ffmpeg_decode(const char *path, int w, int h, uint8_t *rgb, int max)
{
    char cmd[600];
    snprintf(cmd, sizeof cmd, "ffmpeg -v error -i '%s' -f rawvideo -pix_fmt rgb24 -", path);
    FILE *p = popen(cmd, "r");
    if (!p)
        return 0;
    size_t fsz = (size_t)w * (size_t)h * 3;
    int n = 0;
    while (n < max && fread(rgb + (size_t)n * fsz, 1, fsz, p) == fsz)
        n++;
    uint8_t rest[4096];
    while (fread(rest, 1, sizeof rest, p) > 0) /* more than max: read to the end */
        n = max + 1;
    return pclose(p) == 0 ? n : 0;
}

#endif
