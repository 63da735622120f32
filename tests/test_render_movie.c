/* test_render_movie.c: the render stream (deep copies, PNG frames, MP4) and the MP4 as
 * ffprobe sees it: codec, size, frame count, duration. */
#include "image.h"
#include "movie.h"
#include "render.h"
#include "render_scene.h"
#include "testlib.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static uint64_t checksum(const void *p, size_t n)
{
    const uint8_t *b = p;
    uint64_t h = 1469598103934665603ull;
    for (size_t k = 0; k < n; k++)
        h = (h ^ b[k]) * 1099511628211ull;
    return h;
}

/* Runs ffprobe on path and reads "key=value" lines into the given buffers. */
static bool probe(const char *path, char *codec, int *w, int *h, long *frames, double *dur,
                  char *pixfmt)
{
    char cmd[800];
    snprintf(cmd, sizeof cmd,
             "ffprobe -v error -select_streams v:0 -count_frames -show_entries "
             "stream=codec_name,width,height,nb_read_frames,duration,pix_fmt "
             "-of default=noprint_wrappers=1 '%s'", path);
    FILE *p = popen(cmd, "r");
    if (!p)
        return false;
    char line[256];
    while (fgets(line, sizeof line, p)) {
        line[strcspn(line, "\n")] = 0;
        char *v = strchr(line, '=');
        if (!v)
            continue;
        *v++ = 0;
        if (!strcmp(line, "codec_name"))
            snprintf(codec, 32, "%s", v);
        else if (!strcmp(line, "pix_fmt"))
            snprintf(pixfmt, 32, "%s", v);
        else if (!strcmp(line, "width"))
            *w = atoi(v);
        else if (!strcmp(line, "height"))
            *h = atoi(v);
        else if (!strcmp(line, "nb_read_frames"))
            *frames = atol(v);
        else if (!strcmp(line, "duration"))
            *dur = atof(v);
    }
    return pclose(p) == 0;
}

static void test_stream(render_backend backend)
{
    const int nframes = 12, fps = 10;
    char mp4[128];
    snprintf(mp4, sizeof mp4, "render_stream_%s.mp4", render_backend_name(backend));
    render_error e = {0};
    render_stream *s = NULL;
    /* 161 x 121: odd on purpose, the movie must come out 160 x 120. */
    render_stream_options o = {.render = {.width = 161, .height = 121, .backend = backend},
                               .queue = 2, .png_pattern = "render_stream_%03d.png",
                               .mp4_path = mp4, .fps = fps, .crf = RENDER_CRF_DEFAULT};
    render_status st = render_stream_start(&s, &o, &e);
    if (!t_check(st == RENDER_OK, "the render stream starts", "%s", e.msg))
        return;
    scene sc;
    scene_make(&sc, 0);
    size_t n = (size_t)sc.f.grid.cols * sc.f.grid.rows;
    bool unchanged = true, submitted = true;
    for (int k = 0; k < nframes; k++) {
        scene_free(&sc);
        scene_make(&sc, 0.25 * k);
        uint64_t before = checksum(sc.field, n * sizeof(float)) ^ checksum(sc.broken, sizeof sc.broken);
        submitted &= render_stream_submit(s, &sc.f, &e) == RENDER_OK;
        /* the engine goes on at once: overwrite the arrays while the thread renders */
        uint64_t after = checksum(sc.field, n * sizeof(float)) ^ checksum(sc.broken, sizeof sc.broken);
        unchanged &= before == after;
        if (k == 5) {
            for (size_t m = 0; m < n; m++)
                sc.field[m] = 0;
        }
    }
    t_check(submitted, "every frame is accepted", "%s", e.msg);
    t_check(unchanged, "submitting never changes the caller's data", "%d frames", nframes);
    render_stream_stats stats;
    st = render_stream_finish(s, &stats, &e);
    t_check(st == RENDER_OK && stats.frames == nframes, "the stream renders every frame",
            "%d frames, %.1f ms rendering, %.1f ms PNG, %.1f ms encoding; %s", stats.frames,
            stats.render_ms, stats.png_ms, stats.encode_ms, e.msg);
    /* Each thread's CPU time in a call is at most the call's wall time (clock steps aside). */
    t_check(stats.render_cpu_ms > 0 && stats.png_cpu_ms > 0 && stats.encode_cpu_ms > 0 &&
                stats.render_cpu_ms <= stats.render_ms + 1 && stats.png_cpu_ms <= stats.png_ms + 1 &&
                stats.encode_cpu_ms <= stats.encode_ms + 1,
            "the stream's CPU times are positive and within its wall times",
            "CPU %.1f / %.1f / %.1f ms against wall %.1f / %.1f / %.1f ms", stats.render_cpu_ms,
            stats.png_cpu_ms, stats.encode_cpu_ms, stats.render_ms, stats.png_ms, stats.encode_ms);

    /* Frame 5 was zeroed right after submission: the PNG must show the submitted state. */
    scene_free(&sc);
    scene_make(&sc, 0.25 * 5);
    render_ctx *r = NULL;
    render_image direct, png;
    if (render_create(&r, &o.render, &e) == RENDER_OK &&
        render_image_alloc(&direct, 161, 121, &e) == RENDER_OK &&
        render_draw(r, &sc.f, &direct, &e) == RENDER_OK &&
        image_read_png("render_stream_005.png", &png, &e) == RENDER_OK) {
        t_check(png.width == 161 && memcmp(png.rgb, direct.rgb, 161 * 121 * 3) == 0,
                "a streamed PNG frame equals the frame rendered directly", "frame %d", 5);
        render_image_free(&png);
        render_image_free(&direct);
    } else {
        t_check(false, "a streamed PNG frame equals the frame rendered directly", "%s", e.msg);
    }
    render_destroy(r);
    scene_free(&sc);

    char codec[32] = "", pixfmt[32] = "";
    int w = 0, h = 0;
    long frames = 0;
    double dur = 0;
    bool ok = probe(mp4, codec, &w, &h, &frames, &dur, pixfmt);
    t_check(ok, "ffprobe reads the movie", "%s", mp4);
    t_check(!strcmp(codec, "h264") && !strcmp(pixfmt, "yuv420p"), "the movie is H.264 yuv420p",
            "%s %s", codec, pixfmt);
    t_check(w == 160 && h == 120, "odd 161 x 121 frames are cropped to even 160 x 120",
            "%d x %d", w, h);
    t_check(frames == nframes, "the movie has every frame", "%ld", frames);
    t_close(dur, (double)nframes / fps, 0.5 / fps, "the movie lasts frames / fps seconds");
    for (int k = 0; k < nframes; k++) {
        char p[64];
        snprintf(p, sizeof p, "render_stream_%03d.png", k);
        remove(p);
    }
    remove(mp4);
}

