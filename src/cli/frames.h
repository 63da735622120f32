/* frames.h: turning lattice state into the renderer's frame data (the one bridge between them). */
#ifndef RUPERT_FRAMES_H
#define RUPERT_FRAMES_H

#include "lattice.h"
#include "render.h"
#include "scene.h"
#include "snap.h"

/* Buffers a frame needs, allocated once per run and reused. */
typedef struct frame_buf {
    render_grid grid;
    size_t cells;
    int cmin;
    float *values;                 /* grid layout */
    uint32_t *frag;                /* grid layout, when fragments are shown */
    render_segment *broken;        /* every broken bond so far */
    size_t n_broken, cap_broken;
    render_segment *breaking;      /* breaking in the current frame */
    size_t n_breaking, cap_breaking;
    render_bond *bonds;            /* bond-level view: every bond of a window */
    size_t n_bonds, cap_bonds;
    render_label *labels;          /* failure order of the window's broken bonds */
    size_t n_labels, cap_labels;
} frame_buf;

/* The grid of a lattice: one texel per node, rows as stored. */
err_code frames_init(frame_buf *fb, const lattice_t *lat, err_t *e);
void frames_free(frame_buf *fb);

/* Node values (Pa, or any unit) into the grid; removed nodes become NaN. */
void frames_set_field(frame_buf *fb, const lattice_t *lat, const float *node_values);
/* A bond's segment in the plate frame (reference positions). */
render_segment frames_segment(const lattice_t *lat, size_t i, size_t j);
/* Appends breaks: to the broken set, and, when current, to this frame's breaking set. */
err_code frames_add_breaks(frame_buf *fb, const lattice_t *lat, const break_rec *b, size_t n,
                           bool current, err_t *e);
/* All broken bonds of a bond-state array into the broken set (offline rendering). */
err_code frames_set_broken(frame_buf *fb, const lattice_t *lat, err_t *e);

/* The bond-level view of a plate-frame window (x0, y0, x1, y1, m) at a step: every bond
 * with an end inside it, intact or broken as the lattice's bond states say; the window's
 * bonds of the break log (in failure order) broken at or before step are numbered 1..n at
 * their midpoints, and those of the latest such step are marked as breaking. */
err_code frames_set_bonds(frame_buf *fb, const lattice_t *lat, const double window[4],
                          const break_rec *breaks, size_t n_breaks, int64_t step, err_t *e);

/* A frame of the scene's render settings with the buffers' contents. */
render_frame frames_frame(const frame_buf *fb, const scene_t *s, double rho_cr2, double cl,
                          double cs, double t, double tn);

#endif
