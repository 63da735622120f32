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

/* A frame of the scene's render settings with the buffers' contents. */
render_frame frames_frame(const frame_buf *fb, const scene_t *s, double rho_cr2, double cl,
                          double cs, double t, double tn);

#endif
