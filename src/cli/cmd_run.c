/* cmd_run.c: `rupert run` and `rupert check`. */
#define _XOPEN_SOURCE 700
#include <errno.h>
#include <getopt.h>
#include <libgen.h>
#include <omp.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "cli.h"
#include "derive.h"
#include "lattice.h"
#include "live.h"
#include "material.h"
#include "outdir.h"
#include "outfile.h"
#include "par.h"
#include "render.h"
#include "report.h"
#include "restart.h"
#include "run.h"
#include "scene.h"
#include "summary.h"

#define MAX_SETS 128

static volatile sig_atomic_t stop_flag;
static void on_signal(int sig) { stop_flag = 1; (void)sig; }

/* SIGINT and SIGTERM set stop_flag for the whole run, from before the scene is read to the
 * exit: each stage then stops at its next check (the static solver's iteration, the time
 * step, the frame queue) and closes its files, and the stages not yet begun are skipped. */
static void catch_stop_signals(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESTART;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
}

typedef struct run_args {
    const char *scene;
    const char *sets[MAX_SETS];
    int nsets;
    const char *out;
    int threads;
    bool force, no_cache, static_only, no_frames;
    const char *restart;
    const char *cont; /* --continue DIR */
    const char *gl;
} run_args;

static const char run_help[] =
    "usage: rupert run SCENE [options]\n"
    "\n"
    "Runs a scene: the static stage (residual stress of the pre-stressed plate) and, when the\n"
    "scene has a dynamics section, the impact (hole, drive, waves, fracture), with snapshots,\n"
    "break log, time series, frames and movie as the scene asks.\n"
    "\n"
    "options:\n"
    "  --set KEY=VALUE    override a scene value (repeatable), e.g. --set lattice.a=2e-4\n"
    "  --out DIR          output folder (default outputs/<scene name>/)\n"
    "  --force            replace an earlier run in the output folder: removes what its\n"
    "                     manifest (.rupert-manifest) lists, and nothing else; refuses a\n"
    "                     folder holding other files, the working folder, and a folder\n"
    "                     that holds the scene\n"
    "  --threads N        OpenMP threads (results are identical for any N)\n"
    "  --stage static     stop after the static stage\n"
    "  --no-cache         do not use or fill the static-solution cache (outputs/.cache)\n"
    "  --no-frames        skip rendering even if the scene has a render section\n"
    "  --gl osmesa|egl    OpenGL backend for frames (default: the scene's render.gl)\n"
    "  --restart FILE:STEP  start from the restart point at STEP of FILE (a run.h5 of\n"
    "                     another folder) and write a new run with its history\n"
    "  --continue DIR     continue the run in DIR from its last restart point, appending to\n"
    "                     its run.h5 (no --force; SCENE defaults to DIR/scene.yaml).  The\n"
    "                     physics must be the run's (a changed key is refused, named);\n"
    "                     dynamics.t_end may grow.  Frames are not continued: rupert render\n"
    "                     DIR draws them from the snapshots\n"
    "  --quiet            no progress bar or log\n"
    "\n"
    "writes: summary.json, scene.yaml (resolved), static.h5, run.h5, frames/, movie.mp4,\n"
    "analysis/ (when the scene has an analysis section), and .rupert-manifest, the list of\n"
    "all it wrote.  The folder must be absent or empty (or hold an earlier run, with --force);\n"
    "while the run writes, it holds the folder's lock (.rupert-lock), and a second run into\n"
    "it is refused at once.  Exit status: 0 done, 2 bad input (nothing written), 1 failure\n"
    "at run time (outputs keep everything computed up to it).\n"
    "\n"
    "Frames are drawn and written on threads of their own, from copies of the state that\n"
    "wait in memory (up to render.queue_mb, 1024 MB by default); past half of it the run\n"
    "steps on one thread fewer until the frames catch up.  Results are the same with or\n"
    "without frames, bit for bit.\n";

static const char check_help[] =
    "usage: rupert check SCENE [--set KEY=VALUE]...\n"
    "\n"
    "Validates the scene and prints it resolved (every default filled in) with the derived\n"
    "quantities: wave speeds, bond stiffnesses, time step and its stability limit, node and\n"
    "bond counts.  Exit status 0 when the scene is valid, 2 otherwise.\n";

