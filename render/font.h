/* font.h: a glyph atlas rasterised from a TrueType font with FreeType (CPU side only).
 * Implements docs/rendering.md. */
#ifndef RUPERT_FONT_H
#define RUPERT_FONT_H

#include "render.h"

typedef struct font_glyph {
    uint32_t cp;          /* Unicode code point */
    int x, y, w, h;       /* rectangle in the atlas, pixels (y down) */
    int bx, by;           /* bearing: left edge and top edge above the baseline, pixels */
    int advance;          /* pen advance, pixels */
} font_glyph;

typedef struct font {
    int size;             /* pixel height the glyphs were rasterised at */
    int ascent, descent;  /* above and below the baseline, pixels (descent > 0) */
    int atlas_w, atlas_h;
    uint8_t *atlas;       /* atlas_w * atlas_h coverage bytes, row 0 at the top; owned */
    int n;
    font_glyph *glyphs;   /* n glyphs, sorted by cp; owned */
} font;

/* Rasterises printable ASCII and the few symbols labels use (Greek, super/subscripts,
 * minus, middle dot) at px pixels from the TrueType file at path (NULL: DejaVuSans).
 * Free with font_destroy. */
render_status font_create(font *f, const char *path, int px, render_error *e);
/* Frees the atlas and glyph table; safe on a zeroed font. */
void font_destroy(font *f);
/* Glyph of a code point, or of '?' when the atlas lacks it. */
const font_glyph *font_glyph_of(const font *f, uint32_t cp);
/* Decodes the UTF-8 code point at *s and advances *s; returns 0 at the end of the string and
 * U+FFFD for a malformed sequence. */
uint32_t font_next_cp(const char **s);
/* Width of a UTF-8 string, pixels. */
int font_text_width(const font *f, const char *utf8);

#endif
