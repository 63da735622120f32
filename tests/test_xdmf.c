/* test_xdmf.c: a run writes run.xmf and static.xmf beside its HDF5 files, its analysis
 * analysis.xmf beside analysis.h5, and ParaView's pvpython opens each with each XDMF reader
 * (XDMFReader, Xdmf3ReaderS, Xdmf3ReaderT): every node as a point at its position, every
 * snapshot as a time step, the documented fields as point arrays equal to the HDF5 datasets
 * bit for bit; every table with positions as a grid of its rows (tests/xdmf_paraview.py). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "analysis.h"
#include "run.h"
#include "scene.h"
#include "snap.h"
#include "testlib.h"

/* The node fields of a snapshot and of static.h5 as docs/output.md lists them, sorted. */
static const char *const SNAP_FIELDS = "sigma_angle,sigma_max,sigma_min,ux,uy,vx,vy";
static const char *const STATIC_FIELDS =
    "T_star,eigenstrain,sigma_angle,sigma_max,sigma_min,sxx,sxy,syy,ux,uy";

/* One reader on both sidecars: checks each line that xdmf_paraview.py prints. */
static void open_with(const char *reader, const char *dir, size_t nodes, size_t nsnap)
{
    char cmd[2048];
    snprintf(cmd, sizeof cmd,
             "pvpython --force-offscreen-rendering %s %s %s/run.xmf %s/static.xmf 2>&1",
             t_src("tests/xdmf_paraview.py"), reader, dir, dir);
    FILE *p = popen(cmd, "r");
    if (!t_check(p != NULL, "pvpython starts", "%s", cmd))
        return;
    char line[4096];
    int seen = 0;
    while (fgets(line, sizeof line, p)) {
        char rd[64], file[64], names[2048], pos[16];
        long pts, cells, times, arrays, match;
        if (sscanf(line, "%63s %63s points %ld cells %ld times %ld arrays %ld %2047s match %ld positions %15s",
                   rd, file, &pts, &cells, &times, &arrays, names, &match, pos) != 9 || strcmp(rd, reader))
            continue;
        fputs(line, stdout);
        bool run = !strcmp(file, "run.xmf");
        const char *want = run ? SNAP_FIELDS : STATIC_FIELDS;
        char prop[256];
        snprintf(prop, sizeof prop, "%s opens %s: every node a point at its position, %s", reader, file,
                 run ? "every snapshot a time step" : "no time steps");
        t_check(pts == (long)nodes && cells == (long)nodes && !strcmp(pos, "same") &&
                    times == (run ? (long)nsnap : 0),
                prop, "%ld points, %ld cells (%zu nodes), positions %s, %ld time steps (%zu snapshots)", pts,
                cells, nodes, pos, times, run ? nsnap : (size_t)0);
        snprintf(prop, sizeof prop, "%s opens %s: the documented fields, equal to the HDF5 datasets bit for bit",
                 reader, file);
        t_check(!strcmp(names, want) && match == arrays, prop, "%ld arrays %s (expected %s), %ld equal", arrays,
                names, want, match);
        seen++;
    }
    int st = pclose(p);
    char prop[128];
    snprintf(prop, sizeof prop, "%s loads run.xmf and static.xmf without a crash", reader);
    t_check(st == 0 && seen == 2, prop, "pvpython exit status %d, %d of 2 files reported", st, seen);
}

/* One reader on analysis.xmf: every table with positions a grid, each row a point (and a
 * vertex cell) at its xy_mm, every column an array equal to its dataset. */
static void open_analysis(const char *reader, const char *dir, size_t rows)
{
    char cmd[2048];
    snprintf(cmd, sizeof cmd, "pvpython --force-offscreen-rendering %s %s %s/analysis/analysis.xmf 2>&1",
             t_src("tests/xdmf_paraview.py"), reader, dir);
    FILE *p = popen(cmd, "r");
    if (!t_check(p != NULL, "pvpython starts", "%s", cmd))
        return;
    char line[4096];
    int seen = 0;
    while (fgets(line, sizeof line, p)) {
        char rd[64], file[64], names[2048], pos[16];
        long pts, cells, times, arrays, match, got, want, attrs;
        if (sscanf(line, "%63s %63s points %ld cells %ld times %ld arrays %ld %2047s match %ld positions %15s grids %ld of %ld attributes %ld",
                   rd, file, &pts, &cells, &times, &arrays, names, &match, pos, &got, &want, &attrs) != 12 ||
            strcmp(rd, reader))
            continue;
        fputs(line, stdout);
        char prop[256];
        snprintf(prop, sizeof prop, "%s opens analysis.xmf: the six tables with positions, every row a point and a cell at its place",
                 reader);
        t_check(got == 6 && want == 6 && pts == (long)rows && cells == (long)rows && !strcmp(pos, "same") &&
                    !strcmp(names, "branch_points,crack_bonds,fig7_crack_path,fig7_sequence,fragments,micro_branches"),
                prop, "%ld of %ld grids (%s), %ld points, %ld cells (%zu rows), positions %s", got, want, names, pts, cells,
                rows, pos);
        snprintf(prop, sizeof prop, "%s opens analysis.xmf: every column an array, equal to its dataset bit for bit",
                 reader);
        t_check(arrays == attrs && match == attrs && attrs > 40, prop, "%ld arrays, %ld equal, %ld named", arrays, match,
                attrs);
        seen++;
    }
    int st = pclose(p);
    char prop[128];
    snprintf(prop, sizeof prop, "%s loads analysis.xmf without a crash", reader);
    t_check(st == 0 && seen == 1, prop, "pvpython exit status %d, %d of 1 file reported", st, seen);
}

