/* stream.c: render_stream_*: a render thread with a bounded queue of deep-copied frames,
 * and a writer thread that encodes the drawn frames into the movie and writes them as PNG. */
#define _GNU_SOURCE /* SCHED_IDLE */
#include "render.h"
#include "status.h"

#include "image.h"
#include "movie.h"

#include <limits.h>
#include <pthread.h>
#include <sched.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

typedef struct job {
    render_frame f;          /* every pointer points into mem */
    void *mem;
    size_t size;             /* bytes at mem */
} job;

/* Blocks of rendered jobs kept for the next copies: a frame is megabytes, and a fresh
 * allocation of that size costs the submitting thread page faults on every page. */
#define NSPARE 4

/* Images go round: the render thread draws one while the writer thread encodes others into
 * the movie, in drawing order, and writes their PNG files.  Drawn images wait in a buffer
 * of up to png_buffer_mb (NIMG_MAX images), allocated as needed.  While the caller lends
 * the stream a core to catch up with its queue (render_stream_behind), the writer leaves
 * that core to the drawing; it catches up later on the cores the caller leaves idle, at
 * the latest when the caller finishes the stream.  The render thread writes PNG files too
 * whenever it has nothing to draw, so that the two threads share the end.  A full buffer
 * holds the drawing back, and then the writer works whatever the queue. */
#define NIMG_MAX 512

typedef struct writer {
    pthread_t thread;
    pthread_mutex_t lock;
    pthread_cond_t changed;
    render_image img[NIMG_MAX];
    int nimg, cap;           /* images allocated; the most allowed */
    int width, height;
    bool busy[NIMG_MAX];     /* drawn, its movie frame or PNG file not yet done */
    bool movie_due[NIMG_MAX], png_due[NIMG_MAX]; /* not yet taken up by a thread */
    int pending[NIMG_MAX];   /* the image's tasks not yet done */
    int frame[NIMG_MAX];     /* frame number of a busy image */
    int order[NIMG_MAX], count; /* busy images in drawing order */
    bool behind;             /* the queue of frames to draw is behind (as the render thread
                                last saw it) */
    bool starved;            /* the render thread waits for a free image */
    bool closing;
    bool failed;
    render_status status;
    render_error err;
    movie *m;                /* NULL: no movie */
    const char *png_pattern; /* NULL: no PNG files */
    int png_level;
    int png_failed;          /* the lowest frame whose PNG failed; INT_MAX: none */
    int png_last;            /* the highest frame whose PNG was written */
    double png_ms, encode_ms, png_cpu_ms, encode_cpu_ms;
} writer;

struct render_stream {
    render_stream_options o;
    char *png_pattern, *mp4_path;
    pthread_t thread;
    pthread_mutex_t lock;
    pthread_cond_t not_empty, not_full, started;
    job *q;
    int cap, head, count;
    size_t bytes, max_bytes; /* held by the queued copies; the most they may hold */
    bool closing, ready, failed;
    render_status status;    /* first error of the thread */
    render_error err;
    render_stream_stats stats;
    bool holding;            /* render_stream_hold: the frames submitted since wait undrawn */
    int nheld;               /* ... the last nheld of the queue */
    size_t held_bytes;       /* ... and their bytes */
    void *spare[NSPARE];     /* free job blocks (under lock) */
    size_t spare_size[NSPARE];
    size_t submitted_broken; /* broken segments of the frame submitted last */
};

/* The render thread's copy of the broken-bond list: each job carries the segments past
 * its broken_kept, which extend the copy cut to broken_kept. */
typedef struct broken_list {
    render_segment *seg;
    size_t cap;
} broken_list;

/* Points the job's frame at the whole list: the kept part and the job's own segments. */
static bool join_broken(broken_list *b, render_frame *f)
{
    size_t add = f->n_broken - f->broken_kept;
    if (f->n_broken > b->cap) {
        size_t cap = b->cap ? b->cap : 4096;
        while (cap < f->n_broken)
            cap *= 2;
        render_segment *p = realloc(b->seg, cap * sizeof *p);
        if (!p)
            return false;
        b->seg = p, b->cap = cap;
    }
    if (add)
        memcpy(b->seg + f->broken_kept, f->broken, add * sizeof *b->seg);
    f->broken = b->seg;
    f->broken_kept = 0;
    return true;
}

