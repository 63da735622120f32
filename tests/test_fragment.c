/* test_fragment.c: fragment labels, areas, counts through time, the exponential fit, N_c(r). */
#include <math.h>
#include <omp.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fragment.h"
#include "holed_plate.h"
#include "lattice.h"
#include "testlib.h"

/* Breaks every intact bond whose ends lie in different regions; returns the count. */
static size_t cut_regions(lattice_t *lat, int (*region)(double, double))
{
    size_t c = 0;
    for (size_t b = 0; b < 3 * lat->n; b++) {
        if (lat->bond[b] != BOND_INTACT)
            continue;
        size_t i, j;
        lattice_bond_nodes(lat, b, &i, &j);
        if (region(lat->x[i], lat->y[i]) != region(lat->x[j], lat->y[j])) {
            lattice_cut_bond(lat, b, BOND_BROKEN);
            c++;
        }
    }
    return c;
}

/* Independent labelling: breadth-first search with lattice_neighbor, numbered by smallest node. */
static long *bfs_labels(const lattice_t *lat, size_t *count)
{
    long *lab = malloc(lat->n * sizeof *lab);
    size_t *q = malloc(lat->n * sizeof *q);
    for (size_t i = 0; i < lat->n; i++)
        lab[i] = (lat->flag[i] & NODE_REMOVED) ? -1 : -2;
    long next = 0;
    for (size_t s = 0; s < lat->n; s++) {
        if (lab[s] != -2)
            continue;
        size_t h = 0, t = 0;
        q[t++] = s;
        lab[s] = next;
        while (h < t) {
            size_t u = q[h++];
            for (int d = 0; d < 6; d++) {
                long b = lattice_bond_id(lat, u, d);
                if (b < 0 || lat->bond[b] != BOND_INTACT)
                    continue;
                long v = lattice_neighbor(lat, u, d);
                if (lab[v] == -2) {
                    lab[v] = next;
                    q[t++] = (size_t)v;
                }
            }
        }
        next++;
    }
    free(q);
    *count = (size_t)next;
    return lab;
}

static int quadrant(double x, double y) { return (x > 0.03e-3) + 2 * (y > 0.02e-3); }

static void test_hand_cut(void)
{
    scene_t s = t_plate(PLATE_SQUARE, 3e-3, 0.1e-3);
    lattice_t lat;
    if (lattice_create(&lat, &s, NULL) != ERR_OK) {
        t_check(false, "hand cut: lattice builds", " ");
        return;
    }
    t_drill(&lat, 0.35e-3);
    cut_regions(&lat, quadrant);
    /* one node cut loose on its own, far from the cuts */
    size_t lone = lat.row_start[lat.nrows - 3] + 3;
    for (int d = 0; d < 6; d++) {
        long b = lattice_bond_id(&lat, lone, d);
        if (b >= 0 && lat.bond[b] == BOND_INTACT)
            lattice_cut_bond(&lat, (size_t)b, BOND_BROKEN);
    }
    size_t want_nodes[4] = {0, 0, 0, 0};
    for (size_t i = 0; i < lat.n; i++)
        if (!(lat.flag[i] & NODE_REMOVED) && i != lone)
            want_nodes[quadrant(lat.x[i], lat.y[i])]++;

    fragment_set f;
    omp_set_num_threads(1);
    err_code rc = fragment_find(&lat, NULL, &f, NULL);
    t_check(rc == ERR_OK && f.count == 5, "hand cut: four quadrants and one loose node give 5 fragments",
            "got %zu", f.count);
    /* the quadrants' smallest nodes: lower left (node 0), lower right (row 0), then upper
     * left, the loose node's row comes before the upper right's first node? no: the upper
     * right quadrant starts in its first row, long before the loose node's row. */
    t_check(f.count == 5 && f.label[0] == 0 && f.label[lat.row_start[1] - 1] == 1 &&
                f.label[lat.n - 1] == 3 && f.label[lone] == 4,
            "hand cut: labels follow the smallest node (LL 0, LR 1, UL 2, UR 3, loose 4)",
            "LL %ld LR %ld UR %ld loose %ld", f.label[0], f.label[lat.row_start[1] - 1],
            f.label[lat.n - 1], f.label[lone]);
    bool areas = f.count == 5;
    for (int q = 0; q < 4 && areas; q++) {
        long l = q == 0 ? 0 : q == 1 ? 1 : q == 2 ? 2 : 3;
        areas = f.nodes[l] == want_nodes[q] &&
                fabs(f.area[l] - (double)want_nodes[q] * lat.node_area) < 1e-18;
    }
    t_check(areas && f.nodes[4] == 1, "hand cut: node counts and areas match the regions",
            "LL %zu/%zu LR %zu/%zu UL %zu/%zu UR %zu/%zu", f.nodes[0], want_nodes[0], f.nodes[1],
            want_nodes[1], f.nodes[2], want_nodes[2], f.nodes[3], want_nodes[3]);
    t_close(f.rmax[0], hypot(lat.x[0], lat.y[0]), 1e-12,
            "hand cut: bounding radius of the lower-left piece is its corner's distance");
    t_check(f.cx[0] < 0 && f.cy[0] < 0 && f.cx[3] > 0 && f.cy[3] > 0 && f.rmin[0] >= 0.35e-3 &&
                f.rmin[0] < 0.35e-3 + lat.a,
            "hand cut: centroids in their quadrants, nearest node at the hole edge",
            "LL (%.3g, %.3g) mm, rmin %.4g mm", f.cx[0] * 1e3, f.cy[0] * 1e3, f.rmin[0] * 1e3);
    size_t excl;
    size_t kept = fragment_retained(&f, 2 * lat.node_area, &excl);
    t_check(kept == 4 && excl == 1, "hand cut: A_min above one node excludes the loose node only",
            "kept %zu excluded %zu", kept, excl);

    omp_set_num_threads(2);
    fragment_set f2;
    fragment_find(&lat, NULL, &f2, NULL);
    t_check(f2.count == f.count && memcmp(f.label, f2.label, lat.n * sizeof *f.label) == 0,
            "hand cut: labels identical on 1 and 2 threads", " ");
    fragment_free(&f2);
    fragment_free(&f);
    lattice_destroy(&lat);
}