static void test_movie_errors(void)
{
    render_error e = {0};
    movie *m = NULL;
    render_status st = movie_open(&m, "/nonexistent-dir/x.mp4", 64, 64, NULL, &e);
    t_check(st == RENDER_VIDEO && m == NULL, "an unwritable movie path is a VIDEO error", "%s",
            e.msg);
    render_stream *s = NULL;
    render_stream_options o = {.render = {.width = 64, .height = 64, .shader_dir = "/nonexistent"}};
    st = render_stream_start(&s, &o, &e);
    t_check(st == RENDER_SHADER && s == NULL, "a stream whose renderer fails reports it at start",
            "%s %s", render_status_name(st), e.msg);
}

/* The smallest buffers (one queued copy, two images), with PNG frames and the movie, PNG
 * frames alone or the movie alone: every frame still goes through, in order (each PNG is
 * its own frame, each movie frame is nearest to its own frame), and the stream says it is
 * behind only while frames wait. */
static void stream_tight(bool png, bool mp4)
{
    enum { NF = 8, W = 96, H = 64 };
    const char *what = png && mp4 ? "PNG frames and movie" : png ? "PNG frames alone" : "movie alone";
    render_error e = {0};
    render_stream *s = NULL;
    render_stream_options o = {.render = {.width = W, .height = H}, .queue_mb = 1e-6,
                               .png_buffer_mb = 1e-6,
                               .png_pattern = png ? "render_tight_%03d.png" : NULL,
                               .mp4_path = mp4 ? "render_tight.mp4" : NULL, .fps = 10};
    if (!t_check(render_stream_start(&s, &o, &e) == RENDER_OK, "a stream with the smallest buffers starts",
                 "%s: %s", what, e.msg))
        return;
    bool idle = !render_stream_behind(s), submitted = true;
    scene sc;
    scene_make(&sc, 0);
    for (int k = 0; k < NF; k++) {
        scene_free(&sc);
        scene_make(&sc, 0.25 * k);
        submitted &= render_stream_submit(s, &sc.f, &e) == RENDER_OK;
    }
    render_stream_stats stats;
    render_status st = render_stream_finish(s, &stats, &e);
    t_check(idle, "a new stream is not behind", "%s", what);
    t_check(submitted && st == RENDER_OK && stats.frames == NF,
            "with the smallest buffers every frame is accepted and rendered", "%s: %d frames; %s", what,
            stats.frames, e.msg);
    static uint8_t direct[NF][W * H * 3], decoded[NF + 1][W * H * 3];
    render_ctx *r = NULL;
    render_image img = {0};
    bool drawn = render_create(&r, &o.render, &e) == RENDER_OK && render_image_alloc(&img, W, H, &e) == RENDER_OK;
    for (int k = 0; k < NF && drawn; k++) {
        scene_free(&sc);
        scene_make(&sc, 0.25 * k);
        drawn = render_draw(r, &sc.f, &img, &e) == RENDER_OK;
        memcpy(direct[k], img.rgb, sizeof direct[k]);
    }
    render_image_free(&img);
    render_destroy(r);
    scene_free(&sc);
    t_check(drawn, "the frames are drawn directly for comparison", "%s", e.msg);
    int same = 0, present = 0;
    for (int k = 0; k < NF; k++) {
        char p[64];
        snprintf(p, sizeof p, "render_tight_%03d.png", k);
        render_image pi;
        if (image_read_png(p, &pi, NULL) == RENDER_OK) {
            present++;
            same += drawn && memcmp(pi.rgb, direct[k], sizeof direct[k]) == 0;
            render_image_free(&pi);
        }
        remove(p);
    }
    if (png)
        t_check(same == NF, "with the smallest buffers each PNG frame is its own frame", "%s: %d of %d",
                what, same, NF);
    else
        t_check(present == 0, "no PNG frames unless asked", "%d found", present);
    if (mp4) {
        int n = scene_ffmpeg_decode("render_tight.mp4", W, H, decoded[0], NF);
        int ordered = 0;
        for (int k = 0; k < n && k < NF && drawn; k++) { /* nearest drawn frame by squared error */
            int best = -1;
            double best_err = 0;
            for (int q = 0; q < NF; q++) {
                double err = 0;
                for (size_t i = 0; i < sizeof direct[q]; i++) {
                    double d = (double)decoded[k][i] - direct[q][i];
                    err += d * d;
                }
                if (best < 0 || err < best_err)
                    best = q, best_err = err;
            }
            ordered += best == k;
        }
        t_check(n == NF && ordered == NF, "with the smallest buffers the movie has every frame, in order",
                "%s: %d frames decoded, %d nearest to their own frame", what, n, ordered);
    }
    remove("render_tight.mp4");
}

