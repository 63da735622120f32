/* prestress.c: the static stage: eigenstrain loads, equilibrium, residual stress, cache. */
#include "prestress.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "boundary.h"
#include "eigen.h"
#include "par.h"
#include "snap.h"
#include "window.h"

static uint64_t fnv1a(const char *s)
{
    uint64_t h = 1469598103934665603ull;
    for (; *s; s++)
        h = (h ^ (unsigned char)*s) * 1099511628211ull;
    return h;
}

void prestress_cache_key(const scene_t *s, char key[17])
{
    char t[8192];
    snprintf(t, sizeof t,
             "rupert-static-v1|E=%.17g|nu=%.17g|rho=%.17g|plane=%d|shape=%d|size=%.17g|a=%.17g|"
             "angle=%.17g|on=%d|profile=%d|eps0=%.17g|m=%.17g|R=%.17g|w=%.17g|tol=%.17g|solver=%d",
             s->material.E, s->material.nu, s->material.rho, (int)s->material.plane,
             (int)s->plate.shape, s->plate.size, s->lattice.a, s->lattice.angle_deg,
             (int)s->prestress.on, (int)s->prestress.profile, s->prestress.eps0, s->prestress.m,
             s->prestress.R_over_L, s->prestress.width, s->statics.tol, (int)s->statics.solver);
    /* A rectangle's height and flaws change the network; a scene without them keeps the key
     * it always had. */
    if (s->plate.shape == PLATE_RECTANGLE) {
        size_t len = strlen(t);
        snprintf(t + len, sizeof t - len, "|height=%.17g", s->plate.height);
    }
    for (int q = 0; q < s->n_flaws; q++) {
        size_t len = strlen(t);
        const scene_flaw *f = &s->flaws[q];
        snprintf(t + len, sizeof t - len, "|flaw=%.17g,%.17g,%.17g,%.17g", f->x, f->y, f->length,
                 f->angle_deg);
    }
    snprintf(key, 17, "%016llx", (unsigned long long)fnv1a(t));
}

void prestress_free_stresses(prestress_t *ps)
{
    window_free(ps->sxx), window_free(ps->syy), window_free(ps->sxy);
    window_free(ps->smax), window_free(ps->smin), window_free(ps->angle);
    ps->sxx = ps->syy = ps->sxy = NULL;
    ps->smax = ps->smin = ps->angle = NULL;
}

void prestress_free_fields(prestress_t *ps)
{
    window_free(ps->ux), window_free(ps->uy), window_free(ps->T), window_free(ps->e);
    ps->ux = ps->uy = ps->T = ps->e = NULL;
    prestress_free_stresses(ps);
}

void prestress_free(prestress_t *ps)
{
    prestress_free_fields(ps);
    free(ps->row0);
    memset(ps, 0, sizeof *ps);
}

/* The nodes a rank holds of its rows [k0, k1): two halo rows either side and beyond them the
 * widest row and 16 nodes, the part of the plate the dynamic state's arrays hold (step.c,
 * step_init_ranks), which it copies from these fields.  The static stage reads within it:
 * the solve one row around the own rows, the stresses and bond strains two. */
static void hold_nodes(const lattice_t *lat, int k0, int k1, size_t *lo, size_t *hi)
{
    size_t maxrow = 0;
    for (int k = 0; k < lat->nrows; k++)
        if (lat->row_start[k + 1] - lat->row_start[k] > maxrow)
            maxrow = lat->row_start[k + 1] - lat->row_start[k];
    size_t pad = maxrow + 16;
    int r0 = k0 >= 2 ? k0 - 2 : 0, r1 = k1 + 2 <= lat->nrows ? k1 + 2 : lat->nrows;
    size_t a = lat->row_start[r0], b = lat->row_start[r1];
    *lo = a > pad ? a - pad : 0;
    *hi = b + pad < lat->n ? b + pad : lat->n;
}

