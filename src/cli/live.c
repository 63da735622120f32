/* live.c: a running scene's frames: frame data from the time loop, held until the colour
 * range is known, into the renderer's stream. */
#define _GNU_SOURCE /* pthread_setname_np, SCHED_IDLE */
#include "live.h"

#include <math.h>
#include <omp.h>
#include <pthread.h>
#include <sched.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>

#include "cli.h"
#include "clock.h"
#include "derive.h"
#include "field.h"
#include "frames.h"
#include "lattice.h"
#include "outfile.h"
#include "par.h"
#include "report.h"
#include "speed_strip.h"
#include "summary.h"

/* What one frame shows besides the run's settings, in the buffers (fb). */
typedef struct frame_parts {
    float *values;              /* the field, grid layout */
    float *ux, *uy;             /* render.magnify: the displacements, grid layout; else NULL */
    uint32_t *frag;             /* fragment ids, grid layout; NULL: none shown */
    render_segment *breaking;   /* this frame's breaking bonds */
    size_t n_breaking, n_broken;
    render_bond *bonds;         /* render.bonds: the window's bonds and their failure order */
    size_t n_bonds;
    render_label *labels;
    size_t n_labels;
    double t, tn;
    render_strip strip;         /* the strip chart as it was at the frame's time */
    const render_track *tracks; /* and the tips' tracks (render.layers.tips) */
    size_t n_tracks;
} frame_parts;

/* A frame handed from the engine to the frames thread: on one rank a copy of the state the
 * frame shows (u, the bond states, the velocity for speed), from which the thread makes the
 * grid; on several, the grid the ranks reduced; what the render keys take from the live
 * lattice; the breaks since the last frame and the frame's times.  Jobs, their grids and
 * their state copies are reused. */
/* The frames thread's queue holds at most this many frames (and render.queue_mb). */
#define LIVE_QUEUE 1024
/* ... of which at most this many with a copy of the state (one rank, 17 B a node each);
 * beyond them the engine makes the frame's grid itself. */
#define LIVE_STATES 4
/* Done frames kept for reuse, their grids warm. */
#define LIVE_SPARES 4

typedef struct live_job {
    struct live_job *next;
    float *values;                 /* the field, grid layout (fb.cells), mapped */
    size_t values_bytes;
    float *ux, *uy;                /* render.magnify, else NULL */
    void *state;                   /* one rank: the state's copy, mapped (state_bytes): */
    double *sux, *suy;             /* u_n of every node */
    double *svx, *svy;             /* the velocity (render.field speed), else NULL */
    uint8_t *smask;                /* the bond states as lattice_t.mask */
    size_t state_bytes;
    bool copy;                     /* the state is to be copied (take_job) ... */
    bool copied;                   /* ... and is: the grid is the thread's to make */
    uint32_t *frag;                /* fragment ids shown, else NULL */
    render_bond *bonds;            /* render.bonds */
    render_label *labels;
    size_t n_bonds, n_labels, cap_bonds, cap_labels;
    break_rec *brk;                /* the bonds broken since the last frame */
    size_t n_brk, cap_brk;
    render_segment *segs;          /* their segments (the frames thread's) */
    size_t cap_segs;
    double t, tn;
    size_t bytes;                  /* what the job holds besides its grid and state copy */
    bool release;                  /* no frame: the range from what was pooled (live_release) */
} live_job;

/* What a thread that makes a grid holds per node, allocated at its first grid. */
typedef struct node_scratch {
    bool ready;
    float *smax, *smin, *ang; /* the stresses */
    float *node;              /* another field */
    double *va, *vb, *vc, *vd; /* vectors: plate frame (va, vb), the velocity (vc, vd) */
} node_scratch;

typedef struct live_frames {
    const scene_t *s;
    frame_buf fb;       /* the engine's: the grid, and what the render keys take from the lattice */
    frame_buf tb;       /* the frames thread's: fb's layout, the broken bonds, the run's range
                           (the thread never reads the run's lattice, which the run frees first) */
    frame_buf lay;      /* fb's layout alone, no arrays: the thread's grids are the jobs' */
    const lattice_t *lat;
    lattice_t tl;       /* the frames thread's copy of the lattice's geometry (rank 0): the bond
                           states (mask) are each job's, bond is NULL */
    double *eig;        /* its copy of the eigenstrain (NULL: none) */
    material_props mp;  /* the stresses' constants */
    double dt;          /* the run's time step */
    bool copy;          /* one rank: the thread makes the grid from each job's state copy */
    size_t state_bytes; /* a job's state copy */
    render_stream *rs;
    /* the frames thread (rank 0): the engine's jobs in order, bounded by queue_mb */
    pthread_t thread;
    bool threaded, quit;
    pthread_mutex_t lock;
    pthread_cond_t changed;
    live_job *head, *tail, *spare; /* queued; done and reusable (nspare of them) */
    int nspare;
    int queued, states; /* jobs queued; of which with a state's copy */
    void *sfree[LIVE_STATES]; /* the state copies' buffers not in a job, warm */
    int nsfree, nsmade;
    size_t queued_bytes, max_bytes;
    bool range_known;   /* the held frames were released (or nothing was held) */
    bool terr;          /* the thread's own error (memory), in te: the run's */
    err_t te;
    int dropped;        /* jobs skipped after a stop */
    volatile sig_atomic_t *stop;
    double thread_s;    /* the frames thread's CPU time in its jobs, s */
    bool busy, terr_told;
    double cl, cs;
    frames_field_kind kind; /* render.field: its scale, unit and label */
    bool fragment_field;    /* render.field fragment: relabelled every frame */
    bool bond_view;         /* render.bonds (with render.window) */
    int64_t labelled;       /* render.layers.fragments: the snapshot step of fb.frag (-1: none) */
    bool sigma_min;         /* render.field sigma_min: the stress field's full form */
    node_scratch eng, thr;  /* the engine's and the frames thread's */
    size_t sent_broken; /* broken bonds of the last frame submitted */
    bool pooling;       /* render.range auto or symlog, the range not yet known: the stream
                           holds the frames (render_stream_hold) */
    render_range_sample smp;
    speed_strip strip;  /* the crack-tip speeds of the strip chart */
    double cr;
    double engine_s;    /* the run's own thread in live_frame, s */
    int copies;         /* frames whose grid the frames thread made from a copy of the state */
    double copy_s, grid_s; /* the engine's copies of the state, and the grids it made, s */
    double engine_wait_s; /* of which waiting for room in the frames thread's queue */
    bool failed;
    char msg[512];
} live_frames;

