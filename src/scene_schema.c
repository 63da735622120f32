/* scene_schema.c: the scene schema, one row per key: path, type, unit, default, range, meaning
 * and the scene_t field it fills; the defaults, the key tables of docs/scenes.md and the typed
 * values read from it (docs/scenes.md). */
#include "scene_impl.h"

#include <ctype.h>
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>
#include <yaml.h>
#include "derive.h"
#include "lattice.h" /* LATTICE_BYTES_PER_NODE */

/* ---------------------------------------------------------------------------------------
 * The schema. */

static const char *const w_plane[] = {"strain", "stress", NULL};
static const char *const w_shape[] = {"square", "disk", "rectangle", NULL};
static const char *const w_profile[] = {"study", "uniform", "power", "erfc", NULL};
static const char *const w_solver[] = {"pcg-mg", "pcg-jacobi", "cg", NULL};
static const char *const w_measure[] = {"total", "elastic", NULL};
static const char *const w_faces[] = {"free", "study", NULL};
static const char *const w_field[] = {"sigma_max", "sigma_min", "u_mag", "speed", "fragment", NULL};
static const char *const w_cmap[] = {"auto", "viridis", "inferno", "coolwarm", NULL};
static const char *const w_gl[] = {"osmesa", "egl", NULL};
static const char *const w_preset[] = {"ultrafast", "superfast", "veryfast", "faster", "fast", "medium",
                                       "slow", "slower", "veryslow", NULL};

#define OFF(f) offsetof(scene_t, f)
#define SZ(f) sizeof(((scene_t *)0)->f)
#define K(p, t, f) .path = p, .type = t, .off = OFF(f), .size = SZ(f)
#define INF INFINITY

