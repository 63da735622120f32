/* analysis.c: fragments, crack chains and crack speeds of a run, written as CSV, HDF5, JSON. */
#include "analysis.h"
#include "outfile.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "derive.h"
#include "memory.h"
#include "xdmf.h"

/* ---- loading ---------------------------------------------------------------------------- */

void analysis_input_free(analysis_input *in)
{
    lattice_destroy(&in->lat);
    free(in->state0);
    free(in->breaks);
    free(in->series);
    memset(in, 0, sizeof *in);
}

/* Bond states row by row: state0's (or h5's lattice/bond_state0) with the listed breaks. */
typedef struct bond_rows {
    const lattice_t *lat;
    const uint8_t *state0; /* or NULL: read from h5 */
    const char *h5;
    const int64_t *broken; /* bond ids ascending */
    size_t nbroken;
} bond_rows;

static err_code read_rows(void *ctx, int r0, int r1, uint8_t *buf, err_t *e)
{
    const bond_rows *br = ctx;
    size_t lo = 3 * br->lat->row_start[r0], hi = 3 * br->lat->row_start[r1];
    if (br->state0)
        memcpy(buf, br->state0 + lo, hi - lo);
    else {
        err_code rc = snap_read_part(br->h5, "lattice/bond_state0", SNAP_U8, buf, lo, hi - lo, e);
        if (rc)
            return rc;
    }
    size_t a = 0, b = br->nbroken; /* the first listed bond >= lo */
    while (a < b) {
        size_t mid = a + (b - a) / 2;
        if ((size_t)br->broken[mid] < lo)
            a = mid + 1;
        else
            b = mid;
    }
    for (; a < br->nbroken && (size_t)br->broken[a] < hi; a++)
        buf[(size_t)br->broken[a] - lo] = BOND_BROKEN;
    return ERR_OK;
}

err_code analysis_load(const char *run_dir, analysis_input *in, err_t *e)
{
    memset(in, 0, sizeof *in);
    snprintf(in->h5, sizeof in->h5, "%s/run.h5", run_dir);
    const char *path = in->h5;
    err_code rc = snap_read_scene(path, &in->scene, e);
    if (rc)
        return rc;
    const char *base = strrchr(run_dir, '/');
    base = base && base[1] ? base + 1 : run_dir;
    snprintf(in->name, sizeof in->name, "%s", in->scene.name[0] ? in->scene.name : base);
    derived_t d;
    if ((rc = derive_scene(&in->scene, &d, e)))
        return rc;
    in->cr = d.mp.cr;
    in->dt = d.dt;
    if ((rc = lattice_create_rows(&in->lat, &in->scene, e)))
        return rc;
    size_t n3 = 3 * in->lat.n, len = 0;
    if ((rc = snap_dataset_length(path, "lattice/bond_state0", &len, e)))
        goto fail;
    if (len != n3) {
        rc = err_set(e, ERR_IO, "%s: lattice/bond_state0 holds %zu bond slots, the scene's lattice has %zu",
                     path, len, n3);
        goto fail;
    }
    bond_rows br = {.lat = &in->lat, .h5 = path};
    if ((rc = fragment_stream_removed(&in->lat, read_rows, &br, &in->lat.removed, &in->lat.nremoved, e)))
        goto fail;
    if ((rc = snap_dataset_length(path, "breaks", &in->nbreaks, e)))
        goto fail;
    if ((rc = snap_read_series(path, &in->series, &in->nseries, e)))
        goto fail;
    return ERR_OK;
fail:
    analysis_input_free(in);
    return rc;
}

/* ---- running ---------------------------------------------------------------------------- */

err_code analysis_read_breaks(const analysis_input *in, size_t lo, size_t count, break_rec *buf, err_t *e)
{
    if (in->breaks) {
        memcpy(buf, in->breaks + lo, count * sizeof *buf);
        return ERR_OK;
    }
    return snap_read_breaks_part(in->h5, lo, count, buf, e);
}

static err_code read_breaks(void *ctx, size_t lo, size_t count, break_rec *buf, err_t *e)
{
    return analysis_read_breaks(ctx, lo, count, buf, e);
}

/* Feeds the tracker the first nb records of the log, a slab at a time, each cut at a step's
 * start so that no step is split between two calls (tips_add); a step longer than the slab
 * widens it. */
static err_code tips_from_log(tips_t *t, const analysis_input *in, size_t nb, size_t slab, err_t *e)
{
    size_t cap = slab, have = 0, lo = 0; /* buf holds records lo .. lo + have - 1 */
    break_rec *buf = malloc(cap * sizeof *buf);
    if (!buf)
        return err_set(e, ERR_NOMEM, "cannot allocate a slab of %zu break records", cap);
    err_code rc = ERR_OK;
    while (lo < nb) {
        size_t want = nb - lo - have < cap - have ? nb - lo - have : cap - have;
        if ((rc = read_breaks((void *)in, lo + have, want, buf + have, e)))
            break;
        have += want;
        size_t cut = have;
        if (lo + have < nb) { /* the last step may go on in the next slab */
            while (cut > 0 && buf[cut - 1].step == buf[have - 1].step)
                cut--;
            if (cut == 0) {
                break_rec *p = realloc(buf, 2 * cap * sizeof *p);
                if (!p) {
                    rc = err_set(e, ERR_NOMEM, "cannot allocate a slab of %zu break records", 2 * cap);
                    break;
                }
                buf = p;
                cap *= 2;
                continue;
            }
        }
        if ((rc = tips_add(t, &in->lat, buf, cut, e)))
            break;
        memmove(buf, buf + cut, (have - cut) * sizeof *buf);
        lo += cut;
        have -= cut;
    }
    free(buf);
    return rc;
}

void analysis_free(analysis_t *a)
{
    fragment_free(&a->frag);
    free(a->pat_label);
    free(a->areas);
    free(a->hist_tn);
    free(a->hist_all);
    free(a->hist_retained);
    free(a->r);
    free(a->nc);
    free(a->nc_all);
    crack_free(&a->net);
    tips_free(&a->tips);
    for (size_t k = 0; k < ANALYSIS_MAX_TIPS; k++)
        free(a->tip_sp[k]);
    for (size_t k = 0; k < SCENE_MAX_CHAINS; k++) {
        free(a->sp_single[k]);
        free(a->sp_window[k]);
        free(a->sp_tip[k]);
    }
    free(a->seq);
    memset(a, 0, sizeof *a);
}

static int cmp_i64(const void *x, const void *y)
{
    int64_t a = *(const int64_t *)x, b = *(const int64_t *)y;
    return (a > b) - (a < b);
}

