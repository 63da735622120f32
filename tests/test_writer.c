/* test_writer.c: run.h5's writer thread (writer.h) and HDF5 from several threads (snap.c's
 * lock).
 *   threads: four threads write files of their own through snap.h at once (attributes,
 *     compressed and contiguous datasets, chunked fields compressed on OpenMP threads, tables,
 *     flushes) while a fifth reads a file over and over; every file reads back bit for bit.
 *     Debian's OpenMPI build of HDF5 is not thread-safe: without the lock this crashes or
 *     fails.
 *   frozen: a snapshot handed to the writer is the state at the step it was taken, however
 *     the state steps and breaks on while it is written: every dataset and attribute of its
 *     group equals that of the same snapshot written by the loop's thread (step_snapshot) from
 *     a twin state; a second snapshot right after the first is queued behind it, and both end
 *     up whole.
 *   failure: a write that fails in the writer (an HDF5 error) comes back from every later
 *     call with its code and message, the snapshots queued after it are skipped, the rows
 *     queued before it are in the file, and the file opens.
 *   lock: every function src/snap.c exports holds the lock (SNAP_LOCK first in its body),
 *     but the two that never enter HDF5: a function added without it fails here. */
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "snap.h"
#include "step.h"
#include "test_plate.h"
#include "testlib.h"
#include "writer.h"

/* --- threads ---------------------------------------------------------------------------- */

enum { NWRITERS = 4, ROUNDS = 6, NODES = 40000 };

typedef struct job {
    int id;
    const char *dir;
    const char *shared; /* a file the reader reads */
    int failures;       /* checks that failed (counted here, reported by the main thread) */
    char what[1100];
} job;

static double val(int id, int round, int f, size_t i) { return sin(0.31 * (double)i + 1.7 * f + 0.9 * round + 5.3 * id) * 1e-5; }

static void fail(job *j, const char *what)
{
    if (!j->failures++)
        snprintf(j->what, sizeof j->what, "%s", what);
}

static void *writer_thread(void *arg)
{
    job *j = arg;
    double *u = malloc(NODES * sizeof *u), *back = malloc(NODES * sizeof *back);
    float *s = malloc(NODES * sizeof *s), *sback = malloc(NODES * sizeof *sback);
    break_rec rows[100];
    if (!u || !back || !s || !sback) {
        fail(j, "memory");
        goto out;
    }
    for (int r = 0; r < ROUNDS && !j->failures; r++) {
        char path[512];
        snprintf(path, sizeof path, "%s/w%d-%d.h5", j->dir, j->id, r);
        remove(path);
        err_t e = {0};
        snap_file *f = NULL;
        for (size_t i = 0; i < NODES; i++)
            u[i] = val(j->id, r, 0, i), s[i] = (float)val(j->id, r, 1, i);
        for (int k = 0; k < 100; k++)
            rows[k] = (break_rec){.bond = k, .i = k, .j = k + 1, .step = k, .t = val(j->id, r, 2, (size_t)k)};
        snap_field *d = NULL, *ds = NULL;
        if (snap_create(&f, path, &e) || snap_attr_f64(f, "a", 1e-4 * j->id, &e) ||
            snap_write(f, "lattice/x", SNAP_F64, u, NODES, false, &e) ||
            snap_write(f, "lattice/c", SNAP_F64, u, NODES, true, &e) ||
            snap_field_create(f, "snapshots/000010/ux", SNAP_F64, NODES, &d, &e) ||
            snap_field_write(d, 0, NODES, u, &e) ||
            snap_field_create(f, "snapshots/000010/sigma_max", SNAP_F32, NODES, &ds, &e) ||
            snap_field_write(ds, 0, NODES, s, &e) || snap_group_attr_i64(f, "snapshots/000010", "step", 10, &e) ||
            snap_append_breaks(f, rows, 60, &e) || snap_flush(f, &e) || snap_append_breaks(f, rows + 60, 40, &e)) {
            fail(j, e.msg);
        }
        snap_field_close(d);
        snap_field_close(ds);
        if (snap_close(f, &e))
            fail(j, e.msg);
        break_rec *b = NULL;
        size_t nb = 0, ns = 0;
        snap_info *si = NULL;
        double a = 0;
        if (snap_read(path, "snapshots/000010/ux", SNAP_F64, back, NODES, &e) ||
            memcmp(back, u, NODES * sizeof *u) || snap_read(path, "lattice/c", SNAP_F64, back, NODES, &e) ||
            memcmp(back, u, NODES * sizeof *u) ||
            snap_read(path, "snapshots/000010/sigma_max", SNAP_F32, sback, NODES, &e) ||
            memcmp(sback, s, NODES * sizeof *s) || snap_read_breaks(path, &b, &nb, &e) || nb != 100 ||
            memcmp(b, rows, sizeof rows) || snap_list(path, &si, &ns, &e) || ns != 1 || si[0].step != 10 ||
            snap_read_attr_f64(path, "a", &a, &e) || a != 1e-4 * j->id)
            fail(j, e.msg[0] ? e.msg : "a value read back differs");
        free(b);
        free(si);
    }
out:
    free(u), free(back), free(s), free(sback);
    return NULL;
}

