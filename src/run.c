/* run.c: a scene from start to end, with its outputs on a schedule of events. */
#include "run.h"

#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "clock.h"
#include "eigen.h"
#include "field.h"
#include "flaw.h"
#include "memory.h"
#include "par.h"
#include "snap.h"
#include "summary.h"
#include "writer.h"
#include "xdmf.h"

void run_result_free(run_result *r) { prestress_free(&r->ps); }

/* --- the dynamic stage ---------------------------------------------------------------- */

typedef struct dyn {
    const scene_t *s;
    const run_opts *o;
    run_result *r;
    step_state st;
    snap_file *f;
    writer *w;                  /* run.h5's writer thread on one rank (NULL: the loop writes) */
    writer_stats ws;
    bool lend_writer;           /* the loop's threads take every core: one fewer while it writes */
    int64_t nsteps;
    int64_t *snap_steps;        /* the snapshot event's listed steps, sorted, unique */
    size_t nsnap;
    struct trigger {
        bool on;
        int64_t every;          /* due at multiples of this many steps (0: not periodic) */
        int64_t last;           /* also due at this step (-1: none) */
        const int64_t *at;      /* also due at these steps (sorted) ... */
        size_t nat, next;       /* ... of which next is the first not yet reached */
        double every_s;         /* due when this much wall time passed since *since, s */
        double *since;
        bool at_end;            /* runs once more on the final state */
    } trig[RUN_NEVENTS];
    series_rec rec;             /* the step's energy record, when the series event is due */
    size_t nb;                  /* bonds the step broke */
    int64_t n0;                 /* the step's first index n */
    double now;                 /* wall clock after the step, s */
    bool stopping;              /* the stop event fired */
    break_rec *bbuf;            /* breaks not yet in the file */
    size_t nbbuf, cap_bbuf;
    break_rec *fbuf;            /* breaks since the last frame */
    size_t nfbuf, cap_fbuf;
    series_rec *sbuf;
    size_t nsbuf;
    double V0;                  /* the budget's reference H0 of the run (and of the run restarted) */
    double last_flush, last_progress;
    double seconds_output;      /* in the output events, gathers left out */
    int64_t last_snap;          /* step of the latest snapshot (-1: none yet) */
    char path[1100];            /* run.h5 */
} dyn;

/* Rows into run.h5: through the writer thread while it runs, else straight. */
static err_code put_breaks(dyn *d, const break_rec *r, size_t n, err_t *e)
{
    return d->w ? writer_breaks(d->w, r, n, e) : snap_append_breaks(d->f, r, n, e);
}

static err_code put_series(dyn *d, const series_rec *r, size_t n, err_t *e)
{
    return d->w ? writer_series(d->w, r, n, e) : snap_append_series(d->f, r, n, e);
}

static err_code flush_tables(dyn *d, err_t *e)
{
    if (!d->f) /* another rank than 0 of an MPI run: rank 0 writes */
        return ERR_OK;
    err_code rc = ERR_OK;
    if (d->nbbuf)
        rc = put_breaks(d, d->bbuf, d->nbbuf, e);
    d->nbbuf = 0;
    if (!rc && d->nsbuf)
        rc = put_series(d, d->sbuf, d->nsbuf, e);
    d->nsbuf = 0;
    if (!rc)
        rc = d->w ? writer_flush(d->w, e) : snap_flush(d->f, e);
    d->last_flush = clock_seconds();
    return rc;
}

/* On one rank the writer thread writes a copy of the state (writer.h) while the loop steps
 * on; on several every rank writes its own rows (step_snapshot).  Rank 0 then flushes the
 * tables. */
static err_code write_snapshot(dyn *d, err_t *e)
{
    d->r->counts.stress_field++;
    /* The stage's last snapshot: the loop waits for it next, the writer takes every core. */
    bool last = d->st.step == d->nsteps || d->stopping;
    err_code rc = d->w ? writer_snapshot(d->w, &d->st, d->V0, last, par_cores(), e)
                       : step_snapshot(&d->st, &d->r->der.mp, d->f, d->path, d->V0, e);
    if (!rc && d->f)
        rc = flush_tables(d, e);
    return rc;
}

static err_code emit_frame(dyn *d, err_t *e)
{
    const run_hooks *h = &d->o->hooks;
    const lattice_t *lat = d->st.lat;
    int k0 = d->st.own0, k1 = d->st.own1; /* each rank its own rows: no gather */
    if (!h->frame)
        return ERR_OK;
    d->r->counts.stress_field++; /* the hook's (live.c), from the state it is handed */
    run_frame fr = {.st = &d->st, .lat = lat, .mp = &d->r->der.mp, .row0 = k0, .row1 = k1,
                    .new_breaks = d->fbuf, .n_new_breaks = d->nfbuf, .step = d->st.step,
                    .snapshot_step = d->last_snap, .t = (double)d->st.step * d->st.dt,
                    .tn = step_tn(&d->st, d->st.step)};
    err_code rc = d->o->hooks.frame(d->o->hooks.ctx, &fr, e);
    d->nfbuf = 0;
    return rc;
}

/* The time loop's thread count, and OpenMP's for the frames' field with it. */
static void use_threads(step_state *st, int n)
{
    if (n != st->nthreads) {
        step_set_threads(st, n);
        omp_set_num_threads(n);
    }
}