/* Parses the options run and check share; returns 0, or the exit status to leave with. */
static int parse_args(int argc, char **argv, run_args *a, bool is_run)
{
    memset(a, 0, sizeof *a);
    static const struct option run_table[] = {
        {"help", no_argument, NULL, 'h'},          {"set", required_argument, NULL, 's'},
        {"out", required_argument, NULL, 'o'},     {"threads", required_argument, NULL, 't'},
        {"stage", required_argument, NULL, 'S'},   {"force", no_argument, NULL, 'f'},
        {"no-cache", no_argument, NULL, 'C'},      {"no-frames", no_argument, NULL, 'N'},
        {"restart", required_argument, NULL, 'r'}, {"continue", required_argument, NULL, 'c'},
        {"gl", required_argument, NULL, 'g'},      {"quiet", no_argument, NULL, 'q'},
        {NULL, 0, NULL, 0},
    };
    static const struct option check_table[] = {
        {"help", no_argument, NULL, 'h'}, {"set", required_argument, NULL, 's'},
        {"quiet", no_argument, NULL, 'q'}, {NULL, 0, NULL, 0},
    };
    const char *cmd = is_run ? "run" : "check";
    err_t e = {0};
    err_code rc = ERR_OK;
    int c;
    cli_getopt_begin();
    while (!rc && (c = getopt_long(argc, argv, ":hq", is_run ? run_table : check_table, NULL)) != -1) {
        switch (c) {
        case 'h': fputs(is_run ? run_help : check_help, stdout); return -1;
        case 's': rc = cli_add_set(a->sets, &a->nsets, MAX_SETS, optarg, &e); break;
        case 'o': a->out = optarg; break;
        case 't': rc = cli_parse_threads(optarg, &a->threads, &e); break;
        case 'S':
            if (strcmp(optarg, "static") != 0)
                rc = err_set(&e, ERR_CLI, "--stage takes 'static' (got '%s')", optarg);
            a->static_only = true;
            break;
        case 'f': a->force = true; break;
        case 'C': a->no_cache = true; break;
        case 'N': a->no_frames = true; break;
        case 'r': a->restart = optarg; break;
        case 'c': a->cont = optarg; break;
        case 'g': a->gl = optarg; break;
        case 'q': report_quiet(true); break;
        default: rc = cli_option_error(argc, argv, cmd, &e); break;
        }
    }
    if (!rc && optind < argc)
        a->scene = argv[optind++];
    if (!rc && optind < argc)
        rc = err_set(&e, ERR_CLI, "one scene at a time (got '%s' and '%s')", a->scene, argv[optind]);
    if (rc) {
        cli_print_error(&e);
        return 2;
    }
    if (a->cont && (a->restart || a->force || (a->out && strcmp(a->out, a->cont)))) {
        cli_usage("--continue DIR continues the run in DIR: it takes no --restart, "
                        "--force or other --out");
        return 2;
    }
    if (!a->scene && a->cont) {
        static char def[OUTDIR_PATH_MAX + 32];
        snprintf(def, sizeof def, "%.*s/scene.yaml", OUTDIR_PATH_MAX, a->cont);
        a->scene = def;
    }
    if (!a->scene) {
        cli_usage("no scene given (usage: rupert %s SCENE)", is_run ? "run" : "check");
        return 2;
    }
    return 0;
}

static int load_scene(const run_args *a, scene_t *s)
{
    err_t e = {0};
    if (scene_load(s, a->scene, a->sets, a->nsets, &e)) {
        cli_print_error(&e);
        return err_exit_status(e.code);
    }
    return 0;
}

/* Everything a run's hooks need: the frames, the output folder and what goes into it. */
typedef struct run_ctx {
    live_frames *live;  /* the frame stream; NULL: none (not asked for, or not started) */
    live_frames *rows;  /* without it, on an MPI rank with frames by rows: its share of the
                           frames' field, so that every rank takes part in each frame */
    bool want_frames;   /* the scene and the options ask for them */
    render_backend backend;
    outdir od;
    const char *out;
    const char *yaml;
} run_ctx;

static err_code on_frame(void *ctx, const run_frame *fr, err_t *e)
{
    run_ctx *c = ctx;
    live_frames *lf = c->live ? c->live : c->rows;
    return lf ? live_frame(lf, fr, e) : ERR_OK;
}

