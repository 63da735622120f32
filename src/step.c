/* step.c: damped Verlet with simultaneous strain-based bond breaking (docs/model.md §5-6). */
#include "step_impl.h"

#include <math.h>
#include <omp.h>
#include <stdlib.h>
#include <string.h>

#include "clones.h"
#include "derive.h"
#include "eigen.h"
#include "field.h"
#include "par.h"
#include "window.h"

/* An upper bound of hypot(x, y) that exceeds it by at most 0.32%, without sqrt: with
 * m >= n >= 0 the moduli, t = m + (sqrt 2 - 1) n lies in [1, 1.082] hypot (the chord of
 * the convex sqrt(m^2 + n^2) - m), and (h^2 / t + t) / 2 >= h for every t > 0 (AM-GM), with
 * relative excess (t/h - 1)^2 / (2 t/h).  The breaking measure of pass 1 is only a bound for
 * the break search, which re-checks candidates exactly, so a bound is all it needs; a libm
 * sqrt would keep its errno branch (GCC fixes the builtin's attributes from the command line,
 * not from optimize pragmas) and with it the loop from vectorising. */
static inline double hypot_up(double x, double y)
{
    const double ax = fabs(x), ay = fabs(y);
    const double m = ax > ay ? ax : ay, n = ax > ay ? ay : ax;
    double t = m + 0.41421356237309515 * n;
    t = t > 1e-300 ? t : 1e-300;
    return 0.5 * ((x * x + y * y) / t + t);
}

/* Padded node array: indices -pad .. n + pad - 1, zero outside the plate, so that the
 * constant-offset loads of the hot loop never leave the array at row ends; backed by
 * memory over the nodes the rank holds and pad nodes either side (window.h), which holds
 * every node a kernel reads (the loads of a row's last nodes reach at most a row and a few
 * nodes on, and pad is a row and 16 nodes). */
static void *node_array(const step_state *st, size_t size)
{
    char *p = window_alloc(st->n + 2 * st->pad, size, st->hold0, st->hold1 + 2 * st->pad);
    return p ? p + st->pad * size : NULL;
}

static void node_array_free(void *p, size_t pad, size_t size)
{
    if (p)
        window_free((char *)p - pad * size);
}

/* The nodes of the plate within the arrays' backed part, [*c0, *c1): what step_init copies. */
static void backed_nodes(const step_state *st, size_t *c0, size_t *c1)
{
    *c0 = st->hold0 > st->pad ? st->hold0 - st->pad : 0;
    *c1 = st->hold1 + st->pad < st->n ? st->hold1 + st->pad : st->n;
}

static bool held(const step_state *st, size_t i) { return i >= st->hold0 && i < st->hold1; }

double step_tn(const step_state *st, int64_t n) { return 2.0 * (double)n * st->dt * st->cr / st->L; }