static char *dup_str(const char *s)
{
    if (!s)
        return NULL;
    size_t n = strlen(s) + 1;
    char *d = malloc(n);
    if (d)
        memcpy(d, s, n);
    return d;
}

/* A block of at least n bytes: the largest spare one when it is big enough, else new. */
static void *take_block(render_stream *s, size_t n, size_t *size)
{
    void *mem = NULL;
    pthread_mutex_lock(&s->lock);
    int best = -1;
    for (int k = 0; k < NSPARE; k++)
        if (s->spare[k] && s->spare_size[k] >= n && (best < 0 || s->spare_size[k] > s->spare_size[best]))
            best = k;
    if (best >= 0) {
        mem = s->spare[best];
        *size = s->spare_size[best];
        s->spare[best] = NULL;
    }
    pthread_mutex_unlock(&s->lock);
    if (!mem) {
        n += n / 8; /* room for the next frames' growing broken-bond list */
        mem = malloc(n ? n : 1);
        *size = n;
    }
    return mem;
}

/* Keeps a block for later copies, or frees it (or the smallest kept) when all are kept. */
static void give_block(render_stream *s, void *mem, size_t size)
{
    pthread_mutex_lock(&s->lock);
    int slot = -1;
    for (int k = 0; k < NSPARE && slot < 0; k++)
        if (!s->spare[k])
            slot = k;
    if (slot < 0) {
        slot = 0;
        for (int k = 1; k < NSPARE; k++)
            if (s->spare_size[k] < s->spare_size[slot])
                slot = k;
        if (s->spare_size[slot] >= size) {
            pthread_mutex_unlock(&s->lock);
            free(mem);
            return;
        }
        free(s->spare[slot]);
    }
    s->spare[slot] = mem;
    s->spare_size[slot] = size;
    pthread_mutex_unlock(&s->lock);
}

/* One block holding copies of every array and string the frame points at. */
static render_status copy_frame(render_stream *s, const render_frame *f, job *j, render_error *e)
{
    size_t n = f->grid.cols > 0 && f->grid.rows > 0
                   ? (size_t)f->grid.cols * (size_t)f->grid.rows : 0;
    size_t ntr = f->strip.on && f->strip.ntraces > 0 && f->strip.start ? (size_t)f->strip.ntraces : 0;
    size_t npt = ntr ? f->strip.start[ntr] : 0;
    size_t sz[13] = {
        f->field.values ? n * sizeof(float) : 0, f->fragment_id ? n * sizeof(uint32_t) : 0,
        f->ux ? n * sizeof(float) : 0, f->uy ? n * sizeof(float) : 0,
        (f->n_broken - f->broken_kept) * sizeof(render_segment), f->n_breaking * sizeof(render_segment),
        f->n_bonds * sizeof(render_bond), f->n_labels * sizeof(render_label),
        ntr ? (ntr + 1) * sizeof(uint32_t) : 0, npt * sizeof(float), npt * sizeof(float), 3 * ntr,
        f->tracks ? f->n_tracks * sizeof(render_track) : 0};
    size_t lab = f->field.label ? strlen(f->field.label) + 1 : 0;
    size_t tit = f->title ? strlen(f->title) + 1 : 0;
    size_t total = lab + tit;
    for (int k = 0; k < 13; k++)
        total += (sz[k] + 15) & ~(size_t)15;
    size_t size = 0;
    char *mem = take_block(s, total, &size);
    if (!mem)
        return render_fail(e, RENDER_NOMEM, "render stream: out of memory copying a frame (%zu bytes)",
                    total);
    const void *src[13] = {f->field.values, f->fragment_id, f->ux, f->uy,
                           f->broken + f->broken_kept, f->breaking, f->bonds, f->labels,
                           f->strip.start, f->strip.tn, f->strip.v, f->strip.rgb, f->tracks};
    void *dst[13];
    char *p = mem;
    for (int k = 0; k < 13; k++) {
        dst[k] = sz[k] ? p : NULL;
        if (sz[k])
            memcpy(p, src[k], sz[k]);
        p += (sz[k] + 15) & ~(size_t)15;
    }
    j->f = *f;
    j->f.field.values = dst[0];
    j->f.fragment_id = dst[1];
    j->f.ux = dst[2];
    j->f.uy = dst[3];
    j->f.broken = dst[4];
    j->f.breaking = dst[5];
    j->f.bonds = dst[6];
    j->f.labels = dst[7];
    j->f.strip.start = dst[8];
    j->f.strip.tn = dst[9];
    j->f.strip.v = dst[10];
    j->f.strip.rgb = dst[11];
    j->f.strip.ntraces = (int)ntr;
    j->f.tracks = dst[12];
    j->f.n_tracks = f->tracks ? f->n_tracks : 0;
    if (lab) {
        memcpy(p, f->field.label, lab);
        j->f.field.label = p;
        p += lab;
    }
    if (tit) {
        memcpy(p, f->title, tit);
        j->f.title = p;
    }
    j->mem = mem;
    j->size = size;
    return RENDER_OK;
}

