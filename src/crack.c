/* crack.c: tracing crack chains, branches and micro-branches, apparent crack speeds. */
#include "crack.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

void crack_free(crack_net *net)
{
    free(net->bond);
    free(net->step);
    free(net->t);
    free(net->tn);
    free(net->s);
    free(net->chain);
    free(net->micro);
    free(net->cluster);
    free(net->at_hole);
    free(net->chains);
    free(net->order);
    free(net->micros);
    memset(net, 0, sizeof *net);
}

void crack_bond_xy(const crack_net *net, size_t m, double *x, double *y)
{
    const lattice_t *lat = net->lat;
    size_t i, j;
    lattice_bond_nodes(lat, (size_t)net->bond[m], &i, &j);
    double xi, yi, xj, yj;
    lattice_node_xy(lat, i, &xi, &yi);
    lattice_node_xy(lat, j, &xj, &yj);
    lattice_to_plate(lat, 0.5 * (xi + xj), 0.5 * (yi + yj), x, y);
}

long crack_find_bond(const crack_net *net, int64_t bond)
{
    size_t lo = 0, hi = net->n;
    while (lo < hi) {
        size_t mid = (lo + hi) / 2;
        if (net->bond[mid] < bond)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo < net->n && net->bond[lo] == bond ? (long)lo : -1;
}

static int cmp_i64(const void *a, const void *b)
{
    int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
    return (x > y) - (x < y);
}

/* Work space of the trace, freed in one place.  Bond indices are 32-bit (the trace refuses
 * more than INT32_MAX broken bonds), and arrays are reused once their phase is over, so
 * that the work space is 24 B a broken bond. */
typedef struct work {
    int32_t *parent;  /* BFS tree parent, -1 at a start; then best */
    int32_t *depth;   /* hops from the start; then height */
    int32_t *height;  /* longest downward path, hops (= depth's array) */
    int32_t *best;    /* child on the longest downward path, -1 (= parent's array) */
    int32_t *queue;   /* BFS order */
    uint32_t *cstart; /* children CSR */
    int32_t *kids;
    int32_t *stack;
} work;

static void work_free(work *w)
{
    free(w->parent);
    free(w->depth);
    free(w->queue);
    free(w->cstart);
    free(w->kids);
    free(w->stack);
}

/* The broken bonds sharing a triangle with bond m (i -> j in direction k): the bonds of i in
 * directions k +- 1 and of j in directions k + 2, k + 4 (r_(k+1) - r_k = r_(k+2)), as
 * indices into the net, -1 where the bond is absent or intact. */
static void adjacent(const lattice_t *lat, const crack_net *net, size_t m, long out[4])
{
    size_t i, j;
    lattice_bond_nodes(lat, (size_t)net->bond[m], &i, &j);
    int k = (int)(net->bond[m] % 3);
    const int dn[4] = {(k + 1) % 6, (k + 5) % 6, (k + 2) % 6, (k + 4) % 6};
    for (int q = 0; q < 4; q++) {
        long b = lattice_bond_id(lat, q < 2 ? i : j, dn[q]);
        out[q] = b >= 0 ? crack_find_bond(net, b) : -1;
    }
}

/* Is b preferred to c as the main continuation: deeper subtree, then earlier break, then
 * lower index.  The fixed order makes the decomposition reproducible. */
static bool better_child(const crack_net *net, const work *w, size_t b, size_t c)
{
    if (w->height[b] != w->height[c])
        return w->height[b] > w->height[c];
    if (net->t[b] != net->t[c])
        return net->t[b] < net->t[c];
    return b < c;
}

static err_code push_chain(crack_net *net, size_t *cap, crack_chain ch, err_t *e)
{
    if (net->nchains == *cap) {
        size_t nc = *cap ? 2 * *cap : 64;
        crack_chain *p = realloc(net->chains, nc * sizeof *p);
        if (!p)
            return err_set(e, ERR_NOMEM, "cannot grow the chain list");
        net->chains = p;
        *cap = nc;
    }
    net->chains[net->nchains++] = ch;
    return ERR_OK;
}

static err_code push_micro(crack_net *net, size_t *cap, crack_micro mb, err_t *e)
{
    if (net->nmicro == *cap) {
        size_t nc = *cap ? 2 * *cap : 64;
        crack_micro *p = realloc(net->micros, nc * sizeof *p);
        if (!p)
            return err_set(e, ERR_NOMEM, "cannot grow the micro-branch list");
        net->micros = p;
        *cap = nc;
    }
    net->micros[net->nmicro++] = mb;
    return ERR_OK;
}

/* Marks the subtree of r as micro-branch id, hanging from chain ch; returns its size. */
static size_t mark_subtree(crack_net *net, work *w, size_t r, long id, long ch)
{
    size_t top = 0, cnt = 0;
    w->stack[top++] = (int32_t)r;
    while (top) {
        size_t m = (size_t)w->stack[--top];
        net->micro[m] = (int32_t)id;
        net->chain[m] = (int32_t)ch;
        cnt++;
        for (size_t q = w->cstart[m]; q < w->cstart[m + 1]; q++)
            w->stack[top++] = w->kids[q];
    }
    return cnt;
}

/* A chain record waiting to be traced: starts at bond `start`, leaving chain `parent` at
 * bond `attach` (both -1 for a cluster's first chain). */
typedef struct pending {
    int32_t start;
    int32_t parent, attach;
    bool arm;
} pending;

typedef struct pend_stack {
    pending *v;
    size_t n, cap;
} pend_stack;

static err_code pend_push(pend_stack *p, pending x, err_t *e)
{
    if (p->n == p->cap) {
        size_t nc = p->cap ? 2 * p->cap : 256;
        pending *q = realloc(p->v, nc * sizeof *q);
        if (!q)
            return err_set(e, ERR_NOMEM, "cannot grow the chains waiting to be traced");
        p->v = q;
        p->cap = nc;
    }
    p->v[p->n++] = x;
    return ERR_OK;
}

/* The records of an array, for crack_trace. */
static err_code read_array(void *ctx, size_t lo, size_t count, break_rec *buf, err_t *e)
{
    (void)e;
    memcpy(buf, (const break_rec *)ctx + lo, count * sizeof *buf);
    return ERR_OK;
}

err_code crack_trace(const lattice_t *lat, const break_rec *br, size_t nbr, const crack_opts *o,
                     crack_net *net, err_t *e)
{
    return crack_trace_read(lat, read_array, (void *)br, nbr, 0, o, net, e);
}

/* Per broken bond of the net: bond, step, t, tn, s (8 B each), chain, micro, cluster, order
 * (4 B each), at_hole. */
#define NET_BYTES_PER_BOND (5 * 8 + 4 * 4 + 1)

err_code crack_trace_read(const lattice_t *lat, crack_read_fn read, void *ctx, size_t nbr, size_t slab,
                          const crack_opts *o, crack_net *net, err_t *e)
{
    memset(net, 0, sizeof *net);
    net->a = lat->a;
    net->lat = lat;
    double micro_max = o && o->micro_max > 0 ? o->micro_max : 10.0 * lat->a;
    work w;
    memset(&w, 0, sizeof w);
    pend_stack pend = {0};
    size_t ncl = 0, cl_cap = 0;
    size_t *cl_first = NULL; /* earliest bond of each cluster */
    uint8_t *cl_hole = NULL;
    err_code rc = ERR_OK;
    if (slab == 0)
        slab = 65536;
    if (slab > nbr)
        slab = nbr ? nbr : 1;
    size_t held = 0;

    /* first pass: the distinct broken bonds, ascending id */
    break_rec *buf = malloc(slab * sizeof *buf);
    net->bond = malloc((nbr ? nbr : 1) * sizeof *net->bond);
    if (!buf || !net->bond) {
        free(buf);
        free(net->bond);
        net->bond = NULL;
        return err_set(e, ERR_NOMEM, "cannot allocate the %zu break records of the crack trace", nbr);
    }
    net->bytes_peak = slab * sizeof *buf + (nbr ? nbr : 1) * sizeof *net->bond;
    for (size_t lo = 0; lo < nbr; lo += slab) {
        size_t cnt = nbr - lo < slab ? nbr - lo : slab;
        if ((rc = read(ctx, lo, cnt, buf, e)))
            goto done;
        for (size_t q = 0; q < cnt; q++) {
            if (buf[q].bond < 0 || (size_t)buf[q].bond >= 3 * lat->n) {
                rc = err_set(e, ERR_INTERNAL, "break record %zu names bond %lld, outside the lattice",
                             lo + q, (long long)buf[q].bond);
                goto done;
            }
            net->bond[lo + q] = buf[q].bond;
        }
    }
    qsort(net->bond, nbr, sizeof *net->bond, cmp_i64);
    size_t n = 0;
    for (size_t k = 0; k < nbr; k++)
        if (n == 0 || net->bond[k] != net->bond[n - 1])
            net->bond[n++] = net->bond[k];
    net->n = n;
    if (n > (size_t)INT32_MAX) {
        rc = err_set(e, ERR_INTERNAL, "%zu broken bonds: the crack trace takes at most %d", n, INT32_MAX);
        goto done;
    }
    size_t m1 = n ? n : 1;
    {
        int64_t *p = realloc(net->bond, m1 * sizeof *p);
        if (p)
            net->bond = p;
    }
    net->step = malloc(m1 * sizeof *net->step);
    net->t = malloc(m1 * sizeof *net->t);
    net->tn = malloc(m1 * sizeof *net->tn);
    net->s = malloc(m1 * sizeof *net->s);
    net->chain = malloc(m1 * sizeof *net->chain);
    net->micro = malloc(m1 * sizeof *net->micro);
    net->cluster = malloc(m1 * sizeof *net->cluster);
    net->at_hole = calloc(m1, 1);
    net->order = malloc(m1 * sizeof *net->order);
    if (!net->step || !net->t || !net->tn || !net->s || !net->chain ||
        !net->micro || !net->cluster || !net->at_hole || !net->order) {
        rc = err_set(e, ERR_NOMEM, "cannot allocate the crack tracing of %zu bonds", n);
        goto done;
    }
    held = m1 * NET_BYTES_PER_BOND;
    if (held + slab * sizeof *buf > net->bytes_peak)
        net->bytes_peak = held + slab * sizeof *buf;

    /* second pass: each bond's first record (at_hole marks the bonds filled so far) */
    for (size_t lo = 0; lo < nbr; lo += slab) {
        size_t cnt = nbr - lo < slab ? nbr - lo : slab;
        if ((rc = read(ctx, lo, cnt, buf, e)))
            goto done;
        for (size_t q = 0; q < cnt; q++) {
            long m = crack_find_bond(net, buf[q].bond);
            if (m < 0 || net->at_hole[m])
                continue;
            net->at_hole[m] = 1;
            net->step[m] = buf[q].step;
            net->t[m] = buf[q].t;
            net->tn[m] = buf[q].tn;
        }
    }
    free(buf);
    buf = NULL;
    for (size_t m = 0; m < n; m++) {
        size_t i, j;
        lattice_bond_nodes(lat, (size_t)net->bond[m], &i, &j);
        net->at_hole[m] = lattice_at_hole(lat, i) || lattice_at_hole(lat, j);
        net->chain[m] = net->micro[m] = net->cluster[m] = -1;
        net->s[m] = 0.0;
    }

    w.parent = malloc(m1 * sizeof *w.parent);
    w.depth = malloc(m1 * sizeof *w.depth);
    w.queue = malloc(m1 * sizeof *w.queue);
    w.cstart = calloc(m1 + 1, sizeof *w.cstart);
    w.kids = malloc(m1 * sizeof *w.kids);
    w.stack = malloc(m1 * sizeof *w.stack);
    if (!w.parent || !w.depth || !w.queue || !w.cstart || !w.kids || !w.stack) {
        rc = err_set(e, ERR_NOMEM, "cannot allocate the crack tracing of %zu bonds", n);
        goto done;
    }
    held += 5 * m1 * sizeof(int32_t) + (m1 + 1) * sizeof(uint32_t);

    /* clusters, and whether each reaches the hole; the earliest break of each */
    for (size_t m = 0; m < n; m++) {
        if (net->cluster[m] >= 0)
            continue;
        if (ncl == cl_cap) {
            size_t cap = cl_cap ? 2 * cl_cap : 64;
            size_t *p1 = realloc(cl_first, cap * sizeof *cl_first);
            if (p1)
                cl_first = p1;
            uint8_t *p2 = p1 ? realloc(cl_hole, cap) : NULL;
            if (p2)
                cl_hole = p2;
            if (!p1 || !p2) {
                rc = err_set(e, ERR_NOMEM, "cannot grow clusters");
                goto done;
            }
            cl_cap = cap;
        }
        size_t top = 0, best = m;
        bool hole = false;
        w.stack[top++] = (int32_t)m;
        net->cluster[m] = (int32_t)ncl;
        while (top) {
            size_t u = (size_t)w.stack[--top];
            hole |= net->at_hole[u];
            if (net->t[u] < net->t[best] || (net->t[u] == net->t[best] && u < best))
                best = u;
            long adj[4];
            adjacent(lat, net, u, adj);
            for (int q = 0; q < 4; q++) {
                long v = adj[q];
                if (v >= 0 && net->cluster[v] < 0) {
                    net->cluster[v] = (int32_t)ncl;
                    w.stack[top++] = (int32_t)v;
                }
            }
        }
        cl_first[ncl] = best;
        cl_hole[ncl] = hole;
        ncl++;
    }
    net->nclusters = ncl;

    /* breadth-first search from the starts: every hole bond of a hole cluster, else the
     * cluster's earliest bond */
    size_t qh = 0, qt = 0;
    for (size_t m = 0; m < n; m++) {
        w.parent[m] = -1;
        w.depth[m] = -1;
    }
    for (size_t m = 0; m < n; m++) {
        long c = net->cluster[m];
        if (cl_hole[c] ? net->at_hole[m] : cl_first[c] == m) {
            w.depth[m] = 0;
            w.queue[qt++] = (int32_t)m;
        }
    }
    size_t nstart = qt;
    while (qh < qt) {
        size_t u = (size_t)w.queue[qh++];
        long adj[4];
        adjacent(lat, net, u, adj);
        for (int q = 0; q < 4; q++) {
            long v = adj[q];
            if (v >= 0 && w.depth[v] < 0) {
                w.depth[v] = w.depth[u] + 1;
                w.parent[v] = (int32_t)u;
                w.queue[qt++] = (int32_t)v;
            }
        }
    }
    for (size_t m = 0; m < n; m++)
        net->s[m] = 0.5 * lat->a * (double)w.depth[m];

    /* children in BFS order */
    for (size_t m = 0; m < n; m++)
        if (w.parent[m] >= 0)
            w.cstart[w.parent[m] + 1]++;
    for (size_t m = 0; m < n; m++)
        w.cstart[m + 1] += w.cstart[m];
    {
        int32_t *fill = w.stack; /* reused as the CSR cursor */
        for (size_t m = 0; m < n; m++)
            fill[m] = (int32_t)w.cstart[m];
        for (size_t q = 0; q < qt; q++) {
            size_t v = (size_t)w.queue[q];
            if (w.parent[v] >= 0)
                w.kids[fill[w.parent[v]]++] = (int32_t)v;
        }
    }
    /* heights bottom-up, in the arrays of depth and parent, which are done with */
    w.height = w.depth;
    w.best = w.parent;
    for (size_t m = 0; m < n; m++) {
        w.height[m] = 0;
        w.best[m] = -1;
    }
    for (size_t q = qt; q-- > 0;) {
        size_t v = (size_t)w.queue[q];
        for (size_t c = w.cstart[v]; c < w.cstart[v + 1]; c++) {
            size_t k = (size_t)w.kids[c];
            if (w.best[v] < 0 || better_child(net, &w, k, (size_t)w.best[v]))
                w.best[v] = (int32_t)k;
        }
        if (w.best[v] >= 0)
            w.height[v] = w.height[w.best[v]] + 1;
    }

    /* longest-path decomposition */
    size_t chain_cap = 0, micro_cap = 0, norder = 0;
    for (size_t q = nstart; q-- > 0;) /* popped in start order */
        if ((rc = pend_push(&pend, (pending){w.queue[q], -1, -1, false}, e)))
            goto done;
    while (pend.n) {
        pending p = pend.v[--pend.n];
        long ci = (long)net->nchains;
        crack_chain ch = {.first = norder, .parent = p.parent, .attach = p.attach,
                          .cluster = net->cluster[p.start], .arm = p.arm};
        size_t top_pend = pend.n;
        for (long u = (long)p.start; u >= 0; u = w.best[u]) {
            net->order[norder++] = (uint32_t)u;
            net->chain[u] = (int32_t)ci;
            for (size_t c = w.cstart[u]; c < w.cstart[u + 1]; c++) {
                size_t k = (size_t)w.kids[c];
                if ((long)k == w.best[u])
                    continue;
                double len = 0.5 * lat->a * (double)(w.height[k] + 1);
                if (len >= micro_max * (1.0 - 1e-9)) {
                    /* the second arm out of a bulk start is the same crack, not a branch */
                    bool arm = p.parent < 0 && u == (long)p.start && !cl_hole[net->cluster[u]];
                    if ((rc = pend_push(&pend, (pending){(int32_t)k, arm ? -1 : (int32_t)ci, (int32_t)u, arm}, e)))
                        goto done;
                } else {
                    crack_micro mb = {.chain = ci, .attach = (long)u, .length = len};
                    crack_bond_xy(net, k, &mb.x, &mb.y);
                    mb.bonds = mark_subtree(net, &w, k, (long)net->nmicro, ci);
                    if ((rc = push_micro(net, &micro_cap, mb, e)))
                        goto done;
                }
            }
        }
        /* trace the branches of this chain in the order they leave it */
        for (size_t a0 = top_pend, a1 = pend.n; a1 > a0 + 1; a0++, a1--) {
            pending tmp = pend.v[a0];
            pend.v[a0] = pend.v[a1 - 1];
            pend.v[a1 - 1] = tmp;
        }
        ch.count = norder - ch.first;
        ch.length = 0.5 * lat->a * (double)ch.count;
        ch.primary = cl_hole[ch.cluster] && p.parent < 0 && !p.arm && net->at_hole[p.start] &&
                     ch.length >= micro_max * (1.0 - 1e-9);
        if ((rc = push_chain(net, &chain_cap, ch, e)))
            goto done;
        net->primary += ch.primary;
        net->branches += ch.parent >= 0;
    }
    held += cl_cap * (sizeof *cl_first + 1) + pend.cap * sizeof *pend.v + chain_cap * sizeof(crack_chain) +
            micro_cap * sizeof(crack_micro);
    if (held > net->bytes_peak)
        net->bytes_peak = held;
done:
    free(buf);
    free(cl_first);
    free(cl_hole);
    free(pend.v);
    work_free(&w);
    if (rc)
        crack_free(net);
    return rc;
}

long crack_nearest_chain(const crack_net *net, double x, double y)
{
    long best = -1;
    double d2 = INFINITY;
    for (size_t m = 0; m < net->n; m++) {
        double bx, by;
        crack_bond_xy(net, m, &bx, &by);
        double dx = bx - x, dy = by - y, q = dx * dx + dy * dy;
        if (q < d2 && net->chain[m] >= 0) {
            d2 = q;
            best = net->chain[m];
        }
    }
    return best;
}

size_t crack_longest(const crack_net *net, size_t k, long *idx)
{
    size_t got = 0;
    /* k is small (a few chains): a selection pass per slot is linear enough */
    for (size_t s = 0; s < k; s++) {
        long best = -1;
        for (size_t c = 0; c < net->nchains; c++) {
            bool taken = false;
            for (size_t q = 0; q < got; q++)
                taken |= idx[q] == (long)c;
            if (taken)
                continue;
            if (best < 0 || net->chains[c].count > net->chains[best].count)
                best = (long)c;
        }
        if (best < 0)
            break;
        idx[got++] = best;
    }
    return got;
}

static double speed(double ds, double dt, double cr)
{
    if (dt == 0.0)
        return ds >= 0 ? INFINITY : -INFINITY;
    return ds / dt / cr;
}

err_code crack_speeds(const crack_net *net, size_t c, double cr, int window, crack_speed **single,
                      size_t *nsingle, crack_speed **win, size_t *nwin, crack_speed **tip,
                      size_t *ntip, err_t *e)
{
    *single = *win = *tip = NULL;
    *nsingle = *nwin = *ntip = 0;
    if (c >= net->nchains)
        return err_set(e, ERR_INTERNAL, "chain %zu does not exist (%zu chains)", c, net->nchains);
    const crack_chain *ch = &net->chains[c];
    const uint32_t *o = net->order + ch->first;
    size_t cnt = ch->count;
    if (cnt < 2)
        return ERR_OK;
    if (window < 2)
        window = 2;
    size_t w = (size_t)window;
    *single = malloc((cnt - 1) * sizeof **single);
    *tip = malloc(cnt * sizeof **tip);
    if (cnt >= w)
        *win = malloc((cnt - w + 1) * sizeof **win);
    if (!*single || !*tip || (cnt >= w && !*win)) {
        free(*single);
        free(*tip);
        free(*win);
        *single = *win = *tip = NULL;
        return err_set(e, ERR_NOMEM, "cannot allocate the speed traces of a %zu-bond chain", cnt);
    }
    for (size_t k = 0; k + 1 < cnt; k++) {
        size_t a = o[k], b = o[k + 1];
        (*single)[k] = (crack_speed){0.5 * (net->tn[a] + net->tn[b]), 0.5 * (net->s[a] + net->s[b]),
                                     speed(net->s[b] - net->s[a], net->t[b] - net->t[a], cr)};
    }
    *nsingle = cnt - 1;
    if (cnt >= w) {
        for (size_t k = 0; k + w <= cnt; k++) {
            size_t a = o[k], b = o[k + w - 1];
            (*win)[k] = (crack_speed){0.5 * (net->tn[a] + net->tn[b]),
                                      0.5 * (net->s[a] + net->s[b]),
                                      speed(net->s[b] - net->s[a], net->t[b] - net->t[a], cr)};
        }
        *nwin = cnt - w + 1;
    }
    /* The prefix of bonds 0..k is complete at T_k = max t_j (j <= k); the tip sits at the
     * last bond of each group of equal T_k and advances between groups. */
    double T = -INFINITY, Tprev = 0, sprev = 0, tnprev = 0;
    double tn_of_T = 0;
    bool have_prev = false;
    size_t nt = 0;
    for (size_t k = 0; k < cnt; k++) {
        size_t m = o[k];
        if (net->t[m] > T) {
            T = net->t[m];
            tn_of_T = net->tn[m];
        }
        bool group_end = k + 1 == cnt || net->t[o[k + 1]] > T;
        if (!group_end)
            continue;
        if (have_prev)
            (*tip)[nt++] = (crack_speed){0.5 * (tnprev + tn_of_T), 0.5 * (sprev + net->s[m]),
                                         speed(net->s[m] - sprev, T - Tprev, cr)};
        Tprev = T;
        tnprev = tn_of_T;
        sprev = net->s[m];
        have_prev = true;
    }
    *ntip = nt;
    if (nt == 0) {
        free(*tip);
        *tip = NULL;
    }
    return ERR_OK;
}

typedef struct seq_key {
    double t, s;
    int64_t bond;
    size_t m;
} seq_key;

static int cmp_seq_time(const void *a, const void *b)
{
    const seq_key *x = a, *y = b;
    if (x->t != y->t)
        return (x->t > y->t) - (x->t < y->t);
    if (x->s != y->s)
        return (x->s > y->s) - (x->s < y->s);
    return (x->bond > y->bond) - (x->bond < y->bond);
}

static int cmp_seq_s(const void *a, const void *b)
{
    const seq_key *x = a, *y = b;
    if (x->s != y->s)
        return (x->s > y->s) - (x->s < y->s);
    return (x->bond > y->bond) - (x->bond < y->bond);
}

err_code crack_sequence(const crack_net *net, long c, const double box[4], crack_seq **out,
                        size_t *n, err_t *e)
{
    *out = NULL;
    *n = 0;
    double x0 = fmin(box[0], box[2]), x1 = fmax(box[0], box[2]);
    double y0 = fmin(box[1], box[3]), y1 = fmax(box[1], box[3]);
    size_t cnt = 0;
    for (size_t m = 0; m < net->n; m++) {
        double bx, by;
        crack_bond_xy(net, m, &bx, &by);
        cnt += bx >= x0 && bx <= x1 && by >= y0 && by <= y1;
    }
    if (cnt == 0)
        return ERR_OK;
    seq_key *key = malloc(cnt * sizeof *key);
    crack_seq *sq = malloc(cnt * sizeof *sq);
    uint8_t *ooo = calloc(net->n, 1);
    if (!key || !sq || !ooo) {
        free(key);
        free(sq);
        free(ooo);
        return err_set(e, ERR_NOMEM, "cannot allocate a sequence of %zu bonds", cnt);
    }
    size_t k = 0, kc = 0;
    for (size_t m = 0; m < net->n; m++) {
        double bx, by;
        crack_bond_xy(net, m, &bx, &by);
        if (bx >= x0 && bx <= x1 && by >= y0 && by <= y1)
            key[k++] = (seq_key){net->t[m], net->s[m], net->bond[m], m};
    }
    /* out of order: on the chain, broken while a bond upstream of it (smaller s) was intact */
    seq_key *on = malloc(cnt * sizeof *on);
    if (!on) {
        free(key);
        free(sq);
        free(ooo);
        return err_set(e, ERR_NOMEM, "cannot allocate a sequence of %zu bonds", cnt);
    }
    for (size_t q = 0; q < cnt; q++)
        if (c >= 0 && net->chain[key[q].m] == c && net->micro[key[q].m] < 0)
            on[kc++] = key[q];
    qsort(on, kc, sizeof *on, cmp_seq_s);
    double tmax = -INFINITY;
    for (size_t q = 0; q < kc; q++) {
        if (on[q].t < tmax)
            ooo[on[q].m] = 1;
        tmax = fmax(tmax, on[q].t);
    }
    qsort(key, cnt, sizeof *key, cmp_seq_time);
    for (size_t q = 0; q < cnt; q++) {
        size_t m = key[q].m;
        sq[q] = (crack_seq){m, (int)q + 1, c >= 0 && net->chain[m] == c && net->micro[m] < 0,
                            ooo[m] != 0};
    }
    free(on);
    free(key);
    free(ooo);
    *out = sq;
    *n = cnt;
    return ERR_OK;
}
