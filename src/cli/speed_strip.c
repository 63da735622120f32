/* speed_strip.c: the strip chart's crack-tip speeds during a run. */
#include "speed_strip.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Okabe-Ito colours, bright enough on the dark frame background */
static const uint8_t palette[6][3] = {{86, 180, 233}, {230, 159, 0}, {0, 158, 115},
                                      {240, 228, 66}, {204, 121, 167}, {213, 94, 0}};

static int colour_of(speed_strip *s, long track)
{
    for (int k = 0; k < s->nshown; k++)
        if (s->shown[k] == track)
            return k % 6;
    if (s->nshown < (int)(sizeof s->shown / sizeof s->shown[0]))
        s->shown[s->nshown++] = track;
    return (s->nshown - 1) % 6;
}

err_code speed_strip_update(speed_strip *s, const lattice_t *lat, const break_rec *br, size_t n, double dt,
                            double cr, double L, double t_end, double cs_over_cr, double tn,
                            render_strip *out, err_t *e)
{
    err_code rc;
    if (!s->ready) {
        if ((rc = tips_create(&s->tips, lat, dt, cr, L, NULL, e)))
            return rc;
        s->ready = true;
        s->t_end = t_end;
        s->cs_over_cr = cs_over_cr;
    }
    if ((rc = tips_add(&s->tips, lat, br, n, e)))
        return rc;
    long idx[SPEED_STRIP_TRACES];
    size_t k = tips_select(&s->tips, true, SPEED_STRIP_TRACES, idx);
    size_t np = 0;
    s->start[0] = 0;
    for (size_t q = 0; q < k; q++) {
        tip_speed *sp;
        size_t m;
        if ((rc = tips_speeds(&s->tips, (size_t)idx[q], &sp, &m, e)))
            return rc;
        if (np + m > s->cap) {
            size_t nc = 2 * (np + m) + 256;
            float *a = realloc(s->tn, nc * sizeof *a);
            if (a)
                s->tn = a;
            float *b = a ? realloc(s->v, nc * sizeof *b) : NULL;
            if (b)
                s->v = b;
            if (!a || !b) {
                free(sp);
                return err_set(e, ERR_NOMEM, "cannot allocate the strip chart's %zu points", nc);
            }
            s->cap = nc;
        }
        for (size_t p = 0; p < m; p++) {
            s->tn[np] = (float)sp[p].tn;
            s->v[np++] = (float)sp[p].v;
        }
        free(sp);
        s->start[q + 1] = (uint32_t)np;
        memcpy(s->rgb + 3 * q, palette[colour_of(s, idx[q])], 3);
    }
    *out = (render_strip){.on = true, .ntraces = (int)k, .start = s->start, .tn = s->tn, .v = s->v,
                          .rgb = s->rgb, .tmax = s->t_end, .cs_over_cr = s->cs_over_cr, .t_now = tn};
    double w = tips_window(&s->tips);
    snprintf(out->note[0], sizeof out->note[0], "the %d farthest primary crack tips", SPEED_STRIP_TRACES);
    snprintf(out->note[1], sizeof out->note[1], "fit window \xe2\x89\xa5 %.2f (%.0f a / c\xe1\xb5\xa3)",
             w * s->tips.tn_per_s, w * cr / lat->a);
    return ERR_OK;
}

void speed_strip_free(speed_strip *s)
{
    if (s->ready)
        tips_free(&s->tips);
    free(s->tn);
    free(s->v);
    memset(s, 0, sizeof *s);
}
