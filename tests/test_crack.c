/* test_crack.c: crack chains, branch points, micro-branches, apparent speeds, sequences. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "crack.h"
#include "lattice.h"
#include "holed_plate.h"
#include "testlib.h"

static const double A = 0.1e-3;  /* lattice spacing, m */
static const double CR = 3000.0; /* Rayleigh speed of the test, m/s */
#define DT (0.45 * A / CR)       /* the study's step */

/* The bonds a cut crosses, in order along it. */
typedef struct cut {
    size_t n;
    t_hit h[400];
} cut;

static void find_cut(const lattice_t *lat, double ax, double ay, double bx, double by, cut *c)
{
    c->n = t_cut(lat, ax, ay, bx, by, c->h, sizeof c->h / sizeof c->h[0]);
}

static void add_breaks(break_rec *br, size_t *nbr, const cut *c, const int64_t *steps)
{
    for (size_t k = 0; k < c->n; k++) {
        break_rec r;
        memset(&r, 0, sizeof r);
        r.bond = c->h[k].bond;
        r.step = steps[k];
        r.t = (double)steps[k] * DT;
        r.tn = r.t; /* the tests read speeds from t; tn only has to be monotone */
        br[(*nbr)++] = r;
    }
}

static long chain_of(const crack_net *net, int64_t bond)
{
    long m = crack_find_bond(net, bond);
    return m < 0 ? -1 : net->chain[m];
}

/* Position of bond on chain c, or -1. */
static long pos_on(const crack_net *net, long c, int64_t bond)
{
    const crack_chain *ch = &net->chains[c];
    for (size_t k = 0; k < ch->count; k++)
        if (net->bond[net->order[ch->first + k]] == bond)
            return (long)k;
    return -1;
}

/* A straight crack from the hole along y = h/2, two steps per bond, with bonds 10 and 11
 * (counted from the first bond past the hole) swapped in time. */
static void test_straight(void)
{
    lattice_t lat;
    t_holed_plate(&lat, 4e-3, A, 0.3e-3);
    cut c;
    find_cut(&lat, 0.0, 0.5 * lat.h, 1.9e-3, 0.5 * lat.h, &c);
    int64_t steps[400];
    for (size_t k = 0; k < c.n; k++)
        steps[k] = 2 * (int64_t)k;
    const size_t K = 12; /* the swapped pair is K, K+1, well past the hole */
    steps[K] = 2 * (int64_t)(K + 1);
    steps[K + 1] = 2 * (int64_t)K;
    break_rec br[400];
    size_t nbr = 0;
    add_breaks(br, &nbr, &c, steps);
    crack_net net;
    err_code rc = crack_trace(&lat, br, nbr, NULL, &net, NULL);
    t_check(rc == ERR_OK && c.n > 30, "straight: traced", "%zu bonds", c.n);
    long ch = chain_of(&net, c.h[c.n - 1].bond);
    t_check(ch >= 0 && net.chains[ch].primary && net.primary == 1 && net.branches == 0 &&
                net.nmicro == 0,
            "straight: one primary crack, no branch, no micro-branch",
            "primary %zu branches %zu micro %zu", net.primary, net.branches, net.nmicro);
    /* the chain runs outward in x order from the last bond touching the hole */
    long p0 = pos_on(&net, ch, c.h[K].bond);
    bool ordered = p0 >= 0;
    for (size_t k = K; k < c.n && ordered; k++)
        ordered = pos_on(&net, ch, c.h[k].bond) == p0 + (long)(k - K);
    t_check(ordered && net.chains[ch].count + 4 > c.n,
            "straight: chain bonds ordered by arc length along x", "chain %zu of %zu bonds",
            net.chains[ch].count, c.n);
    crack_speed *sg, *wn, *tp;
    size_t ns, nw, nt;
    crack_speeds(&net, (size_t)ch, CR, 10, &sg, &ns, &wn, &nw, &tp, &nt, NULL);
    const double v0 = 0.5 * A / (2 * DT) / CR; /* a/2 per two steps: 0.5556 c_r */
    t_close(sg[p0 - 1].v, v0 / 2, 1e-9, "straight: speed into the late bond is halved (4 steps)");
    t_close(sg[p0].v, -v0, 1e-9, "straight: downstream bond broken first gives a negative speed");
    t_close(sg[p0 + 1].v, v0 / 2, 1e-9, "straight: speed out of the early bond is halved");
    t_close(sg[p0 + 3].v, v0, 1e-9, "straight: steady bonds move at a/2 per 2 dt = 0.556 c_r");
    t_close(wn[0].v, v0, 1e-9, "straight: 10-bond window away from the swap at 0.556 c_r");
    bool tip_steady = nt > 0;
    for (size_t k = 0; k < nt; k++)
        tip_steady &= fabs(tp[k].v - v0) < 1e-9;
    t_check(tip_steady && nt + 1 == ns, "straight: the connected tip never goes negative (0.556 c_r)",
            "%zu tip advances for %zu bond pairs (the swapped pair is one advance)", nt, ns);

    /* sequence in a window around the swap */
    double x0, x1, yy;
    crack_bond_xy(&net, (size_t)crack_find_bond(&net, c.h[K - 2].bond), &x0, &yy);
    crack_bond_xy(&net, (size_t)crack_find_bond(&net, c.h[K + 3].bond), &x1, &yy);
    x0 -= 0.01e-3, x1 += 0.01e-3;
    double box[4] = {x0, -lat.h, x1, 2 * lat.h};
    crack_seq *sq;
    size_t nq;
    crack_sequence(&net, ch, box, &sq, &nq, NULL);
    int lab_late = 0, lab_early = 0, nooo = 0;
    bool ooo_right = true;
    for (size_t q = 0; q < nq; q++) {
        if (net.bond[sq[q].m] == c.h[K].bond)
            lab_late = sq[q].label;
        if (net.bond[sq[q].m] == c.h[K + 1].bond)
            lab_early = sq[q].label, ooo_right &= sq[q].out_of_order;
        nooo += sq[q].out_of_order;
    }
    t_check(nq == 6 && lab_early == 3 && lab_late == 4 && nooo == 1 && ooo_right,
            "sequence: 6 failures labelled by time, the early downstream bond alone out of order",
            "n %zu, labels early %d late %d, out of order %d", nq, lab_early, lab_late, nooo);
    free(sq);
    free(sg);
    free(wn);
    free(tp);
    crack_free(&net);
    lattice_destroy(&lat);
}