/* Submits a frame of the run's settings with what h holds (the frames thread). */
static void submit(live_frames *c, const frame_parts *h)
{
    render_frame f = frames_frame(&c->tb, c->s, c->kind.scale, c->cl, c->cs, h->t, h->tn);
    f.field.values = h->values;
    f.field.label = c->kind.label;
    f.fragment_id = h->frag;
    if (h->ux) {
        f.ux = h->ux, f.uy = h->uy;
        f.magnify = c->s->render.magnify;
    }
    f.strip = h->strip;
    f.tracks = h->tracks, f.n_tracks = h->n_tracks, f.tracks_vmax = FRAMES_TRACKS_VMAX;
    if (c->bond_view) { /* the bonds themselves instead of the broken-bond layer */
        f.bonds = h->bonds, f.n_bonds = h->n_bonds;
        f.labels = h->labels, f.n_labels = h->n_labels;
        f.broken = f.breaking = NULL;
        f.n_broken = f.n_breaking = 0;
        f.fronts = false;
    } else if (f.broken) {
        f.breaking = h->breaking, f.n_breaking = h->n_breaking;
        f.n_broken = h->n_broken; /* a prefix of the list, which only grows */
    }
    f.broken_kept = f.broken ? c->sent_broken : 0; /* the stream copies only the new bonds */
    c->sent_broken = f.n_broken;
    render_error re = {0};
    if (!c->failed && render_stream_submit(c->rs, &f, &re) != RENDER_OK) {
        /* A renderer failure costs the movie, never the run: report it at the end. */
        pthread_mutex_lock(&c->lock);
        c->failed = true;
        snprintf(c->msg, sizeof c->msg, "%s", re.msg);
        pthread_mutex_unlock(&c->lock);
    }
}

/* The range from the pooled sample, into the held frames, which the stream then draws (the
 * frames thread, or the engine's when there is none). */
static void release_held(live_frames *c)
{
    if (c->pooling) {
        c->pooling = false;
        frames_set_range(&c->tb, &c->smp);
        render_range_free(&c->smp);
        render_frame f = frames_frame(&c->tb, c->s, c->kind.scale, c->cl, c->cs, 0, 0); /* its limits */
        render_stream_release(c->rs, &f.field);
    }
    pthread_mutex_lock(&c->lock);
    c->range_known = true;
    pthread_cond_broadcast(&c->changed);
    pthread_mutex_unlock(&c->lock);
}

/* A copy of n elements of size sz of p into *out (NULL when p is NULL or n is 0); false
 * when out of memory. */
static bool dup_array(void *out, const void *p, size_t n, size_t sz)
{
    void **o = out;
    *o = NULL;
    if (!p || !n)
        return true;
    if (!(*o = malloc(n * sz)))
        return false;
    memcpy(*o, p, n * sz);
    return true;
}

static void free_geometry(lattice_t *t)
{
    free(t->row_g), free(t->row_c0), free(t->row_start), free(t->row_off);
    free(t->x), free(t->y), free(t->row_of), free(t->flag), free(t->removed);
    memset(t, 0, sizeof *t);
}

/* The frames thread's lattice: lat's scalars, row tables, positions, rows and node flags
 * (what frames.c, tips.c and field.c read besides the bond states), none of them shared
 * with the run's, which the run frees before the frames are done. */
static err_code copy_geometry(lattice_t *t, const lattice_t *lat, err_t *e)
{
    size_t n = lat->n, r = (size_t)lat->nrows;
    *t = *lat; /* the scalars; every array below is the copy's own, or NULL */
    t->row_g = t->row_c0 = t->row_of = NULL;
    t->row_start = t->removed = NULL;
    t->row_off = NULL;
    t->x = t->y = NULL;
    t->bond = t->mask = t->flag = NULL;
    bool ok = dup_array(&t->row_g, lat->row_g, r, sizeof *lat->row_g) &&
              dup_array(&t->row_c0, lat->row_c0, r, sizeof *lat->row_c0) &&
              dup_array(&t->row_start, lat->row_start, r + 1, sizeof *lat->row_start) &&
              dup_array(&t->row_off, lat->row_off, r, sizeof *lat->row_off) &&
              dup_array(&t->x, lat->x, n, sizeof *lat->x) && dup_array(&t->y, lat->y, n, sizeof *lat->y) &&
              dup_array(&t->row_of, lat->row_of, n, sizeof *lat->row_of) &&
              dup_array(&t->flag, lat->flag, n, sizeof *lat->flag) &&
              dup_array(&t->removed, lat->removed, lat->nremoved, sizeof *lat->removed);
    if (!ok) {
        free_geometry(t);
        return err_set(e, ERR_NOMEM, "cannot copy the lattice of %zu nodes for the frames", n);
    }
    return ERR_OK;
}

/* The frame grid of the first frame, from the run's own lattice at the frames' pixels, and
 * the node arrays the field and render.magnify need.  The frames thread's buffer takes the
 * grid's layout and none of its arrays; on rank 0 the thread gets its copy of the lattice's
 * geometry (and, on one rank, of the eigenstrain, for the stresses). */
