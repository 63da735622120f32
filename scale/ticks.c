/* ticks.c: where the ticks of an axis or a colour bar go (ticks.h). */
#include "ticks.h"

#include <math.h>

double scale_pow10i(int e)
{
    double p = 1.0;
    int n = e < 0 ? -e : e;
    for (int i = 0; i < n; i++) p *= 10.0;
    return e < 0 ? 1.0 / p : p;
}

/* (k * m) * 10^e, rounded once; + 0.0 turns a -0 from ceil() into +0. */
double scale_scaled(double km, int e)
{
    return (e >= 0 ? km * scale_pow10i(e) : km / scale_pow10i(-e)) + 0.0;
}

/* Smallest linear step m * 10^e giving at most max_ticks ticks in [lo, hi]. */
void scale_lin_step(double lo, double hi, int max_ticks, int *m_out, int *e_out)
{
    static const int ms[3] = {1, 2, 5};
    double span = hi - lo;
    int e = (int)floor(log10(span / max_ticks)) - 1;
    for (int guard = 0; guard < 40; guard++, e++) {
        for (int i = 0; i < 3; i++) {
            double step = scale_scaled(ms[i], e);
            double k0 = ceil(lo / step - SCALE_TICK_EPS), k1 = floor(hi / step + SCALE_TICK_EPS);
            if (k1 - k0 + 1 <= max_ticks) {
                *m_out = ms[i];
                *e_out = e;
                return;
            }
        }
    }
    *m_out = 1;
    *e_out = e;
}

bool scale_nice_range(double lo, double hi, bool log10_axis, double *out_lo, double *out_hi)
{
    if (!isfinite(lo) || !isfinite(hi)) return false;
    if (lo > hi) {
        double t = lo;
        lo = hi;
        hi = t;
    }
    if (log10_axis) {
        if (lo <= 0) return false;
        double a = floor(log10(lo) + SCALE_TICK_EPS), b = ceil(log10(hi) - SCALE_TICK_EPS);
        if (b <= a) {
            if (fabs(log10(lo) - a) < SCALE_TICK_EPS) {
                a -= 1; /* lo == hi == 10^k: one decade either side */
                b = a + 2;
            } else {
                b = a + 1;
            }
        }
        *out_lo = scale_pow10i((int)a);
        *out_hi = scale_pow10i((int)b);
        return true;
    }
    if (hi == lo) {
        double w = lo == 0 ? 1.0 : 0.1 * fabs(lo);
        lo -= w;
        hi += w;
    }
    int m, e;
    scale_lin_step(lo, hi, 7, &m, &e);
    double step = scale_scaled(m, e);
    double k0 = floor(lo / step + SCALE_TICK_EPS), k1 = ceil(hi / step - SCALE_TICK_EPS);
    *out_lo = scale_scaled(k0 * m, e);
    *out_hi = scale_scaled(k1 * m, e);
    return true;
}

static int lin_ticks(double lo, double hi, int max_ticks, double *ticks, int cap,
                     double *step)
{
    int m, e;
    scale_lin_step(lo, hi, max_ticks, &m, &e);
    double st = scale_scaled(m, e);
    double k0 = ceil(lo / st - SCALE_TICK_EPS), k1 = floor(hi / st + SCALE_TICK_EPS);
    int n = 0;
    for (double k = k0; k <= k1; k += 1, n++)
        if (n < cap) ticks[n] = scale_scaled(k * m, e);
    if (step) *step = st;
    return n;
}

static int log_ticks(double lo, double hi, int max_ticks, double *ticks, int cap,
                     double *step, scale_tick_kind *kind)
{
    *kind = SCALE_TICKS_DECADES;
    double a = ceil(log10(lo) - SCALE_TICK_EPS), b = floor(log10(hi) + SCALE_TICK_EPS);
    int nd = (int)(b - a) + 1;
    if (nd >= 2) {
        int stride = 1;
        while ((nd + stride - 1) / stride > max_ticks) stride++;
        /* Labelled decades at multiples of the stride, so 10^0 is one when in range. */
        int k0 = (int)a, n = 0;
        while (((k0 % stride) + stride) % stride != 0) k0++;
        for (int k = k0; k <= (int)b; k += stride, n++)
            if (n < cap) ticks[n] = scale_pow10i(k);
        if (step) *step = stride;
        return n;
    }
    /* Under two decades: 1, 2, 5 x 10^k, or linear ticks when even those are too few. */
    int n = 0;
    static const int ms[3] = {1, 2, 5};
    for (int k = (int)floor(log10(lo)) - 1; k <= (int)ceil(log10(hi)); k++)
        for (int i = 0; i < 3; i++) {
            double v = scale_scaled(ms[i], k);
            if (v >= lo * (1 - SCALE_TICK_EPS) && v <= hi * (1 + SCALE_TICK_EPS)) {
                if (n < cap) ticks[n] = v;
                n++;
            }
        }
    if (step) *step = 0;
    *kind = SCALE_TICKS_125;
    if (n >= 3) return n;
    *kind = SCALE_TICKS_LINEAR;
    return lin_ticks(lo, hi, max_ticks, ticks, cap, step);
}

int scale_ticks(double lo, double hi, bool log10_axis, int max_ticks, double *ticks, int cap,
                double *step, scale_tick_kind *kind)
{
    *kind = SCALE_TICKS_LINEAR;
    if (step) *step = 0;
    if (max_ticks <= 0) max_ticks = 7;
    if (max_ticks < 2) max_ticks = 2;
    if (!isfinite(lo) || !isfinite(hi) || !(hi > lo)) return 0;
    if (log10_axis) {
        if (lo <= 0) return 0;
        return log_ticks(lo, hi, max_ticks, ticks, cap, step, kind);
    }
    return lin_ticks(lo, hi, max_ticks, ticks, cap, step);
}

int scale_minor_ticks(double lo, double hi, double *ticks, int cap)
{
    if (!(lo > 0) || !(hi > lo) || !isfinite(hi)) return 0;
    int n = 0;
    for (int k = (int)floor(log10(lo)) - 1; k <= (int)ceil(log10(hi)); k++)
        for (int m = 2; m <= 9; m++) {
            double v = scale_scaled(m, k);
            if (v >= lo * (1 - SCALE_TICK_EPS) && v <= hi * (1 + SCALE_TICK_EPS)) {
                if (n < cap) ticks[n] = v;
                n++;
            }
        }
    return n;
}

/* Fewest decimals d (0..15) with x * 10^d an integer to a relative 1e-6. */
int scale_decimals(double x)
{
    x = fabs(x);
    if (x == 0 || !isfinite(x)) return 0;
    for (int d = 0; d < 15; d++) {
        double s = x * scale_pow10i(d);
        if (fabs(s - nearbyint(s)) <= 1e-6 * s) return d;
    }
    return 15;
}