/* step_init_ranks' arrays over the rows [r0, r1) the rank holds, the hole and the loads. */
static err_code init_arrays(step_state *st, const scene_t *s, const double *T, const double *e, const double *u0x,
                            const double *u0y, int r0, int r1, err_t *err)
{
    lattice_t *lat = st->lat;
    size_t n = lat->n, maxrow = st->pad - 16, c0, c1;
    backed_nodes(st, &c0, &c1);
    st->ux = node_array(st, sizeof(double)), st->uy = node_array(st, sizeof(double));
    st->uxp = node_array(st, sizeof(double)), st->uyp = node_array(st, sizeof(double));
    st->lam = node_array(st, sizeof(float));
    st->row_acc = lattice_alloc((size_t)lat->nrows * 6, sizeof(double));
    st->row_lmax = lattice_alloc((size_t)lat->nrows, sizeof(float));
    st->wd_len = (maxrow + 7) / 8 * 8;
    for (unsigned q = 0; q < 64; q++)
        st->lsq_spans |= (uint64_t)lattice_lsq_table[q].spans << q;
    st->wd = lattice_alloc((size_t)st->max_threads * WD_ARRAYS * st->wd_len, sizeof(double));
    st->cand_cap = 1024 * (size_t)st->max_threads;
    st->cand = malloc(st->cand_cap * sizeof *st->cand);
    st->cand_strain = malloc(st->cand_cap * sizeof *st->cand_strain);
    if (st->prestress) {
        st->fcx = node_array(st, sizeof(double)), st->fcy = node_array(st, sizeof(double));
        st->T = node_array(st, sizeof(double)), st->e = node_array(st, sizeof(double));
        if (st->faces == FACES_STUDY)
            st->fex = node_array(st, sizeof(double)), st->fey = node_array(st, sizeof(double));
    }
    if (!st->ux || !st->uy || !st->uxp || !st->uyp || !st->lam || !st->row_acc || !st->row_lmax || !st->wd || !st->cand ||
        !st->cand_strain || (st->prestress && (!st->fcx || !st->fcy || !st->T || !st->e)) ||
        (st->prestress && st->faces == FACES_STUDY && (!st->fex || !st->fey))) {
        return err_set(err, ERR_NOMEM, "cannot allocate the dynamic state of %zu nodes", n);
    }
    if (u0x) {
        memcpy(st->ux + c0, u0x + c0, (c1 - c0) * sizeof(double));
        memcpy(st->uy + c0, u0y + c0, (c1 - c0) * sizeof(double));
    }
    if (st->prestress) {
        memcpy(st->T + c0, T + c0, (c1 - c0) * sizeof(double));
        memcpy(st->e + c0, e + c0, (c1 - c0) * sizeof(double));
    }

    /* Excise the hole: nodes with r < D/2 go with their bonds (removed, not broken: the hole
     * edge is a free surface in both crack-face readings, and it is driven anyway). */
    if (st->impact) {
        double R = 0.5 * s->impact.hole_diameter;
        uint8_t *edge = calloc(n, 1);
        if (!edge)
            return err_set(err, ERR_NOMEM, "cannot allocate the hole");
        for (size_t i = 0; i < n; i++) {
            if (hypot(lat->x[i], lat->y[i]) >= R)
                continue;
            for (int d = 0; d < 6; d++) {
                long j = lattice_neighbor(lat, i, d);
                long b = lattice_bond_id(lat, i, d);
                if (b < 0 || lat->bond[b] != BOND_INTACT)
                    continue;
                lattice_cut_bond(lat, (size_t)b, BOND_REMOVED);
                if (hypot(lat->x[j], lat->y[j]) >= R)
                    edge[j] = 1;
            }
            lat->flag[i] = NODE_REMOVED;
        }
        for (size_t i = 0; i < n; i++)
            st->ndrive += edge[i];
        st->drive = malloc((st->ndrive + 1) * sizeof *st->drive);
        double *buf = malloc((st->ndrive + 1) * 6 * sizeof(double));
        if (!st->drive || !buf) {
            free(edge);
            free(buf);
            return err_set(err, ERR_NOMEM, "cannot allocate the drive");
        }
        st->drive_x0 = buf, st->drive_y0 = buf + st->ndrive, st->drive_rx = buf + 2 * st->ndrive;
        st->drive_ry = buf + 3 * st->ndrive, st->drive_fx = buf + 4 * st->ndrive;
        st->drive_fy = buf + 5 * st->ndrive;
        size_t q = 0;
        for (size_t i = 0; i < n; i++)
            if (edge[i]) {
                double r = hypot(lat->x[i], lat->y[i]);
                st->drive[q] = i;
                st->drive_x0[q] = held(st, i) ? st->ux[i] : 0.0, st->drive_y0[q] = held(st, i) ? st->uy[i] : 0.0;
                st->drive_rx[q] = lat->x[i] / r, st->drive_ry[q] = lat->y[i] / r;
                st->drive_fx[q] = st->drive_fy[q] = 0.0;
                lat->flag[i] |= NODE_DRIVEN;
                q++;
            }
        free(edge);
    }
    if (st->prestress) {
        /* Loads of the plate as excised (the rows held: T of the rows beside them is
         * backed); removed nodes carry none. */
        eigen_bond_loads_rows(lat, st->rho, st->T, st->fcx, st->fcy, r0, r1);
        for (size_t i = st->hold0; i < st->hold1; i++)
            if (lat->flag[i] & NODE_REMOVED)
                st->fcx[i] = st->fcy[i] = 0.0;
    }
    if (s->boundary.on)
        return step_edges_init(st, s, err);
    return ERR_OK;
}

err_code step_init(step_state *st, lattice_t *lat, const scene_t *s, const material_props *mp,
                   const double *T, const double *e, const double *u0x, const double *u0y,
                   err_t *err)
{
    return step_init_ranks(st, lat, s, mp, T, e, u0x, u0y, false, err);
}

