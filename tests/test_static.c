/* test_static.c: the static stage (docs/model.md §3-5): the uniform-eigenstrain solution of
 * the lattice, self-equilibrium of the residual stress, the study's node count, thread-count
 * determinism, the breaking-strain refusal and the static-solution cache. */
#include <errno.h>
#include <omp.h>
#include <stdlib.h>
#include <sys/stat.h>
#include <unistd.h>

#include "eigen.h"
#include "field.h"
#include "run.h"
#include "test_static_common.h"

static const char *UNIFORM_SQUARE =
    "plate: {shape: square, size: 0.02}\n"
    "lattice: {a: 1.0e-4}\n"
    "prestress: {profile: uniform, eps0: 0.002}\n";
static const char *UNIFORM_DISK =
    "plate: {shape: disk, size: 0.02}\n"
    "lattice: {a: 1.0e-4}\n"
    "prestress: {profile: uniform, eps0: 0.002}\n";
/* The study's profile (m = 5, R = 0.84 L) on a 20 mm square: a non-uniform residual stress. */
static const char *STUDY_SQUARE =
    "plate: {shape: square, size: 0.02}\n"
    "lattice: {a: 1.0e-4}\n"
    "prestress: {profile: study, eps0: 0.002, m: 5, R_over_L: 0.84}\n";

/* |b|_2 of the bond pre-stress load (per unit mass), b = eigen_bond_loads. */
static double load_norm(const plate_case *pc)
{
    size_t n = pc->lat.n;
    double *bx = calloc(n, sizeof *bx), *by = calloc(n, sizeof *by);
    eigen_bond_loads(&pc->lat, pc->s.material.rho, pc->ps.T, bx, by);
    double b2 = 0;
    for (size_t i = 0; i < n; i++)
        b2 += bx[i] * bx[i] + by[i] * by[i];
    free(bx), free(by);
    return sqrt(b2);
}

/* An estimate of the lowest non-rigid eigenvalue of A (1/s^2) on a free plate of size L:
 * the lower of the lowest continuum shear mode, about c_s^2 (pi / 2L)^2, and the Rayleigh
 * quotient of a rigid rotation, which only the k_t springs resist:
 * 3 N k_t a^2 w^2 / (N w^2 <r^2>) = 18 k_t a^2 / L^2 with <r^2> ~ L^2/6.  Divided by 4 as
 * a safety margin, since neither is a rigorous lower bound. */
static double lambda_min_est(const plate_case *pc)
{
    double L = pc->s.plate.size, a = pc->lat.a;
    double shear = pc->mp.cs * pc->mp.cs * (M_PI / (2 * L)) * (M_PI / (2 * L));
    double rot = 18.0 * pc->kt * a * a / (L * L);
    return 0.25 * fmin(shear, rot);
}

/* (1) Uniform eigenstrain: the exact discrete solution is u = s x, a uniform isotropic
 * residual stress at every node (docs/model.md §3b). */
