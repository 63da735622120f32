/* report.h: what a command tells the terminal, on stderr: log lines ("rupert: ...") and a
 * progress bar with an ETA (redrawn in place on a terminal, a line every 5 s when stderr is
 * no terminal), both silenced by --quiet.  The command line and study/ report through it.
 * Implements README.md. */
#ifndef RUPERT_REPORT_H
#define RUPERT_REPORT_H

#include <stdbool.h>
#include <stdint.h>

/* Silences (true) or restores the log lines and the bar. */
void report_quiet(bool quiet);
/* Whether they are silenced. */
bool report_is_quiet(void);
/* One log line "rupert: ..." (the bar's line ended first). */
void report_log(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
/* Draws the bar for `stage` (done of total units); extra is text shown after it. */
void report_progress(const char *stage, int64_t done, int64_t total, const char *extra);
/* Ends the bar's line (call before printing anything else). */
void report_clear(void);

#endif
