/* live.c: a running scene's frames: frame data from the time loop, held until the colour
 * range is known, into the renderer's stream. */
#include "live.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "clock.h"
#include "derive.h"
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
    render_track *tracks;       /* and the tips' tracks (render.layers.tips) */
    size_t n_tracks;
} frame_parts;

typedef struct live_frames {
    const scene_t *s;
    frame_buf fb;
    render_stream *rs;
    double cl, cs;
    frames_field_kind kind; /* render.field: its scale, unit and label */
    bool fragment_field;    /* render.field fragment: relabelled every frame */
    bool bond_view;         /* render.bonds (with render.window) */
    bool by_rows;           /* each MPI rank's rows reduced to the grid (live_by_rows) */
    int64_t labelled;       /* render.layers.fragments: the snapshot step of fb.frag (-1: none) */
    float *node;            /* the field per node */
    double *va, *vb, *vc, *vd; /* vectors per node: plate frame (va, vb), lattice frame (vc, vd) */
    size_t sent_broken; /* broken bonds of the last frame submitted */
    bool pooling;       /* render.range auto or symlog, the range not yet known: the stream
                           holds the frames (render_stream_hold) */
    render_range_sample smp;
    speed_strip strip;  /* the crack-tip speeds of the strip chart */
    double cr;
    double engine_s;    /* the run's own thread in live_frame, s */
    bool failed;
    char msg[512];
} live_frames;

/* Submits a frame of the run's settings with what h holds. */
static void submit(live_frames *c, const frame_parts *h)
{
    render_frame f = frames_frame(&c->fb, c->s, c->kind.scale, c->cl, c->cs, h->t, h->tn);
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
        c->failed = true;
        snprintf(c->msg, sizeof c->msg, "%s", re.msg);
    }
}

/* The range from the pooled sample, into the held frames, which the stream then draws. */
static void release_held(live_frames *c)
{
    if (!c->pooling)
        return;
    c->pooling = false;
    frames_set_range(&c->fb, &c->smp);
    render_range_free(&c->smp);
    render_frame f = frames_frame(&c->fb, c->s, c->kind.scale, c->cl, c->cs, 0, 0); /* its limits */
    render_stream_release(c->rs, &f.field);
}

/* The frame grid of the first frame, from the run's own lattice at the frames' pixels, and
 * the node arrays the field and render.magnify need (the stresses need none). */
static err_code live_begin(live_frames *c, const lattice_t *lat, err_t *e)
{
    const scene_t *s = c->s;
    bool bar = !c->fragment_field && !s->render.fragments; /* fragment frames have none */
    err_code rc = frames_init_view(&c->fb, lat, s->render.width, s->render.height,
                                   s->render.window_on ? s->render.window : NULL, bar, e);
    if (rc)
        return rc;
    c->fb.magnitude = c->kind.magnitude;
    size_t n = lat->n;
    bool vectors = !c->kind.stress || s->render.magnify > 0;
    if (!c->kind.stress)
        c->node = malloc(n * sizeof *c->node);
    if (vectors)
        c->va = malloc(n * sizeof(double)), c->vb = malloc(n * sizeof(double));
    if (c->kind.velocity)
        c->vc = malloc(n * sizeof(double)), c->vd = malloc(n * sizeof(double));
    if ((!c->kind.stress && !c->node) || (vectors && (!c->va || !c->vb)) || (c->kind.velocity && (!c->vc || !c->vd)))
        return err_set(e, ERR_NOMEM, "cannot allocate the frames' fields of %zu nodes", n);
    return ERR_OK;
}

/* Plate-frame vectors of the nodes i0 .. i1 into c->va, c->vb: the displacement u_n, or the
 * velocity. */
static void plate_vectors(live_frames *c, const step_state *st, bool velocity, size_t i0, size_t i1)
{
    const lattice_t *lat = st->lat;
    const double *x = st->ux, *y = st->uy;
    if (velocity) {
        step_velocity(st, c->vc, c->vd);
        x = c->vc, y = c->vd;
    }
    for (size_t i = i0; i < i1; i++)
        lattice_vec_to_plate(lat, x[i], y[i], &c->va[i], &c->vb[i]);
}

/* The frame's field into the grid from the rows the frame holds (a rank's own, or all), the
 * ranks' grids reduced into rank 0's. */
static void field_of_rows(live_frames *c, const run_frame *fr)
{
    const lattice_t *lat = fr->lat;
    const float *v = fr->smax;
    if (!strcmp(c->s->render.field, "sigma_min")) {
        v = fr->smin;
    } else if (!c->kind.stress) {
        size_t i0 = lat->row_start[fr->row0], i1 = lat->row_start[fr->row1];
        plate_vectors(c, fr->st, c->kind.velocity, i0, i1);
        frames_magnitude(c->va + i0, c->vb + i0, i1 - i0, c->node + i0);
        v = c->node;
    }
    frames_set_field_rows(&c->fb, lat, v, fr->row0, fr->row1);
    if (c->by_rows && par_size() > 1)
        par_reduce_f32(c->fb.values, c->fb.cells, frames_combine);
}

static err_code frame_of(live_frames *c, const run_frame *fr, err_t *e);

err_code live_frame(live_frames *c, const run_frame *fr, err_t *e)
{
    double t0 = clock_seconds();
    err_code rc = frame_of(c, fr, e);
    c->engine_s += clock_seconds() - t0;
    return rc;
}

