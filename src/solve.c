/* solve.c: conjugate gradients with a geometric multigrid preconditioner for the static stage. */
#include "solve.h"

#include <limits.h>
#include <math.h>
#include <omp.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "par.h"

/* Every level stores its operator as a table of distinct 7-point stencils of 2x2 blocks and
 * one stencil id per node.  On the fine level the id is the intact-bond mask (64 stencils:
 * matrix-free).  On a coarse level the Galerkin operator of the regular lattice is the same
 * at every interior node (its sums run in the same order), so the table stays small and
 * an apply reads about as much memory as the fine matrix-free one.  A stencil is 28
 * doubles: the diagonal block (xx, xy, yx, yy), then the block of each direction d = 0..5.
 *
 *   (A x)_i = D x_i + sum_d O_d x_(i + off_d)
 *
 * Blocks of absent neighbours are zero and their reads land in zero padding around every
 * vector, so the inner loop has no branch and vectorises over runs of equal stencils. */
#define ST 28
#define PAR_MIN 60000  /* levels with fewer nodes run on one thread: fewer barriers, same answer */
#define COARSE_MAX 160 /* nodes on the coarsest level, solved by dense Cholesky */
#define DENSE_MAX 1500 /* beyond this the coarsest level is only smoothed */
#define MAX_LEVELS 24
#define CHEB_DEG 2     /* Chebyshev smoothing degree, before and after the coarse correction */
#define CHEB_RATIO 5.0 /* smoothed part of the spectrum of D^-1 A: [lmax / ratio, lmax] */
#define POWER_STEPS 12
#define SPLIT_MIN_ROWS 4 /* a level stays split over the ranks while each has this many rows */
#define GALERKIN_BLOCK 16384 /* coarse nodes whose Galerkin stencils are formed at once */

typedef struct level {
    int nrows;
    const int *row_g, *row_c0;  /* global row index (parity: a/2 shift) and first column */
    const size_t *row_start;
    const long (*row_off)[6];
    const int *row_of;
    size_t n;
    const uint8_t *nb;   /* bit d: the block towards direction d may be non-zero */
    const uint32_t *sid; /* stencil id of each node */
    size_t nst;
    double *st;          /* nst * ST */
    double *dinv;        /* nst * 4: the inverse (pseudo-inverse if singular) of D */
    int32_t *par;        /* n * 2: the two parents on the next coarser level (equal: weight 1) */
    int32_t *child;      /* n * 7: nodes of the next finer level this node interpolates to */
    long pad;            /* zero guard cells on each side of every vector */
    double *b[2], *x[2], *t[2], *d[2];
    double *part;        /* per-row partial sums */
    double lmax;         /* estimate of the largest eigenvalue of D^-1 A */
    double *packed;      /* coarsest: the right-hand side as (x, y) pairs, 2n */
    double *dense;       /* coarsest: Cholesky factor of A + sigma Z Z^T, (2n)^2 */
    double *zmode;       /* coarsest: orthonormal null modes, nz * 2n */
    int nz;
    uint8_t *on;         /* coarsest: 1 for a node coupled to others */
    /* The split over the ranks (docs/scaling.md): on a split level each rank computes its
     * own rows [k0, k1) and reads its neighbours' rows after an exchange; on a gathered
     * level every rank computes every row. */
    int split;
    int k0, k1;          /* rows this rank computes */
    int rk0, rk1;        /* rows of this level whose restriction this rank computes */
    int gather_b;        /* first gathered level under a split one: its b is gathered */
    int *row0;           /* ranks + 1: each rank's first row (split and gather_b levels) */
    size_t *node0;       /* ranks + 1: each rank's first node */
    size_t *rlo;         /* ranks + 1: row0 as offsets into part */
    size_t (*need_apply)[2];    /* ranks: nodes an apply over each rank's rows reads */
    size_t (*need_restrict)[2]; /* ranks: nodes the restriction to each rank's next-level rows reads */
    size_t (*need_prolong)[2];  /* ranks: nodes the prolongation to each rank's finer rows reads */
    size_t vlo, vhi;     /* the nodes this rank's vectors of the level hold: its rows and the
                          * neighbours' nodes it reads ([0, n) on a gathered level) */
} level;

typedef struct ctx {
    int nt;
    size_t bytes;
    void **blocks;
    size_t nblocks, capblocks;
    int nlev;
    level lv[MAX_LEVELS];
    double kn, kt;
    int rot_null;        /* k_t = 0: the rigid rotation is a null mode too */
    const double *fx, *fy; /* fine node positions (rotation mode) */
    double cx, cy, rnorm;  /* centroid and 1/|rotation mode| */
    double *part3;         /* per-row partial sums of the projection */
    double nact;           /* nodes with at least one intact bond */
    size_t peak_extra;     /* largest transient set-up buffer, bytes */
    int R, me;             /* ranks taking part (1: this rank alone), this rank */
    size_t *rlo3;          /* ranks + 1: offsets of each rank's rows in part3 */
} ctx;

static const int dir_dk[6] = {0, 1, 1, 0, -1, -1};

static int parity(int g) { return ((g % 2) + 2) % 2; }
static int floordiv2(int v) { return (v - parity(v)) / 2; }

static void *c_alloc(ctx *c, size_t count, size_t size)
{
    if (c->nblocks == c->capblocks) {
        size_t cap = c->capblocks ? 2 * c->capblocks : 64;
        void **nb = realloc(c->blocks, cap * sizeof *nb);
        if (!nb)
            return NULL;
        c->blocks = nb;
        c->capblocks = cap;
    }
    void *p = lattice_alloc(count, size);
    if (!p)
        return NULL;
    c->blocks[c->nblocks++] = p;
    c->bytes += (count * size + 63) / 64 * 64;
    return p;
}

static void c_free_all(ctx *c)
{
    for (size_t k = 0; k < c->nblocks; k++)
        free(c->blocks[k]);
    free(c->blocks);
    c->blocks = NULL;
    c->nblocks = c->capblocks = 0;
}

/* A vector of the level's nodes [vlo, vhi) with pad zero doubles on either side, indexed
 * by node: returns the address of node 0 (of node vlo, less vlo).  On one rank and on a
 * gathered level it holds every node. */
static double *c_vec(ctx *c, const level *L)
{
    double *p = c_alloc(c, L->vhi - L->vlo + 2 * (size_t)L->pad, sizeof(double));
    return p ? p + L->pad - L->vlo : NULL;
}

/* ---- the stencil kernel ------------------------------------------------------------- */

/* out = b - A x (b != NULL) or out = A x over nodes [i0, i1) that share stencil s. */
static void run_apply(const double *restrict s, const long *off, long i0, long i1,
                      const double *restrict xx, const double *restrict xy,
                      const double *restrict bx, const double *restrict by,
                      double *restrict ox, double *restrict oy)
{
    const double d0 = s[0], d1 = s[1], d2 = s[2], d3 = s[3];
    const long o0 = off[0], o1 = off[1], o2 = off[2], o3 = off[3], o4 = off[4], o5 = off[5];
#define BLK(k) const double a##k = s[4 + 4 * k], b##k = s[5 + 4 * k], c##k = s[6 + 4 * k], e##k = s[7 + 4 * k];
    BLK(0) BLK(1) BLK(2) BLK(3) BLK(4) BLK(5)
#undef BLK
#define AX(p)                                                                                   \
    (d0 * xx[p] + d1 * xy[p] + a0 * xx[p + o0] + b0 * xy[p + o0] + a1 * xx[p + o1] +           \
     b1 * xy[p + o1] + a2 * xx[p + o2] + b2 * xy[p + o2] + a3 * xx[p + o3] + b3 * xy[p + o3] + \
     a4 * xx[p + o4] + b4 * xy[p + o4] + a5 * xx[p + o5] + b5 * xy[p + o5])
#define AY(p)                                                                                   \
    (d2 * xx[p] + d3 * xy[p] + c0 * xx[p + o0] + e0 * xy[p + o0] + c1 * xx[p + o1] +           \
     e1 * xy[p + o1] + c2 * xx[p + o2] + e2 * xy[p + o2] + c3 * xx[p + o3] + e3 * xy[p + o3] + \
     c4 * xx[p + o4] + e4 * xy[p + o4] + c5 * xx[p + o5] + e5 * xy[p + o5])
    if (bx) {
        for (long p = i0; p < i1; p++) {
            ox[p] = bx[p] - AX(p);
            oy[p] = by[p] - AY(p);
        }
    } else {
        for (long p = i0; p < i1; p++) {
            ox[p] = AX(p);
            oy[p] = AY(p);
        }
    }
#undef AX
#undef AY
}

