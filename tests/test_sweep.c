/* test_sweep.c: `rupert sweep` end to end, run as the built binary (argv[1]): the table and
 * plots of a two-spacing sweep, failing runs as rows, the closed-form disk error falling with
 * a, and a rotated lattice at 0 and 60 degrees against the unrotated one. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include <signal.h>
#include <sys/wait.h>

#include "snap.h"
#include "toughness.h"
#include "testlib.h"

static const char *BIN;

/* A CSV read whole: cells as strings. */
#define MAXC 96
#define MAXR 32
typedef struct table {
    int ncol, nrow;
    char *head[MAXC];
    char *cell[MAXR][MAXC];
    char *text;
} table;

static void split(char *line, char **out, int *n)
{
    *n = 0;
    char *p = line;
    while (*n < MAXC) {
        char *start = p;
        if (*p == '"') {
            start = ++p;
            char *w = p;
            while (*p && !(*p == '"' && p[1] != '"')) {
                if (*p == '"')
                    p++;
                *w++ = *p++;
            }
            if (*p == '"')
                p++;
            *w = '\0';
            out[(*n)++] = start;
            if (*p == ',')
                p++;
            else
                break;
            continue;
        }
        while (*p && *p != ',')
            p++;
        out[(*n)++] = start;
        if (!*p)
            break;
        *p++ = '\0';
    }
}

static bool read_table(const char *path, table *t)
{
    memset(t, 0, sizeof *t);
    FILE *f = fopen(path, "r");
    if (!f)
        return false;
    fseek(f, 0, SEEK_END);
    long len = ftell(f);
    fseek(f, 0, SEEK_SET);
    t->text = calloc((size_t)len + 1, 1);
    size_t got = fread(t->text, 1, (size_t)len, f);
    fclose(f);
    t->text[got] = '\0';
    char *save = NULL;
    char *line = strtok_r(t->text, "\n", &save);
    if (!line)
        return false;
    split(line, t->head, &t->ncol);
    while ((line = strtok_r(NULL, "\n", &save)) && t->nrow < MAXR) {
        int n;
        split(line, t->cell[t->nrow], &n);
        if (n != t->ncol)
            return false;
        t->nrow++;
    }
    return true;
}

static int col(const table *t, const char *name)
{
    for (int k = 0; k < t->ncol; k++)
        if (!strcmp(t->head[k], name))
            return k;
    return -1;
}

static double num(const table *t, int r, const char *name)
{
    int k = col(t, name);
    return k < 0 ? NAN : atof(t->cell[r][k]);
}

static const char *str(const table *t, int r, const char *name)
{
    int k = col(t, name);
    return k < 0 ? "" : t->cell[r][k];
}

static bool exists(const char *path)
{
    struct stat sb;
    return stat(path, &sb) == 0 && sb.st_size > 0;
}

