/* paper_bonds.c: the bond-level movie of a branching window and the file helpers of `rupert paper`. */
#define _XOPEN_SOURCE 700
#include <cairo-pdf.h>
#include <cairo.h>
#include <errno.h>
#include <ftw.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "clock.h"
#include "field.h"
#include "frames.h"
#include "material.h"
#include "outfile.h"
#include "paper_bonds.h"
#include "render.h"
#include "run.h"
#include "snap.h"

/* --- files ------------------------------------------------------------------------------ */

err_code paper_copy(const char *from, const char *to, err_t *e)
{
    FILE *in = fopen(from, "rb");
    if (!in)
        return err_set(e, ERR_IO, "cannot read %s: %s", from, strerror(errno));
    char tmp[1200];
    snprintf(tmp, sizeof tmp, "%s.tmp", to);
    FILE *out = fopen(tmp, "wb");
    if (!out) {
        fclose(in);
        return err_set(e, ERR_IO, "cannot write %s: %s", tmp, strerror(errno));
    }
    char buf[1 << 16];
    size_t n;
    bool ok = true;
    while ((n = fread(buf, 1, sizeof buf, in)) > 0)
        if (fwrite(buf, 1, n, out) != n)
            ok = false;
    ok = ok && !ferror(in);
    fclose(in);
    if (fclose(out) != 0 || !ok || rename(tmp, to) != 0) {
        remove(tmp);
        return err_set(e, ERR_IO, "cannot copy %s to %s: %s", from, to, strerror(errno));
    }
    return ERR_OK;
}

static int rm_entry(const char *p, const struct stat *sb, int flag, struct FTW *ftw)
{
    (void)sb, (void)flag, (void)ftw;
    return remove(p);
}

void paper_rmtree(const char *dir)
{
    if (access(dir, F_OK) == 0)
        nftw(dir, rm_entry, 16, FTW_DEPTH | FTW_PHYS);
}

err_code paper_png_to_pdf(const char *png, const char *pdf, err_t *e)
{
    cairo_surface_t *img = cairo_image_surface_create_from_png(png);
    if (cairo_surface_status(img) != CAIRO_STATUS_SUCCESS) {
        cairo_surface_destroy(img);
        return err_set(e, ERR_IO, "cannot read %s", png);
    }
    /* 200 dpi, the resolution of the plotted panels, so both kinds print at one scale */
    double w = cairo_image_surface_get_width(img), h = cairo_image_surface_get_height(img);
    double k = 72.0 / 200.0;
    cairo_surface_t *doc = cairo_pdf_surface_create(pdf, w * k, h * k);
    cairo_t *cr = cairo_create(doc);
    cairo_scale(cr, k, k);
    cairo_set_source_surface(cr, img, 0, 0);
    cairo_paint(cr);
    cairo_destroy(cr);
    cairo_surface_finish(doc);
    cairo_status_t st = cairo_surface_status(doc);
    cairo_surface_destroy(doc);
    cairo_surface_destroy(img);
    if (st != CAIRO_STATUS_SUCCESS)
        return err_set(e, ERR_IO, "cannot write %s: %s", pdf, cairo_status_to_string(st));
    return ERR_OK;
}

/* --- the bond-level movie ---------------------------------------------------------------- */

typedef struct wbond {
    int64_t bond;
    int64_t step;   /* break step from the run's log; INT64_MAX: intact to the end */
    int label;      /* failure order in the window, 1..; 0: never broke */
    float x0, y0, x1, y1, xm, ym;
} wbond;

typedef struct movie_ctx {
    const scene_t *s;
    wbond *wb;
    size_t nwb;
    int64_t f0, f1, stride, prev;
    frame_buf fb;
    float *smax;          /* the frame's stresses per node */
    render_stream *rs;
    render_bond *bonds;
    render_label *labels;
    double rho_cr2, sat;
    double box[4];
    int frames;
    size_t mismatched;
    bool failed;
    char msg[512];
} movie_ctx;

static int cmp_bond(const void *a, const void *b)
{
    int64_t x = ((const wbond *)a)->bond, y = ((const wbond *)b)->bond;
    return (x > y) - (x < y);
}

static wbond *find_wb(movie_ctx *c, int64_t bond)
{
    wbond key = {.bond = bond};
    return bsearch(&key, c->wb, c->nwb, sizeof key, cmp_bond);
}