static void apply_row(const level *L, int k, const double *xx, const double *xy,
                      const double *bx, const double *by, double *ox, double *oy)
{
    long i = (long)L->row_start[k], end = (long)L->row_start[k + 1];
    while (i < end) {
        uint32_t s = L->sid[i];
        long j = i + 1;
        while (j < end && L->sid[j] == s)
            j++;
        run_apply(L->st + (size_t)s * ST, L->row_off[k], i, j, xx, xy, bx, by, ox, oy);
        i = j;
    }
}

/* o = b - A x, or o = A x when bx is NULL.  o must not alias x. */
static void level_apply(const ctx *c, const level *L, double *const x[2], double *const b[2],
                        double *o[2])
{
    const int par = L->n >= PAR_MIN, nt = c->nt;
    const double *bx = b ? b[0] : NULL, *by = b ? b[1] : NULL;
    if (L->split)
        par_exchange(x, 2, L->node0, L->need_apply);
#pragma omp parallel for schedule(static) num_threads(nt) if (par)
    for (int k = L->k0; k < L->k1; k++)
        apply_row(L, k, x[0], x[1], bx, by, o[0], o[1]);
}

/* The sum of every row's partial part[k], in row order; on a split level each rank has
 * formed its own rows' and receives the others'. */
static double row_sum(const level *L, double *part)
{
    if (L->split)
        par_allgather_inplace(part, L->rlo);
    double s = 0.0;
    for (int k = 0; k < L->nrows; k++)
        s += part[k];
    return s;
}

/* Sum over nodes of x . y, per row and then in row order (independent of the threads and
 * of the ranks). */
static double level_dot(const ctx *c, const level *L, double *const x[2], double *const y[2])
{
    const int par = L->n >= PAR_MIN, nt = c->nt;
    double *part = L->part;
#pragma omp parallel for schedule(static) num_threads(nt) if (par)
    for (int k = L->k0; k < L->k1; k++) {
        double s = 0.0;
        for (size_t i = L->row_start[k]; i < L->row_start[k + 1]; i++)
            s += x[0][i] * y[0][i] + x[1][i] * y[1][i];
        part[k] = s;
    }
    return row_sum(L, part);
}

/* ---- stencil tables --------------------------------------------------------------------- */

/* Inverse of a 2x2 block; a pseudo-inverse when it is singular (a node held by one central
 * bond), zero when it vanishes (a node with no bond). */
static void inv2(const double *m, double *r)
{
    double a = m[0], b = 0.5 * (m[1] + m[2]), d = m[3];
    double det = a * d - b * b, tr = a + d;
    if (tr <= 0.0) {
        r[0] = r[1] = r[2] = r[3] = 0.0;
    } else if (det > 1e-12 * tr * tr) {
        r[0] = d / det, r[1] = r[2] = -b / det, r[3] = a / det;
    } else { /* rank one: m = tr v v^T, m^+ = m / tr^2 */
        double t2 = tr * tr;
        r[0] = a / t2, r[1] = r[2] = b / t2, r[3] = d / t2;
    }
}

static void fill_dinv(level *L)
{
    for (size_t s = 0; s < L->nst; s++)
        inv2(L->st + s * ST, L->dinv + 4 * s);
}

/* Fine level: stencil m is the node with intact-bond mask m, A u_i = sum_d K_d (u_i - u_j),
 * K_d = (kn - kt) r_d r_d + kt I (the bond force of docs/model.md §2). */
static void fine_stencils(const ctx *c, level *L)
{
    const double kd = c->kn - c->kt;
    for (int m = 0; m < 64; m++) {
        double *s = L->st + (size_t)m * ST;
        for (int d = 0; d < 6; d++) {
            if (!(m >> d & 1))
                continue;
            double rx = lattice_dir_x[d], ry = lattice_dir_y[d];
            double K[4] = {kd * rx * rx + c->kt, kd * rx * ry, kd * rx * ry, kd * ry * ry + c->kt};
            for (int q = 0; q < 4; q++) {
                s[q] += K[q];
                s[4 + 4 * d + q] = -K[q];
            }
        }
    }
    L->nst = 64;
    fill_dinv(L);
}

/* ---- coarsening ------------------------------------------------------------------------- */

/* Column of node i of level L. */
static int node_col(const level *L, size_t i)
{
    int k = L->row_of[i];
    return L->row_c0[k] + (int)(i - L->row_start[k]);
}

/* The coarse lattice is the nodes of even rows g = 2G whose column c has the parity of G:
 * a triangular lattice of twice the spacing, rows shifted as the fine ones (coarse column C
 * sits at fine column 2C + parity(G)).  Every other fine node is the midpoint of one coarse
 * edge and takes half of each end (linear interpolation on the triangles, exact for any
 * linear field, so translations and the rotation are kept on every level).  Ends that fall
 * outside the plate are kept as coarse nodes too, so the interpolation is exact up to the
 * boundary. */
static int fine_parents(int g, int c, int *G, int *C)
{
    if (parity(g) == 0) {
        int g2 = g / 2, p = parity(g2);
        if (parity(c - p) == 0) {
            G[0] = G[1] = g2;
            C[0] = C[1] = floordiv2(c - p);
            return 1;
        }
        G[0] = G[1] = g2;
        C[0] = floordiv2(c - 1 - p);
        C[1] = C[0] + 1;
        return 2;
    }
    /* odd row: neighbours at columns c and c + 1 in rows g - 1 and g + 1 */
    int G0 = floordiv2(g - 1), G1 = G0 + 1, p0 = parity(G0), p1 = parity(G1);
    int ca = parity(c - p0) == 0 ? c : c + 1; /* the coarse one in row g - 1 */
    int cb = ca == c ? c + 1 : c;             /* and in row g + 1 */
    G[0] = G0, C[0] = floordiv2(ca - p0);
    G[1] = G1, C[1] = floordiv2(cb - p1);
    return 2;
}

/* Direction from coarse (G0, C0) to its neighbour (G1, C1). */
static int coarse_dir(int G0, int C0, int G1, int C1)
{
    int dx2 = 2 * (C1 - C0) + parity(G1) - parity(G0);
    if (G1 == G0)
        return dx2 > 0 ? 0 : 3;
    if (G1 > G0)
        return dx2 > 0 ? 1 : 2;
    return dx2 < 0 ? 4 : 5;
}

/* Row offsets as lattice.c defines them; 0 towards a row that does not exist. */
static void row_offsets(level *L, long (*off)[6])
{
    for (int k = 0; k < L->nrows; k++) {
        int p = parity(L->row_g[k]);
        for (int d = 0; d < 6; d++) {
            int kk = k + dir_dk[d];
            long dc = d == 0 ? 1 : d == 3 ? -1 : (d == 1 || d == 5) ? p : p - 1;
            off[k][d] = (kk < 0 || kk >= L->nrows)
                            ? 0
                            : (long)L->row_start[kk] - (long)L->row_start[k] - L->row_c0[kk] +
                                  L->row_c0[k] + dc;
        }
    }
}

static long max_offset(const level *L)
{
    long m = 1;
    for (int k = 0; k < L->nrows; k++)
        for (int d = 0; d < 6; d++)
            m = labs(L->row_off[k][d]) > m ? labs(L->row_off[k][d]) : m;
    return m + 2;
}

/* Slot of coarse node Q in the row of coarse node P: 0 for P itself, 1 + d for the
 * neighbour in direction d, -1 if Q is not a neighbour (cannot happen: interpolation
 * supports reach a fine spacing from their coarse node, so the Galerkin operator couples
 * only nearest coarse neighbours). */
