/* test_dynamic_restart.c: a run of N steps equals N/2 steps + restart + N/2 steps, bit for
 * bit (snapshot fields, restart state, break log, time series), in both crack-face
 * readings and on a rotated lattice (whose restart state keeps its own u_n); each array of a
 * snapshot is stored once; a restart from a step without a snapshot is refused. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "run.h"
#include "scene.h"
#include "snap.h"
#include "step.h"
#include "testlib.h"

static const char *tmpdir(void) { return t_tmpdir("restart"); }

/* Fields of a snapshot group and their element sizes: study_only under crack_faces: study,
 * rotated_only on a rotated lattice (u_n in the lattice frame). */
static const struct {
    const char *name;
    size_t size, per_node;
    bool study_only, rotated_only;
} fields[] = {
    {"ux", 8, 1, false, false},           {"uy", 8, 1, false, false},
    {"vx", 8, 1, false, false},           {"vy", 8, 1, false, false},
    {"sigma_max", 4, 1, false, false},    {"sigma_min", 4, 1, false, false},
    {"sigma_angle", 4, 1, false, false},  {"bond_state", 1, 3, false, false},
    {"state/ux_prev", 8, 1, false, false}, {"state/uy_prev", 8, 1, false, false},
    {"state/fcx", 8, 1, false, false},    {"state/fcy", 8, 1, false, false},
    {"state/fex", 8, 1, true, false},     {"state/fey", 8, 1, true, false},
    {"state/ux", 8, 1, false, true},      {"state/uy", 8, 1, false, true},
};
#define NFIELDS (sizeof fields / sizeof fields[0])

/* True when dataset /snapshots/step/name exists. */
static bool has_field(const char *path, int64_t step, const char *name)
{
    char d[256];
    size_t len;
    err_t e = {0};
    snprintf(d, sizeof d, "snapshots/%06lld/%s", (long long)step, name);
    return snap_dataset_length(path, d, &len, &e) == ERR_OK;
}

/* Compares every field of snapshot `step` of two run.h5 files byte for byte; returns the
 * number of fields that differ or cannot be read. */
static int compare_snapshot(const char *pa, const char *pb, int64_t step, size_t n, bool study, bool rotated,
                            char *which, size_t wlen)
{
    int bad = 0;
    which[0] = '\0';
    for (size_t k = 0; k < NFIELDS; k++) {
        if ((fields[k].study_only && !study) || (fields[k].rotated_only && !rotated))
            continue;
        size_t cnt = n * fields[k].per_node;
        void *a = malloc(cnt * fields[k].size), *b = malloc(cnt * fields[k].size);
        err_t e = {0};
        bool ok = !snap_read_field(pa, step, fields[k].name, a, cnt, &e) &&
                  !snap_read_field(pb, step, fields[k].name, b, cnt, &e) && !memcmp(a, b, cnt * fields[k].size);
        if (!ok) {
            bad++;
            size_t l = strlen(which);
            snprintf(which + l, wlen - l, " %s", fields[k].name);
        }
        free(a), free(b);
    }
    const char *attrs[] = {"step", "broken", "W_drive", "W_damp", "E_broken", "W_faces_offset", "H0"};
    char g[64];
    snprintf(g, sizeof g, "snapshots/%06lld/state", (long long)step);
    for (int k = 0; k < 7; k++) {
        double va, vb;
        err_t e = {0};
        if (step_read_attr(pa, g, attrs[k], &va, &e) || step_read_attr(pb, g, attrs[k], &vb, &e) ||
            memcmp(&va, &vb, sizeof va)) {
            bad++;
            size_t l = strlen(which);
            snprintf(which + l, wlen - l, " @%s", attrs[k]);
        }
    }
    return bad;
}