/* The rows of the tables of analysis.h5 that have positions (an xy_mm view). */
static size_t position_rows(const char *h5)
{
    snap_entry *g = NULL;
    size_t ng = 0, rows = 0;
    err_t e = {0};
    if (snap_group_list(h5, "", &g, &ng, &e))
        return 0;
    for (size_t k = 0; k < ng; k++) {
        snap_entry *v = NULL;
        size_t nv = 0;
        if (!g[k].group || snap_group_list(h5, g[k].name, &v, &nv, &e))
            continue;
        for (size_t q = 0; q < nv; q++)
            if (!strcmp(v[q].name, "xy_mm") && v[q].rank == 2 && v[q].cols == 2)
                rows += v[q].len;
        free(v);
    }
    free(g);
    return rows;
}

int main(void)
{
    if (!t_have_tool("pvpython", "pvpython --version", "the ParaView checks of the XDMF sidecars")) {
        /* Outside CI nothing else is checked here, and ctest reports the test as skipped
         * (77), not passed; under CI the missing tool was a failed check. */
        return t_done() ? 1 : 77;
    }
    t_have_tool("h5py", "/usr/bin/python3 -c 'import h5py'", "the ParaView checks of the XDMF sidecars");
    const char *sets[] = {"lattice.a=4e-4", "render=false", "analysis=false"};
    scene_t s;
    err_t e = {0};
    if (!t_check(scene_load(&s, t_src("scenes/case2.yaml"), sets, 3, &e) == ERR_OK, "the coarse case 2 loads",
                 "%s", e.msg))
        return t_done();
    char dir[] = "/tmp/rupert-xdmf-XXXXXX";
    if (!t_check(mkdtemp(dir) != NULL, "a scratch folder", "%s", dir))
        return t_done();
    char *yaml = scene_yaml_text(&s); /* what rupert run stores, and the analysis reads back */
    run_opts o = {.out_dir = dir, .scene_yaml = yaml};
    run_result r;
    err_code rc = run_scene(&s, &o, &r, &e);
    t_check(rc == ERR_OK, "the coarse case 2 runs", "%s", rc ? e.msg : "ok");
    char run_xmf[512], static_xmf[512], run_h5[512];
    snprintf(run_xmf, sizeof run_xmf, "%s/run.xmf", dir);
    snprintf(static_xmf, sizeof static_xmf, "%s/static.xmf", dir);
    snprintf(run_h5, sizeof run_h5, "%s/run.h5", dir);
    t_check(access(run_xmf, R_OK) == 0 && access(static_xmf, R_OK) == 0,
            "the run writes run.xmf and static.xmf beside run.h5 and static.h5", "%s", dir);
    snap_info *si = NULL;
    size_t nsnap = 0;
    snap_list(run_h5, &si, &nsnap, &e);
    free(si);
    t_check(nsnap == 4, "run.h5 holds the scene's 4 snapshots", "%zu", nsnap);
    if (rc == ERR_OK) {
        open_with("XDMFReader", dir, r.nodes, nsnap);
        open_with("Xdmf3ReaderS", dir, r.nodes, nsnap);
        open_with("Xdmf3ReaderT", dir, r.nodes, nsnap);
    }
    /* the analysis of the run, and its sidecar */
    analysis_input in;
    analysis_t a;
    analysis_opts ao = {0};
    char adir[600], axmf[700], ah5[700];
    snprintf(adir, sizeof adir, "%s/analysis", dir);
    snprintf(axmf, sizeof axmf, "%s/analysis.xmf", adir);
    snprintf(ah5, sizeof ah5, "%s/analysis.h5", adir);
    rc = rc ? rc : analysis_load(dir, &in, &e);
    if (rc == ERR_OK) {
        if ((rc = analysis_run(&in, &ao, &a, &e)) == ERR_OK) {
            rc = analysis_write(&a, &in, adir, NULL, &e);
            analysis_free(&a);
        }
        analysis_input_free(&in);
    }
    t_check(rc == ERR_OK && access(axmf, R_OK) == 0, "the analysis writes analysis.xmf beside analysis.h5", "%s",
            rc ? e.msg : axmf);
    if (rc == ERR_OK) {
        size_t rows = position_rows(ah5);
        open_analysis("XDMFReader", dir, rows);
        open_analysis("Xdmf3ReaderS", dir, rows);
        open_analysis("Xdmf3ReaderT", dir, rows);
    }
    run_result_free(&r);
    free(yaml);
    char rm[600];
    snprintf(rm, sizeof rm, "rm -rf '%s'", dir);
    if (system(rm) != 0)
        printf("note: could not remove %s\n", dir);
    return t_done();
}
