/* memory.c: the peak resident memory of the process; shrinking a block. */
#include "memory.h"

#include <stdlib.h>
#include <sys/resource.h>

size_t memory_peak_bytes(void)
{
    struct rusage ru;
    if (getrusage(RUSAGE_SELF, &ru) != 0)
        return 0;
    return (size_t)ru.ru_maxrss * 1024u; /* kB on Linux */
}

void *memory_shrink(void *p, size_t bytes)
{
    if (!bytes)
        return p;
    void *q = realloc(p, bytes);
    return q ? q : p;
}
