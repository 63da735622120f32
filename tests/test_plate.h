/* test_plate.h: the static stage of a scene as the dynamic tests start from it. */
#ifndef RUPERT_TEST_PLATE_H
#define RUPERT_TEST_PLATE_H

#include <stdbool.h>

#include "lattice.h"
#include "material.h"
#include "prestress.h"
#include "scene.h"
#include "testlib.h"

/* Material constants, the lattice and the pre-stressed plate of s (no cache).  A failure is
 * a failed check naming its cause; nothing is left allocated then.  Free with
 * prestress_free and lattice_destroy. */
static inline bool plate_setup(const scene_t *s, material_props *mp, lattice_t *lat, prestress_t *ps)
{
    err_t e = {0};
    if (material_derive(&s->material, mp, &e) || lattice_create(lat, s, &e)) {
        t_check(false, "material and lattice", "%s", e.msg);
        return false;
    }
    if (prestress_solve(s, lat, mp, NULL, NULL, ps, &e)) {
        t_check(false, "prestress", "%s", e.msg);
        lattice_destroy(lat);
        return false;
    }
    return true;
}

#endif
