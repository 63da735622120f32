/* test_scene.c: the scene loader: bad-scene corpus, --set, base files, round trip, shipped scenes. */
#include <ctype.h>
#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "scene.h"
#include "testlib.h"

/* One bad scene: the error it must give and where.  file_end: the file named in the error
 * (a base file for errors inherited from one); NULL means the scene's own file. */
typedef struct bad_case {
    const char *file;
    err_code code;
    const char *key;
    int line;
    const char *file_end;
} bad_case;

static const bad_case bad[] = {
    {"syntax.yaml", ERR_SCENE_SYNTAX, "", 6, NULL},
    {"unknown-key.yaml", ERR_SCENE_UNKNOWN_KEY, "material.youngs", 3, NULL},
    {"unknown-section.yaml", ERR_SCENE_UNKNOWN_KEY, "prestres", 6, NULL},
    {"duplicate-key.yaml", ERR_SCENE_DUPLICATE_KEY, "plate.size", 4, NULL},
    {"wrong-type.yaml", ERR_SCENE_TYPE, "lattice.a", 5, NULL},
    {"wrong-type-int.yaml", ERR_SCENE_TYPE, "render.crf", 7, NULL},
    {"missing-size.yaml", ERR_SCENE_MISSING, "plate.size", 2, NULL},
    {"missing-eps0.yaml", ERR_SCENE_MISSING, "prestress.eps0", 6, NULL},
    {"missing-udot.yaml", ERR_SCENE_MISSING, "impact.udot_r", 7, NULL},
    {"missing-eps-b.yaml", ERR_SCENE_MISSING, "fracture.eps_b", 6, NULL},
    {"negative-size.yaml", ERR_SCENE_RANGE, "plate.size", 3, NULL},
    {"zero-spacing.yaml", ERR_SCENE_RANGE, "lattice.a", 5, NULL},
    {"nu-unstable.yaml", ERR_SCENE_UNSTABLE_NETWORK, "material.nu", 3, NULL},
    {"hole-too-large.yaml", ERR_SCENE_HOLE_TOO_LARGE, "impact.hole_diameter", 9, NULL},
    {"too-large.yaml", ERR_SCENE_TOO_LARGE, "lattice.a", 5, NULL},
    {"bad-word.yaml", ERR_SCENE_CHOICE, "material.plane", 3, NULL},
    {"not-mapping.yaml", ERR_SCENE_STRUCTURE, "material", 2, NULL},
    {"impact-without-dynamics.yaml", ERR_SCENE_INCONSISTENT, "impact", 6, NULL},
    {"odd-width.yaml", ERR_SCENE_RANGE, "render.width", 7, NULL},
    {"times-not-increasing.yaml", ERR_SCENE_RANGE, "output.snapshot_times", 7, NULL},
    {"window-short.yaml", ERR_SCENE_TYPE, "render.window", 7, NULL},
    {"alias.yaml", ERR_SCENE_SYNTAX, "lattice.a", 5, NULL},
    {"two-documents.yaml", ERR_SCENE_SYNTAX, "", 6, NULL},
    {"not-a-scene.yaml", ERR_SCENE_STRUCTURE, "", 2, NULL},
    {"base-missing.yaml", ERR_SCENE_IO, "base", 2, NULL},
    {"base-cycle-a.yaml", ERR_SCENE_STRUCTURE, "base", 2, "base-cycle-b.yaml"},
    {"base-cycle-b.yaml", ERR_SCENE_STRUCTURE, "base", 2, "base-cycle-a.yaml"},
    {"base-with-error.yaml", ERR_SCENE_UNSTABLE_NETWORK, "material.nu", 3, "nu-unstable.yaml"},
    {"name-duplicate.yaml", ERR_SCENE_DUPLICATE_KEY, "scene.name", 2, NULL},
    {"bad-name.yaml", ERR_SCENE_RANGE, "scene.name", 3, NULL},
    {"range-empty.yaml", ERR_SCENE_RANGE, "render.range", 7, NULL},
    {"eps0-too-large.yaml", ERR_SCENE_RANGE, "prestress.eps0", 7, NULL},
    {"dotted-key.yaml", ERR_SCENE_STRUCTURE, "render.queue_mb", 6, NULL},
};
#define NBAD ((int)(sizeof bad / sizeof bad[0]))

