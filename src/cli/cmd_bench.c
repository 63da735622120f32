/* cmd_bench.c: `rupert bench static|step|render|strip|griffith`: timings with medians, and the
 * full-size Griffith table, not tests. */
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>
#include <unistd.h>

#include "clock.h"
#include "cli.h"
#include "frames.h"
#include "griffith.h"
#include "lattice.h"
#include "prestress.h"
#include "render.h"
#include "restart.h"
#include "result.h"
#include "scene.h"
#include "step.h"

static long peak_rss_kb(void)
{
    struct rusage ru;
    getrusage(RUSAGE_SELF, &ru);
    return ru.ru_maxrss;
}

static int cmp_d(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median(double *v, int n)
{
    qsort(v, (size_t)n, sizeof *v, cmp_d);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/* The load average and how OpenMP threads wait, printed with every benchmark: on a shared
 * machine the rates mean little without them. */
static void print_load(void)
{
    double la[3] = {NAN, NAN, NAN};
    FILE *f = fopen("/proc/loadavg", "r");
    if (f) {
        if (fscanf(f, "%lf %lf %lf", &la[0], &la[1], &la[2]) != 3)
            la[0] = la[1] = la[2] = NAN;
        fclose(f);
    }
    const char *sc = getenv("GOMP_SPINCOUNT"), *wp = getenv("OMP_WAIT_POLICY");
    printf("  load average %.2f %.2f %.2f (1, 5, 15 min) on %ld cores; OpenMP waits: %s%s%s%s\n", la[0], la[1],
           la[2], sysconf(_SC_NPROCESSORS_ONLN), sc ? "GOMP_SPINCOUNT=" : "", sc ? sc : "",
           wp ? " OMP_WAIT_POLICY=" : "", wp ? wp : (sc ? "" : "libgomp's default spin"));
}

static const char help[] =
    "usage: rupert bench static|step|render|griffith|strip [--scene FILE] [--set KEY=VALUE]... [--repeat N]\n"
    "                    [--steps N] [--size WxH] [--preset X264_PRESET] [--quick] [--whole]\n"
    "                    [--restart FILE[:STEP]]\n"
    "\n"
    "  static  the static stage of case 2 (417,094 nodes) to relative residual 1e-10:\n"
    "          seconds, iterations, peak memory (median of --repeat runs, default 3)\n"
    "  step    the dynamic stage of case 2 (prestress, drive and fracture on) for --steps\n"
    "          steps (default 200) with 1 and 2 threads: million node-steps per second,\n"
    "          parallel efficiency, bytes per node; --whole: then, in --repeat pairs per\n"
    "          thread count, one such measurement and right after it the whole main job\n"
    "          (rupert run scenes/case2.yaml: 800 steps with its breaking, frames and\n"
    "          snapshots) in a child process: its dynamic stage's rate against the step's,\n"
    "          the median of the pairs' ratios (target >= 0.85), and its peak bytes per node;\n"
    "          --restart FILE[:STEP]: then, in --repeat pairs per thread count, the same steps\n"
    "          from the strike and from the restart point at STEP of FILE (a run.h5 of the\n"
    "          scene's physics; its last without STEP), e.g. a late snapshot of the main job,\n"
    "          the cracked plate: the median of the pairs' ratios of the cracked step's rate\n"
    "          to the intact one's\n"
    "  render  a 1920x1080 frame (--size, e.g. 1280x720 as case 2 streams) of the case-2\n"
    "          plate with 100,000 broken bonds, fronts and labels: wall time and its parts,\n"
    "          the PNG frame file, and MP4 encoding of 120 frames (wall and CPU; --preset\n"
    "          picks libx264's preset, default ultrafast as the stream uses)\n"
    "          (the whole stream against a run without frames: bench/stream.sh)\n"
    "  strip   dynamic fracture in a strip 20 mm wide and 120 mm long at a = 0.1 mm (278,632\n"
    "          nodes) under fixed grips, G / G_c from 0.8 to 4: crack speed against\n"
    "          c_r (1 - G_c / G), branching, energy per unit crack (docs/validation.md)\n"
    "  griffith the Griffith table (docs/model.md 5a): a square glass plate of width 10 c\n"
    "          with a centre flaw of half-length c, K_Ic 0.75 MPa sqrt(m), gripped top and\n"
    "          bottom, c/a = 10, 20, 40, 80, flaws at 0, 15 and 30 degrees to the rows, each\n"
    "          K the mean over 16 placements of the flaw in the lattice cell (8 at c/a 80;\n"
    "          along the rows 4 and 2), run in parallel, per tip and per flaw, with its\n"
    "          spread; the fit K_inf + B sqrt(a/c) per direction; slopes of sigma_c against\n"
    "          c, the measured C; then K against c/W, and at three\n"
    "          spacings (--quick: c/a 10 and 20, 4 placements)\n"
    "Targets (2-core machine): static < 3 s and < 300 MB; step >= 65 M (1 thread) and\n"
    ">= 120 M (2 threads) node-steps/s, <= 300 B/node; render <= 40 ms/frame, >= 60 fps.\n";

/* CPU seconds of the process (every thread's): on a shared machine wall time also counts
 * the other jobs' time slices. */
static double cpu_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* One measurement of `bench step`: `steps` steps of a fresh dynamic stage after 5 warm-up
 * steps on th threads, node-steps per second; *bytes_node gets the state's bytes per node,
 * *cpu_rate (unless NULL) the CPU-time rate, th x node-steps per CPU second of the process. */
static err_code step_rate(const scene_t *s, const material_props *mp, const prestress_t *ps, int th, int steps,
                          const char *rh5, int64_t rstep, double *rate, double *cpu_rate, size_t *bytes_node,
                          err_t *e)
{
    omp_set_num_threads(th);
    lattice_t l2;
    err_code rc = lattice_create(&l2, s, e);
    if (rc)
        return rc;
    step_state st;
    if ((rc = step_init(&st, &l2, s, mp, ps->T, ps->e, ps->ux, ps->uy, e))) {
        lattice_destroy(&l2);
        return rc;
    }
    if (rh5 && (rc = step_load(&st, rh5, rstep, e))) {
        step_free(&st);
        lattice_destroy(&l2);
        return rc;
    }
    series_rec rec;
    size_t nb;
    for (int q = 0; q < 5 && !rc; q++)
        rc = step_advance(&st, false, &rec, &nb, e);
    double t0 = clock_seconds(), c0 = cpu_seconds();
    for (int q = 0; q < steps && !rc; q++)
        rc = step_advance(&st, q % 10 == 0, &rec, &nb, e);
    *rate = (double)steps * (double)l2.n / (clock_seconds() - t0);
    if (cpu_rate)
        *cpu_rate = (double)steps * (double)l2.n * th / (cpu_seconds() - c0);
    *bytes_node = step_state_bytes(&st) / l2.n;
    step_free(&st);
    lattice_destroy(&l2);
    return rc;
}

/* `bench step --whole`: pairs of a `bench step` measurement and, right after it, the whole
 * main job (the README's command, frames and snapshots on) in a child process on the same
 * threads; the ratio of the run's dynamic-stage rate (summary.json) to the step's, per pair,
 * so that other jobs on a shared machine load both halves of a pair alike. */
static int bench_whole(const scene_t *s, const material_props *mp, const prestress_t *ps, const char *scene,
                       int maxt, int repeat, int steps)
{
    char exe[1024], tmpl[] = "/tmp/rupert-bench-XXXXXX", job[1100];
    ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (n <= 0 || !mkdtemp(tmpl)) {
        fprintf(stderr, "rupert: error[ERR_IO]: bench step --whole: cannot find the executable or make a "
                        "temporary folder\n");
        return 1;
    }
    exe[n] = 0;
    snprintf(job, sizeof job, "%s/scenes/case2.yaml", RUPERT_SOURCE_DIR);
    if (scene)
        printf("  (--scene %s sets the step measurement; the whole run is the main job, %s)\n", scene, job);
    int nrep = repeat > 16 ? 16 : repeat, status = 0;
    printf("  whole run (%s, frames and snapshots on) against bench step (%d steps), in pairs:\n", job, steps);
    for (int th = 1; th <= maxt && !status; th++) {
        double ratio[16], whole_rate[16], step_r[16], bpn = 0;
        for (int k = 0; k < nrep; k++) {
            err_t e = {0};
            size_t bytes;
            if (step_rate(s, mp, ps, th, steps, NULL, 0, &step_r[k], NULL, &bytes, &e)) {
                cli_print_error(&e);
                status = 1;
                break;
            }
            char cmd[4096], dir[1100];
            snprintf(dir, sizeof dir, "%s/run%d-%d", tmpl, th, k);
            snprintf(cmd, sizeof cmd, "'%s' run '%s' --out '%s' --threads %d -q > /dev/null 2>&1", exe, job, dir, th);
            result_t js = {0};
            bool ran = system(cmd) == 0 && result_open(&js, dir, &e) == ERR_OK;
            double v = result_num(&js, "dynamic.node_steps_per_second");
            bpn = result_num(&js, "memory.peak_bytes_per_node");
            result_close(&js);
            if (!ran || !(v > 0) || isnan(bpn)) {
                fprintf(stderr, "rupert: error[ERR_IO]: bench step --whole: the run into %s failed\n", dir);
                status = 1;
                break;
            }
            whole_rate[k] = v, ratio[k] = v / step_r[k];
            printf("    %d thread%s, pair %d: bench step %.1f M, whole run %.1f M node-steps/s, ratio %.3f\n", th,
                   th > 1 ? "s" : " ", k + 1, step_r[k] * 1e-6, v * 1e-6, ratio[k]);
            fflush(stdout);
        }
        if (status)
            break;
        double r = median(ratio, nrep), w = median(whole_rate, nrep), b = median(step_r, nrep);
        printf("  %d thread%s: whole run %.1f M against bench step %.1f M node-steps/s (medians of %d), median "
               "ratio %.3f (target >= 0.85); the run's peak %.0f bytes/node\n",
               th, th > 1 ? "s" : " ", w * 1e-6, b * 1e-6, nrep, r, bpn);
    }
    print_load();
    char rm[1100];
    snprintf(rm, sizeof rm, "rm -rf '%s'", tmpl);
    if (system(rm) != 0)
        fprintf(stderr, "rupert: warning: could not remove %s\n", tmpl);
    return status;
}

/* `bench step --restart FILE:STEP`: pairs of the step's rate from the strike and, right
 * after it, from the restart point (the same steps, the same threads), and the ratio of the
 * second to the first per pair, so that other jobs on a shared machine load both alike. */
static int bench_cracked(const scene_t *s, const material_props *mp, const prestress_t *ps, const char *rh5,
                         int64_t rstep, int maxt, int repeat, int steps)
{
    int nrep = repeat > 16 ? 16 : repeat;
    printf("  the step from the strike against the step from %s at step %lld (%d steps each), in pairs:\n", rh5,
           (long long)rstep, steps);
    for (int th = 1; th <= maxt; th++) {
        double ratio[16], intact[16], cracked[16], cratio[16];
        for (int k = 0; k < nrep; k++) {
            err_t e = {0};
            size_t bytes;
            double ci, cc;
            if (step_rate(s, mp, ps, th, steps, NULL, 0, &intact[k], &ci, &bytes, &e) ||
                step_rate(s, mp, ps, th, steps, rh5, rstep, &cracked[k], &cc, &bytes, &e)) {
                cli_print_error(&e);
                return 1;
            }
            ratio[k] = cracked[k] / intact[k], cratio[k] = cc / ci;
            printf("    %d thread%s, pair %d: from the strike %.1f M, from the restart point %.1f M node-steps/s, "
                   "ratio %.3f (CPU-time rates %.1f M, %.1f M, ratio %.3f)\n", th, th > 1 ? "s" : " ", k + 1,
                   intact[k] * 1e-6, cracked[k] * 1e-6, ratio[k], ci * 1e-6, cc * 1e-6, cratio[k]);
            fflush(stdout);
        }
        double r = median(ratio, nrep), a = median(intact, nrep), c = median(cracked, nrep);
        printf("  %d thread%s: from the restart point %.1f M against from the strike %.1f M node-steps/s (medians "
               "of %d), median ratio %.3f, of the CPU-time rates %.3f\n", th, th > 1 ? "s" : " ", c * 1e-6, a * 1e-6,
               nrep, r, median(cratio, nrep));
    }
    print_load();
    return 0;
}

/* The Griffith table (docs/model.md §5a): K over placements of the flaw centre in the
 * lattice cell, per direction and c/a at a fixed c/W, per tip and per flaw; the fit of the
 * tip's near-field correction K_inf + B sqrt(a/c); the slopes; the measured C; then the width
 * correction's error against c/W, and the spacing's absence at fixed c/a and c/W. */
static int bench_griffith(bool quick)
{
    static const double ca[] = {10, 20, 40, 80}, angle[] = {0, 15, 30};
    enum { NC = 4, NA = 3 };
    const double a = 1e-4, K_Ic = 0.75e6, cW = 0.1;
    int nc = quick ? 2 : NC, np = quick ? 4 : 16, np80 = 8;
    static griffith_mean m[NA][NC];
    double t0 = clock_seconds();
    material_props mp;
    {
        scene_t s;
        scene_defaults(&s);
        err_t e = {0};
        if (material_derive(&s.material, &mp, &e)) {
            cli_print_error(&e);
            return 1;
        }
    }
    printf("bench griffith: glass, K_Ic %.2f MPa sqrt(m), C = %.4f in the threshold; a square plate of width "
           "W = c / %.2g with a centre flaw of half-length c,\ngrips uy = +-d on top and bottom; K = sigma_c "
           "sqrt(pi c) F, F = sqrt(sec(pi c / W)) = %.4f (Feddersen; Tada, Paris and Irwin 2000);\neach K the "
           "mean over %d placements of the flaw centre in the lattice cell%s: per tip (each tip alone, 2 per "
           "placement) and per flaw (the weaker tip, the plate's strength); min and max beside them\n\n",
           K_Ic * 1e-6, TOUGHNESS_C, cW, griffith_F(cW), np,
           quick ? "" : " off the rows (8 at c/a = 80; along the rows 4 and 2, where K does not depend on it)");
    printf("| angle to rows | c/a | W/a | nodes | placements | sigma_c per tip (MPa, a = %.2g mm) | K / K_Ic per tip "
           "| min | max | K / K_Ic per flaw | min | max | tip share | s (summed) |\n"
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n", a * 1e3);
    for (int q = 0; q < NA; q++)
        for (int j = 0; j < nc; j++) {
            griffith_case g = {.W = ca[j] * a / cW, .a = a, .c_over_a = ca[j], .angle_deg = angle[q],
                               .K_Ic = K_Ic, .tol = 1e-7};
            err_t e = {0};
            griffith_mean *x = &m[q][j];
            /* Off the rows 16 placements (8 at c/a 80, 740,000 nodes a solve); along the rows
             * K does not depend on the placement (spread below 2e-4 over 16), so 4 (2). */
            int n = ca[j] >= 80 ? np80 : np;
            if (angle[q] == 0 && !quick)
                n = ca[j] >= 80 ? 2 : 4;
            if (griffith_run_placements(&g, n, x, NULL, &e)) {
                cli_print_error(&e);
                return 1;
            }
            printf("| %g | %g | %.0f | %zu | %d | %.4f | %.4f | %.4f | %.4f | %.4f | %.4f | %.4f | %.6f | %.1f |\n",
                   angle[q], ca[j], g.W / a, x->nodes, n, x->sigma_t * 1e-6, x->Kt_ratio, x->Kt_min, x->Kt_max,
                   x->K_ratio, x->K_min, x->K_max, x->tip_share_min, x->seconds);
            fflush(stdout);
        }
    printf("\nper direction, per tip and per flaw: the fit K / K_Ic = K_inf + B sqrt(a/c) over c/a 10-%g (largest "
           "residual); the log-log slope of the mean sigma_c against c (least squares; want -0.5 +- 0.05); the "
           "largest |K/K_Ic - 1| of the means for c/a >= 20 (want <= 0.05):\n", ca[nc - 1]);
    double sumK2[2] = {0, 0}, worst[2] = {0, 0};
    int cnt = 0;
    for (int w = 0; w < 2; w++)
        for (int q = 0; q < NA; q++) {
            double c[NC], sg[NC], K[NC], dev = 0, k2 = 0, Kinf, B, res;
            int n20 = 0;
            for (int j = 0; j < nc; j++) {
                c[j] = m[q][j].c, sg[j] = w ? m[q][j].sigma_c : m[q][j].sigma_t;
                K[j] = w ? m[q][j].K_ratio : m[q][j].Kt_ratio;
                if (ca[j] >= 20)
                    dev = fmax(dev, fabs(K[j] - 1)), k2 += K[j] * K[j], n20++;
            }
            sumK2[w] += k2, worst[w] = fmax(worst[w], dev), cnt += w ? 0 : n20;
            griffith_fit_sqrt(ca, K, nc, &Kinf, &B, &res);
            printf("  %s, %2g deg: K_inf %.4f, B %.4f (residual %.4f); slope %.4f (c/a 10-%g)", w ? "flaw" : "tip ",
                   angle[q], Kinf, B, res, griffith_slope(c, sg, nc), ca[nc - 1]);
            if (nc > 2)
                printf(", %.4f (c/a 20-%g)", griffith_slope(c + 1, sg + 1, nc - 1), ca[nc - 1]);
            printf("; rms K/K_Ic at c/a >= 20 %.4f; max |K/K_Ic - 1| %.4f %s\n", sqrt(k2 / n20), dev,
                   dev <= 0.05 ? "(within 5%)" : "(NOT within 5%)");
        }
    double Cb = toughness_C_bond_count(&mp);
    for (int w = 0; w < 2; w++) {
        double Cm = TOUGHNESS_C * sumK2[w] / cnt;
        printf("measured C = C x mean (K/K_Ic)^2 %s over the %d directions, placements and c/a >= 20: %.4f "
               "(%.3f times the bond-energy count %.4f); largest |K/K_Ic - 1| %.4f\n",
               w ? "per flaw" : "per tip", NA, Cm, Cm / Cb, Cb, worst[w]);
    }

    /* The width correction: the same flaw (0 degrees, c/a = 20) in plates of c/W = 0.05 to
     * 0.4; a flaw along the rows gives the same K wherever its centre lies in the cell. */
    static const double cws[] = {0.05, 0.1, 0.2, 0.4};
    printf("\nwidth: 0 deg, c/a 20, one placement; K with F = sqrt(sec(pi c / W)):\n\n| c/W | W/a | F | K / K_Ic | "
           "K / K(c/W = 0.05) |\n|---|---|---|---|---|\n");
    double K05 = 0;
    for (int j = 0; j < (quick ? 2 : 4); j++) {
        griffith_case g = {.W = 20 * a / cws[j], .a = a, .c_over_a = 20, .K_Ic = K_Ic, .tol = 1e-7};
        griffith_mean r;
        err_t e = {0};
        if (griffith_run_placements(&g, 1, &r, NULL, &e)) {
            cli_print_error(&e);
            return 1;
        }
        K05 = j ? K05 : r.K_ratio;
        printf("| %.2g | %.0f | %.4f | %.4f | %.4f |\n", cws[j], g.W / a, griffith_F(cws[j]), r.K_ratio,
               r.K_ratio / K05);
        fflush(stdout);
    }
    /* The spacing: the same c/a and c/W at three spacings. */
    static const double sp[] = {2e-4, 1.41421356e-4, 1e-4};
    printf("\nspacing: 0 and 30 deg, c/a 20, c/W 0.1, one placement:\n\n| a (mm) | angle | sigma_c (MPa) | "
           "K / K_Ic |\n|---|---|---|---|\n");
    for (int q = 0; q < 2; q++)
        for (int k = 0; k < 3; k++) {
            griffith_case g = {.W = 200 * sp[k], .a = sp[k], .c_over_a = 20, .angle_deg = q ? 30 : 0,
                               .K_Ic = K_Ic, .tol = 1e-7};
            griffith_mean r;
            err_t e = {0};
            if (griffith_run_placements(&g, 1, &r, NULL, &e)) {
                cli_print_error(&e);
                return 1;
            }
            printf("| %.3g | %g | %.4f | %.6f |\n", sp[k] * 1e3, g.angle_deg, r.sigma_c * 1e-6, r.K_ratio);
            fflush(stdout);
        }
    printf("\n%.0f s\n", clock_seconds() - t0);
    return 0;
}

int cmd_bench(int argc, char **argv)
{
    const char *what = NULL, *scene = NULL, *preset = NULL, *restart = NULL;
    const char *sets[64];
    int nsets = 0, repeat = 3, steps = 200, width = 1920, height = 1080;
    bool quick = false, whole = false;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--help") || !strcmp(argv[i], "-h")) {
            fputs(help, stdout);
            return 0;
        } else if (!strcmp(argv[i], "--scene") && i + 1 < argc) {
            scene = argv[++i];
        } else if (!strcmp(argv[i], "--set") && i + 1 < argc && nsets < 64) {
            sets[nsets++] = argv[++i];
        } else if (!strcmp(argv[i], "--repeat") && i + 1 < argc) {
            repeat = atoi(argv[++i]);
        } else if (!strcmp(argv[i], "--preset") && i + 1 < argc) {
            preset = argv[++i];
        } else if (!strcmp(argv[i], "--size") && i + 1 < argc) {
            if (sscanf(argv[++i], "%dx%d", &width, &height) != 2 || width < 16 || height < 16 || width > 8192 ||
                height > 8192) {
                cli_usage("--size wants WIDTHxHEIGHT, 16 to 8192 each (e.g. 1280x720)");
                return 2;
            }
        } else if (!strcmp(argv[i], "--quick")) {
            quick = true;
        } else if (!strcmp(argv[i], "--whole")) {
            whole = true;
        } else if (!strcmp(argv[i], "--restart") && i + 1 < argc) {
            restart = argv[++i];
        } else if (!strcmp(argv[i], "--steps") && i + 1 < argc) {
            steps = atoi(argv[++i]);
        } else if (argv[i][0] != '-' && !what) {
            what = argv[i];
        } else {
            cli_usage("unknown option '%s' (see rupert bench --help)", argv[i]);
            return 2;
        }
    }
    if (!what || (strcmp(what, "static") && strcmp(what, "step") && strcmp(what, "render") && strcmp(what, "strip") &&
                  strcmp(what, "griffith"))) {
        fputs(help, stderr);
        return 2;
    }
    if (!strcmp(what, "strip"))
        return bench_strip(0.02, 6, 1e-4);
    if (repeat < 1 || steps < 1) {
        cli_usage("--repeat and --steps want positive numbers");
        return 2;
    }
    if (!strcmp(what, "griffith"))
        return bench_griffith(quick);
    if (!strcmp(what, "render")) {
        render_bench_options o = {.width = width, .height = height, .preset = preset};
        render_bench_result r;
        render_error re = {0};
        if (render_bench(&o, &r, &re) != RENDER_OK) {
            err_t e = {0};
            frames_render_err(&e, &re, "render benchmark");
            cli_print_error(&e);
            return 1;
        }
        printf("bench render: %d nodes, %d broken-bond segments, %dx%d\n", r.nodes, r.segments, width, height);
        print_load();
        printf("  frame: median %.1f ms, min %.1f ms (target <= 40 ms)\n", r.ms_per_frame_median, r.ms_per_frame_min);
        printf("    field layer %.1f ms, GL overlays %.1f ms, readback %.1f ms, composite %.1f ms (means)\n",
               r.part_ms[0], r.part_ms[1], r.part_ms[2], r.part_ms[3]);
        printf("  frame adding 1,000 broken bonds to the last frame's, as in a run: median %.1f ms\n",
               r.ms_per_frame_growing);
        printf("  PNG frame file: median %.1f ms, %.0f kB\n", r.png_ms, r.png_bytes / 1e3);
        printf("  encode: %.1f frames/s, %.1f ms/frame (target >= 60 fps), %.1f ms of CPU/frame\n", r.encode_fps,
               r.encode_ms_per_frame, r.encode_cpu_ms);
        printf("  renderer creation %.0f ms, peak RSS %.1f MB\n", r.create_ms, r.peak_rss_kb / 1024.0);
        return 0;
    }
    scene_t s;
    err_t e = {0};
    char def[1100];
    snprintf(def, sizeof def, "%s/scenes/paper/case2.yaml", RUPERT_SOURCE_DIR);
    if (scene_load(&s, scene ? scene : def, sets, nsets, &e)) {
        cli_print_error(&e);
        return 2;
    }
    material_props mp;
    if (material_derive(&s.material, &mp, &e)) {
        cli_print_error(&e);
        return 2;
    }
    /* The restart point is read and checked against the scene before any work. */
    char rpath[1024];
    int64_t rstep = -1;
    if (restart) {
        const char *colon = strrchr(restart, ':');
        char *end = NULL;
        long long v = colon ? strtoll(colon + 1, &end, 10) : -1;
        size_t plen = colon ? (size_t)(colon - restart) : strlen(restart);
        if (strcmp(what, "step") || (colon && (end == colon + 1 || *end || v < 0)) || plen == 0 ||
            plen >= sizeof rpath) {
            cli_usage("--restart wants FILE:STEP or FILE (its last restart point) with bench step, e.g. "
                      "outputs/case2/run.h5:447 (got '%s')", restart);
            return 2;
        }
        snprintf(rpath, sizeof rpath, "%.*s", (int)plen, restart);
        rstep = colon ? (int64_t)v : -1;
        if ((rstep < 0 && restart_last(rpath, &rstep, &e)) || restart_check(rpath, rstep, &s, &e)) {
            cli_print_error(&e);
            return 2;
        }
    }
    lattice_t lat;
    if (lattice_create(&lat, &s, &e)) {
        cli_print_error(&e);
        return 1;
    }
    if (!strcmp(what, "static")) {
        double *t = malloc((size_t)repeat * sizeof *t);
        prestress_t ps;
        int it = 0;
        double res = 0;
        for (int k = 0; k < repeat; k++) {
            double t0 = clock_seconds();
            if (prestress_solve(&s, &lat, &mp, NULL, NULL, &ps, &e)) {
                cli_print_error(&e);
                return 1;
            }
            t[k] = clock_seconds() - t0;
            it = ps.stats.iterations;
            res = ps.stats.relative_residual;
            if (k < repeat - 1)
                prestress_free(&ps);
        }
        printf("bench static: %s, %zu nodes, %d threads\n", s.name, lat.n, omp_get_max_threads());
        print_load();
        printf("  solver %s, %d iterations, relative residual %.3g (target 1e-10)\n", ps.stats.method, it, res);
        printf("  static stage (loads, solve, stresses, bond strains): median %.3f s over %d runs (target < 3 s)\n",
               median(t, repeat), repeat);
        printf("  of which solve %.3f s (multigrid set-up %.3f s), solver memory %.1f MB\n", ps.stats.seconds,
               ps.stats.setup_seconds, ps.stats.bytes / 1048576.0);
        printf("  peak RSS %.1f MB (target < 300 MB)\n", peak_rss_kb() / 1024.0);
        printf("  sigma_e max %.3f MPa, bond strain max %.6f\n", ps.ext.smax * 1e-6, ps.bond_strain_max);
        prestress_free(&ps);
        free(t);
        lattice_destroy(&lat);
        return 0;
    }
    /* step: the static state first (not timed), then steps with 1 and 2 threads. */
    prestress_t ps;
    if (prestress_solve(&s, &lat, &mp, NULL, NULL, &ps, &e)) {
        cli_print_error(&e);
        return 1;
    }
    long rss0 = peak_rss_kb();
    double rate[3] = {0};
    size_t bytes_node = 0;
    int maxt = omp_get_max_threads() >= 2 ? 2 : 1;
    for (int th = 1; th <= maxt; th++) {
        double samples[16];
        int nrep = repeat > 16 ? 16 : repeat;
        for (int k = 0; k < nrep; k++)
            if (step_rate(&s, &mp, &ps, th, steps, NULL, 0, &samples[k], NULL, &bytes_node, &e)) {
                cli_print_error(&e);
                return 1;
            }
        rate[th] = median(samples, nrep);
    }
    printf("bench step: %s, %zu nodes, %d steps after 5 warm-up, median of %d\n", s.name, lat.n, steps, repeat);
    print_load();
    printf("  1 thread : %.1f M node-steps/s (target >= 65)\n", rate[1] * 1e-6);
    if (maxt >= 2) {
        double eff = rate[2] / (2.0 * rate[1]);
        printf("  2 threads: %.1f M node-steps/s (target >= 120), parallel efficiency %.0f%%\n", rate[2] * 1e-6,
               100.0 * eff);
        if (eff < 0.7)
            printf("  LOW EFFICIENCY: %.0f%% < 70%% at 2 threads: another job shares the cores (see the load "
                   "average); these rates do not measure the step\n", 100.0 * eff);
    }
    printf("  state %zu bytes/node: dynamic arrays and the lattice (target <= 300); peak RSS %.1f MB\n"
           "  (static stage %.1f MB, which the benchmark keeps to build each run)\n", bytes_node,
           peak_rss_kb() / 1024.0, rss0 / 1024.0);
    int rc = whole ? bench_whole(&s, &mp, &ps, scene, maxt, repeat, steps) : 0;
    if (!rc && restart)
        rc = bench_cracked(&s, &mp, &ps, rpath, rstep, maxt, repeat, steps);
    prestress_free(&ps);
    lattice_destroy(&lat);
    return rc;
}
