/* griffith.c: the critical stress of a centre-flawed plate in grip tension (griffith.h). */
#include "griffith.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "boundary.h"
#include "clock.h"
#include "field.h"
#include "flaw.h"
#include "lattice.h"
#include "scene.h"
#include "toughness.h"

double griffith_F(double c_over_W) { return sqrt(1.0 / cos(M_PI * c_over_W)); }

double griffith_slope(const double *c, const double *sigma, int n)
{
    double mx = 0, my = 0, sxy = 0, sxx = 0;
    for (int i = 0; i < n; i++)
        mx += log(c[i]) / n, my += log(sigma[i]) / n;
    for (int i = 0; i < n; i++) {
        double dx = log(c[i]) - mx;
        sxy += dx * (log(sigma[i]) - my), sxx += dx * dx;
    }
    return sxx > 0 ? sxy / sxx : NAN;
}

void griffith_fit_sqrt(const double *c_over_a, const double *K, int n, double *K_inf, double *B, double *resid)
{
    double mx = 0, my = 0, sxy = 0, sxx = 0;
    for (int i = 0; i < n; i++)
        mx += sqrt(1.0 / c_over_a[i]) / n, my += K[i] / n;
    for (int i = 0; i < n; i++) {
        double dx = sqrt(1.0 / c_over_a[i]) - mx;
        sxy += dx * (K[i] - my), sxx += dx * dx;
    }
    *B = sxx > 0 ? sxy / sxx : NAN;
    *K_inf = my - *B * mx;
    double r = 0;
    for (int i = 0; i < n; i++)
        r = fmax(r, fabs(K[i] - (*K_inf + *B * sqrt(1.0 / c_over_a[i]))));
    *resid = r;
}

/* Largest strain of the listed bonds with the displacement scaled by f (the patch arrays
 * hold f u1 at the nodes those bonds' strains read). */
static double tip_strain(const lattice_t *lat, const double *u1x, const double *u1y, double f,
                         double *px, double *py, const size_t *patch, size_t np,
                         const size_t *bonds, size_t nb)
{
    for (size_t q = 0; q < np; q++)
        px[patch[q]] = f * u1x[patch[q]], py[patch[q]] = f * u1y[patch[q]];
    double m = 0;
    for (size_t q = 0; q < nb; q++) {
        double v = field_bond_strain(lat, px, py, NULL, bonds[q]);
        m = v > m ? v : m;
    }
    return m;
}

void griffith_placement(int k, int n, double *s, double *t)
{
    const double alpha = 0.5 * (sqrt(5.0) - 1.0);
    double x = k + 0.5;
    *s = (n % 2 ? k + 0.25 : x) / n;
    *t = alpha * x - floor(alpha * x);
}

err_code griffith_run_placements(const griffith_case *g, int n, griffith_mean *m, griffith_result *r, err_t *e)
{
    memset(m, 0, sizeof *m);
    m->K_min = m->Kt_min = m->tip_share_min = INFINITY, m->K_max = m->Kt_max = -INFINITY, m->n = n;
    griffith_result *x = calloc((size_t)n, sizeof *x);
    err_t *ek = calloc((size_t)n, sizeof *ek);
    err_code *rk = calloc((size_t)n, sizeof *rk);
    if (!x || !ek || !rk) {
        free(x), free(ek), free(rk);
        return err_set(e, ERR_NOMEM, "cannot allocate %d Griffith placements", n);
    }
    /* The placements are independent solves: they run in parallel, each on one thread, and
     * are summed in order, so the means do not depend on the thread count. */
    lattice_init_tables();
#pragma omp parallel for schedule(dynamic, 1)
    for (int k = 0; k < n; k++) {
        griffith_case gk = *g;
        griffith_placement(k, n, &gk.cell_s, &gk.cell_t);
        rk[k] = griffith_run(&gk, &x[k], &ek[k]);
    }
    err_code rc = ERR_OK;
    for (int k = 0; k < n && !rc; k++)
        if ((rc = rk[k]))
            *e = ek[k];
    for (int k = 0; k < n && !rc; k++) {
        if (r)
            r[k] = x[k];
        m->K_ratio += x[k].K_ratio / n, m->sigma_c += x[k].sigma_c / n, m->seconds += x[k].seconds;
        m->K_min = fmin(m->K_min, x[k].K_ratio), m->K_max = fmax(m->K_max, x[k].K_ratio);
        for (int q = 0; q < 2; q++) {
            m->Kt_ratio += x[k].K_tip[q] / (2 * n);
            m->sigma_t += x[k].sigma_c * x[k].K_tip[q] / x[k].K_ratio / (2 * n);
            m->Kt_min = fmin(m->Kt_min, x[k].K_tip[q]), m->Kt_max = fmax(m->Kt_max, x[k].K_tip[q]);
        }
        m->tip_share_min = fmin(m->tip_share_min, x[k].tip_share);
        m->c = x[k].c, m->nodes = x[k].nodes;
    }
    free(x), free(ek), free(rk);
    return rc;
}

