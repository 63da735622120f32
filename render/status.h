/* status.h: the renderer's internal helper for filling its error record. */
#ifndef RUPERT_RENDER_STATUS_H
#define RUPERT_RENDER_STATUS_H

#include "render.h"

/* Sets e's code and message (when e is not NULL) and returns code, so that callers can
 * `return render_fail(e, RENDER_GL, "...")`. */
render_status render_fail(render_error *e, render_status code, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

#endif
