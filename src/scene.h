/* scene.h: a scene file (YAML) resolved into one struct, every default filled in.
 * The schema, key by key, is docs/scenes.md; this header is its C form. */
#ifndef RUPERT_SCENE_H
#define RUPERT_SCENE_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "error.h"
#include "material.h"
#include "toughness.h"

#define SCENE_MAX_TIMES 64
#define SCENE_MAX_CHAINS 16
#define SCENE_MAX_FLAWS 64

/* One edge of a square plate's boundary section (boundary.h): free, a grip holding the
 * given displacement components (plate frame, m), or a uniform traction (Pa). */
typedef enum { EDGE_FREE = 0, EDGE_GRIP = 1, EDGE_TRACTION = 2 } edge_kind;
typedef struct scene_edge {
    edge_kind kind;
    bool has_ux, has_uy; /* the components a grip holds */
    double ux, uy;       /* boundary.<edge>.ux, .uy: grip displacement, m */
    double tx, ty;       /* boundary.<edge>.tx, .ty: traction on the plate, Pa */
} scene_edge;

/* An initial flaw: a straight cut, centre (x, y) in m from the plate centre (plate frame),
 * length in m, angle in degrees from the plate's x axis (flaw.h). */
typedef struct scene_flaw {
    double x, y, length, angle_deg;
} scene_flaw;

typedef enum { PLATE_SQUARE = 0, PLATE_DISK = 1, PLATE_RECTANGLE = 2 } plate_shape;
/* Eigenstrain profiles e(r) (docs/model.md §3):
 *  STUDY:    eps0 [1 - (1 - r/R)^m] for r <= R, eps0 beyond;
 *  UNIFORM:  eps0 everywhere;
 *  POWER:    eps0 (r/R)^m for r <= R, eps0 beyond (m = 2 on a disk of radius R is the
 *            closed-form verification case);
 *  ERFC:     eps0 erfc((R - r)/w) for r <= R, eps0 beyond, w = prestress.width. */
typedef enum { PROFILE_STUDY = 0, PROFILE_UNIFORM, PROFILE_POWER, PROFILE_ERFC } profile_kind;
typedef enum { MEASURE_TOTAL = 0, MEASURE_ELASTIC = 1 } strain_measure;
typedef enum { FACES_FREE = 0, FACES_STUDY = 1 } crack_faces;
typedef enum { SOLVER_PCG_MG = 0, SOLVER_PCG_JACOBI = 1, SOLVER_CG = 2 } solver_kind;

