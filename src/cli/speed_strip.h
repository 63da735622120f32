/* speed_strip.h: the crack-tip speeds a run's frames show in their strip chart, kept up to
 * date from the break log frame by frame (src/tips.h), as render_strip data.  Implements
 * docs/rendering.md, Frame assembly (the strip chart). */
#ifndef RUPERT_SPEED_STRIP_H
#define RUPERT_SPEED_STRIP_H

#include "render.h"
#include "tips.h"

#define SPEED_STRIP_TRACES 4 /* the fastest primary tips drawn */

typedef struct speed_strip {
    bool ready;
    tips_t tips;
    double t_end, cs_over_cr;
    long shown[64];            /* tracks given a colour, in order of first appearance */
    int nshown;
    uint32_t *start;           /* lines + 1 offsets: a tip's trace is one line per run of
                                  steps with speeds, so that a gap is not bridged */
    uint8_t *rgb;              /* 3 bytes per line, its tip's colour */
    size_t cap_lines;
    float *tn, *v;
    size_t cap;
    render_track *trk;         /* the tracks on the field (render.layers.tips) */
    size_t ntrk, captrk;
    long *sel;                 /* scratch: the tracks drawn */
    size_t capsel;
} speed_strip;

/* Takes the breaks since the last frame (whole steps) and fills *out with the speeds known at
 * time tn of the SPEED_STRIP_TRACES primary tips that got farthest, each in a colour kept
 * from frame to frame, one line per run of steps with speeds (src/tips.h gives none where
 * a window holds an arrest).  The first call creates the tracker for lat (hole marked), time step
 * dt, c_r and plate size L; t_end and c_s / c_r set the chart's axis and level. */
err_code speed_strip_update(speed_strip *s, const lattice_t *lat, const break_rec *br, size_t n, double dt,
                            double cr, double L, double t_end, double cs_over_cr, double tn,
                            render_strip *out, err_t *e);
/* After speed_strip_update: the tracks of every primary tip that reached 10 a, as segments
 * from one advance of the tip to the next, each with the tip's speed at its end's step, for
 * the steps with a speed (render.layers.tips); *out stays valid until the next call. */
err_code speed_strip_tracks(speed_strip *s, const render_track **out, size_t *n, err_t *e);
void speed_strip_free(speed_strip *s);

#endif