/* Whole or split (prestress_t.lo, hi): the rows, the part held and the arrays. */
static err_code fields_alloc(prestress_t *ps, const lattice_t *lat, bool split, err_t *e)
{
    size_t n = lat->n;
    ps->n = n;
    ps->ranks = 1;
    ps->k0 = 0, ps->k1 = lat->nrows;
    ps->lo = 0, ps->hi = n;
    if (split) {
        int R = par_size(), me = par_rank();
        if (!(ps->row0 = malloc((size_t)(R + 1) * sizeof *ps->row0)))
            return err_set(e, ERR_NOMEM, "cannot allocate the decomposition");
        par_split_rows(lat->row_start, lat->nrows, R, ps->row0);
        ps->ranks = R;
        ps->k0 = ps->row0[me], ps->k1 = ps->row0[me + 1];
        hold_nodes(lat, ps->k0, ps->k1, &ps->lo, &ps->hi);
    }
    double **d[] = {&ps->ux, &ps->uy, &ps->T, &ps->e, &ps->sxx, &ps->syy, &ps->sxy};
    float **f[] = {&ps->smax, &ps->smin, &ps->angle};
    bool ok = true;
    for (size_t q = 0; q < sizeof d / sizeof *d; q++)
        ok = (*d[q] = window_alloc(n, sizeof(double), ps->lo, ps->hi)) && ok;
    for (size_t q = 0; q < sizeof f / sizeof *f; q++)
        ok = (*f[q] = window_alloc(n, sizeof(float), ps->lo, ps->hi)) && ok;
    return ok ? ERR_OK : err_set(e, ERR_NOMEM, "cannot allocate the static fields of %zu nodes", n);
}

/* What each rank of a split prestress_t holds (hold_nodes of its rows). */
static void rank_holds(const prestress_t *ps, const lattice_t *lat, size_t (*hold)[2])
{
    for (int r = 0; r < ps->ranks; r++)
        hold_nodes(lat, ps->row0[r], ps->row0[r + 1], &hold[r][0], &hold[r][1]);
}

/* Rank 0 finds the cache entry (of n nodes); then every rank reads its part [lo, hi) of
 * it.  All ranks get the same answer: found and read by every rank, or not. */
static err_code cache_load(prestress_t *ps, const char *path, size_t n)
{
    err_t e = {0};
    size_t len = 0;
    bool split = ps->ranks > 1;
    bool there = (split && !par_root()) ||
                 (access(path, R_OK) == 0 && !snap_dataset_length(path, "ux", &len, &e) && len == n);
    if (split)
        there = par_bcast_int(there);
    if (!there)
        return ERR_IO;
    size_t lo = ps->lo, cnt = ps->hi - ps->lo;
    bool bad = snap_read_part(path, "ux", SNAP_F64, ps->ux + lo, lo, cnt, &e) ||
               snap_read_part(path, "uy", SNAP_F64, ps->uy + lo, lo, cnt, &e);
    if (split)
        bad = par_any(bad);
    if (bad) {
        memset(ps->ux + lo, 0, cnt * sizeof *ps->ux); /* the solve's initial guess stays zero */
        memset(ps->uy + lo, 0, cnt * sizeof *ps->uy);
        return ERR_IO;
    }
    double it = 0, res = 0, sec = 0;
    snap_read_attr_f64(path, "iterations", &it, &e);
    snap_read_attr_f64(path, "relative_residual", &res, &e);
    snap_read_attr_f64(path, "seconds", &sec, &e);
    ps->stats.iterations = (int)it;
    ps->stats.relative_residual = res;
    ps->stats.seconds = sec;
    return ERR_OK;
}

/* Per-node datasets written by every rank for its own rows (the nodes of rows [k0, k1) of
 * a split prestress_t, all of them otherwise), in a ranks' session or the one rank's file:
 * each dataset one collective creation and one write a rank, its disk held by rank 0
 * first (snap_reserve), the ranks agreeing after each call that can fail on one.
 * get(ps, lat, c, i0, i1, buf) gives field c's nodes [i0, i1): a pointer to them, in buf
 * (i1 - i0 doubles) when they must be formed. */
typedef const void *(*field_get)(const prestress_t *ps, const lattice_t *lat, int c, size_t i0, size_t i1,
                                 double *buf);
typedef struct field_spec {
    const char *path;
    snap_type type;
    int c;
} field_spec;

static err_code write_fields(snap_file *f, const prestress_t *ps, const lattice_t *lat, const field_spec *spec,
                             int nspec, field_get get, double *buf, err_t *e)
{
    size_t i0 = lat->row_start[ps->k0], i1 = lat->row_start[ps->k1];
    err_code rc = ERR_OK;
    for (int q = 0; q < nspec && !rc; q++) {
        snap_field *d = NULL;
        size_t size = spec[q].type == SNAP_F64 ? 8 : spec[q].type == SNAP_F32 ? 4 : 1;
        SNAP_KEEP(rc, snap_field_create(f, spec[q].path, spec[q].type, lat->n, &d, E));
        if (!rc)
            SNAP_KEEP(rc, snap_reserve(f, (long long)(lat->n * size), spec[q].path, E));
        if (!(rc = snap_agree(f, rc, e))) {
            const void *src = get(ps, lat, spec[q].c, i0, i1, buf);
            rc = snap_agree(f, snap_field_write(d, i0, i1 - i0, src, e), e);
        }
        snap_field_close(d);
    }
    return rc;
}

