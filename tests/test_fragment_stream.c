/* test_fragment_stream.c: the row-by-row labeller against the whole-plate one (fragment_find,
 * fragment_nc, fragment_history) on cracked plates, with fragments that cross the slab
 * boundaries many times; the lattice of rows against the whole lattice; and a working set
 * that does not grow with the plate's height. */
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

/* Bond states from memory, counting the rows read. */
typedef struct mem_rows {
    const lattice_t *lat;
    const uint8_t *st;
    size_t rows_read;
} mem_rows;

static err_code read_mem(void *ctx, int r0, int r1, uint8_t *buf, err_t *e)
{
    (void)e;
    mem_rows *m = ctx;
    size_t lo = 3 * m->lat->row_start[r0], hi = 3 * m->lat->row_start[r1];
    memcpy(buf, m->st + lo, hi - lo);
    m->rows_read += (size_t)(r1 - r0);
    return ERR_OK;
}

/* Breaks every intact bond whose ends lie in different regions. */
static void cut_regions(lattice_t *lat, int (*region)(double, double))
{
    for (size_t b = 0; b < 3 * lat->n; b++) {
        if (lat->bond[b] != BOND_INTACT)
            continue;
        size_t i, j;
        lattice_bond_nodes(lat, b, &i, &j);
        if (region(lat->x[i], lat->y[i]) != region(lat->x[j], lat->y[j]))
            lattice_cut_bond(lat, b, BOND_BROKEN);
    }
}

static bool same_doubles(const double *a, const double *b, size_t n) { return !memcmp(a, b, n * sizeof *a); }

/* The stream on slabs of slab_rows against fragment_find, fragment_nc and fragment_history
 * (the broken bonds re-added in a random order); returns the fragment count, 0 on a
 * mismatch.  *prov receives the provisional labels. */
static size_t compare(const char *what, const lattice_t *lat, int slab_rows, size_t *prov)
{
    omp_set_num_threads(1);
    fragment_set f;
    fragment_find(lat, NULL, &f, NULL);
    enum { NR = 12 };
    double r[NR];
    double L = fmin(lat->size, lat->height);
    for (int k = 0; k < NR; k++)
        r[k] = (k + 0.5) / NR * 0.5 * L;
    double A_min = 3.5 * lat->node_area;
    int nc[NR], nc_all[NR], nc2[NR], nc2_all[NR];
    fragment_nc(lat, NULL, &f, A_min, r, NR, nc, nc_all, NULL);

    size_t n = lat->n, *qn = malloc(n * sizeof *qn);
    long *ql = malloc(n * sizeof *ql);
    for (size_t i = 0; i < n; i++)
        qn[i] = i;
    mem_rows src = {lat, lat->bond, 0};
    fragment_stream_opts o = {.slab_rows = slab_rows, .query = qn, .nquery = n, .query_label = ql, .r = r,
                              .nr = NR, .A_min = A_min, .nc = nc2, .nc_all = nc2_all};
    fragment_set g;
    fragment_stream_stats st;
    err_code rc = fragment_stream(lat, read_mem, &src, &o, &g, &st, NULL);
    *prov = st.provisional;
    bool ok = rc == ERR_OK && g.count == f.count && g.label == NULL;
    if (ok)
        ok = !memcmp(ql, f.label, n * sizeof *ql) && !memcmp(g.first, f.first, f.count * sizeof *f.first) &&
             !memcmp(g.nodes, f.nodes, f.count * sizeof *f.nodes) && same_doubles(g.area, f.area, f.count) &&
             same_doubles(g.cx, f.cx, f.count) && same_doubles(g.cy, f.cy, f.count) &&
             same_doubles(g.rmin, f.rmin, f.count) && same_doubles(g.rmax, f.rmax, f.count) &&
             !memcmp(nc, nc2, sizeof nc) && !memcmp(nc_all, nc2_all, sizeof nc);
    t_check(ok && src.rows_read == 2 * (size_t)lat->nrows,
            "stream: labels, table and N_c equal the whole-plate labeller's, each row read twice",
            "%s, slabs of %d rows: %zu fragments (whole plate %zu), rows read %zu of %d x 2", what, slab_rows,
            g.count, f.count, src.rows_read, lat->nrows);

    /* the counts through time: the broken bonds in a random order, re-added from the end */
    size_t nb = 0;
    int64_t *bonds = malloc(3 * n * sizeof *bonds);
    for (size_t b = 0; b < 3 * n; b++)
        if (lat->bond[b] == BOND_BROKEN)
            bonds[nb++] = (int64_t)b;
    t_seed(99);
    for (size_t k = nb; k > 1; k--) {
        size_t j = (size_t)(t_rand_u64() % k);
        int64_t t = bonds[k - 1];
        bonds[k - 1] = bonds[j], bonds[j] = t;
    }
    size_t *all = malloc((nb + 1) * sizeof *all), *ret = malloc((nb + 1) * sizeof *ret);
    size_t *all2 = malloc((nb + 1) * sizeof *all2), *ret2 = malloc((nb + 1) * sizeof *ret2);
    long *li = malloc((nb + 1) * sizeof *li), *lj = malloc((nb + 1) * sizeof *lj);
    fragment_history(lat, lat->bond, bonds, nb, A_min, all, ret, NULL);
    for (size_t k = 0; k < nb; k++) {
        size_t i, j;
        lattice_bond_nodes(lat, (size_t)bonds[k], &i, &j);
        li[k] = ql[i], lj[k] = ql[j]; /* the labels the stream gave */
    }
    rc = rc ? rc : fragment_history_merge(&g, li, lj, nb, lat->node_area, A_min, all2, ret2, NULL);
    bool hist = rc == ERR_OK && !memcmp(all, all2, (nb + 1) * sizeof *all) &&
                !memcmp(ret, ret2, (nb + 1) * sizeof *ret);
    t_check(hist && all[0] == 1 && all[nb] == g.count,
            "stream: fragment counts after every break equal fragment_history's", "%s: %zu breaks, %zu -> %zu",
            what, nb, nb ? all[0] : 0, nb ? all[nb] : 0);
    free(bonds), free(all), free(ret), free(all2), free(ret2), free(li), free(lj);
    free(qn), free(ql);
    size_t c = ok ? g.count : 0;
    fragment_free(&f);
    fragment_free(&g);
    return c;
}

