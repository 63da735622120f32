/* memory.c: the peak resident memory of the process. */
#include "memory.h"

#include <sys/resource.h>

size_t memory_peak_bytes(void)
{
    struct rusage ru;
    if (getrusage(RUSAGE_SELF, &ru) != 0)
        return 0;
    return (size_t)ru.ru_maxrss * 1024u; /* kB on Linux */
}