/* Frames whose broken-bond lists grow, submitted with broken_kept: the stream draws each
 * from its own copy of the kept segments.  The caller's kept segments are garbage here, so
 * a stream that read them would draw other images than a renderer given the whole lists. */
static void test_stream_kept(void)
{
    enum { NF = 9, W = 96, H = 64 };
    render_error e = {0};
    render_stream *s = NULL;
    render_stream_options o = {.render = {.width = W, .height = H}, .png_pattern = "render_kept_%03d.png"};
    if (!t_check(render_stream_start(&s, &o, &e) == RENDER_OK, "a stream for kept broken bonds starts", "%s",
                 e.msg))
        return;
    scene sc;
    scene_make(&sc, 0);
    bool submitted = true, refused;
    size_t last = 0;
    for (int k = 0; k < NF; k++) {
        scene_free(&sc);
        scene_make(&sc, 0.25 * k);
        size_t n = 6 + 6 * (size_t)k; /* a prefix of the scene's 60 segments, growing */
        render_segment *given = malloc(n * sizeof *given);
        for (size_t q = 0; q < n; q++)
            given[q] = q < last ? (render_segment){NAN, 1e9f, -1e9f, NAN} : sc.broken[q];
        sc.f.broken = given;
        sc.f.n_broken = n;
        if (k == 4) { /* more kept than the last frame had: refused, the stream goes on */
            sc.f.broken_kept = last + 1;
            refused = render_stream_submit(s, &sc.f, &e) == RENDER_ARG;
            t_check(refused, "a frame keeping more broken bonds than the last one had is refused", "%s", e.msg);
            e = (render_error){0};
        }
        sc.f.broken_kept = last;
        submitted &= render_stream_submit(s, &sc.f, &e) == RENDER_OK;
        for (size_t q = 0; q < n; q++) /* the caller reuses its memory at once */
            given[q] = (render_segment){NAN, NAN, NAN, NAN};
        free(given);
        last = n;
    }
    render_stream_stats stats;
    render_status st = render_stream_finish(s, &stats, &e);
    t_check(submitted && st == RENDER_OK && stats.frames == NF, "frames with kept broken bonds are rendered",
            "%d frames; %s", stats.frames, e.msg);
    render_ctx *r = NULL;
    render_image img = {0};
    bool drawn = render_create(&r, &o.render, &e) == RENDER_OK && render_image_alloc(&img, W, H, &e) == RENDER_OK;
    int same = 0;
    for (int k = 0; k < NF && drawn; k++) {
        scene_free(&sc);
        scene_make(&sc, 0.25 * k);
        sc.f.n_broken = 6 + 6 * (size_t)k;
        drawn = render_draw(r, &sc.f, &img, &e) == RENDER_OK;
        char p[64];
        snprintf(p, sizeof p, "render_kept_%03d.png", k);
        render_image pi;
        if (drawn && image_read_png(p, &pi, NULL) == RENDER_OK) {
            same += memcmp(pi.rgb, img.rgb, (size_t)W * H * 3) == 0;
            render_image_free(&pi);
        }
        remove(p);
    }
    render_image_free(&img);
    render_destroy(r);
    scene_free(&sc);
    t_check(drawn && same == NF, "each frame with kept broken bonds equals the frame drawn with the whole list",
            "%d of %d; %s", same, NF, e.msg);
}