err_code step_init_ranks(step_state *st, lattice_t *lat, const scene_t *s, const material_props *mp,
                         const double *T, const double *e, const double *u0x, const double *u0y,
                         bool split, err_t *err)
{
    memset(st, 0, sizeof *st);
    st->lat = lat;
    st->n = lat->n;
    size_t maxrow = 0;
    for (int k = 0; k < lat->nrows; k++) {
        size_t len = lat->row_start[k + 1] - lat->row_start[k];
        if (len > maxrow)
            maxrow = len;
    }
    st->pad = maxrow + 16;
    derived_t der;
    derive_from(s, mp, &der);
    st->kn = der.kn, st->kt = der.kt;
    st->rho = s->material.rho;
    st->mp = *mp;
    st->cr = mp->cr;
    st->L = s->plate.size;
    st->dt = der.dt;
    st->zeta = der.zeta_per_s;
    st->prestress = s->prestress.on;
    st->fracture = s->fracture.on;
    st->elastic = s->fracture.on && s->fracture.measure == MEASURE_ELASTIC && s->prestress.on;
    st->faces = s->fracture.faces;
    st->eps_b = s->fracture.eps_b;
    st->scatter = s->fracture.eps_b_scatter;
    st->eps_b_min = der.eps_b_min;
    st->seed = s->fracture.seed;
    st->impact = s->impact.on;
    st->udot = s->impact.udot_r;
    st->nthreads = st->max_threads = omp_get_max_threads();
    st->nranks = 1;
    st->own1 = st->pass1 = st->brk1 = lat->nrows;
    if (split && par_size() > 1) {
        err_code rc = step_split_rows(st, err);
        if (rc) {
            step_free(st);
            return rc;
        }
    }
    /* The rows this rank holds: its own and two halo rows each side. */
    int r0 = st->own0 >= 2 ? st->own0 - 2 : 0, r1 = st->own1 + 2 <= lat->nrows ? st->own1 + 2 : lat->nrows;
    st->hold0 = lat->row_start[r0], st->hold1 = lat->row_start[r1];
    err_code rc = init_arrays(st, s, T, e, u0x, u0y, r0, r1, err);
    if (st->nranks > 1 && par_any(rc != ERR_OK) && !rc) /* collective from here: all ranks go on, or none */
        rc = err_set(err, ERR_RANKS, "another rank could not set up its dynamic state");
    if (rc) {
        step_free(st);
        return rc;
    }
    size_t c0, c1;
    backed_nodes(st, &c0, &c1);
    /* At rest: u_{-1} = u_0. */
    memcpy(st->uxp + c0, st->ux + c0, (c1 - c0) * sizeof(double));
    memcpy(st->uyp + c0, st->uy + c0, (c1 - c0) * sizeof(double));
    /* The budget's reference: the discrete energy of the plate as struck, at rest. */
    series_rec h;
    step_energy(st, &h);
    st->H0 = h.V + h.K;
    st->counts.energy = 0;
    return ERR_OK;
}

void step_free(step_state *st)
{
    double *nd[10] = {st->ux, st->uy, st->uxp, st->uyp, st->fcx, st->fcy, st->fex, st->fey, st->T, st->e};
    for (int k = 0; k < 10; k++)
        node_array_free(nd[k], st->pad, sizeof(double));
    node_array_free(st->lam, st->pad, sizeof(float));
    free(st->row_acc);
    free(st->row_lmax);
    free(st->wd);
    free(st->prev);
    free(st->cand);
    free(st->cand_strain);
    free(st->drive);
    free(st->drive_x0);
    free(st->edge), free(st->edge_side), free(st->edge_fix), free(st->edge_bx), free(st->edge_t);
    free(st->rank_row0), free(st->rank_node0), free(st->rank_acc0), free(st->par_counts);
    free(st->par_buf), free(st->par_all);
    memset(st, 0, sizeof *st);
}

/* The damped Verlet update of one node from its bond force f and constant load fc (per unit
 * mass, fc only with prestress): u_{n+1} = 2 u_n - u_{n-1} + dt^2 (f + fc - zeta v_n), v_n = (u_n - u_{n-1}) / dt,
 * written over u_{n-1}.  With damping, *wd gets the work of -zeta v_n over
 * u_{n-1} -> u_{n+1}, halved (the exact damping term of the discrete energy balance,
 * docs/energy.md), weighted by w (0 for driven nodes). */
static inline __attribute__((always_inline)) void
verlet_node(double fx, double fy, double uxi, double uyi, double fcx, double fcy,
            double *restrict px, double *restrict py, double dt2, double idt, double zeta,
            const bool pre, const bool damp, double w, double *restrict wd)
{
    double ax = fx, ay = fy;
    if (pre)
        ax += fcx, ay += fcy;
    const double pxi = *px, pyi = *py;
    const double vx = (uxi - pxi) * idt, vy = (uyi - pyi) * idt;
    if (damp)
        ax -= zeta * vx, ay -= zeta * vy;
    const double nx = 2.0 * uxi - pxi + dt2 * ax, ny = 2.0 * uyi - pyi + dt2 * ay;
    if (damp)
        *wd = w * zeta * (vx * (nx - pxi) + vy * (ny - pyi)) * 0.5;
    *px = nx;
    *py = ny;
}

/* What pass 1 computes of one node before its Verlet update: the bond force per unit mass
 * and, with fracture on, the breaking measure. */
typedef struct node_out {
    double fx, fy;
    float lam;
} node_out;

/* The constants of pass 1's node arithmetic, once per row. */
typedef struct pass_k {
    long o0, o1, o2, o3, o4, o5;
    double kd, kt, ia, i6a, c0, c1, c2, c3;
} pass_k;

static inline pass_k pass_constants(const step_state *st, const long *off)
{
    const double kd = st->kn - st->kt, kt = st->kt;
    return (pass_k){off[0], off[1], off[2], off[3], off[4], off[5], kd, kt, 1.0 / st->lat->a,
                    1.0 / (6.0 * st->lat->a), kd + kt, 0.25 * kd + kt, 0.75 * kd + kt,
                    LATTICE_SIN60 * 0.5 * kd};
}