static void uniform(const char *yaml, const char *what)
{
    plate_case pc;
    if (!pc_solve(&pc, yaml, NULL, 0, NULL))
        return;
    const lattice_t *lat = &pc.lat;
    size_t n = lat->n;
    double lam = pc.mp.lambda, mu = pc.mp.mu, kap = pc.mp.kappa, e0 = pc.s.prestress.eps0;
    double lm = lam + mu;
    double s = 4.0 * lm * e0 / (3.0 * lam + 5.0 * mu);
    double sig = -2.0 * lm * kap * e0 / (2.0 * lm + kap);
    char name[256];
    snprintf(name, sizeof name, "%s: expansion 4(l+m)e/(3l+5m) = 2(l+m)e/(2(l+m)+kappa)", what);
    t_rel(s, 2.0 * lm * e0 / (2.0 * lm + kap), 1e-14, name);
    snprintf(name, sizeof name, "%s: closed-form residual stress is -9.26 MPa (docs/model.md §3b)", what);
    t_close(sig * 1e-6, -9.26, 0.005, name);

    /* The exact discrete solution, independently of the solver: u* = s x satisfies
     * A u* = b to round-off, and its least-squares strain is s I at every node that spans
     * the plane, so sigma_e = 2 (l + m)(s - e) I = sigma* there. */
    double *ux = malloc(n * sizeof *ux), *uy = malloc(n * sizeof *uy);
    double *yx = malloc(n * sizeof *yx), *yy = malloc(n * sizeof *yy);
    double *bx = calloc(n, sizeof *bx), *by = calloc(n, sizeof *by);
    for (size_t i = 0; i < n; i++)
        ux[i] = s * lat->x[i], uy[i] = s * lat->y[i];
    lattice_apply_stiffness(lat, pc.kn, pc.kt, ux, uy, yx, yy);
    eigen_bond_loads(lat, pc.s.material.rho, pc.ps.T, bx, by);
    double r2 = 0, b2 = 0;
    for (size_t i = 0; i < n; i++) {
        r2 += (yx[i] - bx[i]) * (yx[i] - bx[i]) + (yy[i] - by[i]) * (yy[i] - by[i]);
        b2 += bx[i] * bx[i] + by[i] * by[i];
    }
    snprintf(name, sizeof name, "%s: u = s x solves the discrete equilibrium exactly", what);
    t_check(sqrt(r2 / b2) < 1e-12, name, "|A u* - b| / |b| = %.3e < 1e-12 (round-off)", sqrt(r2 / b2));
    double *sxx = malloc(n * sizeof *sxx), *syy = malloc(n * sizeof *syy), *sxy = malloc(n * sizeof *sxy);
    field_out fo = {.sxx = sxx, .syy = syy, .sxy = sxy};
    field_compute(lat, &pc.mp, ux, uy, pc.ps.e, &fo);
    double ex = 0;
    for (size_t i = 0; i < n; i++)
        ex = fmax(ex, fmax(fmax(fabs(sxx[i] - sig), fabs(syy[i] - sig)), fabs(sxy[i])));
    snprintf(name, sizeof name, "%s: the stress of u = s x is sigma* at every node", what);
    t_check(ex <= 1e-9 * fabs(sig), name, "max error %.3e Pa <= 1e-9 |sigma*| (round-off of 2(l+m)e ~ 2e8 Pa)", ex);

    /* The solver's answer.  Displacement: |du|_inf <= |du|_2 = |A^-1 r|_2 <= tol |b| / lambda_min.
     * Stress: the energy-norm error obeys |du|_A / |u|_A <= sqrt(kappa) tol (kappa =
     * omega_max^2 / lambda_min, the condition number), and one node holds at least 1/N of
     * the energy, so the largest nodal relative stress error is at most about
     * sqrt(N kappa) tol. */
    double tol = pc.s.statics.tol, lmin = lambda_min_est(&pc);
    double wmax = material_omega_max(pc.kn, pc.kt);
    double kappa = wmax * wmax / lmin;
    double ubound = tol * load_norm(&pc) / lmin;
    double xm = 0, ym = 0;
    for (size_t i = 0; i < n; i++)
        xm += lat->x[i], ym += lat->y[i];
    xm /= (double)n, ym /= (double)n; /* the solver returns the zero-mean solution */
    double du = 0, rmax = 0;
    for (size_t i = 0; i < n; i++) {
        du = fmax(du, hypot(pc.ps.ux[i] - s * (lat->x[i] - xm), pc.ps.uy[i] - s * (lat->y[i] - ym)));
        rmax = fmax(rmax, hypot(lat->x[i], lat->y[i]));
    }
    snprintf(name, sizeof name, "%s: solved u = s (x - mean x) at every node", what);
    t_check(du <= ubound, name, "max |u - s x| = %.3e m (%.2e of s r_max) <= tol |b| / lambda_min = %.3e m",
            du, du / (s * rmax), ubound);
    double sbound = sqrt((double)n * kappa) * tol;
    double em = 0, eedge = 0, ecorner = 0;
    size_t nedge = 0;
    for (size_t i = 0; i < n; i++) {
        double d = fmax(fmax(fabs(pc.ps.sxx[i] - sig), fabs(pc.ps.syy[i] - sig)), fabs(pc.ps.sxy[i]));
        em = fmax(em, d);
        int nb = __builtin_popcount(lat->mask[i]);
        if (nb < 6)
            eedge = fmax(eedge, d), nedge++;
        if (nb <= 3)
            ecorner = fmax(ecorner, d);
    }
    snprintf(name, sizeof name, "%s: residual stress = sigma* isotropic at every node", what);
    t_check(em <= sbound * fabs(sig) && pc.ps.ext.smax - sig <= sbound * fabs(sig) &&
                sig - pc.ps.ext.smin <= sbound * fabs(sig),
            name, "%zu nodes (%zu on the rim or edge): max |sigma - sigma*| / |sigma*| = %.3e overall, "
            "%.3e on rim/edge, %.3e at nodes with <= 3 bonds; bound sqrt(N kappa) tol = %.3e",
            n, nedge, em / fabs(sig), eedge / fabs(sig), ecorner / fabs(sig), sbound);
    free(ux), free(uy), free(yx), free(yy), free(bx), free(by), free(sxx), free(syy), free(sxy);
    pc_free(&pc);
}