/* A node whose fragment is wanted, and where its answer goes. */
typedef struct query {
    size_t node, slot;
} query;

static int cmp_query(const void *x, const void *y)
{
    const query *a = x, *b = y;
    if (a->node != b->node)
        return (a->node > b->node) - (a->node < b->node);
    return (a->slot > b->slot) - (a->slot < b->slot);
}

/* The fragment pattern's pixels: one per spacing across, 64 to 1200, square. */
static void pattern_size(const lattice_t *lat, int *w, int *h)
{
    double L = lat->size, H = lat->height;
    int W = (int)ceil(L / lat->a);
    if (W > 1200)
        W = 1200;
    if (W < 64)
        W = 64;
    int Wy = (int)lround(W * H / L);
    *w = W;
    *h = Wy < 16 ? 16 : Wy;
}

/* Node of the lattice nearest the computational-frame point (x, y), or -1 beyond 0.6 a. */
static long node_at(const lattice_t *lat, double x, double y)
{
    double x0, y0;
    lattice_node_xy(lat, lat->row_start[0], &x0, &y0);
    long k = lround((y - y0) / lat->h);
    if (k < 0 || k >= lat->nrows)
        return -1;
    size_t s = lat->row_start[k], len = lat->row_start[k + 1] - s;
    double xs, ys;
    lattice_node_xy(lat, s, &xs, &ys);
    long c = lround((x - xs) / lat->a);
    if (c < 0 || (size_t)c >= len)
        return -1;
    size_t i = s + (size_t)c;
    double xi, yi;
    lattice_node_xy(lat, i, &xi, &yi);
    return hypot(xi - x, yi - y) <= 0.6 * lat->a ? (long)i : -1;
}

static int cmp_double(const void *x, const void *y)
{
    double a = *(const double *)x, b = *(const double *)y;
    return (a > b) - (a < b);
}

/* Linear-interpolated quantile of sorted v[0..n-1]. */
static double quantile(const double *v, size_t n, double q)
{
    if (n == 0)
        return NAN;
    double p = q * (double)(n - 1);
    size_t k = (size_t)floor(p);
    if (k + 1 >= n)
        return v[n - 1];
    return v[k] + (p - (double)k) * (v[k + 1] - v[k]);
}

static err_code speed_stats(analysis_t *a, double cr, err_t *e)
{
    const crack_net *net = &a->net;
    double *v = malloc((net->n ? net->n : 1) * sizeof *v);
    if (!v)
        return err_set(e, ERR_NOMEM, "cannot allocate %zu speeds", net->n);
    size_t nf = 0, nall = 0, nsim = 0, nabove = 0, nneg = 0;
    for (size_t c = 0; c < net->nchains; c++) {
        const crack_chain *ch = &net->chains[c];
        for (size_t k = 0; k + 1 < ch->count; k++) {
            size_t p = net->order[ch->first + k], q = net->order[ch->first + k + 1];
            double ds = net->s[q] - net->s[p], dt = net->t[q] - net->t[p];
            nall++;
            if (dt == 0.0) {
                nsim++;
                nabove++;
                continue;
            }
            double s = ds / dt / cr;
            v[nf++] = s;
            nabove += s > 1.0;
            nneg += s < 0.0;
        }
    }
    qsort(v, nf, sizeof *v, cmp_double);
    a->n_speeds = nall;
    a->n_simultaneous = nsim;
    a->v_median = quantile(v, nf, 0.5);
    a->v_p95 = quantile(v, nf, 0.95);
    a->frac_above_cr = nall ? (double)nabove / (double)nall : NAN;
    a->frac_negative = nall ? (double)nneg / (double)nall : NAN;
    free(v);
    return ERR_OK;
}

/* The crack tips of the breaks up to the analysed time, the speeds of the farthest primary
 * tracks, and statistics over every primary track at least micro_max long. */
static err_code tip_stats(analysis_t *a, const analysis_input *in, size_t nb, size_t slab, double micro_max,
                          err_t *e)
{
    tips_opts to = {.min_length = micro_max};
    err_code rc = tips_create(&a->tips, &in->lat, in->dt, in->cr, in->lat.size, &to, e);
    if (!rc)
        rc = tips_from_log(&a->tips, in, nb, slab, e);
    if (rc)
        return rc;
    tips_finish(&a->tips); /* the tracks are all that is used from here on */
    a->ntip = tips_select(&a->tips, true, ANALYSIS_MAX_TIPS, a->tip);
    for (size_t k = 0; k < a->ntip; k++)
        if ((rc = tips_speeds(&a->tips, (size_t)a->tip[k], &a->tip_sp[k], &a->n_tip_sp[k], e)))
            return rc;
    size_t cap = 0, nv = 0, nabove = 0, nneg = 0;
    double *v = NULL, *u = NULL;
    for (size_t k = 0; k < a->tips.ntracks; k++) {
        const tip_track *tr = &a->tips.tr[k];
        if (!tr->primary || tr->d < a->tips.min_length * (1.0 - 1e-9))
            continue;
        a->tip_tracks++;
        tip_speed *sp;
        size_t np;
        if ((rc = tips_speeds(&a->tips, k, &sp, &np, e)))
            break;
        if (nv + np > cap) {
            cap = 2 * (nv + np);
            double *p1 = realloc(v, cap * sizeof *v), *p2 = p1 ? realloc(u, cap * sizeof *u) : NULL;
            if (p1)
                v = p1;
            if (p2)
                u = p2;
            if (!p1 || !p2) {
                free(sp);
                rc = err_set(e, ERR_NOMEM, "cannot allocate %zu tip speeds", cap);
                break;
            }
        }
        for (size_t q = 0; q < np; q++) {
            v[nv] = sp[q].v;
            u[nv++] = sp[q].u;
            nabove += sp[q].v > 1.0;
            nneg += sp[q].v < 0.0;
        }
        free(sp);
    }
    if (!rc) {
        if (nv) { /* v and u are NULL when no track has a speed */
            qsort(v, nv, sizeof *v, cmp_double);
            qsort(u, nv, sizeof *u, cmp_double);
        }
        a->tip_points = nv;
        a->tip_median = quantile(v, nv, 0.5);
        a->tip_p95 = quantile(v, nv, 0.95);
        a->tip_max = nv ? v[nv - 1] : NAN;
        a->tip_frac_above_cr = nv ? (double)nabove / (double)nv : NAN;
        a->tip_frac_negative = nv ? (double)nneg / (double)nv : NAN;
        a->tip_u_median = quantile(u, nv, 0.5);
    }
    free(v);
    free(u);
    return rc;
}

