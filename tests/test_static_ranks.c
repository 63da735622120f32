/* test_static_ranks.c: each MPI rank holds the static stage's fields of its own rows and
 * halos only (docs/scaling.md, Memory per rank).  Case 2 at a = 0.2 mm (104,447 nodes), run
 * alone and under mpirun -np 2 and 3.  On every rank the static stage split over the ranks
 * (prestress_solve_ranks, solved, then again from the cache it filled) and the whole-plate
 * static stage (prestress_solve) are formed; then, for the solved and the cached one,
 *   - the split fields' displacement, T and e are the whole ones bit for bit on every node
 *     the rank holds, and its stresses on its own rows;
 *   - the extremes, the largest bond strains (and bond), the energies and the solver's
 *     numbers are the plate's, bit for bit;
 *   - a rank holds its rows, two halo rows each side and the dynamic state's padding, and no
 *     page of its displacement or stress beyond them is resident (mincore), where the whole
 *     fields' every page is: fields allocated whole on every rank fail here;
 * and static.h5 written by every rank for its rows holds the whole-plate file's datasets,
 * bit for bit. */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "derive.h"
#include "par.h"
#include "prestress.h"
#include "snap.h"
#include "testlib.h"

/* Resident pages of an array of n elements of size sz outside elements [lo, hi). */
static size_t outside(const void *p, size_t n, size_t sz, size_t lo, size_t hi, size_t *all)
{
    const char *c = p;
    size_t r1, a1, r2, a2;
    t_resident(c, c + lo * sz, &r1, &a1);
    t_resident(c + hi * sz, c + n * sz, &r2, &a2);
    *all = a1 + a2;
    return r1 + r2;
}

static size_t differ(const void *a, const void *b, size_t sz, size_t lo, size_t hi)
{
    size_t d = 0;
    for (size_t i = lo; i < hi; i++)
        d += memcmp((const char *)a + i * sz, (const char *)b + i * sz, sz) != 0;
    return d;
}

