/* tips.h: crack tips followed through time from the break log, and their speeds estimated by
 * local least squares (docs/model.md §8, docs/analysis.md "Crack tips and their speeds").
 *
 * Tracks.  Breaks are taken step by step, in log order.  A break joins the track whose tip
 * bond is nearest, among the tracks with a tip within `join` (3 a) and the owners of the
 * broken bonds beside it (sharing a lattice triangle), when that tip is within `join`: the
 * track owns the bond, and when the bond lies farther from the track's origin than its
 * tip, the tip moves there.  (A running tip breaks bonds a little ahead of itself, not
 * always beside a broken one, so nearness alone is enough to join.)  A break beside broken
 * bonds but farther than `join` from every tip starts a branch: a new track, origin at that
 * break, parent the owner of the nearest of them, primary when its parent is.  Any other
 * break starts a crack: a new track whose origin is its midpoint, primary when an end node
 * is next to the hole.  Within a
 * step, breaks beside bonds broken earlier are placed first (repeatedly, so a step's
 * breaks that touch each other follow one another), then the rest start cracks.  So the
 * tip of a track at step n is the farthest of its broken bonds from its origin, and it
 * never changes once step n is taken: a track built during a run, frame by frame, equals
 * the one built from the whole log afterwards.
 *
 * Speeds.  A track's position d(n) (m) is known at every step n from its first bond to its
 * latest advance.  The speed at step c is the least-squares slope of d against t over the
 * steps within half a window either side, c - h .. c + h, h = round(window / (2 dt)), the
 * window 40 a / c_r by default (at most 0.1 L / c_r, 2 t c_r / L = 0.2, so that a coarse
 * lattice's short cracks still get speeds); only steps with the whole window inside the track get a
 * speed, so a speed, once it exists, never changes as the track grows.  A window gives a
 * speed only when its first quarter and its last each hold at least an eighth of the tip's
 * advances in it (a steady tip: a quarter): one that reached past an arrest would fit the
 * stationary tip too, and trail off to zero over a window's width after the tip stopped (or
 * rise from zero before a lone late advance).  With the rule a trace ends 0.36 to 0.5
 * window before an arrest, at 0.94 v or more (at most 0.14 of the window stationary).  Its uncertainty is
 * the slope's standard error from the residuals of that fit.  Over a window the tip
 * crosses the bond staircase (a/2 per bond on a straight crack) N times; the slope's error
 * from the staircase falls as 1/N^2, and 40 a / c_r gives N = 8 at 0.1 c_r
 * (tests/test_tips.c measures 0.1 to 0.9 c_r).
 */
#ifndef RUPERT_TIPS_H
#define RUPERT_TIPS_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "error.h"
#include "lattice.h"
#include "snap.h"

/* Options; zero fields take the defaults. */
typedef struct tips_opts {
    double join;       /* m: a break this near a tip joins its track (3 a) */
    double min_length; /* m: tracks reported by tips_select reach at least this far (10 a) */
    double window;     /* s: the least-squares window (40 a / c_r, at most 0.1 L / c_r) */
    double travel;     /* m: the window is widened, up to 4 times, to this advance (12 a) */
} tips_opts;

/* One tip followed through time. */
typedef struct tip_track {
    long parent;         /* track it branched from; -1 for a track that started a crack */
    bool primary;        /* its crack started at the hole edge */
    double x0, y0;       /* origin, plate frame, m */
    double x, y;         /* the tip bond's midpoint, plate frame, m */
    double d;            /* the tip's distance from the origin, m */
    int64_t step0;       /* step of the first bond */
    int64_t step1;       /* step of the latest advance */
    size_t bonds;        /* broken bonds the track owns */
    size_t nadv, capadv; /* advances: the tip's distance from step astep[k] on */
    int64_t *astep;
    double *ad;
    float *ax, *ay;      /* and where the tip was then, plate frame, m */
} tip_track;

/* The tracker.  Owns every array; free with tips_free. */
typedef struct tips_t {
    double a, dt, cr, tn_per_s;  /* spacing m, step s, c_r m/s, 2 c_r / L (1/s) */
    double join, min_length;     /* m */
    int half;                    /* h: steps either side of a speed's centre */
    double travel;               /* m: the advance a window spans at least */
    int maxhalf;                 /* the widest h, 4 half */
    size_t nbonds;               /* 3 n of the lattice */
    /* the track owning each broken bond: a hash table of the broken bonds (bond ids, -1
     * empty), so that the tracker grows with the breaks, not with the lattice */
    int64_t *okey;
    int32_t *oval;
    size_t ocap, on;
    size_t ntracks, cap;
    tip_track *tr;
    int64_t last_step;           /* the latest step taken, -1 */
    size_t nbatch, capbatch;     /* scratch for one step's breaks */
    size_t *batch;
    /* the tips on a grid of cells, for the tips near a break */
    double gx0, gy0;             /* plate-frame corner of cell (0, 0), m */
    double csize;                /* cell side, m: join, doubled until the grid has <= 2^20 cells */
    int gw, gh;                  /* cells across and up */
    int32_t *head;               /* first track whose tip is in each cell, -1 */
    int32_t *next, *prev;        /* per track: the list of its cell; capacity cap */
    int32_t *cell;               /* per track: its cell */
    bool finished;               /* tips_finish: the tracks only */
} tips_t;

/* A tracker for a lattice (NODE_REMOVED marking the hole), time step dt (s), Rayleigh speed
 * cr (m/s) and plate size L (m). */
err_code tips_create(tips_t *t, const lattice_t *lat, double dt, double cr, double L,
                     const tips_opts *o, err_t *e);
void tips_free(tips_t *t);

/* Takes the breaks br[0..n-1], in log order (steps ascending), holding whole steps: a step
 * is never split between two calls.  A bond already broken is ignored. */
err_code tips_add(tips_t *t, const lattice_t *lat, const break_rec *br, size_t n, err_t *e);

/* Frees what only placing breaks needs (the owners of the broken bonds, the tip grid, the
 * step's scratch), keeping the tracks: tips_speeds and tips_select still work, tips_add
 * refuses.  The owners are the tracker's one table per broken bond. */
void tips_finish(tips_t *t);

/* One speed: at step `step`, normalised time tn (2 t c_r / L), v / c_r, its standard error u / c_r, and
 * the window it was fitted over, in units of 2 t c_r / L. */
typedef struct tip_speed {
    int64_t step;
    double tn;
    double v, u;
    double window;
} tip_speed;

/* The speeds of track k, one per step whose whole window lies within the track, into *out
 * (malloc'ed, caller frees; NULL when none). */
err_code tips_speeds(const tips_t *t, size_t k, tip_speed **out, size_t *n, err_t *e);

/* Up to kmax tracks that reach at least min_length, primary ones only when primary_only,
 * farthest (largest d) first, ties by index; returns how many, indices in idx. */
size_t tips_select(const tips_t *t, bool primary_only, size_t kmax, long *idx);

/* The window in seconds, 2 h dt. */
double tips_window(const tips_t *t);

#endif
