/* writer.c: run.h5's writer thread and its queue (writer.h). */
#define _GNU_SOURCE /* pthread_setname_np */
#include "writer.h"

#include <omp.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "clock.h"

typedef enum { JOB_BREAKS, JOB_SERIES, JOB_FLUSH, JOB_SNAPSHOT } job_kind;

typedef struct job {
    struct job *next;
    job_kind kind;
    size_t n, bytes; /* rows, and their bytes (0 for the others) */
    double V0;       /* a snapshot's budget reference */
    int threads;     /* its OpenMP threads */
    void *rows;
} job;

struct writer {
    snap_file *f;
    char path[1100];
    const material_props *mp;
    int threads;
    pthread_t thread;
    pthread_mutex_t lock;
    pthread_cond_t work, done; /* a job queued or the stop; a job done */
    job *head, *tail;
    bool running;         /* a job is under way */
    bool quit;
    bool snap_in_flight;  /* the frozen copy is queued or being written */
    size_t queued_bytes;  /* rows waiting */
    step_frozen fz;
    err_code rc;          /* the first failure */
    err_t err;
    writer_stats stats;
};

static err_code run_job(writer *w, job *j, err_t *e)
{
    switch (j->kind) {
    case JOB_BREAKS: return snap_append_breaks(w->f, j->rows, j->n, e);
    case JOB_SERIES: return snap_append_series(w->f, j->rows, j->n, e);
    case JOB_FLUSH: return snap_flush(w->f, e);
    case JOB_SNAPSHOT: return step_snapshot(&w->fz.st, w->mp, w->f, w->path, j->V0, e);
    }
    return ERR_OK;
}

static void *writer_main(void *arg)
{
    writer *w = arg;
    (void)pthread_setname_np(pthread_self(), "rupert-writer");
    pthread_mutex_lock(&w->lock);
    for (;;) {
        while (!w->head && !w->quit)
            pthread_cond_wait(&w->work, &w->lock);
        job *j = w->head;
        if (!j)
            break;
        w->head = j->next;
        if (!w->head)
            w->tail = NULL;
        w->running = true;
        /* After a failure the snapshots still queued are skipped, the rows still tried. */
        bool skip = w->rc && j->kind == JOB_SNAPSHOT;
        pthread_mutex_unlock(&w->lock);
        /* this thread's own parallel regions (the stresses, the chunks) */
        omp_set_num_threads(j->threads > 0 ? j->threads : w->threads);
        double t0 = clock_seconds();
        err_t ej = {0};
        err_code rc = skip ? ERR_OK : run_job(w, j, &ej);
        double dt = clock_seconds() - t0;
        pthread_mutex_lock(&w->lock);
        w->stats.seconds_busy += dt;
        if (rc && !w->rc)
            w->rc = rc, w->err = ej;
        w->queued_bytes -= j->bytes;
        if (j->kind == JOB_SNAPSHOT)
            w->snap_in_flight = false;
        w->running = false;
        pthread_cond_broadcast(&w->done);
        free(j->rows);
        free(j);
    }
    pthread_mutex_unlock(&w->lock);
    return NULL;
}

err_code writer_start(writer **out, snap_file *f, const char *path, const material_props *mp, int threads,
                      err_t *e)
{
    *out = NULL;
    writer *w = calloc(1, sizeof *w);
    if (!w)
        return err_set(e, ERR_NOMEM, "cannot allocate run.h5's writer");
    w->f = f, w->mp = mp, w->threads = threads > 0 ? threads : 1;
    snprintf(w->path, sizeof w->path, "%s", path);
    pthread_mutex_init(&w->lock, NULL);
    pthread_cond_init(&w->work, NULL);
    pthread_cond_init(&w->done, NULL);
    if (pthread_create(&w->thread, NULL, writer_main, w) != 0) {
        pthread_cond_destroy(&w->done);
        pthread_cond_destroy(&w->work);
        pthread_mutex_destroy(&w->lock);
        free(w);
        return err_set(e, ERR_INTERNAL, "cannot start run.h5's writer thread");
    }
    *out = w;
    return ERR_OK;
}

/* The first failure into e, under the lock. */
static err_code failed(writer *w, err_t *e)
{
    if (w->rc)
        *e = w->err;
    return w->rc;
}

/* Waits, under the lock, while cond holds (counted once per call). */
#define WAIT_WHILE(w, cond)                                                                \
    do {                                                                                   \
        if (cond) {                                                                        \
            double t0_ = clock_seconds();                                                  \
            while (cond)                                                                   \
                pthread_cond_wait(&(w)->done, &(w)->lock);                                 \
            (w)->stats.seconds_wait += clock_seconds() - t0_;                              \
            (w)->stats.waits++;                                                            \
        }                                                                                  \
    } while (0)