static void restart(const char *faces, double angle)
{
    char text[512], lab[64];
    snprintf(lab, sizeof lab, "crack_faces %s, lattice.angle %g", faces, angle);
    snprintf(text, sizeof text,
             "plate: {shape: square, size: 0.06}\nlattice: {a: 6.0e-4, angle: %g}\n"
             "prestress: {eps0: 0.002, m: 5}\nimpact: {udot_r: 15}\n"
             "fracture: {eps_b: 0.003, crack_faces: %s, eps_b_scatter: 0.05}\n"
             "dynamics: {dt_factor: 0.45, zeta: 0.1, t_end: 1, series_every: 7}\n", angle, faces);
    scene_t s;
    err_t e = {0};
    if (scene_load_text(&s, text, strlen(text), "test", NULL, 0, &e)) {
        t_check(false, "scene loads", "%s", e.msg);
        return;
    }
    /* N steps, a snapshot at N/2: normalised time per step is 2 dt c_r / L = 2 dt_factor a / L. */
    const int N = 160;
    double per = 2.0 * s.dynamics.dt_factor * s.lattice.a / s.plate.size;
    s.dynamics.t_end = N * per;
    s.output.n_times = 1;
    s.output.times[0] = (N / 2) * per;

    const char *da = tmpdir(), *db = tmpdir();
    run_opts oa = {.out_dir = da};
    run_result ra, rb;
    err_code rc = run_scene(&s, &oa, &ra, &e);
    char name[200];
    snprintf(name, sizeof name, "%s: the whole run (%d steps) runs", lab, N);
    if (!t_check(rc == ERR_OK && ra.steps == N, name, "%s, %lld steps", rc ? e.msg : "ok", (long long)ra.steps)) {
        run_result_free(&ra);
        return;
    }
    char pa[512], pb[512];
    snprintf(pa, sizeof pa, "%s/run.h5", da);
    snprintf(pb, sizeof pb, "%s/run.h5", db);
    run_opts ob = {.out_dir = db, .restart_h5 = pa, .restart_step = N / 2};
    rc = run_scene(&s, &ob, &rb, &e);
    snprintf(name, sizeof name, "%s: the restart from step %d runs to step %d", lab, N / 2, N);
    if (!t_check(rc == ERR_OK && rb.steps == N, name, "%s, %lld steps", rc ? e.msg : "ok", (long long)rb.steps)) {
        run_result_free(&ra), run_result_free(&rb);
        return;
    }
    size_t n = ra.nodes;
    bool study = !strcmp(faces, "study"), rotated = angle != 0;
    char which[512];
    /* One copy of each array: the restart state holds no field the snapshot group has. */
    int present = 0, extra = 0;
    for (size_t k = 0; k < NFIELDS; k++) {
        bool want = (!fields[k].study_only || study) && (!fields[k].rotated_only || rotated);
        bool has = has_field(pa, N / 2, fields[k].name);
        present += want && has;
        extra += has && !want;
    }
    const char *dups[] = {"state/bond_state", rotated ? "state/none" : "state/ux", rotated ? "state/none" : "state/uy"};
    for (int k = 0; k < 3; k++)
        extra += has_field(pa, N / 2, dups[k]);
    snprintf(name, sizeof name, "%s: the snapshot holds each array once", lab);
    t_check(extra == 0 && present > 0, name, "%d arrays as expected, %d not expected", present, extra);
    int bad = compare_snapshot(pa, pb, N / 2, n, study, rotated, which, sizeof which);
    snprintf(name, sizeof name, "%s: the restart point re-written at step %d is bit-identical", lab, N / 2);
    t_check(bad == 0, name, "%d differ:%s", bad, which);
    bad = compare_snapshot(pa, pb, N, n, study, rotated, which, sizeof which);
    snprintf(name, sizeof name, "%s: final snapshot (fields, restart state, accounts) bit-identical", lab);
    t_check(bad == 0, name, "%d differ:%s", bad, which);

    break_rec *ba = NULL, *bb = NULL;
    size_t nba = 0, nbb = 0;
    snap_read_breaks(pa, &ba, &nba, &e);
    snap_read_breaks(pb, &bb, &nbb, &e);
    size_t before = 0;
    for (size_t k = 0; k < nba; k++)
        before += ba[k].step < N / 2;
    snprintf(name, sizeof name, "%s: break logs bit-identical", lab);
    t_check(nba == nbb && nba > 0 && !memcmp(ba, bb, nba * sizeof *ba), name, "%zu and %zu breaks", nba, nbb);
    snprintf(name, sizeof name, "%s: bonds break in both halves (the comparison is not vacuous)", lab);
    t_check(before > 0 && before < nba, name, "%zu before step %d, %zu after", before, N / 2, nba - before);

    series_rec *sa = NULL, *sb = NULL;
    size_t nsa = 0, nsb = 0;
    snap_read_series(pa, &sa, &nsa, &e);
    snap_read_series(pb, &sb, &nsb, &e);
    snprintf(name, sizeof name, "%s: time series bit-identical", lab);
    t_check(nsa == nsb && nsa > 0 && !memcmp(sa, sb, nsa * sizeof *sa), name, "%zu and %zu rows", nsa, nsb);
    printf("%s: %zu breaks (%zu before the restart), %zu series rows, budget %.3g and %.3g\n", lab,
           nba, before, nsa, ra.budget_residual, rb.budget_residual);
    free(ba), free(bb), free(sa), free(sb);
    run_result_free(&ra), run_result_free(&rb);

    /* A step that holds no snapshot is no restart point. */
    const char *dc = tmpdir();
    run_opts oc = {.out_dir = dc, .restart_h5 = pa, .restart_step = N / 2 + 1};
    run_result rcr;
    rc = run_scene(&s, &oc, &rcr, &e);
    snprintf(name, sizeof name, "%s: a restart from a step without a snapshot is refused", lab);
    t_check(rc == ERR_RESTART, name, "%s", e.msg);
    /* The refusal passes on the reader's cause: the dataset it did not find. */
    char want[128];
    snprintf(want, sizeof want, "has no dataset /snapshots/%06d/state/ux_prev", N / 2 + 1);
    snprintf(name, sizeof name, "%s: the refusal names the missing restart dataset", lab);
    t_check(strstr(e.msg, want) != NULL, name, "message \"%s\", expected to contain \"%s\"", e.msg, want);
    run_result_free(&rcr);
}

