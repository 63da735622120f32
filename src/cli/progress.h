/* progress.h: a progress bar with an ETA on stderr, plain lines when stderr is no terminal.
 * Implements README.md. */
#ifndef RUPERT_PROGRESS_H
#define RUPERT_PROGRESS_H

#include <stdint.h>

/* Draws the bar for `stage` (done of total units); extra is text shown after it. */
void progress_update(const char *stage, int64_t done, int64_t total, const char *extra);
/* Ends the bar's line (call before printing anything else). */
void progress_clear(void);
/* Silences everything. */
void progress_quiet(int quiet);

#endif
