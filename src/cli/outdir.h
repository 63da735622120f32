/* outdir.h: a run's output folder: the manifest of what rupert wrote into it, --force that
 * removes that and nothing else, and the lock that keeps a second run out.  Implements
 * docs/output.md, The output folder: its manifest and its lock, and Crash safety, restarts,
 * overwriting.
 *
 * The manifest, DIR/.rupert-manifest, lists every file and folder this program wrote into
 * DIR, one path relative to DIR a line (folders end in '/').  It is rewritten as the run
 * goes (about every two seconds and at every stage's end), so a run that is killed leaves
 * one that lists all but its last files.  Nothing in DIR that the manifest does not list is
 * ever removed or overwritten; no symbolic link in DIR is followed.  DIR itself may be a
 * symbolic link to a folder: rupert then works in the folder it points to and leaves the
 * link alone. */
#ifndef RUPERT_OUTDIR_H
#define RUPERT_OUTDIR_H

#include <stdbool.h>
#include <stddef.h>

#include "error.h"

#define OUTDIR_MANIFEST ".rupert-manifest"
#define OUTDIR_LOCK ".rupert-lock"
/* The longest output folder path accepted (bytes, as given and as resolved): every file
 * path under it fits the program's buffers.  A longer --out is refused, never cut. */
#define OUTDIR_PATH_MAX 800

typedef enum outdir_mode {
    OUTDIR_NEW,      /* a new run: the folder is absent or empty */
    OUTDIR_FORCE,    /* a new run that may replace an earlier one: absent, empty, or holding
                      * only what an earlier run's manifest lists, which is removed */
    OUTDIR_CONTINUE, /* continue the run in the folder: its files are kept and added to */
    OUTDIR_ADD       /* add to a run folder (rupert analyze) */
} outdir_mode;

typedef struct outdir_opts {
    outdir_mode mode;
    const char *scene; /* the scene file being run: never inside the folder under --force
                        * (NULL: no check) */
} outdir_opts;

typedef struct outdir {
    char *path;          /* the folder as given */
    outdir_mode mode;
    bool created;        /* this process made the folder */
    char *made[16];      /* the folders it made, outermost first */
    int nmade;
    int lock_fd;         /* the held lock, -1 when none */
    bool lock_made;      /* this process made the lock file */
    bool reserve_spent;  /* the lock file's reserve was given to the manifest */
    bool began;          /* outdir_begin ran: the folder holds this run's files */
    char **pre;          /* entries there before this process wrote (sorted), never listed */
    size_t npre;
    char **own;          /* what the manifest lists (sorted) */
    size_t nown;
    double last_note;    /* clock_seconds of the last manifest write */
} outdir;

/* Whether the folder may take the run, without writing anything: ERR_OUTPUT_EXISTS for a
 * folder that holds an earlier run (NEW) or files no manifest lists (NEW, FORCE), ERR_CLI
 * for a path that is too long, the working folder or one holding it (FORCE), or a folder
 * holding the scene (FORCE), ERR_RESTART when CONTINUE finds no run folder. */
err_code outdir_check(const char *path, const outdir_opts *o, err_t *e);

/* Creates the folder if absent and takes its lock (a second run is refused at once with
 * ERR_OUTPUT_BUSY naming the holder's pid), then checks it again under the lock.  Nothing
 * is removed yet.  On success d owns the lock; on error nothing is left of what it made. */
err_code outdir_open(outdir *d, const char *path, const outdir_opts *o, err_t *e);

/* The run writes its first file: under FORCE the earlier run's files (those its manifest
 * lists, and nothing else) are removed; then the manifest is written. */
err_code outdir_begin(outdir *d, err_t *e);

/* Rescans the folder and rewrites the manifest with what appeared since outdir_open; when
 * now is false, only if the last write is two seconds old. */
err_code outdir_note(outdir *d, bool now, err_t *e);

/* Ends d: with keep, the manifest is written a last time; the lock is released and its file
 * removed.  Without keep (a refused run, before outdir_begin) the folder is left as it was:
 * the lock file goes, and the folder too when this process made it. */
err_code outdir_close(outdir *d, bool keep, err_t *e);

/* A command that adds to a run folder (rupert analyze, rupert render) tracks it: the folder's
 * lock is taken (ERR_OUTPUT_BUSY while a run holds it), and at outdir_track_end what the
 * command added is listed in the manifest and the lock released. */
err_code outdir_track(const char *dir, err_t *e);
void outdir_track_end(void);

#endif