/* (3) Self-equilibrium: the net force of the residual stress on any part of the plate cut
 * off by a line is zero.  The force that node j puts on node i across a cut is the bond's
 * total force rho A0 [K u_ij - (T_i + T_j)/(3 a rho) r_ij]; summed over the cut bonds it is
 * the sum of the equilibrium residuals of the nodes on one side (interior bonds cancel in
 * pairs), so |F| <= sqrt(N_side) |r|_2 <= sqrt(N_side) tol |b|_2. */
typedef struct cut {
    const char *name;
    double nx, ny, c; /* side: nx x + ny y < c */
} cut;

static void equilibrium(void)
{
    plate_case pc;
    if (!pc_solve(&pc, STUDY_SQUARE, NULL, 0, NULL))
        return;
    const lattice_t *lat = &pc.lat;
    double L = pc.s.plate.size, rho = pc.s.material.rho, kd = pc.kn - pc.kt;
    double bn = load_norm(&pc), tol = pc.s.statics.tol;
    const cut cuts[] = {
        {"x = 0", 1, 0, 0},
        {"y = 0", 0, 1, 0},
        {"x = 0.31 L", 1, 0, 0.31 * L},
        {"y = -0.27 L", 0, 1, -0.27 * L},
        {"x + y = 0.2 L", 1, 1, 0.2 * L},
    };
    for (size_t k = 0; k < sizeof cuts / sizeof cuts[0]; k++) {
        const cut *c = &cuts[k];
        double Fx = 0, Fy = 0, S = 0;
        size_t nside = 0, nbonds = 0;
        for (size_t i = 0; i < lat->n; i++) {
            if (!(c->nx * lat->x[i] + c->ny * lat->y[i] < c->c))
                continue;
            nside++;
            const long *off = lat->row_off[lat->row_of[i]];
            for (int d = 0; d < 6; d++) {
                if (!(lat->mask[i] >> d & 1))
                    continue;
                size_t j = (size_t)((long)i + off[d]);
                if (c->nx * lat->x[j] + c->ny * lat->y[j] < c->c)
                    continue;
                double rx = lattice_dir_x[d], ry = lattice_dir_y[d];
                double dx = pc.ps.ux[j] - pc.ps.ux[i], dy = pc.ps.uy[j] - pc.ps.uy[i];
                double dn = kd * (dx * rx + dy * ry);
                double p = (pc.ps.T[i] + pc.ps.T[j]) / (3.0 * lat->a * rho);
                double fx = dn * rx + pc.kt * dx - p * rx, fy = dn * ry + pc.kt * dy - p * ry;
                Fx += fx, Fy += fy, S += hypot(fx, fy);
                nbonds++;
            }
        }
        double bound = sqrt((double)nside) * tol * bn / S;
        char name[200];
        snprintf(name, sizeof name, "self-equilibrium: net force across the cut %s vanishes", c->name);
        t_check(nbonds > 0 && hypot(Fx, Fy) / S <= bound, name,
                "%zu bonds cut, |sum f| / sum |f| = %.3e <= sqrt(N_side) tol |b| / sum |f| = %.3e",
                nbonds, hypot(Fx, Fy) / S, bound);
    }
    pc_free(&pc);
}