/* Default sequence window: a box of 10 a around the first negative single-bond speed of the
 * first traced chain (where bonds broke out of order), else around the chain's middle. */
static void default_window(analysis_t *a, double spacing)
{
    a->seq_chain = a->nsel ? a->sel[0] : -1;
    double cx = 0, cy = 0;
    if (a->seq_chain >= 0) {
        const crack_chain *ch = &a->net.chains[a->seq_chain];
        size_t pick = ch->count / 2;
        for (size_t k = 0; k < a->n_single[0]; k++)
            if (a->sp_single[0][k].v < 0) {
                pick = k + 1;
                break;
            }
        size_t m = a->net.order[ch->first + pick];
        crack_bond_xy(&a->net, m, &cx, &cy);
    }
    double h = 5 * spacing;
    a->window[0] = cx - h;
    a->window[1] = cy - h;
    a->window[2] = cx + h;
    a->window[3] = cy + h;
}

err_code analysis_run(const analysis_input *in, const analysis_opts *o, analysis_t *a, err_t *e)
{
    memset(a, 0, sizeof *a);
    analysis_opts d = o ? *o : (analysis_opts){0};
    const scene_t *sc = &in->scene;
    const lattice_t *lat = &in->lat;
    a->A_min = d.min_fragment_area > 0   ? d.min_fragment_area
               : sc->analysis.min_fragment_area > 0 ? sc->analysis.min_fragment_area
                                                    : 2e-6;
    int window = d.speed_window > 0 ? d.speed_window
                 : sc->analysis.speed_window > 0 ? sc->analysis.speed_window : 10;
    int nchains = d.chains > 0 ? d.chains : sc->analysis.chains > 0 ? sc->analysis.chains : 4;
    if (nchains > SCENE_MAX_CHAINS)
        nchains = SCENE_MAX_CHAINS;
    int npts = d.nc_points > 0 ? d.nc_points : sc->analysis.nc_points > 0 ? sc->analysis.nc_points : 30;
    double L = fmin(lat->size, lat->height); /* the N_c radii reach the nearer edge */
    err_code rc;

    /* the break log, read a slab at a time */
    size_t slab = d.break_slab ? d.break_slab : ANALYSIS_BREAK_SLAB;
    break_rec *buf = malloc(slab * sizeof *buf);
    if (!buf)
        return err_set(e, ERR_NOMEM, "cannot allocate a slab of %zu break records", slab);
    /* the breaks up to the analysed time (the log is in break order) */
    size_t nb = in->nbreaks;
    while (d.have_at && nb > 0) {
        size_t cnt = nb < slab ? nb : slab;
        if ((rc = read_breaks((void *)in, nb - cnt, cnt, buf, e))) {
            free(buf);
            return rc;
        }
        while (cnt > 0 && buf[cnt - 1].tn > d.at)
            cnt--, nb--;
        if (cnt > 0)
            break;
    }
    a->nbreaks = nb;
    a->t_last_break = NAN;
    if (nb) {
        if ((rc = read_breaks((void *)in, nb - 1, 1, buf, e))) {
            free(buf);
            return rc;
        }
        a->t_last_break = buf[0].tn;
    }
    if (d.have_at)
        a->tn = d.at;
    else
        a->tn = in->nseries ? fmax(in->series[in->nseries - 1].tn, nb ? a->t_last_break : 0)
                            : (nb ? a->t_last_break : 0);

    size_t n3 = 3 * lat->n;
    int64_t *broken = malloc((nb ? nb : 1) * sizeof *broken);
    a->nr = (size_t)npts;
    a->r = malloc(a->nr * sizeof *a->r);
    a->nc = malloc(a->nr * sizeof *a->nc);
    a->nc_all = malloc(a->nr * sizeof *a->nc_all);
    query *q = NULL;
    size_t *qnode = NULL, *qslot = NULL;
    long *qlab = NULL, *li = NULL;
    if (!broken || !a->r || !a->nc || !a->nc_all) {
        rc = err_set(e, ERR_NOMEM, "cannot allocate the analysis of %zu breaks", nb);
        goto fail;
    }
    /* the broken bonds, and the nodes whose fragments are wanted: both ends of each break
     * (for the counts through time), and the pattern's pixels */
    if (!d.no_pattern)
        pattern_size(lat, &a->pat_w, &a->pat_h);
    size_t npix = (size_t)a->pat_w * (size_t)a->pat_h, nq = 0, nbroken = 0;
    q = malloc((2 * nb + npix + 1) * sizeof *q);
    if (!q) {
        rc = err_set(e, ERR_NOMEM, "cannot allocate %zu node queries", 2 * nb + npix);
        goto fail;
    }
    for (size_t lo = 0; lo < nb; lo += slab) {
        size_t cnt = nb - lo < slab ? nb - lo : slab;
        if ((rc = read_breaks((void *)in, lo, cnt, buf, e)))
            goto fail;
        for (size_t r = 0; r < cnt; r++) {
            size_t k = lo + r;
            int64_t bk = buf[r].bond;
            if (bk < 0 || (size_t)bk >= n3)
                continue;
            broken[nbroken++] = bk;
            size_t i, j;
            lattice_bond_nodes(lat, (size_t)bk, &i, &j);
            q[nq++] = (query){i, 2 * k};
            q[nq++] = (query){j, 2 * k + 1};
        }
    }
    qsort(broken, nbroken, sizeof *broken, cmp_i64);
    if (npix) {
        double c = cos(lat->angle), sn = sin(lat->angle), L0 = lat->size, H0 = lat->height;
        for (int py = 0; py < a->pat_h; py++)
            for (int px = 0; px < a->pat_w; px++) {
                double X = -0.5 * L0 + (px + 0.5) * L0 / a->pat_w, Y = 0.5 * H0 - (py + 0.5) * H0 / a->pat_h;
                long i = node_at(lat, c * X + sn * Y, -sn * X + c * Y);
                if (i >= 0)
                    q[nq++] = (query){(size_t)i, 2 * nb + (size_t)py * (size_t)a->pat_w + (size_t)px};
            }
    }
    qsort(q, nq, sizeof *q, cmp_query);
    /* the sorted queries as two arrays, nodes for the stream and slots for the answers */
    qnode = malloc((nq ? nq : 1) * sizeof *qnode);
    qslot = malloc((nq ? nq : 1) * sizeof *qslot);
    if (!qnode || !qslot) {
        rc = err_set(e, ERR_NOMEM, "cannot allocate %zu node queries", nq);
        goto fail;
    }
    for (size_t k = 0; k < nq; k++)
        qnode[k] = q[k].node, qslot[k] = q[k].slot;
    free(q);
    q = NULL;
    qlab = malloc((nq ? nq : 1) * sizeof *qlab);
    li = malloc((2 * nb + 1) * sizeof *li);
    a->pat_label = npix ? malloc(npix * sizeof *a->pat_label) : NULL;
    if (!qlab || !li || (npix && !a->pat_label)) {
        rc = err_set(e, ERR_NOMEM, "cannot allocate %zu node queries", nq);
        goto fail;
    }
    for (size_t k = 0; k < 2 * nb; k++)
        li[k] = -1;
    for (size_t k = 0; k < npix; k++)
        a->pat_label[k] = -1;
    for (size_t k = 0; k < a->nr; k++)
        a->r[k] = ((double)k + 0.5) / (double)a->nr * 0.5 * L;

    /* fragments, their statistics and N_c(r), from the bond states row by row */
    bond_rows br = {.lat = lat, .state0 = in->state0, .h5 = in->h5, .broken = broken, .nbroken = nbroken};
    fragment_stream_opts so = {.query = qnode, .nquery = nq, .query_label = qlab, .r = a->r, .nr = a->nr,
                               .A_min = a->A_min, .nc = a->nc, .nc_all = a->nc_all};
    fragment_stream_stats ss;
    if ((rc = fragment_stream(lat, read_rows, &br, &so, &a->frag, &ss, e)))
        goto fail;
    a->frag_bytes = ss.bytes_held;
    a->frag_provisional = ss.provisional;
    for (size_t k = 0; k < nq; k++) {
        if (qslot[k] < 2 * nb) /* first ends in li[0 .. nb), second ends in li[nb .. 2 nb) */
            li[qslot[k] / 2 + (qslot[k] % 2) * nb] = qlab[k];
        else
            a->pat_label[qslot[k] - 2 * nb] = qlab[k];
    }
    free(qslot);
    free(qnode);
    free(qlab);
    qslot = NULL, qnode = NULL, qlab = NULL;

    a->retained = fragment_retained(&a->frag, a->A_min, &a->excluded);
    a->areas = malloc((a->retained ? a->retained : 1) * sizeof *a->areas);
    if (!a->areas) {
        rc = err_set(e, ERR_NOMEM, "cannot allocate fragment areas");
        goto fail;
    }
    for (size_t k = 0, m = 0; k < a->frag.count; k++)
        if (a->frag.area[k] >= a->A_min * (1.0 - 1e-12))
            a->areas[m++] = a->frag.area[k];
    {
        err_t fe;
        a->fit_ok = fragment_fit_exp(a->areas, a->retained, &a->fit, &fe) == ERR_OK;
    }
    a->nhist = nb + 1;
    a->hist_tn = malloc((nb + 1) * sizeof *a->hist_tn);
    a->hist_all = malloc((nb + 1) * sizeof *a->hist_all);
    a->hist_retained = malloc((nb + 1) * sizeof *a->hist_retained);
    if (!a->hist_tn || !a->hist_all || !a->hist_retained) {
        rc = err_set(e, ERR_NOMEM, "cannot allocate the fragment counts of %zu breaks", nb);
        goto fail;
    }
    a->hist_tn[0] = 0.0;
    for (size_t lo = 0; lo < nb; lo += slab) {
        size_t cnt = nb - lo < slab ? nb - lo : slab;
        if ((rc = read_breaks((void *)in, lo, cnt, buf, e)))
            goto fail;
        for (size_t r = 0; r < cnt; r++)
            a->hist_tn[lo + r + 1] = buf[r].tn;
    }
    if ((rc = fragment_history_merge(&a->frag, li, li + nb, nb, lat->node_area, a->A_min, a->hist_all,
                                     a->hist_retained, e)))
        goto fail;
    free(li);
    li = NULL;
    free(broken);
    broken = NULL;
    /* the counts change at few of the breaks: keep the first row, each change, the last */
    {
        size_t nh = 0;
        for (size_t k = 0; k < a->nhist; k++)
            if (k == 0 || k + 1 == a->nhist || a->hist_all[k] != a->hist_all[k - 1] ||
                a->hist_retained[k] != a->hist_retained[k - 1]) {
                a->hist_tn[nh] = a->hist_tn[k];
                a->hist_all[nh] = a->hist_all[k];
                a->hist_retained[nh] = a->hist_retained[k];
                nh++;
            }
        a->nhist = nh;
        a->hist_tn = memory_shrink(a->hist_tn, nh * sizeof *a->hist_tn);
        a->hist_all = memory_shrink(a->hist_all, nh * sizeof *a->hist_all);
        a->hist_retained = memory_shrink(a->hist_retained, nh * sizeof *a->hist_retained);
    }

    free(buf); /* the tracker and the trace read with slabs of their own */
    buf = NULL;
    /* crack tips, before the chains, so that the tracker's table of owners is freed before
     * the net is built */
    if ((rc = tip_stats(a, in, nb, slab, d.micro_max, e)))
        goto fail;

    /* cracks */
    crack_opts co = {.micro_max = d.micro_max};
    if ((rc = crack_trace_read(lat, read_breaks, (void *)in, nb, slab, &co, &a->net, e)))
        goto fail;
    if (d.have_chain) {
        long c = crack_nearest_chain(&a->net, d.chain_x, d.chain_y);
        if (c >= 0)
            a->sel[a->nsel++] = c;
    } else {
        a->nsel = crack_longest(&a->net, (size_t)nchains, a->sel);
    }
    for (size_t k = 0; k < a->nsel; k++)
        if ((rc = crack_speeds(&a->net, (size_t)a->sel[k], in->cr, window, &a->sp_single[k],
                               &a->n_single[k], &a->sp_window[k], &a->n_window[k], &a->sp_tip[k],
                               &a->n_tip[k], e)))
            goto fail;
    if ((rc = speed_stats(a, in->cr, e)))
        goto fail;
    if (d.have_window) {
        memcpy(a->window, d.window, sizeof a->window);
        a->seq_chain = a->nsel ? a->sel[0] : -1;
        /* the chain the window sits on: the one nearest the window's centre */
        long c = crack_nearest_chain(&a->net, 0.5 * (d.window[0] + d.window[2]),
                                     0.5 * (d.window[1] + d.window[3]));
        if (c >= 0)
            a->seq_chain = c;
    } else {
        default_window(a, lat->a);
    }
    if ((rc = crack_sequence(&a->net, a->seq_chain, a->window, &a->seq, &a->nseq, e)))
        goto fail;
    return ERR_OK;
fail:
    free(buf);
    free(broken);
    free(q);
    free(qnode);
    free(qslot);
    free(qlab);
    free(li);
    analysis_free(a);
    return rc;
}