static bool ends_with(const char *s, const char *tail)
{
    size_t n = strlen(s), m = strlen(tail);
    return n >= m && strcmp(s + n - m, tail) == 0;
}

static void test_bad_corpus(void)
{
    int kinds = 0;
    bool seen[ERR_COUNT] = {false};
    for (int i = 0; i < NBAD; i++) {
        const bad_case *b = &bad[i];
        char path[1024], prop[256], where[1200];
        snprintf(path, sizeof path, "%s/tests/scenes_bad/%s", RUPERT_SOURCE_DIR, b->file);
        scene_t s;
        err_t e = {0};
        err_code rc = scene_load(&s, path, NULL, 0, &e);
        err_format(&e, where, sizeof where);
        const char *want_file = b->file_end ? b->file_end : b->file;
        bool ok = rc == b->code && e.code == b->code && strcmp(e.key, b->key) == 0 &&
                  e.line == b->line && ends_with(e.file, want_file) && e.msg[0];
        snprintf(prop, sizeof prop, "bad scene %s gives %s at %s:%d key '%s'", b->file,
                 err_name(b->code), want_file, b->line, b->key);
        t_check(ok, prop, "got %s, %s", err_name(rc), where);
        if (!seen[b->code])
            kinds++;
        seen[b->code] = true;
    }
    /* A kind of bad scene is a file of the corpus; the two halves of the base cycle are one. */
    int distinct = NBAD - 1;
    t_check(distinct >= 14, "the corpus holds at least 14 distinct kinds of bad scene", "%d kinds",
            distinct);
    t_check(kinds >= 13, "the corpus reaches every scene-file error code (13 of error.h)",
            "%d codes", kinds);

    /* Every file of the corpus is in the table above: none sits there untested. */
    char dir[1024];
    snprintf(dir, sizeof dir, "%s/tests/scenes_bad", RUPERT_SOURCE_DIR);
    DIR *d = opendir(dir);
    int files = 0, listed = 0;
    for (struct dirent *de; d && (de = readdir(d));) {
        if (!ends_with(de->d_name, ".yaml"))
            continue;
        files++;
        for (int i = 0; i < NBAD; i++)
            if (strcmp(bad[i].file, de->d_name) == 0) {
                listed++;
                break;
            }
    }
    if (d)
        closedir(d);
    t_check(files == NBAD && listed == NBAD, "every file in tests/scenes_bad/ has its expected error",
            "%d files, %d listed, %d cases", files, listed, NBAD);

    /* The message is usable on its own: a misspelt key gets the right suggestion. */
    scene_t s;
    err_t e = {0};
    scene_load(&s, t_src("tests/scenes_bad/unknown-key.yaml"), NULL, 0, &e);
    t_check(strstr(e.msg, "'material.E'") != NULL, "an unknown key suggests the closest known key",
            "%s", e.msg);
    scene_load(&s, t_src("tests/scenes_bad/nu-unstable.yaml"), NULL, 0, &e);
    t_check(strstr(e.msg, "0.25") != NULL, "an unstable nu says the allowed limit", "%s", e.msg);
    err_code rc = scene_load(&s, t_src("tests/scenes_bad/no-such.yaml"), NULL, 0, &e);
    t_check(rc == ERR_SCENE_IO && err_exit_status(rc) == 2, "a missing scene file is bad input (exit 2)",
            "%s", err_name(rc));
}