static volatile int readers_stop;

static void *reader_thread(void *arg)
{
    job *j = arg;
    double x[64];
    int reads = 0;
    while (!readers_stop && !j->failures) {
        err_t e = {0};
        snap_entry *v = NULL;
        size_t n = 0;
        if (snap_read_part(j->shared, "lattice/x", SNAP_F64, x, 100, 64, &e) || x[5] != 105.0 ||
            snap_group_list(j->shared, "lattice", &v, &n, &e) || n != 1)
            fail(j, e.msg[0] ? e.msg : "the shared file reads otherwise");
        free(v);
        reads++;
    }
    j->id = reads;
    return NULL;
}

static void threads(void)
{
    const char *dir = t_tmpdir("writer-threads");
    if (!dir)
        return;
    char shared[512];
    snprintf(shared, sizeof shared, "%s/shared.h5", dir);
    double *x = malloc(1000 * sizeof *x);
    for (int i = 0; i < 1000; i++)
        x[i] = i;
    err_t e = {0};
    snap_file *f = NULL;
    bool ok = t_check(snap_create(&f, shared, &e) == ERR_OK && snap_write(f, "lattice/x", SNAP_F64, x, 1000, false, &e) == ERR_OK &&
                          snap_close(f, &e) == ERR_OK,
                      "the shared file", "%s", e.msg);
    free(x);
    if (!ok)
        return;
    job jobs[NWRITERS + 1];
    pthread_t th[NWRITERS + 1];
    for (int k = 0; k <= NWRITERS; k++) {
        jobs[k] = (job){.id = k + 1, .dir = dir, .shared = shared};
        pthread_create(&th[k], NULL, k < NWRITERS ? writer_thread : reader_thread, &jobs[k]);
    }
    for (int k = 0; k < NWRITERS; k++)
        pthread_join(th[k], NULL);
    readers_stop = 1;
    pthread_join(th[NWRITERS], NULL);
    for (int k = 0; k < NWRITERS; k++)
        t_check(jobs[k].failures == 0, "a thread's files, written while others write theirs, read back bit for bit",
                "thread %d: %d failures, first: %s", k, jobs[k].failures, jobs[k].what);
    t_check(jobs[NWRITERS].failures == 0 && jobs[NWRITERS].id > 0, "a file read over and over meanwhile reads the same",
            "%d failures in %d reads, first: %s", jobs[NWRITERS].failures, jobs[NWRITERS].id, jobs[NWRITERS].what);
}

/* --- frozen ----------------------------------------------------------------------------- */

/* Every dataset and attribute of group g of file a equals that of file b, bit for bit
 * (datasets read as bytes of their own type). */
