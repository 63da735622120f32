/* writer.h: run.h5's writer thread, on one rank: the snapshots (their stresses, their
 * compression, their writes), the break and series rows and the flushes of the dynamic stage
 * are done by one thread beside the time loop, in the order the loop gives them
 * (docs/output.md, The writer thread).
 *
 * The loop's thread copies what a snapshot reads (step_freeze: 68 B a node under
 * crack_faces: study) and goes on stepping; at most one snapshot is in flight, so a snapshot
 * due while the previous one is still written waits for it, and so does a table row beyond
 * WRITER_ROWS_MAX bytes queued.  While the writer lives it alone uses the file; HDF5 itself
 * is entered by one thread at a time in any case (snap.c's lock).
 *
 * A failure of the writer (a full disk, an HDF5 error) is kept, the first one, with its
 * message: every call after it returns it, and the writer skips the snapshots still queued
 * (the rows and flushes it still tries, as a failed run's last flush does).  A failed
 * snapshot is removed from the file (step_snapshot), so every snapshot left is whole. */
#ifndef RUPERT_WRITER_H
#define RUPERT_WRITER_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "error.h"
#include "snap.h"
#include "step.h"

/* Bytes of table rows that may wait in the queue before the caller waits for the writer. */
#define WRITER_ROWS_MAX (16u << 20)

typedef struct writer writer;

typedef struct writer_stats {
    double seconds_busy;  /* the writer thread's time on its jobs, s */
    double seconds_wait;  /* the caller's time waiting for it: a snapshot in flight, the
                           * queue's bound, writer_drain; s */
    int64_t waits;        /* how many of the caller's calls waited */
    double seconds_copy;  /* the caller's time copying states (step_freeze), s */
    int64_t snapshots;    /* snapshots handed to it */
    size_t copy_bytes;    /* bytes of one snapshot's copy */
} writer_stats;

/* Starts the thread, which writes into f (run.h5 at path, rank 0 of one rank) from now on,
 * the stresses from mp, with `threads` OpenMP threads of its own.  Until writer_stop the
 * caller goes through the writer for every write to f. */
err_code writer_start(writer **w, snap_file *f, const char *path, const material_props *mp, int threads,
                      err_t *e);
/* Queue a copy of n rows (snap_append_breaks, snap_append_series) or a flush (snap_flush). */
err_code writer_breaks(writer *w, const break_rec *r, size_t n, err_t *e);
err_code writer_series(writer *w, const series_rec *r, size_t n, err_t *e);
err_code writer_flush(writer *w, err_t *e);
/* The snapshot of st now (step_snapshot with budget reference V0): waits for the snapshot in
 * flight, copies st and queues it.  last: the caller only waits for it from now on (the
 * stage's last snapshot), so the writer compresses it on `cores` threads. */
err_code writer_snapshot(writer *w, const step_state *st, double V0, bool last, int cores, err_t *e);
/* Waits until every queued job is done; the writer's first failure, or ERR_OK. */
err_code writer_drain(writer *w, err_t *e);
/* The writer's first failure so far (ERR_OK: none), without waiting. */
err_code writer_status(writer *w, err_t *e);
/* Whether it has work queued or under way. */
bool writer_busy(writer *w);
/* Drains, ends the thread and frees it (NULL is a no-op); *s (may be NULL) gets its figures. */
void writer_stop(writer *w, writer_stats *s);

#endif