/* Loads in-memory text as if it were the file at rel (so base: resolves beside it). */
static err_code load_text(scene_t *s, const char *text, const char *rel, const char *const *sets,
                          int nsets, err_t *e)
{
    return scene_load_text(s, text, strlen(text), t_src(rel), sets, nsets, e);
}

static const char *small = "plate: {size: 0.02}\nlattice: {a: 2.0e-4}\n";

static void test_sections(void)
{
    scene_t s;
    err_t e = {0};
    t_check(load_text(&s, small, "tests/small.yaml", NULL, 0, &e) == ERR_OK, "a scene of plate and lattice loads",
            "%s", e.msg);
    t_check(!s.prestress.on && !s.impact.on && !s.fracture.on && !s.dynamics.on && !s.render.on &&
                !s.analysis.on,
            "absent sections are off", "%s", "");
    t_check(strcmp(s.name, "small") == 0, "the name defaults to the file name without extension",
            "'%s'", s.name);
    t_close(s.material.E, 70e9, 0, "material defaults to glass: E");
    t_close(s.statics.tol, 1e-10, 0, "static.tol defaults to 1e-10");
    t_close(s.prestress.width, 0.02 / 20, 1e-18, "prestress.width defaults to plate.size / 20");

    const char *empty = "plate: {size: 0.02}\nlattice: {a: 2.0e-4}\nrender: {}\nanalysis:\n"
                        "fracture: {eps_b: 0.003}\ndynamics: false\n";
    t_check(load_text(&s, empty, "tests/x.yaml", NULL, 0, &e) == ERR_OK, "empty sections load", "%s", e.msg);
    t_check(s.render.on && s.render.width == 1280 && s.render.height == 720 && s.render.mp4,
            "render: {} is on with defaults (1280 x 720, mp4)", "%d x %d", s.render.width, s.render.height);
    t_check(s.analysis.on && s.analysis.nc_points == 30, "a null section (analysis:) is on with defaults", "%s", "");
    t_check(s.fracture.on && s.fracture.faces == FACES_FREE && s.fracture.measure == MEASURE_TOTAL,
            "fracture defaults: crack_faces free, measure total", "%s", "");
    t_check(!s.dynamics.on, "a section set to false is off", "%s", "");
    t_check(strcmp(s.render.colormap, "coolwarm") == 0, "colormap auto resolves by field (sigma_max: coolwarm)",
            "%s", s.render.colormap);

    const char *top = "name: my-run\ndescription: \"a test\"\nplate: {size: 0.02}\nlattice: {a: 2.0e-4}\n";
    t_check(load_text(&s, top, "tests/x.yaml", NULL, 0, &e) == ERR_OK &&
                strcmp(s.name, "my-run") == 0 && strcmp(s.description, "a test") == 0,
            "top-level name: and description: are scene.name and scene.description", "'%s'", s.name);
}