/* ---- summary ---------------------------------------------------------------------------- */

void analysis_summary_json(const analysis_t *a, const analysis_input *in, json_buf *j, const char *key)
{
    const double MM2 = 1e6;
    json_obj_begin(j, key);
    json_int(j, "fragments", (long long)a->retained);
    json_int(j, "fragments_excluded", (long long)a->excluded);
    json_int(j, "fragments_all", (long long)a->frag.count);
    json_num(j, "A_min_mm2", a->A_min * MM2);
    json_num(j, "A_mean_mm2", a->fit.A_mean * MM2);
    json_num(j, "b_per_mm2", a->fit.b / MM2);
    json_num(j, "alpha", a->fit.alpha);
    json_num(j, "R2", a->fit.R2);
    json_int(j, "primary_cracks", (long long)a->net.primary);
    json_int(j, "branches", (long long)a->net.branches);
    json_int(j, "micro_branches", (long long)a->net.nmicro);
    json_int(j, "chains", (long long)a->net.nchains);
    json_int(j, "broken_bonds", (long long)a->net.n);
    json_num(j, "v_over_cr_median", a->tip_median);
    json_num(j, "v_over_cr_p95", a->tip_p95);
    json_num(j, "v_over_cr_max", a->tip_max);
    json_num(j, "frac_v_above_cr", a->tip_frac_above_cr);
    json_num(j, "frac_v_negative", a->tip_frac_negative);
    json_num(j, "v_over_cr_u_median", a->tip_u_median);
    json_int(j, "tip_tracks", (long long)a->tip_tracks);
    json_int(j, "tip_speed_points", (long long)a->tip_points);
    json_num(j, "tip_window_tn", tips_window(&a->tips) * a->tips.tn_per_s);
    json_num(j, "tip_window_a_over_cr", tips_window(&a->tips) * in->cr / in->lat.a);
    json_num(j, "bond_v_over_cr_median", a->v_median);
    json_num(j, "bond_v_over_cr_p95", a->v_p95);
    json_num(j, "bond_frac_v_above_cr", a->frac_above_cr);
    json_num(j, "bond_frac_v_negative", a->frac_negative);
    json_num(j, "frac_v_simultaneous", a->n_speeds ? (double)a->n_simultaneous / (double)a->n_speeds : NAN);
    json_int(j, "speed_pairs", (long long)a->n_speeds);
    json_num(j, "t_last_break", a->t_last_break);
    json_num(j, "t_analysed", a->tn);
    json_obj_begin(j, "Nc");
    for (size_t k = 0; k < a->nr; k++) {
        char kk[32];
        snprintf(kk, sizeof kk, "%.4g", 2.0 * a->r[k] / in->lat.size);
        json_int(j, kk, a->nc[k]);
    }
    json_obj_end(j);
    json_obj_end(j);
}