/* A main crack from the hole, a branch leaving it at x = 0.8 mm, and a short side crack that
 * stopped at x = 1.3 mm. */
static void test_branching(void)
{
    lattice_t lat;
    t_holed_plate(&lat, 4e-3, A, 0.3e-3);
    double yc = 0.5 * lat.h, xb = 0.8e-3 + 0.013e-3, xm = 1.3e-3 + 0.021e-3;
    double ang = 50 * M_PI / 180, angm = -55 * M_PI / 180;
    cut main_c, br_c, mi_c;
    find_cut(&lat, 0.0, yc, 1.9e-3, yc, &main_c);
    find_cut(&lat, xb, yc + 0.2 * lat.h, xb + 0.7e-3 * cos(ang), yc + 0.7e-3 * sin(ang), &br_c);
    find_cut(&lat, xm, yc - 0.2 * lat.h, xm + 0.2e-3 * cos(angm), yc + 0.2e-3 * sin(angm), &mi_c);
    break_rec br[1200];
    size_t nbr = 0;
    int64_t steps[400];
    for (size_t k = 0; k < main_c.n; k++)
        steps[k] = 2 * (int64_t)k;
    add_breaks(br, &nbr, &main_c, steps);
    for (size_t k = 0; k < br_c.n; k++)
        steps[k] = 40 + 2 * (int64_t)k;
    add_breaks(br, &nbr, &br_c, steps);
    for (size_t k = 0; k < mi_c.n; k++)
        steps[k] = 60 + 2 * (int64_t)k;
    add_breaks(br, &nbr, &mi_c, steps);
    crack_opts o = {.micro_max = 0.5e-3};
    crack_net net;
    crack_trace(&lat, br, nbr, &o, &net, NULL);
    long cm = chain_of(&net, main_c.h[main_c.n - 1].bond);
    long cb = chain_of(&net, br_c.h[br_c.n - 1].bond);
    t_check(cm >= 0 && cb >= 0 && cb != cm && net.chains[cb].parent == cm && net.branches == 1 &&
                net.primary == 1,
            "branching: one primary crack and one branch that leaves it",
            "main %ld branch %ld (parent %ld), branches %zu primary %zu", cm, cb,
            cb >= 0 ? net.chains[cb].parent : -9, net.branches, net.primary);
    if (cb >= 0 && net.chains[cb].attach >= 0) {
        long at = net.chains[cb].attach;
        double ax, ay;
        crack_bond_xy(&net, (size_t)at, &ax, &ay);
        t_check(hypot(ax - xb, ay - yc) < A,
                "branching: the branch point is where the branch was cut (within a)",
                "at (%.4f, %.4f) mm, cut at (%.4f, %.4f) mm", ax * 1e3, ay * 1e3, xb * 1e3, yc * 1e3);
    }
    size_t mi_own = 0; /* side-crack bonds not shared with the main crack */
    for (size_t k = 0; k < mi_c.n; k++) {
        bool shared = false;
        for (size_t q = 0; q < main_c.n; q++)
            shared |= main_c.h[q].bond == mi_c.h[k].bond;
        mi_own += !shared;
    }
    bool micro_ok = net.nmicro == 1;
    if (micro_ok) {
        const crack_micro *mb = &net.micros[0];
        double ax, ay;
        crack_bond_xy(&net, (size_t)mb->attach, &ax, &ay);
        micro_ok = mb->chain == cm && mb->bonds == mi_own && mb->length < 0.5e-3 &&
                   mb->length >= 0.5 * A * (double)mi_own &&
                   hypot(ax - xm, ay - yc) < A;
    }
    t_check(micro_ok, "branching: one arrested side crack, a micro-branch of the main chain at x = 1.3 mm",
            "micro %zu, bonds %zu/%zu, length %.3f mm", net.nmicro,
            net.nmicro ? net.micros[0].bonds : 0, mi_own, net.nmicro ? net.micros[0].length * 1e3 : 0);
    crack_free(&net);

    /* the same without the micro-branch threshold: the side crack becomes a branch */
    o.micro_max = 0.1e-3;
    crack_trace(&lat, br, nbr, &o, &net, NULL);
    t_check(net.branches == 2 && net.nmicro == 0,
            "branching: with a shorter micro_max the side crack counts as a branch",
            "branches %zu micro %zu", net.branches, net.nmicro);
    crack_free(&net);
    lattice_destroy(&lat);
}