/* A two-spacing sweep: rows, columns, relative differences, run folders, shared cache, plots. */
static void two_spacings(void)
{
    int rc = t_sh("%s sweep %s --vary lattice.a=6e-4,8e-4 --set dynamics.t_end=0.3 --metric FRACTURE,ENERGY,"
                "sigma_e_max_MPa --out sweep_two --force --quiet",
                BIN, t_src("scenes/verify/coarse-case2.yaml"));
    t_check(rc == 0, "a sweep over two spacings exits 0", "exit %d", rc);
    table t;
    bool ok = read_table("sweep_two/sweep.csv", &t);
    t_check(ok && t.nrow == 2, "sweep.csv has one row per run", "%d rows", t.nrow);
    if (!ok || t.nrow != 2)
        return;
    static const char *need[] = {"lattice.a_m", "run", "status", "exit", "error", "wall_s", "peak_MB",
                                 "static_s", "dynamic_s", "static_cached", "nodes", "sigma_e_max_MPa",
                                 "fragments", "A_mean_mm2", "b_per_mm2", "Nc_0.25", "Nc_0.45", "Nc_0.75",
                                 "t_last_break", "broken_bonds", "broken_per_mm2", "crack_mm_per_mm2",
                                 "primary_cracks", "branches", "v_over_cr_median", "budget_residual", "rel_fragments",
                                 "rel_sigma_e_max_MPa", "rel_broken_bonds"};
    int missing = 0;
    for (size_t k = 0; k < sizeof need / sizeof need[0]; k++)
        if (col(&t, need[k]) < 0) {
            printf("  missing column %s\n", need[k]);
            missing++;
        }
    t_check(missing == 0, "sweep.csv has the varied key, status, cost and every asked metric as columns",
            "%d columns, %d missing", t.ncol, missing);
    t_check(col(&t, "centre_err") < 0 && col(&t, "cP_over_cl") < 0, "metrics not asked for are not columns", "-");
    t_check(!strcmp(str(&t, 0, "lattice.a_m"), "6e-4") && !strcmp(str(&t, 1, "lattice.a_m"), "8e-4"),
            "rows follow the --vary order", "%s, %s", str(&t, 0, "lattice.a_m"), str(&t, 1, "lattice.a_m"));
    for (int r = 0; r < 2; r++) {
        t_check(!strcmp(str(&t, r, "status"), "ok") && num(&t, r, "exit") == 0, "each run succeeded",
                "row %d: %s, exit %g, %s", r, str(&t, r, "status"), num(&t, r, "exit"), str(&t, r, "error"));
        t_check(num(&t, r, "wall_s") > 0 && num(&t, r, "peak_MB") > 1, "wall time and peak memory are measured",
                "row %d: %.3f s, %.1f MB", r, num(&t, r, "wall_s"), num(&t, r, "peak_MB"));
        t_check(num(&t, r, "fragments") >= 1 && num(&t, r, "broken_bonds") > 0 && isfinite(num(&t, r, "t_last_break")),
                "fracture metrics are read", "row %d: %g fragments, %g broken bonds", r, num(&t, r, "fragments"),
                num(&t, r, "broken_bonds"));
    }
    /* the 60 mm square less the 2.4 mm hole */
    double area = 3600.0 - M_PI * 1.2 * 1.2;
    for (int r = 0; r < 2; r++) {
        double nb = num(&t, r, "broken_bonds"), d = num(&t, r, "broken_per_mm2"), a_mm = r ? 0.8 : 0.6;
        t_check(fabs(d * area - nb) <= 1e-6 * nb, "broken_per_mm2 is the broken bonds over the plate less the hole",
                "row %d: %g x %g mm^2 against %g", r, d, area, nb);
        t_check(fabs(num(&t, r, "crack_mm_per_mm2") - d * a_mm / 2) <= 1e-9 * d,
                "crack_mm_per_mm2 counts a/2 of crack per broken bond", "row %d: %g against %g", r,
                num(&t, r, "crack_mm_per_mm2"), d * a_mm / 2);
        t_check(num(&t, r, "primary_cracks") >= 0 && num(&t, r, "branches") >= 0,
                "the crack counts of the analysis are read", "row %d: %g primary, %g branches", r,
                num(&t, r, "primary_cracks"), num(&t, r, "branches"));
    }
    t_check(num(&t, 1, "nodes") < num(&t, 0, "nodes"), "the coarser spacing has fewer nodes", "%g < %g",
            num(&t, 1, "nodes"), num(&t, 0, "nodes"));
    double rel = num(&t, 1, "rel_broken_bonds"), want = (num(&t, 1, "broken_bonds") - num(&t, 0, "broken_bonds")) /
                                                        num(&t, 0, "broken_bonds");
    t_check(num(&t, 0, "rel_broken_bonds") == 0 && fabs(rel - want) <= 1e-9 * (1 + fabs(want)),
            "relative differences are against the finest run (a = 0.6 mm)", "rel %g, want %g", rel, want);
    t_check(exists("sweep_two/a=6e-4/summary.json") && exists("sweep_two/a=8e-4/run.h5"),
            "each run has its own folder named by its value", "-");
    int nc = 0;
    char path[256];
    snprintf(path, sizeof path, "ls sweep_two/.cache/*.h5 2>/dev/null | wc -l > sweep_two_cache.txt");
    if (system(path) == 0) {
        FILE *f = fopen("sweep_two_cache.txt", "r");
        if (f && fscanf(f, "%d", &nc) != 1)
            nc = 0;
        if (f)
            fclose(f);
    }
    t_check(nc == 2, "the runs share the sweep folder's static cache", "%d cached solutions", nc);
    t_check(exists("sweep_two/plots/fragments_vs_wall.png") && exists("sweep_two/plots/fragments_vs_a.png") &&
                exists("sweep_two/plots/rel_broken_bonds_vs_wall.png") &&
                exists("sweep_two/plots/sigma_e_max_MPa_vs_a.png"),
            "each metric is plotted against wall time and against the varied key", "-");
    rc = t_sh("%s sweep %s --vary lattice.a=6e-4,8e-4 --out sweep_two --quiet --stage static 2>/dev/null", BIN,
            t_src("scenes/verify/coarse-case2.yaml"));
    t_check(rc == 2, "a second sweep into the same folder is refused without --force", "exit %d", rc);
    free(t.text);
}