static void set_failed(render_stream *s, render_status st, const render_error *e)
{
    pthread_mutex_lock(&s->lock);
    if (!s->failed) {
        s->failed = true;
        s->status = st;
        s->err = *e;
    }
    pthread_cond_broadcast(&s->not_full);
    pthread_mutex_unlock(&s->lock);
}

/* The next task, under w->lock: the movie's next image when may_encode (the writer thread's
 * alone, so that the movie stays in order), else the oldest PNG file nobody has taken up.
 * Takes it up and returns the image, or -1 when there is none. */
static int writer_next(writer *w, bool may_encode, bool *encode)
{
    for (int i = 0; may_encode && i < w->count; i++)
        if (w->movie_due[w->order[i]]) {
            w->movie_due[w->order[i]] = false;
            *encode = true;
            return w->order[i];
        }
    for (int i = 0; i < w->count; i++)
        if (w->png_due[w->order[i]]) {
            w->png_due[w->order[i]] = false;
            *encode = false;
            return w->order[i];
        }
    return -1;
}

/* Does a task taken up by writer_next, outside the lock, and marks it done: the image goes
 * back to the free ones with its last task.  After a first error the tasks are dropped. */
static void writer_run(writer *w, int k, bool encode)
{
    pthread_mutex_lock(&w->lock);
    bool failed = w->failed;
    pthread_mutex_unlock(&w->lock);
    render_error e = {0};
    render_status st = RENDER_OK;
    double t0 = render_now_ms(), c0 = render_clock_ms(CLOCK_THREAD_CPUTIME_ID);
    if (!failed && encode)
        st = movie_write(w->m, w->img[k].rgb, &e);
    else if (!failed) {
        char path[1024];
        snprintf(path, sizeof path, w->png_pattern, w->frame[k]);
        st = image_write_png(path, &w->img[k], w->png_level, &e);
    }
    double ms = render_now_ms() - t0, cpu = render_clock_ms(CLOCK_THREAD_CPUTIME_ID) - c0;
    pthread_mutex_lock(&w->lock);
    if (!failed && !encode) {
        if (st != RENDER_OK && w->frame[k] < w->png_failed)
            w->png_failed = w->frame[k];
        else if (st == RENDER_OK && w->frame[k] > w->png_last)
            w->png_last = w->frame[k];
    }
    *(encode ? &w->encode_ms : &w->png_ms) += ms;
    *(encode ? &w->encode_cpu_ms : &w->png_cpu_ms) += cpu;
    if (st != RENDER_OK && !w->failed) {
        w->failed = true;
        w->status = st;
        w->err = e;
    }
    if (--w->pending[k] == 0) {
        w->busy[k] = false;
        int i = 0;
        while (w->order[i] != k)
            i++;
        w->count--;
        memmove(w->order + i, w->order + i + 1, (size_t)(w->count - i) * sizeof *w->order);
    }
    pthread_cond_broadcast(&w->changed);
    pthread_mutex_unlock(&w->lock);
}