typedef struct scene_t {
    char path[512]; /* the file it came from */
    char name[128]; /* scene.name, default: file name without extension */
    char description[512];

    material_t material; /* material.E, .nu, .rho, .plane (defaults: glass, plane strain) */

    struct {
        plate_shape shape; /* plate.shape: square | disk | rectangle (default square) */
        double size;       /* plate.size: side or diameter, m (required); a rectangle's x side */
        double height;     /* plate.height: a rectangle's y side, m (0 for the other shapes) */
    } plate;

    struct {
        double a;         /* lattice.a: spacing, m (required) */
        double angle_deg; /* lattice.angle: lattice rotation relative to the plate, degrees (0) */
    } lattice;

    struct {
        bool on;              /* the section is present */
        profile_kind profile; /* prestress.profile: study | uniform | power | erfc (study) */
        double eps0;          /* prestress.eps0: maximum eigenstrain (required) */
        double m;             /* prestress.m: profile exponent (5) */
        double R_over_L;      /* prestress.R_over_L: R / plate size (0.84) */
        double width;         /* prestress.width: erfc width, m (plate.size / 20) */
    } prestress;

    struct {
        double tol;         /* static.tol: relative residual (1e-10) */
        int max_iter;       /* static.max_iter (20000) */
        solver_kind solver; /* static.solver: pcg-mg | pcg-jacobi | cg (pcg-mg) */
    } statics;

    struct {
        bool on;              /* the section is present (square plates only) */
        scene_edge edge[4];   /* boundary.top, .bottom, .left, .right (BOUNDARY_* order) */
        double ramp;          /* boundary.ramp: normalised time over which the loads ramp up
                               * in the dynamic stage (0: applied in the static stage) */
    } boundary;

    int n_flaws;                           /* flaws: the list's length (0: none) */
    scene_flaw flaws[SCENE_MAX_FLAWS];     /* flaws: cut before the static stage */

    struct {
        bool on;              /* the section is present */
        double hole_diameter; /* impact.hole_diameter, m (2.4e-3) */
        double udot_r;        /* impact.udot_r: radial drive speed, m/s (required) */
    } impact;

    struct {
        bool on;                 /* the section is present */
        double eps_b;            /* the breaking strain at lattice.a: fracture.eps_b as given, or
                                  * derived from fracture.G_c or fracture.K_Ic (toughness.h) */
        double G_c;              /* fracture.G_c: fracture energy, J/m^2 (when given) */
        double K_Ic;             /* fracture.K_Ic: toughness, Pa sqrt(m) (when given) */
        tough_input input;       /* which of the three the scene gave (exactly one) */
        strain_measure measure;  /* fracture.measure: total | elastic (total) */
        crack_faces faces;       /* fracture.crack_faces: free | study (free) */
        double eps_b_scatter;    /* fracture.eps_b_scatter: relative scatter of eps_b (0) */
        uint64_t seed;           /* fracture.seed (1) */
    } fracture;

    struct {
        bool on;           /* the section is present */
        double dt_factor;  /* dynamics.dt_factor: dt = dt_factor a / c_r (0.45) */
        double zeta;       /* dynamics.zeta: damping in units of 2 c_r / L (0.1) */
        double t_end;      /* dynamics.t_end: normalised end time 2 t c_r / L (1.2) */
        int series_every;  /* dynamics.series_every: steps between time-series rows (10) */
    } dynamics;

    struct {
        double dt_snap;                 /* output.snapshot_every: normalised interval (0: none) */
        int n_times;                    /* output.snapshot_times: listed normalised times */
        double times[SCENE_MAX_TIMES];
        bool fields_static;             /* output.static_h5: write static.h5 (true) */
    } output;

    struct {
        bool on;            /* the section is present */
        int width, height;  /* render.width / render.height, pixels (1280 x 720) */
        double fps;         /* render.fps (10) */
        int crf;            /* render.crf: x264 quality, 0..51 (20) */
        int every;          /* render.every: steps between streamed frames (10) */
        char field[32];     /* render.field: sigma_max | sigma_min | u_mag | speed | fragment */
        char colormap[32];  /* render.colormap: viridis | inferno | coolwarm (auto by field) */
        char range[16];     /* render.range: auto | per_frame | symlog | fixed ([vmin, vmax] given) */
        double vmin, vmax;  /* render.range: [vmin, vmax] in the field's normalised units */
        bool cracks, fragments, fronts, labels, scalebar, tips; /* render.layers.* (cracks, fronts, labels, scalebar on) */
        double magnify;     /* render.magnify: displacement magnification (0: undeformed) */
        bool window_on;     /* render.window present */
        double window[4];   /* render.window: [x0, y0, x1, y1] in m from the plate centre */
        bool bonds_view;    /* render.bonds: draw every bond of the window (false) */
        bool png;           /* render.png: write numbered PNG frames (true) */
        bool mp4;           /* render.mp4: write movie.mp4 (true) */
        char gl[16];        /* render.gl: osmesa | egl (osmesa) */
        char preset[16];    /* render.preset: libx264 preset (ultrafast) */
        double queue_mb;    /* render.queue_mb: frame copies the stream may hold, MB (1024) */
    } render;

    struct {
        bool on;                   /* the section is present */
        double min_fragment_area;  /* analysis.min_fragment_area, m^2 (2e-6) */
        int speed_window;          /* analysis.speed_window: bonds in the sliding window (10) */
        int chains;                /* analysis.chains: longest chains to trace (4) */
        int nc_points;             /* analysis.nc_points: radii on the N_c(r) grid (30) */
        bool plots;                /* analysis.plots (true) */
    } analysis;

    /* Where the breaking threshold (fracture.eps_b, G_c or K_Ic) was given, for the errors
     * found after the static stage.  Provenance, not part of the scene's value: it is last,
     * and scene_equal compares what comes before it. */
    struct {
        char file[512];
        int line;
    } threshold_at;
} scene_t;

/* Fills every default (glass, study profile, ...); required values (plate.size, lattice.a,
 * ...) are left 0 and every section with an `on` flag is off. */