/* (4) The study's plate: 601 x 694 nodes at a = 0.1 mm, the centre between two rows. */
static void study_count(void)
{
    const char *y = "plate: {shape: square, size: 0.06}\nlattice: {a: 1.0e-4}\n";
    scene_t s;
    err_t e = {0};
    if (scene_load_text(&s, y, strlen(y), "study-plate", NULL, 0, &e)) {
        t_check(false, "study plate scene", "%s", e.msg);
        return;
    }
    size_t nc = lattice_count_nodes(&s);
    t_check(nc == 417094, "lattice_count_nodes of the study's plate is 601 x 694 = 417094", "%zu", nc);
    lattice_t lat;
    if (lattice_create(&lat, &s, &e)) {
        t_check(false, "study plate lattice", "%s", e.msg);
        return;
    }
    bool rows601 = lat.nrows == 694;
    for (int k = 0; k < lat.nrows && rows601; k++)
        rows601 = lat.row_start[k + 1] - lat.row_start[k] == 601;
    t_check(lat.n == 417094 && rows601, "lattice_create gives 694 rows of 601 nodes",
            "n = %zu, rows = %d", lat.n, lat.nrows);
    double ymin = INFINITY, xlo = INFINITY, xhi = -INFINITY;
    for (size_t i = 0; i < lat.n; i++) {
        ymin = fmin(ymin, fabs(lat.y[i]));
        xlo = fmin(xlo, lat.x[i]), xhi = fmax(xhi, lat.x[i]);
    }
    t_check(fabs(ymin - 0.5 * lat.h) <= 1e-9 * lat.a && fabs(xlo + xhi) <= 1e-9 * lat.a,
            "the plate centre falls midway between two rows (and mid-width)",
            "nearest row at |y| = %.6f h, x range [%.4f a, %.4f a]", ymin / lat.h, xlo / lat.a, xhi / lat.a);
    lattice_destroy(&lat);
}

/* (5) One and two OpenMP threads give bit-identical static fields. */
static void threads(void)
{
    plate_case p1, p2;
    int nt0 = omp_get_max_threads();
    omp_set_num_threads(1);
    bool ok1 = pc_solve(&p1, STUDY_SQUARE, NULL, 0, NULL);
    omp_set_num_threads(2);
    bool ok2 = pc_solve(&p2, STUDY_SQUARE, NULL, 0, NULL);
    omp_set_num_threads(nt0);
    if (ok1 && ok2)
        t_check(pc_same_bits(&p1, &p2) && p1.ps.stats.iterations == p2.ps.stats.iterations &&
                    p1.ps.bond_strain_max == p2.ps.bond_strain_max,
                "static stage with 1 and 2 threads: bit-identical displacement, stress, bond strain",
                "%zu nodes, %d and %d iterations", p1.lat.n, p1.ps.stats.iterations, p2.ps.stats.iterations);
    if (ok1)
        pc_free(&p1);
    if (ok2)
        pc_free(&p2);
}

/* The largest principal stress alone (a frame's field: rows of six-bond nodes in a vector
 * loop, sqrt for hypot) against the full computation, on the study's residual stress with a
 * ripple added (interior nodes through the loop, the edge's through the general path): at
 * most one float ulp apart. */
static void frame_smax(void)
{
    plate_case pc;
    if (!pc_solve(&pc, STUDY_SQUARE, NULL, 0, NULL))
        return;
    const lattice_t *lat = &pc.lat;
    size_t n = lat->n, full = 0, off = 0;
    double *ux = malloc(n * sizeof *ux), *uy = malloc(n * sizeof *uy);
    float *a = malloc(n * sizeof *a), *b = malloc(n * sizeof *b), *bmin = malloc(n * sizeof *bmin);
    float *ang = malloc(n * sizeof *ang);
    for (size_t i = 0; i < n; i++) {
        ux[i] = pc.ps.ux[i] + 1e-7 * sin(3e3 * lat->x[i] + 2e3 * lat->y[i]);
        uy[i] = pc.ps.uy[i] + 1e-7 * cos(2e3 * lat->x[i] - 5e3 * lat->y[i]);
        full += lat->mask[i] == 63;
    }
    field_compute(lat, &pc.mp, ux, uy, pc.ps.e, &(field_out){.smax = a});
    field_compute(lat, &pc.mp, ux, uy, pc.ps.e, &(field_out){.smax = b, .smin = bmin, .angle = ang});
    double worst = 0, scale = 0;
    for (size_t i = 0; i < n; i++)
        scale = fmax(scale, fabs(b[i]));
    for (size_t i = 0; i < n; i++) {
        double d = fabs((double)a[i] - (double)b[i]);
        off += d != 0;
        worst = fmax(worst, d / (0x1p-23 * fabs(b[i]) + 1e-12 * scale));
    }
    t_check(worst <= 1.0 && full > n / 2 && full < n,
            "a frame's sigma_max equals the full computation's to one float ulp", "%zu nodes (%zu with six bonds), "
            "%zu differ, worst %.2f of the bound", n, full, off, worst);
    free(ux), free(uy), free(a), free(b), free(bmin), free(ang);
    pc_free(&pc);
}