/* Queues j (freed here on failure). */
static err_code post(writer *w, job *j, err_t *e)
{
    pthread_mutex_lock(&w->lock);
    WAIT_WHILE(w, !w->rc && j->bytes && w->queued_bytes + j->bytes > WRITER_ROWS_MAX && w->queued_bytes > 0);
    err_code rc = failed(w, e);
    if (!rc) {
        w->queued_bytes += j->bytes;
        if (w->tail)
            w->tail->next = j;
        else
            w->head = j;
        w->tail = j;
        pthread_cond_signal(&w->work);
    }
    pthread_mutex_unlock(&w->lock);
    if (rc) {
        free(j->rows);
        free(j);
    }
    return rc;
}

static err_code post_rows(writer *w, job_kind kind, const void *r, size_t n, size_t size, err_t *e)
{
    job *j = calloc(1, sizeof *j);
    void *rows = n ? malloc(n * size) : NULL;
    if (!j || (n && !rows)) {
        free(j), free(rows);
        return err_set(e, ERR_NOMEM, "cannot queue %zu rows for run.h5", n);
    }
    if (n)
        memcpy(rows, r, n * size);
    j->kind = kind, j->n = n, j->bytes = n * size, j->rows = rows;
    return post(w, j, e);
}

err_code writer_breaks(writer *w, const break_rec *r, size_t n, err_t *e)
{
    return post_rows(w, JOB_BREAKS, r, n, sizeof *r, e);
}

err_code writer_series(writer *w, const series_rec *r, size_t n, err_t *e)
{
    return post_rows(w, JOB_SERIES, r, n, sizeof *r, e);
}

err_code writer_flush(writer *w, err_t *e) { return post_rows(w, JOB_FLUSH, NULL, 0, 0, e); }

err_code writer_snapshot(writer *w, const step_state *st, double V0, bool last, int cores, err_t *e)
{
    job *j = calloc(1, sizeof *j);
    if (!j)
        return err_set(e, ERR_NOMEM, "cannot queue a snapshot for run.h5");
    j->kind = JOB_SNAPSHOT, j->V0 = V0;
    j->threads = last && cores > w->threads ? cores : w->threads;
    pthread_mutex_lock(&w->lock);
    WAIT_WHILE(w, w->snap_in_flight); /* one snapshot in flight: the copy is free after it */
    err_code rc = failed(w, e);
    pthread_mutex_unlock(&w->lock);
    if (!rc) {
        double t0 = clock_seconds();
        rc = step_freeze(st, &w->fz, e); /* the writer does not touch the copy now */
        t0 = clock_seconds() - t0;
        pthread_mutex_lock(&w->lock);
        w->stats.seconds_copy += t0;
        w->stats.copy_bytes = step_frozen_bytes(st);
        pthread_mutex_unlock(&w->lock);
    }
    if (rc) {
        free(j);
        return rc;
    }
    pthread_mutex_lock(&w->lock);
    w->snap_in_flight = true;
    w->stats.snapshots++;
    pthread_mutex_unlock(&w->lock);
    rc = post(w, j, e);
    if (rc) { /* not queued after all */
        pthread_mutex_lock(&w->lock);
        w->snap_in_flight = false;
        pthread_mutex_unlock(&w->lock);
    }
    return rc;
}

err_code writer_drain(writer *w, err_t *e)
{
    pthread_mutex_lock(&w->lock);
    WAIT_WHILE(w, w->head || w->running);
    err_code rc = failed(w, e);
    pthread_mutex_unlock(&w->lock);
    return rc;
}

err_code writer_status(writer *w, err_t *e)
{
    pthread_mutex_lock(&w->lock);
    err_code rc = failed(w, e);
    pthread_mutex_unlock(&w->lock);
    return rc;
}

bool writer_busy(writer *w)
{
    pthread_mutex_lock(&w->lock);
    bool busy = w->head || w->running;
    pthread_mutex_unlock(&w->lock);
    return busy;
}

void writer_stop(writer *w, writer_stats *s)
{
    if (!w)
        return;
    err_t e = {0};
    writer_drain(w, &e);
    pthread_mutex_lock(&w->lock);
    w->quit = true;
    pthread_cond_signal(&w->work);
    pthread_mutex_unlock(&w->lock);
    pthread_join(w->thread, NULL);
    if (s)
        *s = w->stats;
    step_frozen_free(&w->fz);
    pthread_cond_destroy(&w->done);
    pthread_cond_destroy(&w->work);
    pthread_mutex_destroy(&w->lock);
    free(w);
}
