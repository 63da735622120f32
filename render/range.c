/* range.c: colour ranges from a robust statistic: a quantile of a field's magnitude, pooled
 * over any number of frames, so that one range serves a whole movie and its panels. */
#include "render.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

render_status render_range_add(render_range_sample *s, const float *v, size_t n, double scale,
                               render_error *e)
{
    if (!s || (n && !v)) {
        if (e)
            e->code = RENDER_ARG, snprintf(e->msg, sizeof e->msg, "render_range_add: NULL sample or values");
        return RENDER_ARG;
    }
    if (s->n + n > s->cap) {
        size_t cap = s->cap ? s->cap : 1 << 16;
        while (cap < s->n + n)
            cap *= 2;
        float *p = realloc(s->abs, cap * sizeof *p);
        if (!p) {
            if (e)
                e->code = RENDER_NOMEM, snprintf(e->msg, sizeof e->msg, "colour range: cannot keep %zu values", cap);
            return RENDER_NOMEM;
        }
        s->abs = p, s->cap = cap;
    }
    double inv = scale != 0 ? 1 / fabs(scale) : 1;
    for (size_t k = 0; k < n; k++)
        if (isfinite(v[k])) {
            float a = (float)(fabsf(v[k]) * inv);
            s->abs[s->n++] = a;
            s->max = a > s->max ? a : s->max;
        }
    return RENDER_OK;
}

/* Hoare's selection: a[k] becomes the value of rank k, smaller ones before it. */
static float select_rank(float *a, size_t n, size_t k)
{
    size_t lo = 0, hi = n - 1;
    while (lo < hi) {
        float piv = a[lo + (hi - lo) / 2];
        size_t i = lo, j = hi;
        while (i <= j) {
            while (a[i] < piv)
                i++;
            while (a[j] > piv)
                j--;
            if (i <= j) {
                float t = a[i];
                a[i] = a[j], a[j] = t;
                i++;
                if (j == 0)
                    break;
                j--;
            }
        }
        if (k <= j)
            hi = j;
        else if (k >= i)
            lo = i;
        else
            break;
    }
    return a[k];
}

double render_range_quantile(render_range_sample *s, double q)
{
    if (!s || s->n == 0)
        return 0;
    q = q < 0 ? 0 : q > 1 ? 1 : q;
    return select_rank(s->abs, s->n, (size_t)floor(q * (double)(s->n - 1)));
}

void render_range_free(render_range_sample *s)
{
    if (!s)
        return;
    free(s->abs);
    memset(s, 0, sizeof *s);
}

double render_range_round(double v)
{
    if (!(v > 0) || !isfinite(v))
        return v;
    double p = pow(10, floor(log10(v)) - 1); /* the second significant digit */
    double r = ceil(v / p - 1e-9) * p;
    /* print-friendly: the decimal value of two digits, not p's rounding noise */
    char b[32];
    snprintf(b, sizeof b, "%.2g", r);
    return strtod(b, NULL);
}