/* Threads for the next step: one fewer than the most while the frame consumer falls
 * behind.  With every core stepping, its threads would get only the engine's idle gaps and
 * the engine would wait on the full queue with the cores half idle; an engine thread
 * preempted by them would hold the others at every barrier.  The frames' field
 * (field_compute) follows the same count. */
static void share_cores(dyn *d)
{
    const run_hooks *h = &d->o->hooks;
    int most = d->st.max_threads;
    bool lend = h->frame_behind && most > 1 && h->frame_behind(h->ctx);
    d->r->counts.frame_lent += lend;
    bool lend_w = !lend && most > 1 && d->w && d->lend_writer && writer_busy(d->w);
    d->r->counts.writer_lent += lend_w;
    use_threads(&d->st, lend || lend_w ? most - 1 : most);
}

static err_code keep_breaks(dyn *d, size_t nb, int64_t step, err_t *e)
{
    if (!d->f)
        return ERR_OK;
    for (size_t q = 0; q < nb; q++) {
        if (d->nbbuf == d->cap_bbuf) {
            err_code rc = put_breaks(d, d->bbuf, d->nbbuf, e);
            if (rc)
                return rc;
            d->nbbuf = 0;
        }
        step_break_record(&d->st, q, step, &d->bbuf[d->nbbuf]);
        if (d->o->hooks.frame) {
            if (d->nfbuf == d->cap_fbuf) {
                size_t nc = d->cap_fbuf ? 2 * d->cap_fbuf : 4096;
                break_rec *b = realloc(d->fbuf, nc * sizeof *b);
                if (!b)
                    return err_set(e, ERR_NOMEM, "cannot keep the breaks of a frame");
                d->fbuf = b, d->cap_fbuf = nc;
            }
            d->fbuf[d->nfbuf++] = d->bbuf[d->nbbuf];
        }
        d->nbbuf++;
    }
    return ERR_OK;
}

static int cmp_i64(const void *a, const void *b)
{
    int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
    return (x > y) - (x < y);
}

static err_code schedule_snapshots(dyn *d, err_t *e)
{
    const scene_t *s = d->s;
    double per = step_tn(&d->st, 1);
    size_t cap = (size_t)s->output.n_times + 2;
    if (s->output.dt_snap > 0)
        cap += (size_t)(s->dynamics.t_end / s->output.dt_snap) + 2;
    d->snap_steps = malloc(cap * sizeof *d->snap_steps);
    if (!d->snap_steps)
        return err_set(e, ERR_NOMEM, "cannot schedule snapshots");
    size_t k = 0;
    for (int i = 0; i < s->output.n_times; i++)
        d->snap_steps[k++] = llround(s->output.times[i] / per);
    if (s->output.dt_snap > 0)
        for (double t = 0; t <= s->dynamics.t_end + 1e-12 && k < cap - 1; t += s->output.dt_snap)
            d->snap_steps[k++] = llround(t / per);
    d->snap_steps[k++] = d->nsteps; /* the final state, always: restart and analysis need it */
    for (size_t i = 0; i < k; i++)
        if (d->snap_steps[i] > d->nsteps)
            d->snap_steps[i] = d->nsteps;
    qsort(d->snap_steps, k, sizeof *d->snap_steps, cmp_i64);
    size_t u = 0;
    for (size_t i = 0; i < k; i++)
        if (u == 0 || d->snap_steps[i] != d->snap_steps[u - 1])
            d->snap_steps[u++] = d->snap_steps[i];
    d->nsnap = u;
    return ERR_OK;
}

static err_code copy_history(dyn *d, err_t *e)
{
    break_rec *b = NULL;
    series_rec *sr = NULL;
    size_t nb = 0, ns = 0;
    err_code rc = snap_read_breaks(d->o->restart_h5, &b, &nb, e);
    if (!rc)
        rc = snap_read_series(d->o->restart_h5, &sr, &ns, e);
    size_t kb = 0, ks = 0;
    while (!rc && kb < nb && b[kb].step < d->o->restart_step)
        kb++;
    while (!rc && ks < ns && sr[ks].step <= d->o->restart_step) /* the state at the point is history */
        ks++;
    if (!rc && kb)
        rc = snap_append_breaks(d->f, b, kb, e);
    if (!rc && ks)
        rc = snap_append_series(d->f, sr, ks, e);
    free(b);
    free(sr);
    return rc;
}

/* The largest budget residual of the history up to the restart point, where the restarted
 * run's own samples take over: a run restarted from its last step reports its run's. */
static err_code history_budget(dyn *d, err_t *e)
{
    series_rec *sr = NULL;
    size_t ns = 0;
    err_code rc = snap_read_series(d->o->restart_h5, &sr, &ns, e);
    for (size_t k = 0; !rc && k < ns && sr[k].step <= d->o->restart_step; k++) {
        double scale = d->r->U0 > 0 ? d->r->U0
                                    : (fabs(d->V0) + fabs(sr[k].W_drive) > 0 ? fabs(d->V0) + fabs(sr[k].W_drive) : 1.0);
        double rel = fabs(sr[k].residual) / scale;
        if (rel > d->r->budget_residual)
            d->r->budget_residual = rel;
    }
    free(sr);
    return rc;
}