/* The bond force of a node from its pair sums s_d = a_d + b_d, a_d = u_{i+o_d} - u_i and
 * b_d = u_{i+o_{d+3}} - u_i over the bonds it has.  The force is linear in the bonds,
 * f = sum over intact bonds of kd (d . r) r + kt d, and opposite directions d and d + 3
 * have r_{d+3} = -r_d and the same stiffness K_d = kd r_d r_d + kt I, so
 *   f = sum_d K_d s_d   (three directions instead of six)
 * for any mask, with s_d the sum of the bonds of directions d and d + 3 the node has; the
 * stiffness constants fold into four coefficients. */
static inline __attribute__((always_inline)) void
pair_force(const pass_k *c, double s0x, double s0y, double s1x, double s1y, double s2x, double s2y,
           node_out *o)
{
    o->fx = c->c0 * s0x + c->c1 * (s1x + s2x) + c->c3 * (s1y - s2y);
    o->fy = c->kt * s0y + c->c2 * (s1y + s2y) + c->c3 * (s1x - s2x);
}

/* Node i with all six bonds intact (mask 63), the bulk of the plate: the force of
 * pair_force, and H = sum_d (a_d - b_d) r_d, S = sum r r = 3 I (no mask, no S, no
 * division), so that eps = sym H / (3 a), whose largest principal value is
 *   ((P + Q) + sqrt((P - Q)^2 + R^2)) / (6 a),  P = H_xx, Q = H_yy, R = H_xy + H_yx.
 * The measure is only a bound for the break search, which re-checks candidates exactly
 * (find_breaks), so it has to be one within its slack, not any particular rounding. */
static inline __attribute__((always_inline)) node_out
node_full(const pass_k cv, size_t i, const double *restrict ux, const double *restrict uy,
          const double *restrict ee, const bool frac, const bool elastic)
{
    const pass_k *c = &cv;
    node_out o;
    const double uxi = ux[i], uyi = uy[i];
    const double a0x = ux[i + c->o0] - uxi, a0y = uy[i + c->o0] - uyi;
    const double a1x = ux[i + c->o1] - uxi, a1y = uy[i + c->o1] - uyi;
    const double a2x = ux[i + c->o2] - uxi, a2y = uy[i + c->o2] - uyi;
    const double b0x = ux[i + c->o3] - uxi, b0y = uy[i + c->o3] - uyi;
    const double b1x = ux[i + c->o4] - uxi, b1y = uy[i + c->o4] - uyi;
    const double b2x = ux[i + c->o5] - uxi, b2y = uy[i + c->o5] - uyi;
    pair_force(c, a0x + b0x, a0y + b0y, a1x + b1x, a1y + b1y, a2x + b2x, a2y + b2y, &o);
    o.lam = 0.0f;
    if (frac) {
        const double d0x = a0x - b0x, d0y = a0y - b0y;
        const double d1x = a1x - b1x, d1y = a1y - b1y;
        const double d2x = a2x - b2x, d2y = a2y - b2y;
        const double P = d0x + 0.5 * (d1x - d2x), Q = LATTICE_SIN60 * (d1y + d2y);
        const double R = LATTICE_SIN60 * (d1x + d2x) + (d0y + 0.5 * (d1y - d2y));
        double l = ((P + Q) + hypot_up(P - Q, R)) * c->i6a;
        if (elastic)
            l -= ee[i];
        o.lam = (float)l;
    }
    return o;
}

/* Node i with any mask m: node_full's arithmetic on the bonds the node has, each a_d and
 * b_d selected against zero by its bit.  Neighbour loads are unconditional (the arrays are
 * padded), so a loop of these has no control flow and vectorises.  A select returns its
 * operand, so a full node (m = 63) gets node_full's force bit for bit; a node that has
 * lost bonds gets the linear sum of its intact bonds of pair_force, whose rounding is that
 * of the pair sums (docs/performance.md).  The measure: H = sum_d (a_d - b_d) r_d over the
 * masked differences and G = H (a S)^-1, S = sum r r over the intact bonds, made from the
 * mask's bond counts per direction (opposite bonds have the same r r); eps = sym G
 * (docs/model.md §5), a bound as node_full's. */