static err_code live_begin(live_frames *c, const run_frame *fr, err_t *e)
{
    const scene_t *s = c->s;
    const lattice_t *lat = fr->lat;
    bool bar = !c->fragment_field && !s->render.fragments; /* fragment frames have none */
    /* the bond-level view keeps a cell per node, as rupert render --bonds draws it */
    err_code rc = c->bond_view ? frames_init(&c->fb, lat, e)
                               : frames_init_view(&c->fb, lat, s->render.width, s->render.height,
                                                  s->render.window_on ? s->render.window : NULL, bar, e);
    if (rc)
        return rc;
    c->fb.magnitude = c->kind.magnitude;
    c->tb = (frame_buf){.grid = c->fb.grid, .cells = c->fb.cells, .cmin = c->fb.cmin,
                        .magnitude = c->fb.magnitude, .coarse = c->fb.coarse};
    memcpy(c->tb.plate, c->fb.plate, sizeof c->tb.plate);
    c->lay = (frame_buf){.grid = c->fb.grid, .cells = c->fb.cells, .cmin = c->fb.cmin,
                         .magnitude = c->fb.magnitude, .coarse = c->fb.coarse, .clip = c->fb.clip};
    memcpy(c->lay.plate, c->fb.plate, sizeof c->lay.plate);
    c->mp = *fr->mp;
    c->dt = fr->st->dt;
    size_t n = lat->n;
    c->copy = c->rs && par_size() == 1;
    if (c->rs && (rc = copy_geometry(&c->tl, lat, e)))
        return rc;
    if (c->copy && fr->st->e && !dup_array(&c->eig, fr->st->e, n, sizeof *c->eig))
        return err_set(e, ERR_NOMEM, "cannot copy the eigenstrain of %zu nodes for the frames", n);
    /* a job's copy: u (two doubles), the bond states (a byte), the velocity for speed */
    c->state_bytes = c->copy ? n * (2 * sizeof(double) + (c->kind.velocity ? 2 * sizeof(double) : 0) + 1) : 0;
    return ERR_OK;
}

/* The node arrays a grid of n nodes needs in w, at its first (the field and
 * render.magnify's; the velocity for speed with velocity). */
static err_code scratch_ready(live_frames *c, node_scratch *w, size_t n, bool velocity, err_t *e)
{
    if (w->ready)
        return ERR_OK;
    bool vectors = !c->kind.stress || c->s->render.magnify > 0;
    bool ok = true;
    if (c->kind.stress)
        ok = (w->smax = malloc(n * sizeof *w->smax)) != NULL;
    if (ok && c->sigma_min)
        ok = (w->smin = malloc(n * sizeof *w->smin)) && (w->ang = malloc(n * sizeof *w->ang));
    if (ok && !c->kind.stress)
        ok = (w->node = malloc(n * sizeof *w->node)) != NULL;
    if (ok && vectors)
        ok = (w->va = malloc(n * sizeof(double))) && (w->vb = malloc(n * sizeof(double)));
    if (ok && velocity)
        ok = (w->vc = malloc(n * sizeof(double))) && (w->vd = malloc(n * sizeof(double)));
    if (!ok)
        return err_set(e, ERR_NOMEM, "cannot allocate the frames' fields of %zu nodes", n);
    w->ready = true;
    return ERR_OK;
}

static void scratch_free(node_scratch *w)
{
    free(w->smax), free(w->smin), free(w->ang), free(w->node);
    free(w->va), free(w->vb), free(w->vc), free(w->vd);
    memset(w, 0, sizeof *w);
}

/* Plate-frame vectors of (x, y) at the nodes i0 .. i1 into w->va, w->vb. */
static void plate_vectors(node_scratch *w, const lattice_t *lat, const double *x, const double *y, size_t i0,
                          size_t i1)
{
    for (size_t i = i0; i < i1; i++)
        lattice_vec_to_plate(lat, x[i], y[i], &w->va[i], &w->vb[i]);
}

/* The frame's field from the state of rows [k0, k1) (u, with a row either side; the
 * velocity v for speed; the eigenstrain eig; lat's mask the bond states) into g's grid,
 * and render.magnify's displacements into g->ux, g->uy; with reduce (MPI ranks) the
 * ranks' grids reduced into rank 0's. */
static err_code grid_of_state(live_frames *c, node_scratch *w, frame_buf *g, const lattice_t *lat,
                              const double *ux, const double *uy, const double *vx, const double *vy,
                              const double *eig, int k0, int k1, bool reduce, err_t *e)
{
    size_t i0 = lat->row_start[k0], i1 = lat->row_start[k1];
    const float *v;
    if (c->kind.stress) { /* sigma_max alone is the cheaper call (field.h) */
        field_out fo = {.smax = w->smax, .smin = c->sigma_min ? w->smin : NULL,
                        .angle = c->sigma_min ? w->ang : NULL};
        field_compute_rows(lat, &c->mp, ux, uy, eig, &fo, k0, k1);
        v = c->sigma_min ? w->smin : w->smax;
    } else {
        plate_vectors(w, lat, c->kind.velocity ? vx : ux, c->kind.velocity ? vy : uy, i0, i1);
        frames_magnitude(w->va + i0, w->vb + i0, i1 - i0, w->node + i0);
        v = w->node;
    }
    frames_set_field_rows(g, lat, v, k0, k1);
    if (reduce)
        par_reduce_f32(g->values, g->cells, frames_combine);
    if (!(c->s->render.magnify > 0))
        return ERR_OK;
    plate_vectors(w, lat, ux, uy, i0, i1);
    err_code rc = frames_set_displacement_rows(g, lat, w->va, w->vb, k0, k1, e);
    if (reduce) { /* every rank takes part, whatever its own allocation said */
        if (par_any(rc != ERR_OK))
            return rc ? rc : err_set(e, ERR_RANKS, "another rank's frame failed");
        par_reduce_f32(g->ux, g->cells, frames_combine);
        par_reduce_f32(g->uy, g->cells, frames_combine);
    }
    return rc;
}

