/* step_snap.c: a snapshot of the dynamic state (docs/output.md, /snapshots/NNNNNN), written
 * by every rank of an MPI run for its own nodes, in slabs of rows, with no gather of the
 * plate (docs/scaling.md, Outputs); on one rank the same slabs, over the whole plate. */
#include "step_impl.h"

#include <stdio.h>
#include <stdlib.h>

#include "field.h"
#include "par.h"
#include "snap.h"

/* Nodes of a slab: four chunks.  Slabs start at multiples of SLAB (or at the rank's first
 * node), so that a rank's slabs fill whole chunks and each chunk is compressed once. */
enum { SLAB = 4 * SNAP_FIELD_CHUNK };

void step_own_nodes(const step_state *st, size_t *lo, size_t *hi)
{
    *lo = st->nranks > 1 ? st->rank_node0[st->rank] : 0;
    *hi = st->nranks > 1 ? st->rank_node0[st->rank + 1] : st->n;
}

/* The slabs of nodes [lo, hi): their count, and the k-th as [*a, *b) (empty past the last). */
static size_t slabs(size_t lo, size_t hi)
{
    return hi > lo ? (hi - 1) / SLAB - lo / SLAB + 1 : 0;
}

static void slab(size_t lo, size_t hi, size_t k, size_t *a, size_t *b)
{
    size_t s = (lo / SLAB + k) * SLAB;
    *a = s > lo ? s : lo;
    *b = s + SLAB < hi ? s + SLAB : hi;
    if (k >= slabs(lo, hi))
        *a = *b = hi;
}

/* The node fields of a snapshot, in the plate frame, slab by slab. */
enum { F_UX, F_UY, F_VX, F_VY, F_SMAX, F_SMIN, F_ANG, NFIELD };
static const struct {
    const char *name;
    snap_type type;
} fields[NFIELD] = {
    [F_UX] = {"ux", SNAP_F64},         [F_UY] = {"uy", SNAP_F64},
    [F_VX] = {"vx", SNAP_F64},         [F_VY] = {"vy", SNAP_F64},
    [F_SMAX] = {"sigma_max", SNAP_F32}, [F_SMIN] = {"sigma_min", SNAP_F32},
    [F_ANG] = {"sigma_angle", SNAP_F32},
};

/* One slab's fields: u and v rotated to the plate frame, the principal stresses at u_n. */
typedef struct slab_buf {
    double *ux, *uy, *vx, *vy;
    float *smax, *smin, *ang;
} slab_buf;

static void slab_fill(const step_state *st, const material_props *mp, size_t a, size_t b, const slab_buf *s)
{
    const lattice_t *lat = st->lat;
    const double idt = 1.0 / st->dt;
#pragma omp parallel for schedule(static)
    for (size_t i = a; i < b; i++) {
        size_t k = i - a;
        double vx = (st->ux[i] - st->uxp[i]) * idt, vy = (st->uy[i] - st->uyp[i]) * idt;
        lattice_vec_to_plate(lat, st->ux[i], st->uy[i], &s->ux[k], &s->uy[k]);
        lattice_vec_to_plate(lat, vx, vy, &s->vx[k], &s->vy[k]);
    }
    field_out fo = {.smax = s->smax, .smin = s->smin, .angle = s->ang};
    field_compute_range(lat, mp, st->ux, st->uy, st->e, a, b, &fo);
}

/* Bytes of a node's snapshot fields, uncompressed: 4 float64 and 3 float32. */
enum { FIELD_BYTES = 4 * 8 + 3 * 4 };


/* The fields and the bond states: created by every rank, each writing its own nodes.  The
 * ranks agree (snap_agree) after each run of calls that every rank makes whatever its own
 * outcome, before any call that needs the run's success: after the creations, before each
 * slab (rank 0's hold of its disk), after the last, so that a failure on one rank ends the
 * snapshot on every rank at the same point and no rank waits in a collective call that
 * another never makes. */
static err_code write_fields(const step_state *st, const material_props *mp, snap_file *f, const char *g,
                             const slab_buf *s, err_t *e)
{
    const size_t n = st->n;
    size_t lo, hi;
    step_own_nodes(st, &lo, &hi);
    /* As many collective writes on every rank: the most slabs of any rank. */
    size_t nslab = slabs(lo, hi);
    for (int r = 0; r < st->nranks && st->nranks > 1; r++) {
        size_t k = slabs(st->rank_node0[r], st->rank_node0[r + 1]);
        nslab = k > nslab ? k : nslab;
    }
    snap_field *d[NFIELD + 1] = {0};
    char p[160];
    err_code rc = ERR_OK;
    for (int k = 0; k < NFIELD; k++) {
        snprintf(p, sizeof p, "%s/%s", g, fields[k].name);
        SNAP_KEEP(rc, snap_field_create(f, p, fields[k].type, n, &d[k], E));
    }
    rc = snap_agree(f, rc, e);
    for (size_t q = 0; q < nslab; q++) { /* every rank alike: it stops on agreed failures only */
        size_t a, b;
        slab(lo, hi, q, &a, &b);
        /* Rank 0 holds the disk of every rank's slab q, uncompressed (in a ranks' session;
         * on one rank each write holds its compressed size itself). */
        long long all = 0;
        for (int r = 0; r < st->nranks && st->nranks > 1; r++) {
            size_t ra, rb;
            slab(st->rank_node0[r], st->rank_node0[r + 1], q, &ra, &rb);
            all += (long long)(rb - ra) * FIELD_BYTES;
        }
        snprintf(p, sizeof p, "%s's fields", g);
        SNAP_KEEP(rc, snap_reserve(f, all, p, E));
        /* The agreement on the last slab's writes and on this slab's disk. */
        if ((rc = snap_agree(f, rc, e)))
            break;
        slab_fill(st, mp, a, b, s);
        const void *src[NFIELD] = {s->ux, s->uy, s->vx, s->vy, s->smax, s->smin, s->ang};
        for (int k = 0; k < NFIELD; k++) /* after a failure, this rank's part of the rest is empty */
            SNAP_KEEP(rc, snap_field_write(d[k], a, rc ? 0 : b - a, src[k], E));
    }
    rc = snap_agree(f, rc, e);
    snprintf(p, sizeof p, "%s/bond_state", g);
    if (!rc) {
        rc = snap_field_create(f, p, SNAP_U8, 3 * n, &d[NFIELD], e);
        if (!rc)
            rc = snap_reserve(f, 3 * (long long)n, p, e);
        rc = snap_agree(f, rc, e);
    }
    if (!rc)
        rc = snap_agree(f, snap_field_write(d[NFIELD], 3 * lo, 3 * (hi - lo), st->lat->bond + 3 * lo, e), e);
    for (int k = 0; k <= NFIELD; k++)
        snap_field_close(d[k]);
    return rc;
}