void scene_defaults(scene_t *s);

/* Loads and validates a scene file, then applies the overrides "key.path=value" in order
 * (a value is read as a YAML scalar or flow sequence).  Every value is range-checked; on
 * error e names the file (or "--set"), line, key, what was wrong and what was expected,
 * and nothing is left allocated.  The scene owns no heap memory. */
err_code scene_load(scene_t *s, const char *path, const char *const *sets, int nsets, err_t *e);

/* Whether two scenes have the same value: every key, the file names included, but not where
 * in their files the keys stood (threshold_at). */
bool scene_equal(const scene_t *a, const scene_t *b);

/* Whether a window [x0, y0, x1, y1] (m from the plate centre) overlaps the scene's plate: one
 * that misses it would draw blank frames. */
bool scene_window_hits_plate(const scene_t *s, const double w[4]);

/* The same from text in memory; name stands in for the file name in errors. */
err_code scene_load_text(scene_t *s, const char *text, size_t len, const char *name,
                         const char *const *sets, int nsets, err_t *e);

/* Checks the whole resolved scene for consistency (hole within the plate, memory, ...).
 * Called by scene_load; exposed for code that edits a scene_t. */
err_code scene_validate(const scene_t *s, err_t *e);

/* Writes the resolved scene as YAML, every default filled in (what `rupert check` prints). */
void scene_write_yaml(const scene_t *s, void *file /* FILE* */);

/* The same YAML as one malloc'ed string (what run folders and HDF5 files store); NULL when
 * out of memory. */
char *scene_yaml_text(const scene_t *s);

/* The scene's breaking threshold at its spacing in all four forms (eps_b, G_c, K_Ic,
 * strength), from whichever of fracture.eps_b, .G_c, .K_Ic it gave. */
toughness_t scene_toughness(const scene_t *s, const material_props *mp);

/* Names of enumerations, for printing and HDF5 attributes. */
const char *scene_profile_name(profile_kind k);
const char *scene_measure_name(strain_measure k);
const char *scene_faces_name(crack_faces k);
const char *scene_solver_name(solver_kind k);
const char *scene_shape_name(plate_shape k);

/* The plate's extent along the plate frame's y axis: plate.height for a rectangle,
 * plate.size for a square or a disk. */
double scene_plate_height(const scene_t *s);
const char *scene_plane_name(plane_t k);

/* The i-th key path of the schema ("material.E", ...), NULL past the last: for help
 * texts, sweeps that check a --vary key, and the test that keeps docs/scenes.md complete. */
const char *scene_key(int i);
/* The value of key i as the resolved scene writes it ("0.003", "[0.1, 0.2]"), or "absent
 * (section ... off)" when its section is off: what two scenes compare to tell their keys
 * apart.  buf holds cap bytes. */
void scene_key_text(const scene_t *s, int i, char *buf, size_t cap);

/* Writes the i-th key's row of docs/scenes.md ("| `material.E` | number | Pa | 70e9 | ... |",
 * without newline) into buf; returns snprintf's count, or -1 past the last key. */
int scene_key_doc(int i, char *buf, size_t size);

/* One value of a resolved scene, with its type, as scene_each gives it. */
typedef enum { SCENE_REAL, SCENE_INT, SCENE_UINT, SCENE_BOOL, SCENE_TEXT, SCENE_REALS } scene_kind;
typedef struct scene_value {
    const char *path; /* dotted key ("fracture.seed"), or a section with an on flag ("fracture") */
    scene_kind kind;
    double real;        /* SCENE_REAL */
    int64_t integer;    /* SCENE_INT */
    uint64_t uinteger;  /* SCENE_UINT (fracture.seed) */
    bool flag;          /* SCENE_BOOL: a key, or whether a section is on */
    const char *text;   /* SCENE_TEXT: words and names, without YAML quotes */
    const double *reals; /* SCENE_REALS: lists (output.snapshot_times, render.window, a fixed */
    int nreals;          /* render.range) */
    double pair[2];
} scene_value;

/* Calls fn for each section that has an on flag (whose parent is on) and for each key of
 * the sections that are on (render.window only when set), in schema order; stops at and
 * returns the first non-zero return of fn. */
int scene_each(const scene_t *s, int (*fn)(void *ctx, const scene_value *v), void *ctx);

#endif
