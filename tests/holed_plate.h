/* holed_plate.h: the set-up of the tests that break a plate by hand (fragments, crack
 * chains, crack tips): a glass plate of a shape and size, a hole drilled at its centre,
 * and the intact bonds a straight cut crosses, in order along it. */
#ifndef RUPERT_HOLED_PLATE_H
#define RUPERT_HOLED_PLATE_H

#include <stddef.h>
#include <stdint.h>

#include "lattice.h"
#include "scene.h"

/* A scene of only a glass plate: shape, size (m), lattice spacing a (m); nothing else set. */
scene_t t_plate(plate_shape shape, double size, double a);
/* Removes the nodes within r (m) of the plate's centre. */
void t_drill(lattice_t *lat, double r);
/* The network of a square t_plate of side size, drilled to hole_r (no hole when 0).
 * Destroy with lattice_destroy. */
void t_holed_plate(lattice_t *lat, double size, double a, double hole_r);
/* The randomly damaged plate of the fragment tests: a square t_plate of side 4 mm at
 * a = 0.1 mm, drilled to 0.5 mm, with 55 % of its intact bonds cut (BOND_BROKEN), drawn by
 * t_rand_uniform from seed 12345: many fragments of every shape, a node to hundreds.
 * Destroy with lattice_destroy. */
void t_random_damage(lattice_t *lat);

/* A bond the cut crosses, and where. */
typedef struct t_hit {
    int64_t bond;
    double u; /* distance of the crossing from the cut's start, m */
} t_hit;

/* The intact bonds the segment (ax, ay)-(bx, by) (lattice frame, m) crosses, at most cap of
 * them into h, ordered by the crossing's distance from the start (ties by bond index).
 * Returns how many. */
size_t t_cut(const lattice_t *lat, double ax, double ay, double bx, double by, t_hit *h, size_t cap);

#endif