static err_code on_frame(void *ctx, const run_frame *fr, err_t *e)
{
    movie_ctx *c = ctx;
    /* breaks of the re-run against the log: a deterministic run repeats them exactly */
    for (size_t q = 0; q < fr->n_new_breaks; q++) {
        wbond *w = find_wb(c, fr->new_breaks[q].bond);
        if (w && w->step != fr->new_breaks[q].step)
            c->mismatched++;
    }
    int64_t k = fr->step;
    if (c->failed || k < c->f0 || k > c->f1 || (k - c->f0) % c->stride)
        return ERR_OK;
    /* a frame at step k shows the state after k steps: bonds logged at steps < k are gone */
    size_t nl = 0;
    for (size_t q = 0; q < c->nwb; q++) {
        const wbond *w = &c->wb[q];
        int kind = w->step < c->prev ? RENDER_BOND_BROKEN : w->step < k ? RENDER_BOND_BREAKING : RENDER_BOND_INTACT;
        c->bonds[q] = (render_bond){w->x0, w->y0, w->x1, w->y1, kind};
        if (kind != RENDER_BOND_INTACT)
            c->labels[nl++] = (render_label){w->xm, w->ym, w->label};
    }
    c->prev = k;
    if (!c->smax && !(c->smax = malloc(fr->lat->n * sizeof *c->smax)))
        return err_set(e, ERR_NOMEM, "cannot allocate a frame's stresses");
    field_compute_rows(fr->lat, fr->mp, fr->st->ux, fr->st->uy, fr->st->e, &(field_out){.smax = c->smax},
                       fr->row0, fr->row1);
    frames_set_field(&c->fb, fr->lat, c->smax);
    render_frame f = frames_frame(&c->fb, c->s, c->rho_cr2, 0, 0, fr->t, fr->tn);
    f.broken = f.breaking = NULL;
    f.n_broken = f.n_breaking = 0;
    f.fronts = false;
    f.bonds = c->bonds;
    f.n_bonds = c->nwb;
    f.labels = c->labels;
    f.n_labels = nl;
    f.show_time = true;
    f.field.cmap = RENDER_CMAP_COOLWARM;
    f.field.limits = RENDER_LIMITS_FIXED;
    f.field.vmin = -c->sat, f.field.vmax = c->sat;
    memcpy(f.window, c->box, sizeof f.window);
    render_error re = {0};
    if (render_stream_submit(c->rs, &f, &re) != RENDER_OK) {
        c->failed = true;
        snprintf(c->msg, sizeof c->msg, "%s", re.msg);
        return frames_render_err(e, &re, "bond-level movie");
    }
    c->frames++;
    return ERR_OK;
}

/* Centre of the window: a branch point of the sequence chain, else one of its micro-branches,
 * else any branch point, else the analysis sequence window. */
static void pick_centre(const analysis_t *a, double *cx, double *cy)
{
    const crack_net *net = &a->net;
    long c0 = a->seq_chain;
    for (int pass = 0; pass < 2; pass++)
        for (size_t k = 0; k < net->nchains; k++) {
            const crack_chain *ch = &net->chains[k];
            if (ch->parent >= 0 && ch->attach >= 0 && !ch->arm && (pass == 1 || ch->parent == c0)) {
                crack_bond_xy(net, (size_t)ch->attach, cx, cy);
                return;
            }
            if (pass == 0 && k + 1 == net->nchains)
                for (size_t q = 0; q < net->nmicro; q++)
                    if (net->micros[q].chain == c0 && c0 >= 0) {
                        *cx = net->micros[q].x, *cy = net->micros[q].y;
                        return;
                    }
        }
    *cx = 0.5 * (a->window[0] + a->window[2]);
    *cy = 0.5 * (a->window[1] + a->window[3]);
}

