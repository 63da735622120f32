/* outfile.h: text files (tables, logs, summaries) written with their errors reported.
 * Implements docs/output.md. */
#ifndef RUPERT_OUTFILE_H
#define RUPERT_OUTFILE_H

#include "error.h"

#include <stdio.h>

/* path opened for writing text, or NULL with ERR_IO in e naming it and why. */
FILE *outfile_open(const char *path, err_t *e);
/* Closes f (NULL is fine) and fails with ERR_IO naming path when any write to it or the
 * close failed (ERR_DISK_FULL on a full disk): a short table is an error, never a silent
 * result, and the file is removed rather than left cut short. */
err_code outfile_close(FILE *f, const char *path, err_t *e);

/* Makes the folder path and every parent it lacks (mkdir -p); ERR_IO naming the folder
 * that could not be made, and why. */
err_code outfile_mkdirs(const char *path, err_t *e);

/* The mount point of the disk that holds path (the nearest existing folder of it), e.g.
 * "/" or "/mnt/scratch"; path itself when it cannot be told. */
void outfile_disk(const char *path, char *mount, size_t cap);
/* Bytes free for an unprivileged writer on the disk of path; -1 when unknown. */
long long outfile_disk_free(const char *path);
/* ERR_DISK_FULL in e: "the disk at MOUNT is full (N MB free): what". */
err_code outfile_disk_full(const char *path, err_t *e, const char *what);
/* A write failure that libraries report without its cause (cairo, libpng, libavformat):
 * when e holds one (ERR_IO, ERR_HDF5, ERR_PLOT, ERR_VIDEO) and the disk of path has less
 * than OUTFILE_DISK_LOW bytes free, e becomes ERR_DISK_FULL with the same message. */
#define OUTFILE_DISK_LOW (4LL << 20)
err_code outfile_disk_check(const char *path, err_t *e);

#endif
