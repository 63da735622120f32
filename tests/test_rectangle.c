/* test_rectangle.c: rectangular plates (plate.shape: rectangle, plate.height; docs/model.md
 * §2, §4a): the node count's closed form, a strip in uniaxial tension from grips, tractions
 * on the short edges, the point symmetry of the static state, and the scene's checks. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gripped_plate.h"
#include "lattice.h"
#include "material.h"
#include "prestress.h"
#include "scene.h"
#include "testlib.h"

static bool load(scene_t *s, const char *text, err_t *e)
{
    return scene_load_text(s, text, strlen(text), "rect.yaml", NULL, 0, e) == ERR_OK;
}

/* L x H at spacing a: round(L/a) + 1 columns and round(H/h) + 1 rows, h = sqrt(3)/2 a, so
 * nx ny nodes unrotated; the long side along x or along y. */
static void node_count(void)
{
    static const double LH[][2] = {{0.012, 0.003}, {0.003, 0.012}, {0.0101, 0.0047}};
    const double a = 1e-4, h = sqrt(3.0) / 2 * a;
    for (int q = 0; q < 3; q++) {
        char text[256];
        snprintf(text, sizeof text, "plate: {shape: rectangle, size: %g, height: %g}\nlattice: {a: %g}\n", LH[q][0],
                 LH[q][1], a);
        scene_t s;
        err_t e = {0};
        if (!t_check(load(&s, text, &e), "a rectangle loads", "%s", e.msg))
            continue;
        long nx = lround(LH[q][0] / a) + 1, ny = lround(LH[q][1] / h) + 1;
        lattice_t lat;
        if (!t_check(lattice_create(&lat, &s, &e) == ERR_OK, "the rectangle's lattice", "%s", e.msg))
            continue;
        double xmin = 1, xmax = -1, ymin = 1, ymax = -1;
        for (size_t i = 0; i < lat.n; i++)
            xmin = fmin(xmin, lat.x[i]), xmax = fmax(xmax, lat.x[i]), ymin = fmin(ymin, lat.y[i]),
            ymax = fmax(ymax, lat.y[i]);
        char name[160];
        snprintf(name, sizeof name, "%g x %g mm: round(L/a) + 1 columns times round(H/h) + 1 rows", LH[q][0] * 1e3,
                 LH[q][1] * 1e3);
        t_check(lat.n == (size_t)(nx * ny) && lat.nrows == ny, name, "%zu nodes in %d rows, want %ld x %ld", lat.n,
                lat.nrows, nx, ny);
        t_close(ymax - ymin, (double)(ny - 1) * h, 1e-12 * a, "the rows span (ny - 1) h");
        t_close(xmax - xmin, (double)(nx - 1) * a + 0.5 * a, 1e-12 * a, "the columns span (nx - 1/2) a");
        t_close(lat.height, LH[q][1], 0, "the lattice keeps the plate's height");
        lattice_destroy(&lat);
    }
    /* A square is the rectangle whose sides are equal. */
    scene_t sq, re;
    err_t e = {0};
    if (load(&sq, "plate: {size: 0.005}\nlattice: {a: 1e-4}\n", &e) &&
        load(&re, "plate: {shape: rectangle, size: 0.005, height: 0.005}\nlattice: {a: 1e-4}\n", &e))
        t_check(lattice_count_nodes(&sq) == lattice_count_nodes(&re), "a 5 x 5 mm rectangle has the square's nodes",
                "%zu and %zu", lattice_count_nodes(&sq), lattice_count_nodes(&re));
}

/* A strip 4 times as long as it is wide, gripped on its long edges (uy = +-d, ux free):
 * the grip stress over the strain is the network's uniaxial modulus
 * (lambda + 2 mu) - (lambda + kappa)^2 / (lambda + 2 mu) (docs/model.md §4a), the reactions
 * balance, and the state is symmetric under the half turn about the centre (a lattice with
 * an even number of rows maps onto itself: u(-x) = -u(x)). */