static bool on_frame_behind(void *ctx)
{
    const run_ctx *c = ctx;
    return c->live && live_behind(c->live);
}

static void on_progress(void *ctx, const char *stage, int64_t done, int64_t total, double tn, int64_t broken)
{
    run_ctx *c = ctx;
    err_t ignore = {0};
    outdir_note(&c->od, false, &ignore); /* a killed run leaves a manifest of nearly all it wrote */
    if (report_is_quiet())
        return;
    char extra[128];
    if (!strcmp(stage, "static"))
        snprintf(extra, sizeof extra, "solving equilibrium");
    else
        snprintf(extra, sizeof extra, "step %lld/%lld  2tc_r/L %.3f  broken %lld  %s", (long long)done,
                 (long long)total, tn, (long long)broken, cli_ranks_threads());
    report_progress(stage, done, total, extra);
}

/* The run writes its first file: the folder is made ready (an earlier run's files removed
 * under --force), then scene.yaml, then the frame stream starts. */
static err_code on_outputs(void *ctx, const scene_t *s, err_t *e)
{
    run_ctx *c = ctx;
    err_code rc = outdir_begin(&c->od, e);
    if (rc)
        return rc;
    size_t len = strlen(c->out) + 16;
    char *path = malloc(len);
    if (!path)
        return err_set(e, ERR_NOMEM, "cannot name scene.yaml");
    snprintf(path, len, "%s/scene.yaml", c->out);
    FILE *sf = outfile_open(path, e);
    if (sf)
        fputs(c->yaml ? c->yaml : "", sf);
    rc = sf ? outfile_close(sf, path, e) : ERR_IO;
    free(path);
    if (rc)
        return rc;
    if (c->want_frames)
        c->live = live_start(s, c->out, c->backend, &stop_flag); /* NULL: the hooks do nothing */
    if (c->want_frames && !c->live && par_size() > 1)
        c->rows = live_start_rank(s); /* the other ranks send their rows all the same */
    return outdir_note(&c->od, true, e);
}

