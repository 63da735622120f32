/* test_analysis.c: a run interrupted half way (its break log stops) still analyses. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "analysis.h"
#include "holed_plate.h"
#include "result.h"
#include "testlib.h"

static const char scene_text[] = "scene:\n  name: interrupted\nplate:\n  shape: square\n  size: 4.0e-3\n"
                                 "lattice:\n  a: 1.0e-4\n";

int main(void)
{
    char dir[512], path[600];
    snprintf(dir, sizeof dir, "%s/test_analysis_run", RUPERT_BINARY_DIR);
    snprintf(path, sizeof path, "%s/run.h5", dir);
    mkdir(dir, 0777);
    unlink(path);
    err_t e;
    scene_t s;
    err_code rc = scene_load_text(&s, scene_text, strlen(scene_text), "test", NULL, 0, &e);
    t_check(rc == ERR_OK, "interrupted run: the test scene loads", "%s", rc ? e.msg : "");
    if (rc)
        return t_done();
    lattice_t lat;
    lattice_create(&lat, &s, &e);
    t_drill(&lat, 0.3e-3);
    /* a straight crack from the hole along y = h/2; the log holds its first half only */
    size_t nb = 0;
    break_rec br[64];
    for (size_t b = 0; b < 3 * lat.n && nb < 64; b++) {
        if (lat.bond[b] != BOND_INTACT)
            continue;
        size_t i, j;
        lattice_bond_nodes(&lat, b, &i, &j);
        double ym = 0.5 * (lat.y[i] + lat.y[j]), xm = 0.5 * (lat.x[i] + lat.x[j]);
        if (fabs(ym - 0.5 * lat.h) < 1e-9 && lat.y[i] != lat.y[j] && xm > 0 && xm < 1.9e-3) {
            memset(&br[nb], 0, sizeof br[nb]);
            br[nb].bond = (int64_t)b;
            br[nb].i = (int64_t)i, br[nb].j = (int64_t)j;
            nb++;
        }
    }
    for (size_t k = 0; k < nb; k++) { /* bond ids rise with x along one pair of rows */
        br[k].step = 2 * (int64_t)k;
        br[k].t = (double)br[k].step * 1e-8;
        br[k].tn = br[k].t * 1e3;
    }
    size_t half = nb / 2;
    char *yaml = NULL;
    snap_file *f = NULL;
    rc = snap_create(&f, path, &e);
    if (!rc)
        rc = snap_attr_str(f, "scene_yaml", scene_text, &e);
    if (!rc)
        rc = snap_write_lattice(f, &lat, &e);
    if (!rc)
        rc = snap_append_breaks(f, br, half, &e);
    if (!rc)
        rc = snap_append_series(f, NULL, 0, &e);
    snap_close(f, &e);
    t_check(rc == ERR_OK, "interrupted run: the truncated run.h5 is written", "%s", rc ? e.msg : "");
    free(yaml);

    analysis_input in;
    analysis_t a;
    rc = analysis_load(dir, &in, &e);
    t_check(rc == ERR_OK && in.nbreaks == half, "interrupted run: loads with the half log",
            "%s, %zu breaks", rc ? e.msg : "ok", rc ? 0 : in.nbreaks);
    if (!rc) {
        analysis_opts o = {.min_fragment_area = 1e-9, .micro_max = 0.3e-3}; /* 15 bonds = 0.75 mm */
        rc = analysis_run(&in, &o, &a, &e);
        t_check(rc == ERR_OK && a.nbreaks == half && a.net.n == half && a.frag.count == 1 &&
                    a.net.primary == 1,
                "interrupted run: analyses (one piece, one primary crack of the logged bonds)",
                "%s: %zu broken, %zu fragments, %zu primary", rc ? e.msg : "ok", rc ? 0 : a.net.n,
                rc ? 0 : a.frag.count, rc ? 0 : a.net.primary);
        if (!rc) {
            char out[700];
            snprintf(out, sizeof out, "%s/analysis", dir);
            rc = analysis_write(&a, &in, out, dir, &e);
            result_t js;
            err_t ej = {0};
            result_open(&js, dir, &ej);
            double v = result_num(&js, "analysis.primary_cracks");
            t_check(rc == ERR_OK && v == 1, "interrupted run: CSV, HDF5 and summary.json analysis section written",
                    "%s, primary_cracks %g", rc ? e.msg : ej.code ? ej.msg : "ok", v);
            result_close(&js);
            analysis_free(&a);
        }
        analysis_input_free(&in);
    }
    lattice_destroy(&lat);
    return t_done();
}