static void *writer_main(void *arg)
{
    writer *w = arg;
    (void)pthread_setname_np(pthread_self(), "rupert-write");
    pthread_mutex_lock(&w->lock);
    for (;;) {
        bool encode = false;
        int k = w->closing || w->starved || !w->behind ? writer_next(w, w->m != NULL, &encode) : -1;
        if (k >= 0) {
            pthread_mutex_unlock(&w->lock);
            writer_run(w, k, encode);
            pthread_mutex_lock(&w->lock);
        } else if (w->closing && w->count == 0) {
            break;
        } else {
            pthread_cond_wait(&w->changed, &w->lock);
        }
    }
    pthread_mutex_unlock(&w->lock);
    return NULL;
}

/* The render thread's part of the writing when it has nothing to draw: one PNG file.
 * Returns whether there was one. */
static bool writer_help(writer *w)
{
    bool encode = false;
    pthread_mutex_lock(&w->lock);
    int k = writer_next(w, false, &encode);
    pthread_mutex_unlock(&w->lock);
    if (k >= 0)
        writer_run(w, k, encode);
    return k >= 0;
}

/* A free image: one that is not busy, else a new one while the buffer allows, else the
 * first the writer frees.  -1 when out of memory. */
static int writer_take(writer *w)
{
    pthread_mutex_lock(&w->lock);
    int k;
    for (;;) {
        for (k = 0; k < w->nimg && w->busy[k]; k++)
            ;
        if (k < w->nimg)
            break;
        if (w->nimg < w->cap) {
            if (render_image_alloc(&w->img[k], w->width, w->height, NULL) != RENDER_OK)
                k = -1;
            else
                w->nimg++;
            break;
        }
        w->starved = true;
        pthread_cond_broadcast(&w->changed);
        pthread_cond_wait(&w->changed, &w->lock);
    }
    w->starved = false;
    pthread_mutex_unlock(&w->lock);
    return k;
}

/* Hands image k over for writing as frame number frame, with whether the queue of frames
 * to draw is behind; returns the writer's first error. */
static render_status writer_give(writer *w, int k, int frame, bool behind, render_error *e)
{
    pthread_mutex_lock(&w->lock);
    w->busy[k] = true;
    w->movie_due[k] = w->m != NULL;
    w->png_due[k] = w->png_pattern != NULL;
    w->pending[k] = w->movie_due[k] + w->png_due[k];
    w->frame[k] = frame;
    w->order[w->count++] = k;
    w->behind = behind;
    render_status st = w->failed ? w->status : RENDER_OK;
    if (st != RENDER_OK)
        *e = w->err;
    pthread_cond_broadcast(&w->changed);
    pthread_mutex_unlock(&w->lock);
    return st;
}

bool render_stream_behind(render_stream *s)
{
    if (!s)
        return false;
    pthread_mutex_lock(&s->lock);
    /* held frames cannot be drawn yet: a core lent for them would wait */
    int count = s->count - s->nheld;
    size_t bytes = s->bytes - s->held_bytes;
    bool behind = 2 * count > s->cap || 2 * bytes > s->max_bytes;
    pthread_mutex_unlock(&s->lock);
    return behind;
}