const keydef scene_keys[] = {
    {K("scene.name", T_STRING, name), .unit = "-", .def = "", .note = "; letters, digits, `._-`",
     .shown = "file name without extension",
     .meaning = "run name and output folder; **not inherited** from a base file"},
    {K("scene.description", T_STRING, description), .unit = "-", .def = "", .shown = "empty",
     .meaning = "one line saying what the scene is for"},
    {K("material.E", T_DOUBLE, material.E), .lo = 0, .hi = INF, .flags = F_NORANGE, .unit = "Pa",
     .def = "70e9", .note = "> 0", .meaning = "Young's modulus"},
    {K("material.nu", T_DOUBLE, material.nu), .lo = 0, .hi = INF, .flags = F_NORANGE, .unit = "-",
     .def = "0.2",
     .note = "(-1, 0.5) and `k_t >= 0`: `nu <= 1/4` (plane strain), `nu <= 1/3` (plane stress)",
     .meaning = "Poisson's ratio; outside the `k_t >= 0` range the network is unstable ([model "
                "§2](model.md#2-the-lattice))"},
    {K("material.rho", T_DOUBLE, material.rho), .lo = 0, .hi = INF, .flags = F_NORANGE,
     .unit = "kg/m^3", .def = "2500", .note = "> 0", .meaning = "density"},
    {K("material.plane", T_ENUM, material.plane), .words = w_plane, .unit = "-", .def = "strain",
     .meaning = "plane condition for the 2D Lamé constants"},
    {K("plate.shape", T_ENUM, plate.shape), .words = w_shape, .unit = "-", .def = "square",
     .meaning = "outline of the plate"},
    {K("plate.size", T_DOUBLE, plate.size), .lo = 0, .hi = INF,
     .flags = F_REQ | F_LO_OPEN | F_HI_OPEN, .unit = "m",
     .meaning = "side of the square, diameter of the disk, or the rectangle's side along x (`L`)"},
    {K("plate.height", T_DOUBLE, plate.height), .lo = 0, .hi = INF, .flags = F_HI_OPEN, .unit = "m",
     .def = "0", .note = "; `> 0` with `plate.shape: rectangle`, 0 with the other shapes",
     .meaning = "the rectangle's side along y (`H`); the square and the disk have none"},
    {K("lattice.a", T_DOUBLE, lattice.a), .lo = 0, .hi = INF, .flags = F_REQ | F_LO_OPEN | F_HI_OPEN,
     .unit = "m", .note = ", `<=` a quarter of the plate's shorter side, and the lattice must fit in memory",
     .meaning = "bond spacing"},
    {K("lattice.angle", T_DOUBLE, lattice.angle_deg), .lo = -360, .hi = 360, .unit = "degrees",
     .def = "0",
     .meaning = "rotation of the lattice relative to the plate (mesh-independence studies)"},
    {K("prestress.profile", T_ENUM, prestress.profile), .words = w_profile, .unit = "-",
     .def = "study",
     .meaning = "shape of `e(r)`: `study` = `eps0 [1 - (1 - r/R)^m]`; `uniform` = `eps0`; `power` = "
                "`eps0 (r/R)^m`; `erfc` = `eps0 erfc((R - r)/width)`; all `eps0` beyond `R`"},
    {K("prestress.eps0", T_DOUBLE, prestress.eps0), .lo = -0.05, .hi = 0.05, .flags = F_REQ,
     .unit = "strain", .meaning = "maximum eigenstrain"},
    {K("prestress.m", T_DOUBLE, prestress.m), .lo = 0, .hi = 100, .flags = F_LO_OPEN, .unit = "-",
     .def = "5", .meaning = "profile exponent (`study`, `power`)"},
    {K("prestress.R_over_L", T_DOUBLE, prestress.R_over_L), .lo = 0, .hi = 100, .flags = F_LO_OPEN,
     .unit = "-", .def = "0.84", .meaning = "`R / plate.size`"},
    {K("prestress.width", T_DOUBLE, prestress.width), .lo = 0, .hi = INF, .flags = F_HI_OPEN,
     .unit = "m", .def = "0", .shown = "`plate.size / 20`", .note = " (0: the default)",
     .meaning = "width of the `erfc` profile"},
    {K("static.tol", T_DOUBLE, statics.tol), .lo = 1e-14, .hi = 1, .flags = F_HI_OPEN,
     .unit = "-", .def = "1e-10",
     .note = "; double precision reaches about 1e-13 (the rounding of the residual itself)",
     .meaning = "relative residual at which the solve stops"},
    {K("static.max_iter", T_INT, statics.max_iter), .lo = 1, .hi = 1e9, .unit = "-", .def = "20000",
     .meaning = "iteration cap"},
    {K("static.solver", T_ENUM, statics.solver), .words = w_solver, .unit = "-", .def = "pcg-mg",
     .meaning = "conjugate gradient with multigrid, Jacobi or no preconditioner"},
    {K("flaws", T_FLAWS, flaws), .unit = "m, degrees", .shown = "none",
     .note = "; each at least `a` long, inside the plate, clear of the hole; at most 64",
     .meaning = "initial flaws, straight cuts `{x, y, length, angle}` (centre from the plate "
                "centre, angle from the plate's x axis; `length` required): every bond crossing "
                "one is removed before the static stage"},
    {K("boundary.top.ux", T_DOUBLE, boundary.edge[0].ux), .lo = -INF, .hi = INF, .flags = F_NORANGE,
     .unit = "m", .shown = "free", .note = "finite; a grip gives `ux` and/or `uy`, a traction `tx` and/or `ty`, not both kinds",
     .meaning = "grip displacement along x of the top edge (plate frame)"},
    {K("boundary.top.uy", T_DOUBLE, boundary.edge[0].uy), .lo = -INF, .hi = INF, .flags = F_NORANGE,
     .unit = "m", .shown = "free", .note = "finite; a grip gives `ux` and/or `uy`, a traction `tx` and/or `ty`, not both kinds",
     .meaning = "grip displacement along y of the top edge (plate frame)"},
    {K("boundary.top.tx", T_DOUBLE, boundary.edge[0].tx), .lo = -INF, .hi = INF, .flags = F_NORANGE,
     .unit = "Pa", .shown = "free", .note = "finite; a grip gives `ux` and/or `uy`, a traction `tx` and/or `ty`, not both kinds",
     .meaning = "traction along x of the top edge (plate frame)"},
    {K("boundary.top.ty", T_DOUBLE, boundary.edge[0].ty), .lo = -INF, .hi = INF, .flags = F_NORANGE,
     .unit = "Pa", .shown = "free", .note = "finite; a grip gives `ux` and/or `uy`, a traction `tx` and/or `ty`, not both kinds",
     .meaning = "traction along y of the top edge (plate frame)"},
    {K("boundary.bottom.ux", T_DOUBLE, boundary.edge[1].ux), .lo = -INF, .hi = INF, .flags = F_NORANGE,
     .unit = "m", .shown = "free", .note = "finite; a grip gives `ux` and/or `uy`, a traction `tx` and/or `ty`, not both kinds",
     .meaning = "grip displacement along x of the bottom edge (plate frame)"},
    {K("boundary.bottom.uy", T_DOUBLE, boundary.edge[1].uy), .lo = -INF, .hi = INF, .flags = F_NORANGE,
     .unit = "m", .shown = "free", .note = "finite; a grip gives `ux` and/or `uy`, a traction `tx` and/or `ty`, not both kinds",
     .meaning = "grip displacement along y of the bottom edge (plate frame)"},
    {K("boundary.bottom.tx", T_DOUBLE, boundary.edge[1].tx), .lo = -INF, .hi = INF, .flags = F_NORANGE,
     .unit = "Pa", .shown = "free", .note = "finite; a grip gives `ux` and/or `uy`, a traction `tx` and/or `ty`, not both kinds",
     .meaning = "traction along x of the bottom edge (plate frame)"},
    {K("boundary.bottom.ty", T_DOUBLE, boundary.edge[1].ty), .lo = -INF, .hi = INF, .flags = F_NORANGE,
     .unit = "Pa", .shown = "free", .note = "finite; a grip gives `ux` and/or `uy`, a traction `tx` and/or `ty`, not both kinds",
     .meaning = "traction along y of the bottom edge (plate frame)"},
    {K("boundary.left.ux", T_DOUBLE, boundary.edge[2].ux), .lo = -INF, .hi = INF, .flags = F_NORANGE,
     .unit = "m", .shown = "free", .note = "finite; a grip gives `ux` and/or `uy`, a traction `tx` and/or `ty`, not both kinds",
     .meaning = "grip displacement along x of the left edge (plate frame)"},
    {K("boundary.left.uy", T_DOUBLE, boundary.edge[2].uy), .lo = -INF, .hi = INF, .flags = F_NORANGE,
     .unit = "m", .shown = "free", .note = "finite; a grip gives `ux` and/or `uy`, a traction `tx` and/or `ty`, not both kinds",
     .meaning = "grip displacement along y of the left edge (plate frame)"},
    {K("boundary.left.tx", T_DOUBLE, boundary.edge[2].tx), .lo = -INF, .hi = INF, .flags = F_NORANGE,
     .unit = "Pa", .shown = "free", .note = "finite; a grip gives `ux` and/or `uy`, a traction `tx` and/or `ty`, not both kinds",
     .meaning = "traction along x of the left edge (plate frame)"},
    {K("boundary.left.ty", T_DOUBLE, boundary.edge[2].ty), .lo = -INF, .hi = INF, .flags = F_NORANGE,
     .unit = "Pa", .shown = "free", .note = "finite; a grip gives `ux` and/or `uy`, a traction `tx` and/or `ty`, not both kinds",
     .meaning = "traction along y of the left edge (plate frame)"},
    {K("boundary.right.ux", T_DOUBLE, boundary.edge[3].ux), .lo = -INF, .hi = INF, .flags = F_NORANGE,
     .unit = "m", .shown = "free", .note = "finite; a grip gives `ux` and/or `uy`, a traction `tx` and/or `ty`, not both kinds",
     .meaning = "grip displacement along x of the right edge (plate frame)"},
    {K("boundary.right.uy", T_DOUBLE, boundary.edge[3].uy), .lo = -INF, .hi = INF, .flags = F_NORANGE,
     .unit = "m", .shown = "free", .note = "finite; a grip gives `ux` and/or `uy`, a traction `tx` and/or `ty`, not both kinds",
     .meaning = "grip displacement along y of the right edge (plate frame)"},
    {K("boundary.right.tx", T_DOUBLE, boundary.edge[3].tx), .lo = -INF, .hi = INF, .flags = F_NORANGE,
     .unit = "Pa", .shown = "free", .note = "finite; a grip gives `ux` and/or `uy`, a traction `tx` and/or `ty`, not both kinds",
     .meaning = "traction along x of the right edge (plate frame)"},
    {K("boundary.right.ty", T_DOUBLE, boundary.edge[3].ty), .lo = -INF, .hi = INF, .flags = F_NORANGE,
     .unit = "Pa", .shown = "free", .note = "finite; a grip gives `ux` and/or `uy`, a traction `tx` and/or `ty`, not both kinds",
     .meaning = "traction along y of the right edge (plate frame)"},
    {K("boundary.ramp", T_DOUBLE, boundary.ramp), .lo = 0, .hi = 10000, .unit = "`2 t c_r / L`",
     .def = "0", .note = "; needs `dynamics` when > 0",
     .meaning = "0: the loads act from the static stage on and stay on in the dynamic stage; > 0: none in "
                "the static stage, and the dynamic stage ramps them up linearly over this time, then holds them"},
    {K("impact.hole_diameter", T_DOUBLE, impact.hole_diameter), .lo = 0, .hi = INF,
     .flags = F_LO_OPEN | F_HI_OPEN, .unit = "m", .def = "2.4e-3",
     .note = ", `>= a`, `<` the plate's shorter side `- 2 a`",
     .meaning = "diameter `D_c` of the excised central hole"},
    {K("impact.udot_r", T_DOUBLE, impact.udot_r), .lo = 0, .hi = INF,
     .flags = F_REQ | F_LO_OPEN | F_HI_OPEN, .unit = "m/s", .note = ", `< c_l`",
     .meaning = "radial speed of the driven hole edge"},
    {K("fracture.eps_b", T_DOUBLE, fracture.eps_b), .lo = 0, .hi = 1,
     .flags = F_REQ | F_ALT | F_LO_OPEN | F_HI_OPEN, .unit = "strain",
     .note = "; must exceed the static network's largest bond strain (checked after the static "
             "stage); one of `eps_b`, `G_c`, `K_Ic`",
     .meaning = "breaking strain, the same at every spacing"},
    {K("fracture.G_c", T_DOUBLE, fracture.G_c), .lo = 0, .hi = INF,
     .flags = F_REQ | F_ALT | F_LO_OPEN | F_HI_OPEN, .unit = "J/m^2",
     .note = ", giving `eps_b` in (0, 1); one of `eps_b`, `G_c`, `K_Ic`",
     .meaning = "fracture energy: the threshold becomes `eps_b(a) = sqrt(G_c / (C E' a))` "
                "([model §5a](model.md#5a-the-threshold-from-a-fracture-energy))"},
    {K("fracture.K_Ic", T_DOUBLE, fracture.K_Ic), .lo = 0, .hi = INF,
     .flags = F_REQ | F_ALT | F_LO_OPEN | F_HI_OPEN, .unit = "Pa sqrt(m)",
     .note = ", giving `eps_b` in (0, 1); one of `eps_b`, `G_c`, `K_Ic`",
     .meaning = "toughness: `G_c = K_Ic^2 / E'`, `E'` of the scene's plane condition"},
    {K("fracture.measure", T_ENUM, fracture.measure), .words = w_measure, .unit = "-",
     .def = "total",
     .meaning = "strain the criterion uses: total (the study's) or elastic `eps - eps*`"},
    {K("fracture.crack_faces", T_ENUM, fracture.faces), .words = w_faces, .unit = "-", .def = "free",
     .meaning = "crack-face reading of [model §3c](model.md#3c-crack-faces-two-readings)"},
    {K("fracture.eps_b_scatter", T_DOUBLE, fracture.eps_b_scatter), .lo = 0, .hi = 1,
     .flags = F_HI_OPEN, .unit = "fraction of `eps_b`", .def = "0",
     .meaning = "relative random scatter of each bond's `eps_b`"},
    {K("fracture.seed", T_U64, fracture.seed), .unit = "-", .def = "1",
     .meaning = "seed of that scatter"},
    {K("dynamics.dt_factor", T_DOUBLE, dynamics.dt_factor), .lo = 0, .hi = 1, .flags = F_LO_OPEN,
     .unit = "-", .def = "0.45", .note = "; a `dt` at or beyond the damped Verlet limit is refused (`DT_UNSTABLE`)",
     .meaning = "`dt = dt_factor a / c_r`"},
    {K("dynamics.zeta", T_DOUBLE, dynamics.zeta), .lo = 0, .hi = 1000, .unit = "`2 c_r / L`",
     .def = "0.1", .meaning = "damping coefficient"},
    {K("dynamics.t_end", T_DOUBLE, dynamics.t_end), .lo = 0, .hi = 10000, .flags = F_LO_OPEN,
     .unit = "`2 t c_r / L`", .def = "1.2", .meaning = "end time"},
    {K("dynamics.series_every", T_INT, dynamics.series_every), .lo = 1, .hi = 1e9, .unit = "steps",
     .def = "10", .meaning = "steps between time-series rows"},
    {K("output.snapshot_every", T_DOUBLE, output.dt_snap), .lo = 0, .hi = 10000,
     .unit = "`2 t c_r / L`", .def = "0", .shown = "0 (none)",
     .meaning = "interval between snapshots"},
    {K("output.snapshot_times", T_TIMES, output.times), .lo = 0, .hi = 10000,
     .unit = "`2 t c_r / L`", .def = "[]",
     .meaning = "listed snapshot times (times after `t_end` are never reached)"},
    {K("output.static_h5", T_BOOL, output.fields_static), .unit = "-", .def = "true",
     .meaning = "write `static.h5`"},
    {K("render.width", T_INT, render.width), .lo = 16, .hi = 8192, .flags = F_EVEN, /* render_create's limit */
     .unit = "pixels", .def = "1280", .meaning = "frame width"},
    {K("render.height", T_INT, render.height), .lo = 16, .hi = 8192, .flags = F_EVEN,
     .unit = "pixels", .def = "720", .meaning = "frame height"},
    {K("render.fps", T_DOUBLE, render.fps), .lo = 0, .hi = 1000, .flags = F_LO_OPEN,
     .unit = "frames/s", .def = "10", .meaning = "movie frame rate: the 81 frames of case 2 last 8.1 s"},
    {K("render.crf", T_INT, render.crf), .lo = 0, .hi = 51, .unit = "-", .def = "20",
     .meaning = "x264 quality (lower is better; 0 is lossless)"},
    {K("render.every", T_INT, render.every), .lo = 1, .hi = 1e9, .unit = "steps", .def = "10",
     .meaning = "steps between frames"},
    {K("render.field", T_WORD, render.field), .words = w_field, .unit = "-", .def = "sigma_max",
     .meaning = "field the frames show: `sigma_max`, `sigma_min` (over `rho c_r^2`), `u_mag` = `|u|` "
                "(over `a`), `speed` = `|v|` (over `c_r`), or `fragment`: each frame's fragments as the "
                "analysis labels them (`render.layers.fragments`); `rupert render RUN_DIR --field NAME` "
                "draws any of these from the snapshots (docs/rendering.md, *Frames of a run*)"},
    {K("render.colormap", T_WORD, render.colormap), .words = w_cmap, .unit = "-", .def = "auto",
     .meaning = "colour map; `auto` resolves at load: `coolwarm` for the signed stresses, `viridis` for "
                "`fragment`, `inferno` for `u_mag` and `speed`"},
    {K("render.range", T_RANGE, render.vmin), .unit = "the field's normalised units", .def = "auto",
     .meaning = "colour range. `auto`: one range for the whole movie and every panel of the run, +- "
                "(for `u_mag` and `speed`, 0 to) the 99.5th percentile of the field's magnitude over "
                "the static state and the "
                "frames up to `2 t c_r / L = 0.3`, rounded up to two digits, written to `summary.json` "
                "(`render.range`) and under the colour bar; `per_frame`: each frame's own such range, "
                "marked \"this frame\" under its colour bar; `symlog`: a diverging symmetric-log scale "
                "out to the largest magnitude of that sample, linear within the decade below a tenth "
                "of the `auto` range; `[vmin, vmax]`: fixed (docs/rendering.md, *Colour ranges*)"},
    {K("render.layers.cracks", T_BOOL, render.cracks), .unit = "-", .def = "true",
     .meaning = "draw broken bonds"},
    {K("render.layers.fragments", T_BOOL, render.fragments), .unit = "-", .def = "false",
     .meaning = "from the first snapshot on, the fragments in place of the field, each of area >= "
                "`analysis.min_fragment_area` in its own colour as the analysis labels it, the smaller "
                "ones background; labelled again at the first frame from each snapshot on"},
    {K("render.layers.fronts", T_BOOL, render.fronts), .unit = "-", .def = "true",
     .meaning = "draw the `c_l t` and `c_s t` wave fronts"},
    {K("render.layers.labels", T_BOOL, render.labels), .unit = "-", .def = "true",
     .meaning = "time and scene labels"},
    {K("render.layers.scalebar", T_BOOL, render.scalebar), .unit = "-", .def = "true",
     .meaning = "scale bar"},
    {K("render.layers.tips", T_BOOL, render.tips), .unit = "-", .def = "false",
     .meaning = "the primary crack tips' tracks on the field, coloured by the tip's speed (viridis, "
                "0 to 1.2 c_r, keyed under the strip chart); `rupert run`'s frames only"},
    {K("render.magnify", T_DOUBLE, render.magnify), .lo = 0, .hi = 1e9, .unit = "-", .def = "0",
     .shown = "0 (undeformed)",
     .meaning = "displacement magnification: the field (or the fragments) drawn on the lattice "
                "displaced by `magnify u`"},
    {K("render.window", T_WINDOW, render.window), .unit = "m from the plate centre",
     .shown = "whole plate", .meaning = "region shown"},
    {K("render.bonds", T_BOOL, render.bonds_view), .unit = "-", .def = "false",
     .meaning = "bond-level frames: every bond of `render.window` (which it needs), intact grey, "
                "broken white, the latest breaks red, the window's breaks numbered in failure order, in "
                "place of the broken-bond layer and the fronts"},
    {K("render.png", T_BOOL, render.png), .unit = "-", .def = "true",
     .meaning = "write numbered PNG frames"},
    {K("render.mp4", T_BOOL, render.mp4), .unit = "-", .def = "true", .meaning = "write `movie.mp4`"},
    {K("render.gl", T_WORD, render.gl), .words = w_gl, .unit = "-", .def = "osmesa",
     .meaning = "OpenGL back end"},
    {K("render.preset", T_WORD, render.preset), .words = w_preset, .unit = "-", .def = "ultrafast",
     .meaning = "libx264 preset: encoder CPU against file size at the quality `render.crf` sets "
                "(docs/rendering.md)"},
    {K("render.queue_mb", T_DOUBLE, render.queue_mb), .lo = 1, .hi = 1e6, .unit = "MB",
     .def = "1024",
     .meaning = "memory for copies of the frames a run has made and the stream has not yet drawn; past "
                "half of it the engine steps on one core fewer until the stream catches up "
                "(docs/rendering.md, Streaming)"},
    {K("analysis.min_fragment_area", T_DOUBLE, analysis.min_fragment_area), .lo = 0, .hi = INF,
     .flags = F_HI_OPEN, .unit = "m^2", .def = "2e-6",
     .meaning = "fragments smaller than this are excluded from statistics"},
    {K("analysis.speed_window", T_INT, analysis.speed_window), .lo = 1, .hi = 1e6, .unit = "bonds",
     .def = "10", .meaning = "sliding window of the crack-speed estimate"},
    {K("analysis.chains", T_INT, analysis.chains), .lo = 0, .hi = SCENE_MAX_CHAINS, .unit = "-",
     .def = "4", .meaning = "longest crack chains traced"},
    {K("analysis.nc_points", T_INT, analysis.nc_points), .lo = 2, .hi = 1e6, .unit = "-",
     .def = "30", .meaning = "radii on the `N_c(r)` grid"},
    {K("analysis.plots", T_BOOL, analysis.plots), .unit = "-", .def = "true",
     .meaning = "draw the analysis plots"},
};
#define NKEYS ((int)(sizeof scene_keys / sizeof scene_keys[0]))
const int scene_nkeys = NKEYS;
_Static_assert(NKEYS <= SCENE_MAX_KEYS, "raise SCENE_MAX_KEYS");
#undef K
#undef INF

