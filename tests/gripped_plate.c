/* gripped_plate.c: the set-up of the tests that load a plate through its boundary section. */
#include <math.h>
#include <string.h>

#include "gripped_plate.h"
#include "testlib.h"

bool t_gripped_static(const char *yaml, const char *what, scene_t *s, lattice_t *lat, material_props *mp,
                      prestress_t *ps)
{
    err_t e = {0};
    if (!t_check(scene_load_text(s, yaml, strlen(yaml), "gripped.yaml", NULL, 0, &e) == ERR_OK, what,
                 "loads: %s", e.msg))
        return false;
    if (!t_check(material_derive(&s->material, mp, &e) == ERR_OK && lattice_create(lat, s, &e) == ERR_OK, what,
                 "builds its network: %s", e.msg))
        return false;
    if (!t_check(prestress_solve(s, lat, mp, NULL, NULL, ps, &e) == ERR_OK, what, "solves: %s", e.msg)) {
        lattice_destroy(lat);
        return false;
    }
    return true;
}

double t_uniaxial_modulus(const material_props *mp)
{
    double l2m = mp->lambda + 2 * mp->mu, lk = mp->lambda + mp->kappa;
    return l2m - lk * lk / l2m;
}

double t_grip_gap(const lattice_t *lat)
{
    double ymin = INFINITY, ymax = -INFINITY;
    for (size_t i = 0; i < lat->n; i++)
        ymin = fmin(ymin, lat->y[i]), ymax = fmax(ymax, lat->y[i]);
    return ymax - ymin;
}
