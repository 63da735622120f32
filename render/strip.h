/* strip.h: the crack-speed strip chart drawn beside a frame's field, on the CPU.
 * Implements docs/rendering.md, Frame assembly. */
#ifndef RUPERT_STRIP_H
#define RUPERT_STRIP_H

#include "font.h"
#include "render.h"

/* Width in pixels the strip takes at the right of a w x h frame. */
int strip_width(int w, int h);

/* Draws the strip chart of s into the rectangle (x0, 0, w, img->height) of img (y down),
 * over a plain background, with text in the font fn of size fs pixels. */
void strip_draw(const font *fn, int fs, const render_strip *s, render_image *img, int x0, int w);

/* Where strip_draw puts its texts, each the box of its glyphs' ink, pixels (y down).  A tick label is
 * left out where the ticks crowd (every m-th kept), and a caption too wide for the column
 * is wrapped at its left margin, so that no two boxes overlap and none leaves the column
 * (test_render_strip, 320 x 180 to 1920 x 1080). */
#define STRIP_TEXT_MAX 96
#define STRIP_LABELS_MAX 48
typedef struct strip_label {
    int x0, y0, x1, y1; /* exclusive ends */
    char text[STRIP_TEXT_MAX];
} strip_label;
typedef struct strip_labels {
    int n;
    strip_label label[STRIP_LABELS_MAX];
} strip_labels;
/* The texts of the chart strip_draw would draw into the column (x0, 0, w, h). */
void strip_layout(const font *fn, int fs, const render_strip *s, int h, int x0, int w, strip_labels *out);

#endif