/* ---- tables ----------------------------------------------------------------------------- */

/* Builds and writes one table; the filler writes row r. */
typedef void (*row_fn)(const void *ctx, size_t r, double *row);

/* Writes the table as CSV and, when h5, as datasets, one row (CSV) or one column (HDF5) at
 * a time from the filler, never the whole table at once; a table of positions also gets
 * their [n, 2] view xy_mm, and *xy_rows grows to its row count. */
static err_code emit(const char *dir, snap_file *h5, size_t *xy_rows, const char *name, size_t nrow, int ncol,
                     const char *const *cols, row_fn fn, const void *ctx, err_t *e)
{
    double row[16];
    char path[1200];
    snprintf(path, sizeof path, "%s/%s.csv", dir, name);
    FILE *f = outfile_open(path, e);
    if (!f)
        return ERR_IO;
    for (int c = 0; c < ncol; c++)
        fprintf(f, "%s%s", c ? "," : "", cols[c]);
    fputc('\n', f);
    for (size_t r = 0; r < nrow; r++) {
        memset(row, 0, sizeof row);
        fn(ctx, r, row);
        for (int c = 0; c < ncol; c++)
            fprintf(f, "%s%.10g", c ? "," : "", row[c]);
        fputc('\n', f);
    }
    err_code rc = outfile_close(f, path, e);
    if (rc || !h5)
        return rc;
    double *col = malloc((nrow ? nrow : 1) * sizeof *col);
    if (!col)
        return err_set(e, ERR_NOMEM, "cannot allocate a column of %zu rows", nrow);
    for (int c = 0; c < ncol && !rc; c++) {
        for (size_t r = 0; r < nrow; r++) {
            memset(row, 0, sizeof row);
            fn(ctx, r, row);
            col[r] = row[c];
        }
        char ds[256];
        snprintf(ds, sizeof ds, "%s/%s", name, cols[c]);
        rc = snap_write(h5, ds, SNAP_F64, col, nrow, false, e);
    }
    free(col);
    /* a table of positions gets their [n, 2] view, xy_mm, the points analysis.xmf draws */
    static const char *const pos[2][2] = {{"x_mm", "y_mm"}, {"cx_mm", "cy_mm"}};
    for (int p = 0; p < 2 && !rc && nrow; p++) {
        bool hx = false, hy = false;
        for (int c = 0; c < ncol; c++)
            hx |= !strcmp(cols[c], pos[p][0]), hy |= !strcmp(cols[c], pos[p][1]);
        if (hx && hy) {
            char ds[256], xs[256], ys[256];
            snprintf(ds, sizeof ds, "%s/xy_mm", name);
            snprintf(xs, sizeof xs, "/%s/%s", name, pos[p][0]);
            snprintf(ys, sizeof ys, "/%s/%s", name, pos[p][1]);
            rc = snap_write_xy_view(h5, ds, xs, ys, nrow, e);
            if (nrow > *xy_rows)
                *xy_rows = nrow;
            break;
        }
    }
    return rc;
}

typedef struct ctx_t {
    const analysis_t *a;
    const analysis_input *in;
    const double *x, *y; /* per-table scratch */
    const size_t *idx;
    long chain;
    size_t k;
} ctx_t;

/* crack_speed_traces: the reported tracks' speeds, track after track (idx: row -> track
 * slot k and point q packed as k * 2^32 + q) */
static void row_trace(const void *c, size_t r, double *v)
{
    const ctx_t *x = c;
    const analysis_t *a = x->a;
    size_t k = x->idx[r] >> 32, q = x->idx[r] & 0xffffffffu;
    const tip_track *tr = &a->tips.tr[a->tip[k]];
    const tip_speed *s = &a->tip_sp[k][q];
    v[0] = (double)a->tip[k];
    v[1] = (double)tr->parent;
    v[2] = s->tn;
    v[3] = s->v;
    v[4] = s->u;
    v[5] = s->window;
    v[6] = tr->d * 1e3;
}