static void test_sets(void)
{
    scene_t s;
    err_t e = {0};
    const char *case2 = "scenes/paper/case2.yaml";
    const char *path = t_src(case2);

    const char *num[] = {"lattice.a=2e-4", "prestress.m=3"};
    t_check(scene_load(&s, path, num, 2, &e) == ERR_OK && s.lattice.a == 2e-4 && s.prestress.m == 3,
            "--set overrides numbers", "a = %g, m = %g (%s)", s.lattice.a, s.prestress.m, e.msg);
    const char *word[] = {"fracture.crack_faces=free", "material.plane=stress"};
    t_check(scene_load(&s, path, word, 2, &e) == ERR_OK && s.fracture.faces == FACES_FREE &&
                s.material.plane == PLANE_STRESS,
            "--set overrides words", "%s", e.msg);
    const char *list[] = {"render.window=[0,0,1e-3,1e-3]", "output.snapshot_times=[0.5, 1]"};
    t_check(scene_load(&s, path, list, 2, &e) == ERR_OK && s.render.window_on &&
                s.render.window[2] == 1e-3 && s.render.window[3] == 1e-3 && s.output.n_times == 2 &&
                s.output.times[1] == 1.0,
            "--set takes flow lists", "%s", e.msg);
    t_check(s.render.on && s.render.width == 1280, "--set of a key inside an absent section switches it on",
            "render.on %d", s.render.on);
    const char *on[] = {"render.width=640"};
    t_check(scene_load(&s, path, on, 1, &e) == ERR_OK && s.render.on && s.render.width == 640 &&
                s.render.height == 720,
            "--set render.width=640 turns render on, other keys default", "%d x %d", s.render.width,
            s.render.height);
    const char *off[] = {"impact=false", "dynamics=off"};
    t_check(scene_load(&s, path, off, 2, &e) == ERR_OK && !s.impact.on && !s.dynamics.on &&
                s.fracture.on,
            "--set SECTION=false switches a section off", "%s", e.msg);
    const char *text[] = {"description=Case 2: fast", "name=c2-fast"};
    t_check(scene_load(&s, path, text, 2, &e) == ERR_OK && !strcmp(s.description, "Case 2: fast") &&
                !strcmp(s.name, "c2-fast"),
            "--set of text keys takes the text as written", "'%s'", s.description);
    const char *modes[] = {"auto", "per_frame", "symlog"};
    for (int m = 0; m < 3; m++) {
        char set[64];
        snprintf(set, sizeof set, "render.range=%s", modes[m]);
        const char *one[] = {set};
        t_check(scene_load(&s, path, one, 1, &e) == ERR_OK && !strcmp(s.render.range, modes[m]),
                "render.range takes auto, per_frame and symlog", "%s: '%s' %s", set, s.render.range, e.msg);
    }
    const char *order[] = {"impact.udot_r=20", "impact.udot_r=8"};
    t_check(scene_load(&s, path, order, 2, &e) == ERR_OK && s.impact.udot_r == 8,
            "--set overrides apply in order, the last wins", "%g", s.impact.udot_r);

    struct {
        const char *set;
        err_code code;
        const char *key;
    } badset[] = {
        {"render.width", ERR_SCENE_SET, "render.width"},
        {"=640", ERR_SCENE_SET, ""},
        {"render..width=1", ERR_SCENE_SET, "render..width"},
        {"render.window=[0,0", ERR_SCENE_SET, "render.window"},
        {"render.wdth=640", ERR_SCENE_UNKNOWN_KEY, "render.wdth"},
        {"render.width=abc", ERR_SCENE_TYPE, "render.width"},
        {"render.range=loud", ERR_SCENE_TYPE, "render.range"},
        {"render.range=[0.1, -0.1]", ERR_SCENE_RANGE, "render.range"},
        {"render.width=641", ERR_SCENE_RANGE, "render.width"},
        {"plate.shape=hexagon", ERR_SCENE_CHOICE, "plate.shape"},
        {"render.layers=false", ERR_SCENE_STRUCTURE, "render.layers"},
        {"lattice.a=1e-9", ERR_SCENE_TOO_LARGE, "lattice.a"},
        {"impact.hole_diameter=0.06", ERR_SCENE_HOLE_TOO_LARGE, "impact.hole_diameter"},
        {"material.nu=0.3", ERR_SCENE_UNSTABLE_NETWORK, "material.nu"},
        {"dynamics=false", ERR_SCENE_INCONSISTENT, "impact"},
    };
    for (size_t i = 0; i < sizeof badset / sizeof badset[0]; i++) {
        const char *sets[] = {"lattice.a=2e-4", badset[i].set};
        err_code rc = scene_load(&s, path, sets, 2, &e);
        char prop[256];
        bool at_set = strcmp(e.file, "--set") == 0 && e.line == 2;
        /* An inconsistency between a file key and a --set is reported where the file says it. */
        if (badset[i].code == ERR_SCENE_INCONSISTENT)
            at_set = ends_with(e.file, "base.yaml");
        snprintf(prop, sizeof prop, "bad --set '%s' gives %s for key '%s' at --set #2", badset[i].set,
                 err_name(badset[i].code), badset[i].key);
        t_check(rc == badset[i].code && strcmp(e.key, badset[i].key) == 0 && at_set, prop,
                "got %s at %s:%d key '%s': %s", err_name(rc), e.file, e.line, e.key, e.msg);
    }
}