/* A spacing sweep of a scene given by its fracture energy: every run gets the threshold of
 * its own spacing, eps_b(a) = sqrt(G_c / (C E' a)) (docs/model.md 5a), with E' = E / (1 - nu^2)
 * in plane strain; the fracture metrics are measured at each. */
static void fixed_fracture_energy(void)
{
    const double G_c = 1100.0; /* J/m^2: eps_b 0.0025 at a = 0.8 mm, above the static 0.00205 */
    int rc = t_sh("%s sweep %s --vary lattice.a=8e-4,6e-4,4e-4 --set fracture.G_c=%g --set dynamics.t_end=0.3 "
                "--metric eps_b,fragments,broken_per_mm2,crack_mm_per_mm2,primary_cracks --out sweep_gc --force --quiet",
                BIN, t_src("scenes/verify/coarse-case2.yaml"), G_c);
    t_check(rc == 0, "a spacing sweep at fixed fracture.G_c exits 0", "exit %d", rc);
    table t;
    bool ok = read_table("sweep_gc/sweep.csv", &t);
    t_check(ok && t.nrow == 3, "one row per spacing", "%d rows", t.nrow);
    if (!ok || t.nrow != 3)
        return;
    const double Ep = 70e9 / (1 - 0.2 * 0.2), a[3] = {8e-4, 6e-4, 4e-4};
    for (int r = 0; r < 3; r++) {
        double want = sqrt(G_c / (TOUGHNESS_C * Ep * a[r])), got = num(&t, r, "eps_b");
        t_check(!strcmp(str(&t, r, "status"), "ok") && fabs(got - want) <= 1e-8 * want,
                "each run's threshold is sqrt(G_c / (C E' a)) at its own spacing", "a = %g: eps_b %.10g, want %.10g",
                a[r], got, want);
        t_check(num(&t, r, "broken_per_mm2") > 0 && num(&t, r, "fragments") >= 1,
                "each run is measured", "a = %g: %g broken/mm^2, %g fragments", a[r], num(&t, r, "broken_per_mm2"),
                num(&t, r, "fragments"));
    }
    t_check(fabs(num(&t, 2, "eps_b") / num(&t, 0, "eps_b") - sqrt(2.0)) <= 1e-8,
            "halving the spacing raises the threshold by sqrt 2", "%.10g", num(&t, 2, "eps_b") / num(&t, 0, "eps_b"));
    t_check(exists("sweep_gc/plots/fragments_vs_a.png") && exists("sweep_gc/plots/crack_mm_per_mm2_vs_wall.png"),
            "the metrics are plotted against a and against wall time", "-");
    free(t.text);
}