static bool same_group(const char *a, const char *b, const char *g, int *compared)
{
    err_t e = {0};
    snap_entry *va = NULL, *vb = NULL;
    size_t na = 0, nb = 0;
    if (!t_check(snap_group_list(a, g, &va, &na, &e) == ERR_OK && snap_group_list(b, g, &vb, &nb, &e) == ERR_OK,
                 "the snapshot groups list", "%s", e.msg))
        return false;
    bool ok = t_check(na == nb, "the same members", "%s: %zu against %zu", g, na, nb);
    for (size_t k = 0; ok && k < na; k++) {
        char p[600];
        snprintf(p, sizeof p, "%s/%s", g, va[k].name);
        ok = t_check(!strcmp(va[k].name, vb[k].name) && va[k].group == vb[k].group && va[k].type == vb[k].type &&
                         va[k].len == vb[k].len,
                     "each member alike", "%s", p);
        if (!ok)
            break;
        if (va[k].group) {
            ok = same_group(a, b, p, compared);
            continue;
        }
        size_t size = va[k].type == SNAP_U8 ? 1 : va[k].type == SNAP_F32 ? 4 : 8;
        char *xa = malloc(va[k].len * size + 1), *xb = malloc(va[k].len * size + 1);
        ok = xa && xb && snap_read(a, p, va[k].type, xa, va[k].len, &e) == ERR_OK &&
             snap_read(b, p, vb[k].type, xb, vb[k].len, &e) == ERR_OK;
        ok = t_check(ok && memcmp(xa, xb, va[k].len * size) == 0, "each dataset bit for bit", "%s %s", p, e.msg);
        free(xa), free(xb);
        (*compared)++;
    }
    static const char *const attrs[] = {"step", "t", "tn", "V0"};
    for (int k = 0; ok && k < 4 && !strchr(g + strlen("snapshots/"), '/'); k++) {
        double x = 0, y = 0;
        bool read = snap_read_group_attr_f64(a, g, attrs[k], &x, &e) == ERR_OK &&
                    snap_read_group_attr_f64(b, g, attrs[k], &y, &e) == ERR_OK;
        ok = t_check(read && memcmp(&x, &y, sizeof x) == 0, "each attribute bit for bit", "%s %s: %.17g, %.17g %s", g,
                     attrs[k], x, y, e.msg);
    }
    free(va), free(vb);
    return ok;
}