static void rm_tree(const char *dir)
{
    char cmd[1200];
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    if (system(cmd) != 0)
        t_check(false, "temporary folder removed", "%s", dir);
}

/* (7) A breaking strain at or below the static network's largest bond strain is refused
 * after the static stage, with both numbers in the message. */
static void eps_b_refusal(void)
{
    const char *y =
        "plate: {shape: square, size: 0.01}\n"
        "lattice: {a: 2.0e-4}\n"
        "prestress: {profile: study, eps0: 0.002, m: 5, R_over_L: 0.84}\n"
        "impact: {hole_diameter: 1.0e-3, udot_r: 15}\n"
        "fracture: {eps_b: 0.003}\n"
        "dynamics: {t_end: 0.01}\n";
    plate_case pc;
    if (!pc_solve(&pc, y, NULL, 0, NULL))
        return;
    double smax = pc.ps.bond_strain_max;
    pc_free(&pc);
    char tmpl[] = "/tmp/rupert-test-static-XXXXXX";
    if (!mkdtemp(tmpl)) {
        t_check(false, "temporary output folder", "%s", strerror(errno));
        return;
    }
    const double fr[] = {0.5, 1.0};
    for (int k = 0; k < 2; k++) {
        char set[64];
        double eb = fr[k] * smax;
        snprintf(set, sizeof set, "fracture.eps_b=%.17g", eb);
        const char *sets[] = {set};
        scene_t s;
        err_t e = {0};
        if (scene_load_text(&s, y, strlen(y), "eps-b-low", sets, 1, &e)) {
            t_check(false, "eps_b scene loads", "%s", e.msg);
            continue;
        }
        char out[600];
        snprintf(out, sizeof out, "%s/run%d", tmpl, k);
        mkdir(out, 0777);
        run_opts o = {.out_dir = out, .scene_yaml = ""};
        run_result r;
        err_code rc = run_scene(&s, &o, &r, &e);
        char a[64], b[64];
        snprintf(a, sizeof a, "%.6g", s.fracture.eps_b);
        snprintf(b, sizeof b, "%.6g", smax);
        char name[200];
        snprintf(name, sizeof name, "eps_b = %.1f x static bond strain max is refused with both numbers", fr[k]);
        t_check(rc == ERR_EPS_B_TOO_LOW && strstr(e.msg, a) && strstr(e.msg, b) &&
                    strcmp(e.key, "fracture.eps_b") == 0,
                name, "rc %d, message: %s", (int)rc, e.msg);
        char h5[700];
        snprintf(h5, sizeof h5, "%s/static.h5", out);
        t_check(access(h5, F_OK) != 0, "a refused scene writes no static.h5", "%s", h5);
        run_result_free(&r);
    }
    /* Just above the largest bond strain the static stage passes the check. */
    char set[64];
    snprintf(set, sizeof set, "fracture.eps_b=%.17g", smax * (1 + 1e-9));
    const char *sets[] = {set, "output.static_h5=false"};
    scene_t s;
    err_t e = {0};
    if (!scene_load_text(&s, y, strlen(y), "eps-b-ok", sets, 2, &e)) {
        char out[600];
        snprintf(out, sizeof out, "%s/run-ok", tmpl);
        mkdir(out, 0777);
        run_opts o = {.out_dir = out, .scene_yaml = "", .static_only = true};
        run_result r;
        err_code rc = run_scene(&s, &o, &r, &e);
        t_check(rc == ERR_OK, "eps_b just above the static bond strain max is accepted", "rc %d %s",
                (int)rc, rc ? e.msg : "");
        run_result_free(&r);
    }
    rm_tree(tmpl);
}