static int slot_of(const level *C, size_t P, long Q)
{
    if ((long)P == Q)
        return 0;
    const long *off = C->row_off[C->row_of[P]];
    unsigned m = C->nb[P];
    for (int d = 0; d < 6; d++)
        if ((m >> d & 1) && (long)P + off[d] == Q)
            return 1 + d;
    return -1;
}

typedef struct hslot {
    uint64_t h;
    uint32_t id;
    int used;
} hslot;

/* The table of twice the slots, every entry moved (NULL, the old one freed, when out of
 * memory). */
static hslot *ht_grow(hslot *ht, size_t *hcap)
{
    size_t cap = 2 * *hcap;
    hslot *nt = calloc(cap, sizeof *nt);
    if (nt)
        for (size_t k = 0; k < *hcap; k++)
            if (ht[k].used) {
                size_t j = (size_t)ht[k].h & (cap - 1);
                while (nt[j].used)
                    j = (j + 1) & (cap - 1);
                nt[j] = ht[k];
            }
    free(ht);
    *hcap = cap;
    return nt;
}

static uint64_t hash_st(const double *s)
{
    uint64_t h = 1469598103934665603ull;
    const unsigned char *b = (const unsigned char *)s;
    for (size_t k = 0; k < ST * sizeof(double); k++)
        h = (h ^ b[k]) * 1099511628211ull;
    return h;
}

/* Builds level F + 1 from level F: the coarse lattice, interpolation, Galerkin operator
 * A_c = P^T A P assembled row by row (each coarse row gathers from its own children, in a
 * fixed order), stencils deduplicated bit for bit. */
static err_code coarsen(ctx *c, level *F, level *C, err_t *e)
{
    memset(C, 0, sizeof *C);
    int gfirst = F->row_g[0], glast = F->row_g[F->nrows - 1];
    int Gmin = floordiv2(gfirst), Gmax = floordiv2(glast + 1);
    int nr = Gmax - Gmin + 1;
    int *cmin = malloc((size_t)nr * sizeof *cmin), *cmax = malloc((size_t)nr * sizeof *cmax);
    if (!cmin || !cmax) {
        free(cmin), free(cmax);
        return err_set(e, ERR_NOMEM, "cannot allocate the multigrid hierarchy");
    }
    for (int r = 0; r < nr; r++)
        cmin[r] = INT32_MAX, cmax[r] = INT32_MIN;
    for (size_t f = 0; f < F->n; f++) {
        int G[2], Cc[2];
        fine_parents(F->row_g[F->row_of[f]], node_col(F, f), G, Cc);
        for (int q = 0; q < 2; q++) {
            int r = G[q] - Gmin;
            cmin[r] = Cc[q] < cmin[r] ? Cc[q] : cmin[r];
            cmax[r] = Cc[q] > cmax[r] ? Cc[q] : cmax[r];
        }
    }
    C->nrows = nr;
    int *rg = c_alloc(c, (size_t)nr, sizeof *rg), *rc0 = c_alloc(c, (size_t)nr, sizeof *rc0);
    size_t *rs = c_alloc(c, (size_t)nr + 1, sizeof *rs);
    long(*ro)[6] = c_alloc(c, (size_t)nr, sizeof *ro);
    if (!rg || !rc0 || !rs || !ro) {
        free(cmin), free(cmax);
        return err_set(e, ERR_NOMEM, "cannot allocate the multigrid hierarchy");
    }
    for (int r = 0; r < nr; r++) {
        rg[r] = Gmin + r;
        if (cmin[r] > cmax[r]) /* an empty row keeps the rows consecutive */
            cmin[r] = 0, cmax[r] = -1;
        rc0[r] = cmin[r];
        rs[r + 1] = rs[r] + (size_t)(cmax[r] - cmin[r] + 1);
    }
    free(cmin), free(cmax);
    C->row_g = rg, C->row_c0 = rc0, C->row_start = rs;
    C->n = rs[nr];
    row_offsets(C, ro);
    C->row_off = (const long(*)[6])ro;
    int *rof = c_alloc(c, C->n, sizeof *rof);
    uint8_t *nb = c_alloc(c, C->n, 1);
    uint32_t *sid = c_alloc(c, C->n, sizeof *sid);
    int32_t *child = c_alloc(c, 7 * C->n, sizeof *child);
    F->par = c_alloc(c, 2 * F->n, sizeof *F->par);
    if (!rof || !nb || !sid || !child || !F->par)
        return err_set(e, ERR_NOMEM, "cannot allocate the multigrid hierarchy");
    for (int r = 0; r < nr; r++) {
        int p = parity(rg[r]);
        for (size_t i = rs[r]; i < rs[r + 1]; i++) {
            rof[i] = r;
            int col = rc0[r] + (int)(i - rs[r]);
            for (int d = 0; d < 6; d++) {
                int kk = r + dir_dk[d];
                int cc = col + (d == 0 ? 1 : d == 3 ? -1 : (d == 1 || d == 5) ? p : p - 1);
                if (kk >= 0 && kk < nr && cc >= rc0[kk] && cc < rc0[kk] + (int)(rs[kk + 1] - rs[kk]))
                    nb[i] |= (uint8_t)(1u << d);
            }
        }
    }
    C->row_of = rof, C->nb = nb, C->sid = sid, C->child = child;
    for (size_t i = 0; i < 7 * C->n; i++)
        child[i] = -1;
    for (size_t f = 0; f < F->n; f++) {
        int G[2], Cc[2];
        int np = fine_parents(F->row_g[F->row_of[f]], node_col(F, f), G, Cc);
        long P[2];
        for (int q = 0; q < 2; q++)
            P[q] = (long)rs[G[q] - Gmin] + (Cc[q] - rc0[G[q] - Gmin]);
        F->par[2 * f] = (int32_t)P[0], F->par[2 * f + 1] = (int32_t)P[1];
        if (np == 1) {
            child[7 * P[0]] = (int32_t)f;
        } else {
            int d = coarse_dir(G[0], Cc[0], G[1], Cc[1]);
            child[7 * P[0] + 1 + d] = (int32_t)f;
            child[7 * P[1] + 1 + (d + 3) % 6] = (int32_t)f;
        }
    }
    C->pad = max_offset(C);

    /* Galerkin rows: A_c[P, Q] = sum_(f child of P) sum_(g: A_fg != 0) w_fP A_fg w_gQ,
     * assembled a block of rows at a time (GALERKIN_BLOCK nodes, or a row) and reduced at
     * once to the distinct stencils, numbered in node order: the transient buffers are a
     * block's and the distinct stencils', not 28 doubles a coarse node. */
    size_t maxlen = 1;
    for (int r = 0; r < nr; r++)
        maxlen = rs[r + 1] - rs[r] > maxlen ? rs[r + 1] - rs[r] : maxlen;
    size_t bcap = C->n < GALERKIN_BLOCK ? C->n : GALERKIN_BLOCK;
    bcap = maxlen > bcap ? maxlen : bcap;
    size_t ucap = 64, hcap = 128, nst = 0;
    double *acc = malloc(bcap * ST * sizeof *acc), *uq = malloc(ucap * ST * sizeof *uq);
    hslot *ht = calloc(hcap, sizeof *ht);
    err_code rc = acc && uq && ht ? ERR_OK : err_set(e, ERR_NOMEM, "cannot allocate the multigrid hierarchy");
    int bad = 0;
    const int par = C->n >= PAR_MIN, nt = c->nt;
    for (int ra = 0; !rc && ra < nr;) {
        int rb = ra + 1;
        while (rb < nr && rs[rb + 1] - rs[ra] <= bcap)
            rb++;
        const size_t P0 = rs[ra];
#pragma omp parallel for schedule(static) num_threads(nt) if (par) reduction(| : bad)
        for (int r = ra; r < rb; r++)
            for (size_t P = rs[r]; P < rs[r + 1]; P++) {
                double *a = acc + (P - P0) * ST;
                memset(a, 0, ST * sizeof *a);
                for (int cs = 0; cs < 7; cs++) {
                    int32_t f = child[7 * P + (size_t)cs];
                    if (f < 0)
                        continue;
                    double wf = cs == 0 ? 1.0 : 0.5;
                    const double *sf = F->st + (size_t)F->sid[f] * ST;
                    const long *off = F->row_off[F->row_of[f]];
                    unsigned m = F->nb[f];
                    for (int bl = 0; bl < 7; bl++) {
                        if (bl > 0 && !(m >> (bl - 1) & 1))
                            continue;
                        long g = bl == 0 ? f : f + off[bl - 1];
                        const double *B = sf + 4 * bl;
                        int32_t q0 = F->par[2 * g], q1 = F->par[2 * g + 1];
                        int nq = q0 == q1 ? 1 : 2;
                        for (int q = 0; q < nq; q++) {
                            double w = wf * (nq == 1 ? 1.0 : 0.5);
                            int sl = slot_of(C, P, q == 0 ? q0 : q1);
                            if (sl < 0) {
                                bad = 1;
                                continue;
                            }
                            double *t = a + 4 * sl;
                            t[0] += w * B[0], t[1] += w * B[1], t[2] += w * B[2], t[3] += w * B[3];
                        }
                    }
                }
            }
        /* the block's stencils into the distinct ones, in node order */
        for (size_t P = P0; !rc && P < rs[rb]; P++) {
            const double *a = acc + (P - P0) * ST;
            uint64_t h = hash_st(a);
            size_t k = (size_t)h & (hcap - 1);
            for (;;) {
                if (!ht[k].used) {
                    if (nst == ucap) {
                        double *nu = realloc(uq, 2 * ucap * ST * sizeof *uq);
                        if (!nu) {
                            rc = err_set(e, ERR_NOMEM, "cannot allocate the multigrid hierarchy");
                            break;
                        }
                        uq = nu, ucap *= 2;
                    }
                    ht[k].used = 1, ht[k].h = h, ht[k].id = (uint32_t)nst;
                    memcpy(uq + nst * ST, a, ST * sizeof *a);
                    sid[P] = (uint32_t)nst++;
                    if (2 * nst > hcap && !(ht = ht_grow(ht, &hcap)))
                        rc = err_set(e, ERR_NOMEM, "cannot allocate the multigrid hierarchy");
                    break;
                }
                if (ht[k].h == h && !memcmp(uq + (size_t)ht[k].id * ST, a, ST * sizeof *a)) {
                    sid[P] = ht[k].id;
                    break;
                }
                k = (k + 1) & (hcap - 1);
            }
        }
        ra = rb;
    }
    size_t extra = bcap * ST * sizeof *acc + ucap * ST * sizeof *uq + hcap * sizeof *ht;
    c->peak_extra = extra > c->peak_extra ? extra : c->peak_extra;
    free(acc);
    free(ht);
    if (!rc && bad)
        rc = err_set(e, ERR_INTERNAL, "multigrid coarsening coupled non-neighbours");
    if (!rc) {
        C->nst = nst;
        C->st = c_alloc(c, nst * ST, sizeof(double));
        C->dinv = c_alloc(c, nst * 4, sizeof(double));
        if (!C->st || !C->dinv)
            rc = err_set(e, ERR_NOMEM, "cannot allocate the multigrid hierarchy");
        else
            memcpy(C->st, uq, nst * ST * sizeof *uq);
    }
    free(uq);
    if (!rc)
        fill_dinv(C);
    return rc;
}