static void test_base(void)
{
    scene_t s, b;
    err_t e = {0};
    t_check(scene_load(&b, t_src("scenes/paper/base.yaml"), NULL, 0, &e) == ERR_OK, "paper base loads",
            "%s", e.msg);
    t_check(scene_load(&s, t_src("scenes/paper/case1.yaml"), NULL, 0, &e) == ERR_OK, "paper case 1 loads",
            "%s", e.msg);
    t_check(s.impact.udot_r == 8 && b.impact.udot_r == 15, "case 1 overrides udot_r (8 m/s over 15)",
            "%g", s.impact.udot_r);
    t_check(s.prestress.m == 5 && s.impact.hole_diameter == 2.4e-3 && s.fracture.eps_b == 0.003 &&
                s.fracture.faces == FACES_STUDY && s.lattice.a == 1e-4 && s.plate.size == 0.06 &&
                s.dynamics.on && s.analysis.on && !s.render.on,
            "case 1 inherits every other value of the base", "%s", "");
    t_check(strcmp(s.name, "paper-case1") == 0 && strcmp(b.name, "paper-base") == 0,
            "each scene keeps its own name", "%s / %s", s.name, b.name);

    const char *noname = "base: base.yaml\nprestress: {m: 2}\n";
    t_check(load_text(&s, noname, "scenes/paper/inline.yaml", NULL, 0, &e) == ERR_OK &&
                strcmp(s.name, "inline") == 0 && s.prestress.m == 2 && s.prestress.eps0 == 0.002 &&
                s.prestress.R_over_L == 0.84,
            "a base's name is not inherited; nested keys merge key by key", "%s (%s)", s.name, e.msg);
    const char *over = "base: base.yaml\nimpact: false\nrender: {fps: 60}\n";
    t_check(load_text(&s, over, "scenes/paper/inline.yaml", NULL, 0, &e) == ERR_OK && !s.impact.on &&
                s.render.on && s.render.fps == 60,
            "a scene can switch off an inherited section and add one", "%s", e.msg);

    scene_t c2;
    t_check(scene_load(&c2, t_src("scenes/case2.yaml"), NULL, 0, &e) == ERR_OK, "scenes/case2.yaml loads",
            "%s", e.msg);
    t_check(c2.output.n_times == 4 && c2.output.times[0] == 0.11 && c2.output.times[3] == 1.2 &&
                c2.render.on && c2.render.width == 1280 && c2.render.height == 720 && c2.render.mp4 &&
                c2.impact.udot_r == 15 && c2.fracture.faces == FACES_STUDY && !strcmp(c2.name, "case2"),
            "case2.yaml: two levels of base plus snapshots and render", "%s", "");
}

static bool same_scene(const scene_t *a, const scene_t *b) { return scene_equal(a, b); }

static bool round_trip(const scene_t *s, const char *what)
{
    char *buf = NULL;
    size_t len = 0;
    FILE *f = open_memstream(&buf, &len);
    scene_write_yaml(s, f);
    fclose(f);
    scene_t r;
    err_t e = {0};
    err_code rc = scene_load_text(&r, buf, len, s->path, NULL, 0, &e);
    char prop[256];
    snprintf(prop, sizeof prop, "round trip: %s written as YAML loads back to the same struct", what);
    bool ok = t_check(rc == ERR_OK && same_scene(s, &r), prop, "%s", rc ? e.msg : "");
    if (!ok && rc == ERR_OK) {
        const unsigned char *x = (const void *)s, *y = (const void *)&r;
        size_t at = 0;
        while (at < sizeof *s && x[at] == y[at])
            at++;
        printf("first difference at byte %zu of %zu\n", at, sizeof *s);
    }
    if (!ok)
        fputs(buf, stdout);
    free(buf);
    return ok;
}

