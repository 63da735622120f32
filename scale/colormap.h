/* colormap.h: the colour maps of every picture rupert draws (docs/rendering.md, Frame data):
 * viridis and inferno (matplotlib's, as polynomial fits pinned to their published end
 * colours) and Moreland's cool-warm, interpolated in CIELAB.  A map is a table of 256
 * entries, looked up at round(255 t), so the renderer's GPU table and every colour bar and
 * panel give the same colour for the same value. */
#ifndef RUPERT_COLORMAP_H
#define RUPERT_COLORMAP_H

#include <stdint.h>

typedef enum scale_cmap {
    SCALE_CMAP_VIRIDIS = 0, /* sequential, perceptually uniform */
    SCALE_CMAP_INFERNO,     /* sequential, dark to light */
    SCALE_CMAP_COOLWARM,    /* diverging blue - light gray - red, for signed fields */
    SCALE_CMAP_GRAY,        /* black to white */
} scale_cmap;

/* The colour of t in [0, 1] (clamped; NaN counts as 0) as sRGB 0..255. */
void scale_cmap_rgb(scale_cmap m, double t, uint8_t rgb[3]);

#endif