static err_code level_vectors(ctx *c, level *L, int need_b)
{
    for (int q = 0; q < 2; q++) {
        if (need_b && !(L->b[q] = c_vec(c, L)))
            return ERR_NOMEM;
        if (!(L->x[q] = c_vec(c, L)) || !(L->t[q] = c_vec(c, L)) || !(L->d[q] = c_vec(c, L)))
            return ERR_NOMEM;
    }
    L->part = c_alloc(c, (size_t)L->nrows + 1, sizeof(double));
    return L->part ? ERR_OK : ERR_NOMEM;
}

/* ---- smoothing ---------------------------------------------------------------------- */

static uint64_t splitmix(uint64_t z)
{
    z += 0x9e3779b97f4a7c15ull;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

/* o = Dinv t per node (o may alias t). */
static void level_dinv(const ctx *c, const level *L, double *const t[2], double *o[2])
{
    const int par = L->n >= PAR_MIN, nt = c->nt;
#pragma omp parallel for schedule(static) num_threads(nt) if (par)
    for (int k = L->k0; k < L->k1; k++)
        for (size_t i = L->row_start[k]; i < L->row_start[k + 1]; i++) {
            const double *m = L->dinv + 4 * (size_t)L->sid[i];
            double tx = t[0][i], ty = t[1][i];
            o[0][i] = m[0] * tx + m[1] * ty;
            o[1][i] = m[2] * tx + m[3] * ty;
        }
}

/* Largest eigenvalue of D^-1 A by power iteration from a fixed pseudo-random vector.  The
 * estimate (Av).D^-1(Av) / v.Av is the Rayleigh quotient of A^1/2 D^-1 A^1/2 (same spectrum)
 * at A^1/2 v: a lower bound.  The smoother's interval reaches 1.1 times it, and a degree-2
 * Chebyshev sweep still damps up to about 1.25 times that. */
static void estimate_lmax(const ctx *c, level *L)
{
    for (size_t i = L->vlo; i < L->vhi; i++) {
        L->x[0][i] = (double)(splitmix(2 * i) >> 11) * 0x1.0p-53 - 0.5;
        L->x[1][i] = (double)(splitmix(2 * i + 1) >> 11) * 0x1.0p-53 - 0.5;
    }
    double lam = 0.0;
    for (int it = 0; it < POWER_STEPS; it++) {
        level_apply(c, L, L->x, NULL, L->t); /* t = A v */
        double vav = level_dot(c, L, L->x, L->t);
        level_dinv(c, L, L->t, L->d); /* d = D^-1 A v */
        double vdv = level_dot(c, L, L->t, L->d); /* (Av).D^-1(Av) */
        lam = vdv > 0 && vav > 0 ? vdv / vav : lam;
        double nrm = sqrt(level_dot(c, L, L->d, L->d));
        if (!(nrm > 0))
            break;
        for (size_t i = L->row_start[L->k0]; i < L->row_start[L->k1]; i++)
            L->x[0][i] = L->d[0][i] / nrm, L->x[1][i] = L->d[1][i] / nrm;
    }
    L->lmax = lam > 0 ? lam : 1.0;
}

/* Chebyshev smoothing of A x = b with D^-1 A on [lmax/ratio, 1.1 lmax] (Saad, Iterative
 * Methods, alg. 12.1).  The error propagator is a polynomial in D^-1 A, self-adjoint in the
 * A inner product, so the same sweep before and after the coarse correction keeps the
 * V-cycle symmetric, as conjugate gradients need.  zero: x starts at 0. */
static void chebyshev(const ctx *c, level *L, int zero)
{
    const double beta = 1.1 * L->lmax, alpha = beta / CHEB_RATIO;
    const double theta = 0.5 * (beta + alpha), delta = 0.5 * (beta - alpha);
    const double sigma = theta / delta;
    double rho_old = 1.0 / sigma;
    const int par = L->n >= PAR_MIN, nt = c->nt;
    for (int step = 0; step < CHEB_DEG; step++) {
        if (step > 0 || !zero)
            level_apply(c, L, L->x, L->b, L->t); /* t = b - A x */
        const double *tx = (step > 0 || !zero) ? L->t[0] : L->b[0];
        const double *ty = (step > 0 || !zero) ? L->t[1] : L->b[1];
        double c1, c2;
        if (step == 0) {
            c1 = 0.0, c2 = 1.0 / theta;
        } else {
            double rho = 1.0 / (2.0 * sigma - rho_old);
            c1 = rho * rho_old, c2 = 2.0 * rho / delta;
            rho_old = rho;
        }
        const int first_zero = step == 0 && zero;
        double *xx = L->x[0], *xy = L->x[1], *dx = L->d[0], *dy = L->d[1];
#pragma omp parallel for schedule(static) num_threads(nt) if (par)
        for (int k = L->k0; k < L->k1; k++)
            for (size_t i = L->row_start[k]; i < L->row_start[k + 1]; i++) {
                const double *m = L->dinv + 4 * (size_t)L->sid[i];
                double rx = m[0] * tx[i] + m[1] * ty[i], ry = m[2] * tx[i] + m[3] * ty[i];
                double ux = c1 * dx[i] + c2 * rx, uy = c1 * dy[i] + c2 * ry;
                dx[i] = ux, dy[i] = uy;
                xx[i] = first_zero ? ux : xx[i] + ux;
                xy[i] = first_zero ? uy : xy[i] + uy;
            }
    }
}

/* ---- the coarsest level ----------------------------------------------------------------- */

/* Dense Cholesky of A + sigma Z Z^T, Z the orthonormal null modes (the translations, and
 * the rotation when k_t = 0; the interpolation reproduces them, so A_c Z = 0).  The
 * right-hand side is orthogonal to Z, so the solve returns the pseudo-inverse solution. */
static err_code coarsest_setup(ctx *c, level *L, int lev, err_t *e)
{
    size_t n = L->n, N = 2 * n;
    L->nz = c->rot_null ? 3 : 2;
    L->dense = c_alloc(c, N * N, sizeof(double));
    L->zmode = c_alloc(c, (size_t)L->nz * N, sizeof(double));
    L->on = c_alloc(c, n, 1);
    if (!L->dense || !L->zmode || !L->on)
        return err_set(e, ERR_NOMEM, "cannot allocate the coarsest multigrid level");
    double *M = L->dense, *Z = L->zmode;
    for (size_t i = 0; i < n; i++) {
        const double *s = L->st + (size_t)L->sid[i] * ST;
        const long *off = L->row_off[L->row_of[i]];
        for (int q = 0; q < 4; q++)
            M[(2 * i + (size_t)(q / 2)) * N + 2 * i + (size_t)(q % 2)] += s[q];
        for (int d = 0; d < 6; d++) {
            if (!(L->nb[i] >> d & 1))
                continue;
            size_t j = (size_t)((long)i + off[d]);
            for (int q = 0; q < 4; q++)
                M[(2 * i + (size_t)(q / 2)) * N + 2 * j + (size_t)(q % 2)] += s[4 + 4 * d + q];
        }
    }
    double tr = 0.0;
    for (size_t i = 0; i < N; i++)
        for (size_t j = i + 1; j < N; j++)
            M[i * N + j] = M[j * N + i] = 0.5 * (M[i * N + j] + M[j * N + i]);
    for (size_t i = 0; i < N; i++)
        tr += M[i * N + i];
    /* nodes with a zero diagonal block are decoupled (their fine children have no bond):
     * they stay out of the modes, their rows stay zero and their pivots are dropped */
    uint8_t *on = L->on;
    double nc = 0;
    for (size_t i = 0; i < n; i++) {
        on[i] = M[2 * i * N + 2 * i] + M[(2 * i + 1) * N + 2 * i + 1] > 0.0;
        nc += on[i];
    }
    if (nc == 0)
        nc = 1;
    double sigma = tr / (2.0 * nc);
    double scale = ldexp(1.0, lev); /* level spacing in fine spacings */
    double mx = 0, my = 0;
    for (size_t i = 0; i < n; i++) {
        Z[2 * i] = on[i] / sqrt(nc);
        Z[N + 2 * i + 1] = on[i] / sqrt(nc);
    }
    if (c->rot_null) {
        double *R = Z + 2 * N, nr = 0;
        for (size_t i = 0; i < n; i++) {
            int k = L->row_of[i];
            double xi = ((double)node_col(L, i) + 0.5 * parity(L->row_g[k])) * scale;
            double yi = (double)L->row_g[k] * LATTICE_SIN60 * scale;
            R[2 * i] = -yi, R[2 * i + 1] = xi;
            mx += on[i] * xi, my += on[i] * yi;
        }
        mx /= nc, my /= nc;
        for (size_t i = 0; i < n; i++) {
            R[2 * i] = on[i] ? R[2 * i] + my : 0.0;
            R[2 * i + 1] = on[i] ? R[2 * i + 1] - mx : 0.0;
            nr += R[2 * i] * R[2 * i] + R[2 * i + 1] * R[2 * i + 1];
        }
        for (size_t i = 0; i < N; i++)
            R[i] = nr > 0 ? R[i] / sqrt(nr) : 0.0;
    }
    for (int z = 0; z < L->nz; z++)
        for (size_t i = 0; i < N; i++)
            for (size_t j = 0; j < N; j++)
                M[i * N + j] += sigma * Z[(size_t)z * N + i] * Z[(size_t)z * N + j];
    /* in-place Cholesky, lower triangle; a pivot lost to round-off is dropped */
    for (size_t j = 0; j < N; j++) {
        double dj = M[j * N + j];
        for (size_t k = 0; k < j; k++)
            dj -= M[j * N + k] * M[j * N + k];
        double ljj = dj > 1e-14 * sigma ? sqrt(dj) : 0.0;
        M[j * N + j] = ljj;
        for (size_t i = j + 1; i < N; i++) {
            double v = M[i * N + j];
            for (size_t k = 0; k < j; k++)
                v -= M[i * N + k] * M[j * N + k];
            M[i * N + j] = ljj > 0 ? v / ljj : 0.0;
        }
    }
    return ERR_OK;
}

static void coarsest_solve(level *L)
{
    size_t n = L->n, N = 2 * n;
    const double *M = L->dense, *Z = L->zmode;
    double *y = L->packed;
    for (size_t i = 0; i < n; i++)
        y[2 * i] = L->b[0][i], y[2 * i + 1] = L->b[1][i];
    for (int pass = 0; pass < 2; pass++) {
        if (pass == 1) { /* L L^T y = y */
            for (size_t i = 0; i < N; i++) {
                double s = y[i];
                for (size_t k = 0; k < i; k++)
                    s -= M[i * N + k] * y[k];
                y[i] = M[i * N + i] > 0 ? s / M[i * N + i] : 0.0;
            }
            for (size_t i = N; i-- > 0;) {
                double s = y[i];
                for (size_t k = i + 1; k < N; k++)
                    s -= M[k * N + i] * y[k];
                y[i] = M[i * N + i] > 0 ? s / M[i * N + i] : 0.0;
            }
        }
        for (int z = 0; z < L->nz; z++) { /* y -= Z Z^T y, before and after */
            double s = 0;
            for (size_t i = 0; i < N; i++)
                s += Z[(size_t)z * N + i] * y[i];
            for (size_t i = 0; i < N; i++)
                y[i] -= s * Z[(size_t)z * N + i];
        }
    }
    for (size_t i = 0; i < n; i++)
        L->x[0][i] = y[2 * i], L->x[1][i] = y[2 * i + 1];
}

/* ---- the V-cycle ------------------------------------------------------------------------ */

/* x_l = V-cycle approximation of A_l^-1 b_l: pre-smoothing, the coarse correction with
 * restriction P^T and prolongation P (interpolation weights 1 and 1/2), post-smoothing. */
static void vcycle(const ctx *c, int l)
{
    level *L = (level *)&c->lv[l];
    if (l == c->nlev - 1) {
        if (L->dense) {
            coarsest_solve(L);
        } else {
            chebyshev(c, L, 1);
            for (int k = 0; k < 4; k++)
                chebyshev(c, L, 0);
        }
        return;
    }
    level *C = (level *)&c->lv[l + 1];
    chebyshev(c, L, 1);
    level_apply(c, L, L->x, L->b, L->t);
    if (L->split)
        par_exchange(L->t, 2, L->node0, L->need_restrict);
    {
        const int par = C->n >= PAR_MIN, nt = c->nt;
        const double *tx = L->t[0], *ty = L->t[1];
        double *bx = C->b[0], *by = C->b[1];
        const int32_t *ch = C->child;
#pragma omp parallel for schedule(static) num_threads(nt) if (par)
        for (int k = C->rk0; k < C->rk1; k++)
            for (size_t P = C->row_start[k]; P < C->row_start[k + 1]; P++) {
                const int32_t *q = ch + 7 * P;
                double sx = 0.0, sy = 0.0;
                for (int s = 1; s < 7; s++)
                    if (q[s] >= 0)
                        sx += tx[q[s]], sy += ty[q[s]];
                sx *= 0.5, sy *= 0.5;
                if (q[0] >= 0)
                    sx += tx[q[0]], sy += ty[q[0]];
                bx[P] = sx, by[P] = sy;
            }
    }
    if (C->gather_b) { /* the levels below are solved whole, alike on every rank */
        par_allgather_inplace(C->b[0], C->node0);
        par_allgather_inplace(C->b[1], C->node0);
    }
    vcycle(c, l + 1);
    if (C->split)
        par_exchange(C->x, 2, C->node0, C->need_prolong);
    {
        const int par = L->n >= PAR_MIN, nt = c->nt;
        const double *cx = C->x[0], *cy = C->x[1];
        double *xx = L->x[0], *xy = L->x[1];
        const int32_t *pa = L->par;
#pragma omp parallel for schedule(static) num_threads(nt) if (par)
        for (int k = L->k0; k < L->k1; k++)
            for (size_t i = L->row_start[k]; i < L->row_start[k + 1]; i++) {
                int32_t p0 = pa[2 * i], p1 = pa[2 * i + 1];
                xx[i] += 0.5 * (cx[p0] + cx[p1]); /* exact when p0 == p1 */
                xy[i] += 0.5 * (cy[p0] + cy[p1]);
            }
    }
    chebyshev(c, L, 0);
}

/* ---- conjugate gradients ------------------------------------------------------------------ */

/* Removes the null-space components of v: the mean of each component, and, when k_t = 0,
 * the rigid rotation about the centroid, over the nodes that keep a bond; a node with no
 * intact bond is no unknown and is set to 0.  Sums per row, added in row order. */
static void project(const ctx *c, double *v[2])
{
    const level *L = &c->lv[0];
    const int par = L->n >= PAR_MIN, nt = c->nt;
    double *part = c->part3;
    const double *X = c->fx, *Y = c->fy;
    const uint8_t *act = L->nb;
    const double cx = c->cx, cy = c->cy;
    const int rot = c->rot_null;
#pragma omp parallel for schedule(static) num_threads(nt) if (par)
    for (int k = L->k0; k < L->k1; k++) {
        double sx = 0.0, sy = 0.0, sr = 0.0;
        for (size_t i = L->row_start[k]; i < L->row_start[k + 1]; i++) {
            if (!act[i])
                continue;
            sx += v[0][i], sy += v[1][i];
            if (rot)
                sr += -(Y[i] - cy) * v[0][i] + (X[i] - cx) * v[1][i];
        }
        part[3 * k] = sx, part[3 * k + 1] = sy, part[3 * k + 2] = sr;
    }
    if (L->split)
        par_allgather_inplace(part, c->rlo3);
    double sx = 0.0, sy = 0.0, sr = 0.0;
    for (int k = 0; k < L->nrows; k++)
        sx += part[3 * k], sy += part[3 * k + 1], sr += part[3 * k + 2];
    const double mx = sx / c->nact, my = sy / c->nact;
    const double w = sr * c->rnorm * c->rnorm; /* component along the rotation, over its norm squared */
#pragma omp parallel for schedule(static) num_threads(nt) if (par)
    for (int k = L->k0; k < L->k1; k++)
        for (size_t i = L->row_start[k]; i < L->row_start[k + 1]; i++) {
            if (!act[i]) {
                v[0][i] = v[1][i] = 0.0;
                continue;
            }
            v[0][i] -= mx, v[1][i] -= my;
            if (rot) {
                v[0][i] -= w * -(Y[i] - cy);
                v[1][i] -= w * (X[i] - cx);
            }
        }
}

static void precondition(const ctx *c, solver_kind kind, double *r[2], double *z[2])
{
    const level *L = &c->lv[0];
    if (kind == SOLVER_PCG_MG) {
        vcycle(c, 0); /* lv[0].b is r, lv[0].x is z */
    } else if (kind == SOLVER_PCG_JACOBI) {
        level_dinv(c, L, r, z);
    } else {
        memcpy(z[0] + L->vlo, r[0] + L->vlo, (L->vhi - L->vlo) * sizeof(double));
        memcpy(z[1] + L->vlo, r[1] + L->vlo, (L->vhi - L->vlo) * sizeof(double));
    }
    project(c, z);
}

const char *solve_method_name(solver_kind kind)
{
    switch (kind) {
    case SOLVER_PCG_MG: return "pcg-mg";
    case SOLVER_PCG_JACOBI: return "pcg-jacobi";
    case SOLVER_CG: return "cg";
    }
    return "unknown";
}

/* The nodes of L that rows [k0, k1) of L read through one offset table (apply), or the
 * nodes of L that nodes [i0, i1) of another level read through an index table idx of
 * stride w (restriction: children; prolongation: parents), as [lo, hi) within [0, n). */
static void reach_apply(const level *L, int k0, int k1, size_t out[2])
{
    long lo = k0 < k1 ? (long)L->row_start[k0] : 0, hi = k0 < k1 ? (long)L->row_start[k1] : 0;
    for (int k = k0; k < k1; k++) {
        if (L->row_start[k + 1] == L->row_start[k])
            continue;
        for (int d = 0; d < 6; d++) {
            long a = (long)L->row_start[k] + L->row_off[k][d];
            long b = (long)L->row_start[k + 1] + L->row_off[k][d];
            lo = a < lo ? a : lo, hi = b > hi ? b : hi;
        }
    }
    lo = lo < 0 ? 0 : lo, hi = hi > (long)L->n ? (long)L->n : hi;
    out[0] = (size_t)lo, out[1] = (size_t)(hi > lo ? hi : lo);
}

static void reach_index(const int32_t *idx, int w, size_t i0, size_t i1, size_t out[2])
{
    long lo = LONG_MAX, hi = LONG_MIN;
    for (size_t i = i0; i < i1; i++)
        for (int q = 0; q < w; q++) {
            long v = idx[(size_t)w * i + (size_t)q];
            if (v >= 0)
                lo = v < lo ? v : lo, hi = v + 1 > hi ? v + 1 : hi;
        }
    out[0] = lo < hi ? (size_t)lo : 0, out[1] = lo < hi ? (size_t)hi : 0;
}

/* Each rank's rows of each level.  The fine rows are split as the dynamic stage splits
 * them (par_split_rows); a coarse row goes to the rank of the fine row under it (row 2G of
 * coarse row G), so a rank's coarse rows lie over its fine rows and its restriction and
 * prolongation reach one row beyond them.  Going down, the rows per rank halve; the first
 * level on which a rank would have fewer than SPLIT_MIN_ROWS rows, and every level below,
 * is gathered: every rank holds it whole and solves it alike (so is the coarsest level of
 * the multigrid hierarchy, which has its dense solve).  Without enough fine rows every rank
 * solves the whole plate alone. */
static err_code split_levels(ctx *c, int last_gathered)
{
    for (int l = 0; l < c->nlev; l++) {
        level *L = &c->lv[l];
        L->split = L->gather_b = 0;
        L->k0 = L->rk0 = 0, L->k1 = L->rk1 = L->nrows;
        L->vlo = 0, L->vhi = L->n;
    }
    const int R = c->R, me = c->me;
    if (R < 2)
        return ERR_OK;
    for (int l = 0; l < c->nlev; l++) {
        level *L = &c->lv[l];
        if (l > 0 && !c->lv[l - 1].split)
            break;
        if (!(L->row0 = c_alloc(c, (size_t)R + 1, sizeof *L->row0)) ||
            !(L->node0 = c_alloc(c, (size_t)R + 1, sizeof *L->node0)) ||
            !(L->rlo = c_alloc(c, (size_t)R + 1, sizeof *L->rlo)))
            return ERR_NOMEM;
        if (l == 0) {
            par_split_rows(L->row_start, L->nrows, R, L->row0);
        } else {
            const level *F = &c->lv[l - 1];
            int r = 0;
            L->row0[0] = 0;
            for (int q = 1; q < R; q++) {
                for (;;) {
                    int kf = 2 * L->row_g[r < L->nrows ? r : L->nrows - 1] - F->row_g[0];
                    kf = kf < 0 ? 0 : kf >= F->nrows ? F->nrows - 1 : kf;
                    if (r >= L->nrows || kf >= F->row0[q])
                        break;
                    r++;
                }
                L->row0[q] = r;
            }
            L->row0[R] = L->nrows;
        }
        int least = L->nrows;
        for (int q = 0; q < R; q++) {
            L->node0[q] = L->row_start[L->row0[q]];
            L->rlo[q] = (size_t)L->row0[q];
            least = L->row0[q + 1] - L->row0[q] < least ? L->row0[q + 1] - L->row0[q] : least;
        }
        L->node0[R] = L->n, L->rlo[R] = (size_t)L->nrows;
        L->split = least >= SPLIT_MIN_ROWS && !(last_gathered && l == c->nlev - 1);
        if (l == 0 && !L->split)
            return ERR_OK; /* too few rows: every rank solves the whole plate alone */
        L->rk0 = L->row0[me], L->rk1 = L->row0[me + 1];
        if (!L->split) {
            L->gather_b = 1;
            break;
        }
        L->k0 = L->rk0, L->k1 = L->rk1;
    }
    for (int l = 0; l < c->nlev && c->lv[l].split; l++) {
        level *L = &c->lv[l];
        L->need_apply = c_alloc(c, (size_t)R, sizeof *L->need_apply);
        if (!L->need_apply)
            return ERR_NOMEM;
        for (int q = 0; q < R; q++)
            reach_apply(L, L->row0[q], L->row0[q + 1], L->need_apply[q]);
        if (l + 1 < c->nlev) {
            const level *C = &c->lv[l + 1];
            L->need_restrict = c_alloc(c, (size_t)R, sizeof *L->need_restrict);
            if (!L->need_restrict)
                return ERR_NOMEM;
            for (int q = 0; q < R; q++)
                reach_index(C->child, 7, C->row_start[C->row0[q]], C->row_start[C->row0[q + 1]],
                            L->need_restrict[q]);
        }
        if (l > 0) {
            const level *F = &c->lv[l - 1];
            L->need_prolong = c_alloc(c, (size_t)R, sizeof *L->need_prolong);
            if (!L->need_prolong)
                return ERR_NOMEM;
            for (int q = 0; q < R; q++)
                reach_index(F->par, 2, F->node0[q], F->node0[q + 1], L->need_prolong[q]);
        }
    }
    for (int l = 0; l < c->nlev && c->lv[l].split; l++) { /* what this rank's vectors hold */
        level *L = &c->lv[l];
        size_t lo = L->node0[me], hi = L->node0[me + 1];
        size_t(*nd[3])[2] = {L->need_apply, L->need_restrict, L->need_prolong};
        for (int k = 0; k < 3; k++)
            if (nd[k] && nd[k][me][1] > nd[k][me][0]) {
                lo = nd[k][me][0] < lo ? nd[k][me][0] : lo;
                hi = nd[k][me][1] > hi ? nd[k][me][1] : hi;
            }
        L->vlo = lo, L->vhi = hi;
    }
    if (c->lv[0].split) {
        if (!(c->rlo3 = c_alloc(c, (size_t)R + 1, sizeof *c->rlo3)))
            return ERR_NOMEM;
        for (int q = 0; q <= R; q++)
            c->rlo3[q] = 3 * c->lv[0].rlo[q];
    }
    return ERR_OK;
}

bool solve_split_ranks(const lattice_t *lat, solver_kind kind, int ranks)
{
    if (ranks < 2 || lat->nrows < 1)
        return false;
    int row0[ranks + 1];
    par_split_rows(lat->row_start, lat->nrows, ranks, row0);
    for (int q = 0; q < ranks; q++)
        if (row0[q + 1] - row0[q] < SPLIT_MIN_ROWS)
            return false;
    /* a multigrid solve of a plate at most the coarsest level's size has no other level */
    return !(kind == SOLVER_PCG_MG && lat->n <= COARSE_MAX);
}

/* The coarse levels, their vectors and the coarsest level's factor: no message. */
static err_code build_hierarchy(ctx *c, err_t *e)
{
    c->nlev = 1;
    while (c->nlev < MAX_LEVELS && c->lv[c->nlev - 1].n > COARSE_MAX) {
        level *F = &c->lv[c->nlev - 1], *C = &c->lv[c->nlev];
        err_code rc = coarsen(c, F, C, e);
        if (rc)
            return rc;
        c->nlev++;
        if (C->n * 10 > F->n * 7) /* coarsening stalled */
            break;
    }
    level *B = &c->lv[c->nlev - 1];
    if (B->n <= DENSE_MAX) {
        B->packed = c_alloc(c, 2 * B->n, sizeof(double));
        if (!B->packed)
            return err_set(e, ERR_NOMEM, "cannot allocate the coarsest multigrid level");
        return coarsest_setup(c, B, c->nlev - 1, e);
    }
    return ERR_OK;
}

/* The smoothers' spectral bounds, on the split levels together with the other ranks. */
static void estimate_levels(ctx *c)
{
    level *B = &c->lv[c->nlev - 1];
    for (int l = 0; l < c->nlev - 1; l++)
        estimate_lmax(c, &c->lv[l]);
    if (!B->dense)
        estimate_lmax(c, B);
}

err_code solve_static(const lattice_t *lat, double kn, double kt, const double *bx,
                      const double *by, double *ux, double *uy, const solve_opts *o,
                      solve_stats *st, err_t *e)
{
    double t0 = omp_get_wtime();
    solve_opts op = o ? *o : (solve_opts){0};
    if (op.tol <= 0)
        op.tol = 1e-10;
    if (op.max_iter <= 0)
        op.max_iter = 20000;
    solve_stats s = {.method = solve_method_name(op.kind), .levels = 1};
    if (st)
        *st = s;
    if (op.kind != SOLVER_PCG_MG && op.kind != SOLVER_PCG_JACOBI && op.kind != SOLVER_CG)
        return err_set(e, ERR_INTERNAL, "unknown static solver kind %d", (int)op.kind);
    if (!(kn > 0) || !(kt >= 0) || !isfinite(kn) || !isfinite(kt))
        return err_set(e, ERR_SOLVE, "bond stiffnesses k_n = %g, k_t = %g: expected k_n > 0, k_t >= 0", kn, kt);
    if (lat->n == 0)
        return ERR_OK;

    ctx c = {0};
    c.R = op.split ? par_size() : 1, c.me = op.split ? par_rank() : 0;
    c.nt = op.threads_hint > 0 ? op.threads_hint : omp_get_max_threads();
    c.kn = kn, c.kt = kt;
    c.rot_null = kt <= 1e-12 * kn;
    c.fx = lat->x, c.fy = lat->y;
    level *L = &c.lv[0];
    L->nrows = lat->nrows;
    L->row_g = lat->row_g, L->row_c0 = lat->row_c0, L->row_start = lat->row_start;
    L->row_off = (const long(*)[6])lat->row_off;
    L->row_of = lat->row_of;
    L->n = lat->n;
    L->nb = lat->mask;
    L->pad = max_offset(L);
    err_code rc = ERR_OK;
    double ts = omp_get_wtime();
    uint32_t *sid = c_alloc(&c, L->n, sizeof *sid);
    L->st = c_alloc(&c, 64 * ST, sizeof(double));
    L->dinv = c_alloc(&c, 64 * 4, sizeof(double));
    c.part3 = c_alloc(&c, 3 * (size_t)L->nrows + 3, sizeof(double));
    double *u[2] = {0}, *r[2] = {0}, *p[2] = {0}, *q[2] = {0}, *b[2] = {0};
    if (!sid || !L->st || !L->dinv || !c.part3) {
        rc = err_set(e, ERR_NOMEM, "cannot allocate the static solver's work space (%zu nodes)", L->n);
        goto agree;
    }
    for (size_t i = 0; i < L->n; i++)
        sid[i] = lat->mask[i];
    L->sid = sid;
    fine_stencils(&c, L);

    { /* active nodes; centroid and norm of the rotation mode (-(y - cy), x - cx) */
        double sx = 0, sy = 0, s2 = 0, na = 0;
        for (size_t i = 0; i < L->n; i++)
            if (lat->mask[i])
                sx += lat->x[i], sy += lat->y[i], na += 1;
        c.nact = na > 0 ? na : 1;
        c.cx = sx / c.nact, c.cy = sy / c.nact;
        for (size_t i = 0; i < L->n; i++)
            if (lat->mask[i])
                s2 += (lat->x[i] - c.cx) * (lat->x[i] - c.cx) + (lat->y[i] - c.cy) * (lat->y[i] - c.cy);
        c.rnorm = s2 > 0 ? 1.0 / sqrt(s2) : 0.0;
    }

    ts = omp_get_wtime();
    if (op.kind == SOLVER_PCG_MG) {
        rc = build_hierarchy(&c, e);
        s.levels = c.nlev;
    } else {
        c.nlev = 1;
    }
    if (!rc && split_levels(&c, op.kind == SOLVER_PCG_MG))
        rc = err_set(e, ERR_NOMEM, "cannot allocate the static solver's decomposition");
    /* the vectors, once it is known which nodes each rank's hold */
    for (int k = 0; !rc && k < 2; k++) {
        u[k] = c_vec(&c, L), r[k] = c_vec(&c, L), p[k] = c_vec(&c, L);
        q[k] = c_vec(&c, L), b[k] = c_vec(&c, L);
        if (!u[k] || !r[k] || !p[k] || !q[k] || !b[k])
            rc = err_set(e, ERR_NOMEM, "cannot allocate the static solver's work space (%zu nodes)", L->n);
    }
    for (int l = 0; !rc && l < c.nlev; l++)
        if (level_vectors(&c, &c.lv[l], l > 0))
            rc = err_set(e, ERR_NOMEM, "cannot allocate the multigrid vectors");
    if (!rc)
        L->b[0] = r[0], L->b[1] = r[1]; /* the V-cycle's fine right-hand side is the residual */
    if (!rc && op.hold && c.R > 1 &&
        (!L->split || L->vlo < op.hold[c.me][0] || L->vhi > op.hold[c.me][1]))
        rc = err_set(e, ERR_INTERNAL, "the static solve reads nodes %zu to %zu (split %d), outside the %zu to %zu "
                     "this rank holds", L->vlo, L->vhi, L->split, op.hold[c.me][0], op.hold[c.me][1]);
agree:
    /* Every rank has allocated what it needs, or none goes on: the rest sends messages. */
    if (c.R > 1 && par_any(rc != ERR_OK) && !rc)
        rc = err_set(e, ERR_RANKS, "another rank could not set up the static solver");
    if (rc)
        goto done;
    if (op.kind == SOLVER_PCG_MG)
        estimate_levels(&c);
    s.setup_seconds = omp_get_wtime() - ts;
    for (int l = 0; l < c.nlev; l++)
        s.levels_split += c.lv[l].split;
    s.ranks = L->split ? c.R : 1;

    const size_t vlo = L->vlo, vn = L->vhi - L->vlo;
    /* [h0, h1): what this rank's bx, by, ux, uy hold */
    const size_t h0 = L->split && op.hold ? op.hold[c.me][0] : 0, h1 = L->split && op.hold ? op.hold[c.me][1] : L->n;
    memcpy(b[0] + vlo, bx + vlo, vn * sizeof(double));
    memcpy(b[1] + vlo, by + vlo, vn * sizeof(double));
    project(&c, b);
    memcpy(u[0] + vlo, ux + vlo, vn * sizeof(double));
    memcpy(u[1] + vlo, uy + vlo, vn * sizeof(double));
    project(&c, u);
    double *z[2] = {L->x[0], L->x[1]};
    const double bn = sqrt(level_dot(&c, L, b, b));
    if (!(bn > 0)) { /* no load: the answer is no displacement */
        memset(ux + h0, 0, (h1 - h0) * sizeof(double));
        memset(uy + h0, 0, (h1 - h0) * sizeof(double));
        s.relative_residual = s.residual_initial = 0.0;
        goto done;
    }
    level_apply(&c, L, u, b, r);
    double rr = level_dot(&c, L, r, r);
    s.residual_initial = sqrt(rr) / bn;
    double rel = s.residual_initial;
    const int par = L->n >= PAR_MIN, nt = c.nt;
    int it = 0, converged = rel <= op.tol, restarts = 0, stopped = 0;
    while (!converged && it < op.max_iter) {
        /* (re)start from the current residual */
        precondition(&c, op.kind, r, z);
        double rz = level_dot(&c, L, r, z);
        memcpy(p[0] + vlo, z[0] + vlo, vn * sizeof(double));
        memcpy(p[1] + vlo, z[1] + vlo, vn * sizeof(double));
        while (it < op.max_iter) {
            stopped = op.stop && *op.stop;
            if (L->split) /* every rank stops at the same iteration */
                stopped = par_any(stopped);
            if (stopped)
                break;
            level_apply(&c, L, p, NULL, q);
            double pq = level_dot(&c, L, p, q);
            if (!(pq > 0) || !(rz > 0))
                break;
            const double alpha = rz / pq;
            double *part = L->part;
#pragma omp parallel for schedule(static) num_threads(nt) if (par)
            for (int k = L->k0; k < L->k1; k++) {
                double sr = 0.0;
                for (size_t i = L->row_start[k]; i < L->row_start[k + 1]; i++) {
                    u[0][i] += alpha * p[0][i], u[1][i] += alpha * p[1][i];
                    r[0][i] -= alpha * q[0][i], r[1][i] -= alpha * q[1][i];
                    sr += r[0][i] * r[0][i] + r[1][i] * r[1][i];
                }
                part[k] = sr;
            }
            rr = row_sum(L, part);
            it++;
            if (sqrt(rr) <= op.tol * bn)
                break;
            precondition(&c, op.kind, r, z);
            double rz_new = level_dot(&c, L, r, z);
            const double beta = rz_new / rz;
            rz = rz_new;
#pragma omp parallel for schedule(static) num_threads(nt) if (par)
            for (int k = L->k0; k < L->k1; k++)
                for (size_t i = L->row_start[k]; i < L->row_start[k + 1]; i++) {
                    p[0][i] = z[0][i] + beta * p[0][i];
                    p[1][i] = z[1][i] + beta * p[1][i];
                }
        }
        /* the recurrence drifts from the true residual: check it from scratch */
        project(&c, u);
        level_apply(&c, L, u, b, r);
        rr = level_dot(&c, L, r, r);
        rel = sqrt(rr) / bn;
        converged = rel <= op.tol;
        if (!converged && (!(isfinite(rel)) || stopped))
            break;
        if (!converged && it < op.max_iter && sqrt(rr) > 0.0) {
            /* stalled (breakdown) or drifted: restart, unless nothing moves any more */
            if (++restarts > 20)
                break;
        }
    }
    {
        const size_t i0 = L->row_start[L->k0], i1 = L->row_start[L->k1];
        memcpy(ux + i0, u[0] + i0, (i1 - i0) * sizeof(double));
        memcpy(uy + i0, u[1] + i0, (i1 - i0) * sizeof(double));
    }
    if (L->split && op.hold) { /* every rank returns its hold */
        double *uxy[2] = {ux, uy};
        par_exchange(uxy, 2, L->node0, op.hold);
    } else if (L->split) { /* every rank returns the whole solution */
        par_allgather_inplace(ux, L->node0);
        par_allgather_inplace(uy, L->node0);
    }
    s.iterations = it;
    s.relative_residual = rel;
    if (!converged && stopped)
        rc = err_set(e, ERR_INTERRUPTED,
                     "interrupted in the static stage: solver %s at relative residual %.3g after %d "
                     "iterations (target %.3g); nothing of the static stage is kept",
                     s.method, rel, it, op.tol);
    else if (!converged)
        rc = err_set(e, ERR_SOLVE,
                     "static solver %s did not reach relative residual %.3g: %.3g after %d "
                     "iterations",
                     s.method, op.tol, rel, it);
done:
    s.bytes = c.bytes + c.peak_extra;
    c_free_all(&c);
    s.seconds = omp_get_wtime() - t0;
    if (st)
        *st = s;
    return rc;
}