static inline __attribute__((always_inline)) node_out
node_masked(const pass_k cv, size_t i, unsigned m, const double *restrict ux, const double *restrict uy,
            const double *restrict ee, const bool frac, const bool elastic)
{
    const pass_k *c = &cv;
    node_out o;
    const double uxi = ux[i], uyi = uy[i];
#define SEL(d, o, v) ((m >> (d)) & 1u ? v[i + o] - v##i : 0.0)
    const double a0x = SEL(0, c->o0, ux), a0y = SEL(0, c->o0, uy);
    const double a1x = SEL(1, c->o1, ux), a1y = SEL(1, c->o1, uy);
    const double a2x = SEL(2, c->o2, ux), a2y = SEL(2, c->o2, uy);
    const double b0x = SEL(3, c->o3, ux), b0y = SEL(3, c->o3, uy);
    const double b1x = SEL(4, c->o4, ux), b1y = SEL(4, c->o4, uy);
    const double b2x = SEL(5, c->o5, ux), b2y = SEL(5, c->o5, uy);
#undef SEL
    pair_force(c, a0x + b0x, a0y + b0y, a1x + b1x, a1y + b1y, a2x + b2x, a2y + b2y, &o);
    o.lam = 0.0f;
    if (frac) {
        const double d0x = a0x - b0x, d0y = a0y - b0y;
        const double d1x = a1x - b1x, d1y = a1y - b1y;
        const double d2x = a2x - b2x, d2y = a2y - b2y;
        const double hxx = d0x + 0.5 * (d1x - d2x), hxy = LATTICE_SIN60 * (d1x + d2x);
        const double hyx = d0y + 0.5 * (d1y - d2y), hyy = LATTICE_SIN60 * (d1y + d2y);
        const double n0 = (double)((m & 1u) + (m >> 3 & 1u)), n1 = (double)((m >> 1 & 1u) + (m >> 4 & 1u));
        const double n2 = (double)((m >> 2 & 1u) + (m >> 5 & 1u));
        const double sxx = n0 + 0.25 * (n1 + n2), syy = 0.75 * (n1 + n2), sxy = 0.5 * LATTICE_SIN60 * (n1 - n2);
        const double det = sxx * syy - sxy * sxy;
        const bool spans = det > 1e-9;
        const double id = spans ? c->ia / det : 0.0;
        const double gxx = (hxx * syy - hxy * sxy) * id, gxy = (hxy * sxx - hxx * sxy) * id;
        const double gyx = (hyx * syy - hyy * sxy) * id, gyy = (hyy * sxx - hyx * sxy) * id;
        double exx = gxx, eyy = gyy;
        const double exy = 0.5 * (gxy + gyx);
        if (elastic)
            exx -= ee[i], eyy -= ee[i];
        const double cc = 0.5 * (exx + eyy), dd = 0.5 * (exx - eyy);
        const double l = cc + hypot_up(dd, exy);
        o.lam = spans ? (float)l : INFINITY;
    }
    return o;
}

/* The loop of pass 1 over the nodes [i0, i1) of a row, of one kind: BLOCK_FULL (every node
 * full, node_full) or BLOCK_MASKED (node_masked, which gives a full node node_full's
 * bits): a broken-up row in one vector loop instead of short runs and their
 * scalar tails.  The flags are compile-time constants at every call site, so each
 * combination of effects becomes its own loop with nothing of the others in it.  Full nodes
 * are never driven (the drive holds the hole edge, whose bonds into the hole are removed),
 * so for them the damping weight is 1 either way. */

/* The masked loop reads a node's mask and driven flag from one 64-bit word per
 * node (row_pass widens them per row): with the byte arrays in the loop GCC would vectorise
 * it by 64 nodes (the bytes of a 512-bit vector), longer than most stretches of a broken-up
 * row, which would then run scalar. */
#define MW_DRIVEN 256u

static inline __attribute__((always_inline)) void
row_nodes(step_state *restrict st, size_t i0, size_t i1, const long *off, const int kind,
          const bool frac, const bool pre, const bool elastic, const bool damp, double *restrict wd,
          const uint64_t *restrict mw)
{
    const pass_k c = pass_constants(st, off);
    const double *restrict ux = st->ux, *restrict uy = st->uy;
    double *restrict px = st->uxp, *restrict py = st->uyp;
    const double *restrict fcx = st->fcx, *restrict fcy = st->fcy;
    const double *restrict ee = st->e;
    float *restrict lam = st->lam;
    const double dt = st->dt, dt2 = dt * dt, idt = 1.0 / dt, zeta = st->zeta;
#pragma omp simd
    for (size_t i = i0; i < i1; i++) {
        const node_out o = kind == BLOCK_FULL ? node_full(c, i, ux, uy, ee, frac, elastic)
                                              : node_masked(c, i, (unsigned)(mw[i - i0] & 63u), ux, uy, ee, frac, elastic);
        if (frac)
            lam[i] = o.lam;
        const double w = kind == BLOCK_FULL ? 1.0 : (mw[i - i0] & MW_DRIVEN) ? 0.0 : 1.0;
        verlet_node(o.fx, o.fy, ux[i], uy[i], pre ? fcx[i] : 0.0, pre ? fcy[i] : 0.0, &px[i], &py[i], dt2, idt,
                    zeta, pre, damp, w, &wd[i - i0]);
    }
}

void step_set_threads(step_state *st, int n)
{
    st->nthreads = n < 1 ? 1 : n > st->max_threads ? st->max_threads : n;
}