static void strip_in_tension(void)
{
    const char *y = "plate: {shape: rectangle, size: 0.016, height: 0.0039}\nlattice: {a: 1.0e-4}\n"
                    "boundary:\n  top: {uy: 2e-6}\n  bottom: {uy: -2e-6}\nstatic: {tol: 1e-11}\n";
    scene_t s;
    lattice_t lat;
    material_props mp;
    prestress_t ps;
    if (!t_gripped_static(y, "the gripped strip loads and solves", &s, &lat, &mp, &ps))
        return;
    double Ft = ps.reaction[0][1], Fb = ps.reaction[1][1];
    t_rel(Fb, -Ft, 1e-8, "the bottom grip's reaction balances the top's");
    double eyy = 4e-6 / t_grip_gap(&lat), Elat = t_uniaxial_modulus(&mp), M = Ft / 0.016 / eyy;
    printf("strip 16 x 3.9 mm, %zu nodes: sigma / eps %.5g GPa, network's uniaxial modulus %.5g GPa\n", lat.n, M / 1e9,
           Elat / 1e9);
    t_rel(M, Elat, 0.01, "grip stress over strain (top force / L) is the network's uniaxial modulus (1%)");
    /* The half turn: row k, place q <-> row nrows - 1 - k, place len - 1 - q. */
    double dpos = 0, du = 0, umax = 0;
    for (int k = 0; k < lat.nrows; k++) {
        int k2 = lat.nrows - 1 - k;
        size_t s0 = lat.row_start[k], len = lat.row_start[k + 1] - s0, s2 = lat.row_start[k2];
        if (lat.row_start[k2 + 1] - s2 != len) {
            dpos = INFINITY;
            break;
        }
        for (size_t q = 0; q < len; q++) {
            size_t i = s0 + q, j = s2 + len - 1 - q;
            dpos = fmax(dpos, hypot(lat.x[i] + lat.x[j], lat.y[i] + lat.y[j]));
            du = fmax(du, hypot(ps.ux[i] + ps.ux[j], ps.uy[i] + ps.uy[j]));
            umax = fmax(umax, hypot(ps.ux[i], ps.uy[i]));
        }
    }
    t_check(lat.nrows % 2 == 0 && dpos < 1e-12 * 0.016, "the lattice maps onto itself under the half turn",
            "%d rows, position mismatch %g m", lat.nrows, dpos);
    t_check(du < 1e-6 * umax, "the static state is symmetric under the half turn: u(-x) = -u(x)",
            "mismatch %g of %g m", du, umax);
    prestress_free(&ps);
    lattice_destroy(&lat);

    /* Tractions on the short edges: each carries t H. */
    const char *yt = "plate: {shape: rectangle, size: 0.016, height: 0.0039}\nlattice: {a: 1.0e-4}\n"
                     "boundary:\n  left: {tx: -5e6}\n  right: {tx: 5e6}\n";
    if (t_gripped_static(yt, "a strip pulled by tractions on its short edges loads and solves", &s, &lat, &mp,
                         &ps)) {
        t_rel(ps.reaction[3][0], 5e6 * 0.0039, 1e-9, "the right edge carries t H");
        t_rel(ps.reaction[2][0], -5e6 * 0.0039, 1e-9, "the left edge carries -t H");
        prestress_free(&ps);
        lattice_destroy(&lat);
    }
}

/* The scene's checks: a rectangle needs its height, the other shapes take none; a boundary
 * needs straight edges; a flaw or a window must lie within the rectangle's own sides. */