static void test_round_trip(void)
{
    scene_t s;
    err_t e = {0};
    const char *full =
        "scene: {name: rt, description: \"quotes \\\" and \\\\ and a\\ttab\"}\n"
        "material: {E: 6.5e10, nu: 0.22, rho: 2480, plane: stress}\n"
        "plate: {shape: disk, size: 0.05}\nlattice: {a: 3.3e-4, angle: 15}\n"
        "prestress: {profile: erfc, eps0: -0.0011, m: 2.5, R_over_L: 0.3, width: 0.004}\n"
        "static: {tol: 1e-8, max_iter: 500, solver: cg}\n"
        "impact: {hole_diameter: 0.003, udot_r: 12.5}\n"
        "fracture: {eps_b: 0.0031, measure: elastic, crack_faces: study, eps_b_scatter: 0.05, "
        "seed: 18446744073709551615}\n"
        "dynamics: {dt_factor: 0.3, zeta: 0, t_end: 0.7, series_every: 3 }\n"
        "output: {snapshot_every: 0.1, snapshot_times: [0.1, 0.2], static_h5: false}\n"
        "render: {width: 640, height: 480, fps: 24, crf: 30, every: 2, field: speed, colormap: viridis,\n"
        "  range: [-1.5, 2], layers: {cracks: false, fragments: true, fronts: false, labels: false,\n"
        "  scalebar: false}, magnify: 50, window: [-0.001, -0.002, 0.003, 0.004], bonds: true,\n"
        "  png: false, mp4: false, gl: egl, preset: superfast, queue_mb: 300}\n"
        "analysis: {min_fragment_area: 1e-6, speed_window: 5, chains: 2, nc_points: 12, plots: false}\n";
    t_check(load_text(&s, full, "tests/rt.yaml", NULL, 0, &e) == ERR_OK, "a scene setting every key loads",
            "%s", e.msg);
    t_check(s.fracture.seed == UINT64_MAX && s.render.window[3] == 0.004 && !strcmp(s.render.range, "fixed") &&
                s.render.vmin == -1.5 && s.prestress.profile == PROFILE_ERFC && s.render.queue_mb == 300 &&
                !strcmp(s.render.preset, "superfast") &&
                !strcmp(s.description, "quotes \" and \\ and a\ttab"),
            "every key of that scene is read", "seed %llu", (unsigned long long)s.fracture.seed);
    round_trip(&s, "a scene setting every key");
    load_text(&s, small, "tests/small.yaml", NULL, 0, &e);
    round_trip(&s, "a minimal scene (defaults, sections off)");
}

/* Every shipped scene loads and writes back to itself. */
static int walk_scenes(const char *dir)
{
    int n = 0;
    DIR *d = opendir(dir);
    for (struct dirent *de; d && (de = readdir(d));) {
        if (de->d_name[0] == '.')
            continue;
        char path[1024];
        snprintf(path, sizeof path, "%s/%s", dir, de->d_name);
        struct stat st;
        if (stat(path, &st) != 0)
            continue;
        if (S_ISDIR(st.st_mode)) {
            n += walk_scenes(path);
        } else if (ends_with(de->d_name, ".yaml")) {
            scene_t s;
            err_t e = {0};
            char prop[1200], msg[1200];
            err_code rc = scene_load(&s, path, NULL, 0, &e);
            err_format(&e, msg, sizeof msg);
            snprintf(prop, sizeof prop, "shipped scene %s loads", path + strlen(RUPERT_SOURCE_DIR) + 1);
            t_check(rc == ERR_OK, prop, "%s", rc ? msg : s.name);
            snprintf(prop, sizeof prop, "shipped scene %s has a one-line description",
                     path + strlen(RUPERT_SOURCE_DIR) + 1);
            t_check(s.description[0] && !strchr(s.description, '\n'), prop, "'%s'", s.description);
            if (rc == ERR_OK)
                round_trip(&s, path + strlen(RUPERT_SOURCE_DIR) + 1);
            n++;
        }
    }
    if (d)
        closedir(d);
    return n;
}

