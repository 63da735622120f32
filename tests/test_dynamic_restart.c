/* test_dynamic_restart.c: a run of N steps equals N/2 steps + restart + N/2 steps, bit for
 * bit (snapshot fields, restart state, break log, time series), in both crack-face
 * readings; a restart from a step without a snapshot is refused. */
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

static const char *tmpdir(void)
{
    static char buf[8][256];
    static int k;
    k = (k + 1) % 8;
    snprintf(buf[k], sizeof buf[k], "/tmp/rupert-restart-XXXXXX");
    return mkdtemp(buf[k]);
}

/* Fields of a snapshot group and their element sizes. */
static const struct {
    const char *name;
    size_t size, per_node;
    bool study_only;
} fields[] = {
    {"ux", 8, 1, false},          {"uy", 8, 1, false},          {"vx", 8, 1, false},
    {"vy", 8, 1, false},          {"sigma_max", 4, 1, false},   {"sigma_min", 4, 1, false},
    {"sigma_angle", 4, 1, false}, {"bond_state", 1, 3, false},  {"state/ux", 8, 1, false},
    {"state/uy", 8, 1, false},    {"state/ux_prev", 8, 1, false}, {"state/uy_prev", 8, 1, false},
    {"state/bond_state", 1, 3, false}, {"state/fcx", 8, 1, false}, {"state/fcy", 8, 1, false},
    {"state/fex", 8, 1, true},    {"state/fey", 8, 1, true},
};

/* Compares every field of snapshot `step` of two run.h5 files byte for byte; returns the
 * number of fields that differ or cannot be read. */
static int compare_snapshot(const char *pa, const char *pb, int64_t step, size_t n, bool study, char *which,
                            size_t wlen)
{
    int bad = 0;
    which[0] = '\0';
    for (size_t k = 0; k < sizeof fields / sizeof fields[0]; k++) {
        if (fields[k].study_only && !study)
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

static void restart(const char *faces)
{
    char text[512];
    snprintf(text, sizeof text,
             "plate: {shape: square, size: 0.06}\nlattice: {a: 6.0e-4}\n"
             "prestress: {eps0: 0.002, m: 5}\nimpact: {udot_r: 15}\n"
             "fracture: {eps_b: 0.003, crack_faces: %s, eps_b_scatter: 0.05}\n"
             "dynamics: {dt_factor: 0.45, zeta: 0.1, t_end: 1, series_every: 7}\n", faces);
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
    snprintf(name, sizeof name, "crack_faces %s: the whole run (%d steps) runs", faces, N);
    if (!t_check(rc == ERR_OK && ra.steps == N, name, "%s, %lld steps", rc ? e.msg : "ok", (long long)ra.steps)) {
        run_result_free(&ra);
        return;
    }
    char pa[512], pb[512];
    snprintf(pa, sizeof pa, "%s/run.h5", da);
    snprintf(pb, sizeof pb, "%s/run.h5", db);
    run_opts ob = {.out_dir = db, .restart_h5 = pa, .restart_step = N / 2};
    rc = run_scene(&s, &ob, &rb, &e);
    snprintf(name, sizeof name, "crack_faces %s: the restart from step %d runs to step %d", faces, N / 2, N);
    if (!t_check(rc == ERR_OK && rb.steps == N, name, "%s, %lld steps", rc ? e.msg : "ok", (long long)rb.steps)) {
        run_result_free(&ra), run_result_free(&rb);
        return;
    }
    size_t n = ra.nodes;
    bool study = !strcmp(faces, "study");
    char which[512];
    int bad = compare_snapshot(pa, pb, N / 2, n, study, which, sizeof which);
    snprintf(name, sizeof name, "crack_faces %s: the restart point re-written at step %d is bit-identical", faces, N / 2);
    t_check(bad == 0, name, "%d differ:%s", bad, which);
    bad = compare_snapshot(pa, pb, N, n, study, which, sizeof which);
    snprintf(name, sizeof name, "crack_faces %s: final snapshot (fields, restart state, accounts) bit-identical", faces);
    t_check(bad == 0, name, "%d differ:%s", bad, which);

    break_rec *ba = NULL, *bb = NULL;
    size_t nba = 0, nbb = 0;
    snap_read_breaks(pa, &ba, &nba, &e);
    snap_read_breaks(pb, &bb, &nbb, &e);
    size_t before = 0;
    for (size_t k = 0; k < nba; k++)
        before += ba[k].step < N / 2;
    snprintf(name, sizeof name, "crack_faces %s: break logs bit-identical", faces);
    t_check(nba == nbb && nba > 0 && !memcmp(ba, bb, nba * sizeof *ba), name, "%zu and %zu breaks", nba, nbb);
    snprintf(name, sizeof name, "crack_faces %s: bonds break in both halves (the comparison is not vacuous)", faces);
    t_check(before > 0 && before < nba, name, "%zu before step %d, %zu after", before, N / 2, nba - before);

    series_rec *sa = NULL, *sb = NULL;
    size_t nsa = 0, nsb = 0;
    snap_read_series(pa, &sa, &nsa, &e);
    snap_read_series(pb, &sb, &nsb, &e);
    snprintf(name, sizeof name, "crack_faces %s: time series bit-identical", faces);
    t_check(nsa == nsb && nsa > 0 && !memcmp(sa, sb, nsa * sizeof *sa), name, "%zu and %zu rows", nsa, nsb);
    printf("crack_faces %s: %zu breaks (%zu before the restart), %zu series rows, budget %.3g and %.3g\n", faces,
           nba, before, nsa, ra.budget_residual, rb.budget_residual);
    free(ba), free(bb), free(sa), free(sb);
    run_result_free(&ra), run_result_free(&rb);

    /* A step that holds no snapshot is no restart point. */
    const char *dc = tmpdir();
    run_opts oc = {.out_dir = dc, .restart_h5 = pa, .restart_step = N / 2 + 1};
    run_result rcr;
    rc = run_scene(&s, &oc, &rcr, &e);
    snprintf(name, sizeof name, "crack_faces %s: a restart from a step without a snapshot is refused", faces);
    t_check(rc == ERR_RESTART, name, "%s", e.msg);
    /* The refusal passes on the reader's cause: the dataset it did not find. */
    char want[128];
    snprintf(want, sizeof want, "has no dataset /snapshots/%06d/state/ux", N / 2 + 1);
    snprintf(name, sizeof name, "crack_faces %s: the refusal names the missing restart dataset", faces);
    t_check(strstr(e.msg, want) != NULL, name, "message \"%s\", expected to contain \"%s\"", e.msg, want);
    run_result_free(&rcr);
}

int main(void)
{
    restart("free");
    restart("study");
    return t_done();
}