/* A run continued in its own run.h5: what was written after the restart point goes (later
 * snapshots, break rows from its step on, series rows after it). */
static err_code trim_history(dyn *d, err_t *e)
{
    int64_t S = d->o->restart_step;
    err_code rc = snap_drop_snapshots_after(d->f, S, e);
    if (!rc)
        rc = snap_truncate_breaks(d->f, S - 1, e);
    if (!rc)
        rc = snap_truncate_series(d->f, S, e);
    return rc;
}

/* --- the schedule: what the time loop does besides stepping ------------------------------
 *
 * One row per event: its stage_counts name, whether it runs before the step (on u_n) or
 * after it, and how its trigger follows from the scene.  The loop walks the rows; adding an
 * output is adding a row (and its action). */

static err_code ev_snapshot(dyn *d, err_t *e)
{
    /* Continued in place, the restart point is in the file already. */
    d->last_snap = d->st.step;
    if (d->o->restart_in_place && d->st.step == d->o->restart_step)
        return ERR_OK;
    return write_snapshot(d, e);
}

static err_code ev_frame(dyn *d, err_t *e) { return emit_frame(d, e); }

err_code run_check_energy(const series_rec *rec, double scale, double *rel, err_t *e)
{
    *rel = fabs(rec->residual) / scale;
    if (!isfinite(rec->K) || !isfinite(rec->V) || !isfinite(rec->residual) || !isfinite(*rel)) {
        *rel = 0;
        return err_set(e, ERR_NONFINITE, "the state became non-finite at step %lld (2 t c_r / L = %.4f): "
                       "K = %g, V = %g J/m", (long long)rec->step, rec->tn, rec->K, rec->V);
    }
    if (*rel > RUN_BUDGET_MAX)
        return err_set(e, ERR_NONFINITE,
                       "the energy budget residual reached %.3g of the energy scale at step %lld "
                       "(2 t c_r / L = %.4f), beyond the bound %g: the integration has lost the energy "
                       "balance (round-off keeps it near 1e-13); the outputs hold the states up to it",
                       *rel, (long long)rec->step, rec->tn, RUN_BUDGET_MAX);
    return ERR_OK;
}

/* The energy record of the step just taken (the step computed it because this event was
 * due): the budget residual, the non-finite check, a row of /series. */
static err_code ev_series(dyn *d, err_t *e)
{
    run_result *r = d->r;
    const series_rec *rec = &d->rec;
    /* Over U0, and the edges' work beside it when a boundary section loads the plate. */
    double ext = fabs(d->V0) + fabs(rec->W_drive) + fabs(rec->W_edges);
    double scale = r->U0 > 0 ? r->U0 + fabs(rec->W_edges) : ext > 0 ? ext : 1.0;
    double rel = 0;
    err_code bad = run_check_energy(rec, scale, &rel, e);
    if (rel > r->budget_residual)
        r->budget_residual = rel;
    if (bad || !d->f)
        return bad;
    d->sbuf[d->nsbuf++] = *rec;
    if (d->nsbuf == 64) {
        err_code rc = put_series(d, d->sbuf, d->nsbuf, e);
        if (rc)
            return rc;
        d->nsbuf = 0;
    }
    return ERR_OK;
}

static err_code ev_breaks(dyn *d, err_t *e) { return d->nb ? keep_breaks(d, d->nb, d->n0, e) : ERR_OK; }

static err_code ev_flush(dyn *d, err_t *e) { return flush_tables(d, e); }

static err_code ev_progress(dyn *d, err_t *e)
{
    const step_state *st = &d->st;
    d->o->hooks.progress(d->o->hooks.ctx, "dynamic", st->step, d->nsteps, step_tn(st, st->step), st->broken);
    d->last_progress = d->now;
    return ERR_OK;
}

static err_code ev_stop(dyn *d, err_t *e)
{
    if (*d->o->stop) {
        d->r->interrupted = true;
        d->stopping = true;
    }
    return ERR_OK;
}

static void plan_snapshot(dyn *d, struct trigger *t)
{
    /* In the loop the listed steps below nsteps; the final state, always, at the end. */
    size_t k = 0;
    while (k < d->nsnap && d->snap_steps[k] < d->st.step)
        k++;
    *t = (struct trigger){.on = true, .last = -1, .at = d->snap_steps, .nat = d->nsnap, .next = k,
                          .at_end = true};
}

static void plan_frame(dyn *d, struct trigger *t)
{
    const run_hooks *h = &d->o->hooks;
    /* Rank 0's plan on every rank of an MPI run: each frame gathers the plate there. */
    bool on = par_bcast_int(h->frame != NULL) != 0;
    int every = par_bcast_int(h->frame_every > 0 ? h->frame_every : 10);
    *t = (struct trigger){.on = on, .every = every, .last = -1, .at_end = on};
}

static void plan_series(dyn *d, struct trigger *t)
{
    int every = d->s->dynamics.series_every > 0 ? d->s->dynamics.series_every : 10;
    *t = (struct trigger){.on = true, .every = every, .last = d->nsteps - 1};
}

static void plan_breaks(dyn *d, struct trigger *t) { *t = (struct trigger){.on = true, .every = 1, .last = -1}; }

