/* step.c: damped Verlet with simultaneous strain-based bond breaking (docs/model.md §5-6). */
#include "step.h"

#include <math.h>
#include <hdf5.h>
#include <omp.h>
#include <stdlib.h>
#include <string.h>

#include "boundary.h"
#include "clones.h"
#include "derive.h"
#include "eigen.h"
#include "field.h"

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

/* Padded node array: valid indices -pad .. n + pad - 1, zero outside the plate, so that the
 * constant-offset loads of the hot loop never leave the allocation at row ends. */
static double *padded(size_t n, size_t pad)
{
    double *p = lattice_alloc(n + 2 * pad, sizeof(double));
    return p ? p + pad : NULL;
}

static void padded_free(double *p, size_t pad)
{
    if (p)
        free(p - pad);
}

/* A deterministic per-bond scatter of eps_b in [-1, 1] (splitmix64 of bond id and seed):
 * no storage, the same for any thread count and on restart. */
static double bond_scatter(uint64_t b, uint64_t seed)
{
    uint64_t z = b * 0x9E3779B97F4A7C15ull + seed * 0xBF58476D1CE4E5B9ull + 0x94D049BB133111EBull;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return (double)(z >> 11) * (2.0 / 9007199254740992.0) - 1.0;
}

static double bond_threshold(const step_state *st, size_t b)
{
    if (st->scatter == 0.0)
        return st->eps_b;
    return st->eps_b * (1.0 + st->scatter * bond_scatter(b, st->seed));
}

double step_tn(const step_state *st, int64_t n) { return 2.0 * (double)n * st->dt * st->cr / st->L; }

double step_load_scale(const step_state *st, int64_t n)
{
    if (st->ramp <= 0)
        return 1.0;
    double s = step_tn(st, n) / st->ramp;
    return s < 1.0 ? s : 1.0;
}

/* The edge nodes of the scene's boundary section, their grips and tractions (boundary.h),
 * from the state at t = 0: a grip holds the static displacement's held part plus the load
 * scale's growth times the prescribed displacement. */
static err_code edges_init(step_state *st, const scene_t *s, err_t *e)
{
    boundary_t bnd;
    err_code rc = boundary_create(&bnd, st->lat, s, e);
    if (rc)
        return rc;
    size_t ne = 0;
    for (size_t i = 0; i < st->n; i++)
        ne += bnd.side[i] >= 0 && (bnd.fix[i] || bnd.tfx[i] != 0 || bnd.tfy[i] != 0);
    st->ramp = s->boundary.ramp;
    st->nedge = ne;
    st->edge = malloc((ne + 1) * sizeof *st->edge);
    st->edge_side = malloc(ne + 1), st->edge_fix = malloc(ne + 1);
    double *buf = malloc((ne + 1) * 10 * sizeof(double));
    if (!st->edge || !st->edge_side || !st->edge_fix || !buf) {
        free(buf);
        boundary_free(&bnd);
        return err_set(e, ERR_NOMEM, "cannot allocate the %zu edge nodes", ne);
    }
    double *p[10];
    for (int k = 0; k < 10; k++)
        p[k] = buf + (size_t)k * ne;
    st->edge_bx = p[0], st->edge_by = p[1], st->edge_gx = p[2], st->edge_gy = p[3];
    st->edge_fdx = p[4], st->edge_fdy = p[5], st->edge_tx = p[6], st->edge_ty = p[7];
    st->edge_px = p[8], st->edge_py = p[9];
    double s0 = step_load_scale(st, 0);
    size_t q = 0;
    for (size_t i = 0; i < st->n; i++) {
        if (bnd.side[i] < 0 || !(bnd.fix[i] || bnd.tfx[i] != 0 || bnd.tfy[i] != 0))
            continue;
        st->edge[q] = i, st->edge_side[q] = bnd.side[i], st->edge_fix[q] = bnd.fix[i];
        st->edge_gx[q] = bnd.upx[i], st->edge_gy[q] = bnd.upy[i];
        st->edge_bx[q] = st->ux[i] - s0 * bnd.upx[i], st->edge_by[q] = st->uy[i] - s0 * bnd.upy[i];
        st->edge_fdx[q] = bnd.fdx[i], st->edge_fdy[q] = bnd.fdy[i];
        st->edge_tx[q] = bnd.tfx[i], st->edge_ty[q] = bnd.tfy[i];
        st->edge_px[q] = st->edge_py[q] = 0.0;
        q++;
    }
    boundary_free(&bnd);
    return ERR_OK;
}

/* The edge loads of step n -> n+1, after its breaks, on u_{n+1} (in the "previous" buffers):
 * a traction adds dt^2 s_n t; a grip moves the held components to their value at t_{n+1}.
 * The correction c is the Verlet step of the force g = m c / dt^2, booked as the other
 * external forces are (docs/energy.md): its work 1/2 g . (u_{n+1} - u_{n-1}), and the damping
 * work extended by 1/2 m zeta v_n . c. */
static void edges_apply(step_state *st)
{
    const lattice_t *lat = st->lat;
    const double m = st->rho * lat->node_area, dt = st->dt, dt2 = dt * dt;
    const double sn = step_load_scale(st, st->step), s1 = step_load_scale(st, st->step + 1);
    double w = 0.0, wd = 0.0, F[4][2] = {{0}};
    for (size_t q = 0; q < st->nedge; q++) {
        size_t i = st->edge[q];
        double cx, cy;
        if (st->edge_fix[q] == 0) {
            cx = dt2 * sn * st->edge_tx[q], cy = dt2 * sn * st->edge_ty[q];
        } else {
            cx = st->edge_bx[q] + s1 * st->edge_gx[q] - st->uxp[i];
            cy = st->edge_by[q] + s1 * st->edge_gy[q] - st->uyp[i];
            if (st->edge_fix[q] == 1) {
                double f = cx * st->edge_fdx[q] + cy * st->edge_fdy[q];
                cx -= f * st->edge_fdx[q], cy -= f * st->edge_fdy[q];
            }
        }
        st->uxp[i] += cx, st->uyp[i] += cy;
        double gx = m * cx / dt2, gy = m * cy / dt2;
        w += 0.5 * (gx * (st->uxp[i] - st->edge_px[q]) + gy * (st->uyp[i] - st->edge_py[q]));
        wd += (st->ux[i] - st->edge_px[q]) * cx + (st->uy[i] - st->edge_py[q]) * cy;
        double px, py;
        lattice_vec_to_plate(lat, gx, gy, &px, &py);
        F[st->edge_side[q]][0] += px, F[st->edge_side[q]][1] += py;
    }
    st->W_edges += w;
    if (st->zeta != 0.0)
        st->W_damp += 0.5 * m * st->zeta * wd / dt;
    memcpy(st->edge_F, F, sizeof F);
}

/* Node i's constant loads from the current bond states (§3a, §3c): the free-face part
 * -sum_{j intact} (T_i + T_j)/(3 a rho) r_ij, and, under crack_faces: study, the extra
 * -2 T_i/(3 a rho) r_ij of every broken bond.  Recomputed, never accumulated: a node that
 * loses all its bonds carries exactly no free-face load. */
