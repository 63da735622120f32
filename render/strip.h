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

#endif
