/* outfile.h: text files (tables, logs, summaries) written with their errors reported.
 * Implements docs/output.md. */
#ifndef RUPERT_OUTFILE_H
#define RUPERT_OUTFILE_H

#include "error.h"

#include <stdio.h>

/* path opened for writing text, or NULL with ERR_IO in e naming it and why. */
FILE *outfile_open(const char *path, err_t *e);
/* Closes f (NULL is fine) and fails with ERR_IO naming path when any write to it or the
 * close failed (a full disk, say): a short table is an error, never a silent result. */
err_code outfile_close(FILE *f, const char *path, err_t *e);

#endif