/* A crack nucleated in the bulk grows both ways, 1.7 mm each (beyond micro_max = 1 mm): two
 * arms, no branch, not primary. */
static void test_bulk(void)
{
    lattice_t lat;
    t_holed_plate(&lat, 4e-3, A, 0.3e-3);
    cut c;
    find_cut(&lat, -1.7e-3, 1.0e-3 + 0.5 * lat.h, 1.7e-3, 1.0e-3 + 0.5 * lat.h, &c);
    int64_t steps[400];
    size_t mid = c.n / 2;
    for (size_t k = 0; k < c.n; k++)
        steps[k] = 2 * (int64_t)(k > mid ? k - mid : mid - k);
    break_rec br[400];
    size_t nbr = 0;
    add_breaks(br, &nbr, &c, steps);
    crack_net net;
    crack_trace(&lat, br, nbr, NULL, &net, NULL);
    bool arms = net.nchains == 2 && net.branches == 0 && net.primary == 0 &&
                (net.chains[0].arm || net.chains[1].arm);
    t_check(arms, "bulk crack: two arms from its first bond, no branch, not primary",
            "chains %zu branches %zu primary %zu", net.nchains, net.branches, net.primary);
    crack_speed *sg, *wn, *tp;
    size_t ns, nw, nt;
    bool pos = true;
    for (size_t ch = 0; ch < net.nchains; ch++) {
        crack_speeds(&net, ch, CR, 10, &sg, &ns, &wn, &nw, &tp, &nt, NULL);
        for (size_t k = 0; k < ns; k++)
            pos &= sg[k].v > 0;
        free(sg);
        free(wn);
        free(tp);
    }
    t_check(pos, "bulk crack: both arms run away from the nucleation point (v > 0)", " ");
    double nx, ny;
    crack_bond_xy(&net, (size_t)crack_find_bond(&net, c.h[2].bond), &nx, &ny);
    long near = crack_nearest_chain(&net, nx, 1.0e-3);
    t_check(near >= 0 && near == chain_of(&net, c.h[1].bond),
            "chain selection: a point near the crack picks the chain through the nearest bond",
            "chain %ld", near);
    crack_free(&net);
    lattice_destroy(&lat);
}

/* A reader of a log in memory that checks it is asked for at most `slab` records at once. */
typedef struct slab_reader {
    const break_rec *br;
    size_t slab, most, read;
} slab_reader;

static err_code read_slab(void *ctx, size_t lo, size_t count, break_rec *buf, err_t *e)
{
    slab_reader *r = ctx;
    (void)e;
    if (count > r->most)
        r->most = count;
    r->read += count;
    memcpy(buf, r->br + lo, count * sizeof *buf);
    return ERR_OK;
}

static bool same_chains(const crack_net *a, const crack_net *b)
{
    for (size_t c = 0; c < a->nchains; c++) {
        const crack_chain *p = &a->chains[c], *q = &b->chains[c];
        if (p->first != q->first || p->count != q->count || p->parent != q->parent || p->attach != q->attach ||
            p->cluster != q->cluster || p->primary != q->primary || p->arm != q->arm ||
            memcmp(&p->length, &q->length, sizeof p->length))
            return false;
        if (memcmp(a->order + p->first, b->order + q->first, p->count * sizeof *a->order))
            return false;
    }
    for (size_t c = 0; c < a->nmicro; c++) {
        const crack_micro *p = &a->micros[c], *q = &b->micros[c];
        if (p->chain != q->chain || p->attach != q->attach || p->bonds != q->bonds ||
            memcmp(&p->length, &q->length, sizeof p->length) || memcmp(&p->x, &q->x, sizeof p->x) ||
            memcmp(&p->y, &q->y, sizeof p->y))
            return false;
    }
    return true;
}