/* A part of the cache entry: ux, uy as solved (computational frame). */
static const void *cache_get(const prestress_t *ps, const lattice_t *lat, int c, size_t i0, size_t i1,
                             double *buf)
{
    return c == 0 ? ps->ux + i0 : ps->uy + i0;
}

/* Writes the cache entry: rank 0 creates it under a temporary name, every rank writes its
 * rows (split) and rank 0 renames it, atomically: concurrent runs never see half a cache
 * entry.  A failure leaves no entry and is no error. */
static void cache_store(const prestress_t *ps, const lattice_t *lat, const char *dir, const char *path)
{
    err_t e = {0};
    bool split = ps->ranks > 1, root = par_root();
    if (!split && !root)
        return;
    char tmp[1100];
    long pid = (long)getpid();
    if (split)
        pid = par_bcast_int((int)pid);
    snprintf(tmp, sizeof tmp, "%s.%ld.tmp", path, pid);
    snap_file *f = NULL, *pf = NULL;
    err_code rc = ERR_OK;
    if (root) {
        mkdir(dir, 0777);
        rc = snap_create(&f, tmp, &e);
    }
    if (split && par_any(rc != ERR_OK)) {
        if (f)
            snap_close(f, &e), unlink(tmp);
        return;
    }
    if (rc)
        return;
    static const field_spec spec[2] = {{"ux", SNAP_F64, 0}, {"uy", SNAP_F64, 1}};
    if (!(rc = split ? snap_par_begin(f, tmp, 0, &pf, &e) : (pf = f, ERR_OK))) {
        rc = write_fields(pf, ps, lat, spec, 2, cache_get, NULL, &e);
        if (split) {
            err_t e2 = {0};
            err_code r2 = snap_par_end(f, pf, &e2);
            rc = rc ? rc : r2;
        }
    }
    if (!root)
        return;
    bool ok = !rc && !snap_attr_f64(f, "iterations", ps->stats.iterations, &e) &&
              !snap_attr_f64(f, "relative_residual", ps->stats.relative_residual, &e) &&
              !snap_attr_f64(f, "seconds", ps->stats.seconds, &e) &&
              !snap_attr_str(f, "method", ps->stats.method ? ps->stats.method : "", &e);
    ok = !snap_close(f, &e) && ok;
    if (ok)
        rename(tmp, path);
    else
        unlink(tmp);
}

/* The static stage of a scene with a boundary section (applied now, not ramped): the
 * eigenstrain load, if any, with the grips and tractions (boundary.h).  Not cached: such
 * solutions are verification set-ups, seldom shared. */
static err_code static_with_boundary(const scene_t *s, const lattice_t *lat, const material_props *mp,
                                     double kn, double kt, const volatile sig_atomic_t *stop,
                                     bool split, prestress_t *ps, err_t *e)
{
    size_t n = lat->n;
    boundary_t bnd;
    err_code rc = boundary_create(&bnd, lat, s, e);
    if (rc)
        return rc;
    double *bx = calloc(n, sizeof(double)), *by = calloc(n, sizeof(double));
    if (!bx || !by) {
        free(bx), free(by);
        boundary_free(&bnd);
        return err_set(e, ERR_NOMEM, "cannot allocate the static load");
    }
    if (s->prestress.on) {
        eigen_profile prof = eigen_profile_of(s);
        eigen_nodal(lat, mp, &prof, ps->T, ps->e);
        eigen_bond_loads(lat, s->material.rho, ps->T, bx, by);
    }
    solve_opts o = {.kind = s->statics.solver, .tol = s->statics.tol, .max_iter = s->statics.max_iter,
                    .stop = stop, .split = split};
    if (bnd.grips) { /* every rank solves the whole plate alone */
        rc = boundary_solve(&bnd, lat, kn, kt, bx, by, 1.0, ps->ux, ps->uy, &o, &ps->stats, e);
    } else {
        /* Tractions alone balance (scene_validate): the multigrid solver with them added. */
        double *fx = malloc(n * sizeof(double)), *fy = malloc(n * sizeof(double));
        if (!fx || !fy)
            rc = err_set(e, ERR_NOMEM, "cannot allocate the static load");
        for (size_t i = 0; !rc && i < n; i++)
            fx[i] = bx[i] + bnd.tfx[i], fy[i] = by[i] + bnd.tfy[i];
        if (!rc)
            rc = solve_static(lat, kn, kt, fx, fy, ps->ux, ps->uy, &o, &ps->stats, e);
        free(fx), free(fy);
    }
    if (!rc)
        boundary_reactions(&bnd, lat, kn, kt, s->material.rho, bx, by, ps->ux, ps->uy, ps->reaction);
    ps->loaded = true;
    free(bx), free(by);
    boundary_free(&bnd);
    return rc;
}

