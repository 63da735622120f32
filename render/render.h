/* render.h: the off-screen renderer's whole public interface: frame data, renderer, stream,
 * still panels and benchmark.  Knows nothing of the engine; the CLI fills these structs.
 *
 * Frames.  Field data arrive on the engine's triangular lattice, not as triangles: a
 * rows x cols grid of floats, one texel per node, rows of odd parity shifted by a/2
 * (render_grid).  Overlays (broken bonds, wave fronts, labels) are in the plate frame, metres
 * from the plate centre, y up.  Every pointer in a frame is borrowed: the renderer reads it
 * during the call and keeps nothing (render_stream_submit copies).
 *
 * Images are RGB8, rows top first (render_image).  Rendering is deterministic: the same frame
 * gives the same pixels across runs and llvmpipe thread counts.
 *
 * Errors.  Every call that can fail returns a render_status and fills a render_error
 * (code and message); the library never prints and never exits.
 *
 * Threads.  A renderer belongs to the thread that uses it (its GL context is made current on
 * each call).  GL entry points are process-wide: live renderers in one process must all use
 * the same backend.
 *
 * Implements docs/rendering.md.
 */
#ifndef RUPERT_RENDER_H
#define RUPERT_RENDER_H

#include <signal.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

/* X(id, description).  Stable ids: tests assert the id, not the message. */
#define RENDER_STATUS_LIST(X)                                        \
    X(OK, "no error")                                               \
    X(ARG, "invalid argument")                                      \
    X(NOMEM, "out of memory")                                       \
    X(BACKEND, "cannot create the GL context")                      \
    X(GL, "OpenGL call failed")                                     \
    X(SHADER, "shader missing or failed to compile or link")        \
    X(FONT, "font cannot be loaded")                                \
    X(IO, "file input/output failed")                               \
    X(PNG, "PNG encoding or decoding failed")                       \
    X(VIDEO, "video encoding failed")                               \
    X(THREAD, "render thread failure")

typedef enum render_status {
#define RENDER_X_(id, d) RENDER_##id,
    RENDER_STATUS_LIST(RENDER_X_)
#undef RENDER_X_
    RENDER_STATUS_COUNT
} render_status;

typedef struct render_error {
    render_status code;
    char msg[512];
} render_error;

/* Short name of a status ("GL", "SHADER", ...); never NULL. */
const char *render_status_name(render_status s);

/* ---------------------------------------------------------------------------------------- */
/* Frame data                                                                                */

/* Layout of a lattice-indexed grid.  Texel (col i, row k), stored at index k * cols + i, is
 * the node at computational-frame position
 *     x = x0 + a (i + s_k),  y = y0 + h k,   s_k = 1/2 if (k + row0_parity) is odd, else 0,
 * and its plate-frame position is R(angle) (x, y). */
typedef struct render_grid {
    int cols, rows;
    double a, h;       /* spacing and row pitch, m */
    double x0, y0;     /* computational-frame position of texel (0,0) were its row unshifted, m */
    int row0_parity;   /* parity of texture row 0 (0 or 1) */
    double angle;      /* rotation lattice -> plate, rad: plate = R(angle) * computational */
    bool cells;        /* each pixel shows its nearest texel's value, not the interpolation:
                          for a grid of about a texel per pixel whose texels reduce a finer
                          lattice (a peak keeps its value); the field layer only */
} render_grid;

typedef enum render_cmap {
    RENDER_CMAP_DEFAULT = 0, /* viridis, or coolwarm when the limits straddle zero (auto) */
    RENDER_CMAP_VIRIDIS,
    RENDER_CMAP_INFERNO,
    RENDER_CMAP_COOLWARM,    /* diverging, for signed fields */
} render_cmap;

typedef enum render_limits {
    RENDER_LIMITS_AUTO = 0,  /* [min, max] of the finite values; symmetric +-max|v| for coolwarm */
    RENDER_LIMITS_FIXED,     /* [vmin, vmax] as given, in displayed (scaled) units */
    RENDER_LIMITS_ROBUST,    /* this frame's own: +-RENDER_RANGE_QUANTILE of |v|, rounded up to
                                two significant digits; the colour bar says "this frame" */
} render_limits;

/* The quantile of |v| that robust ranges use: a few extreme nodes (the crack tips, the rim
 * of the impact) do not set the colour range. */