const secdef scene_sections[] = {
    {"scene", -1},
    {"material", -1},
    {"plate", -1},
    {"lattice", -1},
    {"prestress", (long)OFF(prestress.on)},
    {"static", -1},
    {"impact", (long)OFF(impact.on)},
    {"fracture", (long)OFF(fracture.on)},
    {"dynamics", (long)OFF(dynamics.on)},
    {"output", -1},
    {"render", (long)OFF(render.on)},
    {"render.layers", -1},
    {"analysis", (long)OFF(analysis.on)},
    {"boundary", (long)OFF(boundary.on)},
    {"boundary.top", -1},
    {"boundary.bottom", -1},
    {"boundary.left", -1},
    {"boundary.right", -1},
};
#define NSECS ((int)(sizeof scene_sections / sizeof scene_sections[0]))
const int scene_nsecs = NSECS;
_Static_assert(NSECS <= SCENE_MAX_SECS, "raise SCENE_MAX_SECS");

int scene_find_key(const char *path)
{
    for (int i = 0; i < NKEYS; i++)
        if (strcmp(scene_keys[i].path, path) == 0)
            return i;
    return -1;
}

int scene_find_section(const char *path)
{
    for (int i = 0; i < NSECS; i++)
        if (strcmp(scene_sections[i].path, path) == 0)
            return i;
    return -1;
}

