/* test_edges.c: grips and tractions in the dynamic stage (docs/model.md §4a): held from the
 * static stage, ramped up by boundary.ramp, their work in the energy budget and their
 * reactions, on a coarse unstressed plate (seconds). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "boundary.h"
#include "lattice.h"
#include "prestress.h"
#include "run.h"
#include "scene.h"
#include "snap.h"
#include "step.h"
#include "test_plate.h"
#include "testlib.h"

#define PLATE "plate: {shape: square, size: 0.01}\nlattice: {a: 2.5e-4%s}\n"

static bool load(scene_t *s, const char *text)
{
    err_t e = {0};
    return t_check(scene_load_text(s, text, strlen(text), "edges.yaml", NULL, 0, &e) == ERR_OK,
                   "the test's scene loads", "%s", e.msg);
}

/* The plate of s set up for the dynamic stage from its static stage. */
static bool start(const scene_t *s, material_props *mp, lattice_t *lat, prestress_t *ps, step_state *st)
{
    if (!plate_setup(s, mp, lat, ps))
        return false;
    err_t e = {0};
    if (!t_check(step_init(st, lat, s, mp, ps->T, ps->e, ps->ux, ps->uy, &e) == ERR_OK, "step_init",
                 "%s", e.msg)) {
        prestress_free(ps);
        lattice_destroy(lat);
        return false;
    }
    return true;
}

static void finish(lattice_t *lat, prestress_t *ps, step_state *st)
{
    step_free(st);
    prestress_free(ps);
    lattice_destroy(lat);
}

/* Steps to normalised time t_end; returns the largest abs(budget residual) over |W_edges| + V. */
static double run_to(step_state *st, double t_end, series_rec *r)
{
    err_t e = {0};
    size_t nb;
    double worst = 0;
    while (step_tn(st, st->step) < t_end) {
        step_advance(st, true, r, &nb, &e);
        double sc = fabs(r->W_edges) + fabs(r->V) + 1e-300;
        double d = fabs(r->residual) / sc;
        worst = d > worst ? d : worst;
    }
    return worst;
}

/* Grips applied in the static stage (ramp 0) stay held: the plate stays in its static
 * equilibrium, on a lattice rotated 15 degrees (each grip holds uy only, so its nodes are
 * free along a direction that is no lattice axis), with the static reactions. */
static void held(void)
{
    char text[512];
    snprintf(text, sizeof text,
             PLATE "dynamics: {t_end: 5}\nboundary:\n  top: {uy: 2.0e-6}\n  bottom: {uy: -2.0e-6}\n",
             ", angle: 15");
    scene_t s;
    if (!load(&s, text))
        return;
    material_props mp;
    lattice_t lat;
    prestress_t ps;
    step_state st;
    if (!start(&s, &mp, &lat, &ps, &st))
        return;
    size_t n = lat.n;
    double *u0x = malloc(n * sizeof(double)), *u0y = malloc(n * sizeof(double));
    memcpy(u0x, st.ux, n * sizeof(double));
    memcpy(u0y, st.uy, n * sizeof(double));
    series_rec r;
    double worst = run_to(&st, 5.0, &r), moved = 0;
    for (size_t i = 0; i < n; i++)
        moved = fmax(moved, hypot(st.ux[i] - u0x[i], st.uy[i] - u0y[i]));
    t_check(st.nedge > 0, "the grips hold edge nodes in the dynamic stage", "%zu", st.nedge);
    t_check(moved < 1e-6 * 2.0e-6, "the plate stays in its static equilibrium (max |u - u0| < 1e-6 d)",
            "%.3g m after %lld steps", moved, (long long)st.step);
    t_check(r.K < 1e-12 * r.V, "no kinetic energy appears", "K %.3g, V %.3g", r.K, r.V);
    for (int q = 0; q < 2; q++) {
        char name[128];
        snprintf(name, sizeof name, "the %s grip's dynamic reaction is the static one (1e-6)",
                 boundary_side_name(q));
        t_check(fabs(r.F_edge[q][1] - ps.reaction[q][1]) <= 1e-6 * fabs(ps.reaction[q][1]) &&
                    fabs(r.F_edge[q][0] - ps.reaction[q][0]) <= 1e-6 * fabs(ps.reaction[q][1]),
                name, "(%.6g, %.6g) N/m against (%.6g, %.6g)", r.F_edge[q][0], r.F_edge[q][1],
                ps.reaction[q][0], ps.reaction[q][1]);
    }
    t_check(worst < 1e-10, "budget residual below 1e-10", "%.3g", worst);
    free(u0x), free(u0y);
    finish(&lat, &ps, &st);
}