/* Random damage: many fragments of every shape, some reaching across the threads' row
 * blocks; labels against an independent search, on 1, 2 and 3 threads. */
static void test_random_damage(void)
{
    lattice_t lat;
    t_random_damage(&lat);
    size_t want;
    long *ref = bfs_labels(&lat, &want);
    bool same = true;
    size_t got = 0;
    for (int th = 1; th <= 3; th++) {
        omp_set_num_threads(th);
        fragment_set f;
        fragment_find(&lat, NULL, &f, NULL);
        got = f.count;
        if (f.count != want || memcmp(f.label, ref, lat.n * sizeof *ref) != 0)
            same = false;
        fragment_free(&f);
    }
    t_check(same && want > 50, "random damage: labels equal an independent search on 1, 2, 3 threads",
            "%zu fragments (search: %zu)", got, want);
    free(ref);
    lattice_destroy(&lat);
}

static int halves(double x, double y) { return x > 0.03e-3; }

static void test_history(void)
{
    scene_t s = t_plate(PLATE_SQUARE, 3e-3, 0.1e-3);
    lattice_t lat;
    lattice_create(&lat, &s, NULL);
    /* break the vertical cut first, then the horizontal one: 1 -> 2 -> 4 fragments */
    int64_t *order = malloc(3 * lat.n * sizeof *order);
    size_t nb = 0;
    for (size_t b = 0; b < 3 * lat.n; b++) {
        if (lat.bond[b] != BOND_INTACT)
            continue;
        size_t i, j;
        lattice_bond_nodes(&lat, b, &i, &j);
        if (halves(lat.x[i], lat.y[i]) != halves(lat.x[j], lat.y[j]))
            order[nb++] = (int64_t)b;
    }
    size_t nv = nb;
    for (size_t b = 0; b < 3 * lat.n; b++) {
        if (lat.bond[b] != BOND_INTACT)
            continue;
        size_t i, j;
        lattice_bond_nodes(&lat, b, &i, &j);
        if (halves(lat.x[i], lat.y[i]) == halves(lat.x[j], lat.y[j]) &&
            quadrant(lat.x[i], lat.y[i]) != quadrant(lat.x[j], lat.y[j]))
            order[nb++] = (int64_t)b;
    }
    for (size_t k = 0; k < nb; k++)
        lattice_cut_bond(&lat, (size_t)order[k], BOND_BROKEN);
    size_t *all = malloc((nb + 1) * sizeof *all), *ret = malloc((nb + 1) * sizeof *ret);
    fragment_history(&lat, lat.bond, order, nb, 0.0, all, ret, NULL);
    t_check(all[0] == 1 && all[nv - 1] == 1 && all[nv] == 2 && all[nb] == 4,
            "history: 1 piece, 2 once the vertical cut is through, 4 at the end",
            "start %zu, one bond short %zu, vertical done %zu, end %zu", all[0], all[nv - 1],
            all[nv], all[nb]);
    /* plate ~9 mm^2, halves ~4.5 mm^2, quadrants ~2.3 mm^2: A_min = 4 mm^2 keeps the halves */
    fragment_history(&lat, lat.bond, order, nb, 4e-6, all, ret, NULL);
    t_check(ret[0] == 1 && ret[nv] == 2 && ret[nb] == 0,
            "history: retained counts follow A_min (plate, both halves, no quadrant)",
            "retained at start %zu, after the vertical cut %zu, at the end %zu", ret[0], ret[nv],
            ret[nb]);
    free(all);
    free(ret);
    free(order);
    lattice_destroy(&lat);
}

