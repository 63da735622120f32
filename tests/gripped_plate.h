/* gripped_plate.h: the set-up of the tests that load a plate through its boundary section
 * (docs/model.md §4a): the scene from its text, the network and its static state, and the
 * closed forms that state is checked against. */
#ifndef RUPERT_GRIPPED_PLATE_H
#define RUPERT_GRIPPED_PLATE_H

#include <stdbool.h>

#include "lattice.h"
#include "material.h"
#include "prestress.h"
#include "scene.h"

/* Loads the scene text, builds its network and solves its static stage.  Each step that
 * fails is a failed check naming `what` ("the gripped strip loads", "... solves"); then
 * nothing is left allocated and false is returned.  Free with prestress_free and
 * lattice_destroy. */
bool t_gripped_static(const char *yaml, const char *what, scene_t *s, lattice_t *lat, material_props *mp,
                      prestress_t *ps);
/* The modulus of a uniform uniaxial state in the network, whose energy is the classical one
 * plus kappa det(grad u) (docs/model.md §3b): (lambda + 2 mu) - (lambda + kappa)^2 / (lambda + 2 mu). */
double t_uniaxial_modulus(const material_props *mp);
/* The distance between the lowest and the highest node, m: the gap between the grips of the
 * top and bottom edges. */
double t_grip_gap(const lattice_t *lat);

#endif