size_t step_state_bytes(const step_state *st)
{
    const lattice_t *lat = st->lat;
    size_t n = st->n, b = 0;
    const void *nd[11] = {st->ux, st->uy, st->uxp, st->uyp, st->fcx, st->fcy, st->fex, st->fey, st->T, st->e, st->lam};
    const size_t sz[11] = {8, 8, 8, 8, 8, 8, 8, 8, 8, 8, 4};
    for (int k = 0; k < 11; k++) /* u_n, u_{n-1}, fc, crack-face part, T, e, breaking measure: backed part */
        if (nd[k])
            b += window_bytes((const char *)nd[k] - st->pad * sz[k]);
    b += (size_t)lat->nrows * (6 * sizeof(double) + sizeof(float)); /* row sums */
    b += (size_t)st->max_threads * WD_ARRAYS * st->wd_len * sizeof(double); /* row scratch */
    b += st->cand_cap * (sizeof(size_t) + sizeof(double)) + st->prev_cap * 4 * sizeof(double);
    b += st->ndrive * (sizeof(size_t) + 6 * sizeof(double));       /* drive */
    b += st->nedge * (sizeof(size_t) + 2 + 10 * sizeof(double));   /* edge loads */
    b += n * (2 * sizeof(double) + sizeof(int) + 3 + 1 + 1);       /* lattice: x, y, row, bonds, mask, flag */
    b += (size_t)lat->nrows * (2 * sizeof(int) + sizeof(size_t) + 6 * sizeof(long));
    return b;
}

/* Pass 1 over the stretch [i, j) of nodes of one kind; mw: the widened words of the
 * stretch, filled here for the loops that read them. */
static inline __attribute__((always_inline)) void
row_stretch(step_state *restrict st, size_t i, size_t j, const long *off, int kind, const bool frac,
            const bool pre, const bool elastic, const bool damp, double *restrict wd,
            uint64_t *restrict mw)
{
    if (kind != BLOCK_FULL) {
        const uint8_t *restrict mask = st->lat->mask, *restrict flag = st->lat->flag;
        for (size_t q = i; q < j; q++)
            mw[q - i] = mask[q] | ((flag[q] & NODE_DRIVEN) ? MW_DRIVEN : 0u);
    }
    if (kind == BLOCK_FULL)
        row_nodes(st, i, j, off, BLOCK_FULL, frac, pre, elastic, damp, wd, mw);
    else
        row_nodes(st, i, j, off, BLOCK_MASKED, frac, pre, elastic, damp, wd, mw);
}

/* The largest of v[0 .. n) (-inf for none; a NaN is passed over), from L1: eight lanes of
 * partial maxima in one vector, a compare and select each, then the lanes (a max reduction
 * over one accumulator stays a scalar chain of dependent maxss, as long as the row).  It only
 * tells the break search which rows are quiet, so the order of the maxima does not matter. */
typedef float f8 __attribute__((vector_size(32)));
typedef int32_t i8 __attribute__((vector_size(32)));
static inline __attribute__((always_inline)) float max8f(const float *restrict v, size_t n)
{
    f8 p = {-INFINITY, -INFINITY, -INFINITY, -INFINITY, -INFINITY, -INFINITY, -INFINITY, -INFINITY};
    size_t i = 0;
    for (; i + 8 <= n; i += 8) {
        f8 x;
        memcpy(&x, v + i, sizeof x);
        const i8 gt = x > p;
        p = (f8)(((i8)x & gt) | ((i8)p & ~gt));
    }
    float m = -INFINITY;
    for (int l = 0; l < 8; l++)
        m = p[l] > m ? p[l] : m;
    for (; i < n; i++)
        m = v[i] > m ? v[i] : m;
    return m;
}

/* One row of pass 1, in blocks of eight nodes from the row's start: consecutive blocks of
 * one kind (block_kind) go through one loop, whose length is then a multiple of the vector
 * width, however broken up the row is (only the row's last few nodes run scalar).  The
 * per-node damping work goes to the row scratch wd and is summed once per row; the widened
 * masks of the stretches (MW_DRIVEN) go to the second scratch array. */
static inline __attribute__((always_inline)) void
row_pass(step_state *restrict st, int k, double *restrict wd, const bool frac, const bool pre,
         const bool elastic, const bool damp)
{
    const lattice_t *lat = st->lat;
    const long *off = lat->row_off[k];
    const size_t i0 = lat->row_start[k], i1 = lat->row_start[k + 1];
    uint64_t *restrict mw = (uint64_t *)(wd + st->wd_len);
    block_runs r = block_runs_of(i0, i1);
    while (block_runs_next(&r, lat->mask))
        row_stretch(st, r.a, r.b, off, r.kind, frac, pre, elastic, damp, wd + (r.a - i0), mw + (r.a - i0));
    st->row_acc[2 * (size_t)k] = damp ? sum8(wd, i1 - i0) : 0.0;
    if (frac)
        st->row_lmax[k] = max8f(st->lam + i0, i1 - i0); /* lets the break search skip quiet rows */
}

