/* test_paper.c: `rupert paper` end to end at a coarse spacing: every file, every CSV's columns,
 * the summary's six rows, reuse of finished runs, refusal to replace a different scene. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "testlib.h"

static const char *rupert;
static char tmp[] = "/tmp/rupert-paper-XXXXXX";
static char out[1 << 16];

/* Runs a shell command line; returns its exit status, its stderr+stdout in out. */
static int sh(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
static int sh(const char *fmt, ...)
{
    char cmd[4096], full[4200];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(cmd, sizeof cmd, fmt, ap);
    va_end(ap);
    snprintf(full, sizeof full, "%s 2>&1", cmd);
    FILE *p = popen(full, "r");
    if (!p)
        return -1;
    size_t n = fread(out, 1, sizeof out - 1, p);
    out[n] = '\0';
    int st = pclose(p);
    return WIFEXITED(st) ? WEXITSTATUS(st) : 128;
}

/* The documented columns of every CSV (docs/paper.md); text columns are named here. */
static const struct {
    const char *file, *header, *text_cols;
} csvs[] = {
    {"fig1_residual_stress", "x_mm,y_mm,sigma_max_MPa,sigma_min_MPa,sigma_max_over_rho_cr2", ""},
    {"fig2_eigenstrain_profiles", "two_r_over_L,r_mm,e_case6,e_case5,e_case2", ""},
    {"fig3_pattern_case1", "label,nodes,area_mm2,cx_mm,cy_mm,rmin_mm,rmax_mm,retained,first_node", ""},
    {"fig3_pattern_case2", "label,nodes,area_mm2,cx_mm,cy_mm,rmin_mm,rmax_mm,retained,first_node", ""},
    {"fig3_area_distribution_case1", "A_mm2,P,P_fit", ""},
    {"fig3_area_distribution_case2", "A_mm2,P,P_fit", ""},
    {"fig4_Nc_cases_1_2", "run,two_r_over_L,Nc,Nc_all", "run"},
    {"fig4_Nc_cases_2_3_4", "run,two_r_over_L,Nc,Nc_all", "run"},
    {"fig4_Nc_cases_2_5_6", "run,two_r_over_L,Nc,Nc_all", "run"},
    {"fig5_evolution_case2", "tn_asked,tn,step,broken_bonds", ""},
    {"fig6_energy_cases_2_3_4", "run,tn,U_J_per_m,U_spring_J_per_m,K_J_per_m", "run"},
    {"fig6_energy_cases_2_5_6", "run,tn,U_J_per_m,U_spring_J_per_m,K_J_per_m", "run"},
    {"fig7_crack_path_case2", "bond,on_micro_branch,micro,x_mm,y_mm,s_mm,tn", ""},
    {"fig7_sequence_case2", "label,bond,tn,step,x_mm,y_mm,s_mm,on_chain,out_of_order", ""},
    {"fig8_crack_speed_case2_chainA", "chain,series,tn,s_mm,v_over_cr", "series"},
    {"fig8_crack_speed_case2_chainB", "chain,series,tn,s_mm,v_over_cr", "series"},
    {"fig8_crack_speed_case4", "chain,series,tn,s_mm,v_over_cr", "series"},
    {"fig9_collapse", "run,A_over_Amean,P", "run"},
    {"fig9_inv_b_vs_Amean", "run,A_mean_mm2,inv_b_mm2,b_per_mm2,alpha,R2,fragments", "run"},
    {"movie_bonds_case2", "label,bond,step,tn,x_mm,y_mm", ""},
    {"summary",
     "case,udot_r_m_per_s,m,eps0,eps_b_over_eps0,sigma_e_max_MPa,bond_strain_max,fragments,"
     "fragments_excluded,A_mean_mm2,b_per_mm2,inv_b_mm2,primary_cracks,branches,micro_branches,"
     "v_over_cr_median,v_over_cr_p95,frac_v_above_cr,t_frag_end,stored_energy_left,spring_energy_left",
     ""},
    {"timing", "item,action,seconds,static_s,dynamic_s", "item,action"},
};
enum { NCSV = sizeof csvs / sizeof csvs[0] };

/* The panels drawn as PNG and PDF. */
static const char *figs[] = {
    "fig1_residual_stress", "fig2_eigenstrain_profiles", "fig3_pattern_case1", "fig3_pattern_case2",
    "fig3_area_distribution_case1", "fig3_area_distribution_case2", "fig4_Nc_cases_1_2",
    "fig4_Nc_cases_2_3_4", "fig4_Nc_cases_2_5_6", "fig5_evolution_case2", "fig6_energy_cases_2_3_4",
    "fig6_energy_cases_2_5_6", "fig7_crack_path_case2", "fig7_sequence_case2",
    "fig8_crack_speed_case2_chainA", "fig8_crack_speed_case2_chainB", "fig8_crack_speed_case4",
    "fig9_collapse"};
enum { NFIG = sizeof figs / sizeof figs[0] };

static long file_size(const char *dir, const char *name, const char *ext)
{
    char p[1200];
    snprintf(p, sizeof p, "%s/%s%s", dir, name, ext);
    FILE *f = fopen(p, "rb");
    if (!f)
        return -1;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fclose(f);
    return n;
}

static bool in_list(const char *list, const char *name)
{
    char l[256];
    snprintf(l, sizeof l, "%s", list);
    for (char *t = strtok(l, ","); t; t = strtok(NULL, ","))
        if (!strcmp(t, name))
            return true;
    return false;
}

/* A parsed CSV: the header's column names and the rows' fields (numbers, or text). */
typedef struct table {
    int ncol;
    char col[32][64];
    int nrow;
    char (*text)[32][64];
    double (*num)[32];
    bool ok;
    char why[256];
} table;

static void split(char *line, char out_[32][64], int *n)
{
    *n = 0;
    line[strcspn(line, "\r\n")] = '\0';
    for (char *p = line;; ) {
        char *c = strchr(p, ',');
        if (c)
            *c = '\0';
        if (*n < 32)
            snprintf(out_[(*n)++], 64, "%.63s", p);
        if (!c)
            break;
        p = c + 1;
    }
}

static table read_csv(const char *dir, const char *name, const char *text_cols)
{
    table t = {.ok = true};
    char p[1200], line[4096];
    snprintf(p, sizeof p, "%s/%s.csv", dir, name);
    FILE *f = fopen(p, "r");
    if (!f || !fgets(line, sizeof line, f)) {
        t.ok = false;
        snprintf(t.why, sizeof t.why, "cannot read %.200s", p);
        if (f)
            fclose(f);
        return t;
    }
    split(line, t.col, &t.ncol);
    int cap = 0;
    while (fgets(line, sizeof line, f)) {
        if (line[0] == '#') /* a trailing comment, e.g. the fitted line of fig9_inv_b_vs_Amean */
            continue;
        if (t.nrow == cap) {
            cap = cap ? 2 * cap : 256;
            t.text = realloc(t.text, (size_t)cap * sizeof *t.text);
            t.num = realloc(t.num, (size_t)cap * sizeof *t.num);
        }
        int n;
        split(line, t.text[t.nrow], &n);
        if (n != t.ncol && t.ok) {
            t.ok = false;
            snprintf(t.why, sizeof t.why, "row %d has %d fields, the header %d", t.nrow + 1, n, t.ncol);
        }
        for (int c = 0; c < n && c < 32; c++) {
            char *end;
            t.num[t.nrow][c] = strtod(t.text[t.nrow][c], &end);
            if (!in_list(text_cols, t.col[c]) && (end == t.text[t.nrow][c] || *end) && t.ok) {
                t.ok = false;
                snprintf(t.why, sizeof t.why, "row %d column %s: '%s' is not a number", t.nrow + 1, t.col[c],
                         t.text[t.nrow][c]);
            }
        }
        t.nrow++;
    }
    fclose(f);
    return t;
}

static void free_table(table *t)
{
    free(t->text);
    free(t->num);
}

static int col(const table *t, const char *name)
{
    for (int c = 0; c < t->ncol; c++)
        if (!strcmp(t->col[c], name))
            return c;
    return -1;
}

/* Rows of timing.csv for cases with the given action. */
static int count_cases(const char *dir, const char *action)
{
    table t = read_csv(dir, "timing", "item,action");
    int n = 0;
    for (int r = 0; r < t.nrow; r++)
        n += !strncmp(t.text[r][0], "case", 4) && !strcmp(t.text[r][1], action);
    free_table(&t);
    return n;
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: test_paper PATH_TO_RUPERT\n");
        return 2;
    }
    static char abs_rupert[4096];
    rupert = realpath(argv[1], abs_rupert) ? abs_rupert : argv[1];
    t_check(mkdtemp(tmp) != NULL, "a temporary folder is made", "%s", tmp);
    char dir[1100];
    snprintf(dir, sizeof dir, "%s/paper", tmp);
    const char *scenes = t_src("scenes/paper");
    const char *coarse = "--set lattice.a=6e-4";

    int st = sh("%s paper --help", rupert);
    t_check(st == 0 && strstr(out, "--only") && strstr(out, "--force") && strstr(out, "--set"),
            "rupert paper --help exits 0 and names its options", "status %d", st);
    st = sh("%s paper --out %s/bad --scenes %s --only fig10", rupert, tmp, scenes);
    t_check(st == 2 && strstr(out, "fig10"), "an unknown --only item is bad input (status 2)", "status %d", st);
    /* a case that fails: its own error id and exit status */
    st = sh("%s paper --out %s/fails --scenes %s %s --set fracture.eps_b=5e-4 --only fig1", rupert, tmp, scenes, coarse);
    t_check(st == 2 && strstr(out, "error [EPS_B_TOO_LOW]: case 2 failed (exit status 2)"),
            "a case that fails ends the command with the case's error id and status", "status %d: %.600s", st, out);

    /* the whole command */
    st = sh("%s paper --out %s --scenes %s %s", rupert, dir, scenes, coarse);
    t_check(st == 0, "rupert paper at a = 0.6 mm exits 0", "status %d%s%.2000s", st, st ? "\n" : "", st ? out : "");
    int lines = 0;
    for (const char *p = out; (p = strstr(p, "rupert: paper: ")); p++)
        lines += strstr(p, "elapsed") && strstr(p, "left") && strchr(p, '\n') > strstr(p, "left");
    t_check(lines >= 6 + 12, "one progress line per case and per item, with elapsed time and what is left",
            "%d lines", lines);
    int missing = 0;
    char first[128] = "";
    for (int k = 0; k < NFIG; k++)
        for (int x = 0; x < 2; x++)
            if (file_size(dir, figs[k], x ? ".pdf" : ".png") <= 0 && missing++ == 0)
                snprintf(first, sizeof first, "%s%s", figs[k], x ? ".pdf" : ".png");
    t_check(missing == 0, "every panel is written as PNG and PDF", "%d missing, first %s", missing, first);
    missing = 0;
    static const char *other[] = {"movie_case2.mp4", "movie_bonds_case2.mp4", "movie_bonds_case2.png",
                                  "summary.md", "summary.csv", "timing.csv"};
    for (int k = 0; k < 6; k++)
        if (file_size(dir, other[k], "") <= 0 && missing++ == 0)
            snprintf(first, sizeof first, "%s", other[k]);
    t_check(missing == 0, "both movies, summary.md, summary.csv and timing.csv are written", "%d missing, first %s",
            missing, first);

    for (int k = 0; k < NCSV; k++) {
        table t = read_csv(dir, csvs[k].file, csvs[k].text_cols);
        char hdr[1024] = "", prop[256];
        for (int c = 0; c < t.ncol; c++)
            snprintf(hdr + strlen(hdr), sizeof hdr - strlen(hdr), "%s%s", c ? "," : "", t.col[c]);
        snprintf(prop, sizeof prop, "%s.csv parses with the documented columns", csvs[k].file);
        t_check(t.ok && !strcmp(hdr, csvs[k].header) && t.nrow > 0, prop, "%d rows; %s%s%s", t.nrow,
                t.ok ? "" : t.why, strcmp(hdr, csvs[k].header) ? " header: " : "",
                strcmp(hdr, csvs[k].header) ? hdr : "");
        free_table(&t);
    }

    /* the summary: six rows, every value finite (the fit's b where there are fragments to fit,
     * the crack-tip speeds where a primary crack was traced) */
    table s = read_csv(dir, "summary", "");
    int bad = 0;
    char where[128] = "";
    int cf = col(&s, "fragments"), cp = col(&s, "primary_cracks");
    for (int r = 0; r < s.nrow; r++)
        for (int c = 0; c < s.ncol; c++) {
            bool fit = !strcmp(s.col[c], "b_per_mm2") || !strcmp(s.col[c], "inv_b_mm2");
            bool speed = !strcmp(s.col[c], "v_over_cr_median") || !strcmp(s.col[c], "v_over_cr_p95") ||
                         !strcmp(s.col[c], "frac_v_above_cr");
            if (!isfinite(s.num[r][c]) && !(fit && cf >= 0 && s.num[r][cf] < 2) &&
                !(speed && cp >= 0 && s.num[r][cp] == 0) && bad++ == 0)
                snprintf(where, sizeof where, "case %d %s", r + 1, s.col[c]);
        }
    t_check(s.nrow == 6 && bad == 0, "summary.csv has six rows of finite values", "%d rows, %d bad (%s)",
            s.nrow, bad, where);
    int cc = col(&s, "case"), cm = col(&s, "m"), ce = col(&s, "eps0"), cu = col(&s, "udot_r_m_per_s");
    bool cases_ok = s.nrow == 6 && cc >= 0 && cm >= 0 && ce >= 0 && cu >= 0;
    static const double want[6][3] = {{8, 5, 0.002}, {15, 5, 0.002}, {15, 5, 0.001},
                                      {15, 5, 0.0005}, {15, 3, 0.002}, {15, 2, 0.002}};
    for (int r = 0; cases_ok && r < 6; r++)
        cases_ok = s.num[r][cc] == r + 1 && s.num[r][cu] == want[r][0] && s.num[r][cm] == want[r][1] &&
                   s.num[r][ce] == want[r][2];
    t_check(cases_ok, "summary rows are the cases of docs/model.md §10 in order (udot_r, m, eps0)", "%s", "");
    free_table(&s);
    FILE *md = NULL;
    char mdp[1200], mdt[8192] = "";
    snprintf(mdp, sizeof mdp, "%s/summary.md", dir);
    if ((md = fopen(mdp, "r"))) {
        mdt[fread(mdt, 1, sizeof mdt - 1, md)] = '\0';
        fclose(md);
    }
    t_check(strstr(mdt, "Crack-face reading: **`study`**") != NULL, "summary.md says which crack-face reading it used",
            "%.80s", mdt);
    t_check(count_cases(dir, "run") == 6 && count_cases(dir, "reused") == 0,
            "the first invocation runs all six cases (timing.csv)", "%d run, %d reused", count_cases(dir, "run"),
            count_cases(dir, "reused"));

    /* again: every finished run is reused */
    st = sh("%s paper --out %s --scenes %s %s", rupert, dir, scenes, coarse);
    t_check(st == 0 && count_cases(dir, "run") == 0 && count_cases(dir, "reused") == 6 &&
                strstr(out, "0 runs started, 6 reused"),
            "a second invocation reuses the six finished runs and starts none", "status %d, %d run, %d reused",
            st, count_cases(dir, "run"), count_cases(dir, "reused"));

    /* a different scene into the same folder is refused, and nothing is touched */
    long before = file_size(dir, "case1/run.h5", "");
    st = sh("%s paper --out %s --scenes %s %s --set impact.udot_r=10 --only fig4", rupert, dir, scenes, coarse);
    t_check(st == 2 && strstr(out, "different scene") && file_size(dir, "case1/run.h5", "") == before,
            "runs of a different scene are not replaced without --force", "status %d", st);

    /* only what an item needs: fig2 needs the scenes and no run */
    char d2[1100];
    snprintf(d2, sizeof d2, "%s/only", tmp);
    st = sh("%s paper --out %s --scenes %s %s --only fig2", rupert, d2, scenes, coarse);
    t_check(st == 0 && file_size(d2, "fig2_eigenstrain_profiles", ".png") > 0 && count_cases(d2, "run") == 0 &&
                access(d2, F_OK) == 0 && file_size(d2, "case1/scene.yaml", "") < 0,
            "--only fig2 draws the profiles without running a case", "status %d", st);

    char rm[1200];
    snprintf(rm, sizeof rm, "rm -rf %s", tmp);
    if (system(rm) != 0)
        fprintf(stderr, "could not remove %s\n", tmp);
    return t_done();
}