/* The frame's field of this rank's rows into g's grids from the run's state, on the
 * engine's threads; on several ranks reduced into rank 0's (the engine's thread is the
 * only one that calls MPI, and every rank takes part). */
static err_code field_of_rows(live_frames *c, frame_buf *g, const run_frame *fr, err_t *e)
{
    node_scratch *w = &c->eng;
    bool reduce = par_size() > 1, first = !w->ready; /* the same frame on every rank */
    err_code rc = scratch_ready(c, w, fr->lat->n, c->kind.velocity, e);
    if (reduce && first && par_any(rc != ERR_OK))
        return rc ? rc : err_set(e, ERR_RANKS, "another rank's frame failed");
    if (rc)
        return rc;
    const double *vx = NULL, *vy = NULL;
    if (c->kind.velocity) {
        step_velocity(fr->st, w->vc, w->vd);
        vx = w->vc, vy = w->vd;
    }
    return grid_of_state(c, w, g, fr->lat, fr->st->ux, fr->st->uy, vx, vy, fr->st->e, fr->row0, fr->row1,
                         reduce, e);
}

/* --- the frames thread -------------------------------------------------------------- */

/* The frame's breaking segments after the broken bonds so far (the frames thread's copy). */
static err_code add_segments(live_frames *c, const frame_parts *h, err_t *e)
{
    frame_buf *tb = &c->tb;
    size_t nb = h->n_breaking;
    if (tb->n_broken + nb > tb->cap_broken) {
        size_t nc = 2 * (tb->n_broken + nb) + 4096;
        render_segment *p = realloc(tb->broken, nc * sizeof *p);
        if (!p)
            return err_set(e, ERR_NOMEM, "cannot keep broken bonds for frames");
        tb->broken = p, tb->cap_broken = nc;
    }
    if (nb)
        memcpy(tb->broken + tb->n_broken, h->breaking, nb * sizeof *h->breaking);
    tb->n_broken += nb;
    return ERR_OK;
}

/* One rank: the frame's grid (and render.magnify's) from the job's copy of the state, on
 * the thread's lattice with the job's bond states: the engine's arithmetic, the same bits. */
static err_code grid_of_copy(live_frames *c, live_job *j, err_t *e)
{
    lattice_t lat = c->tl;
    lat.mask = j->smask;
    err_code rc = scratch_ready(c, &c->thr, lat.n, false, e);
    if (rc)
        return rc;
    frame_buf g = c->lay;
    g.values = j->values, g.ux = j->ux, g.uy = j->uy;
    rc = grid_of_state(c, &c->thr, &g, &lat, j->sux, j->suy, j->svx, j->svy, c->eig, 0, lat.nrows, false, e);
    j->ux = g.ux, j->uy = g.uy; /* render.magnify's grids, allocated at the job's first frame */
    return rc;
}

/* The segments of the job's breaks, and the strip chart and the tips' tracks at its time,
 * the tips following the break log frame by frame, into *now. */
static err_code breaks_of_job(live_frames *c, live_job *j, frame_parts *now, err_t *e)
{
    const scene_t *s = c->s;
    size_t nb = j->n_brk;
    if (nb > j->cap_segs) {
        render_segment *p = realloc(j->segs, nb * sizeof *p);
        if (!p)
            return err_set(e, ERR_NOMEM, "cannot keep broken bonds for frames");
        j->segs = p, j->cap_segs = nb;
    }
    for (size_t q = 0; q < nb; q++)
        j->segs[q] = frames_segment(&c->tl, (size_t)j->brk[q].i, (size_t)j->brk[q].j);
    now->breaking = j->segs, now->n_breaking = nb;
    err_code rc = speed_strip_update(&c->strip, &c->tl, j->brk, nb, c->dt, c->cr, c->tl.size, s->dynamics.t_end,
                                     c->cs / c->cr, j->tn, &now->strip, e);
    if (rc)
        return rc;
    if (s->render.tips) { /* render.layers.tips */
        const render_track *tracks = NULL;
        if ((rc = speed_strip_tracks(&c->strip, &tracks, &now->n_tracks, e)))
            return rc;
        now->tracks = tracks; /* the stream copies them */
        now->strip.key_vmax = FRAMES_TRACKS_VMAX;
    }
    return ERR_OK;
}

/* What the frames thread does with a frame: the grid from a state's copy, the broken
 * bonds, the strip chart, the range's sample, the frame into the stream. */
static err_code frame_of_job(live_frames *c, live_job *j, err_t *e)
{
    if (j->release) {
        release_held(c);
        return ERR_OK;
    }
    err_code rc;
    if (j->copied && (rc = grid_of_copy(c, j, e)))
        return rc;
    frame_parts now = {.values = j->values, .ux = j->ux, .uy = j->uy, .frag = j->frag,
                       .bonds = j->bonds, .n_bonds = j->n_bonds, .labels = j->labels, .n_labels = j->n_labels,
                       .t = j->t, .tn = j->tn};
    if ((rc = breaks_of_job(c, j, &now, e)) || (rc = add_segments(c, &now, e)))
        return rc;
    now.n_broken = c->tb.n_broken;
    if (c->pooling) { /* the static state and the early frames set the movie's range */
        render_error re = {0};
        if (render_range_add(&c->smp, now.values, c->tb.cells, c->kind.scale, &re) != RENDER_OK)
            return err_set(e, ERR_NOMEM, "colour range: %s", re.msg);
    }
    submit(c, &now); /* held by the stream while pooling */
    if (c->pooling && j->tn >= FRAMES_RANGE_TN - 1e-9)
        release_held(c);
    return ERR_OK;
}

/* What every frame's job holds, bytes: its grid, and on one rank the state's copy and
 * render.magnify's grids. */
static size_t job_fixed(const live_frames *c)
{
    size_t grid = c->fb.cells * sizeof(float);
    return grid + (c->copy ? c->state_bytes + (c->s->render.magnify > 0 ? 2 * grid : 0) : 0);
}

