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

/* Room for np points and nt lines. */
static err_code reserve(speed_strip *s, size_t np, size_t nt, err_t *e)
{
    if (np > s->cap) {
        size_t nc = 2 * np + 256;
        float *a = realloc(s->tn, nc * sizeof *a);
        if (a)
            s->tn = a;
        float *b = a ? realloc(s->v, nc * sizeof *b) : NULL;
        if (b)
            s->v = b;
        if (!a || !b)
            return err_set(e, ERR_NOMEM, "cannot allocate the strip chart's %zu points", nc);
        s->cap = nc;
    }
    if (nt + 1 > s->cap_lines) {
        size_t nc = 2 * nt + 16;
        uint32_t *a = realloc(s->start, nc * sizeof *a);
        if (a)
            s->start = a;
        uint8_t *b = a ? realloc(s->rgb, 3 * nc) : NULL;
        if (b)
            s->rgb = b;
        if (!a || !b)
            return err_set(e, ERR_NOMEM, "cannot allocate the strip chart's %zu lines", nc);
        s->cap_lines = nc;
    }
    return ERR_OK;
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
    size_t np = 0, nt = 0;
    double gap = 1.5 * dt * s->tips.tn_per_s; /* where no window gave a speed: a new line */
    if ((rc = reserve(s, 0, 0, e)))
        return rc;
    for (size_t q = 0; q < k; q++) {
        tip_speed *sp;
        size_t m;
        if ((rc = tips_speeds(&s->tips, (size_t)idx[q], &sp, &m, e)))
            return rc;
        if ((rc = reserve(s, np + m, nt + m, e))) {
            free(sp);
            return rc;
        }
        const uint8_t *col = palette[colour_of(s, idx[q])];
        for (size_t p = 0; p < m; p++) {
            if (p == 0 || sp[p].tn - sp[p - 1].tn > gap) { /* a line starts */
                s->start[nt] = (uint32_t)np;
                memcpy(s->rgb + 3 * nt++, col, 3);
            }
            s->tn[np] = (float)sp[p].tn;
            s->v[np++] = (float)sp[p].v;
        }
        free(sp);
    }
    s->start[nt] = (uint32_t)np;
    *out = (render_strip){.on = true, .ntraces = (int)nt, .start = s->start, .tn = s->tn, .v = s->v,
                          .rgb = s->rgb, .tmax = s->t_end, .cs_over_cr = s->cs_over_cr, .t_now = tn};
    double w = tips_window(&s->tips);
    snprintf(out->note[0], sizeof out->note[0], "the %d farthest primary crack tips", SPEED_STRIP_TRACES);
    snprintf(out->note[1], sizeof out->note[1], "fit window \xe2\x89\xa5 %.2f (%.0f a / c\xe1\xb5\xa3)",
             w * s->tips.tn_per_s, w * cr / lat->a);
    return ERR_OK;
}

err_code speed_strip_tracks(speed_strip *s, const render_track **out, size_t *n, err_t *e)
{
    *out = NULL;
    *n = 0;
    if (!s->ready)
        return ERR_OK;
    if (s->tips.ntracks > s->capsel) {
        long *p = realloc(s->sel, s->tips.ntracks * sizeof *p);
        if (!p)
            return err_set(e, ERR_NOMEM, "cannot allocate the tracks drawn");
        s->sel = p;
        s->capsel = s->tips.ntracks;
    }
    size_t k = s->tips.ntracks ? tips_select(&s->tips, true, s->tips.ntracks, s->sel) : 0;
    s->ntrk = 0;
    for (size_t q = 0; q < k; q++) {
        const tip_track *tr = &s->tips.tr[s->sel[q]];
        tip_speed *sp;
        size_t m;
        err_code rc = tips_speeds(&s->tips, (size_t)s->sel[q], &sp, &m, e);
        if (rc)
            return rc;
        if (s->ntrk + tr->nadv > s->captrk) {
            size_t nc = 2 * (s->ntrk + tr->nadv) + 256;
            render_track *p = realloc(s->trk, nc * sizeof *p);
            if (!p) {
                free(sp);
                return err_set(e, ERR_NOMEM, "cannot allocate %zu track segments", nc);
            }
            s->trk = p;
            s->captrk = nc;
        }
        /* the advances and the speeds both go by step: one walk */
        for (size_t a = 1, p = 0; a < tr->nadv; a++) {
            while (p < m && sp[p].step < tr->astep[a])
                p++;
            if (p == m)
                break;
            if (sp[p].step == tr->astep[a])
                s->trk[s->ntrk++] = (render_track){tr->ax[a - 1], tr->ay[a - 1], tr->ax[a], tr->ay[a], (float)sp[p].v};
        }
        free(sp);
    }
    *out = s->trk;
    *n = s->ntrk;
    return ERR_OK;
}

void speed_strip_free(speed_strip *s)
{
    if (s->ready)
        tips_free(&s->tips);
    free(s->tn);
    free(s->v);
    free(s->start);
    free(s->rgb);
    free(s->trk);
    free(s->sel);
    memset(s, 0, sizeof *s);
}
