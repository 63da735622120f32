/* clock.h: wall-clock time for timings and progress.
 * Implements docs/architecture.md, Modules. */
#ifndef RUPERT_CLOCK_H
#define RUPERT_CLOCK_H

/* Seconds on the monotonic clock (an arbitrary origin: use differences). */
double clock_seconds(void);

#endif
