/* movie.c: the MP4 writer: RGB -> yuv420p (BT.709) -> libx264 -> mp4 muxer. */
#include "movie.h"
#include "status.h"

#include <libavcodec/avcodec.h>
#include <libavformat/avformat.h>
#include <libavutil/opt.h>
#include <libswscale/swscale.h>

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

struct movie {
    AVFormatContext *fmt;
    AVCodecContext *enc;
    AVStream *st;
    struct SwsContext *sws;
    AVFrame *frame;
    AVPacket *pkt;
    int width, height;       /* input size */
    long n;                  /* frames sent */
    bool header_written;
    char path[1024];
};

static render_status movie_fail(render_error *e, int averr, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
static render_status movie_fail(render_error *e, int averr, const char *fmt, ...)
{
    if (!e)
        return RENDER_VIDEO;
    va_list ap;
    va_start(ap, fmt);
    int k = vsnprintf(e->msg, sizeof e->msg, fmt, ap);
    va_end(ap);
    if (averr < 0 && k >= 0 && (size_t)k < sizeof e->msg) {
        char buf[AV_ERROR_MAX_STRING_SIZE];
        av_strerror(averr, buf, sizeof buf);
        snprintf(e->msg + k, sizeof e->msg - (size_t)k, ": %s", buf);
    }
    e->code = RENDER_VIDEO;
    return RENDER_VIDEO;
}

static void movie_free(movie *m)
{
    if (!m)
        return;
    if (m->fmt && !(m->fmt->oformat->flags & AVFMT_NOFILE) && m->fmt->pb)
        avio_closep(&m->fmt->pb);
    avformat_free_context(m->fmt);
    avcodec_free_context(&m->enc);
    sws_freeContext(m->sws);
    av_frame_free(&m->frame);
    av_packet_free(&m->pkt);
    free(m);
}

movie_options movie_defaults(const movie_options *o)
{
    movie_options d = o ? *o : (movie_options){0};
    d.fps = d.fps > 0 ? d.fps : 30;
    d.preset = d.preset ? d.preset : "ultrafast";
    return d; /* crf as given: 0 is lossless */
}

render_status movie_open(movie **out, const char *path, int width, int height,
                         const movie_options *o, render_error *e)
{
    *out = NULL;
    movie_options opt = movie_defaults(o);
    int fps = opt.fps, crf = opt.crf;
    const char *preset = opt.preset;
    int w = width & ~1, h = height & ~1;
    if (w < 2 || h < 2 || crf < 0 || crf > 51 || fps > 1000)
        return render_fail(e, RENDER_ARG, "movie %s: size %d x %d, fps %d, crf %d out of range", path, width,
                           height, fps, crf);
    av_log_set_level(AV_LOG_QUIET); /* the library prints nothing; errors come back in e */
    const AVCodec *codec = avcodec_find_encoder_by_name("libx264");
    if (!codec)
        return movie_fail(e, 0, "movie %s: libavcodec has no libx264 encoder", path);
    movie *m = calloc(1, sizeof *m);
    if (!m)
        return movie_fail(e, 0, "movie %s: out of memory", path);
    m->width = width;
    m->height = height;
    snprintf(m->path, sizeof m->path, "%s", path);
    int err = avformat_alloc_output_context2(&m->fmt, NULL, "mp4", path);
    if (err < 0 || !m->fmt) {
        movie_free(m);
        return movie_fail(e, err, "movie %s: cannot create the mp4 muxer", path);
    }
    m->st = avformat_new_stream(m->fmt, NULL);
    m->enc = avcodec_alloc_context3(codec);
    m->frame = av_frame_alloc();
    m->pkt = av_packet_alloc();
    if (!m->st || !m->enc || !m->frame || !m->pkt) {
        movie_free(m);
        return movie_fail(e, 0, "movie %s: out of memory", path);
    }
    AVCodecContext *c = m->enc;
    c->width = w;
    c->height = h;
    c->pix_fmt = AV_PIX_FMT_YUV420P;
    c->time_base = (AVRational){1, fps};
    c->framerate = (AVRational){fps, 1};
    c->gop_size = 2 * fps;
    c->thread_count = opt.threads;
    c->color_primaries = AVCOL_PRI_BT709;
    c->color_trc = AVCOL_TRC_BT709;
    c->colorspace = AVCOL_SPC_BT709;
    c->color_range = AVCOL_RANGE_MPEG;
    if (m->fmt->oformat->flags & AVFMT_GLOBALHEADER)
        c->flags |= AV_CODEC_FLAG_GLOBAL_HEADER;
    av_opt_set(c->priv_data, "preset", preset, 0);
    av_opt_set_int(c->priv_data, "crf", crf, 0);
    err = avcodec_open2(c, codec, NULL);
    if (err < 0) {
        movie_free(m);
        return movie_fail(e, err, "movie %s: cannot open libx264 (preset %s)", path, preset);
    }
    err = avcodec_parameters_from_context(m->st->codecpar, c);
    m->st->time_base = c->time_base;
    m->st->avg_frame_rate = c->framerate;
    if (err >= 0)
        err = avio_open(&m->fmt->pb, path, AVIO_FLAG_WRITE);
    if (err < 0) {
        movie_free(m);
        return movie_fail(e, err, "movie %s: cannot open for writing", path);
    }
    /* the index (moov) at the front, so that the movie plays while it downloads: the muxer
     * moves it there when the file is closed */
    AVDictionary *mux = NULL;
    av_dict_set(&mux, "movflags", "+faststart", 0);
    err = avformat_write_header(m->fmt, &mux);
    av_dict_free(&mux);
    if (err < 0) {
        movie_free(m);
        return movie_fail(e, err, "movie %s: cannot write the mp4 header", path);
    }
    m->header_written = true;

    m->frame->format = c->pix_fmt;
    m->frame->width = w;
    m->frame->height = h;
    m->frame->color_primaries = c->color_primaries;
    m->frame->color_trc = c->color_trc;
    m->frame->colorspace = c->colorspace;
    m->frame->color_range = c->color_range;
    err = av_frame_get_buffer(m->frame, 0);
    m->sws = sws_getContext(w, h, AV_PIX_FMT_RGB24, w, h, AV_PIX_FMT_YUV420P, SWS_AREA,
                            NULL, NULL, NULL);
    if (err < 0 || !m->sws) {
        movie_free(m);
        return movie_fail(e, err, "movie %s: cannot set up the colour conversion", path);
    }
    const int *coef = sws_getCoefficients(SWS_CS_ITU709);
    sws_setColorspaceDetails(m->sws, coef, 1, coef, 0, 0, 1 << 16, 1 << 16);
    *out = m;
    return RENDER_OK;
}

/* Sends frame (NULL: drain) and writes every packet the encoder returns. */
static render_status encode(movie *m, AVFrame *frame, render_error *e)
{
    int err = avcodec_send_frame(m->enc, frame);
    if (err < 0)
        return movie_fail(e, err, "movie: encoder refused a frame");
    for (;;) {
        err = avcodec_receive_packet(m->enc, m->pkt);
        if (err == AVERROR(EAGAIN) || err == AVERROR_EOF)
            return RENDER_OK;
        if (err < 0)
            return movie_fail(e, err, "movie: encoding failed");
        m->pkt->duration = 1; /* one frame, in the codec time base; libx264 leaves 0 */
        av_packet_rescale_ts(m->pkt, m->enc->time_base, m->st->time_base);
        m->pkt->stream_index = m->st->index;
        err = av_interleaved_write_frame(m->fmt, m->pkt);
        if (err < 0)
            return movie_fail(e, err, "movie: cannot write a packet");
    }
}

render_status movie_write(movie *m, const uint8_t *rgb, render_error *e)
{
    int err = av_frame_make_writable(m->frame);
    if (err < 0)
        return movie_fail(e, err, "movie: frame buffer");
    const uint8_t *src[1] = {rgb};
    const int stride[1] = {3 * m->width};
    sws_scale(m->sws, src, stride, 0, m->frame->height, m->frame->data, m->frame->linesize);
    m->frame->pts = m->n++;
    return encode(m, m->frame, e);
}

long movie_frames(const movie *m)
{
    return m->n;
}

render_status movie_close(movie *m, render_error *e)
{
    if (!m)
        return RENDER_OK;
    render_status st = encode(m, NULL, e);
    if (m->header_written) {
        int err = av_write_trailer(m->fmt);
        if (err < 0 && st == RENDER_OK)
            st = movie_fail(e, err, "movie %s: cannot write the mp4 trailer", m->path);
    }
    if (m->fmt && m->fmt->pb && m->fmt->pb->error < 0 && st == RENDER_OK)
        st = movie_fail(e, m->fmt->pb->error, "movie %s: a write failed", m->path);
    bool keep = st == RENDER_OK && m->n > 0;
    char path[sizeof m->path];
    memcpy(path, m->path, sizeof path);
    movie_free(m);
    /* A movie without frames, or without its index (the moov atom the trailer writes),
     * plays nowhere: it is removed rather than left behind. */
    if (!keep)
        unlink(path);
    return st;
}