static err_code bond_movie(const char *run_dir, const analysis_t *a, const analysis_input *in,
                           const lattice_t *lat, const uint8_t *state0, const char *cache_dir,
                           const char *work_dir, const char *stem, const char *gl, paper_bonds_result *res,
                           err_t *e)
{
    double t0 = clock_seconds();
    memset(res, 0, sizeof *res);
    double A = lat->a, cx, cy;
    pick_centre(a, &cx, &cy);
    double box[4] = {cx - 8 * A, cy - 8 * A, cx + 8 * A, cy + 8 * A};
    memcpy(res->box, box, sizeof box);

    /* the window's bonds (midpoint inside) with their logged break steps */
    movie_ctx c = {.s = &in->scene};
    memcpy(c.box, box, sizeof box);
    size_t cap = 0;
    for (size_t i = 0; i < lat->n; i++) {
        double px, py;
        lattice_to_plate(lat, lat->x[i], lat->y[i], &px, &py);
        if (px < box[0] - A || px > box[2] + A || py < box[1] - A || py > box[3] + A)
            continue;
        for (int k = 0; k < 3; k++) {
            size_t b = 3 * i + (size_t)k;
            if (state0[b] != BOND_INTACT)
                continue;
            size_t p, q;
            lattice_bond_nodes(lat, b, &p, &q);
            double x0, y0, x1, y1;
            lattice_to_plate(lat, lat->x[p], lat->y[p], &x0, &y0);
            lattice_to_plate(lat, lat->x[q], lat->y[q], &x1, &y1);
            double xm = 0.5 * (x0 + x1), ym = 0.5 * (y0 + y1);
            if (xm < box[0] || xm > box[2] || ym < box[1] || ym > box[3])
                continue;
            if (c.nwb == cap) {
                cap = cap ? 2 * cap : 1024;
                wbond *nw = realloc(c.wb, cap * sizeof *nw);
                if (!nw) {
                    free(c.wb);
                    return err_set(e, ERR_NOMEM, "cannot hold the window's bonds");
                }
                c.wb = nw;
            }
            c.wb[c.nwb++] = (wbond){(int64_t)b, INT64_MAX, 0, (float)x0, (float)y0, (float)x1,
                                    (float)y1, (float)xm, (float)ym};
        }
    }
    qsort(c.wb, c.nwb, sizeof *c.wb, cmp_bond);
    int64_t s0 = INT64_MAX, s1 = -1;
    int label = 0;
    break_rec *buf = malloc(ANALYSIS_BREAK_SLAB * sizeof *buf);
    if (!buf) {
        free(c.wb);
        return err_set(e, ERR_NOMEM, "cannot allocate a slab of break records");
    }
    for (size_t lo = 0; lo < in->nbreaks; lo += ANALYSIS_BREAK_SLAB) {
        size_t cnt = in->nbreaks - lo < ANALYSIS_BREAK_SLAB ? in->nbreaks - lo : ANALYSIS_BREAK_SLAB;
        err_code rc = analysis_read_breaks(in, lo, cnt, buf, e);
        if (rc) {
            free(buf);
            free(c.wb);
            return rc;
        }
        for (size_t q = 0; q < cnt; q++) {
            wbond *w = find_wb(&c, buf[q].bond);
            if (!w || w->step != INT64_MAX)
                continue;
            /* the log is in break order, so labels follow it */
            w->step = buf[q].step;
            w->label = ++label;
            s0 = w->step < s0 ? w->step : s0;
            s1 = w->step > s1 ? w->step : s1;
        }
    }
    free(buf);
    res->bonds = c.nwb;
    res->broken = (size_t)label;
    if (label == 0) {
        free(c.wb);
        return err_set(e, ERR_CLI, "no bond broke in the window around (%.4g, %.4g) mm", cx * 1e3, cy * 1e3);
    }
    c.f0 = s0 > 3 ? s0 - 3 : 1;
    c.f1 = s1 + 4;
    c.stride = (c.f1 - c.f0) / 300 + 1;
    c.prev = c.f0;
    res->step0 = c.f0, res->step1 = c.f1;

    /* the snapshot to continue from: the latest one before the first frame */
    char h5[1100];
    snprintf(h5, sizeof h5, "%s/run.h5", run_dir);
    snap_info *si = NULL;
    size_t ns = 0;
    err_code rc = snap_list(h5, &si, &ns, e);
    if (rc) {
        free(c.wb);
        return rc;
    }
    int64_t rstep = 0;
    for (size_t q = 0; q < ns; q++)
        if (si[q].step <= c.f0 && si[q].step > rstep)
            rstep = si[q].step;
    free(si);
    res->restart_step = rstep;

    /* the same scene, ending just after the window's last break, without outputs */
    scene_t s = in->scene;
    derived_t der;
    if ((rc = derive_scene(&s, &der, e))) {
        free(c.wb);
        return rc;
    }
    s.dynamics.t_end = (double)(c.f1 + 1) * der.tn_per_step;
    s.output.n_times = 0;
    s.output.dt_snap = 0;
    s.output.fields_static = false;
    s.analysis.on = false;
    c.s = &in->scene;
    c.rho_cr2 = der.rho_cr2;
    c.sat = s.material.E * s.fracture.eps_b / c.rho_cr2;
    c.bonds = malloc((c.nwb + 1) * sizeof *c.bonds);
    c.labels = malloc((c.nwb + 1) * sizeof *c.labels);
    if (!c.bonds || !c.labels || (rc = frames_init(&c.fb, lat, e))) {
        free(c.wb), free(c.bonds), free(c.labels);
        return rc ? rc : err_set(e, ERR_NOMEM, "cannot allocate the bond view");
    }
    char mp4[1200], pat[1200];
    snprintf(mp4, sizeof mp4, "%s.mp4", stem);
    snprintf(pat, sizeof pat, "%s/frame_%%05d.png", work_dir);
    render_stream_options so = {.render = {.width = 720, .height = 720}, .png_pattern = pat,
                                .mp4_path = mp4, .fps = 10, .crf = 18};
    render_error re = {0};
    if (render_backend_parse(gl && gl[0] ? gl : "osmesa", &so.render.backend, &re) != RENDER_OK ||
        render_stream_start(&c.rs, &so, &re) != RENDER_OK) {
        frames_free(&c.fb);
        free(c.smax);
        free(c.wb), free(c.bonds), free(c.labels);
        return frames_render_err(e, &re, "bond-level movie: the renderer did not start");
    }
    char *yaml = NULL;
    size_t ylen = 0;
    FILE *mf = open_memstream(&yaml, &ylen);
    if (mf) {
        scene_write_yaml(&s, mf);
        fclose(mf);
    }
    run_opts o = {.out_dir = work_dir, .cache_dir = cache_dir, .scene_yaml = yaml,
                  .restart_h5 = rstep > 0 ? h5 : NULL, .restart_step = rstep,
                  .hooks = {.ctx = &c, .frame_every = 1, .frame = on_frame}};
    run_result r;
    rc = run_scene(&s, &o, &r, e);
    run_result_free(&r);
    free(yaml);
    render_stream_stats st = {0};
    if (render_stream_finish(c.rs, &st, &re) != RENDER_OK && !rc)
        rc = frames_render_err(e, &re, "bond-level movie");
    res->frames = c.frames;
    res->mismatched = c.mismatched;

    /* the last frame as a still, and the failure sequence */
    if (!rc && c.frames > 0) {
        char last[1200], png[1200];
        snprintf(last, sizeof last, "%s/frame_%05d.png", work_dir, c.frames - 1);
        snprintf(png, sizeof png, "%s.png", stem);
        rc = paper_copy(last, png, e);
    }
    if (!rc) {
        char csv[1200];
        snprintf(csv, sizeof csv, "%s.csv", stem);
        FILE *f = outfile_open(csv, e);
        if (!f) {
            rc = ERR_IO;
        } else {
            fprintf(f, "label,bond,step,tn,x_mm,y_mm\n");
            for (int l = 1; l <= label; l++)
                for (size_t q = 0; q < c.nwb; q++)
                    if (c.wb[q].label == l)
                        fprintf(f, "%d,%lld,%lld,%.6f,%.5f,%.5f\n", l, (long long)c.wb[q].bond,
                                (long long)c.wb[q].step, (double)c.wb[q].step * der.tn_per_step, c.wb[q].xm * 1e3,
                                c.wb[q].ym * 1e3);
            rc = outfile_close(f, csv, e);
        }
    }
    frames_free(&c.fb);
    free(c.smax);
    free(c.wb), free(c.bonds), free(c.labels);
    res->seconds = clock_seconds() - t0;
    return rc;
}

err_code paper_bond_movie(const char *run_dir, const analysis_t *a, const analysis_input *in,
                          const char *cache_dir, const char *work_dir, const char *stem,
                          const char *gl, paper_bonds_result *res, err_t *e)
{
    /* the window's bonds and the frames want the whole lattice with its bond states (the
     * paper's runs are coarse); the analysis keeps its rows only */
    memset(res, 0, sizeof *res);
    lattice_t lat;
    err_code rc = lattice_create(&lat, &in->scene, e);
    if (rc)
        return rc;
    size_t n3 = 3 * lat.n;
    uint8_t *state0 = in->state0 ? NULL : malloc(n3 ? n3 : 1);
    if (!in->state0 && !state0)
        rc = err_set(e, ERR_NOMEM, "cannot allocate %zu bond states", n3);
    else if (state0)
        rc = snap_read(in->h5, "lattice/bond_state0", SNAP_U8, state0, n3, e);
    if (!rc) {
        snap_apply_bond_state(&lat, in->state0 ? in->state0 : state0);
        rc = bond_movie(run_dir, a, in, &lat, in->state0 ? in->state0 : state0, cache_dir, work_dir, stem, gl,
                        res, e);
    }
    free(state0);
    lattice_destroy(&lat);
    return rc;
}
