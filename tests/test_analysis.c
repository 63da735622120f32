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

/* The analysis of the first nb records of br (in memory) and of in's file, read 1, 2 and 5
 * records at a time (steps of three breaks cut across slabs), is the analysis of the log read
 * whole, to the bit: the crack net, the counts through time, the tip tracks and speeds. */
static void check_slabs(const analysis_input *in, break_rec *br, size_t nb)
{
    analysis_input m = *in; /* the same lattice and scene, the log in memory */
    m.breaks = br;
    m.nbreaks = nb;
    const analysis_input *src[2] = {&m, in};
    for (int w = 0; w < 2; w++) {
        analysis_opts o = {.min_fragment_area = 1e-9, .micro_max = 0.3e-3, .no_pattern = true,
                           .break_slab = src[w]->nbreaks};
        analysis_t ref;
        err_t e;
        err_code rc = analysis_run(src[w], &o, &ref, &e);
        t_check(rc == ERR_OK && ref.net.n == src[w]->nbreaks && ref.tips.ntracks > 0,
                "slabs: the whole log analyses", "%s", rc ? e.msg : "ok");
        if (rc)
            continue;
        const size_t slabs[3] = {1, 2, 5};
        for (int s = 0; s < 3; s++) {
            o.break_slab = slabs[s];
            analysis_t a;
            rc = analysis_run(src[w], &o, &a, &e);
            bool same = rc == ERR_OK && a.net.n == ref.net.n && a.net.nchains == ref.net.nchains &&
                        !memcmp(a.net.s, ref.net.s, a.net.n * sizeof *a.net.s) &&
                        !memcmp(a.net.chain, ref.net.chain, a.net.n * sizeof *a.net.chain) &&
                        !memcmp(a.net.t, ref.net.t, a.net.n * sizeof *a.net.t) && a.nhist == ref.nhist &&
                        !memcmp(a.hist_tn, ref.hist_tn, a.nhist * sizeof *a.hist_tn) &&
                        !memcmp(a.hist_all, ref.hist_all, a.nhist * sizeof *a.hist_all) &&
                        a.tips.ntracks == ref.tips.ntracks && a.tip_points == ref.tip_points &&
                        a.ntip == ref.ntip && !memcmp(&a.tip_median, &ref.tip_median, sizeof a.tip_median) &&
                        !memcmp(&a.t_last_break, &ref.t_last_break, sizeof a.t_last_break);
            for (size_t k = 0; same && k < a.tips.ntracks; k++) {
                const tip_track *p = &a.tips.tr[k], *q = &ref.tips.tr[k];
                same = p->nadv == q->nadv && p->parent == q->parent && p->bonds == q->bonds &&
                       !memcmp(p->ad, q->ad, p->nadv * sizeof *p->ad) &&
                       !memcmp(p->astep, q->astep, p->nadv * sizeof *p->astep);
            }
            for (size_t k = 0; same && k < a.ntip; k++)
                same = a.n_tip_sp[k] == ref.n_tip_sp[k] &&
                       !memcmp(a.tip_sp[k], ref.tip_sp[k], a.n_tip_sp[k] * sizeof *a.tip_sp[k]);
            t_check(same, "slabs: the log read a slab at a time gives the whole log's analysis to the bit",
                    "%s, slab %zu: %s", w ? "file" : "memory", slabs[s], rc ? e.msg : "ok");
            if (!rc)
                analysis_free(&a);
        }
        analysis_free(&ref);
    }
}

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
        /* the whole crack, three breaks a step */
        for (size_t k = 0; k < nb; k++) {
            br[k].step = 2 * (int64_t)(k / 3);
            br[k].t = (double)br[k].step * 1e-8;
            br[k].tn = br[k].t * 1e3;
        }
        check_slabs(&in, br, nb);
        analysis_input_free(&in);
    }
    lattice_destroy(&lat);
    return t_done();
}
