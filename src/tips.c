/* tips.c: crack tips followed from the break log, and their speeds by local least squares. */
#include "tips.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "memory.h"

err_code tips_create(tips_t *t, const lattice_t *lat, double dt, double cr, double L,
                     const tips_opts *o, err_t *e)
{
    memset(t, 0, sizeof *t);
    if (!(dt > 0) || !(cr > 0) || !(L > 0))
        return err_set(e, ERR_INTERNAL, "tips_create: dt %g, c_r %g and L %g must be > 0", dt, cr, L);
    tips_opts d = o ? *o : (tips_opts){0};
    t->a = lat->a;
    t->dt = dt;
    t->cr = cr;
    t->tn_per_s = 2.0 * cr / L;
    t->join = d.join > 0 ? d.join : 3.0 * lat->a;
    t->min_length = d.min_length > 0 ? d.min_length : 10.0 * lat->a;
    double w = d.window > 0 ? d.window : fmin(40.0 * lat->a, 0.1 * L) / cr;
    t->half = (int)lround(0.5 * w / dt);
    if (t->half < 1)
        t->half = 1;
    t->travel = d.travel > 0 ? d.travel : 12.0 * lat->a;
    t->maxhalf = 4 * t->half;
    t->nbonds = 3 * lat->n;
    t->last_step = -1;
    /* the grid covers the plate's nodes with a cell to spare on every side */
    double x0 = INFINITY, y0 = INFINITY, x1 = -INFINITY, y1 = -INFINITY;
    for (size_t i = 0; i < lat->n; i++) {
        double px, py;
        double x, y;
        lattice_node_xy(lat, i, &x, &y);
        lattice_to_plate(lat, x, y, &px, &py);
        x0 = fmin(x0, px), y0 = fmin(y0, py), x1 = fmax(x1, px), y1 = fmax(y1, py);
    }
    if (!lat->n)
        x0 = y0 = x1 = y1 = 0;
    /* cells at least join wide (the 3 x 3 cells around a break hold every tip within join),
     * widened until the grid has at most 2^20 cells, so that it does not grow with the
     * lattice; wider cells only add candidates farther than join, which never win */
    t->csize = t->join;
    double gw, gh;
    for (;;) {
        gw = ceil((x1 - x0) / t->csize) + 3, gh = ceil((y1 - y0) / t->csize) + 3;
        if (gw * gh <= 1048576.0)
            break;
        t->csize *= 2;
    }
    t->gx0 = x0 - t->csize;
    t->gy0 = y0 - t->csize;
    t->gw = (int)gw;
    t->gh = (int)gh;
    t->head = malloc((size_t)t->gw * (size_t)t->gh * sizeof *t->head);
    if (!t->head) {
        tips_free(t);
        return err_set(e, ERR_NOMEM, "cannot allocate the tip grid");
    }
    for (size_t c = 0; c < (size_t)t->gw * (size_t)t->gh; c++)
        t->head[c] = -1;
    return ERR_OK;
}

static size_t owner_slot(const tips_t *t, int64_t b)
{
    uint64_t h = (uint64_t)b * 0x9e3779b97f4a7c15ull; /* Fibonacci hashing */
    size_t m = t->ocap - 1, s = (size_t)(h >> 20) & m;
    while (t->okey[s] >= 0 && t->okey[s] != b)
        s = (s + 1) & m;
    return s;
}

/* The track owning broken bond b, -1. */
static int32_t owner_get(const tips_t *t, int64_t b)
{
    if (!t->ocap)
        return -1;
    size_t s = owner_slot(t, b);
    return t->okey[s] == b ? t->oval[s] : -1;
}

static err_code owner_set(tips_t *t, int64_t b, int32_t k, err_t *e)
{
    if (2 * (t->on + 1) > t->ocap) { /* at most half full */
        size_t nc = t->ocap ? 2 * t->ocap : 1024, oc = t->ocap;
        int64_t *ok = t->okey;
        int32_t *ov = t->oval;
        t->okey = malloc(nc * sizeof *t->okey);
        t->oval = malloc(nc * sizeof *t->oval);
        if (!t->okey || !t->oval) {
            free(t->okey);
            free(t->oval);
            t->okey = ok, t->oval = ov;
            return err_set(e, ERR_NOMEM, "cannot grow the tip tracker to %zu bonds", nc);
        }
        t->ocap = nc;
        for (size_t q = 0; q < nc; q++)
            t->okey[q] = -1;
        for (size_t q = 0; q < oc; q++)
            if (ok[q] >= 0) {
                size_t s = owner_slot(t, ok[q]);
                t->okey[s] = ok[q];
                t->oval[s] = ov[q];
            }
        free(ok);
        free(ov);
    }
    size_t s = owner_slot(t, b);
    if (t->okey[s] != b)
        t->on++;
    t->okey[s] = b;
    t->oval[s] = k;
    return ERR_OK;
}