err_code prestress_solve(const scene_t *s, const lattice_t *lat, const material_props *mp,
                         const char *cache_dir, const volatile sig_atomic_t *stop, prestress_t *ps,
                         err_t *e)
{
    return prestress_solve_ranks(s, lat, mp, cache_dir, stop, false, ps, e);
}

/* The plate's sum of the row partials rs[k0 .. k1) of each rank (split: every rank's rows
 * gathered into rs, which holds every row). */
static void rows_share(const prestress_t *ps, double *rs)
{
    if (ps->ranks < 2)
        return;
    size_t lo[ps->ranks + 1];
    for (int r = 0; r <= ps->ranks; r++)
        lo[r] = (size_t)ps->row0[r];
    par_allgather_inplace(rs, lo);
}

/* The stresses of the own rows, and the numbers of the whole plate: the extremes, the
 * largest bond strains, the energies, each from the ranks' parts as one rank forms it. */
static err_code static_fields(const scene_t *s, const lattice_t *lat, const material_props *mp, double kn,
                              double kt, prestress_t *ps, err_t *e)
{
    field_out fo = {.sxx = ps->sxx, .syy = ps->syy, .sxy = ps->sxy,
                    .smax = ps->smax, .smin = ps->smin, .angle = ps->angle};
    field_compute_rows(lat, mp, ps->ux, ps->uy, ps->e, &fo, ps->k0, ps->k1);
    ps->ext = field_stress_extremes_rows(lat, ps->smax, ps->smin, ps->k0, ps->k1);
    ps->bond_strain_max = field_bond_strain_max_rows(lat, ps->ux, ps->uy, NULL, ps->k0, ps->k1,
                                                     &ps->bond_strain_max_bond);
    ps->bond_strain_max_elastic = field_bond_strain_max_rows(lat, ps->ux, ps->uy, ps->e, ps->k0, ps->k1, NULL);
    double *rs = calloc(2 * (size_t)lat->nrows + 1, sizeof *rs);
    bool bad = !rs;
    if (ps->ranks > 1)
        bad = par_any(bad);
    if (bad) {
        free(rs);
        return err_set(e, ps->ranks > 1 && rs ? ERR_RANKS : ERR_NOMEM, "cannot allocate the static energies' row sums");
    }
    field_stored_energy_rows(lat, mp, ps->ux, ps->uy, ps->e, ps->k0, ps->k1, rs);
    field_spring_energy_rows(lat, kn, kt, ps->ux, ps->uy, ps->k0, ps->k1, rs + lat->nrows);
    if (ps->ranks > 1) {
        rows_share(ps, rs);
        rows_share(ps, rs + lat->nrows);
        /* the first extreme and the first largest bond strain of the plate, from their ranks */
        field_extremes mx = ps->ext, mn = ps->ext;
        par_bcast_bytes(&mx, sizeof mx, par_first_best(ps->ext.smax, true));
        par_bcast_bytes(&mn, sizeof mn, par_first_best(ps->ext.smin, false));
        ps->ext.smax = mx.smax, ps->ext.smax_x = mx.smax_x, ps->ext.smax_y = mx.smax_y, ps->ext.smax_node = mx.smax_node;
        ps->ext.smin = mn.smin, ps->ext.smin_x = mn.smin_x, ps->ext.smin_y = mn.smin_y, ps->ext.smin_node = mn.smin_node;
        struct { double v; size_t b; } t = {ps->bond_strain_max, ps->bond_strain_max_bond};
        par_bcast_bytes(&t, sizeof t, par_first_best(t.v, true));
        ps->bond_strain_max = t.v, ps->bond_strain_max_bond = t.b;
        double el = ps->bond_strain_max_elastic;
        par_bcast_bytes(&el, sizeof el, par_first_best(el, true));
        ps->bond_strain_max_elastic = el;
    }
    ps->U = field_stored_energy_sum(lat, rs);
    ps->U_spring = field_spring_energy_sum(lat, s->material.rho, rs + lat->nrows);
    free(rs);
    return ERR_OK;
}