static void node_loads(const step_state *st, size_t i, double *fx, double *fy, double *ex, double *ey)
{
    const lattice_t *lat = st->lat;
    const long *off = lat->row_off[lat->row_of[i]];
    double s = 1.0 / (3.0 * lat->a * st->rho);
    double x = 0, y = 0, qx = 0, qy = 0;
    for (int d = 0; d < 6; d++) {
        if (lat->mask[i] >> d & 1) {
            double p = (st->T[i] + st->T[(size_t)((long)i + off[d])]) * s;
            x -= p * lattice_dir_x[d];
            y -= p * lattice_dir_y[d];
        } else if (st->fex) {
            long b = lattice_bond_id(lat, i, d);
            if (b >= 0 && lat->bond[b] == BOND_BROKEN) {
                qx -= 2.0 * st->T[i] * s * lattice_dir_x[d];
                qy -= 2.0 * st->T[i] * s * lattice_dir_y[d];
            }
        }
    }
    *fx = x, *fy = y, *ex = qx, *ey = qy;
}

/* Cuts bond b (i -> j along direction k) between u_{n-1} (pi, pj) and u_n, updates the
 * loads of both ends, and, when book is true, books what the cut takes out of the discrete
 * energy H_{n-1/2} (docs/energy.md): the bond's share 1/2 m du_{n-1} . K du_n of the cross
 * potential, and the change of the free-face load potential -m f . (u_{n-1} + u_n)/2; the
 * crack-face loads' change goes to the offset of their work.  dfi/dfj get the change of each
 * end's force per unit mass (spring force removed plus load change), for the Verlet
 * correction. */
static void cut_bond(step_state *st, size_t b, uint8_t state, bool book, const double pi[2],
                     const double pj[2], double dfi[2], double dfj[2])
{
    lattice_t *lat = st->lat;
    size_t i, j;
    lattice_bond_nodes(lat, b, &i, &j);
    int k = (int)(b % 3);
    double rx = lattice_dir_x[k], ry = lattice_dir_y[k];
    double dx = st->ux[j] - st->ux[i], dy = st->uy[j] - st->uy[i];
    double dn = (st->kn - st->kt) * (dx * rx + dy * ry);
    double Fx = dn * rx + st->kt * dx, Fy = dn * ry + st->kt * dy; /* on i; -F on j */
    double m = st->rho * lat->node_area;
    double wi = (lat->flag[i] & NODE_DRIVEN) ? 0.0 : 1.0, wj = (lat->flag[j] & NODE_DRIVEN) ? 0.0 : 1.0;
    double jump = 0.5 * m * (Fx * (pj[0] - pi[0]) + Fy * (pj[1] - pi[1]));
    lattice_cut_bond(lat, b, state);
    dfi[0] = -Fx, dfi[1] = -Fy, dfj[0] = Fx, dfj[1] = Fy;
    if (st->prestress) {
        size_t ends[2] = {i, j};
        double w[2] = {wi, wj};
        const double *pe[2] = {pi, pj};
        for (int q = 0; q < 2; q++) {
            size_t n = ends[q];
            double fx, fy, ex, ey;
            node_loads(st, n, &fx, &fy, &ex, &ey);
            double ox = st->fcx[n], oy = st->fcy[n];
            double oex = st->fex ? st->fex[n] : 0.0, oey = st->fex ? st->fey[n] : 0.0;
            double nx = fx + ex, ny = fy + ey; /* the total load the integrator applies */
            double *df = q == 0 ? dfi : dfj;
            double mx = 0.5 * (st->ux[n] + pe[q][0]), my = 0.5 * (st->uy[n] + pe[q][1]);
            df[0] += nx - ox, df[1] += ny - oy;
            jump += m * w[q] * ((fx - (ox - oex)) * mx + (fy - (oy - oey)) * my);
            if (st->fex) {
                if (book)
                    st->W_faces_offset += m * w[q] * ((ex - oex) * mx + (ey - oey) * my);
                st->fex[n] = ex, st->fey[n] = ey;
            }
            st->fcx[n] = nx, st->fcy[n] = ny;
        }
    }
    if (book)
        st->E_broken += jump;
}

err_code step_init(step_state *st, lattice_t *lat, const scene_t *s, const material_props *mp,
                   const double *T, const double *e, const double *u0x, const double *u0y,
                   err_t *err)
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
    size_t n = lat->n, pad = st->pad;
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

    st->ux = padded(n, pad), st->uy = padded(n, pad);
    st->uxp = padded(n, pad), st->uyp = padded(n, pad);
    st->lam = lattice_alloc(n + 2 * pad, sizeof(float));
    st->row_acc = lattice_alloc((size_t)lat->nrows * 6, sizeof(double));
    st->row_lmax = lattice_alloc((size_t)lat->nrows, sizeof(float));
    st->wd_len = (maxrow + 7) / 8 * 8;
    st->wd = lattice_alloc((size_t)st->max_threads * 6 * st->wd_len, sizeof(double));
    st->cand_cap = 1024 * (size_t)st->max_threads;
    st->cand = malloc(st->cand_cap * sizeof *st->cand);
    st->cand_strain = malloc(st->cand_cap * sizeof *st->cand_strain);
    if (st->prestress) {
        st->fcx = lattice_alloc(n, sizeof(double)), st->fcy = lattice_alloc(n, sizeof(double));
        st->T = lattice_alloc(n, sizeof(double)), st->e = lattice_alloc(n, sizeof(double));
        if (st->faces == FACES_STUDY)
            st->fex = lattice_alloc(n, sizeof(double)), st->fey = lattice_alloc(n, sizeof(double));
    }
    if (!st->ux || !st->uy || !st->uxp || !st->uyp || !st->lam || !st->row_acc || !st->row_lmax || !st->wd || !st->cand ||
        !st->cand_strain || (st->prestress && (!st->fcx || !st->fcy || !st->T || !st->e)) ||
        (st->prestress && st->faces == FACES_STUDY && (!st->fex || !st->fey))) {
        step_free(st);
        return err_set(err, ERR_NOMEM, "cannot allocate the dynamic state of %zu nodes", n);
    }
    if (u0x) {
        memcpy(st->ux, u0x, n * sizeof(double));
        memcpy(st->uy, u0y, n * sizeof(double));
    }
    if (st->prestress) {
        memcpy(st->T, T, n * sizeof(double));
        memcpy(st->e, e, n * sizeof(double));
    }

    /* Excise the hole: nodes with r < D/2 go with their bonds (removed, not broken: the hole
     * edge is a free surface in both crack-face readings, and it is driven anyway). */
    if (st->impact) {
        double R = 0.5 * s->impact.hole_diameter;
        uint8_t *edge = calloc(n, 1);
        if (!edge) {
            step_free(st);
            return err_set(err, ERR_NOMEM, "cannot allocate the hole");
        }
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
            step_free(st);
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
                st->drive_x0[q] = st->ux[i], st->drive_y0[q] = st->uy[i];
                st->drive_rx[q] = lat->x[i] / r, st->drive_ry[q] = lat->y[i] / r;
                st->drive_fx[q] = st->drive_fy[q] = 0.0;
                lat->flag[i] |= NODE_DRIVEN;
                q++;
            }
        free(edge);
    }
    if (st->prestress) {
        /* Loads of the plate as excised; removed nodes carry none. */
        eigen_bond_loads(lat, st->rho, st->T, st->fcx, st->fcy);
        for (size_t i = 0; i < n; i++)
            if (lat->flag[i] & NODE_REMOVED)
                st->fcx[i] = st->fcy[i] = 0.0;
    }
    if (s->boundary.on) {
        err_code rc = edges_init(st, s, err);
        if (rc) {
            step_free(st);
            return rc;
        }
    }
    /* At rest: u_{-1} = u_0. */
    memcpy(st->uxp, st->ux, n * sizeof(double));
    memcpy(st->uyp, st->uy, n * sizeof(double));
    /* The budget's reference: the discrete energy of the plate as struck, at rest. */
    series_rec r0;
    step_energy(st, &r0);
    st->H0 = r0.V + r0.K;
    st->counts.energy = 0;
    return ERR_OK;
}

