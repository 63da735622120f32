/* test_render_bonds.c: the bond-level view from lattice state (frames_set_bonds, the bridge
 * `rupert render --bonds` uses) rendered headless: known broken, breaking and intact bonds
 * land on their pixels in their colours, labels follow the failure order. */
#include "flaw.h"
#include "frames.h"
#include "lattice.h"
#include "material.h"
#include "render.h"
#include "render_scene.h"
#include "testlib.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define W 400
#define H 400

/* Pixel (x right, y down) of a plate point in a square window fitted into W x H without a
 * colour bar: a margin of half the 11 px font, then mpp = window / (H - 11). */
static void to_px(const double win[4], double x, double y, int *px, int *py)
{
    double mpp = (win[2] - win[0]) / (H - 11);
    *px = (int)floor(5.5 + (x - win[0]) / mpp);
    *py = (int)floor(5.5 + (win[3] - y) / mpp);
}

static const uint8_t *pixel(const render_image *img, int x, int y)
{
    return img->rgb + 3 * ((size_t)y * W + (size_t)x);
}

/* The colour 20 % of the way along bond b from its first node. */
static const uint8_t *along(const render_image *img, const lattice_t *lat, const double win[4],
                            size_t b, int *x, int *y)
{
    size_t i, j;
    lattice_bond_nodes(lat, b, &i, &j);
    render_segment s = frames_segment(lat, i, j);
    to_px(win, s.x0 + 0.2 * (s.x1 - s.x0), s.y0 + 0.2 * (s.y1 - s.y0), x, y);
    return pixel(img, *x, *y);
}

static bool near_rgb(const uint8_t *p, int r, int g, int b, int tol)
{
    return abs(p[0] - r) <= tol && abs(p[1] - g) <= tol && abs(p[2] - b) <= tol;
}

static void test_backend(render_backend be)
{
    scene_t sc;
    memset(&sc, 0, sizeof sc);
    snprintf(sc.name, sizeof sc.name, "render_bonds_test");
    sc.material = material_glass();
    sc.plate.shape = PLATE_SQUARE;
    sc.plate.size = 2e-3;
    sc.lattice.a = 1e-4;
    lattice_t lat;
    err_t e = {0};
    if (!t_check(lattice_create(&lat, &sc, &e) == ERR_OK, "a 2 mm plate at a = 0.1 mm builds", "%s", e.msg))
        return;
    /* three bonds of the middle rows: A broke at step 5, B at step 9 (the latest), C intact */
    int k0 = lat.nrows / 2;
    size_t c = lat.row_start[k0] + (lat.row_start[k0 + 1] - lat.row_start[k0]) / 2;
    size_t c2 = lat.row_start[k0 + 2] + (lat.row_start[k0 + 3] - lat.row_start[k0 + 2]) / 2;
    size_t ba = 3 * c, bb = 3 * c2, bc = 3 * (c - 2);
    t_check(lat.bond[ba] == BOND_INTACT && lat.bond[bb] == BOND_INTACT && lat.bond[bc] == BOND_INTACT,
            "the chosen bonds exist", "%d %d %d", lat.bond[ba], lat.bond[bb], lat.bond[bc]);
    lattice_cut_bond(&lat, ba, BOND_BROKEN);
    lattice_cut_bond(&lat, bb, BOND_BROKEN);
    break_rec br[2];
    size_t bonds[2] = {ba, bb};
    int64_t steps[2] = {5, 9};
    for (int q = 0; q < 2; q++) {
        size_t i, j;
        lattice_bond_nodes(&lat, bonds[q], &i, &j);
        render_segment s = frames_segment(&lat, i, j);
        br[q] = (break_rec){.bond = (int64_t)bonds[q], .i = (int64_t)i, .j = (int64_t)j,
                            .step = steps[q], .x = 0.5 * (s.x0 + s.x1), .y = 0.5 * (s.y0 + s.y1)};
    }
    double cx, cy;
    lattice_to_plate(&lat, lat.x[c], lat.y[c], &cx, &cy);
    double win[4] = {cx - 5e-4, cy - 4e-4, cx + 5e-4, cy + 6e-4};

    frame_buf fb;
    if (!t_check(frames_init(&fb, &lat, &e) == ERR_OK, "the frame grid is allocated", "%s", e.msg)) {
        lattice_destroy(&lat);
        return;
    }
    float *zero = calloc(lat.n, sizeof *zero);
    frames_set_field(&fb, &lat, zero);
    err_code rc = frames_set_bonds(&fb, &lat, win, br, 2, 9, &e);
    t_check(rc == ERR_OK && fb.n_bonds > 100, "the window's bonds are listed", "%zu bonds %s", fb.n_bonds, e.msg);
    t_check(fb.n_labels == 2 && fb.labels[0].number == 1 && fb.labels[1].number == 2 &&
                fabs(fb.labels[0].x - br[0].x) < 1e-9 && fabs(fb.labels[1].y - br[1].y) < 1e-9,
            "labels 1, 2 sit at the midpoints in failure order", "%zu labels", fb.n_labels);
    size_t kinds[3] = {0, 0, 0};
    for (size_t k = 0; k < fb.n_bonds; k++)
        kinds[fb.bonds[k].kind]++;
    t_check(kinds[RENDER_BOND_BROKEN] == 1 && kinds[RENDER_BOND_BREAKING] == 1,
            "one bond broken and the latest one breaking", "%zu broken, %zu breaking",
            kinds[RENDER_BOND_BROKEN], kinds[RENDER_BOND_BREAKING]);
    frames_set_bonds(&fb, &lat, win, br, 2, 7, &e);
    t_check(fb.n_labels == 1, "before the second break only the first is numbered", "%zu", fb.n_labels);
    frames_set_bonds(&fb, &lat, win, br, 2, 9, &e);

    render_frame f = {.grid = fb.grid,
                      .field = {.values = fb.values, .limits = RENDER_LIMITS_FIXED, .vmin = -1, .vmax = 1,
                                .cmap = RENDER_CMAP_COOLWARM},
                      .bonds = fb.bonds, .n_bonds = fb.n_bonds, .labels = fb.labels,
                      .n_labels = fb.n_labels, .no_colorbar = true, .scale_bar_mm = -1};
    memcpy(f.window, win, sizeof win);
    render_ctx *r = NULL;
    render_error re = {0};
    render_image img = {0};
    if (t_check(render_create(&r, &(render_options){.width = W, .height = H, .backend = be}, &re) == RENDER_OK,
                "the renderer starts", "%s", re.msg) &&
        render_image_alloc(&img, W, H, &re) == RENDER_OK &&
        t_check(render_draw(r, &f, &img, &re) == RENDER_OK, "the bond-level frame renders", "%s", re.msg)) {
        int x, y;
        const uint8_t *p = along(&img, &lat, win, ba, &x, &y);
        t_check(near_rgb(p, 255, 255, 255, 0), "the broken bond is white", "(%d, %d) = (%d, %d, %d)",
                x, y, p[0], p[1], p[2]);
        p = along(&img, &lat, win, bb, &x, &y);
        t_check(near_rgb(p, 255, 38, 26, 1), "the breaking bond is red", "(%d, %d) = (%d, %d, %d)",
                x, y, p[0], p[1], p[2]);
        p = along(&img, &lat, win, bc, &x, &y);
        t_check(near_rgb(p, 140, 140, 140, 1), "an intact bond is gray", "(%d, %d) = (%d, %d, %d)",
                x, y, p[0], p[1], p[2]);
        uint8_t gray[3];
        render_cmap_rgb(RENDER_CMAP_COOLWARM, 0.5, gray);
        size_t i, j;
        lattice_bond_nodes(&lat, bc, &i, &j);
        double px, py, qx, qy;
        lattice_to_plate(&lat, lat.x[i], lat.y[i], &px, &py);
        lattice_to_plate(&lat, lat.x[j], lat.y[j], &qx, &qy);
        to_px(win, 0.5 * (px + qx), 0.5 * (py + qy) + 0.25 * lat.a, &x, &y);
        p = pixel(&img, x, y);
        t_check(near_rgb(p, gray[0], gray[1], gray[2], 0), "between the bonds the field shows",
                "(%d, %d) = (%d, %d, %d)", x, y, p[0], p[1], p[2]);
    }
    render_image_free(&img);
    render_destroy(r);
    free(zero);
    frames_free(&fb);
    lattice_destroy(&lat);
}