err_code prestress_solve_ranks(const scene_t *s, const lattice_t *lat, const material_props *mp,
                               const char *cache_dir, const volatile sig_atomic_t *stop, bool split,
                               prestress_t *ps, err_t *e)
{
    split = split && par_size() > 1;
    memset(ps, 0, sizeof *ps);
    size_t n = lat->n;
    /* The fields per rank where the solve splits its fine level; a boundary section's
     * grips and reactions take the whole plate (docs/scaling.md, Memory per rank). */
    bool part = split && !s->boundary.on && solve_split_ranks(lat, s->statics.solver, par_size());
    err_code rc = fields_alloc(ps, lat, part, e);
    if (split && par_any(rc != ERR_OK) && !rc)
        rc = err_set(e, ERR_RANKS, "another rank could not allocate its static fields");
    if (rc) {
        prestress_free(ps);
        return rc;
    }
    double kn, kt;
    material_bond_stiffness(mp, lat->a, &kn, &kt);
    if (s->boundary.on && s->boundary.ramp == 0) {
        rc = static_with_boundary(s, lat, mp, kn, kt, stop, split, ps, e);
        if (rc) {
            prestress_free(ps);
            return rc;
        }
    } else if (s->prestress.on) {
        eigen_profile prof = eigen_profile_of(s);
        eigen_nodal_range(lat, mp, &prof, ps->T, ps->e, ps->lo, ps->hi);
        if (cache_dir) {
            char key[17];
            prestress_cache_key(s, key);
            snprintf(ps->cache_path, sizeof ps->cache_path, "%s/static-%s.h5", cache_dir, key);
            /* Split fields: rank 0 looks, every rank reads its part.  Whole fields on ranks:
             * rank 0 looks and reads, then the others read what it found (or solve alone if
             * they cannot, to the same bits). */
            bool hit;
            if (part || !split) {
                hit = cache_load(ps, ps->cache_path, n) == ERR_OK;
            } else {
                hit = par_root() && cache_load(ps, ps->cache_path, n) == ERR_OK;
                if (par_bcast_int(hit)) {
                    hit = par_root() || cache_load(ps, ps->cache_path, n) == ERR_OK;
                    split = false;
                }
            }
            if (hit) {
                ps->from_cache = true;
                ps->stats.method = solve_method_name(s->statics.solver);
            }
        }
        if (!ps->from_cache) {
            double *bx = window_alloc(n, sizeof(double), ps->lo, ps->hi);
            double *by = window_alloc(n, sizeof(double), ps->lo, ps->hi);
            size_t(*hold)[2] = part ? malloc((size_t)ps->ranks * sizeof *hold) : NULL;
            rc = !bx || !by || (part && !hold) ? err_set(e, ERR_NOMEM, "cannot allocate the static load")
                                                           : ERR_OK;
            if (split && par_any(rc != ERR_OK) && !rc)
                rc = err_set(e, ERR_RANKS, "another rank could not allocate its static load");
            if (!rc) {
                if (part)
                    rank_holds(ps, lat, hold);
                /* Equilibrium sum_j [K_ij u_ij - (T_i + T_j)/(3 a rho) r_ij] = 0 is A u = fc,
                 * formed on the own rows and two either side (the solve reads one). */
                int r0 = ps->k0 >= 2 ? ps->k0 - 2 : 0, r1 = ps->k1 + 2 <= lat->nrows ? ps->k1 + 2 : lat->nrows;
                eigen_bond_loads_rows(lat, s->material.rho, ps->T, bx, by, r0, r1);
                solve_opts o = {.kind = s->statics.solver, .tol = s->statics.tol, .max_iter = s->statics.max_iter,
                                .stop = stop, .split = split, .hold = (const size_t(*)[2])hold};
                rc = solve_static(lat, kn, kt, bx, by, ps->ux, ps->uy, &o, &ps->stats, e);
            }
            window_free(bx), window_free(by);
            free(hold);
            if (rc) {
                prestress_free(ps);
                return rc;
            }
            if (cache_dir)
                cache_store(ps, lat, cache_dir, ps->cache_path);
        }
    } else {
        ps->stats.method = "none";
    }
    if (!s->prestress.on && !ps->loaded)
        return ERR_OK; /* no eigenstrain, no edge load: the plate is unstressed, every field stays zero */
    rc = static_fields(s, lat, mp, kn, kt, ps, e);
    if (rc)
        prestress_free(ps);
    return rc;
}