int cmd_run(int argc, char **argv)
{
    catch_stop_signals();
    run_args a;
    int rc0 = parse_args(argc, argv, &a, true);
    if (rc0)
        return rc0 < 0 ? 0 : rc0;
    scene_t s;
    if ((rc0 = load_scene(&a, &s)))
        return rc0;
    if (a.threads)
        omp_set_num_threads(a.threads);
    char out[OUTDIR_PATH_MAX + 64], cache[OUTDIR_PATH_MAX + 64];
    if (a.out && strlen(a.out) > OUTDIR_PATH_MAX) {
        cli_usage("--out is %zu bytes long; expected at most %d bytes", strlen(a.out),
                OUTDIR_PATH_MAX);
        return 2;
    }
    if (a.cont)
        a.out = a.cont;
    if (a.out)
        snprintf(out, sizeof out, "%s", a.out);
    else
        snprintf(out, sizeof out, "outputs/%s", s.name);
    char tmp[OUTDIR_PATH_MAX + 64];
    snprintf(tmp, sizeof tmp, "%s", out);
    snprintf(cache, sizeof cache, "%s/.cache", dirname(tmp));
    err_t e = {0};
    int64_t rstep = 0;
    char rpath[1024] = "";
    if (a.restart) {
        const char *colon = strrchr(a.restart, ':');
        char *end = NULL;
        if (colon)
            rstep = strtoll(colon + 1, &end, 10);
        if (!colon || !end || *end || rstep < 0 || colon - a.restart >= (long)sizeof rpath) {
            cli_usage("--restart wants FILE:STEP, e.g. outputs/case2/run.h5:400 (got '%s')", a.restart);
            return 2;
        }
        snprintf(rpath, sizeof rpath, "%.*s", (int)(colon - a.restart), a.restart);
        if (access(rpath, R_OK) != 0) {
            err_t re = {0};
            err_set(&re, ERR_RESTART, "cannot read restart file %s: %s", rpath, strerror(errno));
            cli_print_error(&re);
            return 2;
        }
        char *rr = realpath(rpath, NULL), *ro = realpath(out, NULL);
        size_t lo = ro ? strlen(ro) : 0;
        bool inside = rr && ro && !strncmp(rr, ro, lo) && rr[lo] == '/';
        free(rr), free(ro);
        if (inside) {
            cli_usage("--restart reads %s, inside the output folder %s; to continue the "
                            "run in its folder, give --continue %s\n", rpath, out, out);
            return 2;
        }
    } else if (a.cont) {
        snprintf(rpath, sizeof rpath, "%s/run.h5", out);
        if (access(rpath, R_OK) != 0) {
            err_t re = {0};
            err_set(&re, ERR_RESTART, "--continue %s: cannot read %s: %s", out, rpath, strerror(errno));
            cli_print_error(&re);
            return 2;
        }
        if (restart_last(rpath, &rstep, &e)) {
            cli_print_error(&e);
            return 2;
        }
    }
    /* The restart point is read and checked against the scene before the folder is touched. */
    if ((a.restart || a.cont) && restart_check(rpath, rstep, &s, &e)) {
        cli_print_error(&e);
        return 2;
    }
    if (a.cont && s.render.on && !a.no_frames)
        report_log("frames are not continued (rupert render %s draws them from the snapshots)", out);
    run_ctx c = {.out = out,
                 .want_frames = s.render.on && s.dynamics.on && !a.static_only && !a.no_frames && !a.cont};
    if (c.want_frames) {
        render_error re = {0};
        const char *gl = a.gl ? a.gl : s.render.gl;
        if (render_backend_parse(gl[0] ? gl : "osmesa", &c.backend, &re) != RENDER_OK) {
            cli_usage("%s", re.msg);
            return 2;
        }
    }
    outdir_opts oo = {.mode = a.cont ? OUTDIR_CONTINUE : a.force ? OUTDIR_FORCE : OUTDIR_NEW, .scene = a.scene};
    /* Rank 0 of an MPI run holds the folder and writes every file; the others step their
     * rows of the plate and write nothing (docs/scaling.md). */
    bool refused = par_root() && outdir_open(&c.od, out, &oo, &e);
    if (par_bcast_int(refused)) {
        if (!par_root())
            return 2;
        cli_print_error(&e);
        return err_exit_status(e.code);
    }
    if (!par_root()) {
        run_opts o = {.out_dir = out, .cache_dir = a.no_cache ? NULL : cache, .static_only = a.static_only,
                      .restart_h5 = a.restart || a.cont ? rpath : NULL, .restart_step = rstep,
                      .restart_in_place = a.cont != NULL, .stop = &stop_flag};
        if (c.want_frames) { /* its rows of each frame's field, to rank 0 */
            c.rows = live_start_rank(&s);
            o.hooks.ctx = &c;
            o.hooks.frame = on_frame;
            o.hooks.frame_every = s.render.every;
        }
        run_result r;
        err_code rc = run_scene(&s, &o, &r, &e);
        run_result_free(&r);
        live_free(c.rows);
        if (rc && rc != ERR_RANKS && rc != ERR_INTERRUPTED && err_exit_status(rc) != 2)
            cli_print_error(&e); /* rank 0 prints the errors all ranks share */
        return err_exit_status(rc);
    }
    char *yaml = scene_yaml_text(&s);
    c.yaml = yaml;
    if (a.cont)
        report_log("%s: continuing from step %lld (%s)", out, (long long)rstep, cli_ranks_threads());
    else
        report_log("%s -> %s (%s)", a.scene, out, cli_ranks_threads());
    int cores = par_cores();
    if (par_size() > 1 && cores > 0 && (cores < omp_get_max_threads() || (c.want_frames && cores < 2)))
        report_log("warning: rank 0 may run on %d core%s only, for %d thread%s%s: mpirun binds each rank to a "
                   "core unless given --bind-to none (or --map-by slot:PE=N)", cores, cores == 1 ? "" : "s",
                   omp_get_max_threads(), omp_get_max_threads() == 1 ? "" : "s",
                   c.want_frames ? " and the frames" : "");

    run_opts o = {.out_dir = out, .cache_dir = a.no_cache ? NULL : cache, .scene_yaml = yaml,
                  .static_only = a.static_only, .restart_h5 = a.restart || a.cont ? rpath : NULL,
                  .restart_step = rstep, .restart_in_place = a.cont != NULL, .stop = &stop_flag};
    o.hooks.ctx = &c;
    o.hooks.progress = on_progress;
    o.hooks.outputs = on_outputs;
    if (c.want_frames) {
        o.hooks.frame = on_frame;
        o.hooks.frame_behind = on_frame_behind;
        o.hooks.frame_every = s.render.every;
    }
    run_result r;
    err_code rc = run_scene(&s, &o, &r, &e);
    report_clear();
    if (c.live)
        live_release(c.live); /* a run that ended before FRAMES_RANGE_TN */
    if (!c.od.began && (err_exit_status(rc) == 2 || r.nodes == 0)) {
        /* Refused before its first file (DT_UNSTABLE, EPS_B_TOO_LOW, a bad restart point):
         * the folder is left as it was; only the static cache may have grown. */
        outdir_close(&c.od, false, NULL);
        run_result_free(&r);
        free(yaml);
        cli_print_error(&e);
        return err_exit_status(rc);
    }
    err_t e2 = {0};
    if (!c.od.began && on_outputs(&c, &s, &e2)) {
        cli_print_error(&e2);
        e2 = (err_t){0};
    }
    if (rc == ERR_OK || r.nodes > 0) {
        err_t es = {0};
        if (run_write_summary(&s, &r, out, &es) && rc == ERR_OK) {
            rc = es.code;
            e = es;
        }
    }
    if (c.live && (rc == ERR_OK || r.nodes > 0) && live_summary(c.live, out, &e2) && rc == ERR_OK)
        rc = e2.code, e = e2;
    outdir_note(&c.od, true, &e2);
    if (rc == ERR_OK) {
        report_log("static: sigma_e max %.2f MPa, min %.2f MPa, bond strain max %.5f, %s %d iterations, "
                "residual %.2e, %.2f s%s",
                r.ps.ext.smax * 1e-6, r.ps.ext.smin * 1e-6, r.ps.bond_strain_max,
                r.ps.stats.method ? r.ps.stats.method : "-", r.ps.stats.iterations,
                r.ps.stats.relative_residual, r.seconds_static, r.ps.from_cache ? " (cached solution)" : "");
        if (r.dynamic)
            report_log("dynamic: %lld steps, %lld bonds broken, %.2f s, %.1f M node-steps/s, energy budget residual %.2e",
                    (long long)r.steps, (long long)r.broken, r.seconds_dynamic,
                    r.node_steps_per_second * 1e-6, r.budget_residual);
        if (r.dynamic && r.ranks > 1)
            report_log("dynamic on %s: rank 0 %.2f s in halo exchanges, %.2f s in gathers, %.2f s writing "
                       "outputs; halo %.1f kB per step", cli_ranks_threads(), r.seconds_halo, r.seconds_gather,
                       r.seconds_output, r.halo_bytes_per_step * 1e-3);
    }
    /* After the dynamic stage a signal skips the stages not yet begun; one that has begun
     * (the panels, the analysis) finishes its files. */
    if (rc == ERR_OK && s.render.on && !a.no_frames && !stop_flag) {
        err_t ep = {0};
        const char *gl = a.gl ? a.gl : s.render.gl;
        report_progress("panels", 0, 1, "drawing the figure panels");
        if (cli_render_panels(out, gl, &ep))
            fprintf(stderr, "rupert: warning: figure panels not drawn: %s\n", ep.msg);
        report_clear();
        outdir_note(&c.od, true, &ep);
    }
    if (rc == ERR_OK && s.analysis.on && r.dynamic && !stop_flag) {
        report_progress("analysis", 0, 1, "fragments, cracks, speeds");
        report_clear();
        cli_analyze_opts ao = cli_analyze_defaults();
        ao.plots = s.analysis.plots, ao.quiet = report_is_quiet();
        err_t ea = {0};
        if (cli_analyze_dir(out, &ao, &ea)) {
            rc = ea.code; /* printed at the end */
            e = ea;
        }
        outdir_note(&c.od, true, &ea);
    }
    if (c.live) {
        err_t ef = {0};
        if (live_finish(c.live, out, r.counts.frame_lent, r.steps, &ef)) {
            if (rc == ERR_OK)
                rc = ef.code, e = ef;
            else
                fprintf(stderr, "rupert: warning: %s\n", ef.msg);
        }
        live_free(c.live);
    }
    live_free(c.rows);
    if (rc == ERR_OK || r.nodes > 0) { /* the peak memory with every output written */
        err_t es = {0};
        if (run_write_memory(&r, out, &es) && rc == ERR_OK)
            rc = es.code, e = es;
    }
    if (stop_flag && !r.interrupted && (rc == ERR_OK || r.nodes > 0)) {
        /* A signal after the dynamic stage: the summary says so, and so does the status. */
        err_t es = {0};
        if (summary_put(out, "interrupted", "true", &es) && rc == ERR_OK)
            rc = es.code, e = es;
        if (rc == ERR_OK)
            rc = err_set(&e, ERR_INTERRUPTED, "interrupted after the dynamic stage; run.h5 is complete, "
                                              "and the stages not yet begun were skipped");
    }
    err_t em = {0};
    if (outdir_close(&c.od, true, &em))
        fprintf(stderr, "rupert: warning: %s\n", em.msg);
    run_result_free(&r);
    free(yaml);
    if (rc) {
        rc = outfile_disk_check(out, &e);
        cli_print_error(&e);
        return err_exit_status(rc);
    }
    return 0;
}