err_code step_snapshot(const step_state *st, const material_props *mp, snap_file *f, const char *path,
                       double V0, err_t *e)
{
    char g[64];
    snprintf(g, sizeof g, "snapshots/%06lld", (long long)st->step);
    /* The slab's buffers, on every rank before any collective call. */
    size_t m = st->n < SLAB ? (st->n ? st->n : 1) : SLAB;
    double *buf = malloc(m * (4 * sizeof(double) + 3 * sizeof(float)));
    if (par_any(!buf)) {
        free(buf);
        return buf ? err_set(e, ERR_RANKS, "another rank could not allocate its snapshot's buffers")
                   : err_set(e, ERR_NOMEM, "cannot allocate the buffers of a snapshot slab");
    }
    slab_buf s = {.ux = buf, .uy = buf + m, .vx = buf + 2 * m, .vy = buf + 3 * m};
    s.smax = (float *)(buf + 4 * m), s.smin = s.smax + m, s.ang = s.smin + m;
    /* The disk of each part is held before it is written (write_fields, step_save). */
    snap_file *pf = NULL;
    err_code rc = snap_par_begin(f, path, 0, &pf, e);
    if (rc) {
        free(buf);
        return rc;
    }
    rc = write_fields(st, mp, pf, g, &s, e);
    if (!rc) {
        SNAP_KEEP(rc, snap_group_attr_i64(pf, g, "step", st->step, E));
        SNAP_KEEP(rc, snap_group_attr_f64(pf, g, "t", (double)st->step * st->dt, E));
        SNAP_KEEP(rc, snap_group_attr_f64(pf, g, "tn", step_tn(st, st->step), E));
        SNAP_KEEP(rc, snap_group_attr_f64(pf, g, "V0", V0, E));
        rc = snap_agree(pf, rc, e);
    }
    if (!rc) rc = step_save(st, pf, g, e);
    free(buf);
    err_t e2 = {0};
    err_code r2 = snap_par_end(f, pf, rc ? &e2 : e);
    if (!rc)
        rc = r2;
    if (rc && f) /* half a snapshot is no restart point: it goes, and the file keeps the others */
        snap_remove(f, g, &e2);
    return rc;
}

/* --- a frozen copy for another thread (step.h) ------------------------------------------ */

/* Each copy starts on a 64-byte boundary. */
static size_t round64(size_t b) { return (b + 63) & ~(size_t)63; }

size_t step_frozen_bytes(const step_state *st)
{
    size_t n = st->n, d = round64(n * sizeof(double));
    int loads = (st->fcx ? 2 : 0) + (st->fex ? 2 : 0);
    return (size_t)(4 + loads) * d + round64(3 * n) + round64(n);
}

err_code step_freeze(const step_state *st, step_frozen *fz, err_t *e)
{
    if (st->nranks > 1)
        return err_set(e, ERR_INTERNAL, "a frozen snapshot is for one rank; %d ranks write their own rows", st->nranks);
    size_t n = st->n, bytes = step_frozen_bytes(st), d = round64(n * sizeof(double));
    if (bytes > fz->cap) {
        free(fz->buf);
        fz->cap = 0;
        if (!(fz->buf = malloc(bytes)))
            return err_set(e, ERR_NOMEM, "cannot allocate %.1f MB for the copy of a snapshot", bytes / 1e6);
        fz->cap = bytes;
    }
    char *p = fz->buf;
    fz->st = *st;
    fz->lat = *st->lat;
    fz->st.lat = &fz->lat;
    double **arr[] = {&fz->st.ux, &fz->st.uy, &fz->st.uxp, &fz->st.uyp,
                      &fz->st.fcx, &fz->st.fcy, &fz->st.fex, &fz->st.fey};
    for (size_t k = 0; k < sizeof arr / sizeof *arr; k++) {
        if (!*arr[k])
            continue;
        memcpy(p, *arr[k], n * sizeof(double));
        *arr[k] = (double *)p;
        p += d;
    }
    memcpy(p, st->lat->bond, 3 * n);
    fz->lat.bond = (uint8_t *)p;
    p += round64(3 * n);
    memcpy(p, st->lat->mask, n);
    fz->lat.mask = (uint8_t *)p;
    return ERR_OK;
}

void step_frozen_free(step_frozen *fz)
{
    free(fz->buf);
    fz->buf = NULL;
    fz->cap = 0;
}