static void row_fragment(const void *c, size_t r, double *v)
{
    const analysis_t *a = ((const ctx_t *)c)->a;
    const fragment_set *f = &a->frag;
    v[0] = (double)r;
    v[1] = (double)f->nodes[r];
    v[2] = f->area[r] * 1e6;
    v[3] = f->cx[r] * 1e3;
    v[4] = f->cy[r] * 1e3;
    v[5] = f->rmin[r] * 1e3;
    v[6] = f->rmax[r] * 1e3;
    v[7] = f->area[r] >= a->A_min * (1.0 - 1e-12);
    v[8] = (double)f->first[r];
}

static void row_dist(const void *c, size_t r, double *v)
{
    const ctx_t *x = c;
    const analysis_t *a = x->a;
    v[0] = x->x[r] * 1e6;
    v[1] = x->y[r];
    v[2] = a->fit_ok ? a->fit.alpha * exp(-a->fit.b * x->x[r]) : NAN;
}

static void row_norm(const void *c, size_t r, double *v)
{
    const ctx_t *x = c;
    v[0] = x->x[r] / x->a->fit.A_mean;
    v[1] = x->y[r];
    v[2] = x->a->fit_ok ? x->a->fit.alpha * exp(-x->a->fit.b * x->a->fit.A_mean * v[0]) : NAN;
}

static void row_hist(const void *c, size_t r, double *v)
{
    const ctx_t *x = c;
    size_t k = x->idx[r];
    v[0] = x->a->hist_tn[k];
    v[1] = (double)x->a->hist_all[k];
    v[2] = (double)x->a->hist_retained[k];
}

static void row_nc(const void *c, size_t r, double *v)
{
    const ctx_t *x = c;
    v[0] = 2.0 * x->a->r[r] / x->in->lat.size;
    v[1] = x->a->r[r] * 1e3;
    v[2] = x->a->nc[r];
    v[3] = x->a->nc_all[r];
}

static void row_energy(const void *c, size_t r, double *v)
{
    const series_rec *s = &((const ctx_t *)c)->in->series[r];
    v[0] = s->tn;
    v[1] = s->U;
    v[2] = s->U_spring;
    v[3] = s->V;
    v[4] = s->K;
    v[5] = s->W_drive;
    v[6] = s->W_damp;
    v[7] = s->E_broken;
    v[8] = s->W_faces;
    v[9] = s->residual;
    v[10] = (double)s->broken;
}

static void row_chain(const void *c, size_t r, double *v)
{
    const crack_net *n = &((const ctx_t *)c)->a->net;
    const crack_chain *ch = &n->chains[r];
    size_t m0 = n->order[ch->first], m1 = n->order[ch->first + ch->count - 1];
    v[0] = (double)r;
    v[1] = (double)ch->parent;
    v[2] = ch->attach >= 0 ? (double)n->bond[ch->attach] : -1;
    v[3] = (double)ch->cluster;
    v[4] = ch->primary;
    v[5] = ch->arm;
    v[6] = (double)ch->count;
    v[7] = ch->length * 1e3;
    crack_bond_xy(n, m0, &v[8], &v[9]);
    crack_bond_xy(n, m1, &v[10], &v[11]);
    v[8] *= 1e3, v[9] *= 1e3, v[10] *= 1e3, v[11] *= 1e3;
    v[12] = n->tn[m0];
    v[13] = n->tn[m1];
}

static void row_bond(const void *c, size_t r, double *v)
{
    const crack_net *n = &((const ctx_t *)c)->a->net;
    v[0] = (double)n->bond[r];
    v[1] = (double)n->chain[r];
    v[2] = (double)n->micro[r];
    v[3] = n->s[r] * 1e3;
    v[4] = n->tn[r];
    v[5] = (double)n->step[r];
    crack_bond_xy(n, r, &v[6], &v[7]);
    v[6] *= 1e3, v[7] *= 1e3;
}

static void row_micro(const void *c, size_t r, double *v)
{
    const crack_net *n = &((const ctx_t *)c)->a->net;
    const crack_micro *mb = &n->micros[r];
    v[0] = (double)r;
    v[1] = (double)mb->chain;
    v[2] = (double)n->bond[mb->attach];
    v[3] = (double)mb->bonds;
    v[4] = mb->length * 1e3;
    v[5] = mb->x * 1e3;
    v[6] = mb->y * 1e3;
    v[7] = n->tn[mb->attach];
}

static void row_branch(const void *c, size_t r, double *v)
{
    const ctx_t *x = c;
    const crack_net *n = &x->a->net;
    const crack_chain *ch = &n->chains[x->idx[r]];
    v[0] = (double)x->idx[r];
    v[1] = (double)ch->parent;
    v[2] = (double)n->bond[ch->attach];
    crack_bond_xy(n, (size_t)ch->attach, &v[3], &v[4]);
    v[3] *= 1e3, v[4] *= 1e3;
    v[5] = n->tn[ch->attach];
}

static void row_speed(const void *c, size_t r, double *v)
{
    const crack_speed *s = (const crack_speed *)((const ctx_t *)c)->x;
    v[0] = s[r].tn;
    v[1] = s[r].s * 1e3;
    v[2] = s[r].v;
}

static void row_path(const void *c, size_t r, double *v)
{
    const ctx_t *x = c;
    const crack_net *n = &x->a->net;
    size_t m = x->idx[r];
    v[0] = (double)n->bond[m];
    v[1] = n->micro[m] >= 0;
    v[2] = (double)n->micro[m];
    crack_bond_xy(n, m, &v[3], &v[4]);
    v[3] *= 1e3, v[4] *= 1e3;
    v[5] = n->s[m] * 1e3;
    v[6] = n->tn[m];
}

static void row_seq(const void *c, size_t r, double *v)
{
    const ctx_t *x = c;
    const crack_net *n = &x->a->net;
    const crack_seq *q = &x->a->seq[r];
    v[0] = q->label;
    v[1] = (double)n->bond[q->m];
    v[2] = n->tn[q->m];
    v[3] = (double)n->step[q->m];
    crack_bond_xy(n, q->m, &v[4], &v[5]);
    v[4] *= 1e3, v[5] *= 1e3;
    v[6] = n->s[q->m] * 1e3;
    v[7] = q->on_chain;
    v[8] = q->out_of_order;
}