static void *stream_main(void *arg)
{
    render_stream *s = arg;
    /* Lowest priority, before the renderer and the encoder start their threads (which
     * inherit it): the stream never preempts a caller's thread (an engine whose threads
     * meet at barriers loses far more to one preempted thread than the preempting one
     * gains).  It runs on the cores the caller leaves idle, which a caller watching
     * render_stream_behind lends it when it falls behind.  Failure leaves the normal
     * priority. */
    struct sched_param sp = {0};
    (void)pthread_setschedparam(pthread_self(), SCHED_IDLE, &sp);
    render_error e = {0};
    render_ctx *r = NULL;
    movie *m = NULL;
    writer w;
    memset(&w, 0, sizeof w);
    pthread_mutex_init(&w.lock, NULL);
    pthread_cond_init(&w.changed, NULL);
    bool writing = false;
    render_status st = render_create(&r, &s->o.render, &e);
    int wd = 0, ht = 0;
    if (st == RENDER_OK) {
        render_size(r, &wd, &ht);
        st = render_image_alloc(&w.img[0], wd, ht, &e);
        w.nimg = st == RENDER_OK;
        w.width = wd, w.height = ht;
        double n = s->o.png_buffer_mb * 1e6 / (3.0 * wd * ht);
        w.cap = n < 2 ? 2 : n > NIMG_MAX ? NIMG_MAX : (int)n;
    }
    if (st == RENDER_OK && s->mp4_path) {
        movie_options mo = {.fps = s->o.fps, .crf = s->o.crf, .preset = s->o.preset};
        st = movie_open(&m, s->mp4_path, wd, ht, &mo, &e);
    }
    w.m = m;
    w.png_pattern = s->png_pattern;
    w.png_failed = INT_MAX, w.png_last = -1;
    w.png_level = s->o.png_level;
    /* Named after the renderer and the encoder have started theirs, which keep the
     * caller's name: the stream's two threads apart in top -H and perf. */
    (void)pthread_setname_np(pthread_self(), "rupert-draw");
    if (st == RENDER_OK && (s->png_pattern || m)) {
        if (pthread_create(&w.thread, NULL, writer_main, &w) == 0)
            writing = true;
        else
            st = render_fail(&e, RENDER_THREAD, "render stream: cannot start the writer thread");
    }
    pthread_mutex_lock(&s->lock);
    s->ready = true;
    if (st != RENDER_OK) {
        s->failed = true;
        s->status = st;
        s->err = e;
    }
    pthread_cond_broadcast(&s->started);
    pthread_mutex_unlock(&s->lock);

    int frame = 0;
    broken_list broken = {0};
    for (;;) {
        pthread_mutex_lock(&s->lock);
        bool idle = s->count == s->nheld && !s->closing; /* nothing it may draw */
        pthread_mutex_unlock(&s->lock);
        if (idle && writing && writer_help(&w))
            continue;
        pthread_mutex_lock(&s->lock);
        while (s->count == s->nheld && !s->closing)
            pthread_cond_wait(&s->not_empty, &s->lock);
        if (s->count == 0) {
            pthread_mutex_unlock(&s->lock);
            break;
        }
        job j = s->q[s->head];
        s->head = (s->head + 1) % s->cap;
        if (s->count == s->nheld) /* closing while holding: drawn as they came */
            s->nheld--, s->held_bytes -= j.size;
        s->count--;
        s->bytes -= j.size;
        bool failed = s->failed, stopped = s->o.stop && *s->o.stop;
        pthread_cond_signal(&s->not_full);
        pthread_mutex_unlock(&s->lock);
        s->stats.dropped += stopped && !failed;
        if (!failed && !stopped) { /* after a failure or a stop the queue is drained without work */
            int k = writing ? writer_take(&w) : 0;
            double t0 = render_now_ms(), c0 = render_clock_ms(CLOCK_THREAD_CPUTIME_ID);
            st = k < 0 ? render_fail(&e, RENDER_NOMEM, "render stream: out of memory for a frame's image")
                 : !join_broken(&broken, &j.f) ? render_fail(&e, RENDER_NOMEM, "render stream: out of memory "
                                                             "for %zu broken bonds", j.f.n_broken)
                                               : render_draw(r, &j.f, &w.img[k], &e);
            s->stats.render_ms += render_now_ms() - t0;
            s->stats.render_cpu_ms += render_clock_ms(CLOCK_THREAD_CPUTIME_ID) - c0;
            if (st == RENDER_OK && writing)
                st = writer_give(&w, k, frame, render_stream_behind(s), &e);
            if (st == RENDER_OK)
                s->stats.frames++;
            else
                set_failed(s, st, &e);
            frame++;
        }
        give_block(s, j.mem, j.size);
    }
    if (writing) {
        pthread_mutex_lock(&w.lock);
        w.closing = true;
        pthread_cond_broadcast(&w.changed);
        pthread_mutex_unlock(&w.lock);
        while (writer_help(&w))
            ;
        pthread_join(w.thread, NULL);
        /* PNGs are written by several threads at once: one that failed may have a later one
         * beside it that did not.  Those go, so that frames/ holds frames 0..n-1 without a
         * gap, as a run that stops at its first failure would leave it. */
        for (int f = w.png_failed; w.png_failed != INT_MAX && f < w.png_last; f++) { /* INT_MAX: none failed */
            char path[1024];
            snprintf(path, sizeof path, w.png_pattern, f + 1);
            unlink(path);
        }
        s->stats.png_ms = w.png_ms;
        s->stats.encode_ms = w.encode_ms;
        s->stats.png_cpu_ms = w.png_cpu_ms;
        s->stats.encode_cpu_ms = w.encode_cpu_ms;
        if (w.failed)
            set_failed(s, w.status, &w.err);
    }
    if (m) {
        double t0 = render_now_ms(), c0 = render_clock_ms(CLOCK_THREAD_CPUTIME_ID);
        st = movie_close(m, &e);
        s->stats.encode_ms += render_now_ms() - t0;
        s->stats.encode_cpu_ms += render_clock_ms(CLOCK_THREAD_CPUTIME_ID) - c0;
        if (st != RENDER_OK)
            set_failed(s, st, &e);
    }
    for (int k = 0; k < w.nimg; k++)
        render_image_free(&w.img[k]);
    pthread_mutex_destroy(&w.lock);
    pthread_cond_destroy(&w.changed);
    render_destroy(r);
    free(broken.seg);
    return NULL;
}