static void frozen(void)
{
    scene_t s;
    material_props mp;
    lattice_t lat, lat2;
    prestress_t ps;
    err_t e = {0};
    const char *sets[] = {"lattice.a=3e-4"};
    if (!t_check(scene_load(&s, t_src("scenes/verify/coarse-case2.yaml"), sets, 1, &e) == ERR_OK, "scene", "%s",
                 e.msg) ||
        !plate_setup(&s, &mp, &lat, &ps))
        return;
    const char *dir = t_tmpdir("writer-frozen");
    step_state st, twin;
    bool ok = dir && t_check(lattice_create(&lat2, &s, &e) == ERR_OK, "a second lattice", "%s", e.msg);
    ok = ok && t_check(step_init(&st, &lat, &s, &mp, ps.T, ps.e, ps.ux, ps.uy, &e) == ERR_OK &&
                           step_init(&twin, &lat2, &s, &mp, ps.T, ps.e, ps.ux, ps.uy, &e) == ERR_OK,
                       "two states", "%s", e.msg);
    char pa[512], pb[512];
    snprintf(pa, sizeof pa, "%s/writer.h5", dir ? dir : ".");
    snprintf(pb, sizeof pb, "%s/loop.h5", dir ? dir : ".");
    snap_file *fa = NULL, *fb = NULL;
    ok = ok && t_check(snap_create(&fa, pa, &e) == ERR_OK && snap_create(&fb, pb, &e) == ERR_OK, "two files", "%s", e.msg);
    size_t nb = 0;
    series_rec rec;
    /* Into the breaking (the strike's cracks start within the first 100 steps here). */
    for (int k = 0; ok && k < 120; k++)
        ok = t_check(step_advance(&st, false, &rec, &nb, &e) == ERR_OK && step_advance(&twin, false, &rec, &nb, &e) == ERR_OK,
                     "120 steps", "%s", e.msg);
    writer *w = NULL;
    ok = ok && t_check(writer_start(&w, fa, pa, &mp, 1, &e) == ERR_OK, "the writer starts", "%s", e.msg);
    int64_t s1 = st.step, broke = 0;
    if (ok) {
        ok = t_check(writer_snapshot(w, &st, 1.25, false, 1, &e) == ERR_OK, "a snapshot handed over", "%s", e.msg);
        /* The state moves on at once: bonds broken by hand, and steps, while it is written. */
        for (size_t b = 0; ok && b < 3 * st.n && broke < 200; b += 97)
            if (lat.bond[b] == BOND_INTACT)
                step_break_bond(&st, b), broke++;
        for (int k = 0; ok && k < 15; k++) {
            ok = step_advance(&st, false, &rec, &nb, &e) == ERR_OK;
            broke += (int64_t)nb;
        }
        int64_t s2 = st.step;
        ok = ok && t_check(writer_snapshot(w, &st, 1.25, true, 2, &e) == ERR_OK, "a second snapshot right after", "%s", e.msg);
        for (int k = 0; ok && k < 5; k++) /* and on again */
            ok = step_advance(&st, false, &rec, &nb, &e) == ERR_OK;
        ok = ok && t_check(writer_drain(w, &e) == ERR_OK, "both written", "%s", e.msg);
        writer_stats ws;
        writer_stop(w, &ws);
        w = NULL;
        t_check(ws.snapshots == 2 && ws.copy_bytes == step_frozen_bytes(&st) && ws.seconds_busy > 0,
                "the writer's figures", "%lld snapshots, %zu B a copy (%.1f B a node), %d waits, busy %.4f s, copy %.5f s",
                (long long)ws.snapshots, ws.copy_bytes, (double)ws.copy_bytes / (double)st.n, (int)ws.waits,
                ws.seconds_busy, ws.seconds_copy);
        t_check(broke > 0, "the state changed its bonds while the first snapshot was written", "%lld bonds", (long long)broke);
        /* The twin, at the first step, written by this thread. */
        ok = t_check(step_snapshot(&twin, &mp, fb, pb, 1.25, &e) == ERR_OK, "the twin's snapshot", "%s", e.msg);
        ok = ok && t_check(snap_close(fa, &e) == ERR_OK, "the writer's file closes", "%s", e.msg);
        fa = NULL;
        ok = ok && t_check(snap_close(fb, &e) == ERR_OK, "the loop's file closes", "%s", e.msg);
        fb = NULL;
        char g[64];
        snprintf(g, sizeof g, "snapshots/%06lld", (long long)s1);
        int compared = 0;
        if (ok && same_group(pa, pb, g, &compared))
            t_check(compared >= 13, "the writer's snapshot is the state at its step, bit for bit", "%d datasets of %s",
                    compared, g);
        snap_info *si = NULL;
        size_t ns = 0;
        bool listed = snap_list(pa, &si, &ns, &e) == ERR_OK;
        t_check(listed && ns == 2 && si[0].step == s1 && si[1].step == s2, "both snapshots are in the file",
                "%zu (steps %lld and %lld) %s", ns, (long long)s1, (long long)s2, e.msg);
        free(si);
    }
    writer_stop(w, NULL);
    snap_close(fa, &e);
    snap_close(fb, &e);
    step_free(&st);
    step_free(&twin);
    lattice_destroy(&lat2);
    prestress_free(&ps);
    lattice_destroy(&lat);
}

/* --- failure ---------------------------------------------------------------------------- */