static int32_t cell_of(const tips_t *t, double x, double y)
{
    int cx = (int)floor((x - t->gx0) / t->csize), cy = (int)floor((y - t->gy0) / t->csize);
    cx = cx < 0 ? 0 : cx >= t->gw ? t->gw - 1 : cx;
    cy = cy < 0 ? 0 : cy >= t->gh ? t->gh - 1 : cy;
    return (int32_t)(cy * t->gw + cx);
}

static void grid_remove(tips_t *t, int32_t k)
{
    int32_t c = t->cell[k], p = t->prev[k], n = t->next[k];
    if (p >= 0)
        t->next[p] = n;
    else
        t->head[c] = n;
    if (n >= 0)
        t->prev[n] = p;
}

static void grid_insert(tips_t *t, int32_t k)
{
    int32_t c = cell_of(t, t->tr[k].x, t->tr[k].y);
    t->cell[k] = c;
    t->prev[k] = -1;
    t->next[k] = t->head[c];
    if (t->head[c] >= 0)
        t->prev[t->head[c]] = k;
    t->head[c] = k;
}

/* The tracker's tables (owners, batch, tip grid), which only tracking needs. */
static void free_tables(tips_t *t)
{
    free(t->okey);
    free(t->oval);
    free(t->batch);
    free(t->head);
    free(t->next);
    free(t->prev);
    free(t->cell);
    t->okey = NULL, t->oval = NULL, t->batch = NULL, t->head = NULL;
    t->next = t->prev = t->cell = NULL;
    t->ocap = t->on = t->capbatch = 0;
}

void tips_free(tips_t *t)
{
    for (size_t k = 0; k < t->ntracks; k++) {
        free(t->tr[k].astep);
        free(t->tr[k].ad);
        free(t->tr[k].ax);
        free(t->tr[k].ay);
    }
    free(t->tr);
    free_tables(t);
    memset(t, 0, sizeof *t);
}

void tips_finish(tips_t *t)
{
    free_tables(t);
    for (size_t k = 0; k < t->ntracks; k++) { /* the advances' spare capacity */
        tip_track *tr = &t->tr[k];
        size_t n = tr->nadv ? tr->nadv : 1;
        tr->astep = memory_shrink(tr->astep, n * sizeof *tr->astep);
        tr->ad = memory_shrink(tr->ad, n * sizeof *tr->ad);
        tr->ax = memory_shrink(tr->ax, n * sizeof *tr->ax);
        tr->ay = memory_shrink(tr->ay, n * sizeof *tr->ay);
        tr->capadv = n; /* each array holds at least n, shrunk or not */
    }
    t->finished = true;
}

double tips_window(const tips_t *t)
{
    return 2.0 * t->half * t->dt;
}

/* The bonds sharing a lattice triangle with bond b (i -> j in direction k): the bonds of i
 * in directions k +- 1 and of j in directions k + 2, k + 4; -1 where none. */
static void triangle_bonds(const lattice_t *lat, int64_t b, long out[4])
{
    size_t i, j;
    lattice_bond_nodes(lat, (size_t)b, &i, &j);
    int k = (int)(b % 3);
    const int dn[4] = {(k + 1) % 6, (k + 5) % 6, (k + 2) % 6, (k + 4) % 6};
    for (int q = 0; q < 4; q++)
        out[q] = lattice_bond_id(lat, q < 2 ? i : j, dn[q]);
}

static err_code advance(tip_track *tr, int64_t step, double d, err_t *e)
{
    if (tr->nadv && tr->astep[tr->nadv - 1] == step) { /* a second advance in one step */
        tr->ad[tr->nadv - 1] = d;
        tr->ax[tr->nadv - 1] = (float)tr->x, tr->ay[tr->nadv - 1] = (float)tr->y;
        return ERR_OK;
    }
    if (tr->nadv == tr->capadv) {
        size_t nc = tr->capadv ? 2 * tr->capadv : 8;
        int64_t *s = realloc(tr->astep, nc * sizeof *s);
        if (!s)
            return err_set(e, ERR_NOMEM, "cannot grow a tip track");
        tr->astep = s;
        double *p = realloc(tr->ad, nc * sizeof *p);
        if (!p)
            return err_set(e, ERR_NOMEM, "cannot grow a tip track");
        tr->ad = p;
        float *fx = realloc(tr->ax, nc * sizeof *fx);
        if (!fx)
            return err_set(e, ERR_NOMEM, "cannot grow a tip track");
        tr->ax = fx;
        float *fy = realloc(tr->ay, nc * sizeof *fy);
        if (!fy)
            return err_set(e, ERR_NOMEM, "cannot grow a tip track");
        tr->ay = fy;
        tr->capadv = nc;
    }
    tr->astep[tr->nadv] = step;
    tr->ad[tr->nadv] = d;
    tr->ax[tr->nadv] = (float)tr->x, tr->ay[tr->nadv] = (float)tr->y;
    tr->nadv++;
    tr->step1 = step;
    return ERR_OK;
}