static bool same_net(const crack_net *a, const crack_net *b)
{
    size_t n = a->n;
    if (n != b->n || a->nchains != b->nchains || a->nmicro != b->nmicro || a->nclusters != b->nclusters ||
        a->primary != b->primary || a->branches != b->branches)
        return false;
    return !memcmp(a->bond, b->bond, n * sizeof *a->bond) && !memcmp(a->step, b->step, n * sizeof *a->step) &&
           !memcmp(a->t, b->t, n * sizeof *a->t) && !memcmp(a->tn, b->tn, n * sizeof *a->tn) &&
           !memcmp(a->s, b->s, n * sizeof *a->s) && !memcmp(a->chain, b->chain, n * sizeof *a->chain) &&
           !memcmp(a->micro, b->micro, n * sizeof *a->micro) &&
           !memcmp(a->cluster, b->cluster, n * sizeof *a->cluster) && !memcmp(a->at_hole, b->at_hole, n) &&
           same_chains(a, b);
}

/* The trace of a log read in slabs: the randomly damaged plate's broken bonds broken in a
 * random order, four a step, a few of them logged twice; read 1, 7 and 64 records at a time
 * it is the trace of the whole log to the bit, it never asks for more than a slab, and it
 * holds at most 115 B per broken bond beside its slab and 8 B a record (81 B and the
 * chains' records; holding the log whole would add 72 B a record). */
static void test_slabs(void)
{
    lattice_t lat;
    t_random_damage(&lat);
    size_t nb = 0;
    for (size_t b = 0; b < 3 * lat.n; b++)
        nb += lat.bond[b] == BOND_BROKEN;
    size_t extra = 40, nbr = nb + extra;
    break_rec *br = calloc(nbr, sizeof *br);
    double *key = malloc(nb * sizeof *key);
    size_t k = 0;
    t_seed(777);
    for (size_t b = 0; b < 3 * lat.n; b++)
        if (lat.bond[b] == BOND_BROKEN) {
            key[k] = t_rand_uniform();
            br[k++].bond = (int64_t)b;
        }
    for (size_t p = 1; p < nb; p++) /* insertion sort by the random keys: a random order */
        for (size_t q = p; q > 0 && key[q - 1] > key[q]; q--) {
            double tk = key[q];
            key[q] = key[q - 1], key[q - 1] = tk;
            break_rec tr = br[q];
            br[q] = br[q - 1], br[q - 1] = tr;
        }
    for (size_t q = 0; q < extra; q++) /* logged again later: the first record counts */
        br[nb + q].bond = br[(q * 37) % nb].bond;
    for (size_t q = 0; q < nbr; q++) {
        br[q].step = (int64_t)(q / 4);
        br[q].t = (double)br[q].step * DT;
        br[q].tn = 2.0 * br[q].t;
        lat.bond[br[q].bond] = BOND_INTACT; /* the trace takes the breaks from the log */
    }
    crack_net whole;
    err_t e;
    err_code rc = crack_trace(&lat, br, nbr, NULL, &whole, &e);
    t_check(rc == ERR_OK && whole.n == nb && whole.nclusters > 20 && whole.nchains > 20,
            "slabs: the random log traces (many clusters and chains)", "%zu bonds, %zu clusters, %zu chains",
            whole.n, whole.nclusters, whole.nchains);
    const size_t slabs[3] = {1, 7, 64};
    for (int s = 0; s < 3; s++) {
        slab_reader r = {br, slabs[s], 0, 0};
        crack_net net;
        rc = crack_trace_read(&lat, read_slab, &r, nbr, slabs[s], NULL, &net, &e);
        size_t bound = slabs[s] * sizeof(break_rec) + 8 * nbr + 115 * net.n;
        t_check(rc == ERR_OK && same_net(&net, &whole),
                "slabs: the trace read in slabs is the whole log's to the bit", "slab %zu", slabs[s]);
        t_check(r.most <= slabs[s] && r.read == 2 * nbr,
                "slabs: the trace reads the log twice, never more than a slab at once",
                "slab %zu: at most %zu at once, %zu read", slabs[s], r.most, r.read);
        t_check(net.bytes_peak <= bound, "slabs: the trace holds <= 115 B per broken bond, 8 B a record and a slab",
                "%zu B held, bound %zu (%.1f B a bond)", net.bytes_peak, bound,
                (double)net.bytes_peak / (double)net.n);
        crack_free(&net);
    }
    crack_free(&whole);
    free(key);
    free(br);
    lattice_destroy(&lat);
}

int main(void)
{
    test_straight();
    test_branching();
    test_bulk();
    test_slabs();
    return t_done();
}