/* The threshold's three alternative keys, in tough_input order. */
const char *const scene_alt_keys[] = {"fracture.eps_b", "fracture.G_c", "fracture.K_Ic"};

bool scene_is_alt_key(const char *path)
{
    for (int q = 0; q < 3; q++)
        if (!strcmp(path, scene_alt_keys[q]))
            return true;
    return false;
}

/* The section a key or section path belongs to ("render.layers.cracks" -> "render.layers"). */
void scene_parent_of(const char *path, char *out, size_t size)
{
    const char *dot = strrchr(path, '.');
    size_t n = dot ? (size_t)(dot - path) : 0;
    if (n >= size)
        n = size - 1;
    memcpy(out, path, n);
    out[n] = '\0';
}

bool scene_section_on(const scene_t *s, int si)
{
    if (si < 0)
        return true;
    if (scene_sections[si].on_off < 0) {
        char up[PATH_LEN];
        scene_parent_of(scene_sections[si].path, up, sizeof up);
        return up[0] ? scene_section_on(s, scene_find_section(up)) : true;
    }
    return *(const bool *)((const char *)s + scene_sections[si].on_off);
}

const char *scene_key(int i) { return i >= 0 && i < NKEYS ? scene_keys[i].path : NULL; }

/* The unit for messages: empty where docs show "-". */
const char *scene_unit_of(const keydef *k) { return strcmp(k->unit, "-") ? k->unit : ""; }