static err_code new_track(tips_t *t, const break_rec *r, long parent, bool primary, err_t *e)
{
    if (t->ntracks == t->cap) {
        size_t nc = t->cap ? 2 * t->cap : 64;
        tip_track *p = realloc(t->tr, nc * sizeof *p);
        if (!p)
            return err_set(e, ERR_NOMEM, "cannot grow the tip tracks");
        t->tr = p;
        int32_t **q[3] = {&t->next, &t->prev, &t->cell};
        for (int w = 0; w < 3; w++) {
            int32_t *g = realloc(*q[w], nc * sizeof *g);
            if (!g)
                return err_set(e, ERR_NOMEM, "cannot grow the tip tracks");
            *q[w] = g;
        }
        t->cap = nc;
    }
    if (t->ntracks >= INT32_MAX)
        return err_set(e, ERR_INTERNAL, "more than %d tip tracks", INT32_MAX);
    tip_track *tr = &t->tr[t->ntracks];
    memset(tr, 0, sizeof *tr);
    tr->parent = parent;
    tr->primary = primary;
    tr->x0 = tr->x = r->x;
    tr->y0 = tr->y = r->y;
    tr->step0 = r->step;
    tr->bonds = 1;
    err_code rc = owner_set(t, r->bond, (int32_t)t->ntracks, e);
    if (rc)
        return rc;
    grid_insert(t, (int32_t)t->ntracks);
    t->ntracks++;
    return advance(tr, r->step, 0.0, e);
}

/* The track whose tip is nearest to break r among the owners of the broken bonds beside
 * it (*first: the first of them, -1) and the tips in the cells around it (when near); its
 * distance in *dist; -1 when none. */
static long nearest_tip(const tips_t *t, const lattice_t *lat, const break_rec *r, bool near,
                        long *first, double *dist)
{
    long nb[4];
    triangle_bonds(lat, r->bond, nb);
    long best = -1;
    double bd = INFINITY;
    *first = -1;
    for (int q = 0; q < 4; q++) {
        long k = nb[q] < 0 ? -1 : owner_get(t, nb[q]);
        if (k < 0)
            continue;
        if (*first < 0)
            *first = k;
        const tip_track *tr = &t->tr[k];
        double dd = hypot(r->x - tr->x, r->y - tr->y);
        if (dd < bd || (dd == bd && k < best))
            bd = dd, best = k;
    }
    if (near) {
        int32_t c = cell_of(t, r->x, r->y);
        int cx = c % t->gw, cy = c / t->gw;
        for (int y = cy - 1; y <= cy + 1; y++)
            for (int x = cx - 1; x <= cx + 1; x++) {
                if (x < 0 || y < 0 || x >= t->gw || y >= t->gh)
                    continue;
                for (int32_t k = t->head[y * t->gw + x]; k >= 0; k = t->next[k]) {
                    const tip_track *tr = &t->tr[k];
                    double dd = hypot(r->x - tr->x, r->y - tr->y);
                    if (dd < bd || (dd == bd && k < best))
                        bd = dd, best = k;
                }
            }
    }
    *dist = bd;
    return best;
}

/* Places break r when a broken bond lies beside it (or, when near, a tip lies within join):
 * joins the nearest tip within `join`, or starts a branch.  Returns 0 (placed), 1 (nothing
 * to join yet), or an error code + 1. */
static int place(tips_t *t, const lattice_t *lat, const break_rec *r, bool near, err_t *e)
{
    long first;
    double bd;
    long best = nearest_tip(t, lat, r, near, &first, &bd);
    if (best >= 0 && bd <= t->join) {
        tip_track *tr = &t->tr[best];
        err_code rc0 = owner_set(t, r->bond, (int32_t)best, e);
        if (rc0)
            return (int)rc0 + 1;
        tr->bonds++;
        double d = hypot(r->x - tr->x0, r->y - tr->y0);
        if (d > tr->d) {
            tr->d = d;
            tr->x = r->x;
            tr->y = r->y;
            grid_remove(t, (int32_t)best);
            grid_insert(t, (int32_t)best);
            err_code rc = advance(tr, r->step, d, e);
            if (rc)
                return (int)rc + 1;
        }
        return 0;
    }
    if (first < 0)
        return 1;
    err_code rc = new_track(t, r, first, t->tr[first].primary, e);
    return rc ? (int)rc + 1 : 0;
}

