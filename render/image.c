/* image.c: libpng input and output, and the pixel metric of the golden tests. */
#include "image.h"
#include "status.h"

#include <libdeflate.h>
#include <png.h>
#include <zlib.h>

#include <errno.h>
#include <setjmp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static render_status image_fail(render_error *e, render_status code, const char *path,
                                const char *what)
{
    return render_fail(e, code, "%s: %s", path, what);
}

/* The image data of a frame as one zlib stream: rows unfiltered (filter byte 0), compressed
 * by libdeflate, which at its level 1 takes 5-8 ms for a case-2 frame against zlib's 4.5-13
 * ms, in 10-20 % fewer bytes (docs/rendering.md).  Returns the stream (free it) or NULL. */
static unsigned char *frame_stream(const render_image *img, int level, size_t *len)
{
    size_t row = 3 * (size_t)img->width, n = (row + 1) * (size_t)img->height;
    struct libdeflate_compressor *c = libdeflate_alloc_compressor(level < 0 ? 0 : level);
    unsigned char *raw = malloc(n), *z = NULL;
    if (c && raw) {
        for (int r = 0; r < img->height; r++) {
            raw[(size_t)r * (row + 1)] = PNG_FILTER_VALUE_NONE;
            memcpy(raw + (size_t)r * (row + 1) + 1, img->rgb + (size_t)r * row, row);
        }
        size_t cap = libdeflate_zlib_compress_bound(c, n);
        z = malloc(cap);
        *len = z ? libdeflate_zlib_compress(c, raw, n, z, cap) : 0;
        if (z && *len == 0) {
            free(z);
            z = NULL;
        }
    }
    free(raw);
    libdeflate_free_compressor(c);
    return z;
}

/* IDAT chunks of at most this many bytes (any size up to 2^31 - 1 is valid). */
#define IDAT_MAX ((size_t)1 << 20)

/* The PNG file around the image data: libdeflate's stream z (a frame) or libpng's own
 * compression at the level.  False when libpng fails (or runs out of memory). */
static bool write_png_file(FILE *f, const render_image *img, int level, const unsigned char *z,
                           size_t zlen)
{
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL);
    png_infop info = png ? png_create_info_struct(png) : NULL;
    png_bytep *rows = z ? NULL : malloc((size_t)img->height * sizeof *rows);
    if (!png || !info || (!z && !rows)) {
        png_destroy_write_struct(&png, &info);
        free(rows);
        return false;
    }
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        free(rows);
        return false;
    }
    png_init_io(png, f);
    png_set_IHDR(png, info, (png_uint_32)img->width, (png_uint_32)img->height, 8,
                 PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
                 PNG_FILTER_TYPE_DEFAULT);
    if (z) {
        png_write_info(png, info);
        for (size_t at = 0; at < zlen; at += IDAT_MAX)
            png_write_chunk(png, (png_const_bytep) "IDAT", z + at, zlen - at < IDAT_MAX ? zlen - at : IDAT_MAX);
        png_write_chunk(png, (png_const_bytep) "IEND", NULL, 0);
    } else {
        png_set_compression_level(png, level > 9 ? 9 : level);
        png_set_filter(png, 0, PNG_ALL_FILTERS);
        for (int r = 0; r < img->height; r++)
            rows[r] = img->rgb + (size_t)r * (size_t)img->width * 3;
        png_set_rows(png, info, rows);
        png_write_png(png, info, PNG_TRANSFORM_IDENTITY, NULL);
    }
    png_destroy_write_struct(&png, &info);
    free(rows);
    return true;
}

render_status image_write_png(const char *path, const render_image *img, int level,
                              render_error *e)
{
    char tmp[1100];
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    /* Frames (RENDER_PNG_FRAME_LEVEL and below): no row filter.  A colour-mapped field
     * repeats whole pixels, which the fastest matching finds unfiltered; a filter turns
     * them into residuals that it must code one by one (docs/rendering.md has the figures).
     * libpng writes the file around a stream from libdeflate: the signature, the header,
     * the data as IDAT chunks and the end, each chunk with its CRC. */
    size_t zlen = 0;
    unsigned char *z = NULL;
    if (level <= RENDER_PNG_FRAME_LEVEL && !(z = frame_stream(img, level, &zlen)))
        return image_fail(e, RENDER_NOMEM, path, "out of memory");
    FILE *f = fopen(tmp, "wb");
    if (!f) {
        free(z);
        return image_fail(e, RENDER_IO, path, strerror(errno));
    }
    bool ok = write_png_file(f, img, level, z, zlen);
    free(z);
    if (!ok) {
        fclose(f);
        remove(tmp);
        return image_fail(e, RENDER_PNG, path, "libpng failed to write the image");
    }
    if (fclose(f) != 0) {
        remove(tmp);
        return image_fail(e, RENDER_IO, path, strerror(errno));
    }
    if (rename(tmp, path) != 0) {
        remove(tmp);
        return image_fail(e, RENDER_IO, path, strerror(errno));
    }
    return RENDER_OK;
}

render_status image_read_png(const char *path, render_image *img, render_error *e)
{
    memset(img, 0, sizeof *img);
    png_image pi;
    memset(&pi, 0, sizeof pi);
    pi.version = PNG_IMAGE_VERSION;
    if (!png_image_begin_read_from_file(&pi, path))
        return image_fail(e, RENDER_PNG, path, pi.message);
    pi.format = PNG_FORMAT_RGB;
    render_status st = render_image_alloc(img, (int)pi.width, (int)pi.height, e);
    if (st != RENDER_OK) {
        png_image_free(&pi);
        return st;
    }
    if (!png_image_finish_read(&pi, NULL, img->rgb, 0, NULL)) {
        render_image_free(img);
        return image_fail(e, RENDER_PNG, path, pi.message);
    }
    return RENDER_OK;
}

void image_compare(const render_image *a, const render_image *b, int tol, image_diff_stats *st,
                   render_image *diff)
{
    memset(st, 0, sizeof *st);
    st->same_size = a->width == b->width && a->height == b->height;
    if (diff)
        memset(diff, 0, sizeof *diff);
    if (!st->same_size) {
        st->max_diff = 255;
        st->differing = (long)a->width * a->height;
        st->frac = 1;
        return;
    }
    size_t n = (size_t)a->width * (size_t)a->height;
    if (diff && render_image_alloc(diff, a->width, a->height, NULL) != RENDER_OK)
        diff = NULL;
    for (size_t p = 0; p < n; p++) {
        int m = 0;
        for (int c = 0; c < 3; c++) {
            int d = abs((int)a->rgb[3 * p + c] - (int)b->rgb[3 * p + c]);
            if (d > m)
                m = d;
            if (diff) {
                int v = d > tol ? 64 + 4 * d : 0;
                diff->rgb[3 * p + c] = (uint8_t)(v > 255 ? 255 : v);
            }
        }
        if (m > st->max_diff)
            st->max_diff = m;
        st->differing += m > tol;
    }
    st->frac = n ? (double)st->differing / (double)n : 0;
}
