/* testlib.h: the few checks every test program uses; each check names its property. */
#ifndef RUPERT_TESTLIB_H
#define RUPERT_TESTLIB_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

/* Records a check; prints "ok"/"FAIL" with the property's name and the numbers. */
bool t_check(bool ok, const char *property, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
/* |got - want| <= tol, printed with the error. */
bool t_close(double got, double want, double tol, const char *property);
/* Relative: |got - want| <= rtol |want|. */
bool t_rel(double got, double want, double rtol, const char *property);
/* Exit status for main: 0 when every check passed and at least one ran (a program that
 * checked nothing fails).  Removes the folders of t_tmpdir. */
int t_done(void);

/* A new folder /tmp/rupert-TAG-XXXXXX (in a static ring of 64), removed with its contents by
 * t_done unless RUPERT_KEEP_TMP is set; NULL, and a failed check, if it cannot be made. */
const char *t_tmpdir(const char *tag);

/* A deterministic generator for reproducible samples (splitmix64): t_seed sets its state,
 * t_rand_u64 gives the next 64 bits, t_rand_uniform a double in (0, 1). */
void t_seed(uint64_t s);
uint64_t t_rand_u64(void);
double t_rand_uniform(void);

/* A named part of a test program, which ctest runs by name. */
typedef struct t_case {
    const char *name;
    void (*run)(void);
} t_case;
/* main of a program of n parts: runs the part named argv[1] ("all" or none: every part);
 * an unknown name is a failed check.  Returns t_done(). */
int t_main(int argc, char **argv, const t_case *cases, int n);
/* True when the external tool `what` is there: the shell command `probe` exits 0.  When it
 * is not: under CI (environment CI=true), which installs every tool, a failed check; elsewhere
 * a printed "skip" line naming `skipped`, what goes unchecked. */
bool t_have_tool(const char *what, const char *probe, const char *skipped);
/* Path under the source tree, e.g. t_src("scenes/case2.yaml"), in a static buffer ring. */
const char *t_src(const char *rel);
/* Appends the source-tree file rel (e.g. "docs/scenes.md") to the text in buf (cap bytes),
 * keeping it NUL-terminated; a missing file adds nothing. */
void t_read_src(const char *rel, char *buf, size_t cap);
/* Runs a shell command (printed first, after "$ "): its exit status, 128 when a signal
 * ended it. */
int t_sh(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
/* The pages wholly inside [a, b) that are resident (mincore), into *res, and all such pages,
 * into *all; when mincore cannot tell, every page counts as resident. */
void t_resident(const void *a, const void *b, size_t *res, size_t *all);

#endif