static double snap_attr(const char *h5, int64_t step, const char *name)
{
    char g[64];
    snprintf(g, sizeof g, "snapshots/%06lld", (long long)step);
    double v = NAN;
    err_t e = {0};
    step_read_attr(h5, g, name, &v, &e);
    return v;
}

static bool same_u8(const char *pa, const char *pb, const char *dset, size_t cnt)
{
    uint8_t *a = malloc(cnt), *b = malloc(cnt);
    err_t e = {0};
    bool ok = a && b && !snap_read(pa, dset, SNAP_U8, a, cnt, &e) && !snap_read(pb, dset, SNAP_U8, b, cnt, &e) &&
              !memcmp(a, b, cnt);
    free(a), free(b);
    return ok;
}

static bool same_tables(const char *pa, const char *pb, size_t *nb, size_t *ns)
{
    break_rec *ba = NULL, *bb = NULL;
    series_rec *sa = NULL, *sb = NULL;
    size_t nba = 0, nbb = 0, nsa = 0, nsb = 0;
    err_t e = {0};
    snap_read_breaks(pa, &ba, &nba, &e), snap_read_breaks(pb, &bb, &nbb, &e);
    snap_read_series(pa, &sa, &nsa, &e), snap_read_series(pb, &sb, &nsb, &e);
    bool ok = nba == nbb && nsa == nsb && nsa > 0 && !memcmp(ba, bb, nba * sizeof *ba) &&
              !memcmp(sa, sb, nsa * sizeof *sa);
    *nb = nbb, *ns = nsb;
    free(ba), free(bb), free(sa), free(sb);
    return ok;
}

/* Restart points at the ends and in place: from step 0, from the final step, and a run
 * continued in its own run.h5, each against the run that never stopped. */