/* Runs that fail (a value out of range, a time step beyond the Verlet limit) are rows. */
static void failing_runs(void)
{
    int rc = t_sh("%s sweep %s --vary dynamics.dt_factor=0.45,0.99 --vary lattice.a=8e-4,-1e-3 "
                "--set dynamics.t_end=0.1 --metric broken_bonds --out sweep_fail --force --quiet",
                BIN, t_src("scenes/verify/coarse-case2.yaml"));
    t_check(rc == 0, "a sweep with failing runs finishes and exits 0", "exit %d", rc);
    table t;
    bool ok = read_table("sweep_fail/sweep.csv", &t);
    t_check(ok && t.nrow == 4, "every run of the grid is a row", "%d rows", t.nrow);
    if (!ok || t.nrow != 4)
        return;
    t_check(!strcmp(str(&t, 0, "status"), "ok") && num(&t, 0, "broken_bonds") > 0, "the valid run is measured",
            "%s, %g broken bonds", str(&t, 0, "status"), num(&t, 0, "broken_bonds"));
    t_check(!strcmp(str(&t, 1, "status"), "failed") && num(&t, 1, "exit") == 2 &&
                strstr(str(&t, 1, "error"), "SCENE_RANGE") && strstr(str(&t, 1, "error"), "lattice.a"),
            "a value out of range is a failed row with its exit status and error", "%s, exit %g: %s",
            str(&t, 1, "status"), num(&t, 1, "exit"), str(&t, 1, "error"));
    t_check(!strcmp(str(&t, 2, "status"), "failed") && num(&t, 2, "exit") == 2 &&
                strstr(str(&t, 2, "error"), "DT_UNSTABLE"),
            "a time step beyond the stability limit is a failed row", "%s, exit %g: %s", str(&t, 2, "status"),
            num(&t, 2, "exit"), str(&t, 2, "error"));
    t_check(isnan(num(&t, 2, "broken_bonds")), "a failed run has no metric values", "%g", num(&t, 2, "broken_bonds"));
    free(t.text);
}

/* The closed-form disk error (docs/model.md §3b) falls with a; the observed order is printed. */
static void disk_order(void)
{
    int rc = t_sh("%s sweep %s --stage static --vary lattice.a=1.2e-3,6e-4,3e-4 --metric STATIC "
                "--out sweep_disk --force --quiet",
                BIN, t_src("scenes/verify/disk-quadratic.yaml"));
    t_check(rc == 0, "the disk sweep exits 0", "exit %d", rc);
    table t;
    bool ok = read_table("sweep_disk/sweep.csv", &t);
    t_check(ok && t.nrow == 3, "three rows", "%d", t.nrow);
    if (!ok || t.nrow != 3)
        return;
    static const char *m[] = {"centre_err", "rms_err", "ring_err"};
    for (int k = 0; k < 3; k++) {
        double e0 = num(&t, 0, m[k]), e1 = num(&t, 1, m[k]), e2 = num(&t, 2, m[k]);
        printf("  %s: %.4e, %.4e, %.4e at a = 1.2, 0.6, 0.3 mm; observed order %.2f, %.2f\n", m[k], e0, e1, e2,
               log2(e0 / e1), log2(e1 / e2));
        /* centre: O(a) from the profile's discreteness; interior rms: the staircase rim's
         * boundary layer, about O(a^0.5) */
        double order = k == 0 ? 0.7 : 0.4;
        if (k < 2)
            t_check(e0 > e1 && e1 > e2 && log2(e0 / e2) / 2 > order,
                    "the static error against the closed form falls monotonically with a, at the printed order",
                    "%s %.3e > %.3e > %.3e, order %.2f > %.1f", m[k], e0, e1, e2, log2(e0 / e2) / 2, order);
    }
    free(t.text);
}

/* Bit-compares one static.h5 dataset of two run folders. */
static bool same_dataset(const char *d0, const char *d1, const char *dset, size_t *n)
{
    char p0[256], p1[256];
    snprintf(p0, sizeof p0, "%s/static.h5", d0);
    snprintf(p1, sizeof p1, "%s/static.h5", d1);
    err_t e = {0};
    size_t n0 = 0, n1 = 0;
    if (snap_dataset_length(p0, dset, &n0, &e) || snap_dataset_length(p1, dset, &n1, &e) || n0 != n1 || !n0)
        return false;
    double *a = malloc(n0 * sizeof *a), *b = malloc(n0 * sizeof *b);
    bool same = a && b && !snap_read(p0, dset, SNAP_F64, a, n0, &e) && !snap_read(p1, dset, SNAP_F64, b, n0, &e) &&
                !memcmp(a, b, n0 * sizeof *a);
    free(a), free(b);
    *n = n0;
    return same;
}

/* lattice.angle swept through 0 and 60 degrees against the plain run (the lattice itself is
 * checked in test_static_rotation). */