/* Two interleaved spiral arms about the centre, pitch 0.4 mm: each arm one fragment that
 * winds through every row block. */
static int spiral(double x, double y)
{
    double r = hypot(x, y), th = atan2(y, x) + M_PI, c = 0.4e-3;
    long k = (long)floor((r - c * th / (2 * M_PI)) / (0.5 * c));
    return (int)(((k % 2) + 2) % 2);
}

/* Two interlocking combs: teeth 0.3 mm wide hang from a spine at the top and rise from one at
 * the bottom; the top comb's teeth start as separate labels and meet only at its spine. */
static double comb_h;
static int comb(double x, double y)
{
    if (y > 0.5 * comb_h - 0.25e-3)
        return 0;
    if (y < -0.5 * comb_h + 0.25e-3)
        return 1;
    return (int)(((long)floor((x + 1.65e-3) / 0.3e-3) % 2 + 2) % 2); /* the plate's edges inside teeth */
}

/* A serpentine: horizontal bands joined alternately at the left and right ends, one fragment
 * that runs up the plate as a zigzag, and its complement. */
static int serpentine(double x, double y)
{
    long band = (long)floor(y / 0.25e-3);
    if (band % 2 == 0)
        return 0;
    bool right = ((band / 2) % 2 + 2) % 2 == 0;
    if (right ? x > 1.2e-3 : x < -1.2e-3)
        return 0; /* the link at one end */
    return 1;
}

static int quadrant(double x, double y) { return (x > 0.03e-3) + 2 * (y > 0.02e-3); }

static void test_patterns(void)
{
    size_t prov;
    {
        scene_t s = t_plate(PLATE_SQUARE, 3e-3, 0.1e-3);
        lattice_t lat;
        lattice_create(&lat, &s, NULL);
        t_drill(&lat, 0.35e-3);
        cut_regions(&lat, quadrant);
        size_t c = compare("quadrants", &lat, 0, &prov);
        t_check(c == 4, "stream: a holed square cut in quadrants has 4 fragments", "got %zu", c);
        lattice_destroy(&lat);
    }
    {
        scene_t s = t_plate(PLATE_DISK, 4e-3, 0.05e-3);
        lattice_t lat;
        lattice_create(&lat, &s, NULL);
        t_drill(&lat, 0.3e-3);
        cut_regions(&lat, spiral);
        int slabs[3] = {1, 3, 0};
        size_t c = 0;
        for (int q = 0; q < 3; q++)
            c = compare("spiral disk", &lat, slabs[q], &prov);
        /* the raster meets each arm many times before it knows the pieces are one */
        t_check(c >= 2 && prov >= c + 5, "stream: the spiral's arms are met as many provisional labels that merge",
                "%zu fragments from %zu provisional labels", c, prov);
        lattice_destroy(&lat);
    }
    {
        scene_t s = t_plate(PLATE_SQUARE, 3e-3, 0.1e-3);
        comb_h = 3e-3;
        lattice_t lat;
        lattice_create(&lat, &s, NULL);
        cut_regions(&lat, comb);
        size_t c = compare("combs", &lat, 2, &prov);
        t_check(c == 2 && prov >= 7, "stream: two interlocking combs are 2 fragments, from 7 or more provisional labels",
                "%zu fragments, %zu provisional", c, prov);
        lattice_destroy(&lat);
    }
    {
        scene_t s = t_plate(PLATE_SQUARE, 3e-3, 0.1e-3);
        lattice_t lat;
        lattice_create(&lat, &s, NULL);
        cut_regions(&lat, serpentine);
        size_t c = compare("serpentine", &lat, 1, &prov);
        t_check(c >= 2, "stream: the serpentine", "%zu fragments", c);
        lattice_destroy(&lat);
    }
    {
        lattice_t lat;
        t_random_damage(&lat);
        size_t c = compare("random damage", &lat, 5, &prov);
        t_check(c > 50, "stream: random damage gives many fragments", "%zu", c);
        lattice_destroy(&lat);
    }
}

