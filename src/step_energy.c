/* step_energy.c: the discrete energy of a step's pair of states, the budget's terms, in a
 * fixed order for any thread count (docs/energy.md). */
#include "step_impl.h"

#include <math.h>
#include <omp.h>

#include "clones.h"
#include "field.h"

/* The energy terms per node, written to the row scratch w (six arrays of stride ws, index
 * i - i0): spring energy 2 U_spring and cross term sum F(u_N) . du_{N-1} over the forward
 * bonds (per unit mass), kinetic |v|^2, load potential -f . (u_{N-1} + u_N)/2, crack-face
 * term e . (u_{N-1} + u_N)/2, stored-energy density of docs/model.md §7 at u_N (J/m^3). */
enum { E_SPRING, E_CROSS, E_LOADS, E_KIN, E_FACES, E_STORED, E_TERMS };

/* Full nodes [i0, i1) (mask 63: never driven or removed): forward bonds and the pair-form
 * strain of node_full (step.c). */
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

/* The widened word of a node in the masked loop: its mask, and its driven or removed flag
 * (as in pass 1: the byte arrays in the loop would make GCC vectorise it by 64 nodes). */
#define EW_IDLE 256u

/* Nodes [i0, i1) of any mask, mw[i - i0] their widened words: energy_full's arithmetic on
 * the bonds the node has, each bond's differences selected against zero by its bit (the
 * spring and cross terms are sums over the forward bonds, linear in each bond's terms), the
 * kinetic and load terms of nodes neither driven nor removed, and the least-squares strain
 * of docs/model.md §5: H = sum_d (a_d - b_d) r_d over the masked differences, then S^-1 of
 * the mask from lattice_lsq_table (no strain, and no stored energy, for a mask that does
 * not span the plane).  A select returns its operand, so a full node (m = 63) gets
 * energy_full's terms bit for bit, its strain energy_full's S = 3 I form. */
static inline __attribute__((always_inline)) void
energy_masked(const step_state *restrict st, size_t i0, size_t i1, const long *off, double *restrict w,
              size_t ws, const uint64_t *restrict mw, const bool pre, const bool study)
{
    const long o0 = off[0], o1 = off[1], o2 = off[2], o3 = off[3], o4 = off[4], o5 = off[5];
    const double *restrict ux = st->ux, *restrict uy = st->uy, *restrict px = st->uxp, *restrict py = st->uyp;
    const double *restrict fcx = st->fcx, *restrict fcy = st->fcy, *restrict fex = st->fex,
                 *restrict fey = st->fey, *restrict ee = st->e;
    const double kd = st->kn - st->kt, kt = st->kt, idt = 1.0 / st->dt, i3a = 1.0 / (3.0 * st->lat->a);
    const double ia = 1.0 / st->lat->a, lm = st->mp.lambda, mu = st->mp.mu;
    const lattice_lsq *restrict tab = lattice_lsq_table;
    const uint64_t spans = st->lsq_spans;
#pragma omp simd
    for (size_t i = i0; i < i1; i++) {
        const size_t r = i - i0;
        const unsigned m = (unsigned)(mw[r] & 63u);
        const bool idle = (mw[r] & EW_IDLE) != 0, full = m == 63u;
        const double uxi = ux[i], uyi = uy[i], pxi = px[i], pyi = py[i];
#define SEL(d, o, v, vi) ((m >> (d)) & 1u ? v[i + o] - vi : 0.0)
        const double a0x = SEL(0, o0, ux, uxi), a0y = SEL(0, o0, uy, uyi);
        const double a1x = SEL(1, o1, ux, uxi), a1y = SEL(1, o1, uy, uyi);
        const double a2x = SEL(2, o2, ux, uxi), a2y = SEL(2, o2, uy, uyi);
        const double q0x = SEL(0, o0, px, pxi), q0y = SEL(0, o0, py, pyi);
        const double q1x = SEL(1, o1, px, pxi), q1y = SEL(1, o1, py, pyi);
        const double q2x = SEL(2, o2, px, pxi), q2y = SEL(2, o2, py, pyi);
        const double b0x = SEL(3, o3, ux, uxi), b0y = SEL(3, o3, uy, uyi);
        const double b1x = SEL(4, o4, ux, uxi), b1y = SEL(4, o4, uy, uyi);
        const double b2x = SEL(5, o5, ux, uxi), b2y = SEL(5, o5, uy, uyi);
#undef SEL
        const double n0 = a0x, n1 = 0.5 * a1x + LATTICE_SIN60 * a1y, n2 = -0.5 * a2x + LATTICE_SIN60 * a2y;
        const double m0 = q0x, m1 = 0.5 * q1x + LATTICE_SIN60 * q1y, m2 = -0.5 * q2x + LATTICE_SIN60 * q2y;
        w[E_SPRING * ws + r] = kd * (n0 * n0 + n1 * n1 + n2 * n2) +
                               kt * ((a0x * a0x + a0y * a0y) + (a1x * a1x + a1y * a1y) + (a2x * a2x + a2y * a2y));
        w[E_CROSS * ws + r] = kd * (n0 * m0 + n1 * m1 + n2 * m2) +
                              kt * ((a0x * q0x + a0y * q0y) + (a1x * q1x + a1y * q1y) + (a2x * q2x + a2y * q2y));
        const double vx = (uxi - pxi) * idt, vy = (uyi - pyi) * idt;
        w[E_KIN * ws + r] = idle ? 0.0 : vx * vx + vy * vy;
        double ld = 0.0, wf = 0.0, ei = 0.0;
        if (pre) {
            const double mx = 0.5 * (uxi + pxi), my = 0.5 * (uyi + pyi);
            double fx = fcx[i], fy = fcy[i], f = 0.0;
            if (study) {
                fx -= fex[i], fy -= fey[i];
                f = fex[i] * mx + fey[i] * my;
            }
            const double l = -(fx * mx + fy * my);
            ld = idle ? 0.0 : l, wf = idle ? 0.0 : f;
            ei = ee[i];
        }
        w[E_LOADS * ws + r] = ld;
        w[E_FACES * ws + r] = wf;
        const double d0x = a0x - b0x, d0y = a0y - b0y;
        const double d1x = a1x - b1x, d1y = a1y - b1y;
        const double d2x = a2x - b2x, d2y = a2y - b2y;
        const double H0 = d0x + 0.5 * (d1x - d2x), H1 = LATTICE_SIN60 * (d1x + d2x);
        const double H2 = d0y + 0.5 * (d1y - d2y), H3 = LATTICE_SIN60 * (d1y + d2y);
        const double txx = tab[m].mxx, txy = tab[m].mxy, tyy = tab[m].myy;
        const double gxy = (H0 * txy + H1 * tyy) * ia, gyx = (H2 * txx + H3 * txy) * ia;
        const double exx = full ? H0 * i3a : (H0 * txx + H1 * txy) * ia;
        const double eyy = full ? H3 * i3a : (H2 * txy + H3 * tyy) * ia;
        const double exy = full ? 0.5 * i3a * (H1 + H2) : 0.5 * (gxy + gyx);
        const double axx = exx - ei, ayy = eyy - ei, tr = axx + ayy;
        const double u = 0.5 * (lm * tr * tr + 2.0 * mu * (axx * axx + ayy * ayy + 2.0 * exy * exy));
        w[E_STORED * ws + r] = (spans >> m & 1u) ? u : 0.0;
    }
}

