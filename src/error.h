/* error.h: the error record every engine call fills, with stable ids.
 * Implements docs/scenes.md, Errors. */
#ifndef RUPERT_ERROR_H
#define RUPERT_ERROR_H

#include <stdarg.h>

/* X(id, exit status, short description).  Exit status 2: bad input, 1: run-time failure.
 * Tests assert the id, never the message text. */
#define ERR_LIST(X)                                                                 \
    X(OK, 0, "no error")                                                           \
    X(CLI, 2, "bad command line")                                                  \
    X(SCENE_IO, 2, "cannot read the scene file")                                   \
    X(SCENE_SYNTAX, 2, "the scene is not valid YAML")                              \
    X(SCENE_STRUCTURE, 2, "a section is not a mapping, or a list is not a list")   \
    X(SCENE_UNKNOWN_KEY, 2, "unknown key")                                         \
    X(SCENE_DUPLICATE_KEY, 2, "key given twice")                                   \
    X(SCENE_TYPE, 2, "value of the wrong type")                                    \
    X(SCENE_MISSING, 2, "required value missing")                                  \
    X(SCENE_RANGE, 2, "value out of range")                                        \
    X(SCENE_CHOICE, 2, "value is not one of the allowed words")                    \
    X(SCENE_UNSTABLE_NETWORK, 2, "material gives k_t < 0: the network is unstable")\
    X(SCENE_HOLE_TOO_LARGE, 2, "the hole does not fit in the plate")               \
    X(SCENE_TOO_LARGE, 2, "the lattice needs more memory than the machine has")    \
    X(SCENE_INCONSISTENT, 2, "values that contradict each other")                  \
    X(SCENE_SET, 2, "bad --set override")                                          \
    X(EPS_B_TOO_LOW, 2, "breaking strain at or below the static bond strain")      \
    X(DT_UNSTABLE, 2, "time step beyond the Verlet stability limit")               \
    X(OUTPUT_EXISTS, 2, "output folder exists and is not empty")                   \
    X(OUTPUT_FOREIGN, 2, "output folder holds files no rupert run wrote")          \
    X(OUTPUT_BUSY, 2, "another run holds the output folder")                      \
    X(RESTART, 2, "bad restart point")                                             \
    X(DECOMPOSE, 2, "the scene cannot be split over this many MPI ranks")          \
    X(NOMEM, 1, "out of memory")                                                   \
    X(IO, 1, "file input/output failed")                                           \
    X(DISK_FULL, 1, "no space left on the disk of an output")                      \
    X(HDF5, 1, "HDF5 call failed")                                                 \
    X(SOLVE, 1, "static solver did not converge")                                  \
    X(NONFINITE, 1, "a field became NaN or infinite")                              \
    X(INTERRUPTED, 1, "interrupted")                                               \
    X(GL, 1, "OpenGL / renderer failure")                                          \
    X(VIDEO, 1, "video encoding failure")                                          \
    X(PLOT, 1, "plotting failure")                                                 \
    X(RANKS, 1, "another rank of the MPI run failed, or the ranks disagreed")     \
    X(INTERNAL, 1, "internal error")

typedef enum err_code {
#define ERR_ENUM(id, status, text) ERR_##id,
    ERR_LIST(ERR_ENUM)
#undef ERR_ENUM
    ERR_COUNT
} err_code;

/* Filled by the library, read by main.  For scene errors file, line and key say where. */
typedef struct err_t {
    err_code code;
    char file[512];   /* scene file, or "--set"; empty when not about a file */
    int line;         /* 1-based line in file, 0 when unknown */
    char key[128];    /* dotted key path, e.g. "material.nu"; empty when not about a key */
    char msg[1024];   /* what was wrong and what was expected */
} err_t;

/* Set code and message; returns code so callers can `return err_set(...)`. */
err_code err_set(err_t *e, err_code code, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
/* Same, with the scene location. */
err_code err_set_at(err_t *e, err_code code, const char *file, int line, const char *key,
                    const char *fmt, ...) __attribute__((format(printf, 6, 7)));
err_code err_vset_at(err_t *e, err_code code, const char *file, int line, const char *key,
                     const char *fmt, va_list ap);
/* Stable identifier, e.g. "SCENE_RANGE". */
const char *err_name(err_code code);
/* The process exit status that belongs to the code (0, 1 or 2). */
int err_exit_status(err_code code);
/* Writes "file:line: key: message" (parts that are empty are left out) to buf. */
void err_format(const err_t *e, char *buf, unsigned long size);

#endif