void step_free(step_state *st)
{
    padded_free(st->ux, st->pad), padded_free(st->uy, st->pad);
    padded_free(st->uxp, st->pad), padded_free(st->uyp, st->pad);
    free(st->lam);
    free(st->row_acc);
    free(st->row_lmax);
    free(st->wd);
    free(st->prev);
    free(st->cand);
    free(st->cand_strain);
    free(st->fcx), free(st->fcy), free(st->fex), free(st->fey);
    free(st->T), free(st->e);
    free(st->drive);
    free(st->drive_x0);
    free(st->edge), free(st->edge_side), free(st->edge_fix), free(st->edge_bx);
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

/* Pass 1 over the nodes [i0, i1) of row k whose six bonds are all intact (mask 63), the
 * bulk of the plate.  Opposite directions d and d + 3 have r_{d+3} = -r_d and the same
 * stiffness K_d = kd r_d r_d + kt I, so with a_d = u_{i+o_d} - u_i, b_d = u_{i+o_{d+3}} - u_i:
 *   force  sum_d K_d (a_d + b_d)                   (three directions instead of six),
 *   H = sum_d (a_d - b_d) r_d,  S = sum r r = 3 I  (no mask, no S, no division),
 * and eps = sym H / (3 a), whose largest principal value is
 *   ((P + Q) + sqrt((P - Q)^2 + R^2)) / (6 a),  P = H_xx, Q = H_yy, R = H_xy + H_yx.
 * The same quantities as row_generic up to round-off; the break search re-checks candidates
 * exactly (find_breaks), so the measure only has to be a bound within its slack. */
static inline __attribute__((always_inline)) void
row_full(step_state *restrict st, size_t i0, size_t i1, const long *off, const bool frac,
         const bool pre, const bool elastic, const bool damp, double *restrict wd)
{
    const long o0 = off[0], o1 = off[1], o2 = off[2], o3 = off[3], o4 = off[4], o5 = off[5];
    const double *restrict ux = st->ux, *restrict uy = st->uy;
    double *restrict px = st->uxp, *restrict py = st->uyp;
    const double *restrict fcx = st->fcx, *restrict fcy = st->fcy;
    const double *restrict ee = st->e;
    float *restrict lam = st->lam;
    const double kd = st->kn - st->kt, kt = st->kt, dt = st->dt, dt2 = dt * dt, idt = 1.0 / dt;
    const double zeta = st->zeta, i6a = 1.0 / (6.0 * st->lat->a);
    const double c0 = kd + kt, c1 = 0.25 * kd + kt, c2 = 0.75 * kd + kt, c3 = LATTICE_SIN60 * 0.5 * kd;
#pragma omp simd
    for (size_t i = i0; i < i1; i++) {
        const double uxi = ux[i], uyi = uy[i];
        const double a0x = ux[i + o0] - uxi, a0y = uy[i + o0] - uyi;
        const double a1x = ux[i + o1] - uxi, a1y = uy[i + o1] - uyi;
        const double a2x = ux[i + o2] - uxi, a2y = uy[i + o2] - uyi;
        const double b0x = ux[i + o3] - uxi, b0y = uy[i + o3] - uyi;
        const double b1x = ux[i + o4] - uxi, b1y = uy[i + o4] - uyi;
        const double b2x = ux[i + o5] - uxi, b2y = uy[i + o5] - uyi;
        const double s0x = a0x + b0x, s0y = a0y + b0y;
        const double s1x = a1x + b1x, s1y = a1y + b1y;
        const double s2x = a2x + b2x, s2y = a2y + b2y;
        const double fx = c0 * s0x + c1 * (s1x + s2x) + c3 * (s1y - s2y);
        const double fy = kt * s0y + c2 * (s1y + s2y) + c3 * (s1x - s2x);
        if (frac) {
            const double d0x = a0x - b0x, d0y = a0y - b0y;
            const double d1x = a1x - b1x, d1y = a1y - b1y;
            const double d2x = a2x - b2x, d2y = a2y - b2y;
            const double P = d0x + 0.5 * (d1x - d2x), Q = LATTICE_SIN60 * (d1y + d2y);
            const double R = LATTICE_SIN60 * (d1x + d2x) + (d0y + 0.5 * (d1y - d2y));
            double l = ((P + Q) + hypot_up(P - Q, R)) * i6a;
            if (elastic)
                l -= ee[i];
            const float lf = (float)l;
            lam[i] = lf;
        }
        /* Full nodes are never driven (the drive holds the hole edge, whose bonds into the
         * hole are removed), so every one counts in the damping work. */
        verlet_node(fx, fy, uxi, uyi, pre ? fcx[i] : 0.0, pre ? fcy[i] : 0.0, &px[i], &py[i],
                    dt2, idt, zeta, pre, damp, 1.0, &wd[i - i0]);
    }
}

/* Pass 1 over the nodes [i0, i1) of row k with any mask: the flags are compile-time
 * constants at every call site, so each combination of effects becomes its own loop with
 * nothing of the others in it.  Neighbour loads are unconditional (the arrays are padded)
 * and masked by selects, so the loop has no control flow and vectorises; a select gives the
 * same bits as the branch it replaces. */
static inline __attribute__((always_inline)) void
row_generic(step_state *restrict st, size_t i0, size_t i1, const long *off, const bool frac,
            const bool pre, const bool elastic, const bool damp, double *restrict wd)
{
    const lattice_t *lat = st->lat;
    const long o0 = off[0], o1 = off[1], o2 = off[2], o3 = off[3], o4 = off[4], o5 = off[5];
    const double *restrict ux = st->ux, *restrict uy = st->uy;
    double *restrict px = st->uxp, *restrict py = st->uyp;
    const uint8_t *restrict mask = lat->mask;
    const double *restrict fcx = st->fcx, *restrict fcy = st->fcy;
    const double *restrict ee = st->e;
    const uint8_t *restrict flag = lat->flag;
    float *restrict lam = st->lam;
    const double kd = st->kn - st->kt, kt = st->kt, dt = st->dt, dt2 = dt * dt, idt = 1.0 / dt;
    const double zeta = st->zeta, ia = 1.0 / lat->a;
#pragma omp simd
    for (size_t i = i0; i < i1; i++) {
        const unsigned m = mask[i];
        const double uxi = ux[i], uyi = uy[i];
        double fx = 0, fy = 0, hxx = 0, hxy = 0, hyx = 0, hyy = 0, sxx = 0, syy = 0, sxy = 0;
#define BOND(d, o, rx, ry)                                                                 \
    {                                                                                      \
        const bool b = (m >> d) & 1u;                                                      \
        const double ujx = ux[i + o] - uxi, ujy = uy[i + o] - uyi;                         \
        const double dx = b ? ujx : 0.0, dy = b ? ujy : 0.0;                               \
        const double dn = kd * (dx * (rx) + dy * (ry));                                    \
        fx += dn * (rx) + kt * dx;                                                         \
        fy += dn * (ry) + kt * dy;                                                         \
        if (frac) {                                                                        \
            hxx += dx * (rx), hxy += dx * (ry), hyx += dy * (rx), hyy += dy * (ry);        \
            const double w = b ? 1.0 : 0.0;                                                \
            sxx += w * ((rx) * (rx)), syy += w * ((ry) * (ry)), sxy += w * ((rx) * (ry));  \
        }                                                                                  \
    }
        BOND(0, o0, 1.0, 0.0)
        BOND(1, o1, 0.5, LATTICE_SIN60)
        BOND(2, o2, -0.5, LATTICE_SIN60)
        BOND(3, o3, -1.0, 0.0)
        BOND(4, o4, -0.5, -LATTICE_SIN60)
        BOND(5, o5, 0.5, -LATTICE_SIN60)
#undef BOND
        if (frac) {
            /* G = H (a S)^-1, S = sum r r over intact bonds; eps = sym G (docs/model.md §5). */
            const double det = sxx * syy - sxy * sxy;
            const bool spans = det > 1e-9;
            const double id = spans ? ia / det : 0.0;
            const double gxx = (hxx * syy - hxy * sxy) * id, gxy = (hxy * sxx - hxx * sxy) * id;
            const double gyx = (hyx * syy - hyy * sxy) * id, gyy = (hyy * sxx - hyx * sxy) * id;
            double exx = gxx, eyy = gyy;
            const double exy = 0.5 * (gxy + gyx);
            if (elastic)
                exx -= ee[i], eyy -= ee[i];
            const double c = 0.5 * (exx + eyy), dd = 0.5 * (exx - eyy);
            const double l = c + hypot_up(dd, exy);
            const float lf = spans ? (float)l : INFINITY;
            lam[i] = lf;
        }
        verlet_node(fx, fy, uxi, uyi, pre ? fcx[i] : 0.0, pre ? fcy[i] : 0.0, &px[i], &py[i],
                    dt2, idt, zeta, pre, damp, (flag[i] & NODE_DRIVEN) ? 0.0 : 1.0, &wd[i - i0]);
    }
}

/* Length of the run of nodes from i (< end) whose mask is (full) or is not (!full) 63.
 * Full runs span most of a row: they are scanned eight masks at a time. */
static inline size_t mask_run(const uint8_t *mask, size_t i, size_t end, bool full)
{
    size_t j = i;
    if (full)
        for (uint64_t w; j + 8 <= end; j += 8) {
            memcpy(&w, mask + j, 8);
            if (w != 0x3F3F3F3F3F3F3F3Full)
                break;
        }
    while (j < end && (mask[j] == 63) == full)
        j++;
    return j - i;
}

/* Thread t's row scratch: six arrays of wd_len doubles. */
static inline double *thread_wd(const step_state *st, int t) { return st->wd + (size_t)t * 6 * st->wd_len; }

/* Sum of w[0 .. n) in a fixed order: eight interleaved partial sums, then those in order.
 * The order does not depend on the vector width, so every clone gives the same bits. */
static inline double sum8(const double *restrict w, size_t n)
{
    double p[8] = {0, 0, 0, 0, 0, 0, 0, 0};
    size_t i = 0;
    for (; i + 8 <= n; i += 8)
        for (int l = 0; l < 8; l++)
            p[l] += w[i + (size_t)l];
    for (int l = 0; i < n; i++, l++)
        p[l] += w[i];
    return ((p[0] + p[1]) + (p[2] + p[3])) + ((p[4] + p[5]) + (p[6] + p[7]));
}

void step_set_threads(step_state *st, int n)
{
    st->nthreads = n < 1 ? 1 : n > st->max_threads ? st->max_threads : n;
}

size_t step_state_bytes(const step_state *st)
{
    const lattice_t *lat = st->lat;
    size_t n = st->n, np = n + 2 * st->pad, b = 0;
    b += 4 * np * sizeof(double);                                  /* u_n, u_{n-1} */
    b += np * sizeof(float);                                       /* breaking measure */
    if (st->fcx)
        b += 4 * n * sizeof(double);                               /* fc, T, e */
    if (st->fex)
        b += 2 * n * sizeof(double);                               /* crack-face part */
    b += (size_t)lat->nrows * (6 * sizeof(double) + sizeof(float)); /* row sums */
    b += (size_t)st->max_threads * 6 * st->wd_len * sizeof(double); /* row scratch */
    b += st->cand_cap * (sizeof(size_t) + sizeof(double)) + st->prev_cap * 4 * sizeof(double);
    b += st->ndrive * (sizeof(size_t) + 6 * sizeof(double));       /* drive */
    b += st->nedge * (sizeof(size_t) + 2 + 10 * sizeof(double));   /* edge loads */
    b += n * (2 * sizeof(double) + sizeof(int) + 3 + 1 + 1);       /* lattice: x, y, row, bonds, mask, flag */
    b += (size_t)lat->nrows * (2 * sizeof(int) + sizeof(size_t) + 6 * sizeof(long));
    return b;
}

/* One row of pass 1: runs of full nodes through row_full, the rest through row_generic.
 * The per-node damping work goes to the row scratch wd and is summed once per row. */
static inline __attribute__((always_inline)) void
row_pass(step_state *restrict st, int k, double *restrict wd, const bool frac, const bool pre,
         const bool elastic, const bool damp)
{
    const lattice_t *lat = st->lat;
    const long *off = lat->row_off[k];
    const size_t i0 = lat->row_start[k], i1 = lat->row_start[k + 1];
    for (size_t i = i0; i < i1;) {
        size_t nf = mask_run(lat->mask, i, i1, true);
        if (nf) {
            row_full(st, i, i + nf, off, frac, pre, elastic, damp, wd + (i - i0));
            i += nf;
        }
        if (i >= i1)
            break;
        size_t ng = mask_run(lat->mask, i, i1, false);
        row_generic(st, i, i + ng, off, frac, pre, elastic, damp, wd + (i - i0));
        i += ng;
    }
    st->row_acc[2 * (size_t)k] = damp ? sum8(wd, i1 - i0) : 0.0;
    if (frac) {
        /* The row's largest measure, from L1: lets the break search skip quiet rows. */
        const float *restrict lam = st->lam;
        float lmax = -INFINITY;
#pragma omp simd reduction(max : lmax)
        for (size_t i = i0; i < i1; i++)
            lmax = lam[i] > lmax ? lam[i] : lmax;
        st->row_lmax[k] = lmax;
    }
}

/* Each variant is its own function, cloned (clones.h).  Per-node arithmetic only, so every
 * clone gives the same bits for the state; only the damping sum's lane order differs. */

#define VARIANT(name, frac, pre, el, dm)                                                   \
    CLONES __attribute__((noinline)) static void name(step_state *st, int k0, int k1,  \
                                                           double *wd)                     \
    {                                                                                      \
        for (int k = k0; k < k1; k++)                                                      \
            row_pass(st, k, wd, frac, pre, el, dm);                                        \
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
    const int nrows = st->lat->nrows;
    const bool fr = st->fracture, pr = st->prestress, el = st->elastic, dm = st->zeta != 0.0;
    unsigned key = (unsigned)fr | (unsigned)pr << 1 | (unsigned)el << 2 | (unsigned)dm << 4;
    void (*fn)(step_state *, int, int, double *);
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
    /* Static row blocks, one per thread: each thread streams one contiguous stretch. */
#pragma omp parallel num_threads(st->nthreads)
    {
        int t = omp_get_thread_num(), T = omp_get_num_threads();
        fn(st, (int)((long)nrows * t / T), (int)((long)nrows * (t + 1) / T), thread_wd(st, t));
    }
}

/* Pass 2: every intact bond whose strain reaches its threshold.  The per-node maximum
 * principal values bound the bond's: lambda_max((A + B)/2) <= (lambda_max A + lambda_max B)/2,
 * so only bonds passing that bound are evaluated exactly, and a row whose largest value
 * cannot reach it with its neighbours' is not visited at all.  Rows are split among threads in
 * order and the lists joined in thread order, so the result is in bond order for any thread
 * count. */
static bool row_quiet(const step_state *st, int k, double thr)
{
    double a = st->row_lmax[k], b = k + 1 < st->lat->nrows ? st->row_lmax[k + 1] : a;
    return a + (a > b ? a : b) < thr;
}

/* Candidates of row k into cb/cs (thread slice of capacity cap); returns the new count c. */
static size_t row_breaks(const step_state *st, int k, double thr, uint8_t *restrict hot, size_t *cb,
                         double *cs, size_t c, size_t cap)
{
    const lattice_t *lat = st->lat;
    const long *off = lat->row_off[k];
    const long o0 = off[0], o1 = off[1], o2 = off[2];
    const size_t i0 = lat->row_start[k], i1 = lat->row_start[k + 1];
    const float *restrict lam = st->lam;
    /* A node is hot when some forward bond could pass the pair bound: the largest forward
     * neighbour's measure (lam is allocated past n, zero there) decides, masks ignored. */
#pragma omp simd
    for (size_t i = i0; i < i1; i++) {
        float a = lam[i + o0], b = lam[i + o1], d = lam[i + o2];
        float m = a > b ? a : b;
        m = m > d ? m : d;
        hot[i - i0] = (double)lam[i] + (double)m >= thr;
    }
    for (size_t i = i0; i < i1; i++) {
        if (i + 8 <= i1) {
            uint64_t w;
            memcpy(&w, hot + (i - i0), 8);
            if (!w) {
                i += 7;
                continue;
            }
        }
        if (!hot[i - i0])
            continue;
        unsigned m = lat->mask[i];
        for (int d = 0; d < 3; d++) {
            if (!(m >> d & 1))
                continue;
            size_t j = (size_t)((long)i + off[d]);
            if ((double)lam[i] + (double)lam[j] < thr)
                continue;
            size_t b = 3 * i + (size_t)d;
            double s = field_bond_strain(lat, st->ux, st->uy, st->elastic ? st->e : NULL, b);
            if (s >= bond_threshold(st, b)) {
                if (c < cap)
                    cb[c] = b, cs[c] = s;
                c++;
            }
        }
    }
    return c;
}

static err_code find_breaks(step_state *st, size_t *ncand, err_t *e)
{
    const int nrows = st->lat->nrows;
    double thr = 2.0 * st->eps_b_min * (1.0 - 1e-6);
    size_t counts[256] = {0};
    int nt = st->nthreads > 256 ? 256 : st->nthreads;
    size_t cap = st->cand_cap / (size_t)nt;
    /* One pass: thread t fills its own slice t * cap of the lists, which are then joined in
     * thread order, that is in bond order for any thread count. */
#pragma omp parallel num_threads(nt)
    {
        int t = omp_get_thread_num(), T = omp_get_num_threads();
        int k0 = (int)((long)nrows * t / T), k1 = (int)((long)nrows * (t + 1) / T);
        uint8_t *hot = (uint8_t *)(thread_wd(st, t));
        size_t *cb = st->cand + (size_t)t * cap;
        double *cs = st->cand_strain + (size_t)t * cap;
        size_t c = 0;
        for (int k = k0; k < k1; k++)
            if (!row_quiet(st, k, thr))
                c = row_breaks(st, k, thr, hot, cb, cs, c, cap);
        counts[t] = c;
    }
    size_t need = 0, total = 0;
    for (int q = 0; q < nt; q++) {
        need = counts[q] > need ? counts[q] : need;
        total += counts[q];
    }
    if (need > cap) {
        /* Grow (rare: a step that breaks more bonds than ever before) and search again. */
        size_t nc = st->cand_cap;
        while (nc / (size_t)nt < need)
            nc *= 2;
        size_t *c2 = realloc(st->cand, nc * sizeof *c2);
        if (!c2)
            return err_set(e, ERR_NOMEM, "cannot grow the break list to %zu", nc);
        st->cand = c2;
        double *s2 = realloc(st->cand_strain, nc * sizeof *s2);
        if (!s2)
            return err_set(e, ERR_NOMEM, "cannot grow the break list to %zu", nc);
        st->cand_strain = s2;
        st->cand_cap = nc;
        return find_breaks(st, ncand, e);
    }
    size_t w = counts[0];
    for (int q = 1; q < nt; q++) {
        memmove(st->cand + w, st->cand + (size_t)q * cap, counts[q] * sizeof *st->cand);
        memmove(st->cand_strain + w, st->cand_strain + (size_t)q * cap, counts[q] * sizeof *st->cand_strain);
        w += counts[q];
    }
    *ncand = total;
    return ERR_OK;
}

/* Bond force per unit mass on driven node i at u_n with the current bonds. */
static void drive_force(const step_state *st, size_t i, double *fx, double *fy)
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
static void node_prev(const step_state *st, size_t i, double p[2])
{
    double fx, fy;
    drive_force(st, i, &fx, &fy);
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
    /* u_{n-1} of the driven nodes, which pass 1 overwrites: the drive's work needs it. */
    for (size_t q = 0; q < st->ndrive; q++) {
        size_t i = st->drive[q];
        st->drive_fx[q] = st->uxp[i], st->drive_fy[q] = st->uyp[i];
    }
    for (size_t q = 0; q < st->nedge; q++) {
        size_t i = st->edge[q];
        st->edge_px[q] = st->uxp[i], st->edge_py[q] = st->uyp[i];
    }
    pass_one(st);
    st->counts.bond_forces++;
    if (st->fracture)
        st->counts.strain++;
    double d_damp = 0;
    for (int k = 0; k < nrows; k++)
        d_damp += st->row_acc[2 * (size_t)k];
    st->W_damp += m * d_damp;

    if (st->fracture) {
        st->counts.break_check++;
        size_t nc = 0;
        err_code rc = find_breaks(st, &nc, e);
        if (rc)
            return rc;
        if (nc > 0) {
            if (nc > st->prev_cap) {
                double *p2 = realloc(st->prev, 4 * nc * sizeof *p2);
                if (!p2)
                    return err_set(e, ERR_NOMEM, "cannot keep the ends of %zu breaking bonds", nc);
                st->prev = p2, st->prev_cap = nc;
            }
            /* Every end's u_{n-1} first, while bonds and loads are those pass 1 used. */
            for (size_t q = 0; q < nc; q++) {
                size_t i, j;
                lattice_bond_nodes(lat, st->cand[q], &i, &j);
                node_prev(st, i, st->prev + 4 * q);
                node_prev(st, j, st->prev + 4 * q + 2);
            }
        }
        double dt2 = st->dt * st->dt;
        for (size_t q = 0; q < nc; q++) {
            size_t b = st->cand[q], i, j;
            lattice_bond_nodes(lat, b, &i, &j);
            double dfi[2], dfj[2];
            cut_bond(st, b, BOND_BROKEN, true, st->prev + 4 * q, st->prev + 4 * q + 2, dfi, dfj);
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
        edges_apply(st);
    if (st->impact) {
        /* The drive's work in the discrete balance: its force at u_n (bonds after this
         * step's breaks) over u_{n-1} -> u_{n+1}, halved (docs/energy.md). */
        double t1 = (double)(st->step + 1) * st->dt, w = 0.0;
        for (size_t q = 0; q < st->ndrive; q++) {
            size_t i = st->drive[q];
            double fx, fy;
            drive_force(st, i, &fx, &fy);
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

/* The energy terms per node, written to the row scratch w (six arrays of stride ws, index
 * i - i0): spring energy 2 U_spring and cross term sum F(u_N) . du_{N-1} over the forward
 * bonds (per unit mass), kinetic |v|^2, load potential -f . (u_{N-1} + u_N)/2, crack-face
 * term e . (u_{N-1} + u_N)/2, stored-energy density of docs/model.md §7 at u_N (J/m^3). */
enum { E_SPRING, E_CROSS, E_LOADS, E_KIN, E_FACES, E_STORED, E_TERMS };

/* Full nodes [i0, i1) (mask 63: never driven or removed): forward bonds and the pair-form
 * strain of row_full. */
static inline __attribute__((always_inline)) void
energy_full(const step_state *restrict st, size_t i0, size_t i1, const long *off, double *restrict w,
            size_t ws, const bool pre, const bool study)
{
    const long o0 = off[0], o1 = off[1], o2 = off[2], o3 = off[3], o4 = off[4], o5 = off[5];
    const double *restrict ux = st->ux, *restrict uy = st->uy, *restrict px = st->uxp, *restrict py = st->uyp;
    const double *restrict fcx = st->fcx, *restrict fcy = st->fcy, *restrict fex = st->fex,
                 *restrict fey = st->fey, *restrict ee = st->e;
    const double kd = st->kn - st->kt, kt = st->kt, idt = 1.0 / st->dt, i3a = 1.0 / (3.0 * st->lat->a);
    const double lm = st->mp.lambda, mu = st->mp.mu;
#pragma omp simd
    for (size_t i = i0; i < i1; i++) {
        const double uxi = ux[i], uyi = uy[i], pxi = px[i], pyi = py[i];
        const double a0x = ux[i + o0] - uxi, a0y = uy[i + o0] - uyi;
        const double a1x = ux[i + o1] - uxi, a1y = uy[i + o1] - uyi;
        const double a2x = ux[i + o2] - uxi, a2y = uy[i + o2] - uyi;
        const double q0x = px[i + o0] - pxi, q0y = py[i + o0] - pyi;
        const double q1x = px[i + o1] - pxi, q1y = py[i + o1] - pyi;
        const double q2x = px[i + o2] - pxi, q2y = py[i + o2] - pyi;
        const double n0 = a0x, n1 = 0.5 * a1x + LATTICE_SIN60 * a1y, n2 = -0.5 * a2x + LATTICE_SIN60 * a2y;
        const double m0 = q0x, m1 = 0.5 * q1x + LATTICE_SIN60 * q1y, m2 = -0.5 * q2x + LATTICE_SIN60 * q2y;
        const size_t r = i - i0;
        w[E_SPRING * ws + r] = kd * (n0 * n0 + n1 * n1 + n2 * n2) +
                               kt * ((a0x * a0x + a0y * a0y) + (a1x * a1x + a1y * a1y) + (a2x * a2x + a2y * a2y));
        w[E_CROSS * ws + r] = kd * (n0 * m0 + n1 * m1 + n2 * m2) +
                              kt * ((a0x * q0x + a0y * q0y) + (a1x * q1x + a1y * q1y) + (a2x * q2x + a2y * q2y));
        const double vx = (uxi - pxi) * idt, vy = (uyi - pyi) * idt;
        w[E_KIN * ws + r] = vx * vx + vy * vy;
        double ld = 0.0, wf = 0.0, ei = 0.0;
        if (pre) {
            const double mx = 0.5 * (uxi + pxi), my = 0.5 * (uyi + pyi);
            double fx = fcx[i], fy = fcy[i];
            if (study) {
                fx -= fex[i], fy -= fey[i];
                wf = fex[i] * mx + fey[i] * my;
            }
            ld = -(fx * mx + fy * my);
            ei = ee[i];
        }
        w[E_LOADS * ws + r] = ld;
        w[E_FACES * ws + r] = wf;
        const double d0x = a0x - (ux[i + o3] - uxi), d0y = a0y - (uy[i + o3] - uyi);
        const double d1x = a1x - (ux[i + o4] - uxi), d1y = a1y - (uy[i + o4] - uyi);
        const double d2x = a2x - (ux[i + o5] - uxi), d2y = a2y - (uy[i + o5] - uyi);
        const double exx = (d0x + 0.5 * (d1x - d2x)) * i3a, eyy = LATTICE_SIN60 * (d1y + d2y) * i3a;
        const double exy = 0.5 * i3a * (LATTICE_SIN60 * (d1x + d2x) + (d0y + 0.5 * (d1y - d2y)));
        const double axx = exx - ei, ayy = eyy - ei, tr = axx + ayy;
        w[E_STORED * ws + r] = 0.5 * (lm * tr * tr + 2.0 * mu * (axx * axx + ayy * ayy + 2.0 * exy * exy));
    }
}

/* Any node, one at a time: the bonds its mask has, the least-squares strain of field.c. */
static void energy_node(const step_state *st, size_t i, const long *off, double *w, size_t ws, size_t r)
{
    const lattice_t *lat = st->lat;
    const double *ux = st->ux, *uy = st->uy, *px = st->uxp, *py = st->uyp;
    const double idt = 1.0 / st->dt, kd = st->kn - st->kt, kt = st->kt;
    double sp = 0, cr = 0, ld = 0, kin = 0, wf = 0, u = 0;
    unsigned mk = lat->mask[i];
    for (int d = 0; d < 3; d++) {
        if (!(mk >> d & 1))
            continue;
        size_t j = (size_t)((long)i + off[d]);
        double rx = lattice_dir_x[d], ry = lattice_dir_y[d];
        double dx = ux[j] - ux[i], dy = uy[j] - uy[i];
        double qx = px[j] - px[i], qy = py[j] - py[i];
        double dn = kd * (dx * rx + dy * ry);
        double Fx = dn * rx + kt * dx, Fy = dn * ry + kt * dy;
        sp += Fx * dx + Fy * dy;
        cr += Fx * qx + Fy * qy;
    }
    if (!(lat->flag[i] & (NODE_DRIVEN | NODE_REMOVED))) {
        double vx = (ux[i] - px[i]) * idt, vy = (uy[i] - py[i]) * idt;
        kin = vx * vx + vy * vy;
        if (st->fcx) {
            double mx = 0.5 * (ux[i] + px[i]), my = 0.5 * (uy[i] + py[i]);
            double fx = st->fcx[i], fy = st->fcy[i];
            if (st->fex) {
                fx -= st->fex[i], fy -= st->fey[i];
                wf = st->fex[i] * mx + st->fey[i] * my;
            }
            ld = -(fx * mx + fy * my);
        }
    }
    double exx, eyy, exy;
    if (field_node_strain(lat, ux, uy, i, &exx, &eyy, &exy)) {
        double ei = st->e ? st->e[i] : 0.0;
        double axx = exx - ei, ayy = eyy - ei, tr = axx + ayy;
        u = 0.5 * (st->mp.lambda * tr * tr + 2.0 * st->mp.mu * (axx * axx + ayy * ayy + 2.0 * exy * exy));
    }
    w[E_SPRING * ws + r] = sp, w[E_CROSS * ws + r] = cr, w[E_LOADS * ws + r] = ld;
    w[E_KIN * ws + r] = kin, w[E_FACES * ws + r] = wf, w[E_STORED * ws + r] = u;
}

static inline __attribute__((always_inline)) void
energy_row(step_state *restrict st, int k, double *restrict w, const bool pre, const bool study)
{
    const lattice_t *lat = st->lat;
    const long *off = lat->row_off[k];
    const size_t i0 = lat->row_start[k], i1 = lat->row_start[k + 1], ws = st->wd_len;
    for (size_t i = i0; i < i1;) {
        size_t nf = mask_run(lat->mask, i, i1, true);
        if (nf) {
            energy_full(st, i, i + nf, off, w + (i - i0), ws, pre, study);
            i += nf;
        }
        for (; i < i1 && lat->mask[i] != 63; i++)
            energy_node(st, i, off, w, ws, i - i0);
    }
    double *a = st->row_acc + E_TERMS * (size_t)k;
    for (int q = 0; q < E_TERMS; q++)
        a[q] = sum8(w + (size_t)q * ws, i1 - i0);
}

#define EVARIANT(name, pre, study)                                                         \
    CLONES __attribute__((noinline)) static void name(step_state *st, int k0, int k1,  \
                                                           double *w)                      \
    {                                                                                      \
        for (int k = k0; k < k1; k++)                                                      \
            energy_row(st, k, w, pre, study);                                              \
    }
EVARIANT(energy_plain, false, false)
EVARIANT(energy_pre, true, false)
EVARIANT(energy_study, true, true)
#undef EVARIANT

/* The discrete energy of the pair (u_{N-1}, u_N) (docs/energy.md):
 *   K = 1/2 m sum_free |u_N - u_{N-1}|^2 / dt^2,
 *   V = 1/2 m sum_bonds du_{N-1} . K du_N - m sum_free f . (u_{N-1} + u_N)/2,
 * f the free-face loads; K + V is conserved exactly by undamped Verlet with linear bonds,
 * so the budget closes to round-off.  One pass with U of docs/model.md §7 beside it, row sums in a
 * fixed order: the same bits for any thread count. */
void step_energy(step_state *st, series_rec *out)
{
    const lattice_t *lat = st->lat;
    const int nrows = lat->nrows;
    const double m = st->rho * lat->node_area;
    void (*fn)(step_state *, int, int, double *) = !st->fcx ? energy_plain : st->fex ? energy_study : energy_pre;
    st->counts.energy++;
#pragma omp parallel num_threads(st->nthreads)
    {
        int t = omp_get_thread_num(), T = omp_get_num_threads();
        fn(st, (int)((long)nrows * t / T), (int)((long)nrows * (t + 1) / T), thread_wd(st, t));
    }
    double acc[E_TERMS] = {0};
    for (int k = 0; k < nrows; k++) {
        const double *a = st->row_acc + E_TERMS * (size_t)k;
        for (int q = 0; q < E_TERMS; q++)
            acc[q] += a[q];
    }
    out->step = st->step;
    out->t = (double)st->step * st->dt;
    out->tn = step_tn(st, st->step);
    out->broken = st->broken;
    out->U_spring = 0.5 * m * acc[E_SPRING];
    out->V = m * (0.5 * acc[E_CROSS] + acc[E_LOADS]);
    out->K = 0.5 * m * acc[E_KIN];
    out->W_drive = st->W_drive;
    out->W_damp = st->W_damp;
    out->E_broken = st->E_broken;
    out->W_faces = st->fex ? m * acc[E_FACES] - st->W_faces_offset : 0.0;
    out->U = acc[E_STORED] * lat->node_area;
    out->W_edges = st->W_edges;
    memcpy(out->F_edge, st->edge_F, sizeof out->F_edge);
    out->residual = (out->V + out->K + out->W_damp + out->E_broken) -
                    (st->H0 + out->W_drive + out->W_faces + out->W_edges);
}

void step_break_bond(step_state *st, size_t b)
{
    size_t i, j;
    lattice_bond_nodes(st->lat, b, &i, &j);
    double pi[2] = {st->uxp[i], st->uyp[i]}, pj[2] = {st->uxp[j], st->uyp[j]}, dfi[2], dfj[2];
    cut_bond(st, b, BOND_BROKEN, true, pi, pj, dfi, dfj);
    st->broken++;
}

void step_velocity(const step_state *st, double *vx, double *vy)
{
    double idt = 1.0 / st->dt;
#pragma omp parallel for schedule(static)
    for (size_t i = 0; i < st->n; i++) {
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

/* The arrays of a restart point, the same list for writing and reading it back; paths are
 * relative to the snapshot group.  Each is stored once: u_n and the bond states are the
 * snapshot's own ux, uy and bond_state (run.c writes them) when the plate frame is the lattice
 * frame (lattice.angle = 0, where lattice_vec_to_plate is the identity).  A rotated lattice
 * keeps its u_n in state/ too, in the lattice frame: rotated back from the plate frame it
 * would differ in the last bits. */
enum { STATE_ARRAYS = 9 };
typedef struct state_array {
    const char *name;
    snap_type type;
    void *ptr;
    size_t count;
} state_array;

static int state_arrays(step_state *st, state_array arr[STATE_ARRAYS])
{
    size_t n = st->n;
    bool rotated = st->lat->angle != 0.0;
    int k = 0;
    arr[k++] = (state_array){"state/ux_prev", SNAP_F64, st->uxp, n};
    arr[k++] = (state_array){"state/uy_prev", SNAP_F64, st->uyp, n};
    arr[k++] = (state_array){rotated ? "state/ux" : "ux", SNAP_F64, st->ux, n};
    arr[k++] = (state_array){rotated ? "state/uy" : "uy", SNAP_F64, st->uy, n};
    arr[k++] = (state_array){"bond_state", SNAP_U8, st->lat->bond, 3 * n};
    if (st->fcx) {
        arr[k++] = (state_array){"state/fcx", SNAP_F64, st->fcx, n};
        arr[k++] = (state_array){"state/fcy", SNAP_F64, st->fcy, n};
    }
    if (st->fex) {
        arr[k++] = (state_array){"state/fex", SNAP_F64, st->fex, n};
        arr[k++] = (state_array){"state/fey", SNAP_F64, st->fey, n};
    }
    return k;
}

/* The restart point: everything step_advance reads, in the computational frame, so that a
 * continued run is bit-identical to an uninterrupted one.  The arrays outside state/ are
 * the snapshot's own fields, already written. */
err_code step_save(const step_state *st, snap_file *f, const char *group, err_t *e)
{
    char p[256];
    err_code rc = ERR_OK;
    state_array arr[STATE_ARRAYS];
    int na = state_arrays((step_state *)st, arr);
    for (int k = 0; k < na && !rc; k++) {
        if (strncmp(arr[k].name, "state/", 6) != 0)
            continue;
        snprintf(p, sizeof p, "%s/%s", group, arr[k].name);
        rc = snap_write(f, p, arr[k].type, arr[k].ptr, arr[k].count, false, e);
    }
    snprintf(p, sizeof p, "%s/state", group);
    if (!rc) rc = snap_group_attr_i64(f, p, "step", st->step, e);
    if (!rc) rc = snap_group_attr_i64(f, p, "broken", st->broken, e);
    if (!rc) rc = snap_group_attr_f64(f, p, "W_drive", st->W_drive, e);
    if (!rc) rc = snap_group_attr_f64(f, p, "W_damp", st->W_damp, e);
    if (!rc) rc = snap_group_attr_f64(f, p, "E_broken", st->E_broken, e);
    if (!rc) rc = snap_group_attr_f64(f, p, "W_faces_offset", st->W_faces_offset, e);
    if (!rc) rc = snap_group_attr_f64(f, p, "H0", st->H0, e);
    if (!rc && st->nedge) rc = snap_group_attr_f64(f, p, "W_edges", st->W_edges, e);
    return rc;
}

/* A numeric attribute of a group (the snap reader covers root attributes only). */
err_code step_read_attr(const char *path, const char *group, const char *name, double *v, err_t *e)
{
    hid_t f = H5Fopen(path, H5F_ACC_RDONLY, H5P_DEFAULT);
    if (f < 0)
        return err_set(e, ERR_RESTART, "cannot open %s", path);
    err_code rc = ERR_OK;
    hid_t a = H5Aexists_by_name(f, group, name, H5P_DEFAULT) > 0
                  ? H5Aopen_by_name(f, group, name, H5P_DEFAULT, H5P_DEFAULT)
                  : -1;
    if (a < 0 || H5Aread(a, H5T_NATIVE_DOUBLE, v) < 0)
        rc = err_set(e, ERR_RESTART, "%s: %s has no attribute %s", path, group, name);
    if (a >= 0)
        H5Aclose(a);
    H5Fclose(f);
    return rc;
}

err_code step_load(step_state *st, const char *h5path, int64_t step, err_t *e)
{
    char g[128], p[256];
    snprintf(g, sizeof g, "snapshots/%06lld", (long long)step);
    size_t n = st->n, len = 0;
    snprintf(p, sizeof p, "%s/state/ux_prev", g);
    err_code rc = snap_dataset_length(h5path, p, &len, e);
    if (rc) {
        char cause[sizeof e->msg]; /* the reader's message, before e is written over */
        snprintf(cause, sizeof cause, "%s", e->msg);
        return err_set(e, ERR_RESTART, "%s has no restart point at step %lld (%s)", h5path,
                       (long long)step, cause);
    }
    if (len != n)
        return err_set(e, ERR_RESTART, "%s holds %zu nodes at step %lld, the scene has %zu: not the same scene",
                       h5path, len, (long long)step, n);
    state_array arr[STATE_ARRAYS];
    int na = state_arrays(st, arr);
    for (int k = 0; k < na && !rc; k++) {
        snprintf(p, sizeof p, "%s/%s", g, arr[k].name);
        rc = snap_read(h5path, p, arr[k].type, arr[k].ptr, arr[k].count, e);
    }
    if (rc)
        return rc;
    lattice_rebuild_masks(st->lat);
    snprintf(p, sizeof p, "%s/state", g);
    double v;
    if (!(rc = step_read_attr(h5path, p, "step", &v, e))) st->step = (int64_t)v;
    if (!rc && !(rc = step_read_attr(h5path, p, "broken", &v, e))) st->broken = (int64_t)v;
    if (!rc) rc = step_read_attr(h5path, p, "W_drive", &st->W_drive, e);
    if (!rc) rc = step_read_attr(h5path, p, "W_damp", &st->W_damp, e);
    if (!rc) rc = step_read_attr(h5path, p, "E_broken", &st->E_broken, e);
    if (!rc) rc = step_read_attr(h5path, p, "W_faces_offset", &st->W_faces_offset, e);
    if (!rc) rc = step_read_attr(h5path, p, "H0", &st->H0, e);
    if (!rc && st->nedge) rc = step_read_attr(h5path, p, "W_edges", &st->W_edges, e);
    return rc;
}

void step_break_record(const step_state *st, size_t q, int64_t step, break_rec *r)
{
    const lattice_t *lat = st->lat;
    size_t b = st->cand[q], i, j;
    lattice_bond_nodes(lat, b, &i, &j);
    r->bond = (int64_t)b, r->i = (int64_t)i, r->j = (int64_t)j, r->step = step;
    r->t = (double)step * st->dt, r->tn = step_tn(st, step);
    lattice_to_plate(lat, 0.5 * (lat->x[i] + lat->x[j]), 0.5 * (lat->y[i] + lat->y[j]), &r->x, &r->y);
    r->strain = st->cand_strain[q];
}
