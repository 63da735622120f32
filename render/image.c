/* image.c: libpng input and output, and the pixel metric of the golden tests. */
#include "image.h"
#include "status.h"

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

render_status image_write_png(const char *path, const render_image *img, int level,
                              render_error *e)
{
    char tmp[1100];
    snprintf(tmp, sizeof tmp, "%s.tmp", path);
    FILE *f = fopen(tmp, "wb");
    if (!f)
        return image_fail(e, RENDER_IO, path, strerror(errno));
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL);
    png_infop info = png ? png_create_info_struct(png) : NULL;
    png_bytep *rows = malloc((size_t)img->height * sizeof *rows);
    if (!png || !info || !rows) {
        png_destroy_write_struct(&png, &info);
        free(rows);
        fclose(f);
        remove(tmp);
        return image_fail(e, RENDER_NOMEM, path, "out of memory");
    }
    if (setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        free(rows);
        fclose(f);
        remove(tmp);
        return image_fail(e, RENDER_PNG, path, "libpng failed to write the image");
    }
    png_init_io(png, f);
    png_set_compression_level(png, level < 0 ? 1 : level > 9 ? 9 : level);
    /* Frames (level 1 and below): no row filter.  A colour-mapped field repeats whole
     * pixels, which zlib's fastest matching finds unfiltered; a filter turns them into
     * residuals that it must code one by one (docs/rendering.md has the figures). */
    png_set_filter(png, 0, level <= 1 ? PNG_FILTER_NONE : PNG_ALL_FILTERS);
    png_set_IHDR(png, info, (png_uint_32)img->width, (png_uint_32)img->height, 8,
                 PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
                 PNG_FILTER_TYPE_DEFAULT);
    for (int r = 0; r < img->height; r++)
        rows[r] = img->rgb + (size_t)r * (size_t)img->width * 3;
    png_set_rows(png, info, rows);
    png_write_png(png, info, PNG_TRANSFORM_IDENTITY, NULL);
    png_destroy_write_struct(&png, &info);
    free(rows);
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