/* One step's breaks br[0..n-1]. */
static err_code take_step(tips_t *t, const lattice_t *lat, const break_rec *br, size_t n, err_t *e)
{
    if (n > t->capbatch) {
        size_t *p = realloc(t->batch, n * sizeof *p);
        if (!p)
            return err_set(e, ERR_NOMEM, "cannot allocate a step of %zu breaks", n);
        t->batch = p;
        t->capbatch = n;
    }
    size_t left = 0;
    for (size_t q = 0; q < n; q++)
        if (br[q].bond >= 0 && (size_t)br[q].bond < t->nbonds && owner_get(t, br[q].bond) < 0)
            t->batch[left++] = q;
        else if (br[q].bond < 0 || (size_t)br[q].bond >= t->nbonds)
            return err_set(e, ERR_INTERNAL, "break record names bond %lld, outside the lattice",
                           (long long)br[q].bond);
    while (left) {
        /* those beside placed bonds or near a tip, until none is; then the first left
         * starts a crack */
        bool moved = true;
        while (moved && left) {
            moved = false;
            size_t keep = 0;
            for (size_t q = 0; q < left; q++) {
                const break_rec *r = &br[t->batch[q]];
                if (owner_get(t, r->bond) >= 0) /* listed twice in the step */
                    continue;
                int s = place(t, lat, r, true, e);
                if (s > 1)
                    return (err_code)(s - 1);
                if (s == 0)
                    moved = true;
                else
                    t->batch[keep++] = t->batch[q];
            }
            left = keep;
        }
        if (!left)
            break;
        const break_rec *r = &br[t->batch[0]];
        size_t i = (size_t)r->i, j = (size_t)r->j;
        bool hole = lattice_at_hole(lat, i) || lattice_at_hole(lat, j);
        err_code rc = new_track(t, r, -1, hole, e);
        if (rc)
            return rc;
        memmove(t->batch, t->batch + 1, (left - 1) * sizeof *t->batch);
        left--;
    }
    return ERR_OK;
}

err_code tips_add(tips_t *t, const lattice_t *lat, const break_rec *br, size_t n, err_t *e)
{
    if (t->finished)
        return err_set(e, ERR_INTERNAL, "tips_add after tips_finish");
    size_t q = 0;
    while (q < n) {
        size_t q1 = q + 1;
        while (q1 < n && br[q1].step == br[q].step)
            q1++;
        if (br[q].step <= t->last_step)
            return err_set(e, ERR_INTERNAL, "tips_add: breaks of step %lld after step %lld was taken",
                           (long long)br[q].step, (long long)t->last_step);
        err_code rc = take_step(t, lat, br + q, q1 - q, e);
        if (rc)
            return rc;
        t->last_step = br[q].step;
        q = q1;
    }
    return ERR_OK;
}

/* Least-squares fit of d against t over steps c - h .. c + h of a track (P: prefix sums of
 * d, q d, d^2 and of the advances, q = step - step0): slope (m/s), its standard error with
 * the tip's advances in the window as the independent samples, and those advances. */
static void fit(const double *P, const double *nadv, size_t c, size_t h, double dt, double *slope,
                double *se, double *adv)
{
    size_t lo = c - h, hi = c + h + 1;
    double N = (double)(2 * h + 1), hh = (double)h;
    /* symmetric window: x = (q - c) dt, sum x = 0, sum x^2 = dt^2 h (h + 1)(2 h + 1) / 3 */
    double Sxx = dt * dt * hh * (hh + 1) * (2 * hh + 1) / 3.0;
    double Sy = P[3 * hi] - P[3 * lo];
    double Sqy = P[3 * hi + 1] - P[3 * lo + 1];
    double Syy = P[3 * hi + 2] - P[3 * lo + 2];
    double Sxy = dt * (Sqy - (double)c * Sy);
    *slope = Sxy / Sxx;
    double ssr = fmax(Syy - Sy * Sy / N - *slope * Sxy, 0.0); /* residual sum of squares */
    *adv = nadv[hi] - nadv[lo + 1];
    /* the residuals are a staircase, constant between advances: the advances, not the
     * steps, are the independent samples */
    double eff = fmax(fmin(*adv, N), 3.0);
    *se = sqrt(ssr / N / Sxx * N / (eff - 2.0));
}