err_code analysis_write(const analysis_t *a, const analysis_input *in, const char *out_dir,
                        const char *summary_dir, err_t *e)
{
    err_code rc = outfile_mkdirs(out_dir, e);
    if (rc)
        return rc;
    char h5path[1200];
    snprintf(h5path, sizeof h5path, "%s/analysis.h5", out_dir);
    unlink(h5path);
    snap_file *h5 = NULL;
    if ((rc = snap_create(&h5, h5path, e)))
        return rc;
    ctx_t cx = {.a = a, .in = in};
    const crack_net *net = &a->net;
    size_t xy_rows = 0; /* the most rows of a table with positions */
    double *A = NULL, *P = NULL;
    size_t *idx = NULL;

    {
        static const char *cols[] = {"label", "nodes", "area_mm2", "cx_mm", "cy_mm", "rmin_mm",
                                     "rmax_mm", "retained", "first_node"};
        if ((rc = emit(out_dir, h5, &xy_rows, "fragments", a->frag.count, 9, cols, row_fragment, &cx, e)))
            goto done;
    }
    A = malloc((a->retained + 1) * sizeof *A);
    P = malloc((a->retained + 1) * sizeof *P);
    size_t nmax = a->nhist > net->n ? a->nhist : net->n;
    idx = malloc((nmax + net->nchains + 1) * sizeof *idx);
    if (!A || !P || !idx) {
        rc = err_set(e, ERR_NOMEM, "cannot allocate output tables");
        goto done;
    }
    size_t nd = fragment_cumulative(a->areas, a->retained, A, P);
    cx.x = A;
    cx.y = P;
    {
        static const char *cols[] = {"A_mm2", "P", "P_fit"};
        if ((rc = emit(out_dir, h5, &xy_rows, "fig3_area_distribution", nd, 3, cols, row_dist, &cx, e)))
            goto done;
        static const char *ncols[] = {"A_over_Amean", "P", "P_fit"};
        if ((rc = emit(out_dir, h5, &xy_rows, "fig9_normalised_distribution", a->fit_ok ? nd : 0, 3, ncols,
                       row_norm, &cx, e)))
            goto done;
    }
    {
        size_t nh = a->nhist;
        for (size_t k = 0; k < nh; k++)
            idx[k] = k;
        cx.idx = idx;
        static const char *cols[] = {"tn", "fragments", "fragments_retained"};
        if ((rc = emit(out_dir, h5, &xy_rows, "fragments_vs_time", nh, 3, cols, row_hist, &cx, e)))
            goto done;
    }
    {
        static const char *cols[] = {"two_r_over_L", "r_mm", "Nc", "Nc_all"};
        if ((rc = emit(out_dir, h5, &xy_rows, "fig4_Nc", a->nr, 4, cols, row_nc, &cx, e)))
            goto done;
    }
    {
        static const char *cols[] = {"tn", "U_J_per_m", "U_spring_J_per_m", "V_J_per_m",
                                     "K_J_per_m", "W_drive_J_per_m", "W_damp_J_per_m",
                                     "E_broken_J_per_m", "W_faces_J_per_m", "residual_J_per_m",
                                     "broken"};
        if ((rc = emit(out_dir, h5, &xy_rows, "fig6_energy", in->nseries, 11, cols, row_energy, &cx, e)))
            goto done;
    }
    {
        static const char *cols[] = {"chain", "parent", "attach_bond", "cluster", "primary", "arm",
                                     "bonds", "length_mm", "x0_mm", "y0_mm", "x1_mm", "y1_mm",
                                     "tn_first", "tn_last"};
        if ((rc = emit(out_dir, h5, &xy_rows, "crack_chains", net->nchains, 14, cols, row_chain, &cx, e)))
            goto done;
        static const char *bcols[] = {"bond", "chain", "micro", "s_mm", "tn", "step", "x_mm", "y_mm"};
        if ((rc = emit(out_dir, h5, &xy_rows, "crack_bonds", net->n, 8, bcols, row_bond, &cx, e)))
            goto done;
        static const char *mcols[] = {"micro", "chain", "attach_bond", "bonds", "length_mm",
                                      "x_mm", "y_mm", "tn_attach"};
        if ((rc = emit(out_dir, h5, &xy_rows, "micro_branches", net->nmicro, 8, mcols, row_micro, &cx, e)))
            goto done;
        size_t nbp = 0;
        for (size_t c = 0; c < net->nchains; c++)
            if (net->chains[c].parent >= 0)
                idx[nbp++] = c;
        cx.idx = idx;
        static const char *pcols[] = {"chain", "parent", "bond", "x_mm", "y_mm", "tn"};
        if ((rc = emit(out_dir, h5, &xy_rows, "branch_points", nbp, 6, pcols, row_branch, &cx, e)))
            goto done;
    }
    for (size_t k = 0; k < a->nsel; k++) {
        static const char *cols[] = {"tn", "s_mm", "v_over_cr"};
        char name[64];
        const struct {
            const char *what;
            const crack_speed *s;
            size_t n;
        } tr[3] = {{"single", a->sp_single[k], a->n_single[k]},
                   {"window", a->sp_window[k], a->n_window[k]},
                   {"tip", a->sp_tip[k], a->n_tip[k]}};
        for (int q = 0; q < 3; q++) {
            snprintf(name, sizeof name, "fig8_speed_%s_chain%ld", tr[q].what, a->sel[k]);
            cx.x = (const double *)tr[q].s;
            if ((rc = emit(out_dir, h5, &xy_rows, name, tr[q].n, 3, cols, row_speed, &cx, e)))
                goto done;
        }
    }
    {
        size_t nt = 0;
        for (size_t k = 0; k < a->ntip; k++)
            nt += a->n_tip_sp[k];
        size_t *ti = malloc((nt ? nt : 1) * sizeof *ti);
        if (!ti) {
            rc = err_set(e, ERR_NOMEM, "cannot allocate the speed traces");
            goto done;
        }
        for (size_t k = 0, r = 0; k < a->ntip; k++)
            for (size_t q = 0; q < a->n_tip_sp[k]; q++)
                ti[r++] = ((size_t)k << 32) | q;
        cx.idx = ti;
        static const char *cols[] = {"track", "parent", "tn", "v_over_cr", "u_over_cr", "window_tn",
                                     "length_mm"};
        rc = emit(out_dir, h5, &xy_rows, "crack_speed_traces", nt, 7, cols, row_trace, &cx, e);
        free(ti);
        if (rc)
            goto done;
    }
    {
        /* the traced chain's bonds, then its micro-branches */
        size_t np = 0;
        long c0 = a->seq_chain;
        if (c0 >= 0) {
            const crack_chain *ch = &net->chains[c0];
            for (size_t k = 0; k < ch->count; k++)
                idx[np++] = net->order[ch->first + k];
            for (size_t m = 0; m < net->n; m++)
                if (net->micro[m] >= 0 && net->chain[m] == c0)
                    idx[np++] = m;
        }
        cx.idx = idx;
        static const char *cols[] = {"bond", "on_micro_branch", "micro", "x_mm", "y_mm", "s_mm", "tn"};
        if ((rc = emit(out_dir, h5, &xy_rows, "fig7_crack_path", np, 7, cols, row_path, &cx, e)))
            goto done;
        static const char *scols[] = {"label", "bond", "tn", "step", "x_mm", "y_mm", "s_mm",
                                      "on_chain", "out_of_order"};
        if ((rc = emit(out_dir, h5, &xy_rows, "fig7_sequence", a->nseq, 9, scols, row_seq, &cx, e)))
            goto done;
    }
    rc = snap_attr_f64(h5, "t_analysed", a->tn, e);
    if (!rc)
        rc = snap_attr_f64(h5, "A_min_m2", a->A_min, e);
    if (!rc && xy_rows) { /* 0 .. n - 1: analysis.xmf's Polyvertex cells take their first n */
        int32_t *rows = malloc(xy_rows * sizeof *rows);
        if (!rows) {
            rc = err_set(e, ERR_NOMEM, "cannot allocate /rows of %zu", xy_rows);
            goto done;
        }
        for (size_t k = 0; k < xy_rows; k++)
            rows[k] = (int32_t)k;
        rc = snap_write(h5, "rows", SNAP_I32, rows, xy_rows, false, e);
        free(rows);
    }
done:
    {
        err_t e2;
        err_code rc2 = snap_close(h5, rc ? &e2 : e);
        if (!rc)
            rc = rc2;
    }
    free(A);
    free(P);
    free(idx);
    if (!rc) /* analysis.xmf, through which ParaView opens analysis.h5 */
        rc = xdmf_write_beside(h5path, e);
    if (rc || !summary_dir)
        return rc;
    json_buf j;
    json_init(&j);
    analysis_summary_json(a, in, &j, NULL);
    if (j.failed)
        rc = err_set(e, ERR_NOMEM, "cannot build the analysis summary");
    else
        rc = summary_put(summary_dir, "analysis", j.s, e);
    json_free(&j);
    return rc;
}