#define RENDER_RANGE_QUANTILE 0.995

/* A scalar field on the grid.  Displayed value = values[n] / scale.  NaN = no material. */
typedef struct render_field {
    const float *values;     /* rows * cols, physical units; NULL: no field layer */
    double scale;            /* divisor, e.g. rho c_r^2 (Pa); 0 means 1 */
    const char *label;       /* colour-bar title (UTF-8), NULL for none */
    render_cmap cmap;
    render_limits limits;
    double vmin, vmax;       /* displayed units, for RENDER_LIMITS_FIXED */
    double symlog;           /* > 0: a diverging symmetric-log scale, linear within +-symlog
                                (displayed units) and logarithmic beyond; 0: linear */
    bool show_range;         /* the range under the colour bar ("range +-0.0029") */
} render_field;

/* A straight segment in the plate frame, m from the plate centre. */
typedef struct render_segment {
    float x0, y0, x1, y1;
} render_segment;

typedef enum render_bond_kind {
    RENDER_BOND_INTACT = 0,  /* gray */
    RENDER_BOND_BROKEN,      /* white */
    RENDER_BOND_BREAKING,    /* marked: red, thicker */
} render_bond_kind;

/* One bond of the bond-level view. */
typedef struct render_bond {
    float x0, y0, x1, y1;    /* plate frame, m */
    int kind;                /* render_bond_kind */
} render_bond;

/* A numeric label (e.g. failure order 1..n) at a plate-frame position. */
typedef struct render_label {
    float x, y;              /* plate frame, m: centre of the text */
    int number;
} render_label;

/* A strip chart beside the field (render/strip.c): crack-tip speeds v / c_r against
 * 2 t c_r / L, each trace a polyline in its own colour, with the c_r, c_s and 0.7 c_r levels.
 * When on, the field is drawn in the frame less the strip's width, whether or not any
 * trace has points yet, so that the layout does not move from frame to frame. */
typedef struct render_strip {
    bool on;
    int ntraces;
    const uint32_t *start;   /* ntraces + 1 offsets into tn and v */
    const float *tn, *v;     /* the points, trace after trace */
    const uint8_t *rgb;      /* 3 bytes per trace */
    double tmax;             /* end of the time axis (2 t c_r / L); <= 0: 1.2 */
    double cs_over_cr;       /* the c_s level; <= 0: not drawn */
    double t_now;            /* the frame's time: a marker on the time axis */
    char note[2][80];        /* caption lines under the time axis (what the traces are,
                                how their speeds were fitted); "": none */
    double key_vmax;         /* > 0: under them, the key of the tracks drawn on the field
                                (render_frame.tracks), v / c_r from 0 to key_vmax */
} render_strip;

/* A piece of a crack tip's track, drawn on the field coloured by the tip's speed there
 * (render_track_rgb): from (x0, y0) to (x1, y1), plate frame, m; v = v / c_r. */
typedef struct render_track {
    float x0, y0, x1, y1;
    float v;
} render_track;

/* The colour of a track at speed v of the scale 0 .. vmax (<= 0: 1.2): viridis in
 * RENDER_TRACK_LEVELS steps, the step's middle; v beyond the scale takes its end. */
#define RENDER_TRACK_LEVELS 24
void render_track_rgb(double v, double vmax, uint8_t rgb[3]);