/* Frames held (render_stream_hold) until their range is known: none is drawn before the
 * release, not even with a queue of one frame and no room, and the stream is not behind for
 * them; each is drawn once released with the limits given then, the frames before and
 * after as submitted, all in order. */
static void test_stream_hold(void)
{
    enum { NF = 9, H0 = 2, H1 = 7, W = 96, H = 64 };
    render_error e = {0};
    render_stream *s = NULL;
    render_stream_options o = {.render = {.width = W, .height = H}, .queue = 1, .queue_mb = 1e-6,
                               .png_pattern = "render_hold_%03d.png"};
    if (!t_check(render_stream_start(&s, &o, &e) == RENDER_OK, "a stream that holds frames starts", "%s", e.msg))
        return;
    render_field fixed = {.limits = RENDER_LIMITS_FIXED, .vmin = -0.5e8, .vmax = 2e8, .show_range = true};
    scene sc;
    scene_make(&sc, 0);
    bool submitted = true, behind = false, early = false;
    for (int k = 0; k < NF; k++) {
        scene_free(&sc);
        scene_make(&sc, 0.25 * k);
        sc.f.field.limits = RENDER_LIMITS_ROBUST; /* what the run's frames have before the range */
        if (k == H0)
            render_stream_hold(s);
        submitted &= render_stream_submit(s, &sc.f, &e) == RENDER_OK;
        if (k == H1 - 1) {
            struct timespec ts = {0, 200000000}; /* time to draw, were it allowed */
            nanosleep(&ts, NULL);
            for (int q = H0; q < H1; q++) {
                char p[64];
                snprintf(p, sizeof p, "render_hold_%03d.png", q);
                FILE *fp = fopen(p, "rb");
                early |= fp != NULL;
                if (fp)
                    fclose(fp);
            }
            render_stream_release(s, &fixed);
        }
    }
    render_stream_stats stats;
    render_status st = render_stream_finish(s, &stats, &e);
    t_check(submitted && st == RENDER_OK && stats.frames == NF, "held frames are all drawn once released",
            "%d frames; %s", stats.frames, e.msg);
    t_check(!early, "no held frame is drawn before the release", "-");
    /* behind: a stream holding from its start, with room for one frame, is not behind for
     * the frames it holds */
    render_stream *sb = NULL;
    render_stream_options ob = o;
    ob.png_pattern = NULL; /* draws only */
    if (render_stream_start(&sb, &ob, &e) == RENDER_OK) {
        render_stream_hold(sb);
        for (int k = 0; k < 4; k++) {
            submitted &= render_stream_submit(sb, &sc.f, &e) == RENDER_OK;
            behind |= render_stream_behind(sb);
        }
        render_stream_release(sb, &fixed);
        render_stream_finish(sb, NULL, &e);
    }
    t_check(submitted && !behind, "a stream is not behind for frames it holds", "-");
    render_ctx *r = NULL;
    render_image img = {0};
    bool drawn = render_create(&r, &o.render, &e) == RENDER_OK && render_image_alloc(&img, W, H, &e) == RENDER_OK;
    int same = 0;
    for (int k = 0; k < NF && drawn; k++) {
        scene_free(&sc);
        scene_make(&sc, 0.25 * k);
        sc.f.field.limits = RENDER_LIMITS_ROBUST;
        if (k >= H0 && k < H1) {
            sc.f.field.limits = fixed.limits, sc.f.field.vmin = fixed.vmin, sc.f.field.vmax = fixed.vmax;
            sc.f.field.show_range = fixed.show_range;
        }
        drawn = render_draw(r, &sc.f, &img, &e) == RENDER_OK;
        char p[64];
        snprintf(p, sizeof p, "render_hold_%03d.png", k);
        render_image pi;
        if (drawn && image_read_png(p, &pi, NULL) == RENDER_OK) {
            same += memcmp(pi.rgb, img.rgb, (size_t)W * H * 3) == 0;
            render_image_free(&pi);
        }
        remove(p);
    }
    render_image_free(&img);
    render_destroy(r);
    scene_free(&sc);
    t_check(drawn && same == NF, "each frame is drawn in order, the held ones with the limits of the release",
            "%d of %d; %s", same, NF, e.msg);
}