static void plan_flush(dyn *d, struct trigger *t)
{
    *t = (struct trigger){.on = true, .last = -1, .every_s = 2.0, .since = &d->last_flush};
}

static void plan_progress(dyn *d, struct trigger *t)
{
    bool on = d->o->hooks.progress != NULL;
    *t = (struct trigger){.on = on, .last = -1, .every_s = 0.5, .since = &d->last_progress, .at_end = on};
}

static void plan_stop(dyn *d, struct trigger *t)
{
    *t = (struct trigger){.on = d->o->stop != NULL, .every = 1, .last = -1};
}

static const struct event {
    const char *name; /* its stage_counts key, NULL: not counted there */
    bool after;       /* runs after the step (else before it, on u_n) */
    void (*plan)(dyn *d, struct trigger *t);
    err_code (*run)(dyn *d, err_t *e);
} events[RUN_NEVENTS] = {
    [RUN_EV_SNAPSHOT] = {"snapshot", false, plan_snapshot, ev_snapshot},
    [RUN_EV_SERIES] = {"series", true, plan_series, ev_series},
    [RUN_EV_BREAKS] = {NULL, true, plan_breaks, ev_breaks},
    [RUN_EV_FRAME] = {"frame", false, plan_frame, ev_frame},
    [RUN_EV_FLUSH] = {NULL, true, plan_flush, ev_flush},
    [RUN_EV_PROGRESS] = {NULL, true, plan_progress, ev_progress},
    [RUN_EV_STOP] = {NULL, true, plan_stop, ev_stop},
};

const char *run_event_name(int k) { return k >= 0 && k < RUN_NEVENTS ? events[k].name : NULL; }

/* Whether event k is due at the step from n0 (wall-clock triggers read d->now). */
static bool due(const dyn *d, int k, int64_t n0)
{
    const struct trigger *t = &d->trig[k];
    return t->on && ((t->every > 0 && n0 % t->every == 0) || n0 == t->last ||
                     (t->next < t->nat && t->at[t->next] == n0) ||
                     (t->every_s > 0 && d->now - *t->since > t->every_s));
}

/* Runs event k, timing the outputs (the gathers they wait in are counted apart). */
static err_code run_event(dyn *d, int k, err_t *e)
{
    double t0 = clock_seconds(), g0 = d->st.par_seconds_gather;
    err_code rc = events[k].run(d, e);
    if (k != RUN_EV_PROGRESS && k != RUN_EV_STOP)
        d->seconds_output += clock_seconds() - t0 - (d->st.par_seconds_gather - g0);
    return rc;
}

/* Runs the due events of one phase in table order. */
static err_code run_events(dyn *d, bool after, int64_t n0, err_t *e)
{
    for (int k = 0; k < RUN_NEVENTS; k++) {
        struct trigger *t = &d->trig[k];
        if (events[k].after != after || !due(d, k, n0))
            continue;
        err_code rc = run_event(d, k, e);
        if (rc)
            return rc;
        d->r->counts.event[k]++;
        if (t->next < t->nat && t->at[t->next] == n0)
            t->next++;
    }
    return ERR_OK;
}

/* The ranks of an MPI run agree after a phase that can fail or stop on one of them: an
 * error on any rank fails every rank (ERR_RANKS on the others), a stop on any stops all. */
static err_code agree(dyn *d, err_code rc, err_t *e)
{
    if (par_size() < 2)
        return rc;
    int v = par_max_int(rc && rc != ERR_INTERRUPTED ? 2 : d->stopping ? 1 : 0);
    if (v == 2 && !rc)
        rc = err_set(e, ERR_RANKS, "another rank of the run failed at step %lld", (long long)d->st.step);
    if (v == 1 && !d->stopping)
        d->r->interrupted = true, d->stopping = true;
    return rc;
}