/* Everything one frame shows.  Zero means "off" or "default" for every member. */
typedef struct render_frame {
    render_grid grid;
    render_field field;              /* the scalar layer, through a colour map */
    const uint32_t *fragment_id;     /* grid layout; when set, drawn instead of the field, each
                                        id in a distinct colour; RENDER_NO_FRAGMENT = background */

    /* Displacement magnification: when magnify > 0 and ux, uy are set, the field (or the
     * fragments) is drawn on the grid's triangles displaced by magnify * u. */
    const float *ux, *uy;            /* grid layout, plate frame components, m */
    double magnify;

    const render_segment *broken;    /* broken bonds, white */
    size_t n_broken;
    size_t broken_kept;              /* render_stream_submit: the first broken_kept segments
                                        are those of the frame submitted before, unchanged
                                        (as in a run, where bonds only break); the stream
                                        keeps its own and copies only the rest, and does not
                                        read them here.  0: all copied.  render_draw ignores it */
    const render_segment *breaking;  /* bonds breaking in this frame, marked */
    size_t n_breaking;

    const render_bond *bonds;        /* bond-level view: every bond of the window */
    size_t n_bonds;
    const render_label *labels;      /* numbers drawn at given positions */
    size_t n_labels;

    bool fronts;                     /* wave fronts: circles about (front_x, front_y) */
    double front_x, front_y;         /* impact point, plate frame, m */
    double r_l, r_s;                 /* radii c_l t and c_s t, m (<= 0: that circle is off) */

    bool show_time;                  /* time label "2 t c_r / L = %.2f" */
    double t_norm;                   /* 2 t c_r / L */
    const char *title;               /* free text drawn instead of the time label, or NULL */

    double scale_bar_mm;             /* scale-bar length; 0: automatic (1-2-5 series), < 0: off */
    bool no_colorbar;                /* hide the colour bar */

    double plate[4];                 /* x0, y0, x1, y1 of the whole plate, plate frame, m;
                                        all zero: the plate-frame bounding box of the grid */
    double window[4];                /* view window x0, y0, x1, y1, plate frame, m;
                                        all zero: the whole plate */
    render_strip strip;              /* the speed strip chart at the right (render_draw) */
    const render_track *tracks;      /* crack tips' tracks over the field, coloured by speed */
    size_t n_tracks;
    double tracks_vmax;              /* the colour scale's top, v / c_r (<= 0: 1.2) */
} render_frame;

#define RENDER_NO_FRAGMENT UINT32_MAX

/* ---------------------------------------------------------------------------------------- */
/* Colour ranges (range.c)                                                                    */

/* A pooled sample of |value / scale| over any number of fields, for one range shared by
 * every frame and panel of a run.  Zero-initialise; free with render_range_free. */
typedef struct render_range_sample {
    float *abs;              /* the magnitudes, displayed units; owned */
    size_t n, cap;
    double max;              /* the largest of them */
} render_range_sample;

/* Adds the finite values of v[0..n) divided by scale (0 means 1). */
render_status render_range_add(render_range_sample *s, const float *v, size_t n, double scale,
                               render_error *e);
/* The q-quantile (0..1) of the sample, the value of rank floor(q (n - 1)); 0 for an empty
 * sample.  Reorders the sample. */
double render_range_quantile(render_range_sample *s, double q);
void render_range_free(render_range_sample *s);
/* v rounded up to two significant digits (0.002874 -> 0.0029); 0 stays 0. */
double render_range_round(double v);

/* ---------------------------------------------------------------------------------------- */
/* Images                                                                                     */

typedef struct render_image {
    int width, height;
    uint8_t *rgb;            /* width * height * 3 bytes, rows top first; owned by the image */
} render_image;

/* Allocates a zeroed width x height image.  Free with render_image_free. */
render_status render_image_alloc(render_image *img, int width, int height, render_error *e);
/* Frees the pixels and zeroes the struct; safe on a zeroed image. */
void render_image_free(render_image *img);

/* ---------------------------------------------------------------------------------------- */
/* Renderer                                                                                   */

typedef enum render_backend {
    RENDER_BACKEND_OSMESA = 0,   /* Mesa's off-screen GL (libOSMesa), the default */
    RENDER_BACKEND_EGL,          /* EGL, Mesa surfaceless platform, render to an FBO */
} render_backend;

/* Parses "osmesa" | "egl".  Returns RENDER_ARG for anything else. */
render_status render_backend_parse(const char *name, render_backend *out, render_error *e);
/* "osmesa" or "egl". */
const char *render_backend_name(render_backend b);

typedef struct render_options {
    int width, height;           /* output size, pixels; 0: 1280 x 720 */
    render_backend backend;
    const char *font_path;       /* TrueType font; NULL: DejaVuSans */
    const char *shader_dir;      /* read shaders/NAME.vert and .frag from here; NULL: built-in copies */
    int font_px;                 /* text size, pixels; 0: height / 40 (at least 11) */
} render_options;

typedef struct render_ctx render_ctx;

/* Creates a renderer: GL context, shaders, font atlas.  *out is NULL on failure.  The
 * context is current on the calling thread afterwards.  Free with render_destroy. */