static void rotation(void)
{
    const char *sc = t_src("scenes/verify/coarse-case2.yaml");
    int rc = t_sh("%s run %s --stage static --set output.static_h5=true --out sweep_rot_plain --force --quiet --no-cache",
                BIN, sc);
    rc |= t_sh("%s sweep %s --stage static --no-cache --set output.static_h5=true --vary lattice.angle=0,60 "
             "--metric STATIC --out sweep_rot --force --quiet",
             BIN, sc);
    t_check(rc == 0, "the plain run and the angle sweep exit 0", "%d", rc);
    size_t n = 0;
    bool same = same_dataset("sweep_rot_plain", "sweep_rot/angle=0", "static/sxx", &n) &&
                same_dataset("sweep_rot_plain", "sweep_rot/angle=0", "static/syy", &n) &&
                same_dataset("sweep_rot_plain", "sweep_rot/angle=0", "static/sxy", &n) &&
                same_dataset("sweep_rot_plain", "sweep_rot/angle=0", "lattice/x", &n);
    t_check(same, "lattice.angle = 0 in a sweep is bit-identical to the unrotated run", "%zu nodes compared", n);
    table t;
    bool ok = read_table("sweep_rot/sweep.csv", &t);
    if (!ok || t.nrow != 2) {
        t_check(false, "the angle sweep has two rows", "%d", t.nrow);
        return;
    }
    double n0 = num(&t, 0, "nodes"), n60 = num(&t, 1, "nodes");
    double s0 = num(&t, 0, "sigma_e_max_MPa"), s60 = num(&t, 1, "sigma_e_max_MPa");
    double b0 = num(&t, 0, "bond_strain_max"), b60 = num(&t, 1, "bond_strain_max");
    t_check(n0 == n60 && n0 > 0, "at 60 degrees the plate holds the same number of nodes", "%g, %g", n0, n60);
    t_check(fabs(s0 - s60) <= 1e-6 * fabs(s0) && fabs(b0 - b60) <= 1e-6 * b0,
            "at 60 degrees the static maximum stress and bond strain agree to round-off",
            "sigma_e_max %.9g vs %.9g MPa, bond strain %.9g vs %.9g", s0, s60, b0, b60);
    free(t.text);
}

/* Ctrl-C during a run: the run stops cleanly, its row is written, and the sweep stops.  The
 * runs read the crack faces as free, whose energy budget stays at round-off however long they
 * run: under the study's reading a run this long fails by itself at 2 t c_r / L = 19
 * (docs/energy.md, "Long runs"), which a fast machine reached before the signal. */
static void interrupted(void)
{
    const char *dir = "sweep_intr";
    t_sh("rm -rf %s", dir);
    fflush(stdout);
    pid_t pid = fork();
    if (pid == 0) {
        execl(BIN, BIN, "sweep", t_src("scenes/verify/coarse-case2.yaml"), "--vary", "fracture.seed=1,2,3", "--set",
              "lattice.a=3e-4", "--set", "dynamics.t_end=100", "--set", "fracture.crack_faces=free", "--metric", "broken_bonds", "--out", dir, "--quiet",
              (char *)NULL);
        _exit(127);
    }
    /* wait until the first run's dynamic stage has written something */
    for (int k = 0; k < 1200 && !exists("sweep_intr/seed=1/run.h5"); k++)
        usleep(50000);
    sleep(1);
    kill(pid, SIGINT);
    int ws = 0;
    waitpid(pid, &ws, 0);
    t_check(WIFEXITED(ws) && WEXITSTATUS(ws) == 1, "an interrupted sweep exits 1", "status %d",
            WIFEXITED(ws) ? WEXITSTATUS(ws) : -1);
    table t;
    bool ok = read_table("sweep_intr/sweep.csv", &t);
    int last = t.nrow - 1;
    t_check(ok && t.nrow >= 1 && t.nrow < 3 && num(&t, last, "exit") == 1 &&
                strstr(str(&t, last, "error"), "INTERRUPTED") && !exists("sweep_intr/seed=3/scene.yaml"),
            "the interrupted run is the last row, with its error; no run starts after it", "%d rows, last: exit %g, %s",
            t.nrow, ok && t.nrow ? num(&t, last, "exit") : NAN, ok && t.nrow ? str(&t, last, "error") : "");
    free(t.text);
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: test_sweep RUPERT_BINARY\n");
        return 2;
    }
    BIN = argv[1];
    two_spacings();
    fixed_fracture_energy();
    failing_runs();
    disk_order();
    rotation();
    interrupted();
    return t_done();
}