static void failure(void)
{
    scene_t s;
    material_props mp;
    lattice_t lat;
    prestress_t ps;
    err_t e = {0};
    const char *sets[] = {"lattice.a=6e-4"};
    if (!t_check(scene_load(&s, t_src("scenes/verify/coarse-case2.yaml"), sets, 1, &e) == ERR_OK, "scene", "%s",
                 e.msg) ||
        !plate_setup(&s, &mp, &lat, &ps))
        return;
    const char *dir = t_tmpdir("writer-failure");
    step_state st;
    char path[512];
    snprintf(path, sizeof path, "%s/run.h5", dir ? dir : ".");
    snap_file *f = NULL;
    double one = 1;
    /* "snapshots" a dataset: no snapshot group can be made under it. */
    bool ok = dir && t_check(step_init(&st, &lat, &s, &mp, ps.T, ps.e, ps.ux, ps.uy, &e) == ERR_OK, "a state", "%s", e.msg);
    ok = ok && t_check(snap_create(&f, path, &e) == ERR_OK && snap_write(f, "snapshots", SNAP_F64, &one, 1, false, &e) == ERR_OK,
                       "a file whose snapshots cannot be written", "%s", e.msg);
    writer *w = NULL;
    ok = ok && t_check(writer_start(&w, f, path, &mp, 1, &e) == ERR_OK, "the writer starts", "%s", e.msg);
    if (ok) {
        break_rec rows[10];
        for (int k = 0; k < 10; k++)
            rows[k] = (break_rec){.bond = k, .step = k};
        err_code r1 = writer_breaks(w, rows, 10, &e), r2 = writer_snapshot(w, &st, 0, false, 1, &e);
        t_check(r1 == ERR_OK && r2 == ERR_OK, "rows and a snapshot queued", "%s", e.msg);
        err_t e1 = {0}, e2 = {0}, e3 = {0};
        err_code d = writer_drain(w, &e1);
        err_code later = writer_breaks(w, rows, 10, &e2), st2 = writer_status(w, &e3);
        t_check(d == ERR_HDF5 && strstr(e1.msg, "snapshots/000000"), "the failed snapshot comes back from the drain",
                "%s: %s", err_name(d), e1.msg);
        t_check(later == d && st2 == d && !strcmp(e2.msg, e1.msg) && !strcmp(e3.msg, e1.msg),
                "and from every later call, with its message", "%s, %s: %s", err_name(later), err_name(st2), e2.msg);
        writer_stop(w, NULL);
        ok = t_check(snap_close(f, &e) == ERR_OK, "the file closes", "%s", e.msg);
        f = NULL;
        break_rec *b = NULL;
        size_t n = 0;
        bool read = ok && snap_read_breaks(path, &b, &n, &e) == ERR_OK;
        t_check(read && n == 10 && memcmp(b, rows, sizeof rows) == 0, "the rows queued before the failure are in the file",
                "%zu rows %s", n, e.msg);
        free(b);
    }
    snap_close(f, &e);
    step_free(&st);
    prestress_free(&ps);
    lattice_destroy(&lat);
}

/* --- lock ------------------------------------------------------------------------------ */

static char source[1 << 18];

static void lock(void)
{
    source[0] = 0;
    t_read_src("src/snap.c", source, sizeof source);
    static const char *const free_of_hdf5[] = {"snap_unit", "snap_apply_bond_state"};
    int functions = 0, unlocked = 0;
    char first[128] = "";
    /* An exported definition: a line starting with a return type and "snap_", a body
     * opening on its own line after the parameters. */
    for (const char *l = source; *l;) {
        const char *end = strchr(l, '\n');
        size_t n = end ? (size_t)(end - l) : strlen(l);
        const char *name = NULL;
        if (!strncmp(l, "err_code snap_", 14))
            name = l + 9;
        else if (!strncmp(l, "void snap_", 10))
            name = l + 5;
        else if (!strncmp(l, "const char *snap_", 17))
            name = l + 12;
        const char *body = name ? strstr(l, ")\n{\n") : NULL;
        const char *semi = name ? strchr(l, ';') : NULL;
        if (name && body && (!semi || semi > body)) {
            char fn[128];
            size_t k = 0;
            while (k + 1 < sizeof fn && (name[k] == '_' || (name[k] >= 'a' && name[k] <= 'z') || (name[k] >= '0' && name[k] <= '9')))
                fn[k] = name[k], k++;
            fn[k] = 0;
            bool exempt = !strcmp(fn, free_of_hdf5[0]) || !strcmp(fn, free_of_hdf5[1]);
            functions++;
            if (!exempt && strncmp(body + 4, "    SNAP_LOCK;", 14) != 0 && !unlocked++)
                snprintf(first, sizeof first, "%s", fn);
        }
        l += n + (end ? 1 : 0);
    }
    t_check(functions >= 40, "src/snap.c's exported functions are found", "%d", functions);
    t_check(unlocked == 0, "every exported function of src/snap.c that enters HDF5 holds the lock",
            "%d without it, the first %s", unlocked, first);
}

int main(int argc, char **argv)
{
    static const t_case cases[] = {{"threads", threads}, {"frozen", frozen}, {"failure", failure}, {"lock", lock}};
    return t_main(argc, argv, cases, 4);
}