static void checks(void)
{
    static const struct {
        const char *yaml, *key;
        err_code code;
    } bad[] = {
        {"plate: {shape: rectangle, size: 0.01}\nlattice: {a: 1e-4}\n", "plate.height", ERR_SCENE_MISSING},
        {"plate: {shape: square, size: 0.01, height: 0.005}\nlattice: {a: 1e-4}\n", "plate.height",
         ERR_SCENE_INCONSISTENT},
        {"plate: {shape: disk, size: 0.01}\nlattice: {a: 1e-4}\nboundary:\n  top: {uy: 1e-6}\n", "boundary",
         ERR_SCENE_INCONSISTENT},
        {"plate: {shape: rectangle, size: 0.01, height: 0.002}\nlattice: {a: 6e-4}\n", "lattice.a",
         ERR_SCENE_INCONSISTENT},
        {"plate: {shape: rectangle, size: 0.01, height: 0.002}\nlattice: {a: 1e-4}\n"
         "flaws:\n  - {x: 0, y: 0.0012, length: 1e-3}\n", "flaws[0].y", ERR_SCENE_RANGE},
        {"plate: {shape: rectangle, size: 0.01, height: 0.002}\nlattice: {a: 1e-4}\n"
         "render: {window: [-0.001, 0.0011, 0.001, 0.002]}\n", "render.window", ERR_SCENE_RANGE},
        {"plate: {shape: rectangle, size: 0.01, height: 0.002}\nlattice: {a: 1e-4}\n"
         "boundary:\n  left: {tx: -5e6}\n  right: {tx: 5e6}\n  top: {ty: 5e6}\n  bottom: {ty: -4e6}\n", "boundary",
         ERR_SCENE_INCONSISTENT},
    };
    for (size_t q = 0; q < sizeof bad / sizeof bad[0]; q++) {
        scene_t s;
        err_t e = {0};
        bool ok = load(&s, bad[q].yaml, &e);
        char name[160];
        snprintf(name, sizeof name, "bad rectangle %zu: %s at %s, exit 2", q, err_name(bad[q].code), bad[q].key);
        t_check(!ok && e.code == bad[q].code && !strcmp(e.key, bad[q].key) && err_exit_status(e.code) == 2, name,
                "%s %s: %s", err_name(e.code), e.key, e.msg);
    }
    /* Balanced tractions on all four sides of a rectangle: t L on the long, t H on the short. */
    scene_t s;
    err_t e = {0};
    t_check(load(&s, "plate: {shape: rectangle, size: 0.01, height: 0.002}\nlattice: {a: 1e-4}\n"
                     "boundary:\n  left: {tx: -5e6}\n  right: {tx: 5e6}\n  top: {ty: 4e6}\n  bottom: {ty: -4e6}\n",
                &e),
            "balanced tractions on a rectangle load", "%s", e.msg);
    t_check(load(&s, "plate: {shape: rectangle, size: 0.01, height: 0.002}\nlattice: {a: 1e-4}\n"
                     "flaws:\n  - {x: 0.004, y: 0, length: 1e-3}\nrender: {window: [0.004, -0.001, 0.005, 0.001]}\n",
                &e),
            "a flaw and a window within the rectangle's long side load", "%s", e.msg);
    char *yy = scene_yaml_text(&s);
    scene_t s2;
    bool rt = yy && scene_load_text(&s2, yy, strlen(yy), "rect.yaml", NULL, 0, &e) == ERR_OK;
    t_check(rt && s2.plate.shape == PLATE_RECTANGLE && s2.plate.height == 0.002 && scene_equal(&s, &s2),
            "the resolved rectangle reads back the same", "%s", rt ? "" : e.msg);
    free(yy);
    /* The static cache tells two heights apart. */
    scene_t h1, h2;
    char k1[17], k2[17];
    if (load(&h1, "plate: {shape: rectangle, size: 0.01, height: 0.002}\nlattice: {a: 1e-4}\n", &e) &&
        load(&h2, "plate: {shape: rectangle, size: 0.01, height: 0.003}\nlattice: {a: 1e-4}\n", &e)) {
        prestress_cache_key(&h1, k1);
        prestress_cache_key(&h2, k2);
        t_check(strcmp(k1, k2) != 0, "rectangles of two heights have two static cache keys", "%s and %s", k1, k2);
    }
}

int main(int argc, char **argv)
{
    static const t_case cases[] = {{"node_count", node_count}, {"strip_in_tension", strip_in_tension}, {"checks", checks}};
    return t_main(argc, argv, cases, 3);
}