/* The flaws are cracks from the first frame: frames_add_flaws puts exactly the flaw's bonds
 * into the broken list, and they stay when the list is rebuilt from the lattice or grows. */
static void flaws_in_frames(void)
{
    scene_t sc;
    memset(&sc, 0, sizeof sc);
    sc.material = material_glass();
    sc.plate.shape = PLATE_SQUARE;
    sc.plate.size = 2e-3;
    sc.lattice.a = 1e-4;
    sc.n_flaws = 1;
    sc.flaws[0] = (scene_flaw){.x = 0, .y = 0, .length = 1e-3, .angle_deg = 0};
    lattice_t lat;
    err_t e = {0};
    if (lattice_create(&lat, &sc, &e))
        return;
    size_t cut = flaw_cut(&lat, &sc);
    frame_buf fb;
    if (!t_check(frames_init(&fb, &lat, &e) == ERR_OK && frames_add_flaws(&fb, &lat, &sc, &e) == ERR_OK,
                 "the frames take the flaws", "%s", e.msg)) {
        lattice_destroy(&lat);
        return;
    }
    size_t on_flaw = 0;
    for (size_t k = 0; k < fb.n_broken; k++) {
        double mx = 0.5 * (fb.broken[k].x0 + fb.broken[k].x1), my = 0.5 * (fb.broken[k].y0 + fb.broken[k].y1);
        on_flaw += fabs(my) <= 0.5 * lat.a && fabs(mx) <= 0.5e-3 + 0.5 * lat.a;
    }
    t_check(cut > 10 && fb.n_flaw == cut && fb.n_broken == cut && on_flaw == cut,
            "the first frame draws the flaw's bonds as cracks, on the flaw", "%zu cut, %zu drawn, %zu on the flaw",
            cut, fb.n_broken, on_flaw);
    size_t b = 3 * (size_t)lat.row_start[1] + 1; /* a bond of the second row, far from the flaw */
    lattice_cut_bond(&lat, b, BOND_BROKEN);
    frames_set_broken(&fb, &lat, &e);
    t_check(fb.n_broken == cut + 1, "rebuilt from the lattice, the list keeps the flaws and adds the break",
            "%zu, want %zu", fb.n_broken, cut + 1);
    frames_free(&fb);
    lattice_destroy(&lat);
}

int main(void)
{
    flaws_in_frames();
    scene_pin_mesa_driver();
    test_backend(RENDER_BACKEND_OSMESA);
    test_backend(RENDER_BACKEND_EGL);
    return t_done();
}