/* A bound as docs write it: %g without the exponent's sign and padding (1e9, 1e-5). */
static void fmt_doc_number(char *buf, size_t size, double v)
{
    char t[32], *e;
    snprintf(t, sizeof t, "%g", v);
    if ((e = strchr(t, 'e'))) {
        char *d = e + 1;
        bool neg = *d == '-';
        if (*d == '+' || *d == '-')
            d++;
        while (*d == '0' && d[1])
            d++;
        snprintf(buf, size, "%.*se%s%s", (int)(e - t), t, neg ? "-" : "", d);
    } else {
        snprintf(buf, size, "%s", t);
    }
}

static const char *type_doc(ktype t)
{
    switch (t) {
    case T_DOUBLE: return "number";
    case T_INT:
    case T_U64: return "integer";
    case T_BOOL: return "boolean";
    case T_ENUM:
    case T_WORD: return "word";
    case T_STRING: return "text";
    case T_TIMES: return "list of numbers";
    case T_RANGE: return "`auto`, `per_frame`, `symlog` or `[vmin, vmax]`";
    case T_WINDOW: return "`[x0, y0, x1, y1]`";
    case T_FLAWS: return "list of mappings";
    }
    return "?";
}

int scene_key_doc(int i, char *buf, size_t size)
{
    if (i < 0 || i >= NKEYS)
        return -1;
    const keydef *k = &scene_keys[i];
    char range[640] = "", def[160], lo[32], hi[32];
    size_t n = 0;
    switch (k->type) {
    case T_DOUBLE:
    case T_INT:
        if (k->flags & F_NORANGE)
            break;
        fmt_doc_number(lo, sizeof lo, k->lo);
        fmt_doc_number(hi, sizeof hi, k->hi);
        if (isinf(k->hi))
            n = (size_t)snprintf(range, sizeof range, "%s %s", k->flags & F_LO_OPEN ? ">" : ">=", lo);
        else
            n = (size_t)snprintf(range, sizeof range, "%c%s, %s%c", k->flags & F_LO_OPEN ? '(' : '[', lo,
                                 hi, k->flags & F_HI_OPEN ? ')' : ']');
        if (k->flags & F_EVEN)
            n += (size_t)snprintf(range + n, sizeof range - n, ", even");
        break;
    case T_U64: n = (size_t)snprintf(range, sizeof range, "[0, 2^64)"); break;
    case T_BOOL: n = (size_t)snprintf(range, sizeof range, "-"); break;
    case T_ENUM:
    case T_WORD:
        for (int w = 0; k->words[w] && n < sizeof range; w++)
            n += (size_t)snprintf(range + n, sizeof range - n, "%s`%s`", w ? ", " : "", k->words[w]);
        break;
    case T_STRING: n = (size_t)snprintf(range, sizeof range, "< %zu bytes", k->size); break;
    case T_TIMES:
        n = (size_t)snprintf(range, sizeof range, "each in [0, %g], strictly increasing, at most %d",
                             k->hi, SCENE_MAX_TIMES);
        break;
    case T_RANGE: n = (size_t)snprintf(range, sizeof range, "`vmin < vmax`"); break;
    case T_WINDOW: n = (size_t)snprintf(range, sizeof range, "`x0 < x1`, `y0 < y1`, overlapping the plate"); break;
    case T_FLAWS: n = (size_t)snprintf(range, sizeof range, "-"); break;
    }
    if (k->note && n < sizeof range)
        snprintf(range + n, sizeof range - n, "%s", k->note);
    if (k->shown)
        snprintf(def, sizeof def, "%s", k->shown);
    else if (k->flags & F_REQ)
        snprintf(def, sizeof def, "req.");
    else if (k->type == T_ENUM || k->type == T_WORD || k->type == T_TIMES || k->type == T_RANGE)
        snprintf(def, sizeof def, "`%s`", k->def);
    else
        snprintf(def, sizeof def, "%s", k->def ? k->def : "-");
    return snprintf(buf, size, "| `%s` | %s | %s | %s | %s | %s |", k->path, type_doc(k->type), k->unit,
                    def, range, k->meaning);
}