/* The H.264 profile ffprobe reads from a movie ("" when it cannot). */
static void profile_of(const char *path, char *out, size_t cap)
{
    char cmd[800];
    snprintf(cmd, sizeof cmd, "ffprobe -v error -select_streams v:0 -show_entries stream=profile -of csv=p=0 '%s'",
             path);
    out[0] = '\0';
    FILE *p = popen(cmd, "r");
    if (p) {
        if (!fgets(out, (int)cap, p))
            out[0] = '\0';
        out[strcspn(out, "\n")] = '\0';
        pclose(p);
    }
}

/* crf 0 is x264's lossless mode (a valid value, so it must not turn into the default 20):
 * x264 then writes the High 4:4:4 Predictive profile, which a lossy crf never uses. */
static void test_crf_lossless(void)
{
    const int crfs[2] = {0, RENDER_CRF_DEFAULT};
    char prof[2][64];
    for (int k = 0; k < 2; k++) {
        char path[64];
        snprintf(path, sizeof path, "render_crf%d.mp4", crfs[k]);
        render_error e = {0};
        movie *m = NULL;
        movie_options mo = {.fps = 10, .crf = crfs[k]};
        render_status st = movie_open(&m, path, 64, 48, &mo, &e);
        uint8_t rgb[64 * 48 * 3];
        for (int f = 0; st == RENDER_OK && f < 3; f++) {
            for (size_t i = 0; i < sizeof rgb; i++)
                rgb[i] = (uint8_t)(i * 7 + (size_t)f * 31);
            st = movie_write(m, rgb, &e);
        }
        if (st == RENDER_OK)
            st = movie_close(m, &e);
        else
            movie_close(m, &(render_error){0});
        t_check(st == RENDER_OK, "a movie is written at the crf asked for", "crf %d: %s", crfs[k], e.msg);
        profile_of(path, prof[k], sizeof prof[k]);
        remove(path);
    }
    t_check(strstr(prof[0], "4:4:4 Predictive") != NULL, "render.crf 0 gives a lossless movie (x264's lossless profile)",
            "crf 0: '%s'", prof[0]);
    t_check(prof[1][0] && strstr(prof[1], "4:4:4 Predictive") == NULL, "the default crf 20 is lossy",
            "crf %d: '%s'", RENDER_CRF_DEFAULT, prof[1]);
}

static void test_stream_tight(void)
{
    stream_tight(true, true);
    stream_tight(true, false);
    stream_tight(false, true);
}

int main(int argc, char **argv)
{
    scene_pin_mesa_driver();
    test_movie_errors();
    test_crf_lossless();
    test_stream(RENDER_BACKEND_OSMESA);
    test_stream(RENDER_BACKEND_EGL);
    test_stream_tight();
    test_stream_kept();
    test_stream_hold();
    return t_done();
}