/* (8) The static-solution cache: a second solve of the same static problem reads the
 * stored solution and gives bit-identical fields; the key follows every input. */
static void cache(void)
{
    char tmpl[] = "/tmp/rupert-test-cache-XXXXXX";
    if (!mkdtemp(tmpl)) {
        t_check(false, "temporary cache folder", "%s", strerror(errno));
        return;
    }
    char dir[600];
    snprintf(dir, sizeof dir, "%s/cache", tmpl); /* created by the first solve */
    plate_case p1, p2, p3;
    bool ok1 = pc_solve(&p1, STUDY_SQUARE, NULL, 0, dir);
    bool ok2 = pc_solve(&p2, STUDY_SQUARE, NULL, 0, dir);
    if (ok1 && ok2) {
        t_check(!p1.ps.from_cache && access(p1.ps.cache_path, R_OK) == 0,
                "first solve computes and stores the solution", "%s", p1.ps.cache_path);
        t_check(p2.ps.from_cache && strcmp(p1.ps.cache_path, p2.ps.cache_path) == 0,
                "second solve reports from_cache", "%s", p2.ps.cache_path);
        t_check(pc_same_bits(&p1, &p2) && p1.ps.stats.iterations == p2.ps.stats.iterations &&
                    p1.ps.stats.relative_residual == p2.ps.stats.relative_residual,
                "cached solution is bit-identical, with the original solve's statistics",
                "%d iterations, residual %.3e", p2.ps.stats.iterations, p2.ps.stats.relative_residual);
    }
    const char *sets[] = {"prestress.eps0=0.0021"};
    bool ok3 = pc_solve(&p3, STUDY_SQUARE, sets, 1, dir);
    if (ok1 && ok3) {
        char k1[17], k3[17];
        prestress_cache_key(&p1.s, k1);
        prestress_cache_key(&p3.s, k3);
        t_check(strcmp(k1, k3) != 0 && !p3.ps.from_cache, "a change of eps0 changes the cache key",
                "%s -> %s", k1, k3);
        /* Linear in eps0: the new solution is the old one scaled, not the old one. */
        double d = 0, m = 0;
        for (size_t i = 0; i < p1.lat.n; i++)
            d = fmax(d, fabs(p3.ps.ux[i] - 1.05 * p1.ps.ux[i])), m = fmax(m, fabs(p1.ps.ux[i]));
        t_check(d <= 1e-6 * m, "the eps0 = 0.0021 solution is 1.05 x the eps0 = 0.002 one",
                "max |u' - 1.05 u| / max |u| = %.3e", d / m);
    }
    const char *other[][1] = {{"prestress.m=3"}, {"lattice.a=1.25e-4"}, {"material.nu=0.22"},
                              {"static.tol=1e-11"}, {"prestress.R_over_L=0.8"}, {"lattice.angle=5"}};
    if (ok1) {
        char k1[17];
        prestress_cache_key(&p1.s, k1);
        int same = 0;
        for (size_t k = 0; k < sizeof other / sizeof other[0]; k++) {
            scene_t s;
            err_t e = {0};
            if (scene_load_text(&s, STUDY_SQUARE, strlen(STUDY_SQUARE), "key", other[k], 1, &e))
                continue;
            char kk[17];
            prestress_cache_key(&s, kk);
            same += strcmp(kk, k1) == 0;
        }
        t_check(same == 0, "m, a, nu, tol, R and the lattice angle each change the key", "%d unchanged", same);
    }
    if (ok1)
        pc_free(&p1);
    if (ok2)
        pc_free(&p2);
    if (ok3)
        pc_free(&p3);
    rm_tree(tmpl);
}

int main(void)
{
    uniform(UNIFORM_SQUARE, "uniform eigenstrain, 20 mm square");
    uniform(UNIFORM_DISK, "uniform eigenstrain, 20 mm disk");
    equilibrium();
    study_count();
    threads();
    frame_smax();
    eps_b_refusal();
    cache();
    return t_done();
}