/* That and what a job holds besides, bytes (the queue's bound counts them). */
static size_t job_bytes(const live_frames *c, const live_job *j)
{
    return (j->release ? 0 : job_fixed(c)) + j->bytes;
}

/* A job's arrays and itself. */
static void job_free(live_job *j)
{
    if (j->values)
        munmap(j->values, j->values_bytes);
    if (j->state)
        munmap(j->state, j->state_bytes);
    free(j->ux), free(j->uy), free(j->frag);
    free(j->bonds), free(j->labels), free(j->brk), free(j->segs);
    free(j);
}

/* j's state buffer back to the free ones (under the lock). */
static void state_back(live_frames *c, live_job *j)
{
    if (j->state && c->nsfree < LIVE_STATES)
        c->sfree[c->nsfree++] = j->state, j->state = NULL;
}

/* Done with j: back to the spares, of which a few are kept (under the lock): a queue that
 * filled while the thread waited would otherwise keep all its grids beside the stream's
 * copies of them. */
static void job_done(live_frames *c, live_job *j)
{
    c->queued--;
    c->states -= j->copied;
    c->queued_bytes -= job_bytes(c, j);
    state_back(c, j);
    if (c->nspare < LIVE_SPARES) {
        j->next = c->spare;
        c->spare = j;
        c->nspare++;
    } else {
        job_free(j);
    }
    pthread_cond_broadcast(&c->changed);
}

/* The calling thread's CPU time, s. */
static double thread_cpu_seconds(void)
{
    struct timespec ts;
    return clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts) ? 0 : ts.tv_sec + 1e-9 * ts.tv_nsec;
}

/* The frames thread: the jobs in the engine's order.  After a stop the frames not yet
 * begun are dropped, as the stream drops those not yet drawn; the range is still set. */
static void *live_main(void *arg)
{
    live_frames *c = arg;
    (void)pthread_setname_np(pthread_self(), "rupert-frames");
    /* never ahead of the engine, whose threads meet at barriers (as the stream's) */
    struct sched_param sp = {0};
    (void)pthread_setschedparam(pthread_self(), SCHED_IDLE, &sp);
    /* the stresses and the grid on this thread alone (field.c's loops are OpenMP's): a team
     * of its own would contend with the engine's threads for their cores */
    omp_set_num_threads(1);
    pthread_mutex_lock(&c->lock);
    for (;;) {
        while (!c->head && !c->quit)
            pthread_cond_wait(&c->changed, &c->lock);
        live_job *j = c->head;
        if (!j)
            break;
        c->head = j->next;
        if (!c->head)
            c->tail = NULL;
        bool stopped = c->stop && *c->stop && !j->release;
        bool skip = c->terr || stopped;
        c->busy = true;
        pthread_mutex_unlock(&c->lock);
        err_t e = {0};
        double t0 = thread_cpu_seconds();
        err_code rc = skip ? ERR_OK : frame_of_job(c, j, &e);
        double dt = thread_cpu_seconds() - t0;
        pthread_mutex_lock(&c->lock);
        c->busy = false;
        c->thread_s += dt;
        c->dropped += stopped && !c->terr;
        if (rc && !c->terr)
            c->terr = true, c->te = e;
        job_done(c, j);
    }
    pthread_mutex_unlock(&c->lock);
    return NULL;
}

/* The thread's error, once, into e. */
static err_code thread_error(live_frames *c, err_t *e)
{
    pthread_mutex_lock(&c->lock);
    err_code rc = ERR_OK;
    if (c->terr && !c->terr_told) {
        c->terr_told = true;
        *e = c->te;
        rc = c->te.code;
    }
    pthread_mutex_unlock(&c->lock);
    return rc;
}

/* A job for the next frame, its grid allocated, once the queue has room; NULL after a
 * renderer failure (the frames are over) or the thread's error (returned). */