render_status render_create(render_ctx **out, const render_options *o, render_error *e);
/* Frees the renderer and its context; NULL is fine. */
void render_destroy(render_ctx *r);

/* Renders one frame into img, which must be the renderer's size (allocated by the caller,
 * e.g. with render_image_alloc).  Reads the frame's arrays only during the call. */
render_status render_draw(render_ctx *r, const render_frame *f, render_image *img,
                          render_error *e);

/* The metres per pixel of a frame's view, for a plate-frame extent of w_m x h_m drawn at
 * width x height pixels (0: 1280 x 720) with or without the strip chart and the colour bar,
 * whose column is taken at its narrowest (6 font sizes; its labels may widen it): never more
 * than what render_draw lays out, so a grid of this spacing is at least as fine as the
 * frame's pixels. */
double render_view_mpp(int width, int height, bool strip, bool colorbar, double w_m, double h_m);

/* Size the renderer draws at. */
void render_size(const render_ctx *r, int *width, int *height);

/* Colour-map lookup on the CPU, as the shaders see it: t in [0, 1] -> rgb 0..255, the maps
 * of scale/colormap.h (DEFAULT: viridis). */
void render_cmap_rgb(render_cmap m, double t, uint8_t rgb[3]);

/* ---------------------------------------------------------------------------------------- */
/* Still panels                                                                               */

typedef struct render_panels_options {
    int panel_width, panel_height; /* one panel, pixels; 0: 640 x 640 */
    render_backend backend;
    const char *font_path, *shader_dir; /* as in render_options */
    const char *png_path;        /* written when not NULL (compression level 1) */
    bool axes_mm;                /* ticks in mm along each panel's bottom and left edges, and
                                    text of 1/28 of the panel height (else 1/40) */
} render_panels_options;

/* Renders n frames side by side, each with its own time label, and one colour bar at the
 * right shared by all panels (automatic limits span every panel's values; the first frame's
 * colour map and label are used).  When out is not NULL it receives the image (free with
 * render_image_free). */
render_status render_panels(const render_panels_options *o, const render_frame *frames, int n,
                            render_image *out, render_error *e);

/* ---------------------------------------------------------------------------------------- */
/* Streaming: render on a thread of its own while the engine runs                             */

#define RENDER_PNG_FRAME_LEVEL 1 /* zlib level of PNG frames */
/* MB of frame copies a stream holds by default: room for every frame of case 2 (81 frames,
 * up to 6 MB each), so that the stream draws them in the run's idle gaps and at its end
 * rather than taking a core from the engine (docs/rendering.md, Streaming). */
#define RENDER_QUEUE_MB 1024
/* x264 quality that scenes default to (render.crf); 0 is lossless, so it cannot mean "default". */
#define RENDER_CRF_DEFAULT 20

typedef struct render_stream_options {
    render_options render;       /* size, backend, font, shaders */
    int queue;                   /* frames held in the queue; 0: 1024 */
    double queue_mb;             /* ... and at most this many MB of their copies (at least one
                                    frame); 0: RENDER_QUEUE_MB */
    const char *png_pattern;     /* printf pattern with one int, e.g. "out/frame_%05d.png";
                                    NULL: no PNG frames */
    int png_level;               /* zlib level of PNG frames (libpng); 0: RENDER_PNG_FRAME_LEVEL,
                                    at which rows are not filtered, the fast settings */
    double png_buffer_mb;        /* drawn frames waiting to be encoded and written as PNG, at
                                    most this many MB (at least two frames); 0: 256 */
    const char *mp4_path;        /* NULL: no movie */
    int fps;                     /* movie frame rate; 0: 30 */
    int crf;                     /* x264 constant rate factor 0..51, 0: lossless (a value,
                                    not a default: set it, e.g. to RENDER_CRF_DEFAULT) */
    const char *preset;          /* x264 preset; NULL: "ultrafast" */
    const volatile sig_atomic_t *stop; /* non-zero: the frames not yet drawn are dropped, and those
                                    drawn are written and the movie finished with them (a
                                    signal handler's flag); NULL: never */
} render_stream_options;

/* The options with every default resolved (the "0:" and "NULL:" of the fields above), in
 * this one place; render_stream_start applies it. */
render_stream_options render_stream_defaults(const render_stream_options *o);

