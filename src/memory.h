/* memory.h: the process's peak resident memory, for summary.json and the benchmarks, and the
 * spare capacity of an array given back.  Implements docs/performance.md, Memory per node. */
#ifndef RUPERT_MEMORY_H
#define RUPERT_MEMORY_H

#include <stddef.h>

/* The largest resident set of this process so far, bytes (getrusage's ru_maxrss). */
size_t memory_peak_bytes(void);

/* realloc(p, bytes) that never loses p: the block p (malloc'ed, or NULL for a new one) cut
 * or grown to `bytes` bytes, or p itself, unchanged, when realloc fails or bytes is 0. */
void *memory_shrink(void *p, size_t bytes);

#endif