static err_code dynamic_stage(const scene_t *s, const run_opts *o, lattice_t *lat, run_result *r,
                              err_t *e)
{
    dyn d = {.s = s, .o = o, .r = r, .cap_bbuf = 4096, .last_snap = -1};
    /* The stresses went to static.h5 and the summary already: freed before the dynamic
     * state is allocated (docs/performance.md, Memory per node). */
    prestress_free_stresses(&r->ps);
    /* Each rank holds and steps its own rows from here (one rank: all of them). */
    err_code rc = step_init_ranks(&d.st, lat, s, &r->der.mp, r->ps.T, r->ps.e, r->ps.ux, r->ps.uy, true, e);
    if (rc)
        return rc;
    /* The dynamic state holds its own copies: the static fields go (docs/performance.md,
     * Memory per node); the summary needs only the static stage's numbers. */
    prestress_free_fields(&r->ps);
    step_state *st = &d.st;
    d.nsteps = r->der.steps;
    r->t_end = s->dynamics.t_end;
    size_t n = lat->n;
    d.bbuf = malloc(d.cap_bbuf * sizeof *d.bbuf);
    d.sbuf = malloc(64 * sizeof *d.sbuf);
    /* Snapshots need no plate-sized buffer (step_snapshot writes slabs), nor do frames (the
     * hook's own). */
    if (!d.bbuf || !d.sbuf) {
        rc = err_set(e, ERR_NOMEM, "cannot allocate output buffers");
        goto done;
    }
    r->U0 = r->ps.U;
    r->Us0 = r->ps.U_spring;
    d.V0 = st->H0;
    char *path = d.path;
    snprintf(path, sizeof d.path, "%s/run.h5", o->out_dir);
    bool root = par_root(); /* rank 0 holds run.h5 open; every rank writes its rows of a snapshot */
    do { /* an error here leaves the block; the ranks agree on it below */
        if (o->restart_in_place) {
            /* The restart point is read (the file closed again) before the file opens to be
             * continued.  H0 comes with it: the energy budget continues where it was.  Every
             * rank reads it before rank 0 opens it for writing. */
            rc = step_load(st, o->restart_h5, o->restart_step, e);
            if (!rc)
                d.V0 = st->H0, rc = history_budget(&d, e);
            par_barrier();
            if (!rc && root &&
                ((rc = snap_open_rw(&d.f, path, e)) || (rc = snap_write_scene(d.f, s, &r->der, o->scene_yaml, e)) ||
                 (rc = trim_history(&d, e))))
                break;
            if (rc)
                break;
        } else if (!root) {
            if (o->restart_h5 && ((rc = step_load(st, o->restart_h5, o->restart_step, e)) || (d.V0 = st->H0, 0) ||
                                  (rc = history_budget(&d, e))))
                break;
        } else {
            /* The lattice as struck (bond_state0, the hole cut) before a restart point replaces
             * its bond states. */
            if ((rc = snap_create(&d.f, path, e)) || (rc = snap_write_scene(d.f, s, &r->der, o->scene_yaml, e)) ||
                (rc = snap_write_lattice(d.f, lat, e)))
                break;
            /* /breaks and /series exist from the start, empty until the first rows: a run with no
             * break, or one interrupted before it, still has its (empty) break log. */
            if ((rc = snap_append_breaks(d.f, NULL, 0, e)) || (rc = snap_append_series(d.f, NULL, 0, e)))
                break;
            if (o->restart_h5 && ((rc = step_load(st, o->restart_h5, o->restart_step, e)) || (d.V0 = st->H0, 0) ||
                                  (rc = history_budget(&d, e)) || (rc = copy_history(&d, e))))
                break;
        }
    } while (0);
    if ((rc = agree(&d, rc, e)) || (rc = schedule_snapshots(&d, e)))
        goto done;
    /* One rank: run.h5's writes go to a thread of their own from here (writer.h), with the
     * cores the loop leaves, or one (and the loop lends it one of its own while it writes). */
    if (d.f && par_size() == 1) {
        int most = st->max_threads, cores = par_cores();
        d.lend_writer = most >= cores;
        if ((rc = writer_start(&d.w, d.f, path, &r->der.mp, cores > most ? cores - most : 1, e)))
            goto done;
    }
    double t0 = clock_seconds();
    d.last_flush = d.last_progress = d.now = t0;
    for (int k = 0; k < RUN_NEVENTS; k++)
        events[k].plan(&d, &d.trig[k]);
    int64_t first = st->step;
    while (st->step < d.nsteps && !d.stopping) {
        int64_t n0 = st->step;
        if (d.w && (rc = writer_status(d.w, e))) /* a write failed: the run stops as it would in it */
            goto done;
        share_cores(&d);
        bool before = due(&d, RUN_EV_SNAPSHOT, n0) || due(&d, RUN_EV_FRAME, n0); /* the same on every rank */
        rc = run_events(&d, false, n0, e);
        if (before)
            rc = agree(&d, rc, e);
        if (rc)
            goto done;
        bool energy = due(&d, RUN_EV_SERIES, n0);
        d.n0 = n0, d.nb = 0;
        if ((rc = step_advance(st, energy, &d.rec, &d.nb, e)))
            goto done;
        d.now = clock_seconds();
        if ((rc = agree(&d, run_events(&d, true, n0, e), e)))
            goto done;
    }
    /* The final state: a snapshot (a restart point), a frame, the progress line. */
    for (int k = 0; k < RUN_NEVENTS; k++)
        if (d.trig[k].at_end) {
            rc = run_event(&d, k, e);
            if (k == RUN_EV_SNAPSHOT || k == RUN_EV_FRAME) /* collective: on every rank */
                rc = agree(&d, rc, e);
            if (rc)
                goto done;
            r->counts.event[k]++;
        }
    /* The stage ends with its last snapshot on disk: the writer's queue drained. */
    if (d.w) {
        double tw = clock_seconds();
        rc = writer_drain(d.w, e);
        d.seconds_output += clock_seconds() - tw;
        if (rc)
            goto done;
    }
    r->seconds_dynamic = clock_seconds() - t0;
    r->seconds_halo = st->par_seconds_halo;
    r->seconds_gather = st->par_seconds_gather;
    r->seconds_output = d.seconds_output;
    {
        double mine = st->par_halo_bytes, *all = NULL;
        size_t cap = 0, counts[par_size()];
        if (par_allgather(&mine, 1, &all, &cap, counts)) {
            double sum = 0;
            for (int q = 0; q < par_size(); q++)
                sum += all[q];
            r->halo_bytes_per_step = st->step > first ? sum / (double)(st->step - first) : 0;
        }
        free(all);
    }
    r->steps = st->step;
    r->broken = st->broken;
    r->node_steps_per_second = r->seconds_dynamic > 0 ? (double)(st->step - first) * (double)n / r->seconds_dynamic : 0;
    /* The final energies: each rank its own rows' partials, summed in row order on every
     * rank (the one-rank bits; no rank gathers the plate for them). */
    double *rs = calloc(2 * (size_t)lat->nrows, sizeof *rs);
    if (par_any(!rs)) { /* collective: every rank leaves together */
        rc = rs ? err_set(e, ERR_RANKS, "another rank could not allocate the final sums")
                : err_set(e, ERR_NOMEM, "cannot allocate the final sums");
        free(rs);
        goto done;
    }
    field_stored_energy_rows(lat, &r->der.mp, st->ux, st->uy, st->e, st->own0, st->own1, rs);
    field_spring_energy_rows(lat, r->der.kn, r->der.kt, st->ux, st->uy, st->own0, st->own1, rs + lat->nrows);
    step_rows_share(st, rs);
    step_rows_share(st, rs + lat->nrows);
    r->U1 = field_stored_energy_sum(lat, rs);
    r->Us1 = field_spring_energy_sum(lat, s->material.rho, rs + lat->nrows);
    free(rs);
    r->counts.step = st->counts;
    if (r->interrupted)
        rc = err_set(e, ERR_INTERRUPTED, "interrupted at step %lld of %lld; outputs hold everything up to it",
                     (long long)st->step, (long long)d.nsteps);
done:
    if (d.w) { /* everything queued is written, also after a failure (the file as the loop left it) */
        writer_stop(d.w, &d.ws);
        d.w = NULL;
    }
    r->seconds_writer = d.ws.seconds_busy;
    r->seconds_output_wait = d.ws.seconds_wait;
    r->output_waits = d.ws.waits;
    r->seconds_snapshot_copy = d.ws.seconds_copy;
    r->snapshot_copy_bytes = d.ws.copy_bytes;
    if (st->max_threads > 0) /* back from share_cores */
        use_threads(st, st->max_threads);
    if (d.f) {
        err_t e2 = {0};
        if (rc == ERR_OK || rc == ERR_INTERRUPTED)
            rc = flush_tables(&d, rc ? &e2 : e) ? (rc ? rc : ERR_HDF5) : rc;
        else
            flush_tables(&d, &e2);
        snap_close(d.f, &e2);
        /* The ParaView sidecar, also for a run that stopped early: it describes the
         * snapshots the file holds. */
        err_code xrc = xdmf_write_beside(path, rc ? &e2 : e);
        if (rc == ERR_OK)
            rc = xrc;
    }
    r->counts.step = st->counts;
    r->steps = st->step;
    r->broken = st->broken;
    free(d.bbuf), free(d.fbuf), free(d.sbuf), free(d.snap_steps);
    step_free(st);
    return rc;
}

