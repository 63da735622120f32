/* flaw.h: initial flaws, straight cuts through the network before the static stage.
 *
 * A flaw is a segment {x, y, length, angle} in the plate frame (m from the plate centre,
 * degrees from the plate's x axis).  Every bond whose segment crosses it is removed
 * (BOND_REMOVED, as the hole's bonds), so the static stage already carries the flaw's
 * stress concentration and its faces are free under either crack-face reading. */
#ifndef RUPERT_FLAW_H
#define RUPERT_FLAW_H

#include <stdbool.h>
#include <stddef.h>

#include "lattice.h"
#include "scene.h"

/* Whether the bond segment p0-p1 crosses flaw f; both in the computational frame of lat.
 * An end exactly on the cut's line counts as on its positive side, so a bond is either cut
 * or not whatever the rounding. */
bool flaw_crosses(const lattice_t *lat, const scene_flaw *f, double x0, double y0, double x1,
                  double y1);

/* Removes every intact bond that crosses one of the scene's flaws; returns how many. */
size_t flaw_cut(lattice_t *lat, const scene_t *s);

/* Whether bond b crosses one of the scene's flaws (the renderer draws those as cracks). */
bool flaw_bond(const lattice_t *lat, const scene_t *s, size_t b);

#endif