/* static.h5's per-node fields: the vectors and tensors in the plate frame, formed in buf. */
enum { W_UX, W_UY, W_SXX, W_SYY, W_SXY, W_SMAX, W_SMIN, W_ANG, W_E, W_T };
static const void *static_get(const prestress_t *ps, const lattice_t *lat, int c, size_t i0, size_t i1,
                              double *buf)
{
    switch (c) {
    case W_SMAX: return ps->smax + i0;
    case W_SMIN: return ps->smin + i0;
    case W_ANG: return ps->angle + i0;
    case W_E: return ps->e + i0;
    case W_T: return ps->T + i0;
    }
#pragma omp parallel for schedule(static)
    for (size_t i = i0; i < i1; i++) {
        double v[3];
        if (c <= W_UY)
            lattice_vec_to_plate(lat, ps->ux[i], ps->uy[i], &v[0], &v[1]);
        else
            lattice_tensor_to_plate(lat, ps->sxx[i], ps->syy[i], ps->sxy[i], &v[0], &v[1], &v[2]);
        buf[i - i0] = v[c <= W_UY ? c : c - W_SXX];
    }
    return buf;
}

err_code prestress_write(const prestress_t *ps, const scene_t *s, const lattice_t *lat,
                         const derived_t *d, const char *scene_yaml, const char *path, err_t *e)
{
    const bool split = ps->ranks > 1, root = par_root();
    if (!split && !root)
        return ERR_OK; /* whole fields: rank 0 writes them */
    snap_file *f = NULL, *pf = NULL;
    err_code rc = ERR_OK;
    if (root && !(rc = snap_create(&f, path, e)) && !(rc = snap_write_lattice(f, lat, e)))
        rc = snap_write_scene(f, s, d, scene_yaml, e);
    if (split && par_any(rc != ERR_OK) && !rc)
        rc = err_set(e, ERR_RANKS, "rank 0 could not write %s", path);
    /* One component of a vector or tensor at a time through one buffer of the own rows (8 B
     * a node at this peak of the run, not 40). */
    size_t own = lat->row_start[ps->k1] - lat->row_start[ps->k0];
    double *buf = rc ? NULL : malloc((own ? own : 1) * sizeof(double));
    if (!rc && !buf)
        rc = err_set(e, ERR_NOMEM, "cannot write %s", path);
    if (split && par_any(rc != ERR_OK) && !rc)
        rc = err_set(e, ERR_RANKS, "another rank could not write %s", path);
    static const field_spec spec[] = {
        {"static/ux", SNAP_F64, W_UX},           {"static/uy", SNAP_F64, W_UY},
        {"static/sxx", SNAP_F64, W_SXX},         {"static/syy", SNAP_F64, W_SYY},
        {"static/sxy", SNAP_F64, W_SXY},         {"static/sigma_max", SNAP_F32, W_SMAX},
        {"static/sigma_min", SNAP_F32, W_SMIN},  {"static/sigma_angle", SNAP_F32, W_ANG},
        {"static/eigenstrain", SNAP_F64, W_E},   {"static/T_star", SNAP_F64, W_T}};
    if (!rc && !(rc = split ? snap_par_begin(f, path, 0, &pf, e) : (pf = f, ERR_OK))) {
        rc = write_fields(pf, ps, lat, spec, (int)(sizeof spec / sizeof *spec), static_get, buf, e);
        if (split) {
            err_t e2 = {0};
            err_code r2 = snap_par_end(f, pf, rc ? &e2 : e);
            rc = rc ? rc : r2;
        }
    }
    free(buf);
    if (!root)
        return rc;
    if (!rc)
        rc = snap_write(f, "static/bond_state", SNAP_U8, lat->bond, 3 * lat->n, false, e);
    if (!rc)
        rc = snap_group_attr_i64(f, "static", "iterations", (int64_t)ps->stats.iterations, e);
    if (!rc)
        rc = snap_group_attr_f64(f, "static", "relative_residual", ps->stats.relative_residual, e);
    err_t e2 = {0};
    err_code rc2 = f ? snap_close(f, rc ? &e2 : e) : ERR_OK;
    return rc ? rc : rc2;
}
