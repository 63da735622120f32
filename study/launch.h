/* launch.h: the one way the orchestration runs a `rupert` command as a child process of this
 * very program (/proc/self/exe): each run gets exactly that command's semantics, its memory
 * back when it ends, and a failing run cannot take the others' results down.
 * Implements docs/paper.md and docs/accuracy.md, rupert sweep. */
#ifndef RUPERT_STUDY_LAUNCH_H
#define RUPERT_STUDY_LAUNCH_H

#include <stdbool.h>

#include "error.h"

/* How one child ended. */
typedef struct launch_result {
    int exit_status;  /* the child's exit status, or 128 + signal when a signal ended it */
    bool killed;      /* a signal ended it */
    bool interrupted; /* SIGINT or SIGTERM reached this process while the child ran */
    double wall_s;    /* wall time from start to end, s */
    double peak_MB;   /* the child's peak resident memory, MB */
    char error[512];  /* when exit_status != 0: the first error line the child wrote (without
                       * "rupert: "), else its last line */
    err_code code;    /* the id of that line ("error [ID]: ..."); without one, ERR_CLI for
                       * exit status 2 and ERR_INTERNAL for any other failure; ERR_OK for 0 */
} launch_result;

/* Runs `rupert ARGS...` (args: NULL-terminated, without the program name) with its standard
 * output and error into the file LOG, and waits for it.  SIGINT and SIGTERM that reach this
 * process while it waits are passed on to the child (a `rupert run` stops cleanly and
 * reports); this process notes them (res->interrupted) and goes on waiting.  ERR_IO when the log cannot be written or the child cannot be started. */
/* The text of res->error after its "error [ID]: ", or all of it. */
const char *launch_message(const launch_result *res);

err_code launch_run(const char *const *args, const char *log, launch_result *res, err_t *e);

#endif
