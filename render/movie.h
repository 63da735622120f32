/* movie.h: H.264 MP4 writing through libavcodec/libavformat/libswscale, in process.
 * Implements docs/rendering.md. */
#ifndef RUPERT_MOVIE_H
#define RUPERT_MOVIE_H

#include "render.h"

typedef struct movie_options {
    int fps;                 /* frames per second; 0: 30 */
    int crf;                 /* x264 constant rate factor 0..51, 0: lossless (a value, not a
                                default; RENDER_CRF_DEFAULT is the scenes' default) */
    const char *preset;      /* x264 preset; NULL: "ultrafast" */
    int threads;             /* encoder threads; 0: libx264's choice */
} movie_options;

/* The options with every default resolved (o may be NULL: all defaults, crf 0). */
movie_options movie_defaults(const movie_options *o);

typedef struct movie movie;

/* Opens an MP4 at path for frames of width x height RGB8 pixels.  Odd sizes are cropped by
 * one column or row to the even size yuv420p needs.  Colour is tagged BT.709 (limited range)
 * in the conversion and in the stream.  Free with movie_close. */
render_status movie_open(movie **out, const char *path, int width, int height,
                         const movie_options *o, render_error *e);
/* Encodes one frame: rgb is width x height x 3 bytes, rows top first (render_image order);
 * the caller keeps it.  Frame k is shown at k / fps seconds for 1 / fps seconds. */
render_status movie_write(movie *m, const uint8_t *rgb, render_error *e);
/* Drains the encoder, writes the trailer, closes the file and frees m (also on error).
 * A movie that holds no frame, or whose trailer or any write failed, is removed.  NULL is
 * fine. */
render_status movie_close(movie *m, render_error *e);
/* Frames written so far. */
long movie_frames(const movie *m);

#endif