/* ---------------------------------------------------------------------------------------
 * Names. */

const char *scene_word_of(const char *const *w, int k)
{
    for (int i = 0; w[i]; i++)
        if (i == k)
            return w[i];
    return "?";
}
const char *scene_profile_name(profile_kind k) { return scene_word_of(w_profile, (int)k); }
const char *scene_measure_name(strain_measure k) { return scene_word_of(w_measure, (int)k); }
const char *scene_faces_name(crack_faces k) { return scene_word_of(w_faces, (int)k); }
const char *scene_solver_name(solver_kind k) { return scene_word_of(w_solver, (int)k); }
const char *scene_shape_name(plate_shape k) { return scene_word_of(w_shape, (int)k); }
const char *scene_plane_name(plane_t k) { return scene_word_of(w_plane, (int)k); }

/* ---------------------------------------------------------------------------------------
 * Defaults. */

void scene_set_str(char *dst, size_t size, const char *src)
{
    /* Zero the whole buffer: two scenes with equal strings compare equal byte for byte. */
    memset(dst, 0, size);
    snprintf(dst, size, "%s", src);
}

/* The default of one key from its row's text (numbers through strtod, as a file's are). */
static void apply_default(scene_t *s, const keydef *k)
{
    char *f = (char *)s + k->off;
    if (!k->def)
        return; /* required, or a key that is only ever set (render.window) */
    switch (k->type) {
    case T_DOUBLE: *(double *)f = strtod(k->def, NULL); break;
    case T_INT: *(int *)f = (int)strtol(k->def, NULL, 10); break;
    case T_U64: *(uint64_t *)f = (uint64_t)strtoull(k->def, NULL, 10); break;
    case T_BOOL: *(bool *)f = !strcmp(k->def, "true"); break;
    case T_ENUM:
        for (int i = 0; k->words[i]; i++)
            if (!strcmp(k->words[i], k->def))
                *(int *)f = i;
        break;
    case T_WORD:
    case T_STRING: scene_set_str(f, k->size, k->def); break;
    case T_TIMES: s->output.n_times = 0; break; /* "[]" */
    case T_RANGE: scene_set_str(s->render.range, sizeof s->render.range, "auto"); break;
    case T_WINDOW: break;
    case T_FLAWS: s->n_flaws = 0; break; /* none */
    }
}