static void test_shipped(void)
{
    int n = walk_scenes(t_src("scenes"));
    t_check(n >= 12, "scenes/ ships the six cases, their base, case2 and the verification scenes",
            "%d scenes", n);
    scene_t s;
    err_t e = {0};
    static const struct {
        const char *file;
        double udot, m, eps0;
    } table[] = {{"case1", 8, 5, 0.002},  {"case2", 15, 5, 0.002}, {"case3", 15, 5, 0.001},
                 {"case4", 15, 5, 0.0005}, {"case5", 15, 3, 0.002}, {"case6", 15, 2, 0.002}};
    for (int i = 0; i < 6; i++) {
        char rel[64], prop[128];
        snprintf(rel, sizeof rel, "scenes/paper/%s.yaml", table[i].file);
        err_code rc = scene_load(&s, t_src(rel), NULL, 0, &e);
        snprintf(prop, sizeof prop, "%s matches docs/model.md §10 (udot_r, m, eps0, eps_b 0.003)", rel);
        t_check(rc == ERR_OK && s.impact.udot_r == table[i].udot && s.prestress.m == table[i].m &&
                    s.prestress.eps0 == table[i].eps0 && s.fracture.eps_b == 0.003,
                prop, "%g %g %g", s.impact.udot_r, s.prestress.m, s.prestress.eps0);
    }
    t_check(scene_load(&s, t_src("scenes/verify/disk-quadratic.yaml"), NULL, 0, &e) == ERR_OK &&
                s.plate.shape == PLATE_DISK && s.prestress.profile == PROFILE_POWER &&
                s.prestress.m == 2 && s.prestress.R_over_L == 0.5 &&
                fabs(s.lattice.a * 300 - s.plate.size / 2) < 1e-15,
            "disk-quadratic: power profile m = 2, R = b, a = b/300", "%s", "");
    t_check(scene_load(&s, t_src("scenes/verify/coarse-case2.yaml"), NULL, 0, &e) == ERR_OK &&
                s.lattice.a == 6e-4 && s.impact.udot_r == 15,
            "coarse-case2 is case 2 at a = 0.6 mm", "%s", "");
    /* soda-lime glass at its toughness (docs/validation.md): the threshold from K_Ic at the
     * spacing, eps_b = K_Ic / (E' sqrt(C a)), E' = E / (1 - nu^2); eps0 in the ratio 30:45:60 */
    static const char *glass[] = {"scenes/glass/ct30.yaml", "scenes/glass/ct45.yaml", "scenes/glass/ct60.yaml"};
    /* each at its coarsest usable spacing: 0.2, 0.141 and 0.071 mm (docs/validation.md) */
    static const double spacing[] = {2e-4, 1.41421356e-4, 7.0710678e-5};
    double eps0[3] = {0};
    for (int i = 0; i < 3; i++) {
        err_code rc = scene_load(&s, t_src(glass[i]), NULL, 0, &e);
        double Ep = 72e9 / (1 - 0.22 * 0.22), want = 0.75e6 / (Ep * sqrt(TOUGHNESS_C * spacing[i]));
        eps0[i] = s.prestress.eps0;
        t_check(rc == ERR_OK && s.material.E == 72e9 && s.material.nu == 0.22 && s.fracture.input == TOUGH_K_IC &&
                    s.fracture.measure == MEASURE_ELASTIC && s.lattice.a == spacing[i] &&
                    fabs(s.fracture.eps_b - want) <= 1e-12 * want,
                "a glass scene gives K_Ic 0.75 MPa sqrt(m) and gets eps_b = K_Ic / (E' sqrt(C a)) at its spacing",
                "%s: a %g, eps_b %.10g, want %.10g", glass[i], s.lattice.a, s.fracture.eps_b, want);
    }
    t_check(fabs(eps0[1] / eps0[0] - 1.5) < 2e-3 && fabs(eps0[2] / eps0[0] - 2.0) < 2e-3,
            "the glass scenes' eps0 stand as their centre tensions, 30 : 45 : 60", "%g %g %g", eps0[0], eps0[1],
            eps0[2]);
}