static void stream_free(render_stream *s)
{
    for (int k = 0; k < NSPARE; k++)
        free(s->spare[k]);
    pthread_mutex_destroy(&s->lock);
    pthread_cond_destroy(&s->not_empty);
    pthread_cond_destroy(&s->not_full);
    pthread_cond_destroy(&s->started);
    free(s->png_pattern);
    free(s->mp4_path);
    free(s->q);
    free(s);
}

render_stream_options render_stream_defaults(const render_stream_options *o)
{
    render_stream_options d = *o;
    d.queue = d.queue > 0 ? d.queue : 1024;
    d.queue_mb = d.queue_mb > 0 ? d.queue_mb : RENDER_QUEUE_MB;
    d.png_level = d.png_level > 0 ? d.png_level : RENDER_PNG_FRAME_LEVEL;
    d.png_buffer_mb = d.png_buffer_mb > 0 ? d.png_buffer_mb : 256;
    d.fps = d.fps > 0 ? d.fps : 30;
    d.preset = d.preset ? d.preset : "ultrafast";
    return d; /* crf as given: 0 is lossless */
}

render_status render_stream_start(render_stream **out, const render_stream_options *o,
                                  render_error *e)
{
    *out = NULL;
    if (!o)
        return render_fail(e, RENDER_ARG, "render stream: no options");
    render_stream *s = calloc(1, sizeof *s);
    if (!s)
        return render_fail(e, RENDER_NOMEM, "render stream: out of memory");
    s->o = render_stream_defaults(o);
    s->cap = s->o.queue;
    s->max_bytes = (size_t)(s->o.queue_mb * 1e6);
    s->q = calloc((size_t)s->cap, sizeof *s->q);
    s->png_pattern = dup_str(o->png_pattern);
    s->mp4_path = dup_str(o->mp4_path);
    s->o.png_pattern = s->png_pattern;
    s->o.mp4_path = s->mp4_path;
    pthread_mutex_init(&s->lock, NULL);
    pthread_cond_init(&s->not_empty, NULL);
    pthread_cond_init(&s->not_full, NULL);
    pthread_cond_init(&s->started, NULL);
    char *font = dup_str(o->render.font_path), *shaders = dup_str(o->render.shader_dir);
    s->o.render.font_path = font;
    s->o.render.shader_dir = shaders;
    if (!s->q || (o->png_pattern && !s->png_pattern) || (o->mp4_path && !s->mp4_path) ||
        (o->render.font_path && !font) || (o->render.shader_dir && !shaders)) {
        free(font);
        free(shaders);
        stream_free(s);
        return render_fail(e, RENDER_NOMEM, "render stream: out of memory");
    }
    if (pthread_create(&s->thread, NULL, stream_main, s) != 0) {
        free(font);
        free(shaders);
        stream_free(s);
        return render_fail(e, RENDER_THREAD, "render stream: cannot start the render thread");
    }
    pthread_mutex_lock(&s->lock);
    while (!s->ready)
        pthread_cond_wait(&s->started, &s->lock);
    bool failed = s->failed;
    pthread_mutex_unlock(&s->lock);
    if (failed) {
        render_status st = s->status;
        if (e)
            *e = s->err;
        pthread_mutex_lock(&s->lock);
        s->closing = true;
        pthread_cond_signal(&s->not_empty);
        pthread_mutex_unlock(&s->lock);
        pthread_join(s->thread, NULL);
        free(font);
        free(shaders);
        stream_free(s);
        return st;
    }
    *out = s;
    return RENDER_OK;
}