/* An elastic, unbroken plate pulled by grips ramped up over 10 (2 t c_r / L) and then held,
 * damped: the grips' work is stored + kinetic + damped to round-off, and, the plate being
 * linear and the ramp slow, the stored energy at rest is 1/2 F (2 d) = F d, F the top grip's
 * force, and F the static solution's. */
static void ramped(void)
{
    const double d = 2.0e-6;
    char text[512];
    snprintf(text, sizeof text,
             PLATE "dynamics: {t_end: 40, zeta: 1}\nboundary:\n  top: {uy: %g}\n  bottom: {uy: %g}\n"
                   "  ramp: 10\n",
             "", d, -d);
    scene_t s;
    if (!load(&s, text))
        return;
    material_props mp;
    lattice_t lat;
    prestress_t ps;
    step_state st;
    if (!start(&s, &mp, &lat, &ps, &st))
        return;
    series_rec r;
    double worst = run_to(&st, 5.0, &r);
    double mid = r.W_edges;
    worst = fmax(worst, run_to(&st, 40.0, &r));
    t_check(worst < 1e-10, "work of the grips = stored + kinetic + damped, to 1e-10", "largest residual %.3g",
            worst);
    t_check(mid > 0 && r.W_edges > 2 * mid, "the ramp loads the plate gradually", "W at 5: %.3g, at 40: %.3g",
            mid, r.W_edges);
    double F = r.F_edge[BOUNDARY_TOP][1];
    t_check(r.K < 1e-6 * r.V, "at rest at the end", "K %.3g, V %.3g", r.K, r.V);
    t_check(fabs(r.V - F * d) <= 2e-3 * r.V, "quasi-static ramp: stored energy U = F u / 2 (u = 2 d) within 0.2%",
            "U %.6g, F d %.6g J/m", r.V, F * d);
    t_check(r.W_damp > 0 && r.W_damp < 0.2 * r.V, "damping took a part of the grips' work",
            "W_damp %.3g of W %.3g", r.W_damp, r.W_edges);
    t_check(fabs(r.F_edge[BOUNDARY_BOTTOM][1] + F) <= 1e-3 * F, "the two grips' reactions balance (0.1%)",
            "%.6g against %.6g N/m", r.F_edge[BOUNDARY_BOTTOM][1], F);
    /* The static solution at full load. */
    boundary_t bnd;
    err_t e = {0};
    double *ux = calloc(lat.n, sizeof(double)), *uy = calloc(lat.n, sizeof(double)), Fs[4][2];
    if (boundary_create(&bnd, &lat, &s, &e) == ERR_OK) {
        solve_opts o = {.tol = 1e-10};
        boundary_solve(&bnd, &lat, st.kn, st.kt, NULL, NULL, 1.0, ux, uy, &o, NULL, &e);
        boundary_reactions(&bnd, &lat, st.kn, st.kt, st.rho, NULL, NULL, ux, uy, Fs);
        t_check(fabs(F - Fs[BOUNDARY_TOP][1]) <= 2e-3 * Fs[BOUNDARY_TOP][1],
                "the held grip's force is the static solution's (0.2%)", "%.6g against %.6g N/m", F,
                Fs[BOUNDARY_TOP][1]);
        boundary_free(&bnd);
    }
    free(ux), free(uy);
    finish(&lat, &ps, &st);
}

/* A plate held at its bottom edge and pulled by a traction t on its top edge, ramped and
 * damped to rest: the grip's reaction balances the load, F_bottom = -t L, and the traction
 * edge carries t L exactly. */
