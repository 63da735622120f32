/* test_static_common.h: building a scene, its lattice and its static stage from YAML text,
 * shared by the static-stage test programs. */
#ifndef RUPERT_TEST_STATIC_COMMON_H
#define RUPERT_TEST_STATIC_COMMON_H

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "lattice.h"
#include "material.h"
#include "prestress.h"
#include "scene.h"
#include "testlib.h"

typedef struct plate_case {
    scene_t s;
    lattice_t lat;
    material_props mp;
    double kn, kt;
    prestress_t ps;
    bool ok;
} plate_case;

/* Loads scene text with overrides and builds its lattice (no solve). */
static inline bool pc_build(plate_case *pc, const char *yaml, const char *const *sets, int nsets)
{
    memset(pc, 0, sizeof *pc);
    err_t e = {0};
    err_code rc = scene_load_text(&pc->s, yaml, strlen(yaml), "test-scene", sets, nsets, &e);
    if (!rc)
        rc = material_derive(&pc->s.material, &pc->mp, &e);
    if (!rc)
        rc = lattice_create(&pc->lat, &pc->s, &e);
    if (rc) {
        t_check(false, "test scene builds", "%s", e.msg);
        return false;
    }
    material_bond_stiffness(&pc->mp, pc->lat.a, &pc->kn, &pc->kt);
    return true;
}

/* Builds and solves the static stage (cache_dir may be NULL). */
static inline bool pc_solve(plate_case *pc, const char *yaml, const char *const *sets, int nsets,
                            const char *cache_dir)
{
    if (!pc_build(pc, yaml, sets, nsets))
        return false;
    err_t e = {0};
    if (prestress_solve(&pc->s, &pc->lat, &pc->mp, cache_dir, NULL, &pc->ps, &e)) {
        t_check(false, "static stage solves", "%s", e.msg);
        lattice_destroy(&pc->lat);
        return false;
    }
    pc->ok = true;
    return true;
}

static inline void pc_free(plate_case *pc)
{
    if (pc->ok)
        prestress_free(&pc->ps);
    lattice_destroy(&pc->lat);
    memset(pc, 0, sizeof *pc);
}

/* Bit-identical static fields of two solves. */
static inline bool pc_same_bits(const plate_case *p, const plate_case *q)
{
    size_t n = p->lat.n;
    if (n != q->lat.n)
        return false;
    size_t d = n * sizeof(double), f = n * sizeof(float);
    return !memcmp(p->ps.ux, q->ps.ux, d) && !memcmp(p->ps.uy, q->ps.uy, d) &&
           !memcmp(p->ps.sxx, q->ps.sxx, d) && !memcmp(p->ps.syy, q->ps.syy, d) &&
           !memcmp(p->ps.sxy, q->ps.sxy, d) && !memcmp(p->ps.smax, q->ps.smax, f) &&
           !memcmp(p->ps.smin, q->ps.smin, f) && !memcmp(p->ps.e, q->ps.e, d);
}

#endif