/* Each variant is its own function, cloned (clones.h).  Per-node arithmetic only, so every
 * clone gives the same bits for the state; only the damping sum's lane order differs.  With
 * fracture on, the rows' break search (slice t) runs a row behind pass 1 (step_search_row). */

#define VARIANT(name, frac, pre, el, dm)                                                   \
    CLONES __attribute__((noinline)) static void name(step_state *st, int k0, int k1,  \
                                                           double *wd, int t)              \
    {                                                                                      \
        for (int k = k0; k < k1; k++) {                                                    \
            row_pass(st, k, wd, frac, pre, el, dm);                                        \
            if (frac && k > k0)                                                            \
                step_search_row(st, t, k - 1);                                             \
        }                                                                                  \
    }
VARIANT(rows_0, false, false, false, false)
VARIANT(rows_1, true, false, false, false)
VARIANT(rows_2, false, true, false, false)
VARIANT(rows_3, true, true, false, false)
VARIANT(rows_7, true, true, true, false)
VARIANT(rows_16, false, false, false, true)
VARIANT(rows_17, true, false, false, true)
VARIANT(rows_18, false, true, false, true)
VARIANT(rows_19, true, true, false, true)
VARIANT(rows_23, true, true, true, true)
#undef VARIANT

static void pass_one(step_state *st)
{
    const int kp = st->pass0, nrows = st->pass1 - st->pass0; /* the rank's rows (all on one rank) */
    const bool fr = st->fracture, pr = st->prestress, el = st->elastic, dm = st->zeta != 0.0;
    unsigned key = (unsigned)fr | (unsigned)pr << 1 | (unsigned)el << 2 | (unsigned)dm << 4;
    void (*fn)(step_state *, int, int, double *, int);
    switch (key) {
    case 0: fn = rows_0; break;
    case 1: fn = rows_1; break;
    case 2: fn = rows_2; break;
    case 3: fn = rows_3; break;
    case 7: fn = rows_7; break;
    case 16: fn = rows_16; break;
    case 17: fn = rows_17; break;
    case 18: fn = rows_18; break;
    case 19: fn = rows_19; break;
    default: fn = rows_23; break;
    }
    /* Static row blocks, one per thread: each thread streams one contiguous stretch (slice s
     * of T; a team smaller than asked for takes several). */
    const int T = st->nthreads > 256 ? 256 : st->nthreads;
    st->brk_slices = T;
#pragma omp parallel num_threads(T)
    for (int s = omp_get_thread_num(); s < T; s += omp_get_num_threads()) {
        if (fr)
            step_search_begin(st, s);
        fn(st, kp + (int)((long)nrows * s / T), kp + (int)((long)nrows * (s + 1) / T), thread_wd(st, s), s);
    }
    st->brk_fused = fr;
}

/* Bond force per unit mass on driven node i at u_n with the current bonds. */
void step_drive_force(const step_state *st, size_t i, double *fx, double *fy)
{
    const lattice_t *lat = st->lat;
    const long *off = lat->row_off[lat->row_of[i]];
    double x = 0, y = 0;
    for (int d = 0; d < 6; d++)
        if (lat->mask[i] >> d & 1) {
            size_t j = (size_t)((long)i + off[d]);
            double dx = st->ux[j] - st->ux[i], dy = st->uy[j] - st->uy[i];
            double rx = lattice_dir_x[d], ry = lattice_dir_y[d];
            double dn = (st->kn - st->kt) * (dx * rx + dy * ry);
            x += dn * rx + st->kt * dx;
            y += dn * ry + st->kt * dy;
        }
    *fx = x, *fy = y;
}

/* u_{n-1} of node i, recovered from u_n and the u_{n+1} that pass 1 wrote over it (the
 * Verlet update solved for u_{n-1}, with the bonds and loads pass 1 used). */
void step_node_prev(const step_state *st, size_t i, double p[2])
{
    double fx, fy;
    step_drive_force(st, i, &fx, &fy);
    if (st->fcx)
        fx += st->fcx[i], fy += st->fcy[i];
    double dt = st->dt, zd = st->zeta * dt;
    p[0] = ((2.0 - zd) * st->ux[i] + dt * dt * fx - st->uxp[i]) / (1.0 - zd);
    p[1] = ((2.0 - zd) * st->uy[i] + dt * dt * fy - st->uyp[i]) / (1.0 - zd);
}

