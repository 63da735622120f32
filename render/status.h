/* status.h: the renderer's internal helpers: its error record and its clocks.
 * Implements docs/rendering.md. */
#ifndef RUPERT_RENDER_STATUS_H
#define RUPERT_RENDER_STATUS_H

#include "render.h"

#include <time.h>

/* Clock c in ms: CLOCK_MONOTONIC (wall), CLOCK_PROCESS_CPUTIME_ID (the process's CPU, all
 * threads) or CLOCK_THREAD_CPUTIME_ID (this thread's). */
static inline double render_clock_ms(clockid_t c)
{
    struct timespec t;
    clock_gettime(c, &t);
    return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

/* Wall time in ms. */
static inline double render_now_ms(void) { return render_clock_ms(CLOCK_MONOTONIC); }

/* Sets e's code and message (when e is not NULL) and returns code, so that callers can
 * `return render_fail(e, RENDER_GL, "...")`. */
render_status render_fail(render_error *e, render_status code, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

/* Parts of render_draw, timed (ms summed over the renderer's frames): the bottom layer on
 * the CPU (field, broken-bond mask), the GL overlays (clearing the bottom layer's last
 * field, issuing the draws and waiting for llvmpipe), the readback, and the composite. */
enum { RENDER_PROF_FILL, RENDER_PROF_GL, RENDER_PROF_READBACK, RENDER_PROF_COMPOSITE,
       RENDER_PROF_PARTS };
void render_profile(const render_ctx *r, double ms[RENDER_PROF_PARTS]);

#endif
