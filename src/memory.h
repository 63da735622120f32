/* memory.h: the process's peak resident memory, for summary.json and the benchmarks.
 * Implements docs/performance.md, Memory per node. */
#ifndef RUPERT_MEMORY_H
#define RUPERT_MEMORY_H

#include <stddef.h>

/* The largest resident set of this process so far, bytes (getrusage's ru_maxrss). */
size_t memory_peak_bytes(void);

#endif