err_code griffith_run(const griffith_case *g, griffith_result *r, err_t *e)
{
    double t0 = clock_seconds();
    memset(r, 0, sizeof *r);
    scene_t s;
    scene_defaults(&s);
    if (g->material.E > 0)
        s.material = g->material;
    s.plate.shape = PLATE_SQUARE;
    s.plate.size = g->W;
    s.lattice.a = g->a;
    s.lattice.angle_deg = g->angle_deg;
    double c = g->c_over_a * g->a, d0 = 1e-6 * g->W;
    r->c = c;
    s.n_flaws = 1;
    /* The flaw centre's offset in the lattice frame, turned into the plate frame. */
    double an0 = g->angle_deg * M_PI / 180.0;
    double ox = (g->cell_s + 0.5 * g->cell_t) * g->a, oy = g->cell_t * 0.5 * sqrt(3.0) * g->a;
    double fx = g->angle_deg == 0.0 ? ox : cos(an0) * ox - sin(an0) * oy;
    double fy = g->angle_deg == 0.0 ? oy : sin(an0) * ox + cos(an0) * oy;
    s.flaws[0] = (scene_flaw){.x = fx, .y = fy, .length = 2 * c, .angle_deg = 0};
    s.boundary.on = true;
    s.boundary.edge[BOUNDARY_TOP] = (scene_edge){.kind = EDGE_GRIP, .has_uy = true, .uy = d0};
    s.boundary.edge[BOUNDARY_BOTTOM] = (scene_edge){.kind = EDGE_GRIP, .has_uy = true, .uy = -d0};
    material_props mp;
    err_code rc = material_derive(&s.material, &mp, e);
    if (rc)
        return rc;
    toughness_t t = toughness_resolve(TOUGH_K_IC, g->K_Ic, &mp, g->a);
    r->eps_b = t.eps_b;
    lattice_t lat;
    if ((rc = lattice_create(&lat, &s, e)))
        return rc;
    r->nodes = lat.n;
    r->flaw_bonds = flaw_cut(&lat, &s);
    size_t n = lat.n;
    boundary_t bnd;
    double *ux = calloc(n, sizeof(double)), *uy = calloc(n, sizeof(double));
    double *px = calloc(n, sizeof(double)), *py = calloc(n, sizeof(double));
    size_t *bonds = NULL, *patch = NULL;
    if (!ux || !uy || !px || !py) {
        rc = err_set(e, ERR_NOMEM, "cannot allocate the Griffith plate");
        goto done;
    }
    if ((rc = boundary_create(&bnd, &lat, &s, e)))
        goto done;
    double kn, kt;
    material_bond_stiffness(&mp, g->a, &kn, &kt);
    solve_opts o = {.tol = g->tol > 0 ? g->tol : 1e-9, .max_iter = 200000};
    solve_stats st;
    rc = boundary_solve(&bnd, &lat, kn, kt, NULL, NULL, 1.0, ux, uy, &o, &st, e);
    r->iterations = st.iterations;
    double F[BOUNDARY_SIDES][2];
    if (!rc)
        boundary_reactions(&bnd, &lat, kn, kt, s.material.rho, NULL, NULL, ux, uy, F);
    boundary_free(&bnd);
    if (rc)
        goto done;
    double sigma1 = F[BOUNDARY_TOP][1] / g->W;

    /* Each tip's bonds, and the nodes their strains read (the bonds' ends and the ends'
     * neighbours). */
    double tips[2][2];
    for (int k = 0; k < 2; k++) {
        double tx = fx + (k ? c : -c), ty = fy, an = lat.angle;
        tips[k][0] = cos(an) * tx + sin(an) * ty; /* plate to computational frame */
        tips[k][1] = -sin(an) * tx + cos(an) * ty;
    }
    size_t nb[2] = {0, 0}, np = 0, capb = 256, capp = 4096;
    bonds = malloc(2 * capb * sizeof *bonds), patch = malloc(capp * sizeof *patch);
    if (!bonds || !patch) {
        rc = err_set(e, ERR_NOMEM, "cannot allocate the tip bonds");
        goto done;
    }
    double R = 3 * g->a, Rp = R + 2.5 * g->a;
    for (size_t i = 0; i < n; i++) {
        for (int k = 0; k < 2; k++) {
            double dx = lat.x[i] - tips[k][0], dy = lat.y[i] - tips[k][1];
            double d = hypot(dx, dy);
            if (d <= Rp && np < capp)
                patch[np++] = i;
            if (d > R)
                continue;
            for (int q = 0; q < 3; q++) {
                size_t b = 3 * i + (size_t)q, a1, j;
                if (lat.bond[b] != BOND_INTACT)
                    continue;
                lattice_bond_nodes(&lat, b, &a1, &j);
                if (hypot(lat.x[j] - tips[k][0], lat.y[j] - tips[k][1]) <= R && nb[k] < capb)
                    bonds[k * capb + nb[k]++] = b;
            }
        }
    }
    if (nb[0] == capb || nb[1] == capb || np == capp || !nb[0] || !nb[1]) {
        rc = err_set(e, ERR_INTERNAL, "the Griffith tips hold %zu and %zu bonds and %zu patch nodes; expected 1 to %zu and below %zu",
                     nb[0], nb[1], np, capb - 1, capp);
        goto done;
    }
    /* Bisection on d for each tip: bracket [0, d_hi] with the tip strain at d_hi above eps_b. */
    double dt[2];
    r->F = griffith_F(c / g->W);
    for (int k = 0; k < 2; k++) {
        const size_t *bk = bonds + k * capb;
        double lo = 0, hi = d0;
        while (tip_strain(&lat, ux, uy, hi / d0, px, py, patch, np, bk, nb[k]) < t.eps_b && hi < 1e6 * d0)
            hi *= 2;
        int it = 0;
        for (; it < 100 && hi - lo > 1e-13 * hi; it++) {
            double mid = 0.5 * (lo + hi);
            if (tip_strain(&lat, ux, uy, mid / d0, px, py, patch, np, bk, nb[k]) < t.eps_b)
                lo = mid;
            else
                hi = mid;
        }
        r->bisections += it;
        dt[k] = 0.5 * (lo + hi);
        r->K_tip[k] = sigma1 * dt[k] / d0 * sqrt(M_PI * c) * r->F / g->K_Ic;
    }
    r->d_c = fmin(dt[0], dt[1]);
    r->sigma_c = sigma1 * r->d_c / d0;
    r->K = r->sigma_c * sqrt(M_PI * c) * r->F;
    r->K_ratio = r->K / g->K_Ic;
    double gmax = field_bond_strain_max(&lat, ux, uy, NULL, NULL);
    double tmax = fmax(tip_strain(&lat, ux, uy, 1.0, px, py, patch, np, bonds, nb[0]),
                       tip_strain(&lat, ux, uy, 1.0, px, py, patch, np, bonds + capb, nb[1]));
    r->tip_share = gmax > 0 ? tmax / gmax : 0;
done:
    free(ux), free(uy), free(px), free(py), free(bonds), free(patch);
    lattice_destroy(&lat);
    r->seconds = clock_seconds() - t0;
    return rc;
}