err_code run_scene(const scene_t *s, const run_opts *o, run_result *r, err_t *e)
{
    memset(r, 0, sizeof *r);
    r->ranks = par_size();
    r->threads = omp_get_max_threads();
    err_code rc = derive_scene(s, &r->der, e);
    if (rc)
        return rc;
    bool dynamic = s->dynamics.on && !o->static_only;
    if (dynamic && (rc = derive_check_dt(s, &r->der, e)))
        return rc;
    lattice_t lat;
    if ((rc = lattice_create(&lat, s, e)))
        return rc;
    flaw_cut(&lat, s); /* before the static stage, which then carries the flaws */
    r->nodes = lat.n;
    r->bonds = lat.nbonds;
    if (dynamic && par_size() > 1 && lat.nrows < 2 * par_size()) {
        rc = err_set(e, ERR_DECOMPOSE, "%d ranks need at least %d rows, the plate has %d: expected at most %d ranks",
                     par_size(), 2 * par_size(), lat.nrows, lat.nrows / 2);
        goto done;
    }
    if (o->hooks.progress)
        o->hooks.progress(o->hooks.ctx, "static", 0, 1, 0, 0);
    double t0 = clock_seconds();
    /* The ranks share the one static solve, each on its rows (docs/scaling.md). */
    rc = prestress_solve_ranks(s, &lat, &r->der.mp, o->cache_dir, o->stop, true, &r->ps, e);
    if (par_size() > 1 && par_any(rc != ERR_OK) && !rc)
        rc = err_set(e, ERR_RANKS, "another rank's static stage failed");
    if (rc == ERR_INTERRUPTED)
        r->interrupted = true;
    r->seconds_static = clock_seconds() - t0;
    r->peak_bytes_static = memory_peak_bytes();
    if (rc)
        goto done;
    /* A plate loaded by its edges and not struck breaks where the static state reaches the
     * threshold, at the first step: that is how a flaw starts to run (docs/model.md §6a). */
    bool edge_loaded = s->boundary.on && !s->impact.on;
    if (s->fracture.on && !edge_loaded) {
        bool el = s->fracture.measure == MEASURE_ELASTIC;
        double smax = el ? r->ps.bond_strain_max_elastic : r->ps.bond_strain_max;
        double eb = r->der.eps_b_min;
        if (eb <= smax && s->fracture.input == TOUGH_EPS_B) {
            rc = err_set_at(e, ERR_EPS_B_TOO_LOW, s->threshold_at.file, s->threshold_at.line, "fracture.eps_b",
                            "the breaking strain %.6g%s is at or below the largest %s bond strain "
                            "of the pre-stressed plate, %.6g: the plate would break before it is "
                            "struck; expected fracture.eps_b above %.6g",
                            eb, s->fracture.eps_b_scatter != 0 ? " (lowest with scatter)" : "",
                            el ? "elastic" : "total", smax, smax);
            goto done;
        }
        if (eb <= smax) {
            /* eps_b falls as a^-1/2: the spacing at which the (lowest) threshold clears the
             * static strain, which itself hardly depends on a. */
            const toughness_t t = r->der.tough;
            double v = s->fracture.input == TOUGH_G_C ? s->fracture.G_c : s->fracture.K_Ic;
            double amax = toughness_max_spacing(&t, smax / (1.0 - fabs(s->fracture.eps_b_scatter)));
            const char *key = s->fracture.input == TOUGH_G_C ? "fracture.G_c" : "fracture.K_Ic";
            rc = err_set_at(e, ERR_EPS_B_TOO_LOW, s->threshold_at.file, s->threshold_at.line, key,
                            "%s = %g gives the breaking strain %.6g%s at lattice.a = %g m, at or "
                            "below the largest %s bond strain of the pre-stressed plate, %.6g: the "
                            "plate would break before it is struck; needs lattice.a <= %.3g m",
                            key, v, eb, s->fracture.eps_b_scatter != 0 ? " (lowest with scatter)" : "",
                            s->lattice.a, el ? "elastic" : "total", smax, amax);
            goto done;
        }
    }
    if (o->hooks.outputs)
        rc = o->hooks.outputs(o->hooks.ctx, s, e);
    if (par_size() > 1 && par_any(rc != ERR_OK) && !rc)
        rc = err_set(e, ERR_RANKS, "rank 0 could not write the outputs");
    char spath[1100];
    snprintf(spath, sizeof spath, "%s/static.h5", o->out_dir);
    /* Every rank writes its rows of static.h5 (rank 0 alone when the fields are whole);
     * rank 0 says whether a continued run has it already. */
    bool have = o->restart_in_place && par_root() && access(spath, F_OK) == 0;
    if (par_size() > 1)
        have = par_bcast_int(have);
    if (!rc && s->output.fields_static && !have) {
        rc = prestress_write(&r->ps, s, &lat, &r->der, o->scene_yaml, spath, e);
        if (!rc && par_root())
            rc = xdmf_write_beside(spath, e);
    }
    /* Rank 0's outputs failed: every rank of an MPI run stops here. */
    if (dynamic && par_size() > 1 && par_any(rc != ERR_OK) && !rc)
        rc = err_set(e, ERR_RANKS, "rank 0 could not write the outputs");
    if (rc)
        goto done;
    if (dynamic) {
        r->dynamic = true;
        rc = dynamic_stage(s, o, &lat, r, e);
        r->peak_bytes_dynamic = memory_peak_bytes();
    }
done:
    lattice_destroy(&lat);
    return rc;
}