/* A lattice of rows gives the whole lattice's positions, neighbours and removed nodes, and
 * the stream over it the same fragments. */
static void test_rows_lattice(void)
{
    scene_t s = t_plate(PLATE_DISK, 3e-3, 0.1e-3);
    s.lattice.angle_deg = 17.0;
    lattice_t lat, rows;
    lattice_create(&lat, &s, NULL);
    t_drill(&lat, 0.4e-3);
    cut_regions(&lat, spiral);
    lattice_create_rows(&rows, &s, NULL);
    mem_rows src = {&lat, lat.bond, 0};
    fragment_stream_removed(&rows, read_mem, &src, &rows.removed, &rows.nremoved, NULL);
    bool pos = rows.n == lat.n && rows.nrows == lat.nrows && rows.x == NULL && rows.nbonds == lat.nbonds;
    size_t removed = 0;
    for (size_t i = 0; i < lat.n && pos; i++) {
        double x, y;
        lattice_node_xy(&rows, i, &x, &y);
        pos = !memcmp(&x, &lat.x[i], sizeof x) && !memcmp(&y, &lat.y[i], sizeof y) &&
              lattice_row(&rows, i) == lat.row_of[i] &&
              lattice_is_removed(&rows, i) == ((lat.flag[i] & NODE_REMOVED) != 0) &&
              lattice_at_hole(&rows, i) == lattice_at_hole(&lat, i);
        for (int d = 0; d < 6 && pos; d++)
            pos = lattice_neighbor(&rows, i, d) == lattice_neighbor(&lat, i, d);
        removed += (lat.flag[i] & NODE_REMOVED) != 0;
    }
    t_check(pos && removed > 0 && rows.nremoved == removed,
            "rows lattice: positions bit for bit, rows, neighbours and removed nodes as the whole lattice's",
            "%zu removed (listed %zu)", removed, rows.nremoved);
    fragment_set f, g;
    fragment_find(&lat, NULL, &f, NULL);
    src.rows_read = 0;
    fragment_stream(&rows, read_mem, &src, NULL, &g, NULL, NULL);
    t_check(g.count == f.count && !memcmp(g.first, f.first, f.count * sizeof *f.first) &&
                same_doubles(g.cx, f.cx, f.count) && same_doubles(g.rmax, f.rmax, f.count),
            "rows lattice: the stream over it gives the whole plate's fragments", "%zu / %zu", g.count, f.count);
    fragment_free(&f);
    fragment_free(&g);
    lattice_destroy(&rows);
    lattice_destroy(&lat);
}

/* Stripes 0.3 mm wide running the plate's whole height: the same fragments on any height. */
static int stripes(double x, double y)
{
    (void)y;
    return (int)((long)floor(x / 0.3e-3) + 100);
}

/* The working set: two rectangles of one width, one twice the other's height, cut into the
 * same stripes, hold the same bytes (a labeller of the whole plate would hold twice as many
 * on the taller), and far fewer than a byte per node on the taller. */
static void test_bounded(void)
{
    size_t bytes[2][2], count[2], n[2];
    for (int q = 0; q < 2; q++) {
        scene_t s = t_plate(PLATE_RECTANGLE, 4e-3, 0.02e-3);
        s.plate.height = q ? 24e-3 : 12e-3;
        lattice_t lat;
        lattice_create(&lat, &s, NULL);
        cut_regions(&lat, stripes);
        for (int k = 0; k < 2; k++) { /* the default slab, and slabs of 8 rows */
            mem_rows src = {&lat, lat.bond, 0};
            fragment_set g;
            fragment_stream_stats st;
            fragment_stream_opts o = {.slab_rows = k ? 8 : 0};
            fragment_stream(&lat, read_mem, &src, &o, &g, &st, NULL);
            bytes[q][k] = st.bytes_held;
            count[q] = g.count;
            fragment_free(&g);
        }
        n[q] = lat.n;
        lattice_destroy(&lat);
    }
    t_check(count[0] == count[1] && count[0] > 10 && bytes[0][0] == bytes[1][0] && bytes[0][1] == bytes[1][1] &&
                n[1] > 2 * n[0] - 1000,
            "bounded: the labeller holds the same bytes on a plate of twice the height",
            "%zu and %zu nodes, %zu and %zu fragments, %zu and %zu bytes (slabs of 8 rows: %zu and %zu)", n[0],
            n[1], count[0], count[1], bytes[0][0], bytes[1][0], bytes[0][1], bytes[1][1]);
    t_check((double)bytes[1][1] < 0.2 * (double)n[1],
            "bounded: slabs of 8 rows hold under 0.2 byte per node of the taller plate (a labeller of the whole plate: 16 or more)", "%zu bytes for %zu nodes",
            bytes[1][1], n[1]);
}

int main(void)
{
    test_patterns();
    test_rows_lattice();
    test_bounded();
    return t_done();
}
