/* outfile.c: text files written with their errors reported. */
#include "outfile.h"

#include <errno.h>
#include <stdbool.h>
#include <string.h>

FILE *outfile_open(const char *path, err_t *e)
{
    FILE *f = fopen(path, "w");
    if (!f)
        err_set(e, ERR_IO, "cannot write %s: %s", path, strerror(errno));
    return f;
}

err_code outfile_close(FILE *f, const char *path, err_t *e)
{
    if (!f)
        return ERR_OK;
    bool failed = ferror(f) != 0;
    errno = 0;
    bool closed = fclose(f) == 0; /* flushes the rest, which fails again on a full disk */
    if (failed || !closed)
        return err_set(e, ERR_IO, "cannot write %s: %s", path,
                       errno ? strerror(errno) : "a write failed");
    return ERR_OK;
}