static void compare(const char *what, const lattice_t *lat, const prestress_t *p, const prestress_t *w)
{
    int me = par_rank();
    size_t lo = p->lo, hi = p->hi, o0 = lat->row_start[p->k0], o1 = lat->row_start[p->k1];
    size_t d1 = differ(p->ux, w->ux, 8, lo, hi) + differ(p->uy, w->uy, 8, lo, hi) + differ(p->T, w->T, 8, lo, hi) +
                differ(p->e, w->e, 8, lo, hi);
    t_check(d1 == 0, "the held displacement, T and e are the whole plate's, bit for bit", "%s, rank %d: %zu differ",
            what, me, d1);
    size_t d2 = differ(p->sxx, w->sxx, 8, o0, o1) + differ(p->syy, w->syy, 8, o0, o1) +
                differ(p->sxy, w->sxy, 8, o0, o1) + differ(p->smax, w->smax, 4, o0, o1) +
                differ(p->smin, w->smin, 4, o0, o1) + differ(p->angle, w->angle, 4, o0, o1);
    t_check(d2 == 0, "the own rows' stresses are the whole plate's, bit for bit", "%s, rank %d: %zu differ", what, me,
            d2);
    const field_extremes *a = &p->ext, *b = &w->ext;
    bool ext = a->smax == b->smax && a->smin == b->smin && a->smax_node == b->smax_node &&
               a->smin_node == b->smin_node && a->smax_x == b->smax_x && a->smax_y == b->smax_y &&
               a->smin_x == b->smin_x && a->smin_y == b->smin_y;
    t_check(ext, "the stress extremes are the plate's", "%s, rank %d: %.9g at %zu / %.9g at %zu", what, me, a->smax,
            a->smax_node, b->smax, b->smax_node);
    bool num = !memcmp(&p->bond_strain_max, &w->bond_strain_max, 8) &&
               p->bond_strain_max_bond == w->bond_strain_max_bond &&
               !memcmp(&p->bond_strain_max_elastic, &w->bond_strain_max_elastic, 8) && !memcmp(&p->U, &w->U, 8) &&
               !memcmp(&p->U_spring, &w->U_spring, 8);
    t_check(num, "the largest bond strains and the energies are the plate's, bit for bit",
            "%s, rank %d: %.17g (bond %zu) / %.17g (bond %zu), U %.17g / %.17g, U_spring %.17g / %.17g", what, me,
            p->bond_strain_max, p->bond_strain_max_bond, w->bond_strain_max, w->bond_strain_max_bond, p->U, w->U,
            p->U_spring, w->U_spring);
    t_check(p->stats.iterations == w->stats.iterations &&
                !memcmp(&p->stats.relative_residual, &w->stats.relative_residual, 8),
            "the solver's iterations and residual are the one-rank solve's", "%s: %d, %.17g / %d, %.17g", what,
            p->stats.iterations, p->stats.relative_residual, w->stats.iterations, w->stats.relative_residual);

    /* What a rank holds, and that it holds nothing else. */
    size_t n = lat->n, maxrow = 0;
    for (int k = 0; k < lat->nrows; k++)
        if (lat->row_start[k + 1] - lat->row_start[k] > maxrow)
            maxrow = lat->row_start[k + 1] - lat->row_start[k];
    int R = par_size(), row0[R + 1];
    par_split_rows(lat->row_start, lat->nrows, R, row0); /* the dynamic stage's rows of each rank */
    int k0 = row0[me], k1 = row0[me + 1];
    int r0 = k0 >= 2 ? k0 - 2 : 0, r1 = k1 + 2 <= lat->nrows ? k1 + 2 : lat->nrows;
    size_t x0 = lat->row_start[r0] > maxrow + 16 ? lat->row_start[r0] - maxrow - 16 : 0;
    size_t x1 = lat->row_start[r1] + maxrow + 16 < n ? lat->row_start[r1] + maxrow + 16 : n;
    t_check(p->ranks == R && p->k0 == k0 && p->k1 == k1 && lo == x0 && hi == x1,
            "each rank holds its rows, two halo rows each side and the dynamic state's padding",
            "%s, rank %d of %d: rows [%d, %d), nodes [%zu, %zu) of %zu, expected rows [%d, %d), nodes [%zu, %zu)",
            what, me, p->ranks, p->k0, p->k1, lo, hi, n, k0, k1, x0, x1);
    size_t all[3], res = outside(p->ux, n, 8, x0, x1, &all[0]) + outside(p->sxx, n, 8, x0, x1, &all[1]) +
                           outside(p->smax, n, 4, x0, x1, &all[2]);
    t_check(res == 0, "no page of the displacement or the stresses beyond the rank's part is resident",
            "%s, rank %d: %zu pages resident", what, me, res);
    if (par_size() > 1)
        t_check(all[0] > 0 && hi - lo < n * 3 / 4, "a rank of several holds a part of the plate",
                "%s, rank %d: [%zu, %zu) of %zu", what, me, lo, hi, n);
}

/* Every /static dataset of two files, bit for bit (rank 0). */
static void same_static(const char *a, const char *b)
{
    snap_entry *ents = NULL;
    size_t ne = 0, bad = 0;
    err_t e = {0};
    if (!t_check(snap_group_list(a, "static", &ents, &ne, &e) == ERR_OK && ne >= 11, "static.h5 lists /static",
                 "%s", e.msg))
        return;
    for (size_t k = 0; k < ne; k++) {
        char path[200];
        snprintf(path, sizeof path, "static/%s", ents[k].name);
        size_t la = 0, lb = 0, sz = ents[k].type == SNAP_F64 ? 8 : ents[k].type == SNAP_F32 ? 4 : 1;
        if (snap_dataset_length(a, path, &la, &e) || snap_dataset_length(b, path, &lb, &e) || la != lb) {
            bad++;
            continue;
        }
        char *x = malloc(la * sz + 1), *y = malloc(la * sz + 1);
        if (!x || !y || snap_read(a, path, ents[k].type, x, la, &e) || snap_read(b, path, ents[k].type, y, la, &e) ||
            memcmp(x, y, la * sz) != 0) {
            bad++;
            printf("  %s differs\n", path);
        }
        free(x), free(y);
    }
    free(ents);
    t_check(bad == 0, "static.h5 written by every rank for its rows is the whole-plate file, bit for bit",
            "%zu of %zu datasets differ", bad, ne);
}