static void restart_points(void)
{
    const char *text = "plate: {shape: square, size: 0.06}\nlattice: {a: 6.0e-4}\n"
                       "prestress: {eps0: 0.002, m: 5}\nimpact: {udot_r: 15}\n"
                       "fracture: {eps_b: 0.003, eps_b_scatter: 0.05}\n"
                       "dynamics: {dt_factor: 0.45, zeta: 0.1, t_end: 1, series_every: 7}\n";
    scene_t s;
    err_t e = {0};
    if (scene_load_text(&s, text, strlen(text), "test", NULL, 0, &e)) {
        t_check(false, "scene loads", "%s", e.msg);
        return;
    }
    /* K - 1 is a multiple of series_every: the uninterrupted run has a series row at K. */
    const int N = 120, K = 78;
    double per = 2.0 * s.dynamics.dt_factor * s.lattice.a / s.plate.size;
    s.dynamics.t_end = N * per;
    s.output.n_times = 2;
    s.output.times[0] = 0;
    s.output.times[1] = K * per;
    const char *da = tmpdir();
    char pa[512], pb[512];
    snprintf(pa, sizeof pa, "%s/run.h5", da);
    run_opts oa = {.out_dir = da};
    run_result ra, rb;
    if (!t_check(run_scene(&s, &oa, &ra, &e) == ERR_OK, "the whole run runs", "%s", e.msg))
        return;
    size_t n = ra.nodes, nb = 0, ns = 0;
    char which[512];

    /* From the final step: nothing left to run, the run's history and budget kept. */
    const char *db = tmpdir();
    snprintf(pb, sizeof pb, "%s/run.h5", db);
    run_opts ob = {.out_dir = db, .restart_h5 = pa, .restart_step = N};
    err_code rc = run_scene(&s, &ob, &rb, &e);
    bool tables = rc == ERR_OK && same_tables(pa, pb, &nb, &ns);
    t_check(tables,
            "a restart from the final step keeps every break and series row, the last one included",
            "%s, %zu breaks, %zu rows", rc ? e.msg : "ok", nb, ns);
    t_check(rc == ERR_OK && rb.budget_residual == ra.budget_residual && ra.budget_residual > 0,
            "a restart from the final step reports its run's budget residual", "%.6g and %.6g", ra.budget_residual,
            rb.budget_residual);
    run_result_free(&rb);

    /* From step 0: V0, the budget's reference, is the run's in every later snapshot. */
    db = tmpdir();
    snprintf(pb, sizeof pb, "%s/run.h5", db);
    ob = (run_opts){.out_dir = db, .restart_h5 = pa, .restart_step = 0};
    rc = run_scene(&s, &ob, &rb, &e);
    double va = snap_attr(pa, N, "V0"), vb = snap_attr(pb, N, "V0"), v0 = snap_attr(pa, 0, "V0");
    t_check(rc == ERR_OK && va == vb && va != 0 && v0 == va,
            "a restart from step 0 writes the run's V0 into later snapshots (and step 0 holds it too)",
            "V0 %.17g, restarted %.17g, at step 0 %.17g", va, vb, v0);
    t_check(rc == ERR_OK && compare_snapshot(pa, pb, N, n, false, false, which, sizeof which) == 0,
            "a restart from step 0 ends bit-identical", "differ:%s", which);
    run_result_free(&rb);

    /* From step K into a new file: lattice/bond_state0 is the plate as struck, not the
     * restart point's bond states. */
    db = tmpdir();
    snprintf(pb, sizeof pb, "%s/run.h5", db);
    ob = (run_opts){.out_dir = db, .restart_h5 = pa, .restart_step = K};
    rc = run_scene(&s, &ob, &rb, &e);
    t_check(rc == ERR_OK && same_u8(pa, pb, "lattice/bond_state0", 3 * n),
            "a restarted file's lattice/bond_state0 is the run's (the state after the hole is cut)", "%s",
            rc ? e.msg : "ok");
    uint8_t *b0 = malloc(3 * n), *bk = malloc(3 * n);
    char dset[64];
    snprintf(dset, sizeof dset, "snapshots/%06d/bond_state", K);
    size_t differ = 0;
    if (b0 && bk && !snap_read(pa, "lattice/bond_state0", SNAP_U8, b0, 3 * n, &e) &&
        !snap_read(pa, dset, SNAP_U8, bk, 3 * n, &e))
        for (size_t q = 0; q < 3 * n; q++)
            differ += b0[q] != bk[q];
    t_check(differ > 0, "bonds broke before step K (the bond_state0 comparison is not vacuous)", "%zu bond slots differ",
            differ);
    free(b0), free(bk);
    run_result_free(&rb);

    /* In place: a run that stopped at K continues in its own run.h5 to N. */
    const char *dc = tmpdir();
    char pc[512];
    snprintf(pc, sizeof pc, "%s/run.h5", dc);
    scene_t half = s;
    half.dynamics.t_end = K * per;
    run_opts oh = {.out_dir = dc};
    rc = run_scene(&half, &oh, &rb, &e);
    run_result_free(&rb);
    run_opts oc = {.out_dir = dc, .restart_h5 = pc, .restart_step = K, .restart_in_place = true};
    if (!rc)
        rc = run_scene(&s, &oc, &rb, &e);
    tables = rc == ERR_OK && same_tables(pa, pc, &nb, &ns);
    t_check(tables, "a run continued in place has the uninterrupted run's break log and series, bit for bit",
            "%s, %zu breaks, %zu rows", rc ? e.msg : "ok", nb, ns);
    t_check(rc == ERR_OK && compare_snapshot(pa, pc, N, n, false, false, which, sizeof which) == 0 &&
                compare_snapshot(pa, pc, K, n, false, false, which, sizeof which) == 0 &&
                same_u8(pa, pc, "lattice/bond_state0", 3 * n) && snap_attr(pc, N, "V0") == va,
            "a run continued in place ends bit-identical, its restart point and bond_state0 kept", "%s differ:%s",
            rc ? e.msg : "ok", which);
    snap_info *si = NULL, *sj = NULL;
    size_t nsi = 0, nsj = 0;
    snap_list(pa, &si, &nsi, &e), snap_list(pc, &sj, &nsj, &e);
    t_check(nsi == nsj && nsi == 3, "the continued file holds the snapshots of the uninterrupted run, once each",
            "%zu and %zu", nsi, nsj);
    free(si), free(sj);
    if (rc == ERR_OK)
        run_result_free(&rb);
    run_result_free(&ra);
}

int main(void)
{
    restart_points();
    restart("free", 0);
    restart("study", 0);
    restart("study", 30);
    return t_done();
}