typedef struct render_stream_stats {
    int frames;                  /* frames rendered */
    int dropped;                 /* frames submitted but dropped by *stop */
    double render_ms;            /* total time in render_draw, ms */
    double png_ms;               /* total time writing PNG frames, ms */
    double encode_ms;            /* total time encoding the movie, ms */
    double render_cpu_ms, png_cpu_ms, encode_cpu_ms; /* the CPU time of the stream's own
                                  * threads in the same calls, ms: the wall times above also
                                  * hold the waits for a core; llvmpipe's and the encoder's
                                  * worker threads are not counted */
    double submit_wait_ms;       /* time callers spent blocked on a full queue, ms */
} render_stream_stats;

typedef struct render_stream render_stream;

/* Starts the render thread (which creates its own renderer) and opens the outputs.  On
 * failure *out is NULL and nothing is left running. */
render_status render_stream_start(render_stream **out, const render_stream_options *o,
                                  render_error *e);
/* Deep-copies the frame (grid arrays, segments, bonds, labels, strings) into the queue and
 * returns; blocks only while the queue is full.  Never modifies the caller's data.  Fails
 * with the thread's error once the thread has failed. */
render_status render_stream_submit(render_stream *s, const render_frame *f, render_error *e);
/* Whether the queue of frames not yet drawn is more than half full (frames or MB; drawn
 * frames waiting in the buffer for the movie and their PNG file do not count, but a full
 * buffer holds the drawing back): the stream falls behind its caller and needs a core
 * before the caller has to wait on it. */
bool render_stream_behind(render_stream *s);
/* From now on the frames submitted are held in the queue undrawn, until
 * render_stream_release: for a colour range that later frames settle, each frame copied
 * once.  A held frame never waits for room (the queue grows for it; the frames before it
 * drain as usual), and held frames do not make the stream behind (they cannot be drawn).
 * render_stream_finish while holding draws them as they came. */
void render_stream_hold(render_stream *s);
/* Gives every held frame the field limits of fd (limits, vmin, vmax, symlog, show_range;
 * the rest of each frame as it was submitted) and lets them be drawn, in order. */
void render_stream_release(render_stream *s, const render_field *fd);
/* Renders what is queued, closes the movie, joins the thread, fills stats (may be NULL) and
 * frees the stream.  Returns the first error of the thread, if any. */
render_status render_stream_finish(render_stream *s, render_stream_stats *stats,
                                   render_error *e);

/* ---------------------------------------------------------------------------------------- */
/* Benchmark                                                                                  */

typedef struct render_bench_options {
    render_backend backend;
    int width, height;           /* 0: 1920 x 1080 */
    int frames;                  /* frames timed for the median; 0: 15 */
    int movie_frames;            /* frames encoded; 0: 120 */
    const char *mp4_path;        /* where the movie goes; NULL: a temporary file, removed */
    const char *preset;          /* x264 preset; NULL: the stream's default */
} render_bench_options;

typedef struct render_bench_result {
    int nodes;                   /* grid nodes (601 x 694) */
    int segments;                /* broken-bond segments drawn */
    double ms_per_frame_median;  /* render_draw wall time, ms */
    double ms_per_frame_min;     /* ms */
    double ms_per_frame_growing; /* median ms of frames each adding 1,000 broken bonds to the
                                  * last frame's, as in a run (the mask is kept) */
    double encode_fps;           /* movie frames per second of encode wall time */
    double encode_ms_per_frame;  /* ms */
    double create_ms;            /* renderer creation (context, shaders, font), ms */
    long peak_rss_kb;            /* peak resident set size of the process, KiB */
    double part_ms[4];           /* mean ms per frame: field layer, GL overlays, readback,
                                  * composite (the parts of render_draw) */
    double png_ms;               /* median ms to write one frame as a PNG frame file */
    double png_bytes;            /* that file's size, bytes */
    double encode_cpu_ms;        /* CPU ms per encoded frame, every thread of the encoder */
} render_bench_result;

/* Builds a synthetic case-2-size frame (601 x 694 grid, a = 1e-4 m, 100,000 random
 * broken-bond segments, fronts, labels), renders it repeatedly and encodes movie_frames
 * frames to MP4.  Prints nothing. */
render_status render_bench(const render_bench_options *o, render_bench_result *res,
                           render_error *e);

#endif