err_code run_write_memory(const run_result *r, const char *dir, err_t *e)
{
    size_t peak = memory_peak_bytes();
    json_buf j;
    json_init(&j);
    json_obj_begin(&j, NULL);
    json_int(&j, "peak_bytes_static", (long long)r->peak_bytes_static);
    json_int(&j, "peak_bytes_dynamic", (long long)r->peak_bytes_dynamic);
    json_int(&j, "peak_bytes", (long long)peak);
    json_num(&j, "peak_bytes_per_node", r->nodes ? (double)peak / (double)r->nodes : 0.0);
    json_obj_end(&j);
    err_code rc = j.failed ? err_set(e, ERR_NOMEM, "summary") : summary_put(dir, "memory", j.s, e);
    json_free(&j);
    return rc;
}

static void put_xy(json_buf *j, const char *key, double x, double y)
{
    json_arr_begin(j, key);
    json_num(j, NULL, x);
    json_num(j, NULL, y);
    json_arr_end(j);
}

err_code run_write_summary(const scene_t *s, const run_result *r, const char *dir, err_t *e)
{
    /* Positions in the plate frame. */
    double ang = s->lattice.angle_deg * M_PI / 180.0, c = cos(ang), sn = sin(ang);
    if (s->lattice.angle_deg == 0.0)
        c = 1.0, sn = 0.0;
    const field_extremes *x = &r->ps.ext;
    char buf[256];
    err_code rc;
#define TOP(key, fmt, val)                                                                 \
    snprintf(buf, sizeof buf, fmt, val);                                                   \
    if ((rc = summary_put(dir, key, buf, e)))                                              \
        return rc;
    TOP("scene", "\"%s\"", s->name)
    TOP("nodes", "%zu", r->nodes)
    TOP("bonds", "%zu", r->bonds)
    TOP("ranks", "%d", r->ranks)
    TOP("threads", "%d", r->threads)
    TOP("c_l", "%.10g", r->der.mp.cl)
    TOP("c_s", "%.10g", r->der.mp.cs)
    TOP("c_r", "%.10g", r->der.mp.cr)
    TOP("k_n", "%.10g", r->der.kn)
    TOP("k_t", "%.10g", r->der.kt)
    TOP("interrupted", "%s", r->interrupted ? "true" : "false")
#undef TOP
    json_buf j;
    json_init(&j);
    json_obj_begin(&j, NULL);
    json_num(&j, "sigma_e_max_MPa", x->smax * 1e-6);
    put_xy(&j, "sigma_e_max_at_m", c * x->smax_x - sn * x->smax_y, sn * x->smax_x + c * x->smax_y);
    json_num(&j, "sigma_e_min_MPa", x->smin * 1e-6);
    put_xy(&j, "sigma_e_min_at_m", c * x->smin_x - sn * x->smin_y, sn * x->smin_x + c * x->smin_y);
    json_num(&j, "bond_strain_max", r->ps.bond_strain_max);
    json_num(&j, "bond_strain_max_elastic", r->ps.bond_strain_max_elastic);
    json_str(&j, "solver", r->ps.stats.method ? r->ps.stats.method : "none");
    json_int(&j, "iterations", r->ps.stats.iterations);
    json_num(&j, "relative_residual", r->ps.stats.relative_residual);
    json_num(&j, "seconds", r->seconds_static);
    json_num(&j, "solver_seconds", r->ps.stats.seconds);
    json_int(&j, "ranks", r->ps.stats.ranks);
    json_int(&j, "levels_split", r->ps.stats.levels_split);
    json_bool(&j, "from_cache", r->ps.from_cache);
    json_num(&j, "stored_energy_J_per_m", r->ps.U);
    json_num(&j, "spring_energy_J_per_m", r->ps.U_spring);
    json_obj_end(&j);
    rc = j.failed ? err_set(e, ERR_NOMEM, "summary") : summary_put(dir, "static", j.s, e);
    json_free(&j);
    if (!rc && s->fracture.on) {
        /* The threshold at this spacing, in all four forms (docs/model.md §5a). */
        const toughness_t t = r->der.tough;
        json_init(&j);
        json_obj_begin(&j, NULL);
        json_num(&j, "eps_b", t.eps_b);
        json_num(&j, "G_c_J_per_m2", t.G_c);
        json_num(&j, "K_Ic_Pa_sqrt_m", t.K_Ic);
        json_num(&j, "strength_MPa", t.strength * 1e-6);
        json_str(&j, "input", toughness_input_name(t.input));
        json_num(&j, "C", t.C);
        json_obj_end(&j);
        rc = j.failed ? err_set(e, ERR_NOMEM, "summary") : summary_put(dir, "fracture", j.s, e);
        json_free(&j);
    }
    if (!rc)
        rc = run_write_memory(r, dir, e);
    if (rc || !r->dynamic)
        return rc;
    json_init(&j);
    json_obj_begin(&j, NULL);
    json_int(&j, "steps", r->steps);
    json_num(&j, "dt_s", r->der.dt);
    json_int(&j, "bonds_broken", r->broken);
    json_num(&j, "t_end", r->t_end);
    json_num(&j, "seconds", r->seconds_dynamic);
    json_num(&j, "node_steps_per_second", r->node_steps_per_second);
    json_num(&j, "seconds_halo", r->seconds_halo);
    json_num(&j, "seconds_gather", r->seconds_gather);
    json_num(&j, "seconds_output", r->seconds_output);
    json_num(&j, "seconds_output_wait", r->seconds_output_wait);
    json_int(&j, "output_waits", r->output_waits);
    json_num(&j, "seconds_writer", r->seconds_writer);
    json_num(&j, "seconds_snapshot_copy", r->seconds_snapshot_copy);
    json_num(&j, "snapshot_copy_bytes_per_node", r->nodes ? (double)r->snapshot_copy_bytes / (double)r->nodes : 0.0);
    json_num(&j, "halo_bytes_per_step", r->halo_bytes_per_step);
    json_num(&j, "stored_energy_initial_J_per_m", r->U0);
    json_num(&j, "stored_energy_final_J_per_m", r->U1);
    json_num(&j, "spring_energy_initial_J_per_m", r->Us0);
    json_num(&j, "spring_energy_final_J_per_m", r->Us1);
    json_num(&j, "energy_budget_residual", r->budget_residual);
    json_obj_begin(&j, "stage_counts");
    json_int(&j, "bond_forces", r->counts.step.bond_forces);
    json_int(&j, "inelastic_loads", r->counts.step.inelastic_loads);
    json_int(&j, "strain", r->counts.step.strain);
    json_int(&j, "break_check", r->counts.step.break_check);
    json_int(&j, "drive", r->counts.step.drive);
    json_int(&j, "energy", r->counts.step.energy);
    json_int(&j, "stress_field", r->counts.stress_field);
    for (int k = 0; k < RUN_NEVENTS; k++)
        if (run_event_name(k))
            json_int(&j, run_event_name(k), r->counts.event[k]);
    json_int(&j, "frame_lent_steps", r->counts.frame_lent);
    json_int(&j, "writer_lent_steps", r->counts.writer_lent);
    json_obj_end(&j);
    json_obj_end(&j);
    rc = j.failed ? err_set(e, ERR_NOMEM, "summary") : summary_put(dir, "dynamic", j.s, e);
    json_free(&j);
    return rc;
}