static err_code take_job(live_frames *c, bool release, live_job **out, err_t *e)
{
    *out = NULL;
    size_t need = release ? 0 : job_fixed(c);
    pthread_mutex_lock(&c->lock);
    double t0 = clock_seconds();
    while (c->threaded && c->queued > 0 && (c->queued >= LIVE_QUEUE || c->queued_bytes + need > c->max_bytes) &&
           !c->failed && !c->terr)
        pthread_cond_wait(&c->changed, &c->lock);
    c->engine_wait_s += clock_seconds() - t0;
    /* the state copied while the thread has fewer than LIVE_STATES copies to do; else the
     * engine makes the grid itself, as soon as it would have had the thread done it */
    bool state = c->copy && !release && c->threaded && c->states < LIVE_STATES;
    void *sbuf = state && c->nsfree ? c->sfree[--c->nsfree] : NULL;
    bool over = c->failed && !release;
    live_job *j = over || c->terr ? NULL : c->spare;
    if (j)
        c->spare = j->next, c->nspare--;
    pthread_mutex_unlock(&c->lock);
    err_code rc = thread_error(c, e);
    if (!rc && !over && !j && !(j = calloc(1, sizeof *j)))
        rc = err_set(e, ERR_NOMEM, "cannot allocate a frame of the queue");
    if (rc || over || !j) {
        if (sbuf) { /* back, unused */
            pthread_mutex_lock(&c->lock);
            c->sfree[c->nsfree++] = sbuf;
            pthread_mutex_unlock(&c->lock);
        }
        return rc;
    }
    j->release = release;
    j->copied = false;
    j->copy = state;
    j->bytes = 0;
    j->n_brk = j->n_bonds = j->n_labels = 0;
    /* mapped, so that a freed grid or copy goes back to the system at once: the queue that
     * filled while the thread waited then leaves no heap beside the stream's copies */
    if (!release && !j->values) {
        void *p = mmap(NULL, c->fb.cells * sizeof(float), PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
        j->values = p == MAP_FAILED ? NULL : p;
        j->values_bytes = c->fb.cells * sizeof(float);
    }
    /* the state's buffers are LIVE_STATES at most, kept from job to job: a copy writes warm
     * pages, not fresh ones */
    if (state && !sbuf) {
        void *p = mmap(NULL, c->state_bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
        sbuf = p == MAP_FAILED ? NULL : p;
        if (sbuf) {
            pthread_mutex_lock(&c->lock);
            c->nsmade++;
            pthread_mutex_unlock(&c->lock);
        }
    }
    if (sbuf) {
        size_t n = c->lat->n;
        j->state = sbuf, j->state_bytes = c->state_bytes;
        j->sux = sbuf, j->suy = j->sux + n;
        j->svx = c->kind.velocity ? j->suy + n : NULL, j->svy = c->kind.velocity ? j->svx + n : NULL;
        j->smask = (uint8_t *)(j->suy + (c->kind.velocity ? 3 : 1) * n);
    }
    if (!release && (!j->values || (state && !j->state))) {
        job_free(j);
        return err_set(e, ERR_NOMEM, "cannot allocate a frame grid of %zu cells and its state", c->fb.cells);
    }
    *out = j;
    return ERR_OK;
}

/* A copy of n elements of size sz into *dst (capacity *cap, grown as needed); the job's
 * bytes count it. */
static err_code job_copy(live_job *j, void **dst, size_t *cap, const void *src, size_t n, size_t sz, err_t *e)
{
    if (n > *cap) {
        void *p = realloc(*dst, n * sz);
        if (!p)
            return err_set(e, ERR_NOMEM, "cannot copy a frame's %zu elements", n);
        *dst = p, *cap = n;
    }
    if (n)
        memcpy(*dst, src, n * sz);
    j->bytes += n * sz;
    return ERR_OK;
}

/* j into the queue, or done at once when there is no thread. */
static err_code give_job(live_frames *c, live_job *j, err_t *e)
{
    pthread_mutex_lock(&c->lock);
    c->queued++;
    c->states += j->copied;
    c->queued_bytes += job_bytes(c, j);
    if (!c->threaded) {
        pthread_mutex_unlock(&c->lock);
        double t0 = clock_seconds();
        err_code rc = frame_of_job(c, j, e);
        pthread_mutex_lock(&c->lock);
        c->thread_s += clock_seconds() - t0;
        job_done(c, j);
        pthread_mutex_unlock(&c->lock);
        return rc;
    }
    j->next = NULL;
    if (c->tail)
        c->tail->next = j;
    else
        c->head = j;
    c->tail = j;
    pthread_cond_broadcast(&c->changed);
    pthread_mutex_unlock(&c->lock);
    return ERR_OK;
}

/* --- the engine's part ---------------------------------------------------------------- */

static err_code frame_of(live_frames *c, const run_frame *fr, err_t *e);

err_code live_frame(live_frames *c, const run_frame *fr, err_t *e)
{
    double t0 = clock_seconds();
    err_code rc = frame_of(c, fr, e);
    c->engine_s += clock_seconds() - t0;
    return rc;
}

/* j back to the spares, unqueued (an error before it was given). */
static void job_unused(live_frames *c, live_job *j)
{
    pthread_mutex_lock(&c->lock);
    state_back(c, j);
    j->next = c->spare;
    c->spare = j;
    c->nspare++;
    pthread_mutex_unlock(&c->lock);
}

/* One rank: what the frame shows of the run's state, copied into j (u, the bond states,
 * the velocity for speed), on the engine's threads. */
static void copy_state(live_frames *c, live_job *j, const run_frame *fr)
{
    const step_state *st = fr->st;
    size_t n = fr->lat->n;
    const double *from[2] = {st->ux, st->uy};
    double *to[2] = {j->sux, j->suy};
    enum { BLOCK = 65536 };
    size_t nblk = (n + BLOCK - 1) / BLOCK;
#pragma omp parallel for schedule(static)
    for (size_t q = 0; q < 2 * nblk; q++) {
        size_t i0 = (q % nblk) * BLOCK, m = n - i0 < BLOCK ? n - i0 : BLOCK;
        memcpy(to[q / nblk] + i0, from[q / nblk] + i0, m * sizeof(double));
    }
    memcpy(j->smask, fr->lat->mask, n);
    if (c->kind.velocity)
        step_velocity(st, j->svx, j->svy);
    j->copied = true;
    c->copies++;
}

/* What a frame takes from the run's state, on the engine's thread: on one rank a copy of
 * it, on several the field of the rank's rows reduced into rank 0's grid (every rank takes
 * part); the breaks since the last frame; what the render keys read from the lattice's
 * bond states (the fragments, render.bonds).  The rest is the frames thread's. */
static err_code frame_of(live_frames *c, const run_frame *fr, err_t *e)
{
    const scene_t *s = c->s;
    const lattice_t *lat = fr->lat;
    /* The frame grid comes from the run's own lattice, at its first frame. */
    err_code rc = ERR_OK;
    if (!c->lat) {
        if ((rc = live_begin(c, fr, e)))
            return rc;
        c->lat = lat;
        if (c->rs && (rc = frames_add_flaws(&c->tb, lat, s, e)))
            return rc;
    }
    live_job *j = NULL;
    if (c->rs && (rc = take_job(c, false, &j, e)))
        return rc;
    if (c->copy && !j) /* the frames are over */
        return ERR_OK;
    double t0 = clock_seconds();
    if (j && j->copy) {
        copy_state(c, j, fr);
        c->copy_s += clock_seconds() - t0;
    } else {
        /* the field straight into the job's grids; on one rank render.magnify's too */
        frame_buf g = c->fb;
        if (j)
            g.values = j->values;
        if (j && c->copy)
            g.ux = j->ux, g.uy = j->uy;
        rc = field_of_rows(c, &g, fr, e); /* every rank of an MPI run takes part */
        if (j && c->copy)
            j->ux = g.ux, j->uy = g.uy;
        else
            c->fb.ux = g.ux, c->fb.uy = g.uy;
        c->grid_s += clock_seconds() - t0;
        if (rc && j)
            job_unused(c, j);
        if (rc || !j) /* another rank than 0, or the frames are over: its part is done */
            return rc;
    }
    j->t = fr->t, j->tn = fr->tn;
    size_t cells = c->fb.cells, cap;
    if ((rc = job_copy(j, (void **)&j->brk, &j->cap_brk, fr->new_breaks, fr->n_new_breaks, sizeof *j->brk, e)))
        goto fail;
    j->n_brk = fr->n_new_breaks;
    /* render.magnify reduced over the ranks: the field on the grid displaced by magnify u */
    if (!c->copy && s->render.magnify > 0) {
        cap = j->ux ? cells : 0;
        if ((rc = job_copy(j, (void **)&j->ux, &cap, c->fb.ux, cells, sizeof(float), e)))
            goto fail;
        cap = j->uy ? cells : 0;
        if ((rc = job_copy(j, (void **)&j->uy, &cap, c->fb.uy, cells, sizeof(float), e)))
            goto fail;
    }
    /* fragments as the analysis labels them: the fragment field at every frame; the layer
     * at the first frame from each snapshot on */
    bool relabel = c->fragment_field || (s->render.fragments && fr->snapshot_step >= 0 &&
                                         fr->snapshot_step != c->labelled);
    if (relabel) {
        if ((rc = frames_label_fragments(&c->fb, lat, NULL, s->analysis.min_fragment_area, NULL, e)))
            goto fail;
        c->labelled = fr->snapshot_step;
    }
    if (c->fragment_field || (s->render.fragments && c->labelled >= 0)) {
        cap = j->frag ? cells : 0;
        if ((rc = job_copy(j, (void **)&j->frag, &cap, c->fb.frag, cells, sizeof(uint32_t), e)))
            goto fail;
    } else {
        free(j->frag);
        j->frag = NULL;
    }
    /* render.bonds: every bond of the window, the window's breaks numbered */
    if (c->bond_view) {
        if ((rc = frames_keep_window_breaks(&c->fb, s->render.window, fr->new_breaks, fr->n_new_breaks, e)) ||
            (rc = frames_set_bonds(&c->fb, lat, s->render.window, c->fb.wbreaks, c->fb.n_wbreaks, fr->step, e)) ||
            (rc = job_copy(j, (void **)&j->bonds, &j->cap_bonds, c->fb.bonds, c->fb.n_bonds, sizeof *c->fb.bonds, e)) ||
            (rc = job_copy(j, (void **)&j->labels, &j->cap_labels, c->fb.labels, c->fb.n_labels,
                           sizeof *c->fb.labels, e)))
            goto fail;
        j->n_bonds = c->fb.n_bonds, j->n_labels = c->fb.n_labels;
    }
    return give_job(c, j, e);
fail:
    j->copied = false;
    job_unused(c, j);
    return rc;
}

/* Behind once the stream's queue, or the frames thread's, is more than half full; until
 * then they work in the engine's idle gaps and at the end of the run. */
bool live_behind(live_frames *c)
{
    pthread_mutex_lock(&c->lock);
    bool failed = c->failed;
    bool behind = c->queued > LIVE_QUEUE / 2 || c->queued_bytes > c->max_bytes / 2;
    pthread_mutex_unlock(&c->lock);
    return !failed && (behind || render_stream_behind(c->rs));
}

/* The stream's settings of scene s, without the stream. */
static live_frames *live_new(const scene_t *s)
{
    live_frames *sc = calloc(1, sizeof *sc);
    if (!sc)
        return NULL;
    sc->s = s;
    sc->fragment_field = !strcmp(s->render.field, "fragment");
    sc->bond_view = s->render.bonds_view && s->render.window_on; /* every rank's grid alike */
    derived_t der;
    err_t e = {0};
    if (derive_scene(s, &der, &e)) {
        free(sc);
        return NULL;
    }
    sc->kind = frames_field_of(s->render.field, &der, s->lattice.a);
    sc->sigma_min = !strcmp(s->render.field, "sigma_min");
    sc->range_known = true;
    pthread_mutex_init(&sc->lock, NULL);
    pthread_cond_init(&sc->changed, NULL);
    return sc;
}

live_frames *live_start_rank(const scene_t *s)
{
    return live_new(s);
}

live_frames *live_start(const scene_t *s, const char *out, render_backend backend,
                        volatile sig_atomic_t *stop)
{
    live_frames *sc = live_new(s);
    if (!sc)
        return NULL;
    sc->labelled = -1;
    sc->pooling = frames_range_pooled(s) && !sc->fragment_field; /* fragment ids have no range */
    derived_t der;
    err_t e = {0};
    derive_scene(s, &der, &e); /* as live_new did */
    sc->cl = der.mp.cl, sc->cs = der.mp.cs, sc->cr = der.mp.cr;
    size_t len = strlen(out) + 32;
    char *pat = malloc(len), *mp4 = malloc(len);
    bool ok = pat && mp4;
    if (ok) {
        snprintf(pat, len, "%s/frames", out);
        ok = outfile_mkdirs(pat, &e) == ERR_OK;
    }
    if (ok) {
        snprintf(pat, len, "%s/frames/frame_%%05d.png", out);
        snprintf(mp4, len, "%s/movie.mp4", out);
        render_stream_options so = {.render = {.width = s->render.width, .height = s->render.height,
                                               .backend = backend},
                                    .png_pattern = s->render.png ? pat : NULL,
                                    .mp4_path = s->render.mp4 ? mp4 : NULL,
                                    .fps = (int)lround(s->render.fps), .crf = s->render.crf,
                                    .preset = s->render.preset, .queue_mb = s->render.queue_mb,
                                    .stop = stop};
        render_error re = {0};
        if (render_stream_start(&sc->rs, &so, &re) != RENDER_OK) {
            fprintf(stderr, "rupert: warning: no frames: the renderer did not start: %s\n", re.msg);
            ok = false;
        } else if (sc->pooling) {
            render_stream_hold(sc->rs); /* until the range is known */
        }
    }
    free(pat), free(mp4);
    if (!ok) {
        live_free(sc);
        return NULL;
    }
    sc->range_known = !sc->pooling;
    sc->stop = stop;
    sc->max_bytes = (size_t)((s->render.queue_mb > 0 ? s->render.queue_mb : RENDER_QUEUE_MB) * 1048576.0);
    /* Without a thread the engine's own does the frames thread's part, as it comes. */
    sc->threaded = pthread_create(&sc->thread, NULL, live_main, sc) == 0;
    return sc;
}

void live_release(live_frames *lf)
{
    live_job *j = NULL;
    err_t e = {0};
    if (take_job(lf, true, &j, &e) == ERR_OK && j) /* after every frame, in the thread's order */
        give_job(lf, j, &e);
    /* a failure here (memory, the thread's error) is the thread's and live_summary's */
}

err_code live_summary(live_frames *lf, const char *out, err_t *e)
{
    /* the range once the thread has released the held frames */
    pthread_mutex_lock(&lf->lock);
    while (!lf->range_known && !lf->terr && (lf->head || lf->busy))
        pthread_cond_wait(&lf->changed, &lf->lock);
    pthread_mutex_unlock(&lf->lock);
    err_code rc0 = thread_error(lf, e);
    if (rc0)
        return rc0;
    char *rj = frames_range_json(&lf->tb, lf->s, lf->s->render.field, lf->kind.unit);
    json_buf j;
    json_init(&j);
    json_obj_begin(&j, NULL);
    json_raw(&j, "range", rj ? rj : "null");
    json_obj_end(&j);
    err_code rc = j.failed ? ERR_OK : summary_put(out, "render", j.s, e);
    json_free(&j);
    free(rj);
    return rc;
}

err_code live_finish(live_frames *sc, const char *out, int64_t frame_lent, int64_t steps, err_t *e)
{
    /* Last: the stream's writer finishes the PNG frames during the panels and the
     * analysis, on the core they leave idle. */
    render_stream_stats ss = {0};
    render_error re = {0};
    err_code rc = ERR_OK;
    report_progress("frames", 0, 1, "drawing and writing the queued frames");
    report_clear();
    if (sc->threaded) {
        pthread_mutex_lock(&sc->lock);
        sc->quit = true;
        pthread_cond_broadcast(&sc->changed);
        pthread_mutex_unlock(&sc->lock);
        pthread_join(sc->thread, NULL);
        sc->threaded = false;
    }
    err_t et = {0};
    err_code rt = thread_error(sc, &et); /* the frames thread's memory, after live_summary */
    if (render_stream_finish(sc->rs, &ss, &re) != RENDER_OK || sc->failed) {
        /* A renderer failure costs the frames, never the run; a full disk fails it. */
        err_t ef = {0};
        err_set(&ef, ERR_IO, "frames incomplete: %s", sc->failed ? sc->msg : re.msg);
        if (outfile_disk_check(out, &ef) == ERR_DISK_FULL)
            rc = ef.code, *e = ef;
        else
            fprintf(stderr, "rupert: warning: %s\n", ef.msg);
    } else {
        double n = ss.frames ? ss.frames : 1;
        report_log("rendered %d frames (ms each, wall / CPU of the stream's threads: drawing %.1f / %.1f, "
                "encoding %.1f / %.1f, PNG %.1f / %.1f; the run's own thread spent %.0f ms on them: %.0f ms "
                "copying the state for %d frames, whose grids the frames thread made, %.0f ms making the other grids "
                "(the stresses with them), %.0f ms waiting on the frames thread, whose CPU time on the grids, the strip "
                "chart, the range and the stream's copies was %.0f ms, and which waited %.0f ms on the stream; the run "
                "stepped on one thread fewer for %lld of %lld steps)",
                ss.frames, ss.render_ms / n, ss.render_cpu_ms / n, ss.encode_ms / n, ss.encode_cpu_ms / n,
                ss.png_ms / n, ss.png_cpu_ms / n, 1e3 * sc->engine_s, 1e3 * sc->copy_s, sc->copies, 1e3 * sc->grid_s,
                1e3 * sc->engine_wait_s, 1e3 * sc->thread_s, ss.submit_wait_ms, (long long)frame_lent,
                (long long)steps);
    }
    if (ss.dropped + sc->dropped)
        report_log("interrupted: %d queued frames dropped; frames/ and movie.mp4 hold the %d drawn",
                ss.dropped + sc->dropped, ss.frames);
    if (rt && rc == ERR_OK)
        rc = rt, *e = et;
    return rc;
}

void live_free(live_frames *sc)
{
    if (!sc)
        return;
    if (sc->threaded) { /* live_finish not reached */
        pthread_mutex_lock(&sc->lock);
        sc->quit = true;
        pthread_cond_broadcast(&sc->changed);
        pthread_mutex_unlock(&sc->lock);
        pthread_join(sc->thread, NULL);
    }
    for (int q = 0; q < 2; q++)
        for (live_job *j = q ? sc->head : sc->spare, *nx; j; j = nx) {
            nx = j->next;
            job_free(j);
        }
    for (int q = 0; q < sc->nsfree; q++)
        munmap(sc->sfree[q], sc->state_bytes);
    pthread_mutex_destroy(&sc->lock);
    pthread_cond_destroy(&sc->changed);
    frames_free(&sc->tb);
    frames_free(&sc->fb);
    free_geometry(&sc->tl);
    free(sc->eig);
    scratch_free(&sc->eng);
    scratch_free(&sc->thr);
    speed_strip_free(&sc->strip);
    free(sc);
}
