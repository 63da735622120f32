/* font.c: FreeType rasterisation of a small glyph set into one atlas. */
#include "font.h"
#include "status.h"

#include <ft2build.h>
#include FT_FREETYPE_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const uint32_t extra_cps[] = {
    0x00b0, 0x00b1, 0x00b2, 0x00b3, 0x00b7, 0x00d7, 0x0394, 0x03b1, 0x03b5, 0x03b7, 0x03bc,
    0x03bd, 0x03c0, 0x03c1, 0x03c3, 0x03c4, 0x1d62, 0x1d63, 0x2080, 0x2081, 0x2082, 0x2083,
    0x2090, 0x2093, 0x2098, 0x2099, 0x209b, 0x2212, 0x2264, 0x2265};

static render_status font_fail(render_error *e, const char *what, const char *path, int err)
{
    return render_fail(e, RENDER_FONT, "font %s: %s (FreeType error %d)", path, what, err);
}

render_status font_create(font *f, const char *path, int px, render_error *e)
{
    memset(f, 0, sizeof *f);
    if (!path)
        path = RUPERT_FONT_DEFAULT;
    if (px < 4)
        px = 4;
    FT_Library lib;
    int err = FT_Init_FreeType(&lib);
    if (err)
        return font_fail(e, "cannot initialise FreeType", path, err);
    FT_Face face;
    err = FT_New_Face(lib, path, 0, &face);
    if (err) {
        FT_Done_FreeType(lib);
        return font_fail(e, "cannot open the face", path, err);
    }
    FT_Set_Pixel_Sizes(face, 0, (FT_UInt)px);

    int ncp = 95 + (int)(sizeof extra_cps / sizeof extra_cps[0]);
    f->glyphs = calloc((size_t)ncp, sizeof *f->glyphs);
    /* Shelf packing in a square-ish atlas: cells of one line height. */
    int cell = px * 2, cols = 16;
    f->atlas_w = cols * cell;
    f->atlas_h = ((ncp + cols - 1) / cols) * cell;
    f->atlas = calloc((size_t)f->atlas_w * (size_t)f->atlas_h, 1);
    if (!f->glyphs || !f->atlas) {
        FT_Done_Face(face);
        FT_Done_FreeType(lib);
        font_destroy(f);
        return render_fail(e, RENDER_NOMEM, "font: out of memory");
    }
    f->size = px;
    f->ascent = (int)(face->size->metrics.ascender >> 6);
    f->descent = (int)(-face->size->metrics.descender >> 6);
    for (int k = 0; k < ncp; k++) {
        uint32_t cp = k < 95 ? (uint32_t)(32 + k) : extra_cps[k - 95];
        font_glyph *g = &f->glyphs[f->n];
        if (FT_Load_Char(face, cp, FT_LOAD_RENDER | FT_LOAD_TARGET_NORMAL))
            continue;
        FT_GlyphSlot s = face->glyph;
        int cx = (f->n % cols) * cell, cy = (f->n / cols) * cell;
        int w = (int)s->bitmap.width, h = (int)s->bitmap.rows;
        if (w > cell - 1)
            w = cell - 1;
        if (h > cell - 1)
            h = cell - 1;
        for (int r = 0; r < h; r++)
            memcpy(f->atlas + (size_t)(cy + r) * (size_t)f->atlas_w + (size_t)cx,
                   s->bitmap.buffer + (ptrdiff_t)r * s->bitmap.pitch, (size_t)w);
        *g = (font_glyph){cp, cx, cy, w, h, s->bitmap_left, s->bitmap_top,
                          (int)(s->advance.x >> 6)};
        f->n++;
    }
    FT_Done_Face(face);
    FT_Done_FreeType(lib);
    return RENDER_OK;
}

void font_destroy(font *f)
{
    free(f->atlas);
    free(f->glyphs);
    memset(f, 0, sizeof *f);
}

const font_glyph *font_glyph_of(const font *f, uint32_t cp)
{
    int lo = 0, hi = f->n - 1;
    while (lo <= hi) {
        int mid = (lo + hi) / 2;
        if (f->glyphs[mid].cp == cp)
            return &f->glyphs[mid];
        if (f->glyphs[mid].cp < cp)
            lo = mid + 1;
        else
            hi = mid - 1;
    }
    return cp == '?' ? &f->glyphs[0] : font_glyph_of(f, '?');
}

uint32_t font_next_cp(const char **s)
{
    const unsigned char *p = (const unsigned char *)*s;
    if (!*p)
        return 0;
    uint32_t cp;
    int extra;
    if (p[0] < 0x80) {
        cp = p[0];
        extra = 0;
    } else if ((p[0] & 0xe0) == 0xc0) {
        cp = p[0] & 0x1f;
        extra = 1;
    } else if ((p[0] & 0xf0) == 0xe0) {
        cp = p[0] & 0x0f;
        extra = 2;
    } else if ((p[0] & 0xf8) == 0xf0) {
        cp = p[0] & 0x07;
        extra = 3;
    } else {
        *s += 1;
        return 0xfffd;
    }
    for (int k = 1; k <= extra; k++) {
        if ((p[k] & 0xc0) != 0x80) {
            *s += k;
            return 0xfffd;
        }
        cp = (cp << 6) | (p[k] & 0x3f);
    }
    *s += 1 + extra;
    return cp;
}

int font_text_width(const font *f, const char *utf8)
{
    int w = 0;
    uint32_t cp;
    while ((cp = font_next_cp(&utf8)) != 0)
        w += font_glyph_of(f, cp)->advance;
    return w;
}
