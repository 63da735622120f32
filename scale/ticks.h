/* ticks.h: where the ticks of an axis or a colour bar go, for the figure panels (plot/) and
 * the frames' colour bar (render/) alike (docs/plotting.md, Axes).  Linear ticks are
 * k * m * 10^e with m in {1, 2, 5}, the smallest step that gives at most max_ticks ticks;
 * each value is formed as an integer times or over an exact power of ten, so 3 * 0.1 comes
 * out as the double nearest 0.3 rather than 0.30000000000000004.  Log axes get decades (every
 * stride-th when there are many), or 1-2-5 x 10^k under two decades. */
#ifndef RUPERT_TICKS_H
#define RUPERT_TICKS_H

#include <stdbool.h>

#define SCALE_TICK_EPS 1e-9

/* How the major ticks were chosen, which decides their labels. */
typedef enum scale_tick_kind { SCALE_TICKS_LINEAR, SCALE_TICKS_DECADES, SCALE_TICKS_125 } scale_tick_kind;

/* 10^e, exact for |e| <= 22. */
double scale_pow10i(int e);
/* (k * m) * 10^e, rounded once, never -0. */
double scale_scaled(double km, int e);
/* The smallest linear step m * 10^e (m in 1, 2, 5) giving at most max_ticks ticks in [lo, hi]. */
void scale_lin_step(double lo, double hi, int max_ticks, int *m, int *e);
/* [lo, hi] widened to whole steps (linear) or whole decades (log10_axis); false for an empty
 * or non-finite range, or a log range that reaches 0. */
bool scale_nice_range(double lo, double hi, bool log10_axis, double *out_lo, double *out_hi);
/* The major ticks in [lo, hi]: how many there are (the first cap are stored), their step
 * (linear; the decade stride for decades; 0 for 1-2-5) and kind.  max_ticks <= 0 means 7. */
int scale_ticks(double lo, double hi, bool log10_axis, int max_ticks, double *ticks, int cap,
                double *step, scale_tick_kind *kind);
/* Minor ticks of a log axis: 2..9 x 10^k inside [lo, hi]; counted as scale_ticks. */
int scale_minor_ticks(double lo, double hi, double *ticks, int cap);
/* The fewest decimals d (0..15) with x 10^d an integer to a relative 1e-6: the decimals a
 * tick label of step x needs. */
int scale_decimals(double x);

#endif