/* The stretch [i, j) of blocks of one kind (block_kind): full blocks through energy_full,
 * the others through energy_masked; mw: scratch for the stretch's widened words. */
static inline __attribute__((always_inline)) void
energy_stretch(const step_state *restrict st, size_t i, size_t j, int kind, const long *off, double *restrict w,
               size_t ws, uint64_t *restrict mw, const bool pre, const bool study)
{
    if (kind == BLOCK_FULL) {
        energy_full(st, i, j, off, w, ws, pre, study);
        return;
    }
    const uint8_t *restrict mask = st->lat->mask, *restrict flag = st->lat->flag;
    for (size_t q = i; q < j; q++)
        mw[q - i] = mask[q] | ((flag[q] & (NODE_DRIVEN | NODE_REMOVED)) ? EW_IDLE : 0u);
    energy_masked(st, i, j, off, w, ws, mw, pre, study);
}

/* One row in blocks of eight nodes, as pass 1 (step.c: row_pass), then its six sums. */
static inline __attribute__((always_inline)) void
energy_row(step_state *restrict st, int k, double *restrict w, const bool pre, const bool study)
{
    const lattice_t *lat = st->lat;
    const long *off = lat->row_off[k];
    const size_t i0 = lat->row_start[k], i1 = lat->row_start[k + 1], ws = st->wd_len;
    uint64_t *restrict mw = (uint64_t *)(w + E_TERMS * ws);
    block_runs r = block_runs_of(i0, i1);
    while (block_runs_next(&r, lat->mask))
        energy_stretch(st, r.a, r.b, r.kind, off, w + (r.a - i0), ws, mw, pre, study);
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
    const int ko = st->own0, nown = st->own1 - st->own0; /* the rank's rows (all on one rank) */
#pragma omp parallel num_threads(st->nthreads)
    {
        int t = omp_get_thread_num(), T = omp_get_num_threads();
        fn(st, ko + (int)((long)nown * t / T), ko + (int)((long)nown * (t + 1) / T), thread_wd(st, t));
    }
    step_par_rows(st); /* every rank's row sums, then all of them in row order */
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