render_status render_stream_submit(render_stream *s, const render_frame *f, render_error *e)
{
    if (!s || !f)
        return render_fail(e, RENDER_ARG, "render stream: NULL stream or frame");
    if (f->broken_kept > f->n_broken || f->broken_kept > s->submitted_broken)
        return render_fail(e, RENDER_ARG,
                           "render stream: %zu broken bonds kept from the last frame, which had %zu "
                           "(this one has %zu)", f->broken_kept, s->submitted_broken, f->n_broken);
    job j;
    render_status st = copy_frame(s, f, &j, e);
    if (st != RENDER_OK)
        return st;
    double t0 = render_now_ms();
    pthread_mutex_lock(&s->lock);
    /* a held frame never waits (the frames before it drain, and it would be kept anyway);
     * the queue grows for it */
    while (!s->holding && (s->count == s->cap || (s->count > 0 && s->bytes + j.size > s->max_bytes)) &&
           !s->failed)
        pthread_cond_wait(&s->not_full, &s->lock);
    if (s->count == s->cap && !s->failed) {
        job *q = malloc(2 * (size_t)s->cap * sizeof *q);
        if (!q) {
            pthread_mutex_unlock(&s->lock);
            give_block(s, j.mem, j.size);
            return render_fail(e, RENDER_NOMEM, "render stream: out of memory holding %d frames", s->count);
        }
        for (int k = 0; k < s->count; k++)
            q[k] = s->q[(s->head + k) % s->cap];
        free(s->q);
        s->q = q, s->head = 0, s->cap *= 2;
    }
    if (s->failed) {
        st = s->status;
        if (e)
            *e = s->err;
        pthread_mutex_unlock(&s->lock);
        give_block(s, j.mem, j.size);
        return st;
    }
    s->q[(s->head + s->count) % s->cap] = j;
    s->count++;
    s->bytes += j.size;
    if (s->holding)
        s->nheld++, s->held_bytes += j.size;
    s->submitted_broken = f->n_broken;
    s->stats.submit_wait_ms += render_now_ms() - t0;
    pthread_cond_signal(&s->not_empty);
    pthread_mutex_unlock(&s->lock);
    return RENDER_OK;
}

void render_stream_hold(render_stream *s)
{
    if (!s)
        return;
    pthread_mutex_lock(&s->lock);
    s->holding = true;
    pthread_mutex_unlock(&s->lock);
}

void render_stream_release(render_stream *s, const render_field *fd)
{
    if (!s)
        return;
    pthread_mutex_lock(&s->lock);
    for (int k = s->count - s->nheld; k < s->count; k++) {
        render_field *f = &s->q[(s->head + k) % s->cap].f.field;
        f->limits = fd->limits, f->vmin = fd->vmin, f->vmax = fd->vmax;
        f->symlog = fd->symlog, f->show_range = fd->show_range;
    }
    s->holding = false;
    s->nheld = 0, s->held_bytes = 0;
    pthread_cond_signal(&s->not_empty);
    pthread_mutex_unlock(&s->lock);
}

render_status render_stream_finish(render_stream *s, render_stream_stats *stats,
                                   render_error *e)
{
    if (!s)
        return RENDER_OK;
    pthread_mutex_lock(&s->lock);
    s->closing = true;
    pthread_cond_signal(&s->not_empty);
    pthread_mutex_unlock(&s->lock);
    pthread_join(s->thread, NULL);
    render_status st = s->failed ? s->status : RENDER_OK;
    if (st != RENDER_OK && e)
        *e = s->err;
    if (stats)
        *stats = s->stats;
    free((char *)s->o.render.font_path);
    free((char *)s->o.render.shader_dir);
    stream_free(s);
    return st;
}