static void traction(void)
{
    const double t = 1.0e6, L = 0.01;
    char text[512];
    snprintf(text, sizeof text,
             PLATE "dynamics: {t_end: 40, zeta: 1}\nboundary:\n  top: {ty: %g}\n  bottom: {ux: 0, uy: 0}\n"
                   "  ramp: 10\n",
             "", t);
    scene_t s;
    if (!load(&s, text))
        return;
    material_props mp;
    lattice_t lat;
    prestress_t ps;
    step_state st;
    if (!start(&s, &mp, &lat, &ps, &st))
        return;
    series_rec r;
    double worst = run_to(&st, 40.0, &r);
    t_check(worst < 1e-10, "traction and grip: budget residual below 1e-10", "%.3g", worst);
    t_check(fabs(r.F_edge[BOUNDARY_TOP][1] - t * L) <= 1e-12 * t * L && fabs(r.F_edge[BOUNDARY_TOP][0]) <= 1e-12 * t * L,
            "the traction edge carries t L", "(%.9g, %.9g) N/m, t L = %g", r.F_edge[BOUNDARY_TOP][0],
            r.F_edge[BOUNDARY_TOP][1], t * L);
    t_check(fabs(r.F_edge[BOUNDARY_BOTTOM][1] + t * L) <= 1e-3 * t * L &&
                fabs(r.F_edge[BOUNDARY_BOTTOM][0]) <= 1e-3 * t * L,
            "at equilibrium the grip's reaction balances the load: sum of reactions = -t L (0.1%)",
            "(%.6g, %.6g) N/m, -t L = %g", r.F_edge[BOUNDARY_BOTTOM][0], r.F_edge[BOUNDARY_BOTTOM][1], -t * L);
    /* Linear and quasi-static: U = 1/2 sum of the traction's nodal forces times their
     * displacements. */
    double m = st.rho * lat.node_area, Fu = 0;
    for (size_t q = 0; q < st.nedge; q++)
        if (st.edge_fix[q] == 0)
            Fu += m * (st.edge_tx[q] * st.ux[st.edge[q]] + st.edge_ty[q] * st.uy[st.edge[q]]);
    t_check(fabs(r.V - 0.5 * Fu) <= 2e-3 * r.V, "quasi-static traction: U = F . u / 2 within 0.2%",
            "U %.6g, F u / 2 %.6g J/m", r.V, 0.5 * Fu);
    finish(&lat, &ps, &st);
}

/* A run with a ramped grip: /series carries the grips' work and forces, and the summary's
 * budget residual stays within its bound (1e-9 of U0 + W_edges). */
static void series(void)
{
    const char *dir = t_tmpdir("edges");
    if (!dir)
        return;
    char text[512];
    snprintf(text, sizeof text,
             PLATE "dynamics: {t_end: 4}\nboundary:\n  top: {uy: 1.0e-6}\n  bottom: {ux: 0, uy: 0}\n  ramp: 2\n",
             "");
    scene_t s;
    if (!load(&s, text))
        return;
    run_opts o = {.out_dir = dir};
    run_result rr;
    err_t e = {0};
    err_code rc = run_scene(&s, &o, &rr, &e);
    t_check(rc == ERR_OK, "a scene with a ramped grip runs", "%s", rc ? e.msg : "");
    t_check(rr.budget_residual < 1e-9, "its budget residual is within 1e-9", "%.3g", rr.budget_residual);
    char path[1200];
    snprintf(path, sizeof path, "%s/run.h5", dir);
    series_rec *sr = NULL;
    size_t ns = 0;
    if (t_check(snap_read_series(path, &sr, &ns, &e) == ERR_OK && ns > 2, "run.h5 has /series", "%s", e.msg)) {
        const series_rec *l = &sr[ns - 1];
        t_check(l->W_edges > 0 && l->F_edge[BOUNDARY_TOP][1] > 0 && l->F_edge[BOUNDARY_BOTTOM][1] < 0,
                "/series holds the grips' work and their forces", "W %.3g, F_top_y %.3g, F_bottom_y %.3g",
                l->W_edges, l->F_edge[BOUNDARY_TOP][1], l->F_edge[BOUNDARY_BOTTOM][1]);
    }
    free(sr);
    run_result_free(&rr);
}

int main(int argc, char **argv)
{
    static const t_case cases[] = {{"held", held}, {"ramped", ramped}, {"traction", traction}, {"series", series}};
    return t_main(argc, argv, cases, sizeof cases / sizeof cases[0]);
}