static void test_fit(void)
{
    const size_t n = 2000;
    const double b = 0.5e6; /* 1/m^2: A_mean = 2 mm^2 */
    double *A = malloc(n * sizeof *A);
    t_seed(20240601);
    for (size_t k = 0; k < n; k++)
        A[k] = -log(t_rand_uniform()) / b;
    fragment_fit fit;
    err_code rc = fragment_fit_exp(A, n, &fit, NULL);
    t_check(rc == ERR_OK, "fit: 2000 exponential areas fit", " ");
    t_rel(fit.b, b, 0.02, "fit: b recovered within 2% from 2000 seeded exponential areas");
    t_rel(fit.alpha, 1.0, 0.05, "fit: alpha near 1 for an exact exponential");
    /* the scatter of b falls as 1/sqrt(n): 20,000 areas must land well inside 2% */
    double *B = malloc(10 * n * sizeof *B);
    for (size_t k = 0; k < 10 * n; k++)
        B[k] = -log(t_rand_uniform()) / b;
    fragment_fit fb;
    fragment_fit_exp(B, 10 * n, &fb, NULL);
    t_rel(fb.b, b, 0.02, "fit: b recovered within 2% from 20,000 seeded exponential areas");
    free(B);
    t_check(fit.R2 > 0.98, "fit: R^2 of an exponential sample above 0.98", "R2 %.5f", fit.R2);
    /* without sampling noise (the quantiles of the distribution) the estimator is unbiased
     * to far better than the sampling scatter */
    for (size_t k = 0; k < n; k++)
        A[k] = -log(1.0 - ((double)k + 0.5) / (double)n) / b;
    fragment_fit_exp(A, n, &fit, NULL);
    t_rel(fit.b, b, 0.005, "fit: b from the exact quantiles within 0.5% (no bias)");
    t_rel(fit.A_mean, 1.0 / b, 0.01, "fit: A_mean of the quantiles is 1/b");
    double Ad[3] = {1, 1, 1}, Pd[3], Au[3];
    size_t m = fragment_cumulative(Ad, 3, Au, Pd);
    t_check(m == 1 && Pd[0] == 1.0, "cumulative: equal areas give one point at P = 1", "m %zu", m);
    t_check(fragment_fit_exp(Ad, 3, &fit, NULL) == ERR_INTERNAL,
            "fit: one distinct area is refused", " ");
    double x[4] = {1, 2, 3, 4}, y[4] = {2.5, 4.5, 6.5, 8.5};
    fragment_line ln;
    fragment_fit_line(x, y, 4, &ln, NULL);
    t_check(fabs(ln.slope - 2) < 1e-12 && fabs(ln.intercept - 0.5) < 1e-12 && ln.R2 > 1 - 1e-12,
            "line fit: exact line recovered", "slope %.6g intercept %.6g", ln.slope, ln.intercept);
    free(A);
}

static int sectors(double x, double y)
{
    double r = hypot(x, y), th = atan2(y, x) + M_PI;
    if (r < 1.6e-3)
        return (int)floor(th / (M_PI / 2)) % 4;
    return 4 + (int)floor(th / (M_PI / 4)) % 8;
}

static void test_nc(void)
{
    scene_t s = t_plate(PLATE_DISK, 6e-3, 0.1e-3);
    lattice_t lat;
    lattice_create(&lat, &s, NULL);
    t_drill(&lat, 0.5e-3);
    cut_regions(&lat, sectors);
    fragment_set f;
    fragment_find(&lat, NULL, &f, NULL);
    t_check(f.count == 12, "N_c plate: 4 inner sectors and 8 outer sectors", "got %zu", f.count);
    double r[6] = {0.3e-3, 1.0e-3, 1.3e-3, 2.0e-3, 2.7e-3, 3.5e-3};
    int want[6] = {0, 4, 4, 8, 8, 0};
    int nc[6], nca[6];
    fragment_nc(&lat, NULL, &f, 0.0, r, 6, nc, nca, NULL);
    bool ok = true;
    for (int k = 0; k < 6; k++)
        ok &= nc[k] == want[k] && nca[k] == want[k];
    t_check(ok, "N_c: 0 in the hole, 4 through the inner ring, 8 through the outer, 0 outside",
            "%d %d %d %d %d %d", nc[0], nc[1], nc[2], nc[3], nc[4], nc[5]);
    /* inner sectors ~1.8 mm^2, outer ~2.5 mm^2: A_min = 2.2 mm^2 drops the inner ones */
    fragment_nc(&lat, NULL, &f, 2.2e-6, r, 6, nc, nca, NULL);
    t_check(nc[1] == 0 && nca[1] == 4 && nc[3] == 8,
            "N_c: fragments below A_min are not counted, N_c_all still counts them",
            "inner %d (all %d), outer %d", nc[1], nca[1], nc[3]);
    fragment_free(&f);
    lattice_destroy(&lat);
}

int main(void)
{
    test_hand_cut();
    test_random_damage();
    test_history();
    test_fit();
    test_nc();
    return t_done();
}