int main(int argc, char **argv)
{
    par_init(&argc, &argv);
    scene_t s;
    material_props mp;
    derived_t der;
    lattice_t lat;
    prestress_t w = {0}, p = {0}, c = {0};
    err_t e = {0};
    const char *sets[] = {"lattice.a=2e-4"};
    char dir[256] = {0};
    if (par_root()) {
        const char *t = t_tmpdir("static-ranks");
        snprintf(dir, sizeof dir, "%s", t ? t : "");
    }
    par_bcast_bytes(dir, sizeof dir, 0);
    if (!t_check(dir[0] != 0, "a temporary folder", "none") ||
        !t_check(scene_load(&s, t_src("scenes/verify/coarse-case2.yaml"), sets, 1, &e) == ERR_OK, "scene", "%s",
                 e.msg) ||
        !t_check(material_derive(&s.material, &mp, &e) == ERR_OK && derive_scene(&s, &der, &e) == ERR_OK &&
                     lattice_create(&lat, &s, &e) == ERR_OK,
                 "material, constants and lattice", "%s", e.msg))
        return par_max_int(t_done());
    char cache[300];
    snprintf(cache, sizeof cache, "%s/cache", dir);
    bool ok = t_check(prestress_solve(&s, &lat, &mp, NULL, NULL, &w, &e) == ERR_OK, "the whole static stage", "%s",
                      e.msg);
    ok = ok && t_check(prestress_solve_ranks(&s, &lat, &mp, cache, NULL, true, &p, &e) == ERR_OK && !p.from_cache,
                       "the static stage split over the ranks, solved", "%s", e.msg);
    ok = ok && t_check(prestress_solve_ranks(&s, &lat, &mp, cache, NULL, true, &c, &e) == ERR_OK && c.from_cache,
                       "the static stage split over the ranks, from the cache", "%s", e.msg);
    if (ok) {
        compare("solved", &lat, &p, &w);
        compare("cached", &lat, &c, &w);
        size_t all, res = 0;
        t_resident(w.ux, w.ux + lat.n, &res, &all);
        t_check(all > 0 && res == all, "every page of the whole fields' displacement is resident (the check can fail)",
                "%zu of %zu", res, all);
        char fa[320], fb[320];
        snprintf(fa, sizeof fa, "%s/split.h5", dir);
        snprintf(fb, sizeof fb, "%s/whole.h5", dir);
        err_code ra = prestress_write(&c, &s, &lat, &der, "", fa, &e);
        t_check(ra == ERR_OK, "static.h5 written by every rank for its rows", "%s", e.msg);
        err_code rb = prestress_write(&w, &s, &lat, &der, "", fb, &e);
        t_check(rb == ERR_OK, "static.h5 of the whole fields, by rank 0", "%s", e.msg);
        par_barrier();
        if (par_root() && !ra && !rb)
            same_static(fa, fb);
        if (par_root())
            printf("%d rank(s): %zu nodes; rank 0 holds [%zu, %zu) of the static fields\n", par_size(), lat.n, c.lo,
                   c.hi);
    }
    prestress_free(&w);
    prestress_free(&p);
    prestress_free(&c);
    lattice_destroy(&lat);
    par_barrier();
    int status = par_max_int(t_done());
    par_finalize();
    return status;
}
