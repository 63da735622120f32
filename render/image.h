/* image.h: PNG reading and writing of RGB8 images, and pixel comparison for golden tests.
 * Implements docs/rendering.md. */
#ifndef RUPERT_IMAGE_H
#define RUPERT_IMAGE_H

#include "render.h"

/* Writes img as an 8-bit RGB PNG at compression level (0..9).  At RENDER_PNG_FRAME_LEVEL and
 * below, the frames' settings: no row filter (fastest and smallest on rendered frames) and
 * libdeflate at that level; above it, every filter and libpng's zlib.  Writes to path.tmp
 * and renames, so a reader never sees half a file. */
render_status image_write_png(const char *path, const render_image *img, int level,
                              render_error *e);
/* Reads a PNG (any bit depth or colour type, converted to RGB8, alpha dropped) into img,
 * which it allocates; free with render_image_free. */
render_status image_read_png(const char *path, render_image *img, render_error *e);

typedef struct image_diff_stats {
    int max_diff;          /* largest channel difference, 0..255 */
    long differing;        /* pixels whose largest channel difference exceeds tol */
    double frac;           /* differing / pixel count */
    bool same_size;
} image_diff_stats;

/* Compares two images channel by channel.  When diff is not NULL it receives an image
 * (allocated here) that is black where the pixels agree within tol, and shows the
 * difference amplified elsewhere.  Images of different sizes compare as all different. */
void image_compare(const render_image *a, const render_image *b, int tol, image_diff_stats *st,
                   render_image *diff);

#endif