static err_code frame_of(live_frames *c, const run_frame *fr, err_t *e)
{
    const scene_t *s = c->s;
    const lattice_t *lat = fr->lat;
    /* The frame grid comes from the run's own lattice, at its first frame. */
    err_code rc = ERR_OK;
    if (!c->fb.values && !(rc = live_begin(c, lat, e)) && c->rs)
        rc = frames_add_flaws(&c->fb, lat, s, e);
    if (rc)
        return rc;
    field_of_rows(c, fr); /* render.field; every rank of an MPI run takes part */
    if (!c->rs || c->failed) /* another rank than 0: its part is done */
        return ERR_OK;
    rc = frames_add_breaks(&c->fb, lat, fr->new_breaks, fr->n_new_breaks, true, e);
    if (rc)
        return rc;
    frame_parts now = {.values = c->fb.values, .breaking = c->fb.breaking, .n_breaking = c->fb.n_breaking,
                      .n_broken = c->fb.n_broken, .t = fr->t, .tn = fr->tn};
    /* render.magnify: the field on the grid displaced by magnify u */
    if (s->render.magnify > 0) {
        plate_vectors(c, fr->st, false, 0, lat->n);
        if ((rc = frames_set_displacement(&c->fb, lat, c->va, c->vb, e)))
            return rc;
        now.ux = c->fb.ux, now.uy = c->fb.uy;
    }
    /* fragments as the analysis labels them: the fragment field at every frame; the layer
     * at the first frame from each snapshot on */
    bool relabel = c->fragment_field || (s->render.fragments && fr->snapshot_step >= 0 &&
                                         fr->snapshot_step != c->labelled);
    if (relabel) {
        if ((rc = frames_label_fragments(&c->fb, lat, NULL, s->analysis.min_fragment_area, NULL, e)))
            return rc;
        c->labelled = fr->snapshot_step;
    }
    if (c->fragment_field || (s->render.fragments && c->labelled >= 0))
        now.frag = c->fb.frag;
    /* render.bonds: every bond of the window, the window's breaks numbered */
    if (c->bond_view) {
        if ((rc = frames_keep_window_breaks(&c->fb, s->render.window, fr->new_breaks, fr->n_new_breaks, e)) ||
            (rc = frames_set_bonds(&c->fb, lat, s->render.window, c->fb.wbreaks, c->fb.n_wbreaks, fr->step, e)))
            return rc;
        now.bonds = c->fb.bonds, now.n_bonds = c->fb.n_bonds;
        now.labels = c->fb.labels, now.n_labels = c->fb.n_labels;
    }
    /* the tips follow the break log frame by frame, held or not */
    if ((rc = speed_strip_update(&c->strip, lat, fr->new_breaks, fr->n_new_breaks, fr->st->dt, c->cr,
                                 lat->size, s->dynamics.t_end, c->cs / c->cr, fr->tn, &now.strip, e)))
        return rc;
    if (s->render.tips) { /* render.layers.tips */
        const render_track *tracks = NULL;
        if ((rc = speed_strip_tracks(&c->strip, &tracks, &now.n_tracks, e)))
            return rc;
        now.tracks = (render_track *)tracks; /* the strip's own, copied where held */
        now.strip.key_vmax = FRAMES_TRACKS_VMAX;
    }
    if (c->pooling) { /* the static state and the early frames set the movie's range */
        render_error re = {0};
        if (render_range_add(&c->smp, now.values, c->fb.cells, c->kind.scale, &re) != RENDER_OK)
            return err_set(e, ERR_NOMEM, "colour range: %s", re.msg);
    }
    submit(c, &now); /* held by the stream while pooling */
    if (c->pooling && fr->tn >= FRAMES_RANGE_TN - 1e-9)
        release_held(c);
    return ERR_OK;
}

/* Behind once the stream's queue is more than half full; until then it draws in the
 * engine's idle gaps and at the end of the run. */
bool live_behind(const live_frames *c)
{
    return !c->failed && render_stream_behind(c->rs);
}

bool live_by_rows(const scene_t *s)
{
    return !(s->render.magnify > 0);
}

/* The stream's settings of scene s, without the stream. */
static live_frames *live_new(const scene_t *s)
{
    live_frames *sc = calloc(1, sizeof *sc);
    if (!sc)
        return NULL;
    sc->s = s;
    sc->by_rows = live_by_rows(s);
    sc->fragment_field = !strcmp(s->render.field, "fragment");
    derived_t der;
    err_t e = {0};
    if (derive_scene(s, &der, &e)) {
        free(sc);
        return NULL;
    }
    sc->kind = frames_field_of(s->render.field, &der, s->lattice.a);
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
    sc->bond_view = s->render.bonds_view && s->render.window_on;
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
        free(sc);
        return NULL;
    }
    return sc;
}

void live_release(live_frames *lf)
{
    release_held(lf);
}

err_code live_summary(const live_frames *lf, const char *out, err_t *e)
{
    char *rj = frames_range_json(&lf->fb, lf->s, lf->s->render.field, lf->kind.unit);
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
                "encoding %.1f / %.1f, PNG %.1f / %.1f; the run's own thread spent %.0f ms on them besides the stresses, of which it "
                "waited %.0f ms on the frames, and stepped on one thread fewer for %lld of %lld steps)",
                ss.frames, ss.render_ms / n, ss.render_cpu_ms / n, ss.encode_ms / n, ss.encode_cpu_ms / n,
                ss.png_ms / n, ss.png_cpu_ms / n, 1e3 * sc->engine_s, ss.submit_wait_ms, (long long)frame_lent,
                (long long)steps);
    }
    if (ss.dropped)
        report_log("interrupted: %d queued frames dropped; frames/ and movie.mp4 hold the %d drawn",
                ss.dropped, ss.frames);
    return rc;
}

void live_free(live_frames *sc)
{
    if (!sc)
        return;
    frames_free(&sc->fb);
    free(sc->node), free(sc->va), free(sc->vb), free(sc->vc), free(sc->vd);
    speed_strip_free(&sc->strip);
    free(sc);
}