err_code tips_speeds(const tips_t *t, size_t k, tip_speed **out, size_t *n, err_t *e)
{
    *out = NULL;
    *n = 0;
    if (k >= t->ntracks)
        return err_set(e, ERR_INTERNAL, "track %zu does not exist (%zu tracks)", k, t->ntracks);
    const tip_track *tr = &t->tr[k];
    int64_t s0 = tr->step0, s1 = tr->step1, h0 = t->half;
    if (s1 - s0 < 2 * h0)
        return ERR_OK;
    size_t len = (size_t)(s1 - s0 + 1);
    /* d(n) at every step, then prefix sums of d, q d and d^2 (q = n - s0), and of advances */
    double *d = malloc(len * sizeof *d);
    double *P = malloc(3 * (len + 1) * sizeof *P);
    double *A = malloc((len + 1) * sizeof *A);
    tip_speed *o = malloc(len * sizeof *o);
    if (!d || !P || !A || !o) {
        free(d);
        free(P);
        free(A);
        free(o);
        return err_set(e, ERR_NOMEM, "cannot allocate the speeds of a %zu-step track", len);
    }
    A[0] = 0;
    for (size_t a = 0, q = 0; q < len; q++) {
        bool adv = false;
        while (a + 1 < tr->nadv && tr->astep[a + 1] <= s0 + (int64_t)q) {
            a++;
            adv = true;
        }
        d[q] = tr->ad[a];
        A[q + 1] = A[q] + adv;
    }
    P[0] = P[1] = P[2] = 0;
    for (size_t q = 0; q < len; q++) {
        P[3 * (q + 1)] = P[3 * q] + d[q];
        P[3 * (q + 1) + 1] = P[3 * q + 1] + (double)q * d[q];
        P[3 * (q + 1) + 2] = P[3 * q + 2] + d[q] * d[q];
    }
    size_t np = 0;
    for (size_t c = (size_t)h0; c + (size_t)h0 < len; c++) {
        double v, se, adv;
        fit(P, A, c, (size_t)h0, t->dt, &v, &se, &adv);
        /* a slow tip crosses few bonds in the window: widen it to `travel` of advance */
        size_t h = (size_t)h0;
        if (v * 2.0 * (double)h0 * t->dt < t->travel) {
            double want = v > 0 ? ceil(0.5 * t->travel / (v * t->dt)) : INFINITY;
            h = want > (double)(t->maxhalf) ? (size_t)t->maxhalf : (size_t)want;
            if (c < h || c + h >= len)
                continue; /* the widened window is not all inside the track (yet) */
            fit(P, A, c, h, t->dt, &v, &se, &adv);
        }
        /* the tip moves at both ends of the window: each end quarter holds at least an
         * eighth of its advances (a steady tip: a quarter).  A window reaching past an
         * arrest (or back before a restart) would blend a stationary tip into the slope, a
         * ramp as wide as the window. */
        size_t qh = h / 2 ? h / 2 : 1, lo = c - h, hi = c + h + 1;
        double first = A[lo + qh + 1] - A[lo + 1], last = A[hi] - A[hi - qh], all = A[hi] - A[lo + 1];
        if (!(first > 0 && last > 0 && 8 * first >= all && 8 * last >= all))
            continue;
        double tc = (double)(s0 + (int64_t)c) * t->dt;
        o[np++] = (tip_speed){s0 + (int64_t)c, tc * t->tn_per_s, v / t->cr, se / t->cr, 2.0 * (double)h * t->dt * t->tn_per_s};
    }
    free(d);
    free(P);
    free(A);
    if (!np) {
        free(o);
        o = NULL;
    }
    *out = o;
    *n = np;
    return ERR_OK;
}

size_t tips_select(const tips_t *t, bool primary_only, size_t kmax, long *idx)
{
    size_t got = 0;
    for (size_t k = 0; k < t->ntracks; k++) {
        const tip_track *tr = &t->tr[k];
        if (tr->d < t->min_length * (1.0 - 1e-9) || (primary_only && !tr->primary))
            continue;
        /* insertion into the kmax farthest so far */
        size_t pos = got;
        while (pos > 0 && t->tr[idx[pos - 1]].d < tr->d)
            pos--;
        if (pos >= kmax)
            continue;
        size_t end = got < kmax ? got : kmax - 1;
        for (size_t q = end; q > pos; q--)
            idx[q] = idx[q - 1];
        idx[pos] = (long)k;
        if (got < kmax)
            got++;
    }
    return got;
}