/* ---- across runs ------------------------------------------------------------------------ */

err_code analysis_compare(const analysis_t *const *runs, const analysis_input *const *ins, size_t n,
                          const char *out_dir, fragment_line *line, err_t *e)
{
    err_code rc = outfile_mkdirs(out_dir, e);
    if (rc)
        return rc;
    char path[1200];
    double *x = malloc((n + 1) * sizeof *x), *y = malloc((n + 1) * sizeof *y);
    if (!x || !y) {
        free(x);
        free(y);
        return err_set(e, ERR_NOMEM, "cannot allocate the run comparison");
    }
    size_t m = 0;
    snprintf(path, sizeof path, "%s/fig9_inv_b_vs_Amean.csv", out_dir);
    FILE *f = outfile_open(path, e);
    if (!f) {
        free(x);
        free(y);
        return ERR_IO;
    }
    fprintf(f, "run,A_mean_mm2,inv_b_mm2,b_per_mm2,alpha,R2,fragments\n");
    for (size_t k = 0; k < n; k++) {
        const analysis_t *a = runs[k];
        fprintf(f, "%s,%.10g,%.10g,%.10g,%.10g,%.10g,%zu\n", ins[k]->name, a->fit.A_mean * 1e6,
                1e6 / a->fit.b, a->fit.b / 1e6, a->fit.alpha, a->fit.R2, a->retained);
        if (a->fit_ok) {
            x[m] = a->fit.A_mean * 1e6;
            y[m] = 1e6 / a->fit.b;
            m++;
        }
    }
    err_t le;
    if (fragment_fit_line(x, y, m, line, &le) == ERR_OK)
        fprintf(f, "# line: inv_b_mm2 = %.10g + %.10g A_mean_mm2, R2 %.6g\n", line->intercept,
                line->slope, line->R2);
    free(x);
    free(y);
    rc = outfile_close(f, path, e);
    if (rc)
        return rc;

    snprintf(path, sizeof path, "%s/fig9_collapse.csv", out_dir);
    if (!(f = outfile_open(path, e)))
        return ERR_IO;
    fprintf(f, "run,A_over_Amean,P\n");
    for (size_t k = 0; k < n; k++) {
        const analysis_t *a = runs[k];
        double *A = malloc((a->retained + 1) * sizeof *A), *P = malloc((a->retained + 1) * sizeof *P);
        if (!A || !P) {
            free(A);
            free(P);
            fclose(f);
            return err_set(e, ERR_NOMEM, "cannot allocate a distribution");
        }
        size_t nd = fragment_cumulative(a->areas, a->retained, A, P);
        for (size_t q = 0; q < nd && a->fit_ok; q++)
            fprintf(f, "%s,%.10g,%.10g\n", ins[k]->name, A[q] / a->fit.A_mean, P[q]);
        free(A);
        free(P);
    }
    if ((rc = outfile_close(f, path, e)))
        return rc;

    snprintf(path, sizeof path, "%s/fig4_Nc_runs.csv", out_dir);
    if (!(f = outfile_open(path, e)))
        return ERR_IO;
    fprintf(f, "run,two_r_over_L,Nc,Nc_all\n");
    for (size_t k = 0; k < n; k++)
        for (size_t q = 0; q < runs[k]->nr; q++)
            fprintf(f, "%s,%.10g,%d,%d\n", ins[k]->name, 2 * runs[k]->r[q] / ins[k]->lat.size,
                    runs[k]->nc[q], runs[k]->nc_all[q]);
    if ((rc = outfile_close(f, path, e)))
        return rc;

    snprintf(path, sizeof path, "%s/fig6_energy_runs.csv", out_dir);
    if (!(f = outfile_open(path, e)))
        return ERR_IO;
    fprintf(f, "run,tn,U_J_per_m,U_spring_J_per_m,K_J_per_m\n");
    for (size_t k = 0; k < n; k++)
        for (size_t q = 0; q < ins[k]->nseries; q++) {
            const series_rec *s = &ins[k]->series[q];
            fprintf(f, "%s,%.10g,%.10g,%.10g,%.10g\n", ins[k]->name, s->tn, s->U, s->U_spring, s->K);
        }
    return outfile_close(f, path, e);
}