err_code step_advance(step_state *st, bool energy, series_rec *out, size_t *nbrk, err_t *e)
{
    lattice_t *lat = st->lat;
    const int nrows = lat->nrows;
    const double m = st->rho * lat->node_area;
    *nbrk = 0;
    st->last_breaks = 0;
    /* u_{n-1} of the driven and edge nodes this rank holds, which pass 1 overwrites: the
     * drive's and the edges' work need it. */
    for (size_t q = 0; q < st->ndrive; q++) {
        size_t i = st->drive[q];
        if (held(st, i))
            st->drive_fx[q] = st->uxp[i], st->drive_fy[q] = st->uyp[i];
    }
    for (size_t q = 0; q < st->nedge; q++) {
        size_t i = st->edge[q];
        if (held(st, i))
            st->edge_px[q] = st->uxp[i], st->edge_py[q] = st->uyp[i];
    }
    pass_one(st);
    st->counts.bond_forces++;
    if (st->fracture)
        st->counts.strain++;
    if (st->nranks > 1)
        return step_par_rest(st, energy, out, nbrk, e);
    double d_damp = 0;
    for (int k = 0; k < nrows; k++)
        d_damp += st->row_acc[2 * (size_t)k];
    st->W_damp += m * d_damp;

    if (st->fracture) {
        size_t nc = 0;
        err_code rc = step_breaks_of_step(st, &nc, e);
        if (rc)
            return rc;
        double dt2 = st->dt * st->dt;
        for (size_t q = 0; q < nc; q++) {
            size_t b = st->cand[q], i, j;
            lattice_bond_nodes(lat, b, &i, &j);
            double dfi[2], dfj[2];
            step_cut_bond(st, b, BOND_BROKEN, true, st->prev + 4 * q, st->prev + 4 * q + 2, dfi, dfj);
            /* u_{n+1} as if the force of step n had been evaluated without the bond. */
            st->uxp[i] += dt2 * dfi[0], st->uyp[i] += dt2 * dfi[1];
            st->uxp[j] += dt2 * dfj[0], st->uyp[j] += dt2 * dfj[1];
            /* The damping work of pass 1 ran to the uncorrected u_{n+1}: extend it. */
            if (st->zeta != 0.0) {
                const double *pi = st->prev + 4 * q, *pj = pi + 2;
                double wi = (lat->flag[i] & NODE_DRIVEN) ? 0.0 : 1.0, wj = (lat->flag[j] & NODE_DRIVEN) ? 0.0 : 1.0;
                st->W_damp += 0.5 * m * st->zeta * st->dt *
                              (wi * ((st->ux[i] - pi[0]) * dfi[0] + (st->uy[i] - pi[1]) * dfi[1]) +
                               wj * ((st->ux[j] - pj[0]) * dfj[0] + (st->uy[j] - pj[1]) * dfj[1]));
            }
        }
        if (nc > 0 && st->prestress)
            st->counts.inelastic_loads++;
        st->broken += (int64_t)nc;
        st->last_breaks = nc;
        *nbrk = nc;
    }
    if (st->nedge)
        step_edges_apply(st);
    if (st->impact) {
        /* The drive's work in the discrete balance: its force at u_n (bonds after this
         * step's breaks) over u_{n-1} -> u_{n+1}, halved (docs/energy.md). */
        double t1 = (double)(st->step + 1) * st->dt, w = 0.0;
        for (size_t q = 0; q < st->ndrive; q++) {
            size_t i = st->drive[q];
            double fx, fy;
            step_drive_force(st, i, &fx, &fy);
            st->uxp[i] = st->drive_x0[q] + st->udot * t1 * st->drive_rx[q];
            st->uyp[i] = st->drive_y0[q] + st->udot * t1 * st->drive_ry[q];
            w -= 0.5 * m * (fx * (st->uxp[i] - st->drive_fx[q]) + fy * (st->uyp[i] - st->drive_fy[q]));
        }
        st->W_drive += w;
        st->counts.drive++;
    }
    /* u_{n+1} now sits in the "previous" buffers: swap so that (ux, uxp) = (u_{n+1}, u_n). */
    double *tx = st->ux, *ty = st->uy;
    st->ux = st->uxp, st->uy = st->uyp;
    st->uxp = tx, st->uyp = ty;
    st->step++;
    if (energy)
        step_energy(st, out);
    return ERR_OK;
}


void step_velocity(const step_state *st, double *vx, double *vy)
{
    double idt = 1.0 / st->dt;
    size_t lo, hi;
    step_own_nodes(st, &lo, &hi);
#pragma omp parallel for schedule(static)
    for (size_t i = lo; i < hi; i++) {
        vx[i] = (st->ux[i] - st->uxp[i]) * idt;
        vy[i] = (st->uy[i] - st->uyp[i]) * idt;
    }
}

void step_momentum(const step_state *st, const uint8_t *select, double *px, double *py)
{
    double m = st->rho * st->lat->node_area, sx = 0, sy = 0;
    for (size_t i = 0; i < st->n; i++)
        if (!select || select[i]) {
            sx += (st->ux[i] - st->uxp[i]) / st->dt;
            sy += (st->uy[i] - st->uyp[i]) / st->dt;
        }
    *px = m * sx, *py = m * sy;
}