/* A table row whose first cell is a dotted key path: "| `render.width` | ...". */
static bool key_row(const char *r)
{
    const char *k = r + 3, *q = k;
    bool dot = false;
    for (; *q && *q != '`'; q++) {
        if (!isalnum((unsigned char)*q) && *q != '_' && *q != '.')
            return false;
        dot = dot || *q == '.';
    }
    /* every key is dotted but the one top-level list, flaws */
    return (dot || (q - k == 5 && !strncmp(k, "flaws", 5))) && q > k && *q == '`';
}

static void test_validate_and_docs(void)
{
    scene_t s;
    err_t e = {0};
    scene_load(&s, t_src("scenes/paper/case2.yaml"), NULL, 0, &e);
    s.impact.hole_diameter = 1.0;
    t_check(scene_validate(&s, &e) == ERR_SCENE_HOLE_TOO_LARGE && !strcmp(e.key, "impact.hole_diameter"),
            "scene_validate catches a hand-edited hole that does not fit", "%s", err_name(e.code));

    scene_defaults(&s);
    t_check(scene_validate(&s, &e) == ERR_SCENE_RANGE && !strcmp(e.key, "plate.size"),
            "scene_defaults leaves the required plate.size to be given", "%s", e.key);

    /* The defaults come from the schema table; the material's are the glass of material.h. */
    material_t g = material_glass();
    t_check(s.material.E == g.E && s.material.nu == g.nu && s.material.rho == g.rho &&
                s.material.plane == g.plane,
            "the schema's material defaults are material_glass()", "E %g nu %g rho %g", s.material.E,
            s.material.nu, s.material.rho);

    /* The key tables of docs/scenes.md are the schema's rows, each key once, in its order. */
    static char doc[1 << 17];
    t_read_src("docs/scenes.md", doc, sizeof doc);
    int total = 0, differ = 0, extra = 0;
    const char *p = doc;
    char row[2048], first[2200] = "";
    for (; scene_key_doc(total, row, sizeof row) >= 0; total++) {
        /* the next row of a dotted key in the docs */
        const char *r = p;
        while ((r = strstr(r, "\n| `")) && !key_row(r + 1))
            r++;
        size_t len = r ? strcspn(r + 1, "\n") : 0;
        if (!r || len != strlen(row) || memcmp(r + 1, row, len)) {
            if (!differ++)
                snprintf(first, sizeof first, "expected the row\n%s\ngot\n%.*s", row, (int)(len < 600 ? len : 600),
                         r ? r + 1 : "(no more rows)");
        }
        if (r)
            p = r + 1 + len;
    }
    for (const char *r = p; (r = strstr(r, "\n| `")); r++)
        if (key_row(r + 1))
            extra++;
    t_check(total > 50 && differ == 0 && extra == 0,
            "docs/scenes.md's key tables are the schema table, row for row", "%d keys, %d differ, %d extra: %s",
            total, differ, extra, first);
}

int main(void)
{
    test_bad_corpus();
    test_sections();
    test_sets();
    test_base();
    test_round_trip();
    test_shipped();
    test_validate_and_docs();
    return t_done();
}