int cmd_check(int argc, char **argv)
{
    run_args a;
    int rc0 = parse_args(argc, argv, &a, false);
    if (rc0)
        return rc0 < 0 ? 0 : rc0;
    scene_t s;
    if ((rc0 = load_scene(&a, &s)))
        return rc0;
    err_t e = {0};
    derived_t d;
    if (derive_scene(&s, &d, &e)) {
        cli_print_error(&e);
        return 2;
    }
    const material_props *mp = &d.mp;
    scene_write_yaml(&s, stdout);
    size_t n = lattice_count_nodes(&s);
    lattice_t lat;
    size_t nb = 0;
    if (lattice_create(&lat, &s, &e) == ERR_OK) {
        nb = lat.nbonds;
        lattice_destroy(&lat);
    }
    printf("derived:\n");
    printf("  lambda_Pa: %.6g\n  mu_Pa: %.6g\n  kappa_Pa: %.6g\n", mp->lambda, mp->mu, mp->kappa);
    printf("  c_l: %.6f   # m/s\n  c_s: %.6f   # m/s\n  c_r: %.6f   # m/s\n  c_r_over_c_s: %.6f\n",
           mp->cl, mp->cs, mp->cr, mp->eta);
    printf("  k_n: %.6g   # 1/s^2\n  k_t: %.6g   # 1/s^2\n", d.kn, d.kt);
    printf("  rho_cr2_Pa: %.6g   # stress unit of the normalised output\n", d.rho_cr2);
    printf("  nodes: %zu\n  bonds: %zu\n", n, nb);
    printf("  node_area_m2: %.6g\n", d.node_area);
    if (s.fracture.on) {
        toughness_t t = d.tough;
        printf("  eps_b: %.6g   # at lattice.a%s\n", t.eps_b,
               t.input == TOUGH_EPS_B ? ", as given" : t.input == TOUGH_G_C ? ", from G_c" : ", from K_Ic");
        printf("  G_c_J_per_m2: %.6g   # G_c = C E' eps_b^2 a\n", t.G_c);
        printf("  K_Ic_Pa_sqrt_m: %.6g   # K_Ic = sqrt(G_c E')\n", t.K_Ic);
        printf("  strength_MPa: %.6g   # E' eps_b\n", t.strength * 1e-6);
        printf("  E_prime_Pa: %.6g\n  toughness_C: %.6g\n", t.E_prime, t.C);
    }
    if (s.dynamics.on) {
        printf("  dt_s: %.6g\n  dt_max_s: %.6g   # damped Verlet limit 4/(zeta + sqrt(zeta^2 + 4 omega_max^2))\n"
               "  dt_factor_max: %.9g\n", d.dt,
               d.dt_max, d.dt_factor_max);
        printf("  steps: %lld\n  zeta_per_s: %.6g\n", (long long)d.steps, d.zeta_per_s);
        if (derive_check_dt(&s, &d, &e)) {
            cli_print_error(&e);
            return 2;
        }
    }
    return 0;
}