void scene_defaults(scene_t *s)
{
    /* Zeroed first, padding included: two default scenes compare equal with memcmp, and
     * every section with an on flag starts off. */
    memset(s, 0, sizeof *s);
    for (int i = 0; i < NKEYS; i++)
        apply_default(s, &scene_keys[i]);
}

/* ---------------------------------------------------------------------------------------
 * The resolved values, typed, for writers that keep types (the HDF5 attributes). */

int scene_each(const scene_t *s, int (*fn)(void *ctx, const scene_value *v), void *ctx)
{
    for (int i = 0; i < NSECS; i++) {
        if (scene_sections[i].on_off < 0)
            continue;
        char up[PATH_LEN];
        scene_parent_of(scene_sections[i].path, up, sizeof up);
        if (up[0] && !scene_section_on(s, scene_find_section(up)))
            continue;
        scene_value v = {.path = scene_sections[i].path, .kind = SCENE_BOOL, .flag = scene_section_on(s, i)};
        int r = fn(ctx, &v);
        if (r)
            return r;
    }
    for (int i = 0; i < NKEYS; i++) {
        const keydef *k = &scene_keys[i];
        char up[PATH_LEN];
        scene_parent_of(k->path, up, sizeof up);
        if (!scene_section_on(s, scene_find_section(up)))
            continue;
        const char *p = (const char *)s + k->off;
        scene_value v = {.path = k->path};
        switch (k->type) {
        case T_DOUBLE: v.kind = SCENE_REAL, v.real = *(const double *)p; break;
        case T_INT: v.kind = SCENE_INT, v.integer = *(const int *)p; break;
        case T_U64: v.kind = SCENE_UINT, v.uinteger = *(const uint64_t *)p; break;
        case T_BOOL: v.kind = SCENE_BOOL, v.flag = *(const bool *)p; break;
        case T_ENUM: v.kind = SCENE_TEXT, v.text = scene_word_of(k->words, *(const int *)p); break;
        case T_WORD:
        case T_STRING: v.kind = SCENE_TEXT, v.text = p; break;
        case T_TIMES: v.kind = SCENE_REALS, v.reals = s->output.times, v.nreals = s->output.n_times; break;
        case T_RANGE:
            if (strcmp(s->render.range, "fixed")) {
                v.kind = SCENE_TEXT, v.text = s->render.range;
            } else {
                v.kind = SCENE_REALS, v.nreals = 2;
                v.pair[0] = s->render.vmin, v.pair[1] = s->render.vmax;
                v.reals = v.pair;
            }
            break;
        case T_WINDOW:
            if (!s->render.window_on)
                continue;
            v.kind = SCENE_REALS, v.reals = s->render.window, v.nreals = 4;
            break;
        case T_FLAWS: /* x, y, length, angle of each flaw in turn */
            if (!s->n_flaws)
                continue;
            v.kind = SCENE_REALS, v.reals = &s->flaws[0].x, v.nreals = 4 * s->n_flaws;
            break;
        }
        int r = fn(ctx, &v);
        if (r)
            return r;
    }
    return 0;
}

void scene_key_text(const scene_t *s, int i, char *buf, size_t cap)
{
    if (cap == 0)
        return;
    buf[0] = '\0';
    if (i < 0 || i >= NKEYS)
        return;
    char up[PATH_LEN];
    scene_parent_of(scene_keys[i].path, up, sizeof up);
    if (!scene_section_on(s, scene_find_section(up))) {
        snprintf(buf, cap, "absent (section %s off)", up);
        return;
    }
    FILE *f = fmemopen(buf, cap, "w");
    if (!f)
        return;
    scene_write_value(f, s, &scene_keys[i]);
    fclose(f);
    buf[cap - 1] = '\0';
}

